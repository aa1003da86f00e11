"""``frinet preprocess``: scan -> density + wall-height image with its exact metric transform."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.markup import escape

from frinet_cli.commands.common import (
    ScanUnits,
    UpAxis,
    console,
    detail,
    info,
    one_line,
    progress,
    quiet_option,
    storey_option,
    verbose_option,
    warn,
)
from frinet_cli.errors import InputError, UsageError, printable_path

if TYPE_CHECKING:
    from frinet_cli.pointcloud.config import PreprocessConfig


def preprocess(
    scan: Path = typer.Argument(
        ..., help="A scan (.ply .pcd .xyz .xyzn .xyzrgb .pts .las .laz .e57), or a folder of scans."
    ),
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Output .frinet.npz (default: SCAN with .frinet.npz). For a folder: the output folder (required).",
    ),
    preview: Path | None = typer.Option(
        None, "--preview", help="Also write a PNG: density | wall height | model input. For a folder: a folder of PNGs."
    ),
    units: ScanUnits = typer.Option(
        ScanUnits.auto, "--units", help="Units of the scan; 'auto' decides from its size and says so."
    ),
    up: UpAxis = typer.Option(
        UpAxis.z, "--up", help="The scan's up axis: z, y, -z or -y; 'y' maps (x, y, z) to (x, -z, y)."
    ),
    size: int = typer.Option(256, "--size", help="Image size in pixels (size x size)."),
    margin: float = typer.Option(0.1, "--margin", help="Fraction of the scan's extent added on each side."),
    stretch: bool = typer.Option(False, "--stretch", help="Scale x and y separately to fill the image (RoomFormer)."),
    align: bool = typer.Option(
        True, "--align/--no-align", help="Rotate so the main walls are axis-aligned (kept in the transform)."
    ),
    voxel_size: float = typer.Option(0.015, "--voxel-size", help="Voxel size in metres for the density (detail kept)."),
    allow_no_walls: bool = typer.Option(
        False, "--allow-no-walls", help="Write a density-only image when no wall is found, instead of failing."
    ),
    workers: int = typer.Option(1, "--workers", "-j", min=1, help="Folder mode: scans processed in parallel."),
    recursive: bool = typer.Option(
        False, "--recursive", "-r", help="Folder mode: also scans in sub-folders (mirrored)."
    ),
    redo: bool = typer.Option(False, "--redo", help="Folder mode: redo scans whose output is already up to date."),
    storey: str = storey_option(),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Turn a scan into the model's input: a density and a wall-height image, saved in one .frinet.npz.

    The file also holds the exact pixel <-> metre transform and where the image came from. Walls are
    found as in FRI-Net: normals, region growing, RANSAC planes per region. Each pixel of the height
    image is its highest wall point (0 = floor, 1 = ceiling). With -v, the time of every stage is
    printed. A scan of several storeys gives one file per storey (scan.storey-0.frinet.npz, ...; --storey N
    for one of them alone). Examples:

        frinet preprocess scan.ply --preview scan.png

        frinet preprocess scan.e57 --units mm --out scan.frinet.npz

        frinet preprocess scans/ --out preprocessed/ --workers 2
    """
    from frinet_cli.pointcloud.preprocess import PreprocessConfig

    config = PreprocessConfig(
        size=size, margin=margin, stretch=stretch, align=align, units=units.value, up=up.value,
        voxel_size=voxel_size, allow_no_walls=allow_no_walls,
    ).validate()  # fmt: skip
    if scan.is_dir():
        _run_folder(scan, out, preview, config, workers, recursive, redo)
    else:
        _run_one(scan, out, preview, config, storey)


def _run_one(
    scan: Path, out: Path | None, preview: Path | None, config: PreprocessConfig, storey: int | None
) -> None:
    from frinet_cli.pointcloud.io import check_scan
    from frinet_cli.pointcloud.preprocess import preprocess_storeys
    from frinet_cli.pointcloud.preview import checked_preview_path, save_preview
    from frinet_cli.pointcloud.result import checked_output_path, default_output_path, storey_output_path

    check_scan(scan)
    target = checked_output_path(out or default_output_path(scan))  # checked before the work, not after
    if preview is not None:
        checked_preview_path(preview)
    timings: dict[str, float] = {}
    scans = preprocess_storeys(scan, config, storey, timings=timings)
    building = len(scans.results) > 1 or bool(scans.failed) or storey is not None
    for message in scans.warnings:
        warn(f"{scan}: {message}")
    for result in scans.results:
        meta = result.meta
        index = meta["storey"]["index"]
        path = storey_output_path(target, index) if building else target
        if config.units == "auto" and result is scans.results[0]:
            info(f"units: auto -> {meta['units']} ({meta['units_reason']})")
        if not meta["walls_found"]:
            warn(f"{scan}: no walls found: the wall-height channel is empty (density only)")
        result.save(path)
        transform = result.transform
        info(
            f"wrote {path}: {f'storey {index}, ' if building else ''}{transform.width}x{transform.height} px, "
            f"{transform.metres_per_pixel * 100:.1f} cm/px, yaw {meta['yaw_deg']:.1f} deg, "
            f"{len(meta['wall_planes'])} wall planes, floor {meta['floor_z']:.2f} m, ceiling {meta['ceiling_z']:.2f} m"
        )
        if preview is not None:
            shown = preview.with_name(f"{preview.stem}.storey-{index}{preview.suffix}") if building else preview
            save_preview(result, shown)
            info(f"wrote {shown}")
    detail("stage times: " + ", ".join(f"{stage} {seconds:.2f} s" for stage, seconds in timings.items()))
    for index, reason in scans.failed:
        warn(f"{scan}: storey {index} failed: {reason}")
    if scans.failed:
        raise typer.Exit(code=1)


def _run_folder(
    folder: Path,
    out: Path | None,
    preview: Path | None,
    config: PreprocessConfig,
    workers: int,
    recursive: bool,
    redo: bool,
) -> None:
    from frinet_cli.atomic import check_output_folder
    from frinet_cli.checks import readable_folder
    from frinet_cli.pointcloud.batch import find_scans, plan_batch, run_batch
    from frinet_cli.pointcloud.io import SUPPORTED_EXTENSIONS

    scans = find_scans(readable_folder(folder, "input folder"), recursive)
    if not scans and folder.suffix.lower() in SUPPORTED_EXTENSIONS:
        raise InputError("is a folder, not a scan file", folder)
    if out is None:
        raise UsageError("a folder of scans needs --out OUTPUT_FOLDER")
    if not scans:
        where = "in this folder or below" if recursive else "in this folder (-r looks in sub-folders)"
        raise InputError(f"no scan files ({' '.join(SUPPORTED_EXTENSIONS)}) {where}", folder)
    for target in (out, preview):
        if target is not None:
            check_output_folder(target)
    out.mkdir(parents=True, exist_ok=True)
    items = plan_batch(scans, folder, out, preview)
    counts = {"done": 0, "skipped": 0, "failed": 0}
    start = time.perf_counter()
    with progress() as bar:
        task = bar.add_task("preprocess", total=len(items), status="")
        for outcome in run_batch(items, config, workers=workers, redo=redo):
            counts[outcome.status] += 1
            if outcome.status == "failed":
                failed = escape(f"{printable_path(outcome.item.source)}: {one_line(outcome.message)}")
                console.print(f"[red]error:[/red] {failed}", soft_wrap=True)
            else:
                detail(f"{outcome.item.source}: {outcome.status} ({outcome.message}, {outcome.seconds:.2f} s)")
            bar.update(task, advance=1, status=outcome.item.source.name)
    info(
        f"{len(items)} scans: {counts['done']} done, {counts['skipped']} skipped (up to date), "
        f"{counts['failed']} failed, in {time.perf_counter() - start:.1f} s -> {out}"
    )
    if counts["failed"]:
        raise typer.Exit(code=1)


def register(app: typer.Typer) -> None:
    app.command("preprocess")(preprocess)
