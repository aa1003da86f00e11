"""``frinet evaluate`` and ``frinet predict`` run one pipeline: the same input gives the same rooms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frinet_cli.data.folders import read_gray
from frinet_cli.errors import ConfigError
from frinet_cli.evaluation.predictions import read_prediction
from frinet_cli.evaluation.runner import evaluate_predictor
from frinet_cli.fitting.config import ImageEvidenceConfig
from frinet_cli.inference import FitMode, PlanConfig, Predictor, bundled_checkpoint
from frinet_cli.inference.pipeline import Pipeline, PredictOptions, predict_file
from frinet_cli.pointcloud.result import PreprocessResult
from frinet_cli.writers import read_geojson

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dataset"


@pytest.fixture(scope="module")
def predictor():
    if bundled_checkpoint() is None:
        pytest.skip("this build has no bundled model")
    return Predictor.from_checkpoint(None, "cpu")


@pytest.mark.parametrize("fit", [FitMode.evidence, FitMode.none])
def test_evaluate_and_predict_give_the_same_rooms(predictor, tmp_path, fit):
    # predict's own choices: evaluate scores the same rooms. The image evidence's search is timed (it stops
    # after a second with the lines it has), so on a busy machine two runs could differ: no time limit here.
    plan = PlanConfig(fit=fit, image_evidence=ImageEvidenceConfig(time_limit_s=1e9))
    saved = tmp_path / "saved"
    result = evaluate_predictor(predictor, "synthetic", EXAMPLE, split="test", save_predictions=saved, plan=plan)
    (record,) = result.scored
    evaluated = read_prediction(record.prediction_path)
    assert evaluated, "the example scene has rooms"

    # The same scene as predict's input: its two images and its transform in a .frinet.npz.
    density = read_gray(EXAMPLE / "test" / "00000.png")
    height = read_gray(EXAMPLE / "height" / "test" / "00000.png")
    scene = PreprocessResult(density, height, record.gt.transform, {}).save(tmp_path / "scene.frinet.npz")
    out = tmp_path / "plan.geojson"
    predict_file(scene, [out], None, PredictOptions(device="cpu", plan=plan), predictor)
    predicted = [record.gt.transform.world_to_pixel(room.coords) for room in read_geojson(out).rooms]

    assert len(predicted) == len(evaluated)
    for a, b in zip(predicted, evaluated):
        np.testing.assert_allclose(a, b, atol=1e-6)


def test_the_pipeline_takes_only_a_room_predictor():
    with pytest.raises(TypeError, match="RoomPredictor"):
        Pipeline(object())


def test_plan_choices_are_checked():
    assert PlanConfig(fit="cells").fit is FitMode.cells
    with pytest.raises(ConfigError):
        PlanConfig(fit="walls")
    with pytest.raises(ConfigError):
        PlanConfig(views=9)
