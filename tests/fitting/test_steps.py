"""Room edges moved onto their own faces, with the steps the faces show."""

import numpy as np
import pytest
from shapely import Polygon

from frinet_cli.core.evidence import WallFace
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.steps import on_their_faces

_OTHER_SIDES = [
    WallFace((6.0, 0.0), (6.0, 4.0), (-1.0, 0.0)),
    WallFace((6.0, 4.0), (0.0, 4.0), (0.0, -1.0)),
    WallFace((0.0, 4.0), (0.0, 0.0), (1.0, 0.0)),
]
# the merged line of the two south faces lies between them
_ROOM = Polygon([(0.0, 0.012), (6.0, 0.012), (6.0, 4.0), (0.0, 4.0)])
_STEPPED_SOUTH = [WallFace((0.0, 0.0), (2.9, 0.0), (0.0, 1.0)), WallFace((3.1, 0.025), (6.0, 0.025), (0.0, 1.0))]
# behind the south wall (15 cm thick at x < 3, 12.5 beyond), a 10 cm wall joins it at x = 3
_JOINING_WALL = [WallFace((2.95, -0.15), (2.95, -3.0), (-1.0, 0.0)), WallFace((3.05, -0.125), (3.05, -3.0), (1.0, 0.0))]


def _corners(polygon: Polygon) -> list[tuple[float, float]]:
    return sorted((round(x, 6), round(y, 6)) for x, y in polygon.exterior.coords[:-1])


def test_a_side_whose_faces_step_where_a_wall_joins_behind_gets_the_step_there():
    stepped = on_their_faces(_ROOM, _STEPPED_SOUTH + _JOINING_WALL + _OTHER_SIDES, FitConfig())
    assert _corners(stepped) == [(0.0, 0.0), (0.0, 4.0), (3.0, 0.0), (3.0, 0.025), (6.0, 0.025), (6.0, 4.0)]


def test_faces_that_step_with_no_wall_joining_behind_give_one_level_between_them():
    # a wall's thickness changes where another wall meets it; without one it is a radiator or scan drift
    level = on_their_faces(_ROOM, _STEPPED_SOUTH + _OTHER_SIDES, FitConfig())
    assert _corners(level) == [(0.0, 0.0125), (0.0, 4.0), (6.0, 0.0125), (6.0, 4.0)]


def test_a_wall_joining_at_the_edge_end_makes_no_step_beside_the_corner():
    # the room's east wall runs on past its corner: its faces behind the south side are no junction
    corner = [WallFace((5.95, -0.15), (5.95, -3.0), (-1.0, 0.0)), WallFace((6.05, -0.15), (6.05, -3.0), (1.0, 0.0))]
    faces = [WallFace((0.0, 0.0), (5.9, 0.0), (0.0, 1.0)), WallFace((5.9, 0.025), (6.0, 0.025), (0.0, 1.0))]
    kept = on_their_faces(_ROOM, faces + corner + _OTHER_SIDES, FitConfig())
    assert _corners(kept) == [(0.0, 0.0), (0.0, 4.0), (6.0, 0.0), (6.0, 4.0)]


def test_one_face_along_a_side_moves_it_onto_the_face_and_its_corners_follow():
    faces = [WallFace((0.0, 0.02), (6.0, 0.02), (0.0, 1.0))]
    moved = on_their_faces(_ROOM, faces + _OTHER_SIDES, FitConfig())
    assert _corners(moved) == [(0.0, 0.02), (0.0, 4.0), (6.0, 0.02), (6.0, 4.0)]


@pytest.mark.parametrize(
    "faces",
    [
        # side by side over the same stretch, a step apart: which one bounds the room is not clear
        [WallFace((0.0, 0.0), (6.0, 0.0), (0.0, 1.0)), WallFace((1.0, 0.03), (5.0, 0.03), (0.0, 1.0))],
        # a face looking the other way (the wall's far side) or too far off, or too short, is not this edge's
        [WallFace((0.0, -0.1), (6.0, -0.1), (0.0, -1.0))],
        [WallFace((0.0, 0.2), (6.0, 0.2), (0.0, 1.0))],
        [WallFace((2.0, 0.0), (2.1, 0.0), (0.0, 1.0))],
        # less than half the edge on faces
        [WallFace((0.0, 0.0), (2.0, 0.0), (0.0, 1.0))],
    ],
)
def test_an_edge_without_clear_faces_of_its_own_stays_put(faces):
    kept = on_their_faces(_ROOM, faces + _OTHER_SIDES, FitConfig())
    assert _corners(kept) == _corners(_ROOM)


def test_steps_off_gives_the_outline_unchanged():
    assert on_their_faces(_ROOM, _STEPPED_SOUTH + _JOINING_WALL, FitConfig(step_max_m=0.0)) is _ROOM


def test_a_turned_room_is_stepped_the_same_way():
    turn = np.radians(33.0)
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])

    def turned(p):
        return tuple(float(v) for v in rotation @ np.asarray(p, dtype=float))

    faces = [
        WallFace(turned(f.start), turned(f.end), turned(f.normal))
        for f in _STEPPED_SOUTH + _JOINING_WALL + _OTHER_SIDES
    ]
    room = Polygon([turned(p) for p in _ROOM.exterior.coords[:-1]])
    stepped = on_their_faces(room, faces, FitConfig())
    back = Polygon([rotation.T @ np.asarray(p) for p in stepped.exterior.coords[:-1]])
    assert _corners(back) == [(0.0, 0.0), (0.0, 4.0), (3.0, 0.0), (3.0, 0.025), (6.0, 0.025), (6.0, 4.0)]
