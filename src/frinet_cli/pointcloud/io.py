"""Read a scan file into an (N, 3) float64 array in the file's own units and axes.

Formats: PLY (frinet's own numpy reader, :mod:`frinet_cli.pointcloud.ply`), PCD / XYZ / XYZN / XYZRGB
(Open3D), Leica PTS (numpy: Open3D returns uninitialised points for a malformed PTS row), LAS / LAZ
(laspy with lazrs), E57 (pye57, every scan merged with its pose applied), meshes and a PLY with faces
(sampled by area, :mod:`frinet_cli.pointcloud.mesh`). Every failure is a :class:`FormatError` naming the
file and the reason.
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path

import numpy as np

from frinet_cli.checks import readable_file
from frinet_cli.errors import FormatError
from frinet_cli.pointcloud.mesh import MESH_EXTENSIONS, is_mesh_ply, read_mesh
from frinet_cli.pointcloud.open3d_lib import load_open3d
from frinet_cli.pointcloud.ply import read_ply, read_ply_header

OPEN3D_EXTENSIONS = (".pcd", ".xyz", ".xyzn", ".xyzrgb")
LAS_EXTENSIONS = (".las", ".laz")
_LAS_MIN_HEADER = 227  # bytes of a LAS 1.0-1.2 header; 1.3 and 1.4 add to it
_LAS_CHUNK_POINTS = 1 << 20
SUPPORTED_EXTENSIONS = (".ply", *OPEN3D_EXTENSIONS, ".pts", *LAS_EXTENSIONS, ".e57", *MESH_EXTENSIONS)


def read_points(path: str | Path, with_colors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Points (N, 3) float64 and, when the file has them and ``with_colors``, colours (N, 3) float32 in [0, 1]."""
    path = check_scan(path)
    suffix = path.suffix.lower()
    if suffix in MESH_EXTENSIONS or (suffix == ".ply" and is_mesh_ply(path)):  # sampled by area (mesh.py)
        points, colors = read_mesh(path, with_colors)
    elif suffix == ".ply":
        points, colors = read_ply(path, with_colors)
    elif suffix in LAS_EXTENSIONS:
        points, colors = _read_las(path, with_colors)
    elif suffix == ".e57":
        points, colors = _read_e57(path, with_colors)
    elif suffix == ".pts":
        points, colors = _read_pts(path, with_colors)
    else:
        points, colors = _read_open3d(path, with_colors)
    if len(points) == 0:
        raise FormatError("the file holds no points", path)
    return points, colors


def check_scan(path: str | Path) -> Path:
    """A readable, non-empty file with a point-cloud extension (and, for PLY, a header that parses):
    what can be known about a scan without reading its points."""
    path = readable_file(path, "scan")
    if path.suffix.lower() not in SUPPORTED_EXTENSIONS:
        shown = path.suffix[:12] or "(none)"
        supported = ", ".join(SUPPORTED_EXTENSIONS)
        raise FormatError(f"unknown scan extension {shown!r}; supported: {supported}", path)
    if path.suffix.lower() == ".ply":
        read_ply_header(path)
    return path


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 22), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_open3d(path: Path, with_colors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    o3d = load_open3d()
    cloud = o3d.io.read_point_cloud(str(path), format=path.suffix.lower().lstrip("."))
    if cloud.is_empty():
        # Open3D answers an unreadable file with an empty cloud, not an exception.
        if path.suffix.lower() != ".pcd" and _first_row_width(path) == 2:
            raise FormatError("the rows have only x and y: this is 2-D data, not a 3-D scan", path)
        raise FormatError(f"no points could be read (not a valid {path.suffix.lower()} file?)", path)
    points = np.asarray(cloud.points, dtype=np.float64).copy()
    colors = np.asarray(cloud.colors, dtype=np.float32) if with_colors and cloud.has_colors() else None
    return points, colors


def _read_las(path: Path, with_colors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    import laspy
    from laspy.errors import LaspyException

    _check_las_header(path)
    try:
        with laspy.open(path) as reader:
            _check_las_count(reader.header, path)
            count = reader.header.point_count
            colored = with_colors and {"red", "green", "blue"} <= set(reader.header.point_format.dimension_names)
            points = np.empty((count, 3), dtype=np.float64)
            rgb = np.empty((count, 3), dtype=np.float32) if colored else None
            # In chunks, into the arrays of the result: laspy's whole-file read holds every point record
            # besides the coordinates (twice the memory of a 50 M-point file's xyz).
            start = 0
            for chunk in reader.chunk_iterator(_LAS_CHUNK_POINTS):
                size = min(len(chunk), count - start)
                for column, values in enumerate((chunk.x, chunk.y, chunk.z)):
                    points[start : start + size, column] = np.asarray(values)[:size]
                if rgb is not None:
                    for column, values in enumerate((chunk.red, chunk.green, chunk.blue)):
                        rgb[start : start + size, column] = np.asarray(values)[:size]
                start += size
    except FormatError:
        raise
    except (LaspyException, OSError, ValueError, RuntimeError, EOFError, MemoryError):  # lazrs: RuntimeError
        raise FormatError("not a readable LAS/LAZ file (corrupt or truncated)", path) from None
    points = points[:start]
    colors = None
    if rgb is not None:
        rgb = rgb[:start]
        # LAS colours are 16-bit by the spec, but many writers store 8-bit values.
        colors = rgb / np.float32(65535.0 if rgb.max(initial=0) > 255 else 255.0)
    return points, colors


def _check_las_header(path: Path) -> None:
    """The fixed LAS header fields laspy trusts to size its first read: a corrupt offset to the points
    would make it allocate gigabytes before failing."""
    with open(path, "rb") as handle:
        head = handle.read(_LAS_MIN_HEADER)
    if not head.startswith(b"LASF"):
        raise FormatError("not a LAS/LAZ file (it does not start with 'LASF')", path)
    if len(head) < _LAS_MIN_HEADER:
        raise FormatError("truncated LAS/LAZ file: the header is cut short", path)
    header_size, offset = struct.unpack_from("<HI", head, 94)
    if not header_size <= offset <= path.stat().st_size:
        raise FormatError("corrupt LAS/LAZ header: its points would start beyond the end of the file", path)


def _check_las_count(header, path: Path) -> None:
    """Refuse a header that promises more points than the file can hold, before laspy allocates them
    (a corrupt count would otherwise ask for gigabytes)."""
    size = path.stat().st_size
    if header.are_points_compressed:
        room = size  # LAZ needs more than one byte per point
    else:
        room = max(size - header.offset_to_point_data, 0) // max(header.point_format.size, 1)
    if header.point_count > room:
        raise FormatError(f"truncated or corrupt LAS/LAZ: the header promises {header.point_count} points", path)


def _read_e57(path: Path, with_colors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    import pye57
    from pye57.libe57 import E57Exception

    if _not_utf8(path):
        raise FormatError("the E57 reader needs a UTF-8 file name: rename the file", path)
    # One scan at a time, each copied into the result at once: a list of every scan's columns and their
    # concatenation would hold the cloud three times over.
    points_parts, rgb_parts = [], []
    try:
        e57 = pye57.E57(str(path))
        for i in range(e57.scan_count):
            scan = e57.read_scan(i, colors=with_colors, ignore_missing_fields=True, transform=True)
            points_parts.append(np.stack([scan["cartesianX"], scan["cartesianY"], scan["cartesianZ"]], axis=1))
            if with_colors and "colorRed" in scan:
                rgb_parts.append(np.stack([scan["colorRed"], scan["colorGreen"], scan["colorBlue"]], axis=1)
                                 .astype(np.float32))  # fmt: skip
            del scan
    except (E57Exception, RuntimeError, ValueError, OSError, KeyError):
        raise FormatError("not a readable E57 file (corrupt or truncated)", path) from None
    if not points_parts:
        raise FormatError("the E57 file holds no scans", path)
    points = np.concatenate(points_parts).astype(np.float64, copy=False)
    del points_parts
    colors = None
    if with_colors and len(rgb_parts) == e57.scan_count:
        rgb = np.concatenate(rgb_parts)
        colors = rgb / np.float32(255.0 if rgb.max(initial=0) > 1 else 1.0)
    return points, colors


def _read_pts(path: Path, with_colors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Leica PTS: blocks of a point-count line then rows of x y z [intensity] [r g b] (0-255)."""
    lines = path.read_bytes().splitlines()
    blocks, line = [], 0
    while line < len(lines):
        head = lines[line].split()
        if not head:
            line += 1
            continue
        if len(head) != 1 or not head[0].isdigit():
            raise FormatError(f"PTS line {line + 1} should be a point count, got {lines[line][:60]!r}", path)
        count = int(head[0])
        rows = lines[line + 1 : line + 1 + count]
        if len(rows) < count:
            raise FormatError(f"truncated PTS: a block promises {count} points but holds {len(rows)}", path)
        try:
            block = np.loadtxt(rows, dtype=np.float64, ndmin=2) if count else np.empty((0, 3))
        except ValueError:
            raise FormatError("truncated or malformed PTS rows (not numbers, or rows cut short)", path) from None
        if block.shape[1] not in (3, 4, 6, 7):
            raise FormatError(f"PTS rows have {block.shape[1]} columns; expected x y z [i] [r g b]", path)
        blocks.append(block)
        line += 1 + count
    if len({b.shape[1] for b in blocks}) > 1:
        raise FormatError("PTS blocks have different columns", path)
    if not blocks:
        raise FormatError("the file holds no points", path)
    table = np.concatenate(blocks)
    colors = None
    if with_colors and table.shape[1] >= 6:
        colors = (table[:, -3:] / 255.0).astype(np.float32)
    return np.ascontiguousarray(table[:, :3]), colors


def _first_row_width(path: Path) -> int:
    with open(path, "rb") as handle:
        for raw in handle:
            words = raw.split()
            if words and not raw.lstrip().startswith(b"#"):
                return len(words)
    return 0


def _not_utf8(path: Path) -> bool:
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:  # undecodable bytes, kept by Python as lone surrogates
        return True
    return False
