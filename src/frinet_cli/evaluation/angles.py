"""The corner "angle" exactly as the MonteFloor/RoomFormer evaluator computes it.

It is not the interior angle. Each edge becomes the homogeneous line ``-(p1 x p2)``; its first two
components divided by the third, normalised, give the line's unit normal pointing towards the image origin
(0, 0). The angle magnitude is ``arccos`` of the dot product of the two normals at a vertex, and its sign is
the turn direction times the polygon's orientation (the sign of the sum of the signed angles). The 1e-4
terms of the original are kept: they shrink the normals by about ``1 / (1 + 1e-4 d)`` for a line at
distance ``d`` px from the origin, which makes an almost straight vertex read a few degrees instead of 0
and is part of what the threshold was tuned on. See docs/architecture.md, *Evaluation protocols*.
"""

from __future__ import annotations

import numpy as np

_ROOMFORMER_EPS = 1e-4  # the original evaluator's, kept (see above)


def _edge_normals(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The protocol's 2-D "normal" of each edge start -> end, shape (k, 2)."""
    x1, y1 = start[:, 0], start[:, 1]
    x2, y2 = end[:, 0], end[:, 1]
    line = np.stack([y2 - y1, x1 - x2, x2 * y1 - x1 * y2], axis=1)  # -(p1 x p2) with p = (x, y, 1)
    line = line / (np.sqrt(np.sum(line * line, axis=1, keepdims=True)) + _ROOMFORMER_EPS)
    normal = line[:, :2] / (line[:, 2:3] + _ROOMFORMER_EPS)
    return normal / (np.sqrt(np.sum(normal * normal, axis=1, keepdims=True)) + _ROOMFORMER_EPS)


def vertex_angles(poly: np.ndarray) -> np.ndarray:
    """Signed protocol angle in degrees at every vertex of one polygon ``(k, 2)`` (no closing repeat)."""
    poly = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    prev = np.roll(poly, 1, axis=0)
    nxt = np.roll(poly, -1, axis=0)
    n_in = _edge_normals(prev, poly)
    n_out = _edge_normals(poly, nxt)
    cos = np.clip(np.sum(n_in * n_out, axis=1), -1.0, 1.0)
    magnitude = np.arccos(cos)
    turn = (poly[:, 1] - prev[:, 1]) * (nxt[:, 0] - poly[:, 0]) - (nxt[:, 1] - poly[:, 1]) * (poly[:, 0] - prev[:, 0])
    turn_sign = np.sign(turn)
    orientation = np.sign(np.sum(turn_sign * magnitude * 180 / np.pi))
    return orientation * turn_sign * magnitude * 180 / np.pi
