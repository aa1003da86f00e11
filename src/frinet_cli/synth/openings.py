"""Doors between rooms, an entrance, and windows on the facade, as segments on wall centre lines.

Doors follow a spanning tree of the room adjacency, grown from the corridor (or the living room), so
every room can be reached; a few extra doors and wide openings are added between living spaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely import Polygon

_END_CLEARANCE = 0.3  # metres kept between an opening and the wall's ends (room corners, crossing walls)
_LIVING = {"living room", "dining room", "kitchen", "corridor", "studio"}
_WINDOWS = {  # label: (min count, max count, min width, max width)
    "living room": (1, 3, 1.0, 2.8),
    "bedroom": (1, 2, 0.8, 2.0),
    "kitchen": (1, 1, 0.6, 1.6),
    "bathroom": (0, 1, 0.5, 0.8),
    "dining room": (1, 2, 0.8, 2.0),
    "study": (1, 2, 0.8, 1.8),
    "office": (1, 3, 0.8, 2.2),
    "studio": (1, 3, 1.0, 2.4),
    "corridor": (0, 1, 0.6, 1.2),
    "undefined": (0, 2, 0.6, 1.6),
    "laundry room": (0, 1, 0.5, 0.9),
}


@dataclass
class Opening:
    """A door or window: a segment on a wall's centre line, the wall's thickness and a height range."""

    kind: str  # "door" | "window"
    start: np.ndarray  # (2,) metres
    end: np.ndarray
    thickness: float
    bottom: float
    top: float
    rooms: tuple[int, ...]  # the rooms it opens into; -1 is the outside

    @property
    def segment(self) -> np.ndarray:
        return np.stack([self.start, self.end])

    @property
    def width(self) -> float:
        return float(np.linalg.norm(self.end - self.start))


@dataclass
class Segment:
    """A straight piece of wall centre line shared by two cells (or a cell and the outside)."""

    a: np.ndarray
    b: np.ndarray
    thickness: float
    taken: list[tuple[float, float]]  # occupied intervals along the segment, metres from ``a``

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.b - self.a))


def polygon_edges(polygon: Polygon) -> np.ndarray:
    """The exterior ring's edges as an (m, 4) array of ``[ax, ay, bx, by]``."""
    coords = np.asarray(polygon.exterior.coords)
    return np.hstack([coords[:-1], coords[1:]])


def collinear_overlaps(edges: np.ndarray, others: np.ndarray, min_length: float = 0.5, tol: float = 1e-3):
    """Pieces where an edge of ``edges`` runs along an edge of ``others``: (edge index, other index, a, b)."""
    a, b = edges[:, None, :2], edges[:, None, 2:]
    c, d = others[None, :, :2], others[None, :, 2:]
    length = np.linalg.norm(b - a, axis=-1)
    u = (b - a) / np.maximum(length, 1e-12)[..., None]
    cross_c = u[..., 0] * (c - a)[..., 1] - u[..., 1] * (c - a)[..., 0]
    cross_d = u[..., 0] * (d - a)[..., 1] - u[..., 1] * (d - a)[..., 0]
    sc = np.sum((c - a) * u, axis=-1)
    sd = np.sum((d - a) * u, axis=-1)
    s0 = np.maximum(0.0, np.minimum(sc, sd))
    s1 = np.minimum(length, np.maximum(sc, sd))
    hit = (np.abs(cross_c) < tol) & (np.abs(cross_d) < tol) & (s1 - s0 >= min_length)
    out = []
    for i, j in zip(*np.nonzero(hit)):
        out.append((int(i), int(j), edges[i, :2] + u[i, 0] * s0[i, j], edges[i, :2] + u[i, 0] * s1[i, j]))
    return out


def place_on(rng, segment: Segment, width: float, near_end: bool = False) -> tuple[float, float] | None:
    """An interval of ``width`` on ``segment`` clear of its ends and of other openings, or None."""
    lo, hi = _END_CLEARANCE + segment.thickness / 2, segment.length - _END_CLEARANCE - segment.thickness / 2
    for _ in range(8):
        if hi - lo < width:
            return None
        if near_end:
            s0 = lo + rng.uniform(0, 0.25) if rng.random() < 0.5 else hi - width - rng.uniform(0, 0.25)
            s0 = float(np.clip(s0, lo, hi - width))
        else:
            s0 = rng.uniform(lo, max(lo, hi - width))
        s1 = s0 + width
        if all(s1 + 0.25 <= t0 or s0 - 0.25 >= t1 for t0, t1 in segment.taken):
            segment.taken.append((s0, s1))
            return s0, s1
    return None


def make_opening(segment: Segment, interval, kind, bottom, top, rooms) -> Opening:
    u = (segment.b - segment.a) / segment.length
    return Opening(
        kind,
        segment.a + u * interval[0],
        segment.a + u * interval[1],
        segment.thickness,
        float(bottom),
        float(top),
        tuple(rooms),
    )


def place_doors(
    rng, labels: list[str], shared: dict[tuple[int, int], list[Segment]], facade: list[list[Segment]], ceiling: float
) -> list[Opening]:
    n = len(labels)
    doors: list[Opening] = []
    hub = next((i for i in range(n) if labels[i] == "corridor"), None)
    if hub is None:
        hub = next((i for i in range(n) if labels[i] == "living room"), 0)
    connected = {hub}
    adjacency = {pair: segs for pair, segs in shared.items() if max(s.length for s in segs) >= 1.4}
    used_pairs = set()
    while len(connected) < n:
        options = []
        for (i, j), _ in adjacency.items():
            if (i in connected) != (j in connected):
                inside, outside = (i, j) if i in connected else (j, i)
                options.append((_door_preference(labels[inside], labels[outside]) + rng.random(), inside, outside))
        if not options:
            break  # an enclosed room nobody can reach: real flats have these rarely, keep it closed
        options.sort(reverse=True)
        placed = False
        for _, inside, outside in options:
            door = _door_between(rng, labels, adjacency[_key(inside, outside)], inside, outside, ceiling)
            if door is not None:
                doors.append(door)
                connected.add(outside)
                used_pairs.add(_key(inside, outside))
                placed = True
                break
        if not placed:
            break
    for pair, segs in adjacency.items():  # a few second doors and open passages between living spaces
        if pair in used_pairs:
            continue
        both_living = labels[pair[0]] in _LIVING and labels[pair[1]] in _LIVING
        if rng.random() < (0.3 if both_living else 0.06):
            door = _door_between(rng, labels, segs, pair[0], pair[1], ceiling)
            if door is not None:
                doors.append(door)
    entrance_rooms = [i for i in range(n) if labels[i] in ("corridor", "living room") and facade[i]] or [
        i for i in range(n) if facade[i]
    ]
    if entrance_rooms:
        room = entrance_rooms[rng.integers(len(entrance_rooms))]
        segment = max(facade[room], key=lambda s: s.length)
        interval = place_on(rng, segment, rng.uniform(0.85, 1.0), near_end=rng.random() < 0.5)
        if interval is not None:
            doors.append(
                make_opening(segment, interval, "door", 0.0, min(rng.uniform(2.0, 2.2), ceiling - 0.1), (room, -1))
            )
    return doors


def place_windows(rng, labels: list[str], facade: list[list[Segment]], ceiling: float) -> list[Opening]:
    windows = []
    for room, label in enumerate(labels):
        if label not in _WINDOWS or not facade[room]:
            continue
        lo_count, hi_count, lo_width, hi_width = _WINDOWS[label]
        count = int(rng.integers(lo_count, hi_count + 1))
        segments = sorted(facade[room], key=lambda s: -s.length)
        for k in range(count):
            segment = segments[k % len(segments)]
            room_for = segment.length - 2 * _END_CLEARANCE - segment.thickness
            width = min(rng.uniform(lo_width, hi_width), room_for)
            if width < lo_width:
                continue
            interval = place_on(rng, segment, width)
            if interval is None:
                continue
            top = min(rng.uniform(2.0, 2.35), ceiling - 0.12)
            sill = rng.uniform(0.4, 1.0) if label != "bathroom" else rng.uniform(1.2, 1.5)
            sill = min(sill, top - 0.4)
            windows.append(make_opening(segment, interval, "window", sill, top, (room, -1)))
    return windows


def _door_between(rng, labels, segments: list[Segment], i: int, j: int, ceiling: float) -> Opening | None:
    wide = labels[i] in _LIVING and labels[j] in _LIVING and rng.random() < 0.35
    for segment in sorted(segments, key=lambda s: -s.length):
        if wide:
            width = rng.uniform(1.2, 2.6)
            top = min(rng.uniform(2.1, 2.4), ceiling - 0.08)
        else:
            width = rng.uniform(0.75, 0.95)
            top = min(rng.uniform(2.0, 2.2), ceiling - 0.1)
        width = min(width, segment.length - 2 * _END_CLEARANCE - segment.thickness)
        if width < 0.7:
            continue
        interval = place_on(rng, segment, width, near_end=not wide and rng.random() < 0.6)
        if interval is not None:
            return make_opening(segment, interval, "door", 0.0, top, (i, j))
    return None


def _door_preference(inside: str, outside: str) -> float:
    if outside == "balcony" and inside in ("living room", "bedroom", "kitchen"):
        return 2.5
    if inside == "corridor":
        return 3.0
    if inside == "living room":
        return 2.0 if outside != "bathroom" else 0.5
    if outside == "bathroom" and inside == "bedroom":
        return 1.5
    return 1.0


def _key(i: int, j: int) -> tuple[int, int]:
    return (i, j) if i < j else (j, i)
