"""Scene evidence from the points: wall faces with their extents and facing, hidden walls, free space,
footprint.

A RANSAC wall plane (:mod:`~frinet_cli.pointcloud.walls`) is one face of a wall: the scanner saw it from
one side. Its inliers, projected on the plane's horizontal direction, give the face's extent; a gap along
it wider than ``max_gap`` with no point at any height (a floor-to-ceiling opening, a missing wall) splits
it into several faces. Door gaps stay inside one face: the lintel above a door is on the same plane.
So does a step of a few centimetres in the face (a wall whose thickness changes where another wall joins
it from behind): its two sides become two faces, each at its own offset.

Facing: the wall's solid lies behind a face, the room in front. Right in front of a face the floor and
the ceiling were seen; right behind it lies the wall's own thickness, where neither is. So the side
with more floor or ceiling points in a thin band is the one the face looks into.

Walls with no face of their own (glass, a side never faced) are found as the strip they hide in the
floor and the ceiling (:mod:`~frinet_cli.pointcloud.wall_strips`), along the planes' directions.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.transform import ImageTransform
from frinet_cli.pointcloud.raster import pixel_index
from frinet_cli.pointcloud.wall_strips import hidden_wall_faces
from frinet_cli.pointcloud.walls import WallPlane, wall_directions

_SURFACE_CELL_M = 0.03  # metres: grid of floor/ceiling points for the facing test
_FACING_BAND_M = (0.03, 0.09)  # metres in front of / behind a face
_SAMPLE_STEP_M = 0.05  # metres between facing samples along a face
_MIN_FACE_LENGTH_M = 0.2  # metres
_MIN_FACE_POINTS = 8
_STEP_MIN_M = 0.012  # metres: a face's points this far apart on either side of a split are a step
_STEP_MIN_RUN_M = 0.3  # metres: ...where both sides run this long...
_STEP_MIN_POINTS = 20  # ...with this many points each...
_STEP_SIGMAS = 8.0  # ...and the step this many standard errors of its estimate...
_STEP_MIN_HEIGHT_SHARE = 0.6  # ...and each side covering this much of the face's height
_RING_CLOSURE_M = 1.0  # faces drawn this far past their ends close the footprint's rings at corners


def scene_evidence(
    wall_xyz: np.ndarray,
    plane_of: np.ndarray,
    planes: list[WallPlane],
    floor_xy: np.ndarray,
    ceiling_xy: np.ndarray,
    seen_xy: np.ndarray,
    transform: ImageTransform,
    max_gap: float = 0.3,
    footprint_closing_m: float = 0.3,
) -> SceneEvidence:
    """Evidence in world metres (faces) and in ``transform``'s pixels (masks).

    ``wall_xyz`` are the analysed points with ``plane_of`` their plane index (-1: not a wall);
    ``floor_xy`` and ``ceiling_xy`` the points seen on the floor and ceiling levels, ``seen_xy`` all points.
    """
    surfaces = _SurfaceGrid(np.concatenate([floor_xy, ceiling_xy]))
    faces: list[WallFace] = []
    order = np.argsort(plane_of, kind="stable")
    starts = np.searchsorted(plane_of[order], np.arange(len(planes) + 1))
    for index, plane in enumerate(planes):
        inliers = wall_xyz[order[starts[index] : starts[index + 1]]]
        faces.extend(_faces_of_plane(plane, inliers, surfaces, max_gap))
    free = _mask(floor_xy, transform)
    ceiling = _mask(ceiling_xy, transform)
    walls = _mask(wall_xyz[plane_of >= 0, :2], transform) | _mask(
        _face_samples(faces, _RING_CLOSURE_M, transform), transform
    )
    radius = max(1, int(round(footprint_closing_m / transform.metres_per_pixel)))
    # Walls close the rings, so that the floor hidden under a bed or a wardrobe against a wall, or in a
    # scanner's shadow, is a hole of the floor mask, filled like any other. The faces are drawn as
    # continuous lines, run on a little past their ends: their points alone leave gaps at the corners.
    footprint = _filled(free | walls, radius) & _filled(ceiling | walls, radius)
    seen = _mask(seen_xy, transform)
    heights = (min((f.z_min for f in faces), default=0.0), max((f.z_max for f in faces), default=0.0))
    hidden = hidden_wall_faces(floor_xy, ceiling_xy, wall_directions(planes), heights)
    return SceneEvidence(faces, ndimage.binary_closing(free) | free, footprint, source="scan", seen=seen,
                         hidden_faces=hidden)  # fmt: skip


def _face_samples(faces: list[WallFace], extend: float, transform: ImageTransform) -> np.ndarray:
    """Points every half pixel along each face, extended by ``extend`` at both ends."""
    step = 0.5 * transform.metres_per_pixel
    samples = []
    for face in faces:
        start, end = np.asarray(face.start), np.asarray(face.end)
        unit = (end - start) / max(face.length, 1e-12)
        t = np.arange(-extend, face.length + extend + step, step)
        samples.append(start + t[:, None] * unit)
    return np.concatenate(samples) if samples else np.zeros((0, 2))


def _filled(mask: np.ndarray, radius: int) -> np.ndarray:
    return ndimage.binary_fill_holes(_closed(mask, radius))


def _faces_of_plane(plane: WallPlane, inliers: np.ndarray, surfaces: _SurfaceGrid, max_gap: float) -> list[WallFace]:
    if len(inliers) < _MIN_FACE_POINTS:
        return []
    normal = np.array(plane.normal[:2], dtype=np.float64)
    norm = np.hypot(*normal)
    normal /= norm
    offset = plane.offset / norm  # the plane is vertical within a few degrees: its trace in xy
    direction = np.array([-normal[1], normal[0]])
    along = inliers[:, :2] @ direction
    order = np.argsort(along)
    along, inliers = along[order], inliers[order]
    cuts = np.flatnonzero(np.diff(along) > max_gap) + 1
    faces = []
    for piece, points in zip(np.split(along, cuts), np.split(inliers, cuts)):
        if len(piece) < _MIN_FACE_POINTS or piece[-1] - piece[0] < _MIN_FACE_LENGTH_M:
            continue
        for step_normal, step_offset, part in _steps(points, piece, normal, offset):
            step_direction = np.array([-step_normal[1], step_normal[0]])
            ends = points[part, :2] @ step_direction
            foot = -step_offset * step_normal  # the point of the line nearest the origin
            start, end = foot + ends.min() * step_direction, foot + ends.max() * step_direction
            sign = surfaces.facing(start, end, step_normal)
            faces.append(
                WallFace(
                    (float(start[0]), float(start[1])), (float(end[0]), float(end[1])),
                    (float(sign * step_normal[0]), float(sign * step_normal[1])),
                    float(points[part, 2].min()), float(points[part, 2].max()), len(part),
                )
            )  # fmt: skip
    return faces


def _steps(points: np.ndarray, along: np.ndarray, normal: np.ndarray, offset: float):
    """One face's points (sorted ``along`` it) as runs at their own offsets: a RANSAC band of
    ``ransac_distance`` takes in both sides of a step of a few centimetres (a wall whose thickness
    changes at a junction behind it), and the plane then lies between them. Each run gets
    ``(normal, offset, point indices)``; the runs share one direction, refitted with an offset each, and
    neighbours that the refit puts less than ``_STEP_MIN_M`` apart are one run."""
    parts = _step_parts(points[:, :2] @ normal + offset, along, 0, len(along), depth=2)
    height = float(np.ptp(points[:, 2]))
    if any(np.ptp(points[a:b, 2]) < _STEP_MIN_HEIGHT_SHARE * height for a, b in parts):
        return [(normal, offset, np.arange(len(along)))]  # furniture against the wall, not the wall stepping
    while len(parts) > 1:
        centred = np.concatenate([points[a:b, :2] - points[a:b, :2].mean(axis=0) for a, b in parts])
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        shared = vt[1] if vt[1] @ normal > 0 else -vt[1]
        offsets = [-float(points[a:b, :2].mean(axis=0) @ shared) for a, b in parts]
        jumps = np.abs(np.diff(offsets))
        if jumps.min() >= _STEP_MIN_M:
            return [(shared, o, np.arange(a, b)) for o, (a, b) in zip(offsets, parts)]
        # a split inside a tilt, not at a step: join the closest two neighbours and refit
        k = int(np.argmin(jumps))
        parts = [*parts[:k], (parts[k][0], parts[k + 1][1]), *parts[k + 2 :]]
    return [(normal, offset, np.arange(len(along)))]


def _step_parts(residual: np.ndarray, along: np.ndarray, lo: int, hi: int, depth: int) -> list[tuple[int, int]]:
    """Index ranges of ``residual[lo:hi]`` with one level each. The split is where a line plus one step
    fits best (the plane may be tilted across the step, so a level alone would put it off the step); it
    is kept where both sides run ``_STEP_MIN_RUN_M`` and the step is ``_STEP_MIN_M`` at least, and each
    side is split again (``depth`` times at most)."""
    r, a = residual[lo:hi], along[lo:hi] - along[lo]
    n = len(r)
    if depth == 0 or n < 2 * _MIN_FACE_POINTS or a[-1] < 2 * _STEP_MIN_RUN_M:
        return [(lo, hi)]
    # least squares of r = c + slope * a + step * [index >= k] for every k, from running sums
    n2, a2, r2 = _tail_sums(np.ones(n)), _tail_sums(a), _tail_sums(r)
    gram = np.empty((n - 1, 3, 3))
    gram[:, 0, 0], gram[:, 0, 1], gram[:, 1, 1] = n, a.sum(), (a * a).sum()
    gram[:, 0, 2] = gram[:, 2, 2] = n2
    gram[:, 1, 2] = a2
    gram[:, 1, 0], gram[:, 2, 0], gram[:, 2, 1] = gram[:, 0, 1], gram[:, 0, 2], gram[:, 1, 2]
    rhs = np.stack([np.full(n - 1, r.sum()), np.full(n - 1, (a * r).sum()), r2], axis=1)
    usable = (a[1:] >= _STEP_MIN_RUN_M) & (a[-1] - a[:-1] >= _STEP_MIN_RUN_M)
    if not usable.any():
        return [(lo, hi)]
    candidates = np.flatnonzero(usable)
    coefficients = np.linalg.solve(gram[candidates], rhs[candidates][:, :, None])[:, :, 0]
    explained = np.einsum("kd,kd->k", coefficients, rhs[candidates])  # the fit's share of sum(r^2)
    best = int(np.argmax(explained))
    step, k = abs(coefficients[best, 2]), int(candidates[best]) + 1
    sigma = np.sqrt(max(float((r * r).sum() - explained[best]), 0.0) / max(n - 3, 1))
    # a step the size of the scan's noise, or one a handful of points make, is no step
    standard_error = sigma * np.sqrt(1 / k + 1 / (n - k))
    if step < max(_STEP_MIN_M, _STEP_SIGMAS * standard_error) or min(k, n - k) < _STEP_MIN_POINTS:
        return [(lo, hi)]
    split = lo + k
    return (_step_parts(residual, along, lo, split, depth - 1)
            + _step_parts(residual, along, split, hi, depth - 1))  # fmt: skip


def _tail_sums(values: np.ndarray) -> np.ndarray:
    """``values[k:].sum()`` for k = 1 .. n-1."""
    return np.cumsum(values[::-1])[::-1][1:]


class _SurfaceGrid:
    """Occupied cells of the floor and ceiling points, on a fine grid."""

    def __init__(self, xy: np.ndarray):
        self.origin = xy.min(axis=0) if len(xy) else np.zeros(2)
        cells = np.floor((xy - self.origin) / _SURFACE_CELL_M).astype(np.int64) if len(xy) else np.zeros((0, 2), int)
        self.shape = tuple(cells.max(axis=0) + 1) if len(cells) else (1, 1)
        self.occupied = np.zeros(self.shape, dtype=bool)
        self.occupied[cells[:, 0], cells[:, 1]] = True

    def hits(self, xy: np.ndarray) -> int:
        cells = np.floor((xy - self.origin) / _SURFACE_CELL_M).astype(np.int64)
        inside = (cells >= 0).all(axis=1) & (cells[:, 0] < self.shape[0]) & (cells[:, 1] < self.shape[1])
        return int(self.occupied[cells[inside, 0], cells[inside, 1]].sum())

    def facing(self, start: np.ndarray, end: np.ndarray, normal: np.ndarray) -> float:
        """+1 when the face looks along ``normal``, -1 when against it."""
        count = max(2, int(np.linalg.norm(end - start) / _SAMPLE_STEP_M))
        along = start + np.linspace(0.0, 1.0, count)[:, None] * (end - start)
        depths = np.linspace(*_FACING_BAND_M, 3)
        ahead = sum(self.hits(along + d * normal) for d in depths)
        behind = sum(self.hits(along - d * normal) for d in depths)
        return 1.0 if ahead >= behind else -1.0


def _mask(xy: np.ndarray, transform: ImageTransform) -> np.ndarray:
    flat = np.zeros(transform.height * transform.width, dtype=bool)
    if len(xy):
        index = pixel_index(xy, transform)
        flat[index[index >= 0]] = True
    return flat.reshape(transform.height, transform.width)


def _closed(mask: np.ndarray, radius: int) -> np.ndarray:
    """Morphological closing with a disk, padded so that the image border does not erode the result."""
    y, x = np.ogrid[-radius : radius + 1, -radius : radius + 1]
    disk = x * x + y * y <= radius * radius
    padded = np.pad(mask, radius + 1)
    closed = ndimage.binary_closing(padded, structure=disk)
    return closed[radius + 1 : -radius - 1, radius + 1 : -radius - 1]
