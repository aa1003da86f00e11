"""Plan annotations as geometry in metres, shared by the DXF, SVG and preview writers.

* **Door**: the conventional leaf and swing: the leaf drawn open at 90 degrees from its hinge (the
  opening's start, on the face of the room it was seen from) and the quarter arc its free end sweeps
  back to the closed position at the opening's end.
* **Window**: a double line in the wall (the glass), a quarter of the wall's thickness each side of
  its centre line, closed by the two jambs across the thickness.
* **Dimensions**: each room wall's length, measured along the wall and drawn just inside the room (a
  wall shared by two rooms gets one dimension in each), and the plan's overall extent, below and left of
  it.
* **Scale bar**: a round length (1, 2 or 5 times a power of ten) near a fifth of the plan's width.
* **Wall solids**: the walls as a drawing shows them, cut through: the union of their bodies less the
  rooms and less each door's and window's opening (a window's glass is drawn in the gap).

Writers scale these metres to their output unit at their own edge.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from shapely import LineString, Polygon, union_all

from frinet_cli.core import Floorplan
from frinet_cli.core.openings import Opening
from frinet_cli.core.walls import Wall

MIN_DIMENSIONED_WALL_M = 0.3  # shorter edges (polygon jogs) get no dimension: it would only clutter
DIMENSION_INSET_M = 0.3  # a wall's dimension line lies this far inside its room
EXTENT_OFFSET_M = 0.7  # the overall dimensions lie this far outside the plan's bounding box
ARC_SEGMENTS = 16  # straight pieces of a swing arc where a format has no arcs of its own (SVG Tiny, PNG)


@dataclass(frozen=True)
class DoorSymbol:
    hinge: np.ndarray  # (2,) the arc's centre
    leaf: np.ndarray  # (2, 2) hinge -> the open leaf's free end
    radius: float
    start_angle_deg: float  # the arc, counter-clockwise from start to end angle
    end_angle_deg: float
    closed: np.ndarray  # (2,) where the free end meets the wall when the door is shut

    def arc_points(self, segments: int = ARC_SEGMENTS) -> np.ndarray:
        angles = np.radians(np.linspace(self.start_angle_deg, self.end_angle_deg, segments + 1))
        return self.hinge + self.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


@dataclass(frozen=True)
class Dimension:
    """A measured distance: from ``start`` to ``end``, drawn ``offset`` metres to their left."""

    start: np.ndarray
    end: np.ndarray
    offset: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    @property
    def line(self) -> np.ndarray:
        """The dimension line: the measured segment moved ``offset`` to its left."""
        d = (self.end - self.start) / max(self.length, 1e-12)
        shift = self.offset * np.array([-d[1], d[0]])
        return np.array([self.start + shift, self.end + shift])


def door_symbol(opening: Opening) -> DoorSymbol:
    start, end = np.asarray(opening.start), np.asarray(opening.end)
    normal = np.asarray(opening.normal)
    face = normal * opening.thickness / 2  # the symbol sits on the face of the room the door was seen from
    hinge, closed = start + face, end + face
    width = opening.width
    leaf_end = hinge + normal * width
    along = np.degrees(np.arctan2(*(end - start)[::-1]))
    swing = np.degrees(np.arctan2(normal[1], normal[0]))
    # the arc runs between the leaf (open) and the wall (shut), the short way round
    a0, a1 = (swing, along) if (along - swing) % 360 <= 180 else (along, swing)
    a1 = a0 + (a1 - a0) % 360
    return DoorSymbol(hinge, np.array([hinge, leaf_end]), width, float(a0), float(a1), closed)


def window_lines(opening: Opening) -> list[np.ndarray]:
    """The glass's double line and the two jambs, as (2, 2) segments."""
    start, end = np.asarray(opening.start), np.asarray(opening.end)
    normal = np.asarray(opening.normal)
    glass = normal * opening.thickness / 4
    jamb = normal * opening.thickness / 2
    return [
        np.array([start + glass, end + glass]),
        np.array([start - glass, end - glass]),
        np.array([start - jamb, start + jamb]),
        np.array([end - jamb, end + jamb]),
    ]


def room_dimensions(plan: Floorplan) -> list[Dimension]:
    """Every room wall's length, drawn inside the room (rooms are counter-clockwise: inside is left)."""
    out = []
    for room in plan.rooms:
        coords = room.coords
        for a, b in zip(coords, np.roll(coords, -1, axis=0)):
            if np.linalg.norm(b - a) >= MIN_DIMENSIONED_WALL_M:
                out.append(Dimension(a, b, DIMENSION_INSET_M))
    return out


def drawing_bounds(plan: Floorplan) -> tuple[float, float, float, float]:
    """``(min_x, min_y, max_x, max_y)`` of the rooms and the walls' outer faces."""
    boxes = [plan.bounds()] + [wall.body.bounds for wall in plan.walls]
    b = np.array(boxes)
    return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max()))


def extent_dimensions(plan: Floorplan) -> list[Dimension]:
    """The overall width (below the plan) and depth (left of it), over the walls' outer faces, measured
    along the building's own axes: those the preprocess aligned the image to (the transform's yaw), so a
    scan taken at an angle to its x and y is measured along its walls, not across them."""
    if not plan.rooms:
        return []
    yaw = plan.transform.yaw if plan.transform is not None else 0.0
    c, s = np.cos(yaw), np.sin(yaw)

    def aligned(xy):  # world -> the building's axes (u along its width, v its depth)
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], axis=1)

    def world(u: float, v: float) -> np.ndarray:
        return np.array([c * u + s * v, -s * u + c * v])

    points = [room.coords for room in plan.rooms] + [np.asarray(w.body.exterior.coords) for w in plan.walls]
    uv = aligned(np.concatenate(points))
    (min_u, min_v), (max_u, max_v) = uv.min(axis=0), uv.max(axis=0)
    return [
        Dimension(world(max_u, min_v), world(min_u, min_v), EXTENT_OFFSET_M),  # leftwards: offset goes down
        Dimension(world(min_u, min_v), world(min_u, max_v), EXTENT_OFFSET_M),  # upwards: offset goes left
    ]


def scale_bar_length(span_m: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) near a fifth of ``span_m``."""
    target = max(span_m / 5, 1e-6)
    power = 10.0 ** np.floor(np.log10(target))
    return float(max((m * power for m in (1, 2, 5) if m * power <= target), default=power))


def format_length(metres: float, units: str) -> str:
    """A length as plan text in ``units``: centimetres for metres (3.42), whole millimetres, etc."""
    from frinet_cli.writers.units import from_metres

    value = float(from_metres(metres, units))
    decimals = {"m": 2, "cm": 0, "mm": 0, "ft": 2, "in": 1}[units]
    return f"{value:.{decimals}f} {units}"


def wall_solids(plan: Floorplan) -> list[Polygon]:
    """The plan's walls as solid polygons (with holes where they ring a room), in metres: the walls' bodies
    less the rooms and the openings; none for a plan without walls."""
    if not plan.walls:
        return []
    rooms = union_all([room.polygon for room in plan.rooms])
    # A wall between two rooms that touch (a plan never fitted to a scan) lies on both: it is drawn over
    # them; every other wall lies between its rooms and is trimmed to them at the junctions.
    bodies = [wall.body if _on_its_rooms(wall) else wall.body.difference(rooms) for wall in plan.walls
              if wall.length > 1e-6]  # fmt: skip
    solid = union_all(bodies)
    cuts = []
    for wall in plan.walls:
        for opening in wall.openings:
            fitted = in_wall(opening, wall)
            cuts.append(LineString(fitted.segment).buffer(wall.thickness_m / 2 + 0.01, cap_style="flat"))
    solid = solid.difference(union_all(cuts)) if cuts else solid
    parts = [g for g in getattr(solid, "geoms", [solid]) if isinstance(g, Polygon) and g.area > 1e-6]
    return sorted(parts, key=lambda g: -g.area)


def _on_its_rooms(wall: Wall) -> bool:
    return not wall.exterior and wall.thickness_source == "default"


def polygon_rings(polygon: Polygon) -> list[np.ndarray]:
    """A polygon's exterior and then its holes, each ``(k, 2)`` without the closing repeat."""
    return [np.asarray(ring.coords, dtype=np.float64)[:-1] for ring in (polygon.exterior, *polygon.interiors)]


def in_wall(opening: Opening, wall: Wall) -> Opening:
    """``opening`` drawn in ``wall``: its ends moved onto the wall's centre line, the wall's thickness."""
    start, d = np.asarray(wall.start), wall.direction
    ends = [start + float((np.asarray(p) - start) @ d) * d for p in (opening.start, opening.end)]
    return replace(opening, start=tuple(map(float, ends[0])), end=tuple(map(float, ends[1])),
                   thickness=wall.thickness_m)  # fmt: skip


def drawn_openings(plan: Floorplan) -> list[Opening]:
    """The plan's openings as the drawings show them: each in its wall (:func:`in_wall`), as measured where
    no wall holds it."""
    walls = {opening: wall for wall in plan.walls for opening in wall.openings}
    return [in_wall(o, walls[o]) if o in walls else o for o in plan.openings]
