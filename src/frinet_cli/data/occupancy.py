"""Query points and ground-truth room occupancy at them (pixel coordinates, integer = pixel centre).

A point is inside a room iff it lies inside the polygon or on its boundary, decided exactly on the
polygon (shapely), not on a rasterised uint8 mask as the official code does.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import Polygon

from frinet_cli.errors import ConfigError


def grid_queries(height: int, width: int, grid_size: int = 64) -> np.ndarray:
    """The official fixed grid: ``grid_size**2`` points, (n, 2) float32 (x, y), x the slow index.

    Along each axis the points are ``floor(k * stride + stride / 4 + 0.5)`` with ``stride = size /
    grid_size``: pixels 1, 5, ..., 253 for a 256-pixel image and a 64 grid, as FRI-Net trains.
    """
    if grid_size < 1 or grid_size > min(height, width):
        raise ConfigError(f"grid size must be between 1 and the image size {min(height, width)}, got {grid_size}")
    xs = _grid_axis(width, grid_size)
    ys = _grid_axis(height, grid_size)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float32)


def _grid_axis(size: int, grid_size: int) -> np.ndarray:
    stride = size / grid_size
    return np.floor(np.arange(grid_size) * stride + stride / 4 + 0.5)


def random_queries(n: int, height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform over the image area ``[-0.5, W - 0.5) x [-0.5, H - 0.5)``, (n, 2) float32."""
    return (rng.random((n, 2)) * [width, height] - 0.5).astype(np.float32)


def room_geometry(polygon: np.ndarray) -> shapely.Geometry:
    """A prepared polygon for point tests; a self-crossing annotation is repaired first."""
    geometry = Polygon(np.asarray(polygon, dtype=np.float64))
    if not geometry.is_valid:
        geometry = shapely.make_valid(geometry)
    shapely.prepare(geometry)
    return geometry


def occupancy(polygons: list[np.ndarray], queries: np.ndarray) -> np.ndarray:
    """(M, n) float32: 1 where query ``j`` lies inside or on room ``i``'s polygon, else 0."""
    queries = np.asarray(queries, dtype=np.float64)
    out = np.zeros((len(polygons), len(queries)), dtype=np.float32)
    for i, polygon in enumerate(polygons):
        out[i] = shapely.intersects_xy(room_geometry(polygon), queries[:, 0], queries[:, 1])
    return out


def rasterize(polygon: np.ndarray, height: int, width: int) -> np.ndarray:
    """(H, W) bool mask of the pixels whose centre lies inside or on ``polygon``."""
    ys, xs = np.mgrid[0:height, 0:width]
    inside = shapely.intersects_xy(room_geometry(polygon), xs.ravel().astype(float), ys.ravel().astype(float))
    return inside.reshape(height, width)

