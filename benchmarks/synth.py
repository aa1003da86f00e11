"""Benchmark of the synthetic data generator: layouts/s, scans/s, points per scan, seconds per scene.

* **layouts**: ``generate_layout`` on consecutive seeds, ``--layouts`` per run;
* **scans**: ``synthesize_scan`` of fixed layouts at each ``--points`` setting, ``--scans`` per setting;
* **scene**: ``write_scene`` with images (layout + scan + PLY + GT + preprocess + PNGs + transform), the
  cost of one dataset scene on one worker, at ``--scene-points`` (150 000 is the fast setting for
  large training sets), after one untimed warm-up scene; once for each generator version (2 adds
  exterior clutter and the other real-capture switches of ``synth.realism``, drawn as in a dataset).

Every figure is the median over ``--repeats`` runs (scans and scenes: over the scenes). Wall-clock and
process CPU seconds are both reported: on a shared machine the CPU time is the steadier one; the load
average at the start is recorded. Run ``.venv/bin/python benchmarks/synth.py``; prints a table and
writes ``benchmarks/results/synth.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from frinet_cli.synth.dataset import GENERATORS, SynthConfig, prepare_root, write_scene
from frinet_cli.synth.layout import generate_layout
from frinet_cli.synth.scan import ScanConfig, synthesize_scan

RESULTS = Path(__file__).resolve().parent / "results" / "synth.json"


def timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    value = fn()
    return value, time.perf_counter() - wall, time.process_time() - cpu


def layout_rates(count: int, repeats: int) -> dict:
    walls, cpus, rooms = [], [], []
    for r in range(repeats):
        layouts, wall, cpu = timed(lambda r=r: [generate_layout(s) for s in range(r * count, (r + 1) * count)])
        walls.append(count / wall)
        cpus.append(count / cpu)
        rooms.extend(len(layout.rooms) for layout in layouts)
    return {
        "layouts_per_run": count,
        "runs": repeats,
        "layouts_per_s_wall": statistics.median(walls),
        "layouts_per_s_cpu": statistics.median(cpus),
        "mean_rooms": float(np.mean(rooms)),
    }


def scan_rates(points: list[int], scans: int) -> list[dict]:
    layouts = [generate_layout(s) for s in range(scans)]
    synthesize_scan(layouts[0], ScanConfig(points=points[0]), np.random.default_rng(0))  # warm-up
    rows = []
    for n in points:
        walls, cpus, sizes = [], [], []
        for seed, layout in enumerate(layouts):
            run = lambda layout=layout, n=n, seed=seed: synthesize_scan(  # noqa: E731
                layout, ScanConfig(points=n), np.random.default_rng(seed)
            )
            scan, wall, cpu = timed(run)
            walls.append(wall)
            cpus.append(cpu)
            sizes.append(len(scan.points))
        rows.append(
            {
                "points": n,
                "scans": scans,
                "seconds_wall": statistics.median(walls),
                "seconds_cpu": statistics.median(cpus),
                "scans_per_s_wall": 1 / statistics.median(walls),
                "points_per_scan_mean": float(np.mean(sizes)),
                "points_per_scan_min": int(min(sizes)),
            }
        )
    return rows


def scene_cost(points: int, scenes: int, generator: int) -> dict:
    config = SynthConfig(count=scenes + 1, points=points, generator=generator)
    walls, cpus, stages = [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        prepare_root(root, config)  # the dataset's folders, whichever it has
        write_scene(root, "train", scenes, config)  # warm-up: first-call costs of numpy, scipy, Open3D
        for scene_id in range(scenes):
            report, wall, cpu = timed(lambda scene_id=scene_id: write_scene(root, "train", scene_id, config))
            walls.append(wall)
            cpus.append(cpu)
            for stage, seconds in report.timings.items():
                stages.setdefault(stage, []).append(seconds)
    return {
        "generator": generator,
        "points": points,
        "scenes": scenes,
        "seconds_wall": statistics.median(walls),
        "seconds_cpu": statistics.median(cpus),
        "stages_s_wall": {k: statistics.median(v) for k, v in stages.items()},
        "all_seconds_wall": walls,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=300, help="layouts per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of the layout generator")
    parser.add_argument("--scans", type=int, default=8, help="scenes scanned per point setting")
    parser.add_argument("--points", default="150000,200000,300000", help="point settings of the scan benchmark")
    parser.add_argument("--scene-points", type=int, default=150_000, help="points of the whole-scene benchmark")
    parser.add_argument("--scenes", type=int, default=6, help="scenes written by the whole-scene benchmark")
    args = parser.parse_args()

    load = os.getloadavg()[0]
    layouts = layout_rates(args.layouts, args.repeats)
    scans = scan_rates([int(p) for p in args.points.split(",")], args.scans)
    scenes = [scene_cost(args.scene_points, args.scenes, generator) for generator in GENERATORS]
    result = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "load_average_1min": load},
        "layouts": layouts,
        "scans": scans,
        "scenes": scenes,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1))

    console = Console(width=max(Console().width, 100))
    table = Table(title=f"frinet synth (load average {load:.1f} on {os.cpu_count()} CPUs; medians)")
    for column in ("what", "setting", "per second (wall)", "seconds (wall)", "seconds (CPU)", "points/scan"):
        table.add_column(column, justify="left" if column == "what" else "right")
    table.add_row(
        "layouts", f"{layouts['layouts_per_run']} seeds", f"{layouts['layouts_per_s_wall']:.0f}",
        f"{1 / layouts['layouts_per_s_wall']:.4f}", f"{1 / layouts['layouts_per_s_cpu']:.4f}", "",
    )  # fmt: skip
    for row in scans:
        table.add_row(
            "scan", f"{row['points']:,} points", f"{row['scans_per_s_wall']:.1f}",
            f"{row['seconds_wall']:.3f}", f"{row['seconds_cpu']:.3f}", f"{row['points_per_scan_mean']:,.0f}",
        )  # fmt: skip
    for scene in scenes:
        table.add_row(
            f"scene + images, v{scene['generator']}", f"{scene['points']:,} points",
            f"{1 / scene['seconds_wall']:.2f}", f"{scene['seconds_wall']:.2f}", f"{scene['seconds_cpu']:.2f}", "",
        )  # fmt: skip
    console.print(table)
    for scene in scenes:
        stages = ", ".join(f"{k} {v:.2f}" for k, v in scene["stages_s_wall"].items())
        console.print(f"generator {scene['generator']} scene stages (wall s): {stages}")
    console.print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
