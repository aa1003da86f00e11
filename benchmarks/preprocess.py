"""Benchmark of ``frinet preprocess``: speed and memory by scan size, and wall quality against ground truth.

Speed: one synthetic flat (``frinet_cli.synth``) scanned at 0.2 M, 1 M and 5 M points and written as the
synthetic scans are (binary PLY, float32 xyz + uchar rgb). Each run is a fresh process that imports
everything first and then times ``preprocess_file`` stage by stage (read, clean, normals, region
growing, RANSAC, rasterise) after one untimed warm-up pass on the same file (a batch worker is warm);
its peak RSS is the peak memory, and its CPU seconds (user + system, all threads) show how much of the
wall time other jobs on the same cores took. Medians of ``--runs`` runs.

Quality: ``--quality-scenes`` synthetic scenes (default scan settings, 300 k points). A pixel of the
height map is a wall pixel when it is non-zero. Precision: the share of wall pixels within
``--tolerance`` pixels of a wall of the layout (its solid: centre line buffered by half the thickness,
so window panes and reveals inside the wall count) and, stricter, of an inner wall face (a GT room
polygon edge). Recall: the share of GT room polygon edges, sampled every half pixel, that have a wall
pixel within the tolerance; ``recall_observed`` counts only the samples where the scan has wall points
(at least 3 within one pixel): the synthetic scanner leaves some walls unseen (occlusion, grazing
angles, missing walls), and no preprocessing can find those.

Run: ``.venv/bin/python benchmarks/preprocess.py`` (about 3-4 minutes on 2 cores). Prints a table and
writes ``benchmarks/results/preprocess.json``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from queue import Empty

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "preprocess.json"
STAGES = ("read", "clean", "normals", "region_growing", "ransac", "rasterise", "evidence")
SCORES = ("precision_solid", "precision_face", "recall", "recall_observed", "observed_share")


def measure_once(path: str, queue) -> None:
    """Child process: import everything, then preprocess one file and report timings and peak memory."""
    import open3d  # noqa: F401  (the import is a one-off per process, not a cost per scan)
    import scipy.spatial  # noqa: F401

    from frinet_cli.pointcloud.preprocess import PreprocessConfig, preprocess_file

    baseline = peak_rss_mb()
    # One untimed pass first: a batch worker is warm (first-call costs of numpy/scipy/Open3D, file cache).
    preprocess_file(path, PreprocessConfig())
    timings: dict[str, float] = {}
    cpu_start, start = cpu_seconds(), time.perf_counter()
    result = preprocess_file(path, PreprocessConfig(), timings=timings)
    total, cpu = time.perf_counter() - start, cpu_seconds() - cpu_start
    queue.put(
        {
            "total_s": total,
            "cpu_s": cpu,
            "stages_s": timings,
            "peak_rss_mb": peak_rss_mb(),
            "baseline_rss_mb": baseline,
            "counts": result.meta["counts"],
        }
    )


def peak_rss_mb() -> float:
    """This process's peak resident memory. Linux's VmHWM starts afresh at exec; ``ru_maxrss`` would
    include the parent's peak, inherited across the spawn."""
    status = Path("/proc/self/status")
    if status.is_file():
        for line in status.read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def run_child(path: Path) -> dict:
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=measure_once, args=(str(path), queue))
    process.start()
    while True:
        try:
            outcome = queue.get(timeout=5)
            break
        except Empty:
            if not process.is_alive():
                raise RuntimeError(f"the measuring process died (exit code {process.exitcode}) on {path}") from None
    process.join()
    return outcome


def timing_benchmark(sizes: list[int], runs: int, seed: int, workdir: Path) -> list[dict]:
    from frinet_cli.synth.dataset import SynthConfig, make_scene
    from frinet_cli.synth.ply import write_ply

    rows = []
    for size in sizes:
        _, layout, scan = make_scene(SynthConfig(count=1, seed=seed, points=size), 0)
        path = write_ply(workdir / f"scan_{size}.ply", scan.file_points(), scan.colors)
        del scan
        outcomes = [run_child(path) for _ in range(runs)]
        stages = {stage: statistics.median(o["stages_s"][stage] for o in outcomes) for stage in STAGES}
        total = statistics.median(o["total_s"] for o in outcomes)
        cpu = statistics.median(o["cpu_s"] for o in outcomes)
        rows.append(
            {
                "points": size,
                "rooms": len(layout.rooms),
                "file_mb": path.stat().st_size / 2**20,
                "runs": runs,
                "total_s": total,
                "cpu_s": cpu,
                "stages_s": stages,
                "points_per_s": size / total,
                "peak_rss_mb": statistics.median(o["peak_rss_mb"] for o in outcomes),
                "baseline_rss_mb": statistics.median(o["baseline_rss_mb"] for o in outcomes),
                "all_totals_s": [o["total_s"] for o in outcomes],
                "all_cpu_s": [o["cpu_s"] for o in outcomes],
                "counts": outcomes[0]["counts"],
            }
        )
        path.unlink()
        print(f"  {size:>9,} points: {total:.2f} s (median of {runs})", file=sys.stderr, flush=True)
    return rows


def quality_benchmark(scenes: int, seed: int, tolerance: float) -> dict:
    from frinet_cli.errors import InputError
    from frinet_cli.pointcloud.preprocess import PreprocessConfig, preprocess
    from frinet_cli.synth.dataset import SynthConfig, make_scene

    config = SynthConfig(count=scenes, seed=seed, points=300_000)
    per_scene = []
    for scene_id in range(scenes):
        _, layout, scan = make_scene(config, scene_id)
        try:
            result = preprocess(scan.file_points(), PreprocessConfig(units=scan.units))
        except InputError as exc:
            per_scene.append({"scene": scene_id, "error": exc.reason, **dict.fromkeys(SCORES, 0.0)})
            continue
        scores = wall_scores(result, layout, scan, tolerance)
        per_scene.append(
            {"scene": scene_id, "clutter": scan.clutter, "diagonal": bool(layout.tags.get("diagonal_walls")), **scores}
        )
        print(
            f"  scene {scene_id}: " + ", ".join(f"{k} {v:.3f}" for k, v in scores.items()), file=sys.stderr, flush=True
        )
    summary = {}
    for key in SCORES:
        values = np.array([s[key] for s in per_scene])
        summary[key] = {"mean": float(values.mean()), "median": float(np.median(values)), "min": float(values.min()),
                        "share_at_least_0.9": float((values >= 0.9).mean())}  # fmt: skip
    return {
        "scenes": scenes,
        "seed": seed,
        "points": 300_000,
        "tolerance_px": tolerance,
        "summary": summary,
        "per_scene": per_scene,
    }


def wall_scores(result, layout, scan, tolerance: float) -> dict:
    import shapely
    from scipy.spatial import cKDTree
    from shapely.ops import unary_union

    transform = result.transform
    rows, cols = np.nonzero(result.height > 0)
    wall_pixels = np.c_[cols, rows].astype(np.float64)
    if len(wall_pixels) == 0:
        return dict.fromkeys(SCORES, 0.0)
    # The layout's frame -> the scan's: GT geometry drawn in pixels through the result's own transform.
    solids = unary_union([w.line.buffer(w.thickness / 2, cap_style="flat", join_style="mitre") for w in layout.walls])
    solids_px = shapely.transform(solids, lambda xy: transform.world_to_pixel(scan.to_scan_frame(xy)))
    faces_px = unary_union(
        [
            shapely.transform(r.polygon.exterior, lambda xy: transform.world_to_pixel(scan.to_scan_frame(xy)))
            for r in layout.rooms
        ]
    )
    points = shapely.points(wall_pixels)
    precision_solid = float((shapely.distance(solids_px, points) <= tolerance).mean())
    precision_face = float((shapely.distance(faces_px, points) <= tolerance).mean())
    samples = []
    for room in layout.rooms:
        ring = shapely.transform(room.polygon.exterior, lambda xy: transform.world_to_pixel(scan.to_scan_frame(xy)))
        steps = np.arange(0.0, ring.length, 0.5)
        samples.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, steps)))
    samples = np.concatenate(samples)
    covered = cKDTree(wall_pixels).query(samples)[0] <= tolerance
    # The walls the scan saw: face samples with at least 3 scanned wall points within one pixel.
    from frinet_cli.synth.surfaces import WALL

    scanned = transform.world_to_pixel(scan.points[scan.kind == WALL, :2])
    observed = np.array([len(n) >= 3 for n in cKDTree(scanned).query_ball_point(samples, 1.0)])
    return {
        "precision_solid": precision_solid,
        "precision_face": precision_face,
        "recall": float(covered.mean()),
        "recall_observed": float(covered[observed].mean()) if observed.any() else 0.0,
        "observed_share": float(observed.mean()),
    }


def print_tables(timing: list[dict], quality: dict | None) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=140)
    table = Table(title="frinet preprocess: seconds per stage (median), one synthetic flat")
    for column in ("points", *STAGES, "total", "CPU s", "points/s", "peak RSS"):
        table.add_column(column, justify="right")
    for row in timing:
        table.add_row(
            f"{row['points'] / 1e6:.1f} M",
            *(f"{row['stages_s'][s]:.3f}" for s in STAGES),
            f"{row['total_s']:.2f}",
            f"{row['cpu_s']:.2f}",
            f"{row['points_per_s'] / 1e6:.2f} M",
            f"{row['peak_rss_mb']:.0f} MB",
        )
    console.print(table)
    if quality:
        table = Table(
            title=f"wall pixels vs GT, {quality['scenes']} synthetic scenes, tolerance {quality['tolerance_px']} px"
        )
        for column in ("metric", "mean", "median", "min", "scenes >= 0.9"):
            table.add_column(column, justify="right")
        for key, values in quality["summary"].items():
            table.add_row(
                key,
                f"{values['mean']:.3f}",
                f"{values['median']:.3f}",
                f"{values['min']:.3f}",
                f"{values['share_at_least_0.9']:.0%}",
            )
        console.print(table)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[200_000, 1_000_000, 5_000_000])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--quality-scenes", type=int, default=30)
    parser.add_argument("--tolerance", type=float, default=1.5, help="pixels")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as workdir:
        timing = timing_benchmark(args.sizes, args.runs, args.seed, Path(workdir))
    load_after = os.getloadavg()
    quality = quality_benchmark(args.quality_scenes, args.seed, args.tolerance) if args.quality_scenes else None
    print_tables(timing, quality)
    print(f"load average (1, 5, 15 min) before/after timing: {load_before} / {load_after}", file=sys.stderr)
    report = {
        "benchmark": "preprocess",
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "platform": platform.platform(),
            # Other jobs on the same cores slow every stage; the load average says how busy they were.
            "load_average_1_5_15_before": load_before,
            "load_average_1_5_15_after": load_after,
        },
        "timing": timing,
        "quality": quality,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(report, indent=1))
    tmp.replace(args.out)
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
