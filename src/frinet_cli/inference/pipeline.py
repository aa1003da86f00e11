"""The one pipeline: a scene's input -> the network's rooms -> the rooms fitted to the evidence -> the plan.

:class:`Pipeline` runs the stages after the input for every command that predicts (``predict``,
``evaluate`` with a checkpoint, the benchmarks); :func:`predict_file` adds reading an input file and
writing the plans.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from warnings import catch_warnings, simplefilter

from frinet_cli.core.coverage import record_check
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.openings import attach_openings
from frinet_cli.core.walls import attach_walls
from frinet_cli.errors import ConfigError, FrinetError, InputError
from frinet_cli.fitting import fit_floorplan
from frinet_cli.fitting.invariants import plan_to_rules
from frinet_cli.inference.inputs import load_input
from frinet_cli.inference.plan_config import FitMode, PlanConfig
from frinet_cli.inference.predictor import InferenceConfig, Prediction, Predictor, RoomPredictor
from frinet_cli.inference.regions import predict_in_regions
from frinet_cli.inference.scene import SceneInput
from frinet_cli.inference.windows import needs_windows, predict_in_windows
from frinet_cli.pointcloud.preprocess import PreprocessConfig, StoreyScans


@dataclass
class PlanResult:
    """A scene's plan (``prediction.floorplan``, the same rooms in pixels as ``prediction.pixel_polygons``)
    and the fitting's warnings; ``prediction.timings`` holds the stages' seconds."""

    prediction: Prediction
    warnings: list[str] = field(default_factory=list)


class Pipeline:
    """The stages after the input, with one network and one :class:`PlanConfig`; reusable across scenes."""

    def __init__(self, predictor: RoomPredictor, config: PlanConfig = PlanConfig()):
        if not isinstance(predictor, RoomPredictor):
            raise TypeError(f"{type(predictor).__name__} is not a RoomPredictor")
        if predictor.input_channels not in (1, 2):
            raise ConfigError(f"the predictor takes {predictor.input_channels} channels; expected 1 or 2")
        self.predictor = predictor
        self.config = config

    def run(self, scene: SceneInput) -> PlanResult:
        config, predictor = self.config, self.predictor
        image = scene.model_image(predictor.input_channels, predictor.uses_height)
        views = config.network_views if config.fit is not FitMode.none else 1
        if scene.transform is not None and needs_windows(image.shape, config.windows):  # a floor past one view
            regions = config.windows.regions and (config.fit is FitMode.none or config.windows.regions_for_fit)
            if regions and scene.evidence is not None:  # cut at its walls, flat by flat
                prediction, others = predict_in_regions(predictor, scene.density, scene.height, scene.evidence,
                                                        scene.transform, views, config.windows)  # fmt: skip
            else:
                prediction, others = predict_in_windows(predictor, image, scene.transform, views, config.windows)
        else:
            prediction = predictor.predict_image(image, scene.transform)
            clock = time.perf_counter()
            others = predictor.other_views(image, scene.transform, views) if views > 1 else []
            if others:
                prediction.timings["other views"] = time.perf_counter() - clock
        warnings: list[str] = []
        if config.fit is not FitMode.none:
            warnings = self._fit(prediction, scene, others)
        elif config.openings or config.walls or config.check:
            # A plan to hand over, from the network's rooms alone: kept to the rules a fitted plan keeps
            # (rooms of a storey do not overlap). evaluate's scoring leaves all three off and scores the
            # network's rooms as the paper's method draws them.
            warnings = self._to_rules(prediction)
        plan = prediction.floorplan
        plan.storey = scene.storey
        plan.levels = plan.levels or StoreyLevels.from_meta(scene.meta)
        if config.openings and scene.evidence is not None:
            plan.openings = attach_openings(scene.evidence.openings, plan.rooms)
        if config.walls:  # walls, their thickness and the heights (core.walls)
            prediction.floorplan = plan = attach_walls(plan, scene.evidence, plan.levels)
        if config.check:  # how well the plan covers what was scanned: no ground truth needed (core.coverage)
            check = record_check(plan, scene.fitting_evidence(config.evidence, config.image_evidence))
            warnings += check.warnings if check is not None else []
        return PlanResult(prediction, warnings)

    def _to_rules(self, prediction: Prediction) -> list[str]:
        """The prediction's rooms with no two overlapping and each drawn as stated
        (:func:`frinet_cli.fitting.invariants.plan_to_rules`); a warning for each room that gave way."""
        plan, dropped = plan_to_rules(prediction.floorplan)
        if plan is prediction.floorplan:
            return []
        prediction.floorplan = plan
        if plan.transform is not None:
            prediction.pixel_polygons = [plan.transform.world_to_pixel(room.coords) for room in plan.rooms]
        if not dropped:
            return []
        return [f"{dropped} of the network's rooms dropped: each lay over another room or held rooms inside it"]

    def _fit(self, prediction: Prediction, scene: SceneInput, other_views) -> list[str]:
        """Replace the prediction's rooms by the rooms fitted to the scene's evidence (the walls' rooms
        alone, for :attr:`FitMode.cells`); returns the fitting's warnings."""
        clock = time.perf_counter()
        plan = prediction.floorplan
        if self.config.fit is FitMode.cells:
            plan = replace(plan, rooms=[])
        evidence = scene.fitting_evidence(self.config.evidence, self.config.image_evidence)
        result = fit_floorplan(plan, evidence, self.config.fit_config, other_views)
        prediction.floorplan = result.floorplan
        transform = result.floorplan.transform
        if transform is not None:
            prediction.pixel_polygons = [transform.world_to_pixel(room.coords) for room in result.floorplan.rooms]
        prediction.timings["fit"] = time.perf_counter() - clock
        return result.warnings


@dataclass(frozen=True)
class SheetOptions:
    """A PDF drawing's sheet: the scale 1:N (50, 100, 200), the paper (A4, A3) and its orientation
    (landscape, portrait); each left None is chosen to fit (:func:`frinet_cli.writers.pdf.write_pdf`)."""

    scale: int | None = None
    paper: str | None = None
    orientation: str | None = None


@dataclass(frozen=True)
class PredictOptions:
    """``frinet predict``'s choices: the model, how to read the input, the plan's stages, what to write."""

    checkpoint: Path | None = None
    device: str = "auto"
    metres_per_pixel: float | None = None
    height_image: Path | None = None
    preprocess: PreprocessConfig = field(default_factory=PreprocessConfig)  # how a scan input is preprocessed
    out_units: str = "m"  # of the written plans; the prediction itself stays in metres
    dimensions: bool = True  # wall lengths, extent, scale bar and north arrow in the SVG and DXF
    inference: InferenceConfig = InferenceConfig()
    plan: PlanConfig = PlanConfig()
    storey: int | None = None  # that storey of a building alone (0 = the lowest); None: every storey
    sheet: SheetOptions = SheetOptions()  # of a PDF output

    def load_predictor(self) -> Predictor:
        return Predictor.from_checkpoint(self.checkpoint, self.device, self.inference)


@dataclass
class PredictResult:
    """``predictions``: one per storey, lowest first (one for a one-storey input); ``failed``: the storeys
    whose preprocess failed, with the reason; ``warnings``: the fitting's and the storey finding's."""

    predictions: list[Prediction]
    written: list[Path]
    timings: dict[str, float]
    warnings: list[str]
    failed: list[tuple[int, str]] = field(default_factory=list)

    @property
    def prediction(self) -> Prediction:
        """The plan of a one-storey input (the lowest storey's, for a building)."""
        return self.predictions[0]


def read_scenes(source: Path, options: PredictOptions, timings: dict[str, float] | None = None) -> StoreyScans:
    """Any input ``predict`` accepts (scan, ``.frinet.npz``, density PNG), one image per storey."""
    clock = time.perf_counter()
    stages: dict[str, float] = {}
    scans = load_input(
        source, options.preprocess, options.metres_per_pixel, options.height_image, stages, options.storey
    )
    if timings is not None:
        timings.update({f"preprocess:{k}": v for k, v in stages.items()} or {"read": time.perf_counter() - clock})
    return scans


def predict_file(
    source: Path,
    outputs: list[Path],
    preview: Path | None,
    options: PredictOptions,
    predictor: RoomPredictor | None = None,
) -> PredictResult:
    """Read ``source``, run the pipeline on each of its storeys, write ``outputs`` (format by extension)
    and ``preview``. A storey that fails is named in ``failed``; the others are still written."""
    timings: dict[str, float] = {}
    loading = None
    if predictor is None:
        # torch, torchvision and the checkpoint take seconds to load and the preprocess needs none of them:
        # the model loads in a thread while the scan is read (its "load model" time is what is left after).
        loading = ThreadPoolExecutor(1, thread_name_prefix="frinet-model").submit(options.load_predictor)
    try:
        scans = read_scenes(source, options, timings)
    except BaseException:
        if loading is not None:
            loading.cancel()
        raise
    if loading is not None:
        clock = time.perf_counter()
        predictor = loading.result()
        timings["load model"] = time.perf_counter() - clock
    if not scans.results:
        failures = "; ".join(f"storey {index}: {reason}" for index, reason in scans.failed)
        raise InputError(f"no storey could be preprocessed ({failures})", source)
    pipeline = Pipeline(predictor, options.plan)
    building = len(scans.results) > 1 or bool(scans.failed)
    warnings = list(scans.warnings)
    predictions, scenes = [], []
    for result in scans.results:
        scene = SceneInput.from_preprocess(result)
        plan = pipeline.run(scene)
        prediction = plan.prediction
        prediction.floorplan.provenance.update({"input": str(source), "input_meta": scene.meta})
        warnings += [f"storey {scene.storey}: {w}" if building else w for w in plan.warnings]
        for stage, seconds in prediction.timings.items():
            timings[stage] = timings.get(stage, 0.0) + seconds
        predictions.append(prediction)
        scenes.append(scene)

    clock = time.perf_counter()
    written = write_outputs(predictions, scenes, outputs, preview, options, warnings)
    timings["export"] = time.perf_counter() - clock
    return PredictResult(predictions, written, timings, warnings, list(scans.failed))


def write_outputs(
    predictions: list[Prediction], scenes: list[SceneInput], outputs: list[Path], preview: Path | None,
    options: PredictOptions, notes: list[str] | None = None,
) -> list[Path]:
    """The plan in every format asked for (a building's storeys together where the format holds several,
    one file per storey where it does not: :func:`frinet_cli.writers.write_storeys`), and the preview PNG
    of each storey's input with its rooms drawn. What a writer warns of (an IFC of no room) is added to
    ``notes``."""
    from frinet_cli.writers.ifc import PlanWarning
    from frinet_cli.writers.preview import write_preview

    notes = [] if notes is None else notes
    from frinet_cli.writers.storeys import storey_path, write_storeys

    plans = [prediction.floorplan for prediction in predictions]
    written = []
    for path in outputs:
        suffix = path.suffix.lower()
        options_for = {}
        if suffix == ".svg":
            options_for["background"] = [scene.fused() for scene in scenes]
        if suffix in (".svg", ".dxf", ".pdf"):
            options_for["dimensions"] = options.dimensions
        if suffix == ".pdf":
            options_for |= asdict(options.sheet)
        with catch_warnings(record=True) as caught:
            simplefilter("always", PlanWarning)
            written += write_storeys(plans, path, units=options.out_units, **options_for)
        notes += [f"{path.name}: {w.message}" for w in caught if issubclass(w.category, PlanWarning)]
    if preview is not None:
        for prediction, scene in zip(predictions, scenes):
            plan = prediction.floorplan
            transform = plan.transform
            drawn = [(o.kind, transform.world_to_pixel(o.segment)) for o in plan.openings if transform]
            scale = transform.metres_per_pixel if transform is not None and options.dimensions else None
            path = preview if len(plans) == 1 else storey_path(preview, plan.storey)
            written.append(
                write_preview(scene.fused(), prediction.pixel_polygons, path, [r.label for r in plan.rooms],
                              openings=drawn, metres_per_pixel=scale, plan=plan, dimensions=options.dimensions)
            )  # fmt: skip
    return written


def _predict_safely(job, options: PredictOptions, predictor: RoomPredictor) -> tuple[Path, str | None]:
    source, outputs = job
    try:
        predict_file(source, outputs, None, options, predictor)
    except FrinetError as exc:
        return source, exc.reason
    return source, None


_worker_predictor: Predictor | None = None


def _init_worker(options: PredictOptions) -> None:
    import torch

    global _worker_predictor
    torch.set_num_threads(1)  # one process per core
    _worker_predictor = options.load_predictor()


def _worker_job(job, options: PredictOptions) -> tuple[Path, str | None]:
    return _predict_safely(job, options, _worker_predictor)


def predict_batch(
    jobs: list[tuple[Path, list[Path]]], options: PredictOptions, workers: int = 1
) -> Iterator[tuple[Path, str | None]]:
    """Yield ``(source, error or None)`` per job, in order; one bad input never stops the batch."""
    if workers <= 1:
        predictor = options.load_predictor()
        for job in jobs:
            yield _predict_safely(job, options, predictor)
        return
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(options,)) as pool:
        futures = [pool.submit(_worker_job, job, options) for job in jobs]
        for future in futures:
            yield future.result()
