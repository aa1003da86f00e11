"""Furniture as boxes: wardrobes, shelves, beds, sofas and counters against walls, tables in the open.

What goes in a room follows its label; how much follows the scene's clutter level. Pieces never block
a door, leave every wall at least partly visible, and tall pieces stay clear of windows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely import LineString, Point, Polygon, unary_union
from shapely.geometry.polygon import orient as orient_polygon
from shapely.prepared import prep

from frinet_cli.synth.layout import Layout, LayoutRoom

CLUTTER_LEVELS = {"none": 0.0, "light": 0.6, "normal": 1.0, "heavy": 1.6}
CLUTTER_WEIGHTS = {"none": 0.07, "light": 0.28, "normal": 0.45, "heavy": 0.20}
_TALL = 1.4  # pieces taller than this hide the wall behind them


@dataclass
class Box:
    """An upright box: ``centre`` (x, y), half sizes along its own axes, rotation about z, height range."""

    centre: np.ndarray
    half: np.ndarray  # (along, depth)
    yaw: float
    z0: float
    z1: float
    room: int
    colour: np.ndarray
    occludes: bool = True  # thin legs are not worth a ray test
    wall: bool = False  # a stub of wall in an open-plan room: scanned as wall, not furniture

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([c, s]), np.array([-s, c])

    def footprint(self) -> Polygon:
        u, v = self.axes
        hu, hv = u * self.half[0], v * self.half[1]
        c = self.centre
        return Polygon([c - hu - hv, c + hu - hv, c + hu + hv, c - hu + hv])


# label -> [(name, placement, width, depth, height, probability)]; "table" pieces get legs.
_CATALOGUE: dict[str, list[tuple]] = {
    "living room": [
        ("sofa", "wall", (1.6, 2.6), (0.8, 1.0), (0.75, 0.9), 0.9),
        ("tv_stand", "wall", (1.2, 2.0), (0.35, 0.5), (0.4, 0.6), 0.7),
        ("shelf", "wall", (0.6, 1.4), (0.3, 0.45), (1.6, 2.1), 0.6),
        ("coffee_table", "table", (0.8, 1.2), (0.5, 0.7), (0.4, 0.5), 0.7),
        ("armchair", "free", (0.7, 0.9), (0.7, 0.9), (0.8, 0.95), 0.4),
    ],
    "bedroom": [
        ("bed", "wall", (1.2, 2.0), (1.9, 2.1), (0.45, 0.6), 0.95),
        ("wardrobe", "wall", (1.0, 2.4), (0.55, 0.65), (1.9, 2.3), 0.8),
        ("nightstand", "wall", (0.4, 0.5), (0.35, 0.45), (0.45, 0.6), 0.6),
        ("desk", "wall_table", (1.0, 1.4), (0.55, 0.7), (0.72, 0.76), 0.35),
    ],
    "kitchen": [
        ("counter", "counter", (1.6, 3.6), (0.58, 0.65), (0.86, 0.92), 0.95),
        ("fridge", "wall", (0.6, 0.75), (0.6, 0.7), (1.7, 2.0), 0.7),
        ("table", "table", (0.8, 1.4), (0.7, 0.9), (0.72, 0.76), 0.45),
    ],
    "dining room": [
        ("table", "table", (1.2, 2.0), (0.8, 1.0), (0.72, 0.76), 0.95),
        ("sideboard", "wall", (1.2, 2.0), (0.4, 0.5), (0.8, 0.95), 0.6),
    ],
    "bathroom": [
        ("bathtub", "wall", (1.5, 1.8), (0.7, 0.8), (0.5, 0.6), 0.5),
        ("vanity", "wall", (0.6, 1.2), (0.45, 0.55), (0.8, 0.9), 0.9),
        ("toilet", "wall", (0.38, 0.42), (0.6, 0.7), (0.7, 0.8), 0.9),
    ],
    "study": [
        ("desk", "wall_table", (1.2, 1.8), (0.6, 0.8), (0.72, 0.76), 0.95),
        ("shelf", "wall", (0.8, 2.0), (0.3, 0.4), (1.8, 2.2), 0.8),
        ("chair", "free", (0.5, 0.6), (0.5, 0.6), (0.8, 1.0), 0.7),
    ],
    "office": [
        ("desk", "wall_table", (1.2, 1.8), (0.6, 0.8), (0.72, 0.76), 0.95),
        ("desk", "table", (1.2, 1.8), (0.6, 0.8), (0.72, 0.76), 0.6),
        ("cabinet", "wall", (0.8, 1.2), (0.4, 0.5), (0.7, 1.1), 0.6),
        ("shelf", "wall", (0.8, 2.0), (0.3, 0.4), (1.8, 2.2), 0.6),
    ],
    "corridor": [("shoe_cabinet", "wall", (0.8, 1.4), (0.3, 0.4), (0.8, 1.1), 0.4)],
    "balcony": [
        ("plant", "free", (0.3, 0.6), (0.3, 0.6), (0.4, 1.2), 0.5),
        ("chair", "free", (0.5, 0.6), (0.5, 0.6), (0.8, 1.0), 0.4),
    ],
    "store room": [
        ("shelf", "wall", (0.8, 2.0), (0.4, 0.6), (1.8, 2.2), 0.95),
        ("shelf", "wall", (0.8, 2.0), (0.4, 0.6), (1.8, 2.2), 0.6),
    ],
    "laundry room": [
        ("washer", "wall", (0.6, 0.62), (0.6, 0.62), (0.85, 0.86), 0.9),
        ("shelf", "wall", (0.6, 1.2), (0.3, 0.4), (1.6, 2.0), 0.6),
    ],
}
_CATALOGUE["studio"] = _CATALOGUE["living room"] + _CATALOGUE["bedroom"][:2]
_CATALOGUE["undefined"] = _CATALOGUE["study"][1:]


def furnish(rng: np.random.Generator, layout: Layout, clutter: str) -> list[Box]:
    """Boxes for every room of ``layout`` at the given clutter level (a key of :data:`CLUTTER_LEVELS`)."""
    level = CLUTTER_LEVELS[clutter]
    boxes: list[Box] = []
    if level == 0.0:
        return boxes
    keep_out = _door_zones(layout)
    for room in layout.rooms:
        placer = _RoomPlacer(rng, room, keep_out.get(room.id, []), _window_zones(layout, room.id))
        for name, placement, width, depth, height, p in _CATALOGUE.get(room.label, []):
            if rng.random() < min(1.0, p * level):
                placer.place(name, placement, width, depth, height)
        extra = int(rng.poisson(level**2 * room.polygon.area / 12.0))
        for _ in range(extra):  # loose clutter: boxes, bags, small furniture
            placer.place("clutter", "free" if rng.random() < 0.5 else "wall", (0.25, 0.7), (0.25, 0.6), (0.2, 0.9))
        boxes.extend(placer.boxes)
    return boxes


def furnish_open_plan(rng: np.random.Generator, layout: Layout, boxes: list[Box]) -> dict:
    """An open-plan room's stubs of wall (as boxes scanned as wall) and its kitchen part's counters
    against the room's walls, with a peninsula along the open side where the wall was or an island in the
    kitchen or standing out of it, when they fit; added to ``boxes``. Returns what was placed (the capture
    record)."""
    plan = layout.open_plan
    room = layout.rooms[plan.room]
    paint = np.array([232.0, 229.0, 222.0])
    for centre, half, yaw in plan.stubs:
        boxes.append(Box(np.asarray(centre), np.asarray(half), yaw, 0.0, room.ceiling, room.id, paint, wall=True))
    placed = {"counters": 0, "island": False, "peninsula": False}
    part = plan.kitchen
    if part is None or part.is_empty or part.area < 3.0:
        return placed
    # The room was furnished as a living room; its kitchen part is furnished as a kitchen instead.
    boxes[:] = [b for b in boxes if b.wall or b.room != room.id or not b.footprint().intersects(part)]
    kitchen = LayoutRoom(room.id, "kitchen", room.category_id, orient_polygon(part), room.ceiling)
    placer = _RoomPlacer(rng, kitchen, _door_zones(layout).get(room.id, []), _window_zones(layout, room.id))
    placer.footprints = [b.footprint().buffer(0.05) for b in boxes if b.wall and b.room == room.id]  # the stubs
    placer.stub_count = len(placer.footprints)  # the kitchen's own pieces follow them
    on_wall = [room.polygon.exterior.distance(LineString([a, b]).centroid) < 1e-3 for a, b in placer.edges]
    open_edges = [edge for edge, wall in zip(placer.edges, on_wall) if not wall]
    placer.edges = [edge for edge, wall in zip(placer.edges, on_wall) if wall]  # counters stand against walls
    placer.lengths = np.array([np.linalg.norm(b - a) for a, b in placer.edges])
    placer.tall_cover = np.zeros(len(placer.edges))
    before = len(placer.boxes)
    if len(placer.edges):
        placer.place("counter", "counter", (1.6, 3.6), (0.58, 0.65), (0.86, 0.92))
        placer.place("fridge", "wall", (0.6, 0.75), (0.6, 0.7), (1.7, 2.0))
    placed["counters"] = int(sum(1 for b in placer.boxes[before:] if b.z0 == 0.0 and b.z1 < 1.0))
    if plan.peninsula and open_edges:
        placed["peninsula"] = _peninsula(rng, placer, room, max(open_edges, key=lambda e: np.linalg.norm(e[1] - e[0])))
    if plan.island and not placed["peninsula"]:
        placed["island"] = _island(rng, placer, part, room.polygon)
    # The kitchen's pieces come first: living-room furniture in their way (or within 0.6 m) goes.
    clear = [b.footprint().buffer(0.6) for b in placer.boxes]
    boxes[:] = [b for b in boxes if b.wall or b.room != room.id or not any(b.footprint().intersects(f) for f in clear)]
    boxes.extend(placer.boxes)
    return placed


def _peninsula(rng, placer: _RoomPlacer, room: LayoutRoom, edge) -> bool:
    """A breakfast bar along the open side, from the end of it that meets a wall (joining the counter
    run there, as a peninsula does: only the stubs and the doors' floor keep it off)."""
    a, b = edge
    length = float(np.linalg.norm(b - a))
    if length < 1.5:
        return False
    u = (b - a) / length
    inward = np.array([-u[1], u[0]])  # the part is counter-clockwise: its inside is on the left of a -> b
    if room.polygon.exterior.distance(_point(a)) > room.polygon.exterior.distance(_point(b)):
        a, u = b, -u  # start at the wall
    w, d, h = rng.uniform(0.45, 0.75) * length, rng.uniform(0.6, 0.9), rng.uniform(0.88, 1.05)
    box = Box(a + u * (w / 2 + 0.02) + inward * (d / 2 + 0.02), np.array([w / 2, d / 2]), math.atan2(u[1], u[0]),
              0.0, h, room.id, _colour(rng, "counter"))  # fmt: skip
    footprint = box.footprint()
    stubs = placer.footprints[: placer.stub_count]
    if not placer.inside.contains(footprint) or any(footprint.intersects(z) for z in placer.doors + stubs):
        return False
    placer._commit(box, None)
    return True


def _island(rng, placer: _RoomPlacer, part: Polygon, room: Polygon) -> bool:
    """A kitchen island with 0.8 m of floor round it, in the kitchen part or standing out from it into
    the open room (where the wall was, often)."""
    edges = placer.edges or [(np.zeros(2), np.array([1.0, 0.0]))]
    a, b = max(edges, key=lambda e: np.linalg.norm(e[1] - e[0]))  # along the kitchen's longest wall
    yaw = math.atan2(b[1] - a[1], b[0] - a[0])
    clear_of_walls = room.buffer(-0.8)
    region = clear_of_walls.intersection(part.buffer(1.0))
    taken = [f.buffer(0.8) for f in placer.footprints] + placer.doors
    if taken:
        region = region.difference(unary_union(taken))
    if region.is_empty:
        return False
    x0, y0, x1, y1 = region.bounds
    for _ in range(40):
        centre = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        if not region.contains(_point(centre)):
            continue
        w, d, h = rng.uniform(1.2, 2.4), rng.uniform(0.8, 1.1), rng.uniform(0.88, 0.94)
        box = Box(centre, np.array([w / 2, d / 2]), yaw, 0.0, h, placer.room.id, _colour(rng, "counter"))
        footprint = box.footprint()
        if clear_of_walls.contains(footprint) and not any(footprint.intersects(t) for t in taken):
            placer._commit(box, None)
            return True
    return False


def _point(xy) -> Point:
    return Point(float(xy[0]), float(xy[1]))


class _RoomPlacer:
    def __init__(self, rng, room: LayoutRoom, doors: list[Polygon], windows: list[tuple[Polygon, float]]):
        self.rng = rng
        self.room = room
        self.inside = prep(room.polygon.buffer(-0.01))
        self.doors = doors
        self.windows = windows
        self.boxes: list[Box] = []
        self.footprints: list[Polygon] = []
        coords = np.asarray(room.polygon.exterior.coords)
        self.edges = [(coords[i], coords[i + 1]) for i in range(len(coords) - 1)]
        self.lengths = np.array([np.linalg.norm(b - a) for a, b in self.edges])
        self.tall_cover = np.zeros(len(self.edges))  # length of each wall hidden behind tall pieces

    def place(self, name, placement, width, depth, height) -> None:
        rng = self.rng
        for _ in range(10):
            w, d, h = rng.uniform(*width), rng.uniform(*depth), rng.uniform(*height)
            if placement in ("wall", "wall_table", "counter"):
                pose = self._against_wall(w, d)
            else:
                pose = self._free(w, d)
            if pose is None:
                continue
            centre, yaw, edge = pose
            box = Box(centre, np.array([w / 2, d / 2]), yaw, 0.0, h, self.room.id, _colour(rng, name))
            if not self._fits(box, edge):
                continue
            self._commit(box, edge)
            if placement in ("table", "wall_table"):
                self._as_table(box)
            elif placement == "counter":
                self._upper_cabinets(box)
            return

    def _against_wall(self, w, d):
        usable = np.nonzero(self.lengths >= w + 0.2)[0]
        if len(usable) == 0:
            return None
        edge = int(usable[self.rng.choice(len(usable), p=self.lengths[usable] / self.lengths[usable].sum())])
        a, b = self.edges[edge]
        length = self.lengths[edge]
        u = (b - a) / length
        inward = np.array([-u[1], u[0]])
        s = self.rng.uniform(0.05, length - w - 0.05)
        gap = self.rng.uniform(0.0, 0.04)
        centre = a + u * (s + w / 2) + inward * (d / 2 + gap)
        return centre, math.atan2(u[1], u[0]), edge

    def _free(self, w, d):
        x0, y0, x1, y1 = self.room.polygon.bounds
        centre = np.array([self.rng.uniform(x0, x1), self.rng.uniform(y0, y1)])
        a, b = self.edges[int(np.argmax(self.lengths))]
        yaw = math.atan2(b[1] - a[1], b[0] - a[0]) + math.pi / 2 * self.rng.integers(2)
        if self.rng.random() < 0.2:
            yaw += self.rng.uniform(-0.5, 0.5)  # not every chair is square to the walls
        return centre, yaw, None

    def _fits(self, box: Box, edge) -> bool:
        footprint = box.footprint()
        if not self.inside.contains(footprint):
            return False
        if any(footprint.intersects(z) for z in self.doors):
            return False
        if any(footprint.intersects(f) for f in self.footprints):
            return False
        if box.z1 > _TALL:
            if any(box.z1 > sill and footprint.intersects(z) for z, sill in self.windows):
                return False
            if edge is not None and self.tall_cover[edge] + 2 * box.half[0] > 0.6 * self.lengths[edge]:
                return False
        return True

    def _commit(self, box: Box, edge) -> None:
        self.boxes.append(box)
        self.footprints.append(box.footprint().buffer(0.05))
        if edge is not None and box.z1 > _TALL:
            self.tall_cover[edge] += 2 * box.half[0]

    def _as_table(self, box: Box) -> None:
        """Turn a solid box into a table top on four legs, so the floor shows underneath."""
        self.boxes.pop()
        top = Box(box.centre, box.half, box.yaw, box.z1 - 0.04, box.z1, box.room, box.colour)
        self.boxes.append(top)
        u, v = box.axes
        for su in (-1, 1):
            for sv in (-1, 1):
                c = box.centre + u * su * (box.half[0] - 0.05) + v * sv * (box.half[1] - 0.05)
                self.boxes.append(
                    Box(c, np.array([0.025, 0.025]), box.yaw, 0.0, box.z1 - 0.04, box.room, box.colour, False)
                )

    def _upper_cabinets(self, counter: Box) -> None:
        u, v = counter.axes
        depth = 0.35
        centre = counter.centre - v * (counter.half[1] - depth / 2)
        z0 = self.rng.uniform(1.45, 1.6)
        z1 = min(z0 + self.rng.uniform(0.6, 0.8), self.room.ceiling - 0.02)
        self.boxes.append(
            Box(centre, np.array([counter.half[0], depth / 2]), counter.yaw, z0, z1, counter.room, counter.colour)
        )


def _door_zones(layout: Layout) -> dict[int, list[Polygon]]:
    """Per room, the floor area in front of each of its doors that must stay free."""
    zones: dict[int, list[Polygon]] = {}
    for door in layout.doors:
        zone = LineString(door.segment).buffer(0.85, cap_style="flat").union(LineString(door.segment).buffer(0.2))
        for room in door.rooms:
            if room >= 0:
                zones.setdefault(room, []).append(zone)
    return zones


def _window_zones(layout: Layout, room_id: int) -> list[tuple[Polygon, float]]:
    return [
        (LineString(w.segment).buffer(0.5, cap_style="flat"), w.bottom) for w in layout.windows if room_id in w.rooms
    ]


_PALETTE = {
    "sofa": [(90, 90, 100), (140, 110, 90), (60, 70, 90), (170, 160, 150)],
    "bed": [(220, 220, 215), (180, 170, 160), (150, 160, 180)],
    "wardrobe": [(200, 190, 170), (120, 90, 60), (235, 235, 230)],
    "counter": [(230, 230, 225), (90, 90, 90), (160, 120, 80)],
    "bathtub": [(245, 245, 245)],
    "toilet": [(245, 245, 245)],
    "vanity": [(240, 240, 240), (130, 100, 70)],
}


def _colour(rng, name: str) -> np.ndarray:
    choices = _PALETTE.get(name)
    base = np.array(choices[rng.integers(len(choices))] if choices else rng.uniform(40, 230, 3), float)
    return np.clip(base + rng.normal(0, 8, 3), 0, 255)
