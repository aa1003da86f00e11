"""``frinet synth``: write a synthetic dataset of indoor scans with exact ground truth."""

from __future__ import annotations

import statistics
import time
from enum import Enum
from pathlib import Path

import typer

from frinet_cli.commands.common import detail, info, progress, quiet_option, verbose_option
from frinet_cli.errors import UsageError


class Units(str, Enum):
    m = "m"
    mm = "mm"
    mixed = "mixed"


def synth(
    out_dir: Path = typer.Argument(..., help="Dataset folder (created; an interrupted run in it is resumed)."),
    count: int | None = typer.Option(
        None, "--count", "-n", help="Number of scenes. Required unless --split-counts is given."
    ),
    seed: int = typer.Option(0, "--seed", "-s", help="Dataset seed; scene i depends only on (seed, i)."),
    split_counts: str | None = typer.Option(
        None, "--split-counts", help="TRAIN,VAL,TEST scene counts, e.g. 3000,250,250. Default: Structured3D's ratios."
    ),
    points: int = typer.Option(
        200_000, "--points", help="Points per scan. 150000 is a fast setting for large datasets."
    ),
    units: Units = typer.Option(
        Units.m, "--units", help="Units of the PLY files; 'mixed' writes a fifth of the scans in mm."
    ),
    size: int = typer.Option(256, "--size", help="Image size in pixels (square)."),
    workers: int = typer.Option(1, "--workers", "-j", help="Parallel worker processes."),
    no_images: bool = typer.Option(
        False,
        "--no-images",
        help="Only scans and world ground truth: skip the preprocess, images and COCO annotations.",
    ),
    preview: bool = typer.Option(
        False, "--preview", help="Also write preview/<split>/<id>.png: density with the GT drawn."
    ),
    only_splits: str | None = typer.Option(
        None,
        "--only-splits",
        help="Write only these splits, e.g. 'test' or 'val,test'; scene ids stay those of the full set.",
    ),
    scenes: str | None = typer.Option(
        None,
        "--scenes",
        help="Write only scene ids FIRST:LAST (LAST excluded; train ids come first, then val, then test), "
        "e.g. the training scenes a model has not seen yet; the annotations cover every scene on disk.",
    ),
    generator: int = typer.Option(
        1,
        "--generator",
        help="Generator version: 1 (the original scenes, reproduced exactly) or 2 (adds real-capture effects).",
    ),
    annotate_only: bool = typer.Option(
        False, "--annotate-only",
        help="Generate nothing: write annotations/<split>.json for the scenes already on disk, e.g. to train on "
        "the part an interrupted run finished (the same options as that run).",
    ),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Generate synthetic apartment scans with exact ground truth, in the Structured3D/COCO layout.

    Each scene is a flat of 1-12 rooms (rectangles, L/T/U shapes, corridors, about a quarter with walls at 45
    degrees or other angles) scanned from a few stations per room: both faces of interior walls, floors,
    ceilings, openings, furniture, noise, occlusion holes and outliers.

    --generator 2 adds what real captures have, each drawn per scene with its own probability and recorded as
    a tag of the scene's ground truth: exterior_clutter (a landing or building corridor outside the entrance,
    a neighbour's balcony, ground, facades and trees seen through windows and the open entrance; never a
    room), barely_visited (rooms with few points or only their walls), aimed_high (a phone LiDAR held high:
    dense ceiling, sparse floor, 5 m range), single_viewpoint (one laser station in one room, long shadows),
    large_room and narrow_room (one hall that fills the frame, one long corridor), wide_sizes (rooms of 5-28
    m² on average), registration_drift (a room's points off by centimetres and a degree) and missing_walls
    (whole wall stretches gone from both faces). Generator 1 stays the default and gives the same scenes, byte
    for byte, as before.

    The folder gets scans/<split>/<id>.ply and gt/<split>/<id>.json (metres, the scan's frame) and, unless
    --no-images, the preprocessed <split>/<id>.png and height/<split>/<id>.png, transforms/<split>/<id>.json
    and annotations/<split>.json in pixels, which 'frinet train' reads like Structured3D. Finished scenes are
    skipped, so an interrupted run resumes with the same command. Examples:

        frinet synth data/synth --count 50 --seed 1 --preview

        frinet synth data/train3k --split-counts 3000,250,250 --points 150000 --workers 2

        frinet synth data/v2 --generator 2 --split-counts 3000,250,250 --points 150000 --only-splits test
    """
    from frinet_cli.atomic import check_output_folder
    from frinet_cli.synth.dataset import SynthConfig, generate_dataset, prepare_root, scene_plan, write_annotations

    counts = _parse_split_counts(split_counts)
    if count is None and counts is None:
        raise UsageError("give --count N (or --split-counts TRAIN,VAL,TEST)")
    if count is None:
        count = sum(counts)
    if workers < 1:
        raise UsageError(f"--workers must be at least 1, got {workers}")
    config = SynthConfig(
        count=count,
        seed=seed,
        split_counts=counts,
        points=points,
        units=units.value,
        images=not no_images,
        preview=preview,
        image_size=size,
        only_splits=tuple(p.strip() for p in only_splits.split(",")) if only_splits else None,
        scene_range=_parse_scene_range(scenes),
        generator=generator,
    )
    check_output_folder(out_dir)
    if annotate_only:
        if no_images:
            raise UsageError("--annotate-only needs the images: a --no-images dataset has no annotations")
        if not (out_dir / "dataset.json").is_file():
            raise UsageError(f"{out_dir} holds no frinet dataset to annotate")
        prepare_root(out_dir, config)  # refuses a dataset made with other settings
        written = write_annotations(out_dir, config)
        info(f"annotated {out_dir}: " + ", ".join(f"{split} {n} scenes" for split, n in written.items()))
        return
    done = prepare_root(out_dir, config)
    total = len(scene_plan(config))
    if done:
        info(f"{out_dir}: resuming, {done} of {total} scenes already written")
    seconds: list[float] = []
    start = time.perf_counter()
    with progress() as bar:
        task = bar.add_task("synth", total=total, status="")

        def on_scene(report) -> None:
            if not report.skipped:
                seconds.append(report.seconds)
                steps = ", ".join(f"{k} {v:.2f}s" for k, v in report.timings.items())
                detail(
                    f"scene {report.scene_id:05d} ({report.split}): {report.rooms} rooms, "
                    f"{report.points} points, {steps}"
                )
            bar.update(task, advance=1, status=f"{report.split}/{report.scene_id:05d}")

        generate_dataset(out_dir, config, workers=workers, on_scene=on_scene)
    elapsed = time.perf_counter() - start
    counts_text = ", ".join(f"{k} {v}" for k, v in config.counts().items())
    per_scene = f", {statistics.median(seconds):.2f} s per scene (median, one worker)" if seconds else ""
    info(f"wrote {out_dir}: {total} scenes ({counts_text}) in {elapsed:.1f} s{per_scene}")
    if len(seconds) < total:
        info(f"{total - len(seconds)} scenes were already there and kept")


def _parse_scene_range(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    first, _, last = text.replace(" ", "").partition(":")
    try:
        return int(first), int(last)
    except ValueError:
        raise UsageError(f"--scenes must be FIRST:LAST scene ids, e.g. 2107:3000, got {text!r}") from None


def _parse_split_counts(text: str | None) -> tuple[int, int, int] | None:
    if text is None:
        return None
    parts = text.replace(" ", "").split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        raise UsageError(f"--split-counts must be three integers TRAIN,VAL,TEST, got {text!r}") from None
    if len(values) != 3 or min(values) < 0:
        raise UsageError(f"--split-counts must be three non-negative integers TRAIN,VAL,TEST, got {text!r}")
    return values


def register(app: typer.Typer) -> None:
    app.command("synth")(synth)
