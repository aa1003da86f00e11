"""The paper's ablations on the synthetic set, at a reduced CPU schedule: height channel, phased
training, line count l and convex count u.

Every variant is the ``cpu`` preset with one change, trained by the library's Trainer for the same
wall-clock budget (default 15 min on one thread) through the two soft-union phases only: axis lines,
then all lines (60/40 %). The hard-union phase is left out because on this budget it cannot recover:
a 18-minute run with a 40 % hard phase ended at room recall 0.04, its selection-matrix loss (about 1600)
swamping the reconstruction loss (0.02), so every variant would score 0. The numbers are therefore the
trainer's validation metrics on the whole validation split (the 32-point grid per axis, rooms paired by
the Hungarian assignment, a match at IoU > 0.5): room precision, recall, F1 and the mean occupancy IoU of
the GT rooms. They are not the polygon-level Room/Corner/Angle metrics and not comparable with the bundled
model or the paper; compare the rows with each other.

Variants (paper Tables 3 and 4):
  default     the cpu preset (fused max(density, height) input, axis lines then all lines, l = 48, u = 32)
  no-height   density alone as input (the paper's "w/o pre-processing")
  no-phasing  all lines from the start (the paper's "w/o training strategy")
  l-half / l-double, u-half / u-double   lines per family and convex primitives halved or doubled
  input-256   the images at their full 256^2 instead of the preset's 128^2 (docs/benchmarks.md: which serves better
              at equal time); run it beside ``default`` in two processes at once, so both share the
              machine alike

Resumable: finished variants are read back from the JSON, an interrupted one continues from its
last checkpoint. Run:
  .venv/bin/python benchmarks/ablations.py --data /path/to/synth --runs runs/ablations
Prints a table and writes ``benchmarks/results/ablations.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from frinet_cli.atomic import write_text
from frinet_cli.model.config import Preset, get_preset
from frinet_cli.training.datasets import training_datasets
from frinet_cli.training.distributed import init_distributed, shutdown
from frinet_cli.training.run_log import read_records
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
    "input-256": "the paper's input is 256^2 (the cpu preset's 128^2 is this project's choice)",
}


def _model(preset: Preset, **changes) -> Preset:
    return dataclasses.replace(preset, model=dataclasses.replace(preset.model, **changes))


def _without_phasing(preset: Preset) -> Preset:
    axis, every = preset.train.phases
    phases = (dataclasses.replace(every, time_fraction=axis.time_fraction + every.time_fraction),)
    return dataclasses.replace(preset, train=dataclasses.replace(preset.train, phases=phases))


VARIANTS = {
    "default": lambda p: p,
    "no-height": lambda p: _model(p, use_height=False),
    "no-phasing": _without_phasing,
    "l-half": lambda p: _model(p, lines_per_family=p.model.lines_per_family // 2),
    "l-double": lambda p: _model(p, lines_per_family=p.model.lines_per_family * 2),
    "u-half": lambda p: _model(p, convexes=p.model.convexes // 2),
    "u-double": lambda p: _model(p, convexes=p.model.convexes * 2),
    "input-256": lambda p: _model(p, image_size=256),
}


def variant_preset(name: str, minutes: float, shares: tuple[float, float]) -> Preset:
    base = get_preset("cpu")
    soft = tuple(p for p in base.train.phases if p.union == "soft")
    phases = tuple(dataclasses.replace(p, time_fraction=f) for p, f in zip(soft, shares))
    preset = VARIANTS[name](dataclasses.replace(base, train=dataclasses.replace(base.train, phases=phases)))
    train = dataclasses.replace(preset.train, time_budget_min=minutes, val_max_images=0)
    return dataclasses.replace(preset, name="cpu", train=train).validate()


def train_variant(name: str, data: Path, run: Path, minutes: float, shares: tuple[float, float]) -> dict:
    """Train (or finish) one variant and return its last validation record with room F1."""
    preset = variant_preset(name, minutes, shares)
    resume = (run / "last.pt").is_file()
    ctx = init_distributed("cpu")
    try:
        train_set, val_set, collate = training_datasets(data, preset)
        state = Trainer(preset, train_set, val_set, collate, TrainOptions(out=run, resume=resume), ctx).run()
    finally:
        shutdown(ctx)
    final = [r for r in read_records(run / "metrics.jsonl") if r["type"] == "val"][-1]
    precision, recall = final["room_precision"], final["room_recall"]
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {"steps": state.step, "train_min": round(state.wall_s / 60, 1), "val_images": final["images"],
            "room": [round(100 * v, 1) for v in (precision, recall, f1)],
            "occupancy_iou": round(100 * final["occupancy_iou"], 1)}


def _save(path: Path, table: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(table, indent=2) + "\n")


def print_table(table: dict) -> None:
    print(f"{'variant':<11} {'steps':>6} {'min':>5} | {'room P':>6} {'room R':>6} {'room F1':>7} | {'occ. IoU':>8}")
    for name, row in table["variants"].items():
        precision, recall, f1 = row["room"]
        print(f"{name:<11} {row['steps']:>6} {row['train_min']:>5} | {precision:6.1f} {recall:6.1f} {f1:7.1f} | "
              f"{row['occupancy_iou']:8.1f}")
    print("paper (Structured3D, full schedule, polygon metrics, P/R):")
    for name in table["variants"]:
        print(f"  {name:<11} {PAPER_ROWS[name]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="synthetic dataset root (frinet synth)")
    parser.add_argument("--runs", type=Path, default=Path("runs/ablations"), help="one run folder per variant")
    parser.add_argument("--minutes", type=float, default=15.0, help="training wall-clock per variant")
    parser.add_argument("--shares", default="0.6,0.4", help="the budget's split over the two soft phases")
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated subset, in order")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    names = [n.strip() for n in args.variants.split(",") if n.strip()]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown variants {unknown}; choose from {', '.join(VARIANTS)}")

    shares = tuple(float(x) for x in args.shares.split(","))
    if len(shares) != 2 or abs(sum(shares) - 1) > 1e-6 or min(shares) <= 0:
        raise SystemExit(f"--shares needs two positive fractions summing to 1, got {args.shares}")
    table = json.loads(args.out.read_text()) if args.out.is_file() else {}
    settings = {"minutes": args.minutes, "data": str(args.data), "shares": list(shares)}
    if any(table.get(k) not in (None, v) for k, v in settings.items()):
        raise SystemExit(f"{args.out} holds runs with other settings; pass another --out")
    table.update({**settings, "metric": "trainer validation on the whole val split (soft union, 32^2 grid)",
                  "preset": "cpu", "hardware": "2 CPU cores, 1 thread per run"})
    table.setdefault("variants", {})
    for name in names:
        if name in table["variants"]:
            print(f"{name}: done before, kept")
            continue
        run = args.runs / name
        print(f"{name}: training {args.minutes:g} min in {run}", flush=True)
        table["variants"][name] = train_variant(name, args.data, run, args.minutes, shares)
        _save(args.out, table)
    print_table(table)


if __name__ == "__main__":
    main()
