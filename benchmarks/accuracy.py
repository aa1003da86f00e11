"""Accuracy of a checkpoint on a synthetic test split: Room / Corner / Angle P, R, F1, overall and by subset.

The metric is the RoomFormer/MonteFloor protocol as ``frinet evaluate --dataset synthetic`` runs it
(room IoU > 0.5, corners within 10 px, angles within 5 degrees, per-scene P and R averaged over scenes,
F1 from the averages). Scenes with no prediction count as 0 (the "all scenes" line of evaluate).
Subsets come from the ground truth's scene tags: Manhattan, with diagonal walls, rotated scans, heavy
clutter, single rooms.

The paper's Structured3D numbers are printed beside them for reference only: a different dataset.

Run: ``.venv/bin/python benchmarks/accuracy.py --data /path/to/synth --checkpoint CKPT`` (default:
the bundled model). Prints a table and writes ``benchmarks/results/accuracy.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from frinet_cli.evaluation.runner import evaluate_checkpoint
from frinet_cli.evaluation.summary import summarize
from frinet_cli.inference import bundled_checkpoint
from frinet_cli.synth.ground_truth import read_ground_truth

RESULTS = Path(__file__).resolve().parent / "results" / "accuracy.json"
SUBSETS = ("manhattan", "diagonal_walls", "rotated", "heavy_clutter", "single_room")
PAPER_STRUCTURED3D = {"room": (99.5, 98.7, 99.1), "corner": (90.8, 84.9, 87.8), "angle": (89.6, 84.3, 86.9)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="synthetic dataset root (frinet synth)")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--split", default="test")
    parser.add_argument("--device", default="auto")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    checkpoint = args.checkpoint or bundled_checkpoint()
    if checkpoint is None:
        raise SystemExit("no --checkpoint and no bundled model")

    start = time.perf_counter()
    result = evaluate_checkpoint(checkpoint, "synthetic", args.data, split=args.split, device=args.device)
    seconds = time.perf_counter() - start
    tags = {}
    for record in result.scenes:
        gt_path = args.data / "gt" / args.split / f"{record.scene_id:05d}.json"
        tags[record.scene_id] = read_ground_truth(gt_path)["tags"] if gt_path.is_file() else {}

    rows = {"all": list(result.scenes)}  # excluded scenes are not in result.scenes
    for subset in SUBSETS:
        rows[subset] = [r for r in rows["all"] if tags.get(r.scene_id, {}).get(subset)]
    table = {}
    for name, records in rows.items():
        summary = summarize([r.metrics for r in records])
        table[name] = {"scenes": len(records), **{k: [round(100 * v, 1) for v in (p.precision, p.recall, p.f1)]
                                                 for k, p in (("room", summary.room), ("corner", summary.corner), ("angle", summary.angle))}}
    errors_cm = result.corner_error_cm()

    print(f"accuracy of {checkpoint} on {args.data} ({args.split}), RoomFormer protocol, P / R / F1 in %")
    print(f"{'subset':<16}{'scenes':>7}  {'room':>18}  {'corner':>18}  {'angle':>18}")
    for name, row in table.items():
        cells = "  ".join(f"{'/'.join(f'{v:.1f}' for v in row[k]):>18}" for k in ("room", "corner", "angle"))
        print(f"{name:<16}{row['scenes']:>7}  {cells}")
    paper = "  ".join(f"{'/'.join(f'{v:.1f}' for v in PAPER_STRUCTURED3D[k]):>18}" for k in ("room", "corner", "angle"))
    print(f"{'paper (S3D)':<16}{'':>7}  {paper}   <- Structured3D, a different dataset")
    if errors_cm and errors_cm["n"]:
        print(f"corner error of matched corners: median {errors_cm['median']:.1f} cm, p90 {errors_cm['p90']:.1f} cm")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "benchmark": "accuracy", "checkpoint": str(checkpoint), "data": str(args.data), "split": args.split,
        "seconds": seconds, "subsets": table, "corner_error_cm": errors_cm,
        "missing": [r.scene_id for r in result.missing], "failed": [r.scene_id for r in result.failed],
        "paper_structured3d_reference": PAPER_STRUCTURED3D,
    }, indent=1))


if __name__ == "__main__":
    main()
