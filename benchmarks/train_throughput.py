"""Training throughput of the trainer itself, before and after a change, side by side; and learning curves.

    .venv/bin/python benchmarks/train_throughput.py [--data DIR] [--before REV] [--rounds 3] [--steps 8]
    .venv/bin/python benchmarks/train_throughput.py --data DIR --curve OUT_DIR [--src SRC] [--steps 300]
    .venv/bin/python benchmarks/train_throughput.py --compare BEFORE_RUN AFTER_RUN
    .venv/bin/python benchmarks/train_throughput.py --run RUN_DIR

**Throughput** (without ``--data``: on 200 synthetic scenes made for the run). ``--before REV`` (a git
revision) is exported with ``git archive`` to a temporary folder, so "before" is that revision's code and
"after" is this working tree's. Each measurement is a fresh process running ``Trainer`` on ``--steps``
batches of the training split for one phase, with the preset's loader workers, one thread, no
validation. Two rates per step, the first two steps left out: wall-clock images/s (the trainer's own,
``log_every = 1``, data waiting included) and images per second of the process's CPU time, which
other jobs on shared cores disturb far less. Rounds alternate before and after, phase by phase, and
the table gives medians over every measured step.

**Learning per step.** ``--curve OUT`` trains phase 0 for ``--steps`` steps with validation after every
epoch (the trainer's grid metrics on the val split, float32; ``--seed`` for another initialisation and
data order) with the code in ``--src`` (default this tree; a folder made by ``--export REV`` for another
revision). ``--compare A B`` prints two such runs' validation curves at equal steps.

``--run RUN_DIR`` prints a run's validation curve against wall-clock (the bundled model's, for the
README). Results go to benchmarks/results/train_throughput.json (``--results FILE``: elsewhere).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "train_throughput.json"
DEFAULT_BEFORE = "c92f9f9"  # the last commit before the CPU speed work (docs/benchmarks.md)


def small_dataset() -> Path:
    """A small synthetic set (200 / 40 / 10 scenes at 128^2) in a temporary folder, for runs without --data."""
    folder = Path(tempfile.mkdtemp(prefix="frinet-throughput-data-"))
    subprocess.run([sys.executable, "-m", "frinet_cli.cli", "synth", str(folder), "--split-counts", "200,40,10",
                    "--points", "60000", "--size", "128", "--seed", "7"], check=True, stdout=subprocess.DEVNULL)
    return folder


def export_revision(revision: str, folder: Path) -> Path:
    """``git archive`` of ``revision``'s src/ into ``folder``; returns the folder to put on sys.path."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src"], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder / "src"


def worker(args) -> None:
    """Runs inside a fresh process with ``--src`` first on sys.path: one phase on a few batches."""
    sys.path.insert(0, str(args.src))
    import dataclasses

    import torch
    from torch.utils.data import Subset

    from frinet_cli.model.config import get_preset
    from frinet_cli.training.datasets import training_datasets
    from frinet_cli.training.distributed import DistContext
    from frinet_cli.training.run_log import read_records
    from frinet_cli.training.trainer import Reporter, Trainer, TrainOptions

    class Clocks(Reporter):
        """Wall-clock and this process's CPU time at the end of every step."""

        def __init__(self):
            self.marks = [(time.perf_counter(), time.process_time())]

        def step(self, loss, images_per_s, budget_left_s):
            self.marks.append((time.perf_counter(), time.process_time()))

    torch.set_num_threads(args.threads)
    preset = get_preset(args.preset)
    train = preset.train
    phases = tuple(dataclasses.replace(p, epochs=args.epochs) for p in train.phases)
    train = dataclasses.replace(train, phases=phases, log_every=1, checkpoint_every=10**9, time_budget_min=0.0,
                                query=args.query, seed=train.seed if args.seed is None else args.seed)
    preset = dataclasses.replace(preset, train=train)
    train_set, val_set, collate = training_datasets(args.data, preset)
    if not args.curve:
        train_set, val_set = Subset(train_set, range(min(len(train_set), args.steps * train.batch_size))), None
    out = Path(args.out)
    ctx = DistContext(rank=0, world_size=1, device=torch.device("cpu"))
    clocks = Clocks()
    Trainer(preset, train_set, val_set, collate, TrainOptions(out=out, phases=[args.phase]), ctx, clocks).run()
    records = read_records(out / "metrics.jsonl")
    wall = [r["images_per_s"] for r in records if r.get("type") == "train"][2:]
    marks = clocks.marks[2:]
    cpu = [train.batch_size / max(b[1] - a[1], 1e-9) for a, b in zip(marks, marks[1:])]
    import frinet_cli

    (out / "rates.json").write_text(json.dumps({"code": frinet_cli.__file__, "wall": wall, "cpu": cpu}))


def measure(src: Path, args, phase: int, tmp: Path) -> dict[str, list[float]]:
    out = Path(tempfile.mkdtemp(dir=tmp))
    command = [sys.executable, __file__, "--worker", "--src", str(src), "--data", str(args.data), "--phase",
               str(phase), "--steps", str(args.steps + 2), "--out", str(out), "--preset", args.preset,
               "--query", args.query]
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(src))
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    measured = json.loads((out / "rates.json").read_text())
    if not Path(measured["code"]).resolve().is_relative_to(src.resolve()):
        raise SystemExit(f"the worker ran {measured['code']}, not the code in {src}")
    return {"wall": measured["wall"], "cpu": measured["cpu"]}


def throughput(args) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="frinet-throughput-"))
    before = export_revision(args.before, tmp / "before")
    variants = {"before": before, "after": ROOT / "src"}
    rates: dict[tuple[str, str, int], list[float]] = {}
    loads = []
    for round_index in range(args.rounds):
        for phase in range(3):
            for name, src in (variants.items() if round_index % 2 == 0 else reversed(variants.items())):
                loads.append(os.getloadavg()[0])
                for clock, values in measure(src, args, phase, tmp).items():
                    rates.setdefault((clock, name, phase), []).extend(values)
                print(f"round {round_index + 1} phase {phase} {name}: "
                      f"{statistics.median(rates[('wall', name, phase)]):.2f} images/s wall, "
                      f"{statistics.median(rates[('cpu', name, phase)]):.2f} per CPU second so far", flush=True)
    rows = []
    for phase in range(3):
        row = {"phase": phase, "steps_each": len(rates[("wall", "before", phase)])}
        for clock in ("wall", "cpu"):
            b, a = (statistics.median(rates[(clock, n, phase)]) for n in ("before", "after"))
            row |= {f"{clock}_before": b, f"{clock}_after": a, f"{clock}_speedup": a / b}
        rows.append(row)
    print(f"\ntrainer images/s, {args.preset} preset, 1 thread, medians over {args.rounds} rounds; "
          f"before = {args.before}, after = this tree")
    print(f"{'phase':<7}{'wall before':>12}{'wall after':>11}{'speed-up':>9}   "
          f"{'CPU before':>11}{'CPU after':>10}{'speed-up':>9}")
    for r in rows:
        print(f"{r['phase']:<7}{r['wall_before']:>12.2f}{r['wall_after']:>11.2f}{r['wall_speedup']:>8.2f}x   "
              f"{r['cpu_before']:>11.2f}{r['cpu_after']:>10.2f}{r['cpu_speedup']:>8.2f}x")
    print(f"load average (1 min) during the runs: {min(loads):.1f} - {max(loads):.1f} on {os.cpu_count()} cores")
    return {"before": args.before, "rounds": args.rounds, "steps_per_run": args.steps, "query": args.query,
            "load_average_1min": [min(loads), max(loads)], "rows": rows,
            "all_rates": {f"{c}/{n}/phase{p}": v for (c, n, p), v in rates.items()}}


def validation_curve(run: Path) -> list[dict]:
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line.strip()]
    keys = ("phase", "epoch", "step", "wall_s", "occupancy_iou", "room_recall", "room_precision")
    return [{k: r[k] for k in keys if k in r} for r in records if r.get("type") == "val"]


def train_losses(run: Path, window: int) -> dict[int, dict[str, float]]:
    """Mean training loss terms over each ``window`` steps, keyed by the window's last step."""
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line.strip()]
    sums: dict[int, dict[str, list[float]]] = {}
    for r in records:
        if r.get("type") == "train":
            end = -(-r["step"] // window) * window
            for key in ("loss", "reconstruction"):
                sums.setdefault(end, {}).setdefault(key, []).append(r[key])
    return {end: {k: statistics.mean(v) for k, v in terms.items()} for end, terms in sums.items()}


def compare(before: Path, after: Path) -> dict:
    """The two runs' validation and mean training loss at every validated step both reached."""
    a, b = validation_curve(before), validation_curve(after)
    by_step = {p["step"]: p for p in b}
    window = a[0]["step"] if a else 1  # one epoch
    losses_a, losses_b = train_losses(before, window), train_losses(after, window)
    print(f"at equal steps: {before} (before) vs {after} (after); train reconstruction = mean over the epoch")
    print(f"{'step':>6}{'recon. before':>15}{'recon. after':>14}{'IoU before':>12}{'IoU after':>11}"
          f"{'recall before':>15}{'recall after':>14}{'min before':>12}{'min after':>11}")
    rows = []
    for p in a:
        q = by_step.get(p["step"])
        if q is None:
            continue
        la, lb = losses_a[p["step"]]["reconstruction"], losses_b[p["step"]]["reconstruction"]
        rows.append({"step": p["step"], "before": p | {"train_reconstruction": la},
                     "after": q | {"train_reconstruction": lb}})
        print(f"{p['step']:>6}{la:>15.4f}{lb:>14.4f}{p['occupancy_iou']:>12.3f}{q['occupancy_iou']:>11.3f}"
              f"{p['room_recall']:>15.3f}{q['room_recall']:>14.3f}{p['wall_s'] / 60:>12.1f}{q['wall_s'] / 60:>11.1f}")
    return {"before_run": str(before), "after_run": str(after), "points": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path)
    parser.add_argument("--before", default=DEFAULT_BEFORE)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--query", default="random", help="grid or random (the bundled model's)")
    parser.add_argument("--curve", type=Path, help="train phase 0 for --steps steps into this folder")
    parser.add_argument("--seed", type=int, help="--curve's training seed (weights, data order; default the preset's)")
    parser.add_argument("--threads", type=int, default=1,
                        help="--curve's CPU threads: another count sums in another order, the same code's rounding-"
                             "level twin of a run")
    parser.add_argument("--export", help="write REV's src/ to --curve's parent and print its path")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE_RUN", "AFTER_RUN"))
    parser.add_argument("--key", default="learning_per_step",
                        help="--compare's key in the results JSON (another pair of runs: a key of its own)")
    parser.add_argument("--run", type=Path, help="a training run folder: print its validation curve")
    parser.add_argument("--results", type=Path, default=RESULTS,
                        help="the JSON the results are merged into (another machine's run: a file of its own)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--src", type=Path, default=ROOT / "src", help=argparse.SUPPRESS)
    parser.add_argument("--phase", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--epochs", type=int, default=1, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args)
        return
    if args.export:
        print(export_revision(args.export, Path(tempfile.mkdtemp(prefix=f"frinet-{args.export}-"))))
        return
    result = json.loads(args.results.read_text()) if args.results.is_file() else {}
    result["machine"] = {"platform": platform.platform(), "cores": os.cpu_count(), "threads": 1}
    if args.curve:  # the worker validates after every epoch
        from frinet_cli.model.config import get_preset

        batch = get_preset(args.preset).train.batch_size
        size = len(json.loads((args.data / "annotations" / "train.json").read_text())["images"])
        epoch_steps = size // batch
        args.epochs = -(-args.steps // epoch_steps)
        command = [sys.executable, __file__, "--worker", "--curve", str(args.curve), "--src", str(args.src),
                   "--data", str(args.data), "--phase", "0", "--epochs", str(args.epochs), "--out", str(args.curve),
                   "--preset", args.preset, "--query", args.query, "--steps", str(args.steps)]
        if args.seed is not None:
            command += ["--seed", str(args.seed)]
        command += ["--threads", str(args.threads)]
        env = dict(os.environ, OMP_NUM_THREADS=str(args.threads), PYTHONPATH=str(args.src))
        subprocess.run(command, check=True, env=env)
        print(f"{args.curve}: {args.epochs} epochs of {epoch_steps} steps")
        return
    if args.compare:
        result[args.key] = compare(*args.compare)
    elif args.run:
        curve = validation_curve(args.run)
        result["learning_curve"] = {"run": str(args.run), "points": curve}
        for p in curve:
            print(f"phase {p['phase']} epoch {p['epoch']} {p['wall_s'] / 60:.1f} min: IoU {p['occupancy_iou']:.3f} "
                  f"recall {p['room_recall']:.3f} precision {p['room_precision']:.3f}")
    else:
        args.data = args.data or small_dataset()
        result["throughput"] = throughput(args)
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.results}")


if __name__ == "__main__":
    main()
