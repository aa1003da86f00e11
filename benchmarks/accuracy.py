"""Accuracy of a checkpoint on a synthetic test split: Room / Corner / Angle P, R, F1, overall and by subset.

The metric is the RoomFormer/MonteFloor protocol as ``frinet evaluate --dataset synthetic`` runs it
(room IoU > 0.5, corners within 10 px, angles within 5 degrees, per-scene P and R averaged over scenes,
F1 from the averages). Scenes with no prediction count as 0 (the "all scenes" line of evaluate).
Subsets come from the ground truth's scene tags: Manhattan, with diagonal walls, rotated scans, heavy
clutter, single rooms.

The paper's Structured3D numbers are printed beside them for reference only: a different dataset.

Doors and windows get their own table: every scan of the split goes through the preprocess
and its openings are scored against the GT under the metric rule and RoomFormer's window_door rule
(:mod:`frinet_cli.evaluation.openings`). They come from the scan, not the network, so the table does not
depend on the checkpoint; ``--openings-only`` prints it alone. It is written to
``benchmarks/results/openings.json`` (``--openings-out``: elsewhere, as for generator 2's split).

Walls and heights (``--no-walls`` leaves them out): the median error of the wall thickness where both
faces are scanned and of the room heights, on the ground truth's rooms, against the generator's truth
(:mod:`frinet_cli.evaluation.walls`), written to ``benchmarks/results/walls.json``.

Plan rules, on every plan the run makes, at no extra cost: the largest area two rooms share
and the largest gap between a room's ``area_m2`` and its polygon's area, as the GeoJSON states them
(:mod:`frinet_cli.evaluation.plan_rules`), and how many plans break either rule; in the accuracy JSON.
``--limit N`` scores the split's first N scenes only (every table).

Run: ``.venv/bin/python benchmarks/accuracy.py --data /path/to/synth --checkpoint CKPT`` (default:
the bundled model). Prints a table and writes ``benchmarks/results/accuracy.json``. ``--evidence image``
fits to the walls the images show instead of the scan's (the path of Structured3D and density PNGs).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from shapely import Polygon

from frinet_cli.atomic import write_text
from frinet_cli.errors import ConfigError
from frinet_cli.evaluation.plan_rules import PlanRuleCounts
from frinet_cli.evaluation.predictions import read_prediction
from frinet_cli.evaluation.room_errors import GT_KINDS, PREDICTION_KINDS, building_outline, lies_outside
from frinet_cli.evaluation.runner import evaluate_predictor
from frinet_cli.evaluation.summary import summarize
from frinet_cli.fitting import FIT_VIEWS, FitConfig
from frinet_cli.inference import FitMode, PlanConfig, Predictor, bundled_checkpoint
from frinet_cli.synth.ground_truth import TAGS, read_ground_truth

RESULTS = Path(__file__).resolve().parent / "results" / "accuracy.json"
OPENINGS_RESULTS = Path(__file__).resolve().parent / "results" / "openings.json"
WALLS_RESULTS = Path(__file__).resolve().parent / "results" / "walls.json"
# Generator 1's five scene kinds, generator 2's capture switches, generator 3's phone_lidar and open_plan, then
# kinds of open-plan room read from its capture record (where the fitting can go wrong in its own ways).
OPEN_PLAN_SUBSETS = ("open_plan_non_convex", "open_plan_stubs", "open_plan_peninsula", "open_plan_island")
SUBSETS = TAGS + OPEN_PLAN_SUBSETS
METHOD_NAMES = {FitMode.none: "FRI-Net alone", FitMode.evidence: "fitted", FitMode.cells: "cells alone"}
PAPER_STRUCTURED3D = {"room": (99.5, 98.7, 99.1), "corner": (90.8, 84.9, 87.8), "angle": (89.6, 84.3, 86.9)}


# Long on purpose: one network pass per scene feeds every table, printed in the report's order; split up,
# the run's state would travel through a dozen arguments.
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="synthetic dataset root (frinet synth)")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--split", default="test")
    parser.add_argument("--device", default="auto")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument(
        "--fit",
        nargs="+",
        type=FitMode,
        default=list(METHOD_NAMES),
        choices=list(METHOD_NAMES),
        metavar="{none,evidence,cells}",
        help="which outputs to score: none (FRI-Net alone), evidence (fitted), cells (walls alone)",
    )
    parser.add_argument("--openings-only", action="store_true", help="only the doors and windows table")
    parser.add_argument("--no-openings", action="store_true", help="leave out the doors and windows table")
    parser.add_argument("--no-walls", action="store_true", help="leave out the wall thickness and room height lines")
    parser.add_argument("--walls-out", type=Path, default=WALLS_RESULTS, help="where the walls' errors are written")
    parser.add_argument("--limit", type=int, default=None, metavar="N", help="only the split's first N scenes")
    parser.add_argument(
        "--fit-config", type=_fit_config, default=FitConfig(), metavar="JSON",
        help='fitting parameters to change, as JSON, e.g. \'{"grow_m": 2.0}\' (fields of frinet_cli.fitting.FitConfig)',
    )
    parser.add_argument(
        "--evidence", choices=("auto", "image"), default="auto",
        help="what the fitting fits to: auto (the scan's saved evidence) or image (the walls the density and "
             "height images show, as for Structured3D)",
    )
    parser.add_argument(
        "--views", type=int, default=FIT_VIEWS, choices=range(1, 9), metavar="1-8",
        help=f"network passes (turned and mirrored images) the fitted output draws on (default {FIT_VIEWS})",
    )
    parser.add_argument(
        "--openings-out", type=Path, default=OPENINGS_RESULTS, help="where the doors and windows table is written"
    )
    args = parser.parse_args()
    if args.openings_only:
        _openings_table(args.data, args.split, args.openings_out)
        return
    checkpoint = args.checkpoint or bundled_checkpoint()
    if checkpoint is None:
        raise SystemExit("no --checkpoint and no bundled model")

    tags = {}
    results, table, errors_cm, seconds, outside, kinds = {}, {}, {}, {}, {}, {}
    rules = {mode: PlanRuleCounts() for mode in args.fit}  # the two plan rules, on every plan made
    predictor = _OncePerImage(Predictor.from_checkpoint(checkpoint, device=args.device))
    for mode in args.fit:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as saved:
            plan = PlanConfig.scoring(fit=mode, fit_config=args.fit_config, views=args.views, evidence=args.evidence)
            result = evaluate_predictor(
                predictor, "synthetic", args.data, split=args.split, save_predictions=saved, plan=plan,
                limit=args.limit, on_plan=rules[mode].add,
            )
            seconds[mode] = time.perf_counter() - start
            for record in result.scenes:
                if record.scene_id not in tags:
                    gt_path = args.data / "gt" / args.split / f"{record.scene_id:05d}.json"
                    tags[record.scene_id] = _scene_tags(gt_path)
            outside[mode] = _rooms_outside(result, tags)
        results[mode] = result
        table[mode] = _subset_table(result, tags)
        errors_cm[mode] = result.corner_error_cm()
        kinds[mode] = result.room_errors.to_dict()

    print(f"accuracy of {checkpoint} on {args.data} ({args.split}), RoomFormer protocol, P / R / F1 in %")
    print(f"{'subset':<16}{'method':<14}{'scenes':>7}  {'room':>18}  {'corner':>18}  {'angle':>18}")
    for name in next(iter(table.values())):
        for mode in args.fit:
            row = table[mode][name]
            cells = "  ".join(f"{'/'.join(f'{v:.1f}' for v in row[k]):>18}" for k in ("room", "corner", "angle"))
            print(f"{name:<16}{METHOD_NAMES[mode]:<14}{row['scenes']:>7}  {cells}")
    paper = "  ".join(f"{'/'.join(f'{v:.1f}' for v in PAPER_STRUCTURED3D[k]):>18}" for k in ("room", "corner", "angle"))
    print(f"{'paper (S3D)':<16}{'FRI-Net':<14}{'':>7}  {paper}   <- Structured3D, a different dataset")
    for mode in args.fit:
        e = errors_cm[mode]
        if e and e["n"]:
            print(
                f"{METHOD_NAMES[mode]}: corner error of matched corners: "
                f"median {e['median']:.1f} cm, p90 {e['p90']:.1f} cm"
            )
    for mode in args.fit:
        counts = outside[mode]
        print(
            f"{METHOD_NAMES[mode]}: rooms outside the building: {counts['all']} in all scenes, "
            f"{counts['exterior_clutter']} in the {counts['exterior_clutter_scenes']} exterior-clutter scenes"
            + (f", of them {counts['walked_out']} in the {counts['walked_out_scenes']} where the operator walked out"
               " onto the entrance patch" if counts["walked_out_known"] and counts["exterior_clutter_scenes"] else "")
        )
    _print_room_errors(kinds)
    # The network runs once per image (the first mode); later modes' per-scene seconds are what they add:
    # reading the evidence and fitting.
    scene_seconds = {}
    for index, (mode, result) in enumerate(results.items()):
        times = np.array([r.inference_seconds for r in result.scored if r.inference_seconds is not None])
        if len(times):
            scene_seconds[mode] = {"after_network": index > 0, "median": float(np.median(times)),
                                   "p95": float(np.percentile(times, 95)), "max": float(times.max())}
            what = "network + its polygons"
            if index > 0:
                what = "evidence + fitting, the network's output reused"
                if mode is FitMode.evidence and args.views > 1:
                    what += f", + the network on {args.views - 1} more views"
            print(f"{METHOD_NAMES[mode]}: seconds per scene ({what}): median {np.median(times):.3f}, "
                  f"p95 {np.percentile(times, 95):.3f}, max {times.max():.3f}")
    fallbacks = sum(1 for r in results.get(FitMode.evidence, next(iter(results.values()))).scenes if r.fit_note)
    print(f"scenes where fitting fell back to the network's rooms: {fallbacks}")
    for mode in args.fit:
        print(rules[mode].describe(METHOD_NAMES[mode]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_text(
        args.out,
        json.dumps(
            {
                "benchmark": "accuracy",
                "checkpoint": str(checkpoint),
                "data": str(args.data),
                "split": args.split,
                "seconds": seconds,
                "scene_seconds": scene_seconds,
                "methods": {m: METHOD_NAMES[m] for m in args.fit},
                "fit_config": args.fit_config.to_dict(),
                "views": args.views,
                "evidence": args.evidence,
                "subsets": table,
                "corner_error_cm": errors_cm,
                "fit_fallbacks": fallbacks,
                "rooms_outside_building": outside,
                "room_errors": kinds,
                "plan_rules": {m: rules[m].summary() for m in args.fit},
                "limit": args.limit,
                "missing": {m: [r.scene_id for r in res.missing] for m, res in results.items()},
                "failed": {m: [r.scene_id for r in res.failed] for m, res in results.items()},
                "paper_structured3d_reference": PAPER_STRUCTURED3D,
            },
            indent=1,
        ),
    )
    if not args.no_openings:
        _openings_table(args.data, args.split, args.openings_out)
    if not args.no_walls:
        _walls_table(args.data, args.split, args.walls_out, args.limit)


def _walls_table(data: Path, split: str, out: Path, limit: int | None = None) -> None:
    """Wall thickness where both faces are scanned, and room heights, against the generator's truth
    (:func:`frinet_cli.evaluation.walls.synthetic_wall_errors`: the measurement alone, on the true rooms)."""
    from frinet_cli.evaluation.walls import synthetic_wall_errors

    start = time.perf_counter()
    errors = synthetic_wall_errors(data, split, limit)
    print(errors.describe())
    out.parent.mkdir(parents=True, exist_ok=True)
    summary = {"benchmark": "walls", "data": str(data), "split": split, "limit": limit,
               "seconds": time.perf_counter() - start}  # fmt: skip
    write_text(out, json.dumps({**summary, **errors.summary()}, indent=1))


def _openings_table(data: Path, split: str, out: Path) -> None:
    """Door and window P / R / F1 (metric rule and RoomFormer's), median width and centre errors."""
    from frinet_cli.evaluation.openings import score_scans_openings

    start = time.perf_counter()
    summary = score_scans_openings(data, split)
    if summary is None:
        print(f"no scans with opening ground truth in {data}/scans/{split}")
        return
    print(f"doors and windows measured in the {summary['scenes']} scans of {data} ({split}), P / R / F1 in %")
    print(
        f"{'kind':<8}{'GT':>6}{'pred':>6}  {'metric rule':>18}  {'RoomFormer rule':>18}  "
        f"{'width err':>10}  {'centre err':>10}"
    )
    for kind in ("door", "window"):
        row, metric, roomformer = summary[kind], summary[kind]["metric"], summary[kind]["roomformer"]
        cells = ["/".join(f"{100 * r[k]:.1f}" for k in ("precision", "recall", "f1")) for r in (metric, roomformer)]
        errors = [metric[k] for k in ("median_width_error_m", "median_centre_error_m")]
        errors_text = [f"{100 * e:.1f} cm" if e is not None else "-" for e in errors]
        print(
            f"{kind:<8}{row['gt']:>6}{row['pred']:>6}  {cells[0]:>18}  {cells[1]:>18}  "
            f"{errors_text[0]:>10}  {errors_text[1]:>10}"
        )
    for name, rule in summary["rules"].items():
        print(f"{name} rule: {rule}")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text(
        out,
        json.dumps(
            {
                "benchmark": "openings",
                "data": str(data),
                "split": split,
                "seconds": time.perf_counter() - start,
                **summary,
            },
            indent=1,
        ),
    )


class _OncePerImage:
    """The predictor, run once per image: the three outputs scored differ only after the network."""

    def __init__(self, predictor: Predictor):
        self.predictor = predictor
        self.input_channels = predictor.input_channels
        self.uses_height = predictor.uses_height
        self.cache: dict[bytes, object] = {}

    def predict_image(self, image, transform):
        key = hashlib.sha1(image.tobytes()).digest()
        if key not in self.cache:
            self.cache[key] = self.predictor.predict_image(image, transform)
        return self.cache[key]

    def other_views(self, image, transform, views: int):  # only the fitted output asks: not cached
        return self.predictor.other_views(image, transform, views)


def _fit_config(text: str) -> FitConfig:
    try:
        return FitConfig(**json.loads(text)).validate()
    except (ValueError, TypeError, ConfigError) as exc:
        raise argparse.ArgumentTypeError(f"not a FitConfig override ({exc})") from None


def _scene_tags(gt_path: Path) -> dict:
    """The ground truth's tags, plus ``walked_out`` (generator 2: the operator stepped out onto the landing
    or corridor outside the entrance and scanned it from within; None where the record does not say) and
    generator 3's kinds of open-plan room (an L/T/U/stepped one, with stubs of wall, a peninsula where the
    wall was, an island)."""
    if not gt_path.is_file():
        return {}
    gt = read_ground_truth(gt_path)
    capture = gt.get("scan", {}).get("capture") or {}
    exterior = capture.get("exterior", {})
    plan = capture.get("open_plan") or {}
    kinds = dict(zip(OPEN_PLAN_SUBSETS, (plan.get("shape") in ("L", "T", "U", "step"), plan.get("stubs", 0) > 0,
                                         bool(plan.get("peninsula")), bool(plan.get("island")))))  # fmt: skip
    return {**gt["tags"], "walked_out": exterior.get("walked_out"), **kinds}


def _print_room_errors(kinds: dict) -> None:
    """What became of the rooms the metric did not match (``frinet_cli.evaluation.room_errors``)."""
    sides = (("gt", GT_KINDS, "ground-truth rooms"), ("predictions", PREDICTION_KINDS, "predicted rooms"))
    for side, names, title in sides:
        print(f"{title:<18}{'all':>7}" + "".join(f"{name:>12}" for name in names))
        for mode, counts in kinds.items():
            row = counts[side]
            print(f"{METHOD_NAMES[mode]:<18}{sum(row.values()):>7}" + "".join(f"{row[name]:>12}" for name in names))


def _rooms_outside(result, tags: dict) -> dict:
    """Predicted rooms lying mostly (over half their area) outside the building: the ground truth's rooms
    grown by 8 pixels (a wall's thickness and then some). Those in scenes where the operator walked out
    onto the entrance patch are counted apart: that patch was scanned from within, as a room is."""
    counts = {"all": 0, "exterior_clutter": 0, "exterior_clutter_scenes": 0, "walked_out": 0,
              "walked_out_scenes": 0, "walked_out_known": True}
    for record in result.scored:
        building = building_outline([Polygon(p) for p in record.gt.polygons if len(p) >= 3])
        rooms = [Polygon(p) for p in read_prediction(record.prediction_path) if len(p) >= 3]
        n = sum(1 for room in rooms if room.is_valid and lies_outside(room, building))
        counts["all"] += n
        scene = tags.get(record.scene_id, {})
        if scene.get("exterior_clutter"):
            counts["exterior_clutter"] += n
            counts["exterior_clutter_scenes"] += 1
            if scene.get("walked_out") is None:
                counts["walked_out_known"] = False
            elif scene["walked_out"]:
                counts["walked_out"] += n
                counts["walked_out_scenes"] += 1
    return counts


def _subset_table(result, tags: dict) -> dict:
    rows = {"all": list(result.scenes)}  # excluded scenes are not in result.scenes
    for subset in SUBSETS:
        rows[subset] = [r for r in rows["all"] if tags.get(r.scene_id, {}).get(subset)]
    table = {}
    for name, records in rows.items():
        if not records:
            continue
        summary = summarize([r.metrics for r in records])
        table[name] = {
            "scenes": len(records),
            **{
                k: [round(100 * v, 1) for v in (p.precision, p.recall, p.f1)]
                for k, p in (("room", summary.room), ("corner", summary.corner), ("angle", summary.angle))
            },
        }
    return table


if __name__ == "__main__":
    main()
