"""Synthetic buildings: storeys found as the ground truth says, flats that do not overlap, seeds, the command."""

from __future__ import annotations

import json

import numpy as np
import pytest
from shapely import Polygon
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.errors import UsageError
from frinet_cli.pointcloud.io import read_points
from frinet_cli.pointcloud.storeys import find_storeys, storey_points
from frinet_cli.synth.building import BuildingConfig, building_ground_truth, generate_building

SMALL = BuildingConfig(storeys=(2, 2), flats_per_floor=(2, 2), density=120.0, rooms=(2, 5))


@pytest.fixture(scope="module")
def small():
    building = generate_building(11, SMALL)
    return building, building_ground_truth(0, 11, building)


def test_storeys_found_match_the_truth(small):
    building, gt = small
    report = find_storeys(building.points)
    assert len(report.storeys) == len(gt["storeys"]) == 2
    for found, truth in zip(report.storeys, gt["storeys"]):
        assert abs(found.floor_z - truth["floor_z"]) < 0.05
        assert abs(found.ceiling_z - truth["ceiling_z"]) < 0.05
    lower, upper = (storey_points(building.points, s) for s in report.storeys)
    assert not np.any(lower & upper)


def test_rooms_of_the_flats_do_not_overlap(small):
    _, gt = small
    for storey in gt["storeys"]:
        rooms = [Polygon(r["polygon"]) for r in storey["rooms"]]
        assert all(p.is_valid and p.area > 1.0 for p in rooms)
        for i in range(len(rooms)):
            for j in range(i + 1, len(rooms)):
                assert rooms[i].intersection(rooms[j]).area < 1e-6, (storey["index"], i, j)
        flats = {r["flat"] for r in storey["rooms"] if r["flat"] is not None}
        assert len(flats) == 2
        labels = {r["label"] for r in storey["rooms"] if r["flat"] is None}
        assert {"corridor", "stairs"} <= labels


def test_point_ranges_hold_each_flat_inside_its_rooms(small):
    building, gt = small
    for flat in gt["flats"]:
        start, end = flat["point_range"]
        xy = building.points[start:end, :2]
        storey = gt["storeys"][flat["storey"]]
        outline = Polygon(np.vstack([r["polygon"] for r in storey["rooms"] if r["flat"] == flat["id"]])).convex_hull
        inside = np.mean([outline.buffer(0.5).contains(Polygon.from_bounds(x, y, x, y).centroid) for x, y in xy[:300]])
        assert inside > 0.9
    blocks = sorted([f["point_range"] for f in gt["flats"]] + [s["point_range"] for s in gt["spaces"]])
    assert blocks[0][0] == 0 and blocks[-1][1] == len(building.points)
    assert all(a[1] == b[0] for a, b in zip(blocks, blocks[1:]))


def test_a_seed_gives_the_same_building(small):
    building, gt = small
    again = generate_building(11, SMALL)
    assert np.array_equal(again.points, building.points)
    assert building_ground_truth(0, 11, again) == gt
    other = generate_building(12, SMALL)
    assert len(other.points) != len(building.points) or not np.array_equal(other.points, building.points)


def test_a_hall_is_double_height_with_a_gallery_above():
    config = BuildingConfig(storeys=(3, 3), flats_per_floor=(2, 2), density=60.0, rooms=(2, 4), hall_probability=1.0)
    building = generate_building(5, config)
    gt = building_ground_truth(0, 5, building)
    halls = [(s["index"], r) for s in gt["storeys"] for r in s["rooms"] if r["label"] == "hall"]
    assert len(halls) == 1
    index, hall = halls[0]
    assert hall["double_height"] and abs(hall["ceiling_z"] - gt["storeys"][index + 1]["ceiling_z"]) < 1e-6
    assert any(r["label"] == "gallery" for r in gt["storeys"][index + 1]["rooms"])
    report = find_storeys(building.points)
    assert len(report.storeys) == 3
    for found, truth in zip(report.storeys, gt["storeys"]):
        assert abs(found.floor_z - truth["floor_z"]) < 0.05 and abs(found.ceiling_z - truth["ceiling_z"]) < 0.05


def test_the_command_writes_a_building_split(tmp_path):
    out = tmp_path / "b"
    args = ["synth", str(out), "--buildings", "1", "--storeys", "2", "--flats-per-floor", "2", "--density", "60"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "wrote" in result.output and "1 buildings" in result.output
    points, _ = read_points(out / "scans" / "buildings" / "00000.ply", with_colors=False)
    gt = json.loads((out / "gt" / "buildings" / "00000.json").read_text())
    assert gt["points"] == len(points) and len(gt["storeys"]) == 2
    again = CliRunner().invoke(app, args)  # resumes: nothing left to write
    assert again.exit_code == 0 and "resuming, 1 of 1" in again.output
    mixed = CliRunner().invoke(app, ["synth", str(tmp_path / "c"), "--buildings", "1", "--count", "3"])
    assert isinstance(mixed.exception, UsageError) and "--buildings" in str(mixed.exception)
