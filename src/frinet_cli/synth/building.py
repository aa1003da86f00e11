"""Synthetic buildings: storeys of flats along a corridor, a stair core, slabs and a double-height hall.

Each storey is a corridor with flats on both sides (two rows, side by side), a stair core at one end
of the corridor and, on some buildings, a double-height hall at the other end with a gallery on the
storey above. Every flat is one of :func:`~frinet_cli.synth.layout.generate_layout`'s flats, scanned
by :func:`~frinet_cli.synth.scan.synthesize_scan` as it scans a flat alone (stations, furniture,
openings, noise), then placed on its storey; each storey draws its own flats, so storeys differ. The
storeys share one ceiling height each, and between a storey's ceiling and the next floor lies a slab
(``slab``). The stair core's flights climb through an opening in every slab. The corridor, the core
and the hall are sampled evenly (no stations): they are there for the building's shape, not as flats.

The points are written in blocks, each flat's points together, so that ``point_range`` in the ground
truth picks out a flat's own scan: the same flat scanned alone, for a per-flat benchmark.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from shapely import Polygon, affinity, box
from shapely.geometry.polygon import orient

from frinet_cli.data.categories import room_category_id
from frinet_cli.errors import UsageError
from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.layout import Layout, LayoutConfig, generate_layout
from frinet_cli.synth.scan import ScanConfig, synthesize_scan, turned_and_moved

GENERATOR = "building-1"


@dataclass(frozen=True)
class BuildingConfig:
    """What kind of buildings to draw. Lengths in metres; ``density`` in points per m² of floor."""

    storeys: tuple[int, int] = (2, 4)  # drawn per building, both ends included
    flats_per_floor: tuple[int, int] = (2, 6)
    density: float = 2000.0  # scan points per square metre of room floor (a flat of 70 m²: 140 000)
    ceiling: tuple[float, float] = (2.5, 3.1)  # one per storey
    slab: tuple[float, float] = (0.25, 0.35)  # between a ceiling and the next floor
    corridor_width: tuple[float, float] = (1.6, 2.4)
    party_wall: float = 0.25  # between neighbouring flats, and between a flat and the corridor
    hall_probability: float = 0.6  # a building with a double-height hall (on a storey that has one above)
    rooms: tuple[int, int] = (2, 8)  # per flat
    noise: float = 0.01  # of the corridor, core and hall points (the flats' is the flat scan's)
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    scan: ScanConfig = field(default_factory=ScanConfig)

    def __post_init__(self) -> None:
        low, high = self.storeys
        if not 1 <= low <= high <= 8:
            raise UsageError(f"--storeys must be a range within 1-8, got {low}-{high}")
        low, high = self.flats_per_floor
        if not 1 <= low <= high <= 20:
            raise UsageError(f"--flats-per-floor must be a range within 1-20, got {low}-{high}")
        if not 1.0 <= self.density <= 100_000:
            raise UsageError(f"--density must be between 1 and 100000 points per m², got {self.density}")


@dataclass
class BuildingRoom:
    """A room of the building, in the building frame (before the building's pose)."""

    storey: int
    flat: str | None  # "storey-index", or None for a space of the building (corridor, stairs, hall)
    label: str
    polygon: Polygon  # interior, metres, counter-clockwise
    ceiling_z: float  # absolute, building frame
    double_height: bool = False


@dataclass
class BuildingStorey:
    index: int
    floor_z: float
    ceiling_z: float
    slab_below: float | None  # thickness of the slab under this floor; None for the lowest


@dataclass
class Building:
    points: np.ndarray  # (N, 3) float64, metres, the building's scan frame
    colors: np.ndarray  # (N, 3) uint8
    storeys: list[BuildingStorey]
    rooms: list[BuildingRoom]
    doors: list[tuple[int, str, np.ndarray]]  # (storey, flat, (2, 2) segment), building frame
    windows: list[tuple[int, str, np.ndarray]]
    blocks: list[tuple[str, int, int]]  # (flat id or space name, first point, end point)
    flats: list[dict]  # id, storey, row, position, seed, rooms
    yaw: float
    translation: np.ndarray  # (3,)

    def to_frame(self, xy: np.ndarray) -> np.ndarray:
        """Building-frame (x, y) -> scan-frame (x, y)."""
        return turned_and_moved(xy, self.yaw, self.translation)


def generate_building(seed: int, config: BuildingConfig = BuildingConfig()) -> Building:
    """One building, fully determined by ``seed``: every flat, storey and space has its own stream."""
    rng = np.random.default_rng([seed, 0])
    n_storeys = int(rng.integers(config.storeys[0], config.storeys[1] + 1))
    n_flats = int(rng.integers(config.flats_per_floor[0], config.flats_per_floor[1] + 1))
    corridor_w = float(rng.uniform(*config.corridor_width))
    heights = rng.uniform(*config.ceiling, n_storeys)
    slabs = rng.uniform(*config.slab, n_storeys)
    floors = np.concatenate([[0.0], np.cumsum(heights + slabs)[:-1]])
    storeys = [
        BuildingStorey(s, float(floors[s]), float(floors[s] + heights[s]), None if s == 0 else float(slabs[s - 1]))
        for s in range(n_storeys)
    ]
    hall_storey = (
        int(rng.integers(n_storeys - 1)) if n_storeys >= 2 and rng.random() < config.hall_probability else None
    )

    plans = [_storey_flats(seed, s, n_flats, float(heights[s]), config) for s in range(n_storeys)]
    length = max(max(p.row_length(config.party_wall)) for p in plans)
    core = box(-5.5, -1.2, -0.2, corridor_w + 1.2)  # two flights and their landings beside the corridor
    hall = box(length + 0.2, -3.0, length + 6.2, corridor_w + 3.0) if hall_storey is not None else None

    parts_xyz, parts_rgb, blocks, rooms, doors, windows, flats = [], [], [], [], [], [], []
    count = 0

    def add_block(name: str, xyz: np.ndarray, rgb: np.ndarray) -> None:
        nonlocal count
        parts_xyz.append(xyz)
        parts_rgb.append(rgb)
        blocks.append((name, count, count + len(xyz)))
        count += len(xyz)

    for storey, plan in zip(storeys, plans):
        for flat in plan.placed(corridor_w, config.party_wall):
            flat_id = f"{storey.index}-{flat.index}"
            xyz = flat.world(flat.scan_points) + [0.0, 0.0, storey.floor_z]
            add_block(flat_id, xyz, flat.colors)
            for room in flat.layout.rooms:
                rooms.append(BuildingRoom(storey.index, flat_id, room.label, flat.place(room.polygon),
                                          storey.floor_z + room.ceiling))  # fmt: skip
            doors += [(storey.index, flat_id, flat.world_xy(d.segment)) for d in flat.layout.doors]
            windows += [(storey.index, flat_id, flat.world_xy(w.segment)) for w in flat.layout.windows]
            flats.append({"id": flat_id, "storey": storey.index, "row": flat.row, "position": flat.position,
                          "seed": flat.seed, "rooms": len(flat.layout.rooms)})  # fmt: skip
        spaces = _Spaces(np.random.default_rng([seed, 2, storey.index]), config)
        top = storey.index == n_storeys - 1
        next_floor = None if top else storeys[storey.index + 1].floor_z
        corridor = box(0.0, 0.0, length, corridor_w)
        spaces.room(corridor, storey.floor_z, storey.ceiling_z)
        rooms.append(BuildingRoom(storey.index, None, "corridor", _ccw(corridor), storey.ceiling_z))
        spaces.stair_core(core, storey, next_floor, first=storey.index == 0)
        rooms.append(BuildingRoom(storey.index, None, "stairs", _ccw(core), storey.ceiling_z))
        if hall is not None and storey.index == hall_storey:
            upper = storeys[storey.index + 1]
            spaces.room(hall, storey.floor_z, upper.ceiling_z, ceiling=True, walls=True)
            rooms.append(BuildingRoom(storey.index, None, "hall", _ccw(hall), upper.ceiling_z, double_height=True))
        elif hall is not None and storey.index == hall_storey + 1:
            x0, y0, x1, y1 = hall.bounds
            gallery = box(x1 - 1.6, y0, x1, y1)  # over the far side of the hall
            spaces.floor(gallery, storey.floor_z)
            spaces.floor(gallery, storey.floor_z - storey.slab_below, up=False)  # its underside, seen from the hall
            rooms.append(BuildingRoom(storey.index, None, "gallery", _ccw(gallery), storey.ceiling_z))
        xyz, rgb = spaces.points()
        add_block(f"spaces-{storey.index}", xyz, rgb)

    pose_rng = np.random.default_rng([seed, 3])
    yaw = (
        float(pose_rng.uniform(-math.pi, math.pi))
        if pose_rng.random() < 0.5
        else math.pi / 2 * int(pose_rng.integers(4))
    )
    translation = np.array([*pose_rng.uniform(-50, 50, 2), pose_rng.uniform(-1.8, 0.5)])
    xyz = np.vstack(parts_xyz)
    building = Building(
        xyz, np.vstack(parts_rgb).astype(np.uint8), storeys, rooms, doors, windows, blocks, flats, yaw, translation
    )
    building.points = np.column_stack([building.to_frame(xyz[:, :2]), xyz[:, 2] + translation[2]])
    return building


@dataclass
class _Flat:
    index: int
    seed: int
    layout: Layout
    scan_points: np.ndarray  # (n, 3) in the layout's own frame, floor at z = 0
    colors: np.ndarray
    row: int = 0
    position: int = 0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def size(self) -> tuple[float, float]:
        x0, y0, x1, y1 = self.layout.footprint.bounds
        return x1 - x0, y1 - y0

    def world_xy(self, xy: np.ndarray) -> np.ndarray:
        x0, y0, _, _ = self.layout.footprint.bounds
        return np.asarray(xy, dtype=np.float64) - [x0, y0] + self.offset

    def world(self, xyz: np.ndarray) -> np.ndarray:
        out = xyz.copy()
        out[:, :2] = self.world_xy(xyz[:, :2])
        return out

    def place(self, polygon: Polygon) -> Polygon:
        x0, y0, _, _ = self.layout.footprint.bounds
        return affinity.translate(polygon, self.offset[0] - x0, self.offset[1] - y0)


@dataclass
class _StoreyFlats:
    flats: list[_Flat]
    rows: list[list[int]]  # flat indices in row 0 (under the corridor) and row 1 (over it)

    def row_length(self, party_wall: float) -> list[float]:
        return [sum(self.flats[i].size[0] for i in row) + party_wall * max(len(row) - 1, 0) for row in self.rows]

    def placed(self, corridor_w: float, party_wall: float) -> list[_Flat]:
        out = []
        for r, row in enumerate(self.rows):
            x = 0.0
            for position, i in enumerate(row):
                flat = self.flats[i]
                w, h = flat.size
                y = -party_wall - h if r == 0 else corridor_w + party_wall
                flat.row, flat.position, flat.offset = r, position, np.array([x, y])
                x += w + party_wall
                out.append(flat)
        return out


def _storey_flats(seed: int, storey: int, n_flats: int, height: float, config: BuildingConfig) -> _StoreyFlats:
    """The flats of one storey, each scanned alone in its own frame (floor at z = 0)."""
    layout_config = replace(
        config.layout, min_rooms=config.rooms[0], max_rooms=config.rooms[1], ceiling=(height, height)
    )
    flats = []
    for i in range(n_flats):
        flat_seed = int(np.random.SeedSequence([seed, 1, storey, i]).generate_state(1, dtype=np.uint32)[0])
        layout = generate_layout(np.random.default_rng([flat_seed, 0]), layout_config)
        area = sum(r.polygon.area for r in layout.rooms)
        scan_config = replace(
            config.scan, points=max(1000, int(config.density * area)), units="m", rotate_probability=0.0,
            translate_probability=0.0,
        )  # fmt: skip
        scan = synthesize_scan(layout, scan_config, np.random.default_rng([flat_seed, 1]))
        # Undo the scan's pose: the flat is placed on its storey by the building.
        local = scan.points - scan.translation
        c, s = math.cos(-scan.yaw), math.sin(-scan.yaw)
        xy = np.column_stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]])
        flats.append(_Flat(i, flat_seed, layout, np.column_stack([xy, local[:, 2]]), scan.colors))
    half = (n_flats + 1) // 2
    return _StoreyFlats(flats, [list(range(half)), list(range(half, n_flats))])


class _Spaces:
    """Evenly sampled surfaces of the building's own spaces: walls, floors, ceilings, stairs."""

    def __init__(self, rng: np.random.Generator, config: BuildingConfig):
        self.rng, self.config = rng, config
        self.rects = sf.RectangleList()
        self.flats: list[sf.Flat] = []
        self.colour = np.array([225.0, 222.0, 215.0])

    def floor(self, polygon: Polygon, z: float, up: bool = True) -> None:
        kind = sf.FLOOR if up else sf.CEILING
        self.flats.append(sf.Flat(polygon, z, up, 0, kind, self.colour * (0.7 if up else 1.05)))

    def walls(self, polygon: Polygon, z0: float, z1: float) -> None:
        coords = np.asarray(polygon.exterior.coords)
        for a, b in zip(coords[:-1], coords[1:]):
            u = np.array([b[0] - a[0], b[1] - a[1], 0.0])
            inward = np.array([-u[1], u[0], 0.0]) / max(np.linalg.norm(u), 1e-9)
            self.rects.add(np.array([a[0], a[1], z0]), u, np.array([0, 0, z1 - z0]), inward, 0, sf.WALL, self.colour)

    def room(self, polygon: Polygon, floor_z: float, ceiling_z: float, ceiling: bool = True, walls: bool = True):
        polygon = _ccw(polygon)
        self.floor(polygon, floor_z)
        if ceiling:
            self.floor(polygon, ceiling_z, up=False)
        if walls:
            self.walls(polygon, floor_z, ceiling_z)

    def stair_core(self, core: Polygon, storey: BuildingStorey, next_floor: float | None, first: bool) -> None:
        """Two flights with a half landing; the slab above is open over them (not over the storey landing)."""
        x0, y0, x1, y1 = core.bounds
        landing = box(x1 - 1.2, y0, x1, y1)  # at the storey's floor, by the corridor
        opening = box(x0, y0, x1 - 1.2, y1)
        self.floor(core if first else landing, storey.floor_z)
        top = storey.ceiling_z if next_floor is None else next_floor
        if next_floor is None:
            self.floor(core, storey.ceiling_z, up=False)
            self.walls(_ccw(core), storey.floor_z, storey.ceiling_z)
            return
        self.floor(landing, storey.ceiling_z, up=False)
        self.walls(_ccw(core), storey.floor_z, top)
        rise_total = next_floor - storey.floor_z
        steps = max(2, int(round(rise_total / 2 / 0.175)))
        rise = rise_total / 2 / steps
        run = (opening.bounds[2] - opening.bounds[0] - 1.2) / steps
        mid_y = (y0 + y1) / 2
        # The first flight climbs from the storey landing towards the core's back wall, the second back
        # from the half landing to the next storey's landing; each riser faces the one who climbs.
        first_x = [x1 - 1.2 - (i + 1) * run for i in range(steps)]
        second_x = [x0 + 1.2 + i * run for i in range(steps)]
        flights = ((y0, mid_y - 0.05, first_x, 1.0), (mid_y + 0.05, y1, second_x, -1.0))
        for flight, (ya, yb, xs, facing) in enumerate(flights):
            for i, xa in enumerate(xs):
                z = storey.floor_z + (flight * steps + i + 1) * rise
                tread = np.array([xa, ya, z])
                self.rects.add(tread, np.array([run, 0, 0]), np.array([0, yb - ya, 0]), np.array([0, 0, 1.0]), 0,
                               sf.FLOOR, self.colour * 0.8)  # fmt: skip
                riser = np.array([xa + run if facing > 0 else xa, ya, z - rise])
                self.rects.add(riser, np.array([0, yb - ya, 0]), np.array([0, 0, rise]), np.array([facing, 0, 0]),
                               0, sf.WALL, self.colour)  # fmt: skip
        self.floor(box(x0, y0, x0 + 1.2, y1), storey.floor_z + rise_total / 2)  # the half landing

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        rects = self.rects.pack()
        # ``density`` counts a flat's points per m² of its floor; its walls, floor and ceiling together
        # have about four times that area.
        density = self.config.density / 4
        samples = sf.sample_surfaces(rects, self.flats, density, self.rng)
        xyz = samples.xyz + self.rng.normal(0.0, self.config.noise, samples.xyz.shape)
        table = sf.SurfaceTable.build(rects, self.flats)
        rgb = np.clip(table.colour[samples.surface] + self.rng.normal(0, 4.0, (len(xyz), 3)), 0, 255)
        return xyz, rgb


def _ccw(polygon: Polygon) -> Polygon:
    return orient(polygon, 1.0)


def building_ground_truth(building_id: int, seed: int, building: Building) -> dict:
    """The sidecar of a building's scan: storeys, rooms per storey with their flats, flats, point blocks.
    Everything in metres in the scan's frame (see docs/buildings.md)."""

    def world(coords) -> list[list[float]]:
        return np.round(building.to_frame(np.asarray(coords, dtype=np.float64)), 6).tolist()

    dz = float(building.translation[2])
    storeys = []
    for storey in building.storeys:
        rooms = [r for r in building.rooms if r.storey == storey.index]
        storeys.append({
            "index": storey.index,
            "floor_z": round(storey.floor_z + dz, 6),
            "ceiling_z": round(storey.ceiling_z + dz, 6),
            "slab_below_m": None if storey.slab_below is None else round(storey.slab_below, 6),
            "rooms": [
                {
                    "id": i,
                    "flat": r.flat,
                    "label": r.label,
                    "category_id": room_category_id(r.label),
                    "polygon": world(np.asarray(r.polygon.exterior.coords)[:-1]),
                    "ceiling_z": round(r.ceiling_z + dz, 6),
                    "double_height": r.double_height,
                }
                for i, r in enumerate(rooms)
            ],
            "doors": [{"flat": f, "segment": world(seg)} for s, f, seg in building.doors if s == storey.index],
            "windows": [{"flat": f, "segment": world(seg)} for s, f, seg in building.windows if s == storey.index],
        })  # fmt: skip
    ranges = {name: [start, end] for name, start, end in building.blocks}
    return {
        "building_id": int(building_id),
        "generator_version": GENERATOR,
        "seed": int(seed),
        "units": "m",
        "points": int(len(building.points)),
        "pose": {"yaw": float(building.yaw), "translation": [float(v) for v in building.translation]},
        "storeys": storeys,
        "flats": [flat | {"point_range": ranges[flat["id"]]} for flat in building.flats],
        "spaces": [
            {"storey": int(name.split("-")[1]), "point_range": ranges[name]}
            for name, _, _ in building.blocks
            if name.startswith("spaces-")
        ],
    }
