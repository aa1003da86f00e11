"""Rooms that no wall divides are one room: the open-plan rule.

The network has seen kitchens only behind walls, so on an open-plan flat it cuts the living room where a
wall would usually stand, and the selection keeps the cut: both pieces agree with the network and the
cut costs no more than the network's term gains. A boundary between two chosen rooms is kept only where
the scan shows a wall along most of it; otherwise the rooms merge (their union, with the wall-thick gap
that a stub's or a counter's lines leave between them filled).

What counts as a wall along a boundary (its two sides measured separately, within ``open_merge_gap_m``
of each other):

* a scanned face parallel to it, within the gap, at least ``open_wall_min_height_m`` tall (a counter's,
  a peninsula's side or a sofa's back is not; a stub of wall is, over its own length). Its top is not
  asked to reach the walls' tops: where rooms' ceilings differ, or facades outside raise the walls' tops,
  real walls stay below them, and a wall whose upper stretch the scan lost keeps its lower part. Faces
  without heights all count;
* a hidden wall's face (the gap a wall leaves in the floor and the ceiling: it stands floor to ceiling),
  also one the fitting left out because a low stretch of face was scanned along it;
* a door or a window measured in a wall there (the wall's frame around it: the rooms it joins are two).

Only a scan's evidence is asked: walls found in an image (no heights, no doors, no hidden walls) leave
too much of a real boundary uncovered. The price is a wall the scan lost along most of the boundary
that the floor and the ceiling did not show either (generator 2's missing walls): its two rooms become
one (docs/fitting.md, *The open-plan rule*).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import shapely
from shapely import Polygon

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.openings import Opening
from frinet_cli.fitting.arrangement import merged_intervals
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.selection import Hypothesis
from frinet_cli.fitting.simplify import simplify_outline

_PARALLEL_COS = float(np.cos(np.radians(15.0)))  # a face this parallel to a boundary piece runs along it


def open_groups(
    rooms: Sequence[Polygon], faces: Sequence[WallFace], hidden: Sequence[WallFace],
    openings: Sequence[Opening], config: FitConfig,
) -> list[list[int]]:  # fmt: skip
    """The rooms in groups (indices, each group sorted, singletons included): two neighbouring rooms whose
    shared boundary has a wall or an opening along less than ``open_merge_max_wall`` of it are in one
    group. ``faces``: the scanned faces the fitting uses; ``hidden``: the hidden walls' faces it kept."""
    parent = list(range(len(rooms)))
    if config.open_merge_max_wall <= 0 or len(rooms) < 2:
        return [[i] for i in parent]

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    walls = _wall_segments(faces, hidden, openings, config)
    tree = shapely.STRtree(list(rooms))
    for a, room in enumerate(rooms):
        for b in tree.query(room.buffer(config.open_merge_gap_m, join_style="mitre")):
            b = int(b)
            if b <= a or root(a) == root(b):
                continue
            if wall_fraction(room, rooms[b], walls, config) < config.open_merge_max_wall:
                parent[root(b)] = root(a)
    groups: dict[int, list[int]] = {}
    for i in range(len(rooms)):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values())


def wall_fraction(a: Polygon, b: Polygon, walls: np.ndarray, config: FitConfig) -> float:
    """The fraction of the boundary between ``a`` and ``b`` (each one's outline within the gap of the
    other) that ``walls`` (segments, rows ``x0, y0, x1, y1``) run along; 1 where the rooms share less than
    ``open_merge_min_m`` of outline (they only touch, at a corner or across a doorway's jamb)."""
    pieces = [_near(a, b, config.open_merge_gap_m), _near(b, a, config.open_merge_gap_m)]
    total = sum(float(np.linalg.norm(s[2:] - s[:2])) for side in pieces for s in side)
    if total < 2 * config.open_merge_min_m:
        return 1.0
    covered = sum(_covered(s, walls, config.open_merge_gap_m) for side in pieces for s in side)
    return covered / total


def merged_outline(polygons: Sequence[Polygon], gap: float) -> Polygon:
    """The union of ``polygons`` with the strips between them (up to ``gap`` wide) filled: only the parts
    of a closing that touch two of them, so that the merged room's other notches stay as they were."""
    union = shapely.union_all(list(polygons))
    radius = gap / 2 + 1e-3
    closed = union.buffer(radius, join_style="mitre").buffer(-radius, join_style="mitre")
    fill = [part for part in shapely.get_parts(closed.difference(union))
            if sum(part.distance(p) < 1e-6 for p in polygons) >= 2]  # fmt: skip
    merged = shapely.union_all([union, *fill]).buffer(0)
    if merged.geom_type != "Polygon":  # the rooms did not meet after all: keep the largest
        merged = max(shapely.get_parts(merged), key=lambda p: p.area)
    return Polygon(merged.exterior).simplify(1e-4)


def _wall_segments(faces, hidden, openings, config: FitConfig) -> np.ndarray:
    """What may divide two rooms, as segments: faces at least ``open_wall_min_height_m`` tall (or without
    heights), hidden walls' faces, openings."""
    tall = [f for f in faces if f.z_max <= f.z_min or f.z_max - f.z_min >= config.open_wall_min_height_m]
    rows = [[*f.start, *f.end] for f in (*tall, *hidden)] + [[*o.start, *o.end] for o in openings]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def _near(room: Polygon, other: Polygon, gap: float) -> list[np.ndarray]:
    """The straight pieces of ``room``'s outline within ``gap`` of ``other``, as rows x0, y0, x1, y1."""
    near = room.exterior.intersection(other.buffer(gap, join_style="mitre"))
    out = []
    for line in shapely.get_parts(shapely.line_merge(near) if not near.is_empty else near):
        coords = shapely.get_coordinates(line)
        out += [np.concatenate([p, q]) for p, q in zip(coords[:-1], coords[1:]) if np.linalg.norm(q - p) > 1e-6]
    return out


def _covered(piece: np.ndarray, walls: np.ndarray, gap: float) -> float:
    """How much of ``piece`` the parallel ``walls`` within ``gap`` of its line run along."""
    if not len(walls):
        return 0.0
    start, length = piece[:2], float(np.linalg.norm(piece[2:] - piece[:2]))
    u = (piece[2:] - start) / length
    normal = np.array([-u[1], u[0]])
    p, q = walls[:, :2] - start, walls[:, 2:] - start
    d = q - p
    lengths = np.linalg.norm(d, axis=1)
    parallel = np.abs(d @ u) >= _PARALLEL_COS * np.maximum(lengths, 1e-12)
    close = (np.abs(p @ normal) <= gap) & (np.abs(q @ normal) <= gap)
    t0, t1 = np.minimum(p @ u, q @ u), np.maximum(p @ u, q @ u)
    keep = parallel & close & (t1 > 0) & (t0 < length)
    intervals = list(zip(np.clip(t0[keep], 0, length).tolist(), np.clip(t1[keep], 0, length).tolist()))
    return sum(hi - lo for lo, hi in merged_intervals(intervals))


def merge_open_rooms(
    chosen: list[Hypothesis], faces: Sequence[WallFace], evidence: SceneEvidence, walls: shapely.Geometry,
    config: FitConfig,
) -> list[Hypothesis]:  # fmt: skip
    """The chosen rooms with each group of :func:`open_groups` merged into one: the first network room's
    (the best-scored one's score), its support measured again on ``walls`` (the scanned faces, buffered).
    ``faces``: the faces the fitting uses (the hidden walls' among them are taken from ``evidence``)."""
    if not config.open_plan or evidence.source != "scan":
        # walls found in an image have no heights, no doors and no hidden walls to fill a door's or a lost
        # stretch's gap along a boundary: fitted to the images, the rule merged real rooms (docs/fitting.md)
        return chosen
    # every hidden wall counts, also one the fitting left out where a low stretch of face was scanned along
    # it (a wall whose upper part the scan lost): the floor and the ceiling both stop at it, as at no counter
    hidden = [f for f in evidence.hidden_faces if f.length >= config.hidden_wall_min_m > 0]
    found = set(evidence.hidden_faces)
    scanned = [f for f in faces if f not in found]
    groups = open_groups([h.polygon for h in chosen], scanned, hidden, evidence.openings, config)
    if len(groups) == len(chosen):
        return chosen
    out = []
    for group in groups:
        members = [chosen[i] for i in group]
        if len(members) == 1:
            out.append(members[0])
            continue
        polygon = simplify_outline(merged_outline([h.polygon for h in members], config.open_merge_gap_m), config)
        seen = [h for h in members if h.network_room is not None]
        first = min(seen, key=lambda h: h.network_room) if seen else max(members, key=lambda h: h.polygon.area)
        scores = [h.network_score for h in members if h.network_score is not None]
        outline = polygon.exterior
        support = outline.intersection(walls).length / outline.length if outline.length else 0.0
        out.append(replace(first, cells=frozenset().union(*(h.cells for h in members)), polygon=polygon,
                           network_score=max(scores) if scores else None, support=float(support),
                           weight=sum(h.weight for h in members)))  # fmt: skip
    return out
