"""Rooms of a plan never overlap, and a room's stated area is the area drawn: on hand-made rooms, and on
every plan the bundled examples give."""

from __future__ import annotations

import json
from itertools import combinations
from pathlib import Path

import pytest
from shapely import Polygon, box

from frinet_cli.core.floorplan import Room
from frinet_cli.fitting.invariants import drawn_as_stated
from frinet_cli.fitting.selection import without_overlaps

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def assert_plan_rules(rooms: list[Room]) -> None:
    """The two rules, as a reader of the written plan sees them: each room drawn as its exterior ring."""
    for room in rooms:
        drawn = Polygon(room.polygon.exterior)
        stated = f"{room.label}: {room.area_m2:.2f} m² stated, {drawn.area:.2f} drawn"
        assert abs(room.area_m2 - drawn.area) <= 0.01, stated
    for a, b in combinations(rooms, 2):
        shared = Polygon(a.polygon.exterior).intersection(Polygon(b.polygon.exterior)).area
        assert shared <= 0.1, f"{a.label} and {b.label} overlap by {shared:.2f} m²"


def _room(polygon, index: int, **kwargs) -> Room:
    return Room(polygon, id=index, label=f"room {index + 1}", **kwargs)


def test_a_band_around_two_rooms_is_no_room():
    """The outer walls' band, less the two rooms inside it: a ring-shaped room that would be drawn over both."""
    left, right = box(0, 0, 4, 5), box(4.1, 0, 8, 5)
    # how the fitting made it: the band's cells, outlined with the hole filled, placed after the rooms
    # inside it, which are cut out of it again
    ring = without_overlaps([left, right, box(-0.3, -0.3, 8.3, 5.3)])[2]
    assert len(ring.interiors) == 2  # the two rooms are its holes
    rooms = [_room(left, 0), _room(ring, 1, source="scan"), _room(right, 2)]
    with pytest.raises(AssertionError, match="stated"):
        assert_plan_rules(rooms)  # as the fitting used to leave it: 5.6 m² stated, 45.6 m² drawn
    kept, dropped = drawn_as_stated(rooms)
    assert dropped == 1
    assert kept[0].polygon.equals(left) and kept[1].polygon.equals(right)
    assert [(room.id, room.label) for room in kept] == [(0, "room 1"), (1, "room 2")]
    assert_plan_rules(kept)


def test_a_hole_that_holds_no_room_is_filled_with_its_area():
    column = box(2, 2, 2.4, 2.4)
    room = _room(box(0, 0, 5, 4).difference(column), 0)
    kept, dropped = drawn_as_stated([room])
    assert dropped == 0 and not kept[0].polygon.interiors
    assert kept[0].area_m2 == pytest.approx(20.0)
    assert_plan_rules(kept)


def test_an_overlap_goes_to_the_room_placed_first():
    first, second = box(0, 0, 4, 4), box(3.5, 0, 7, 4)  # 2 m² shared
    kept, dropped = drawn_as_stated([_room(first, 0), _room(second, 1)])
    assert dropped == 0 and kept[1].polygon.equals(box(4, 0, 7, 4))
    assert_plan_rules(kept)
    small = box(3.95, 0, 7, 4)  # 0.2 m² shared: over the limit
    kept, _ = drawn_as_stated([_room(first, 0), _room(small, 1)])
    assert kept[1].polygon.equals(box(4, 0, 7, 4))
    touching = box(3.99, 0, 7, 4)  # 0.04 m² of rounding: left alone
    kept, _ = drawn_as_stated([_room(first, 0), _room(touching, 1)])
    assert kept[1].polygon.equals(touching)


def test_a_room_inside_another_is_dropped_not_holed():
    kept, dropped = drawn_as_stated([_room(box(0, 0, 6, 6), 0), _room(box(2, 2, 3, 3), 1)])
    assert dropped == 1 and len(kept) == 1
    assert_plan_rules(kept)


@pytest.fixture(scope="module")
def example_plans(tmp_path_factory):
    """Every plan the examples give: the example dataset's test scene (its images, walls found in them)
    and the demo scan (its own evidence), and a synthetic scan turned by an arbitrary angle, with the
    bundled model and the default fit."""
    from frinet_cli.core.transform import ImageTransform
    from frinet_cli.evaluation.inputs import dataset_scene
    from frinet_cli.inference import Predictor
    from frinet_cli.inference.pipeline import Pipeline, PredictOptions, predict_file
    from frinet_cli.synth.dataset import SynthConfig, make_scene
    from frinet_cli.synth.ply import write_ply

    predictor = Predictor.from_checkpoint(None, "cpu")
    plans = {}
    root = EXAMPLES / "dataset"
    for density in sorted((root / "test").glob("*.png")):
        stored = root / "transforms" / "test" / f"{density.stem}.json"
        transform = ImageTransform.from_dict(json.loads(stored.read_text()))
        height = root / "height" / "test" / density.name
        scene = dataset_scene(density, height if height.is_file() else None, transform, "test")
        plans[f"dataset/{density.stem}"] = Pipeline(predictor).run(scene).prediction.floorplan
    result = predict_file(EXAMPLES / "scan.ply", [], None, PredictOptions(device="cpu"), predictor)
    plans["scan.ply"] = result.prediction.floorplan
    # and a scan turned by an arbitrary angle (-28°), as the scan where the band around two rooms became one
    _, _, scan = make_scene(SynthConfig(count=4, seed=41, points=100_000, generator=2), 3)
    path = write_ply(tmp_path_factory.mktemp("rotated") / "scan.ply", scan.file_points(), scan.colors)
    result = predict_file(path, [], None, PredictOptions(device="cpu"), predictor)
    plans["synthetic rotated"] = result.prediction.floorplan
    return plans


def test_every_example_plan_keeps_the_rules(example_plans):
    assert len(example_plans) == 3
    for name, plan in example_plans.items():
        assert plan.rooms, name
        assert_plan_rules(plan.rooms)
