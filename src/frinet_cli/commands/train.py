"""``frinet train``: the three-phase FRI-Net training on a model-ready dataset folder."""

from __future__ import annotations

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


# Over 80 lines for its signature alone: typer reads the 24 options from it; the body builds a TrainRun.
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
    from frinet_cli.training.run import PresetOverrides, TrainRun, train_run

    preset_given = ctx.get_parameter_source("preset").name == "COMMANDLINE"  # not the default
    run = TrainRun(
        data=data, out=out, preset=preset if preset_given else None, phases=_int_list(phases, "--phases"),
        phase_minutes=_float_list(phase_minutes, "--phase-minutes"), resume=resume, device=device,
        backbone_weights=backbone_weights, init=init,
        overrides=PresetOverrides(
            epochs=epochs, time_budget_min=time_budget_min, batch_size=batch_size, workers=workers,
            checkpoint_every=checkpoint_every, log_every=log_every, seed=seed, query=query, lr_scale=lr_scale,
            warmup_steps=warmup_steps, image_size=image_size, space_to_depth=space_to_depth,
        ),
    )  # fmt: skip
    main = []  # (config, start time) on the main process; the others stay quiet
    with _ProgressReporter(enabled=not settings.quiet) as reporter:

        def on_start(start) -> None:  # on the main process alone, which alone shows the bar
            main.append((_announce(start), time.perf_counter()))
            reporter.show()

        state = train_run(run, reporter, on_start=on_start)
    if main:
        config, started = main[0]
        minutes = (time.perf_counter() - started) / 60
        best = f", best {config.train.best_metric} {state.best_value:.3f}" if state.best_value is not None else ""
        info(f"done in {minutes:.1f} min: {state.step} steps{best}; checkpoints in {out}")


def _announce(start):
    """The run's first line (and a warning without validation); returns its config."""
    processes = f" x {start.processes} processes" if start.processes > 1 else ""
    info(f"training preset '{start.config.name}' on {start.train_images} images "
         f"({start.validation_images} for validation), device {start.device}{processes}")  # fmt: skip
    if not start.has_validation:
        warn("no validation split: best.pt follows nothing, keep the last phase's weights")
    return start.config


class _ProgressReporter:
    """Rich progress per phase: steps, loss, images/s and the remaining time budget; shown from
    :meth:`show` on (the main process's, once the run's first line is out)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None
        self.task = None

    def show(self) -> None:
        if self.enabled and self.bar is None:
            self.bar = progress()
            self.bar.__enter__()

    def __enter__(self):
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
