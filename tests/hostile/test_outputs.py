"""Where outputs cannot go: a full disk (simulated), a folder in place of the file, a file in place of a
folder, a folder without write permission. No command may leave a partial file or a temporary behind."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest


@pytest.mark.parametrize("fmt", ["dxf", "svg", "geojson"])
@pytest.mark.parametrize("units", ["m", "mm"])
def test_export_on_a_full_disk(refused, plan_file, tmp_path, fmt, units, disk_full):
    out = tmp_path / f"plan-out.{fmt}"
    refused(1, ["export", plan_file, "-f", fmt, "--out", out, "--out-units", units],
            f"error: {out}: cannot be written (no space left on the device)")


def test_predict_on_a_full_disk(refused, npz_file, rectangle_checkpoint, tmp_path, disk_full):
    out = tmp_path / "plan.geojson"
    refused(1, ["predict", npz_file, "--checkpoint", rectangle_checkpoint, "--out", out, "--out-units", "mm"],
            f"error: {out}: cannot be written (no space left on the device)")


@pytest.fixture
def scan(tmp_path):
    from frinet_cli.synth.ply import write_ply

    rng = np.random.default_rng(0)
    return write_ply(tmp_path / "scan.ply", np.c_[rng.random((8000, 2)) * [5.0, 4.0], rng.random(8000) * 2.6])


def test_preprocess_on_a_full_disk(refused, scan, tmp_path, disk_full):
    out = tmp_path / "scan.frinet.npz"
    refused(1, ["preprocess", scan, "--out", out, "--size", "64", "--allow-no-walls", "--units", "m"],
            f"error: {out}: cannot be written (no space left on the device)")


@pytest.fixture
def predictions(tmp_path):
    preds = tmp_path / "preds"
    preds.mkdir()
    (preds / "00001.json").write_text(json.dumps({"rooms": [[[40, 60], [180, 60], [180, 150], [40, 150]]]}))
    return preds


def test_evaluate_json_on_a_full_disk(refused, coco_root, predictions, tmp_path, disk_full):
    out = tmp_path / "scores.json"
    args = ["-q", "evaluate", "-d", "synthetic", "--data-root", coco_root, "--split", "test",
            "--predictions", predictions, "--json", out]
    refused(1, args, f"error: {out}: cannot be written (no space left on the device)")


@pytest.mark.parametrize("command", ["export", "predict", "evaluate"])
def test_output_is_a_folder_or_under_a_file(refused, plan_file, npz_file, rectangle_checkpoint, coco_root, tmp_path,
                                            command):
    def args(out):
        if command == "export":
            return ["export", plan_file, "-f", "dxf", "--out", out]
        if command == "predict":
            return ["predict", npz_file, "--checkpoint", rectangle_checkpoint, "--out", out]
        return ["evaluate", "-d", "synthetic", "--data-root", coco_root, "--split", "test",
                "--checkpoint", rectangle_checkpoint, "--json", out]

    folder = tmp_path / "plan.dxf" if command != "evaluate" else tmp_path / "scores.json"
    folder.mkdir()
    refused(1, args(folder), f"error: {folder}: output path is a folder")
    (tmp_path / "notes.txt").write_text("a file")
    under = tmp_path / "notes.txt" / folder.name
    refused(1, args(under), f"cannot be written: {tmp_path / 'notes.txt'} is a file, not a folder")
    refused(1, args(tmp_path / "absent" / folder.name), "does not exist")


@pytest.mark.parametrize("command", ["synth", "preprocess", "predict", "train"])
def test_output_folder_is_a_file_or_under_one(refused, npz_file, coco_root, tmp_path, rectangle_checkpoint, command):
    (tmp_path / "notes.txt").write_text("a file")
    (coco_root / "annotations" / "train.json").write_text("{}")
    scans = tmp_path / "scans"
    scans.mkdir()
    scans.joinpath("a.ply").write_bytes(b"ply\n")
    npz_folder = tmp_path / "npz"
    npz_folder.mkdir()
    npz_folder.joinpath("a.frinet.npz").write_bytes(npz_file.read_bytes())

    def args(out):
        return {
            "synth": ["synth", out, "--count", "1", "--no-images"],
            "preprocess": ["preprocess", scans, "--out", out],
            "predict": ["predict", npz_folder, "--checkpoint", rectangle_checkpoint, "--out-dir", out],
            "train": ["train", "--data", coco_root, "--out", out],
        }[command]

    refused(1, args(tmp_path / "notes.txt"), "exists and is not a folder")
    refused(1, args(tmp_path / "notes.txt" / "out"), f"cannot be created: {tmp_path / 'notes.txt'} is a file")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes anywhere")
def test_output_folder_without_write_permission(refused, plan_file, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        refused(1, ["export", plan_file, "-f", "svg", "--out", locked / "plan.svg"], "is not writable")
    finally:
        locked.chmod(0o700)
