"""Per-stage latency of ``frinet predict``: read, preprocess, model, polygons, views, fit, export.

One synthetic flat (``frinet_cli.synth``) is scanned at 0.2 M and 1 M points and written as binary PLY.
For each preset (``paper`` and ``cpu``, random weights, batch 1, phase-2 decoder) the whole predict
path runs ``--runs`` times after one warm-up, and each stage's median is reported. "views" is the network
and its polygons on the image's seven turned and mirrored copies, which the fitting draws on (``--views``).

For reference the benchmark also times what the official inference does per scene instead of the exact
polygon step: every room's hard occupancy on the dense 256^2 grid (n = 65,536 points). That is the
cost frinet skips by building polygons from the lines and T directly.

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
    path = folder / f"scan_{points // 1000}k.ply"
    write_ply(path, scan.file_points(), scan.colors)
    return path


def random_predictor(preset_name: str, device: torch.device) -> Predictor:
    torch.manual_seed(0)
    preset = get_preset(preset_name)
    model = FRINet(preset.model)
    model.set_phase("all", "hard")
    return Predictor(model.to(device), preset, device, source=f"random {preset_name}")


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--points", type=int, nargs="+", default=[200_000, 1_000_000])
    parser.add_argument("--presets", nargs="+", default=["paper", "cpu"])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    device = torch.device(args.device)

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scans = {n: make_scan(n, folder, seed=11) for n in args.points}
        for preset_name in args.presets:
            predictor = random_predictor(preset_name, device)
            for n, scan in scans.items():
                outputs = [folder / "plan.dxf", folder / "plan.geojson"]
                predict_file(scan, outputs, None, PredictOptions(device=args.device), predictor)  # warm-up
                samples = []
                for _ in range(args.runs):
                    start = time.perf_counter()
                    result = predict_file(scan, outputs, None, PredictOptions(device=args.device), predictor)
                    times = stage_times(result.timings)
                    times["total"] = time.perf_counter() - start
                    samples.append(times)
                median = {stage: statistics.median(s[stage] for s in samples) for stage in STAGES}
                rows.append(
                    {
                        "preset": preset_name,
                        "points": n,
                        "runs": args.runs,
                        "median_s": median,
                        "rooms": len(result.prediction.floorplan.rooms),
                    }
                )
            image = np.zeros((predictor.input_channels, 256, 256), np.float32)
            dense = dense_decoder_seconds(predictor, image, max(1, args.runs // 2))
            model_only = statistics.median(r["median_s"]["model"] for r in rows if r["preset"] == preset_name)
            rows.append(
                {
                    "preset": preset_name,
                    "points": 0,
                    "dense_grid_decoder_s": dense,
                    "model_plus_dense_s": model_only + dense,
                }
            )

    header = f"{'preset':<7}{'points':>9}" + "".join(f"{s:>12}" for s in STAGES)
    print(
        f"predict latency on {args.device} ({platform.processor() or platform.machine()}), "
        f"median of {args.runs} runs, seconds"
    )
    print(header)
    for row in rows:
        if "median_s" in row:
            print(f"{row['preset']:<7}{row['points']:>9}" + "".join(f"{row['median_s'][s]:>12.3f}" for s in STAGES))
    for row in rows:
        if "dense_grid_decoder_s" in row:
            print(
                f"{row['preset']}: the official dense 256^2 occupancy would add {row['dense_grid_decoder_s']:.2f} s "
                f"to the model's pass (model + dense = {row['model_plus_dense_s']:.2f} s)"
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps(
            {
                "benchmark": "predict_latency",
                "device": args.device,
                "torch": torch.__version__,
                "threads": torch.get_num_threads(),
                "rows": rows,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
