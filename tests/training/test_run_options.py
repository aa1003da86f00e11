"""A training run as data (``training/run.py``): the options over the preset, and what a resumed run refuses."""

import dataclasses

import pytest

from frinet_cli.checkpoints import save_checkpoint
from frinet_cli.errors import UsageError
from frinet_cli.model.config import get_preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.training.run import PresetOverrides, TrainRun, check_run, run_preset


@pytest.fixture
def data(tmp_path):
    root = tmp_path / "data"
    (root / "annotations").mkdir(parents=True)
    (root / "annotations" / "train.json").write_text("{}")  # only looked at, not read, before training
    return root


@pytest.fixture
def resumable(tmp_path, toy):
    """A run folder holding a 'tiny' run's last checkpoint."""
    out = tmp_path / "run"
    out.mkdir()
    config = toy.preset()
    save_checkpoint(out / "last.pt", FRINet(config.model), config)
    return out, config


def test_a_new_run_is_the_preset_with_the_options_over_it(data, tmp_path):
    overrides = PresetOverrides(epochs=3, batch_size=2, lr_scale=0.5, warmup_steps=10, image_size=64, seed=7)
    config = run_preset(TrainRun([data], tmp_path / "run", preset="cpu", overrides=overrides))
    preset = get_preset("cpu")
    assert config.model == dataclasses.replace(preset.model, image_size=64)
    assert [(p.epochs, p.warmup_steps) for p in config.train.phases] == [(3, 10)] * len(preset.train.phases)
    assert config.train.lr.backbone == preset.train.lr.backbone * 0.5
    assert (config.train.batch_size, config.train.seed) == (2, 7)
    assert run_preset(TrainRun([data], tmp_path / "run")) == preset  # no preset named: cpu, unchanged


def test_a_resumed_run_keeps_its_own_config_and_takes_the_schedule_options(data, resumable):
    out, own = resumable
    config = run_preset(TrainRun([data], out, resume=True, overrides=PresetOverrides(batch_size=1)))
    assert config == dataclasses.replace(own, train=dataclasses.replace(own.train, batch_size=1))
    with pytest.raises(UsageError, match="holds a 'tiny' run; it cannot resume as 'cpu'"):
        run_preset(TrainRun([data], out, preset="cpu", resume=True))


@pytest.mark.parametrize(
    ("overrides", "refused"),
    [
        (PresetOverrides(lr_scale=0.5), "--lr-scale"),
        (PresetOverrides(warmup_steps=5), "--warmup-steps"),
        (PresetOverrides(space_to_depth=2), "--space-to-depth"),
    ],
)
def test_a_resumed_run_refuses_what_only_a_new_run_takes(data, resumable, overrides, refused):
    out, _ = resumable
    with pytest.raises(UsageError, match=refused):
        check_run(TrainRun([data], out, resume=True, overrides=overrides))
    check_run(TrainRun([data], out.parent / "fresh", resume=True, overrides=overrides))  # nothing to resume: new


def test_init_and_a_run_to_resume_are_refused_together(data, resumable):
    out, _ = resumable
    with pytest.raises(UsageError, match="--init starts a new run"):
        check_run(TrainRun([data], out, resume=True, init=out / "last.pt"))
