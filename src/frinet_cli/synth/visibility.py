"""What a scanner standing in a room sees, and how densely: vectorised ray tests.

A surface point is seen from a scanner in its own room when it faces the scanner, no furniture box
lies on the ray, and (in an L-shaped or otherwise non-convex room) no wall of the room cuts the ray.
Its sampling weight is ``cos(incidence) / distance**2``, the density of an angularly uniform scanner.
"""

from __future__ import annotations

import math

import numpy as np

from frinet_cli.synth.furniture import Box

_SURFACE_EPS = 0.02  # metres before the target where a ray stops counting as blocked (its own surface)


def scanner_weights(
    xyz: np.ndarray,
    normal: np.ndarray,
    scanners: np.ndarray,
    boxes: list[Box],
    room_edges: np.ndarray | None,
    max_range: float | None = None,
) -> np.ndarray:
    """Best ``cos / d**2`` over the scanners that see each point (0 where none does).

    ``xyz``/``normal`` (n, 3) are the points of one room, ``scanners`` (S, 3) its scanner positions,
    ``boxes`` its furniture and ``room_edges`` (m, 4) the walls that can hide part of the room from
    itself (see :func:`pocket_edges`), or None for a convex room. ``max_range`` is the farthest a
    sensor returns a point (a phone's LiDAR: about 5 m), None for no limit.
    """
    return per_scanner_weights(xyz, normal, scanners, boxes, room_edges, max_range).max(axis=0, initial=0.0)


def per_scanner_weights(
    xyz: np.ndarray,
    normal: np.ndarray,
    scanners: np.ndarray,
    boxes: list[Box],
    room_edges: np.ndarray | None,
    max_range: float | None = None,
) -> np.ndarray:
    """``cos / d**2`` of each point from each scanner, (S, n); 0 where that scanner does not see it."""
    weights = np.zeros((len(scanners), len(xyz)))
    for i, scanner in enumerate(scanners):
        d = scanner[None, :] - xyz
        dist = np.maximum(np.linalg.norm(d, axis=1), 0.05)
        cos = np.sum(normal * d, axis=1) / dist
        seen = cos > 0.02
        if max_range is not None:
            seen &= dist <= max_range
        if boxes:
            seen &= ~_blocked_by_boxes(scanner, xyz, boxes, seen)
        if room_edges is not None and len(room_edges):
            seen &= ~blocked_by_walls(scanner, xyz, room_edges, seen)
        weights[i] = np.where(seen, cos / dist**2, 0.0)
    return weights


def _blocked_by_boxes(scanner: np.ndarray, xyz: np.ndarray, boxes: list[Box], active: np.ndarray) -> np.ndarray:
    """Slab test of the segment scanner -> point against each box, in the box's own frame."""
    blocked = np.zeros(len(xyz), bool)
    for box in boxes:
        if not box.occludes:
            continue
        # Cheap rejection first: the segment's bounding box must reach the box's, and the segment
        # must come down to the box's top somewhere (its lowest point is one of its ends).
        x0, y0, x1, y1 = box.footprint().bounds
        near = active & ~blocked & (np.minimum(xyz[:, 2], scanner[2]) < box.z1)
        near &= (np.minimum(xyz[:, 0], scanner[0]) <= x1) & (np.maximum(xyz[:, 0], scanner[0]) >= x0)
        near &= (np.minimum(xyz[:, 1], scanner[1]) <= y1) & (np.maximum(xyz[:, 1], scanner[1]) >= y0)
        idx = np.nonzero(near)[0]
        if len(idx) == 0:
            continue
        p = xyz[idx]
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        rel_s = scanner[:2] - box.centre
        rel_p = p[:, :2] - box.centre
        s_local = np.array([c * rel_s[0] + s * rel_s[1], -s * rel_s[0] + c * rel_s[1], scanner[2]])
        p_local = np.column_stack([c * rel_p[:, 0] + s * rel_p[:, 1], -s * rel_p[:, 0] + c * rel_p[:, 1], p[:, 2]])
        direction = p_local - s_local
        lo = np.array([-box.half[0], -box.half[1], box.z0])
        hi = np.array([box.half[0], box.half[1], box.z1])
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / direction
            t1 = (lo - s_local) * inv
            t2 = (hi - s_local) * inv
        # fmin/fmax skip the NaN of a ray lying exactly in a slab's plane.
        t_near = np.fmax.reduce(np.fmin(t1, t2), axis=1)
        t_far = np.fmin.reduce(np.fmax(t1, t2), axis=1)
        length = np.linalg.norm(direction, axis=1)
        hit = (t_far >= np.maximum(t_near, 0.0)) & (t_near * length < length - _SURFACE_EPS)
        blocked[idx[hit]] = True
    return blocked


def blocked_by_walls(
    scanner: np.ndarray, xyz: np.ndarray, edges: np.ndarray, active: np.ndarray | None = None
) -> np.ndarray:
    """2-D test of the segment scanner -> point against the room's own wall faces."""
    blocked = np.zeros(len(xyz), bool)
    idx = np.arange(len(xyz)) if active is None else np.nonzero(active)[0]
    if len(idx) == 0:
        return blocked
    p = xyz[idx, :2]
    s = scanner[:2]
    r = p - s  # (n, 2)
    a, b = edges[:, :2], edges[:, 2:]
    e = b - a  # (m, 2)
    denom = r[:, None, 0] * e[None, :, 1] - r[:, None, 1] * e[None, :, 0]  # (n, m)
    sa = a[None, :, :] - s  # (1, m, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (sa[..., 0] * e[None, :, 1] - sa[..., 1] * e[None, :, 0]) / denom
        w = (sa[..., 0] * r[:, None, 1] - sa[..., 1] * r[:, None, 0]) / denom
    length = np.linalg.norm(r, axis=1)[:, None]
    hit = (np.abs(denom) > 1e-12) & (t > 0) & (t * length < length - _SURFACE_EPS) & (w >= 0) & (w <= 1)
    blocked[idx[hit.any(axis=1)]] = True
    return blocked


def pocket_edges(edges: np.ndarray, hull_edges: np.ndarray) -> np.ndarray:
    """The room's edges that are not on its convex hull: only these can block a ray inside the room.

    A segment between two points of the room stays inside the hull, so it cannot cross a hull edge.
    """
    mid = (edges[:, :2] + edges[:, 2:]) / 2
    a, b = hull_edges[:, :2], hull_edges[:, 2:]
    ab = b - a
    t = np.clip(np.einsum("nmk,mk->nm", mid[:, None, :] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-12), 0, 1)
    closest = a[None] + t[..., None] * ab[None]
    on_hull = np.linalg.norm(closest - mid[:, None, :], axis=2).min(axis=1) < 1e-6
    return edges[~on_hull]
