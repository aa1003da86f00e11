"""Accuracy on whole buildings: every storey found, and every flat as good as the same flat scanned alone.

Data: a split of ``frinet synth DIR --buildings N`` (``DIR/scans/buildings/<id>.ply`` and
``DIR/gt/buildings/<id>.json``). Each building is predicted as a user predicts it (``frinet predict``'s
pipeline: storeys found, each storey predicted on its own, a large floor in windows). Each flat is then
scored twice in its own frame (the 256² image its own scan preprocesses to), with the RoomFormer
protocol of ``frinet evaluate --dataset synthetic``:

* **in the building**: the building plan's rooms of that storey that lie mostly (half their area) inside
  the flat's outline;
* **alone**: the same flat's points alone (the ground truth's ``point_range``: that flat's own scan)
  through the same pipeline, as a scan of one flat.

The corridor, the stair core and the hall are rooms of the building plan but of no flat, so they are
not scored here. Storeys: found when the count matches and every floor and ceiling lies within 5 cm.

Run: ``.venv/bin/python benchmarks/buildings_accuracy.py --data DIR [--limit N] [--fit evidence none]``
(``--no-regions``: FRI-Net alone's rooms from windows over the whole floor, as before regions;
``--fit-config '{"void_width_m": 0}'``: the fitting without the rule for gaps between walls; ``--out``
another JSON).
Prints a table and writes ``benchmarks/results/buildings-accuracy.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from shapely import Polygon, unary_union

from frinet_cli.atomic import write_text
from frinet_cli.errors import InputError
from frinet_cli.evaluation.metrics import evaluate_scene
from frinet_cli.evaluation.protocol import get_protocol
from frinet_cli.evaluation.summary import summarize
from frinet_cli.fitting import FitConfig
from frinet_cli.inference import FitMode, PlanConfig, Predictor, bundled_checkpoint
from frinet_cli.inference.pipeline import Pipeline, PredictOptions, predict_file
from frinet_cli.inference.scene import SceneInput
from frinet_cli.inference.windows import WindowConfig
from frinet_cli.pointcloud.io import read_points
from frinet_cli.pointcloud.preprocess import PreprocessConfig, preprocess

RESULTS = Path(__file__).resolve().parent / "results" / "buildings-accuracy.json"
METHOD_NAMES = {FitMode.none: "FRI-Net alone", FitMode.evidence: "fitted"}
LEVEL_TOLERANCE_M = 0.05


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a folder of 'frinet synth --buildings'")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--limit", type=int, default=None, help="the first N buildings only")
    parser.add_argument("--fit", nargs="+", type=FitMode, default=list(METHOD_NAMES), choices=list(METHOD_NAMES),
                        metavar="{none,evidence}")  # fmt: skip
    parser.add_argument("--views", type=int, default=8, choices=range(1, 9), metavar="1-8")
    parser.add_argument("--metres-per-pixel", type=float, default=PreprocessConfig.large_metres_per_pixel,
                        help="the resolution a large floor is drawn at (PreprocessConfig.large_metres_per_pixel)")
    parser.add_argument("--overlap", type=int, default=WindowConfig.overlap, help="pixels two windows share")
    parser.add_argument("--regions", action=argparse.BooleanOptionalAction, default=WindowConfig.regions,
                        help="cut a large floor at its walls into flat-sized regions (WindowConfig.regions); "
                             "--no-regions: windows over the whole floor")  # fmt: skip
    parser.add_argument("--fit-config", type=json.loads, default={}, metavar="JSON",
                        help="FitConfig fields to change, e.g. '{\"void_width_m\": 0}'")
    parser.add_argument("--out", type=Path, default=RESULTS)
    return parser.parse_args()


def main() -> None:
    args = _arguments()
    checkpoint = args.checkpoint or bundled_checkpoint()
    predictor = Predictor.from_checkpoint(checkpoint, device="cpu")
    protocol = get_protocol("synthetic")

    gts = sorted((args.data / "gt" / "buildings").glob("*.json"))[: args.limit]
    if not gts:
        raise SystemExit(f"no buildings in {args.data}/gt/buildings")
    flats = {mode: {"building": [], "alone": []} for mode in args.fit}
    storeys = {"buildings": 0, "found": 0, "storeys": 0, "level_errors_m": []}
    seconds = {mode: [] for mode in args.fit}
    rows = []
    for gt_path in gts:
        truth = json.loads(gt_path.read_text())
        scan = args.data / "scans" / "buildings" / f"{gt_path.stem}.ply"
        points, _ = read_points(scan, with_colors=False)
        alone_scans: dict[str, object] = {}  # each flat alone preprocessed once, for every fit mode
        for mode in args.fit:
            windows = WindowConfig(overlap=args.overlap, regions=args.regions)
            plan = PlanConfig.scoring(fit=mode, views=args.views, windows=windows,
                                      fit_config=FitConfig(**args.fit_config))
            options = PredictOptions(device="cpu", plan=plan,
                                     preprocess=PreprocessConfig(large_metres_per_pixel=args.metres_per_pixel))
            start = time.perf_counter()
            result = predict_file(scan, [], None, options, predictor)
            seconds[mode].append(time.perf_counter() - start)
            if mode is args.fit[0]:
                _score_storeys(result, truth, storeys)
            by_storey = {p.floorplan.storey: p.floorplan.rooms for p in result.predictions}
            pipeline = Pipeline(predictor, plan)
            for flat in truth["flats"]:
                scores = _score_flat(flat, truth, points, by_storey, pipeline, protocol, alone_scans)
                flats[mode]["building"].append(scores[0])
                flats[mode]["alone"].append(scores[1])
        rows.append({"building": truth["building_id"], "storeys": len(truth["storeys"]), "flats": len(truth["flats"]),
                     "points": int(len(points))})  # fmt: skip
        print(f"building {truth['building_id']}: {len(truth['storeys'])} storeys, {len(truth['flats'])} flats, "
              f"{len(points) / 1e6:.2f} M points", flush=True)  # fmt: skip

    table = {}
    print(f"\n{len(gts)} buildings, {sum(len(v['building']) for v in flats.values()) // len(args.fit)} flats; "
          f"P / R / F1 in %, per flat in its own frame")  # fmt: skip
    print(f"{'method':<15}{'flat scored':<14}{'room':>18}{'corner':>18}{'angle':>18}")
    for mode in args.fit:
        table[mode.value] = {}
        for where in ("building", "alone"):
            summary = summarize(flats[mode][where])
            cells = {k: [round(100 * v, 1) for v in (p.precision, p.recall, p.f1)]
                     for k, p in (("room", summary.room), ("corner", summary.corner), ("angle", summary.angle))}
            table[mode.value][where] = cells
            print(f"{METHOD_NAMES[mode]:<15}{where:<14}" + "".join(f"{'/'.join(map(str, cells[k])):>18}"
                                                               for k in ("room", "corner", "angle")))  # fmt: skip
    errors = np.array(storeys["level_errors_m"])
    print(f"storeys: {storeys['found']} of {storeys['buildings']} buildings with every storey found "
          f"({storeys['storeys']} storeys); floor/ceiling error median {100 * np.median(errors):.1f} cm, "
          f"max {100 * errors.max():.1f} cm")  # fmt: skip
    for mode in args.fit:
        print(f"{METHOD_NAMES[mode]}: seconds per building median {np.median(seconds[mode]):.1f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_text(args.out, json.dumps({
        "benchmark": "buildings-accuracy", "data": str(args.data), "checkpoint": str(checkpoint),
        "views": args.views, "large_metres_per_pixel": args.metres_per_pixel, "overlap": args.overlap,
        "regions": args.regions, "fit_config": args.fit_config,
        "flats": table, "storeys": {**storeys, "level_errors_m": errors.tolist()},
        "seconds_per_building": {m.value: seconds[m] for m in args.fit}, "buildings": rows,
    }, indent=1) + "\n")  # fmt: skip
    print(f"wrote {args.out}")


def _score_storeys(result, truth: dict, counts: dict) -> None:
    found = [p.floorplan.levels for p in result.predictions]
    expected = truth["storeys"]
    counts["buildings"] += 1
    counts["storeys"] += len(expected)
    if len(found) != len(expected) or any(level is None for level in found):
        return
    errors = [abs(level.floor_z - s["floor_z"]) for level, s in zip(found, expected)]
    errors += [abs(level.ceiling_z - s["ceiling_z"]) for level, s in zip(found, expected)]
    counts["level_errors_m"] += errors
    counts["found"] += int(max(errors) <= LEVEL_TOLERANCE_M)


def _score_flat(flat: dict, truth: dict, points: np.ndarray, by_storey: dict, pipeline: Pipeline, protocol,
                alone_scans: dict):  # fmt: skip
    """The flat's metrics in its own frame: the building plan's rooms in it, and the flat predicted alone."""
    storey = truth["storeys"][flat["storey"]]
    rooms = [Polygon(r["polygon"]) for r in storey["rooms"] if r.get("flat") == flat["id"]]
    if flat["id"] not in alone_scans:
        alone_scans[flat["id"]] = _flat_alone(flat, points)
    alone = alone_scans[flat["id"]]
    transform = alone.transform
    outline = unary_union([room.buffer(0.3, join_style="mitre") for room in rooms])
    in_building = [room.polygon for room in by_storey.get(flat["storey"], [])
                   if room.polygon.intersection(outline).area >= 0.5 * room.polygon.area]  # fmt: skip
    on_its_own = [room.polygon for room in pipeline.run(SceneInput.from_preprocess(alone)).prediction.floorplan.rooms]

    def pixels(polygons):
        return [transform.world_to_pixel(np.asarray(p.exterior.coords)[:-1]) for p in polygons]

    shape = (transform.height, transform.width)
    gt = pixels(rooms)
    return (evaluate_scene(gt, pixels(in_building), protocol, shape),
            evaluate_scene(gt, pixels(on_its_own), protocol, shape))  # fmt: skip



def _flat_alone(flat: dict, points: np.ndarray):
    """The flat's own points preprocessed as a scan of one flat."""
    first, end = flat["point_range"]
    try:
        return preprocess(points[first:end], PreprocessConfig(units="m"))
    except InputError as exc:  # too sparse alone to show a wall plane: framed by its density image, scored as is
        print(f"  flat {flat['id']} alone: {exc.reason}; predicted from its density image alone", flush=True)
        return preprocess(points[first:end], PreprocessConfig(units="m", allow_no_walls=True))


if __name__ == "__main__":
    main()
