"""The bundled example and model: what `make demo` relies on, checked as behaviour."""

import shutil
from pathlib import Path

import ezdxf
import numpy as np
import pytest
from shapely import Polygon

from frinet_cli.core import ImageTransform
from frinet_cli.evaluation.runner import evaluate_predictions
from frinet_cli.inference import Predictor, bundled_checkpoint
from frinet_cli.writers import read_geojson, write_dxf

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_example_plan_is_the_scans_ground_truth_and_exports_cleanly(tmp_path):
    plan = read_geojson(EXAMPLES / "plan.geojson")
    assert len(plan.rooms) == 8 and plan.units == "m"
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "plan.dxf"))
    assert doc.header["$INSUNITS"] == 6 and not doc.audit().has_errors


def test_ground_truth_plan_scores_perfectly_on_the_example_dataset(tmp_path):
    predictions = tmp_path / "predictions"
    predictions.mkdir()
    shutil.copy(EXAMPLES / "plan.geojson", predictions / "00000.geojson")
    result = evaluate_predictions("synthetic", EXAMPLES / "dataset", predictions, split="test")
    summary = result.all_scenes
    assert summary.n_scenes == 1
    assert (summary.room.f1, summary.corner.f1, summary.angle.f1) == (1.0, 1.0, 1.0)


@pytest.mark.skipif(bundled_checkpoint() is None, reason="this build has no bundled model")
def test_bundled_model_predicts_rooms_inside_the_example_scan():
    from frinet_cli.data.folders import read_gray

    root = EXAMPLES / "dataset"
    transform = ImageTransform.from_json((root / "transforms" / "test" / "00000.json").read_text())
    density, height = read_gray(root / "test" / "00000.png"), read_gray(root / "height" / "test" / "00000.png")
    predictor = Predictor.from_checkpoint(device="cpu")
    image = np.maximum(density, height)[None] if predictor.input_channels == 1 else np.stack([density, height])
    plan = predictor.predict_image(image, transform).floorplan
    assert plan.rooms, "the bundled model found no room in the bundled example"
    extent = Polygon(transform.pixel_to_world(np.array([[-0.5, -0.5], [255.5, -0.5], [255.5, 255.5], [-0.5, 255.5]])))
    assert all(room.polygon.within(extent) for room in plan.rooms)
    for a in plan.rooms:
        for b in plan.rooms:
            if a is not b:
                assert a.polygon.intersection(b.polygon).area < 1e-6  # rooms never overlap
