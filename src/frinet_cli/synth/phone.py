"""A phone-LiDAR capture (generator 3): a phone walked through the flat, exported as a mesh.

What sets it apart from a laser on a tripod and from generator 2's ``aimed_high``:

* a walk: positions every 1.2-1.8 m through every room, visited room by room through the doors, the
  phone at chest height; a return only within 3-5 m of the phone;
* dense floor and ceiling (the phone sweeps them while walking), patchy walls (stretches of a metre or so
  that were never pointed at), heavy furniture;
* drift that accumulates along the walk: the phone's odometry is off by a few centimetres and a fraction
  of a degree by the end, each point by the drift of the position it was seen from;
* the uneven sampling of a mesh export: points gather at the mesh's vertices, whose spacing grows with
  the distance from the walk (3-6 cm near it, 2.5 times that beyond 3 m), with little noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import unary_union

from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.furniture import Box
from frinet_cli.synth.layout import Layout

_HASH = np.array([73856093, 19349663, 83492791], dtype=np.int64)
_TABLE = 8191  # entries of the per-cell random tables (a prime: the hashed cells spread over it)
_LEVELS = (1.0, 1.6, 2.5)  # mesh spacing near the walk (< 1.5 m), at 1.5-3 m, beyond


@dataclass(frozen=True)
class PhoneLidar:
    probability: float = 0.2
    max_range: tuple[float, float] = (3.0, 5.0)  # metres
    spacing: tuple[float, float] = (1.2, 1.8)  # between positions of the walk
    height: tuple[float, float] = (1.1, 1.6)  # the phone, above the floor
    drift: tuple[float, float] = (0.02, 0.06)  # metres, the largest offset along the walk
    drift_yaw_deg: tuple[float, float] = (0.1, 0.5)  # the largest turn along the walk
    mesh_spacing: tuple[float, float] = (0.03, 0.06)  # vertex spacing near the walk
    patch: tuple[float, float] = (0.5, 1.0)  # side of a wall patch that is seen or not as a whole
    patch_missing: tuple[float, float] = (0.2, 0.4)  # share of wall patches next to empty
    noise: tuple[float, float] = (0.002, 0.006)  # the mesh is smooth
    floor_density: tuple[float, float] = (1.6, 2.6)  # relative to walls
    ceiling_density: tuple[float, float] = (1.4, 2.4)
    saturation_distance: tuple[float, float] = (0.9, 1.4)  # density falls off quickly away from the walk
    clutter: str = "heavy"


def phone_path(rng, layout: Layout, boxes: list[Box], spec: PhoneLidar) -> tuple[np.ndarray, np.ndarray]:
    """The walk's positions in the order walked, (S, 3) in the layout frame, and the room of each: room
    by room from the entrance through the doors, each room covered on a grid clear of furniture."""
    spacing = rng.uniform(*spec.spacing)
    height = rng.uniform(*spec.height)
    blocked: dict[int, list] = {}
    for box in boxes:
        blocked.setdefault(box.room, []).append(box.footprint().buffer(0.25))
    positions, rooms = [], []
    here = _entrance(layout)
    for room_id in _room_order(layout):
        room = layout.rooms[room_id]
        free = room.polygon.buffer(-0.35)
        if room_id in blocked:
            free = free.difference(unary_union(blocked[room_id]))
        if free.is_empty:
            free = room.polygon
        for p in _tour(_cover(rng, free, spacing), here):
            z = min(height + rng.normal(0, 0.05), room.ceiling - 0.3)
            positions.append([p[0], p[1], z])
            rooms.append(room_id)
            here = p
    return np.array(positions, float), np.array(rooms, int)


def _cover(rng, free, spacing: float) -> np.ndarray:
    """Positions about ``spacing`` apart over the free floor: a fine grid thinned in random order (a
    coarse grid alone leaves a cluttered room with one position or none)."""
    x0, y0, x1, y1 = free.bounds
    step = spacing / 3
    gx, gy = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    grid = grid[shapely.contains_xy(free, grid[:, 0], grid[:, 1])]
    chosen: list[np.ndarray] = []
    for i in rng.permutation(len(grid)):
        if all(np.sum((grid[i] - c) ** 2) >= (0.9 * spacing) ** 2 for c in chosen):
            chosen.append(grid[i])
    if not chosen:
        rp = free.representative_point()
        chosen = [np.array([rp.x, rp.y])]
    return np.array(chosen)


def _entrance(layout: Layout) -> np.ndarray:
    door = next((d for d in layout.doors if -1 in d.rooms), None)
    if door is not None:
        return door.segment.mean(axis=0)
    centre = layout.footprint.centroid
    return np.array([centre.x, centre.y])


def _room_order(layout: Layout) -> list[int]:
    """Rooms breadth first through the doors from the entrance's room (any left over at the end)."""
    links: dict[int, set[int]] = {r.id: set() for r in layout.rooms}
    start = None
    for door in layout.doors:
        inside = [r for r in door.rooms if r >= 0]
        if -1 in door.rooms and inside and start is None:
            start = inside[0]
        if len(inside) == 2:
            links[inside[0]].add(inside[1])
            links[inside[1]].add(inside[0])
    order, queue = [], [start if start is not None else layout.rooms[0].id]
    while queue or len(order) < len(layout.rooms):
        if not queue:
            queue.append(next(r.id for r in layout.rooms if r.id not in order))
        room = queue.pop(0)
        if room in order:
            continue
        order.append(room)
        queue.extend(sorted(links[room] - set(order)))
    return order


def _tour(points: np.ndarray, start: np.ndarray) -> list[np.ndarray]:
    """Nearest neighbour first from ``start``: a walk that covers a room without crossing it often."""
    left = list(range(len(points)))
    here, out = start, []
    while left:
        nearest = min(left, key=lambda i: float(np.sum((points[i] - here) ** 2)))
        left.remove(nearest)
        here = points[nearest]
        out.append(here)
    return out


class PhoneEffects:
    """One phone scan's draws: its range, which wall patches it saw, its mesh and its drift."""

    def __init__(self, rng, spec: PhoneLidar, scanners: np.ndarray, table: sf.SurfaceTable):
        self.spec, self.table = spec, table
        self.max_range = float(rng.uniform(*spec.max_range))
        self.patch = float(rng.uniform(*spec.patch))
        missing = rng.uniform(*spec.patch_missing)
        self.patch_keep = np.where(rng.random(_TABLE) < missing, rng.uniform(0.0, 0.08, _TABLE),
                                   rng.uniform(0.4, 1.0, _TABLE))  # fmt: skip
        self.mesh_spacing = float(rng.uniform(*spec.mesh_spacing))
        self.mesh_offset = rng.uniform(0, 1, (len(_LEVELS), 3))
        self.mesh_jitter = rng.uniform(-0.3, 0.3, (_TABLE, 3))
        self.scanners = scanners
        self.offsets, self.turns = self._drift(rng, scanners)

    def _drift(self, rng, scanners: np.ndarray):
        """A random walk along the path, scaled to the drawn largest offset and turn; none at the start."""
        steps = np.linalg.norm(np.diff(scanners[:, :2], axis=0), axis=1) if len(scanners) > 1 else np.zeros(0)
        scale = np.sqrt(np.maximum(steps, 1e-3))[:, None]
        walk = np.vstack([np.zeros((1, 2)), np.cumsum(rng.normal(0, 1, (len(steps), 2)) * scale, axis=0)])
        turn = np.concatenate([[0.0], np.cumsum(rng.normal(0, 1, len(steps)) * scale[:, 0])])
        largest = max(float(np.linalg.norm(walk, axis=1).max()), 1e-9)
        walk *= rng.uniform(*self.spec.drift) / largest
        turn *= math.radians(rng.uniform(*self.spec.drift_yaw_deg)) / max(float(np.abs(turn).max()), 1e-9)
        return walk, turn

    def keep_factor(self, samples: sf.Samples) -> np.ndarray:
        """Wall patches the phone was pointed at or not (1 elsewhere)."""
        wall = np.isin(self.table.kind[samples.surface], (sf.WALL, sf.REVEAL, sf.GLASS))
        cell = np.floor(samples.xyz / self.patch).astype(np.int64)
        return np.where(wall, self.patch_keep[_hash(cell)], 1.0)

    def mesh(self, kept: sf.Samples, station: np.ndarray) -> sf.Samples:
        """Each point moved onto the nearest vertex of a jittered lattice, coarser away from the walk,
        then back onto its own surface (only the move along the surface is kept)."""
        distance = np.linalg.norm(kept.xyz - self.scanners[station], axis=1)
        level = np.clip((distance / 1.5).astype(int), 0, len(_LEVELS) - 1)
        h = self.mesh_spacing * np.asarray(_LEVELS)[level][:, None]
        offset = self.mesh_offset[level] * h
        cell = np.round((kept.xyz - offset) / h).astype(np.int64)
        vertex = (cell + self.mesh_jitter[_hash(cell + level[:, None] * 1_000_003)]) * h + offset
        normal = self.table.normal[kept.surface]
        move = vertex - kept.xyz
        move -= np.sum(move * normal, axis=1, keepdims=True) * normal
        return sf.Samples(kept.xyz + move, kept.surface)

    def drift(self, xyz: np.ndarray, station: np.ndarray) -> np.ndarray:
        """Each point turned about the walk's start and shifted by the drift where it was seen."""
        origin = self.scanners[0, :2]
        angle, offset = self.turns[station], self.offsets[station]
        c, s = np.cos(angle), np.sin(angle)
        rel = xyz[:, :2] - origin
        out = xyz.copy()
        out[:, 0] = origin[0] + c * rel[:, 0] - s * rel[:, 1] + offset[:, 0]
        out[:, 1] = origin[1] + s * rel[:, 0] + c * rel[:, 1] + offset[:, 1]
        return out

    def record(self) -> dict:
        path = np.linalg.norm(np.diff(self.scanners[:, :2], axis=0), axis=1).sum() if len(self.scanners) > 1 else 0.0
        return {
            "max_range_m": round(self.max_range, 3),
            "positions": int(len(self.scanners)),
            "path_m": round(float(path), 2),
            "drift_m": round(float(np.linalg.norm(self.offsets, axis=1).max()), 4),
            "drift_end_m": [round(float(v), 4) for v in self.offsets[-1]],
            "drift_yaw_deg": round(math.degrees(float(np.abs(self.turns).max())), 3),
            "mesh_spacing_m": round(self.mesh_spacing, 4),
            "wall_patch_m": round(self.patch, 3),
        }


def _hash(cell: np.ndarray) -> np.ndarray:
    return np.bitwise_xor.reduce(cell * _HASH, axis=1) % _TABLE
