"""``frinet evaluate``: score saved predictions or a checkpoint with the published floorplan metrics."""

from __future__ import annotations

import json
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import typer

from frinet_cli.choices import FitMode
from frinet_cli.commands.common import info, progress, quiet_option, stdout, verbose_option, views_option, warn
from frinet_cli.errors import InputError, UsageError


class Dataset(str, Enum):
    structured3d = "structured3d"
    scenecad = "scenecad"
    synthetic = "synthetic"


def evaluate(
    dataset: Dataset = typer.Option(
        ..., "--dataset", "-d", help="Protocol and ground-truth layout: structured3d, scenecad or synthetic."
    ),
    data_root: Path | None = typer.Option(
        None, "--data-root", help="Ground truth: MonteFloor's montefloor_data (structured3d) or a COCO folder."
    ),
    split: str | None = typer.Option(None, "--split", help="Split to score (default: test; val for scenecad)."),
    predictions: Path | None = typer.Option(
        None, "--predictions", help="Folder of <id>.json (a 'rooms' list of pixel polygons) or <id>.geojson plans."
    ),
    checkpoint: Path | None = typer.Option(
        None, "--checkpoint", help="Run this FRI-Net checkpoint on the split (default: the bundled model)."
    ),
    images: Path | None = typer.Option(
        None, "--images", help="With --checkpoint: model inputs in the COCO layout (<split>/<id>.png, height/...)."
    ),
    device: str = typer.Option("auto", "--device", help="With --checkpoint: auto, cpu, cuda or cuda:N."),
    save_predictions: Path | None = typer.Option(
        None, "--save-predictions", help="With --checkpoint: also write each scene's polygons to this folder."
    ),
    json_path: Path | None = typer.Option(None, "--json", help="Write every number, per scene too, to this JSON file."),
    report: Path | None = typer.Option(
        None, "--report", help="Write per-scene PNG overlays and an index.html sorted worst first to this folder."
    ),
    fit: FitMode = typer.Option(
        FitMode.evidence, "--fit",
        help="With --checkpoint: evidence fits the rooms to each scene's walls (the scan's evidence saved "
        "beside the images, else the walls the images show); none scores FRI-Net alone; cells the walls alone.",
    ),
    views: int = views_option(),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:  # typer reads every option from this signature: its length is the options'
    """Score floorplans with the exact Structured3D / SceneCAD metrics.

    Protocol (MonteFloor / RoomFormer): room IoU > 0.5 with greedy largest-first matching (walls ignored
    on Structured3D; overlapping predictions penalised), corners within 10 px (20 px on SceneCAD) on
    matched rooms, angles within 5 degrees; precision and recall averaged over scenes, F1 from those
    averages; the 9 broken Structured3D test scenes are excluded.

    The "official" line is what the published scripts print: scenes without a prediction, or that fail,
    are left out. The "all scenes" line counts them as zero, and they are listed. Corner errors are also
    given in centimetres when the dataset records the pixel size (synthetic data).

    Ground truth (--data-root): for structured3d, MonteFloor's montefloor_data
    (<split>/scene_NNNNN/annotation_3d.json), linked from RoomFormer's README, with RoomFormer's stru3d
    images as --images; for scenecad, RoomFormer's SceneCAD folder (annotations/val.json); for synthetic, a
    folder written by 'frinet synth'. It is checked before any model runs. Examples:

        frinet evaluate -d structured3d --data-root montefloor --predictions p/

        frinet evaluate -d synthetic --data-root synth/ --checkpoint model.pt
    """
    request = EvaluateRequest(dataset, data_root, split, predictions, checkpoint, images, device, save_predictions,
                              json_path, report, fit, views)  # fmt: skip
    result = _evaluate(_checked(request))
    _print_result(result)
    _write(result, json_path, report)


@dataclass
class EvaluateRequest:
    """``frinet evaluate``'s options: what to score, on which data, with which plan choices, and where to."""

    dataset: Dataset
    data_root: Path | None
    split: str | None
    predictions: Path | None
    checkpoint: Path | None
    images: Path | None
    device: str
    save_predictions: Path | None
    json_path: Path | None
    report: Path | None
    fit: FitMode
    views: int


def _checked(request: EvaluateRequest) -> EvaluateRequest:
    """Everything given, checked before a model loads or a scene is scored; the bundled model by default."""
    from frinet_cli.atomic import check_output_folder, check_writable
    from frinet_cli.checks import readable_folder, torch_archive
    from frinet_cli.evaluation.inputs import check_data_root

    r = request
    if r.predictions is not None and r.checkpoint is not None:
        raise UsageError("give exactly one of --predictions DIR or --checkpoint CKPT")
    bundled = r.predictions is None and r.checkpoint is None
    if bundled:
        from frinet_cli.inference import bundled_checkpoint

        r.checkpoint = bundled_checkpoint()
        if r.checkpoint is None:
            raise UsageError("give --predictions DIR or --checkpoint CKPT (this build has no bundled model)")
    if r.predictions is not None and (r.images is not None or r.save_predictions is not None):
        raise UsageError("--images and --save-predictions only apply to --checkpoint")
    check_data_root(r.dataset.value, r.data_root, r.split)
    if r.predictions is not None:
        readable_folder(r.predictions, "predictions folder")
    else:
        torch_archive(r.checkpoint)
    if r.images is not None:
        readable_folder(r.images, "images folder")
    if r.json_path is not None:
        check_writable(r.json_path)
    for folder in (r.report, r.save_predictions):
        if folder is not None:
            check_output_folder(folder)
    if bundled:
        info(f"no --predictions or --checkpoint: running the bundled model ({r.checkpoint.name})")
    if r.checkpoint is not None and r.dataset is Dataset.structured3d and r.images is None:
        warn("no --images: using MonteFloor's density.png as the model input (no wall-height channel)")
    return r


def _evaluate(r: EvaluateRequest):
    """The scores, with a progress bar started on the first scored scene (set-up errors print cleanly)."""
    from frinet_cli.evaluation.runner import evaluate_checkpoint, evaluate_predictions
    from frinet_cli.inference.plan_config import PlanConfig

    bar = progress()
    task = None

    def on_scene(record, index: int, total: int) -> None:
        nonlocal task
        if task is None:
            bar.start()
            task = bar.add_task("evaluating", total=total, status="")
        bar.update(task, completed=index, status=f"{record.scene_id:05d} {record.status}")

    try:
        if r.predictions is not None:
            result = evaluate_predictions(r.dataset.value, r.data_root, r.predictions, r.split, on_scene)
        else:
            result = evaluate_checkpoint(
                r.checkpoint, r.dataset.value, r.data_root, r.split, r.device, r.images, r.save_predictions,
                on_scene, plan=PlanConfig.scoring(fit=r.fit, views=r.views),
            )  # fmt: skip
    finally:
        bar.stop()
    if not result.scored:
        first = result.failed[0].reason if result.failed else "no scene had a prediction"
        raise InputError(f"no scene could be scored ({len(result.failed)} failed; first: {first})")
    return result


def _write(result, json_path: Path | None, report: Path | None) -> None:
    from frinet_cli.atomic import write_text

    if json_path is not None:
        write_text(json_path, json.dumps(result.to_dict(), indent=2))
        info(f"wrote {json_path}")
    if report is not None:
        from frinet_cli.evaluation.report import write_report

        index = write_report(result, report)
        info(f"wrote {index}")


def _print_result(result) -> None:
    from rich.table import Table

    def pct(value: float) -> str:
        return f"{100 * value:.1f}"

    official, everything = result.official, result.all_scenes
    table = Table(title=f"{result.dataset} / {result.split}: {result.source}", title_justify="left")
    table.add_column("metric")
    table.add_column(f"official ({official.n_scenes} scored)\nP / R / F1", justify="right")
    table.add_column(f"all scenes ({everything.n_scenes})\nP / R / F1", justify="right")
    for name in ("room", "corner", "angle"):
        cells = [getattr(summary, name) for summary in (official, everything)]
        table.add_row(name, *(f"{pct(c.precision)} / {pct(c.recall)} / {pct(c.f1)}" for c in cells))
    if result.protocol.report_room_iou:
        table.add_row("IoU", pct(official.room_iou), pct(everything.room_iou))
    stdout.print(table)
    stdout.print("official = mean over scored scenes (what the published scripts print); "
                 "all scenes = missing and failed scenes counted as 0.")

    def ids(values) -> str:
        return ", ".join(f"{i:05d}" for i in values)

    if result.missing:
        stdout.print(f"no prediction ({len(result.missing)}): {ids(s.scene_id for s in result.missing)}")
    for s in result.failed:
        warn(f"scene {s.scene_id:05d} failed: {s.reason}")
    if result.excluded:
        stdout.print(f"excluded by the protocol ({len(result.excluded)}): {ids(result.excluded)}")
    if result.absent_groundtruth:
        warn(f"{len(result.absent_groundtruth)} scenes of split {result.split!r} have no ground truth folder: "
             f"{ids(result.absent_groundtruth)}")
    if result.unused_predictions:
        stdout.print(f"prediction files not in the split ({len(result.unused_predictions)}): "
                     f"{ids(result.unused_predictions)}")
    if result.gt_rooms_dropped:
        stdout.print(f"GT rooms below the protocol's area filter (dropped): {result.gt_rooms_dropped}")
    px = result.corner_error_px()
    if px["n"]:
        line = f"corner error over {px['n']} matched corners: median {px['median']:.2f} px, mean {px['mean']:.2f} px"
        cm = result.corner_error_cm()
        if cm is not None and cm["n"]:
            line += f"; median {cm['median']:.1f} cm, mean {cm['mean']:.1f} cm, p90 {cm['p90']:.1f} cm"
        stdout.print(line)
    unmatched = result.room_errors.unmatched()
    if unmatched:
        stdout.print(f"rooms not matched: {unmatched}")
    seconds = result.inference_seconds()
    if seconds is not None:
        stdout.print(f"inference: median {seconds['median']:.3f} s per scene over {seconds['n']} scenes")
    if result.openings is not None:
        from frinet_cli.evaluation.openings import openings_lines

        for line in openings_lines(result.openings):
            stdout.print(line, highlight=False)


def register(app: typer.Typer) -> None:
    app.command("evaluate")(evaluate)
