"""A building scan through predict: each storey found, predicted on its own and written with its storey."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from frinet_cli.errors import UsageError
from frinet_cli.inference import PlanConfig, Predictor
from frinet_cli.inference.pipeline import PredictOptions, predict_file
from frinet_cli.pointcloud.preprocess import preprocess_file, preprocess_storeys
from frinet_cli.writers.storeys import read_storeys

EXAMPLE_SCAN = Path(__file__).resolve().parents[2] / "examples" / "scan.ply"


@pytest.fixture(scope="module")
def two_storeys(tmp_path_factory):
    from frinet_cli.synth.building import BuildingConfig, generate_building
    from frinet_cli.synth.ply import write_ply

    building = generate_building(7, BuildingConfig(storeys=(2, 2), flats_per_floor=(1, 1), density=400.0))
    path = tmp_path_factory.mktemp("building") / "two.ply"
    write_ply(path, building.points.astype(np.float32))
    return path, building


def test_a_one_storey_scan_is_preprocessed_as_before():
    whole = preprocess_file(EXAMPLE_SCAN)
    (storey,) = preprocess_storeys(EXAMPLE_SCAN).results
    np.testing.assert_array_equal(storey.density, whole.density)
    np.testing.assert_array_equal(storey.height, whole.height)
    assert storey.transform == whole.transform
    assert storey.evidence.faces == whole.evidence.faces
    assert storey.meta["storey"]["index"] == 0 and len(storey.meta["storeys"]) == 1
    with pytest.raises(UsageError, match="one storey"):
        preprocess_storeys(EXAMPLE_SCAN, storey=1)


def test_each_storey_is_predicted_and_written_with_its_storey(two_storeys, rectangle_checkpoint, tmp_path):
    scan, building = two_storeys
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, "cpu")
    outputs = [tmp_path / "plan.geojson", tmp_path / "plan.svg", tmp_path / "plan.dxf", tmp_path / "plan.ifc"]
    options = PredictOptions(device="cpu", plan=PlanConfig(views=1))
    result = predict_file(scan, outputs, tmp_path / "plan.png", options, predictor)

    assert [p.floorplan.storey for p in result.predictions] == [0, 1] and not result.failed
    for prediction, truth in zip(result.predictions, building.storeys):
        levels = prediction.floorplan.levels
        assert levels.floor_z == pytest.approx(truth.floor_z + building.translation[2], abs=0.05)
        assert levels.ceiling_z == pytest.approx(truth.ceiling_z + building.translation[2], abs=0.05)
    names = sorted(path.name for path in result.written)
    assert names == ["plan.dxf", "plan.geojson", "plan.ifc", "plan.storey-0.png", "plan.storey-0.svg",
                     "plan.storey-1.png", "plan.storey-1.svg"]
    import ezdxf
    import ifcopenshell

    layers = {entity.dxf.layer for entity in ezdxf.readfile(tmp_path / "plan.dxf").modelspace()}
    assert {"S0-A-AREA", "S1-A-AREA", "S0-A-WALL", "S1-A-WALL"} <= layers and "A-AREA" not in layers
    model = ifcopenshell.open(str(tmp_path / "plan.ifc"))
    elevations = sorted(storey.Elevation for storey in model.by_type("IfcBuildingStorey"))
    assert elevations == pytest.approx([p.floorplan.levels.floor_z for p in result.predictions], abs=1e-6)

    data = json.loads((tmp_path / "plan.geojson").read_text())
    assert [s["index"] for s in data["frinet"]["storeys"]] == [0, 1]
    assert {f["properties"]["storey"] for f in data["features"]} == {0, 1}
    plans = read_storeys(tmp_path / "plan.geojson")
    assert [p.storey for p in plans] == [0, 1]
    for plan, prediction in zip(plans, result.predictions):
        assert len(plan.rooms) == len(prediction.floorplan.rooms)
        assert plan.transform == prediction.floorplan.transform


def test_one_storey_of_a_building_alone(two_storeys, rectangle_checkpoint, tmp_path):
    scan, _ = two_storeys
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, "cpu")
    options = PredictOptions(device="cpu", plan=PlanConfig(views=1), storey=1)
    result = predict_file(scan, [tmp_path / "upper.geojson"], None, options, predictor)
    assert [p.floorplan.storey for p in result.predictions] == [1]
    (plan,) = read_storeys(tmp_path / "upper.geojson")
    assert plan.storey == 1
    with pytest.raises(UsageError, match="2 storeys"):
        predict_file(scan, [tmp_path / "x.geojson"], None, PredictOptions(device="cpu", storey=2), predictor)
    assert not (tmp_path / "x.geojson").exists()
