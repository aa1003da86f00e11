"""The training loop: phases from the config, matching + loss, checkpoints, validation, budgets.

Run folder::

    config.json     the full Preset of the run
    last.pt         resumable state (model, optimizer, scaler, RNG, schedule position), atomic
    best.pt         best validation model of the most advanced phase reached (what predict should load)
    phase<k>.pt     the weights at the end of phase k
    metrics.jsonl   one record per log step and per validation (+ tensorboard/ if installed)

Resuming continues from ``last.pt`` exactly: the data order and augmentation seeds depend only on
(seed, phase, epoch, position), and every RNG is restored, so without a wall-clock budget an
interrupted-and-resumed run reproduces the uninterrupted loss curve.
"""

from __future__ import annotations

import dataclasses
import json
import random
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, Dataset, Subset

from frinet_cli.atomic import write_text
from frinet_cli.checkpoints import model_from_payload, read_checkpoint, save_checkpoint
from frinet_cli.errors import ConfigError, InputError, UsageError
from frinet_cli.memory import reuse_freed_memory
from frinet_cli.model.backbone import load_backbone_weights
from frinet_cli.model.config import PhaseConfig, Preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.training.data_order import EpochBatches, SeededSamples, batches_per_epoch
from frinet_cli.training.distributed import (
    DistContext,
    barrier,
    broadcast_flag,
    mean_across_ranks,
    wrap_model,
)
from frinet_cli.training.run_log import RunLog
from frinet_cli.training.schedule import LRSchedule, build_optimizer, phase_budgets_s
from frinet_cli.training.step import StepOptions, train_step
from frinet_cli.training.validation import validate

EPOCH_ID_STRIDE = 100_000  # epoch ids handed to datasets: phase * stride + epoch


@dataclass
class TrainState:
    """Where the run is; JSON-serialised into every checkpoint."""

    phase_index: int = 0
    epoch: int = 0            # within the phase
    batch: int = 0            # next batch within the epoch
    step: int = 0             # optimizer steps over the whole run
    phase_step: int = 0
    phase_elapsed_s: float = 0.0
    wall_s: float = 0.0       # training wall-clock over all sessions of this run
    cpu_s: float = 0.0        # CPU time of the trainer and its finished loader processes, all sessions
    lr_dropped: bool = False
    best_value: float | None = None
    best_phase: int = -1
    metrics_lines: int = 0
    phases_done: list[int] = field(default_factory=list)


@dataclass
class TrainOptions:
    out: Path
    phases: list[int] | None = None          # phase indices to train in this call (default: all)
    resume: bool = False
    phase_minutes: list[float] | None = None  # explicit per-phase budgets, overriding the run budget
    backbone_weights: Path | None = None
    init_from: Path | None = None             # a checkpoint whose weights a new run starts from


class Reporter:
    """Progress callbacks; the CLI shows them with Rich, the library default is silent."""

    def phase_start(self, name: str, total_steps: int, done_steps: int) -> None:
        """A phase begins (or resumes) with ``done_steps`` of ``total_steps`` already taken."""

    def step(self, loss: float, images_per_s: float, budget_left_s: float | None) -> None:
        """One optimizer step finished."""

    def validation(self, metrics: dict) -> None:
        """A validation pass finished."""

    def phase_end(self, name: str, reason: str) -> None:
        """A phase finished; ``reason`` is 'epochs' or 'time budget'."""


def _rng_state(device: torch.device) -> dict:
    np_state = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if device.type == "cuda" else [],
        "numpy": json.dumps([np_state[0], np_state[1].tolist(), *np_state[2:]]),
        "python": json.dumps(random.getstate()),
    }


def _restore_rng(state: dict, device: torch.device) -> None:
    torch.set_rng_state(state["torch"])
    if device.type == "cuda" and state["cuda"]:
        torch.cuda.set_rng_state_all(state["cuda"])
    name, keys, *rest = json.loads(state["numpy"])
    np.random.set_state((name, np.asarray(keys, dtype=np.uint32), *rest))
    version, internal, gauss = json.loads(state["python"])
    random.setstate((version, tuple(internal), gauss))


def cpu_seconds() -> float:
    """This process's CPU time (every thread) plus that of its children that have ended: the loader
    workers end with each epoch, so their share is counted one epoch late."""
    try:
        import resource  # POSIX only
    except ImportError:
        return time.process_time()
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


class PhaseClock:
    """Training time of this session added to what the state had when the phase (re)started."""

    def __init__(self, state: TrainState):
        self.start, self.cpu_start = time.perf_counter(), cpu_seconds()
        self.phase_elapsed_s, self.wall_s, self.cpu_s = state.phase_elapsed_s, state.wall_s, state.cpu_s

    def tick(self, state: TrainState) -> None:
        spent = time.perf_counter() - self.start
        state.phase_elapsed_s = self.phase_elapsed_s + spent
        state.wall_s = self.wall_s + spent
        state.cpu_s = self.cpu_s + cpu_seconds() - self.cpu_start


class Throughput:
    """Images per second since the last reset (one log window)."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.start, self.images = time.perf_counter(), 0

    def add(self, images: int) -> float:
        self.images += images
        return self.images / max(time.perf_counter() - self.start, 1e-9)


@dataclass
class PhaseRun:
    """What one phase's steps share: the model (and its DDP wrapper), optimizer, schedule and clocks."""

    phase: PhaseConfig
    index: int
    model: FRINet
    net: nn.Module
    optimizer: torch.optim.Optimizer
    scaler: torch.amp.GradScaler | None
    lr_schedule: LRSchedule
    budget_s: float
    clock: PhaseClock
    throughput: Throughput = field(default_factory=Throughput)
    out_of_time: bool = False


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


class Trainer:
    def __init__(self, config: Preset, train_set: Dataset, val_set: Dataset | None, collate,
                 options: TrainOptions, ctx: DistContext, reporter: Reporter | None = None):
        self.config = config.validate()
        self.options = options
        self.ctx = ctx
        self.reporter = reporter or Reporter()
        self.train_set = SeededSamples(train_set)
        limit = config.train.val_max_images
        if val_set is not None and limit and len(val_set) > limit:
            val_set = Subset(val_set, range(limit))
        self.val_set = val_set
        self.collate = collate
        self.out = Path(options.out)
        self.device = ctx.device
        self.step_options = StepOptions.for_device(config.train, self.device)
        n_phases = len(config.train.phases)
        self.phase_indices = options.phases if options.phases is not None else list(range(n_phases))
        if not self.phase_indices or any(not 0 <= i < n_phases for i in self.phase_indices):
            raise UsageError(f"--phases must list phase numbers 0-{n_phases - 1}, got {self.phase_indices}")
        if self.phase_indices != sorted(set(self.phase_indices)):
            raise UsageError(f"--phases must be increasing and without repeats, got {self.phase_indices}")
        if options.phase_minutes is not None and len(options.phase_minutes) != len(self.phase_indices):
            raise UsageError("give one --phase-minutes value per trained phase")
        self.budgets = phase_budgets_s(config.train, self.phase_indices, options.phase_minutes)
        self.steps_per_epoch = batches_per_epoch(len(train_set), config.train.batch_size, ctx.world_size)
        if self.steps_per_epoch == 0:
            raise InputError(f"the training split has {len(train_set)} images, fewer than batch size "
                             f"{config.train.batch_size} x {ctx.world_size} process(es)")

    # ------------------------------------------------------------------ setup / checkpoints
    def _fresh_model(self) -> FRINet:
        seed_everything(self.config.train.seed)
        if self.options.init_from is not None:
            return self._initial_model(self.options.init_from)
        model = FRINet(self.config.model)
        if self.options.backbone_weights is not None:
            load_backbone_weights(model.backbone, self.options.backbone_weights)
        return model

    def _initial_model(self, path: Path) -> FRINet:
        """A new run continuing from trained weights (e.g. the bundled model) with a fresh optimizer,
        at the run's input geometry (:meth:`FRINet.with_input`)."""
        model, stored = model_from_payload(read_checkpoint(path), path)
        if stored.model == self.config.model:
            return model
        try:
            return model.with_input(self.config.model)
        except ConfigError:
            raise ConfigError("--init needs a checkpoint of the same model config as the run (only the input "
                              f"size may differ; it holds a '{stored.name}' model)", path) from None

    def _save_last(self, model, optimizer, scaler, state: TrainState) -> None:
        if not self.ctx.is_main:
            return
        state.metrics_lines = self.log.lines
        training = {
            "state": json.dumps(dataclasses.asdict(state)),
            "optimizer": optimizer.state_dict() if optimizer is not None else {},
            "scaler": scaler.state_dict() if scaler is not None else {},
            "rng": _rng_state(self.device),
        }
        save_checkpoint(self.out / "last.pt", model, self.config, training=training,
                        extra={"step": state.step, "phase": state.phase_index})

    def _load_last(self) -> tuple[FRINet, TrainState, dict]:
        path = self.out / "last.pt"
        payload = read_checkpoint(path)
        model, stored = model_from_payload(payload, path)
        if stored.model != self.config.model:
            raise ConfigError("the run's checkpoint was made with another model config; "
                              "resume with the same preset or start a new --out folder", path)
        training = payload.get("training")
        if not isinstance(training, dict) or "state" not in training:
            raise ConfigError("checkpoint has no training state to resume from", path)
        state = TrainState(**json.loads(training["state"]))
        return model, state, training

    # ------------------------------------------------------------------ main entry
    def run(self) -> TrainState:
        reuse_freed_memory()
        self.out.mkdir(parents=True, exist_ok=True)
        training = None
        if self.options.resume and (self.out / "last.pt").exists():
            model, state, training = self._load_last()
        else:
            if self.options.resume is False and (self.out / "last.pt").exists():
                raise UsageError(f"{self.out} already holds a run; pass --resume to continue it "
                                 "or choose another --out folder")
            model = self._fresh_model()
            state = TrainState(phase_index=self.phase_indices[0])
        model.to(self.device)
        self.model = model
        if self.ctx.is_main:
            write_text(self.out / "config.json", json.dumps(self.config.to_dict(), indent=2) + "\n")
        self.log = RunLog(self.out / "metrics.jsonl", keep_lines=state.metrics_lines if training else 0) \
            if self.ctx.is_main else None
        try:
            for index in self.phase_indices:
                if index in state.phases_done or index < state.phase_index:
                    continue
                if index > state.phase_index:  # a phase skipped by --phases: start this one fresh
                    state = dataclasses.replace(state, phase_index=index, epoch=0, batch=0, phase_step=0,
                                                phase_elapsed_s=0.0, lr_dropped=False)
                    training = None
                self._run_phase(model, state, training)
                training = None
        finally:
            if self.log is not None:
                self.log.close()
        return state

    # ------------------------------------------------------------------ one phase
    def _run_phase(self, model: FRINet, state: TrainState, training: dict | None) -> None:
        """Train phase ``state.phase_index`` from the position ``state`` holds, then hand over."""
        run = self._start_phase(model, state, training)
        while state.epoch < run.phase.epochs and not run.out_of_time:
            self._train_epoch(run, state)
            self._end_epoch(run, state)
        self._hand_over(run, state)

    def _start_phase(self, model: FRINet, state: TrainState, training: dict | None) -> PhaseRun:
        """The phase's model setup, a fresh optimizer (or the resumed one) and its LR schedule."""
        tc = self.config.train
        phase = tc.phases[state.phase_index]
        if training is not None:
            # Before set_phase: growing T/W for the diagonals draws from the restored RNG, as it did
            # in the uninterrupted run.
            _restore_rng(training["rng"], self.device)
        model.set_phase(phase.lines, phase.union)
        model.to(self.device)
        model.train()
        optimizer = build_optimizer(model, tc.lr, tc.weight_decay)
        scaler = torch.amp.GradScaler("cuda") if self.step_options.autocast_dtype == torch.float16 else None
        if training is not None and training["optimizer"]:  # empty at a phase boundary
            optimizer.load_state_dict(training["optimizer"])
            if scaler is not None and training["scaler"]:
                scaler.load_state_dict(training["scaler"])
        budget = self.budgets[state.phase_index]
        total_steps = phase.epochs * self.steps_per_epoch
        lr_schedule = LRSchedule(phase, total_steps, budget, dropped=state.lr_dropped)
        lr_schedule.apply(optimizer, state.phase_step)
        self.reporter.phase_start(phase.name, total_steps, state.phase_step)
        return PhaseRun(phase, state.phase_index, model, wrap_model(model, self.ctx), optimizer, scaler,
                        lr_schedule, budget, PhaseClock(state))

    def _train_epoch(self, run: PhaseRun, state: TrainState) -> None:
        """The rest of the current epoch, or until the phase's time budget is spent."""
        tc = self.config.train
        batches = EpochBatches(len(self.train_set), tc.batch_size, tc.seed, run.index, state.epoch,
                               rank=self.ctx.rank, world_size=self.ctx.world_size, start_batch=state.batch)
        self._set_epoch(run.index, state.epoch)
        loader = self._loader(self.train_set, batches, tc.seed * 7919 + run.index * 131 + state.epoch)
        for batch in loader:
            losses = self._train_step(run, batch)
            self._after_step(run, state, losses, images=len(batch["occupancy"]) * self.ctx.world_size)
            if run.out_of_time:
                break

    def _after_step(self, run: PhaseRun, state: TrainState, losses: dict[str, float], images: int) -> None:
        """Advance the counters and the LR schedule; report, log, checkpoint; ask every rank if time is up."""
        tc = self.config.train
        state.batch += 1
        state.step += 1
        state.phase_step += 1
        run.clock.tick(state)
        run.lr_schedule.update(run.optimizer, state.phase_step, state.phase_elapsed_s)
        state.lr_dropped = run.lr_schedule.dropped
        rate = run.throughput.add(images)
        left = run.budget_s - state.phase_elapsed_s if run.budget_s > 0 else None
        self.reporter.step(losses["loss"], rate, left)
        if state.step % tc.log_every == 0:
            losses = mean_across_ranks(losses, self.ctx)
            self._record({"type": "train", "phase": run.index, "epoch": state.epoch, "step": state.step,
                          "lr": run.optimizer.param_groups[0]["lr"], "images_per_s": rate,
                          "wall_s": state.wall_s, "cpu_s": state.cpu_s} | losses)
            run.throughput.reset()
        if state.step % tc.checkpoint_every == 0:
            self._save_last(run.model, run.optimizer, run.scaler, state)
        # Rank 0's clock decides, so that every rank stops after the same step.
        run.out_of_time = broadcast_flag(run.budget_s > 0 and state.phase_elapsed_s >= run.budget_s, self.ctx)

    def _end_epoch(self, run: PhaseRun, state: TrainState) -> None:
        """Move to the next epoch (unless time ran out mid-epoch), validate, and save the resumable state."""
        if not run.out_of_time:
            state.epoch += 1
            state.batch = 0
        self._validate_and_select(run.model, state)
        run.clock.tick(state)
        self._save_last(run.model, run.optimizer, run.scaler, state)
        barrier(self.ctx)

    def _hand_over(self, run: PhaseRun, state: TrainState) -> None:
        """The phase is over: record its weights and move the state to the start of the next phase."""
        reason = "time budget" if run.out_of_time else "epochs"
        if self.ctx.is_main:
            save_checkpoint(self.out / f"phase{run.index}.pt", run.model, self.config,
                            extra={"phase": run.index, "step": state.step, "reason": reason})
        state.phases_done.append(run.index)
        state.phase_index, state.epoch, state.batch, state.phase_step = run.index + 1, 0, 0, 0
        state.phase_elapsed_s, state.lr_dropped = 0.0, False
        self._save_last(run.model, None, None, state)
        barrier(self.ctx)
        self.reporter.phase_end(run.phase.name, reason)

    def _set_epoch(self, phase_index: int, epoch: int) -> None:
        """Datasets that draw augmentation from (seed, epoch, index) get an epoch id unique per phase."""
        inner = self.train_set.dataset
        if hasattr(inner, "set_epoch"):
            inner.set_epoch(phase_index * EPOCH_ID_STRIDE + epoch)

    def _loader(self, dataset: Dataset, batches, seed: int) -> DataLoader:
        g = torch.Generator()
        g.manual_seed(seed)  # the loader draws its worker base seed here, never from the global RNG
        workers = self.config.train.num_workers
        return DataLoader(dataset, batch_sampler=batches, collate_fn=self.collate, num_workers=workers,
                          generator=g, persistent_workers=False)

    def _train_step(self, run: PhaseRun, batch: dict) -> dict[str, float]:
        return train_step(run.net, run.model, run.optimizer, run.scaler, batch, self.step_options)

    def _validate_and_select(self, model: FRINet, state: TrainState) -> None:
        if self.val_set is None or len(self.val_set) == 0 or not self.ctx.is_main:
            return
        tc = self.config.train
        g = torch.Generator()
        g.manual_seed(tc.seed)
        loader = DataLoader(self.val_set, batch_size=tc.batch_size, shuffle=False, collate_fn=self.collate,
                            num_workers=0, generator=g)
        metrics = validate(model, loader, tc.metrics, self.device)  # float32: comparable across machines
        value = metrics[tc.best_metric]
        improved = (state.best_phase < state.phase_index or state.best_value is None
                    or value > state.best_value)
        if improved:
            state.best_value, state.best_phase = value, state.phase_index
            save_checkpoint(self.out / "best.pt", model, self.config,
                            extra={"phase": state.phase_index, "epoch": state.epoch, "step": state.step,
                                   "metrics": metrics})
        self._record({"type": "val", "phase": state.phase_index, "epoch": state.epoch, "step": state.step,
                      "wall_s": state.wall_s, "cpu_s": state.cpu_s, "best": improved} | metrics)
        self.reporter.validation(metrics)

    def _record(self, record: dict) -> None:
        if self.log is not None:
            self.log.write(record)


