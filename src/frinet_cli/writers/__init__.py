"""Floorplan writers (SVG, DXF, GeoJSON, IFC, PDF) and the GeoJSON reader; shared by ``predict`` and ``export``.

Writers know only :mod:`frinet_cli.core` types, whose geometry is in metres; each takes ``units`` and
scales at its edge (:mod:`frinet_cli.writers.units`). ``write_plan`` picks the writer by extension.
"""

from __future__ import annotations

from pathlib import Path

from frinet_cli.core import Floorplan
from frinet_cli.errors import OutputError
from frinet_cli.writers.dxf import write_dxf
from frinet_cli.writers.geojson import read_geojson, write_geojson
from frinet_cli.writers.ifc import write_ifc
from frinet_cli.writers.pdf import write_pdf
from frinet_cli.writers.svg import write_svg
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, OUT_UNITS

WRITERS = {
    ".svg": write_svg, ".dxf": write_dxf, ".geojson": write_geojson, ".json": write_geojson, ".ifc": write_ifc,
    ".pdf": write_pdf,
}  # fmt: skip
FORMATS = {"svg": ".svg", "dxf": ".dxf", "geojson": ".geojson", "ifc": ".ifc", "pdf": ".pdf"}


def write_plan(plan: Floorplan, path: str | Path, **options) -> Path:
    """Write ``plan`` in the format its extension names (.svg, .dxf, .geojson/.json, .ifc, .pdf); ``options`` go to the
    writer (``units`` to every one)."""
    path = Path(path)
    writer = WRITERS.get(path.suffix.lower())
    if writer is None:
        known = ", ".join(sorted(WRITERS))
        raise OutputError(f"unknown output extension '{path.suffix}' (use one of {known})", path)
    return writer(plan, path, **options)


__all__ = [
    "DEFAULT_OUT_UNITS", "FORMATS", "OUT_UNITS", "WRITERS",
    "read_geojson", "write_dxf", "write_geojson", "write_ifc", "write_pdf", "write_plan", "write_svg",
]
