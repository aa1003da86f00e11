"""The open-plan rule: two chosen rooms with no full-height wall (nor a door) along most of the boundary
between them are one room; a wall, a wall with a door in it, or a hidden wall keeps them apart."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely import Polygon, box

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.openings import Opening
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import ConfigError
from frinet_cli.fitting import FitConfig, fit_floorplan
from frinet_cli.fitting.open_plan import merged_outline, open_groups

WALL = 0.12  # metres between the two faces of an interior wall
HEIGHT = 2.5  # floor to ceiling
FLAT = (0.0, 0.0, 8.0, 3.0)
TRANSFORM = ImageTransform.fit((-0.5, -0.5), (8.5, 3.5), size=128)
KITCHEN, LIVING = box(0.2, 0.2, 3.0, 2.8), box(3.0 + WALL, 0.2, 7.8, 2.8)  # the network's cut at x = 3


def faces_of(rect, skip: tuple[str, ...] = ()) -> list[WallFace]:
    """The four inner faces of a rectangular room, floor to ceiling, normals pointing into it."""
    x0, y0, x1, y1 = rect
    sides = {"bottom": ((x0, y0), (x1, y0), (0.0, 1.0)), "top": ((x1, y1), (x0, y1), (0.0, -1.0)),
             "left": ((x0, y1), (x0, y0), (1.0, 0.0)), "right": ((x1, y0), (x1, y1), (-1.0, 0.0))}  # fmt: skip
    return [WallFace(a, b, n, 0.0, HEIGHT, 200) for name, (a, b, n) in sides.items() if name not in skip]


def cross_wall(y0: float, y1: float, top: float = HEIGHT) -> list[WallFace]:
    """Both faces of a wall (or a piece of furniture this tall) across the flat at x = 3, from y0 to y1."""
    return [WallFace((3.0, y0), (3.0, y1), (-1.0, 0.0), 0.0, top, 200),
            WallFace((3.0 + WALL, y1), (3.0 + WALL, y0), (1.0, 0.0), 0.0, top, 200)]  # fmt: skip


def evidence_with(faces: list[WallFace], openings=()) -> SceneEvidence:
    ys, xs = np.mgrid[0 : TRANSFORM.height, 0 : TRANSFORM.width]
    world = TRANSFORM.pixel_to_world(np.stack([xs.ravel(), ys.ravel()], axis=1))

    def mask(region) -> np.ndarray:
        return shapely.contains_xy(region, world[:, 0], world[:, 1]).reshape(xs.shape)

    return SceneEvidence(faces, mask(box(*FLAT)), mask(box(*FLAT).buffer(WALL, join_style="mitre")),
                         openings=list(openings))  # fmt: skip


def fitted(evidence: SceneEvidence, config: FitConfig = FitConfig(open_plan=True)) -> list[Polygon]:
    plan = Floorplan([Room(p, id=i, score=0.9) for i, p in enumerate([KITCHEN, LIVING])], transform=TRANSFORM)
    return [room.polygon for room in fit_floorplan(plan, evidence, config).floorplan.rooms]


def test_two_rooms_with_no_face_between_them_are_one_room():
    evidence = evidence_with(faces_of(FLAT))
    assert len(fitted(evidence, FitConfig())) == 2  # the rule is opt-in (FitConfig.open_plan)
    assert len(fitted(evidence, FitConfig(open_merge_max_wall=0))) == 2  # the rule off: the network's cut
    rooms = fitted(evidence)
    assert len(rooms) == 1 and rooms[0].symmetric_difference(box(*FLAT)).area < 1e-6
    assert len(rooms[0].exterior.coords) == 5  # straight sides, no vertex left where the cut was


def test_a_stub_of_wall_leaves_no_gap_where_the_wall_would_stand():
    """A floor-to-ceiling stub 0.8 m long on the cut (a wall along a quarter of the boundary): the merged
    room takes in the stub's wall-thick strip, as the ground truth runs past a stub."""
    evidence = evidence_with(faces_of(FLAT) + cross_wall(0.0, 0.8))
    assert len(fitted(evidence, FitConfig(open_merge_max_wall=0))) == 2
    rooms = fitted(evidence)
    assert len(rooms) == 1 and rooms[0].symmetric_difference(box(*FLAT)).area < 1e-6


def test_two_rooms_with_a_full_height_wall_between_them_stay_apart():
    rooms = fitted(evidence_with(faces_of(FLAT) + cross_wall(0.0, 3.0)))
    assert len(rooms) == 2
    assert sorted(r.bounds for r in rooms) == [(0.0, 0.0, 3.0, 3.0), (3.0 + WALL, 0.0, 8.0, 3.0)]


def test_a_door_in_the_wall_keeps_the_rooms_apart():
    """A wall scanned along 1 m of its 3 m, the rest a door 2 m wide: without the door the boundary has a
    wall along a third of it and the rooms merge."""
    door = Opening("door", (3.0 + WALL / 2, 1.0), (3.0 + WALL / 2, 3.0), (-1.0, 0.0), WALL, 0.0, 2.1, faces=2)
    faces = faces_of(FLAT) + cross_wall(0.0, 1.0)
    assert len(fitted(evidence_with(faces, [door]))) == 2
    assert len(fitted(evidence_with(faces))) == 1


def test_a_counter_height_face_does_not_keep_the_rooms_apart_and_a_wall_as_long_does():
    """A kitchen peninsula's sides along 2.4 m of the 3 m cut, 0.9 m tall: no wall; at full height the
    same faces are a wall along most of the boundary."""
    assert len(fitted(evidence_with(faces_of(FLAT) + cross_wall(0.0, 2.4, top=0.9)))) == 1
    assert len(fitted(evidence_with(faces_of(FLAT) + cross_wall(0.0, 2.4)))) == 2


def test_a_hidden_wall_keeps_the_rooms_apart():
    """No face of the wall was scanned, but the floor and the ceiling stop at it."""
    evidence = evidence_with(faces_of(FLAT))
    evidence.hidden_faces = cross_wall(0.05, 2.95)
    assert len(fitted(evidence)) == 2


def test_rooms_that_touch_only_at_a_corner_or_lie_apart_are_not_grouped():
    rooms = [box(0, 0, 3, 3), box(6.1, 3.1, 9, 6), box(3.1, 0, 6, 3), box(10, 0, 12, 3)]
    groups = open_groups(rooms, [], [], [], FitConfig())
    assert groups == [[0, 2], [1], [3]]  # 0 and 2 share 3 m with no wall; 1 meets 2 at a corner only


def test_rooms_a_wall_thick_gap_apart_merge_into_one_outline_without_the_gap():
    rooms = [box(0, 0, 3, 3), box(3 + WALL, 0, 8, 3)]
    assert open_groups(rooms, [], [], [], FitConfig()) == [[0, 1]]
    merged = merged_outline(rooms, FitConfig().open_merge_gap_m)
    assert merged.symmetric_difference(box(*FLAT)).area < 1e-6 and len(merged.exterior.coords) == 5


def test_the_merged_outline_fills_the_gap_between_the_rooms_and_nothing_else():
    notched = Polygon([(0, 0), (3, 0), (3, 3), (1.2, 3), (1.2, 2.8), (1.0, 2.8), (1.0, 3), (0, 3)])  # a 20 cm notch
    merged = merged_outline([notched, box(3.2, 0, 6, 3)], 0.35)
    assert merged.area == pytest.approx(notched.area + 0.2 * 3 + 2.8 * 3)


def test_the_rule_s_fraction_is_checked():
    with pytest.raises(ConfigError):
        FitConfig(open_merge_max_wall=1.5).validate()


def test_walls_found_in_an_image_do_not_merge_rooms():
    """Image evidence has no heights, doors or hidden walls to tell an open plan from a wall with gaps."""
    evidence = evidence_with(faces_of(FLAT))
    evidence.source = "image"
    assert len(fitted(evidence)) == 2
