"""Generator 2: what real captures have and generator 1 lacks, each a switch drawn with a probability.

A scene of generator 2 is a generator-1 scene whose layout and scan settings the drawn switches change
(:meth:`Capture.layout_config`, :meth:`Capture.scan_config`) and whose scan they alter on the way
(:func:`frinet_cli.synth.scan.synthesize_scan` with a ``capture``). Every switch is a tag of the
scene's ground truth, true when it changed the scene, so accuracy can be reported per kind of capture:

* ``exterior_clutter``: a landing or building corridor outside the entrance, a neighbour's balcony,
  ground, facades and trees seen through the windows and the open entrance (never a room);
* ``barely_visited``: one or two rooms with few points, or only their walls;
* ``aimed_high``: a phone LiDAR held up while walking: dense ceiling, sparse floor, a 5 m range;
* ``single_viewpoint``: one laser station in a single room: long furniture shadows, density falling off;
* ``large_room`` / ``narrow_room``: one hall that fills the frame, or one long corridor;
* ``wide_sizes``: rooms from 5 to 28 m² on average per flat (generator 1: 9-17), so flats span more sizes;
* ``registration_drift``: one or two rooms' points off by a few centimetres and a degree;
* ``missing_walls``: longer stretches of wall missing from both of its faces (glass, unscanned sides).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from frinet_cli.data.categories import room_category_id
from frinet_cli.synth.exterior import ExteriorConfig
from frinet_cli.synth.layout import Layout, LayoutConfig
from frinet_cli.synth.scan_config import ScanConfig
from frinet_cli.synth.scene import MissingWalls


@dataclass(frozen=True)
class BarelyVisited:
    probability: float = 0.2  # of flats with 2+ rooms
    rooms: tuple[int, int] = (1, 2)  # never the largest room, never all
    walls_only_fraction: float = 0.5  # looked into from the door: walls, hardly any floor or ceiling
    sparse_keep: tuple[float, float] = (0.03, 0.15)  # of every surface's points, otherwise
    walls_only_keep: tuple[float, float] = (0.15, 0.5)  # of the walls' points (floor etc.: 0-3 %)


@dataclass(frozen=True)
class AimedHigh:
    probability: float = 0.15
    floor_keep: tuple[float, float] = (0.04, 0.2)  # of the floor points a level scan would have
    low_keep: float = 0.3  # walls and furniture at floor level keep this, rising to 1 at the ceiling
    ceiling_density: tuple[float, float] = (1.2, 2.0)  # relative to walls
    max_range: tuple[float, float] = (4.0, 6.0)  # metres
    scanner_height: tuple[float, float] = (1.2, 1.7)


@dataclass(frozen=True)
class SingleViewpoint:
    probability: float = 0.06  # makes the flat a single room
    saturation_distance: tuple[float, float] = (0.6, 1.2)  # a steep 1/d^2 fall-off: one station, no fill-in
    scanner_height: tuple[float, float] = (0.9, 1.8)  # a tripod
    clutter: tuple[str, ...] = ("normal", "heavy")  # furniture to cast the long shadows
    exterior_probability: float = 0.6  # also exterior clutter: the space beyond the open door, seen sparsely


@dataclass(frozen=True)
class LargeRoom:
    probability: float = 0.05  # one of large_room / narrow_room, drawn by one number
    area: tuple[float, float] = (40.0, 130.0)  # m² at the wall centre lines
    max_side: float = 16.0


@dataclass(frozen=True)
class NarrowRoom:
    probability: float = 0.04
    area: tuple[float, float] = (10.0, 32.0)  # with the aspect: 1.2-3.2 m wide, 5.7-15 m long
    aspect: tuple[float, float] = (3.2, 7.0)
    min_width: float = 1.15
    max_side: float = 16.0


@dataclass(frozen=True)
class WideSizes:
    probability: float = 0.35
    room_area: tuple[float, float] = (5.0, 28.0)  # mean room area of a flat (generator 1: 9-17)
    single_room_area: tuple[float, float] = (5.0, 60.0)  # generator 1: 8-42
    max_size: float = 11.5  # longest cell side before it is split (generator 1: 8.6)


@dataclass(frozen=True)
class RegistrationDrift:
    probability: float = 0.2  # of flats with 2+ rooms
    rooms: tuple[int, int] = (1, 2)
    offset: tuple[float, float] = (0.02, 0.10)  # metres, horizontal
    rotation_deg: tuple[float, float] = (0.3, 1.5)  # about z, around the room's centre


@dataclass(frozen=True)
class MissingWallSegments:
    probability: float = 0.25
    count: tuple[int, int] = (1, 4)
    span: tuple[float, float] = (0.5, 1.0)  # of the face's length
    from_floor: float = 0.85


@dataclass(frozen=True)
class RealismConfig:
    """The switches of generator 2: each is drawn once per scene with its ``probability``."""

    exterior_clutter: ExteriorConfig = field(default_factory=ExteriorConfig)
    barely_visited: BarelyVisited = field(default_factory=BarelyVisited)
    aimed_high: AimedHigh = field(default_factory=AimedHigh)
    single_viewpoint: SingleViewpoint = field(default_factory=SingleViewpoint)
    large_room: LargeRoom = field(default_factory=LargeRoom)
    narrow_room: NarrowRoom = field(default_factory=NarrowRoom)
    wide_sizes: WideSizes = field(default_factory=WideSizes)
    registration_drift: RegistrationDrift = field(default_factory=RegistrationDrift)
    missing_walls: MissingWallSegments = field(default_factory=MissingWallSegments)


SWITCHES = tuple(f.name for f in fields(RealismConfig))  # also the names of their ground-truth tags


@dataclass(frozen=True)
class Capture:
    """The switches one scene drew, with their settings; ``clutter`` is the single viewpoint's level."""

    config: RealismConfig
    drawn: frozenset[str]
    clutter: str | None = None

    def on(self, switch: str) -> bool:
        return switch in self.drawn

    @property
    def single_room(self) -> bool:
        return bool(self.drawn & {"large_room", "narrow_room", "single_viewpoint"})

    def layout_config(self, base: LayoutConfig) -> LayoutConfig:
        c = self.config
        if self.on("large_room"):
            return replace(base, min_rooms=1, max_rooms=1, single_room_area=c.large_room.area,
                           partition=replace(base.partition, max_size=c.large_room.max_side))  # fmt: skip
        if self.on("narrow_room"):
            narrow = c.narrow_room
            partition = replace(base.partition, min_width=narrow.min_width, max_size=narrow.max_side)
            return replace(base, min_rooms=1, max_rooms=1, single_room_area=narrow.area,
                           single_room_aspect=narrow.aspect, single_room_shape="rect", partition=partition)  # fmt: skip
        if self.on("single_viewpoint"):
            return replace(base, min_rooms=1, max_rooms=1)
        if self.on("wide_sizes"):
            wide = c.wide_sizes
            return replace(base, room_area=wide.room_area, single_room_area=wide.single_room_area,
                           partition=replace(base.partition, max_size=wide.max_size))  # fmt: skip
        return base

    def label_rooms(self, layout: Layout) -> None:
        """A long narrow room is a corridor (Structured3D's label for it)."""
        if self.on("narrow_room"):
            for room in layout.rooms:
                room.label, room.category_id = "corridor", room_category_id("corridor")

    def scan_config(self, base: ScanConfig) -> ScanConfig:
        c = self.config
        if self.on("single_viewpoint"):
            view = c.single_viewpoint
            return replace(base, mobile_probability=0.0, saturation_distance=view.saturation_distance,
                           scanner_height=view.scanner_height, clutter=self.clutter or base.clutter)  # fmt: skip
        if self.on("aimed_high"):
            high = c.aimed_high
            return replace(base, mobile_probability=1.0, ceiling_density=high.ceiling_density,
                           ceiling_missing_probability=0.0, scanner_height=high.scanner_height)  # fmt: skip
        return base

    def exterior_config(self) -> ExteriorConfig:
        """What the exterior may hold; one laser station never walks out onto the landing."""
        if self.on("single_viewpoint"):
            return replace(self.config.exterior_clutter, walked_out_probability=0.0)
        return self.config.exterior_clutter

    def missing_walls(self, base_probability: float) -> MissingWalls:
        if not self.on("missing_walls"):
            return MissingWalls(base_probability)
        m = self.config.missing_walls
        return MissingWalls(1.0, m.count, m.span, m.from_floor, both_faces=True)


def draw_capture(rng: np.random.Generator, config: RealismConfig = RealismConfig()) -> Capture:
    """Which switches a scene has. Every switch takes one draw whether or not it can apply (the last,
    the single viewpoint's exterior, comes after all others), so that changing one probability leaves
    the others' draws where they were."""
    drawn: set[str] = set()
    shape = rng.random()  # one number: a scene is a hall, a corridor, or neither
    if shape < config.large_room.probability:
        drawn.add("large_room")
    elif shape < config.large_room.probability + config.narrow_room.probability:
        drawn.add("narrow_room")
    for switch in ("single_viewpoint", "wide_sizes", "exterior_clutter", "barely_visited", "aimed_high",
                   "registration_drift", "missing_walls"):  # fmt: skip
        if rng.random() < getattr(config, switch).probability:
            drawn.add(switch)
    view = config.single_viewpoint
    clutter = str(view.clutter[int(rng.integers(len(view.clutter)))])  # checked by the scan
    if "single_viewpoint" in drawn and rng.random() < view.exterior_probability:
        drawn.add("exterior_clutter")
    if drawn & {"large_room", "narrow_room", "single_viewpoint"}:
        drawn.discard("wide_sizes")  # a single room has its own sizes
    if "single_viewpoint" in drawn:
        drawn.discard("aimed_high")  # a laser on a tripod, not a phone
    return Capture(config, frozenset(drawn), clutter if "single_viewpoint" in drawn else None)
