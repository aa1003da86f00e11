"""Broken, foreign and hostile checkpoints, given to every command that loads one (predict, evaluate,
train --resume): each is refused before a model is built, without running a byte of pickled code."""

from __future__ import annotations

import io
import pickle
import zipfile

import numpy as np
import pytest


class Payload:
    """Unpickling this calls print: a checkpoint that holds it must never be unpickled."""

    def __reduce__(self):
        return (print, ("PWNED",))


def zip_bytes(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def torch_bytes(obj) -> bytes:
    import torch

    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def other_architecture(valid: bytes) -> bytes:
    """A frinet checkpoint whose config says another model than its weights are for."""
    import json

    import torch

    payload = torch.load(io.BytesIO(valid), weights_only=True)
    config = json.loads(payload["config"])
    config["model"]["d_model"] *= 2
    payload["config"] = json.dumps(config)
    return torch_bytes(payload)


CHECKPOINTS = {
    "empty": (lambda valid: b"", "checkpoint is empty"),
    "random bytes": (lambda valid: np.random.default_rng(0).bytes(4096), "not a PyTorch file"),
    "bare pickle payload": (lambda valid: pickle.dumps({"model": Payload()}), "not a PyTorch file"),
    "pickle payload in a torch archive": (lambda valid: torch_bytes({"model": Payload()}), "refused to load"),
    "truncated": (lambda valid: valid[: len(valid) // 2], "damaged or truncated zip archive"),
    "zip of something else": (lambda valid: zip_bytes({"readme.txt": b"hello"}), "not one written by torch.save"),
    "foreign state dict": (lambda valid: torch_bytes({"conv1.weight": [0.0, 0.0]}), "not a frinet checkpoint"),
    "another architecture": (other_architecture, "weights do not fit"),
}


def command_line(command: str, checkpoint, tmp_path, npz_file, coco_root):
    if command == "predict":
        return ["predict", npz_file, "--checkpoint", checkpoint, "--out", tmp_path / "plan.dxf"]
    if command == "evaluate":
        return ["evaluate", "-d", "synthetic", "--data-root", coco_root, "--split", "test", "--checkpoint", checkpoint,
                "--json", tmp_path / "scores.json", "--device", "cpu"]
    return ["train", "--data", coco_root, "--out", checkpoint.parent, "--resume"]


@pytest.mark.parametrize("command", ["predict", "evaluate", "train"])
@pytest.mark.parametrize("case", sorted(CHECKPOINTS))
def test_bad_checkpoint(refused, frinet, tmp_path, rectangle_checkpoint, npz_file, coco_root, capsys, command, case):
    if command == "train" and case == "another architecture":
        pytest.skip("train reads only the config before its dataset; the weights are checked when they load")
    make, reason = CHECKPOINTS[case]
    checkpoint = tmp_path / "run" / "last.pt"
    checkpoint.parent.mkdir()
    checkpoint.write_bytes(make(rectangle_checkpoint.read_bytes()))
    (coco_root / "annotations" / "train.json").write_text((coco_root / "annotations" / "test.json").read_text())
    args = command_line(command, checkpoint, tmp_path, npz_file, coco_root)
    line = refused(1, args, f"error: {checkpoint}: ", reason)
    assert "PWNED" not in line


@pytest.mark.parametrize("command", ["predict", "evaluate"])
def test_checkpoint_folder_or_missing(refused, tmp_path, npz_file, coco_root, command):
    folder = tmp_path / "model.pt"
    folder.mkdir()
    refused(1, command_line(command, folder, tmp_path, npz_file, coco_root), "checkpoint is a folder, not a file")
    absent = tmp_path / "absent.pt"
    refused(1, command_line(command, absent, tmp_path, npz_file, coco_root), "checkpoint does not exist")


def test_backbone_weights_missing(refused, tmp_path, coco_root):
    (coco_root / "annotations" / "train.json").write_text("{}")
    refused(1, ["train", "--data", coco_root, "--out", tmp_path / "run", "--backbone-weights", tmp_path / "r18.pth"],
            "backbone weights does not exist")
