"""The two plan rules as a benchmark measures them on written plans: no two rooms of a storey share more
than 0.1 m², and each room's area_m2 is its polygon's area to 0.01 m²."""

import json

import pytest
from shapely import box

from frinet_cli.core import Floorplan, Room
from frinet_cli.evaluation.plan_rules import PlanRuleCounts, measure_geojson, measure_plan


def test_a_plan_that_keeps_the_rules_measures_zero():
    plan = Floorplan([Room(box(0, 0, 4, 3), id=0), Room(box(4.1, 0, 7, 3), id=1), Room(box(0, 3.1, 4, 5), id=2)])
    measure = measure_plan(plan)
    assert measure.rooms == 3 and measure.keeps()
    assert measure.max_overlap_m2 == pytest.approx(0.0) and measure.max_area_error_m2 < 1e-6


def test_an_overlap_and_a_misstated_area_are_found():
    overlapping = Floorplan([Room(box(0, 0, 4, 4), id=0), Room(box(3.5, 0, 7, 4), id=1)])  # 2 m² shared
    measure = measure_plan(overlapping)
    assert measure.max_overlap_m2 == pytest.approx(2.0) and not measure.keeps()
    # a room with a hole: area_m2 leaves the hole out, a reader draws the exterior ring filled
    holed = Floorplan([Room(box(0, 0, 5, 4).difference(box(2, 2, 2.5, 2.5)), id=0)])
    measure = measure_plan(holed)
    assert measure.max_area_error_m2 == pytest.approx(0.25) and not measure.keeps()
    counts = PlanRuleCounts()
    for scene_id, plan in ((1, overlapping), (2, holed), (3, Floorplan([Room(box(0, 0, 1, 1), id=0)]))):
        counts.add(scene_id, plan)
    summary = counts.summary()
    assert (summary["plans"], summary["plans_overlapping"], summary["plans_misstating_area"]) == (3, 1, 1)
    assert summary["overlapping_scenes"] == [1] and summary["misstating_scenes"] == [2]
    assert "1 with two rooms sharing over 0.1 m²" in counts.describe("fitted")


def test_rooms_of_different_storeys_may_lie_over_each_other():
    room = {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 3], [0, 3]]]}}
    features = [{**room, "properties": {"area_m2": 12.0, "storey": storey}} for storey in (0, 1)]
    assert measure_geojson({"type": "FeatureCollection", "features": features}).keeps()
    features[1]["properties"]["storey"] = 0
    assert measure_geojson({"type": "FeatureCollection", "features": features}).max_overlap_m2 == pytest.approx(12)


def test_a_plan_predict_writes_from_a_synthetic_scan_keeps_both_rules(tmp_path):
    """The whole pipeline on a small scene the test makes: scan -> preprocess -> bundled model -> fitting
    -> the GeoJSON file, measured as written."""
    from frinet_cli.inference import Predictor
    from frinet_cli.inference.pipeline import PredictOptions, predict_file
    from frinet_cli.synth.dataset import SynthConfig, make_scene
    from frinet_cli.synth.ply import write_ply

    _, layout, scan = make_scene(SynthConfig(count=4, seed=11, points=80_000), 2)
    path = write_ply(tmp_path / "scan.ply", scan.file_points(), scan.colors)
    out = tmp_path / "plan.geojson"
    predict_file(path, [out], None, PredictOptions(device="cpu"), Predictor.from_checkpoint(None, "cpu"))
    measure = measure_geojson(json.loads(out.read_text(encoding="utf-8")))
    assert measure.rooms >= max(1, len(layout.rooms) - 2)  # a plan of the flat, not an empty one
    assert measure.max_overlap_m2 <= 0.1, measure
    assert measure.max_area_error_m2 <= 0.01, measure
