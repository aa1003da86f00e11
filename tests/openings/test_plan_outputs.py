"""Doors, windows and dimensions in the written plans: GeoJSON round trip, DXF layers and rendered
dimensions that ezdxf.recover reads without error, SVG symbols, the export flags, the evidence file."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest
from ezdxf import recover
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.core import Floorplan, Room
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.openings import Opening
from frinet_cli.writers import write_dxf, write_geojson, write_svg
from frinet_cli.writers.annotations import door_symbol, scale_bar_length
from frinet_cli.writers.geojson import read_geojson

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture
def plan() -> Floorplan:
    kitchen = Room.from_coords([(0, 0), (4, 0), (4, 3), (0, 3)], id=0, label="kitchen")
    hall = Room.from_coords([(4.1, 0), (6, 0), (6, 3), (4.1, 3)], id=1, label="corridor")
    door = Opening("door", (4.05, 1.0), (4.05, 1.9), (-1.0, 0.0), 0.1, 0.0, 2.05, faces=2, rooms=(0, 1))
    window = Opening("window", (1.0, -0.1), (2.4, -0.1), (0.0, 1.0), 0.2, 0.9, 2.1, rooms=(0, -1))
    return Floorplan([kitchen, hall], openings=[door, window])


def test_geojson_openings_are_linestrings_that_read_back(plan, tmp_path):
    path = write_geojson(plan, tmp_path / "plan.geojson", units="mm")
    features = json.loads(path.read_text())["features"]
    lines = [f for f in features if f["geometry"]["type"] == "LineString"]
    assert [f["properties"]["kind"] for f in lines] == ["door", "window"]
    door = lines[0]["properties"]
    assert door["width_m"] == pytest.approx(0.9) and door["head_m"] == 2.05 and door["rooms"] == [0, 1]
    assert lines[0]["geometry"]["coordinates"] == [[4050.0, 1000.0], [4050.0, 1900.0]]  # in the file's units
    back = read_geojson(path)
    assert len(back.rooms) == 2 and len(back.openings) == 2
    for read, written in zip(back.openings, plan.openings):
        np.testing.assert_allclose(read.segment, written.segment, atol=1e-9)
        assert (read.kind, read.rooms, read.sill, read.head) == (
            written.kind, written.rooms, written.sill, written.head
        )


def test_dxf_openings_and_rendered_dimensions_recover_cleanly(plan, tmp_path):
    path = write_dxf(plan, tmp_path / "plan.dxf", dimensions=True)
    doc, auditor = recover.readfile(path)
    assert not auditor.has_errors and not auditor.errors
    msp = doc.modelspace()
    assert {e.dxftype() for e in msp.query('*[layer=="A-DOOR"]')} == {"LINE", "ARC"}
    assert len(msp.query('LINE[layer=="A-GLAZ"]')) == 4  # the glass's double line and two jambs
    arc = msp.query('ARC[layer=="A-DOOR"]')[0]
    assert arc.dxf.radius == pytest.approx(0.9)
    dimensions = msp.query('DIMENSION[layer=="A-ANNO-DIMS"]')
    assert len(dimensions) == 8 + 2  # four walls per room and the overall width and depth
    for dimension in dimensions:
        block = dimension.get_geometry_block()  # rendered: no regeneration needed
        assert block is not None and len(block) > 0
    measured = sorted(round(d.get_measurement(), 3) for d in dimensions)
    assert measured == [1.9, 1.9, 3.0, 3.0, 3.0, 3.0, 3.0, 4.0, 4.0, 6.0]


def test_dxf_dimensions_are_in_the_drawing_unit(plan, tmp_path):
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "plan.dxf", units="mm", dimensions=True))
    measured = sorted(round(d.get_measurement()) for d in doc.modelspace().query("DIMENSION"))
    assert measured[-1] == 6000 and doc.header["$INSUNITS"] == 4


def test_svg_draws_symbols_dimensions_scale_bar_and_north(plan, tmp_path):
    root = ET.parse(write_svg(plan, tmp_path / "plan.svg", dimensions=True)).getroot()
    groups = {g.get("id"): g for g in root.iter(f"{SVG}g")}
    assert {"openings", "dimensions", "scale", "door-0", "window-1"} <= set(groups)
    texts = [t.text for t in groups["dimensions"].iter(f"{SVG}text")]
    assert "4.00 m" in texts and "6.00 m" in texts  # a kitchen wall, the overall width
    assert "N" in [t.text for t in groups["scale"].iter(f"{SVG}text")]
    bare = ET.parse(write_svg(plan, tmp_path / "bare.svg")).getroot()
    assert "dimensions" not in {g.get("id") for g in bare.iter(f"{SVG}g")}


def test_door_symbol_swings_into_the_room_it_was_seen_from(plan):
    symbol = door_symbol(plan.openings[0])
    np.testing.assert_allclose(symbol.hinge, [4.0, 1.0])  # on the kitchen's face of the wall
    np.testing.assert_allclose(symbol.leaf[1], [3.1, 1.0])  # open, into the kitchen
    arc = symbol.arc_points()  # a quarter circle from the shut position to the open leaf, in the kitchen
    np.testing.assert_allclose(sorted(map(tuple, arc[[0, -1]])), [(3.1, 1.0), (4.0, 1.9)], atol=1e-9)
    np.testing.assert_allclose(np.hypot(*(arc - symbol.hinge).T), 0.9)
    assert (arc[:, 0] <= 4.0 + 1e-9).all() and symbol.end_angle_deg - symbol.start_angle_deg == pytest.approx(90)


def test_scale_bar_lengths_are_round():
    assert [scale_bar_length(s) for s in (12.0, 4.0, 30.0, 0.8)] == [2.0, 0.5, 5.0, 0.1]


def test_export_flags_leave_openings_and_dimensions_out(plan, tmp_path):
    source = write_geojson(plan, tmp_path / "plan.geojson")
    runner = CliRunner()
    full, bare = tmp_path / "full.dxf", tmp_path / "bare.dxf"
    assert runner.invoke(app, ["export", str(source), "-f", "dxf", "-o", str(full)]).exit_code == 0
    flags = ["--no-openings", "--no-dimensions"]
    result = runner.invoke(app, ["export", str(source), "-f", "dxf", "-o", str(bare), *flags])
    assert result.exit_code == 0, result.output
    layers = [{e.dxf.layer for e in ezdxf.readfile(p).modelspace()} for p in (full, bare)]
    assert {"A-DOOR", "A-GLAZ", "A-ANNO-DIMS"} <= layers[0]
    assert not {"A-DOOR", "A-GLAZ", "A-ANNO-DIMS"} & layers[1]


def test_evidence_keeps_its_openings_in_plain_arrays(plan):
    evidence = SceneEvidence(
        [WallFace((0, 0), (4, 0), (0, 1))], np.zeros((4, 4), bool), np.zeros((4, 4), bool), openings=plan.openings
    )
    arrays = evidence.to_arrays()
    assert arrays["evidence_openings"].dtype == np.float64  # no objects: loads with allow_pickle=False
    back = SceneEvidence.from_arrays(arrays, (4, 4))
    assert [o.kind for o in back.openings] == ["door", "window"]
    np.testing.assert_allclose(back.openings[1].segment, plan.openings[1].segment)
    del arrays["evidence_openings"]  # a file written before openings were detected
    assert SceneEvidence.from_arrays(arrays, (4, 4)).openings == []
