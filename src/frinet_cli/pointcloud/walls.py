"""Walls as in FRI-Net: RANSAC planes per region; vertical, large planes are walls.

The official ``generate_height.py`` fits one plane per region and keeps the whole region when that
plane is not horizontal. Here a region gets planes by sequential RANSAC (a region that leaked around a
shallow corner holds several walls), each refined by least squares on its inliers, and a plane is a
wall when it is vertical within an explicit tilt limit and tall and long enough, which rejects door
jambs, window reveals and low furniture. A wall's points are its plane's inliers; they can then be
snapped onto the plane, so the height map is crisp whatever the scanner noise. A curved wall becomes
a few plane pieces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_MAX_RANSAC_POINTS = 10_000
_MAX_PLANES_PER_REGION = 8
_SNAP_BLOCK = 1 << 20  # wall points snapped onto their planes at once
_CANDIDATES_PER_PASS = 64  # RANSAC candidates scored at once: a [points, 64] distance block


@dataclass(frozen=True)
class WallCriteria:
    ransac_distance: float  # metres
    ransac_iterations: int
    max_tilt_deg: float  # largest angle between the plane and the vertical
    min_height: float  # metres of z covered by the region
    min_length: float  # metres along the plane, horizontally
    min_points: int
    seed: int


@dataclass(frozen=True)
class WallPlane:
    region: int
    normal: tuple[float, float, float]  # unit normal, sign as RANSAC found it
    offset: float  # points p on the plane satisfy normal . p + offset = 0
    points: int  # analysis voxels on the plane
    height: float  # metres of z the plane's points cover
    length: float  # metres they run horizontally

    @property
    def direction_angle(self) -> float:
        """Angle of the horizontal part of the normal, radians."""
        return float(np.arctan2(self.normal[1], self.normal[0]))

    def to_dict(self) -> dict:
        return {
            "region": self.region, "normal": list(self.normal), "offset": self.offset, "points": self.points,
            "height": self.height, "length": self.length,
        }  # fmt: skip


@dataclass
class Walls:
    plane_of: np.ndarray  # (N,) int64 per analysis point: index into ``planes``, -1 if not a wall
    planes: list[WallPlane]
    regions: int  # regions examined

    @property
    def is_wall(self) -> np.ndarray:
        return self.plane_of >= 0


def find_walls(points: np.ndarray, labels: np.ndarray, criteria: WallCriteria) -> Walls:
    rng = np.random.default_rng(criteria.seed)  # one stream, drawn in region order: repeatable
    plane_of = np.full(len(points), -1, dtype=np.int64)
    planes: list[WallPlane] = []
    member = np.flatnonzero(labels >= 0)
    region_count = int(labels.max()) + 1 if len(member) else 0
    member = member[np.argsort(labels[member], kind="stable")]
    bounds = np.searchsorted(labels[member], np.arange(region_count + 1))
    for region in range(region_count):
        members = member[bounds[region] : bounds[region + 1]]
        if len(members) < criteria.min_points:
            break  # regions are numbered by decreasing size
        for plane, inliers in _planes_of_region(points, members, criteria, rng):
            plane_of[inliers] = len(planes)
            planes.append(WallPlane(region, *plane))
    return Walls(plane_of, planes, region_count)


def _planes_of_region(points: np.ndarray, members: np.ndarray, criteria: WallCriteria, rng: np.random.Generator):
    """Wall planes of one region, by sequential RANSAC: a region that leaked around a shallow corner
    holds several walls, and each must be its own plane (FRI-Net fits only the first)."""
    max_normal_z = np.sin(np.radians(criteria.max_tilt_deg))
    remaining = members
    for _ in range(_MAX_PLANES_PER_REGION):
        if len(remaining) < criteria.min_points or np.ptp(points[remaining, 2]) < criteria.min_height:
            return
        fitted = _fit_plane(points[remaining], criteria, rng)
        if fitted is None:
            return
        normal, offset = fitted
        # The plane claims the noise tail too (up to twice the RANSAC band), or the next RANSAC round would
        # find it as a parallel ghost plane a few centimetres away.
        close = np.abs(points[remaining] @ normal + offset) <= 2 * criteria.ransac_distance
        inliers, remaining = remaining[close], remaining[~close]
        if len(inliers) < criteria.min_points or abs(normal[2]) > max_normal_z:
            continue
        inlier_points = points[inliers]
        height = float(np.ptp(inlier_points[:, 2]))
        along = np.array([-normal[1], normal[0]]) / np.hypot(normal[0], normal[1])
        length = float(np.ptp(inlier_points[:, :2] @ along))
        if height >= criteria.min_height and length >= criteria.min_length:
            yield (tuple(float(v) for v in normal), offset, len(inliers), height, length), inliers


def snap_to_planes(
    points: np.ndarray, plane_index: np.ndarray, planes: list[WallPlane], max_distance: float
) -> np.ndarray:
    """Project each point within ``max_distance`` of its plane onto it; others are left where they are."""
    if not planes:
        return points
    all_normals, all_offsets = np.array([p.normal for p in planes]), np.array([p.offset for p in planes])
    snapped = np.empty_like(points, dtype=np.result_type(points, all_normals))
    # in blocks: each point's own plane normal, gathered for millions of wall points at once, is
    # several copies of the points' memory
    for start in range(0, len(points), _SNAP_BLOCK):
        rows = slice(start, start + _SNAP_BLOCK)
        normals, offsets = all_normals[plane_index[rows]], all_offsets[plane_index[rows]]
        residual = np.einsum("nd,nd->n", points[rows], normals) + offsets
        residual[np.abs(residual) > max_distance] = 0.0
        snapped[rows] = points[rows] - residual[:, None] * normals
    return snapped


def _fit_plane(points: np.ndarray, criteria: WallCriteria,
               rng: np.random.Generator) -> tuple[np.ndarray, float] | None:
    """RANSAC on at most 10k points, refined by least squares on the best candidate's inliers.

    Written out rather than Open3D's ``segment_plane``: that one gives different planes from run to
    run on the same points, even with ``o3d.utility.random.seed`` and one thread (Open3D 0.20; seen
    here as 4 different wall sets in 5 runs of one real scan, and reported upstream as isl-org/Open3D
    #7270), and a plan must not change between two runs of the same file. Every candidate is scored
    on every sampled point, a fixed ``ransac_iterations`` of them, with no early stop.
    """
    step = max(1, len(points) // _MAX_RANSAC_POINTS)
    sample = points[::step]
    if len(sample) < 3:
        return None
    centre = sample.mean(axis=0)
    sample = sample - centre  # well-conditioned crosses whatever the scan's origin
    a, b, c = (sample[column] for column in rng.integers(0, len(sample), size=(3, criteria.ransac_iterations)))
    normals = np.cross(b - a, c - a)
    lengths = np.linalg.norm(normals, axis=1)
    usable = lengths > 1e-9  # three distinct, non-collinear points
    if not usable.any():
        return None
    normals = normals[usable] / lengths[usable, None]
    offsets = -np.einsum("nd,nd->n", normals, a[usable])
    # Scored in float32 (centred, millimetres are far above its precision), the refit in float64.
    sample32, normals32, offsets32 = sample.astype(np.float32), normals.astype(np.float32), offsets.astype(np.float32)
    support = np.concatenate([
        (np.abs(sample32 @ normals32[i : i + _CANDIDATES_PER_PASS].T + offsets32[i : i + _CANDIDATES_PER_PASS])
         <= criteria.ransac_distance).sum(axis=0)
        for i in range(0, len(normals), _CANDIDATES_PER_PASS)
    ])  # fmt: skip
    best = int(np.argmax(support))  # the first of equals: no dependence on anything but the draw
    inlier_points = sample[np.abs(sample @ normals[best] + offsets[best]) <= criteria.ransac_distance]
    if len(inlier_points) < 3:
        return None
    centroid = inlier_points.mean(axis=0)
    _, _, vt = np.linalg.svd(inlier_points - centroid, full_matrices=False)
    normal = vt[2]
    return normal, float(-normal @ (centroid + centre))


_DIRECTION_TOLERANCE_DEG = 3.0  # a recovered plane runs this parallel to a wall the regions found
_NORMAL_TOLERANCE_DEG = 10.0  # a point joins a direction's search when its normal is this close to it
_RECOVERED_MIN_LENGTH_FACTOR = 2.0  # x min_length: a recovered piece is a wall's run, not a jamb or a corner
_OFFSET_BIN_M = 0.01
_MIN_RECOVERED_PLANES = 200
_DIRECTION_MIN_LENGTH_M = 1.5  # only walls this long give the directions searched


def recover_fragmented_walls(points: np.ndarray, normals: np.ndarray, walls: Walls, criteria: WallCriteria,
                             max_planes: int | None = None) -> Walls:
    """``walls`` plus the planes of walls that region growing broke into pieces too small to fit.

    A thin wall seen at a slant, or one crowded by furniture, leaves many small regions (each under
    ``min_points``) or none at all, so its plane is never fitted, although its points are all there. The
    walls the regions did find give the flat's wall directions; along each, the leftover points whose
    normals agree are projected on that direction's normal, and every dense offset is a plane candidate
    that must pass the same tests as a region's plane (vertical, tall, long, enough points). Searching
    only the known directions keeps scattered clutter from forming slanted planes across the flat.

    ``max_planes`` bounds the recovered planes: by default ``_MIN_RECOVERED_PLANES``, or twice the
    regions' planes where that is more, so that a whole floor keeps the recovered walls of every flat
    (a flat recovers a few dozen).
    """
    if not walls.planes:
        return walls
    if max_planes is None:
        max_planes = max(_MIN_RECOVERED_PLANES, 2 * len(walls.planes))
    plane_of = walls.plane_of.copy()
    planes = list(walls.planes)
    left = plane_of < 0
    horizontal = np.hypot(normals[:, 0], normals[:, 1])
    for angle in wall_directions(walls.planes):
        direction = np.array([np.cos(angle), np.sin(angle)])
        agree = np.abs(normals[:, :2] @ direction) >= np.cos(np.radians(_NORMAL_TOLERANCE_DEG)) * horizontal
        pool = np.flatnonzero(left & agree & (horizontal > 0.5))
        while len(planes) - len(walls.planes) < max_planes:
            pool = pool[left[pool]]  # as the mask above again: points only ever leave the search
            close = _densest_offset(points[pool], direction, criteria)
            if close is None:
                break
            members = pool[close]
            left[members] = False  # claimed either way: a rejected offset is not searched again
            recovered = _plane_from_members(points[members], direction, criteria)
            if recovered is None:
                continue
            plane, keep = recovered
            plane_of[members[keep]] = len(planes)
            planes.append(WallPlane(-1, *plane))
    return Walls(plane_of, planes, walls.regions)


def wall_directions(planes: list[WallPlane]) -> list[float]:
    """The distinct horizontal normal directions (mod 180 degrees) of the walls at least
    ``_DIRECTION_MIN_LENGTH_M`` long, heaviest first: a short plane fitted to a fragment may be tilted by
    several degrees, and a direction of its own would make slanted walls from clutter."""
    angles = np.mod([p.direction_angle for p in planes], np.pi)
    weights = np.array([p.points for p in planes], dtype=np.float64)
    long_enough = np.array([p.length >= _DIRECTION_MIN_LENGTH_M for p in planes])
    tolerance = np.radians(_DIRECTION_TOLERANCE_DEG)
    directions: list[float] = []
    for i in np.argsort(-weights):
        if not long_enough[i]:
            continue
        if all(min(abs(angles[i] - d), np.pi - abs(angles[i] - d)) > tolerance for d in directions):
            # the weighted median of the long planes near this one, unwrapped around it
            offsets = np.mod(angles - angles[i] + np.pi / 2, np.pi) - np.pi / 2
            near = (np.abs(offsets) <= tolerance) & long_enough
            order = np.argsort(offsets[near])
            cumulative = np.cumsum(weights[near][order])
            median = offsets[near][order][np.searchsorted(cumulative, 0.5 * cumulative[-1])]
            directions.append(float(angles[i] + median))
    return directions


def _densest_offset(points: np.ndarray, direction: np.ndarray, criteria: WallCriteria):
    """The points within twice ``ransac_distance`` (the noise tail, as for a region's plane) of the offset
    along ``direction`` that has the most points within ``ransac_distance``; None when it has too few."""
    if len(points) < criteria.min_points:
        return None
    offsets = points[:, :2] @ direction
    low = offsets.min()
    bins = np.floor((offsets - low) / _OFFSET_BIN_M).astype(np.int64)
    counts = np.bincount(bins)
    half = max(1, int(round(criteria.ransac_distance / _OFFSET_BIN_M)))
    window = np.convolve(counts, np.ones(2 * half + 1), mode="same")
    best = int(window.argmax())
    if window[best] < criteria.min_points:
        return None
    centre = low + (best + 0.5) * _OFFSET_BIN_M
    return np.abs(offsets - centre) <= 2 * criteria.ransac_distance


def _plane_from_members(members: np.ndarray, direction: np.ndarray, criteria: WallCriteria, max_gap: float = 0.3):
    """A vertical plane with normal ``direction`` through the members' wall pieces (least squares
    offset), or None. A piece is a run along the plane without a gap over ``max_gap``; only pieces that
    are walls on their own count (enough points, tall, long), so that furniture sides that merely line
    up across the flat make no wall."""
    along = members[:, :2] @ np.array([-direction[1], direction[0]])
    order = np.argsort(along)
    breaks = np.flatnonzero(np.diff(along[order]) > max_gap) + 1
    keep = np.zeros(len(members), dtype=bool)
    for piece in np.split(order, breaks):
        if (len(piece) >= criteria.min_points and np.ptp(members[piece, 2]) >= criteria.min_height
                and np.ptp(along[piece]) >= _RECOVERED_MIN_LENGTH_FACTOR * criteria.min_length):
            keep[piece] = True
    if not keep.any():
        return None
    wall = members[keep]
    normal = (float(direction[0]), float(direction[1]), 0.0)
    offset = -float(np.median(wall[:, :2] @ direction))
    return (normal, offset, len(wall), float(np.ptp(wall[:, 2])), float(np.ptp(along[keep]))), keep
