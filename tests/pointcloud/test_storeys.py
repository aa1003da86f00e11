"""Known-answer tests of storey finding on clouds made here: slabs, walls, stairs, halls, shelves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frinet_cli.errors import InputError
from frinet_cli.pointcloud.storeys import StoreyConfig, find_storeys, storey_points

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "scan.ply"
DENSITY = 150.0  # points per square metre


class Cloud:
    """Points on horizontal and vertical rectangles, with 1.5 cm noise."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.parts: list[np.ndarray] = []

    def horizontal(self, x0, y0, x1, y1, z, holes=()):
        n = self.rng.poisson(DENSITY * (x1 - x0) * (y1 - y0))
        xy = self.rng.random((n, 2)) * [x1 - x0, y1 - y0] + [x0, y0]
        for hx0, hy0, hx1, hy1 in holes:
            xy = xy[~((xy[:, 0] > hx0) & (xy[:, 0] < hx1) & (xy[:, 1] > hy0) & (xy[:, 1] < hy1))]
        self.parts.append(np.column_stack([xy, np.full(len(xy), z)]))

    def wall(self, ax, ay, bx, by, z0, z1):
        length = np.hypot(bx - ax, by - ay)
        n = self.rng.poisson(DENSITY * length * (z1 - z0))
        t, z = self.rng.random(n), self.rng.uniform(z0, z1, n)
        self.parts.append(np.column_stack([ax + t * (bx - ax), ay + t * (by - ay), z]))

    def room_walls(self, x0, y0, x1, y1, z0, z1):
        for a, b in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))):
            self.wall(*a, *b, z0, z1)

    def storey(self, x0, y0, x1, y1, floor, ceiling, floor_holes=(), ceiling_holes=()):
        self.horizontal(x0, y0, x1, y1, floor, floor_holes)
        self.horizontal(x0, y0, x1, y1, ceiling, ceiling_holes)
        self.room_walls(x0, y0, x1, y1, floor, ceiling)
        mid = (x0 + x1) / 2
        self.wall(mid, y0, mid, y1 - 1.2, floor, ceiling)  # a partition

    def stairs(self, x0, y0, width, run, z0, z1, steps):
        rise = (z1 - z0) / steps
        for i in range(1, steps):
            self.horizontal(x0 + i * run, y0, x0 + (i + 1) * run, y0 + width, z0 + i * rise)
            self.wall(x0 + i * run, y0, x0 + i * run, y0 + width, z0 + (i - 1) * rise, z0 + i * rise)

    def points(self) -> np.ndarray:
        xyz = np.vstack(self.parts)
        return xyz + self.rng.normal(0, 0.015, xyz.shape)


def _assert_storeys(report, expected):
    assert len(report.storeys) == len(expected), report
    for storey, (floor, ceiling) in zip(report.storeys, expected):
        assert abs(storey.floor_z - floor) < 0.05, storey
        assert abs(storey.ceiling_z - ceiling) < 0.05, storey


def test_two_storeys_with_a_stairwell_and_a_double_height_hall():
    cloud = Cloud(1)
    hall = (8.0, 0.0, 14.0, 5.0)  # 6 x 5 m, floor at 0, ceiling two storeys up
    stair = (1.0, 6.0, 5.0, 7.2)  # the opening in the first floor's slab
    cloud.storey(0, 0, 14, 10, 0.0, 2.7, ceiling_holes=[hall, stair])
    cloud.storey(0, 0, 14, 10, 3.0, 5.8, floor_holes=[hall, stair])
    cloud.horizontal(8.0, 3.5, 14.0, 5.0, 3.0)  # a gallery over part of the hall, on the upper floor
    cloud.room_walls(*hall, 2.7, 5.8)
    cloud.stairs(1.0, 6.0, 1.2, 0.25, 0.0, 3.0, 16)
    report = find_storeys(cloud.points())
    _assert_storeys(report, [(0.0, 2.7), (3.0, 5.8)])
    assert not report.split_levels


def test_split_level_is_reported():
    cloud = Cloud(2)
    cloud.storey(0, 0, 8, 10, 0.0, 2.6)
    cloud.storey(8, 0, 16, 10, 1.1, 3.7)
    cloud.stairs(7.0, 4.0, 1.0, 0.25, 0.0, 1.1, 6)
    report = find_storeys(cloud.points())
    assert len(report.storeys) == 1
    assert len(report.split_levels) == 1
    floors = sorted(report.split_levels[0].floors_z)
    assert abs(floors[0] - 0.0) < 0.05 and abs(floors[1] - 1.1) < 0.05
    assert any("split level" in w for w in report.warnings)
    storey = report.storeys[0]
    assert abs(storey.floor_z) < 0.05 and storey.top_z > 3.7  # one storey spanning both halves


def test_high_shelves_are_not_a_storey():
    cloud = Cloud(3)
    cloud.storey(0, 0, 10, 8, 0.0, 3.0)
    for i in range(5):  # shelves along two walls, tops at 2.1 m, and tables
        y = 0.5 + 1.5 * i
        cloud.horizontal(0.1, y, 0.6, y + 1.2, 2.1)
        cloud.horizontal(9.4, y, 9.9, y + 1.2, 2.1)
        cloud.horizontal(0.1, y, 0.6, y + 1.2, 1.2)
    cloud.horizontal(3.0, 3.0, 5.0, 4.0, 0.75)
    report = find_storeys(cloud.points())
    _assert_storeys(report, [(0.0, 3.0)])


def test_a_single_wall_has_no_storey():
    cloud = Cloud(4)
    cloud.wall(0, 0, 12, 0, 0.0, 3.0)
    with pytest.raises(InputError, match="no storey found"):
        find_storeys(cloud.points())


def test_ground_under_open_sky_has_no_storey():
    cloud = Cloud(5)
    cloud.horizontal(0, 0, 30, 30, 0.0)
    with pytest.raises(InputError, match="no storey found"):
        find_storeys(cloud.points())


def test_the_example_flat_is_one_storey():
    from frinet_cli.pointcloud.io import read_points

    points, _ = read_points(EXAMPLE, with_colors=False)
    report = find_storeys(points)
    assert len(report.storeys) == 1
    storey = report.storeys[0]
    assert 2.2 < storey.height < 3.5
    assert storey_points(points, storey).mean() > 0.95


def test_normals_given_find_the_same_storeys():
    cloud = Cloud(6)
    cloud.storey(0, 0, 10, 8, 0.0, 2.8)
    cloud.storey(0, 0, 10, 8, 3.1, 6.0)
    points = cloud.points()
    normals = np.zeros_like(points)
    flat = np.concatenate([np.full(len(p), abs(p[:, 2].std()) < 0.05) for p in cloud.parts])
    normals[flat] = [0, 0, 1]
    normals[~flat] = [1, 0, 0]
    report = find_storeys(points, normals)
    _assert_storeys(report, [(0.0, 2.8), (3.1, 6.0)])


def test_storey_points_crop_each_storey_without_the_next_slab():
    cloud = Cloud(7)
    cloud.storey(0, 0, 10, 8, 0.0, 2.7)
    cloud.storey(0, 0, 10, 8, 2.95, 5.6)
    points = cloud.points()
    report = find_storeys(points)
    lower, upper = (storey_points(points, s) for s in report.storeys)
    assert not np.any(lower & upper)
    assert points[lower, 2].max() < 2.9 and points[upper, 2].min() > 2.75
    assert report.storeys[0].point_count == int(lower.sum())


def test_missing_ceiling_falls_back_to_the_next_floor():
    cloud = Cloud(8)
    cloud.horizontal(0, 0, 10, 8, 0.0)
    cloud.room_walls(0, 0, 10, 8, 0.0, 2.7)
    cloud.storey(0, 0, 10, 8, 3.0, 5.7)
    report = find_storeys(cloud.points())
    assert len(report.storeys) == 2
    assert report.storeys[0].ceiling_source == "next floor"
    assert abs(report.storeys[1].floor_z - 3.0) < 0.05


def test_config_is_validated():
    with pytest.raises(InputError):
        StoreyConfig(min_storey_height=3.0, max_storey_height=2.0)


def test_non_finite_rows_are_ignored():
    cloud = Cloud(9)
    cloud.storey(0, 0, 10, 8, 0.0, 2.7)
    points = cloud.points()
    points[::50] = np.nan
    points[1::97, 2] = np.inf
    report = find_storeys(points)
    _assert_storeys(report, [(0.0, 2.7)])
    assert report.storeys[0].point_count <= np.isfinite(points).all(axis=1).sum()


def test_a_small_bitmap_budget_gives_the_same_report():
    cloud = Cloud(10)
    cloud.storey(0, 0, 10, 8, 0.0, 2.7)
    cloud.storey(0, 0, 10, 8, 3.0, 5.8)
    points = cloud.points()
    assert find_storeys(points, config=StoreyConfig(bitmap_bytes=1)) == find_storeys(points)


def test_a_storey_as_json():
    import json

    cloud = Cloud(11)
    cloud.storey(0, 0, 10, 8, 0.0, 2.7)
    storey = find_storeys(cloud.points()).storeys[0]
    doc = json.loads(json.dumps(storey.as_dict()))
    assert doc["index"] == 0 and abs(doc["height_m"] - 2.7) < 0.05 and doc["ceiling_source"] == "ceiling"


def test_a_ceiling_without_a_floor_is_a_storey_down_to_its_walls():
    cloud = Cloud(12)  # a phone held high: ceiling and walls, no floor
    cloud.horizontal(0, 0, 9, 7, 2.6)
    cloud.room_walls(0, 0, 9, 7, 0.0, 2.6)
    report = find_storeys(cloud.points())
    assert len(report.storeys) == 1
    storey = report.storeys[0]
    assert storey.floor_source == "bottom of walls" and abs(storey.floor_z) < 0.1
    assert abs(storey.ceiling_z - 2.6) < 0.05 and any("no floor seen" in w for w in report.warnings)


REAL = Path(__file__).resolve().parents[3] / "shared" / "realscans"  # beside the checkout, when there


@pytest.mark.skipif(not REAL.is_dir(), reason="the real scans are not on this machine")
@pytest.mark.parametrize("name", ["pcl_room_scan1.pcd", "pcl_room_scan2.pcd", "ipad_room_430.ply"])
def test_real_single_room_scans_are_one_storey(name):
    from frinet_cli.pointcloud.io import read_points

    points, _ = read_points(REAL / name, with_colors=False)
    points = points.astype(np.float64)
    if name.startswith("ipad"):
        points *= [1, -1, -1]  # its z points down: turned about x, so the dense floor is at the bottom
    storeys = find_storeys(points).storeys
    assert len(storeys) == 1
    assert 2.2 < storeys[0].height < 3.5 and storeys[0].floor_source == "floor"
