"""How synthetic scans are drawn: the settings :func:`frinet_cli.synth.scan.synthesize_scan` samples.

Apart from the scan itself so that generator 2 (:mod:`frinet_cli.synth.realism`) can change the
settings and the scan can take generator 2's capture, without either module importing the other.
"""

from __future__ import annotations

from dataclasses import dataclass

UNITS = {"m": 1.0, "mm": 1000.0}  # file units per metre


@dataclass(frozen=True)
class ScanConfig:
    """How scans are drawn. Ranges are sampled once per scene; lengths in metres."""

    points: int = 200_000
    noise: tuple[float, float] = (0.008, 0.02)  # Gaussian sigma per axis
    registration_noise: float = 0.004  # offset of each scanner station's points
    outlier_fraction: tuple[float, float] = (0.0005, 0.004)
    window_spill_probability: float = 0.35  # points of things outside, seen through a window
    window_spill_fraction: tuple[float, float] = (0.002, 0.012)  # of all points, when there is spill
    missing_wall_probability: float = 0.3
    holes: tuple[int, int] = (1, 6)  # random spherical gaps (glossy surfaces, unmodelled clutter)
    clutter: str = "random"  # "random" or one of furniture.CLUTTER_LEVELS
    scanner_height: tuple[float, float] = (1.2, 1.7)
    mobile_probability: float = 0.25  # a walked (hand-held, trolley) scan: more stations, evener density
    saturation_distance: tuple[float, float] = (1.5, 3.0)  # closer than this, density stops growing
    floor_density: tuple[float, float] = (0.5, 1.0)  # relative to walls
    ceiling_density: tuple[float, float] = (0.3, 1.0)
    ceiling_missing_probability: float = 0.08
    rotate_probability: float = 0.5  # an arbitrary yaw; otherwise a multiple of 90 degrees
    translate_probability: float = 0.5
    translation: float = 50.0  # metres, the largest offset of a far-from-origin scan
    units: str = "m"  # units written to the file: "m" or "mm"
