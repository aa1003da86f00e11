import dataclasses
import json

import pytest
import torch

from frinet_cli.checkpoints import load_checkpoint
from frinet_cli.errors import ConfigError, UsageError
from frinet_cli.training.distributed import DistContext
from frinet_cli.training.run_log import read_records
from frinet_cli.training.trainer import Reporter, Trainer, TrainOptions

CPU = DistContext(rank=0, world_size=1, device=torch.device("cpu"))


class KillAt(Reporter):
    """Raises at the given optimizer step of this session, like a kill between two checkpoints."""

    def __init__(self, step: int):
        self.step_count, self.kill = 0, step

    def step(self, loss, images_per_s, budget_left_s):
        self.step_count += 1
        if self.step_count == self.kill:
            raise KeyboardInterrupt


def train_losses(out) -> list[tuple[int, float]]:
    return [(r["step"], r["loss"]) for r in read_records(out / "metrics.jsonl") if r["type"] == "train"]


def test_tiny_model_overfits_two_scenes(tmp_path, toy):
    config = toy.preset(epochs=24)
    scenes = toy.scenes(count=2, size=64, grid=16)
    options = TrainOptions(out=tmp_path, phases=[0])
    state = Trainer(config, toy.repeated(scenes, 8), scenes, toy.collate, options, CPU).run()
    assert state.best_value >= 0.9
    model, _, extra = load_checkpoint(tmp_path / "best.pt")
    assert extra["extra"]["metrics"]["occupancy_iou"] >= 0.9
    assert model.phase == {"lines": "axis", "union": "soft"}


def test_resume_after_kills_reproduces_the_uninterrupted_run(tmp_path, toy):
    config = toy.preset(epochs=1, checkpoint_every=3)
    scenes = toy.scenes(count=4, size=64, grid=16, augment=True)
    train_set, val_set = toy.repeated(scenes, 2), toy.scenes(count=2, size=64, grid=16)
    Trainer(config, train_set, val_set, toy.collate, TrainOptions(out=tmp_path / "a"), CPU).run()
    out = tmp_path / "b"
    # Killed mid-epoch (resumes from the step-3 checkpoint), then right after the phase 0 -> 1 boundary.
    for kill in (4, 3):
        with pytest.raises(KeyboardInterrupt):
            Trainer(config, train_set, val_set, toy.collate, TrainOptions(out=out, resume=True), CPU,
                    KillAt(kill)).run()
    state = Trainer(config, train_set, val_set, toy.collate, TrainOptions(out=out, resume=True), CPU).run()
    assert state.phases_done == [0, 1, 2] and state.step == 12
    # CPU time adds up over the three sessions: the records never go back, and the run used some.
    cpu = [r["cpu_s"] for r in read_records(out / "metrics.jsonl")]
    assert cpu == sorted(cpu) and 0 < state.cpu_s
    expected, resumed = train_losses(tmp_path / "a"), train_losses(out)
    assert [s for s, _ in resumed] == list(range(1, 13))
    assert resumed == expected
    val_a = [r for r in read_records(tmp_path / "a" / "metrics.jsonl") if r["type"] == "val"]
    val_b = [r for r in read_records(out / "metrics.jsonl") if r["type"] == "val"]
    assert [v["occupancy_iou"] for v in val_a] == [v["occupancy_iou"] for v in val_b]
    final_a, _, _ = load_checkpoint(tmp_path / "a" / "phase2.pt")
    final_b, _, _ = load_checkpoint(out / "phase2.pt")
    for (name, a), (_, b) in zip(final_a.state_dict().items(), final_b.state_dict().items()):
        assert torch.equal(a, b), name


def test_warmup_raises_each_phase_rate_linearly_and_a_resumed_run_gets_the_same_rates(tmp_path, toy):
    phases = tuple(dataclasses.replace(p, warmup_steps=4, lr_drop_at=1.0) for p in toy.preset().train.phases)
    config = toy.preset(epochs=1, checkpoint_every=1, phases=phases)
    scenes = toy.scenes(count=2, size=64, grid=16)
    train_set = toy.repeated(scenes, 5)  # 5 steps per phase at batch 2
    Trainer(config, train_set, None, toy.collate, TrainOptions(out=tmp_path / "a"), CPU).run()

    def rates(out):  # each record holds the rate set for the step after it
        return [(r["phase"], r["lr"]) for r in read_records(out / "metrics.jsonl") if r["type"] == "train"]

    base_lr = config.train.lr.decoder
    # 2/4, 3/4, then full; the phase's last step reaches lr_drop_at = 1 and drops it x0.1.
    per_phase = [0.5 * base_lr, 0.75 * base_lr, base_lr, base_lr, 0.1 * base_lr]
    phases_a, rates_a = zip(*rates(tmp_path / "a"))
    assert phases_a == tuple(k for k in range(3) for _ in per_phase)
    assert rates_a == pytest.approx(per_phase * 3)
    out = tmp_path / "b"
    with pytest.raises(KeyboardInterrupt):  # killed in phase 1's warm-up
        Trainer(config, train_set, None, toy.collate, TrainOptions(out=out, resume=True), CPU, KillAt(8)).run()
    Trainer(config, train_set, None, toy.collate, TrainOptions(out=out, resume=True), CPU).run()
    assert rates(out) == rates(tmp_path / "a")
    assert train_losses(out) == train_losses(tmp_path / "a")


def test_time_budget_ends_each_phase_and_all_phases_still_run(tmp_path, toy):
    config = toy.preset(epochs=50)
    scenes = toy.scenes(count=2, size=64, grid=16)
    options = TrainOptions(out=tmp_path, phase_minutes=[1e-5, 1e-5, 1e-5])
    state = Trainer(config, toy.repeated(scenes, 4), scenes, toy.collate, options, CPU).run()
    assert state.phases_done == [0, 1, 2]
    steps = [r["phase"] for r in read_records(tmp_path / "metrics.jsonl") if r["type"] == "train"]
    assert steps == [0, 1, 2]  # the budget stops every phase after its first step
    for k in range(3):
        _, _, info = load_checkpoint(tmp_path / f"phase{k}.pt")
        assert info["extra"]["reason"] == "time budget"
    model, _, _ = load_checkpoint(tmp_path / "best.pt")
    assert model.phase == {"lines": "all", "union": "hard"}
    assert json.loads((tmp_path / "config.json").read_text())["name"] == "tiny"


def test_existing_run_needs_resume_and_bad_phases_are_refused(tmp_path, toy):
    config = toy.preset(epochs=1)
    scenes = toy.scenes(count=2, size=64, grid=16)
    Trainer(config, scenes, None, toy.collate, TrainOptions(out=tmp_path, phases=[0]), CPU).run()
    with pytest.raises(UsageError, match="--resume"):
        Trainer(config, scenes, None, toy.collate, TrainOptions(out=tmp_path, phases=[0]), CPU).run()
    with pytest.raises(UsageError, match="--phases"):
        Trainer(config, scenes, None, toy.collate, TrainOptions(out=tmp_path, phases=[2, 1]), CPU)
    # Continue the same run with the remaining phases.
    options = TrainOptions(out=tmp_path, phases=[1, 2], resume=True)
    state = Trainer(config, scenes, None, toy.collate, options, CPU).run()
    assert state.phases_done == [0, 1, 2]


def test_a_run_from_a_checkpoint_takes_a_new_input_size_but_not_another_model(tmp_path, toy):
    config = toy.preset(epochs=1)
    scenes = toy.scenes(count=2, size=64, grid=16)
    Trainer(config, scenes, None, toy.collate, TrainOptions(out=tmp_path / "first", phases=[0]), CPU).run()
    start = tmp_path / "first" / "phase0.pt"
    larger = dataclasses.replace(config, model=dataclasses.replace(config.model, image_size=128, space_to_depth=2))
    options = TrainOptions(out=tmp_path / "larger", phases=[0], init_from=start)
    Trainer(larger, toy.scenes(count=2, size=128, grid=16), None, toy.collate, options, CPU).run()
    model, stored, _ = load_checkpoint(tmp_path / "larger" / "phase0.pt")
    assert (stored.model.image_size, model.backbone.conv1.in_channels) == (128, 4)
    wider = dataclasses.replace(config, model=dataclasses.replace(config.model, d_model=128))
    options = TrainOptions(out=tmp_path / "wider", phases=[0], init_from=start)
    with pytest.raises(ConfigError, match="same model config"):
        Trainer(wider, scenes, None, toy.collate, options, CPU).run()
