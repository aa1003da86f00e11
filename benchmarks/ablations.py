"""The paper's ablations on the synthetic set, at a reduced CPU schedule: height channel, phased
training, line count l and convex count u.

Every variant is the ``cpu`` preset with one change, trained by the library's Trainer for the same
wall-clock budget (default 20 min, split 40/20/40 over the phases: a phase 2 shorter than a few
hundred steps leaves the hard union empty) and scored on the
test split with the RoomFormer protocol, exactly as ``benchmarks/accuracy.py`` scores the bundled model.
The schedule is a small fraction of the bundled model's, so compare the rows with each other, not
with the bundled model or the paper.

Variants (paper Tables 3 and 4):
  default     the cpu preset (fused max(density, height) input, three phases, l = 48, u = 32)
  no-height   density alone as input (the paper's "w/o pre-processing")
  no-phasing  all lines from the start: all-soft then all-hard (the paper's "w/o training strategy")
  l-half / l-double, u-half / u-double   lines per family and convex primitives halved or doubled

Resumable: finished variants are read back from the JSON, an interrupted one continues from its
last checkpoint. Run:
  .venv/bin/python benchmarks/ablations.py --data /path/to/synth --runs runs/ablations
Prints a table and writes ``benchmarks/results/ablations.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from frinet_cli.atomic import atomic_path
from frinet_cli.evaluation.runner import evaluate_checkpoint
from frinet_cli.model.config import PhaseConfig, Preset, get_preset
from frinet_cli.training.datasets import training_datasets
from frinet_cli.training.distributed import init_distributed, shutdown
from frinet_cli.training.trainer import Trainer, TrainOptions

RESULTS = Path(__file__).resolve().parent / "results" / "ablations.json"
PAPER_ROWS = {  # Structured3D, paper Tables 3-4 (precision / recall): for the direction of each effect only
    "default": "room 99.5/98.7, corner 90.8/84.9, angle 89.6/84.3",
    "no-height": "room 99.1/97.9, corner 88.1/84.8, angle 89.1/83.9",
    "no-phasing": "room 97.7/96.1, corner 76.1/80.8, angle 68.2/72.5",
    "l-half": "l 128: room 98.1/97.2, corner 89.4/83.0, angle 88.2/82.3",
    "l-double": "l 512: room 99.3/98.4, corner 90.7/85.2, angle 89.8/84.6",
    "u-half": "u 32: room 98.6/97.8, corner 89.5/84.1, angle 88.4/83.1",
    "u-double": "u 128: room 99.6/98.5, corner 91.1/85.1, angle 89.7/84.7",
}


def _model(preset: Preset, **changes) -> Preset:
    return dataclasses.replace(preset, model=dataclasses.replace(preset.model, **changes))


def _without_phasing(preset: Preset) -> Preset:
    soft, hard = preset.train.phases[1], preset.train.phases[2]
    phases = (dataclasses.replace(soft, time_fraction=soft.time_fraction + preset.train.phases[0].time_fraction), hard)
    return dataclasses.replace(preset, train=dataclasses.replace(preset.train, phases=phases))


VARIANTS = {
    "default": lambda p: p,
    "no-height": lambda p: _model(p, use_height=False),
    "no-phasing": _without_phasing,
    "l-half": lambda p: _model(p, lines_per_family=p.model.lines_per_family // 2),
    "l-double": lambda p: _model(p, lines_per_family=p.model.lines_per_family * 2),
    "u-half": lambda p: _model(p, convexes=p.model.convexes // 2),
    "u-double": lambda p: _model(p, convexes=p.model.convexes * 2),
}


def variant_preset(name: str, minutes: float, shares: tuple[float, float, float]) -> Preset:
    base = get_preset("cpu")
    phases = tuple(dataclasses.replace(p, time_fraction=f) for p, f in zip(base.train.phases, shares))
    preset = VARIANTS[name](dataclasses.replace(base, train=dataclasses.replace(base.train, phases=phases)))
    train = dataclasses.replace(preset.train, time_budget_min=minutes)
    return dataclasses.replace(preset, name="cpu", train=train).validate()


def train_variant(name: str, data: Path, run: Path, minutes: float, shares: tuple[float, float, float]) -> dict:
    preset = variant_preset(name, minutes, shares)
    resume = (run / "last.pt").is_file()
    ctx = init_distributed("cpu")
    try:
        train_set, val_set, collate = training_datasets(data, preset)
        started = time.perf_counter()
        state = Trainer(preset, train_set, val_set, collate, TrainOptions(out=run, resume=resume), ctx).run()
        return {"steps": state.step, "train_min": round(state.wall_s / 60, 1),
                "images": state.step * preset.train.batch_size, "session_s": round(time.perf_counter() - started, 1)}
    finally:
        shutdown(ctx)


def score(checkpoint: Path, data: Path, split: str) -> dict:
    result = evaluate_checkpoint(checkpoint, "synthetic", data, split=split, device="cpu")
    summary = result.all_scenes  # a scene without a prediction counts as 0, as in accuracy.py
    return {k: [round(100 * v, 1) for v in (p.precision, p.recall, p.f1)]
            for k, p in (("room", summary.room), ("corner", summary.corner), ("angle", summary.angle))}


def _save(path: Path, table: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")


def print_table(table: dict) -> None:
    print(f"{'variant':<11} {'steps':>6} {'min':>5} | {'Room P/R/F1':>17} | {'Corner P/R/F1':>17} | {'Angle P/R/F1':>17}")
    for name, row in table["variants"].items():
        cells = " | ".join("{:5.1f} {:5.1f} {:5.1f}".format(*row[k]) for k in ("room", "corner", "angle"))
        print(f"{name:<11} {row['steps']:>6} {row['train_min']:>5} | {cells}")
    print("paper (Structured3D, full schedule, P/R):")
    for name in table["variants"]:
        print(f"  {name:<11} {PAPER_ROWS[name]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="synthetic dataset root (frinet synth)")
    parser.add_argument("--runs", type=Path, default=Path("runs/ablations"), help="one run folder per variant")
    parser.add_argument("--minutes", type=float, default=20.0, help="training wall-clock per variant")
    parser.add_argument("--shares", default="0.4,0.2,0.4",
                        help="the budget's split over the three phases (short runs need a long phase 2)")
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated subset, in order")
    parser.add_argument("--split", default="test")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    names = [n.strip() for n in args.variants.split(",") if n.strip()]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown variants {unknown}; choose from {', '.join(VARIANTS)}")

    shares = tuple(float(x) for x in args.shares.split(","))
    if len(shares) != 3 or abs(sum(shares) - 1) > 1e-6 or min(shares) <= 0:
        raise SystemExit(f"--shares needs three positive fractions summing to 1, got {args.shares}")
    table = json.loads(args.out.read_text()) if args.out.is_file() else {}
    settings = {"minutes": args.minutes, "data": str(args.data), "shares": list(shares)}
    if any(table.get(k) not in (None, v) for k, v in settings.items()):
        raise SystemExit(f"{args.out} holds runs with other settings; pass another --out")
    table.update({**settings, "split": args.split,
                  "preset": "cpu", "hardware": "2 CPU cores, 1 thread per run"})
    table.setdefault("variants", {})
    for name in names:
        if name in table["variants"]:
            print(f"{name}: done before, kept")
            continue
        run = args.runs / name
        print(f"{name}: training {args.minutes:g} min in {run}", flush=True)
        trained = train_variant(name, args.data, run, args.minutes, shares)
        print(f"{name}: scoring {run / 'best.pt'} on {args.split}", flush=True)
        table["variants"][name] = {**trained, **score(run / "best.pt", args.data, args.split)}
        _save(args.out, table)
    print_table(table)


if __name__ == "__main__":
    main()
