"""``frinet train``: the three-phase FRI-Net training on a model-ready dataset folder."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import typer

from frinet_cli.commands.common import console, info, progress, quiet_option, settings, verbose_option, warn
from frinet_cli.errors import UsageError


def _int_list(text: str | None, option: str) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{option} takes comma-separated integers, got {text!r}") from None


def _float_list(text: str | None, option: str) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{option} takes comma-separated numbers, got {text!r}") from None
    if any(v <= 0 for v in values):
        raise UsageError(f"{option} values must be > 0, got {text!r}")
    return values


def train(
    ctx: typer.Context,
    data: list[Path] = typer.Option(
        ..., "--data", "-d",
        help="Dataset folder in the COCO layout (train/, val/, annotations/), e.g. from 'frinet synth'. "
        "Repeat to train on several folders together; validation uses the first folder's val split.",
    ),
    preset: str = typer.Option(
        "cpu", "--preset", "-p",
        help="'paper' (the paper's ResNet-50 model and schedule) or 'cpu' (a small model for 2 CPU cores).",
    ),
    out: Path = typer.Option(
        ..., "--out", "-o", help="Run folder: checkpoints (last.pt, best.pt, phase<k>.pt), config.json, metrics.jsonl."
    ),
    phases: str | None = typer.Option(
        None, "--phases",
        help="Phases to train, e.g. '0,1,2' (default: all). 0 = axis lines/soft union, 1 = all lines/soft, "
        "2 = all lines/hard.",
    ),
    epochs: int | None = typer.Option(
        None, "--epochs", min=0,
        help="Epochs per phase, replacing the preset's (paper: 600; cpu: 100, normally cut by the time budget).",
    ),
    time_budget_min: float | None = typer.Option(
        None, "--time-budget-min", min=0,
        help="Wall-clock minutes for the whole run, split over the phases by the preset (cpu: 75 min as "
        "50/25/25 %). 0 = no limit.",
    ),
    phase_minutes: str | None = typer.Option(
        None, "--phase-minutes",
        help="Explicit minutes per trained phase, e.g. '40,20,20' (overrides --time-budget-min).",
    ),
    batch_size: int | None = typer.Option(
        None, "--batch-size", min=1, help="Images per step and process (default: the preset's)."
    ),
    workers: int | None = typer.Option(
        None, "--workers", min=0, help="Data-loading processes (default: the preset's)."
    ),
    checkpoint_every: int | None = typer.Option(
        None, "--checkpoint-every", min=1,
        help="Optimizer steps between checkpoints to last.pt (default: the preset's; every epoch end saves too).",
    ),
    log_every: int | None = typer.Option(
        None, "--log-every", min=1,
        help="Optimizer steps between training records in metrics.jsonl (default: the preset's).",
    ),
    resume: bool = typer.Option(
        False, "--resume", help="Continue the run in --out from its last checkpoint, exactly where it stopped."
    ),
    device: str = typer.Option("auto", "--device", help="auto, cpu or cuda (under torchrun: one GPU per process)."),
    backbone_weights: Path | None = typer.Option(
        None, "--backbone-weights",
        help="A torchvision ResNet state dict to start the backbone from (nothing is downloaded).",
    ),
    init: Path | None = typer.Option(
        None, "--init",
        help="Start a new run from this checkpoint's weights (e.g. the bundled model) instead of random ones; "
        "the run takes the checkpoint's model config and the preset's training schedule.",
    ),
    lr_scale: float | None = typer.Option(
        None, "--lr-scale", min=0.001,
        help="Multiply every learning-rate group of the preset, e.g. 0.25 to fine-tune an --init model "
        "without knocking it out of what it learned.",
    ),
    warmup_steps: int | None = typer.Option(
        None, "--warmup-steps", min=0,
        help="Raise each phase's learning rate linearly over its first N steps (default: the preset's, 0), "
        "e.g. 500 to fine-tune an --init model with a fresh optimizer without a dip.",
    ),
    image_size: int | None = typer.Option(
        None, "--image-size", min=32,
        help="Side of the square image the model takes (default: the preset's or the --init model's; "
        "cpu: 128, paper: 256). With --init the weights carry over (their shapes do not depend on the size), but "
        "at twice the size each convolution reaches half the floor it did, so the network must relearn its scale; "
        "see --space-to-depth.",
    ),
    space_to_depth: int | None = typer.Option(
        None, "--space-to-depth", min=1,
        help="Cut the image into N x N blocks whose pixels become channels, so that the backbone sees an "
        "image-size / N grid without averaging detail away (default: the preset's or the --init model's, 1). "
        "E.g. '--image-size 256 --space-to-depth 2' from a 128² model: the same cost per step, and the "
        "network starts where it was.",
    ),
    seed: int | None = typer.Option(None, "--seed", help="Random seed (default: the preset's)."),
    query: str | None = typer.Option(
        None, "--query",
        help="Training query points: 'grid' (the official fixed grid, the presets' default) or 'random' (as many "
        "uniform points, new at every visit).",
    ),
    verbose: bool = verbose_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Train FRI-Net in its three phases and write checkpoints that 'frinet predict' loads.

    Phase 0 learns rooms from axis-aligned lines with the soft union, phase 1 adds diagonal lines, phase 2
    switches to the exact min-union. Each phase validates every epoch (occupancy IoU, room recall and
    precision on the validation grid) and best.pt keeps the best model of the latest phase. Stop at any
    time and continue with --resume; with a time budget each phase ends when its share is spent.
    Distributed: torchrun --nproc_per_node N -m frinet_cli.cli train ...

    Examples:

        frinet train --data synth/ --preset cpu --out runs/cpu

        frinet train --data synth/ --preset cpu --out runs/cpu --resume

        frinet train --data s3d/ --preset paper --out runs/paper --device cuda
    """
    from frinet_cli.atomic import check_output_folder
    from frinet_cli.checkpoints import run_config
    from frinet_cli.checks import readable_file, readable_folder, torch_archive
    from frinet_cli.model.config import get_preset
    from frinet_cli.training.datasets import training_datasets
    from frinet_cli.training.distributed import init_distributed, shutdown
    from frinet_cli.training.trainer import Trainer, TrainOptions

    # Everything given is checked before a dataset is read or a model built.
    for folder in data:
        readable_file(readable_folder(folder, "dataset folder") / "annotations" / "train.json",
                      "training annotations")
    check_output_folder(out)
    if backbone_weights is not None:
        readable_file(backbone_weights, "backbone weights")  # torchvision's older files are not zip archives
    phase_list, minutes = _int_list(phases, "--phases"), _float_list(phase_minutes, "--phase-minutes")
    config = get_preset(preset)
    last = out / "last.pt"
    if init is not None:
        if resume and last.exists():
            raise UsageError("--init starts a new run; --resume continues the one in --out: give one of them")
        config = dataclasses.replace(config, model=run_config(torch_archive(init)).model)
    if lr_scale is not None and resume and last.exists():
        raise UsageError("--lr-scale sets a new run's learning rates; a resumed run keeps its own")
    if warmup_steps is not None and resume and last.exists():
        raise UsageError("--warmup-steps sets a new run's schedule; a resumed run keeps its own")
    geometry = {key: value for key, value in {"image_size": image_size, "space_to_depth": space_to_depth}.items()
                if value is not None}
    if geometry and resume and last.exists():
        raise UsageError("--image-size and --space-to-depth set a new run's model; a resumed run keeps its own")
    if geometry:
        config = dataclasses.replace(config, model=dataclasses.replace(config.model, **geometry))
    if resume and last.exists():
        # Continue with the run's own config; options given now override it explicitly.
        config = run_config(torch_archive(last))
        preset_given = ctx.get_parameter_source("preset").name == "COMMANDLINE"  # not the default
        if config.name != preset and preset_given:
            raise UsageError(f"{out} holds a '{config.name}' run; it cannot resume as '{preset}'")
    overrides = {"time_budget_min": time_budget_min, "batch_size": batch_size, "num_workers": workers,
                 "seed": seed, "checkpoint_every": checkpoint_every, "log_every": log_every, "query": query}
    changes = {key: value for key, value in overrides.items() if value is not None}
    if lr_scale is not None:
        rates = config.train.lr
        changes["lr"] = dataclasses.replace(rates, **{k: v * lr_scale for k, v in dataclasses.asdict(rates).items()})
    phase_changes = {key: value for key, value in {"epochs": epochs, "warmup_steps": warmup_steps}.items()
                     if value is not None}
    if phase_changes:
        changes["phases"] = tuple(dataclasses.replace(p, **phase_changes) for p in config.train.phases)
    config = dataclasses.replace(config, train=dataclasses.replace(config.train, **changes)).validate()
    run = init_distributed(device)
    try:
        options = TrainOptions(out=out, phases=phase_list, resume=resume, phase_minutes=minutes,
                               backbone_weights=backbone_weights, init_from=init)
        train_set, val_set, collate = training_datasets(data, config)
        if run.is_main:
            limit = config.train.val_max_images
            validating = 0 if val_set is None else min(len(val_set), limit) if limit else len(val_set)
            info(f"training preset '{config.name}' on {len(train_set)} images "
                 f"({validating} for validation), device {run.device}"
                 f"{f' x {run.world_size} processes' if run.distributed else ''}")
            if val_set is None:
                warn("no validation split: best.pt follows nothing, keep the last phase's weights")
        started = time.perf_counter()
        with _ProgressReporter(enabled=run.is_main and not settings.quiet) as reporter:
            state = Trainer(config, train_set, val_set, collate, options, run, reporter).run()
        if run.is_main:
            minutes = (time.perf_counter() - started) / 60
            best = f", best {config.train.best_metric} {state.best_value:.3f}" if state.best_value is not None else ""
            info(f"done in {minutes:.1f} min: {state.step} steps{best}; checkpoints in {out}")
    finally:
        shutdown(run)


class _ProgressReporter:
    """Rich progress per phase: steps, loss, images/s and the remaining time budget."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = progress() if enabled else None
        self.task = None

    def __enter__(self):
        if self.bar is not None:
            self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False

    def phase_start(self, name: str, total_steps: int, done_steps: int) -> None:
        if self.bar is not None:
            self.task = self.bar.add_task(f"phase {name}", total=total_steps, completed=done_steps, status="")

    def step(self, loss: float, images_per_s: float, budget_left_s: float | None) -> None:
        if self.bar is None or self.task is None:
            return
        left = f" | {budget_left_s / 60:.1f} min left" if budget_left_s is not None else ""
        self.bar.update(self.task, advance=1, status=f"loss {loss:.4f} | {images_per_s:.1f} img/s{left}")

    def validation(self, metrics: dict) -> None:
        if self.bar is not None:
            text = ", ".join(f"{k} {v:.3f}" for k, v in metrics.items() if k != "images")
            self.bar.console.print(f"  validation: {text}")

    def phase_end(self, name: str, reason: str) -> None:
        if self.bar is not None:
            self.bar.console.print(f"  phase {name} finished ({reason})")
        elif not settings.quiet:
            console.print(f"phase {name} finished ({reason})")


def register(app: typer.Typer) -> None:
    app.command("train")(train)
