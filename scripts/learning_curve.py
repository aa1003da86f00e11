"""The validation curve of a training run as a Markdown table: room F1 (and IoU) against training hours.

Reads the run's ``metrics.jsonl`` (the trainer's validation records); ``--offset-hours`` places a run that
continued an earlier model (``frinet train --init``) after that model's own hours::

    python scripts/learning_curve.py runs/finetune/metrics.jsonl --offset-hours 1.70 --every 3
"""

from __future__ import annotations

import argparse

from frinet_cli.training.run_log import read_records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("metrics")
    parser.add_argument("--offset-hours", type=float, default=0.0, help="hours of training before this run")
    parser.add_argument("--every", type=int, default=1, help="print every n-th validation (the last always)")
    args = parser.parse_args()
    records = [r for r in read_records(args.metrics) if r["type"] == "val"]
    print("| hours (wall) | CPU hours | step | occupancy IoU | room recall | room precision | room F1 |")
    print("|---|---|---|---|---|---|---|")
    for i, r in enumerate(records):
        if i % args.every and i != len(records) - 1:
            continue
        p, q = r["room_precision"], r["room_recall"]
        f1 = 2 * p * q / (p + q) if p + q else 0.0
        cpu = f"{r['cpu_s'] / 3600:.2f}" if "cpu_s" in r else "-"
        print(f"| {args.offset_hours + r['wall_s'] / 3600:.2f} | {cpu} | {r['step']} | {r['occupancy_iou']:.3f} | "
              f"{q:.3f} | {p:.3f} | {f1:.3f} |")


if __name__ == "__main__":
    main()
