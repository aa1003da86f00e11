"""Scoring whole splits: saved predictions, a predictor, missing / failed / excluded scenes."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import ConfigError, InputError
from frinet_cli.evaluation.runner import evaluate_predictions, evaluate_predictor
from frinet_cli.inference import Prediction
from frinet_cli.writers.geojson import write_geojson

ROOM_1 = [[20, 20], [120, 20], [120, 200], [20, 200]]
ROOM_2 = [[126, 20], [230, 20], [230, 200], [126, 200]]
OUTLINE = [[14, 14], [236, 14], [236, 206], [14, 206]]
TRANSFORM = ImageTransform(256, 256, 25.0, 25.0, 128.0, 128.0, yaw=0.4)  # 4 cm per pixel


@pytest.fixture
def synthetic(tmp_path, coco_dataset):
    scenes = {1: [ROOM_1, ROOM_2], 2: [ROOM_1], 3: [ROOM_2]}
    return coco_dataset(tmp_path / "data", scenes, transforms={i: TRANSFORM for i in scenes})


def test_missing_and_failed_scenes_are_listed_and_count_as_zero_in_the_second_line(tmp_path, synthetic,
                                                                                   predictions_folder):
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1, ROOM_2]})
    (preds / "00003.json").write_text("{not json")
    result = evaluate_predictions("synthetic", synthetic, preds)
    assert [s.scene_id for s in result.missing] == [2]
    assert [s.scene_id for s in result.failed] == [3] and "00003.json" in result.failed[0].reason
    assert (result.official.n_scenes, result.official.corner.f1) == (1, 1.0)
    assert result.all_scenes.n_scenes == 3
    assert result.all_scenes.room.precision == pytest.approx(1 / 3)
    data = result.to_dict()
    assert data["missing"] == [2] and data["failed"][0]["scene_id"] == 3
    json.dumps(data)  # everything is JSON-able


def test_corner_errors_in_centimetres_use_the_transform(tmp_path, synthetic, predictions_folder):
    moved = [list(v) for v in ROOM_1]
    moved[2] = [123, 204]  # 3, 4 px -> 5 px -> 20 cm at 25 px/m (the yaw does not change lengths)
    preds = predictions_folder(tmp_path / "preds", {2: [moved]})
    result = evaluate_predictions("synthetic", synthetic, preds)
    record = next(s for s in result.scored if s.scene_id == 2)
    assert sorted(record.corner_errors_cm.round(9).tolist()) == [0, 0, 0, 20]
    assert result.corner_error_cm()["max"] == pytest.approx(20.0)


def test_geojson_plans_are_mapped_to_pixels(tmp_path, synthetic):
    preds = tmp_path / "preds"
    preds.mkdir()
    world = TRANSFORM.pixel_to_world(np.array(ROOM_1, float))
    ring = world.tolist() + [world[0].tolist()]
    feature = {"type": "Feature", "properties": {"id": 0}, "geometry": {"type": "Polygon", "coordinates": [ring]}}
    door = {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": ring[:2]}}
    plan = {"type": "FeatureCollection", "features": [feature, door]}
    (preds / "00002.geojson").write_text(json.dumps(plan))  # no transform inside: the sidecar is used
    plan["frinet"] = {"units": "m", "transform": TRANSFORM.to_dict()}
    (preds / "00003.geojson").write_text(json.dumps(plan))
    write_geojson(Floorplan(rooms=[], transform=TRANSFORM), preds / "00001.geojson")  # a plan with no room
    result = evaluate_predictions("synthetic", synthetic, preds)
    by_id = {s.scene_id: s for s in result.scored}
    assert sorted(map(tuple, by_id[2].metrics.pred_polygons[0].tolist())) == sorted(map(tuple, ROOM_1))
    assert by_id[3].metrics.room_tp == 0  # ROOM_1 does not match scene 3's ROOM_2
    assert by_id[1].metrics.n_pred == 0 and by_id[1].metrics.room_recall == 0  # scored as zero, not failed


def test_structured3d_excludes_the_nine_scenes(tmp_path, s3d_scene, predictions_folder):
    for scene_id in (3250, 3261):
        s3d_scene(tmp_path / "gt", scene_id, [ROOM_1, ROOM_2], OUTLINE)
    preds = predictions_folder(tmp_path / "preds", {3250: [ROOM_1, ROOM_2], 3261: [ROOM_1]})
    result = evaluate_predictions("structured3d", tmp_path / "gt", preds)
    assert [s.scene_id for s in result.scenes] == [3250]
    assert result.excluded == [3261] and result.unused_predictions == [3261]
    assert result.official.angle.f1 == 1.0
    assert len(result.absent_groundtruth) == 248


def test_a_folder_without_any_scene_of_the_split_is_an_error(tmp_path, synthetic, predictions_folder):
    preds = predictions_folder(tmp_path / "preds", {99: [ROOM_1]})
    with pytest.raises(InputError, match="no prediction file for any of the 3 scenes"):
        evaluate_predictions("synthetic", synthetic, preds)
    (preds / "99.json").write_text("{}")
    with pytest.raises(InputError, match="two prediction files"):
        evaluate_predictions("synthetic", synthetic, preds)


def test_bad_room_lists_fail_only_their_scene(tmp_path, synthetic, predictions_folder):
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1, ROOM_2]})
    (preds / "00002.json").write_text(json.dumps({"rooms": [[[1, 2], [3]]]}))
    (preds / "00003.json").write_text(json.dumps({"polygons": []}))
    result = evaluate_predictions("synthetic", synthetic, preds)
    reasons = {s.scene_id: s.reason for s in result.failed}
    assert "room 0" in reasons[2] and '"rooms"' in reasons[3]


class FakePredictor:
    """Stands in for frinet_cli.inference.Predictor: returns the GT of the scene the image belongs to."""

    def __init__(self, answers, input_channels=1, fail_on=(), uses_height=True):
        self.answers, self.input_channels, self.fail_on, self.seen = answers, input_channels, fail_on, []
        self.uses_height = uses_height

    def predict_image(self, image, transform):
        self.seen.append((image.shape, image.dtype, float(image.min()), float(image.max()), transform))
        index = len(self.seen)
        if index in self.fail_on:
            raise RuntimeError("CUDA out of memory")
        pixels = [np.array(p, float) for p in self.answers[index]]
        rooms = [Room.from_coords(transform.pixel_to_world(p) if transform else p, id=i) for i, p in enumerate(pixels)]
        return Prediction(Floorplan(rooms, transform=transform), pixels, {})

    def other_views(self, image, transform, views):
        return []


def test_predictor_path_builds_inputs_scores_and_saves(tmp_path, coco_dataset):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1], 2: [ROOM_2]}, transforms={1: TRANSFORM}, heights=True)
    fake = FakePredictor({1: [ROOM_1], 2: [ROOM_2]})
    result = evaluate_predictor(fake, "synthetic", data, save_predictions=tmp_path / "saved")
    assert result.official.room.f1 == 1.0 and result.inference_seconds()["n"] == 2
    shape, dtype, low, high, transform = fake.seen[0]
    assert (shape, dtype, transform) == ((1, 256, 256), np.float32, TRANSFORM)
    assert low == pytest.approx(40 / 255) and high == pytest.approx(200 / 255)  # max(density, height)
    again = evaluate_predictions("synthetic", data, tmp_path / "saved")
    assert again.official == result.official

    two = FakePredictor({1: [ROOM_1], 2: [ROOM_2]}, input_channels=2, fail_on=(2,))
    result = evaluate_predictor(two, "synthetic", data)
    assert two.seen[0][0] == (2, 256, 256)
    assert [s.scene_id for s in result.failed] == [2] and "CUDA out of memory" in result.failed[0].reason
    with pytest.raises(ConfigError):
        evaluate_predictor(FakePredictor({}, input_channels=3), "synthetic", data)


def test_density_only_model_gets_density_alone(tmp_path, coco_dataset):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1]}, heights=True)
    fake = FakePredictor({1: [ROOM_1]}, uses_height=False)
    evaluate_predictor(fake, "synthetic", data)
    shape, _, low, high, _ = fake.seen[0]
    assert shape == (1, 256, 256) and low == 0.0 and high == pytest.approx(200 / 255)  # no height floor of 40


def test_two_channel_model_without_height_maps_fails_the_scenes(tmp_path, coco_dataset):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1]})
    result = evaluate_predictor(FakePredictor({1: [ROOM_1]}, input_channels=2), "synthetic", data)
    assert "wall-height map" in result.failed[0].reason


@pytest.mark.skipif(importlib.util.find_spec("frinet_cli.inference") is None,
                    reason="frinet_cli.inference (the lead's Predictor) is not in this build yet")
def test_checkpoint_path_runs_the_real_predictor(tmp_path, coco_dataset, rectangle_checkpoint, rect_px):
    from frinet_cli.evaluation.runner import evaluate_checkpoint

    x0, y0, x1, y1 = rect_px  # the hand-set model of tests/conftest.py always predicts this rectangle
    data = coco_dataset(tmp_path / "data", {1: [[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]], 2: [ROOM_1]},
                        transforms={1: TRANSFORM})
    result = evaluate_checkpoint(rectangle_checkpoint, "synthetic", data, device="cpu")
    by_id = {s.scene_id: s for s in result.scored}
    assert by_id[1].metrics.values()["corner_rec"] == 1.0 and by_id[1].metrics.room_tp == 1
    assert by_id[2].metrics.room_tp == 0
    assert result.source == str(rectangle_checkpoint) and result.inference_seconds()["n"] == 2
    with pytest.raises(InputError, match="checkpoint not found"):
        evaluate_checkpoint(tmp_path / "none.pt", "synthetic", data)
