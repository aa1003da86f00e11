"""Cleaning: finite points only, voxel down-sampling, statistical outliers, floor and ceiling heights.

Voxel down-sampling comes first so that every later step costs the same whatever the raw point count:
the *fine* grid (``voxel_size``, 1.5 cm) keeps the detail the density image needs; the *coarse* grid
(``analysis_voxel``, 5 cm) is what normals, region growing and RANSAC run on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def finite_rows(points: np.ndarray) -> np.ndarray:
    """Mask of the rows with three finite coordinates."""
    return np.isfinite(points).all(axis=1)


@dataclass
class VoxelCloud:
    """Occupied voxels of a cloud, and which coarse voxel each fine voxel falls in."""

    fine: np.ndarray  # (M, 3) centroid of the points in each occupied fine voxel
    coarse: np.ndarray  # (K, 3) centroid of the fine voxels in each occupied coarse voxel
    coarse_of_fine: np.ndarray  # (M,) index into ``coarse``
    coarse_counts: np.ndarray  # (K,) fine voxels per coarse voxel
    dropped: int  # input points outside the box


def voxelise(
    points: np.ndarray, fine_size: float, coarse_size: float, lower: np.ndarray, upper: np.ndarray
) -> VoxelCloud:
    """Voxels of the points inside the box [lower, upper] (points outside it are dropped).

    A fine voxel is represented by the centroid of its points, not by its centre: centres form a
    regular lattice that beats against the pixel grid (a moire pattern in the density image).
    """
    lower, upper = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    fine_keys, inside = _voxel_keys(points, lower, upper, fine_size)
    order = np.argsort(fine_keys)
    starts = _group_starts(fine_keys[order])
    del fine_keys  # each of these is as long as the cloud: freed as soon as it is used
    rows = order if inside is None else inside[order]
    del order, inside
    sizes = np.diff(np.append(starts, len(rows)))
    # one axis at a time: gathering all three coordinates in voxel order would copy the whole cloud
    fine = np.empty((len(starts), 3))
    for axis in range(3):
        fine[:, axis] = np.add.reduceat(points[rows, axis], starts) / sizes
    kept = len(rows)
    del rows
    # A centroid can sit past the coarse grid's end when the fine grid's last voxel reaches further:
    # it belongs to the last coarse voxel, so clip rather than drop.
    coarse_keys, _ = _voxel_keys(fine, lower, upper, coarse_size, drop_outside=False)
    coarse_of_fine, coarse_counts = _unique_inverse(coarse_keys)
    sums = [np.bincount(coarse_of_fine, weights=fine[:, axis], minlength=len(coarse_counts)) for axis in range(3)]
    coarse = np.stack(sums, axis=1) / coarse_counts[:, None]
    return VoxelCloud(fine, coarse, coarse_of_fine, coarse_counts, len(points) - kept)


def statistical_inliers(mean_neighbour_distance: np.ndarray, std_ratio: float, min_distance: float) -> np.ndarray:
    """Points whose mean distance to their neighbours is within ``std_ratio`` sigmas of the cloud's mean
    (the rule of PCL's and Open3D's statistical outlier removal) or under ``min_distance``: on a voxelised
    cloud the distances are so uniform that sigma alone would also cut the edges of every surface."""
    if len(mean_neighbour_distance) == 0:
        return np.zeros(0, dtype=bool)
    mean, std = mean_neighbour_distance.mean(), mean_neighbour_distance.std()
    return mean_neighbour_distance <= max(mean + std_ratio * std, min_distance)


@dataclass(frozen=True)
class FloorCeiling:
    floor_z: float
    ceiling_z: float
    floor_source: str  # "horizontal surface" | "percentile"
    ceiling_source: str

    @property
    def height(self) -> float:
        return self.ceiling_z - self.floor_z


def estimate_floor_ceiling(
    z: np.ndarray, weights: np.ndarray, bin_size: float = 0.05, min_contrast: float = 4.0
) -> FloorCeiling:
    """Floor and ceiling as the strongest pair of horizontal levels a storey apart.

    ``weights`` are surface areas (fine voxels per analysis voxel), so walls spread evenly over all
    levels while a floor or ceiling piles up in one. The two heaviest levels between ``_STOREY`` metres
    apart are the floor and the ceiling: the ground seen through a window from an upper floor is a
    heavy level too, but ten metres below the ceiling. Without such a pair, the strongest level of the
    lower and of the upper half of the cloud; a half whose strongest level is under ``min_contrast``
    times its median level has no such surface (a scan without ceiling, say) and falls back to the
    0.5 / 99.5 percentile of z.
    """
    pair = _storey_levels(z, weights, bin_size, min_contrast)
    if pair is not None:
        return FloorCeiling(pair[0], pair[1], "horizontal surface", "horizontal surface")
    lo, hi = (float(v) for v in np.percentile(z, [0.5, 99.5]))
    middle = (lo + hi) / 2
    lower, upper = z < middle, z >= middle
    floor_z = _strongest_level(z[lower], weights[lower], bin_size, min_contrast)
    ceiling_z = _strongest_level(z[upper], weights[upper], bin_size, min_contrast)
    return FloorCeiling(
        lo if floor_z is None else floor_z,
        hi if ceiling_z is None else ceiling_z,
        "percentile" if floor_z is None else "horizontal surface",
        "percentile" if ceiling_z is None else "horizontal surface",
    )


_STOREY = (1.8, 6.0)  # metres from floor to ceiling


def _storey_levels(z: np.ndarray, weights: np.ndarray, bin_size: float, min_contrast: float):
    """(floor, ceiling) from the heaviest pair of level peaks a storey apart, or None."""
    if len(z) == 0:
        return None
    levels = _Levels(z, weights, bin_size)
    padded = np.concatenate([[0.0], levels.mass, [0.0]])
    is_peak = (levels.mass >= padded[:-2]) & (levels.mass > padded[2:]) & levels.strong(min_contrast)
    peaks = np.flatnonzero(is_peak)
    peaks = peaks[np.argsort(-levels.mass[peaks])][:8]
    best = None
    for i, low in enumerate(peaks):
        for high in peaks[i + 1 :]:
            a, b = sorted((int(low), int(high)))
            weight = levels.mass[a] + levels.mass[b]
            if _STOREY[0] <= (b - a) * bin_size <= _STOREY[1] and (best is None or weight > best[0]):
                best = (weight, a, b)
    return None if best is None else (levels.refined(best[1]), levels.refined(best[2]))


def _strongest_level(z: np.ndarray, weights: np.ndarray, bin_size: float, min_contrast: float) -> float | None:
    if len(z) == 0:
        return None
    levels = _Levels(z, weights, bin_size)
    peak = int(np.argmax(levels.mass))
    return levels.refined(peak) if levels.strong(min_contrast)[peak] else None


class _Levels:
    """The weighted histogram of heights that floors and ceilings pile up in."""

    def __init__(self, z: np.ndarray, weights: np.ndarray, bin_size: float):
        self.z, self.weights = z, weights
        self.bins = np.floor(z / bin_size).astype(np.int64)
        self.first = self.bins.min()
        self.mass = np.bincount(self.bins - self.first, weights=weights)

    def strong(self, min_contrast: float) -> np.ndarray:
        """Bins at least ``min_contrast`` times the median occupied bin."""
        return self.mass >= min_contrast * np.median(self.mass[self.mass > 0])

    def refined(self, peak: int) -> float:
        """Weighted mean over the peak bin and its neighbours: sub-bin precision, robust to bin edges."""
        near = np.abs(self.bins - self.first - peak) <= 1
        return float(np.average(self.z[near], weights=self.weights[near]))


def _voxel_keys(
    points: np.ndarray, lower: np.ndarray, upper: np.ndarray, size: float, drop_outside: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Flat int64 voxel index of the points inside the box, and which rows those are (None: all).
    With ``drop_outside`` off, every point is kept in its nearest voxel of the box.

    One axis at a time, so that no (N, 3) temporaries are made for a 5 M-point cloud.
    """
    shape = np.floor((upper - lower) / size).astype(np.int64) + 1
    inverse = 1.0 / size
    flat = np.zeros(len(points), dtype=np.int64)
    inside = np.ones(len(points), dtype=bool)
    for axis in range(3):
        position = points[:, axis] - lower[axis]
        position *= inverse
        inside &= (position >= 0) & (position < shape[axis])
        np.clip(position, 0, shape[axis] - 1, out=position)
        flat *= shape[axis]
        flat += position.astype(np.int64)
    if not drop_outside or inside.all():
        return flat, None
    rows = np.flatnonzero(inside)
    return flat[rows], rows


def _group_starts(sorted_keys: np.ndarray) -> np.ndarray:
    """Index of the first element of every run of equal keys."""
    starts = np.empty(len(sorted_keys), dtype=bool)
    starts[:1] = True
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=starts[1:])
    return np.flatnonzero(starts)


def _unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(group index of every key, size of every group), groups in ascending key order."""
    order = np.argsort(keys, kind="stable")
    starts = np.zeros(len(keys), dtype=np.int64)
    starts[_group_starts(keys[order])] = 1
    group = np.cumsum(starts) - 1
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = group
    return inverse, np.bincount(group)
