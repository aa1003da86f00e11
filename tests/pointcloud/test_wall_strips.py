"""Walls with no face of their own, found in the floor and the ceiling they hide."""

import numpy as np
import pytest

from frinet_cli.pointcloud.wall_strips import hidden_wall_faces

WALL = (4.0, 4.12)  # x of the hidden wall's two faces between rooms A (x < 4) and B (x > 4.12)
HEIGHTS = (0.0, 2.6)


def _surface(rng, boxes, per_m2: float) -> np.ndarray:
    """Points scattered uniformly over the union of (x0, y0, x1, y1) boxes."""
    parts = []
    for x0, y0, x1, y1 in boxes:
        n = int(per_m2 * (x1 - x0) * (y1 - y0))
        parts.append(np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)]))
    return np.concatenate(parts)


def _rooms(floor_boxes=None, ceiling_boxes=None, per_m2=400.0, seed=0, turn_deg=0.0):
    """Floor and ceiling points of rooms A and B, the normal angles of their walls (the directions
    searched), and the turn applied to all of it."""
    rng = np.random.default_rng(seed)
    rooms = [(0.0, 0.0, WALL[0], 5.0), (WALL[1], 0.0, 8.12, 5.0)]
    floor = _surface(rng, floor_boxes or rooms, per_m2)
    ceiling = _surface(rng, ceiling_boxes or rooms, per_m2)
    t = np.radians(turn_deg)
    rotation = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return floor @ rotation.T, ceiling @ rotation.T, [t, t + np.pi / 2], rotation


def _in_room_frame(faces, rotation):
    """(x of the face, y0, y1, normal x) of each face, turned back."""
    out = []
    for f in faces:
        a, b = rotation.T @ np.asarray(f.start), rotation.T @ np.asarray(f.end)
        out.append((float((a[0] + b[0]) / 2), min(a[1], b[1]), max(a[1], b[1]), float((rotation.T @ f.normal)[0])))
    return sorted(out)


@pytest.mark.parametrize("turn_deg", [0.0, 30.0])
def test_a_wall_missing_from_both_faces_gives_its_two_faces_at_the_strip_edges(turn_deg):
    floor, ceiling, faces, rotation = _rooms(turn_deg=turn_deg)
    found = hidden_wall_faces(floor, ceiling, faces, HEIGHTS)
    assert len(found) == 2
    (xa, a0, a1, na), (xb, b0, b1, nb) = _in_room_frame(found, rotation)
    assert xa == pytest.approx(WALL[0], abs=0.015) and xb == pytest.approx(WALL[1], abs=0.015)
    assert na == pytest.approx(-1.0, abs=1e-6) and nb == pytest.approx(1.0, abs=1e-6)  # each looks into its room
    assert a0 < 0.5 and a1 > 4.5 and b0 < 0.5 and b1 > 4.5
    assert all(f.points == 0 and (f.z_min, f.z_max) == HEIGHTS for f in found)


def test_the_ceiling_carries_the_strip_over_a_door():
    """A 0.9 m door near the wall's end: its floor is seen, but its lintel hides the ceiling."""
    rooms = [(0.0, 0.0, WALL[0], 5.0), (WALL[1], 0.0, 8.12, 5.0)]
    door = (WALL[0], 4.0, WALL[1], 4.9)
    floor, ceiling, faces, rotation = _rooms(floor_boxes=rooms + [door])
    found = _in_room_frame(hidden_wall_faces(floor, ceiling, faces, HEIGHTS), rotation)
    assert len(found) == 2
    assert all(y1 >= 4.9 - 0.05 for _, _, y1, _ in found)


def test_floor_hidden_under_furniture_is_no_wall():
    """A 10 cm strip with no floor points, such as the gap under a row of cupboards, with the ceiling
    seen over it."""
    whole = [(0.0, 0.0, 8.12, 5.0)]
    floor_boxes = [(0.0, 0.0, 4.0, 5.0), (4.1, 0.0, 8.12, 5.0)]
    floor, ceiling, faces, _ = _rooms(floor_boxes=floor_boxes, ceiling_boxes=whole)
    assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == []


def test_a_band_of_ceiling_hidden_over_unseen_floor_is_no_wall():
    """A beam or a light rail hides a straight band of the ceiling; near a single laser station the floor
    itself is not seen, so nothing says a wall stands there."""
    whole = [(0.0, 0.0, 8.12, 5.0)]
    ceiling_boxes = [(0.0, 0.0, WALL[0], 5.0), (WALL[1], 0.0, 8.12, 5.0)]
    floor_far = [(7.0, 0.0, 8.12, 5.0)]  # the floor seen only far from the band
    floor, ceiling, faces, _ = _rooms(floor_boxes=floor_far, ceiling_boxes=ceiling_boxes)
    assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == []
    floor, ceiling, faces, _ = _rooms(floor_boxes=whole, ceiling_boxes=ceiling_boxes)
    assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == []  # the floor seen under it: no wall either


@pytest.mark.parametrize("per_m2", [15.0, 40.0, 100.0])
def test_sparse_surfaces_show_no_strip_by_chance(per_m2):
    whole = [(0.0, 0.0, 8.12, 5.0)]
    for seed in range(10):
        floor, ceiling, faces, _ = _rooms(floor_boxes=whole, ceiling_boxes=whole, per_m2=per_m2, seed=seed)
        assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == []


def test_a_strip_shorter_than_the_least_length_is_left_out():
    rooms = [(0.0, 0.0, WALL[0], 5.0), (WALL[1], 0.0, 8.12, 5.0)]
    stub_closed = [(WALL[0], 0.7, WALL[1], 5.0)]  # the wall is only 0.7 m long: the rest is seen floor
    floor, ceiling, faces, _ = _rooms(floor_boxes=rooms + stub_closed, ceiling_boxes=rooms + stub_closed)
    assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == []


def test_no_directions_or_too_few_points_find_nothing():
    floor, ceiling, faces, _ = _rooms()
    assert hidden_wall_faces(floor, ceiling, [], HEIGHTS) == []
    assert hidden_wall_faces(floor[:40], ceiling[:40], faces, HEIGHTS) == []


@pytest.mark.parametrize("turn_deg", [0.0, 30.0])
def test_profiles_searched_a_band_of_windows_at_a_time_find_the_same_faces(monkeypatch, turn_deg):
    """No scan is too large to search: the profiles of a whole floor are built a few windows at a time,
    with the faces of one pass over them all."""
    from frinet_cli.pointcloud import wall_strips

    floor, ceiling, faces, _ = _rooms(turn_deg=turn_deg)
    whole = hidden_wall_faces(floor, ceiling, faces, HEIGHTS)
    monkeypatch.setattr(wall_strips, "_CELLS_PER_PASS", 2000)  # about two windows' profiles per pass
    assert hidden_wall_faces(floor, ceiling, faces, HEIGHTS) == whole and len(whole) == 2
