"""Walls, heights and levels in the GeoJSON plan, read back; a plan from before walls gets them derived;
the provenance names files by name and checksum."""

import hashlib
import json

import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.openings import Opening
from frinet_cli.core.walls import attach_walls
from frinet_cli.errors import FormatError
from frinet_cli.writers import read_geojson, write_geojson

T = 0.15


@pytest.fixture
def plan():
    rooms = [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [0, 3]], id=0, label="living"),
        Room.from_coords([[4 + T, 0], [7, 0], [7, 3], [4 + T, 3]], id=1, label="bedroom"),
    ]
    door = Opening("door", (4 + T / 2, 1.0), (4 + T / 2, 1.9), (-1.0, 0.0), T, 0.0, 2.05, 2, (0, 1))
    return attach_walls(Floorplan(rooms, openings=[door]), None, StoreyLevels(0.2, 2.8))


def test_walls_heights_and_levels_round_trip(plan, tmp_path):
    path = write_geojson(plan, tmp_path / "p.geojson", units="mm")
    data = json.loads(path.read_text())
    walls = [f for f in data["features"] if f["properties"].get("kind") == "wall"]
    assert len(walls) == len(plan.walls) == 7
    interior = next(f["properties"] for f in walls if -1 not in f["properties"]["rooms"])
    assert interior["thickness_m"] == pytest.approx(T) and interior["measured"] is False
    assert interior["thickness_source"] == "rooms" and interior["height_m"] == pytest.approx(2.6)
    assert interior["openings"] == [0]
    back = read_geojson(path)
    assert back.levels == plan.levels
    assert [r.height_m for r in back.rooms] == pytest.approx([2.6, 2.6])
    assert [r.height_source for r in back.rooms] == ["storey", "storey"]
    for a, b in zip(plan.walls, back.walls):
        assert a.start == pytest.approx(b.start, abs=1e-9) and a.end == pytest.approx(b.end, abs=1e-9)
        assert a.thickness_m == pytest.approx(b.thickness_m, abs=1e-4)
        assert (a.thickness_measured, a.rooms, a.openings) == (b.thickness_measured, b.rooms, b.openings)


def test_a_plan_written_before_walls_gets_them_derived_with_a_note(plan, tmp_path):
    path = write_geojson(plan, tmp_path / "p.geojson")
    data = json.loads(path.read_text())
    data["features"] = [f for f in data["features"] if f["properties"].get("kind") != "wall"]
    path.write_text(json.dumps(data))
    notes: list[str] = []
    back = read_geojson(path, notes)
    assert len(back.walls) == 7 and not any(w.thickness_measured for w in back.walls)
    assert any("derived from its rooms" in n for n in notes)


def test_a_malformed_wall_is_a_format_error(plan, tmp_path):
    path = write_geojson(plan, tmp_path / "p.geojson")
    data = json.loads(path.read_text())
    wall = next(f for f in data["features"] if f["properties"].get("kind") == "wall")
    for key, value in (("thickness_m", -1), ("height_m", "tall"), ("openings", [7])):
        broken = json.loads(json.dumps(data))
        next(f for f in broken["features"] if f["properties"].get("kind") == "wall")["properties"][key] = value
        path.write_text(json.dumps(broken))
        with pytest.raises(FormatError, match="wall"):
            read_geojson(path)
    wall["geometry"]["coordinates"] = [[1, 1], [1, 1]]
    path.write_text(json.dumps(data))
    with pytest.raises(FormatError, match="same point"):
        read_geojson(path)


def test_provenance_names_inputs_by_file_name_and_checksum(plan, tmp_path):
    scan = tmp_path / "private" / "client-flat.ply"
    scan.parent.mkdir()
    scan.write_bytes(b"ply\n")
    plan.provenance = {"input": str(scan), "checkpoint": "/nowhere/model.safetensors",
                       "input_meta": {"input": {"file": "client-flat.ply"}, "note": "1 unit = 1 px"}}  # fmt: skip
    text = write_geojson(plan, tmp_path / "p.geojson").read_text()
    assert str(tmp_path) not in text and "/nowhere" not in text
    provenance = json.loads(text)["frinet"]["provenance"]
    assert provenance["input"] == {"file": "client-flat.ply", "sha256": hashlib.sha256(b"ply\n").hexdigest()}
    assert provenance["checkpoint"] == {"file": "model.safetensors"}
    assert provenance["input_meta"] == plan.provenance["input_meta"]
