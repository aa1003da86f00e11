"""What a scan of a flat catches outside it: the landing or building corridor beyond the entrance, a
neighbour's balcony, and the ground, facades and trees seen through the windows (generator 2).

None of it is a room of the ground truth. Its points are found by casting rays: a scanner inside sees
out through an opening (door or window) as if the opening were one more surface of its room, so each
ray through it keeps the scanner's angular density (``cos / d**2`` per unit of surface, as inside) and
ends on the first exterior surface it meets, or nowhere (the sky). An operator who stepped out onto the
landing adds a station there that casts rays all around.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import Point, Polygon
from shapely.geometry.polygon import orient

from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.furniture import Box
from frinet_cli.synth.layout import Layout
from frinet_cli.synth.openings import Opening, polygon_edges
from frinet_cli.synth.visibility import per_scanner_weights

_CONCRETE = [(150, 150, 145), (175, 170, 160), (120, 118, 115), (200, 195, 185)]
_FACADES = [(170, 110, 90), (200, 190, 170), (140, 140, 145), (225, 220, 205)]
_GROUND = [(95, 120, 70), (120, 115, 105), (80, 100, 60), (140, 135, 125)]


@dataclass(frozen=True)
class ExteriorConfig:
    """The exterior-clutter switch of generator 2 and what it may put outside the flat."""

    probability: float = 0.35  # of scenes
    entrance_probability: float = 0.8  # a landing or building corridor outside the entrance door
    corridor_fraction: float = 0.45  # of those: a long building corridor rather than a landing
    walked_out_probability: float = 0.2  # the operator stepped out onto it: one more station there
    walked_out_share: tuple[float, float] = (0.1, 0.3)  # of a full station's rays: a short look around
    balcony_probability: float = 0.3  # a neighbour's balcony (or a terrace) outside one window
    outdoors_probability: float = 0.85  # ground, facades across the street, trees, through the windows
    storeys: tuple[int, int] = (0, 6)  # the flat's floor above the ground (0: the ground floor)
    facade_gap: tuple[float, float] = (5.0, 25.0)  # from the flat's far side to the building opposite
    trees: tuple[int, int] = (0, 4)
    window_transmission: tuple[float, float] = (0.3, 0.9)  # of the rays a window's glass lets through
    sensor_range: tuple[float, float] = (8.0, 25.0)  # indoor scanners (depth cameras, handheld SLAM)
    max_fraction: float = 0.25  # of a scan's points, at most


@dataclass
class ExteriorScene:
    """Rectangles (``sf.Rectangles``, room -1), leafy spheres (x, y, z, r) and their colours, and the
    stations of an operator who walked outside."""

    rects: sf.Rectangles
    spheres: np.ndarray  # (K, 4)
    sphere_colour: np.ndarray  # (K, 3)
    stations: np.ndarray  # (W, 3)
    station_share: float  # of a full station's rays that each of them casts
    window_transmission: float
    sensor_range: float  # metres
    pieces: list[str]  # what was built: "landing", "corridor", "balcony", "ground", "facade", "trees"


def build_exterior(rng: np.random.Generator, layout: Layout, config: ExteriorConfig, scanner_z: float) -> ExteriorScene:
    """The exterior of ``layout`` (layout frame, metres); pieces that would overlap the flat are left out."""
    out = sf.RectangleList()
    pieces: list[str] = []
    stations: list[np.ndarray] = []
    spheres: list[tuple] = []
    footprint = layout.footprint
    storey_height = float(rng.uniform(2.8, 3.3))
    storey = int(rng.integers(config.storeys[0], config.storeys[1] + 1))
    # A ground floor still sits a step or more above the ground: level with the floor, the ground would
    # pass for more floor and stretch the plan's frame over the whole street.
    ground_z = -storey * storey_height - float(rng.uniform(0.25, 1.0))
    _add_facade_ring(out, layout, ground_z if storey == 0 else -0.3)

    entrance = next((d for d in layout.doors if -1 in d.rooms), None)
    if entrance is not None and rng.random() < config.entrance_probability:
        corridor = rng.random() < config.corridor_fraction
        made = _entrance_patch(rng, out, layout, entrance, corridor)
        if made is not None:
            pieces.append("corridor" if corridor else "landing")
            if rng.random() < config.walked_out_probability:
                stations.append(np.array([made[0], made[1], scanner_z]))
    if layout.windows and rng.random() < config.balcony_probability:
        window = layout.windows[int(rng.integers(len(layout.windows)))]
        if _balcony(rng, out, footprint, window):
            pieces.append("balcony")
    if layout.windows and rng.random() < config.outdoors_probability:
        x0, y0, x1, y1 = footprint.bounds
        reach = 80.0
        colour = np.array(_GROUND[rng.integers(len(_GROUND))], float)
        out.add(np.array([x0 - reach, y0 - reach, ground_z]), np.array([x1 - x0 + 2 * reach, 0, 0]),
                np.array([0, y1 - y0 + 2 * reach, 0]), np.array([0, 0, 1.0]), -1, sf.EXTERIOR, colour)  # fmt: skip
        pieces.append("ground")
        if _facades(rng, out, layout, config, ground_z):
            pieces.append("facade")
        for _ in range(int(rng.integers(config.trees[0], config.trees[1] + 1))):
            tree = _tree(rng, footprint, layout.windows, ground_z)
            if tree is not None:
                spheres.append(tree)
        if spheres:
            pieces.append("trees")
    sphere_colour = np.array(
        [[60 + 40 * rng.random(), 90 + 60 * rng.random(), 40 + 30 * rng.random()] for _ in spheres]
    )
    return ExteriorScene(
        out.pack(),
        np.array(spheres, float).reshape(-1, 4),
        sphere_colour.reshape(-1, 3),
        np.array(stations, float).reshape(-1, 3),
        float(rng.uniform(*config.walked_out_share)),
        float(rng.uniform(*config.window_transmission)),
        float(rng.uniform(*config.sensor_range)),
        pieces,
    )


def exterior_points(
    rng: np.random.Generator,
    scene: ExteriorScene,
    layout: Layout,
    scanners: np.ndarray,
    scanner_room: np.ndarray,
    boxes: list[Box],
    surface_density: float,
    saturation: float,
    max_range: float | None = None,
) -> np.ndarray:
    """Points on ``scene`` seen through the flat's outer openings and from the outside stations, (n, 3).

    ``surface_density`` is the scan's candidate points per square metre and ``saturation`` its
    saturation distance: with them an opening gets the rays a wall of its size would get.
    """
    origins, directions = [], []
    for opening in layout.doors + layout.windows:
        if -1 not in opening.rooms:
            continue
        room = next(r for r in opening.rooms if r >= 0)
        stations = np.nonzero(scanner_room == room)[0]
        if len(stations) == 0:
            continue
        corner, u, v, outward = _aperture(opening, layout.footprint)
        area = float(np.linalg.norm(u) * np.linalg.norm(v))
        count = rng.poisson(area * surface_density)
        q = corner + rng.random((count, 1)) * u + rng.random((count, 1)) * v
        inward = np.tile(-outward, (count, 1))
        room_boxes = [b for b in boxes if b.room == room]
        weights = per_scanner_weights(q, inward, scanners[stations], room_boxes, None, max_range)
        best = weights.argmax(axis=0)
        chance = np.minimum(1.0, weights.max(axis=0, initial=0.0) * saturation**2)
        if opening.kind == "window":
            chance *= scene.window_transmission
        keep = rng.random(count) < chance
        source = scanners[stations[best[keep]]]
        origins.append(q[keep])
        directions.append(q[keep] - source)
    for station in scene.stations:  # rays all around, as many per steradian as through an opening
        count = rng.poisson(4 * np.pi * surface_density * saturation**2 * scene.station_share)
        d = rng.normal(size=(count, 3))
        origins.append(np.tile(station, (count, 1)))
        directions.append(d)
    if not origins:
        return np.zeros((0, 3))
    origin, direction = np.vstack(origins), np.vstack(directions)
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
    t = cast(rng, scene, origin, direction)
    # Measured from the opening, so a little generous: the sensor stands behind it.
    hit = t <= (scene.sensor_range if max_range is None else min(max_range, scene.sensor_range))
    end = origin[hit] + direction[hit] * t[hit, None]
    # The flat's inside is not part of this scene: a ray that passes back into it (through another
    # opening, or from the landing through the door) would be stopped by what is there, so it is dropped.
    inside = shapely.intersects(
        shapely.linestrings(np.stack([origin[hit, :2], end[:, :2]], axis=1)), layout.footprint.buffer(-0.02)
    )
    return end[~inside]


def exterior_colours(rng: np.random.Generator, scene: ExteriorScene, xyz: np.ndarray) -> np.ndarray:
    """The colour of the nearest exterior surface of each point, with sensor noise."""
    colour = np.full((len(xyz), 3), 128.0)
    best = np.full(len(xyz), np.inf)
    r = scene.rects
    for k in range(len(r)):
        distance = np.abs((xyz - r.origin[k]) @ r.normal[k])
        closer = distance < best
        best[closer], colour[closer] = distance[closer], r.colour[k]
    for (cx, cy, cz, radius), c in zip(scene.spheres, scene.sphere_colour):
        distance = np.maximum(np.linalg.norm(xyz - [cx, cy, cz], axis=1) - radius, 0.0)
        closer = distance < best
        best[closer], colour[closer] = distance[closer], c
    return colour + rng.normal(0, 6.0, colour.shape)


def cast(rng: np.random.Generator, scene: ExteriorScene, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Distance along each ray to its first hit (inf for none). Trees are porous: a ray that enters a
    crown stops inside it with some probability, at a random depth (leaves, not a shell)."""
    best = np.full(len(origin), np.inf)
    r = scene.rects
    for k in range(len(r)):
        denom = direction @ r.normal[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((r.origin[k] - origin) @ r.normal[k]) / denom
        ok = (np.abs(denom) > 1e-9) & (t > 1e-3) & (t < best)
        rel = origin + direction * np.where(ok, t, 0.0)[:, None] - r.origin[k]
        a = rel @ r.u[k] / (r.u[k] @ r.u[k])
        b = rel @ r.v[k] / (r.v[k] @ r.v[k])
        ok &= (a >= 0) & (a <= 1) & (b >= 0) & (b <= 1)
        best[ok] = t[ok]
    for cx, cy, cz, radius in scene.spheres:
        rel = origin - [cx, cy, cz]
        half_b = np.sum(rel * direction, axis=1)
        disc = half_b**2 - (np.sum(rel * rel, axis=1) - radius**2)
        inside = disc > 0
        root = np.sqrt(np.where(inside, disc, 0.0))
        entry = -half_b - root
        depth = rng.uniform(0.0, 0.4, len(origin)) * 2 * root
        t = entry + depth
        ok = inside & (entry > 1e-3) & (t < best) & (rng.random(len(origin)) < 0.65)
        best[ok] = t[ok]
    return best


def _aperture(opening: Opening, footprint: Polygon):
    """An outer opening as a rectangle on the facade's outer face: corner, u, v and the outward normal."""
    along = opening.end - opening.start
    normal = np.array([-along[1], along[0]]) / max(opening.width, 1e-9)
    mid = (opening.start + opening.end) / 2
    if footprint.contains(Point(mid + normal * (opening.thickness / 2 + 0.2))):
        normal = -normal
    start = opening.start + normal * opening.thickness / 2
    corner = np.array([start[0], start[1], opening.bottom])
    return (
        corner,
        np.array([along[0], along[1], 0.0]),
        np.array([0.0, 0.0, opening.top - opening.bottom]),
        np.array([normal[0], normal[1], 0.0]),
    )


def _add_facade_ring(out: sf.RectangleList, layout: Layout, bottom: float) -> None:
    """The flat's own outer walls, openings cut out: a ray leaving one window may meet another wing."""
    top = layout.ceiling + 0.3
    outer = [o for o in layout.doors + layout.windows if -1 in o.rooms]
    colour = np.array(_FACADES[0], float)
    for ax, ay, bx, by in polygon_edges(orient(layout.footprint, 1.0)):
        a, b = np.array([ax, ay]), np.array([bx, by])
        length = float(np.linalg.norm(b - a))
        if length < 1e-3:
            continue
        u = (b - a) / length
        outward = np.array([u[1], -u[0]])  # the footprint is counter-clockwise
        cutouts = []
        for o in outer:
            offset = [float(np.dot(p - a, outward)) for p in (o.start, o.end)]
            if max(abs(offset[0] + o.thickness / 2), abs(offset[1] + o.thickness / 2)) > 0.03:
                continue
            s0, s1 = sorted(float(np.dot(p - a, u)) for p in (o.start, o.end))
            cutouts.append((s0, s1, o.bottom - bottom, o.top - bottom))
        for s0, s1, z0, z1 in sf.wall_pieces(length, top - bottom, cutouts):
            origin = np.array([a[0] + u[0] * s0, a[1] + u[1] * s0, bottom + z0])
            out.add(origin, np.array([u[0], u[1], 0.0]) * (s1 - s0), np.array([0, 0, z1 - z0]),
                    np.array([outward[0], outward[1], 0.0]), -1, sf.EXTERIOR, colour)  # fmt: skip


def _entrance_patch(rng, out: sf.RectangleList, layout: Layout, door: Opening, corridor: bool):
    """A landing (2-4.5 m wide, 1.5-3 m deep) or building corridor (6-16 m long) outside the entrance:
    floor, ceiling and far and end walls. Returns its centre (x, y), or None where it would overlap the
    flat (a door in the notch of an L)."""
    corner, u3, _, n3 = _aperture(door, layout.footprint)
    u, n = u3[:2] / door.width, n3[:2]
    width = rng.uniform(6.0, 16.0) if corridor else rng.uniform(2.0, 4.5)
    depth = rng.uniform(1.4, 2.2) if corridor else rng.uniform(1.5, 3.0)
    lo = -rng.uniform(0.2, max(0.25, width - door.width - 0.2))
    hi = lo + width
    height = rng.uniform(2.4, 3.0)
    base = corner[:2]
    patch = _quad(base, u, n, lo, hi, 0.02, depth)
    if patch.intersection(layout.footprint).area > 1e-3:
        return None
    colour = np.array(_CONCRETE[rng.integers(len(_CONCRETE))], float)
    wall = np.clip(colour + rng.uniform(20, 50), 0, 255)
    origin = np.array([*(base + u * lo), 0.0])
    along, across = np.array([*(u * width), 0.0]), np.array([*(n * depth), 0.0])
    up = np.array([0.0, 0.0, height])
    out.add(origin, along, across, np.array([0, 0, 1.0]), -1, sf.EXTERIOR, colour)  # floor
    out.add(origin + up, along, across, np.array([0, 0, -1.0]), -1, sf.EXTERIOR, wall)  # ceiling
    out.add(origin + across, along, up, -n3, -1, sf.EXTERIOR, wall)  # the far wall
    ends = (rng.random() < 0.5, rng.random() < 0.5) if corridor else (True, True)  # a corridor goes on
    if ends[0]:
        out.add(origin, across, up, u3 / door.width, -1, sf.EXTERIOR, wall)
    if ends[1]:
        out.add(origin + along, across, up, -u3 / door.width, -1, sf.EXTERIOR, wall)
    centre = base + u * (door.width / 2) + n * (depth / 2)
    return float(centre[0]), float(centre[1])


def _balcony(rng, out: sf.RectangleList, footprint: Polygon, window: Opening) -> bool:
    """A slab with a parapet on three sides outside ``window`` (not the flat's: no door reaches it)."""
    corner, u3, _, n3 = _aperture(window, footprint)
    u, n = u3[:2] / window.width, n3[:2]
    base = corner[:2]
    extra = rng.uniform(0.3, 1.5)
    lo, hi = -extra, window.width + rng.uniform(0.3, 1.5)
    depth = rng.uniform(1.0, 1.8)
    if _quad(base, u, n, lo, hi, 0.02, depth).intersection(footprint).area > 1e-3:
        return False
    slab_z = -rng.uniform(0.0, 0.2)
    parapet = rng.uniform(0.9, 1.15)
    colour = np.array(_CONCRETE[rng.integers(len(_CONCRETE))], float)
    u3 = u3 / window.width
    origin = np.array([*(base + u * lo), slab_z])
    along3, across3, up = u3 * (hi - lo), n3 * depth, np.array([0, 0, parapet])
    out.add(origin, along3, across3, np.array([0, 0, 1.0]), -1, sf.EXTERIOR, colour)
    out.add(origin + across3, along3, up, -n3, -1, sf.EXTERIOR, colour)
    out.add(origin, across3, up, u3, -1, sf.EXTERIOR, colour)
    out.add(origin + along3, across3, up, -u3, -1, sf.EXTERIOR, colour)
    return True


def _facades(rng, out: sf.RectangleList, layout: Layout, config: ExteriorConfig, ground_z: float) -> bool:
    """A building across the street opposite some windows: a wall facing the flat, beyond its far side."""
    coords = np.asarray(layout.footprint.exterior.coords)
    made = False
    for window in layout.windows:
        if rng.random() < 0.5:
            continue
        corner, u3, _, n3 = _aperture(window, layout.footprint)
        n = n3[:2]
        u = np.array([-n[1], n[0]])
        reach = float(np.max((coords - corner[:2]) @ n))  # the flat's farthest point that way
        gap = reach + rng.uniform(*config.facade_gap)
        width = rng.uniform(20.0, 60.0)
        height = rng.uniform(8.0, 30.0)
        start = corner[:2] + n * gap - u * width * rng.uniform(0.2, 0.8)
        colour = np.array(_FACADES[rng.integers(len(_FACADES))], float)
        out.add(np.array([*start, ground_z]), np.array([*(u * width), 0.0]), np.array([0, 0, height]),
                np.array([-n[0], -n[1], 0.0]), -1, sf.EXTERIOR, colour)  # fmt: skip
        made = True
    return made


def _tree(rng, footprint, windows: list[Opening], ground_z: float) -> tuple | None:
    """A crown (x, y, z, r) in front of a window, clear of the flat by a metre."""
    window = windows[int(rng.integers(len(windows)))]
    corner, u3, _, n3 = _aperture(window, footprint)
    radius = rng.uniform(1.2, 3.2)
    centre = (
        corner[:2]
        + u3[:2] / 2
        + n3[:2] * rng.uniform(radius + 1.5, radius + 10.0)
        + rng.uniform(-4, 4) * np.array([-n3[1], n3[0]])
    )
    if footprint.distance(Point(centre)) < radius + 1.0:
        return None
    z = ground_z + rng.uniform(2.0, 6.0) + radius
    return float(centre[0]), float(centre[1]), float(z), float(radius)


def _quad(base: np.ndarray, u: np.ndarray, n: np.ndarray, s0: float, s1: float, d0: float, d1: float) -> Polygon:
    """The rectangle ``s0..s1`` along ``u`` and ``d0..d1`` along ``n`` from ``base``."""
    return Polygon([base + u * s0 + n * d0, base + u * s1 + n * d0, base + u * s1 + n * d1, base + u * s0 + n * d1])
