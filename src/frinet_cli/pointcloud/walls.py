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
    import open3d as o3d

    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    o3d.utility.random.seed(criteria.seed)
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
        for plane, inliers in _planes_of_region(o3d, points, members, criteria):
            plane_of[inliers] = len(planes)
            planes.append(WallPlane(region, *plane))
    return Walls(plane_of, planes, region_count)


def _planes_of_region(o3d, points: np.ndarray, members: np.ndarray, criteria: WallCriteria):
    """Wall planes of one region, by sequential RANSAC: a region that leaked around a shallow corner
    holds several walls, and each must be its own plane (FRI-Net fits only the first)."""
    max_normal_z = np.sin(np.radians(criteria.max_tilt_deg))
    remaining = members
    for _ in range(_MAX_PLANES_PER_REGION):
        if len(remaining) < criteria.min_points or np.ptp(points[remaining, 2]) < criteria.min_height:
            return
        fitted = _fit_plane(o3d, points[remaining], criteria)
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
    normals = np.array([p.normal for p in planes])[plane_index]
    offsets = np.array([p.offset for p in planes])[plane_index]
    residual = np.einsum("nd,nd->n", points, normals) + offsets
    residual[np.abs(residual) > max_distance] = 0.0
    return points - residual[:, None] * normals


def _fit_plane(o3d, points: np.ndarray, criteria: WallCriteria) -> tuple[np.ndarray, float] | None:
    """RANSAC (Open3D ``segment_plane``) on at most 10k points, refined by least squares on its inliers."""
    step = max(1, len(points) // _MAX_RANSAC_POINTS)
    sample = points[::step]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sample))
    _, inliers = cloud.segment_plane(
        distance_threshold=criteria.ransac_distance, ransac_n=3, num_iterations=criteria.ransac_iterations
    )
    if len(inliers) < 3:
        return None
    inlier_points = sample[np.asarray(inliers)]
    centroid = inlier_points.mean(axis=0)
    _, _, vt = np.linalg.svd(inlier_points - centroid, full_matrices=False)
    normal = vt[2]
    return normal, float(-normal @ centroid)
