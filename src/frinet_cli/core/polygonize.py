"""FRI-Net decoder output (lines + selection matrix) -> one clean room polygon.

A room is the union of convexes; a convex is the intersection of the half-planes its selection column
picks (``a*x + b*y + c <= 0`` in the decoder's normalised query space, see
:mod:`frinet_cli.core.transform`). Instead of the official pipeline (BSP "digest" into a planar graph,
integer casts, face tracing) each convex is clipped exactly in floating point and the room is their
union, so:

* a convex that reaches the clipping box ``[-1, 1]^2`` (twice the image) is unbounded and dropped, as in
  the official code; a convex that is empty, or thinner than ``min_convex_area_px``, is dropped;
* convexes that another convex already covers need no greedy redundancy test: the union is the same;
* the union is cleaned in pixel units (it is where the tolerances mean something): ``make_valid``,
  holes filled, near-duplicate and collinear vertices removed, near-axis edges snapped to the axis;
* a union in several parts keeps its largest part (a room is one simple polygon); the others are
  reported in ``RoomPolygon.dropped_parts`` so callers can warn.

Everything is bounded: no loop depends on the data converging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from frinet_cli.core.transform import ImageTransform, query_to_pixel

CLIP_BOX = 1.0  # half-size of the clipping box in query units: the image spans [-0.5, 0.5]
_EPS = 1e-12


@dataclass(frozen=True)
class CleanupConfig:
    """Tolerances of the clean-up, in pixels of the model's image and in degrees."""

    min_convex_area_px: float = 0.5
    min_room_area_px: float = 4.0
    duplicate_tol_px: float = 0.5
    collinear_tol_deg: float = 1.0
    axis_snap_deg: float = 2.0


@dataclass(frozen=True)
class RoomPolygon:
    """A room extracted from decoder output: pixel polygon (+ world polygon when a transform is known)."""

    pixel: Polygon
    world: Polygon | None
    convexes: int
    dropped_parts: int = 0


def clip_convex(lines: np.ndarray, box: float = CLIP_BOX) -> np.ndarray | None:
    """Intersect the half-planes ``a*x + b*y + c <= 0`` inside the box ``[-box, box]^2``.

    Returns the convex polygon's vertices ``(k, 2)`` counter-clockwise (in the y-up sense of the maths;
    image rows flip it), or ``None`` when the intersection is empty, degenerate, or touches the box
    (unbounded by its own lines).
    """
    poly = np.array([[-box, -box], [box, -box], [box, box], [-box, box]], dtype=np.float64)
    for a, b, c in np.asarray(lines, dtype=np.float64):
        norm = math.hypot(a, b)
        if norm < 1e-9:
            if c > 0:  # 0*x + 0*y + c <= 0 is never true
                return None
            continue  # always true: the line selects nothing
        side = (poly @ np.array([a, b]) + c) / norm  # signed distance, <= 0 inside
        inside = side <= 0
        if inside.all():
            continue
        if not inside.any():
            return None
        poly = _clip_by_line(poly, side, inside)
        if len(poly) < 3:
            return None
    if np.any(np.abs(poly) >= box - 1e-9):
        return None
    return poly


def _clip_by_line(poly: np.ndarray, side: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """One Sutherland-Hodgman step: keep the part of a convex polygon with ``side <= 0``."""
    out = []
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        if inside[i]:
            out.append(poly[i])
        if inside[i] != inside[j]:
            t = side[i] / (side[i] - side[j])
            out.append(poly[i] + t * (poly[j] - poly[i]))
    return np.asarray(out)


def polygonize_room(
    lines: np.ndarray,
    selection: np.ndarray,
    image_size: int,
    transform: ImageTransform | None = None,
    cleanup: CleanupConfig = CleanupConfig(),
    level: float = 0.0,
) -> RoomPolygon | None:
    """Build one room's polygon from its lines ``(L, 3)`` and a boolean selection ``(L, C)``.

    ``image_size`` is the side of the (square) image the query space refers to. ``level``: every
    half-plane is ``a*x + b*y + c <= level`` (0 = the lines themselves). Returns ``None`` when no convex
    survives or the room is smaller than ``cleanup.min_room_area_px``.
    """
    lines = np.array(lines, dtype=np.float64)
    selection = np.asarray(selection, dtype=bool)
    if lines.ndim != 2 or lines.shape[1] != 3 or selection.ndim != 2 or selection.shape[0] != len(lines):
        raise ValueError(f"lines must be (L, 3) and selection (L, C); got {lines.shape} and {selection.shape}")
    lines[:, 2] -= level
    finite = np.isfinite(lines).all(axis=1)
    if not finite.all():  # a convex that uses a broken line is unknown, not larger: drop it
        selection = selection & ~selection[~finite].any(axis=0, keepdims=True)

    convexes = []
    for column in np.flatnonzero(selection.any(axis=0)):
        vertices = clip_convex(lines[selection[:, column]])
        if vertices is None:
            continue
        convex = Polygon(query_to_pixel(vertices, image_size))
        if convex.is_valid and convex.area >= cleanup.min_convex_area_px:
            convexes.append(convex)
    if not convexes:
        return None

    pixel, dropped = clean_polygon(shapely.union_all(convexes), cleanup)
    if pixel is None:
        return None
    world = None
    if transform is not None:
        world = orient(Polygon(transform.pixel_to_world(np.asarray(pixel.exterior.coords))), sign=1.0)
    return RoomPolygon(pixel=pixel, world=world, convexes=len(convexes), dropped_parts=dropped)


def clean_polygon(geometry, cleanup: CleanupConfig = CleanupConfig()) -> tuple[Polygon | None, int]:
    """Turn any polygonal geometry into one simple, tidy polygon (pixel units).

    Returns ``(polygon or None, number of dropped parts)``.
    """
    parts = _polygon_parts(shapely.make_valid(geometry))
    parts = [p for p in parts if p.area >= cleanup.min_convex_area_px]
    if not parts:
        return None, 0
    parts.sort(key=lambda p: p.area, reverse=True)
    largest = Polygon(parts[0].exterior)  # a room has no holes: fill them
    coords = _tidy_ring(np.asarray(largest.exterior.coords)[:-1], cleanup)
    if coords is None:
        return None, len(parts) - 1
    polygon = shapely.make_valid(Polygon(coords))
    polygon = max(_polygon_parts(polygon), key=lambda p: p.area, default=None)
    if polygon is None or polygon.area < cleanup.min_room_area_px:
        return None, len(parts) - 1
    return orient(Polygon(polygon.exterior), sign=1.0), len(parts) - 1


def _polygon_parts(geometry) -> list[Polygon]:
    if isinstance(geometry, Polygon):
        return [] if geometry.is_empty else [geometry]
    if isinstance(geometry, MultiPolygon):
        return [g for g in geometry.geoms if not g.is_empty]
    if hasattr(geometry, "geoms"):  # GeometryCollection from make_valid: keep its areas only
        return [p for g in geometry.geoms for p in _polygon_parts(g)]
    return []


def _tidy_ring(ring: np.ndarray, cleanup: CleanupConfig) -> np.ndarray | None:
    """Remove near-duplicate and collinear vertices, then snap near-axis edges. Bounded passes."""
    for _ in range(3):
        before = len(ring)
        ring = _drop_near_duplicates(ring, cleanup.duplicate_tol_px)
        ring = _drop_collinear(ring, cleanup.collinear_tol_deg)
        if ring is None or len(ring) < 3:
            return None
        ring = _snap_axis_edges(ring, cleanup.axis_snap_deg)
        if len(ring) == before:
            break
    return ring


def _drop_near_duplicates(ring: np.ndarray, tol: float) -> np.ndarray:
    keep = [ring[0]]
    for point in ring[1:]:
        if np.hypot(*(point - keep[-1])) > tol:
            keep.append(point)
    while len(keep) > 1 and np.hypot(*(keep[0] - keep[-1])) <= tol:
        keep.pop()
    return np.asarray(keep)


def _drop_collinear(ring: np.ndarray, tol_deg: float) -> np.ndarray | None:
    """Drop vertices whose turn angle is below ``tol_deg``, including 180-degree spikes."""
    tol = math.radians(tol_deg)
    for _ in range(len(ring)):  # at most one removal per vertex
        if len(ring) < 3:
            return None
        prev_edge = ring - np.roll(ring, 1, axis=0)
        next_edge = np.roll(ring, -1, axis=0) - ring
        cross = prev_edge[:, 0] * next_edge[:, 1] - prev_edge[:, 1] * next_edge[:, 0]
        dot = (prev_edge * next_edge).sum(axis=1)
        turn = np.abs(np.arctan2(cross, dot))  # 0 = straight on, pi = spike
        bad = (turn < tol) | (turn > math.pi - tol)
        if not bad.any():
            return ring
        ring = np.delete(ring, int(np.argmax(bad)), axis=0)
    return ring if len(ring) >= 3 else None


def _snap_axis_edges(ring: np.ndarray, tol_deg: float) -> np.ndarray:
    """Make edges within ``tol_deg`` of horizontal (vertical) exactly horizontal (vertical).

    Vertices joined by a run of near-horizontal edges share the run's mean y (likewise x), so a vertex
    between a horizontal and a vertical edge keeps the run values of both.
    """
    ring = ring.copy()
    edge = np.roll(ring, -1, axis=0) - ring
    angle = np.degrees(np.arctan2(np.abs(edge[:, 1]), np.abs(edge[:, 0])))  # 0 = horizontal
    for axis, near in ((1, angle <= tol_deg), (0, angle >= 90.0 - tol_deg)):
        for run in _edge_runs(near):
            vertices = sorted({v % len(ring) for i in run for v in (i, i + 1)})
            ring[vertices, axis] = ring[vertices, axis].mean()
    return ring


def _edge_runs(flags: np.ndarray) -> list[list[int]]:
    """Maximal cyclic runs of consecutive True edges."""
    n = len(flags)
    if flags.all():
        return [list(range(n))]
    start = int(np.argmin(flags))  # a False edge: no run wraps past it
    runs, current = [], []
    for k in range(1, n + 1):
        i = (start + k) % n
        if flags[i]:
            current.append(i)
        elif current:
            runs.append(current)
            current = []
    if current:
        runs.append(current)
    return runs
