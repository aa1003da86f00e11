"""Opening detection on hand-built walls: a door and a window (known answer), a bookcase in front of a
wall, a scan shadow, a door between two rooms attached to both, an entrance with nothing seen beyond it,
a window beside an unseen patch, behind its own glass plane or behind wall cabinets, and the wall behind
a sofa."""

from __future__ import annotations

import numpy as np
import pytest

from frinet_cli.core import Room
from frinet_cli.core.evidence import WallFace
from frinet_cli.core.openings import OUTSIDE, attach_openings
from frinet_cli.pointcloud.openings import detect_openings

CEILING = 2.6
DENSITY = 500  # points per square metre, about what a 150k-point synthetic flat gives its walls
NOISE = 0.01


class Scene:
    """Points on axis-aligned rectangles: a wall along x at y = 0 seen from y > 0, and what is around it."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.parts: list[np.ndarray] = []

    def rect(self, x: tuple[float, float], y: tuple[float, float], z: tuple[float, float], holes=()) -> None:
        """Uniform points on the axis-aligned rectangle (one of the ranges is a single value), minus the
        (x0, x1, z0, z1) holes."""
        sizes = [abs(b - a) for a, b in (x, y, z)]
        area = np.prod(sorted(sizes)[1:])
        n = self.rng.poisson(DENSITY * area)
        pts = np.column_stack([self.rng.uniform(*r, n) for r in (x, y, z)])
        for x0, x1, z0, z1 in holes:
            pts = pts[~((pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 2] > z0) & (pts[:, 2] < z1))]
        self.parts.append(pts + self.rng.normal(0, NOISE, pts.shape))

    def floor(self, x, y) -> None:
        self.rect(x, y, (0.0, 0.0))

    def points(self) -> np.ndarray:
        return np.vstack(self.parts)


def face(y: float = 0.0, facing: float = 1.0, length: float = 6.0) -> WallFace:
    start, end = ((0.0, y), (length, y)) if facing > 0 else ((length, y), (0.0, y))
    return WallFace(start, end, (0.0, facing), 0.0, CEILING, 1000)


def add_reveals(scene: Scene, x0: float, x1: float, z0: float, z1: float, depth: float) -> None:
    """Jambs, lintel underside and (above the floor) sill top of an opening through a wall of ``depth``."""
    for x in (x0, x1):
        scene.rect((x, x), (-depth, 0.0), (z0, z1))
    scene.rect((x0, x1), (-depth, 0.0), (z1, z1))
    if z0 > 0:
        scene.rect((x0, x1), (-depth, 0.0), (z0, z0))


DOOR = (1.0, 1.9, 0.0, 2.05)
WINDOW = (3.5, 4.7, 0.9, 2.1)
THICKNESS = 0.2


def door_and_window_wall() -> Scene:
    scene = Scene()
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[DOOR, WINDOW])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    scene.floor((DOOR[0], DOOR[1]), (-THICKNESS, 0.0))  # the threshold
    scene.floor((DOOR[0] - 0.5, DOOR[1] + 0.5), (-2.0, -THICKNESS))  # the next room's floor, seen through the door
    add_reveals(scene, *DOOR, THICKNESS)
    add_reveals(scene, *WINDOW, THICKNESS)
    return scene


def test_known_door_and_window():
    openings = detect_openings(door_and_window_wall().points(), [face()], 0.0, CEILING)
    assert sorted(o.kind for o in openings) == ["door", "window"]
    door = next(o for o in openings if o.kind == "door")
    window = next(o for o in openings if o.kind == "window")
    # on the wall's centre line, half the reveal depth behind the face
    np.testing.assert_allclose(door.centre, [1.45, -THICKNESS / 2], atol=0.03)
    np.testing.assert_allclose(window.centre, [4.1, -THICKNESS / 2], atol=0.03)
    assert door.width == pytest.approx(0.9, abs=0.03) and window.width == pytest.approx(1.2, abs=0.03)
    assert door.sill == 0.0 and door.head == pytest.approx(2.05, abs=0.04)
    assert window.sill == pytest.approx(0.9, abs=0.04) and window.head == pytest.approx(2.1, abs=0.04)
    assert door.thickness == pytest.approx(THICKNESS, abs=0.03) and door.faces == 1
    assert door.normal == (0.0, 1.0)


def test_a_bookcase_in_front_of_a_wall_is_not_an_opening():
    scene = Scene(1)
    bookcase = (2.0, 3.0, 0.0, 2.0)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[bookcase])  # the wall behind it is unseen
    scene.floor((0.0, 6.0), (0.4, 3.0))
    scene.rect((2.0, 3.0), (0.35, 0.35), (0.0, 2.0))  # its front, sides and top
    for x in (2.0, 3.0):
        scene.rect((x, x), (0.0, 0.35), (0.0, 2.0))
    scene.rect((2.0, 3.0), (0.0, 0.35), (2.0, 2.0))
    assert detect_openings(scene.points(), [face()], 0.0, CEILING) == []


def test_a_scan_shadow_is_not_an_opening():
    """A window-shaped patch of wall the scanner missed behind a tall lamp or a hanging cabinet: framed on
    the plane like a window, but no reveal, nothing seen through it, and an occluder in front."""
    scene = Scene(2)
    shadow = (2.0, 3.0, 0.9, 2.0)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[shadow])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    scene.rect((2.2, 2.8), (1.0, 1.0), (1.0, 1.9))  # the occluder's faces, a metre into the room
    scene.rect((2.2, 2.8), (1.3, 1.3), (1.0, 1.9))
    assert detect_openings(scene.points(), [face()], 0.0, CEILING) == []


def test_a_shadow_on_one_face_of_a_wall_scanned_from_both_sides_is_not_an_opening():
    """The other room saw the same stretch of wall: the faces disagree, so there is no opening."""
    scene = Scene(3)
    shadow = (2.0, 3.0, 0.0, 2.0)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[shadow])
    scene.rect((0.0, 6.0), (-0.12, -0.12), (0.0, CEILING))  # the other face, whole
    scene.floor((0.0, 6.0), (0.0, 3.0))
    scene.floor((0.0, 6.0), (-3.0, -0.12))
    faces = [face(), face(-0.12, -1.0)]
    assert detect_openings(scene.points(), faces, 0.0, CEILING) == []


def test_a_door_between_two_rooms_is_one_opening_attached_to_both():
    scene = Scene(4)
    thickness = 0.12
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[DOOR])
    scene.rect((0.0, 6.0), (-thickness, -thickness), (0.0, CEILING), holes=[DOOR])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    scene.floor((0.0, 6.0), (-3.0, -thickness))
    scene.floor((DOOR[0], DOOR[1]), (-thickness, 0.0))
    add_reveals(scene, *DOOR, thickness)
    openings = detect_openings(scene.points(), [face(), face(-thickness, -1.0)], 0.0, CEILING)
    assert len(openings) == 1
    door = openings[0]
    assert door.kind == "door" and door.faces == 2
    assert door.thickness == pytest.approx(thickness, abs=0.02)
    np.testing.assert_allclose(door.centre, [1.45, -thickness / 2], atol=0.03)
    kitchen = Room.from_coords([(0, 0), (6, 0), (6, 3), (0, 3)], id=4, label="kitchen")
    hall = Room.from_coords([(0, -3), (6, -3), (6, -thickness), (0, -thickness)], id=7, label="corridor")
    (attached,) = attach_openings(openings, [kitchen, hall])
    assert attached.rooms == (4, 7)  # the room its normal looks into first


def test_a_window_attaches_to_its_room_and_the_outside():
    openings = detect_openings(door_and_window_wall().points(), [face()], 0.0, CEILING)
    room = Room.from_coords([(0, 0), (6, 0), (6, 3), (0, 3)], id=2)
    attached = {o.kind: o.rooms for o in attach_openings(openings, [room])}
    assert attached == {"door": (2, OUTSIDE), "window": (2, OUTSIDE)}
    assert attach_openings(openings, []) == []  # nothing in the plan to hold them


def test_a_door_with_nothing_seen_beyond_it_is_a_door():
    """An entrance: the scan saw its reveals but nothing outside, no floor beyond. It is still a door
    (a window has a sill), of the door's width."""
    scene = Scene(5)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[DOOR])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    add_reveals(scene, *DOOR, THICKNESS)
    (door,) = detect_openings(scene.points(), [face()], 0.0, CEILING)
    assert door.kind == "door" and door.sill == 0.0
    assert door.width == pytest.approx(0.9, abs=0.03)
    np.testing.assert_allclose(door.centre, [1.45, -THICKNESS / 2], atol=0.03)


def test_a_window_beside_an_unseen_patch_of_wall_keeps_its_own_edges():
    """A patch of wall the scan missed touches the window's side: the gap they make together is not a
    rectangle, the window in it is."""
    scene = Scene(6)
    patch = (WINDOW[1], WINDOW[1] + 0.6, 1.3, 1.7)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[WINDOW, patch])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    add_reveals(scene, *WINDOW, THICKNESS)
    (window,) = detect_openings(scene.points(), [face()], 0.0, CEILING)
    assert window.kind == "window"
    assert window.width == pytest.approx(1.2, abs=0.03)
    np.testing.assert_allclose(window.centre, [4.1, -THICKNESS / 2], atol=0.03)


def test_a_window_whose_glass_is_a_plane_is_measured_on_the_wall_face():
    """The glass halfway through the wall, dense enough to be a plane of its own, with a gap where it
    was not caught: that gap is the pane's, and the window keeps the face's width."""
    scene = Scene(8)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[WINDOW])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    add_reveals(scene, *WINDOW, THICKNESS)
    glass_y = -THICKNESS / 2
    scene.rect((WINDOW[0], WINDOW[1]), (glass_y, glass_y), (WINDOW[2], WINDOW[3]), holes=[(WINDOW[0], 4.2, 1.0, 2.0)])
    glass = WallFace((WINDOW[0], glass_y), (WINDOW[1], glass_y), (0.0, 1.0), WINDOW[2], WINDOW[3], 300)
    openings = detect_openings(scene.points(), [face(), glass], 0.0, CEILING)
    assert [o.kind for o in openings] == ["window"]
    assert openings[0].width == pytest.approx(1.2, abs=0.03)
    np.testing.assert_allclose(openings[0].centre[0], 4.1, atol=0.03)


def test_a_low_gap_above_the_floor_is_not_a_window():
    """The wall behind a sofa's back, unseen below its top and framed by wall: it ends under head height,
    so it is no window, whatever stands behind it."""
    scene = Scene(8)
    behind_sofa = (2.0, 4.0, 0.3, 0.9)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[behind_sofa])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    add_reveals(scene, *behind_sofa, THICKNESS)
    assert detect_openings(scene.points(), [face()], 0.0, CEILING) == []


def test_a_window_behind_wall_cabinets_is_a_window_of_its_width():
    """Kitchen wall cabinets hang in front of the window's upper part: the lintel is hidden, not missing,
    so the window shows between the worktop's wall and the cabinets, at its full width."""
    scene = Scene(9)
    cabinets = (3.0, 5.2, 1.5, 2.3)
    scene.rect((0.0, 6.0), (0.0, 0.0), (0.0, CEILING), holes=[WINDOW, cabinets])
    scene.floor((0.0, 6.0), (0.0, 3.0))
    add_reveals(scene, *WINDOW, THICKNESS)
    scene.rect(cabinets[:2], (0.35, 0.35), cabinets[2:])  # their fronts and undersides, clear of the wall
    scene.rect(cabinets[:2], (0.08, 0.35), (cabinets[2], cabinets[2]))
    (window,) = detect_openings(scene.points(), [face()], 0.0, CEILING)
    assert window.kind == "window"
    assert window.width == pytest.approx(1.2, abs=0.03)
    assert window.sill == pytest.approx(0.9, abs=0.04) and window.head >= cabinets[2] - 0.05
