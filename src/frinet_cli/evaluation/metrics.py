"""One scene under the MonteFloor/RoomFormer protocol: room matching, corners, angles (docs/architecture.md).

Everything works on integer pixel polygons ``(k, 2)`` (x = column, y = row) on an ``H x W`` canvas:

* rooms: each GT room, largest raster first (stable), takes the prediction with the highest masked IoU
  ``I / (U + 1)`` if it is strictly above the threshold, with no "already taken" check; a prediction is a
  room TP when some GT chose it and its eroded mask shares no pixel with another eroded prediction;
* corners: within each room-TP pair, every GT vertex looks at its single nearest predicted vertex (first
  on ties) and makes it a TP when it is within the threshold; a TP is never un-set;
* angles: same nearest vertex and distance gate, then the flag is *assigned* from the angle test, so a later
  GT vertex mapping to the same predicted vertex overwrites it;
* denominators are scene-wide: all predicted rooms / vertices and all (kept) GT rooms / vertices.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frinet_cli.errors import InputError
from frinet_cli.evaluation.angles import vertex_angles
from frinet_cli.evaluation.protocol import Protocol, prepare_ground_truth, prepare_predictions
from frinet_cli.evaluation.raster import erode, fill_polygon


@dataclass
class SceneMetrics:
    """Counts and per-room / per-vertex outcomes of one scene; GT order is the caller's order."""

    n_gt: int
    n_pred: int
    room_tp: int
    n_gt_corners: int
    n_pred_corners: int
    corner_tp: int
    angle_tp: int
    room_iou: float  # SceneCAD's value: best IoU > threshold of the last GT in area order, else 0
    gt_polygons: list[np.ndarray]  # the integer GT actually scored (after the protocol's GT rules)
    pred_polygons: list[np.ndarray]  # the integer predictions actually scored
    gt_dropped_small: int = 0  # GT rooms removed by the area filter
    gt_best_iou: list[float] = field(default_factory=list)  # best masked IoU per GT over all predictions
    gt_to_pred: list[int] = field(default_factory=list)  # matched prediction per GT, -1 if none
    pred_to_gt: list[int] = field(default_factory=list)  # partner GT per prediction (first chooser), -1
    pred_overlapping: list[bool] = field(default_factory=list)
    pred_room_tp: list[bool] = field(default_factory=list)
    pred_corner_tp: list[np.ndarray] = field(default_factory=list)  # bool per vertex of each prediction
    pred_angle_tp: list[np.ndarray] = field(default_factory=list)
    corner_offsets_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # pred - gt of each TP match

    # Precision is 0 without predictions; recall divides by the GT count (the caller rejects empty GT).
    @property
    def room_precision(self) -> float:
        return self.room_tp / self.n_pred if self.n_pred else 0.0

    @property
    def room_recall(self) -> float:
        return self.room_tp / self.n_gt

    @property
    def corner_precision(self) -> float:
        return self.corner_tp / self.n_pred_corners if self.n_pred_corners else 0.0

    @property
    def corner_recall(self) -> float:
        return self.corner_tp / self.n_gt_corners

    @property
    def angle_precision(self) -> float:
        return self.angle_tp / self.n_pred_corners if self.n_pred_corners else 0.0

    @property
    def angle_recall(self) -> float:
        return self.angle_tp / self.n_gt_corners

    def values(self) -> dict[str, float]:
        """The official per-scene dict (RoomFormer's key names), averaged over scenes by the protocol."""
        return {
            "room_iou": self.room_iou,
            "room_prec": self.room_precision,
            "room_rec": self.room_recall,
            "corner_prec": self.corner_precision,
            "corner_rec": self.corner_recall,
            "angles_prec": self.angle_precision,
            "angles_rec": self.angle_recall,
        }


def _masks(polygons: list[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    if not polygons:
        return np.zeros((0, shape[0] * shape[1]), dtype=bool)
    return np.stack([fill_polygon(p, shape).ravel() for p in polygons])


def _overlapping(pred_masks: np.ndarray, shape: tuple[int, int], kernel: int) -> np.ndarray:
    """Both members of every pair whose eroded masks share at least one pixel."""
    if len(pred_masks) < 2:
        return np.zeros(len(pred_masks), dtype=bool)
    eroded = np.stack([erode(m.reshape(shape), kernel).ravel() for m in pred_masks])
    shared = eroded.sum(axis=0, dtype=np.int32) >= 2
    return (eroded & shared[None, :]).any(axis=1)


def _nearest(gt_poly: np.ndarray, pred_poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest predicted vertex for every GT vertex (first on ties) and its distance."""
    diff = gt_poly[:, None, :].astype(np.float64) - pred_poly[None, :, :].astype(np.float64)
    dist = np.sqrt(np.sum(diff * diff, axis=2))
    idx = np.argmin(dist, axis=1)
    return idx, dist[np.arange(len(gt_poly)), idx]


def evaluate_scene(
    gt_polygons: list[np.ndarray],
    pred_polygons: list[np.ndarray],
    protocol: Protocol,
    shape: tuple[int, int] = (256, 256),
    ignore_mask: np.ndarray | None = None,
) -> SceneMetrics:
    """Score one scene. Polygons are ``(k, 2)`` float or int pixel arrays without a closing repeat.

    The protocol's GT rules (integer cast, area filter, first-only) and prediction rounding are applied
    here, so raw polygons can be passed. ``ignore_mask`` (bool ``shape``) removes pixels from both the
    intersection and the union of the room IoU.
    """
    gt, dropped = prepare_ground_truth(list(gt_polygons), protocol)
    pred = prepare_predictions(list(pred_polygons), protocol)
    if not gt:
        raise InputError("scene has no ground-truth room left after the protocol's area filter")
    height, width = shape

    gt_masks = _masks(gt, shape)
    pred_masks = _masks(pred, shape)
    order = np.argsort(-gt_masks.sum(axis=1), kind="stable")  # largest GT first, stable like sorted()

    if ignore_mask is None:
        valid = np.ones(height * width, dtype=bool)
    else:
        ignore_mask = np.asarray(ignore_mask, dtype=bool)
        if ignore_mask.shape != (height, width):
            raise InputError(f"ignore mask is {ignore_mask.shape}, the canvas is {(height, width)}")
        valid = ~ignore_mask.ravel()
    iou = _iou(gt_masks, pred_masks, valid)
    gt_to_pred, gt_best_iou, room_iou, pred_to_gt = _match_rooms(iou, order, len(pred), protocol)
    overlapping = _overlapping(pred_masks, shape, protocol.erosion_kernel)
    room_tp = (pred_to_gt >= 0) & ~overlapping
    corner_flags, angle_flags, offsets = _vertex_flags(gt, pred, room_tp, pred_to_gt, protocol)

    return SceneMetrics(
        n_gt=len(gt),
        n_pred=len(pred),
        room_tp=int(room_tp.sum()),
        n_gt_corners=int(sum(len(g) for g in gt)),
        n_pred_corners=int(sum(len(p) for p in pred)),
        corner_tp=int(sum(int(c.sum()) for c in corner_flags)),
        angle_tp=int(sum(int(a.sum()) for a in angle_flags)),
        room_iou=room_iou,
        gt_polygons=gt,
        pred_polygons=pred,
        gt_dropped_small=dropped,
        gt_best_iou=[float(v) for v in gt_best_iou],
        gt_to_pred=[int(v) for v in gt_to_pred],
        pred_to_gt=[int(v) for v in pred_to_gt],
        pred_overlapping=[bool(v) for v in overlapping],
        pred_room_tp=[bool(v) for v in room_tp],
        pred_corner_tp=corner_flags,
        pred_angle_tp=angle_flags,
        corner_offsets_px=np.concatenate(offsets) if offsets else np.zeros((0, 2)),
    )


def _iou(gt_masks: np.ndarray, pred_masks: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(n_pred, n_gt) IoU of the masks on the ``valid`` pixels, with the official +1 in the union."""
    gv = (gt_masks & valid).astype(np.float64)
    pv = (pred_masks & valid).astype(np.float64)
    inter = pv @ gv.T  # (n_pred, n_gt) pixel counts, exact in float64
    union = pv.sum(axis=1)[:, None] + gv.sum(axis=1)[None, :] - inter
    return inter / (union + 1.0)


def _match_rooms(iou: np.ndarray, order: np.ndarray, n_pred: int, protocol: Protocol):
    """Each GT room's prediction (-1: none) and best IoU, the official loop's last room IoU, and each
    prediction's GT room, GT rooms taken in ``order``."""
    gt_to_pred = np.full(iou.shape[1], -1, dtype=np.int64)
    gt_best_iou = np.zeros(iou.shape[1])
    room_iou = 0.0
    for g in order:
        best_iou, best = 0.0, -1
        if n_pred:
            cand = int(np.argmax(iou[:, g]))  # first of the maxima, as the strict ">" loop keeps it
            gt_best_iou[g] = iou[cand, g]
            if iou[cand, g] > protocol.iou_threshold:
                best_iou, best = float(iou[cand, g]), cand
        gt_to_pred[g] = best
        room_iou = best_iou  # the official loop leaves the last GT's value behind

    pred_to_gt = np.full(n_pred, -1, dtype=np.int64)
    for g in order[::-1]:  # the first chooser in sorted order wins, so write it last
        if gt_to_pred[g] >= 0:
            pred_to_gt[gt_to_pred[g]] = g
    return gt_to_pred, gt_best_iou, room_iou, pred_to_gt


def _vertex_flags(gt: list[np.ndarray], pred: list[np.ndarray], room_tp: np.ndarray, pred_to_gt: np.ndarray,
                  protocol: Protocol):  # fmt: skip
    """Per prediction, which vertices are corner and angle true positives, and the matched corners'
    offsets (pixels), on the rooms that matched."""
    corner_flags = [np.zeros(len(p), dtype=bool) for p in pred]
    angle_flags = [np.zeros(len(p), dtype=bool) for p in pred]
    offsets = []
    for p in np.nonzero(room_tp)[0]:
        g_poly, p_poly = gt[pred_to_gt[p]], pred[p]
        idx, dist = _nearest(g_poly, p_poly)
        close = dist <= protocol.corner_threshold_px
        corner_flags[p][idx[close]] = True
        offsets.append((p_poly[idx[close]] - g_poly[close]).astype(np.float64))
        if close.any():
            diff = np.abs(vertex_angles(p_poly)[idx] - vertex_angles(g_poly))
            ok = diff <= protocol.angle_threshold_deg
            hit = np.nonzero(close)[0]
            # last write wins: keep, for each predicted vertex, the last GT vertex that reached it
            last_first = hit[::-1]
            _, first_pos = np.unique(idx[last_first], return_index=True)
            winners = last_first[first_pos]
            angle_flags[p][idx[winners]] = ok[winners]
    return corner_flags, angle_flags, offsets
