"""Scene evidence from the model's input images alone (a density PNG such as Structured3D's, with or
without frinet's wall-height map), for inputs that come without a point cloud.

Walls are the pixels the height map marks (any wall point above them) and the densest pixels: vertical
surfaces project many points onto few pixels. Wall lines are found by sequential RANSAC
on the wall pixels (pairs drawn among near neighbours, so that short walls in a large flat are found
too), each refined by total least squares and cut where its pixels stop for more than a few pixels. A
wall band has a face on each side where free space is seen next to it, through the centre of the band's
outermost pixels: a face's points fall in the pixel around it, so the pixel's centre is its position to
half a pixel either way (its outer edge would draw each room half a pixel small). Pixel precision, where
the point cloud gives millimetres.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.config import ImageEvidenceConfig


def image_evidence(
    density: np.ndarray, height: np.ndarray | None, transform: ImageTransform, seed: int = 0,
    config: ImageEvidenceConfig = ImageEvidenceConfig(),
) -> SceneEvidence:  # fmt: skip
    density = np.asarray(density, dtype=np.float32)
    seen = density[density > 0]
    densest = float(np.percentile(seen, config.wall_density_percentile)) if len(seen) else 0.0
    threshold = max(config.min_wall_density, config.wall_density * densest) if len(seen) else 1.0
    wall = density >= threshold
    if height is not None:
        wall |= np.asarray(height) > 0
    closed = ndimage.binary_closing(wall | (density > 0), iterations=config.footprint_closing)
    footprint = ndimage.binary_fill_holes(closed)
    # An image holds no floor/ceiling distinction: the free space is the building less its walls.
    free = footprint & ~ndimage.binary_dilation(wall)
    rows, cols = np.nonzero(wall)
    if len(rows) > config.max_wall_pixels:
        keep = np.argsort(-density[rows, cols], kind="stable")[: config.max_wall_pixels]
        rows, cols = rows[keep], cols[keep]
    pixels = np.stack([cols, rows], axis=1).astype(np.float64)
    faces = []
    for normal, offset, start, end, count, band in _wall_lines(pixels, np.random.default_rng(seed), config):
        faces.extend(_faces(normal, offset, start, end, count, band, free, transform, config))
    notes = [] if height is not None else ["walls from the density alone"]
    return SceneEvidence(faces, free, footprint, source="image", notes=notes, seen=density > 0)


def _wall_lines(pixels: np.ndarray, rng: np.random.Generator, config: ImageEvidenceConfig):
    """(normal, offset, t_start, t_end, pixels, (lowest, highest residual)) per wall line, in pixels."""
    remaining = pixels
    found = 0
    deadline = time.perf_counter() + config.time_limit_s
    for _ in range(config.max_attempts):
        if len(remaining) < config.min_pixels or found == config.max_lines or time.perf_counter() > deadline:
            return
        tree = cKDTree(remaining)
        first = rng.integers(0, len(remaining), config.pairs)
        neighbours = tree.query_ball_point(remaining[first], config.pair_radius_px)
        second = np.array([rng.choice(n) if len(n) > 1 else f for n, f in zip(neighbours, first)])
        keep = second != first
        if not keep.any():
            return
        a, b = remaining[first[keep]], remaining[second[keep]]
        direction = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
        normals = np.stack([-direction[:, 1], direction[:, 0]], axis=1)
        offsets = -(normals * a).sum(axis=1)
        counts = (np.abs(remaining @ normals.T + offsets) <= config.inlier_px).sum(axis=0)
        best = int(counts.argmax())
        line = _refined_run(remaining, normals[best], offsets[best], a[best], config)
        if line is None:
            # the best hypothesis has no run long enough: drop its seed pixel so the search moves on
            remaining = np.delete(remaining, first[keep][best], axis=0)
            continue
        normal, offset, t0, t1, members, band = line
        found += 1
        yield normal, offset, t0, t1, int(members.sum()), band
        remaining = remaining[~members]


def _refined_run(pixels: np.ndarray, normal: np.ndarray, offset: float, seed_point: np.ndarray,
                 config: ImageEvidenceConfig):  # fmt: skip
    """The contiguous run of inliers through ``seed_point``, its line refitted by total least squares."""
    for _ in range(2):
        residual = pixels @ normal + offset
        close = np.abs(residual) <= config.inlier_px
        direction = np.array([-normal[1], normal[0]])
        t = pixels @ direction
        run = _run_around(t, close, float(seed_point @ direction), config)
        if run is None:
            return None
        points = pixels[run]
        centre = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
        normal = vt[1] if vt[1] @ normal >= 0 else -vt[1]
        offset = float(-normal @ centre)
    residual = pixels @ normal + offset
    direction = np.array([-normal[1], normal[0]])
    t = pixels @ direction
    t0, t1 = float(t[run].min()), float(t[run].max())
    band_px = config.band_px
    band_members = (np.abs(residual) <= band_px) & (t >= t0 - 0.5) & (t <= t1 + 0.5)
    members = band_members | run
    # The band's width is measured away from the run's ends, where the walls that meet it at a corner
    # lie within the band too and would put its faces their thickness into the room.
    middle = band_members & (t > t0 + band_px) & (t < t1 - band_px)
    measured = residual[middle] if middle.any() else residual[band_members]
    band = (float(measured.min()), float(measured.max()))
    return normal, offset, t0, t1, members, band


def _run_around(t: np.ndarray, close: np.ndarray, t_seed: float, config: ImageEvidenceConfig) -> np.ndarray | None:
    index = np.flatnonzero(close)
    if len(index) < config.min_pixels:
        return None
    order = index[np.argsort(t[index])]
    values = t[order]
    cuts = np.flatnonzero(np.diff(values) > config.max_gap_px) + 1
    for piece in np.split(order, cuts):
        lo, hi = t[piece[0]], t[piece[-1]]
        if lo - config.max_gap_px <= t_seed <= hi + config.max_gap_px:
            if hi - lo < config.min_run_px or len(piece) < config.min_pixels:
                return None
            mask = np.zeros(len(t), dtype=bool)
            mask[piece] = True
            return mask
    return None


def _faces(normal, offset, t0, t1, count, band, free: np.ndarray, transform: ImageTransform,
           config: ImageEvidenceConfig) -> list[WallFace]:  # fmt: skip
    """A face on each side of the band that looks onto free space (probed beyond the band's outer pixel
    edge), through the centre of the band's outermost pixels."""
    direction = np.array([-normal[1], normal[0]])
    foot = -offset * normal
    along = foot + np.linspace(t0, t1, max(2, int(t1 - t0)))[:, None] * direction
    faces = []
    for sign, edge in ((1.0, band[1]), (-1.0, band[0])):
        probes = np.concatenate([along + (edge + sign * (0.5 + d)) * normal for d in config.free_probe_px])
        cols, rows = np.rint(probes).astype(int).T
        inside = (cols >= 0) & (cols < free.shape[1]) & (rows >= 0) & (rows < free.shape[0])
        if not inside.any() or free[rows[inside], cols[inside]].mean() < config.free_probe_fraction:
            continue
        ends_px = np.array([foot + (t0 - 0.5) * direction, foot + (t1 + 0.5) * direction]) + edge * normal
        start, end = transform.pixel_to_world(ends_px)
        towards_free = transform.pixel_to_world(ends_px[0] + sign * normal) - start
        unit = (end - start) / max(np.linalg.norm(end - start), 1e-12)
        world_normal = np.array([-unit[1], unit[0]])
        if world_normal @ towards_free < 0:
            world_normal = -world_normal
        faces.append(WallFace(tuple(map(float, start)), tuple(map(float, end)), tuple(map(float, world_normal)),
                              0.0, 0.0, count))  # fmt: skip
    return faces
