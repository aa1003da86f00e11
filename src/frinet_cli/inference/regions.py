"""A floor of flats cut at its walls into flat-sized regions, each shown to the network as a flat alone.

The network learned one flat per image, framed with a tenth of its extent as margin and nothing around it.
A 256² window of a whole floor is neither: neighbours fill it to the edges, rooms are cut by its sides,
and a flat shows at whatever size the floor's resolution gives it. Measured on synthetic buildings
(docs/buildings.md), FRI-Net alone loses more than a third of its corner F1 on such windows; the same
flats cut out of the floor's image, masked and framed as a flat alone is, lose nothing.

So a large floor is first cut, as a k-d tree does, along straight lines that cross almost no seen floor
(walls: the scan sees no floor under them; a door lets a little through) until each region is at most
``WindowConfig.region_m`` long. A region's rooms are whole, and it is drawn as a flat alone would be:
its pixels resampled into a ``size``² image with ``frame_margin`` around it, everything beyond its edge
(less ``region_margin_m``, which keeps the whole wall on the cut) blank. A region that no wall cuts
below ``max_metres_per_pixel`` at that framing (a long corridor) is predicted in windows.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation, find_objects, label, map_coordinates

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.evidence import SceneEvidence
from frinet_cli.fitting.arrangement import walls_top
from frinet_cli.inference.predictor import Prediction, RoomPredictor
from frinet_cli.inference.windows import WindowConfig, disjoint_rooms, predict_in_windows
from frinet_cli.pointcloud.result import model_channels


@dataclass(frozen=True)
class Region:
    """Pixel bounds ``[x0, x1) x [y0, y1)`` of the floor's image, and which of those pixels are the
    region's (``mask``, bool, the bounds' shape): its rooms' open floor and the walls around them."""

    x0: int
    y0: int
    x1: int
    y1: int
    mask: np.ndarray


def open_floor(evidence: SceneEvidence, transform: ImageTransform, config: WindowConfig | None = None) -> np.ndarray:
    """The pixels inside the building (its footprint) where the floor was seen (within ``floor_gap_m``),
    farther than ``wall_band_m`` from every wall face reaching within ``wall_top_m`` of the walls' tops and
    every door or window found in a wall: the rooms' floors, each apart from the next. A void the
    footprint closes over (no floor seen: a shaft, a gap between flats) is no room."""
    config = config or WindowConfig()
    walls = np.zeros(evidence.footprint.shape, dtype=bool)
    step = 0.5 / transform.scale_x  # half a pixel along each face: no pixel of it is skipped
    top = walls_top(evidence.faces)
    # a wardrobe's or a shelf's front stops below the walls' tops: it would cut its room in two
    tall = [f for f in evidence.faces if top is None or f.z_max <= f.z_min or f.z_max >= top - config.wall_top_m]
    segments = [(f.start, f.end) for f in [*tall, *evidence.hidden_faces]]
    for start, end in segments + [(o.start, o.end) for o in evidence.openings]:
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        count = max(int(np.ceil(np.hypot(*(end - start)) / step)), 1) + 1
        px = np.rint(transform.world_to_pixel(np.linspace(start, end, count))).astype(np.int64)
        inside = (px[:, 0] >= 0) & (px[:, 0] < walls.shape[1]) & (px[:, 1] >= 0) & (px[:, 1] < walls.shape[0])
        walls[px[inside, 1], px[inside, 0]] = True
    radius = int(round(config.wall_band_m * transform.scale_x))
    if radius > 0:
        walls = binary_dilation(walls, iterations=radius)
    floor = evidence.free.astype(bool)
    gap = int(round(config.floor_gap_m * transform.scale_x))  # a sparse scan's floor pixels, joined
    if gap > 0:
        floor = binary_dilation(floor, iterations=gap)
    return evidence.footprint.astype(bool) & floor & ~walls


def floor_regions(open_: np.ndarray, metres_per_pixel: float, config: WindowConfig | None = None) -> list[Region]:
    """The floor's rooms, whole, in groups of neighbours at most ``region_m`` long where they allow. The
    rooms are the parts of ``open_`` (:func:`open_floor`) its walls and doors part. Neighbours (their
    boxes within the walls' reach of each other) are joined, the pair whose joined box is shortest first,
    as long as it stays ``region_m`` long: groups of a flat's size, of rooms that belong together. A room
    alone is a poor input (the network's single rooms are its weakest scenes), a group the size of the
    floor the input it cannot read."""
    config = config or WindowConfig()
    labels, count = label(open_)
    boxes = find_objects(labels)
    areas = np.bincount(labels.ravel(), minlength=count + 1)
    smallest = config.min_room_m2 / metres_per_pixel**2
    bounds = np.array([[b[1].start, b[0].start, b[1].stop, b[0].stop] for b in boxes]).reshape(-1, 4)
    pad = int(round((config.wall_band_m + config.region_margin_m) / metres_per_pixel))
    groups = _join_neighbours(bounds, [k for k in range(count) if areas[k + 1] >= smallest],
                              config.region_m / metres_per_pixel, 2 * pad + 1)  # fmt: skip
    return sorted((_region(labels, bounds, group, pad) for group in groups), key=lambda r: (r.y0, r.x0))


def _join_neighbours(bounds: np.ndarray, rooms: list[int], longest: float, reach: int) -> list[list[int]]:
    """Groups of ``rooms`` (indices into ``bounds``, pixel boxes ``x0, y0, x1, y1``): neighbours joined,
    the pair with the shortest joined box first, while that is at most ``longest``. A heap of candidate
    pairs, each group's box kept: O(pairs log pairs)."""
    box_of = {k: bounds[k].astype(np.int64) for k in rooms}
    members = {k: [k] for k in rooms}

    def joined(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.concatenate([np.minimum(a[:2], b[:2]), np.maximum(a[2:], b[2:])])

    def near(a: np.ndarray, b: np.ndarray) -> bool:
        return bool(a[0] - reach <= b[2] and b[0] - reach <= a[2] and a[1] - reach <= b[3] and b[1] - reach <= a[3])

    def key(box_: np.ndarray) -> tuple[int, int]:
        size = box_[2:] - box_[:2]
        return int(size.max()), int(size[0] * size[1])

    heap = []
    if rooms:
        boxes = np.array([box_of[k] for k in rooms])
        for i, a in enumerate(rooms):  # candidate neighbours by their boxes (a sort and sweep along x)
            close = np.flatnonzero((boxes[:, 0] - reach <= box_of[a][2]) & (box_of[a][0] - reach <= boxes[:, 2]))
            for j in close[close > i]:
                b = rooms[j]
                union = joined(box_of[a], box_of[b])
                if near(box_of[a], box_of[b]) and key(union)[0] <= longest:
                    heapq.heappush(heap, (*key(union), a, b))
    while heap:  # bounded: each pop joins two groups or drops a stale pair
        longest_side, area, a, b = heapq.heappop(heap)
        if a not in members or b not in members:
            continue
        union = joined(box_of[a], box_of[b])
        if key(union) != (longest_side, area):  # a group grew since this pair was pushed: its turn comes later
            if key(union)[0] <= longest:
                heapq.heappush(heap, (*key(union), a, b))
            continue
        members[a] += members.pop(b)
        box_of[a] = union
        del box_of[b]
        for c in members:
            if c != a and near(box_of[a], box_of[c]):
                both = joined(box_of[a], box_of[c])
                if key(both)[0] <= longest:
                    heapq.heappush(heap, (*key(both), min(a, c), max(a, c)))
    return list(members.values())


def _region(labels: np.ndarray, bounds: np.ndarray, group: list[int], pad: int) -> Region:
    x0, y0 = np.maximum(bounds[group, :2].min(axis=0) - pad, 0)
    x1, y1 = np.minimum(bounds[group, 2:].max(axis=0) + pad, (labels.shape[1], labels.shape[0]))
    part = np.isin(labels[y0:y1, x0:x1], np.asarray(group) + 1)
    return Region(int(x0), int(y0), int(x1), int(y1), binary_dilation(part, iterations=pad) if pad else part)


def region_frame(region: Region, transform: ImageTransform, config: WindowConfig) -> ImageTransform:
    """The region framed as the preprocess frames a flat alone: its extent and ``frame_margin`` of it on
    every side in a ``size``² image (no finer than ``min_metres_per_pixel``), in the floor's metres and yaw."""
    lower = _aligned(transform, region.x0 - 0.5, region.y1 - 0.5)
    upper = _aligned(transform, region.x1 - 0.5, region.y0 - 0.5)
    frame = ImageTransform.fit(tuple(lower), tuple(upper), size=config.size, margin=config.frame_margin,
                               yaw=transform.yaw)  # fmt: skip
    if frame.metres_per_pixel >= config.min_metres_per_pixel:
        return frame
    # a small room alone is drawn no finer than the finest training flat, centred as a small flat is
    scale = 1.0 / config.min_metres_per_pixel
    cu, cv = (lower + upper) / 2
    middle = (config.size - 1) / 2
    return ImageTransform(config.size, config.size, scale, scale, middle - scale * cu, middle + scale * cv,
                          transform.yaw)  # fmt: skip


def _aligned(transform: ImageTransform, px: float, py: float) -> np.ndarray:
    """A pixel of ``transform`` in its rotated (u, v) frame, the one ``ImageTransform.fit`` takes."""
    return np.array([(px - transform.offset_x) / transform.scale_x, (transform.offset_y - py) / transform.scale_y])


def region_images(density: np.ndarray, height: np.ndarray | None, transform: ImageTransform, region: Region,
                  frame: ImageTransform, config: WindowConfig) -> tuple[np.ndarray, np.ndarray | None]:  # fmt: skip
    """The region's density and height resampled into ``frame``, blank outside its mask; the density over
    its own busiest pixel, as a flat alone's is."""
    rows, cols = np.mgrid[0 : frame.height, 0 : frame.width]
    at = transform.world_to_pixel(frame.pixel_to_world(np.stack([cols.ravel(), rows.ravel()], axis=1).astype(float)))

    def resample(image: np.ndarray) -> np.ndarray:
        crop = np.zeros_like(image)
        window = (slice(region.y0, region.y1), slice(region.x0, region.x1))
        crop[window] = np.where(region.mask, image[window], 0.0)
        out = map_coordinates(crop, [at[:, 1], at[:, 0]], order=1, mode="constant", cval=0.0)
        return np.clip(out, 0.0, 1.0).reshape(frame.height, frame.width).astype(np.float32)

    resampled = resample(density)
    peak = resampled.max(initial=0.0)
    if peak > 0:
        resampled /= peak
    return resampled, None if height is None else resample(height)


def predict_in_regions(
    predictor: RoomPredictor, density: np.ndarray, height: np.ndarray | None, evidence: SceneEvidence,
    transform: ImageTransform, views: int = 1, config: WindowConfig | None = None,
) -> tuple[Prediction, list[list[Room]]]:
    """The network's rooms over a large floor, region by region (:func:`floor_regions`), each region
    framed as a flat alone, or in windows where no wall cuts it small enough; and, for ``views`` > 1,
    each other view's rooms the same way (as ``RoomPredictor.other_views``)."""
    config = config or WindowConfig()
    regions = floor_regions(open_floor(evidence, transform, config), transform.metres_per_pixel, config)
    found: list[list[tuple[Room, Region]]] = [[] for _ in range(views)]
    timings: dict[str, float] = {}
    provenance: dict = {}
    windowed = 0
    for region in regions:
        frame = region_frame(region, transform, config)
        narrow = min(region.x1 - region.x0, region.y1 - region.y0) * transform.metres_per_pixel <= config.strip_m
        if frame.metres_per_pixel > config.max_metres_per_pixel and not narrow:  # a large open floor
            windowed += 1
            rooms_per_view, part_timings, part_provenance = _in_windows(
                predictor, density, height, transform, region, views, config
            )
        else:
            image = model_channels(*region_images(density, height, transform, region, frame, config),
                                   predictor.input_channels, predictor.uses_height)  # fmt: skip
            prediction = predictor.predict_image(image, frame)
            others = predictor.other_views(image, frame, views) if views > 1 else []
            rooms_per_view = [prediction.floorplan.rooms, *others]
            part_timings, part_provenance = prediction.timings, prediction.floorplan.provenance
        provenance = provenance or dict(part_provenance)
        for stage, seconds in part_timings.items():
            timings[stage] = timings.get(stage, 0.0) + seconds
        for k, rooms in enumerate(rooms_per_view):
            found[k] += [(room, region) for room in rooms if _owns(region, transform, room)]
    merged = [disjoint_rooms([(room.polygon, room.score) for room, _ in rooms], transform, config) for rooms in found]
    provenance["regions"] = {"count": len(regions), "in_windows": windowed, "region_m": config.region_m}
    plan = Floorplan(rooms=merged[0], transform=transform, provenance=provenance)
    prediction = Prediction(plan, [transform.world_to_pixel(room.coords) for room in merged[0]], timings)
    return prediction, merged[1:]


def _owns(region: Region, transform: ImageTransform, room: Room) -> bool:
    """A region keeps the rooms whose centroid lies in its mask: a sliver of a neighbour's floor, seen
    past the walls, is the neighbour's."""
    px, py = np.rint(transform.world_to_pixel(np.asarray([room.polygon.centroid.coords[0]]))[0]).astype(int)
    inside = region.x0 <= px < region.x1 and region.y0 <= py < region.y1
    return bool(inside and region.mask[py - region.y0, px - region.x0])


def _in_windows(predictor, density, height, transform: ImageTransform, region: Region, views: int,
                config: WindowConfig):  # fmt: skip
    """A region no wall cuts small enough, in windows over its part of the floor's image alone."""
    crop = (slice(region.y0, region.y1), slice(region.x0, region.x1))
    masked = [None if image is None else np.where(region.mask, image[crop], 0.0).astype(np.float32)
              for image in (density, height)]  # fmt: skip
    image = model_channels(masked[0], masked[1], predictor.input_channels, predictor.uses_height)
    local = ImageTransform(region.x1 - region.x0, region.y1 - region.y0, transform.scale_x, transform.scale_y,
                           transform.offset_x - region.x0, transform.offset_y - region.y0, transform.yaw)  # fmt: skip
    prediction, others = predict_in_windows(predictor, image, local, views, config)
    return [prediction.floorplan.rooms, *others], prediction.timings, prediction.floorplan.provenance
