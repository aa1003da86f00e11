"""From the file's units and axes to frinet's world frame: metres, z up.

``--up y`` maps (x, y, z) -> (x, -z, y), a +90 degree rotation about x: right-handed, and the scan's
x axis is kept, so a y-up scan's floor plane (x, z) becomes the world's (x, -y) plane.

``--units auto`` picks the candidate unit under which the scan's storey height and horizontal extent
are plausible for a building interior, and among those the one whose height is closest to a typical
2.7 m room. Candidates are a factor of 10 apart, so the choice is not close for real interiors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frinet_cli.errors import ConfigError

UNIT_SCALES = {"m": 1.0, "cm": 0.01, "mm": 0.001}
# The scan's up axis -> how its (x, y, z) become frinet's z-up frame (right-handed: a proper rotation).
Z_UP_AXES = {"z": "x, y, z", "y": "x, -z, y", "-z": "x, -y, -z", "-y": "x, z, -y"}
UP_AXES = tuple(Z_UP_AXES)

_PLAUSIBLE_HEIGHT_M = (1.5, 60.0)
_PLAUSIBLE_EXTENT_M = (1.0, 1000.0)
_TYPICAL_HEIGHT_M = 2.7
_SAMPLE = 200_000


@dataclass(frozen=True)
class UnitDecision:
    units: str
    scale: float  # metres per file unit
    reason: str


def to_z_up(points: np.ndarray, up: str) -> np.ndarray:
    """The points with z up (the same array for ``up='z'``, a rotated copy otherwise: ``Z_UP_AXES``)."""
    if up == "z":
        return points
    if up == "y":
        return np.stack([points[:, 0], -points[:, 2], points[:, 1]], axis=1)
    if up == "-z":  # a scan upside down (some phone apps): turned half a turn about x
        return np.stack([points[:, 0], -points[:, 1], -points[:, 2]], axis=1)
    if up == "-y":
        return np.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)
    raise ConfigError(f"up axis must be one of {', '.join(UP_AXES)}, got {up!r}")


def decide_units(points_z_up: np.ndarray, units: str) -> UnitDecision:
    """The unit of a z-up cloud: the one given, or for ``'auto'`` the one its size makes plausible."""
    if units in UNIT_SCALES:
        return UnitDecision(units, UNIT_SCALES[units], "given")
    if units != "auto":
        raise ConfigError(f"units must be one of {', '.join([*UNIT_SCALES, 'auto'])}, got {units!r}")
    height, extent = robust_size(points_z_up)

    def key(unit: str) -> tuple[float, float]:
        h, e = height * UNIT_SCALES[unit], extent * UNIT_SCALES[unit]
        outside = _log_distance_outside(h, _PLAUSIBLE_HEIGHT_M) + _log_distance_outside(e, _PLAUSIBLE_EXTENT_M)
        return outside, abs(math.log(max(h, 1e-12) / _TYPICAL_HEIGHT_M))

    unit = min(UNIT_SCALES, key=key)
    scale = UNIT_SCALES[unit]
    reason = f"height {height * scale:.2f} m, extent {extent * scale:.2f} m read as {unit}"
    return UnitDecision(unit, scale, reason)


def robust_size(points: np.ndarray) -> tuple[float, float]:
    """(vertical extent, largest horizontal extent) between the 0.5 and 99.5 percentiles, file units."""
    step = max(1, len(points) // _SAMPLE)
    sample = points[::step]
    lo, hi = np.percentile(sample, [0.5, 99.5], axis=0)
    size = hi - lo
    return float(size[2]), float(max(size[0], size[1]))


def _log_distance_outside(value: float, interval: tuple[float, float]) -> float:
    lo, hi = interval
    value = max(value, 1e-12)
    return max(0.0, math.log(lo / value), math.log(value / hi))
