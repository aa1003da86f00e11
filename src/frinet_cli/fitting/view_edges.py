"""Open edges that the other views agree on, as lines of the arrangement.

Where no wall supports an edge, the arrangement has only the network's line (``arrangement.network_edges``),
and only the plan's own view drew it. A wall that the scan missed between two rooms then leaves no line
to split them, whenever the plan's own pass merged them, however many of the turned and mirrored views
split them. Each view draws such an edge a few centimetres from the others, so their edges are grouped
by line (parallel within ``_SAME_ANGLE_DEG``, within ``_SAME_OFFSET_M``, overlapping along it). A group
that at least ``view_edge_quorum`` of the other views drew, on a line the plan's own rooms do not
already have, joins the arrangement once: at the median of its members' lines, extended like any open
edge. The selection still decides whether a room follows it; this only makes the split possible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from shapely import LineString, Polygon
from shapely.geometry.polygon import orient

from frinet_cli.fitting.arrangement import WallLine, edge_supported
from frinet_cli.fitting.config import FitConfig

_SAME_ANGLE_DEG = 3.0
_SAME_OFFSET_M = 0.5  # the views place a line the scan does not show this far apart (narrower than a room)
_OVERLAP = 0.5  # of the shorter edge, along the line
_MIN_EDGE_M = 1.0  # shorter open edges are the network's corner noise, not a wall's line


@dataclass
class _Edge:
    view: int
    angle: float  # of the undirected line, in [0, pi)
    offset: float  # n . p on the line, n = (-sin, cos) of ``angle``
    start: float  # along the line's direction (cos, sin)
    end: float


@dataclass
class _Group:
    members: list[_Edge] = field(default_factory=list)

    @property
    def first(self) -> _Edge:
        return self.members[0]


def agreed_open_edges(
    other_views: list[list[Polygon]], own_rooms: list[Polygon], lines: list[WallLine], config: FitConfig
) -> list[LineString]:
    """One segment per line that enough of ``other_views`` (each a list of room polygons, world metres)
    draw with no wall under it, and that no edge of ``own_rooms`` lies on already."""
    if config.view_edge_quorum <= 0 or not other_views:
        return []
    needed = max(1, math.ceil(config.view_edge_quorum * len(other_views)))
    groups: list[_Group] = []
    edges = [e for view, rooms in enumerate(other_views) for e in _open_edges(rooms, view, lines, config)]
    for edge in sorted(edges, key=lambda e: e.start - e.end):  # longest first: they anchor the groups
        group = next((g for g in groups if _same_line(g.first, edge)), None)
        if group is None:
            groups.append(_Group([edge]))
        else:
            group.members.append(edge)
    own = _all_edges(own_rooms, view=-1)
    out = []
    for group in groups:
        if len({e.view for e in group.members}) < needed:
            continue
        line = _median(group.members)
        if any(_same_line(line, e) for e in own):
            continue
        direction = np.array([math.cos(line.angle), math.sin(line.angle)])
        normal = np.array([-direction[1], direction[0]])
        a = line.offset * normal + (line.start - config.extend_m) * direction
        b = line.offset * normal + (line.end + config.extend_m) * direction
        out.append(LineString([a, b]))
    return out


def _open_edges(rooms: list[Polygon], view: int, lines: list[WallLine], config: FitConfig) -> list[_Edge]:
    edges = []
    for polygon in rooms:
        ring = np.asarray(orient(polygon, 1.0).exterior.coords)
        for a, b in zip(ring[:-1], ring[1:]):
            length = float(np.linalg.norm(b - a))
            if length < _MIN_EDGE_M:
                continue
            unit = (b - a) / length
            inward = np.array([-unit[1], unit[0]])  # counter-clockwise ring: the room is on the left
            if not edge_supported(a, b, inward, lines, config):
                edges.append(_edge(a, b, view))
    return edges


def _all_edges(rooms: list[Polygon], view: int) -> list[_Edge]:
    out = []
    for polygon in rooms:
        ring = np.asarray(polygon.exterior.coords)
        out.extend(_edge(a, b, view) for a, b in zip(ring[:-1], ring[1:]) if np.linalg.norm(b - a) > 1e-6)
    return out


def _edge(a: np.ndarray, b: np.ndarray, view: int) -> _Edge:
    angle = math.atan2(b[1] - a[1], b[0] - a[0]) % math.pi
    direction = np.array([math.cos(angle), math.sin(angle)])
    normal = np.array([-direction[1], direction[0]])
    start, end = sorted((float(a @ direction), float(b @ direction)))
    return _Edge(view, angle, float(a @ normal), start, end)


def _same_line(reference: _Edge, edge: _Edge) -> bool:
    turn = abs(reference.angle - edge.angle)
    turn = min(turn, math.pi - turn)
    if turn > math.radians(_SAME_ANGLE_DEG):
        return False
    # the edge's middle, measured in the reference's frame (the angles may have wrapped around pi)
    direction = np.array([math.cos(reference.angle), math.sin(reference.angle)])
    normal = np.array([-direction[1], direction[0]])
    own = np.array([math.cos(edge.angle), math.sin(edge.angle)])
    own_normal = np.array([-own[1], own[0]])
    ends = [edge.offset * own_normal + t * own for t in (edge.start, edge.end)]
    middle = (ends[0] + ends[1]) / 2
    if abs(float(middle @ normal) - reference.offset) > _SAME_OFFSET_M:
        return False
    lo, hi = sorted(float(p @ direction) for p in ends)
    overlap = min(hi, reference.end) - max(lo, reference.start)
    return overlap >= _OVERLAP * min(hi - lo, reference.end - reference.start)


def _median(members: list[_Edge]) -> _Edge:
    """The members' median line, in the first (longest) member's frame."""
    reference = members[0]
    direction = np.array([math.cos(reference.angle), math.sin(reference.angle)])
    normal = np.array([-direction[1], direction[0]])
    turns, offsets, starts, ends = [], [], [], []
    for edge in members:
        own = np.array([math.cos(edge.angle), math.sin(edge.angle)])
        own_normal = np.array([-own[1], own[0]])
        points = [edge.offset * own_normal + t * own for t in (edge.start, edge.end)]
        along = sorted(float(p @ direction) for p in points)
        turn = (edge.angle - reference.angle + math.pi / 2) % math.pi - math.pi / 2
        turns.append(turn)
        offsets.append(float(((points[0] + points[1]) / 2) @ normal))
        starts.append(along[0])
        ends.append(along[1])
    angle = (reference.angle + float(np.median(turns))) % math.pi
    # the median offset is measured at the members' middles; on the turned line it is kept at that middle
    middle_t = (float(np.median(starts)) + float(np.median(ends))) / 2
    centre = float(np.median(offsets)) * normal + middle_t * direction
    new_direction = np.array([math.cos(angle), math.sin(angle)])
    new_normal = np.array([-new_direction[1], new_direction[0]])
    half = (float(np.median(ends)) - float(np.median(starts))) / 2
    mid_t = float(centre @ new_direction)
    return _Edge(-1, angle, float(centre @ new_normal), mid_t - half, mid_t + half)
