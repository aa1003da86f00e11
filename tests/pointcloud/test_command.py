"""`frinet preprocess` end to end, through the real console script entry point."""

import subprocess
import sys

import numpy as np
import pytest

from frinet_cli.pointcloud.preprocess import PreprocessResult


def frinet(*args):
    return subprocess.run([sys.executable, "-m", "frinet_cli.cli", *map(str, args)], capture_output=True, text=True)


def write_ply(path, points):
    import open3d as o3d

    o3d.io.write_point_cloud(str(path), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)))
    return path


@pytest.fixture(scope="module")
def scan_mm(tmp_path_factory, box_rooms):
    return write_ply(tmp_path_factory.mktemp("scans") / "rooms.ply", box_rooms(n=60_000, yaw=0.2) * 1000.0)


def test_one_scan_with_preview(scan_mm, tmp_path):
    out, preview = tmp_path / "rooms.frinet.npz", tmp_path / "rooms.png"
    result = frinet("preprocess", scan_mm, "--out", out, "--preview", preview)
    assert result.returncode == 0, result.stderr
    assert "units: auto -> mm" in result.stderr and f"wrote {out}" in result.stderr
    loaded = PreprocessResult.load(out)
    assert loaded.meta["units"] == "mm" and loaded.height.any()
    from PIL import Image

    image = Image.open(preview)
    assert image.size == (3 * 256 + 8, 256) and image.mode == "RGB"


def test_default_output_is_beside_the_scan(tmp_path, box_rooms):
    scan = write_ply(tmp_path / "scan.ply", box_rooms(n=20_000))
    result = frinet("preprocess", scan, "--size", "64", "--no-align", "--units", "m")
    assert result.returncode == 0, result.stderr
    assert PreprocessResult.load(tmp_path / "scan.frinet.npz").transform.width == 64


@pytest.mark.parametrize(
    "content, reason",
    [(b"", "scan is empty"), (b"ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\n", "no end_header")],
)
def test_bad_file_is_one_line_and_leaves_no_output(tmp_path, content, reason):
    scan = tmp_path / "bad.ply"
    scan.write_bytes(content)
    result = frinet("preprocess", scan, "--preview", tmp_path / "bad.png")
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {scan}: ") and reason in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.ply"]


def test_no_walls_fails_unless_allowed(tmp_path, box_rooms):
    scan = write_ply(tmp_path / "open.ply", box_rooms(n=20_000, walls=False))
    refused = frinet("preprocess", scan)
    assert (
        refused.returncode == 1 and "no vertical structure" in refused.stderr and "--allow-no-walls" in refused.stderr
    )
    assert not (tmp_path / "open.frinet.npz").exists()
    allowed = frinet("preprocess", scan, "--allow-no-walls")
    assert allowed.returncode == 0 and "no walls found" in allowed.stderr
    assert not PreprocessResult.load(tmp_path / "open.frinet.npz").height.any()


def test_folder_batch_skips_finished_and_survives_a_bad_scan(tmp_path, box_rooms):
    scans = tmp_path / "scans"
    scans.mkdir()
    for i in range(2):
        write_ply(scans / f"scene{i}.ply", box_rooms(n=20_000, seed=i))
    np.savetxt(scans / "broken.xyz", np.zeros((10, 3)))
    (scans / "notes.txt").write_text("not a scan")
    out = tmp_path / "out"
    first = frinet("preprocess", scans, "--out", out, "--preview", tmp_path / "png", "--workers", "2", "--size", "64")
    assert first.returncode == 1
    assert "3 scans: 2 done, 0 skipped (up to date), 1 failed" in first.stderr
    assert f"error: {scans / 'broken.xyz'}: only 10 finite points" in first.stderr
    assert sorted(p.name for p in out.iterdir()) == ["scene0.frinet.npz", "scene1.frinet.npz"]
    assert sorted(p.name for p in (tmp_path / "png").iterdir()) == ["scene0.png", "scene1.png"]
    again = frinet("preprocess", scans, "--out", out, "--preview", tmp_path / "png", "--size", "64")
    assert "2 skipped (up to date), 1 failed" in again.stderr
    changed = frinet("preprocess", scans, "--out", out, "--size", "32")  # other parameters: redone
    assert "2 done, 0 skipped" in changed.stderr


def test_folder_needs_an_output_folder(tmp_path):
    result = frinet("preprocess", tmp_path)
    assert result.returncode == 2 and "needs --out" in result.stderr


def test_wrong_output_suffixes_are_refused_before_any_work(scan_mm, tmp_path):
    result = frinet("preprocess", scan_mm, "--out", tmp_path / "x.npz", "--preview", tmp_path / "p.jpg")
    assert result.returncode == 1 and "must be a .png" in result.stderr
    result = frinet("preprocess", scan_mm, "--out", tmp_path / "x.bin")
    assert result.returncode == 1 and "must be a .npz" in result.stderr
    assert list(tmp_path.iterdir()) == []
