"""Walls drawn with their thickness: DXF hatched solids on the AIA/NCS layers, SVG paths, the PNG preview
(with the dimensions the SVG has)."""

import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest
from PIL import Image
from shapely import Polygon, union_all

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.openings import OUTSIDE, Opening
from frinet_cli.core.walls import attach_walls
from frinet_cli.writers import write_dxf, write_svg
from frinet_cli.writers.annotations import wall_solids
from frinet_cli.writers.preview import WALL_COLOUR, write_preview

T = 0.15
NCS_LAYERS = {"A-WALL", "A-WALL-PATT", "A-DOOR", "A-GLAZ", "A-AREA", "A-ANNO-DIMS", "A-ANNO-TEXT"}


@pytest.fixture
def plan():
    rooms = [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [0, 3]], id=0, label="living"),
        Room.from_coords([[4 + T, 0], [7, 0], [7, 3], [4 + T, 3]], id=1, label="bedroom"),
    ]
    openings = [
        Opening("door", (4 + T / 2, 1.0), (4 + T / 2, 1.9), (-1.0, 0.0), T, 0.0, 2.05, 2, (0, 1)),
        Opening("window", (1.0, 3.1), (2.2, 3.1), (0.0, -1.0), 0.2, 0.9, 2.1, 1, (0, OUTSIDE)),
    ]
    transform = ImageTransform.fit((-1, -1), (8, 4), 128)
    return attach_walls(Floorplan(rooms, transform=transform, openings=openings), None, StoreyLevels(0.0, 2.6))


def test_wall_solids_leave_the_rooms_and_the_openings_out(plan):
    solids = union_all(wall_solids(plan))
    rooms = union_all([r.polygon for r in plan.rooms])
    assert solids.intersection(rooms).area < 1e-9
    closed = union_all([w.body for w in plan.walls]).difference(rooms)
    gaps = closed.area - solids.area
    assert gaps == pytest.approx(0.9 * T + 1.2 * 0.2, abs=0.01)  # the door and the window, through the wall


def test_dxf_walls_are_hatched_solids_on_ncs_layers(plan, tmp_path):
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "p.dxf", dimensions=True))
    assert not doc.audit().has_errors
    assert NCS_LAYERS <= {layer.dxf.name for layer in doc.layers}
    msp = doc.modelspace()
    hatches = msp.query('HATCH[layer=="A-WALL-PATT"]')
    assert len(hatches) == len(wall_solids(plan)) and all(h.dxf.solid_fill for h in hatches)
    outlines = msp.query('LWPOLYLINE[layer=="A-WALL"]')
    rings = [Polygon([v[:2] for v in o.vertices()]).exterior.length for o in outlines]
    expected = [ring.length for solid in wall_solids(plan) for ring in (solid.exterior, *solid.interiors)]
    assert sorted(rings) == pytest.approx(sorted(expected))
    assert len(msp.query('LWPOLYLINE[layer=="A-AREA"]')) == 2
    labels = [t.dxf.text for t in msp.query('TEXT[layer=="A-ANNO-TEXT"]')]
    assert "h 2.60 m" in labels


def test_svg_draws_each_wall_solid(plan, tmp_path):
    root = ET.parse(write_svg(plan, tmp_path / "p.svg")).getroot()
    ns = {"svg": "http://www.w3.org/2000/svg"}
    group = root.find(".//svg:g[@id='walls']", ns)
    paths = group.findall("svg:path", ns)
    assert len(paths) == len(wall_solids(plan)) and all(p.get("fill-rule") == "evenodd" for p in paths)


def test_png_preview_draws_walls_and_dimensions(plan, tmp_path):
    image = np.zeros((128, 128))
    t = plan.transform
    polygons = [t.world_to_pixel(r.coords) for r in plan.rooms]
    bare = np.asarray(Image.open(write_preview(image, polygons, tmp_path / "a.png")))
    walls = np.asarray(Image.open(write_preview(image, polygons, tmp_path / "b.png", plan=plan)))
    full = np.asarray(Image.open(write_preview(image, polygons, tmp_path / "c.png", plan=plan, dimensions=True)))
    # the middle of the exterior wall below room 0, at (2, -0.1): wall-coloured with the plan, dark without
    x, y = t.world_to_pixel(np.array([[2.0, -0.1]]))[0]
    pixel = (int(round((y + 0.5) * 2)), int(round((x + 0.5) * 2)))
    assert bare[pixel].max() < 50 and np.abs(walls[pixel].astype(int) - WALL_COLOUR[0]).max() < 25
    # dimension texts inside the rooms: pixels change between the two
    assert (np.abs(full.astype(int) - walls.astype(int)).sum(axis=2) > 0).sum() > 200


def test_a_wall_between_rooms_that_touch_is_drawn_over_them():
    rooms = [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [0, 3]], id=0),
        Room.from_coords([[4, 0], [7, 0], [7, 3], [4, 3]], id=1),
    ]
    plan = attach_walls(Floorplan(rooms))
    (interior,) = [w for w in plan.walls if not w.exterior]
    assert interior.thickness_source == "default" and not interior.thickness_measured
    solid = union_all(wall_solids(plan))
    assert solid.contains(interior.body.buffer(-1e-6))  # not cut away by the two rooms it lies on
