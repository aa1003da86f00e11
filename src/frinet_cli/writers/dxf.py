"""DXF plans (ezdxf, R2013) on the layers of the AIA CAD Layer Guidelines / US National CAD Standard
(discipline A, major group, minor group), which CAD users and their layer filters know:

* ``A-WALL``: each wall solid's outline (closed LWPOLYLINEs, a hole where it rings a room) and
  ``A-WALL-PATT`` its solid hatch (the cut walls' poché, hideable on its own);
* ``A-AREA``: one closed LWPOLYLINE per room, its area boundary; ``A-AREA-PATT`` the optional room fill;
* ``A-DOOR`` and ``A-GLAZ``: doors (leaf and swing) and windows (glazing); ``A-ANNO-DIMS`` the dimensions;
  ``A-ANNO-TEXT`` the room labels (name, area, height).

Coordinates are in the chosen output unit and ``$INSUNITS`` names it, so a CAD program places the plan
over a scan in the same unit without scaling. Labels give areas in m² whatever the unit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.errors import OutputError
from frinet_cli.writers.annotations import polygon_rings, wall_solids
from frinet_cli.writers.dxf_annotations import CHAR_WIDTH, add_dimensions, add_openings, dimension_size
from frinet_cli.writers.placement import layout_texts
from frinet_cli.writers.provenance import room_provenance
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, DXF_INSUNITS, check_out_units, from_metres

ROOMS, LABELS, FILL = "A-AREA", "A-ANNO-TEXT", "A-AREA-PATT"
WALLS, WALL_FILL = "A-WALL", "A-WALL-PATT"
APPID = "FRINET"


def write_dxf(
    plan: Floorplan,
    path: str | Path,
    hatch: bool = False,
    units: str = DEFAULT_OUT_UNITS,
    text_height_m: float = 0.2,
    dimensions: bool = False,
) -> Path:
    """Write ``plan`` as DXF in ``units`` (m, cm, mm, ft, in). ``hatch`` adds a solid fill per room on its own
    layer; the walls go on A-WALL (outlines) and A-WALL-PATT (solid hatch), the openings on A-DOOR and
    A-GLAZ; ``dimensions`` adds wall lengths and the overall extent on A-ANNO-DIMS."""
    doc = _new_document(units)
    add_plan(doc, plan, hatch, units, text_height_m, dimensions)
    return _save(doc, path)


def write_dxf_storeys(
    plans: list[Floorplan],
    path: str | Path,
    hatch: bool = False,
    units: str = DEFAULT_OUT_UNITS,
    text_height_m: float = 0.2,
    dimensions: bool = False,
) -> Path:
    """A building's storeys in one DXF, each on its own group of layers: ``S0-A-WALL``, ``S1-A-WALL``, ...
    (the storey's index before the AIA / NCS name), so that a CAD user shows one storey by its layers."""
    doc = _new_document(units)
    for index, plan in enumerate(plans):
        before = {layer.dxf.name for layer in doc.layers}
        add_plan(doc, plan, hatch, units, text_height_m, dimensions)
        storey = plan.storey if plan.storey is not None else index
        for layer in [layer for layer in doc.layers if layer.dxf.name not in before]:
            layer.rename(f"S{storey}-{layer.dxf.name}")  # the storey's entities move with their layer
    return _save(doc, path)


def _new_document(units: str):
    import ezdxf  # here: ezdxf's import takes a third of a second that no other output needs

    # ezdxf.new sets $MEASUREMENT from the unit too: metric, or imperial for ft and in.
    doc = ezdxf.new(dxfversion="R2013", setup=True, units=DXF_INSUNITS[check_out_units(units)])
    doc.appids.add(APPID)  # room id, label and score travel with each outline as extended data
    return doc


def add_plan(doc, plan: Floorplan, hatch: bool, units: str, text_height_m: float, dimensions: bool) -> None:
    """The plan's walls, rooms, labels, openings and dimensions into ``doc``'s model space."""
    from ezdxf.enums import TextEntityAlignment

    middle = TextEntityAlignment.MIDDLE_CENTER
    doc.layers.add(ROOMS, color=9)  # light: the area boundary, under the walls' solid
    doc.layers.add(LABELS, color=7)
    if hatch:
        doc.layers.add(FILL, color=254)
    msp = doc.modelspace()
    _add_walls(doc, msp, plan, units)
    dimensioned = dimensions and bool(plan.rooms)
    dimension_text = dimension_size(0.6 * text_height_m, units) if dimensioned else None
    layout = layout_texts(plan, _label_size(text_height_m), dimension_text)  # texts clear of the doors' swings
    for room, at in zip(plan.rooms, layout.labels):
        points = [tuple(p) for p in from_metres(room.coords, units)]
        if hatch:
            fill = msp.add_hatch(color=254, dxfattribs={"layer": FILL})
            fill.paths.add_polyline_path(points, is_closed=True)
        outline = msp.add_lwpolyline(points, format="xy", close=True, dxfattribs={"layer": ROOMS})
        outline.set_xdata(APPID, [(1000, f"id={room.id}"), (1000, f"label={room.label}"), (1040, room.score),
                                  (1000, room_provenance(room))])
        for text, size, below in _label_lines(room, text_height_m):  # name, area, height: one under the other
            msp.add_text(
                text, height=float(from_metres(size, units)), dxfattribs={"layer": LABELS}
            ).set_placement(tuple(from_metres(np.asarray(at) - (0.0, below), units)), align=middle)
    if plan.openings:
        add_openings(doc, msp, plan, units)
    if dimensioned:
        add_dimensions(doc, msp, plan, units, 0.6 * text_height_m, layout)


def _label_lines(room, text_height_m: float) -> list[tuple[str, float, float]]:
    """A room label's lines: (text, its height, how far under the anchor its middle lies), in metres. The
    name at the full height, its area and height under it at 0.7 of it, as on the PDF sheet."""
    small = 0.7 * text_height_m
    lines = [(room.label, text_height_m, 0.0), (f"{room.area_m2:.2f} m²", small, 1.15 * text_height_m)]
    if room.height_m is not None:
        lines.append((height_label(room), small, 1.15 * text_height_m + 1.3 * small))
    return lines


def _label_size(text_height_m: float):
    """A room label's box (metres) and its centre from the anchor (:mod:`frinet_cli.writers.placement`)."""

    def size(room):
        lines = _label_lines(room, text_height_m)
        width = max(CHAR_WIDTH * height * len(text) for text, height, _ in lines)
        top, bottom = 0.6 * text_height_m, -(lines[-1][2] + 0.6 * lines[-1][1])
        return (width, top - bottom), (0.0, (top + bottom) / 2)

    return size


def _save(doc, path: str | Path) -> Path:
    from ezdxf import bbox, zoom

    msp = doc.modelspace()
    # ezdxf copies the layout's stored extents into the header on save, so set them there; the
    # zoom makes CAD programs open on the plan instead of the origin.
    zoom.extents(msp)
    extents = bbox.extents(msp)
    if extents.has_data:
        # Both places: ezdxf skips the copy when a corner is the origin (a zero vector is falsy).
        msp.dxf.extmin, msp.dxf.extmax = extents.extmin, extents.extmax
        doc.header["$EXTMIN"], doc.header["$EXTMAX"] = extents.extmin, extents.extmax
    auditor = doc.audit()
    if auditor.has_errors:
        raise OutputError(f"DXF audit failed: {auditor.errors[0].message}", path)
    with atomic_path(path) as tmp:
        doc.saveas(tmp)
    return Path(path)


def height_label(room) -> str:
    """``h 2.60 m``, with ``(default)`` where the scan did not measure it."""
    return f"h {room.height_m:.2f} m" + ("" if room.height_measured else " (default)")


def _add_walls(doc, msp, plan: Floorplan, units: str) -> None:
    """Each wall solid as its outline rings on A-WALL and one solid hatch of them on A-WALL-PATT."""
    solids = wall_solids(plan)
    if not solids:
        return
    doc.layers.add(WALLS, color=7, lineweight=50)
    doc.layers.add(WALL_FILL, color=8)
    for solid in solids:
        rings = [[tuple(p) for p in from_metres(ring, units)] for ring in polygon_rings(solid)]
        fill = msp.add_hatch(color=256, dxfattribs={"layer": WALL_FILL})  # colour by layer
        for k, ring in enumerate(rings):
            fill.paths.add_polyline_path(ring, is_closed=True, flags=1 if k == 0 else 16)  # external, outermost
            msp.add_lwpolyline(ring, format="xy", close=True, dxfattribs={"layer": WALLS})
