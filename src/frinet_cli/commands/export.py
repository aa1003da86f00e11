"""``frinet export``: convert a saved plan (GeoJSON) to SVG, DXF, GeoJSON, IFC or PDF, in the units asked for."""

from __future__ import annotations

import warnings
from dataclasses import replace
from enum import Enum
from pathlib import Path

import typer

from frinet_cli.commands.common import (
    info,
    orientation_option,
    out_units_option,
    paper_option,
    quiet_option,
    scale_option,
    storey_option,
    verbose_option,
    warn,
)


class ExportFormat(str, Enum):
    svg = "svg"
    dxf = "dxf"
    geojson = "geojson"
    ifc = "ifc"
    pdf = "pdf"


def export(
    plan: Path = typer.Argument(
        ..., help="A plan as GeoJSON (as written by 'frinet predict'; any GeoJSON of polygons works)."
    ),
    format: ExportFormat = typer.Option(..., "--format", "-f", help="Output format."),
    out: Path | None = typer.Option(
        None, "--out", "-o", help="Output file. Default: PLAN with the format's extension."
    ),
    out_units: str = out_units_option(),
    hatch: bool = typer.Option(False, help="DXF only: add a solid fill per room on layer ROOM_FILL."),
    openings: bool = typer.Option(True, "--openings/--no-openings", help="Keep the plan's doors and windows."),
    dimensions: bool = typer.Option(
        True, "--dimensions/--no-dimensions", help="SVG and DXF: wall lengths, extent, scale bar, north arrow."
    ),
    scale: int | None = scale_option(),
    paper: str | None = paper_option(),
    orientation: str | None = orientation_option(),
    storey: str = storey_option(),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Convert a saved plan to SVG, DXF, GeoJSON, IFC or PDF, in metres or the unit --out-units names (IFC is
    always in metres, the unit it names). A PDF is a drawing at a true scale (1:50, 1:100 or 1:200 on A4 or
    A3, chosen to fit unless --scale, --paper, --orientation say), with a title block.

    The plan's own units (its frinet.units member; metres without one) are read back, so a plan saved in
    millimetres exports to metres, feet or millimetres alike. Invalid polygons (a self-crossing
    'bow-tie') are repaired with a warning and their largest part is kept; holes are dropped. Examples:

        frinet export plan.geojson --format dxf --out plan.dxf

        frinet export plan.geojson -f dxf --out-units mm

        frinet export plan.geojson -f svg

        frinet export plan.geojson --format ifc --out plan.ifc

        frinet export plan.geojson --format pdf --scale 100 --paper A3

        frinet export building.geojson --format svg --storey 1
    """
    from frinet_cli.atomic import check_writable
    from frinet_cli.checks import readable_file
    from frinet_cli.writers import FORMATS
    from frinet_cli.writers.ifc import PlanWarning
    from frinet_cli.writers.storeys import read_storeys, write_storeys
    from frinet_cli.writers.units import check_out_units

    check_out_units(out_units)
    readable_file(plan, "plan")
    target = check_writable(out or plan.with_suffix(FORMATS[format.value]))
    suffix = target.suffix.lower()
    if suffix != FORMATS[format.value] and not (format.value == "geojson" and suffix == ".json"):
        warn(f"{target}: extension does not match --format {format.value}; writing {format.value} anyway")
    problems: list[str] = []
    storeys = _storeys(read_storeys(plan, problems), storey, plan)
    for message in dict.fromkeys(problems):
        warn(f"{plan}: {message}")
    if not openings:
        for floorplan in storeys:
            floorplan.openings = []
            floorplan.walls = [replace(wall, openings=()) for wall in floorplan.walls]
    options = _writer_options(format, hatch, dimensions, scale, paper, orientation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlanWarning)
        written = write_storeys(storeys, target, units=out_units, **options)
    for caught_warning in caught:
        warn(f"{target}: {caught_warning.message}")
    _summary(storeys, written, out_units, format)


def _writer_options(format: ExportFormat, hatch, dimensions, scale, paper, orientation) -> dict:
    from frinet_cli.errors import UsageError

    options = {"hatch": hatch} if format is ExportFormat.dxf else {}
    if format in (ExportFormat.dxf, ExportFormat.svg, ExportFormat.pdf):
        options["dimensions"] = dimensions
    if format is ExportFormat.pdf:
        options |= {"scale": scale, "paper": paper, "orientation": orientation}
    elif (scale, paper, orientation) != (None, None, None):
        raise UsageError("--scale, --paper and --orientation apply to --format pdf only")
    return options


def _summary(storeys: list, written: list, out_units: str, format: ExportFormat) -> None:
    """What was written; for the deliverables, what the scan did not measure."""
    from frinet_cli.core.walls import wall_notes
    from frinet_cli.writers.units import UNIT_NAMES

    rooms = sum(len(p.rooms) for p in storeys)
    walls = [wall for p in storeys for wall in p.walls]
    summary = f"{rooms} rooms, {sum(p.total_area_m2 for p in storeys):.1f} m², {len(walls)} walls"
    if len(storeys) > 1:
        summary = f"{len(storeys)} storeys, {summary}"
    measured = sum(wall.thickness_measured for wall in walls)
    info(f"wrote {', '.join(map(str, written))} ({summary}, {measured} measured, {UNIT_NAMES[out_units]})")
    if format in (ExportFormat.ifc, ExportFormat.pdf):
        for floorplan in storeys:
            for note in wall_notes(floorplan):
                info(note)


def _storeys(plans: list, storey: int | None, path: Path) -> list:
    """The storeys ``--storey`` picks of a saved plan's (all of them for None)."""
    from frinet_cli.errors import UsageError

    if storey is None:
        return plans
    picked = [p for p in plans if (p.storey if p.storey is not None else 0) == storey]
    if not picked:
        have = ", ".join(str(p.storey if p.storey is not None else 0) for p in plans)
        raise UsageError(f"{path}: --storey {storey}: the plan has storeys {have}")
    return picked


def register(app: typer.Typer) -> None:
    app.command("export")(export)
