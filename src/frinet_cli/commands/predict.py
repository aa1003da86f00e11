"""``frinet predict``: a scan (or preprocessed image) -> room polygons in metres -> DXF / SVG / GeoJSON."""

from __future__ import annotations

import contextlib
import glob
from pathlib import Path

import typer
from rich.markup import escape

from frinet_cli.choices import FitMode
from frinet_cli.commands.common import (
    ScanUnits,
    UpAxis,
    console,
    detail,
    info,
    one_line,
    orientation_option,
    out_units_option,
    paper_option,
    progress,
    quiet_option,
    scale_option,
    settings,
    storey_option,
    verbose_option,
    views_option,
    warn,
)
from frinet_cli.errors import InputError, OutputError, UsageError, printable_path

BATCH_FORMATS = ("geojson", "dxf", "svg", "ifc", "pdf")


def predict(
    input: str | None = typer.Argument(
        None,
        help="A point cloud, a .frinet.npz from 'frinet preprocess', a density PNG, or a folder/glob of "
        "them for batch mode. Default: the one .frinet.npz in the current folder.",
    ),
    out: list[Path] = typer.Option(
        [], "--out", "-o", help="Output plan, format by extension: .geojson .dxf .svg .ifc .pdf (repeatable)."
    ),
    out_units: str = out_units_option(),
    preview: Path | None = typer.Option(None, "--preview", help="Also write a PNG of the input with the rooms drawn."),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="Batch mode: folder for the outputs (created)."),
    formats: str = typer.Option("geojson", "--formats", help="Batch mode: comma-separated formats to write per input."),
    checkpoint: Path | None = typer.Option(
        None, "--checkpoint", "-c", help="Model checkpoint. Default: the bundled model."
    ),
    device: str = typer.Option("auto", "--device", help="auto, cpu or cuda."),
    metres_per_pixel: float | None = typer.Option(None, "--metres-per-pixel", help="Pixel size of a PNG input."),
    height_image: Path | None = typer.Option(
        None, "--height-image", help="Wall-height PNG that goes with a density PNG."
    ),
    units: ScanUnits = typer.Option(ScanUnits.auto, "--units", help="Units of the input scan; 'auto' decides."),
    up: UpAxis = typer.Option(UpAxis.z, "--up", help="The scan's up axis: z, y, -z or -y."),
    align: bool = typer.Option(
        True, "--align/--no-align", help="Axis-align the main walls before the model sees the scan."
    ),
    workers: int = typer.Option(1, "--workers", min=1, help="Batch mode: parallel processes."),
    fit: FitMode = typer.Option(
        FitMode.evidence, "--fit",
        help="evidence: fit the rooms to the scan's wall faces (the default); none: FRI-Net's own output, "
        "unchanged; cells: the rooms the scan's walls alone enclose (no network).",
    ),
    views: int = views_option(),
    storey: str = storey_option(),
    openings: bool = typer.Option(
        True, "--openings/--no-openings", help="Doors and windows measured in the scan, in every output plan."
    ),
    open_plan: bool = typer.Option(
        False, "--open-plan",
        help="Merge two fitted rooms where no wall at least 1.5 m tall, hidden wall or door runs along half "
        "their boundary (open kitchens and living rooms); off by default: on sparse scans it merges real rooms.",
    ),
    dimensions: bool = typer.Option(
        True, "--dimensions/--no-dimensions",
        help="Wall lengths and the overall extent (SVG, DXF, PDF), a scale bar (SVG, preview) and a north arrow.",
    ),
    scale: int | None = scale_option(),
    paper: str | None = paper_option(),
    orientation: str | None = orientation_option(),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:  # typer reads every option from this signature: its length is the options'
    """Predict a floorplan from a scan: rooms as polygons in the scan's own frame.

    Plans are in metres unless --out-units names another unit (the scan's own, say, so that a CAD
    program overlays plan and scan without scaling); --units is the unit of the input scan. A scan of
    several storeys gives every storey's plan (--storey N for one). With -v, the time of every stage and
    the plan's check against the scan are printed. Examples:

        frinet predict scan.ply -o plan.dxf -o plan.geojson -o plan.ifc -o plan.pdf --preview plan.png

        frinet predict scan_mm.ply --units mm --out-units mm --out plan.dxf

        frinet preprocess scan.ply && frinet predict --out plan.dxf

        frinet predict "scans/*.ply" --out-dir plans --formats geojson,dxf
    """
    options = _options(
        checkpoint, device, metres_per_pixel, height_image, units, up, align, fit, views, storey,
        (openings, open_plan), dimensions, out_units, (scale, paper, orientation),
    )  # fmt: skip
    _run(input, out, preview, out_dir, formats, workers, options)


def _options(checkpoint, device, metres_per_pixel, height_image, units, up, align, fit, views, storey, plan_parts,
             dimensions, out_units, sheet):  # fmt: skip
    """The command line's choices as :class:`PredictOptions`, checked before any input is read."""
    from frinet_cli.checks import torch_archive
    from frinet_cli.fitting.config import FitConfig
    from frinet_cli.inference.pipeline import PredictOptions, SheetOptions
    from frinet_cli.inference.plan_config import PlanConfig
    from frinet_cli.pointcloud.config import PreprocessConfig
    from frinet_cli.writers.units import check_out_units

    openings, open_plan = plan_parts  # (one parameter: the doors' and the open-plan rule's choice of plan)

    check_out_units(out_units)
    if checkpoint is not None:
        torch_archive(checkpoint)  # before any input is read, so a wrong file fails in a second
    return PredictOptions(
        checkpoint=checkpoint,
        device=device,
        metres_per_pixel=metres_per_pixel,
        height_image=height_image,
        preprocess=PreprocessConfig(units=units.value, up=up.value, align=align),
        dimensions=dimensions,
        out_units=out_units,
        plan=PlanConfig(fit=fit, views=views, openings=openings, fit_config=FitConfig(open_plan=open_plan)),
        storey=storey,
        sheet=SheetOptions(*sheet),
    )


def _run(input, out, preview, out_dir, formats, workers, options) -> None:
    """One input, or a folder or glob of them (batch mode)."""
    from frinet_cli.inference.inputs import check_input

    batch = _batch_inputs(input)
    if batch is not None:
        if out or preview:
            raise UsageError("batch mode writes to --out-dir; --out and --preview are for a single input")
        if out_dir is None:
            raise UsageError("batch mode needs --out-dir")
        _run_batch(batch, out_dir, formats, options, workers)
        return
    source = _single_input(input)
    check_input(source, options.metres_per_pixel, options.height_image)
    if not out and preview is None:
        out = [source.with_name(_stem(source) + ".geojson")]
        info(f"no --out given: writing {out[0]}")
    _run_single(source, out, preview, options)


def _stem(path: Path) -> str:
    name = path.name
    return name[: -len(".frinet.npz")] if name.endswith(".frinet.npz") else path.stem


def _single_input(input: str | None) -> Path:
    if input is not None:
        return Path(input)
    found = sorted(Path(".").glob("*.frinet.npz"))
    if not found:
        raise UsageError("no input given and no .frinet.npz in the current folder (run 'frinet preprocess SCAN' first)")
    if len(found) > 1:
        names = ", ".join(p.name for p in found[:5])
        raise UsageError(f"no input given and {len(found)} .frinet.npz files here ({names}); name one")
    info(f"using {found[0]}")
    return found[0]


def _batch_inputs(input: str | None) -> list[Path] | None:
    """The files of a folder or glob input, or None for a single file."""
    from frinet_cli.checks import readable_folder

    if input is None:
        return None
    path = Path(input)
    if path.is_dir():
        files = sorted(p for p in readable_folder(path, "input folder").iterdir() if _is_predictable(p))
        if not files:
            raise InputError("no scans, .frinet.npz or .png files in this folder", path)
    elif any(ch in input for ch in "*?[") and not path.exists():
        files = sorted(Path(p) for p in glob.glob(input) if _is_predictable(Path(p)))
        if not files:
            raise InputError("no scans, .frinet.npz or .png files match this pattern", input)
    else:
        return None
    return files


def _is_predictable(path: Path) -> bool:
    from frinet_cli.pointcloud.io import SUPPORTED_EXTENSIONS

    suffix = path.suffix.lower()
    return path.is_file() and (path.name.endswith(".frinet.npz") or suffix in SUPPORTED_EXTENSIONS + (".png",))


def _check_outputs(paths: list[Path]) -> None:
    from frinet_cli.atomic import check_writable
    from frinet_cli.writers import WRITERS

    for path in paths:
        if path.suffix.lower() not in WRITERS:
            known = ", ".join(sorted(WRITERS))
            hint = " (a PNG preview is --preview)" if path.suffix.lower() == ".png" else ""
            raise OutputError(f"unknown output extension '{path.suffix}' (use {known}){hint}", path)
        check_writable(path)


def _run_single(source: Path, outputs: list[Path], preview: Path | None, options) -> None:
    from frinet_cli.core.coverage import describe_check
    from frinet_cli.inference.pipeline import predict_file
    from frinet_cli.writers.units import UNIT_NAMES

    _check_outputs(outputs)
    if preview is not None:
        from frinet_cli.atomic import check_writable

        check_writable(preview)
    spinner = console.status(f"predicting {source.name}", spinner="dots")
    with spinner if not settings.quiet else contextlib.nullcontext():
        result = predict_file(source, outputs, preview, options)
    for stage, seconds in result.timings.items():
        detail(f"{stage:>12}: {seconds * 1000:8.1f} ms")
    for prediction in result.predictions:  # the check without ground truth (core.coverage)
        check = prediction.floorplan.provenance.get("check")
        if check is not None:
            storey = f" {prediction.floorplan.storey}" if len(result.predictions) > 1 else ""
            detail(f"{'check' + storey:>12}: {describe_check(check)}")
    for message in result.warnings:
        warn(f"{source}: {message}")
    for path in result.written:
        info(f"wrote {path}")
    units = UNIT_NAMES[options.out_units]
    if len(result.predictions) == 1 and not result.failed:
        plan = result.prediction.floorplan
        if not plan.rooms:
            warn(f"{source}: no room found")
        info(f"{len(plan.rooms)} rooms, {plan.total_area_m2:.1f} m² (plans in {units}, the scan's own frame)")
        return
    _storey_table(result)
    info(f"plans in {units}, the scan's own frame; elevations in metres of the scan's z")
    for index, reason in result.failed:
        warn(f"{source}: storey {index} failed: {reason}")
    if result.failed:
        raise typer.Exit(1)


def _storey_table(result) -> None:
    """One row per storey: its floor and ceiling, its rooms and their area."""
    from rich.table import Table

    table = Table(title="storeys", title_justify="left")
    for name in ("storey", "floor z", "ceiling z", "rooms", "area m²"):
        table.add_column(name, justify="right")
    for prediction in result.predictions:
        plan = prediction.floorplan
        levels = plan.levels
        floor, ceiling = (f"{levels.floor_z:.2f}", f"{levels.ceiling_z:.2f}") if levels else ("-", "-")
        table.add_row(str(plan.storey), floor, ceiling, str(len(plan.rooms)), f"{plan.total_area_m2:.1f}")
    for index, _ in result.failed:
        table.add_row(str(index), "-", "-", "failed", "-")
    if not settings.quiet:
        console.print(table)


def _run_batch(files: list[Path], out_dir: Path, formats: str, options, workers: int) -> None:
    from frinet_cli.atomic import check_output_folder
    from frinet_cli.inference.pipeline import predict_batch

    suffixes = []
    for name in (f.strip().lower() for f in formats.split(",") if f.strip()):
        if name not in BATCH_FORMATS:
            raise UsageError(f"--formats: unknown format {name!r} (use {', '.join(BATCH_FORMATS)})")
        suffixes.append("." + name)
    check_output_folder(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = [(f, [out_dir / (_stem(f) + s) for s in suffixes]) for f in files]
    failures: list[tuple[Path, str]] = []
    with progress() as bar:
        task = bar.add_task("predict", total=len(jobs), status="")
        for source, error in predict_batch(jobs, options, workers):
            if error:
                failures.append((source, error))
            bar.update(task, advance=1, status=source.name)
    info(f"{len(jobs) - len(failures)} of {len(jobs)} plans written to {out_dir}")
    for source, error in failures:
        reason = escape(one_line(error))
        console.print(f"[red]failed:[/red] {escape(printable_path(source))}: {reason}", soft_wrap=True)
    if failures:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    app.command("predict")(predict)

