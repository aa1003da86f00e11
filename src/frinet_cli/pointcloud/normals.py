"""One k-nearest-neighbour query, shared by outlier removal, normals, curvature and region growing.

Normals and curvature come from the covariance of each point's neighbourhood, vectorised over the whole
cloud: the normal is the eigenvector of the smallest eigenvalue, and the curvature (surface variation)
is ``l0 / (l0 + l1 + l2)``, 0 on a plane and 1/3 for isotropic scatter (PCL's definition). The 3x3
eigenproblem is solved in closed form (five times faster than batched ``np.linalg.eigh``, which pays a
LAPACK call per point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

_BLOCK = 200_000  # points whose normals are solved at once


@dataclass
class Neighbours:
    index: np.ndarray  # (N, k) int64, column 0 is the point itself
    distance: np.ndarray  # (N, k) float64

    @property
    def mean_distance(self) -> np.ndarray:
        """Mean distance to the k - 1 neighbours other than the point itself."""
        return self.distance[:, 1:].mean(axis=1)


def nearest_neighbours(points: np.ndarray, k: int) -> Neighbours:
    if len(points) == 0:
        return Neighbours(np.zeros((0, k), dtype=np.int64), np.zeros((0, k)))
    if len(points) < k:
        raise ValueError(f"{k} neighbours need at least {k} points, got {len(points)}")
    distance, index = cKDTree(points).query(points, k=k, workers=-1)
    return Neighbours(index.astype(np.int64, copy=False), distance)


def normals_and_curvature(points: np.ndarray, neighbours: Neighbours) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (N, 3) float32 (unoriented) and curvature (N,) float32."""
    if len(points) == 0:
        return np.zeros((0, 3), dtype=np.float32), np.zeros(0, dtype=np.float32)
    # float32 after centring keeps full precision at room scale and halves the memory traffic.
    centred = (points - points.mean(axis=0)).astype(np.float32)
    normals, curvature = np.empty((len(points), 3), dtype=np.float32), np.empty(len(points), dtype=np.float32)
    # In blocks: the neighbourhoods and the eigen-solver's temporaries of a whole floor's millions of
    # points would take gigabytes at once; each point's result depends on its own neighbourhood alone.
    for start in range(0, len(points), _BLOCK):
        block = slice(start, start + _BLOCK)
        normals[block], curvature[block] = _normals_of(centred, neighbours.index[block])
    return normals, curvature


def _normals_of(centred: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    local = centred[index]  # (n, k, 3)
    local -= local.mean(axis=1, keepdims=True)
    xx, yy, zz, xy, yz, xz = (
        np.einsum("nk,nk->n", local[:, :, a], local[:, :, b]).astype(np.float64)
        for a, b in ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))
    )
    smallest, normals = smallest_eigenpair(xx, yy, zz, xy, yz, xz)
    trace = xx + yy + zz
    curvature = np.where(trace > 0, smallest / np.maximum(trace, 1e-300), 1.0 / 3.0)
    return normals.astype(np.float32), np.clip(curvature, 0.0, 1.0 / 3.0).astype(np.float32)


def smallest_eigenpair(
    xx: np.ndarray, yy: np.ndarray, zz: np.ndarray, xy: np.ndarray, yz: np.ndarray, xz: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Smallest eigenvalue (N,) and its unit eigenvector (N, 3) of symmetric 3x3 matrices, in closed form.

    Eigenvalues by the trigonometric method (Smith 1961); the eigenvector is the longest cross product of
    two rows of ``A - l0 I``, which spans its null space. Where that space is not a line (isotropic
    scatter, a single point) the vector is zero: such points have curvature 1/3 and never grow a region.
    """
    mean = (xx + yy + zz) / 3
    off = xy * xy + yz * yz + xz * xz
    spread = np.sqrt(((xx - mean) ** 2 + (yy - mean) ** 2 + (zz - mean) ** 2 + 2 * off) / 6)
    inverse = 1 / np.maximum(spread, 1e-300)
    b00, b11, b22 = (xx - mean) * inverse, (yy - mean) * inverse, (zz - mean) * inverse
    b01, b12, b02 = xy * inverse, yz * inverse, xz * inverse
    det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
    angle = np.arccos(np.clip(det / 2, -1.0, 1.0)) / 3
    smallest = mean + 2 * spread * np.cos(angle + 2 * np.pi / 3)
    rows = (
        np.stack([xx - smallest, xy, xz], axis=1),
        np.stack([xy, yy - smallest, yz], axis=1),
        np.stack([xz, yz, zz - smallest], axis=1),
    )
    crosses = np.stack([np.cross(rows[0], rows[1]), np.cross(rows[0], rows[2]), np.cross(rows[1], rows[2])])
    lengths = np.einsum("cnd,cnd->cn", crosses, crosses)
    best = np.argmax(lengths, axis=0)
    picked = np.arange(len(best))
    vector = crosses[best, picked]
    length = np.sqrt(lengths[best, picked])
    scale = np.where(length > 1e-12 * np.maximum(spread, 1e-300) ** 2, 1 / np.maximum(length, 1e-300), 0.0)
    return smallest, vector * scale[:, None]
