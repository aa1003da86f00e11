"""DXF plans (ezdxf, R2013, ``$INSUNITS`` = metres): one closed LWPOLYLINE per room, labels, optional fill."""

from __future__ import annotations

from pathlib import Path

import ezdxf
from ezdxf import bbox, units, zoom
from ezdxf.enums import TextEntityAlignment

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.errors import OutputError

ROOMS, LABELS, FILL = "ROOMS", "ROOM_LABELS", "ROOM_FILL"
APPID = "FRINET"


def write_dxf(plan: Floorplan, path: str | Path, hatch: bool = False, text_height: float = 0.2) -> Path:
    """Write ``plan`` as DXF in metres. ``hatch`` adds a solid fill per room on its own layer."""
    doc = ezdxf.new(dxfversion="R2013", setup=True, units=units.M)
    doc.header["$MEASUREMENT"] = 1
    doc.layers.add(ROOMS, color=3)
    doc.layers.add(LABELS, color=7)
    if hatch:
        doc.layers.add(FILL, color=254)
    doc.appids.add(APPID)  # room id, label and score travel with each outline as extended data
    msp = doc.modelspace()
    for room in plan.rooms:
        points = [tuple(p) for p in room.coords]
        if hatch:
            fill = msp.add_hatch(color=254, dxfattribs={"layer": FILL})
            fill.paths.add_polyline_path(points, is_closed=True)
        outline = msp.add_lwpolyline(points, format="xy", close=True, dxfattribs={"layer": ROOMS})
        outline.set_xdata(APPID, [(1000, f"id={room.id}"), (1000, f"label={room.label}"), (1040, room.score)])
        anchor = room.polygon.representative_point()
        msp.add_text(
            f"{room.label} {room.area_m2:.1f} m²",
            height=text_height,
            dxfattribs={"layer": LABELS},
        ).set_placement((anchor.x, anchor.y), align=TextEntityAlignment.MIDDLE_CENTER)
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

