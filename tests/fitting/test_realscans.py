"""Two real laser scans of one room, kept outside the repository: tested when present, never copied in."""

from __future__ import annotations

from pathlib import Path

import pytest

REALSCANS = Path(__file__).resolve().parents[3] / "shared" / "realscans"
SCANS = sorted(REALSCANS.glob("pcl_room_scan*.pcd")) if REALSCANS.is_dir() else []


@pytest.fixture(scope="module")
def predicted(tmp_path_factory):
    """Each scan's predict result, computed once for the tests below."""
    from frinet_cli.inference.pipeline import PredictOptions, predict_file

    folder = tmp_path_factory.mktemp("realscans")
    return {
        scan.name: predict_file(scan, [folder / f"{scan.stem}.geojson"], None, PredictOptions(device="cpu"))
        for scan in SCANS
    }


def _sides(polygon) -> list[float]:
    import numpy as np

    ring = np.asarray(polygon.minimum_rotated_rectangle.exterior.coords)
    return sorted(np.linalg.norm(np.diff(ring[:3], axis=0), axis=1).tolist(), reverse=True)


@pytest.mark.skipif(not SCANS, reason="the real scans are not beside the project")
@pytest.mark.parametrize("scan", SCANS, ids=lambda p: p.name)
def test_each_real_scan_gives_one_room_on_its_walls(scan, predicted):
    result = predicted[scan.name]
    rooms = result.prediction.floorplan.rooms
    assert len(rooms) == 1 and not [w for w in result.warnings if w.startswith("fitting skipped")]
    # scan 2 sees 0.7 m² of floor beyond the room's open side, inside the footprint: the check says so
    assert all(w.startswith("check: ") and "scanned floor" in w for w in result.warnings)
    room = rooms[0]
    assert room.source == "both" and room.support >= 0.3  # three walls seen; the open side is the network's
    assert 18.0 <= room.area_m2 <= 40.0  # the room is about 5 x 4.6 m, open on one side to a larger space


@pytest.mark.skipif(len(SCANS) != 2, reason="the real scans are not beside the project")
def test_both_real_scans_give_the_same_room(predicted):
    """Two positions in one room: the same size of room, to the scan's precision at its open side (where
    the ceiling steps down, seen sparsely from either position). scripts/realscans.py registers the two
    scans and measures their rooms' IoU."""
    first, second = ([r.polygon for r in predicted[scan.name].prediction.floorplan.rooms] for scan in SCANS)
    assert len(first) == len(second) == 1
    assert abs(first[0].area - second[0].area) <= 0.1 * first[0].area
    for a, b in zip(_sides(first[0]), _sides(second[0])):
        assert abs(a - b) <= 0.4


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
