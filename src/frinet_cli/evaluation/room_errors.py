"""What became of the rooms that the room metric did not match, in one scored scene.

The room metric counts matches (IoU > 0.5, a prediction whose eroded mask overlaps no other); this sorts
the rest by what a reader of the plan would see, on the polygons the metric scored (pixels):

* a ground-truth room is *overlapping* when its match is dropped for overlapping another prediction;
  *missed* when the predictions cover less than half of it; *merged* when the
  prediction covering most of it also covers half of another ground-truth room; *split* when two
  predictions each cover a quarter of it or more; *misdrawn* otherwise (a prediction is there, its
  outline is off by more than the IoU allows);
* a prediction is *overlapping* when it matched but the protocol drops it for overlapping another
  prediction; *outside* when more than half of it lies outside the building (the ground truth's rooms
  grown by ``OUTSIDE_GROWTH_PX``, a wall's thickness and then some); *merging* when it covers half of two
  ground-truth rooms or more; a *piece* when half of it lies in one ground-truth room that another
  prediction matched or covers too; *misdrawn* otherwise.

The counts add up: matched + the kinds = the scene's rooms, on either side.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import Polygon

from frinet_cli.evaluation.metrics import SceneMetrics

GT_KINDS = ("matched", "overlapping", "missed", "merged", "split", "misdrawn")
PREDICTION_KINDS = ("matched", "overlapping", "outside", "merging", "piece", "misdrawn")
# The kinds' definitions above (fixed, like a protocol's thresholds: counts compare only under the same ones)
OUTSIDE_GROWTH_PX = 8.0
_COVERED = 0.5  # of a ground-truth room: the predictions are there
_SPLIT_SHARE = 0.25  # of a ground-truth room, under each of two predictions: split between them
_MOSTLY = 0.5  # of a prediction's area


@dataclass
class RoomErrors:
    """Counts of each kind, ground-truth rooms and predictions apart."""

    gt: dict[str, int] = field(default_factory=lambda: dict.fromkeys(GT_KINDS, 0))
    predictions: dict[str, int] = field(default_factory=lambda: dict.fromkeys(PREDICTION_KINDS, 0))

    def __add__(self, other: RoomErrors) -> RoomErrors:
        return RoomErrors(
            {k: self.gt[k] + other.gt[k] for k in GT_KINDS},
            {k: self.predictions[k] + other.predictions[k] for k in PREDICTION_KINDS},
        )

    def to_dict(self) -> dict:
        return {"gt": dict(self.gt), "predictions": dict(self.predictions)}

    def unmatched(self) -> str:
        """The kinds that occur, e.g. "GT: 1 missed; predictions: 1 outside" (empty when all matched)."""
        parts = []
        for title, counts in (("GT", self.gt), ("predictions", self.predictions)):
            kinds = [f"{n} {kind}" for kind, n in counts.items() if kind != "matched" and n]
            if kinds:
                parts.append(f"{title}: {', '.join(kinds)}")
        return "; ".join(parts)


def room_errors(metrics: SceneMetrics) -> RoomErrors:
    """The kinds of the scene's rooms (see the module)."""
    gt = [_polygon(p) for p in metrics.gt_polygons]
    predictions = [_polygon(p) for p in metrics.pred_polygons]
    # cover[p, g]: the share of ground-truth room g under prediction p
    cover = np.array([[_share(g, p) for g in gt] for p in predictions]).reshape(len(predictions), len(gt))
    matched_gt = {metrics.pred_to_gt[p] for p, tp in enumerate(metrics.pred_room_tp) if tp}
    dropped_gt = {metrics.pred_to_gt[p] for p, tp in enumerate(metrics.pred_room_tp) if not tp} - {-1}
    drawn = shapely.union_all(predictions) if predictions else Polygon()
    errors = RoomErrors()
    for g in range(len(gt)):
        kind = "overlapping" if g in dropped_gt else _gt_kind(g, gt, drawn, cover, matched_gt)
        errors.gt[kind] += 1
    building = building_outline(gt)
    for p in range(len(predictions)):
        errors.predictions[_prediction_kind(p, metrics, gt, predictions, cover, building)] += 1
    return errors


def building_outline(gt_rooms: Sequence[Polygon]) -> shapely.Geometry:
    """The ground truth's rooms grown by ``OUTSIDE_GROWTH_PX`` (pixels): what counts as the building."""
    return shapely.union_all([g for g in gt_rooms if not g.is_empty]).buffer(OUTSIDE_GROWTH_PX)


def lies_outside(room: Polygon, building: shapely.Geometry) -> bool:
    """Whether more than half of ``room`` lies outside ``building`` (:func:`building_outline`)."""
    return not room.is_empty and room.area > 0 and room.difference(building).area > _MOSTLY * room.area


def _gt_kind(g: int, gt, drawn, cover: np.ndarray, matched_gt: set[int]) -> str:
    if g in matched_gt:
        return "matched"
    if _share(gt[g], drawn) < _COVERED:
        return "missed"
    widest = int(cover[:, g].argmax())
    if any(cover[widest, k] >= _COVERED for k in range(len(gt)) if k != g):
        return "merged"
    if (cover[:, g] >= _SPLIT_SHARE).sum() >= 2:
        return "split"
    return "misdrawn"


def _prediction_kind(p: int, metrics: SceneMetrics, gt, predictions, cover: np.ndarray, building) -> str:
    if metrics.pred_room_tp[p]:
        return "matched"
    if metrics.pred_to_gt[p] >= 0:
        return "overlapping"
    room = predictions[p]
    if lies_outside(room, building):
        return "outside"
    if (cover[p] >= _COVERED).sum() >= 2:
        return "merging"
    inside = [_share(room, g) for g in gt]
    home = int(np.argmax(inside)) if inside else -1
    if home >= 0 and inside[home] >= _MOSTLY:
        others = [q for q in range(len(predictions)) if q != p]
        if any(metrics.pred_room_tp[q] and metrics.pred_to_gt[q] == home for q in others) or any(
            cover[q, home] >= _SPLIT_SHARE for q in others
        ):
            return "piece"
    return "misdrawn"


def _polygon(points: np.ndarray) -> Polygon:
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3:
        return Polygon()
    polygon = Polygon(points)
    return polygon if polygon.is_valid else polygon.buffer(0)


def _share(of: Polygon, under: shapely.Geometry) -> float:
    """The fraction of ``of``'s area that ``under`` covers."""
    if of.is_empty or of.area == 0 or under.is_empty:
        return 0.0
    return float(of.intersection(under).area / of.area)
