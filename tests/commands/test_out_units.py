"""--out-units: plans in the unit a CAD user asks for, named the same way by every writer."""

import json
import subprocess
import sys

import ezdxf
import numpy as np
import pytest

from frinet_cli.synth.ply import write_ply


def frinet(*args, cwd=None):
    command = [sys.executable, "-m", "frinet_cli.cli", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd)


def box_scan(n=20_000, size=(6.0, 4.0, 2.6), seed=0):
    """Floor, ceiling and four walls of one box room, in metres."""
    rng = np.random.default_rng(seed)
    w, d, h = size
    u, v = rng.random(n), rng.random(n)
    face = rng.integers(0, 6, n)
    points = np.select(
        [face[:, None] == k for k in range(6)],
        [np.c_[u * w, v * d, 0 * u], np.c_[u * w, v * d, h + 0 * u], np.c_[u * w, 0 * u, v * h],
         np.c_[u * w, d + 0 * u, v * h], np.c_[0 * u, u * d, v * h], np.c_[w + 0 * u, u * d, v * h]],
    )
    return points + rng.normal(0, 0.003, points.shape) + [12.0, -3.0, 0.0]


@pytest.fixture(scope="module")
def scan_mm(tmp_path_factory):
    points = box_scan() * 1000.0
    return write_ply(tmp_path_factory.mktemp("scan") / "scan_mm.ply", points), points


def outline_vertices(dxf_path):
    (outline,) = ezdxf.readfile(dxf_path).modelspace().query('LWPOLYLINE[layer=="A-AREA"]')
    return np.array([v[:2] for v in outline.vertices()])


def test_predict_in_mm_overlays_the_mm_scan(scan_mm, rectangle_checkpoint, tmp_path):
    from shapely import Polygon

    scan, points = scan_mm
    result = frinet("predict", scan, "--units", "mm", "--out-units", "mm", "--checkpoint", rectangle_checkpoint,
                    "--out", tmp_path / "plan.dxf", "--out", tmp_path / "plan.geojson")
    assert result.returncode == 0, result.stderr

    doc = ezdxf.readfile(tmp_path / "plan.dxf")
    assert doc.header["$INSUNITS"] == 4 and not doc.audit().has_errors
    mm = outline_vertices(tmp_path / "plan.dxf")
    geojson = json.loads((tmp_path / "plan.geojson").read_text())
    assert geojson["frinet"]["units"] == "mm"
    (room,) = [f for f in geojson["features"] if f["geometry"]["type"] == "Polygon"]
    assert np.abs(np.array(room["geometry"]["coordinates"][0])[:-1] - mm).max() < 1e-6  # one plan, two writers
    assert Polygon(mm).area == pytest.approx(room["properties"]["area_m2"] * 1e6, abs=1.0)  # area_m2: 6 decimals
    low, high = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    assert (mm >= low - 20).all() and (mm <= high + 20).all()  # on the scan's own mm footprint: it overlays
    assert Polygon(mm).area > 0.25 * np.prod(high - low)  # and is a room of it, not a plan 1000 times too small


@pytest.mark.parametrize("units, insunits", [("m", 6), ("cm", 5), ("mm", 4), ("ft", 2), ("in", 1)])
def test_export_round_trip_keeps_geometry_in_every_unit(tmp_path, units, insunits):
    from frinet_cli.core import Floorplan, Room
    from frinet_cli.writers import write_geojson
    from frinet_cli.writers.units import UNITS_PER_METRE

    coords = np.array([[1234.5678, -98.7654], [1240.1, -98.7654], [1240.1, -91.3], [1234.5678, -91.3]])
    saved = write_geojson(Floorplan([Room.from_coords(coords, id=3, label="hall")]), tmp_path / "plan.geojson",
                          units=units)
    expected = coords * UNITS_PER_METRE[units]
    for fmt in ("dxf", "geojson"):
        out = tmp_path / f"out.{fmt}"
        result = frinet("export", saved, "-f", fmt, "--out-units", units, "--out", out)
        assert result.returncode == 0, result.stderr
        if fmt == "dxf":
            assert ezdxf.readfile(out).header["$INSUNITS"] == insunits
            back = outline_vertices(out)
        else:
            data = json.loads(out.read_text())
            assert data["frinet"]["units"] == units
            back = np.array(data["features"][0]["geometry"]["coordinates"][0])[:-1]
        start = int(np.argmin(np.abs(back - expected[0]).sum(axis=1)))  # writers may start the ring elsewhere
        assert np.abs(np.roll(back, -start, axis=0) - expected).max() < 1e-9


def test_export_converts_between_units(tmp_path):
    from frinet_cli.core import Floorplan, Room
    from frinet_cli.writers import write_geojson

    saved = write_geojson(Floorplan([Room.from_coords([[0, 0], [3, 0], [3, 2], [0, 2]])]), tmp_path / "p.geojson",
                          units="mm")
    result = frinet("export", saved, "-f", "dxf", "--out-units", "ft", "--out", tmp_path / "p.dxf")
    assert result.returncode == 0, result.stderr
    assert "feet" in result.stderr
    assert np.abs(outline_vertices(tmp_path / "p.dxf").max(axis=0) - np.array([3, 2]) / 0.3048).max() < 1e-9


@pytest.mark.parametrize("command", ["predict", "export"])
def test_unknown_out_units_is_a_usage_error(tmp_path, command):
    result = frinet(command, tmp_path / "x.geojson", "--out-units", "yd", "--out", tmp_path / "y.dxf",
                    *(["-f", "dxf"] if command == "export" else []))
    assert result.returncode == 2
    assert result.stderr.strip() == "error: --out-units must be one of m, cm, mm, ft, in, got 'yd'"
