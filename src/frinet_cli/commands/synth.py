"""``frinet synth``: write a synthetic dataset of indoor scans with exact ground truth."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from frinet_cli.commands.common import detail, info, progress, quiet_option, verbose_option


class Units(str, Enum):
    m = "m"
    mm = "mm"
    mixed = "mixed"


# Over 80 lines for its signature and help alone: typer reads the options from it; the body only hands
# them to synth.options (plan_synth, run_synth) and shows progress.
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
        help="Generator version: 1 (the original scenes, reproduced exactly), 2 (adds real-capture effects) or 3 "
        "(generator 2 plus phone-LiDAR captures and open-plan flats).",
    ),
    capture: str | None = typer.Option(
        None,
        "--capture",
        help="With --generator 3: 'phone' makes every scene a phone-LiDAR capture (a test subset of them alone).",
    ),
    layout: str | None = typer.Option(
        None,
        "--layout",
        help="With --generator 3: 'open-plan' makes every flat open plan (living room, kitchen and dining one room).",
    ),
    annotate_only: bool = typer.Option(
        False,
        "--annotate-only",
        help="Generate nothing: write annotations/<split>.json for the scenes already on disk, e.g. to train on "
        "the part an interrupted run finished (the same options as that run).",
    ),
    buildings: int | None = typer.Option(
        None,
        "--buildings",
        help="Write a split of N buildings instead of flats: scans/buildings/<id>.ply and gt/buildings/<id>.json "
        "(storeys, rooms per flat; see docs/buildings.md).",
    ),
    storeys: str = typer.Option("2-4", "--storeys", help="With --buildings: storeys per building, N or LOW-HIGH."),
    flats_per_floor: str = typer.Option(
        "2-6", "--flats-per-floor", help="With --buildings: flats on each storey, N or LOW-HIGH."
    ),
    density: float = typer.Option(
        2000.0, "--density", help="With --buildings: scan points per m² of floor (a flat of 70 m²: 140 000)."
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

    --generator 3 is generator 2 plus phone_lidar (a walked phone: 3-5 m range, dense floor and ceiling, patchy
    walls, heavy furniture, drift along the walk, a mesh export's sampling) and open_plan (an L, T, U or stepped
    living room with the kitchen and dining open to it, stubs of wall, counters and islands); --capture phone
    and --layout open-plan make every scene that kind.

    The folder gets scans/<split>/<id>.ply and gt/<split>/<id>.json (metres, the scan's frame) and, unless
    --no-images, the preprocessed <split>/<id>.png and height/<split>/<id>.png, transforms/<split>/<id>.json
    and annotations/<split>.json in pixels, which 'frinet train' reads like Structured3D. Finished scenes are
    skipped, so an interrupted run resumes with the same command.

    --buildings N writes whole buildings instead: 2-4 storeys (--storeys) of flats along a corridor
    (--flats-per-floor) with a stair core, slabs and sometimes a double-height hall, one PLY per building
    and a ground truth per storey and per flat (docs/buildings.md). Examples:

        frinet synth data/synth --count 50 --seed 1 --preview

        frinet synth data/train3k --split-counts 3000,250,250 --points 150000 --workers 2

        frinet synth data/v2 --generator 2 --split-counts 3000,250,250 --points 150000 --only-splits test

        frinet synth data/buildings --buildings 20 --storeys 2-3 --flats-per-floor 6 --density 300
    """
    from frinet_cli.synth.options import SynthOptions, SynthProgress, plan_synth, run_synth

    plan = plan_synth(SynthOptions(
        out_dir=out_dir, count=count, seed=seed, split_counts=split_counts, points=points, units=units.value,
        size=size, workers=workers, no_images=no_images, preview=preview, only_splits=only_splits, scenes=scenes,
        generator=generator, capture=capture, layout=layout, annotate_only=annotate_only, buildings=buildings,
        storeys=storeys,
        flats_per_floor=flats_per_floor, density=density,
    ))  # fmt: skip
    if plan.finished is not None:
        for line in plan.finished:
            info(line)
        return
    with progress() as bar:
        task = bar.add_task("synth", total=None, status="", visible=False)

        def on_scene(report) -> None:
            if not report.skipped:
                steps = ", ".join(f"{k} {v:.2f}s" for k, v in report.timings.items())
                detail(f"scene {report.scene_id:05d} ({report.split}): {report.rooms} rooms, "
                       f"{report.points} points, {steps}")  # fmt: skip
            bar.update(task, advance=1, status=f"{report.split}/{report.scene_id:05d}")

        lines = run_synth(plan, SynthProgress(
            note=info, start=lambda total, done: bar.update(task, total=total, visible=True), scene=on_scene,
        ))  # fmt: skip
    for line in lines:
        info(line)


def register(app: typer.Typer) -> None:
    app.command("synth")(synth)
