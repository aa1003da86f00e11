"""Where a training step's time goes: one ``cpu``-preset step per phase under ``torch.profiler``.

    .venv/bin/python benchmarks/profile_train.py --data DIR [--steps 3] [--threads 1] [--preset cpu]

The step is the trainer's own (:func:`frinet_cli.training.step.train_step`) on real batches of a dataset
folder (``frinet synth``), with the run-time choices the trainer makes on this machine (autocast where the
CPU has bf16). Components are named by wrapping the model's modules in ``record_function`` scopes from
this script, so the model code carries no profiling hooks. Backward time is given to the component
whose forward op created each autograd node (the profiler's sequence numbers), so "backbone" is the
backbone's forward + backward. Data loading is the cost of building one batch in this process (the
trainer overlaps it in loader workers); it is not part of the step.

``--src DIR`` profiles another tree's code, e.g. the revision before a change (``train_throughput.py
--export REV`` writes one); a tree older than training/step.py gets its trainer's float32 step.

Rows: backbone, input projections (+ position encodings), encoder, decoder, line MLPs, occupancy
(h1, convexes, union), matcher, loss, optimizer (zero_grad + AdamW), other (the rest of the step:
transfers, autocast casts, gradient accumulation), and data loading. Median over ``--steps`` profiled
steps after two warm-up steps. Prints a table and writes benchmarks/results/profile_train.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

if "--src" in sys.argv:  # profile another tree's code (see --src): it must come first on sys.path
    sys.path.insert(0, sys.argv[sys.argv.index("--src") + 1])

import torch
from torch.profiler import ProfilerActivity, profile, record_function
from torch.utils.data import DataLoader

from frinet_cli.model.config import get_preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.training.datasets import training_datasets
from frinet_cli.training.schedule import build_optimizer

try:
    from frinet_cli.training import step as step_module
    from frinet_cli.training.step import StepOptions, train_step
except ImportError:  # a tree from before training/step.py: its trainer's step, float32, written out here
    from types import SimpleNamespace


    step_module = sys.modules[__name__]

    class StepOptions(SimpleNamespace):
        @classmethod
        def baseline(cls, device):
            return cls(device=device, autocast_dtype=None)

        for_device = classmethod(lambda cls, train, device: cls.baseline(device))

        def describe(self):
            return f"{self.device.type}, float32 (the tree's own step)"

    def train_step(net, model, optimizer, scaler, batch, options):
        out = net(batch["image"], batch["query"])
        occupancy, union = out["occupancy"], model.union
        target = step_module.matched_target(occupancy, batch["occupancy"],
                                            step_module.match_rooms(occupancy.detach(), batch["occupancy"], union))
        losses = union.loss(occupancy, target, model.room_decoder.selection, model.room_decoder.merge)
        optimizer.zero_grad(set_to_none=True)
        losses["loss"].backward()
        optimizer.step()
        return {k: float(v.detach()) for k, v in losses.items()}

RESULTS = Path(__file__).resolve().parent / "results" / "profile_train.json"
ROWS = ("backbone", "input projections", "encoder", "decoder", "line MLPs", "occupancy", "matcher", "loss",
        "optimizer", "other")
BACKWARD_PREFIX = "autograd::engine::evaluate_function: "


def scoped(name: str, fn):
    def wrapper(*args, **kwargs):
        with record_function(f"component/{name}"):
            return fn(*args, **kwargs)
    return wrapper


def instrument(model: FRINet) -> None:
    """Name the model's parts for the profiler (instance attributes shadow the methods)."""
    model.backbone.forward = scoped("backbone", model.backbone.forward)
    for proj in model.input_proj:
        proj.forward = scoped("input projections", proj.forward)
    for layer in model.transformer.encoder:
        layer.forward = scoped("encoder", layer.forward)
    for layer in model.transformer.decoder:
        layer.forward = scoped("decoder", layer.forward)
    decoder = model.room_decoder
    decoder.line_params = scoped("line MLPs", decoder.line_params)
    decoder.convex_distances = scoped("occupancy", decoder.convex_distances)


def instrument_phase(model: FRINet) -> None:
    union = model.union  # a fresh object per phase: wrap its occupancy and loss
    object.__setattr__(union, "occupancy", scoped("occupancy", union.occupancy))
    object.__setattr__(union, "loss", scoped("loss", union.loss))


def instrument_step() -> None:
    step_module.match_rooms = scoped("matcher", step_module.match_rooms)
    step_module.matched_target = scoped("matcher", step_module.matched_target)


def breakdown(prof) -> dict[str, float]:
    """Milliseconds per component of one profiled step (forward scopes + their backward nodes)."""
    events = prof.events()
    totals: dict[str, float] = defaultdict(float)
    owner: dict[int, str] = {}

    def claim(event, name):
        if event.sequence_nr >= 0:
            owner.setdefault(event.sequence_nr, name)
        for child in event.cpu_children:
            claim(child, name)

    step_ms = 0.0
    for event in events:
        if event.name.startswith("component/"):
            name = event.name.split("/", 1)[1]
            if event.cpu_parent is None or not event.cpu_parent.name.startswith("component/"):
                totals[name] += event.time_range.elapsed_us() / 1e3
            claim(event, name)
        elif event.name == "step":
            step_ms = event.time_range.elapsed_us() / 1e3
    for event in events:
        top_level = event.cpu_parent is None or event.cpu_parent.name == "step"  # backward runs inside "step"
        if event.name.startswith(BACKWARD_PREFIX) and top_level:
            name = owner.get(event.sequence_nr, "other")
            totals[name] += event.time_range.elapsed_us() / 1e3
    totals["other"] += max(step_ms - sum(totals.values()), 0.0)
    totals["step"] = step_ms
    return dict(totals)


def profile_phase(preset, phase_index: int, model: FRINet, batches: list[dict], options: StepOptions,
                  steps: int) -> dict:
    phase = preset.train.phases[phase_index]
    model.set_phase(phase.lines, phase.union)
    model.train()
    instrument_phase(model)
    optimizer = build_optimizer(model, preset.train.lr, preset.train.weight_decay)
    optimizer.step = scoped("optimizer", optimizer.step)
    optimizer.zero_grad = scoped("optimizer", optimizer.zero_grad)
    runs = []
    for i in range(steps + 2):
        batch = batches[i % len(batches)]
        if i < 2:  # warm-up: first-call allocations, oneDNN primitive creation
            train_step(model, model, optimizer, None, batch, options)
            continue
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            with record_function("step"):
                train_step(model, model, optimizer, None, batch, options)
        runs.append(breakdown(prof))
    keys = sorted({k for r in runs for k in r})
    return {"phase": phase.name, **{k: statistics.median(r.get(k, 0.0) for r in runs) for k in keys}}


def data_loading_ms(dataset, collate, batch_size: int, batches: int) -> tuple[float, list[dict]]:
    loader = DataLoader(dataset, batch_size=batch_size, shuffle=False, collate_fn=collate, num_workers=0)
    times, kept = [], []
    it = iter(loader)
    for _ in range(batches):
        start = time.perf_counter()
        kept.append(next(it))
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times), kept


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a dataset folder (frinet synth)")
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--options", default="auto", help="step options: auto (the trainer's) or baseline")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--src", help="the src/ folder of another tree to profile (train_throughput.py --export REV)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    try:  # the trainer's allocator setting (a tree from before it had none)
        from frinet_cli.memory import reuse_freed_memory
        reuse_freed_memory()
    except ImportError:
        pass
    preset = get_preset(args.preset)
    preset = dataclasses.replace(preset, train=dataclasses.replace(preset.train, augment=True))
    device = torch.device("cpu")
    options = StepOptions.baseline(device) if args.options == "baseline" else StepOptions.for_device(
        preset.train, device)
    train_set, _, collate = training_datasets(args.data, preset)
    loading, batches = data_loading_ms(train_set, collate, preset.train.batch_size, max(args.steps, 3))
    torch.manual_seed(0)
    model = FRINet(preset.model)
    instrument(model)
    instrument_step()
    rows = [profile_phase(preset, i, model, batches, options, args.steps) for i in range(len(preset.train.phases))]
    for row in rows:
        row["data loading"] = loading

    batch = preset.train.batch_size
    header = f"{'component (ms per step)':<24}" + "".join(f"{r['phase']:>12}" for r in rows)
    print(f"{args.preset} preset, batch {batch}, {args.threads} thread(s), step options: {options.describe()}")
    print(header)
    for name in (*ROWS, "step", "data loading"):
        cells = "".join(f"{r.get(name, 0.0):>12.1f}" for r in rows)
        share = "".join(f"{100 * r.get(name, 0.0) / r['step']:>5.0f}%" for r in rows) if name not in (
            "step", "data loading") else ""
        print(f"{name:<24}{cells}   {share}")
    print("images/s (step only)    " + "".join(f"{1e3 * batch / r['step']:>12.1f}" for r in rows))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "benchmark": "profile_train", "preset": args.preset, "batch": batch, "threads": args.threads,
        "step_options": options.describe(), "data": str(args.data), "code": args.src or "this tree",
        "load_average_1min": os.getloadavg()[0],
        "machine": {"platform": platform.platform(), "torch": torch.__version__},
        "milliseconds": rows,
    }, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
