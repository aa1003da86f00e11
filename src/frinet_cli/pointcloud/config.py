"""Every parameter of ``frinet preprocess``, as one typed dataclass saved with each output."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from frinet_cli.errors import ConfigError
from frinet_cli.pointcloud.units import UNIT_SCALES, UP_AXES

_POSITIVE = (
    "max_metres_per_pixel", "large_metres_per_pixel", "voxel_size", "analysis_voxel", "ransac_distance",
    "smoothness_deg", "max_curvature", "outlier_std_ratio", "max_wall_tilt_deg",
)  # fmt: skip
_NOT_NEGATIVE = ("large_margin_m", "curvature_noise_factor", "wall_snap_distance", "min_wall_height", "min_wall_length")


@dataclass
class PreprocessConfig:
    """Every parameter of the preprocessing; saved in the output's ``meta['params']``."""

    size: int = 256  # image is size x size pixels
    margin: float = 0.1  # fraction of the extent added on every side (RoomFormer: 0.1)
    # A plan that one size x size image would draw coarser than max_metres_per_pixel (the coarsest flat of
    # the training data, about 8.4 cm) is drawn at large_metres_per_pixel (their median) into a larger
    # image with large_margin_m on every side, and predicted in windows of size x size.
    max_metres_per_pixel: float = 0.085
    large_metres_per_pixel: float = 0.055
    large_margin_m: float = 1.0
    stretch: bool = False  # RoomFormer's per-axis scaling instead of one isotropic scale
    align: bool = True  # rotate about z so the main walls are axis-aligned (transform.yaw)
    units: str = "auto"  # "m" | "cm" | "mm" | "auto"
    up: str = "z"  # "z" | "y"
    voxel_size: float = 0.015  # metres: the fine grid the density is counted on
    analysis_voxel: float = 0.05  # metres: grid for normals/regions/RANSAC (keeps the two faces of a 10 cm wall apart)
    neighbours: int = 12  # kNN size (the point itself included) for normals and region growing
    smoothness_deg: float = 15.0  # region growing: largest angle between neighbouring normals
    max_curvature: float = 0.1  # region growing: only points under this curvature grow regions...
    curvature_noise_factor: float = 2.0  # ...or under this multiple of the median curvature (noisy scans)
    outlier_std_ratio: float = 3.0  # statistical outlier removal on the analysis voxels
    ransac_distance: float = 0.04  # metres
    ransac_iterations: int = 200
    max_wall_tilt_deg: float = 15.0
    wall_snap_distance: float = 0.08  # metres: wall points this close to their plane are drawn on it (0: off)
    min_wall_height: float = 1.0  # metres of z a wall must cover (above sofas, counters, cabinets)
    min_wall_length: float = 0.4  # metres a wall region must run horizontally (longer than door jambs)
    min_wall_points: int = 30  # analysis voxels
    min_points: int = 1000  # finite input points below which a scan is refused
    allow_no_walls: bool = False  # write a density-only image when no wall is found, instead of failing
    seed: int = 0  # RANSAC

    def validate(self) -> PreprocessConfig:
        if self.units not in (*UNIT_SCALES, "auto"):
            raise ConfigError(f"units must be one of {', '.join([*UNIT_SCALES, 'auto'])}, got {self.units!r}")
        if self.up not in UP_AXES:
            raise ConfigError(f"up axis must be one of {', '.join(UP_AXES)}, got {self.up!r}")
        if not (isinstance(self.size, int) and 16 <= self.size <= 8192):
            raise ConfigError(f"image size must be an integer in [16, 8192], got {self.size!r}")
        if not 0 <= self.margin < 1:
            raise ConfigError(f"margin must be in [0, 1), got {self.margin}")
        for name in _POSITIVE:
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        for name in _NOT_NEGATIVE:
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name} must not be negative, got {getattr(self, name)}")
        if not self.analysis_voxel >= self.voxel_size:
            raise ConfigError(
                f"analysis_voxel must be at least voxel_size ({self.voxel_size}), got {self.analysis_voxel}"
            )
        if self.neighbours < 4 or self.ransac_iterations < 1 or self.min_points < 1:
            raise ConfigError("neighbours must be >= 4, ransac_iterations and min_points >= 1")
        return self

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> PreprocessConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown preprocess parameters: {', '.join(unknown)}")
        return cls(**data).validate()
