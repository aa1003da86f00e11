"""Doors and windows: segments on a wall's centre line in world metres, with their heights and rooms.

An opening is measured from the scan (:mod:`frinet_cli.pointcloud.openings`): its two edges along the
wall, its sill and head above the floor, the wall's thickness and the facing of the face it was seen on.
Which rooms it joins is decided against the final room polygons by :func:`attach_openings`, because
the rooms only exist after the model and the fitting stage.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from shapely import Point

KINDS = ("door", "window")
OUTSIDE = -1  # the room id of the outside, for an entrance door or a window
OPENING_COLUMNS = ("kind", "x0", "y0", "x1", "y1", "nx", "ny", "thickness", "sill", "head", "faces")


@dataclass(frozen=True)
class Opening:
    """A door (or a wide opening: floor to head) or a window (sill to head) in one wall.

    ``start``/``end`` lie on the wall's centre line; ``normal`` is horizontal and unit, pointing into the
    room the opening was (first) seen from; ``sill`` and ``head`` are metres above the floor (a door's
    sill is 0); ``faces`` says from how many faces of the wall the scan saw it (1 or 2); ``rooms`` are
    the room ids on the ``normal`` side and on the other side (:data:`OUTSIDE` for none), once attached.
    """

    kind: str
    start: tuple[float, float]
    end: tuple[float, float]
    normal: tuple[float, float]
    thickness: float
    sill: float
    head: float
    faces: int = 1
    rooms: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"an opening is a door or a window, not {self.kind!r}")

    @property
    def width(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def centre(self) -> np.ndarray:
        return (np.asarray(self.start) + np.asarray(self.end)) / 2

    @property
    def segment(self) -> np.ndarray:
        return np.array([self.start, self.end], dtype=np.float64)

    def row(self) -> list[float]:
        return [float(KINDS.index(self.kind)), *self.start, *self.end, *self.normal, self.thickness, self.sill,
                self.head, float(self.faces)]  # fmt: skip

    @classmethod
    def from_row(cls, row) -> Opening:
        kind, x0, y0, x1, y1, nx, ny, thickness, sill, head, faces = (float(v) for v in row)
        return cls(KINDS[int(kind)], (x0, y0), (x1, y1), (nx, ny), thickness, sill, head, int(faces))


def openings_to_array(openings: list[Opening]) -> np.ndarray:
    return np.array([o.row() for o in openings], dtype=np.float64).reshape(-1, len(OPENING_COLUMNS))


def openings_from_array(rows: np.ndarray) -> list[Opening]:
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(OPENING_COLUMNS) or not np.isfinite(rows).all():
        raise ValueError(f"openings must be a finite (K, {len(OPENING_COLUMNS)}) array, got {rows.shape}")
    if not np.isin(rows[:, 0], range(len(KINDS))).all():
        raise ValueError("an opening's kind code must be 0 (door) or 1 (window)")
    return [Opening.from_row(r) for r in rows]


def attach_openings(openings: list[Opening], rooms, reach: float = 0.25) -> list[Opening]:
    """Each opening with the ids of the rooms it joins: the room polygons found just beyond the wall's
    faces on either side (``reach`` metres past half the thickness, within ``reach`` of the probe, since
    fitted polygons sit on the faces but predicted ones may stop short). A door gets its two rooms (or a
    room and :data:`OUTSIDE`); a window gets its room and the outside. An opening with no room on either
    side is left out: nothing in the plan would hold it."""
    attached = []
    for opening in openings:
        normal = np.asarray(opening.normal)
        sides = []
        for sign in (1.0, -1.0):
            probe = Point(opening.centre + sign * (opening.thickness / 2 + reach) * normal)
            sides.append(_room_at(probe, rooms, reach))
        if sides == [OUTSIDE, OUTSIDE]:
            continue
        if opening.kind == "window":
            sides = [next(s for s in sides if s != OUTSIDE), OUTSIDE]
        attached.append(replace(opening, rooms=tuple(sides)))
    return attached


def _room_at(probe: Point, rooms, reach: float) -> int:
    """The id of the room containing ``probe``, or of the nearest within ``reach``, else the outside."""
    best, best_distance = OUTSIDE, reach
    for room in rooms:
        distance = room.polygon.distance(probe)
        if distance == 0.0:
            return room.id
        if distance < best_distance:
            best, best_distance = room.id, distance
    return best
