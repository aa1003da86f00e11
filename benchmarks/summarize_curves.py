"""One compact summary per training run, rebuilt from the run folder's ``metrics.jsonl``.

    .venv/bin/python benchmarks/summarize_curves.py runs/finetune13b [runs/finetune14 ...]
    .venv/bin/python benchmarks/summarize_curves.py some-run.metrics.jsonl --name finetune13b

The trainer logs a record every few steps (20,000 lines for this project's runs); the repository keeps
only this summary of each, in ``benchmarks/results/training-runs.json`` (``--out``: elsewhere): the
phases and steps, wall-clock and CPU hours, the median images/s, the training loss and reconstruction
term (first, last, lowest, and the mean over each of ``--points`` equal stretches of the run), and every
validation record (step, occupancy IoU, room recall and precision; a run validates once an epoch, a
few dozen times at most). Runs already in the file stay; a run of the same name is replaced.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from frinet_cli.atomic import write_text
from frinet_cli.errors import FrinetError, InputError

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "training-runs.json"
VALIDATION_COLUMNS = ("step", "epoch", "occupancy_iou", "room_recall", "room_precision")
DIGITS = 5  # losses are ~1e-2 and IoUs ~1e-1: five decimals keep three significant figures of both


def read_run(source: Path) -> tuple[str, list[dict]]:
    """The run's name and records: ``source`` is a run folder (its ``metrics.jsonl``) or such a file."""
    path = source / "metrics.jsonl" if source.is_dir() else source
    if not path.is_file():
        raise InputError("no metrics.jsonl here (a run folder of 'frinet train', or the file itself)", source)
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            raise InputError(f"line {number} is not JSON", path) from None
        if not isinstance(record, dict) or record.get("type") not in ("train", "val"):
            raise InputError(f"line {number} is not a training record", path)
        records.append(record)
    name = source.name if source.is_dir() else path.name.removesuffix(".jsonl").removesuffix(".metrics")
    return name, records


def _round(value):
    return None if value is None else round(float(value), DIGITS)


def _term(train: list[dict], key: str, points: int) -> dict | None:
    values = [(r["step"], r[key]) for r in train if r.get(key) is not None]
    if not values:
        return None
    lowest = min(values, key=lambda v: v[1])
    size = -(-len(values) // points)  # ceil: at most ``points`` stretches
    stretches = [values[i:i + size] for i in range(0, len(values), size)]
    return {
        "first": _round(values[0][1]), "last": _round(values[-1][1]),
        "lowest": _round(lowest[1]), "lowest_step": lowest[0],
        "mean_by_stretch": [[s[-1][0], _round(statistics.mean(v for _, v in s))] for s in stretches],
    }


def summarize(records: list[dict], points: int = 8) -> dict:
    """The compact summary of one run's records (``type`` "train" and "val", as the trainer writes them)."""
    train = [r for r in records if r["type"] == "train"]
    val = [r for r in records if r["type"] == "val"]
    if not train and not val:
        raise InputError("the run has no training or validation records")

    def hours(key: str) -> float | None:
        seconds = [r[key] for r in records if r.get(key)]
        return round(max(seconds) / 3600, 3) if seconds else None

    rates = [r["images_per_s"] for r in train if r.get("images_per_s")]
    steps = [r["step"] for r in records]
    best = max(val, key=lambda r: r.get("occupancy_iou", -1.0)) if val else None
    return {
        "phases": sorted({r["phase"] for r in records if "phase" in r}),
        "first_step": min(steps), "last_step": max(steps),
        "train_records": len(train), "validations": len(val),
        "wall_hours": hours("wall_s"), "cpu_hours": hours("cpu_s"),
        "images_per_s_median": round(statistics.median(rates), 2) if rates else None,
        "loss": _term(train, "loss", points),
        "reconstruction": _term(train, "reconstruction", points),
        "validation": {
            "columns": list(VALIDATION_COLUMNS),
            "rows": [[r.get("step"), r.get("epoch")] + [_round(r.get(k)) for k in VALIDATION_COLUMNS[2:]]
                     for r in val],
            "best_occupancy_iou": None if best is None else {"step": best["step"],
                                                             "value": _round(best.get("occupancy_iou"))},
        },
    }


def write_summaries(summaries: dict[str, dict], out: Path) -> Path:
    """Merge ``summaries`` into ``out`` (runs sorted by name), written atomically."""
    runs = {}
    if out.is_file():
        try:
            runs = json.loads(out.read_text(encoding="utf-8")).get("runs", {})
        except (json.JSONDecodeError, AttributeError):
            raise InputError("not a training-runs summary file", out) from None
    runs.update(summaries)
    # One line per run: the file stays a few dozen lines that a diff shows run by run.
    lines = [f" {json.dumps(name)}: {json.dumps(runs[name], separators=(',', ':'))}" for name in sorted(runs)]
    header = json.dumps("training runs, one summary each (benchmarks/summarize_curves.py)")
    return write_text(out, '{"benchmark": ' + header + ', "runs": {\n' + ",\n".join(lines) + "\n}}\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="run folders of 'frinet train' or metrics.jsonl files")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--name", help="the run's name in the summary (one run only; default: its folder's)")
    parser.add_argument("--points", type=int, default=8, help="stretches of the run whose mean loss is kept")
    args = parser.parse_args(argv)
    if args.name and len(args.runs) > 1:
        parser.error("--name names one run")
    if args.points < 1:
        parser.error("--points must be at least 1")
    try:
        summaries = {}
        for source in args.runs:
            name, records = read_run(source)
            try:
                summaries[args.name or name] = summarize(records, args.points)
            except InputError as exc:
                raise InputError(exc.reason, source) from None
        out = write_summaries(summaries, args.out)
    except FrinetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for name, summary in summaries.items():
        best = summary["validation"]["best_occupancy_iou"]
        print(f"{name}: steps {summary['first_step']}-{summary['last_step']}, {summary['wall_hours']} h, "
              f"best validation IoU {best['value'] if best else '-'}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
