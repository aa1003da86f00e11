"""Open-plan flats (generator 3): a living room with the kitchen and dining open to it, one room.

The flat is partitioned and labelled as usual; then the living room and some of its neighbours
(kitchen and dining first) become one cell, the walls between them are taken away, and the merged
room is non-convex wherever it can be: an L, T or U, or a room that steps around the footprint with no
wall at the step. Short pieces of the removed walls may stay as stubs (partial walls standing out from a
wall, floor to ceiling): the room's ground truth runs along its full walls, past a stub, as it runs past
a column. The kitchen part gets its counters, sometimes an island or a peninsula where the wall was
(:mod:`frinet_cli.synth.open_kitchen`): furniture, never walls.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely import LineString, Point, Polygon, unary_union
from shapely.geometry.polygon import orient

from frinet_cli.synth.partition import Cell, Wall, snap

_NO_MERGE = ("bathroom", "store room", "laundry room", "corridor", "balcony")
_OPEN_FIRST = ("kitchen", "dining room")  # what opens onto a living room; a bedroom only when nothing else does


@dataclass(frozen=True)
class OpenPlan:
    """The open-plan switch: how often, how many cells merge, and what stands in the open room."""

    probability: float = 0.25
    parts: tuple[int, int] = (2, 3)  # cells merged into the living room, itself included
    min_contact: float = 1.2  # metres of shared wall two merged cells need (an opening, not a doorway)
    non_convex_preference: float = 0.9  # choose an L/T/U/step group whenever one exists
    stub_probability: float = 0.5  # of each removed wall: a stub stays at one of its ends
    stub_length: tuple[float, float] = (0.3, 1.0)  # metres out of the wall it stands on
    island_probability: float = 0.5  # a kitchen island where the kitchen part is large enough
    peninsula_probability: float = 0.4  # a counter along the open side, where the wall was
    min_rooms: int = 3  # before the merge


@dataclass
class OpenPlanLayout:
    """What the merge made, in the layout frame: the room, its parts (each original cell, clipped to the
    room), their labels, the removed walls' centre lines and the stubs (centre, half sizes, yaw)."""

    room: int
    parts: list[Polygon]
    labels: list[str]
    removed: list[LineString]
    stubs: list[tuple[np.ndarray, np.ndarray, float]] = field(default_factory=list)
    shape: str = "other"
    island: bool = False  # asked for; the furniture places it where it fits
    peninsula: bool = False

    @property
    def kitchen(self) -> Polygon | None:
        """The kitchen part (the smallest part where no part was labelled kitchen)."""
        for part, label in zip(self.parts, self.labels):
            if label == "kitchen":
                return part
        return min(self.parts[1:], key=lambda p: p.area) if len(self.parts) > 1 else None

    def stub_footprints(self) -> list[Polygon]:
        out = []
        for centre, half, yaw in self.stubs:
            u, v = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
            hu, hv = u * half[0], v * half[1]
            out.append(Polygon([centre - hu - hv, centre + hu - hv, centre + hu + hv, centre - hu + hv]))
        return out

    def record(self) -> dict:
        return {
            "room": self.room,
            "shape": self.shape,
            "parts": list(self.labels),
            "removed_wall_m": round(float(sum(line.length for line in self.removed)), 3),
            "stubs": len(self.stubs),
        }


def choose_group(rng, cells: list[Cell], labels: list[str], spec: OpenPlan) -> list[int] | None:
    """Cells to merge: the living room and some neighbours sharing at least ``min_contact`` of wall,
    kitchen and dining first; a non-convex union preferred. None when the living room has no such
    neighbour."""
    living = next((i for i, label in enumerate(labels) if label in ("living room", "studio")), None)
    if living is None:
        return None
    allowed = [i for i, c in enumerate(cells) if c.kind == "room" and labels[i] not in _NO_MERGE]
    size = int(rng.integers(spec.parts[0], spec.parts[1] + 1))
    groups = []
    for _ in range(12):  # a few random growths from the living room; the best kept
        group = [living]
        while len(group) < size:
            frontier = [i for i in allowed if i not in group and any(_contact(cells[i], cells[j]) >= spec.min_contact
                                                                     for j in group)]  # fmt: skip
            if not frontier:
                break
            first = [i for i in frontier if labels[i] in _OPEN_FIRST]
            other = [i for i in frontier if labels[i] != "bedroom"]
            if not first and len(group) >= 2:
                break  # the living room's group is open already: no bedroom joins it
            pool = first or other or frontier
            group.append(int(pool[rng.integers(len(pool))]))
        if len(group) >= 2:
            groups.append(group)
    if not groups:
        return None
    concave = [g for g in groups if not _convex(_union([cells[i].polygon for i in g]))]
    if concave and rng.random() < spec.non_convex_preference:
        groups = concave
    return groups[int(rng.integers(len(groups)))]


def merge(rng, cells: list[Cell], walls: list[Wall], group: list[int], spec: OpenPlan):
    """The cells with ``group`` as one cell (first in the group's place), the walls between them gone,
    the removed centre lines and the stubs kept of them; None if the union is not one simple polygon."""
    union = snap(_union([cells[i].polygon for i in group]))
    if not isinstance(union, Polygon) or union.interiors or not union.is_valid:
        return None
    inside = union.buffer(-1e-4)
    kept, removed, stubs = [], [], []
    for wall in walls:
        if wall.exterior or not wall.line.intersects(inside):
            kept.append(wall)
            continue
        rest = wall.line.difference(inside)
        for piece in getattr(rest, "geoms", [rest]):
            if isinstance(piece, LineString) and piece.length > 0.05:
                kept.append(Wall(piece, wall.thickness))
        gone = wall.line.intersection(inside)
        for piece in getattr(gone, "geoms", [gone]):
            if isinstance(piece, LineString) and piece.length > 0.3:
                removed.append(piece)
                if rng.random() < spec.stub_probability:
                    stubs.append(_stub(rng, piece, wall.thickness, union, spec))
    first = min(group)
    merged = [Cell(union) if i == first else c for i, c in enumerate(cells) if i == first or i not in group]
    return merged, kept, removed, [s for s in stubs if s is not None]


def _stub(rng, line: LineString, thickness: float, union: Polygon, spec: OpenPlan):
    """A partial wall at one end of a removed wall: the end on the room's outline (against a wall that
    stays), reaching ``stub_length`` into the room but never more than 40 % of the removed stretch."""
    coords = np.asarray(line.coords)
    ends = [end for end in (coords[0], coords[-1]) if union.exterior.distance(_point(end)) < 1e-3]
    if not ends:
        return None
    start = ends[int(rng.integers(len(ends)))]
    other = coords[-1] if np.allclose(start, coords[0]) else coords[0]
    u = (other - start) / max(np.linalg.norm(other - start), 1e-12)
    length = min(float(rng.uniform(*spec.stub_length)), 0.4 * line.length)
    if length < 0.2:
        return None
    return start, u, length, thickness


def place_stubs(seeds, interior: Polygon) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Each stub from the inner face of the wall it stands on (its seed starts on that wall's centre
    line, inside the wall, where a scanner never sees it): (centre, half sizes, yaw)."""
    stubs = []
    for start, u, length, thickness in seeds:
        piece = LineString([start, start + u * length]).intersection(interior)
        if not isinstance(piece, LineString) or piece.length < 0.15:
            continue
        a, b = np.asarray(piece.coords)[[0, -1]]
        stubs.append(((a + b) / 2, np.array([piece.length / 2, thickness / 2]), float(np.arctan2(u[1], u[0]))))
    return stubs


def tidy(polygon: Polygon, others: list[Polygon], tolerance: float = 0.16) -> Polygon:
    """The merged room without the jogs its walls leave: where a removed wall met others, the inner faces
    step by half a wall's thickness or by the difference of two thicknesses (5-12 cm), which no annotator
    draws. Axis-parallel outlines only: x (and y) coordinates closer than ``tolerance`` become the one on
    the longest edges; kept only when it stays a valid polygon clear of every other room."""
    coords = np.asarray(polygon.exterior.coords)[:-1]
    d = np.diff(np.vstack([coords, coords[:1]]), axis=0)
    if not np.all(np.min(np.abs(d), axis=1) < 1e-6):
        return polygon
    mapped = coords.copy()
    for axis in (0, 1):
        along = np.abs(d[:, 1 - axis])  # the length of the edges that hold this coordinate fixed
        held = np.where(np.abs(d[:, axis]) < 1e-6, along, 0.0)  # edge i runs from vertex i to i + 1
        weight = held + np.roll(held, 1)
        values = coords[:, axis]
        order = np.argsort(values)
        clusters, current = [], [order[0]]
        for i in order[1:]:
            if values[i] - values[current[0]] < tolerance:  # no chains: a cluster spans < tolerance
                current.append(i)
            else:
                clusters.append(current)
                current = [i]
        clusters.append(current)
        for members in clusters:
            best = max(members, key=lambda i: weight[i])
            mapped[members, axis] = values[best]
    keep = np.any(np.abs(mapped - np.roll(mapped, 1, axis=0)) > 1e-9, axis=1)
    cleaned = Polygon(mapped[keep]).buffer(0).simplify(1e-6)
    if not isinstance(cleaned, Polygon) or cleaned.is_empty or not cleaned.is_valid or cleaned.interiors:
        return polygon
    overlaps = any(cleaned.intersection(o).area > 1e-3 for o in others)
    if overlaps or abs(cleaned.area - polygon.area) > 0.02 * polygon.area:
        return polygon
    return orient(snap(cleaned), 1.0)


def shape_of(polygon: Polygon) -> str:
    """L, T, U or step (two reflex corners with three convex ones between them each way) for an
    axis-parallel outline; rect, or other."""
    coords = np.asarray(polygon.exterior.coords)[:-1]
    d = np.diff(np.vstack([coords, coords[:1]]), axis=0)
    axis = np.all(np.min(np.abs(d), axis=1) < 1e-6)
    turn = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    reflex = np.nonzero(turn < -1e-9)[0]  # counter-clockwise: a right turn is a reflex corner
    if len(reflex) == 0:
        return "rect" if axis and len(coords) == 4 else "other"
    if not axis:
        return "other"
    if len(reflex) == 1:
        return "L"
    if len(reflex) == 2 and len(coords) == 8:
        gap = sorted([(reflex[1] - reflex[0]) % 8 - 1, (reflex[0] - reflex[1]) % 8 - 1])
        return {(0, 6): "U", (2, 4): "T", (3, 3): "step"}.get(tuple(gap), "other")
    return "other"


def largest_polygon(geometry) -> Polygon:
    """The largest polygon of an overlay's result (a cell clipped to its room may keep a sliver or a line)."""
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if isinstance(g, Polygon) and not g.is_empty]
    return max(parts, key=lambda p: p.area) if parts else Polygon()


def _contact(a: Cell, b: Cell) -> float:
    shared = a.polygon.intersection(b.polygon)
    return float(shared.length) if shared.area < 1e-6 else 0.0


def _union(polygons: list[Polygon]):
    return unary_union(polygons).simplify(1e-6)


def _convex(polygon) -> bool:
    return polygon.convex_hull.area - polygon.area < 1e-3 * polygon.area


def _point(xy) -> Point:
    return Point(float(xy[0]), float(xy[1]))
