import numpy as np
import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.openings import OUTSIDE, Opening
from frinet_cli.core.walls import WallConfig, attach_walls, derive_walls, wall_notes

T = 0.15  # the interior wall between the two rooms
LEVELS = StoreyLevels(floor_z=0.0, ceiling_z=2.6)


def _face(start, end, normal, z_max=2.55, z_min=0.05):
    return WallFace(start, end, normal, z_min, z_max, 500)


@pytest.fixture
def rooms():
    """Two rooms side by side along x, 0.15 m apart: [0, 4] and [4.15, 7] by [0, 3]."""
    return [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [0, 3]], id=0, label="living"),
        Room.from_coords([[4 + T, 0], [7, 0], [7, 3], [4 + T, 3]], id=1, label="bedroom"),
    ]


@pytest.fixture
def evidence():
    """Both faces of the interior wall, and the inner face of the exterior walls only."""
    faces = [
        _face((4, 0), (4, 3), (-1, 0)),  # looks into room 0
        _face((4 + T, 0), (4 + T, 3), (1, 0)),  # looks into room 1
        _face((0, 0), (0, 3), (1, 0)),
        _face((7, 0), (7, 3), (-1, 0)),
        _face((0, 0), (4, 0), (0, 1)),
        _face((0, 3), (4, 3), (0, -1)),
        _face((4 + T, 0), (7, 0), (0, 1)),
        _face((4 + T, 3), (7, 3), (0, -1)),
    ]
    empty = np.zeros((4, 4), dtype=bool)
    return SceneEvidence(faces, empty, empty)


def _interior(plan):
    walls = [w for w in plan.walls if not w.exterior]
    assert len(walls) == 1
    return walls[0]


def test_interior_wall_thickness_measured_from_its_two_faces(rooms, evidence):
    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    wall = _interior(plan)
    assert wall.thickness_m == pytest.approx(T, abs=1e-9)
    assert wall.thickness_measured and wall.thickness_source == "faces"
    assert set(wall.rooms) == {0, 1}
    assert wall.start[0] == pytest.approx(4 + T / 2) and wall.end[0] == pytest.approx(4 + T / 2)
    assert wall.height_m == pytest.approx(2.6) and wall.height_measured


def test_exterior_walls_with_one_face_get_the_stated_default(rooms, evidence):
    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    exterior = [w for w in plan.walls if w.exterior]
    assert len(exterior) == 6  # three sides of each room
    for wall in exterior:
        assert wall.thickness_m == WallConfig().exterior_m
        assert not wall.thickness_measured and wall.thickness_source == "default"
        assert OUTSIDE in wall.rooms
    assert any("not measured" in note for note in wall_notes(plan))


def test_exterior_wall_measured_where_its_outer_face_is_scanned(rooms, evidence):
    outer = _face((0, -0.25), (4, -0.25), (0, -1))  # seen from outside, e.g. through the entrance
    evidence.faces.append(outer)
    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    south = [w for w in plan.walls if 0 in w.rooms and w.exterior and abs(w.direction[1]) < 1e-9 and w.start[1] < 0]
    assert len(south) == 1 and south[0].thickness_measured
    assert south[0].thickness_m == pytest.approx(0.25)


def test_without_faces_interior_thickness_comes_from_the_outlines_unmeasured(rooms):
    walls = derive_walls(rooms)
    interior = [w for w in walls if not w.exterior]
    assert len(interior) == 1
    assert interior[0].thickness_m == pytest.approx(T) and interior[0].thickness_source == "rooms"
    assert not interior[0].thickness_measured


def test_walls_close_their_corners(rooms, evidence):
    """The bodies of the walls around a room, and the room, leave no hole at the corners."""
    from shapely import union_all

    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    solid = union_all([w.body for w in plan.walls] + [r.polygon for r in plan.rooms])
    assert len(solid.interiors) == 0
    assert solid.area == pytest.approx((7 + 2 * 0.2) * (3 + 2 * 0.2), abs=1e-6)


def test_opening_is_assigned_to_its_wall(rooms, evidence):
    door = Opening("door", (4 + T / 2, 1.0), (4 + T / 2, 1.9), (-1.0, 0.0), T, 0.0, 2.05, 2, (0, 1))
    window = Opening("window", (1.0, 3.1), (2.2, 3.1), (0.0, -1.0), 0.2, 0.9, 2.1, 1, (0, OUTSIDE))
    plan = attach_walls(Floorplan(rooms, openings=[door, window]), evidence, LEVELS)
    assert _interior(plan).openings == (door,)
    holding = [w for w in plan.walls if window in w.openings]
    assert len(holding) == 1 and holding[0].rooms == (0, OUTSIDE) and holding[0].start[1] > 3


def test_room_heights_from_the_storey_and_a_dropped_ceiling(rooms, evidence):
    evidence.faces[:] = [  # room 1's faces all stop 0.3 m lower: a dropped ceiling
        f if f.start[0] < 4.1 else _face(f.start, f.end, f.normal, z_max=2.25) for f in evidence.faces
    ]
    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    living, bedroom = plan.rooms
    assert living.height_m == pytest.approx(2.6) and living.height_source == "storey"
    # the faces reaching the storey ceiling stop 0.05 under it (the preprocess's band); the dropped
    # ceiling lies outside that band, so its faces run right up to it
    assert bedroom.height_m == pytest.approx(2.25) and bedroom.height_source == "room"
    assert plan.levels == LEVELS


def test_without_any_height_information_heights_are_flagged_defaults(rooms):
    plan = attach_walls(Floorplan(rooms))
    assert all(r.height_m == WallConfig().default_height_m and not r.height_measured for r in plan.rooms)
    assert all(not w.height_measured for w in plan.walls)
    assert any("room heights not measured" in note for note in wall_notes(plan))


def test_levels_from_preprocess_meta():
    meta = {"floor_z": 0.1, "ceiling_z": 2.7, "floor_source": "horizontal surface", "ceiling_source": "percentile"}
    levels = StoreyLevels.from_meta(meta)
    assert levels.height_m == pytest.approx(2.6) and not levels.measured
    assert StoreyLevels.from_meta({}) is None


def test_an_empty_plan_has_no_walls():
    assert attach_walls(Floorplan()).walls == []


def test_a_window_pane_is_not_taken_for_an_exterior_walls_outer_face(rooms, evidence):
    pane = _face((1.0, -0.12), (2.2, -0.12), (0, -1), z_min=0.9, z_max=2.1)  # the glass, mid-wall, 1.2 m high
    evidence.faces.append(pane)
    plan = attach_walls(Floorplan(rooms), evidence, LEVELS)
    south = [w for w in plan.walls if w.exterior and 0 in w.rooms and w.start[1] < 0 and abs(w.direction[1]) < 1e-9]
    assert len(south) == 1 and not south[0].thickness_measured


def test_levels_from_the_points_z_range_give_measured_range_heights(rooms, evidence):
    plan = attach_walls(Floorplan(rooms), evidence, StoreyLevels(0.0, 2.6, measured=False))
    assert [r.height_source for r in plan.rooms] == ["range", "range"]
    assert all(r.height_m == pytest.approx(2.6) and r.height_measured for r in plan.rooms)
