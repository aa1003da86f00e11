"""Training throughput of FRI-Net (forward + backward + AdamW step) per preset, and a learning curve.

    .venv/bin/python benchmarks/train_throughput.py [--presets cpu,paper] [--repeats 5] [--run RUN_DIR]

Images/s are medians over ``--repeats`` timed steps after one warm-up step, on random images at the
preset's resolution and its training query grid, for each phase's line set / union. ``paper`` on a
CPU uses a small batch (``--paper-batch``, default 2) because its decoder tensor h1 (B x 20 x 4096 x
768 floats) would not fit a CPU run at batch 16. ``--run`` adds the learning curve (validation
occupancy IoU and room recall against wall-clock) read from a training run's metrics.jsonl. Prints a
table and writes benchmarks/results/train_throughput.json. The machine's load average is recorded
before and after each preset: on shared cores other jobs can slow the steps many times over.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import torch
from rich.console import Console
from rich.table import Table

from frinet_cli.model.config import get_preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.model.matcher import match_rooms, matched_target
from frinet_cli.training.run_log import read_records
from frinet_cli.training.schedule import build_optimizer

RESULTS = Path(__file__).parent / "results" / "train_throughput.json"


def grid_query(size: int, grid: int) -> torch.Tensor:
    stride = size // grid
    values = torch.arange(grid, dtype=torch.float32) * stride + round(stride / 4)
    return torch.stack(torch.meshgrid(values, values, indexing="xy"), -1).reshape(-1, 2)


def random_rooms(batch: int, n: int, generator: torch.Generator) -> list[torch.Tensor]:
    return [(torch.rand(6, n, generator=generator) > 0.8).float() for _ in range(batch)]


def time_steps(preset_name: str, batch: int, repeats: int) -> list[dict]:
    preset = get_preset(preset_name)
    cfg, train = preset.model, preset.train
    torch.manual_seed(0)
    model = FRINet(cfg)
    g = torch.Generator().manual_seed(0)
    images = torch.rand(batch, cfg.in_channels, cfg.image_size, cfg.image_size, generator=g)
    query = grid_query(cfg.image_size, train.grid_size)
    gt = random_rooms(batch, query.shape[0], g)
    rows = []
    for phase in preset.train.phases:
        model.set_phase(phase.lines, phase.union)
        model.train()
        optimizer = build_optimizer(model, train.lr, train.weight_decay)
        times = []
        for i in range(repeats + 1):
            start = time.perf_counter()
            out = model(images, query)
            union = model.union
            target = matched_target(out["occupancy"], gt, match_rooms(out["occupancy"].detach(), gt, union))
            loss = union.loss(out["occupancy"], target, model.room_decoder.selection,
                              model.room_decoder.merge)["loss"]
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            if i:  # the first step is warm-up
                times.append(time.perf_counter() - start)
        median = statistics.median(times)
        rows.append({"preset": preset_name, "phase": phase.name, "batch": batch,
                     "image_size": cfg.image_size, "query_points": int(query.shape[0]),
                     "step_s_median": median, "images_per_s": batch / median,
                     "step_s_all": times})
    return rows


def learning_curve(run: Path) -> list[dict]:
    records = read_records(run / "metrics.jsonl")
    return [{k: r[k] for k in ("phase", "epoch", "step", "wall_s", "occupancy_iou", "room_recall", "room_precision")
             if k in r} for r in records if r.get("type") == "val"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default="cpu,paper")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--paper-batch", type=int, default=2)
    parser.add_argument("--run", type=Path, default=None, help="training run folder for the learning curve")
    args = parser.parse_args()
    console = Console()
    rows = []
    for name in args.presets.split(","):
        batch = args.paper_batch if name == "paper" else get_preset(name).train.batch_size
        repeats = max(2, args.repeats // 2) if name == "paper" else args.repeats
        load_before = os.getloadavg()[0]
        timed = time_steps(name, batch, repeats)
        load_after = os.getloadavg()[0]
        for row in timed:
            row["load_average_1min"] = [load_before, load_after]
        rows += timed
    table = Table(title=f"FRI-Net training step on CPU ({torch.get_num_threads()} threads)")
    for col in ("preset", "phase", "batch", "image", "points", "step s (median)", "images/s", "load avg"):
        table.add_column(col, justify="right")
    for r in rows:
        load = "/".join(f"{v:.1f}" for v in r["load_average_1min"])
        table.add_row(r["preset"], r["phase"], str(r["batch"]), f"{r['image_size']}^2", str(r["query_points"]),
                      f"{r['step_s_median']:.3f}", f"{r['images_per_s']:.2f}", load)
    console.print(table)
    result = {"machine": {"platform": platform.platform(), "threads": torch.get_num_threads(),
                          "torch": torch.__version__}, "throughput": rows}
    if args.run is not None:
        curve = learning_curve(args.run)
        result["learning_curve"] = {"run": str(args.run), "points": curve}
        curve_table = Table(title=f"Validation curve of {args.run}")
        for col in ("phase", "epoch", "wall min", "occupancy IoU", "room recall", "room precision"):
            curve_table.add_column(col, justify="right")
        for p in curve:
            curve_table.add_row(str(p["phase"]), str(p["epoch"]), f"{p['wall_s'] / 60:.1f}",
                                f"{p.get('occupancy_iou', 0):.3f}", f"{p.get('room_recall', 0):.3f}",
                                f"{p.get('room_precision', 0):.3f}")
        console.print(curve_table)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    console.print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
