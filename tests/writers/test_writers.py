import json
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.errors import FormatError, OutputError
from frinet_cli.writers import read_geojson, write_dxf, write_geojson, write_plan, write_svg


@pytest.fixture
def plan():
    rooms = [
        Room.from_coords([[0, 0], [4.25, 0], [4.25, 3.1], [0, 3.1]], id=0, label="bedroom", score=0.9),
        Room.from_coords([[4.25, 0], [7, 0], [7, 2], [5.5, 3.5], [4.25, 3.5]], id=1, label="kitchen", score=0.8),
    ]
    return Floorplan(rooms, transform=ImageTransform.fit((0, 0), (7, 3.5), 256, yaw=0.2), provenance={"source": "test"})


def test_geojson_round_trip_is_exact(plan, tmp_path):
    path = write_geojson(plan, tmp_path / "p.geojson")
    back = read_geojson(path)
    assert back.transform == plan.transform and back.provenance == plan.provenance
    for a, b in zip(plan.rooms, back.rooms):
        assert np.abs(a.coords - b.coords).max() < 1e-9
        assert (a.id, a.label, a.score) == (b.id, b.label, b.score)
    data = json.loads(path.read_text())
    assert data["frinet"]["units"] == "m"
    feature = data["features"][1]
    assert feature["properties"]["area_m2"] == pytest.approx(plan.rooms[1].area_m2)
    ring = np.array(feature["geometry"]["coordinates"][0])
    assert np.all(ring[0] == ring[-1])
    signed_area = 0.5 * np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
    assert signed_area > 0  # counter-clockwise exterior (RFC 7946 right-hand rule)


def test_dxf_round_trip_units_and_audit(plan, tmp_path):
    path = write_dxf(plan, tmp_path / "p.dxf", hatch=True)
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 6 and doc.dxfversion == "AC1027"
    assert not doc.audit().has_errors
    outlines = doc.modelspace().query('LWPOLYLINE[layer=="A-AREA"]')
    assert len(outlines) == 2 and all(e.closed for e in outlines)
    for entity, room in zip(outlines, plan.rooms):
        assert np.abs(np.array([v[:2] for v in entity.vertices()]) - room.coords).max() < 1e-9
    labels = [t.dxf.text for t in doc.modelspace().query('TEXT[layer=="A-ANNO-TEXT"]')]
    assert labels[0] == "bedroom" and labels[1] == f"{plan.rooms[0].area_m2:.2f} m²"  # name, area under it
    assert len(doc.modelspace().query("HATCH")) == 2
    assert doc.header["$EXTMAX"][0] == pytest.approx(7.0)


def test_svg_parses_and_viewbox_matches_bounds(plan, tmp_path):
    path = write_svg(plan, tmp_path / "p.svg", background=np.random.default_rng(0).random((256, 256)), margin_m=0.5)
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    x, y, w, h = map(float, root.get("viewBox").split())
    min_x, min_y, max_x, max_y = plan.bounds()
    assert (x, y, w, h) == pytest.approx((min_x - 0.5, -max_y - 0.5, max_x - min_x + 1, max_y - min_y + 1))
    ns = {"s": "http://www.w3.org/2000/svg"}
    polygons = root.findall(".//s:g[@id='rooms']/s:polygon", ns)
    assert len(polygons) == 2
    first = np.array([list(map(float, p.split(","))) for p in polygons[0].get("points").split()])
    assert np.allclose(first, plan.rooms[0].coords * [1, -1])
    assert root.find(".//s:image", ns) is not None


def test_write_plan_rejects_unknown_extension_and_missing_folder(plan, tmp_path):
    with pytest.raises(OutputError, match="unknown output extension"):
        write_plan(plan, tmp_path / "p.docx")
    with pytest.raises(OutputError, match="does not exist"):
        write_plan(plan, tmp_path / "missing" / "p.svg")
    assert list(tmp_path.iterdir()) == []


def test_reader_repairs_bow_tie_and_rejects_garbage(tmp_path):
    bow_tie = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"label": "x"},
               "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [2, 2], [2, 0], [0, 2], [0, 0]]]}}]}
    path = tmp_path / "b.geojson"
    path.write_text(json.dumps(bow_tie))
    warnings = []
    plan = read_geojson(path, warnings)
    assert len(plan.rooms) == 1 and plan.rooms[0].area_m2 == pytest.approx(1.0)
    assert "repaired" in warnings[0]
    for text, message in [("nope", "not JSON"), ('{"type": "FeatureCollection", "features": []}', "no Polygon"),
                          ("[1, 2]", "not a GeoJSON object")]:
        path.write_text(text)
        with pytest.raises(FormatError, match=message):
            read_geojson(path)


def test_reader_splits_multipolygons_into_rooms(tmp_path):
    multi = {"type": "Feature", "properties": {"label": "hall"}, "geometry": {"type": "MultiPolygon", "coordinates": [
        [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]], [[[2, 0], [3, 0], [3, 1], [2, 1], [2, 0]]]]}}
    path = tmp_path / "m.geojson"
    path.write_text(json.dumps(multi))
    plan = read_geojson(path)
    assert [r.label for r in plan.rooms] == ["hall", "hall"] and len({r.id for r in plan.rooms}) == 2


@pytest.mark.parametrize("units, insunits, per_metre", [("m", 6, 1.0), ("cm", 5, 100.0), ("mm", 4, 1000.0),
                                                         ("ft", 2, 1 / 0.3048), ("in", 1, 1 / 0.0254)])
def test_every_writer_names_the_same_output_units(plan, tmp_path, units, insunits, per_metre):
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "p.dxf", units=units))
    assert doc.header["$INSUNITS"] == insunits and doc.header["$MEASUREMENT"] == (units not in ("ft", "in"))
    outlines = doc.modelspace().query('LWPOLYLINE[layer=="A-AREA"]')
    for entity, room in zip(outlines, plan.rooms, strict=True):
        assert np.abs(np.array([v[:2] for v in entity.vertices()]) - room.coords * per_metre).max() < 1e-9

    data = json.loads(write_geojson(plan, tmp_path / "p.geojson", units=units).read_text())
    assert data["frinet"]["units"] == units
    ring = np.array(data["features"][0]["geometry"]["coordinates"][0])[:-1]
    assert np.abs(ring - plan.rooms[0].coords * per_metre).max() < 1e-9
    assert data["features"][0]["properties"]["area_m2"] == pytest.approx(plan.rooms[0].area_m2)  # m² always

    root = ET.parse(write_svg(plan, tmp_path / "p.svg", units=units, margin_m=0.5)).getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    assert root.find("s:desc", ns).text.startswith(f"units: {units}; 1 user unit = 1 {units};")
    x, y, w, h = map(float, root.get("viewBox").split())
    min_x, min_y, max_x, max_y = plan.bounds()
    assert (x, w) == pytest.approx(((min_x - 0.5) * per_metre, (max_x - min_x + 1) * per_metre))
    polygon = root.find(".//s:g[@id='rooms']/s:polygon", ns)
    points = np.array([list(map(float, p.split(","))) for p in polygon.get("points").split()])
    assert np.allclose(points, plan.rooms[0].coords * [per_metre, -per_metre])


@pytest.mark.parametrize("units", ["m", "cm", "mm", "ft", "in"])
def test_geojson_reads_its_units_back_to_metres(plan, tmp_path, units):
    back = read_geojson(write_geojson(plan, tmp_path / "p.geojson", units=units))
    for a, b in zip(plan.rooms, back.rooms, strict=True):
        assert np.abs(a.coords - b.coords).max() < 1e-12
    assert back.transform == plan.transform  # the pixel transform stays metric


def test_unknown_units_are_refused(plan, tmp_path):
    from frinet_cli.errors import UsageError

    with pytest.raises(UsageError, match="--out-units"):
        write_dxf(plan, tmp_path / "p.dxf", units="yd")
    path = write_geojson(plan, tmp_path / "p.geojson")
    path.write_text(path.read_text().replace('"units": "m"', '"units": "furlong"'))
    with pytest.raises(FormatError, match="unknown plan units 'furlong'"):
        read_geojson(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.geojson"]
