"""Two rules every fitted plan keeps: rooms of one storey do not overlap, and a room's stated area is the
area drawn.

A room is a simple polygon (:class:`~frinet_cli.core.floorplan.Room`): writers draw its exterior ring.
A polygon with holes would be drawn filled while ``area_m2`` (the polygon's area) leaves the holes out.
Such rooms arise where a room's outline, cut by the rooms placed before it
(:func:`~frinet_cli.fitting.selection.without_overlaps`), keeps those rooms as holes: the band of outer
wall cells around the real rooms, proposed by the walls as a room of its own, became one room drawn over
all of them (33.47 m² drawn, 6.17 m² stated, on one rotated test scan).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import shapely
from shapely import Polygon

from frinet_cli.core.floorplan import Floorplan, Room


@dataclass(frozen=True)
class PlanRules:
    max_overlap_m2: float = 0.1  # two rooms may share at most this much area (the outlines' rounding)
    area_tolerance_m2: float = 0.01  # a hole this small is filled: the stated area changes by no more


def plan_to_rules(plan: Floorplan, rules: PlanRules = PlanRules()) -> tuple[Floorplan, int]:
    """:func:`drawn_as_stated` on a plan's rooms: the same plan when they keep the rules already."""
    rooms, dropped = drawn_as_stated(plan.rooms, rules)
    unchanged = len(rooms) == len(plan.rooms) and all(a is b for a, b in zip(rooms, plan.rooms))
    return (plan if unchanged else replace(plan, rooms=rooms)), dropped


def drawn_as_stated(rooms: list[Room], rules: PlanRules = PlanRules()) -> tuple[list[Room], int]:
    """``rooms`` with every polygon simple and no two overlapping by more than ``rules.max_overlap_m2``;
    and how many rooms were dropped. A room whose holes hold other rooms (a band around them) is dropped;
    a hole that holds no room (a column, a shaft) is filled, the room's area with it. Where a room
    still overlaps one kept before it, the later room loses the shared part, or is dropped when that
    would leave it in pieces or holed. Kept rooms are renumbered in order."""
    kept: list[Room] = []
    dropped = 0
    for room in rooms:
        polygon = _filled(room.polygon, [r.polygon for r in rooms if r is not room], rules)
        if polygon is not None:
            polygon = _clear_of(polygon, [r.polygon for r in kept], rules)
        if polygon is None:
            dropped += 1
            continue
        kept.append(replace(room, polygon=polygon) if polygon is not room.polygon else room)
    return [_numbered(room, index) for index, room in enumerate(kept)], dropped


def _filled(polygon: Polygon, others: list[Polygon], rules: PlanRules) -> Polygon | None:
    """The polygon without holes; None for one whose holes hold other rooms."""
    if not polygon.interiors:
        return polygon
    holes = [Polygon(ring) for ring in polygon.interiors]
    if others:
        inside = shapely.union_all(others)
        if any(hole.intersection(inside).area > rules.max_overlap_m2 for hole in holes):
            return None
    return Polygon(polygon.exterior)


def _clear_of(polygon: Polygon, kept: list[Polygon], rules: PlanRules) -> Polygon | None:
    """The polygon less the kept rooms it overlaps by more than the rules allow; None when that leaves
    pieces (its largest part would misstate it) or holes."""
    overlapping = [other for other in kept if polygon.intersection(other).area > rules.max_overlap_m2]
    if not overlapping:
        return polygon
    rest = polygon.difference(shapely.union_all(overlapping))
    if rest.geom_type != "Polygon" or rest.is_empty or rest.interiors:
        return None
    return rest


def _numbered(room: Room, index: int) -> Room:
    if room.id == index:
        return room
    default = room.label == f"room {room.id + 1}"
    return replace(room, id=index, label=f"room {index + 1}" if default else room.label)
