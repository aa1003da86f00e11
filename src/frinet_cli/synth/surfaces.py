"""Flat surfaces to scan, and uniform point samples on them (vectorised).

Every wall face, reveal, furniture side and window pane is a rectangle ``origin + a*u + b*v`` with
``a, b`` in [0, 1]; floors and ceilings are room polygons at a height. Each surface carries the room it
faces (the scanners that can see it), a kind and a colour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import Polygon

WALL, FLOOR, CEILING, FURNITURE, REVEAL, GLASS, OUTLIER, EXTERIOR = range(8)
KIND_NAMES = ("wall", "floor", "ceiling", "furniture", "reveal", "glass", "outlier", "exterior")


@dataclass
class Rectangles:
    """P rectangles in 3-D; ``density`` is a per-rectangle multiplier on points per square metre."""

    origin: np.ndarray  # (P, 3)
    u: np.ndarray  # (P, 3)
    v: np.ndarray  # (P, 3)
    normal: np.ndarray  # (P, 3) unit, towards the scanner side
    room: np.ndarray  # (P,) int
    kind: np.ndarray  # (P,) int
    colour: np.ndarray  # (P, 3) float 0-255
    density: np.ndarray  # (P,)

    @property
    def area(self) -> np.ndarray:
        return np.linalg.norm(np.cross(self.u, self.v), axis=1)

    def __len__(self) -> int:
        return len(self.room)


class RectangleList:
    """Collects rectangles one by one, then packs them into arrays."""

    def __init__(self) -> None:
        self._rows: list[tuple] = []

    def add(self, origin, u, v, normal, room: int, kind: int, colour, density: float = 1.0) -> None:
        self._rows.append((origin, u, v, normal, room, kind, colour, density))

    def pack(self) -> Rectangles:
        if not self._rows:
            empty = np.zeros((0, 3))
            return Rectangles(empty, empty, empty, empty, np.zeros(0, int), np.zeros(0, int), empty, np.zeros(0))
        cols = list(zip(*self._rows))
        return Rectangles(
            np.asarray(cols[0], float),
            np.asarray(cols[1], float),
            np.asarray(cols[2], float),
            np.asarray(cols[3], float),
            np.asarray(cols[4], int),
            np.asarray(cols[5], int),
            np.asarray(cols[6], float),
            np.asarray(cols[7], float),
        )


@dataclass
class Flat:
    """A horizontal polygon (a floor, a ceiling, a door's threshold) at height ``z``."""

    polygon: Polygon
    z: float
    up: bool
    room: int
    kind: int
    colour: np.ndarray
    density: float = 1.0


@dataclass
class SurfaceTable:
    """Per-surface attributes, looked up by a sample's surface index (rectangles first, then flats)."""

    normal: np.ndarray  # (S, 3)
    room: np.ndarray  # (S,)
    kind: np.ndarray  # (S,)
    colour: np.ndarray  # (S, 3)

    @classmethod
    def build(cls, rects: Rectangles, flats: list[Flat]) -> SurfaceTable:
        normal = np.array([[0.0, 0.0, 1.0 if f.up else -1.0] for f in flats]).reshape(-1, 3)
        return cls(
            np.vstack([rects.normal, normal]),
            np.concatenate([rects.room, [f.room for f in flats]]).astype(int),
            np.concatenate([rects.kind, [f.kind for f in flats]]).astype(int),
            np.vstack([rects.colour, np.array([f.colour for f in flats], float).reshape(-1, 3)]),
        )


@dataclass
class Samples:
    """Candidate points and the surface each lies on (an index into a :class:`SurfaceTable`)."""

    xyz: np.ndarray  # (C, 3)
    surface: np.ndarray  # (C,) int

    @staticmethod
    def concat(parts: list[Samples]) -> Samples:
        return Samples(np.concatenate([p.xyz for p in parts]), np.concatenate([p.surface for p in parts]))

    def take(self, mask_or_index) -> Samples:
        return Samples(self.xyz[mask_or_index], self.surface[mask_or_index])

    def __len__(self) -> int:
        return len(self.surface)


def sample_surfaces(rects: Rectangles, flats: list[Flat], density: float, rng: np.random.Generator) -> Samples:
    """About ``density`` uniform points per square metre (times each surface's own multiplier)."""
    counts = rng.poisson(rects.area * rects.density * density)
    index = np.repeat(np.arange(len(rects)), counts)
    a = rng.random(len(index))[:, None]
    b = rng.random(len(index))[:, None]
    parts = [Samples(rects.origin[index] + a * rects.u[index] + b * rects.v[index], index)]
    for k, flat in enumerate(flats):
        xy = _inside(flat.polygon, density * flat.density, rng)
        xyz = np.column_stack([xy, np.full(len(xy), flat.z)])
        parts.append(Samples(xyz, np.full(len(xy), len(rects) + k)))
    return Samples.concat(parts)


def _inside(polygon: Polygon, density: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform points in a polygon: rejection sampling inside its bounding box."""
    x0, y0, x1, y1 = polygon.bounds
    n = rng.poisson(density * max((x1 - x0) * (y1 - y0), 1e-9))
    xy = rng.random((n, 2)) * [x1 - x0, y1 - y0] + [x0, y0]
    return xy[shapely.contains_xy(polygon, xy[:, 0], xy[:, 1])]


def wall_pieces(length: float, height: float, cutouts: list[tuple[float, float, float, float]]):
    """The rectangles ``(s0, s1, z0, z1)`` left of a ``length x height`` face after removing ``cutouts``.

    Cutouts are ``(s0, s1, z0, z1)`` boxes in the face's own coordinates (along the wall, height); the
    face is split into columns at every cutout edge and each column keeps its uncovered height ranges.
    """
    cuts = [(max(0.0, a), min(length, b), max(0.0, c), min(height, d)) for a, b, c, d in cutouts]
    cuts = [c for c in cuts if c[1] > c[0] and c[3] > c[2]]
    if not cuts:
        return [(0.0, length, 0.0, height)]
    breaks = sorted({0.0, length, *[c[0] for c in cuts], *[c[1] for c in cuts]})
    pieces = []
    for s0, s1 in zip(breaks[:-1], breaks[1:]):
        if s1 - s0 < 1e-6:
            continue
        mid = (s0 + s1) / 2
        covered = sorted((c[2], c[3]) for c in cuts if c[0] <= mid <= c[1])
        z = 0.0
        for z0, z1 in covered:
            if z0 > z:
                pieces.append((s0, s1, z, z0))
            z = max(z, z1)
        if z < height:
            pieces.append((s0, s1, z, height))
    return pieces
