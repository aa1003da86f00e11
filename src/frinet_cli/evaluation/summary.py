"""Set-level numbers: the protocol's macro mean over scenes, and F1 from the mean P and R (docs/architecture.md)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from frinet_cli.evaluation.metrics import SceneMetrics

KEYS = ("room_prec", "room_rec", "corner_prec", "corner_rec", "angles_prec", "angles_rec")


def f1_score(precision: float, recall: float) -> float:
    """2PR / (P + R); 0 when both are 0 (the official code raises ZeroDivisionError there)."""
    return 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0


@dataclass(frozen=True)
class PRF:
    precision: float
    recall: float
    f1: float

    @classmethod
    def from_pr(cls, precision: float, recall: float) -> PRF:
        return cls(precision, recall, f1_score(precision, recall))


@dataclass(frozen=True)
class Summary:
    """Means over ``n_scenes`` scenes; ``room_iou`` only for protocols that report it."""

    n_scenes: int
    room: PRF
    corner: PRF
    angle: PRF
    room_iou: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def summarize(scenes: list[SceneMetrics | None], with_room_iou: bool = False) -> Summary:
    """Mean of each per-scene value over ``scenes``; ``None`` entries count as a scene scoring 0 everywhere."""
    if not scenes:
        zero = PRF(0.0, 0.0, 0.0)
        return Summary(0, zero, zero, zero, 0.0 if with_room_iou else None)
    keys = KEYS + (("room_iou",) if with_room_iou else ())
    table = np.array([[0.0] * len(keys) if s is None else [s.values()[k] for k in keys] for s in scenes])
    mean = dict(zip(keys, (float(v) for v in table.mean(axis=0)), strict=True))
    return Summary(
        n_scenes=len(scenes),
        room=PRF.from_pr(mean["room_prec"], mean["room_rec"]),
        corner=PRF.from_pr(mean["corner_prec"], mean["corner_rec"]),
        angle=PRF.from_pr(mean["angles_prec"], mean["angles_rec"]),
        room_iou=mean["room_iou"] if with_room_iou else None,
    )


def scene_score(metrics: SceneMetrics) -> float:
    """Mean of the scene's room, corner and angle F1: the key the report sorts by (worst first)."""
    return (
        f1_score(metrics.room_precision, metrics.room_recall)
        + f1_score(metrics.corner_precision, metrics.corner_recall)
        + f1_score(metrics.angle_precision, metrics.angle_recall)
    ) / 3.0
