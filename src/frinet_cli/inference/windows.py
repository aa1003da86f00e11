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
        shared = polygons[i].intersection(polygons[j]).area
        if shared >= config.same_room * min(polygons[i].area, polygons[j].area):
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
    return _disjoint(merged, transform, config)


def _largest(geometry) -> Polygon | None:
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type == "Polygon" and not g.is_empty]
    if not parts:
        return None
    return Polygon(max(parts, key=lambda g: g.area).exterior)


def _disjoint(rooms: list[tuple[Polygon, float]], transform: ImageTransform, config: WindowConfig) -> list[Room]:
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
    return [
        _Piece(room.polygon, room.score, _is_cut(np.asarray(ring), window, config), index)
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
