"""Doors, windows and dimensions in a DXF plan (layers A-DOOR, A-GLAZ, A-ANNO-DIMS).

Doors are a LINE (the leaf) and an ARC (its swing); windows are LINEs; dimensions are ezdxf's own
DIMENSION entities, rendered (each gets its geometry block), so that a CAD viewer shows them without
regenerating. The dimension text is the measurement in the drawing's unit (``$INSUNITS``).
"""

from __future__ import annotations

from frinet_cli.core import Floorplan
from frinet_cli.writers.annotations import (
    door_symbol,
    drawn_openings,
    extent_dimensions,
    room_dimensions,
    window_lines,
)
from frinet_cli.writers.units import from_metres

DOORS, WINDOWS, DIMENSIONS = "A-DOOR", "A-GLAZ", "A-ANNO-DIMS"  # AIA / NCS layer names
_DECIMALS = {"m": 2, "cm": 0, "mm": 0, "ft": 2, "in": 1}


def add_openings(doc, msp, plan: Floorplan, units: str) -> None:
    doc.layers.add(DOORS, color=1)
    doc.layers.add(WINDOWS, color=5)

    def xy(point):
        return tuple(float(v) for v in from_metres(point, units))

    for opening in drawn_openings(plan):
        if opening.kind == "door":
            symbol = door_symbol(opening)
            msp.add_line(*(xy(p) for p in symbol.leaf), dxfattribs={"layer": DOORS})
            msp.add_arc(
                xy(symbol.hinge), float(from_metres(symbol.radius, units)), symbol.start_angle_deg,
                symbol.end_angle_deg, dxfattribs={"layer": DOORS},
            )  # fmt: skip
        else:
            for segment in window_lines(opening):
                msp.add_line(*(xy(p) for p in segment), dxfattribs={"layer": WINDOWS})


def add_dimensions(doc, msp, plan: Floorplan, units: str, text_height_m: float) -> None:
    """Aligned dimensions per room wall and linear ones for the overall extent, all rendered."""
    doc.layers.add(DIMENSIONS, color=8)
    height = float(from_metres(text_height_m, units))
    override = {
        "dimtxt": height, "dimasz": 0.6 * height, "dimexe": 0.4 * height, "dimexo": 0.3 * height,
        "dimgap": 0.3 * height, "dimdec": _DECIMALS[units], "dimtad": 1, "dimclrd": 8, "dimclre": 8,
        "dimlfac": 1.0,  # ezdxf's EZDXF style shows metres as centimetres; the text is in the drawing's unit
    }  # fmt: skip
    attribs = {"layer": DIMENSIONS}
    for dimension in room_dimensions(plan):
        start, end, offset = dimension.start, dimension.end, dimension.offset
        if end[0] < start[0] - 1e-9 or (abs(end[0] - start[0]) <= 1e-9 and end[1] < start[1]):
            start, end, offset = end, start, -offset  # the text runs along p1 -> p2: keep it upright
        msp.add_aligned_dim(
            p1=tuple(from_metres(start, units)), p2=tuple(from_metres(end, units)),
            distance=float(from_metres(offset, units)), override=override, dxfattribs=attribs,
        ).render()  # fmt: skip
    for dimension, angle in zip(extent_dimensions(plan), (0.0, 90.0)):
        base = tuple(from_metres(dimension.line[0], units))
        msp.add_linear_dim(
            base=base, p1=tuple(from_metres(dimension.start, units)), p2=tuple(from_metres(dimension.end, units)),
            angle=angle, override=override, dxfattribs=attribs,
        ).render()  # fmt: skip
