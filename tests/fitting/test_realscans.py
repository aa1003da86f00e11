"""The real laser scans in ../shared/realscans (read there when present, never copied into the project)."""

from __future__ import annotations

from pathlib import Path

import pytest

REALSCANS = Path(__file__).resolve().parents[3] / "shared" / "realscans"
SCANS = sorted(REALSCANS.glob("pcl_room_scan*.pcd")) if REALSCANS.is_dir() else []


@pytest.mark.skipif(not SCANS, reason="the real scans are not beside the project")
@pytest.mark.parametrize("scan", SCANS, ids=lambda p: p.name)
def test_each_real_scan_gives_one_room_on_its_walls(scan, tmp_path):
    from frinet_cli.inference.pipeline import PredictOptions, predict_file

    result = predict_file(scan, [tmp_path / "plan.geojson"], None, PredictOptions(device="cpu"))
    rooms = result.prediction.floorplan.rooms
    assert len(rooms) == 1 and not result.warnings
    room = rooms[0]
    assert room.source == "both" and room.support >= 0.3  # three walls seen; the open side is the network's
    assert 18.0 <= room.area_m2 <= 40.0  # the room is about 5 x 4.6 m, open on one side to a larger space


@pytest.mark.skipif(not SCANS, reason="the real scans are not beside the project")
def test_a_real_scan_preprocesses_to_the_same_walls_every_time():
    """Open3D's RANSAC gave this scan 4 different wall sets in 5 runs; frinet's own must give one."""
    import numpy as np

    from frinet_cli.pointcloud.io import read_points
    from frinet_cli.pointcloud.preprocess import preprocess

    points, _ = read_points(SCANS[-1])
    runs = [preprocess(points) for _ in range(3)]
    for again in runs[1:]:
        assert again.meta["wall_planes"] == runs[0].meta["wall_planes"]
        np.testing.assert_array_equal(again.density, runs[0].density)
        np.testing.assert_array_equal(again.height, runs[0].height)
        assert [(f.start, f.end) for f in again.evidence.faces] == [(f.start, f.end) for f in runs[0].evidence.faces]
