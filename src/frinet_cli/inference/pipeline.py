"""The predict pipeline as library functions: input file -> Prediction -> written plans."""

from __future__ import annotations

import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

from frinet_cli.core.openings import attach_openings
from frinet_cli.errors import FrinetError
from frinet_cli.fitting import FIT_VIEWS, FitConfig, fit_floorplan
from frinet_cli.fitting.image_evidence import image_evidence
from frinet_cli.inference.inputs import load_input
from frinet_cli.inference.predictor import InferenceConfig, Prediction, Predictor
from frinet_cli.pointcloud.preprocess import PreprocessConfig


@dataclass(frozen=True)
class PredictOptions:
    checkpoint: Path | None = None
    device: str = "auto"
    metres_per_pixel: float | None = None
    height_image: Path | None = None
    units: str = "auto"
    up: str = "z"
    align: bool = True
    out_units: str = "m"  # of the written plans; the prediction itself stays in metres
    openings: bool = True  # doors and windows from the scan's evidence, attached to the final rooms
    dimensions: bool = True  # wall lengths, extent, scale bar and north arrow in the SVG and DXF
    inference: InferenceConfig = InferenceConfig()
    fit: str = "evidence"  # "evidence": rooms fitted to the scan's walls; "none": FRI-Net's own; "cells": walls alone
    fit_config: FitConfig = FitConfig()
    views: int = FIT_VIEWS  # with fit "evidence": the network's passes (turned and mirrored images) the fitting draws on

    def preprocess_config(self) -> PreprocessConfig:
        return PreprocessConfig(units=self.units, up=self.up, align=self.align)


@dataclass
class PredictResult:
    prediction: Prediction
    written: list[Path]
    timings: dict[str, float]
    warnings: list[str]


def predict_file(
    source: Path,
    outputs: list[Path],
    preview: Path | None,
    options: PredictOptions,
    predictor: Predictor | None = None,
) -> PredictResult:
    from frinet_cli.writers import write_plan
    from frinet_cli.writers.preview import write_preview

    timings: dict[str, float] = {}
    clock = time.perf_counter()
    predictor = predictor or Predictor.from_checkpoint(options.checkpoint, options.device, options.inference)
    timings["load model"] = time.perf_counter() - clock

    clock = time.perf_counter()
    stages: dict[str, float] = {}
    model_input = load_input(
        source, options.preprocess_config(), options.metres_per_pixel, options.height_image, stages
    )
    timings.update({f"preprocess:{k}": v for k, v in stages.items()} or {"read": time.perf_counter() - clock})

    image = model_input.channels(predictor.input_channels, predictor.uses_height)
    prediction = predictor.predict_image(image, model_input.transform)
    prediction.floorplan.provenance.update({"input": str(source), "input_meta": model_input.meta})
    clock = time.perf_counter()
    others = predictor.other_views(image, model_input.transform, options.views) if options.fit == "evidence" else []
    if others:
        prediction.timings["other views"] = time.perf_counter() - clock
    warnings = fit_prediction(prediction, _evidence_of(model_input), options, others) if options.fit != "none" else []
    if options.openings and model_input.evidence is not None:
        prediction.floorplan.openings = attach_openings(model_input.evidence.openings, prediction.floorplan.rooms)
    timings.update(prediction.timings)

    clock = time.perf_counter()
    written = []
    for path in outputs:
        options_for = {"background": model_input.fused()} if path.suffix.lower() == ".svg" else {}
        if path.suffix.lower() in (".svg", ".dxf"):
            options_for["dimensions"] = options.dimensions
        written.append(write_plan(prediction.floorplan, path, units=options.out_units, **options_for))
    if preview is not None:
        labels = [room.label for room in prediction.floorplan.rooms]
        transform = prediction.floorplan.transform
        drawn = [(o.kind, transform.world_to_pixel(o.segment)) for o in prediction.floorplan.openings if transform]
        scale = transform.metres_per_pixel if transform is not None and options.dimensions else None
        written.append(
            write_preview(
                model_input.fused(), prediction.pixel_polygons, preview, labels, openings=drawn, metres_per_pixel=scale
            )
        )
    timings["export"] = time.perf_counter() - clock
    return PredictResult(prediction=prediction, written=written, timings=timings, warnings=warnings)


def _evidence_of(model_input):
    """The scan's evidence; for an image input, the walls the image shows."""
    if model_input.evidence is not None:
        return model_input.evidence
    return image_evidence(model_input.density, model_input.height, model_input.transform)


def fit_prediction(prediction: Prediction, evidence, options: PredictOptions, other_views=()) -> list[str]:
    """Replace the prediction's rooms by the rooms fitted to ``evidence`` (``other_views``: the network's rooms
    on turned and mirrored copies of the image, ``Predictor.other_views``); returns the fitting's warnings."""
    clock = time.perf_counter()
    plan = prediction.floorplan if options.fit == "evidence" else replace(prediction.floorplan, rooms=[])
    result = fit_floorplan(plan, evidence, options.fit_config, other_views)
    prediction.floorplan = result.floorplan
    transform = result.floorplan.transform
    if transform is not None:
        prediction.pixel_polygons = [transform.world_to_pixel(room.coords) for room in result.floorplan.rooms]
    prediction.timings["fit"] = time.perf_counter() - clock
    return result.warnings


def _predict_safely(job, options: PredictOptions, predictor: Predictor) -> tuple[Path, str | None]:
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
    _worker_predictor = Predictor.from_checkpoint(options.checkpoint, options.device, options.inference)


def _worker_job(job, options: PredictOptions) -> tuple[Path, str | None]:
    return _predict_safely(job, options, _worker_predictor)


def predict_batch(
    jobs: list[tuple[Path, list[Path]]], options: PredictOptions, workers: int = 1
) -> Iterator[tuple[Path, str | None]]:
    """Yield ``(source, error or None)`` per job, in order; one bad input never stops the batch."""
    if workers <= 1:
        predictor = Predictor.from_checkpoint(options.checkpoint, options.device, options.inference)
        for job in jobs:
            yield _predict_safely(job, options, predictor)
        return
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(options,)) as pool:
        futures = [pool.submit(_worker_job, job, options) for job in jobs]
        for future in futures:
            yield future.result()
