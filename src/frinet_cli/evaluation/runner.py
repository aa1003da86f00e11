"""Score a split: saved predictions or a checkpoint, every scene, with what the official scripts hide.

The official number ("official") is the macro mean over the scenes that were scored, which is what
FRI-Net's evaluation script reports: it silently skips scenes without a prediction file and scenes that
raise. frinet lists those scenes and adds a second line ("all scenes") in which they count as zero.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from frinet_cli.core.floorplan import Floorplan
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import FrinetError, InputError, OutputError
from frinet_cli.evaluation.groundtruth import DATA_HELP, CocoGroundTruth, GroundTruthScene
from frinet_cli.evaluation.inputs import dataset_scene, scene_image_paths
from frinet_cli.evaluation.metrics import SceneMetrics, evaluate_scene
from frinet_cli.evaluation.openings import score_split_openings
from frinet_cli.evaluation.predictions import find_prediction_files, read_prediction, write_prediction
from frinet_cli.evaluation.protocol import Protocol, get_protocol
from frinet_cli.evaluation.room_errors import RoomErrors, room_errors
from frinet_cli.evaluation.structured3d import MonteFloorGroundTruth
from frinet_cli.evaluation.summary import Summary, f1_score, scene_score, summarize
from frinet_cli.inference.pipeline import Pipeline
from frinet_cli.inference.plan_config import EvidenceSource, FitMode, PlanConfig
from frinet_cli.inference.predictor import RoomPredictor

SCORED, MISSING, FAILED = "scored", "missing", "failed"


@dataclass
class SceneRecord:
    """The outcome of one (non-excluded) scene."""

    scene_id: int
    status: str  # scored | missing | failed
    metrics: SceneMetrics | None = None
    reason: str | None = None  # why it is missing or failed
    gt: GroundTruthScene | None = None
    prediction_path: Path | None = None
    corner_errors_cm: np.ndarray | None = None  # one per corner match, when the scene's transform is known
    inference_seconds: float | None = None
    fit_note: str | None = None  # why the fitting stage kept the network's rooms, when it did

    @property
    def score(self) -> float:
        """Mean of the scene's room/corner/angle F1; -1 for missing and failed scenes (worst of all)."""
        return scene_score(self.metrics) if self.metrics is not None else -1.0

    @cached_property
    def room_errors(self) -> RoomErrors | None:
        """What became of the scene's unmatched rooms (None for missing and failed scenes)."""
        return room_errors(self.metrics) if self.metrics is not None else None

    def to_dict(self) -> dict:
        out: dict = {"scene_id": self.scene_id, "status": self.status}
        if self.reason:
            out["reason"] = self.reason
        if self.prediction_path is not None:
            out["prediction"] = str(self.prediction_path)
        if self.gt is not None and self.gt.notes:
            out["notes"] = list(self.gt.notes)
        if self.inference_seconds is not None:
            out["inference_seconds"] = self.inference_seconds
        if self.fit_note:
            out["fit_note"] = self.fit_note
        m = self.metrics
        if m is not None:
            out["metrics"] = m.values()
            out["f1"] = {
                "room": f1_score(m.room_precision, m.room_recall),
                "corner": f1_score(m.corner_precision, m.corner_recall),
                "angle": f1_score(m.angle_precision, m.angle_recall),
            }
            out["counts"] = {
                "gt_rooms": m.n_gt,
                "pred_rooms": m.n_pred,
                "room_tp": m.room_tp,
                "gt_corners": m.n_gt_corners,
                "pred_corners": m.n_pred_corners,
                "corner_tp": m.corner_tp,
                "angle_tp": m.angle_tp,
                "gt_rooms_dropped_small": m.gt_dropped_small,
                "overlapping_predictions": int(sum(m.pred_overlapping)),
            }
            out["gt_best_iou"] = m.gt_best_iou
            dist = np.hypot(*m.corner_offsets_px.T) if len(m.corner_offsets_px) else np.zeros(0)
            out["corner_error_px"] = _stats(dist)
            if self.corner_errors_cm is not None:
                out["corner_error_cm"] = _stats(self.corner_errors_cm)
        return out


@dataclass
class EvaluationResult:
    """Everything one evaluation produced, usable from Python and serialisable with :meth:`to_dict`."""

    dataset: str
    split: str
    protocol: Protocol
    source: str  # the predictions folder or the checkpoint
    scenes: list[SceneRecord]
    excluded: list[int] = field(default_factory=list)  # protocol exclusions present in the split
    absent_groundtruth: list[int] = field(default_factory=list)  # ids the split should have but the GT lacks
    unused_predictions: list[int] = field(default_factory=list)  # prediction files of scenes not scored
    openings: dict | None = None  # door and window scores (evaluation.openings), where the split has them

    @property
    def scored(self) -> list[SceneRecord]:
        return [s for s in self.scenes if s.status == SCORED]

    @property
    def missing(self) -> list[SceneRecord]:
        return [s for s in self.scenes if s.status == MISSING]

    @property
    def failed(self) -> list[SceneRecord]:
        return [s for s in self.scenes if s.status == FAILED]

    @property
    def official(self) -> Summary:
        """Mean over scored scenes only: the number the official script prints."""
        return summarize([s.metrics for s in self.scored], self.protocol.report_room_iou)

    @property
    def all_scenes(self) -> Summary:
        """Mean over every scene of the split (exclusions aside), missing and failed scenes scoring 0."""
        return summarize([s.metrics for s in self.scenes], self.protocol.report_room_iou)

    @property
    def gt_rooms_dropped(self) -> int:
        return sum(s.metrics.gt_dropped_small for s in self.scored)

    def corner_error_px(self) -> dict:
        parts = [np.hypot(*s.metrics.corner_offsets_px.T) for s in self.scored if len(s.metrics.corner_offsets_px)]
        return _stats(np.concatenate(parts) if parts else np.zeros(0))

    def corner_error_cm(self) -> dict | None:
        """Pooled over the scenes whose transform is known; None when no scene has one."""
        parts = [s.corner_errors_cm for s in self.scored if s.corner_errors_cm is not None]
        return _stats(np.concatenate(parts)) if parts else None

    @cached_property
    def room_errors(self) -> RoomErrors:
        """What became of the rooms the metric did not match, over the scored scenes (worked out once)."""
        return sum((s.room_errors for s in self.scored), RoomErrors())

    def inference_seconds(self) -> dict | None:
        times = [s.inference_seconds for s in self.scenes if s.inference_seconds is not None]
        return _stats(np.array(times)) if times else None

    def to_dict(self) -> dict:
        protocol = asdict(self.protocol)
        protocol["excluded_scenes"] = sorted(self.protocol.excluded_scenes)
        return {
            "dataset": self.dataset,
            "split": self.split,
            "source": self.source,
            "protocol": protocol,
            "official": {
                "description": "mean over scored scenes (missing and failed scenes left out)",
                **self.official.to_dict(),
            },
            "all_scenes": {
                "description": "mean over all scenes, missing and failed scenes counted as 0",
                **self.all_scenes.to_dict(),
            },
            "counts": {
                "scenes": len(self.scenes),
                "scored": len(self.scored),
                "missing": len(self.missing),
                "failed": len(self.failed),
                "excluded": len(self.excluded),
                "gt_rooms_dropped_small": self.gt_rooms_dropped,
            },
            "missing": [s.scene_id for s in self.missing],
            "failed": [{"scene_id": s.scene_id, "reason": s.reason} for s in self.failed],
            "excluded": self.excluded,
            "absent_groundtruth": self.absent_groundtruth,
            "unused_predictions": self.unused_predictions,
            "corner_error_px": self.corner_error_px(),
            "corner_error_cm": self.corner_error_cm(),
            "room_errors": self.room_errors.to_dict(),
            "inference_seconds": self.inference_seconds(),
            "openings": self.openings,
            "scenes": [s.to_dict() for s in self.scenes],
        }


def _stats(values: np.ndarray) -> dict:
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return {"n": 0, "mean": None, "median": None, "p90": None, "max": None}
    return {
        "n": int(values.size),
        "mean": float(values.mean()),
        "median": float(np.median(values)),
        "p90": float(np.percentile(values, 90)),
        "max": float(values.max()),
    }


def corner_errors_cm(offsets_px: np.ndarray, transform: ImageTransform) -> np.ndarray:
    """Length in centimetres of pixel offsets ``(n, 2)``: the rotation keeps lengths, the scales do not."""
    offsets = np.asarray(offsets_px, dtype=np.float64).reshape(-1, 2)
    return 100.0 * np.hypot(offsets[:, 0] / transform.scale_x, offsets[:, 1] / transform.scale_y)


# scene -> (pixel polygons or None when the scene has no prediction, the file read, inference seconds)
Predict = Callable[[GroundTruthScene], tuple[list[np.ndarray] | None, Path | None, float | None]]
OnScene = Callable[[SceneRecord, int, int], None]
OnPlan = Callable[[int, Floorplan], None]


def _score_split(
    source, protocol: Protocol, predict: Predict, on_scene: OnScene | None, limit: int | None = None
) -> list[SceneRecord]:
    ids = [i for i in source.scene_ids if i not in protocol.excluded_scenes][:limit]
    records = []
    for index, scene_id in enumerate(ids):
        record = _score_scene(source, protocol, predict, scene_id)
        records.append(record)
        if on_scene is not None:
            on_scene(record, index + 1, len(ids))
    return records


def _score_scene(source, protocol: Protocol, predict: Predict, scene_id: int) -> SceneRecord:
    try:
        gt = source.load(scene_id)
    except FrinetError as exc:
        return SceneRecord(scene_id, FAILED, reason=f"ground truth: {exc}")
    try:
        polygons, path, seconds = predict(gt)
    except FrinetError as exc:
        return SceneRecord(scene_id, FAILED, reason=f"prediction: {exc}", gt=gt)
    if polygons is None:
        return SceneRecord(scene_id, MISSING, reason="no prediction file", gt=gt)
    try:
        metrics = evaluate_scene(gt.polygons, polygons, protocol, gt.shape, gt.ignore_mask)
    except InputError as exc:
        return SceneRecord(scene_id, FAILED, reason=str(exc), gt=gt, prediction_path=path, inference_seconds=seconds)
    errors = corner_errors_cm(metrics.corner_offsets_px, gt.transform) if gt.transform is not None else None
    return SceneRecord(
        scene_id,
        SCORED,
        metrics=metrics,
        gt=gt,
        prediction_path=path,
        corner_errors_cm=errors,
        inference_seconds=seconds,
    )


def open_groundtruth(protocol: Protocol, data_root: str | Path | None, split: str):
    """The GT source for a protocol's dataset; a clear error naming the expected layout when it is absent."""
    if data_root is None:
        raise InputError(f"no --data-root given. {DATA_HELP[protocol.name]}")
    root = Path(data_root)
    if not root.is_dir():
        raise InputError(f"data folder does not exist. {DATA_HELP[protocol.name]}", root)
    if protocol.name == "structured3d":
        return MonteFloorGroundTruth(root, split, protocol)
    return CocoGroundTruth(root, split, protocol)


def _open(dataset: str, data_root, split: str | None):
    protocol = get_protocol(dataset)
    split = split or protocol.default_split
    return protocol, split, open_groundtruth(protocol, data_root, split)


def evaluate_predictions(
    dataset: str,
    data_root: str | Path | None,
    predictions: str | Path,
    split: str | None = None,
    on_scene: OnScene | None = None,
) -> EvaluationResult:
    """Score a folder of saved predictions (docs/architecture.md, *Dataset layout*) on ``dataset``'s ``split``."""
    protocol, split, source = _open(dataset, data_root, split)
    files = find_prediction_files(predictions)
    wanted = [i for i in source.scene_ids if i not in protocol.excluded_scenes]
    if not set(files) & set(wanted):
        sample = ", ".join(f"{i:05d}.json" for i in wanted[:3])
        raise InputError(
            f"no prediction file for any of the {len(wanted)} scenes of split {split!r} "
            f"(expected names like {sample}; found {len(files)} prediction files)",
            predictions,
        )

    def predict(gt: GroundTruthScene):
        path = files.get(gt.scene_id)
        if path is None:
            return None, None, None
        return read_prediction(path, gt.transform), path, None

    records = _score_split(source, protocol, predict, on_scene)
    scored_ids = {r.scene_id for r in records}
    return EvaluationResult(
        dataset=dataset,
        split=split,
        protocol=protocol,
        source=str(predictions),
        scenes=records,
        excluded=sorted(set(source.scene_ids) & protocol.excluded_scenes),
        openings=_openings(source, split, records),
        absent_groundtruth=list(source.absent_ids),
        unused_predictions=sorted(set(files) - scored_ids),
    )


def evaluate_predictor(
    predictor: RoomPredictor,
    dataset: str,
    data_root: str | Path | None,
    split: str | None = None,
    images: str | Path | None = None,
    save_predictions: str | Path | None = None,
    on_scene: OnScene | None = None,
    plan: PlanConfig | None = None,
    limit: int | None = None,
    on_plan: OnPlan | None = None,
) -> EvaluationResult:
    """Run ``predictor`` through the pipeline (:class:`frinet_cli.inference.pipeline.Pipeline`, as
    ``frinet predict`` does) on every scene and score the plans.

    Images come from ``images`` (COCO layout) when given, else from the dataset itself. A scene whose
    inference raises is recorded as failed with the error, not dropped. ``plan.fit``: ``evidence`` fits the
    rooms to each scene's evidence (``evidence/<split>/<id>.npz`` beside the images, as ``frinet synth``
    writes it; ``plan.evidence=image`` fits to the walls the images show even where it is saved), ``none``
    scores the network's own rooms, ``cells`` the rooms the walls alone enclose (the scan-only baseline).
    Default: :meth:`PlanConfig.scoring`, the rooms alone. ``limit``: the split's first scenes only;
    ``on_plan`` is handed each scene's id and plan (a benchmark checks what it writes).
    """
    protocol, split, source = _open(dataset, data_root, split)
    pipeline = Pipeline(predictor, plan or PlanConfig.scoring())
    return _run_pipeline(
        pipeline, protocol, split, source, images, save_predictions, on_scene, "predictor", limit, on_plan
    )


def evaluate_checkpoint(
    checkpoint: str | Path,
    dataset: str,
    data_root: str | Path | None,
    split: str | None = None,
    device: str = "auto",
    images: str | Path | None = None,
    save_predictions: str | Path | None = None,
    on_scene: OnScene | None = None,
    plan: PlanConfig | None = None,
) -> EvaluationResult:
    """Load a checkpoint with :class:`frinet_cli.inference.Predictor` and score it on the split."""
    protocol, split, source = _open(dataset, data_root, split)  # bad data fails before the model loads
    if not Path(checkpoint).is_file():
        raise InputError("checkpoint not found", checkpoint)
    from frinet_cli.inference import Predictor  # torch and the model load only on this path

    predictor = Predictor.from_checkpoint(checkpoint, device=device)
    pipeline = Pipeline(predictor, plan or PlanConfig.scoring())
    return _run_pipeline(pipeline, protocol, split, source, images, save_predictions, on_scene, str(checkpoint))


def _run_pipeline(
    pipeline: Pipeline, protocol, split, source, images, save_predictions, on_scene, name, limit=None, on_plan=None
) -> EvaluationResult:
    out_dir = Path(save_predictions) if save_predictions is not None else None
    if out_dir is not None:
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the predictions folder ({exc.strerror})", out_dir) from None
    predictor = pipeline.predictor
    needs_evidence = pipeline.config.fit is not FitMode.none and pipeline.config.evidence is EvidenceSource.auto
    notes: dict[int, str | None] = {}

    def predict(gt: GroundTruthScene):
        density, height = scene_image_paths(gt.scene_id, gt.file_name, split, gt.image_path, gt.height_path, images)
        start = time.perf_counter()
        scene = dataset_scene(density, height, gt.transform, split, predictor.input_channels == 2, needs_evidence)
        try:
            result = pipeline.run(scene)
        except (RuntimeError, ValueError) as exc:  # a model error on one scene: recorded, never swallowed
            raise InputError(f"inference failed ({exc.__class__.__name__}: {exc})", density) from exc
        if pipeline.config.fit is not FitMode.none:
            notes[gt.scene_id] = "; ".join(result.warnings) or None
        seconds = time.perf_counter() - start
        if on_plan is not None:
            on_plan(gt.scene_id, result.prediction.floorplan)
        polygons = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in result.prediction.pixel_polygons]
        path = None
        if out_dir is not None:
            path = write_prediction(out_dir / f"{gt.scene_id:05d}.json", polygons)
        return polygons, path, seconds

    records = _score_split(source, protocol, predict, on_scene, limit)
    for record in records:
        record.fit_note = notes.get(record.scene_id)
    return EvaluationResult(
        dataset=protocol.name,
        split=split,
        protocol=protocol,
        source=name,
        scenes=records,
        excluded=sorted(set(source.scene_ids) & protocol.excluded_scenes),
        openings=_openings(source, split, records),
        absent_groundtruth=list(source.absent_ids),
    )


def _openings(source, split: str, records: list[SceneRecord]) -> dict | None:
    """Door and window scores for a synthetic split (COCO layout with ``gt/`` and ``evidence/``)."""
    if not isinstance(source, CocoGroundTruth):
        return None
    return score_split_openings(source.root, split, [r.gt for r in records if r.status == SCORED])
