"""Point cloud -> density and wall-height images with an exact metric transform (FRI-Net §3.1).

Stages (the names are the keys of ``timings``):

* **clean**: finite points, y-up swap, units to metres, sanity checks (too few points, 2-D data, absurd
  extents), gross outliers, fine voxels (``voxel_size``, the density's detail) and coarse analysis voxels
  (``analysis_voxel``), floor and ceiling levels, statistical outliers among the wall candidates (the
  analysis voxels off the floor and ceiling levels);
* **normals**: one kNN query on the wall candidates, normals and curvature;
* **region_growing** (:mod:`~frinet_cli.pointcloud.regions`) and **ransac**: wall planes
  (:mod:`~frinet_cli.pointcloud.walls`);
* **rasterise**: alignment yaw, wall points snapped onto their planes, the :class:`ImageTransform` fit
  (framing walls and floor), the density and height images;
* **evidence** (:mod:`~frinet_cli.pointcloud.evidence`): wall faces with extents and facing, free space
  and the building footprint, for the fitting stage; doors and windows in those faces
  (:mod:`~frinet_cli.pointcloud.openings`).

Everything after the voxel grids costs the same whatever the raw point count. The result's world frame
is metres, z up, x/y the scan's own axes scaled to metres (see :mod:`~frinet_cli.pointcloud.units` for
``up='y'``); ``transform.pixel_to_world`` maps pixels back into that frame, alignment included.
"""

from __future__ import annotations

import contextlib
import hashlib
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from frinet_cli import __version__
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import FrinetError, InputError, UsageError
from frinet_cli.pointcloud.align import alignment_yaw
from frinet_cli.pointcloud.clean import (
    FloorCeiling,
    estimate_floor_ceiling,
    finite_rows,
    statistical_inliers,
    voxelise,
)
from frinet_cli.pointcloud.config import PreprocessConfig
from frinet_cli.pointcloud.evidence import scene_evidence
from frinet_cli.pointcloud.io import file_sha256, read_points
from frinet_cli.pointcloud.normals import nearest_neighbours, normals_and_curvature
from frinet_cli.pointcloud.openings import detect_openings
from frinet_cli.pointcloud.raster import density_image, height_image
from frinet_cli.pointcloud.regions import grow_regions
from frinet_cli.pointcloud.result import OUTPUT_SUFFIX, PreprocessResult, default_output_path
from frinet_cli.pointcloud.storeys import Storey, StoreyConfig, StoreyReport, find_storeys, storey_points
from frinet_cli.pointcloud.units import Z_UP_AXES, UnitDecision, decide_units, robust_size, to_z_up
from frinet_cli.pointcloud.walls import WallCriteria, find_walls, recover_fragmented_walls, snap_to_planes

__all__ = [
    "OUTPUT_SUFFIX", "PreprocessConfig", "PreprocessResult", "StoreyScans", "default_output_path", "preprocess",
    "preprocess_file", "preprocess_storeys", "read_points",
]  # fmt: skip

TRAINING_IMAGE_PX = 256  # the side of the images frinet synth writes and the network is trained on
MAX_EXTENT_M = 1000.0
MIN_EXTENT_M = 1.0
MIN_HEIGHT_M = 0.3


def preprocess_file(
    path: str | Path,
    config: PreprocessConfig | None = None,
    *,
    timings: dict[str, float] | None = None,
    frame: ImageTransform | None = None,
) -> PreprocessResult:
    """Read a scan and preprocess it; every error names the file. ``frame``, when given, is the image
    transform to draw into (another scan's, say, so that two images share their pixels) instead of one
    fitted to this scan."""
    path = Path(path)
    config = (config or PreprocessConfig()).validate()
    timer = _StageTimer(timings)
    points, provenance = _read_scan(path, timer)
    try:
        return _preprocess(points, config, provenance, timer, frame)
    except FrinetError as exc:
        if exc.path is None:
            exc.path = str(path)
        raise


def preprocess(
    points: np.ndarray,
    config: PreprocessConfig | None = None,
    colors: np.ndarray | None = None,
    *,
    timings: dict[str, float] | None = None,
) -> PreprocessResult:
    """Preprocess an (N, 3) array in the file's own units and axes (``config.units`` / ``config.up``).

    ``colors`` (N, 3), when given, are checked and noted in the provenance; the images do not use them.
    ``timings``, when given, receives the seconds spent in each stage.
    """
    config = (config or PreprocessConfig()).validate()
    points = _checked_array(np.asarray(points))
    if colors is not None and np.shape(colors) != (len(points), 3):
        raise InputError(f"colours must be ({len(points)}, 3), got {np.shape(colors)}")
    provenance = {
        "points_sha256": hashlib.sha256(np.ascontiguousarray(points)).hexdigest(),
        "colors": colors is not None,
    }
    return _preprocess(points, config, provenance, _StageTimer(timings))


# The stages in the order they run, each timed; every helper it calls is one stage's job.
def _preprocess(
    points: np.ndarray, config: PreprocessConfig, provenance: dict, timer: _StageTimer,
    frame: ImageTransform | None = None, units: UnitDecision | None = None,
) -> PreprocessResult:  # fmt: skip
    """``units``, when given: ``points`` are already metric, z up (a storey's slab), decided so."""
    with timer("clean"):
        raw_count = len(points)
        if units is None:
            points, units = _metric_points(points, config)
        voxels = voxelise(points, config.voxel_size, config.analysis_voxel, *_robust_box(points))
        del points
        levels = estimate_floor_ceiling(voxels.coarse[:, 2], voxels.coarse_counts.astype(np.float64))
        analysed = _wall_candidates(voxels.coarse[:, 2], levels, 0.75 * config.analysis_voxel, config.neighbours)
        candidates = voxels.coarse[analysed]
    with timer("normals"):
        neighbours = nearest_neighbours(candidates, config.neighbours)
        normals, curvature = normals_and_curvature(candidates, neighbours)
    with timer("clean"):
        candidate_inliers = statistical_inliers(
            neighbours.mean_distance, config.outlier_std_ratio, 3 * config.analysis_voxel
        )
        inliers = np.ones(len(voxels.coarse), dtype=bool)
        inliers[analysed] = candidate_inliers
    with timer("region_growing"):
        labels = grow_regions(
            normals, curvature, neighbours, candidate_inliers, config.smoothness_deg,
            _curvature_gate(curvature, config), 2.5 * config.analysis_voxel,
        )  # fmt: skip
        del neighbours  # (N, k) twice: on a whole floor, hundreds of megabytes no later stage needs
    with timer("ransac"):
        criteria = _wall_criteria(config, levels)
        walls = find_walls(candidates, labels, criteria)
        # The images keep the regions' planes, the input the bundled model was trained on; the evidence
        # also gets the walls that region growing broke into fragments.
        evidence_walls = recover_fragmented_walls(candidates, normals, walls, criteria)
        del normals, curvature
    if not walls.planes and not config.allow_no_walls:
        raise InputError(
            "no vertical structure (no wall planes) found: is this an interior scan with the right --up axis? "
            "(--allow-no-walls writes a density-only image)"
        )
    with timer("rasterise"):
        yaw = frame.yaw if frame is not None else 0.0
        if frame is None and config.align and walls.planes:
            yaw = alignment_yaw(
                np.array([p.direction_angle for p in walls.planes]), np.array([p.points for p in walls.planes])
            )
        plane_of_coarse = np.full(len(voxels.coarse), -1, dtype=np.int64)
        plane_of_coarse[analysed] = walls.plane_of
        kept = inliers[voxels.coarse_of_fine]
        fine = voxels.fine[kept]
        plane_of_fine = plane_of_coarse[voxels.coarse_of_fine[kept]]
        # every fine voxel and its coarse voxel: as large as the cloud, and only counted from here on
        fine_voxels = len(voxels.fine)
        voxels.fine, voxels.coarse_of_fine = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)  # (a view would keep them)
        del kept
        on_wall = plane_of_fine >= 0
        wall_fine = snap_to_planes(fine[on_wall], plane_of_fine[on_wall], walls.planes, config.wall_snap_distance)
        floor_level = np.abs(fine[:, 2] - levels.floor_z) <= 0.75 * config.analysis_voxel
        transform = frame or _fit_transform(wall_fine[:, :2], fine[floor_level, :2], fine[:, :2], yaw, config)
        density = density_image(fine[:, :2], transform)
        height = height_image(wall_fine, transform, levels.floor_z, levels.ceiling_z)
    with timer("evidence"):
        ceiling_level = np.abs(fine[:, 2] - levels.ceiling_z) <= 0.75 * config.analysis_voxel
        evidence = scene_evidence(
            candidates, evidence_walls.plane_of, evidence_walls.planes, fine[floor_level, :2],
            fine[ceiling_level, :2], fine[:, :2], transform,
        )
        evidence.openings = detect_openings(fine, evidence.faces, levels.floor_z, levels.ceiling_z)
    counts = {
        "points": raw_count,
        "outside_points": voxels.dropped,
        "fine_voxels": int(fine_voxels),
        "coarse_voxels": int(len(voxels.coarse)),
        "wall_candidates": int(len(candidates)),
        "outlier_voxels": int((~candidate_inliers).sum()),
        "regions": walls.regions,
        "wall_voxels": int(len(wall_fine)),
    }
    meta = _scan_meta(provenance, units, config, yaw, levels, transform, walls, evidence, counts)
    return PreprocessResult(density, height, transform, meta, evidence)


def _read_scan(path: Path, timer: _StageTimer) -> tuple[np.ndarray, dict]:
    """The scan's points (timed as "read") and its provenance: the file by name and checksum."""
    with timer("read"):
        points, _ = read_points(path, with_colors=False)
        provenance = {"file": path.name, "format": path.suffix.lower().lstrip("."), "bytes": path.stat().st_size,
                      "sha256": file_sha256(path)}  # fmt: skip
    return points, provenance


def _scan_meta(
    provenance: dict, units: UnitDecision, config: PreprocessConfig, yaw: float, levels, transform: ImageTransform,
    walls, evidence, counts: dict,
) -> dict:
    """What the result's ``meta`` records: the input, how its units and frame were decided, the levels,
    the walls found and the counts of each stage."""
    return {
        "version": __version__,
        "input": provenance,
        "units": units.units,
        "unit_scale": units.scale,
        "units_reason": units.reason,
        "up": config.up,
        "axes": Z_UP_AXES[config.up],
        "yaw": yaw,
        "yaw_deg": float(np.degrees(yaw)),
        "floor_z": levels.floor_z,
        "ceiling_z": levels.ceiling_z,
        "floor_source": levels.floor_source,
        "ceiling_source": levels.ceiling_source,
        "metres_per_pixel": transform.metres_per_pixel,
        "walls_found": bool(walls.planes),
        "wall_planes": [plane.to_dict() for plane in walls.planes],
        "wall_faces": len(evidence.faces),
        "hidden_wall_faces": len(evidence.hidden_faces),
        "counts": counts,
        "params": config.to_dict(),
    }


def _metric_points(points: np.ndarray, config: PreprocessConfig) -> tuple[np.ndarray, UnitDecision]:
    """Finite points in metres, z up, after the checks that refuse what is not an interior scan."""
    points = _checked_array(points)
    raw_count = len(points)
    finite = finite_rows(points)
    if not finite.all():
        points = points[finite]
    if len(points) < config.min_points:
        raise InputError(f"only {len(points)} finite points (of {raw_count}); at least {config.min_points} are needed")
    points = to_z_up(points, config.up)
    _refuse_flat(*robust_size(points))
    units = decide_units(points, config.units)
    if units.scale != 1.0:
        points = points * units.scale
    _check_size(*robust_size(points))
    return points, units


def _wall_candidates(z: np.ndarray, levels: FloorCeiling, band: float, minimum: int) -> np.ndarray:
    """Coarse voxels off the floor and ceiling levels: those cannot be walls, and leaving them out halves
    the work of every later step (and removes the wall-floor creases region growing would have to cut)."""
    candidates = np.flatnonzero((np.abs(z - levels.floor_z) > band) & (np.abs(z - levels.ceiling_z) > band))
    return candidates if len(candidates) >= minimum else candidates[:0]


def _curvature_gate(curvature: np.ndarray, config: PreprocessConfig) -> float:
    """The curvature under which a point may grow a region. Scanner noise raises the curvature of every
    plane (about sigma^2 / voxel^2); walls dominate the candidates, so the median tracks that floor, and a
    fixed gate would stop region growing altogether on a noisy scan."""
    if len(curvature) == 0:
        return config.max_curvature
    return max(config.max_curvature, config.curvature_noise_factor * float(np.median(curvature)))


def _wall_criteria(config: PreprocessConfig, levels: FloorCeiling) -> WallCriteria:
    return WallCriteria(
        ransac_distance=config.ransac_distance,
        ransac_iterations=config.ransac_iterations,
        max_tilt_deg=config.max_wall_tilt_deg,
        min_height=min(config.min_wall_height, 0.8 * levels.height),  # low rooms (attics) keep their walls
        min_length=config.min_wall_length,
        min_points=config.min_wall_points,
        seed=config.seed,
    )


def _checked_array(points: np.ndarray) -> np.ndarray:
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise InputError(f"points must be an (N, 3) array, got shape {points.shape}")
    if points.shape[1] == 2:
        raise InputError("the points have only x and y: this is 2-D data, not a 3-D scan")
    if not np.issubdtype(points.dtype, np.number):
        raise InputError(f"points must be numeric, got {points.dtype}")
    return points.astype(np.float64, copy=False)


def _refuse_flat(height: float, extent: float) -> None:
    if extent <= 0 or height <= 1e-6 * extent:
        raise InputError("all points lie in one horizontal plane: this is 2-D data, not a 3-D scan (wrong --up?)")


def _check_size(height: float, extent: float) -> None:
    if extent > MAX_EXTENT_M:
        raise InputError(
            f"the scan is {extent:.0f} m across after unit handling: more than {MAX_EXTENT_M:.0f} m (wrong --units?)"
        )
    if extent < MIN_EXTENT_M:
        raise InputError(
            f"the scan is only {extent:.2f} m across after unit handling: "
            f"less than {MIN_EXTENT_M:.0f} m (wrong --units?)"
        )
    if height < MIN_HEIGHT_M:
        raise InputError(f"the scan is only {height:.2f} m tall: too flat for an interior (2-D data, or wrong --up?)")


def _robust_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box outside which points are gross outliers (stray returns far away): one robust extent
    (0.5 to 99.5 percentile) beyond the robust box on every side."""
    step = max(1, len(points) // 200_000)
    lo, hi = np.percentile(points[::step], [0.5, 99.5], axis=0)
    pad = np.maximum(hi - lo, 1e-3)
    return lo - pad, hi + pad


def _fit_transform(
    walls: np.ndarray, floor: np.ndarray, everything: np.ndarray, yaw: float, config: PreprocessConfig
) -> ImageTransform:
    """Frame the plan: the walls, and the floor between its 0.5 and 99.5 percentiles (rooms whose outer
    wall the scan missed). Stray returns and things seen through windows are left out of the frame, so
    they do not shrink the plan; with neither walls nor floor, RoomFormer's bounding box of everything."""
    c, s = np.cos(yaw), np.sin(yaw)

    def rotated(xy: np.ndarray) -> np.ndarray:
        return np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], axis=1)

    boxes = [np.percentile(rotated(floor), [0.5, 99.5], axis=0)] if len(floor) >= 100 else []
    if len(walls):
        boxes.append(np.stack([rotated(walls).min(axis=0), rotated(walls).max(axis=0)]))
    if not boxes:
        uv = rotated(everything)
        boxes.append(np.stack([uv.min(axis=0), uv.max(axis=0)]))
    lower = np.min([box[0] for box in boxes], axis=0)
    upper = np.max([box[1] for box in boxes], axis=0)
    transform = ImageTransform.fit(
        (float(lower[0]), float(lower[1])), (float(upper[0]), float(upper[1])),
        size=config.size, margin=config.margin, yaw=yaw, stretch=config.stretch,
    )  # fmt: skip
    # The resolutions are those of the training flats' 256² images; another --size scales them with it.
    relative = TRAINING_IMAGE_PX / config.size
    if config.stretch or transform.metres_per_pixel <= config.max_metres_per_pixel * relative:
        return transform
    # A floor larger than the flats the network learned: drawn at their resolution into a larger image,
    # which the network sees in windows (frinet_cli.inference.windows).
    metres_per_pixel, margin = config.large_metres_per_pixel * relative, config.large_margin_m
    width, height = (int(np.ceil((upper[i] - lower[i] + 2 * margin) / metres_per_pixel)) for i in (0, 1))
    width, height = max(width, config.size), max(height, config.size)
    scale = 1.0 / metres_per_pixel
    cu, cv = (lower + upper) / 2
    return ImageTransform(width, height, scale, scale, (width - 1) / 2 - scale * cu, (height - 1) / 2 + scale * cv, yaw)


class _StageTimer:
    """Adds wall-clock seconds per stage into ``sink`` (when one is given)."""

    def __init__(self, sink: dict[str, float] | None):
        self.sink = sink

    @contextlib.contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            if self.sink is not None:
                self.sink[stage] = self.sink.get(stage, 0.0) + time.perf_counter() - start


@dataclass
class StoreyScans:
    """The storeys of one scan, each preprocessed on its own (``results``, lowest first, as asked for);
    ``failed``: the storeys whose preprocess failed, by index, with the reason (the others still stand)."""

    results: list[PreprocessResult]
    report: StoreyReport | None  # None for an input that is one image already, or where none was found
    failed: list[tuple[int, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def preprocess_storeys(
    path: str | Path,
    config: PreprocessConfig | None = None,
    storey: int | None = None,
    *,
    timings: dict[str, float] | None = None,
    storey_config: StoreyConfig | None = None,
) -> StoreyScans:
    """Read a scan, find its storeys (:func:`~frinet_cli.pointcloud.storeys.find_storeys`) and preprocess
    each storey's slab of points on its own; ``storey``: that storey alone (0 = the lowest). A scan of one
    storey is preprocessed whole, exactly as :func:`preprocess_file` does. Every image of a building shares
    the scan's world frame, so the storeys' plans lie over one another as the building does."""
    path = Path(path)
    config = (config or PreprocessConfig()).validate()
    timer = _StageTimer(timings)
    points, provenance = _read_scan(path, timer)
    try:
        points, units = _metric_points(points, config)
        with timer("storeys"):
            try:
                report = find_storeys(points, config=storey_config or StoreyConfig())
            except InputError as exc:  # no slab (a partial room scan from a phone, say): as before storeys
                return _one_storey(points, config, provenance, timer, units, storey, exc.reason)
        count = len(report.storeys)
        if storey is not None and not 0 <= storey < count:
            storeys = f"{count} storeys (0-{count - 1})" if count > 1 else "one storey (0)"
            raise UsageError(f"--storey {storey}: the scan has {storeys}")
        if count == 1:
            result = _preprocess(points, config, provenance, timer, units=units)
            _record_storeys(result, report, report.storeys[0])
            return StoreyScans([result], report, warnings=list(report.warnings))
        scans = StoreyScans([], report, warnings=list(report.warnings))
        for found in report.storeys if storey is None else [report.storeys[storey]]:
            try:
                result = _preprocess(points[storey_points(points, found)], config, provenance, timer, units=units)
            except InputError as exc:
                scans.failed.append((found.index, exc.reason))
                continue
            _record_storeys(result, report, found)
            scans.results.append(result)
        return scans
    except FrinetError as exc:
        if exc.path is None:
            exc.path = str(path)
        raise


def _one_storey(points, config, provenance, timer, units, storey: int | None, reason: str) -> StoreyScans:
    """A scan whose storeys could not be told from its slabs, preprocessed whole as one storey (index 0)."""
    if storey not in (None, 0):
        raise UsageError(f"--storey {storey}: no storeys found in this scan ({reason}); it is taken as one (0)")
    result = _preprocess(points, config, provenance, timer, units=units)
    message = f"{reason}: the scan is taken as one storey"
    result.meta["storey"] = {"index": 0, "found": False}
    result.meta["storey_warnings"] = [message]
    return StoreyScans([result], None, warnings=[message])


def _record_storeys(result: PreprocessResult, report: StoreyReport, storey: Storey) -> None:
    """The storey a result is of, and every storey of its scan, in its meta (``.frinet.npz`` keeps them)."""
    result.meta["storey"] = asdict(storey)
    result.meta["storeys"] = [asdict(s) for s in report.storeys]
    if report.warnings:
        result.meta["storey_warnings"] = list(report.warnings)
