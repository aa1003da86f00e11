"""The surfaces of a furnished flat that a scan can capture, built from its layout.

Every room contributes the inner faces of its walls, from the floor to its ceiling, with door and
window openings (and sometimes a missing stretch) cut out, its floor and ceiling; every opening its
reveals (jambs, lintel, sill) and, for a window, a faint pane; every piece of furniture its sides and
top. Balconies have a parapet instead of a full-height facade.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely import LineString, Point, unary_union
from shapely.prepared import prep

from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.furniture import Box
from frinet_cli.synth.layout import Layout
from frinet_cli.synth.openings import Opening, polygon_edges


class Style:
    """Colours of one flat: a wall paint, a floor per room, a ceiling white."""

    def __init__(self, rng, layout: Layout):
        walls = [(236, 233, 226), (222, 216, 204), (205, 208, 212), (242, 242, 240), (214, 202, 186), (190, 200, 190)]
        floors = [(150, 108, 70), (176, 140, 100), (120, 84, 56), (200, 198, 192), (160, 160, 165), (96, 92, 90)]
        base = np.array(walls[rng.integers(len(walls))], float)
        self.wall = {r.id: np.clip(base + rng.normal(0, 6, 3), 0, 255) for r in layout.rooms}
        self.floor = {r.id: np.array(floors[rng.integers(len(floors))], float) for r in layout.rooms}
        self.ceiling = np.array([246.0, 246.0, 244.0])
        self.glass = np.array([90.0, 110.0, 125.0])


@dataclass(frozen=True)
class MissingWalls:
    """Stretches of wall that a scan lacks (glass, mirrors, a skipped corner). Generator 1 draws the
    defaults with the scan's ``missing_wall_probability``; generator 2's switch removes longer stretches
    from both faces of the wall, as a glass partition or an unscanned side would."""

    probability: float
    count: tuple[int, int] = (1, 2)  # stretches, when there are any
    span: tuple[float, float] = (0.3, 0.7)  # fraction of the face's length
    from_floor: float = 0.6  # the stretch starts at the floor; otherwise at 0.3-1.2 m
    both_faces: bool = False  # also cut the same stretch from the wall's other face


def scene_rectangles(
    rng: np.random.Generator, layout: Layout, boxes: list[Box], style: Style, missing_walls: MissingWalls
) -> sf.Rectangles:
    """Wall faces (with their openings cut out), window panes, reveals and furniture sides."""
    out = sf.RectangleList()
    facade = prep(layout.outline.exterior.buffer(layout.exterior_thickness / 2 + 0.03))
    missing = _missing_walls(rng, layout, missing_walls)
    for room in layout.rooms:
        openings = [o for o in layout.doors + layout.windows if room.id in o.rooms]
        edges = polygon_edges(room.polygon)
        parapet = rng.uniform(1.0, 1.2) if room.label == "balcony" else None
        for k, (ax, ay, bx, by) in enumerate(edges):
            a, b = np.array([ax, ay]), np.array([bx, by])
            length = float(np.linalg.norm(b - a))
            if length < 1e-3:
                continue
            u = (b - a) / length
            inward = np.array([-u[1], u[0]])
            cutouts, panes = _face_cutouts(a, u, inward, length, openings)
            cutouts += missing.get((room.id, k), [])
            if parapet is not None and facade.contains(_midpoint(a, b)):
                cutouts.append((0.0, length, parapet, room.ceiling))
            colour = style.wall[room.id]
            u3, n3 = np.array([u[0], u[1], 0.0]), np.array([inward[0], inward[1], 0.0])
            for s0, s1, z0, z1 in sf.wall_pieces(length, room.ceiling, cutouts):
                origin = np.array([a[0] + u[0] * s0, a[1] + u[1] * s0, z0])
                out.add(origin, u3 * (s1 - s0), np.array([0, 0, z1 - z0]), n3, room.id, sf.WALL, colour)
            for s0, s1, z0, z1, depth, density in panes:  # window glass, curtains and blinds
                origin = np.array([a[0] + u[0] * s0 - inward[0] * depth, a[1] + u[1] * s0 - inward[1] * depth, z0])
                out.add(origin, u3 * (s1 - s0), np.array([0, 0, z1 - z0]), n3, room.id, sf.GLASS, style.glass, density)
    for opening in layout.doors + layout.windows:
        _add_reveals(out, opening, style)
    for box in boxes:
        _add_box(out, box)
    return out.pack()


def _face_cutouts(a, u, inward, length, openings: list[Opening]):
    """Openings that pierce this face, as (s0, s1, z0, z1) in face coordinates, and their panes."""
    cutouts, panes = [], []
    for o in openings:
        d = o.end - o.start
        w = float(np.linalg.norm(d))
        if w < 1e-6 or abs(u[0] * d[1] - u[1] * d[0]) / w > 1e-3:
            continue
        mid = (o.start + o.end) / 2
        if abs(float(np.dot(mid - a, inward)) + o.thickness / 2) > 0.03:
            continue  # parallel but on another wall
        s0, s1 = sorted((float(np.dot(o.start - a, u)), float(np.dot(o.end - a, u))))
        s0, s1 = max(s0, 0.0), min(s1, length)
        if s1 - s0 < 0.05:
            continue
        cutouts.append((s0, s1, o.bottom, o.top))
        if o.kind == "window":
            panes.append((s0, s1, o.bottom, o.top, o.thickness / 2, 0.08))
    return cutouts, panes


def _add_reveals(out: sf.RectangleList, o: Opening, style: Style) -> None:
    """Jambs, lintel and sill: the wall's thickness seen inside the opening."""
    rooms = [r for r in o.rooms if r >= 0]
    if not rooms:
        return
    d = o.end - o.start
    w = float(np.linalg.norm(d))
    u = d / w
    n = np.array([-u[1], u[0]])
    u3, n3 = np.array([u[0], u[1], 0.0]), np.array([n[0], n[1], 0.0])
    t = o.thickness
    height = np.array([0.0, 0.0, o.top - o.bottom])
    share = 1.0 / len(rooms)
    for room in rooms:
        colour = style.wall[room]
        for end, facing in ((o.start, u3), (o.end, -u3)):
            origin = np.array([end[0] - n[0] * t / 2, end[1] - n[1] * t / 2, o.bottom])
            out.add(origin, n3 * t, height, facing, room, sf.REVEAL, colour, share)
        lintel = np.array([o.start[0] - n[0] * t / 2, o.start[1] - n[1] * t / 2, o.top])
        out.add(lintel, u3 * w, n3 * t, np.array([0, 0, -1.0]), room, sf.REVEAL, colour, share)
        if o.kind == "window":
            sill = lintel.copy()
            sill[2] = o.bottom
            out.add(sill, u3 * w, n3 * t, np.array([0, 0, 1.0]), room, sf.REVEAL, colour, share)


def _add_box(out: sf.RectangleList, box: Box) -> None:
    u, v = box.axes
    hu = np.array([u[0], u[1], 0.0]) * box.half[0]
    hv = np.array([v[0], v[1], 0.0]) * box.half[1]
    c = np.array([box.centre[0], box.centre[1], box.z0])
    h = np.array([0.0, 0.0, box.z1 - box.z0])
    corner = c - hu - hv
    top = corner + h
    kind = sf.WALL if box.wall else sf.FURNITURE
    if not box.wall:  # a stub's top is in the ceiling
        out.add(top, 2 * hu, 2 * hv, np.array([0, 0, 1.0]), box.room, kind, box.colour)
    if box.z0 > 0.15:
        out.add(corner, 2 * hu, 2 * hv, np.array([0, 0, -1.0]), box.room, kind, box.colour)
    nu, nv = hu / max(box.half[0], 1e-9), hv / max(box.half[1], 1e-9)
    out.add(corner, 2 * hu, h, -nv, box.room, kind, box.colour)
    out.add(corner + 2 * hv, 2 * hu, h, nv, box.room, kind, box.colour)
    out.add(corner, 2 * hv, h, -nu, box.room, kind, box.colour)
    out.add(corner + 2 * hu, 2 * hv, h, nu, box.room, kind, box.colour)


def _missing_walls(rng, layout: Layout, spec: MissingWalls) -> dict[tuple[int, int], list[tuple]]:
    """Sometimes a stretch of some wall faces is not in the scan: (room, edge) -> [(s0, s1, z0, z1)]."""
    out: dict[tuple[int, int], list[tuple]] = {}
    if rng.random() >= spec.probability:
        return out
    faces = [(r, k, length) for r in layout.rooms for k, length in enumerate(_edge_lengths(r.polygon)) if length > 1.5]
    if not faces:
        return out
    for _ in range(int(rng.integers(spec.count[0], spec.count[1] + 1))):
        room, k, length = faces[rng.integers(len(faces))]
        span = rng.uniform(*spec.span) * length
        s0 = rng.uniform(0.0, length - span)
        z0 = 0.0 if rng.random() < spec.from_floor else rng.uniform(0.3, 1.2)
        out.setdefault((room.id, k), []).append((s0, s0 + span, z0, room.ceiling))
        if spec.both_faces:
            for key, stretch in _other_faces(layout, room.id, k, s0, s0 + span, z0):
                out.setdefault(key, []).append(stretch)
    return out


def _other_faces(layout: Layout, room_id: int, k: int, s0: float, s1: float, z0: float):
    """The same stretch on the faces of other rooms across the wall: antiparallel edges within 0.4 m
    behind this one (the thickest wall is 32 cm), as (room, edge) and (s0, s1, z0, z1) on that face."""
    ax, ay, bx, by = polygon_edges(layout.rooms[room_id].polygon)[k]
    a, b = np.array([ax, ay]), np.array([bx, by])
    u = (b - a) / np.linalg.norm(b - a)
    inward = np.array([-u[1], u[0]])
    ends = [a + u * s0, a + u * s1]
    for other in layout.rooms:
        if other.id == room_id:
            continue
        for j, (cx, cy, dx, dy) in enumerate(polygon_edges(other.polygon)):
            c, d = np.array([cx, cy]), np.array([dx, dy])
            length = float(np.linalg.norm(d - c))
            if length < 1e-3:
                continue
            v = (d - c) / length
            behind = float(np.dot(c - a, inward))
            if (
                float(np.dot(u, v)) > -0.999
                or not -0.4 < behind < -0.05
                or abs(float(np.dot(d - a, inward)) - behind) > 1e-3
            ):
                continue
            t0, t1 = sorted(float(np.dot(p - c, v)) for p in ends)
            t0, t1 = max(t0, 0.0), min(t1, length)
            if t1 - t0 > 0.05:
                yield (other.id, j), (t0, t1, z0, other.ceiling)


def scene_flats(layout: Layout, style: Style, floor_density: float, ceiling_density: float) -> list[sf.Flat]:
    """Floors, ceilings and door thresholds; densities are relative to the walls'."""
    flats = []
    stubs = layout.open_plan.stub_footprints() if layout.open_plan is not None else []
    for room in layout.rooms:
        polygon = room.polygon
        if stubs and room.id == layout.open_plan.room:  # no floor or ceiling inside a stub of wall
            polygon = polygon.difference(unary_union(stubs))
        flats.append(sf.Flat(polygon, 0.0, True, room.id, sf.FLOOR, style.floor[room.id], floor_density))
        if ceiling_density > 0:
            flats.append(sf.Flat(polygon, room.ceiling, False, room.id, sf.CEILING, style.ceiling, ceiling_density))
    for door in layout.doors:  # the threshold under a door belongs to the floor as well
        room = next(r for r in door.rooms if r >= 0)
        threshold = LineString(door.segment).buffer(door.thickness / 2, cap_style="flat")
        flats.append(sf.Flat(threshold, 0.0, True, room, sf.FLOOR, style.floor[room], floor_density))
    return flats


def _edge_lengths(polygon) -> np.ndarray:
    e = polygon_edges(polygon)
    return np.hypot(e[:, 2] - e[:, 0], e[:, 3] - e[:, 1])


def _midpoint(a, b) -> Point:
    return Point((a + b) / 2)
