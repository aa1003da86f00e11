"""Doors, windows and dimensions in a DXF plan (layers A-DOOR, A-GLAZ, A-ANNO-DIMS).

Doors are a LINE (the leaf) and an ARC (its swing); windows are LINEs; dimensions are ezdxf's own
DIMENSION entities, rendered (each gets its geometry block), so that a CAD viewer shows them without
regenerating. The dimension text is the measurement in the drawing's unit (``$INSUNITS``).
"""

from __future__ import annotations

import numpy as np

from frinet_cli.core import Floorplan
from frinet_cli.writers.annotations import door_symbol, drawn_openings, extent_dimensions, window_lines
from frinet_cli.writers.placement import TextLayout
from frinet_cli.writers.units import from_metres

DOORS, WINDOWS, DIMENSIONS = "A-DOOR", "A-GLAZ", "A-ANNO-DIMS"  # AIA / NCS layer names
_DECIMALS = {"m": 2, "cm": 0, "mm": 0, "ft": 2, "in": 1}
CHAR_WIDTH = 0.7  # of the text height: a character's advance in the drawing's font, as CAD viewers render it
ABOVE = 0.8  # of the dimension text's height: its middle over the dimension line (dimtad 1, dimgap 0.3)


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


def dimension_size(text_height_m: float, units: str):
    """The box (length, height in metres) of a wall dimension's text, for :mod:`frinet_cli.writers.placement`:
    the text over the line or under it (it reads upright whichever side the room is on)."""

    def size(dimension) -> tuple[float, float]:
        digits = len(f"{float(from_metres(dimension.length, units)):.{_DECIMALS[units]}f}")
        return CHAR_WIDTH * text_height_m * (digits + 1), 2 * (ABOVE + 0.5) * text_height_m

    return size


def add_dimensions(doc, msp, plan: Floorplan, units: str, text_height_m: float, layout: TextLayout) -> None:
    """Aligned dimensions per room wall (their texts where ``layout`` puts them, clear of the doors) and
    linear ones for the overall extent, all rendered."""
    doc.layers.add(DIMENSIONS, color=8)
    height = float(from_metres(text_height_m, units))
    override = {
        "dimtxt": height, "dimasz": 0.6 * height, "dimexe": 0.4 * height, "dimexo": 0.3 * height,
        "dimgap": 0.3 * height, "dimdec": _DECIMALS[units], "dimzin": 0, "dimtad": 1, "dimclrd": 8, "dimclre": 8,
        "dimlfac": 1.0,  # ezdxf's EZDXF style shows metres as centimetres; the text is in the drawing's unit
    }  # fmt: skip
    attribs = {"layer": DIMENSIONS}
    for dimension, at, across in layout.dimensions:
        start, end, offset = dimension.start, dimension.end, dimension.offset
        if end[0] < start[0] - 1e-9 or (abs(end[0] - start[0]) <= 1e-9 and end[1] < start[1]):
            start, end, offset = end, start, -offset  # the text runs along p1 -> p2: keep it upright
        made = msp.add_aligned_dim(
            p1=tuple(from_metres(start, units)), p2=tuple(from_metres(end, units)),
            distance=float(from_metres(offset, units)), override=override, dxfattribs=attribs,
        )  # fmt: skip
        if at != 0.5 or across:  # moved off a door's swing: the text's middle put there
            line = dimension.line
            d = (line[1] - line[0]) / max(dimension.length, 1e-12)
            u = (end - start) / max(dimension.length, 1e-12)  # upright text's direction; "up" is its left
            middle = line[0] + at * (line[1] - line[0]) + across * np.array([-d[1], d[0]])
            middle = middle + ABOVE * text_height_m * np.array([-u[1], u[0]])
            made.set_location(tuple(from_metres(middle, units)), leader=False, relative=False)
        made.render()
    for dimension in extent_dimensions(plan):
        # measured along the building's axes (a scan taken at an angle), not the drawing's x and y
        d = dimension.end - dimension.start
        angle = float(np.degrees(np.arctan2(d[1], d[0]))) % 180.0
        base = tuple(from_metres(dimension.line[0], units))
        msp.add_linear_dim(
            base=base, p1=tuple(from_metres(dimension.start, units)), p2=tuple(from_metres(dimension.end, units)),
            angle=angle, override=override, dxfattribs=attribs,
        ).render()  # fmt: skip
