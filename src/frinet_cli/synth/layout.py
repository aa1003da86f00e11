"""Synthetic multi-room floorplans with exact ground truth, like Structured3D's apartments.

A layout is drawn from one seed: an outline (rectangle, L, T, U or stepped; about a quarter of the
scenes with walls at 45 degrees and other angles), cut into 1-12 rooms by walls 10-25 cm thick, with a
corridor in some flats, labels, doors and windows. Ground truth is each room's interior polygon (the
inner wall faces, as annotators draw them) in metres, counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely import LineString, Polygon, unary_union
from shapely.geometry.polygon import orient

from frinet_cli.data.categories import room_category_id
from frinet_cli.synth import footprint as fp
from frinet_cli.synth.labels import assign_labels
from frinet_cli.synth.open_plan import (
    OpenPlan,
    OpenPlanLayout,
    choose_group,
    largest_polygon,
    merge,
    place_stubs,
    shape_of,
    tidy,
)
from frinet_cli.synth.openings import (
    Opening,
    Segment,
    collinear_overlaps,
    place_doors,
    place_windows,
    polygon_edges,
)
from frinet_cli.synth.partition import Cell, PartitionConfig, Wall, partition, room_shaped, snap

# Rooms per flat, 1 to 12: most flats have 4 to 9 rooms.
_ROOM_COUNT_WEIGHTS = np.array([0.08, 0.05, 0.07, 0.10, 0.12, 0.13, 0.12, 0.10, 0.08, 0.06, 0.05, 0.04])
_FEATURES = ("chamfer", "diagonal_cut", "slant", "bay")
_FEATURE_WEIGHTS = np.array([0.35, 0.30, 0.20, 0.15])


@dataclass(frozen=True)
class LayoutConfig:
    """What kinds of flats to draw. Lengths in metres."""

    min_rooms: int = 1
    max_rooms: int = 12
    non_axis_fraction: float = 0.25  # scenes with walls off the two main axes
    corridor_fraction: float = 0.55  # of flats with 5+ rooms
    balcony_fraction: float = 0.3  # of flats with 3+ rooms
    room_area: tuple[float, float] = (9.0, 17.0)  # mean room area per flat, at wall centre lines
    single_room_area: tuple[float, float] = (8.0, 42.0)  # a flat of one room, at wall centre lines
    single_room_aspect: tuple[float, float] = (1.0, 1.9)  # long side / short side of a rectangular one
    single_room_shape: str | None = None  # one of footprint.SHAPES, or None: drawn as for small flats
    exterior_thickness: tuple[float, float] = (0.20, 0.32)
    ceiling: tuple[float, float] = (2.4, 3.2)
    partition: PartitionConfig = field(default_factory=PartitionConfig)


@dataclass
class LayoutRoom:
    id: int
    label: str
    category_id: int
    polygon: Polygon  # interior (inner wall faces), metres, counter-clockwise
    ceiling: float  # ceiling height above the floor, metres


@dataclass
class Layout:
    rooms: list[LayoutRoom]
    doors: list[Opening]
    windows: list[Opening]
    outline: Polygon  # exterior walls' centre line
    footprint: Polygon  # outer face of the exterior walls
    walls: list[Wall]  # centre lines with thickness, exterior ring included
    exterior_thickness: float
    tags: dict[str, bool]
    seed: int | None = None
    open_plan: OpenPlanLayout | None = None  # generator 3: the merged room, its parts and stubs

    @property
    def ceiling(self) -> float:
        return max(r.ceiling for r in self.rooms)


def generate_layout(
    seed: int | np.random.SeedSequence | np.random.Generator,
    config: LayoutConfig = LayoutConfig(),
    open_plan: OpenPlan | None = None,
) -> Layout:
    """One flat, fully determined by ``seed``; with ``open_plan`` (generator 3) the living room and some
    neighbours are one open room (:mod:`frinet_cli.synth.open_plan`)."""
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    weights = _ROOM_COUNT_WEIGHTS[config.min_rooms - 1 : config.max_rooms]
    n_rooms = config.min_rooms + int(rng.choice(len(weights), p=weights / weights.sum()))
    non_axis = rng.random() < config.non_axis_fraction
    features: set[str] = set()
    if non_axis:
        k = 1 if rng.random() < 0.7 else 2
        features = set(rng.choice(_FEATURES, size=k, replace=False, p=_FEATURE_WEIGHTS))
    fallback = None
    for attempt in range(20):
        layout = _attempt(rng, n_rooms, features, config, open_plan)
        if layout is None:
            if attempt % 3 == 2:  # a crowded outline keeps failing: try with fewer rooms
                n_rooms = max(config.min_rooms, n_rooms - 1)
            continue
        layout.seed = seed if isinstance(seed, int) else None
        if layout.tags["diagonal_walls"] == non_axis:
            return layout
        fallback = fallback or layout  # the non-axis features did not survive: draw again
    if fallback is None:
        raise RuntimeError("layout generation failed 20 times in a row")  # a bug, not bad input
    return fallback


def _attempt(rng, n_rooms: int, features: set[str], config: LayoutConfig, open_plan=None) -> Layout | None:
    pconf = config.partition
    outline = _outline(rng, n_rooms, features, config)
    if outline is None or not outline.is_valid or not room_shaped(outline, pconf.min_width):
        return None  # an arm of the outline too thin for a room
    corridor = n_rooms >= 5 and rng.random() < config.corridor_fraction
    balcony = n_rooms >= 3 and rng.random() < config.balcony_fraction
    cells, walls = partition(
        rng, outline, n_rooms, pconf, corridor=corridor, diagonal_cut="diagonal_cut" in features, balcony=balcony
    )
    if len(cells) < config.min_rooms or len(cells) > config.max_rooms:
        return None
    if any(c.kind == "room" and _longest_side(c.polygon) > 1.2 * pconf.max_size for c in cells):
        return None  # a hall the cuts could not divide: draw again
    t_ext = float(rng.uniform(*config.exterior_thickness))
    interiors = _interiors(cells, walls, outline, t_ext)
    if interiors is None:
        return None

    shared, facade = _contacts(cells, walls, outline, t_ext)
    neighbours = [set() for _ in cells]
    for i, j in shared:
        neighbours[i].add(j)
        neighbours[j].add(i)
    labels = assign_labels(
        rng,
        [c.polygon for c in cells],
        [c.kind for c in cells],
        neighbours,
        [sum(s.length for s in f) for f in facade],
    )
    merged = None
    if open_plan is not None:  # draws only here, so a flat without it keeps its draws
        made = _open_plan(rng, cells, walls, labels, outline, t_ext, open_plan)
        if made is None:
            return None
        cells, walls, interiors, labels, merged = made
        shared, facade = _contacts(cells, walls, outline, t_ext)
    ceiling = float(rng.uniform(*config.ceiling))
    doors = place_doors(rng, labels, shared, facade, ceiling)
    windows = place_windows(rng, labels, facade, ceiling)

    rooms = []
    for i, (polygon, label) in enumerate(zip(interiors, labels)):
        room_ceiling = ceiling
        if label in ("bathroom", "corridor", "store room") and rng.random() < 0.3:
            room_ceiling = max(2.3, ceiling - rng.uniform(0.1, 0.3))  # a dropped ceiling
        rooms.append(LayoutRoom(i, label, room_category_id(label), polygon, room_ceiling))
    all_walls = [Wall(outline.exterior, t_ext, exterior=True)] + walls
    footprint = outline.buffer(t_ext / 2, join_style="mitre")
    diagonal = any(_has_diagonal_edge(r.polygon) for r in rooms)
    tags = {
        "manhattan": not diagonal,
        "diagonal_walls": diagonal,
        "rotated": False,  # capture conditions: the scan decides these (ground_truth.scene_tags)
        "heavy_clutter": False,
        "single_room": len(rooms) == 1,
    }
    return Layout(rooms, doors, windows, outline, footprint, all_walls, t_ext, tags, open_plan=merged)


def _open_plan(rng, cells: list[Cell], walls: list[Wall], labels: list[str], outline, t_ext: float, spec: OpenPlan):
    """The cells, walls, interiors and labels with the living room's group merged, and the record of
    the merge; None when this partition has no group to merge (the attempt is drawn again)."""
    group = choose_group(rng, cells, labels, spec)
    made = None if group is None else merge(rng, cells, walls, group, spec)
    if made is None:
        return None
    merged_cells, kept, removed, seeds = made
    interiors = _interiors(merged_cells, kept, outline, t_ext)
    if interiors is None:
        return None
    first = min(group)
    room = interiors[first] = tidy(interiors[first], [p for i, p in enumerate(interiors) if i != first])
    kept_cells = [i for i in range(len(cells)) if i == first or i not in group]
    new_labels = [labels[group[0]] if i == first else labels[i] for i in kept_cells]
    parts = [largest_polygon(cells[i].polygon.intersection(room)) for i in group]
    record = OpenPlanLayout(first, parts, [labels[i] for i in group], removed, place_stubs(seeds, room), shape_of(room))
    record.island = bool(rng.random() < spec.island_probability)
    record.peninsula = bool(rng.random() < spec.peninsula_probability)
    return merged_cells, kept, interiors, new_labels, record


def _outline(rng, n_rooms: int, features: set[str], config: LayoutConfig) -> Polygon | None:
    min_arm = config.partition.min_width
    if n_rooms == 1:
        shape = fp.sample_shape(rng, 1) if config.single_room_shape is None else config.single_room_shape
        area = rng.uniform(*config.single_room_area)
        outline = fp.sample_outline(rng, area, shape, min_arm, config.single_room_aspect)
    else:
        shape = fp.sample_shape(rng, n_rooms)
        area = n_rooms * rng.uniform(*config.room_area)
        outline = fp.sample_outline(rng, area, shape, min_arm)
    if n_rooms == 1:
        outline = _clamp_single_room(outline, config.partition.max_size)
    for feature in sorted(features):
        if feature == "chamfer":
            changed = fp.chamfer_corner(rng, outline)
            if changed is not None and rng.random() < 0.4:
                changed = fp.chamfer_corner(rng, changed) or changed
        elif feature == "slant":
            changed = fp.slant_side(rng, outline, min_arm)
        elif feature == "bay":
            changed = fp.add_bay(rng, outline)
        else:
            continue  # a diagonal cut happens during the partition
        outline = changed if changed is not None else outline
    return outline


def _clamp_single_room(outline: Polygon, max_size: float) -> Polygon:
    x0, y0, x1, y1 = outline.bounds
    scale = min(1.0, max_size / max(x1 - x0, y1 - y0))
    if scale >= 1.0:
        return outline
    coords = (np.asarray(outline.exterior.coords) - [x0, y0]) * scale + [x0, y0]
    return Polygon(np.round(coords, 2))


def _interiors(cells: list[Cell], walls: list[Wall], outline: Polygon, t_ext: float) -> list[Polygon] | None:
    """Each cell minus the wall mass: the room as its inner wall faces enclose it."""
    inner = outline.buffer(-t_ext / 2, join_style="mitre")
    mass = unary_union(_wall_bodies(walls, outline)) if walls else Polygon()
    rooms = []
    for cell in cells:
        interior = cell.polygon.intersection(inner).difference(mass)
        parts = [interior] if isinstance(interior, Polygon) else list(getattr(interior, "geoms", []))
        parts = [p for p in parts if isinstance(p, Polygon) and p.area > 1e-4]
        if not parts:
            return None
        parts.sort(key=lambda p: -p.area)
        main = parts[0]
        if sum(p.area for p in parts[1:]) > 0.05 or main.area < 3.0 or main.interiors:
            return None
        main = orient(snap(main).simplify(1e-4), 1.0)
        if not main.is_valid:
            return None
        rooms.append(main)
    return rooms


def _wall_bodies(walls: list[Wall], outline: Polygon) -> list[Polygon]:
    """Each wall's footprint; at an L-corner with another wall its end is pushed into that wall.

    Two walls that end at the same point, flat at each other's centre line, leave the outer corner of
    the L open; going on by half of the other (perpendicular) wall's thickness fills it. Where a wall
    ends against the middle of another one (a T) or on the facade, flat at the centre line is already
    inside that wall.
    """
    seg = np.array([np.asarray(w.line.coords)[[0, -1]].ravel() for w in walls]).reshape(-1, 4)
    a, b = seg[:, :2], seg[:, 2:]
    u = (b - a) / np.maximum(np.linalg.norm(b - a, axis=1), 1e-12)[:, None]
    thickness = np.array([w.thickness for w in walls])
    ring = polygon_edges(outline)
    bodies = []
    for i, wall in enumerate(walls):
        ends = []
        for end in (a[i], b[i]):
            on_wall = _segment_distance(end, seg) < 1e-6
            on_wall[i] = False
            at_end = np.minimum(np.linalg.norm(a - end, axis=1), np.linalg.norm(b - end, axis=1)) < 1e-6
            through = np.any(on_wall & ~at_end) or _segment_distance(end, ring).min() < 1e-6
            square = on_wall & at_end & (np.abs(u @ u[i]) < 1e-6)
            ends.append(0.0 if through or not square.any() else float(thickness[square].max()) / 2)
        extended = LineString([a[i] - u[i] * ends[0], b[i] + u[i] * ends[1]])
        bodies.append(extended.buffer(wall.thickness / 2, cap_style="flat", join_style="mitre"))
    return bodies


def _segment_distance(point: np.ndarray, segments: np.ndarray) -> np.ndarray:
    a, b = segments[:, :2], segments[:, 2:]
    ab = b - a
    t = np.clip(np.sum((point - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
    return np.linalg.norm(a + ab * t[:, None] - point, axis=1)


def _contacts(cells: list[Cell], walls: list[Wall], outline: Polygon, t_ext: float):
    """Wall segments shared by each pair of cells, and each cell's segments on the facade."""
    edges = [polygon_edges(c.polygon) for c in cells]
    chords = np.array([np.asarray(w.line.coords)[[0, -1]].ravel() for w in walls]).reshape(-1, 4)
    thickness = np.array([w.thickness for w in walls])
    shared: dict[tuple[int, int], list[Segment]] = {}
    for i in range(len(cells)):
        for j in range(i + 1, len(cells)):
            if not _bounds_touch(cells[i].polygon.bounds, cells[j].polygon.bounds):
                continue
            for _, _, a, b in collinear_overlaps(edges[i], edges[j]):
                t = float(thickness[_nearest_segment((a + b) / 2, chords)]) if len(chords) else t_ext
                shared.setdefault((i, j), []).append(Segment(a, b, t, []))
    ring = polygon_edges(outline)
    facade = [[Segment(a, b, t_ext, []) for _, _, a, b in collinear_overlaps(e, ring)] for e in edges]
    return shared, facade


def _nearest_segment(point: np.ndarray, segments: np.ndarray) -> int:
    return int(np.argmin(_segment_distance(point, segments)))


def _has_diagonal_edge(polygon: Polygon, min_length: float = 0.2, tolerance_deg: float = 1.0) -> bool:
    coords = np.asarray(polygon.exterior.coords)
    d = np.diff(coords, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    angles = np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 90.0
    off = np.minimum(angles, 90.0 - angles)
    return bool(np.any((lengths >= min_length) & (off > tolerance_deg)))


def _longest_side(polygon: Polygon) -> float:
    x0, y0, x1, y1 = polygon.bounds
    return max(x1 - x0, y1 - y0)


def _bounds_touch(a, b, eps: float = 0.01) -> bool:
    return a[0] <= b[2] + eps and b[0] <= a[2] + eps and a[1] <= b[3] + eps and b[1] <= a[3] + eps
