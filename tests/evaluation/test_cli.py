"""``frinet evaluate`` end to end: table, --json, --report, and the one-line errors."""

from __future__ import annotations

import json
import sys

import pytest

from frinet_cli.cli import app
from frinet_cli.commands.common import run_guarded

ROOM_1 = [[20, 20], [120, 20], [120, 200], [20, 200]]
ROOM_2 = [[126, 20], [230, 20], [230, 200], [126, 200]]


def _run(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["frinet", *map(str, args)])
    code = run_guarded(app)
    out, err = capsys.readouterr()
    return code, out, err


def test_synthetic_predictions_table_json_and_report(tmp_path, monkeypatch, capsys, coco_dataset,
                                                     predictions_folder):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1, ROOM_2], 2: [ROOM_1]})
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1, ROOM_2]})
    code, out, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", data,
                          "--predictions", preds, "--json", tmp_path / "scores.json", "--report", tmp_path / "rep")
    assert code == 0, err
    assert "official" in out and "all scenes" in out and "no prediction (1): 00002" in out
    scores = json.loads((tmp_path / "scores.json").read_text())
    assert scores["official"]["room"]["f1"] == 1.0 and scores["all_scenes"]["room"]["f1"] == 0.5
    assert scores["missing"] == [2] and len(scores["scenes"]) == 2
    assert (tmp_path / "rep" / "index.html").is_file()


def test_the_unmatched_rooms_are_sorted_by_kind(tmp_path, monkeypatch, capsys, coco_dataset, predictions_folder):
    beyond = [[20, 210], [120, 210], [120, 250], [20, 250]]  # under the building's south wall and past it
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1, ROOM_2]})
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1, beyond]})
    code, out, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", data,
                          "--predictions", preds, "--json", tmp_path / "scores.json")
    assert code == 0, err
    assert "rooms not matched: GT: 1 missed; predictions: 1 outside" in out
    errors = json.loads((tmp_path / "scores.json").read_text())["room_errors"]
    assert errors["gt"]["matched"] == errors["predictions"]["matched"] == 1


def test_structured3d_without_data_explains_where_to_get_it(tmp_path, monkeypatch, capsys):
    code, out, err = _run(monkeypatch, capsys, "evaluate", "-d", "structured3d", "--predictions", tmp_path)
    assert code == 2  # a missing option is a usage error
    assert "annotation_3d.json" in err and "montefloor_data" in err and "Traceback" not in err


def test_exactly_one_source(tmp_path, monkeypatch, capsys):
    extra = ["--predictions", "p", "--checkpoint", "c"]
    code, _, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", tmp_path, *extra)
    assert code == 2 and "exactly one of --predictions" in err


def test_no_source_without_a_bundled_model_is_a_usage_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("frinet_cli.inference.bundled_checkpoint", lambda: None)
    code, _, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", tmp_path)
    assert code == 2 and "no bundled model" in err


def test_unwritable_json_fails_before_scoring(tmp_path, monkeypatch, capsys, coco_dataset, predictions_folder):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1]})
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1]})
    code, _, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", data,
                        "--predictions", preds, "--json", tmp_path / "no" / "scores.json")
    assert code == 1 and "does not exist" in err
    assert not (tmp_path / "no").exists()


def test_every_scene_failing_is_an_error(tmp_path, monkeypatch, capsys, coco_dataset):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1]})
    preds = tmp_path / "preds"
    preds.mkdir()
    (preds / "00001.json").write_text("[]")
    code, _, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", data, "--predictions", preds)
    assert code == 1 and "no scene could be scored" in err


def test_checkpoint_run_from_the_command_line(tmp_path, monkeypatch, capsys, coco_dataset, rectangle_checkpoint,
                                              rect_px):
    pytest.importorskip("frinet_cli.inference")
    x0, y0, x1, y1 = rect_px
    data = coco_dataset(tmp_path / "data", {1: [[[x0, y0], [x1, y0], [x1, y1], [x0, y1]]]})
    code, out, err = _run(monkeypatch, capsys, "evaluate", "-d", "synthetic", "--data-root", data,
                          "--checkpoint", rectangle_checkpoint, "--device", "cpu",
                          "--save-predictions", tmp_path / "saved")
    assert code == 0, err
    assert "inference: median" in out and (tmp_path / "saved" / "00001.json").is_file()
