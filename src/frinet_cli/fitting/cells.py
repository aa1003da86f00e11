"""What each cell of the arrangement is: how much of it lies in the building or was seen outside it,
which network room covers it, and which of its boundaries are scanned wall."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely import LineString, Polygon

from frinet_cli.core.evidence import SceneEvidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.arrangement import WallLine
from frinet_cli.fitting.config import FitConfig

_CLIP_MARGIN_M = 0.05  # around a boundary, beyond the walls' buffer: the clip only saves time


@dataclass
class Adjacency:
    a: int
    b: int
    length: float  # metres of shared boundary
    wall: float  # metres of it on a scanned wall face
    divider: float = 0.0  # metres of it on a wall between two rooms (both faces scanned, or hidden), where
    # it is half on walls or more (0 elsewhere)


@dataclass
class RoomView:
    """One pass of the network over the scene, measured on the cells."""

    overlap: np.ndarray  # (cells, network rooms) m^2
    owner: np.ndarray  # network room each cell is assigned to, -1 for none
    scores: list[float]  # each network room's score


@dataclass
class Cells:
    polygons: list[Polygon]
    area: np.ndarray  # m^2
    footprint: np.ndarray  # fraction inside the building
    free: np.ndarray  # fraction whose floor was seen
    usable: np.ndarray  # bool: may belong to a room (in any view)
    adjacency: list[Adjacency]
    views: list[RoomView]  # views[0]: the plan's own rooms; the others: the network on turned or mirrored images

    @cached_property
    def widths(self) -> np.ndarray:
        """Each cell's width, 2 area / perimeter (m)."""
        return _widths(self.polygons, self.area)


def _widths(polygons: list[Polygon], area: np.ndarray) -> np.ndarray:
    return 2 * area / np.maximum([p.length for p in polygons], 1e-9)


def describe_cells(
    polygons: list[Polygon], views: list[list[tuple[Polygon, float]]], evidence: SceneEvidence,
    transform: ImageTransform, walls: shapely.Geometry, lines: list[WallLine], config: FitConfig,
    dividers: shapely.Geometry, voids: bool = False,
) -> Cells:  # fmt: skip
    """``views``: the network's rooms with their scores, once per pass (the first is the plan's own);
    ``walls``: the scanned face segments, slightly buffered (a boundary on it is a wall); ``dividers``:
    the walls between rooms among them, buffered alike (a boundary on it divides two rooms); ``voids``:
    also leave out the unseen strips between two walls' backs (:meth:`_FaceLines.between_backs`)."""
    area = np.array([p.area for p in polygons], dtype=np.float64)
    footprint, outside, free = _mask_fractions(polygons, transform, evidence)
    widths = _widths(polygons, area)
    thin = widths < config.wall_cell_width_m
    faces = _FaceLines(lines)
    in_wall = np.array([t and faces.behind(p, config.wall_cell_width_m) for t, p in zip(thin, polygons)], dtype=bool)
    if voids and config.void_width_m > 0:
        # On a floor of flats two flats' outer walls, or a flat's and the corridor's, stand back to back
        # with an unscanned gap between them that the footprint closes over; a flat alone has outside there.
        strips = np.flatnonzero(~in_wall & (widths < config.void_width_m) & (free <= config.void_max_free))
        for c in strips:
            in_wall[c] = faces.between_backs(polygons[c], config.void_width_m)
    inside = footprint >= config.min_footprint_fraction
    # A cell the scan never saw (no point outside the footprint there) may still be a room's, if the
    # network puts one there: a shadow or an unscanned corner is not the outside.
    unknown = (outside <= config.max_outside_fraction) & ~inside
    shapes = _Shapes(polygons, area)
    adjacency = _adjacency(shapes.tree, walls, dividers)
    enclosure = _Enclosure(polygons, lines, config)
    measured = [
        _view(shapes, [room for room, _ in rooms], inside, in_wall, unknown, adjacency, enclosure, config)
        for rooms in views or [[]]
    ]
    usable = np.logical_or.reduce([u for u, _, _ in measured])
    room_views = [RoomView(o, w, [score for _, score in rooms]) for (_, o, w), rooms in zip(measured, views or [[]])]
    return Cells(polygons, area, footprint, free, usable, adjacency, room_views)


class _Enclosure:
    """Each cell's enclosure by the scanned faces, worked out once however many views ask."""

    def __init__(self, polygons: list[Polygon], lines: list[WallLine], config: FitConfig):
        self.polygons = polygons
        self.rays, self.ray_length = config.enclosure_rays, config.enclosure_ray_m
        self.segments = [seg for line in lines for seg in line.scanned()]
        self.facing = [line.normal for line in lines for _ in line.scanned()]
        self.offsets = [line.offset for line in lines for _ in line.scanned()]
        self.tree = shapely.STRtree(self.segments) if self.segments else None
        self.known: dict[int, tuple[float, float]] = {}

    def __call__(self, cell: int) -> tuple[float, float]:
        if cell not in self.known:
            if self.tree is None:
                self.known[cell] = (0.0, 0.0)
            else:
                point = np.asarray(self.polygons[cell].representative_point().coords[0])
                self.known[cell] = _enclosure(point, self.segments, self.facing, self.offsets, self.tree,
                                              self.rays, self.ray_length)  # fmt: skip
        return self.known[cell]


class _Shapes:
    """The cells' geometry that every view asks about, worked out once."""

    def __init__(self, polygons: list[Polygon], area: np.ndarray):
        self.area = area
        self.tree = shapely.STRtree(polygons)
        self.rings = [np.asarray(p.exterior.coords) for p in polygons]


def _view(shapes: _Shapes, rooms, inside, in_wall, unknown, adjacency, enclosure, config: FitConfig):
    """The usable cells, the overlaps and the owners for one pass's network rooms."""
    cells, area = shapes.tree.geometries, shapes.area
    unknown = unknown.copy()
    enclosed = np.zeros(len(cells), dtype=bool)
    overlap = np.zeros((len(cells), len(rooms)), dtype=np.float64)
    inside_room = np.zeros((len(cells), len(rooms)), dtype=bool)  # wholly, its boundary too
    if rooms and len(cells):
        for r, room in enumerate(rooms):
            touched = shapes.tree.query(room, predicate="intersects")
            shapely.prepare(room)  # an index cached on the network's polygon; its geometry stays as it is
            inside_room[touched, r] = shapely.contains_properly(room, cells[touched])  # no overlay for those
            overlap[inside_room[:, r], r] = area[inside_room[:, r]]
            cut = touched[~inside_room[touched, r]]
            overlap[cut, r] = shapely.area(shapely.intersection(cells[cut], room))
    owner = np.full(len(cells), -1, dtype=np.int64)
    usable = inside & ~in_wall
    if rooms:
        best = overlap.argmax(axis=1)
        covered = overlap[np.arange(len(cells)), best] >= config.assign_coverage * area
        for c in np.flatnonzero(covered & ~inside & ~in_wall):
            fronts, backs = enclosure(c)
            # ...and so may a cell that walls looking into it enclose: a single scanner position sees a
            # room's far half only as walls and furniture, with no floor or ceiling, yet its walls face it.
            enclosed[c] = fronts >= config.enclosed_fraction
            # an unseen cell behind the building's walls (the walls turn their backs on it) is outside
            unknown[c] &= fronts >= backs
        usable |= _reachable(usable, (unknown | enclosed) & covered & ~in_wall, adjacency)
        owner[covered & usable] = best[covered & usable]
    _grow(owner, usable, adjacency, _near_rooms(shapes, rooms, inside_room, config.grow_m))
    return usable, overlap, owner


def _reachable(seeds: np.ndarray, allowed: np.ndarray, adjacency: list[Adjacency]) -> np.ndarray:
    """The ``allowed`` cells that a walk from the ``seeds`` reaches without crossing a wall: a shadow in a
    room adjoins the room's seen floor, while the unseen space outside the building lies behind walls."""
    reached = np.zeros(len(seeds), dtype=bool)
    frontier = set(np.flatnonzero(seeds).tolist())
    neighbours: dict[int, list[int]] = {}
    for adj in adjacency:
        if adj.wall < 0.5 * adj.length:
            neighbours.setdefault(adj.a, []).append(adj.b)
            neighbours.setdefault(adj.b, []).append(adj.a)
    while frontier:
        cell = frontier.pop()
        for other in neighbours.get(cell, []):
            if allowed[other] and not reached[other]:
                reached[other] = True
                frontier.add(other)
    return reached


def _near_rooms(shapes: _Shapes, rooms: list[Polygon], inside_room: np.ndarray, distance: float) -> np.ndarray:
    """(cells, rooms) bool: every corner of the cell lies within ``distance`` of the network room (as
    every corner of a cell inside it does)."""
    near = inside_room.copy()
    rings = shapes.rings
    for r, room in enumerate(rooms):
        close = shapes.tree.query(room, predicate="dwithin", distance=distance)
        close = close[~inside_room[close, r]]
        if not len(close):
            continue
        corners = np.concatenate([rings[c] for c in close])
        starts = np.cumsum([0] + [len(rings[c]) for c in close[:-1]])
        farthest = np.maximum.reduceat(shapely.distance(room, shapely.points(corners)), starts)
        near[close, r] = farthest <= distance
    return near


def _grow(owner: np.ndarray, usable: np.ndarray, adjacency: list[Adjacency], near: np.ndarray) -> None:
    """Give each usable cell that no network room covers to the room it borders most where no wall
    separates them, round by round: the strip between a network room's edge and its wall (the network
    draws rooms inside their walls) is that room's. Walls stop the growth, and so does the distance
    ``near`` allows: a room grown across an open side into the space beyond would follow the cells, and
    no longer the network, to wherever the next wall happens to be."""
    for _ in range(len(owner)):
        claims: dict[int, dict[int, float]] = {}
        for adj in adjacency:
            open_length = adj.length - adj.wall
            if open_length <= 1e-6:
                continue
            for cell, other in ((adj.a, adj.b), (adj.b, adj.a)):
                if owner[cell] < 0 and usable[cell] and owner[other] >= 0 and near[cell, owner[other]]:
                    room = claims.setdefault(cell, {})
                    room[int(owner[other])] = room.get(int(owner[other]), 0.0) + open_length
        if not claims:
            return
        for cell, rooms in claims.items():
            owner[cell] = max(rooms, key=rooms.get)


def _enclosure(point: np.ndarray, segments: list, facing: list[np.ndarray], offsets: list[float], tree,
               rays: int, ray_length: float):  # fmt: skip
    """The fractions of ``rays`` rays from ``point`` whose first scanned face looks back at it, and that meet a
    face's back first (a point in a room sees the fronts of its walls all round; a point outside sees the
    backs of the building's walls)."""
    fronts = backs = 0
    for angle in np.linspace(0.0, 2 * np.pi, rays, endpoint=False):
        ray = LineString([point, point + ray_length * np.array([np.cos(angle), np.sin(angle)])])
        nearest, front, hit_any = np.inf, False, False
        for index in tree.query(ray, predicate="intersects"):
            hit = shapely.get_coordinates(ray.intersection(segments[index]))
            if len(hit) == 0:
                continue
            distance = float(np.min(np.linalg.norm(hit - point, axis=1)))
            if distance < nearest:
                nearest, front, hit_any = distance, facing[index] @ point + offsets[index] > 0, True
        fronts += front
        backs += hit_any and not front
    return fronts / rays, backs / rays


class _FaceLines:
    """The wall lines as arrays, for asking of many thin cells whether they lie in a wall."""

    def __init__(self, lines: list[WallLine]):
        self.normals = np.array([line.normal for line in lines], dtype=np.float64).reshape(-1, 2)
        self.directions = np.stack([-self.normals[:, 1], self.normals[:, 0]], axis=1)
        self.offsets = np.array([line.offset for line in lines], dtype=np.float64)
        self.interval_line = np.array([k for k, line in enumerate(lines) for _ in line.intervals], dtype=np.int64)
        self.interval_ends = np.array([i for line in lines for i in line.intervals], dtype=np.float64).reshape(-1, 2)

    def behind(self, cell: Polygon, width: float) -> bool:
        """Whether a thin cell lies in a wall's own thickness: right behind a scanned face (within
        ``width``), with no face nearer in front of it (a strip between a face and a network edge is
        part of the room)."""
        point = np.asarray(cell.representative_point().coords[0])
        along = (self.directions @ point)[self.interval_line]
        scanned = (self.interval_ends[:, 0] - 0.05 <= along) & (along <= self.interval_ends[:, 1] + 0.05)
        facing = np.zeros(len(self.offsets), dtype=bool)
        facing[self.interval_line[scanned]] = True
        distance = (self.normals @ point + self.offsets)[facing]
        behind = -distance[distance < 0].max(initial=-np.inf)
        in_front = distance[distance >= 0].min(initial=np.inf)
        return behind <= width and behind < in_front


    def between_backs(self, cell: Polygon, width: float) -> bool:
        """Whether a cell lies between the backs of two faces looking away from each other, within
        ``width`` of both, with no face nearer in front of it: the inside of a thick wall, or the gap
        between two walls back to back."""
        point = np.asarray(cell.representative_point().coords[0])
        along = (self.directions @ point)[self.interval_line]
        scanned = (self.interval_ends[:, 0] - 0.05 <= along) & (along <= self.interval_ends[:, 1] + 0.05)
        facing = np.zeros(len(self.offsets), dtype=bool)
        facing[self.interval_line[scanned]] = True
        distance = self.normals @ point + self.offsets
        backs = facing & (distance < 0) & (distance >= -width)
        in_front = distance[facing & (distance >= 0)].min(initial=np.inf)
        if not backs.any() or in_front <= -distance[backs].max():
            return False
        normals = self.normals[backs]
        return bool((normals @ normals.T < -0.9).any())


def _adjacency(tree: shapely.STRtree, walls: shapely.Geometry, dividers: shapely.Geometry) -> list[Adjacency]:
    if not len(tree.geometries):
        return []
    left, right = tree.query(tree.geometries, predicate="touches")
    once = left < right  # each pair is found from both sides
    left, right = left[once], right[once]
    boundaries = shapely.boundary(tree.geometries)
    shared = shapely.intersection(boundaries[left], boundaries[right])
    length = shapely.length(shared)
    keep = length > 1e-4
    left, right, shared, length = left[keep], right[keep], shared[keep], length[keep]
    on_wall = [length_on(line, walls) for line in shared]
    # only a boundary mostly on walls can be mostly on walls between rooms, all that the division asks
    on_divider = [length_on(s, dividers) if w >= 0.5 * n else 0.0 for s, w, n in zip(shared, on_wall, length)]
    return [
        Adjacency(int(a), int(b), float(n), w, d) for a, b, n, w, d in zip(left, right, length, on_wall, on_divider)
    ]


def length_on(line: shapely.Geometry, walls: shapely.Geometry) -> float:
    """The length of ``line`` on ``walls`` (the scanned faces, buffered), overlaid with just the part of
    ``walls`` around it: an overlay with every wall of the scene costs several times more."""
    if not walls.intersects(line):
        return 0.0
    x0, y0, x1, y1 = line.bounds
    m = _CLIP_MARGIN_M
    near = shapely.clip_by_rect(walls, x0 - m, y0 - m, x1 + m, y1 + m)
    if not near.is_valid:  # the clip is fast but need not be valid; the whole overlay then
        near = walls
    return line.intersection(near).length


def _mask_fractions(polygons: list[Polygon], transform: ImageTransform, evidence: SceneEvidence):
    """Fraction of each cell's pixel centres in the footprint, seen outside the footprint, and on seen
    floor (the cell itself where it is smaller than a pixel: its centroid's pixel)."""
    footprint = np.zeros(len(polygons))
    outside = np.ones(len(polygons))
    free = np.zeros(len(polygons))
    seen_outside = evidence.seen & ~evidence.footprint if evidence.seen is not None else ~evidence.footprint
    height, width = evidence.footprint.shape
    pixel_polygons = shapely.transform(np.asarray(polygons, dtype=object), transform.world_to_pixel)  # holes too
    for index, (pixel_polygon, bounds) in enumerate(zip(pixel_polygons, shapely.bounds(pixel_polygons))):
        x0, y0 = np.floor(bounds[:2]).astype(int)
        x1, y1 = np.ceil(bounds[2:]).astype(int)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width - 1), min(y1, height - 1)
        if x1 < x0 or y1 < y0:
            continue
        xs, ys = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
        inside = shapely.contains_xy(pixel_polygon, xs.ravel(), ys.ravel())
        if inside.any():
            rows, cols = ys.ravel()[inside], xs.ravel()[inside]
        else:
            point = pixel_polygon.representative_point()
            cols = np.clip(np.rint([point.x]), 0, width - 1).astype(int)
            rows = np.clip(np.rint([point.y]), 0, height - 1).astype(int)
        footprint[index] = evidence.footprint[rows, cols].mean()
        outside[index] = seen_outside[rows, cols].mean()
        free[index] = evidence.free[rows, cols].mean()
    return footprint, outside, free
