"""Rasterise world points onto the image grid of an :class:`ImageTransform`.

A point belongs to the pixel whose centre is nearest (integer pixel coordinates are centres), the same
rounding RoomFormer uses. The density is RoomFormer's: points per pixel divided by the maximum. Here the
points are occupied fine voxels, as in RoomFormer's Structured3D clouds, which are quantised and
de-duplicated, so the density does not depend on how densely the scanner
sampled a surface. The height map is each pixel's highest wall point, as a fraction of the
floor-to-ceiling height.
"""

from __future__ import annotations

import numpy as np

from frinet_cli.core.transform import ImageTransform

_BLOCK = 1 << 20  # points mapped to pixels at once


def pixel_index(xy: np.ndarray, transform: ImageTransform) -> np.ndarray:
    """Flat pixel index (row * W + column) of every point; points outside the image get -1.

    In blocks of points: the transform's temporaries for a whole floor's tens of millions of points
    would be several times the points' own memory."""
    index = np.empty(len(xy), dtype=np.int64)
    for start in range(0, len(xy), _BLOCK):
        px = np.rint(transform.world_to_pixel(xy[start : start + _BLOCK])).astype(np.int64)
        inside = (px[:, 0] >= 0) & (px[:, 0] < transform.width) & (px[:, 1] >= 0) & (px[:, 1] < transform.height)
        index[start : start + _BLOCK] = np.where(inside, px[:, 1] * transform.width + px[:, 0], -1)
    return index


def density_image(xy: np.ndarray, transform: ImageTransform) -> np.ndarray:
    """(H, W) float32 in [0, 1]: points per pixel over the busiest pixel's count."""
    index = pixel_index(xy, transform)
    counts = np.bincount(index[index >= 0], minlength=transform.width * transform.height).astype(np.float32)
    peak = counts.max(initial=0.0)
    if peak > 0:
        counts /= peak
    return counts.reshape(transform.height, transform.width)


def height_image(xyz: np.ndarray, transform: ImageTransform, floor_z: float, ceiling_z: float) -> np.ndarray:
    """(H, W) float32 in [0, 1]: the highest point per pixel, (z - floor) / (ceiling - floor), 0 where empty."""
    image = np.zeros(transform.width * transform.height, dtype=np.float32)
    if len(xyz):
        index = pixel_index(xyz[:, :2], transform)
        inside = index >= 0
        relative = (xyz[inside, 2] - floor_z) / max(ceiling_z - floor_z, 1e-9)
        np.maximum.at(image, index[inside], np.clip(relative, 0.0, 1.0).astype(np.float32))
    return image.reshape(transform.height, transform.width)
