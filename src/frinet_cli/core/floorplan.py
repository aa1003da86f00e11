"""Rooms and floorplans, always in world metres (see :mod:`frinet_cli.core.transform` for the frames)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely import Polygon
from shapely.geometry.polygon import orient

from frinet_cli.core.openings import OUTSIDE, Opening
from frinet_cli.core.transform import ImageTransform

UNITS = "m"
ROOM_SOURCES = ("network", "scan", "both")  # who proposed a room: FRI-Net, the scan's walls, or both
# Where a room's height came from: its own wall faces stop under the storey's ceiling (a dropped ceiling),
# the storey's floor and ceiling levels, the z range of the scan's points (no clear floor or ceiling
# surface), the z range of its wall faces alone, or the stated default.
HEIGHT_SOURCES = ("room", "storey", "range", "faces", "default")
MEASURED_HEIGHTS = ("room", "storey", "range", "faces")
# Where a wall's thickness came from: its two scanned faces, the gap between its two rooms' outlines, or
# the stated default (core.walls.WallConfig)
THICKNESS_SOURCES = ("faces", "rooms", "default")


@dataclass(frozen=True)
class StoreyLevels:
    """A storey's floor and ceiling in the scan's z (metres); ``measured`` when both are horizontal surfaces
    the preprocess found, not its percentile fallback for a scan without a clear floor or ceiling."""

    floor_z: float
    ceiling_z: float
    measured: bool = True

    @property
    def height_m(self) -> float:
        return self.ceiling_z - self.floor_z

    @classmethod
    def from_meta(cls, meta: dict | None) -> StoreyLevels | None:
        """The levels the preprocess records in its meta (``floor_z``, ``ceiling_z`` and their sources);
        None for an input without them (an image)."""
        meta = meta or {}
        try:
            floor_z, ceiling_z = float(meta["floor_z"]), float(meta["ceiling_z"])
        except (KeyError, TypeError, ValueError):
            return None
        if not (np.isfinite(floor_z) and np.isfinite(ceiling_z)) or ceiling_z <= floor_z:
            return None
        surfaces = meta.get("floor_source") == meta.get("ceiling_source") == "horizontal surface"
        return cls(floor_z, ceiling_z, surfaces)


@dataclass
class Room:
    """One room: a simple polygon in world metres, counter-clockwise, without holes."""

    polygon: Polygon
    id: int = 0
    label: str = "room"
    score: float = 1.0
    source: str = "network"  # network | scan | both: who proposed the room (the fitting stage decides)
    support: float | None = None  # fraction of the outline on scanned walls; None when never fitted
    scanned: bool | None = None  # any floor scanned inside it (core.coverage); None when never checked
    height_m: float | None = None  # floor to ceiling; None until walls are attached (core.walls)
    height_source: str | None = None  # one of HEIGHT_SOURCES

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

    @property
    def height_measured(self) -> bool:
        return self.height_source in MEASURED_HEIGHTS


@dataclass(frozen=True)
class Wall:
    """One straight wall: its centre line ``start`` -> ``end`` in world metres, through the junctions (made
    by :func:`frinet_cli.core.walls.attach_walls`).

    ``rooms`` are the room ids on the left and on the right of ``start`` -> ``end``
    (:data:`~frinet_cli.core.openings.OUTSIDE` for none); ``openings`` the doors and windows in it."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness_m: float
    thickness_measured: bool
    height_m: float
    height_measured: bool
    rooms: tuple[int, int]
    openings: tuple[Opening, ...] = ()
    thickness_source: str = "default"

    @property
    def length(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def direction(self) -> np.ndarray:
        return (np.asarray(self.end) - np.asarray(self.start)) / max(self.length, 1e-12)

    @property
    def exterior(self) -> bool:
        return OUTSIDE in self.rooms

    @property
    def body(self) -> Polygon:
        """The wall's footprint: its centre line thickened by half its thickness each side."""
        d = self.direction
        half = np.array([-d[1], d[0]]) * self.thickness_m / 2
        a, b = np.asarray(self.start), np.asarray(self.end)
        return Polygon([a - half, b - half, b + half, a + half])


@dataclass
class Floorplan:
    """A set of rooms in world metres plus where they came from.

    ``transform`` (when known) maps these metres to the pixels of the image the plan was predicted on;
    ``provenance`` is free-form JSON-able metadata (input file, checkpoint, software version);
    ``openings`` are the doors and windows, attached to these rooms (:mod:`frinet_cli.core.openings`);
    ``walls`` the walls between and around the rooms and ``levels`` the storey's floor and ceiling, both
    from :func:`frinet_cli.core.walls.attach_walls`.
    """

    rooms: list[Room] = field(default_factory=list)
    units: str = UNITS
    transform: ImageTransform | None = None
    provenance: dict = field(default_factory=dict)
    openings: list[Opening] = field(default_factory=list)
    walls: list[Wall] = field(default_factory=list)
    levels: StoreyLevels | None = None
    storey: int | None = None  # the storey's index in its building (0 = the lowest); None: the input names none

    def bounds(self) -> tuple[float, float, float, float]:
        """``(min_x, min_y, max_x, max_y)`` of all rooms; a unit box at the origin for an empty plan."""
        if not self.rooms:
            return (0.0, 0.0, 1.0, 1.0)
        b = np.array([r.polygon.bounds for r in self.rooms])
        return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max()))

    @property
    def total_area_m2(self) -> float:
        return sum(r.area_m2 for r in self.rooms)
