"""A floor larger than the network's view, predicted in overlapping windows and merged into one plan.

The network is trained on one flat per 256 x 256 image (about 6 cm a pixel). A whole floor drawn into one
such image would shrink every room past what it learned; so the preprocess draws a large floor at the
flats' resolution into a larger image, and here the network runs on square windows of it that overlap
by ``overlap`` pixels. A room the window's edge cuts (its outline within ``edge_px`` of an edge inside
the image) is a piece: where another window sees the same room whole, that one is kept; a room no window
sees whole (larger than a window) is the union of its pieces. The merged rooms are made disjoint,
highest score first. Rooms are merged in world metres, so the windows' own pixel frames never mix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import Polygon

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.inference.predictor import Prediction, RoomPredictor


@dataclass(frozen=True)
class WindowConfig:
    """``size``: the network's view in pixels of the preprocessed image (the images it is trained on);
    ``overlap``: pixels two neighbouring windows share (a room up to this wide is whole in one of them)."""

    size: int = 256
    overlap: int = 96
    edge_px: float = 3.0  # a room this close to a window's inner edge is cut by it
    same_room: float = 0.5  # two rooms of two windows are one when they share this much of the smaller
    min_area_px: float = 16.0  # a merged room smaller than this (pixels of the image) is dropped
    # A floor of flats is first cut at its walls into regions, each framed as a flat alone
    # (frinet_cli.inference.regions); off, the whole floor goes through the windows. Measured on synthetic
    # buildings (docs/buildings.md): FRI-Net alone's corners far better; a fitted plan's a little worse
    # (the windows' rooms also cover the corridors and gaps the fitting would otherwise give to a flat's
    # rooms), so the fitting's proposals come from the windows unless regions_for_fit.
    regions: bool = True
    regions_for_fit: bool = False
    region_m: float = 12.0  # a group of rooms longer than this is split in two (a room stays whole)
    min_room_m2: float = 1.0  # open floor between walls smaller than this is no room of a region
    wall_band_m: float = 0.15  # floor this close to a wall face (or a door) is the wall's, not a room's
    wall_top_m: float = 0.25  # a face whose top stays this far below the walls' tops is furniture (FitConfig's)
    floor_gap_m: float = 0.15  # a pixel this close to seen floor is on it (a sparse scan misses pixels)
    region_margin_m: float = 0.15  # a region shows this much past its rooms' walls
    min_metres_per_pixel: float = 0.02  # a region is drawn no finer (the finest training flats)
    frame_margin: float = 0.1  # of a region's extent, on each side in its image (PreprocessConfig.margin)
    # A region framed coarser than this goes in windows. Twice the training flats' coarsest: a corridor
    # 20 m long, framed at 0.11 m a pixel, is still found whole, and a thin strip in windows is not.
    max_metres_per_pixel: float = 0.17
    strip_m: float = 4.0  # ...unless it is no wider than this: a strip in a window shows as no room at all


def needs_windows(shape: tuple[int, ...], config: WindowConfig = WindowConfig()) -> bool:
    """Whether an image of ``shape`` (``[C,] H, W``) is larger than one square window."""
    height, width = shape[-2:]
    return height > config.size or width > config.size or height != width


def window_origins(length: int, size: int, overlap: int) -> list[int]:
    """First pixels of windows ``size`` long covering ``length``, at least ``overlap`` apart, spread evenly."""
    if length <= size:
        return [0]
    count = math.ceil((length - size) / (size - overlap)) + 1
    return [round(i * (length - size) / (count - 1)) for i in range(count)]


def window_transform(transform: ImageTransform, x0: int, y0: int, size: int) -> ImageTransform:
    """The transform of the ``size`` x ``size`` crop at (x0, y0): the same metres, its own pixels."""
    return ImageTransform(
        size, size, transform.scale_x, transform.scale_y, transform.offset_x - x0, transform.offset_y - y0,
        transform.yaw,
    )  # fmt: skip


@dataclass
class _Window:
    x0: int
    y0: int
    transform: ImageTransform
    inner_edges: tuple[bool, bool, bool, bool]  # left, top, right, bottom lie inside the image


def _windows(height: int, width: int, transform: ImageTransform, config: WindowConfig) -> list[_Window]:
    out = []
    for y0 in window_origins(height, config.size, config.overlap):
        for x0 in window_origins(width, config.size, config.overlap):
            inner = (x0 > 0, y0 > 0, x0 + config.size < width, y0 + config.size < height)
            out.append(_Window(x0, y0, window_transform(transform, x0, y0, config.size), inner))
    return out


def _crop(image: np.ndarray, window: _Window, size: int) -> np.ndarray:
    """The window's pixels; past the image's edge (an image smaller than a window) the floor is empty."""
    crop = np.zeros((image.shape[0], size, size), dtype=image.dtype)
    part = image[:, window.y0 : window.y0 + size, window.x0 : window.x0 + size]
    crop[:, : part.shape[1], : part.shape[2]] = part
    return crop


def _is_cut(pixels: np.ndarray, window: _Window, config: WindowConfig) -> bool:
    low, high = config.edge_px - 0.5, config.size - 0.5 - config.edge_px
    left, top, right, bottom = window.inner_edges
    xs, ys = pixels[:, 0], pixels[:, 1]
    return bool(
        (left and xs.min() <= low) or (top and ys.min() <= low) or (right and xs.max() >= high)
        or (bottom and ys.max() >= high)
    )  # fmt: skip


@dataclass
class _Piece:
    polygon: Polygon  # world metres
    score: float
    cut: bool
    window: int
    view: Polygon | None = None  # the window's square, world metres


def _same_room(a: _Piece, b: _Piece, config: WindowConfig) -> bool:
    """Two pieces show one room when they share ``same_room`` of the smaller; or, both cut, when they
    share that much of the larger of the parts each shows inside the other's window: a long corridor's
    pieces from two windows overlap only where both windows see it, and agree there."""
    shared = a.polygon.intersection(b.polygon).area
    if shared >= config.same_room * min(a.polygon.area, b.polygon.area):
        return True
    if not (a.cut and b.cut) or a.view is None or b.view is None or shared <= 0:
        return False
    seen = max(a.polygon.intersection(b.view).area, b.polygon.intersection(a.view).area)
    return shared >= config.same_room * seen


def merge_rooms(pieces: list[_Piece], transform: ImageTransform, config: WindowConfig) -> list[Room]:
    """One room per group of pieces that show the same room (they share ``same_room`` of the smaller)."""
    if not pieces:
        return []
    polygons = [piece.polygon for piece in pieces]
    parent = list(range(len(pieces)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    tree = shapely.STRtree(polygons)
    left, right = tree.query(polygons, predicate="intersects")
    for i, j in zip(left, right):
        if i >= j or pieces[i].window == pieces[j].window:
            continue
        if _same_room(pieces[i], pieces[j], config):
            parent[root(i)] = root(j)
    groups: dict[int, list[_Piece]] = {}
    for index, piece in enumerate(pieces):
        groups.setdefault(root(index), []).append(piece)

    merged: list[tuple[Polygon, float]] = []
    for group in groups.values():
        whole = [piece for piece in group if not piece.cut]
        if whole:
            best = max(whole, key=lambda piece: (piece.score, piece.polygon.area))
            merged.append((best.polygon, best.score))
        else:
            union = shapely.unary_union([piece.polygon for piece in group])
            merged.append((_largest(union), max(piece.score for piece in group)))
    return disjoint_rooms(merged, transform, config)


def _largest(geometry) -> Polygon | None:
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type == "Polygon" and not g.is_empty]
    if not parts:
        return None
    return Polygon(max(parts, key=lambda g: g.area).exterior)


def disjoint_rooms(rooms: list[tuple[Polygon, float]], transform: ImageTransform, config: WindowConfig) -> list[Room]:
    """Highest score first, each room less what the rooms before it took."""
    min_area = config.min_area_px / (transform.scale_x * transform.scale_y)
    kept: list[Polygon] = []
    out: list[Room] = []
    for polygon, score in sorted(rooms, key=lambda room: -room[1]):
        if polygon is None:
            continue
        for other in kept:
            if polygon.intersects(other):
                polygon = _largest(polygon.difference(other))
                if polygon is None:
                    break
        if polygon is None or polygon.area < min_area:
            continue
        kept.append(polygon)
        out.append(Room(polygon, id=len(out), label=f"room {len(out) + 1}", score=round(score, 4)))
    return out


def _pieces(floorplan_rooms, pixel_rings, window: _Window, index: int, config: WindowConfig) -> list[_Piece]:
    size = config.size
    corners = np.array([[-0.5, -0.5], [size - 0.5, -0.5], [size - 0.5, size - 0.5], [-0.5, size - 0.5]])
    view = Polygon(window.transform.pixel_to_world(corners))
    return [
        _Piece(room.polygon, room.score, _is_cut(np.asarray(ring), window, config), index, view)
        for room, ring in zip(floorplan_rooms, pixel_rings)
    ]


def predict_in_windows(
    predictor: RoomPredictor, image: np.ndarray, transform: ImageTransform, views: int = 1,
    config: WindowConfig = WindowConfig(),
) -> tuple[Prediction, list[list[Room]]]:
    """The network's rooms over a large ``image`` ``[C, H, W]``, window by window, merged; and, for
    ``views`` > 1, each other view's rooms merged the same way (as ``RoomPredictor.other_views``)."""
    _, height, width = image.shape
    windows = _windows(height, width, transform, config)
    pieces: list[_Piece] = []
    view_pieces: list[list[_Piece]] = [[] for _ in range(views - 1)]
    timings: dict[str, float] = {}
    provenance: dict = {}
    for index, window in enumerate(windows):
        crop = _crop(image, window, config.size)
        prediction = predictor.predict_image(crop, window.transform)
        provenance = provenance or dict(prediction.floorplan.provenance)
        for stage, seconds in prediction.timings.items():
            timings[stage] = timings.get(stage, 0.0) + seconds
        pieces += _pieces(prediction.floorplan.rooms, prediction.pixel_polygons, window, index, config)
        if views > 1:
            for k, rooms in enumerate(predictor.other_views(crop, window.transform, views)):
                rings = [window.transform.world_to_pixel(room.coords) for room in rooms]
                view_pieces[k] += _pieces(rooms, rings, window, index, config)
    rooms = merge_rooms(pieces, transform, config)
    provenance["windows"] = {"count": len(windows), "size": config.size, "overlap": config.overlap}
    plan = Floorplan(rooms=rooms, transform=transform, provenance=provenance)
    prediction = Prediction(plan, [transform.world_to_pixel(room.coords) for room in rooms], timings)
    return prediction, [merge_rooms(found, transform, config) for found in view_pieces]
