"""Broken and hostile scan files, given to every command that reads a scan (preprocess, predict)."""

from __future__ import annotations

import os
import struct

import numpy as np
import pytest


def box_points(n: int = 6000, seed: int = 0) -> np.ndarray:
    """Points on the floor, ceiling and walls of a 5 x 4 x 2.6 m room, in metres."""
    rng = np.random.default_rng(seed)
    u, v, face = rng.random(n), rng.random(n), rng.integers(0, 6, n)
    w, d, h = 5.0, 4.0, 2.6
    zero = np.zeros(n)
    choices = [np.c_[u * w, v * d, zero], np.c_[u * w, v * d, zero + h], np.c_[u * w, zero, v * h],
               np.c_[u * w, zero + d, v * h], np.c_[zero, u * d, v * h], np.c_[zero + w, u * d, v * h]]
    return np.select([face[:, None] == k for k in range(6)], choices)


def ply_bytes(points: np.ndarray, count: int | None = None) -> bytes:
    """A binary little-endian PLY of float32 x y z; ``count`` overrides the header's vertex count."""
    points = np.asarray(points, dtype="<f4").reshape(-1, 3)
    header = "ply\nformat binary_little_endian 1.0\n"
    header += f"element vertex {len(points) if count is None else count}\n"
    header += "property float x\nproperty float y\nproperty float z\nend_header\n"
    return header.encode("ascii") + points.tobytes()


def las_bytes() -> bytes:
    """A LAS signature and version, then the header cut short."""
    return b"LASF" + struct.pack("<H", 0) + bytes(40)


def write(path, data: bytes):
    path.write_bytes(data)
    return path

BOX = box_points()
NAN = np.full_like(BOX, np.nan)
INF = np.full_like(BOX, np.inf)

# (file name, content, a fragment of the expected reason)
SCANS = {
    "empty ply": ("scan.ply", b"", "scan is empty"),
    "empty xyz": ("scan.xyz", b"", "scan is empty"),
    "empty las": ("scan.las", b"", "scan is empty"),
    "truncated vertices": ("scan.ply", ply_bytes(BOX[:10], count=1000), "truncated PLY"),
    "truncated header": ("scan.ply", b"ply\nformat ascii 1.0\nelement vertex 9\n", "no end_header"),
    "truncated ascii rows": ("scan.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                             b"property float y\nproperty float z\nend_header\n0 0 0\n1 1\n", "truncated or malformed"),
    "truncated las": ("scan.las", las_bytes(), "header is cut short"),
    "wrong magic ply": ("scan.ply", b"PK\x03\x04" + bytes(200), "not a PLY file"),
    "wrong magic las": ("scan.las", b"\x89PNG" + bytes(300), "not a LAS/LAZ file"),
    "wrong magic laz": ("scan.laz", b"LASF" + b"\xff" * 400, "corrupt LAS/LAZ header"),
    "wrong magic e57": ("scan.e57", bytes(range(256)) * 12, "not a readable E57 file"),
    "wrong magic pcd": ("scan.pcd", b"\x00\x01garbage" * 20, "no points could be read"),
    "wrong magic pts": ("scan.pts", b"hello world\n1 2 3\n", "should be a point count"),
    "unknown extension": ("scan.npy", b"v 0 0 0\n", "unknown scan extension '.npy'"),
    "mesh without faces": ("scan.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles could be read"),
    "broken glb": ("scan.glb", b"glTF\x02\x00\x00\x00garbage", "no triangles could be read"),
    "nan points": ("scan.ply", ply_bytes(NAN), "finite points"),
    "inf points": ("scan.ply", ply_bytes(INF), "finite points"),
    "huge header": ("scan.ply", b"ply\nformat ascii 1.0\n" + b"comment padding\n" * 70_000, "longer than 1 MiB"),
    "huge vertex count": ("scan.ply", ply_bytes(BOX[:10], count=10**15), "promises 1000000000000000 vertices"),
    "negative vertex count": ("scan.ply", ply_bytes(BOX[:10], count=-5), "negative count"),
    "bad header line": ("scan.ply", b"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "not understood"),
    "zero points ply": ("scan.ply", ply_bytes(BOX[:0]), "holds no points"),
    "zero points pts": ("scan.pts", b"0\n", "holds no points"),
    "zero points xyz": ("scan.xyz", b"# a comment and nothing else\n", "no points could be read"),
    "two columns": ("scan.xyz", b"1 2\n3 4\n5 6\n", "2-D data"),
}


def command_line(command: str, scan, tmp_path, checkpoint):
    if command == "preprocess":
        return ["preprocess", scan, "--out", tmp_path / "out.frinet.npz", "--preview", tmp_path / "out.png"]
    return ["predict", scan, "--checkpoint", checkpoint, "--out", tmp_path / "plan.geojson", "--out-units", "mm"]


@pytest.mark.parametrize("command", ["preprocess", "predict"])
@pytest.mark.parametrize("case", sorted(SCANS))
def test_broken_scan(refused, tmp_path, rectangle_checkpoint, command, case):
    name, content, reason = SCANS[case]
    scan = write(tmp_path / name, content)
    refused(1, command_line(command, scan, tmp_path, rectangle_checkpoint), f"error: {scan}: ", reason)


@pytest.mark.parametrize("command", ["preprocess", "predict"])
def test_folder_where_a_scan_is_expected(refused, tmp_path, rectangle_checkpoint, command):
    folder = tmp_path / "scan.ply"
    folder.mkdir()
    args = command_line(command, folder, tmp_path, rectangle_checkpoint)
    if command == "predict":  # a folder is batch mode there: an empty one is refused as a whole
        args = ["predict", folder, "--checkpoint", rectangle_checkpoint, "--out-dir", tmp_path / "plans"]
        refused(1, args, f"error: {folder}: ", "no scans")
    else:
        refused(1, args, f"error: {folder}: is a folder, not a scan file")


def test_preprocess_folder_without_scans(refused, tmp_path):
    folder = tmp_path / "scans"
    folder.mkdir()
    write(folder / "notes.txt", b"no scans here")
    refused(1, ["preprocess", folder, "--out", tmp_path / "out"], f"error: {folder}: no scan files")


def test_predict_glob_without_matches(refused, tmp_path, rectangle_checkpoint):
    pattern = str(tmp_path / "nothing" / "*.ply")
    refused(1, ["predict", pattern, "--checkpoint", rectangle_checkpoint, "--out-dir", tmp_path / "plans"],
            f"error: {pattern}: ", "match this pattern")


@pytest.mark.parametrize("command", ["preprocess", "predict"])
def test_missing_and_through_a_file(refused, tmp_path, rectangle_checkpoint, command):
    refused(1, command_line(command, tmp_path / "absent.ply", tmp_path, rectangle_checkpoint), "scan does not exist")
    # Works as root too: no permission bit stops root, but a regular file cannot hold a folder.
    write(tmp_path / "notes.txt", b"a file")
    through = tmp_path / "notes.txt" / "scan.ply"
    refused(1, command_line(command, through, tmp_path, rectangle_checkpoint), "a folder in its path is a file")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root reads any file")
@pytest.mark.parametrize("command", ["preprocess", "predict"])
def test_unreadable_scan(refused, tmp_path, rectangle_checkpoint, command):
    scan = write(tmp_path / "scan.ply", ply_bytes(BOX))
    scan.chmod(0)
    try:
        refused(1, command_line(command, scan, tmp_path, rectangle_checkpoint), "not readable (permission denied)")
    finally:
        scan.chmod(0o644)


@pytest.mark.parametrize("command", ["preprocess", "predict"])
@pytest.mark.parametrize("suffix", [".ply", ".e57"])
def test_non_utf8_file_name(refused, tmp_path, rectangle_checkpoint, command, suffix):
    scan = os.fsdecode(os.fsencode(tmp_path) + b"/scan\xff" + suffix.encode())
    write(tmp_path / scan, b"garbage" * 50)
    line = refused(1, command_line(command, scan, tmp_path, rectangle_checkpoint), "scan\\xff" + suffix)
    assert line.isprintable()


@pytest.mark.parametrize("command", ["preprocess", "predict"])
def test_batch_of_broken_scans_lists_each_failure_and_sums_up(frinet, tmp_path, rectangle_checkpoint, command):
    folder = tmp_path / "scans"
    folder.mkdir()
    write(folder / "a.ply", b"")
    write(folder / "b.ply", b"PK\x03\x04" + bytes(100))
    out = tmp_path / "out"
    if command == "preprocess":
        run = frinet("preprocess", folder, "--out", out)
        summary = "2 scans: 0 done, 0 skipped (up to date), 2 failed"
    else:
        run = frinet("predict", folder, "--checkpoint", rectangle_checkpoint, "--out-dir", out)
        summary = "0 of 2 plans written"
    assert run.code == 1 and "Traceback" not in run.err
    failures = [line for line in run.err.splitlines() if line.startswith(("error: ", "failed: "))]
    assert len(failures) == 2 and "a.ply: scan is empty" in failures[0] and "b.ply: not a PLY file" in failures[1]
    assert summary in run.err
    assert not [p for p in out.rglob("*") if p.is_file()]  # nothing written, not even a temporary
