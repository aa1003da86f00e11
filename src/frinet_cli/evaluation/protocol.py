"""The three evaluation protocols as data, and the ground-truth / prediction preparation they share.

Structured3D and SceneCAD are the MonteFloor/RoomFormer protocols (docs/architecture.md, *Evaluation protocols*); the
synthetic protocol is frinet's own, for data made by ``frinet synth``: the Structured3D rules without the
wall mask (the synthetic COCO has no outer-wall outline) and with rounded rather than truncated GT, since
the synthetic polygons are exact floats and truncation would bias every corner by half a pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frinet_cli.errors import InputError

ROUNDING_MODES = ("truncate", "round")

# DataRW/wrong_annotatios.py: test scenes with broken annotations, skipped by every published evaluation.
STRUCTURED3D_EXCLUDED = frozenset({3261, 3271, 3276, 3296, 3342, 3387, 3398, 3466, 3496})


@dataclass(frozen=True)
class Protocol:
    """Every knob of one protocol; the constants below are the published settings."""

    name: str
    corner_threshold_px: float  # corner TP when the nearest predicted vertex is at most this far (<=)
    angle_threshold_deg: float = 5.0  # angle TP when |pred - gt| <= this
    iou_threshold: float = 0.5  # room match when IoU = I / (U + 1) is strictly above this
    erosion_kernel: int = 5  # predictions overlap when their eroded masks share a pixel
    gt_rounding: str = "truncate"  # how GT vertices become integers (the official loaders truncate)
    prediction_rounding: str = "round"  # how predicted vertices become integers
    min_gt_area_px: float = 100.0  # GT rooms below this shoelace area are dropped (0 keeps all)
    first_gt_only: bool = False  # SceneCAD scores only the first GT polygon of a scene
    ignore_walls: bool = False  # Structured3D's outline-minus-rooms ignore mask
    report_room_iou: bool = False  # SceneCAD's IoU column
    excluded_scenes: frozenset[int] = frozenset()
    default_split: str = "test"

    def __post_init__(self) -> None:
        for mode in (self.gt_rounding, self.prediction_rounding):
            if mode not in ROUNDING_MODES:
                raise InputError(f"unknown rounding {mode!r}; use one of {', '.join(ROUNDING_MODES)}")


STRUCTURED3D = Protocol(
    name="structured3d",
    corner_threshold_px=10.0,
    erosion_kernel=5,
    ignore_walls=True,
    excluded_scenes=STRUCTURED3D_EXCLUDED,
    default_split="test",
)

SCENECAD = Protocol(
    name="scenecad",
    corner_threshold_px=20.0,
    erosion_kernel=3,
    min_gt_area_px=0.0,
    first_gt_only=True,
    report_room_iou=True,
    default_split="val",
)

SYNTHETIC = Protocol(
    name="synthetic",
    corner_threshold_px=10.0,
    erosion_kernel=5,
    gt_rounding="round",
    default_split="test",
)

PROTOCOLS = {p.name: p for p in (STRUCTURED3D, SCENECAD, SYNTHETIC)}


def get_protocol(name: str) -> Protocol:
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise InputError(f"unknown dataset {name!r}; use one of {', '.join(PROTOCOLS)}") from None


def quantize(poly: np.ndarray, mode: str) -> np.ndarray:
    """Integer pixel vertices ``(k, 2)`` int64: ``truncate`` is numpy's int cast (towards zero), ``round``
    is round-half-to-even as ``np.around``."""
    poly = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(poly)):
        raise InputError("polygon has non-finite coordinates")
    if mode == "truncate":
        return np.trunc(poly).astype(np.int64)
    if mode == "round":
        return np.rint(poly).astype(np.int64)
    raise InputError(f"unknown rounding {mode!r}; use one of {', '.join(ROUNDING_MODES)}")


def shoelace_area(poly: np.ndarray) -> float:
    """|signed area| of a ring, what shapely reports for the official ``Polygon(poly).area`` filter."""
    poly = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)


def prepare_ground_truth(polygons: list[np.ndarray], protocol: Protocol) -> tuple[list[np.ndarray], int]:
    """Apply the protocol's GT rules in the official order: first-only, integer cast, area filter.

    Returns the kept integer polygons and how many rooms the area filter dropped (the official loader
    drops them silently; frinet reports the count).
    """
    if protocol.first_gt_only:
        polygons = polygons[:1]
    kept, dropped = [], 0
    for poly in polygons:
        q = quantize(poly, protocol.gt_rounding)
        if protocol.min_gt_area_px > 0 and shoelace_area(q) < protocol.min_gt_area_px:
            dropped += 1
            continue
        kept.append(q)
    return kept, dropped


def prepare_predictions(polygons: list[np.ndarray], protocol: Protocol) -> list[np.ndarray]:
    """Integer predicted polygons; empty ones are left out (the official code cannot close them)."""
    out = [quantize(p, protocol.prediction_rounding) for p in polygons]
    return [p for p in out if len(p) > 0]
