"""Broken data roots, COCO annotations, Structured3D annotations and transform sidecars, given to
``frinet evaluate`` (all three datasets) and ``frinet train``: refused before any model runs."""

from __future__ import annotations

import json

import pytest

COCO_FILES = {
    "not json": ("annotations/test.json", b"{images: []}", "annotation file is not JSON"),
    "truncated": ("annotations/test.json", b'{"images": [{"id": 1, "file_na', "annotation file is not JSON"),
    "not utf-8": ("annotations/test.json", b"\xff\xfe{}", "annotation file is not UTF-8 text"),
    "array": ("annotations/test.json", b"[]", "not a COCO file: no 'images' list"),
    "no images": ("annotations/test.json", b'{"annotations": []}', "not a COCO file"),
    "image without id": ("annotations/test.json", b'{"images": [{"file_name": "a.png"}]}', "needs an integer 'id'"),
    "nan segmentation": ("annotations/test.json",
                         b'{"images": [{"id": 1, "file_name": "00001.png"}], "annotations": [{"image_id": 1, '
                         b'"category_id": 2, "segmentation": [[0, 0, NaN, 0, 5, 5]]}]}', "NaN is not a JSON number"),
    "odd segmentation": ("annotations/test.json",
                         b'{"images": [{"id": 1, "file_name": "00001.png"}], "annotations": [{"image_id": 1, '
                         b'"category_id": 2, "segmentation": [[0, 0, 5]]}]}', "even number of x, y values"),
    "transform sidecar not json": ("transforms/test/00001.json", b"scale: 2", "image transform is not JSON"),
    "transform sidecar missing members": ("transforms/test/00001.json", b'{"width": 256}', "(no 'height')"),
    "transform sidecar wrong members": ("transforms/test/00001.json",
                                        b'{"width": "wide", "height": 256, "scale_x": 1, "scale_y": 1, "offset_x": 0, '
                                        b'"offset_y": 0}', "its members must be numbers"),
    "transform sidecar array": ("transforms/test/00001.json", b"[1, 2]", "image transform must be a JSON object"),
}


@pytest.mark.parametrize("dataset", ["synthetic", "scenecad"])
@pytest.mark.parametrize("case", sorted(COCO_FILES))
def test_garbage_coco_dataset(refused, coco_root, dataset, case):
    name, content, reason = COCO_FILES[case]
    if dataset == "scenecad" and name.startswith("transforms"):
        pytest.skip("SceneCAD has no transform sidecars")
    split = "test"
    (coco_root / name).write_bytes(content)
    # No --predictions and no --checkpoint: the bundled model would run, but not before the data is checked.
    refused(1, ["evaluate", "-d", dataset, "--data-root", coco_root, "--split", split], f"error: {coco_root / name}",
            reason)


@pytest.mark.parametrize("dataset", ["structured3d", "synthetic", "scenecad"])
def test_data_root_missing_empty_or_a_file(refused, tmp_path, dataset):
    base = ["evaluate", "-d", dataset, "--split", "test"]
    refused(1, [*base, "--data-root", tmp_path / "absent"], f"error: {tmp_path / 'absent'}: data root does not exist")
    (tmp_path / "empty").mkdir()
    refused(1, [*base, "--data-root", tmp_path / "empty"], "no ground truth for split 'test' here; expected")
    (tmp_path / "file.zip").write_bytes(b"PK\x03\x04")
    refused(1, [*base, "--data-root", tmp_path / "file.zip"], "data root is a file, not a folder")
    refused(2, base, f"--dataset {dataset} needs --data-root DIR")


S3D_ANNOTATIONS = {
    "not json": (b"\x00\x01\x02", "annotation file is not JSON"),
    "empty": (b"", "annotation file is empty"),
    "array": (b"[1]", "annotation must be a JSON object"),
    "no junctions": (b'{"planes": []}', "not a Structured3D annotation_3d.json (no 'junctions')"),
    "wrong types": (b'{"junctions": 3, "lines": [], "planes": [], "semantics": [], "planeLineMatrix": [], '
                    b'"lineJunctionMatrix": []}', "entries of the wrong type"),
}


@pytest.mark.parametrize("case", sorted(S3D_ANNOTATIONS))
def test_garbage_structured3d_annotation(refused, tmp_path, case):
    content, reason = S3D_ANNOTATIONS[case]
    scene = tmp_path / "montefloor_data" / "test" / "scene_03250"
    scene.mkdir(parents=True)
    (scene / "annotation_3d.json").write_bytes(content)
    refused(1, ["evaluate", "-d", "structured3d", "--data-root", tmp_path / "montefloor_data"],
            f"error: {scene / 'annotation_3d.json'}: ", reason)


def test_predictions_folder_is_checked(refused, coco_root, tmp_path):
    base = ["evaluate", "-d", "synthetic", "--data-root", coco_root, "--split", "test"]
    refused(1, [*base, "--predictions", tmp_path / "absent"], "predictions folder does not exist")
    (tmp_path / "preds.json").write_text("{}")
    refused(1, [*base, "--predictions", tmp_path / "preds.json"], "predictions folder is a file, not a folder")
    (tmp_path / "preds").mkdir()
    refused(1, [*base, "--predictions", tmp_path / "preds", "--report", tmp_path / "preds.json"],
            "exists and is not a folder")


def test_malformed_prediction_files_count_as_failed_scenes(frinet, coco_root, tmp_path):
    (tmp_path / "preds").mkdir()
    (tmp_path / "preds" / "00001.json").write_text(json.dumps({"rooms": [[["x", 1]]]}))
    run = frinet("evaluate", "-d", "synthetic", "--data-root", coco_root, "--split", "test",
                 "--predictions", tmp_path / "preds")
    lines = [line for line in run.err.splitlines() if line.startswith("error:")]
    assert run.code == 1 and len(lines) == 1 and "no scene could be scored (1 failed" in lines[0]
    assert "Traceback" not in run.err and len(lines[0]) < 400


TRAIN_DATA = {
    "missing": (None, "dataset folder does not exist"),
    "empty": ({}, "training annotations does not exist"),
    "annotations a folder": ({"annotations/train.json/": b""}, "training annotations is a folder, not a file"),
    "annotations empty": ({"annotations/train.json": b""}, "training annotations is empty"),
    "annotations garbage": ({"annotations/train.json": b"\x00garbage"}, "annotation file is not JSON"),
    "annotations not coco": ({"annotations/train.json": b'{"rooms": 3}'}, "not a COCO file"),
}


@pytest.mark.parametrize("case", sorted(TRAIN_DATA))
def test_train_refuses_broken_data(refused, tmp_path, case):
    files, reason = TRAIN_DATA[case]
    root = tmp_path / "data"
    for name, content in (files or {}).items():
        path = root / name
        if name.endswith("/"):
            path.mkdir(parents=True)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
    if files is not None:
        root.mkdir(exist_ok=True)
    refused(1, ["train", "--data", root, "--out", tmp_path / "run", "--epochs", "1"], reason)


def test_train_run_folder_is_a_file(refused, coco_root, tmp_path):
    (coco_root / "annotations" / "train.json").write_text("{}")
    (tmp_path / "run").write_text("not a folder")
    refused(1, ["train", "--data", coco_root, "--out", tmp_path / "run"], "output path exists and is not a folder")
