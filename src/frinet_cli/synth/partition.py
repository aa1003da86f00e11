"""Split a building outline into room cells with straight walls, as an architect's plan would.

Cells are pieces of the outline (wall centre lines); every cut is recorded as a :class:`Wall` with its
own thickness. A cut goes preferably through a reflex corner (that is how L-shaped flats divide) and
keeps every piece at least ``min_width`` wide. An optional balcony strip along the facade and an
optional corridor strip through the flat are cut first; one cut may be diagonal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import LineString, MultiLineString, Polygon, box
from shapely.geometry.polygon import orient

_FAR = 1000.0  # half length of a cutting line, far beyond any flat


@dataclass
class Wall:
    """A wall's centre line (a straight segment) and its thickness in metres."""

    line: LineString
    thickness: float
    exterior: bool = False


@dataclass
class Cell:
    polygon: Polygon
    kind: str = "room"  # "room" | "corridor" | "balcony"; only rooms are split further
    failures: int = 0

    @property
    def splittable(self) -> bool:
        return self.kind == "room"


@dataclass(frozen=True)
class PartitionConfig:
    min_width: float = 2.3  # cell width at the wall centre lines; rooms are 2 m+ between wall faces
    max_size: float = 8.6  # cells longer than this are split further while the room budget allows
    max_cells: int = 12
    interior_thickness: tuple[float, float] = (0.10, 0.25)
    corridor_width: tuple[float, float] = (1.1, 1.7)
    balcony_depth: tuple[float, float] = (1.2, 1.9)


def partition(
    rng: np.random.Generator,
    outline: Polygon,
    n_cells: int,
    config: PartitionConfig,
    corridor: bool = False,
    diagonal_cut: bool = False,
    balcony: bool = False,
) -> tuple[list[Cell], list[Wall]]:
    """Cut ``outline`` into about ``n_cells`` cells; returns the cells and the interior walls."""
    thickness = _thickness_sampler(rng, config.interior_thickness)
    cells = [Cell(outline)]
    walls: list[Wall] = []
    preferred: list[tuple[bool, float]] = []  # (vertical, coordinate) cuts worth reusing
    if balcony and n_cells >= 3:
        made = _cut_balcony(rng, outline, config, thickness)
        if made is not None:
            cells, walls = made
    if corridor and n_cells >= 4:
        main = max((c for c in cells if c.splittable), key=lambda c: c.polygon.area)
        made = _cut_corridor(rng, main.polygon, config, thickness, preferred)
        if made is not None:
            cells = [c for c in cells if c is not main] + made[0]
            walls = walls + made[1]
    diagonal_pending = diagonal_cut
    while len(cells) < n_cells:
        candidates = [c for c in cells if c.splittable and c.failures < 4]
        if not candidates:
            break
        weights = np.array([c.polygon.area for c in candidates]) ** 2
        cell = candidates[rng.choice(len(candidates), p=weights / weights.sum())]
        diagonal = diagonal_pending and cell.polygon.area > 2.5 * config.min_width**2
        result = _split(rng, cell.polygon, config, diagonal, preferred)
        if result is None:
            cell.failures += 1
            continue
        diagonal_pending = diagonal_pending and not diagonal
        _replace(cells, walls, cell, result, thickness())
    for _ in range(config.max_cells):  # keep rooms within the size range while the budget allows
        too_big = [
            c for c in cells if c.splittable and c.failures < 99 and _longest_side(c.polygon) > config.max_size
        ]
        if not too_big or len(cells) >= config.max_cells:
            break
        cell = too_big[0]
        result = _split(rng, cell.polygon, config, False, preferred)
        if result is None:
            cell.failures = 99  # cannot be split: it stays a large room
            continue
        _replace(cells, walls, cell, result, thickness())
    return cells, walls


def _thickness_sampler(rng, bounds: tuple[float, float]):
    """Most flats have one partition thickness; some mix partitions and thicker structural walls."""
    lo, hi = bounds
    mid = (lo + hi) / 2
    kinds = [rng.uniform(lo, hi)] if rng.random() < 0.7 else [rng.uniform(lo, mid), rng.uniform(mid, hi)]

    def thickness() -> float:
        return float(kinds[rng.integers(len(kinds))])

    return thickness


def _replace(cells: list[Cell], walls: list[Wall], cell: Cell, split, thickness: float) -> None:
    pieces, chords = split
    cells.remove(cell)
    cells.extend(Cell(p) for p in pieces)
    walls.extend(Wall(c, thickness) for c in chords)


def room_shaped(polygon: Polygon, min_width: float) -> bool:
    """True when the piece is at least ``min_width`` wide everywhere (no slivers, no thin arms)."""
    if polygon.is_empty or polygon.area < 1.1 * min_width**2:
        return False
    coords = polygon.exterior.coords
    if len(coords) == 5 and not polygon.interiors:  # a rectangle, most pieces: its shorter side decides
        x0, y0, x1, y1 = polygon.bounds
        if abs(polygon.area - (x1 - x0) * (y1 - y0)) < 1e-9:
            return min(x1 - x0, y1 - y0) >= min_width
    eroded = polygon.buffer(-min_width / 2, join_style="mitre")
    if eroded.area < 1e-6:
        return False
    with np.errstate(divide="ignore", invalid="ignore"):  # GEOS on zero-area slivers of the erosion
        opened = eroded.buffer(min_width / 2, join_style="mitre")
        lost = polygon.difference(opened).area  # not an area difference: mitred corners may grow
    return lost <= 0.01  # square metres: no sliver, however thin, survives


def _split(rng, polygon: Polygon, config: PartitionConfig, diagonal: bool, preferred: list[tuple[bool, float]]):
    """Try a few cuts of ``polygon``; the pieces and the wall chords, or None."""
    x0, y0, x1, y1 = polygon.bounds
    reflex = {True: _reflex_coordinates(polygon, True), False: _reflex_coordinates(polygon, False)}
    for _ in range(6):
        if diagonal:
            point, direction = _diagonal_line(rng, polygon)
        else:
            vertical = (x1 - x0) >= (y1 - y0)
            if rng.random() < 0.15:
                vertical = not vertical
            lo, hi = (x0, x1) if vertical else (y0, y1)
            position = _cut_position(rng, reflex[vertical], vertical, lo, hi, config.min_width, preferred)
            if position is None:
                continue
            point = np.array([position, y0]) if vertical else np.array([x0, position])
            direction = np.array([0.0, 1.0]) if vertical else np.array([1.0, 0.0])
        pieces = _cut(polygon, point, direction)
        if pieces and all(room_shaped(p, config.min_width) for p in pieces):
            line = LineString([point - direction * _FAR, point + direction * _FAR])
            return pieces, interior_chords(polygon, line)
    return None


def _cut_position(rng, reflex: list[float], vertical, lo, hi, min_width, preferred) -> float | None:
    extra = [c for v, c in preferred if v == vertical]
    usable = [c for c in reflex + extra if lo + min_width <= c <= hi - min_width]
    if usable and rng.random() < 0.7:
        return float(usable[rng.integers(len(usable))])
    if hi - lo < 2 * min_width:
        return None
    position = float(np.clip(round(lo + rng.uniform(0.28, 0.72) * (hi - lo), 2), lo + min_width, hi - min_width))
    near = [c for c in reflex if abs(c - position) < 0.6]
    # A cut just beside a corner would leave a short jog in the wall: line it up with the corner.
    return float(near[0]) if near and lo + min_width <= near[0] <= hi - min_width else position


def _diagonal_line(rng, polygon: Polygon) -> tuple[np.ndarray, np.ndarray]:
    centre = np.asarray(polygon.centroid.coords[0])
    x0, y0, x1, y1 = polygon.bounds
    point = centre + rng.uniform(-0.2, 0.2, 2) * np.array([x1 - x0, y1 - y0])
    if rng.random() < 0.6:
        angle = math.radians(rng.choice([45.0, 135.0]))
    else:
        angle = math.radians(rng.uniform(20.0, 70.0) + 90.0 * rng.integers(2))
    return point, np.array([math.cos(angle), math.sin(angle)])


def _cut(polygon: Polygon, point: np.ndarray, direction: np.ndarray) -> list[Polygon] | None:
    """Pieces on both sides of the line through ``point``; None when the line misses the polygon."""
    normal = np.array([-direction[1], direction[0]])
    if abs(direction[0]) < 1e-12 or abs(direction[1]) < 1e-12:
        x0, y0, x1, y1 = polygon.bounds
        if abs(direction[0]) < 1e-12:  # vertical line x = point[0]
            left = box(x0 - 1, y0 - 1, point[0], y1 + 1)
        else:
            left = box(x0 - 1, point[1], x1 + 1, y1 + 1)
    else:
        a, b = point - direction * _FAR, point + direction * _FAR
        left = Polygon([a, b, b + normal * _FAR, a + normal * _FAR])
    pieces = _polygons(polygon.intersection(left)) + _polygons(polygon.difference(left))
    if len(pieces) < 2:
        return None
    return [orient(p, 1.0) for p in pieces]


def _cut_corridor(rng, outline: Polygon, config: PartitionConfig, thickness, preferred: list[tuple[bool, float]]):
    """A straight corridor strip along the flat's long axis, possibly ending inside the flat."""
    x0, y0, x1, y1 = outline.bounds
    along_x = (x1 - x0) >= (y1 - y0)
    lo, hi = (y0, y1) if along_x else (x0, x1)
    start, end = (x0, x1) if along_x else (y0, y1)
    width = round(rng.uniform(*config.corridor_width), 2)
    centre = round(lo + rng.uniform(0.35, 0.65) * (hi - lo), 2)
    inner_end = None
    strip_lo, strip_hi = start - 1, end + 1
    if rng.random() < 0.5:  # the corridor ends inside the flat, at either end
        length = round(rng.uniform(0.55, 0.85) * (end - start), 2)
        if rng.random() < 0.5:
            strip_hi = inner_end = round(start + length, 6)
        else:
            strip_lo = inner_end = round(end - length, 6)
    a, b = centre - width / 2, centre + width / 2
    strip_box = box(strip_lo, a, strip_hi, b) if along_x else box(a, strip_lo, b, strip_hi)
    strip = outline.intersection(strip_box)
    strip = snap(strip) if isinstance(strip, Polygon) else strip
    rest = _polygons(outline.difference(strip_box))
    if not isinstance(strip, Polygon) or strip.is_empty or _longest_side(strip) < 3.0:
        return None
    if strip.area < 0.98 * strip.envelope.area:  # only a straight, rectangular corridor
        return None
    if not rest or not all(room_shaped(p, config.min_width) for p in rest):
        return None
    walls = []
    for offset in (a, b):
        line = (
            LineString([(strip_lo, offset), (strip_hi, offset)])
            if along_x
            else LineString([(offset, strip_lo), (offset, strip_hi)])
        )
        walls.extend(Wall(c, thickness()) for c in interior_chords(outline, line))
    if inner_end is not None:  # close the corridor's inner end with a short wall
        preferred.append((along_x, float(inner_end)))
        line = LineString([(inner_end, a), (inner_end, b)]) if along_x else LineString([(a, inner_end), (b, inner_end)])
        walls.append(Wall(line, thickness()))
    cells = [Cell(orient(strip, 1.0), kind="corridor")] + [Cell(orient(p, 1.0)) for p in rest]
    return cells, walls


def _cut_balcony(rng, outline: Polygon, config: PartitionConfig, thickness):
    """A shallow strip along part of one straight facade, walled off from the flat."""
    coords = np.asarray(outline.exterior.coords)
    edges = [(coords[i], coords[i + 1]) for i in range(len(coords) - 1)]
    for k in rng.permutation(len(edges)):
        a, b = edges[k]
        length = float(np.linalg.norm(b - a))
        if length < 3.0:
            continue
        u = (b - a) / length
        if min(abs(u[0]), abs(u[1])) > 1e-9:
            continue  # balconies go on axis-aligned facades
        inward = np.array([-u[1], u[0]])  # left of a counter-clockwise ring
        span = round(rng.uniform(2.5, min(6.0, length)), 2)
        # Flush with a corner, or far enough from both so that no sliver of room is left beside it.
        starts = [0.0, length - span]
        if length - span > 2 * config.min_width:
            starts.append(round(rng.uniform(config.min_width, length - span - config.min_width), 2))
        start = float(rng.choice(starts))
        depth = round(rng.uniform(*config.balcony_depth), 2)
        p0, p1 = a + u * start, a + u * (start + span)
        strip = Polygon([p0 - inward, p1 - inward, p1 + inward * depth, p0 + inward * depth])
        balcony = outline.intersection(strip)
        balcony = snap(balcony) if isinstance(balcony, Polygon) else balcony
        rest = _polygons(outline.difference(strip))
        if not isinstance(balcony, Polygon) or balcony.area < 0.98 * span * depth:
            continue
        if len(rest) != 1 or not room_shaped(rest[0], config.min_width):
            continue
        inner = LineString([p0 + inward * depth, p1 + inward * depth])
        walls = [Wall(c, thickness()) for c in interior_chords(outline, inner)]
        for end in (p0, p1):  # the short sides, unless they lie on the outline already
            side = LineString([end, end + inward * depth])
            if outline.exterior.distance(side.interpolate(0.5, normalized=True)) > 1e-6:
                walls.append(Wall(side, thickness()))
        return [Cell(orient(balcony, 1.0), kind="balcony"), Cell(orient(rest[0], 1.0))], walls
    return None


def interior_chords(polygon: Polygon, line: LineString) -> list[LineString]:
    """The pieces of ``line`` inside ``polygon``: the new walls a cut along ``line`` makes.

    Where the line runs along the polygon's own boundary (a cut through a notch's edge) there is a
    wall already, so those stretches are left out: each chord is split where it meets the boundary and
    only the stretches off the boundary are kept (joined again where they touch).
    """
    ring = polygon.exterior
    out: list[LineString] = []
    for chord in _lines(polygon.intersection(line)):
        coords = np.asarray(chord.coords)
        a, u = coords[0], coords[-1] - coords[0]
        length = float(np.linalg.norm(u))
        if length < 0.05:
            continue
        u = u / length
        # Split at the ring's vertices lying on the chord (within a micrometre: the line and an edge
        # may differ by rounding), so stretches along the boundary come out as pieces of their own.
        vertices = np.asarray(ring.coords)
        rel = vertices - a
        on_chord = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0]) < 1e-6
        cuts = sorted({0.0, length, *np.clip(rel[on_chord] @ u, 0, length).tolist()})
        runs: list[list[float]] = []
        for s0, s1 in zip(cuts[:-1], cuts[1:]):
            if s1 - s0 < 1e-9 or ring.distance(shapely.Point(a + u * (s0 + s1) / 2)) <= 1e-6:
                continue  # this stretch lies on the boundary
            if runs and abs(runs[-1][1] - s0) < 1e-9:
                runs[-1][1] = s1
            else:
                runs.append([s0, s1])
        out.extend(LineString([a + u * s0, a + u * s1]) for s0, s1 in runs)
    return [c for c in out if c.length > 0.05]


def _reflex_coordinates(polygon: Polygon, vertical: bool) -> list[float]:
    coords = np.asarray(polygon.exterior.coords)[:-1]
    d1 = coords - np.roll(coords, 1, axis=0)
    d2 = np.roll(coords, -1, axis=0) - coords
    reflex = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < -1e-9  # a right turn on a CCW ring
    return coords[reflex, 0 if vertical else 1].tolist()


def _longest_side(polygon: Polygon) -> float:
    x0, y0, x1, y1 = polygon.bounds
    return max(x1 - x0, y1 - y0)


def snap(polygon: Polygon) -> Polygon:
    """Round a polygon's vertices to the micrometre grid.

    Floating-point overlays leave zero-width slivers along shared edges (a vertex at y = -2.56 and
    one at -2.5600000000000005); rounded, they become spikes, which ``buffer(0)`` removes.
    """
    if polygon.is_empty:
        return polygon
    snapped = Polygon(
        np.round(np.asarray(polygon.exterior.coords), 6), [np.round(np.asarray(r.coords), 6) for r in polygon.interiors]
    )
    if snapped.is_valid:
        return snapped
    repaired = snapped.buffer(0)
    if isinstance(repaired, Polygon) and abs(repaired.area - polygon.area) < 1e-6:
        return repaired
    return polygon  # rounding would change the shape (two edges under a micrometre apart): keep it


def _polygons(geometry) -> list[Polygon]:
    """The polygons of an overlay result, snapped to a micrometre grid.

    Snapping removes the zero-width slivers that floating-point overlays leave along shared edges.
    """
    if geometry.is_empty:
        return []
    parts = [geometry] if isinstance(geometry, Polygon) else list(getattr(geometry, "geoms", []))
    return [s for s in (snap(g) for g in parts if isinstance(g, Polygon)) if s.area > 1e-6]


def _lines(geometry) -> list[LineString]:
    if geometry.is_empty:
        return []
    if isinstance(geometry, LineString):
        return [geometry]
    if isinstance(geometry, MultiLineString):
        return list(geometry.geoms)
    return [g for g in getattr(geometry, "geoms", []) if isinstance(g, LineString)]
