"""Per-stage latency of ``frinet predict``: read, preprocess, model, polygons, views, fit, export.

Synthetic flats (``frinet_cli.synth``, ``--flats`` of them) are scanned at 0.2 M and 1 M points and
written as binary PLY. For each preset (``paper`` and ``cpu``, random weights, batch 1, phase-2 decoder)
and for a trained checkpoint (the bundled model unless ``--checkpoint`` says otherwise) the whole predict
path runs ``--runs`` times per flat after one warm-up; each stage's median per flat is taken, and the
table gives the median over the flats (the JSON also the maximum). "views" is the network and its
polygons on the image's seven turned and mirrored copies, which the fitting draws on (``--views``). A
random model's rooms are noise, so only the trained model's "fit" column says what the fitting costs on
real proposals.

For reference the benchmark also times what the official inference does per scene instead of the exact
polygon step: every room's hard occupancy on the dense 256^2 grid (n = 65,536 points). That is the
cost frinet skips by building polygons from the lines and T directly.

From process start: ``frinet predict scan.ply -o plan.geojson -v`` as a user runs it, a fresh process per
run on flats of ``--process-points`` points (default 2 M), timed by the wall clock from the spawn to the
exit (imports, model load, every stage, files written); its CPU seconds and peak memory come from
``os.wait4``, the stage split from its ``-v`` output, and "start-up" is the wall time not spent in a
stage after the model load: the imports before the first stage. Medians of ``--runs`` runs.
``--process-only`` skips the in-process table.

Run: ``.venv/bin/python benchmarks/predict_latency.py`` (a few minutes on 2 cores). Prints a table and
writes ``benchmarks/results/predict_latency.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from frinet_cli.inference import Predictor
from frinet_cli.inference.pipeline import PredictOptions, predict_file
from frinet_cli.inference.predictor import bundled_checkpoint
from frinet_cli.model.config import get_preset
from frinet_cli.model.frinet import FRINet
from frinet_cli.model.union import HardUnion
from frinet_cli.synth.dataset import SynthConfig, make_scene
from frinet_cli.synth.ply import write_ply

RESULTS = Path(__file__).resolve().parent / "results" / "predict_latency.json"
STAGES = ("read", "preprocess", "model", "polygons", "views", "fit", "export", "total")


def make_scan(points: int, folder: Path, seed: int) -> Path:
    config = SynthConfig(count=1, seed=seed, points=points)
    _, _, scan = make_scene(config, 0)
    path = folder / f"scan_{seed}_{points // 1000}k.ply"
    write_ply(path, scan.file_points(), scan.colors)
    return path


def random_predictor(preset_name: str, device: torch.device) -> Predictor:
    torch.manual_seed(0)
    preset = get_preset(preset_name)
    model = FRINet(preset.model)
    model.set_phase("all", "hard")
    return Predictor(model.to(device), preset, device, source=f"random {preset_name}")


def time_process(scan: Path, points: int, folder: Path, runs: int) -> dict:
    """Medians over ``runs`` fresh ``frinet predict`` processes on ``scan`` (one untimed run first, so
    that the file and the libraries are in the page cache as for a user's second run)."""
    from buildings import run_command  # the benchmarks' shared way of timing a command

    args = ["predict", str(scan), "-o", str(folder / "process-plan.geojson")]
    run_command(args)
    samples = [run_command(args) for _ in range(runs)]
    for sample in samples:
        stages = sample["stages_s"]
        sample["startup_s"] = sample["wall_s"] - sum(v for k, v in stages.items() if k != "load model")
    keys = ("wall_s", "cpu_s", "peak_rss_mb", "startup_s")
    median = {key: statistics.median(s[key] for s in samples) for key in keys}
    names = sorted({name for s in samples for name in s["stages_s"]})
    median["stages_s"] = {name: statistics.median(s["stages_s"].get(name, 0.0) for s in samples) for name in names}
    return {"points": points, "runs": runs, **median}


def stage_times(timings: dict[str, float]) -> dict[str, float]:
    preprocess = sum(v for k, v in timings.items() if k.startswith("preprocess:") and k != "preprocess:read")
    return {
        "read": timings.get("preprocess:read", 0.0),
        "preprocess": preprocess,
        "model": timings["network"],
        "polygons": timings["validity"] + timings["polygons"] + timings["rooms"],
        "views": timings.get("other views", 0.0),
        "fit": timings.get("fit", 0.0),
        "export": timings["export"],
    }


def dense_decoder_seconds(predictor: Predictor, image: np.ndarray, runs: int) -> float:
    """The official inference's decoder work: every room's S* on the full image grid."""
    decoder = predictor.model.room_decoder
    size = image.shape[-1]
    xs = (np.arange(size) + 0.5) / size - 0.5
    grid = torch.from_numpy(np.stack(np.meshgrid(xs, xs), -1).reshape(-1, 2)).float().to(predictor.device)
    with torch.inference_mode():
        codes = predictor.model.room_codes(torch.from_numpy(image)[None].to(predictor.device))
        lines = decoder.line_params(codes)
        times = []
        for _ in range(runs):
            start = time.perf_counter()
            for room in range(lines.shape[1]):  # one room at a time, as memory allows on a CPU
                HardUnion().occupancy(decoder.convex_distances(lines[:, room : room + 1], grid))
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def predictors(preset_names: list[str], checkpoint: str, device: torch.device) -> list[tuple[str, Predictor, bool]]:
    """(row name, predictor, random weights?) for each preset's random model and the trained checkpoint."""
    chosen = [(name, random_predictor(name, device), True) for name in preset_names]
    path = bundled_checkpoint() if checkpoint == "bundled" else None if checkpoint == "none" else Path(checkpoint)
    if path is not None:
        chosen.append((path.name, Predictor.from_checkpoint(path, device=str(device)), False))
    return chosen


def time_flat(scan: Path, folder: Path, predictor: Predictor, device: str, runs: int) -> tuple[dict[str, float], int]:
    """Each stage's median over ``runs`` predicts of one scan, after a warm-up, and the rooms it found."""
    outputs = [folder / "plan.dxf", folder / "plan.geojson"]
    predict_file(scan, outputs, None, PredictOptions(device=device), predictor)  # warm-up
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        result = predict_file(scan, outputs, None, PredictOptions(device=device), predictor)
        times = stage_times(result.timings)
        times["total"] = time.perf_counter() - start
        samples.append(times)
    medians = {stage: statistics.median(s[stage] for s in samples) for stage in STAGES}
    return medians, len(result.prediction.floorplan.rooms)


def print_table(rows: list[dict], device: str, runs: int, flats: int) -> None:
    width = max((len(row["preset"]) for row in rows), default=5) + 2
    header = f"{'model':<{width}}{'points':>9}" + "".join(f"{s:>12}" for s in STAGES)
    print(
        f"predict latency on {device} ({platform.processor() or platform.machine()}), "
        f"median of {runs} runs per flat, median over {flats} flat(s), seconds"
    )
    print(header)
    for row in rows:
        if "median_s" in row:
            stages = "".join(f"{row['median_s'][s]:>12.3f}" for s in STAGES)
            print(f"{row['preset']:<{width}}{row['points']:>9}" + stages)
    for row in rows:
        if "dense_grid_decoder_s" in row:
            print(
                f"{row['preset']}: the official dense 256^2 occupancy would add {row['dense_grid_decoder_s']:.2f} s "
                f"to the model's pass (model + dense = {row['model_plus_dense_s']:.2f} s)"
            )


def write_results(out: Path, device: str, process_rows: list[dict], rows: list[dict]) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "benchmark": "predict_latency",
                "device": device,
                "torch": torch.__version__,
                "threads": torch.get_num_threads(),
                "process_rows": process_rows,
                "rows": rows,
            },
            indent=1,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--points", type=int, nargs="+", default=[200_000, 1_000_000])
    parser.add_argument("--presets", nargs="+", default=["paper", "cpu"])
    parser.add_argument("--flats", type=int, default=1, help="synthetic flats (seeds 11, 12, ...)")
    parser.add_argument("--checkpoint", default="bundled",
                        help="trained checkpoint timed beside the random presets ('bundled', a path, or 'none')")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--process-points", type=int, nargs="*", default=[2_000_000],
                        help="flat sizes timed as whole 'frinet predict' processes (none: skip)")
    parser.add_argument("--process-only", action="store_true", help="only the whole-process timing")
    args = parser.parse_args()
    device = torch.device(args.device)

    rows, process_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in args.process_points:
            process_rows.append(time_process(make_scan(n, folder, 11), n, folder, args.runs))
            row = process_rows[-1]
            print(f"frinet predict, {n / 1e6:g} M points, from process start: {row['wall_s']:.2f} s wall "
                  f"({row['startup_s']:.2f} s start-up, {row['stages_s'].get('load model', 0):.2f} s model load), "
                  f"{row['cpu_s']:.2f} s CPU, {row['peak_rss_mb']:.0f} MB peak; median of {args.runs}", flush=True)
            print("  stages: " + ", ".join(f"{k} {v:.2f}" for k, v in row["stages_s"].items()), flush=True)
        seeds = range(11, 11 + args.flats)
        scans = {} if args.process_only else {n: [make_scan(n, folder, seed) for seed in seeds] for n in args.points}
        for name, predictor, random_weights in predictors(args.presets, args.checkpoint, device) if scans else []:
            for n, flats in scans.items():
                timed = [time_flat(scan, folder, predictor, args.device, args.runs) for scan in flats]
                per_flat = [times for times, _ in timed]
                rows.append(
                    {
                        "preset": name,
                        "weights": "random" if random_weights else "trained",
                        "points": n,
                        "runs": args.runs,
                        "flats": len(flats),
                        "median_s": {stage: statistics.median(f[stage] for f in per_flat) for stage in STAGES},
                        "max_s": {stage: max(f[stage] for f in per_flat) for stage in STAGES},
                        "rooms": [rooms for _, rooms in timed],
                    }
                )
            if not random_weights:
                continue
            image = np.zeros((predictor.input_channels, 256, 256), np.float32)
            dense = dense_decoder_seconds(predictor, image, max(1, args.runs // 2))
            model_only = statistics.median(r["median_s"]["model"] for r in rows if r["preset"] == name)
            rows.append(
                {
                    "preset": name,
                    "points": 0,
                    "dense_grid_decoder_s": dense,
                    "model_plus_dense_s": model_only + dense,
                }
            )

    print_table(rows, args.device, args.runs, args.flats)
    write_results(args.out, args.device, process_rows, rows)


if __name__ == "__main__":
    main()
