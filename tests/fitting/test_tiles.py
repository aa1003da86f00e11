"""A plan with more faces than ``max_faces`` is fitted in tiles, and no face is left out."""

from __future__ import annotations

import numpy as np
import shapely
from shapely import Polygon, box

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting import FitConfig, fit_floorplan
from frinet_cli.fitting.arrangement import face_tiles, wall_lines
from frinet_cli.fitting.cells import _FaceLines

WALL = 0.12  # metres between the two faces of an interior wall


def faces_of(rect) -> list[WallFace]:
    """The four inner faces of a rectangular room, normals pointing into it."""
    x0, y0, x1, y1 = rect
    sides = [((x0, y0), (x1, y0), (0.0, 1.0)), ((x1, y1), (x0, y1), (0.0, -1.0)),
             ((x0, y1), (x0, y0), (1.0, 0.0)), ((x1, y0), (x1, y1), (-1.0, 0.0))]  # fmt: skip
    return [WallFace(a, b, n, 0.0, 2.5, 200) for a, b, n in sides]


def evidence_for(rooms: list[Polygon], faces: list[WallFace], transform: ImageTransform) -> SceneEvidence:
    ys, xs = np.mgrid[0 : transform.height, 0 : transform.width]
    world = transform.pixel_to_world(np.stack([xs.ravel(), ys.ravel()], axis=1))

    def mask(region) -> np.ndarray:
        return shapely.contains_xy(region, world[:, 0], world[:, 1]).reshape(xs.shape)

    inside = shapely.unary_union(rooms)
    return SceneEvidence(faces, mask(inside), mask(inside.buffer(WALL, join_style="mitre")))


def plan_of(polygons: list[Polygon], transform: ImageTransform) -> Floorplan:
    return Floorplan([Room(p, id=i, score=0.9) for i, p in enumerate(polygons)], transform=transform)


def shrunk(rect, by: float = 0.2) -> Polygon:
    return box(*rect).buffer(-by, join_style="mitre")


def same(a: Polygon, b: Polygon) -> bool:
    return a.symmetric_difference(b).area < 1e-6 and a.hausdorff_distance(b) < 1e-6

ROOMS = [(i * (4.0 + WALL), j * (3.0 + WALL), i * (4.0 + WALL) + 4.0, j * (3.0 + WALL) + 3.0)
         for j in range(2) for i in range(6)]  # fmt: skip
TRANSFORM = ImageTransform.fit((-0.5, -0.5), (25.5, 6.7), size=256)


def test_a_row_of_rooms_fitted_in_tiles_is_the_plan_fitted_whole():
    faces = [face for rect in ROOMS for face in faces_of(rect)]
    evidence = evidence_for([box(*r) for r in ROOMS], faces, TRANSFORM)
    plan = plan_of([shrunk(r) for r in ROOMS], TRANSFORM)
    whole = fit_floorplan(plan, evidence)
    tiled = fit_floorplan(plan, evidence, FitConfig(max_faces=16, tile_margin_m=1.5))
    assert tiled.stats["tiles"] > 1 and "tiles" not in whole.stats
    assert not tiled.warnings and not whole.warnings
    assert len(tiled.floorplan.rooms) == len(whole.floorplan.rooms) == len(ROOMS)
    for room in tiled.floorplan.rooms:
        assert sum(same(room.polygon, other.polygon) for other in whole.floorplan.rooms) == 1
    assert [r.id for r in tiled.floorplan.rooms] == list(range(len(ROOMS)))
    assert tiled.floorplan.provenance["fit"]["tiles"] == tiled.stats["tiles"]


def test_every_face_lies_in_exactly_one_tile_core_and_in_its_tiles_reach():
    rng = np.random.default_rng(1)
    faces = [face for rect in ROOMS for face in faces_of(rect)]
    faces = [faces[i] for i in rng.permutation(len(faces))]
    tiles = face_tiles(faces, [shrunk(r) for r in ROOMS], 10, 1.0)
    assert len(tiles) > 2
    for face in faces:
        middle = ((face.start[0] + face.end[0]) / 2, (face.start[1] + face.end[1]) / 2)
        owners = [tile for tile in tiles if tile.owns(*middle)]
        assert len(owners) == 1 and face in owners[0].near(faces)
    # a narrow plan is not cut: each half would reach over most of it
    assert len(face_tiles(faces, [], 10, 10.0)) == 1


GAP = 0.6  # metres between two flats' outer walls standing back to back, never scanned
FLATS = [(i * (4.0 + GAP), j * (3.0 + WALL), i * (4.0 + GAP) + 4.0, j * (3.0 + WALL) + 3.0)
         for j in range(2) for i in range(6)]  # fmt: skip


def test_a_floor_fitted_in_tiles_leaves_the_gaps_between_walls_back_to_back_out_of_its_rooms():
    # The footprint closes over the gaps (walls on both sides); the network's rooms reach into them.
    faces = [face for rect in FLATS for face in faces_of(rect)]
    outline = shapely.unary_union([box(*r) for r in FLATS]).envelope
    evidence = evidence_for([box(*r) for r in FLATS], faces, TRANSFORM)
    evidence.footprint[:] = evidence_for([outline], faces, TRANSFORM).footprint
    plan = plan_of([box(*r).buffer(0.25, join_style="mitre") for r in FLATS], TRANSFORM)
    tiled = fit_floorplan(plan, evidence, FitConfig(max_faces=16, tile_margin_m=1.5))
    assert tiled.stats["tiles"] > 1
    for rect in FLATS:
        best = max(tiled.floorplan.rooms, key=lambda room: room.polygon.intersection(box(*rect)).area)
        assert best.polygon.symmetric_difference(box(*rect)).area < 0.05 * box(*rect).area


def test_a_strip_between_two_walls_backs_is_a_gap_and_a_room_between_their_fronts_is_not():
    config = FitConfig()
    faces = faces_of((0.0, 0.0, 4.0, 3.0)) + faces_of((4.0 + GAP, 0.0, 8.0 + GAP, 3.0))
    lines = _FaceLines(wall_lines(faces, config))
    gap = box(4.0, 0.5, 4.0 + GAP, 2.5)
    assert lines.between_backs(gap, config.void_width_m)
    assert not lines.between_backs(box(0.5, 0.5, 3.5, 2.5), config.void_width_m)  # inside a room
    assert not lines.between_backs(gap, GAP / 4)  # wider than asked
