"""Validation metrics on room occupancy, pluggable: each metric sees every image's room matching.

The occupancy of a predicted room is binarised by its phase union's inside test
(:mod:`frinet_cli.model.union`: S+ >= 1/2, S* < gamma). Predicted and GT rooms are paired by the
Hungarian assignment that maximises IoU on the query points. Further metrics (e.g. polygon-level room
metrics) register in ``METRICS`` with the same ``update(image) / compute()`` interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from frinet_cli.errors import ConfigError

IOU_MATCH_THRESHOLD = 0.5


@dataclass
class ImageRooms:
    """One validation image: IoU [m, M] of predicted vs GT rooms, the IoU-maximising pairs, and which
    predicted rooms are non-empty."""

    iou: np.ndarray
    pred_rows: np.ndarray
    gt_cols: np.ndarray
    predicted: np.ndarray  # bool [m]

    @property
    def matched_iou(self) -> np.ndarray:
        """IoU per GT room (0 when unmatched), shape [M]."""
        best = np.zeros(self.iou.shape[1])
        best[self.gt_cols] = self.iou[self.pred_rows, self.gt_cols]
        return best


def image_rooms(pred_inside: torch.Tensor, gt: torch.Tensor) -> ImageRooms:
    """pred_inside bool [m, n]; gt [M, n] in {0, 1}."""
    pred = pred_inside.float()
    gt = gt.float().to(pred.device)
    predicted = (pred.sum(-1) > 0).cpu().numpy()
    if gt.shape[0] == 0:
        empty = np.zeros(0, dtype=np.int64)
        return ImageRooms(np.zeros((pred.shape[0], 0)), empty, empty, predicted)
    inter = pred @ gt.T
    union = pred.sum(-1, keepdim=True) + gt.sum(-1)[None] - inter
    iou = (inter / union.clamp(min=1)).cpu().numpy()
    rows, cols = linear_sum_assignment(-iou)
    return ImageRooms(iou, rows, cols, predicted)


class OccupancyIoU:
    """Mean over GT rooms of the IoU with the paired prediction (unpaired GT rooms count 0)."""

    name = "occupancy_iou"

    def __init__(self):
        self.values: list[float] = []

    def update(self, image: ImageRooms) -> None:
        self.values.extend(image.matched_iou.tolist())

    def compute(self) -> float:
        return float(np.mean(self.values)) if self.values else 0.0


class RoomRecall:
    """Fraction of GT rooms whose paired prediction has IoU > 0.5."""

    name = "room_recall"

    def __init__(self):
        self.hits = 0
        self.total = 0

    def update(self, image: ImageRooms) -> None:
        self.hits += int((image.matched_iou > IOU_MATCH_THRESHOLD).sum())
        self.total += image.iou.shape[1]

    def compute(self) -> float:
        return self.hits / self.total if self.total else 0.0


class RoomPrecision:
    """Fraction of non-empty predicted rooms that are paired with a GT room at IoU > 0.5."""

    name = "room_precision"

    def __init__(self):
        self.hits = 0
        self.total = 0

    def update(self, image: ImageRooms) -> None:
        good = image.iou[image.pred_rows, image.gt_cols] > IOU_MATCH_THRESHOLD
        self.hits += int((good & image.predicted[image.pred_rows]).sum())
        self.total += int(image.predicted.sum())

    def compute(self) -> float:
        return self.hits / self.total if self.total else 0.0


METRICS = {cls.name: cls for cls in (OccupancyIoU, RoomRecall, RoomPrecision)}


def build_metrics(names) -> list:
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise ConfigError(f"unknown validation metrics {unknown}; known: {', '.join(METRICS)}")
    return [METRICS[n]() for n in names]
