"""Open edges that the other views agree on, as lines of the arrangement.

Where no wall supports an edge, the arrangement has only the network's line (``arrangement.network_edges``),
and only the plan's own view drew it. A wall that the scan missed between two rooms then leaves no line
to split them, whenever the plan's own pass merged them, however many of the turned and mirrored views
split them. Each view draws such an edge a few centimetres from the others, so their edges are grouped
by line (parallel within ``view_edge_angle_deg``, within ``view_edge_offset_m``, overlapping along it). A group
that at least ``view_edge_quorum`` of the other views drew, on a line the plan's own rooms do not
already have, joins the arrangement once: at the median of its members' lines, extended like any open
edge. The selection still decides whether a room follows it; this only makes the split possible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely import LineString, Polygon

from frinet_cli.fitting.arrangement import WallLine, edge_supported, room_edges
from frinet_cli.fitting.config import FitConfig


@dataclass
class _Edge:
    view: int
    angle: float  # of the undirected line, in [0, pi)
    offset: float  # n . p on the line, n the normal of ``_axes(angle)``
    start: float  # along the line's direction
    end: float

    def ends(self) -> list[np.ndarray]:
        direction, normal = _axes(self.angle)
        return [self.offset * normal + t * direction for t in (self.start, self.end)]


def agreed_open_edges(
    other_views: list[list[Polygon]], own_rooms: list[Polygon], lines: list[WallLine], config: FitConfig
) -> list[LineString]:
    """One segment per line that enough of ``other_views`` (each a list of room polygons, world metres)
    draw with no wall under it, and that no edge of ``own_rooms`` lies on already."""
    if config.view_edge_quorum <= 0 or not other_views:
        return []
    needed = max(1, math.ceil(config.view_edge_quorum * len(other_views)))
    groups: list[list[_Edge]] = []  # each anchored by its first (longest) edge
    edges = [e for view, rooms in enumerate(other_views) for e in _open_edges(rooms, view, lines, config)]
    for edge in sorted(edges, key=lambda e: e.start - e.end):
        group = next((g for g in groups if _same_line(g[0], edge, config)), None)
        if group is None:
            groups.append([edge])
        else:
            group.append(edge)
    own = _all_edges(own_rooms)
    out = []
    for group in groups:
        if len({e.view for e in group}) < needed:
            continue
        line = _median(group)
        if any(_same_line(line, e, config) for e in own):
            continue
        direction, normal = _axes(line.angle)
        a = line.offset * normal + (line.start - config.extend_m) * direction
        b = line.offset * normal + (line.end + config.extend_m) * direction
        out.append(LineString([a, b]))
    return out


def _open_edges(rooms: list[Polygon], view: int, lines: list[WallLine], config: FitConfig) -> list[_Edge]:
    return [
        _edge(a, b, view)
        for polygon in rooms
        for a, b, length, _, inward in room_edges(polygon)
        if length >= config.view_edge_min_m and not edge_supported(a, b, inward, lines, config)
    ]


def _all_edges(rooms: list[Polygon]) -> list[_Edge]:
    return [_edge(a, b, -1) for polygon in rooms for a, b, *_ in room_edges(polygon)]


def _axes(angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The line's direction and its normal (the direction turned a quarter counter-clockwise)."""
    return np.array([math.cos(angle), math.sin(angle)]), np.array([-math.sin(angle), math.cos(angle)])


def _edge(a: np.ndarray, b: np.ndarray, view: int) -> _Edge:
    angle = math.atan2(b[1] - a[1], b[0] - a[0]) % math.pi
    direction, normal = _axes(angle)
    start, end = sorted((float(a @ direction), float(b @ direction)))
    return _Edge(view, angle, float(a @ normal), start, end)


def _same_line(reference: _Edge, edge: _Edge, config: FitConfig) -> bool:
    turn = abs(reference.angle - edge.angle)
    if min(turn, math.pi - turn) > math.radians(config.view_edge_angle_deg):
        return False
    # measured in the reference's frame: the two angles may lie either side of 0 = pi
    direction, normal = _axes(reference.angle)
    ends = edge.ends()
    if abs(float(((ends[0] + ends[1]) / 2) @ normal) - reference.offset) > config.view_edge_offset_m:
        return False
    lo, hi = sorted(float(p @ direction) for p in ends)
    overlap = min(hi, reference.end) - max(lo, reference.start)
    return overlap >= config.view_edge_overlap * min(hi - lo, reference.end - reference.start)


def _median(members: list[_Edge]) -> _Edge:
    """The members' median line: median turn from the first member's line, median offset of their middles
    and median ends along it (the turns are a few degrees at most)."""
    reference = members[0]
    direction, normal = _axes(reference.angle)
    turns, offsets, starts, ends = [], [], [], []
    for edge in members:
        points = edge.ends()
        along = sorted(float(p @ direction) for p in points)
        turns.append((edge.angle - reference.angle + math.pi / 2) % math.pi - math.pi / 2)
        offsets.append(float(((points[0] + points[1]) / 2) @ normal))
        starts.append(along[0])
        ends.append(along[1])
    start, end = float(np.median(starts)), float(np.median(ends))
    centre = float(np.median(offsets)) * normal + (start + end) / 2 * direction
    angle = (reference.angle + float(np.median(turns))) % math.pi
    new_direction, new_normal = _axes(angle)
    middle = float(centre @ new_direction)
    return _Edge(-1, angle, float(centre @ new_normal), middle - (end - start) / 2, middle + (end - start) / 2)
