"""A floor of flats cut at its walls into groups of whole rooms, each framed for the network as a flat alone."""

from __future__ import annotations

import numpy as np
from shapely import Polygon, box

from frinet_cli.core import ImageTransform
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.evaluation.raster import fill_polygon
from frinet_cli.inference import PlanConfig
from frinet_cli.inference.pipeline import Pipeline
from frinet_cli.inference.regions import Region, floor_regions, open_floor, predict_in_regions, region_frame
from frinet_cli.inference.scene import SceneInput
from frinet_cli.inference.windows import WindowConfig

from .test_windows import METRES_PER_PIXEL, SeesTheRooms, _floor


def _faces(room: Polygon) -> list[WallFace]:
    xy = np.asarray(room.exterior.coords)
    faces = []
    for a, b in zip(xy[:-1], xy[1:]):
        direction = (b - a) / np.hypot(*(b - a))
        faces.append(WallFace(tuple(a), tuple(b), (-direction[1], direction[0]), 0.0, 2.6, 100))
    return faces


def _scene(rooms: list[Polygon]) -> SceneInput:
    """A floor whose rooms are the walls' only free floor: the footprint is the rooms' union, every room
    outline a wall face; the density draws the walls."""
    image, transform = _floor(rooms)
    shape = image.shape[1:]
    footprint = np.zeros(shape, dtype=bool)
    density = np.zeros(shape, dtype=np.float32)
    for room in rooms:
        ring = transform.world_to_pixel(np.asarray(room.exterior.coords)[:-1])
        footprint |= fill_polygon(ring, shape).astype(bool)
        outline = transform.world_to_pixel(np.asarray(room.exterior.buffer(0.05).exterior.coords)[:-1])
        density[fill_polygon(outline, shape).astype(bool) & ~fill_polygon(ring, shape).astype(bool)] = 1.0
    density += 0.05 * footprint
    faces = [face for room in rooms for face in _faces(room)]
    evidence = SceneEvidence(faces, footprint.copy(), footprint)
    return SceneInput(np.clip(density, 0, 1), None, transform, evidence)


def _two_rows() -> list[Polygon]:
    # Two rows of rooms over 30 x 13 m and a corridor between them longer than any region.
    rooms = [box(x, y, x + 5.8, y + 4.8) for x in (0.0, 6.0, 12.0, 18.0, 24.0) for y in (0.0, 7.0)]
    return [*rooms, box(0.0, 5.0, 29.8, 6.8)]


def test_regions_hold_whole_rooms_and_are_no_longer_than_the_limit_unless_one_room():
    rooms = _two_rows()
    scene = _scene(rooms)
    config = WindowConfig()
    open_ = open_floor(scene.evidence, scene.transform, config)
    regions = floor_regions(open_, METRES_PER_PIXEL, config)
    covering = []
    for room in rooms:
        centre = np.rint(scene.transform.world_to_pixel(np.asarray([room.centroid.coords[0]]))[0]).astype(int)
        holders = [r for r in regions if r.x0 <= centre[0] < r.x1 and r.y0 <= centre[1] < r.y1
                   and r.mask[centre[1] - r.y0, centre[0] - r.x0]]  # fmt: skip
        covering.append(len(holders))
        pixels = scene.transform.world_to_pixel(np.asarray(room.exterior.coords))
        holder = holders[0]
        # the whole room lies in the region that holds its centre
        assert pixels[:, 0].min() >= holder.x0 - 1 and pixels[:, 0].max() <= holder.x1 + 1
        assert pixels[:, 1].min() >= holder.y0 - 1 and pixels[:, 1].max() <= holder.y1 + 1
    assert all(count >= 1 for count in covering)
    for region in regions:
        longest = max(region.x1 - region.x0, region.y1 - region.y0) * METRES_PER_PIXEL
        corridor = region.x1 - region.x0 > 25 / METRES_PER_PIXEL
        assert longest <= config.region_m + 1.0 or corridor


def test_a_region_is_framed_as_a_flat_alone():
    rooms = [box(0.0, 0.0, 8.0, 5.0)]
    image, transform = _floor(rooms)
    regions = floor_regions(open_floor(_scene(rooms).evidence, transform), METRES_PER_PIXEL)
    frame = region_frame(regions[0], transform, WindowConfig())
    assert (frame.width, frame.height) == (256, 256)
    corners = frame.world_to_pixel(np.asarray(rooms[0].exterior.coords))
    # the room spans about 80 % of the image along its longer side, as a flat alone does
    assert 0.7 * 256 < corners[:, 0].max() - corners[:, 0].min() < 0.85 * 256


def test_the_pipeline_predicts_a_floor_of_flats_region_by_region():
    rooms = _two_rows()
    scene = _scene(rooms)
    network = SeesTheRooms(rooms)
    prediction, views = predict_in_regions(network, scene.density, scene.height, scene.evidence, scene.transform, 2)
    assert prediction.floorplan.provenance["regions"]["count"] >= 3
    found = prediction.floorplan.rooms
    for truth in rooms:
        best = max(found, key=lambda room: room.polygon.intersection(truth).area)
        assert best.polygon.symmetric_difference(truth).area < 0.05 * truth.area
    assert len(views) == 1 and len(views[0]) == len(found)
    for a in found:  # disjoint
        assert all(a is b or a.polygon.intersection(b.polygon).area < 1e-6 for b in found)

    result = Pipeline(SeesTheRooms(rooms), PlanConfig.scoring(fit="none")).run(scene)
    assert "regions" in result.prediction.floorplan.provenance
    off = Pipeline(SeesTheRooms(rooms), PlanConfig.scoring(fit="none", windows=WindowConfig(regions=False)))
    assert "regions" not in off.run(scene).prediction.floorplan.provenance


def test_a_floor_without_walls_to_cut_at_is_one_region_in_windows():
    rooms = [box(0.0, 0.0, 45.0, 14.0)]  # one open hall, too long to frame as a flat
    scene = _scene(rooms)
    prediction, _ = predict_in_regions(SeesTheRooms(rooms), scene.density, None, scene.evidence, scene.transform)
    assert prediction.floorplan.provenance["regions"] == {"count": 1, "in_windows": 1, "region_m": 12.0}
    assert len(prediction.floorplan.rooms) == 1
    assert prediction.floorplan.rooms[0].polygon.symmetric_difference(rooms[0]).area < 0.02 * rooms[0].area


def test_a_turned_floor_frames_its_regions_in_its_own_yaw():
    transform = ImageTransform(600, 300, 1 / METRES_PER_PIXEL, 1 / METRES_PER_PIXEL, 10.0, 280.0, 0.3)
    region = Region(100, 50, 250, 200, np.ones((150, 150), dtype=bool))
    frame = region_frame(region, transform, WindowConfig())
    corners = np.array([[99.5, 49.5], [249.5, 199.5]])
    inside = frame.world_to_pixel(transform.pixel_to_world(corners))
    assert np.all((inside > 0) & (inside < 256))
    assert frame.yaw == transform.yaw
