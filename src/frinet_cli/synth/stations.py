"""Where the scanner stands: stations per room, clear of furniture, seeing every wall."""

from __future__ import annotations

import numpy as np
from shapely import Point
from shapely.prepared import prep

from frinet_cli.synth.furniture import Box
from frinet_cli.synth.layout import Layout
from frinet_cli.synth.openings import polygon_edges
from frinet_cli.synth.visibility import blocked_by_walls, pocket_edges


def place_stations(
    rng: np.random.Generator, layout: Layout, boxes: list[Box], height: tuple[float, float], mobile_probability: float
) -> tuple[np.ndarray, np.ndarray]:
    """Stations clear of furniture: one per room, more in large rooms, where walls hide corners and in
    a walked scan.

    In a non-convex room the stations are chosen greedily from random candidates so that together
    they see every stretch of wall, as a surveyor would set them up. Returns the (S, 3) positions in
    the layout frame and the room of each.
    """
    height = rng.uniform(*height)
    mobile = rng.random() < mobile_probability
    positions, rooms = [], []
    footprints: dict[int, list] = {}
    for box in boxes:
        footprints.setdefault(box.room, []).append(box.footprint().buffer(0.3))
    for room in layout.rooms:
        polygon = room.polygon
        pool = _station_candidates(rng, polygon, footprints.get(room.id, []))
        count = 1 if polygon.area < 22 else (2 if polygon.area < 45 else 3)
        if mobile:
            count = int(np.clip(round(polygon.area / 10) + 1, 2, 4))
        convex = polygon.convex_hull.area - polygon.area < 1e-3 * polygon.area
        if convex:
            found = [pool[0]]
            while len(found) < count and len(pool) > len(found):
                gaps = [min(np.linalg.norm(p - f) for f in found) for p in pool]
                found.append(pool[int(np.argmax(gaps))])
        else:
            found = _covering_stations(polygon, pool, max(count, 2))
            for p in pool:  # a walked scan also passes through the parts it already saw
                if len(found) >= count:
                    break
                if all(np.linalg.norm(p - f) > 1.0 for f in found):
                    found.append(p)
        z = min(height, room.ceiling - 0.3)
        for p in found:
            positions.append([p[0], p[1], z + rng.normal(0, 0.03)])
            rooms.append(room.id)
    return np.array(positions, float), np.array(rooms, int)


def _station_candidates(rng, polygon, blocked: list, n: int = 16) -> list[np.ndarray]:
    area = polygon.buffer(-0.5)
    if area.is_empty:
        area = polygon
    inside = prep(area)
    x0, y0, x1, y1 = area.bounds
    pool = []
    for _ in range(8 * n):
        p = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        point = Point(p)
        if inside.contains(point) and not any(f.contains(point) for f in blocked):
            pool.append(p)
            if len(pool) >= n:
                break
    if not pool:
        rp = polygon.representative_point()
        pool = [np.array([rp.x, rp.y])]
    return pool


def _covering_stations(polygon, pool: list[np.ndarray], limit: int) -> list[np.ndarray]:
    """Greedy set cover of points along the walls by candidate stations (2-D sight lines)."""
    edges = polygon_edges(polygon)
    pockets = pocket_edges(edges, polygon_edges(polygon.convex_hull))
    targets = []
    for ax, ay, bx, by in edges:
        a, b = np.array([ax, ay]), np.array([bx, by])
        length = float(np.linalg.norm(b - a))
        inward = np.array([-(b - a)[1], (b - a)[0]]) / max(length, 1e-12)
        for t in np.linspace(0, 1, max(2, int(length / 0.5)) + 1)[1:-1]:
            targets.append(a + (b - a) * t + inward * 0.05)
    targets = np.column_stack([np.array(targets), np.zeros(len(targets))])
    seen = np.array([~blocked_by_walls(np.array([p[0], p[1], 0.0]), targets, pockets) for p in pool])
    chosen: list[int] = []
    covered = np.zeros(len(targets), bool)
    while len(chosen) < limit and not covered.all():
        gain = (seen & ~covered).sum(axis=1)
        best = int(np.argmax(gain))
        if gain[best] == 0:
            break
        chosen.append(best)
        covered |= seen[best]
    return [pool[i] for i in chosen] or [pool[0]]
