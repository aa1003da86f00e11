"""Time and peak memory of ``frinet preprocess`` and ``frinet predict`` against the point count.

A whole floor is made by tiling one synthetic flat (``frinet synth``, ``--flat-points`` points, seed
``--seed``) in a grid of flats 1 m apart, one flat per ``--flat-points``, and writing it as a binary
PLY of float32 x, y, z; the point density per square metre is the flat's at every size, so the time
per million points should stay flat if the cost is linear in the scan. Sizes: ``--sizes`` million
points (default 1, 2, 5, 10, 20, 50), stopping after ``--max-points`` million. ``--storeys N`` stacks N
such floors, a storey each (the points spread over them).

Each command runs as its own process, as a user runs it (``.venv/bin/frinet``, process start to files
written), timed by the wall clock; its peak memory is the child's own ``ru_maxrss`` (``os.wait4``) and
its CPU seconds (user + system) show how much of the wall time other work on the same cores took.
The per-stage split comes from the command's ``-v`` output. The table gives seconds per million points
at each size as a ratio to the smallest size's.

Run: ``.venv/bin/python benchmarks/buildings.py --max-points 5`` (a few minutes on 2 cores; 50 M points
take about 10 GB of disk). Prints a table and writes ``benchmarks/results/buildings-scaling.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "buildings-scaling.json"
FRINET = Path(sys.executable).with_name("frinet")
GAP_M = 1.0  # between neighbouring flats of the tiled floor
SLAB_M = 0.3  # between a storey's ceiling and the floor above


def make_flat(folder: Path, points: int, seed: int) -> Path:
    subprocess.run([str(FRINET), "synth", str(folder / "flat"), "--count", "1", "--points", str(points),
                    "--seed", str(seed), "--no-images", "-q"], check=True)  # fmt: skip
    return next((folder / "flat" / "scans").rglob("*.ply"))


def tile_floor(flat: Path, tiles: int, out: Path, storeys: int = 1) -> Path:
    """``tiles`` copies of ``flat`` in a near-square grid on each of ``storeys`` storeys (the flat's own
    height plus a ``SLAB_M`` slab apart), written one flat at a time (no more than one flat's points in
    memory however large the building)."""
    from frinet_cli.pointcloud.ply import read_ply

    points, _ = read_ply(flat, with_colors=False)
    lower, upper = points.min(axis=0), points.max(axis=0)
    pitch = upper[:2] - lower[:2] + GAP_M
    storey_height = upper[2] - lower[2] + SLAB_M
    columns = math.ceil(math.sqrt(tiles))
    header = ("ply\nformat binary_little_endian 1.0\ncomment tiled by benchmarks/buildings.py\n"
              f"element vertex {len(points) * tiles * storeys}\nproperty float x\nproperty float y\n"
              "property float z\nend_header\n")  # fmt: skip
    with open(out, "wb") as handle:
        handle.write(header.encode("ascii"))
        for storey in range(storeys):
            for tile in range(tiles):
                shift = np.array([(tile % columns) * pitch[0], (tile // columns) * pitch[1], storey * storey_height])
                handle.write((points + shift).astype("<f4").tobytes())
    return out


def run_command(args: list[str]) -> dict:
    """Wall seconds, CPU seconds and peak RSS of one command, and the stage times its -v output prints."""
    start = time.perf_counter()
    child = subprocess.Popen([str(FRINET), *args, "-v"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise RuntimeError(f"frinet {' '.join(args)} failed ({child.returncode}):\n{output[-2000:]}")
    stages = {name: float(ms) / 1000 for name, ms in re.findall(r"^\s*([\w: ]+?):\s+([\d.]+) ms$", output, re.M)}
    match = re.search(r"stage times: (.*)", output)
    if match:
        stages.update({k: float(v) for k, v in re.findall(r"(\w+) ([\d.]+) s", match.group(1))})
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": usage.ru_maxrss / 1024,
            "stages_s": stages}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="1,2,5,10,20,50", help="million points, comma-separated")
    parser.add_argument("--max-points", type=float, default=50.0, help="stop after this many million points")
    parser.add_argument("--flat-points", type=int, default=1_000_000, help="points of the tiled flat")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--storeys", type=int, default=1, help="storeys the points are spread over, stacked")
    parser.add_argument("--commands", default="preprocess,predict")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--keep", type=Path, default=None, help="folder for the scans (default: a temporary one)")
    args = parser.parse_args()
    sizes = [float(s) for s in args.sizes.split(",") if float(s) <= args.max_points]
    commands = args.commands.split(",")
    rows = []
    with tempfile.TemporaryDirectory(dir=args.keep) as tmp:
        folder = Path(tmp)
        flat = make_flat(folder, args.flat_points, args.seed)
        for size in sizes:
            tiles = max(1, round(size * 1e6 / args.flat_points / args.storeys))
            scan = tile_floor(flat, tiles, folder / f"floor_{tiles}.ply", args.storeys)
            flats = tiles * args.storeys
            row = {"points": flats * args.flat_points, "flats": flats, "storeys": args.storeys,
                   "file_mb": scan.stat().st_size / 2**20}
            for command in commands:
                out = folder / ("out.frinet.npz" if command == "preprocess" else "out.geojson")
                row[command] = run_command([command, str(scan), "-o", str(out)])
                print(f"{row['points'] / 1e6:5.0f} M {command:>10}: {row[command]['wall_s']:7.1f} s, "
                      f"{row[command]['peak_rss_mb']:6.0f} MB", flush=True)  # fmt: skip
            rows.append(row)
            scan.unlink()
    for command in commands:
        base = rows[0][command]["wall_s"] / (rows[0]["points"] / 1e6)
        for row in rows:
            per_million = row[command]["wall_s"] / (row["points"] / 1e6)
            row[command]["s_per_million"] = per_million
            row[command]["ratio_to_smallest"] = per_million / base
    print_table(rows, commands)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "note": "wall clock on a machine whose cores other jobs shared; cpu_s is this process's own work",
        "flat_points": args.flat_points,
        "storeys": args.storeys,
        "seed": args.seed,
        "rows": rows,
    }
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {args.out}")


def print_table(rows: list[dict], commands: list[str]) -> None:
    head = f"{'points':>8} {'flats':>5}"
    for command in commands:
        head += f" | {command + ' s':>13} {'cpu s':>7} {'peak MB':>8} {'s/M':>6} {'ratio':>5}"
    print(head)
    for row in rows:
        line = f"{row['points'] / 1e6:7.0f}M {row['flats']:5d}"
        for command in commands:
            r = row[command]
            line += (f" | {r['wall_s']:13.1f} {r['cpu_s']:7.1f} {r['peak_rss_mb']:8.0f} {r['s_per_million']:6.2f}"
                     f" {r['ratio_to_smallest']:5.2f}")  # fmt: skip
        print(line)


if __name__ == "__main__":
    main()
