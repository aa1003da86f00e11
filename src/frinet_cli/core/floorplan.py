"""Rooms and floorplans, always in world metres (see :mod:`frinet_cli.core.transform` for the frames)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely import Polygon
from shapely.geometry.polygon import orient

from frinet_cli.core.openings import Opening
from frinet_cli.core.transform import ImageTransform

UNITS = "m"
ROOM_SOURCES = ("network", "scan", "both")  # who proposed a room: FRI-Net, the scan's walls, or both


@dataclass
class Room:
    """One room: a simple polygon in world metres, counter-clockwise, without holes."""

    polygon: Polygon
    id: int = 0
    label: str = "room"
    score: float = 1.0
    source: str = "network"  # network | scan | both: who proposed the room (the fitting stage decides)
    support: float | None = None  # fraction of the outline on scanned walls; None when never fitted

    def __post_init__(self) -> None:
        self.polygon = orient(self.polygon, sign=1.0)

    @classmethod
    def from_coords(cls, coords, **kwargs) -> Room:
        return cls(Polygon(np.asarray(coords, dtype=np.float64)), **kwargs)

    @property
    def area_m2(self) -> float:
        return float(self.polygon.area)

    @property
    def perimeter_m(self) -> float:
        return float(self.polygon.exterior.length)

    @property
    def coords(self) -> np.ndarray:
        """Exterior vertices ``(k, 2)`` without the closing repeat."""
        return np.asarray(self.polygon.exterior.coords, dtype=np.float64)[:-1]


@dataclass
class Floorplan:
    """A set of rooms in world metres plus where they came from.

    ``transform`` (when known) maps these metres to the pixels of the image the plan was predicted on;
    ``provenance`` is free-form JSON-able metadata (input file, checkpoint, software version);
    ``openings`` are the doors and windows, attached to these rooms (:mod:`frinet_cli.core.openings`).
    """

    rooms: list[Room] = field(default_factory=list)
    units: str = UNITS
    transform: ImageTransform | None = None
    provenance: dict = field(default_factory=dict)
    openings: list[Opening] = field(default_factory=list)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(min_x, min_y, max_x, max_y)`` of all rooms; a unit box at the origin for an empty plan."""
        if not self.rooms:
            return (0.0, 0.0, 1.0, 1.0)
        b = np.array([r.polygon.bounds for r in self.rooms])
        return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max()))

    @property
    def total_area_m2(self) -> float:
        return sum(r.area_m2 for r in self.rooms)
