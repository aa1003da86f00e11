"""A training run as data: what ``frinet train`` is asked for, checked, turned into the run's Preset, trained.

``train_run(TrainRun(data=[Path("synth")], out=Path("runs/cpu")))`` is what the command does, without
its progress bar: Python users get the same checks and the same precedence of the options over the
preset (a new run), or over the run's own config (``resume``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from frinet_cli.atomic import check_output_folder
from frinet_cli.checkpoints import run_config
from frinet_cli.checks import readable_file, readable_folder, torch_archive
from frinet_cli.errors import UsageError
from frinet_cli.model.config import Preset, get_preset


@dataclass(frozen=True)
class PresetOverrides:
    """Values that replace the preset's (None keeps the preset's, or a resumed run's own)."""

    epochs: int | None = None  # per phase
    time_budget_min: float | None = None  # the whole run; 0: no limit
    batch_size: int | None = None  # per step and process
    workers: int | None = None  # data-loading processes
    checkpoint_every: int | None = None  # optimizer steps between saves of last.pt
    log_every: int | None = None  # optimizer steps between training records
    seed: int | None = None
    query: str | None = None  # "grid" or "random" training query points
    # a new run's alone (a resumed run keeps its own):
    lr_scale: float | None = None  # multiplies every learning-rate group
    warmup_steps: int | None = None  # each phase's linear warm-up
    image_size: int | None = None  # the model's square input side
    space_to_depth: int | None = None  # image blocks turned into channels

    def new_run_only(self) -> list[str]:
        """The fields given that only a new run takes."""
        return [name for name in ("lr_scale", "warmup_steps", "image_size", "space_to_depth")
                if getattr(self, name) is not None]  # fmt: skip


@dataclass(frozen=True)
class TrainRun:
    """One call of the training: the data, the run folder and everything that shapes the run."""

    data: Sequence[Path]  # dataset folders in the COCO layout; validation uses the first one's val split
    out: Path  # the run folder: checkpoints, config.json, metrics.jsonl
    preset: str | None = None  # None: "cpu" for a new run, the run's own when resuming
    phases: list[int] | None = None  # the phases to train in this call (default: all)
    phase_minutes: list[float] | None = None  # minutes per trained phase, over the time budget
    resume: bool = False  # continue the run in ``out`` from its last checkpoint
    device: str = "auto"
    backbone_weights: Path | None = None  # a torchvision ResNet state dict to start the backbone from
    init: Path | None = None  # a checkpoint whose weights (and model config) a new run starts from
    overrides: PresetOverrides = field(default_factory=PresetOverrides)

    @property
    def resuming(self) -> bool:
        """Whether this call continues a run: ``resume`` and a last checkpoint in ``out``."""
        return self.resume and (self.out / "last.pt").exists()


@dataclass(frozen=True)
class RunStart:
    """What a run trains on, told once the datasets are read (on the main process only)."""

    config: Preset
    train_images: int
    validation_images: int  # 0 without a validation split
    has_validation: bool
    device: str
    processes: int


def check_run(run: TrainRun) -> None:
    """Everything given, checked before a dataset is read or a model built (one-line errors)."""
    for folder in run.data:
        readable_file(readable_folder(folder, "dataset folder") / "annotations" / "train.json", "training annotations")
    check_output_folder(run.out)
    if run.backbone_weights is not None:
        readable_file(run.backbone_weights, "backbone weights")  # torchvision's older files are not zip archives
    get_preset(run.preset or "cpu")  # an unknown name is refused even where a resumed run's config is used
    if run.resuming and run.init is not None:
        raise UsageError("--init starts a new run; --resume continues the one in --out: give one of them")
    refused = run.overrides.new_run_only() if run.resuming else []
    if "lr_scale" in refused:
        raise UsageError("--lr-scale sets a new run's learning rates; a resumed run keeps its own")
    if "warmup_steps" in refused:
        raise UsageError("--warmup-steps sets a new run's schedule; a resumed run keeps its own")
    if refused:
        raise UsageError("--image-size and --space-to-depth set a new run's model; a resumed run keeps its own")


def run_preset(run: TrainRun) -> Preset:
    """The run's Preset: the resumed run's own config, or the preset (with ``init``'s model config),
    then the overrides; validated."""
    o = run.overrides
    if run.resuming:
        # Continue with the run's own config; options given now override it explicitly.
        config = run_config(torch_archive(run.out / "last.pt"))
        if run.preset is not None and config.name != run.preset:
            raise UsageError(f"{run.out} holds a '{config.name}' run; it cannot resume as '{run.preset}'")
    else:
        config = get_preset(run.preset or "cpu")
        if run.init is not None:
            config = dataclasses.replace(config, model=run_config(torch_archive(run.init)).model)
        geometry = {k: v for k, v in {"image_size": o.image_size, "space_to_depth": o.space_to_depth}.items()
                    if v is not None}  # fmt: skip
        if geometry:
            config = dataclasses.replace(config, model=dataclasses.replace(config.model, **geometry))
    overrides = {"time_budget_min": o.time_budget_min, "batch_size": o.batch_size, "num_workers": o.workers,
                 "seed": o.seed, "checkpoint_every": o.checkpoint_every, "log_every": o.log_every,
                 "query": o.query}  # fmt: skip
    changes = {key: value for key, value in overrides.items() if value is not None}
    if o.lr_scale is not None:
        rates = config.train.lr
        changes["lr"] = dataclasses.replace(rates, **{k: v * o.lr_scale for k, v in dataclasses.asdict(rates).items()})
    phase_changes = {k: v for k, v in {"epochs": o.epochs, "warmup_steps": o.warmup_steps}.items() if v is not None}
    if phase_changes:
        changes["phases"] = tuple(dataclasses.replace(p, **phase_changes) for p in config.train.phases)
    return dataclasses.replace(config, train=dataclasses.replace(config.train, **changes)).validate()


def train_run(run: TrainRun, reporter=None, on_start: Callable[[RunStart], None] | None = None):
    """Check ``run``, build its Preset, train; returns the final TrainState (``reporter``: a
    :class:`~frinet_cli.training.trainer.Reporter` for progress; ``on_start``: told what the run trains
    on, on the main process)."""
    from frinet_cli.training.datasets import training_datasets  # torch and the model load only here
    from frinet_cli.training.distributed import init_distributed, shutdown
    from frinet_cli.training.trainer import Reporter, Trainer, TrainOptions

    check_run(run)
    config = run_preset(run)
    context = init_distributed(run.device)
    try:
        options = TrainOptions(out=run.out, phases=run.phases, resume=run.resume, phase_minutes=run.phase_minutes,
                               backbone_weights=run.backbone_weights, init_from=run.init)  # fmt: skip
        train_set, val_set, collate = training_datasets(list(run.data), config)
        if context.is_main and on_start is not None:
            limit = config.train.val_max_images
            validating = 0 if val_set is None else min(len(val_set), limit) if limit else len(val_set)
            on_start(RunStart(config, len(train_set), validating, val_set is not None, str(context.device),
                              context.world_size))  # fmt: skip
        return Trainer(config, train_set, val_set, collate, options, context, reporter or Reporter()).run()
    finally:
        shutdown(context)
