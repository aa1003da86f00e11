"""``frinet train`` end to end on a tiny COCO-layout dataset written by the test."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch
from PIL import Image

from frinet_cli.checkpoints import load_checkpoint
from frinet_cli.data.coco import CocoImage, write_coco
from frinet_cli.training.run_log import read_records


def frinet(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "frinet_cli.cli", *map(str, args)], capture_output=True,
                          text=True, **kwargs)


def rooms_of(index: int) -> list[np.ndarray]:
    def r(x0, y0, x1, y1):
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)

    plans = [[r(20, 20, 60, 100), r(62, 20, 108, 100)], [r(16, 16, 110, 60), r(16, 62, 110, 112)]]
    return plans[index % 2]


def write_split(root, split: str, count: int) -> None:
    (root / split).mkdir(parents=True)
    images = []
    for i in range(count):
        rooms = rooms_of(i)
        image = np.zeros((128, 128), dtype=np.uint8)
        for room in rooms:  # walls: bright outlines
            x0, y0 = room.min(0).astype(int)
            x1, y1 = room.max(0).astype(int)
            image[y0:y1 + 1, [x0, x1]] = 255
            image[[y0, y1], x0:x1 + 1] = 255
        name = f"{i:05d}.png"
        Image.fromarray(image).save(root / split / name)
        images.append(CocoImage(image_id=i, file_name=name, width=128, height=128, rooms=rooms,
                                categories=[2] * len(rooms)))
    (root / "annotations").mkdir(exist_ok=True)
    write_coco(root / "annotations" / f"{split}.json", images)


@pytest.fixture
def dataset(tmp_path):
    root = tmp_path / "data"
    write_split(root, "train", 4)
    write_split(root, "val", 2)
    return root


def test_killed_run_resumes_trains_all_phases_and_the_checkpoint_loads(dataset, tmp_path):
    out = tmp_path / "run"
    args = ["train", "--data", dataset, "--preset", "cpu", "--out", out, "--batch-size", "2", "--workers", "0",
            "--epochs", "200", "--time-budget-min", "0", "--log-every", "1"]
    process = subprocess.Popen([sys.executable, "-m", "frinet_cli.cli", *map(str, args)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out / "last.pt").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    process.send_signal(signal.SIGKILL)
    process.wait()
    saved = json.loads(torch.load(out / "last.pt", weights_only=True)["training"]["state"])
    assert saved["phase_index"] == 0 and saved["step"] >= 2
    resume = ["train", "--data", dataset, "--out", out, "--resume", "--phase-minutes", "0.02,0.01,0.01"]
    result = frinet(*resume)
    assert result.returncode == 0, result.stderr
    # One record per step, none lost or repeated across the kill; training went on past it.
    _, _, state = load_checkpoint(out / "last.pt")
    final = json.loads(state["training"]["state"])
    assert final["phases_done"] == [0, 1, 2] and final["step"] > saved["step"]
    train_steps = [r["step"] for r in read_records(out / "metrics.jsonl") if r["type"] == "train"]
    assert train_steps == list(range(1, final["step"] + 1))
    model, config, _ = load_checkpoint(out / "best.pt")
    assert config.name == "cpu" and model.phase == {"lines": "all", "union": "hard"}
    assert config.train.batch_size == 2  # the resumed run kept the run's own config
    validated = {r["phase"] for r in read_records(out / "metrics.jsonl") if r["type"] == "val"}
    assert validated == {0, 1, 2}
    again = frinet("train", "--data", dataset, "--preset", "cpu", "--out", out, "--batch-size", "2")
    assert again.returncode == 2 and "--resume" in again.stderr


def test_random_queries_train_on_fresh_points_and_validate_on_the_grid(dataset):
    import dataclasses

    from frinet_cli.model.config import get_preset
    from frinet_cli.training.datasets import training_datasets

    preset = get_preset("cpu")
    preset = dataclasses.replace(preset, train=dataclasses.replace(preset.train, query="random", augment=False))
    train_set, val_set, _ = training_datasets(dataset, preset)
    first, again = train_set[0]["query"], train_set[0]["query"]
    assert first.shape == (preset.train.grid_size**2, 2) and not torch.equal(first, again)
    assert torch.equal(val_set[0]["query"], val_set[0]["query"])  # the fixed grid


def test_a_new_run_starts_from_a_checkpoint_on_two_folders_validating_on_the_first(dataset, tmp_path):
    first = tmp_path / "first"
    base = ["--preset", "cpu", "--batch-size", "2", "--workers", "0", "--epochs", "1", "--time-budget-min", "0"]
    result = frinet("train", "--data", dataset, "--out", first, *base)
    assert result.returncode == 0, result.stderr
    started, _, _ = load_checkpoint(first / "best.pt")
    second_data = tmp_path / "more"
    write_split(second_data, "train", 2)  # no val split: validation stays on the first folder's
    out = tmp_path / "continued"
    result = frinet("train", "--data", dataset, "--data", second_data, "--out", out, "--init", first / "best.pt",
                    "--phases", "2", *base, "--epochs", "0", "--warmup-steps", "300")
    assert result.returncode == 0, result.stderr
    stored = json.loads((out / "config.json").read_text())["train"]["phases"]
    assert [p["warmup_steps"] for p in stored] == [300, 300, 300]
    assert "on 6 images (2 for validation)" in " ".join(result.stderr.split())
    continued, _, _ = load_checkpoint(out / "phase2.pt")
    # Zero epochs: the new run's weights are exactly the checkpoint's (random init would differ).
    assert all(torch.equal(a, b) for a, b in zip(started.state_dict().values(), continued.state_dict().values()))
    larger = tmp_path / "larger"
    result = frinet("train", "--data", dataset, "--out", larger, "--init", first / "best.pt", "--phases", "2",
                    *base, "--epochs", "0", "--image-size", "256")
    assert result.returncode == 0, result.stderr
    grown, grown_config, _ = load_checkpoint(larger / "phase2.pt")
    assert grown_config.model.image_size == 256 and started.config.image_size == 128
    assert all(torch.equal(a, b) for a, b in zip(started.state_dict().values(), grown.state_dict().values()))
    resized = frinet("train", "--data", dataset, "--out", larger, "--image-size", "128", "--resume")
    assert resized.returncode == 2 and "--image-size" in resized.stderr
    blocks = tmp_path / "blocks"
    result = frinet("train", "--data", dataset, "--out", blocks, "--init", first / "best.pt", "--phases", "2",
                    *base, "--epochs", "0", "--image-size", "256", "--space-to-depth", "2")
    assert result.returncode == 0, result.stderr
    _, blocks_config, _ = load_checkpoint(blocks / "phase2.pt")
    assert (blocks_config.model.image_size, blocks_config.model.space_to_depth) == (256, 2)
    odd = frinet("train", "--data", dataset, "--out", tmp_path / "odd", "--init", first / "best.pt",
                 "--phases", "2", *base, "--image-size", "256", "--space-to-depth", "3")
    assert odd.returncode != 0 and "space_to_depth" in odd.stderr and "Traceback" not in odd.stderr
    clash = frinet("train", "--data", dataset, "--out", out, "--init", first / "best.pt", "--resume")
    assert clash.returncode == 2 and "--init" in clash.stderr
    rewarm = frinet("train", "--data", dataset, "--out", out, "--warmup-steps", "10", "--resume")
    assert rewarm.returncode == 2 and "--warmup-steps" in rewarm.stderr
    axis_again = frinet("train", "--data", dataset, "--out", tmp_path / "axis", "--init", first / "best.pt",
                        "--phases", "0", *base)
    assert axis_again.returncode != 0 and "Traceback" not in axis_again.stderr
