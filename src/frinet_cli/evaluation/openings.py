"""Door and window scores: RoomFormer's window_door rule and frinet's metric rule.

**RoomFormer's rule** (``evaluate_scene`` of the semantic-rich variant; docs/benchmarks.md, *Doors and windows*), in
the pixels of the scene's image: a GT line is matched by the predicted line of the same kind whose two
endpoints both lie strictly closer than 10 px to the GT's (either endpoint order, the cheaper one), the
one with the smallest distance sum. The matching is not one-to-one: precision is the number of predicted
lines matched at least once over the predicted lines, and recall is *the same numerator* over the GT
lines. Per scene, then the macro mean over scenes, F1 from the mean P and R. The official code divides by
zero on a scene without GT lines (or without predictions); here such a scene is left out of that mean
(recall, or precision) instead, and the number of scenes in each mean is reported. RoomFormer scores
doors and windows together; here the rule is applied to each kind.

**The metric rule** (frinet's, in metres): a prediction matches a GT opening of the same kind on the same
wall (parallel within 15 degrees, its centre within 0.25 m of the GT's line) when the centres are within
0.3 m and the widths agree within 25 % of the GT's; matching is one-to-one, closest centres first. Counts
are pooled over the scenes (micro), so a scene without openings needs no special case. Of the matched
pairs: width error and centre distance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frinet_cli.core.openings import KINDS

# The two rules' fixed thresholds (protocol constants, not tunables: a score compares with another only
# under the same rule). RoomFormer's, in the scene image's pixels:
ROOMFORMER_ENDPOINT_PX = 10.0
# frinet's metric rule, in metres:
METRIC_CENTRE_M = 0.3
METRIC_WIDTH_FRACTION = 0.25  # of the GT width
METRIC_SAME_WALL_ANGLE_DEG = 15.0
METRIC_SAME_WALL_OFFSET_M = 0.25


@dataclass
class KindCounts:
    """One kind's counts under both rules, accumulated over scenes."""

    gt: int = 0
    pred: int = 0
    tp: int = 0  # metric rule, one-to-one
    width_errors_m: list[float] = field(default_factory=list)
    centre_errors_m: list[float] = field(default_factory=list)
    roomformer_precisions: list[float] = field(default_factory=list)  # per scene with a prediction
    roomformer_recalls: list[float] = field(default_factory=list)  # per scene with a GT line

    def add(self, other: KindCounts) -> None:
        self.gt, self.pred, self.tp = self.gt + other.gt, self.pred + other.pred, self.tp + other.tp
        for name in ("width_errors_m", "centre_errors_m", "roomformer_precisions", "roomformer_recalls"):
            getattr(self, name).extend(getattr(other, name))

    def summary(self) -> dict:
        precision = self.tp / self.pred if self.pred else 0.0
        recall = self.tp / self.gt if self.gt else 0.0
        rf_p = float(np.mean(self.roomformer_precisions)) if self.roomformer_precisions else 0.0
        rf_r = float(np.mean(self.roomformer_recalls)) if self.roomformer_recalls else 0.0
        return {
            "gt": self.gt,
            "pred": self.pred,
            "metric": {
                "tp": self.tp, "precision": precision, "recall": recall, "f1": _f1(precision, recall),
                "median_width_error_m": _median(self.width_errors_m),
                "median_centre_error_m": _median(self.centre_errors_m),
            },
            "roomformer": {
                "precision": rf_p, "recall": rf_r, "f1": _f1(rf_p, rf_r),
                "scenes_in_precision": len(self.roomformer_precisions),
                "scenes_in_recall": len(self.roomformer_recalls),
            },
        }  # fmt: skip


def score_openings(
    predicted: dict[str, list[np.ndarray]],
    truth: dict[str, list[np.ndarray]],
    to_pixels: Callable[[np.ndarray], np.ndarray] | None,
) -> dict[str, KindCounts]:
    """One scene: ``predicted`` and ``truth`` map each kind to its (2, 2) segments in metres; ``to_pixels``
    maps metres to the scene's image pixels for RoomFormer's rule (None: that rule is not scored)."""
    out = {}
    for kind in KINDS:
        pred = [np.asarray(s, dtype=np.float64).reshape(2, 2) for s in predicted.get(kind, [])]
        gt = [np.asarray(s, dtype=np.float64).reshape(2, 2) for s in truth.get(kind, [])]
        counts = KindCounts(gt=len(gt), pred=len(pred))
        for p, g in metric_matches(pred, gt):
            counts.tp += 1
            counts.width_errors_m.append(abs(_length(pred[p]) - _length(gt[g])))
            counts.centre_errors_m.append(float(np.linalg.norm(pred[p].mean(axis=0) - gt[g].mean(axis=0))))
        if to_pixels is not None:
            matched = roomformer_matched([to_pixels(s) for s in pred], [to_pixels(s) for s in gt])
            if pred:
                counts.roomformer_precisions.append(matched / len(pred))
            if gt:
                counts.roomformer_recalls.append(matched / len(gt))
        out[kind] = counts
    return out


def metric_matches(pred: list[np.ndarray], gt: list[np.ndarray]) -> list[tuple[int, int]]:
    """One-to-one (pred index, GT index) pairs under the metric rule, closest centres first."""
    candidates = []
    for i, p in enumerate(pred):
        for j, g in enumerate(gt):
            distance = float(np.linalg.norm(p.mean(axis=0) - g.mean(axis=0)))
            if (
                distance <= METRIC_CENTRE_M
                and abs(_length(p) - _length(g)) <= METRIC_WIDTH_FRACTION * _length(g)
                and _same_wall(p, g)
            ):
                candidates.append((distance, i, j))
    pairs, used_pred, used_gt = [], set(), set()
    for _, i, j in sorted(candidates):
        if i not in used_pred and j not in used_gt:
            pairs.append((i, j))
            used_pred.add(i)
            used_gt.add(j)
    return pairs


def roomformer_matched(pred: list[np.ndarray], gt: list[np.ndarray]) -> int:
    """How many predicted lines RoomFormer's rule matches to at least one GT line (pixels in)."""
    matched = set()
    for g in gt:
        best, best_cost = None, np.inf
        for i, p in enumerate(pred):
            for a, b in ((p[0], p[1]), (p[1], p[0])):
                d0, d1 = np.linalg.norm(a - g[0]), np.linalg.norm(b - g[1])
                if d0 < ROOMFORMER_ENDPOINT_PX and d1 < ROOMFORMER_ENDPOINT_PX and d0 + d1 < best_cost:
                    best, best_cost = i, d0 + d1
        if best is not None:
            matched.add(best)
    return len(matched)


def _same_wall(p: np.ndarray, g: np.ndarray) -> bool:
    dp, dg = p[1] - p[0], g[1] - g[0]
    lp, lg = np.linalg.norm(dp), np.linalg.norm(dg)
    if lp < 1e-9 or lg < 1e-9:
        return False
    if abs(dp @ dg) / (lp * lg) < np.cos(np.radians(METRIC_SAME_WALL_ANGLE_DEG)):
        return False
    normal = np.array([-dg[1], dg[0]]) / lg
    return abs((p.mean(axis=0) - g[0]) @ normal) <= METRIC_SAME_WALL_OFFSET_M


def _length(segment: np.ndarray) -> float:
    return float(np.linalg.norm(segment[1] - segment[0]))


def _f1(p: float, r: float) -> float:
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def score_split_openings(root: str | Path, split: str, scenes) -> dict | None:
    """Doors and windows of a synthetic split: the openings the preprocess measured
    (``evidence/<split>/<id>.npz``) against the GT's (``gt/<split>/<id>.json``), over ``scenes``
    (:class:`~frinet_cli.evaluation.groundtruth.GroundTruthScene`, with their transforms). The openings come
    from the scan, not from the network, so they score the same whichever rooms were predicted. None when
    the split has no evidence or no opening ground truth."""
    from frinet_cli.core.evidence import read_evidence
    from frinet_cli.synth.ground_truth import read_ground_truth

    root = Path(root)
    totals = {kind: KindCounts() for kind in KINDS}
    scored = 0
    for gt in scenes:
        stem = Path(gt.file_name).stem if gt.file_name else f"{gt.scene_id:05d}"
        gt_path, evidence_path = root / "gt" / split / f"{stem}.json", root / "evidence" / split / f"{stem}.npz"
        if gt.transform is None or not gt_path.is_file() or not evidence_path.is_file():
            continue
        evidence = read_evidence(evidence_path, (gt.transform.height, gt.transform.width))
        truth = read_ground_truth(gt_path)
        if evidence is None or "doors" not in truth:
            continue
        predicted = {kind: [o.segment for o in evidence.openings if o.kind == kind] for kind in KINDS}
        truth_openings = {"door": truth["doors"], "window": truth["windows"]}
        counts = score_openings(predicted, truth_openings, gt.transform.world_to_pixel)
        for kind in KINDS:
            totals[kind].add(counts[kind])
        scored += 1
    return _summary(totals, scored) if scored else None


def _summary(totals: dict[str, KindCounts], scenes: int) -> dict:
    return {
        "scenes": scenes,
        "rules": {
            "metric": f"same kind and wall, centres within {METRIC_CENTRE_M} m, widths within "
                      f"{METRIC_WIDTH_FRACTION:.0%}; one-to-one; counts pooled over scenes",
            "roomformer": f"RoomFormer's window_door: both endpoints < {ROOMFORMER_ENDPOINT_PX:g} px; not one-to-one; "
                          "per-scene P and R averaged over the scenes with predictions (P) or GT lines (R), "
                          "where the official code divides by zero",
        },
        **{kind: totals[kind].summary() for kind in KINDS},
    }


def openings_lines(summary: dict) -> list[str]:
    """The text report's lines for :func:`score_split_openings`'s summary."""
    lines = [f"doors and windows over {summary['scenes']} scenes (from the scan's evidence)"]
    for kind in KINDS:
        s = summary[kind]
        metric, roomformer = s["metric"], s["roomformer"]
        width, centre = metric["median_width_error_m"], metric["median_centre_error_m"]
        errors = "" if width is None else f"; median width error {100 * width:.1f} cm, centre {100 * centre:.1f} cm"
        lines.append(
            f"  {kind + 's':8s} metric rule P {100 * metric['precision']:.1f} R {100 * metric['recall']:.1f} "
            f"F1 {100 * metric['f1']:.1f} ({metric['tp']} of {s['pred']} predicted, {s['gt']} GT){errors}"
        )
        lines.append(
            f"  {'':8s} RoomFormer rule P {100 * roomformer['precision']:.1f} R {100 * roomformer['recall']:.1f} "
            f"F1 {100 * roomformer['f1']:.1f}"
        )
    lines += [f"  {name} rule: {text}" for name, text in summary["rules"].items()]
    return lines


def openings_html(summary: dict) -> str:
    """An HTML table of the same."""
    import html

    rows = []
    for kind in KINDS:
        s = summary[kind]
        for rule in ("metric", "roomformer"):
            r = s[rule]
            width, centre = r.get("median_width_error_m"), r.get("median_centre_error_m")
            cells = [kind, rule, f"{100 * r['precision']:.1f}", f"{100 * r['recall']:.1f}", f"{100 * r['f1']:.1f}",
                     f"{s['pred']} / {s['gt']}", "" if width is None else f"{100 * width:.1f}",
                     "" if centre is None else f"{100 * centre:.1f}"]  # fmt: skip
            rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    rules = "".join(f"<li>{html.escape(name)}: {html.escape(text)}</li>" for name, text in summary["rules"].items())
    return (
        f"<h2>Doors and windows ({summary['scenes']} scenes)</h2><table><tr><th>kind</th><th>rule</th><th>P</th>"
        "<th>R</th><th>F1</th><th>pred / GT</th><th>median width error (cm)</th><th>median centre error (cm)</th>"
        f"</tr>{''.join(rows)}</table><ul>{rules}</ul>"
    )


def score_scans_openings(root: str | Path, split: str, on_scene: Callable[[str], None] | None = None) -> dict | None:
    """Like :func:`score_split_openings`, but the openings are measured afresh: every scan of a synthetic
    split (``scans/<split>/<id>.ply``) goes through the preprocess, so the scores are those of the current
    detector whatever evidence the dataset was written with."""
    from frinet_cli.pointcloud.preprocess import preprocess_file
    from frinet_cli.synth.ground_truth import read_ground_truth

    root = Path(root)
    totals = {kind: KindCounts() for kind in KINDS}
    scored = 0
    for scan in sorted((root / "scans" / split).glob("*.ply")):
        gt_path = root / "gt" / split / f"{scan.stem}.json"
        if not gt_path.is_file():
            continue
        truth = read_ground_truth(gt_path)
        result = preprocess_file(scan)
        openings = result.evidence.openings if result.evidence is not None else []
        predicted = {kind: [o.segment for o in openings if o.kind == kind] for kind in KINDS}
        truth_openings = {"door": truth["doors"], "window": truth["windows"]}
        counts = score_openings(predicted, truth_openings, result.transform.world_to_pixel)
        for kind in KINDS:
            totals[kind].add(counts[kind])
        scored += 1
        if on_scene is not None:
            on_scene(scan.stem)
    return _summary(totals, scored) if scored else None
