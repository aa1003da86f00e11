"""Each room's source and wall support travel through every writer (issue: fitted floorplans)."""

from __future__ import annotations

import ezdxf
from shapely import box

from frinet_cli.core import Floorplan, Room
from frinet_cli.writers import read_geojson, write_plan


def _plan() -> Floorplan:
    return Floorplan([
        Room(box(0, 0, 4, 3), id=0, label="room 1", source="both", support=0.9712),
        Room(box(4.1, 0, 8, 3), id=1, label="room 2", source="scan", support=1.0),
        Room(box(0, 3.1, 2, 5), id=2, label="room 3"),
    ])  # fmt: skip


def test_geojson_round_trip_keeps_source_and_support(tmp_path):
    path = write_plan(_plan(), tmp_path / "plan.geojson")
    rooms = read_geojson(path).rooms
    assert [(r.source, r.support) for r in rooms] == [("both", 0.9712), ("scan", 1.0), ("network", None)]


def test_dxf_and_svg_carry_the_provenance(tmp_path):
    dxf = write_plan(_plan(), tmp_path / "plan.dxf")
    outlines = ezdxf.readfile(dxf).modelspace().query("LWPOLYLINE[layer=='A-AREA']")
    tags = [[value for _, value in o.get_xdata("FRINET")] for o in outlines]
    assert ["source=both; support=0.9712" in t for t in tags] == [True, False, False]
    assert "source=network; support=none" in tags[2]
    svg = write_plan(_plan(), tmp_path / "plan.svg").read_text(encoding="utf-8")
    assert "source=scan; support=1.0000" in svg and svg.count("source=") == 3
