"""A PLY vertex reader in numpy: fast on big binary scans, and strict about truncated files.

Open3D's reader takes about 2 s for a 5 M-point binary PLY and, on a truncated file, returns the
promised number of points padded with zeros after only a warning. This reader maps the vertex block
with one structured ``numpy`` dtype (binary little/big endian) or ``np.loadtxt`` (ASCII) and checks
the file against the header's vertex count.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frinet_cli.errors import FormatError

_SCALAR_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_ENCODINGS = {"binary_little_endian": "<", "binary_big_endian": ">", "ascii": "ascii"}
_MAX_HEADER_BYTES = 1 << 20
CHUNK_ROWS = 1 << 20  # binary vertices read at a time


@dataclass
class _Element:
    name: str
    count: int
    properties: list[tuple[str, str]]  # (name, numpy scalar code); list properties keep "list"

    @property
    def has_lists(self) -> bool:
        return any(code == "list" for _, code in self.properties)


@dataclass
class _Header:
    encoding: str
    elements: list[_Element]
    data_offset: int


def read_ply(path: Path, with_colors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The vertices of a PLY file as (N, 3) float64 and, when present, colours as (N, 3) float32 in [0, 1]."""
    header = read_ply_header(path)
    vertex_index = next((i for i, e in enumerate(header.elements) if e.name == "vertex"), None)
    if vertex_index is None:
        raise FormatError("PLY file has no vertex element", path)
    vertex = header.elements[vertex_index]
    names = [name for name, _ in vertex.properties]
    missing = [axis for axis in "xyz" if axis not in names]
    if missing:
        raise FormatError(f"PLY vertices have no {', '.join(missing)} coordinate: it is not a 3-D point cloud", path)
    if vertex.has_lists:
        raise FormatError("PLY vertex element has list properties; only scalar vertex properties are supported", path)
    colors_wanted = with_colors and all(c in names for c in ("red", "green", "blue"))
    count, chunks = _vertex_chunks(path, header, vertex_index)
    points = np.empty((count, 3), dtype=np.float64)
    colors = np.empty((count, 3), dtype=np.float32) if colors_wanted else None
    # A chunk of rows at a time: a 50 M-point file never holds more than the result and one chunk.
    start = 0
    for rows in chunks:
        size = len(rows[names[0]])
        for column, axis in enumerate("xyz"):
            points[start : start + size, column] = rows[axis]
        if colors is not None:
            for column, channel in enumerate(("red", "green", "blue")):
                colors[start : start + size, column] = rows[channel]
        start += size
    if colors is not None:
        code = dict(vertex.properties)["red"]
        colors /= np.float32(1.0 if code.startswith("f") else float(np.iinfo(np.dtype(code)).max))
    return points, colors


def _vertex_chunks(path: Path, header: _Header, vertex_index: int):
    """(vertex count, an iterator of the vertex rows a chunk at a time, each a structured array or a
    dict of columns)."""
    if header.encoding == "ascii":
        table = _read_ascii_vertices(path, header, vertex_index)
        return header.elements[vertex_index].count, iter([table])
    offset, dtype, count = _binary_vertices(path, header, vertex_index)

    def chunks():
        with open(path, "rb") as handle:
            handle.seek(offset)
            for start in range(0, count, CHUNK_ROWS):
                yield np.fromfile(handle, dtype=dtype, count=min(CHUNK_ROWS, count - start))

    return count, chunks()


def read_ply_header(path: Path) -> _Header:
    """The parsed header; reads at most 1 MiB, so a corrupt or hostile file fails fast."""
    with open(path, "rb") as handle:
        head = handle.read(_MAX_HEADER_BYTES)
    if not head.startswith(b"ply"):
        raise FormatError("not a PLY file (it does not start with 'ply')", path)
    end = head.find(b"end_header")
    if end < 0 and len(head) == _MAX_HEADER_BYTES:
        raise FormatError("PLY header is longer than 1 MiB (corrupt file?)", path)
    if end < 0:
        raise FormatError("PLY header has no end_header line (truncated or corrupt file)", path)
    newline = head.find(b"\n", end)
    if newline < 0:
        raise FormatError("PLY file ends right after its header", path)
    lines = head[:end].decode("ascii", errors="replace").splitlines()
    encoding, elements = None, []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        try:
            if words[0] == "format":
                encoding = _ENCODINGS[words[1]]
            elif words[0] == "element":
                elements.append(_Element(words[1], int(words[2]), []))
            elif words[0] == "property" and words[1] == "list":
                elements[-1].properties.append((words[-1], "list"))
            elif words[0] == "property":
                elements[-1].properties.append((words[2], _SCALAR_TYPES[words[1]]))
        except (IndexError, KeyError, ValueError):
            raise FormatError(f"PLY header line not understood: {line.strip()[:60]!r}", path) from None
        if elements and elements[-1].count < 0:
            raise FormatError(f"PLY element {elements[-1].name[:20]!r} has a negative count", path)
    if encoding is None:
        raise FormatError("PLY header has no valid format line", path)
    return _Header(encoding, elements, newline + 1)


def _binary_vertices(path: Path, header: _Header, vertex_index: int) -> tuple[int, np.dtype, int]:
    """(byte offset, structured dtype with one field per property, count) of the binary vertex block,
    checked against the file's size."""
    offset = header.data_offset
    for element in header.elements[:vertex_index]:
        if element.has_lists:
            raise FormatError(f"PLY element {element.name!r} with list properties precedes the vertices", path)
        offset += element.count * _dtype(element, header.encoding).itemsize
    vertex = header.elements[vertex_index]
    dtype = _dtype(vertex, header.encoding)
    available = (path.stat().st_size - offset) // dtype.itemsize
    if available < vertex.count:
        raise FormatError(
            f"truncated PLY: the header promises {vertex.count} vertices but the file holds {max(available, 0)}", path
        )
    return offset, dtype, vertex.count


def _read_ascii_vertices(path: Path, header: _Header, vertex_index: int) -> dict[str, np.ndarray]:
    vertex = header.elements[vertex_index]
    skip = sum(e.count for e in header.elements[:vertex_index])
    with open(path, "rb") as handle:
        handle.seek(header.data_offset)
        try:
            rows = np.loadtxt(
                handle, dtype=np.float64, skiprows=skip, max_rows=vertex.count, ndmin=2,
                usecols=range(len(vertex.properties)),
            )  # fmt: skip
        except ValueError:
            raise FormatError("truncated or malformed PLY vertex rows (not numbers, or rows cut short)", path) from None
    if rows.shape[0] < vertex.count:
        raise FormatError(
            f"truncated PLY: the header promises {vertex.count} vertices but the file holds {rows.shape[0]}", path
        )
    names = [name for name, _ in vertex.properties]
    return {name: rows[:, i] for i, name in enumerate(names)}


def _dtype(element: _Element, byte_order: str) -> np.dtype:
    return np.dtype([(name, byte_order + code) for name, code in element.properties])
