"""A building's ground truth read back and cut per storey and per flat."""

from __future__ import annotations

import json

import numpy as np
import pytest
from shapely import Polygon

from frinet_cli.errors import FormatError, InputError
from frinet_cli.synth.building import BuildingConfig, building_ground_truth, generate_building
from frinet_cli.synth.building_truth import flat_points, flat_truth, read_building_truth, storey_truth


@pytest.fixture(scope="module")
def building(tmp_path_factory):
    config = BuildingConfig(storeys=(2, 2), flats_per_floor=(3, 3), density=60.0, rooms=(2, 4))
    building = generate_building(3, config)
    path = tmp_path_factory.mktemp("truth") / "00000.json"
    path.write_text(json.dumps(building_ground_truth(0, 3, building)))
    return building, read_building_truth(path)


def test_a_storey_holds_every_room_and_a_flat_its_own(building):
    _, gt = building
    for level in gt["storeys"]:
        scene = storey_truth(gt, level["index"])
        assert len(scene["rooms"]) == len(level["rooms"]) and scene["floor_z"] == level["floor_z"]
        flats = [f["id"] for f in gt["flats"] if f["storey"] == level["index"]]
        assert len(flats) == 3
        per_flat = [flat_truth(gt, f) for f in flats]
        assert sum(len(s["rooms"]) for s in per_flat) == sum(r["flat"] is not None for r in level["rooms"])
        for flat, scene in zip(flats, per_flat):
            assert {r["flat"] for r in scene["rooms"]} == {flat}
            assert all(len(np.asarray(d)) == 2 for d in scene["doors"] + scene["windows"])


def test_flat_points_are_the_flat_scanned_alone(building):
    b, gt = building
    flat = gt["flats"][4]
    points = flat_points(b.points, gt, flat["id"])
    assert len(points) == flat["point_range"][1] - flat["point_range"][0]
    rooms = Polygon(np.vstack([r["polygon"] for r in flat_truth(gt, flat["id"])["rooms"]])).convex_hull.buffer(0.6)
    x0, y0, x1, y1 = rooms.bounds
    inside = (points[:, 0] > x0) & (points[:, 0] < x1) & (points[:, 1] > y0) & (points[:, 1] < y1)
    assert inside.mean() > 0.95


def test_unknown_storeys_and_flats_and_bad_files_are_one_line_errors(building, tmp_path):
    _, gt = building
    with pytest.raises(InputError, match="no storey 7"):
        storey_truth(gt, 7)
    with pytest.raises(InputError, match="no flat"):
        flat_truth(gt, "9-9")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"storeys": [{"index": 0}], "flats": []}))
    with pytest.raises(FormatError):
        read_building_truth(bad)
