"""Region growing on normals with a curvature gate, as connected components of a neighbour graph.

PCL's region growing (what FRI-Net uses) adds a neighbour to a region when the two normals agree within
the smoothness angle, and lets only low-curvature points grow the region further. The same rule as a
graph: an edge joins two neighbours whose normals agree and which are both smooth (curvature under the
gate); regions are the connected components. Rough points (near creases, clutter) join the region of
their nearest agreeing smooth neighbour but connect nothing, so a region cannot leak around a corner
through the gradually turning normals there.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from frinet_cli.pointcloud.normals import Neighbours

_BLOCK = 200_000  # points whose neighbourhoods are compared at once


def grow_regions(
    normals: np.ndarray,
    curvature: np.ndarray,
    neighbours: Neighbours,
    valid: np.ndarray,
    smoothness_deg: float,
    max_curvature: float,
    max_edge: float,
) -> np.ndarray:
    """Region label per point, 0..R-1 in order of decreasing size, -1 for points in no region."""
    count, k = neighbours.index.shape
    index = neighbours.index
    smooth = valid & (curvature <= max_curvature)
    cos_limit = np.cos(np.radians(smoothness_deg))
    agree = np.empty((count, k), dtype=bool)
    columns = np.empty((count, k), dtype=np.int32 if count < 2**31 else np.int64)
    # In blocks of rows: the neighbours' normals and masks of a whole floor at once would take gigabytes.
    for start in range(0, count, _BLOCK):
        rows = slice(start, start + _BLOCK)
        near = index[rows]
        agree[rows] = np.abs(np.einsum("nkc,nc->nk", normals[near], normals[rows])) >= cos_limit
        agree[rows] &= (neighbours.distance[rows] <= max_edge) & valid[near]
        edge = agree[rows] & smooth[rows, None] & smooth[near]
        # Rows of the kNN table are the CSR rows; a non-edge becomes a harmless self loop.
        columns[rows] = np.where(edge, near, np.arange(start, start + len(near))[:, None])
    graph = csr_matrix(
        (np.ones(count * k, dtype=np.int8), columns.ravel(), np.arange(0, count * k + 1, k)), shape=(count, count)
    )
    _, labels = connected_components(graph, directed=False)
    labels = np.where(smooth, labels, -1)

    rough = valid & ~smooth
    joinable = agree[rough] & smooth[index[rough]]
    has_smooth_neighbour = joinable.any(axis=1)
    nearest = index[rough][np.arange(joinable.shape[0]), np.argmax(joinable, axis=1)]  # columns sorted by distance
    rough_labels = np.where(has_smooth_neighbour, labels[nearest], -1)
    labels[np.flatnonzero(rough)] = rough_labels
    return _by_size(labels)


def _by_size(labels: np.ndarray) -> np.ndarray:
    """Renumber so that region 0 is the largest; -1 stays -1."""
    member = labels >= 0
    if not member.any():
        return labels
    sizes = np.bincount(labels[member])
    rank = np.empty(len(sizes), dtype=np.int64)
    rank[np.argsort(-sizes, kind="stable")] = np.arange(len(sizes))
    out = np.full(len(labels), -1, dtype=np.int64)
    out[member] = rank[labels[member]]
    return out
