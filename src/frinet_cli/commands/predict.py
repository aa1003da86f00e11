"""``frinet predict``: a scan (or preprocessed image) -> room polygons in metres -> DXF / SVG / GeoJSON."""

from __future__ import annotations

import contextlib
import glob
from pathlib import Path

import typer

from frinet_cli.commands.common import console, detail, info, progress, settings, warn
from frinet_cli.errors import OutputError, UsageError

SCAN_SUFFIXES = (".ply", ".pcd", ".xyz", ".xyzn", ".xyzrgb", ".pts", ".las", ".laz", ".e57")


def predict(
    input: str | None = typer.Argument(
        None,
        help="A point cloud, a .frinet.npz from 'frinet preprocess', a density PNG, or a folder/glob of "
        "them for batch mode. Default: the one .frinet.npz in the current folder.",
    ),
    out: list[Path] = typer.Option(
        [], "--out", "-o", help="Output plan; the extension picks the format (.dxf, .svg, .geojson). Repeatable."
    ),
    preview: Path | None = typer.Option(None, "--preview", help="Also write a PNG of the input with the rooms drawn."),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="Batch mode: folder for the outputs (created)."),
    formats: str = typer.Option("geojson", "--formats", help="Batch mode: comma-separated formats to write per input."),
    checkpoint: Path | None = typer.Option(None, "--checkpoint", "-c", help="Model checkpoint. Default: the bundled model."),
    device: str = typer.Option("auto", "--device", help="auto, cpu or cuda."),
    metres_per_pixel: float | None = typer.Option(None, "--metres-per-pixel", help="Pixel size of a PNG input."),
    height_image: Path | None = typer.Option(None, "--height-image", help="Wall-height PNG that goes with a density PNG."),
    units: str = typer.Option("auto", "--units", help="Scan units: m, cm, mm or auto."),
    up: str = typer.Option("z", "--up", help="Scan up axis: z or y."),
    align: bool = typer.Option(True, "--align/--no-align", help="Axis-align the main walls before the model sees the scan."),
    workers: int = typer.Option(1, "--workers", min=1, help="Batch mode: parallel processes."),
) -> None:
    """Predict a floorplan from a scan: rooms as polygons in metres, in the scan's own frame.

    Examples: 'frinet predict scan.ply --out plan.dxf --out plan.geojson --preview plan.png';
    'frinet preprocess scan.ply && frinet predict --out plan.dxf';
    'frinet predict "scans/*.ply" --out-dir plans --formats geojson,dxf'.
    """
    from frinet_cli.inference.pipeline import PredictOptions

    options = PredictOptions(
        checkpoint=checkpoint,
        device=device,
        metres_per_pixel=metres_per_pixel,
        height_image=height_image,
        units=units,
        up=up,
        align=align,
    )
    batch = _batch_inputs(input)
    if batch is not None:
        if out or preview:
            raise UsageError("batch mode writes to --out-dir; --out and --preview are for a single input")
        if out_dir is None:
            raise UsageError("batch mode needs --out-dir")
        _run_batch(batch, out_dir, formats, options, workers)
        return
    source = _single_input(input)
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
    if input is None:
        return None
    path = Path(input)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if _is_predictable(p))
    elif any(ch in input for ch in "*?["):
        files = sorted(Path(p) for p in glob.glob(input) if _is_predictable(Path(p)))
    else:
        return None
    if not files:
        raise UsageError(f"{input}: no scans, .frinet.npz or .png files found")
    return files


def _is_predictable(path: Path) -> bool:
    return path.is_file() and (path.name.endswith(".frinet.npz") or path.suffix.lower() in SCAN_SUFFIXES + (".png",))


def _check_outputs(paths: list[Path]) -> None:
    from frinet_cli.atomic import check_writable
    from frinet_cli.writers import WRITERS

    for path in paths:
        if path.suffix.lower() not in WRITERS:
            raise OutputError(f"unknown output extension '{path.suffix}' (use .dxf, .svg or .geojson)", path)
        check_writable(path)


def _run_single(source: Path, outputs: list[Path], preview: Path | None, options) -> None:
    from frinet_cli.inference.pipeline import predict_file

    _check_outputs(outputs)
    if preview is not None:
        from frinet_cli.atomic import check_writable

        check_writable(preview)
    with console.status(f"predicting {source.name}", spinner="dots") if not settings.quiet else contextlib.nullcontext():
        result = predict_file(source, outputs, preview, options)
    plan = result.prediction.floorplan
    for stage, seconds in result.timings.items():
        detail(f"{stage:>12}: {seconds * 1000:8.1f} ms")
    if not plan.rooms:
        warn(f"{source}: no room found")
    for path in result.written:
        info(f"wrote {path}")
    info(f"{len(plan.rooms)} rooms, {plan.total_area_m2:.1f} m² (metres, the scan's own frame)")


def _run_batch(files: list[Path], out_dir: Path, formats: str, options, workers: int) -> None:
    from frinet_cli.inference.pipeline import predict_batch

    suffixes = []
    for name in (f.strip().lower() for f in formats.split(",") if f.strip()):
        if name not in ("geojson", "dxf", "svg"):
            raise UsageError(f"--formats: unknown format {name!r} (use geojson, dxf, svg)")
        suffixes.append("." + name)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError("output path exists and is not a folder", out_dir)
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
        console.print(f"[red]failed:[/red] {source}: {error}")
    if failures:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    app.command("predict")(predict)

