"""The stages that work on a whole floor's points in blocks (to bound their memory) give the results of
one pass over all points, bit for bit."""

from __future__ import annotations

import numpy as np

from frinet_cli.core.transform import ImageTransform
from frinet_cli.pointcloud import normals, raster, walls
from frinet_cli.pointcloud.clean import voxelise
from frinet_cli.pointcloud.walls import WallPlane

RNG = np.random.default_rng(0)
POINTS = RNG.random((20_000, 3)) * [10.0, 8.0, 2.7]


def test_normals_in_small_blocks_are_those_of_one_block(monkeypatch):
    neighbours = normals.nearest_neighbours(POINTS, 12)
    whole = normals.normals_and_curvature(POINTS, neighbours)
    monkeypatch.setattr(normals, "_BLOCK", 777)
    blocked = normals.normals_and_curvature(POINTS, neighbours)
    assert all(np.array_equal(a, b) for a, b in zip(whole, blocked, strict=True))


def test_pixels_and_snapped_walls_in_small_blocks_are_those_of_one_block(monkeypatch):
    transform = ImageTransform.fit((0.0, 0.0), (10.0, 8.0), size=256, yaw=0.3)
    angles = RNG.random(12) * np.pi
    planes = [WallPlane(0, (float(np.cos(a)), float(np.sin(a)), 0.0), -3.0, 100, 2.0, 3.0) for a in angles]
    plane_of = RNG.integers(0, len(planes), len(POINTS))
    pixels = raster.pixel_index(POINTS[:, :2], transform)
    snapped = walls.snap_to_planes(POINTS, plane_of, planes, 0.5)
    monkeypatch.setattr(raster, "_BLOCK", 999)
    monkeypatch.setattr(walls, "_SNAP_BLOCK", 1234)
    assert np.array_equal(raster.pixel_index(POINTS[:, :2], transform), pixels)
    assert np.array_equal(walls.snap_to_planes(POINTS, plane_of, planes, 0.5), snapped)
    assert (pixels >= -1).all() and (pixels < 256 * 256).all()


def test_voxel_centroids_are_the_means_of_their_points():
    cloud = voxelise(POINTS, 0.5, 1.0, POINTS.min(axis=0), POINTS.max(axis=0))
    keys = np.floor((POINTS - POINTS.min(axis=0)) / 0.5).astype(np.int64)
    first = np.all(keys == keys[0], axis=1)
    assert any(np.allclose(centre, POINTS[first].mean(axis=0)) for centre in cloud.fine)
    assert len(cloud.fine) == len(np.unique(keys, axis=0)) and cloud.dropped == 0


def test_regions_grown_in_small_blocks_are_those_of_one_block(monkeypatch):
    from frinet_cli.pointcloud import regions

    # two walls and a floor, so that there are regions to grow
    wall = np.c_[RNG.random(3000) * 5, np.zeros(3000), RNG.random(3000) * 2.5]
    other = np.c_[np.zeros(3000), RNG.random(3000) * 4, RNG.random(3000) * 2.5]
    floor = np.c_[RNG.random(3000) * 5, RNG.random(3000) * 4, np.zeros(3000)]
    cloud = np.concatenate([wall, other, floor]) + RNG.normal(0, 0.002, (9000, 3))
    neighbours = normals.nearest_neighbours(cloud, 12)
    unit, curvature = normals.normals_and_curvature(cloud, neighbours)
    valid = np.ones(len(cloud), dtype=bool)
    whole = regions.grow_regions(unit, curvature, neighbours, valid, 15.0, 0.1, 0.5)
    monkeypatch.setattr(regions, "_BLOCK", 1000)
    assert np.array_equal(regions.grow_regions(unit, curvature, neighbours, valid, 15.0, 0.1, 0.5), whole)
    assert whole.max() >= 2  # the three planes at least
