"""Scans agree with their ground truth: walls where the GT edges are, gaps where the doors are."""

import numpy as np
import pytest

from frinet_cli.errors import ConfigError
from frinet_cli.pointcloud.io import read_points
from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.ground_truth import ground_truth
from frinet_cli.synth.layout import generate_layout
from frinet_cli.synth.ply import write_ply
from frinet_cli.synth.scan import ScanConfig, synthesize_scan

SEEDS = range(10)


def _scene(seed, **overrides):
    layout = generate_layout(seed)
    config = ScanConfig(**({"points": 100_000} | overrides))
    scan = synthesize_scan(layout, config, np.random.default_rng(seed))
    return layout, scan, ground_truth(seed, seed, layout, scan)


def _edges(polygon):
    polygon = np.asarray(polygon)
    return zip(polygon, np.roll(polygon, -1, axis=0))


def _near_edge(points_xy, a, b, across):
    length = float(np.linalg.norm(b - a))
    u = (b - a) / length
    n = np.array([-u[1], u[0]])
    rel = points_xy - a
    along = rel @ u
    return (np.abs(rel @ n) <= across) & (along >= 0) & (along <= length), length


@pytest.mark.parametrize("seed", SEEDS)
def test_every_gt_edge_has_wall_points_within_the_wall_thickness(seed):
    _, scan, gt = _scene(seed, holes=(0, 0))
    wall = scan.points[scan.kind == sf.WALL, :2]
    for room in gt["rooms"]:
        for a, b in _edges(room["polygon"]):
            near, length = _near_edge(wall, a, b, across=0.1)  # the thinnest wall is 10 cm
            if length >= 0.3:
                assert near.sum() >= 10 * length, (seed, room["label"], length)
            else:  # a jog where walls of two thicknesses meet: its neighbours' faces are right there
                ab = b - a
                t = np.clip((wall - a) @ ab / max(ab @ ab, 1e-12), 0, 1)
                assert np.min(np.linalg.norm(wall - (a + t[:, None] * ab), axis=1)) < 0.1


@pytest.mark.parametrize("seed", SEEDS)
def test_long_walls_keep_points_with_holes_and_missing_parts(seed):
    _, scan, gt = _scene(seed, missing_wall_probability=1.0)
    wall = scan.points[scan.kind == sf.WALL, :2]
    for room in gt["rooms"]:
        for a, b in _edges(room["polygon"]):
            near, length = _near_edge(wall, a, b, across=0.1)
            if length >= 2.0:
                assert near.sum() > 0, (seed, room["label"], length)


@pytest.mark.parametrize("seed", SEEDS)
def test_door_openings_are_gaps_in_the_wall_points(seed):
    layout, scan, gt = _scene(seed, noise=(0.02, 0.02), outlier_fraction=(0.0, 0.0), window_spill_probability=0.0)
    floor_z = scan.translation[2]
    solid = scan.points[scan.kind != sf.OUTLIER]
    assert len(gt["doors"]) == len(layout.doors) > 0
    for door, segment in zip(layout.doors, gt["doors"]):
        a, b = np.asarray(segment)
        z = solid[:, 2] - floor_z
        margin = 0.1  # 5 sigma of the noise, away from the jambs, threshold and lintel
        near, width = _near_edge(solid[:, :2], a + (b - a) / np.linalg.norm(b - a) * margin, b, door.thickness / 2)
        along = (solid[:, :2] - a) @ ((b - a) / np.linalg.norm(b - a))
        inside = near & (along <= width - margin) & (z > margin) & (z < door.top - margin)
        assert inside.sum() <= 2, (seed, door.rooms, inside.sum())
        # while the wall beside the door is solid
        beside = _near_edge(solid[:, :2], b, b + (b - a) / np.linalg.norm(b - a) * 0.3, door.thickness / 2 + 0.05)[0]
        assert (beside & (z > margin) & (z < door.top - margin)).sum() > 0 or door.rooms[1] == -1


def test_scan_size_types_and_frames():
    layout, scan, gt = _scene(3, points=50_000, rotate_probability=1.0, translate_probability=1.0)
    assert scan.points.shape == (50_000, 3) and scan.colors.shape == (50_000, 3) and scan.colors.dtype == np.uint8
    assert gt["tags"]["rotated"] and abs(scan.translation[:2]).max() > 0
    # the GT (scan frame) sits inside the scanned walls
    lo, hi = scan.points[:, :2].min(axis=0), scan.points[:, :2].max(axis=0)
    for room in gt["rooms"]:
        p = np.asarray(room["polygon"])
        assert (p >= lo).all() and (p <= hi).all()
    floor = scan.points[scan.kind == sf.FLOOR, 2]
    assert abs(np.median(floor) - scan.translation[2]) < 0.01


def test_scans_are_reproducible_and_mm_is_a_unit_change():
    layout = generate_layout(8)
    a = synthesize_scan(layout, ScanConfig(points=20_000), np.random.default_rng(1))
    b = synthesize_scan(layout, ScanConfig(points=20_000, units="mm"), np.random.default_rng(1))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_allclose(b.file_points() / 1000.0, a.points, atol=1e-3)
    assert b.file_points().dtype == np.float32


def test_ply_round_trip(tmp_path):
    _, scan, _ = _scene(2, points=5_000, units="mm")
    path = write_ply(tmp_path / "scan.ply", scan.file_points(), scan.colors)
    points, colors = read_points(path)
    np.testing.assert_array_equal(points, scan.file_points().astype(np.float64))
    np.testing.assert_allclose(colors, scan.colors / 255.0, atol=1e-6)
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")


def test_bad_scan_options():
    layout = generate_layout(0)
    with pytest.raises(ConfigError):
        synthesize_scan(layout, ScanConfig(units="ft"))
    with pytest.raises(ConfigError):
        synthesize_scan(layout, ScanConfig(clutter="chaos"))
