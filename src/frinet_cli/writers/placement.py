"""Where the texts of a drawing go, so that none is written over a door's swing or over another text.

A room's label (name, area, height) belongs near the middle of its room and a wall's length beside the
middle of its wall, which is where a door in that wall, or one opening into the room, sweeps its leaf.
An architect's drawing never writes over a swing: the text moves aside. So every writer asks here, in
plan metres and with its own text sizes:

* :func:`dimension_text_at`: where along a room wall's dimension line its text goes: the middle when the
  text is clear there, else the clear place nearest to the middle (the text stays beside its wall); where
  a swing covers the whole wall, the text moves into the room past it.
* :func:`label_anchor`: the centre of a room's label box: the room's representative point when the box is
  clear there and inside the room, else the nearest point of a grid over the room that is (where none is,
  the one the box overlaps least).

What is kept clear (:func:`door_areas`): each door's swing, the quarter disc between its leaf and the
wall, and the leaf itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from shapely import LineString, Point, Polygon, box, prepared, union_all
from shapely.affinity import rotate, translate
from shapely.geometry.base import BaseGeometry

from frinet_cli.core import Floorplan
from frinet_cli.core.floorplan import Room
from frinet_cli.writers.annotations import DIMENSION_INSET_M, Dimension, door_symbol, drawn_openings, room_dimensions

LABEL_GRID = 24  # candidate label centres per side of the room's bounding box
ALONG_STEPS = 40  # candidate text positions along a dimension line
GAP_M = 0.1  # kept between a text and a swing or another text (a writer at a paper scale gives its own)
MAX_INTO_ROOM_M = 1.2  # a dimension's text moves this far into its room at most: past a door's swing


def door_areas(plan: Floorplan) -> list[Polygon]:
    """What each door symbol covers: its swing (the quarter disc from the hinge) with its leaf."""
    out = []
    for opening in drawn_openings(plan):
        if opening.kind != "door":
            continue
        symbol = door_symbol(opening)
        sector = Polygon(np.vstack([symbol.hinge, symbol.arc_points(24)]))
        out.append(union_all([sector, LineString(symbol.leaf).buffer(0.02)]))
    return out


def text_box(centre, length: float, height: float, angle_deg: float = 0.0) -> Polygon:
    """A text's box: ``length`` along ``angle_deg``, ``height`` across, centred on ``centre``."""
    rect = box(-length / 2, -height / 2, length / 2, height / 2)
    return translate(rotate(rect, angle_deg, origin=(0, 0)), float(centre[0]), float(centre[1]))


def dimension_text_at(
    dimension: Dimension, length: float, height: float, keep_clear: BaseGeometry | None, gap_m: float = GAP_M
) -> tuple[float, float]:
    """Where the text of ``dimension`` (``length`` by ``height`` metres) goes clear of ``keep_clear``:
    the fraction along its line (0.5: the middle) and how far further into the room (metres, to the
    line's left). On the line where it can, nearest to the middle; else moved into the room, past a swing
    that covers the whole wall, by the least that clears it; else where it covers the least."""
    if keep_clear is None or keep_clear.is_empty:
        return 0.5, 0.0
    line = dimension.line
    d = line[1] - line[0]
    span = float(np.linalg.norm(d))
    if span < 1e-9:
        return 0.5, 0.0
    u = d / span
    left = np.array([-u[1], u[0]])
    angle = float(np.degrees(np.arctan2(u[1], u[0])))

    def at(t: float, across: float) -> Polygon:
        return text_box(line[0] + t * d + across * left, length, height, angle)

    half = min((length / 2 + DIMENSION_INSET_M) / span, 0.5)  # within its wall, clear of the walls at its ends
    steps = np.linspace(half, 1 - half, ALONG_STEPS + 1) if half < 0.5 else np.array([0.5])
    steps = sorted({0.5, *(float(t) for t in steps)}, key=lambda t: abs(t - 0.5))
    for gap in (gap_m, 0.0):  # with air around it where there is room for that, else just clear
        guard = prepared.prep(keep_clear.buffer(gap) if gap else keep_clear)
        for across in np.arange(0.0, MAX_INTO_ROOM_M + 1e-9, height):
            free = [t for t in steps if not guard.intersects(at(t, float(across)))]
            if free:
                return free[0], float(across)
    # nowhere clear: where the text covers the least of the swings, the middle first
    return min(steps, key=lambda t: round(at(t, 0.0).intersection(keep_clear).area, 6)), 0.0


def label_anchor(
    room: Room, size: tuple[float, float], keep_clear: BaseGeometry | None, offset=(0.0, 0.0), gap_m: float = GAP_M
):
    """The point (metres) a room's label is anchored at: its box, ``size`` (width, height) metres whose
    centre lies ``offset`` from the anchor, inside the room and clear of ``keep_clear``."""
    polygon = room.polygon
    first = np.asarray(polygon.representative_point().coords[0])
    width, height = size
    inside = prepared.prep(polygon)
    empty = keep_clear is None or keep_clear.is_empty
    guard = None if empty else prepared.prep(keep_clear.buffer(gap_m))

    def label_box(anchor) -> Polygon:
        return text_box(np.asarray(anchor) + offset, width, height)

    def fits(anchor) -> bool:
        box_ = label_box(anchor)
        return inside.contains(box_) and (guard is None or not guard.intersects(box_))

    if fits(first):
        return first
    min_x, min_y, max_x, max_y = polygon.bounds
    xs, ys = np.linspace(min_x, max_x, LABEL_GRID), np.linspace(min_y, max_y, LABEL_GRID)
    grid = np.array([(x, y) for x in xs for y in ys])
    order = np.argsort(np.linalg.norm(grid - first, axis=1))
    for anchor in grid[order]:
        if fits(anchor):
            return anchor
    if empty:
        return first

    def overlap(anchor) -> float:  # nothing fits: the spot inside the room the box overlaps least
        box_ = label_box(anchor)
        return box_.intersection(keep_clear).area + box_.difference(polygon).area

    candidates = [first] + [a for a in grid[order] if inside.contains(Point(a))]
    return min(candidates, key=overlap)


@dataclass(frozen=True)
class TextLayout:
    """Where a drawing's texts go: each room wall's dimension with the fraction along its line at which its
    text is centred and how far the text lies further into the room (:func:`dimension_text_at`), and
    each room's label anchor (in ``plan.rooms`` order)."""

    dimensions: list[tuple[Dimension, float, float]]
    labels: list[np.ndarray]


def layout_texts(
    plan: Floorplan,
    label_size: Callable[[Room], tuple[tuple[float, float], tuple[float, float]]],
    dimension_size: Callable[[Dimension], tuple[float, float]] | None = None,
    gap_m: float = GAP_M,
) -> TextLayout:
    """The texts of ``plan`` placed clear of the doors' swings: the wall dimensions first (a text of
    ``dimension_size(d)`` = (length, height) metres, centred on its line; None: no dimensions), then the
    labels clear of the doors and of those texts (``label_size(room)`` = ((width, height), the box's
    centre from the anchor)); ``gap_m`` of air is kept around each."""
    doors = union_all(door_areas(plan))
    dimensions, boxes = [], []
    if dimension_size is not None:
        walls = room_dimensions(plan)
        sizes = [dimension_size(dimension) for dimension in walls]
        places = [dimension_text_at(d, *size, doors, gap_m) for d, size in zip(walls, sizes)]
        # the texts a swing pushed off their middle go second, clear of the texts left in place as well
        moved = [k for k, place in enumerate(places) if place != (0.5, 0.0)]
        boxes = [_dimension_box(walls[k], *sizes[k], *places[k]) for k in range(len(walls)) if k not in moved]
        for k in moved:
            places[k] = dimension_text_at(walls[k], *sizes[k], union_all([doors, *boxes]), gap_m)
            boxes.append(_dimension_box(walls[k], *sizes[k], *places[k]))
        dimensions = [(d, *place) for d, place in zip(walls, places)]
    clear = union_all([doors, *boxes])
    labels = []
    for room in plan.rooms:
        size, offset = label_size(room)
        labels.append(label_anchor(room, size, clear, offset, gap_m))
    return TextLayout(dimensions, labels)


def _dimension_box(dimension: Dimension, length: float, height: float, at: float, across: float) -> Polygon:
    line = dimension.line
    d = line[1] - line[0]
    left = np.array([-d[1], d[0]]) / max(float(np.linalg.norm(d)), 1e-12)
    return text_box(line[0] + at * d + across * left, length, height, float(np.degrees(np.arctan2(d[1], d[0]))))
