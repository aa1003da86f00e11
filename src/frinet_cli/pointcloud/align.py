"""The dominant wall direction, so that the image can be drawn with the main walls axis-aligned.

Wall normal angles are folded modulo 90 degrees (a Manhattan building has two perpendicular wall
families, and a normal's sign is arbitrary), voted into a 1-degree circular histogram weighted by wall
size, and the peak is refined with a weighted circular mean of the walls near it, so diagonal or odd
walls do not pull the answer. The image transform then rotates the world by ``yaw = -direction``; the
rotation lives in :class:`~frinet_cli.core.transform.ImageTransform`, so every pixel maps back into the
scan's own frame.
"""

from __future__ import annotations

import numpy as np

_QUARTER = np.pi / 2
_BINS = 90
_REFINE_WINDOW_RAD = np.radians(5.0)


def dominant_direction(normal_angles: np.ndarray, weights: np.ndarray) -> float:
    """Direction of the main wall family, radians in [-pi/4, pi/4)."""
    angles = np.asarray(normal_angles, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    if len(angles) == 0 or weights.sum() <= 0:
        return 0.0
    folded = np.mod(angles, _QUARTER)
    votes = np.bincount((folded / _QUARTER * _BINS).astype(np.int64) % _BINS, weights=weights, minlength=_BINS)
    smoothed = votes + np.roll(votes, 1) + np.roll(votes, -1)
    peak = (np.argmax(smoothed) + 0.5) * _QUARTER / _BINS
    # Circular distance in the folded space, then a mean of 4*angle (period 90 degrees) near the peak.
    offset = np.mod(folded - peak + _QUARTER / 2, _QUARTER) - _QUARTER / 2
    near = np.abs(offset) <= _REFINE_WINDOW_RAD
    mean = np.angle(np.sum(weights[near] * np.exp(4j * folded[near]))) / 4
    return float(np.mod(mean + np.pi / 4, _QUARTER) - np.pi / 4)


def alignment_yaw(normal_angles: np.ndarray, weights: np.ndarray) -> float:
    """The ``ImageTransform.yaw`` that turns the main walls onto the image axes."""
    return -dominant_direction(normal_angles, weights)
