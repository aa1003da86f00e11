"""Layout -> a 3-D point cloud like a real RGB-D or LiDAR scan of the flat (vectorised numpy).

The scan has both faces of every interior wall, the inner face of the exterior walls, floors,
ceilings at 2.4-3.2 m, door and window openings with their reveals, furniture, a few scanner stations
per room whose point density falls off with distance and incidence, occlusion behind furniture and
around corners, random holes, sometimes a partly missing wall, 1-2 cm noise, outliers and points seen
through windows. The result is optionally rotated about z, moved far from the origin and written in
millimetres (Structured3D's own clouds are in mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from shapely import Point
from shapely.prepared import prep

from frinet_cli.errors import ConfigError
from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.exterior import build_exterior, exterior_colours, exterior_points
from frinet_cli.synth.furniture import CLUTTER_LEVELS, CLUTTER_WEIGHTS, Box, furnish, furnish_open_plan
from frinet_cli.synth.layout import Layout
from frinet_cli.synth.openings import polygon_edges
from frinet_cli.synth.phone import PhoneEffects, phone_path
from frinet_cli.synth.realism import Capture
from frinet_cli.synth.scan_config import UNITS, ScanConfig
from frinet_cli.synth.scene import MissingWalls, Style, scene_flats, scene_rectangles
from frinet_cli.synth.stations import place_stations
from frinet_cli.synth.styles import Styles
from frinet_cli.synth.visibility import pocket_edges, scanner_weights


@dataclass
class Scan:
    points: np.ndarray  # (N, 3) float64, metres, scan frame
    colors: np.ndarray  # (N, 3) uint8
    kind: np.ndarray  # (N,) uint8, surfaces.KIND_NAMES index
    yaw: float  # rotation about z from the layout frame to the scan frame, radians
    translation: np.ndarray  # (3,) metres, applied after the rotation
    units: str
    clutter: str
    scanners: np.ndarray  # (S, 3) scan frame
    tags: dict[str, bool] = field(default_factory=dict)  # generator 2: the switches that changed the scan
    capture: dict | None = None  # generator 2: what they did (rooms, offsets, exterior pieces and points)

    def file_points(self) -> np.ndarray:
        """Points as the PLY stores them: float32 in the scan's units."""
        return (self.points * UNITS[self.units]).astype(np.float32)

    def to_scan_frame(self, xy: np.ndarray) -> np.ndarray:
        """Layout-frame (x, y) metres -> scan-frame (x, y) metres."""
        return turned_and_moved(xy, self.yaw, self.translation)


def synthesize_scan(
    layout: Layout,
    config: ScanConfig = ScanConfig(),
    rng: np.random.Generator | None = None,
    capture: Capture | None = None,
    styles: Styles | None = None,
) -> Scan:
    """A scan of ``layout``; all randomness comes from ``rng``. ``capture`` (generator 2) adds the
    drawn switches' effects, ``styles`` (generator 3) a phone capture and an open plan's furniture;
    without them the scan is generator 1's, draw for draw."""
    if config.units not in UNITS:
        raise ConfigError(f"scan units must be one of {sorted(UNITS)}, got {config.units!r}")
    rng = rng if rng is not None else np.random.default_rng()
    clutter = _clutter(rng, config.clutter)
    boxes = furnish(rng, layout, clutter)
    open_plan = furnish_open_plan(rng, layout, boxes) if layout.open_plan is not None else None
    phone_spec = styles.config.phone_lidar if styles is not None and styles.phone else None
    scanners, scanner_room = _stations(rng, layout, boxes, config, capture, phone_spec)
    style = Style(rng, layout)
    base = config.missing_wall_probability
    missing = MissingWalls(base) if capture is None else capture.missing_walls(base)
    rects = scene_rectangles(rng, layout, boxes, style, missing)
    floor_density = rng.uniform(*config.floor_density)
    ceiling_density = 0.0 if rng.random() < config.ceiling_missing_probability else rng.uniform(*config.ceiling_density)
    flats = scene_flats(layout, style, floor_density, ceiling_density)
    table = sf.SurfaceTable.build(rects, flats)

    n_outliers = int(config.points * rng.uniform(*config.outlier_fraction))
    spill = layout.windows and rng.random() < config.window_spill_probability
    n_spill = int(config.points * rng.uniform(*config.window_spill_fraction)) if spill else 0
    n_surface = max(config.points - n_outliers - n_spill, 0)
    registration = rng.normal(0.0, config.registration_noise, (len(scanners), 3)) * [1, 1, 0.3]
    sampler = _Sampler(layout, rects, flats, table, scanners, scanner_room, boxes)
    saturation = rng.uniform(*config.saturation_distance)
    phone = None if phone_spec is None else PhoneEffects(rng, phone_spec, scanners, table)
    sampler.max_range = None if phone is None else phone.max_range  # before the exterior is cast
    effects = (
        None if capture is None else _CaptureEffects(rng, capture, layout, table, sampler, boxes, saturation, n_surface)
    )
    if effects is not None:
        n_surface = max(n_surface - len(effects.exterior), 0)
    if phone is not None:
        sampler.keep_factor = _combined(sampler.keep_factor, phone.keep_factor)
    kept, station = sampler.visible(rng, n_surface, saturation, config.holes)
    if phone is not None:
        kept = phone.mesh(kept, station)

    sigma = rng.uniform(*config.noise)
    xyz = kept.xyz + rng.normal(0.0, sigma, kept.xyz.shape) + registration[station]
    colour = _shade(rng, table, kept.surface)
    kind = table.kind[kept.surface]
    extra_xyz, extra_colour = _outliers(rng, layout, n_outliers, n_spill)
    if effects is not None:
        xyz = effects.drift(xyz, table.room[kept.surface])
        extra_xyz = np.vstack([effects.exterior + rng.normal(0.0, sigma, effects.exterior.shape), extra_xyz])
        extra_colour = np.vstack([effects.exterior_colour, extra_colour])
    if phone is not None:
        xyz = phone.drift(xyz, station)
    xyz = np.vstack([xyz, extra_xyz])
    colour = np.vstack([colour, extra_colour])
    kind = np.concatenate([kind, np.full(len(extra_xyz), sf.OUTLIER)])
    if effects is not None:
        kind[len(kept) : len(kept) + len(effects.exterior)] = sf.EXTERIOR
    order = rng.permutation(len(xyz))
    xyz, colour, kind = xyz[order], colour[order], kind[order]

    yaw, translation = _pose(rng, config)
    return Scan(
        points=_rigid(xyz, yaw, translation),
        colors=np.clip(np.round(colour), 0, 255).astype(np.uint8),
        kind=kind.astype(np.uint8),
        yaw=yaw,
        translation=translation,
        units=config.units,
        clutter=clutter,
        scanners=_rigid(scanners, yaw, translation),
        tags=({} if effects is None else effects.tags()) | _style_tags(styles, phone, layout),
        capture=_capture_record(effects, styles, phone, layout, open_plan),
    )


def _clutter(rng, clutter: str) -> str:
    if clutter == "random":
        names = list(CLUTTER_WEIGHTS)
        return names[rng.choice(len(names), p=np.array([CLUTTER_WEIGHTS[n] for n in names]))]
    if clutter not in CLUTTER_LEVELS:
        raise ConfigError(f"clutter must be 'random' or one of {sorted(CLUTTER_LEVELS)}, got {clutter!r}")
    return clutter


def _stations(rng, layout: Layout, boxes: list[Box], config: ScanConfig, capture: Capture | None, phone_spec):
    """Where the scan was taken from: a phone's walk (generator 3), or the stations of a laser or a walked
    scanner, one of them alone for generator 2's single viewpoint."""
    if phone_spec is not None:
        return phone_path(rng, layout, boxes, phone_spec)
    scanners, scanner_room = place_stations(rng, layout, boxes, config.scanner_height, config.mobile_probability)
    if capture is not None and capture.on("single_viewpoint"):
        one = int(rng.integers(len(scanners)))  # a single room: any of its stations
        scanners, scanner_room = scanners[[one]], scanner_room[[one]]
    return scanners, scanner_room


def _combined(first, second):
    """Two keep factors multiplied (either may be None)."""
    if first is None:
        return second
    return lambda samples: first(samples) * second(samples)


def _style_tags(styles: Styles | None, phone: PhoneEffects | None, layout: Layout) -> dict[str, bool]:
    if styles is None:
        return {}
    return {"phone_lidar": phone is not None, "open_plan": layout.open_plan is not None}


def _capture_record(effects, styles: Styles | None, phone: PhoneEffects | None, layout: Layout, open_plan):
    """Generator 2's record, and generator 3's: the phone's walk and drift, the open plan's merge and
    furniture (None where the switch is off)."""
    if effects is None:
        return None
    record = effects.record()
    if styles is not None:
        record["phone_lidar"] = None if phone is None else phone.record()
        record["open_plan"] = None if layout.open_plan is None else layout.open_plan.record() | open_plan
    return record


class _Sampler:
    """Candidate points on every surface, kept as the stations would see them."""

    def __init__(self, layout, rects, flats, table, scanners, scanner_room, boxes):
        self.layout, self.rects, self.flats, self.table = layout, rects, flats, table
        self.scanners, self.scanner_room, self.boxes = scanners, scanner_room, boxes
        self.weighted_area = float(np.sum(rects.area * rects.density)) + sum(f.polygon.area * f.density for f in flats)
        self.keep_factor = None  # generator 2: Samples -> a factor on each candidate's keep probability
        self.max_range: float | None = None

    def first_pass_density(self, n: int) -> float:
        """Candidates per (density-weighted) square metre of the first pass for ``n`` points."""
        return 2.1 * n / max(self.weighted_area, 1e-9)

    def visible(self, rng, n: int, saturation: float, hole_count: tuple[int, int]):
        """``n`` seen points and the station that saw each best.

        A candidate is kept with probability ``min(1, saturation**2 * cos / d**2)``: closer than the
        saturation distance the density stops growing. Candidates are drawn in passes, the first
        sized by the usual keep rate (about one half), until ``n`` survive.
        """
        parts: list[sf.Samples] = []
        stations: list[np.ndarray] = []
        holes = None
        n_kept, n_tried = 0, 0
        candidates = 2.1 * n
        for _ in range(4):
            samples = sf.sample_surfaces(self.rects, self.flats, candidates / max(self.weighted_area, 1e-9), rng)
            weight, best = _visibility(
                samples, self.table, self.scanners, self.scanner_room, self.boxes, self.layout, self.max_range
            )
            chance = np.minimum(1.0, weight * saturation**2)
            if self.keep_factor is not None:
                chance = chance * self.keep_factor(samples)
            keep = rng.random(len(samples)) < chance
            if holes is None:
                holes = _holes(rng, samples.xyz[keep], hole_count)
            keep &= ~_in_holes(samples.xyz, holes)
            parts.append(samples.take(keep))
            stations.append(best[keep])
            n_kept += int(keep.sum())
            n_tried += len(samples)
            if n_kept >= n or n_kept == 0:
                break
            candidates = (n - n_kept) / max(n_kept / n_tried, 1e-3) * 1.15
        kept, station = sf.Samples.concat(parts), np.concatenate(stations)
        if len(kept) > n:
            pick = rng.permutation(len(kept))[:n]
            kept, station = kept.take(pick), station[pick]
        return kept, station


class _CaptureEffects:
    """Generator 2's changes to one scan (see :mod:`frinet_cli.synth.realism`), drawn from the scan's
    own generator once its surfaces and stations are known: thinning of barely visited rooms and of a
    phone's floor (a factor on the sampler's keep chance, so the scan keeps its point count), a phone's
    range, the exterior's points, and the rigid drift of some rooms' points."""

    def __init__(self, rng, capture: Capture, layout: Layout, table, sampler: _Sampler, boxes, saturation, n_surface):
        self.capture = capture
        config = capture.config
        several = len(layout.rooms) >= 2
        largest = max(layout.rooms, key=lambda r: r.polygon.area).id
        factors = np.ones(len(table.kind))  # per surface
        self.barely_visited: dict[int, str] = {}
        if capture.on("barely_visited") and several:
            spec = config.barely_visited
            others = [r.id for r in layout.rooms if r.id != largest]
            count = min(len(others), int(rng.integers(spec.rooms[0], spec.rooms[1] + 1)))
            walls = np.isin(table.kind, (sf.WALL, sf.REVEAL, sf.GLASS))
            for room in rng.choice(others, size=count, replace=False):
                on_room = table.room == room
                if rng.random() < spec.walls_only_fraction:
                    factors[on_room & walls] = rng.uniform(*spec.walls_only_keep)
                    factors[on_room & ~walls] = rng.uniform(0.0, 0.03)
                    self.barely_visited[int(room)] = "walls_only"
                else:
                    factors[on_room] = rng.uniform(*spec.sparse_keep)
                    self.barely_visited[int(room)] = "sparse"
        self.aimed_high = capture.on("aimed_high")
        high = config.aimed_high
        floor_keep = float(rng.uniform(*high.floor_keep)) if self.aimed_high else 1.0
        self._max_range = float(rng.uniform(*high.max_range)) if self.aimed_high else None
        if self._max_range is not None:  # otherwise the sampler keeps its range (a phone's, or none)
            sampler.max_range = self._max_range
        kinds, ceiling = table.kind, layout.ceiling

        def keep_factor(samples: sf.Samples) -> np.ndarray:
            factor = factors[samples.surface]
            if self.aimed_high:  # the sensor looks up: the floor is grazed, low things are seen less
                kind = kinds[samples.surface]
                rising = high.low_keep + (1 - high.low_keep) * np.clip(samples.xyz[:, 2] / ceiling, 0, 1)
                factor = factor * np.where(kind == sf.FLOOR, floor_keep, np.where(kind == sf.CEILING, 1.0, rising))
            return factor

        if self.barely_visited or self.aimed_high:
            sampler.keep_factor = keep_factor

        self.drifts: list[tuple[int, np.ndarray, float, np.ndarray]] = []  # room, offset, angle, centre
        if capture.on("registration_drift") and several:
            spec = config.registration_drift
            count = min(len(layout.rooms) - 1, int(rng.integers(spec.rooms[0], spec.rooms[1] + 1)))
            for room in rng.choice(len(layout.rooms), size=count, replace=False):
                heading = rng.uniform(-math.pi, math.pi)
                offset = rng.uniform(*spec.offset) * np.array([math.cos(heading), math.sin(heading)])
                angle = math.radians(rng.uniform(*spec.rotation_deg)) * (1 if rng.random() < 0.5 else -1)
                centre = np.asarray(layout.rooms[room].polygon.centroid.coords[0])
                self.drifts.append((int(room), offset, angle, centre))

        self.exterior, self.exterior_colour, self.pieces = np.zeros((0, 3)), np.zeros((0, 3)), []
        self.walked_out = False  # a station outside: the entrance patch was scanned from within, like a room
        if capture.on("exterior_clutter"):
            spec = capture.exterior_config()
            scene = build_exterior(rng, layout, spec, float(np.mean(sampler.scanners[:, 2])))
            xyz = exterior_points(rng, scene, layout, sampler.scanners, sampler.scanner_room, boxes,
                                  sampler.first_pass_density(n_surface), saturation, sampler.max_range)  # fmt: skip
            limit = int(spec.max_fraction * n_surface)
            if len(xyz) > limit:
                xyz = xyz[rng.permutation(len(xyz))[:limit]]
            self.exterior, self.exterior_colour, self.pieces = xyz, exterior_colours(rng, scene, xyz), scene.pieces
            self.walked_out = len(scene.stations) > 0

    def drift(self, xyz: np.ndarray, room_of_point: np.ndarray) -> np.ndarray:
        """Each drifted room's points turned about its centre and shifted, as a bad registration would."""
        xyz = xyz.copy()
        for room, offset, angle, centre in self.drifts:
            on = room_of_point == room
            c, s = math.cos(angle), math.sin(angle)
            rel = xyz[on, :2] - centre
            xyz[on, 0] = centre[0] + c * rel[:, 0] - s * rel[:, 1] + offset[0]
            xyz[on, 1] = centre[1] + s * rel[:, 0] + c * rel[:, 1] + offset[1]
        return xyz

    def tags(self) -> dict[str, bool]:
        """The switches that changed this scene (one drawn but without effect, e.g. drift in a
        one-room flat, is false)."""
        on = self.capture.on
        return {
            "exterior_clutter": len(self.exterior) > 0,
            "barely_visited": bool(self.barely_visited),
            "aimed_high": self.aimed_high,
            "single_viewpoint": on("single_viewpoint"),
            "large_room": on("large_room"),
            "narrow_room": on("narrow_room"),
            "wide_sizes": on("wide_sizes"),
            "registration_drift": bool(self.drifts),
            "missing_walls": on("missing_walls"),
        }

    def record(self) -> dict:
        return {
            "barely_visited": {str(room): mode for room, mode in self.barely_visited.items()},
            "registration_drift": [
                {
                    "room": room,
                    "offset_m": [round(float(v), 4) for v in offset],
                    "rotation_deg": round(math.degrees(angle), 3),
                }
                for room, offset, angle, _ in self.drifts
            ],
            "exterior": {"pieces": self.pieces, "points": int(len(self.exterior)), "walked_out": self.walked_out},
            "max_range_m": self._max_range,
        }


def _visibility(
    samples: sf.Samples,
    table: sf.SurfaceTable,
    scanners,
    scanner_room,
    boxes: list[Box],
    layout: Layout,
    max_range=None,
):
    """Sampling weight of every candidate, and the index of the station that sees it best."""
    weight = np.zeros(len(samples))
    best = np.zeros(len(samples), int)
    room_of = table.room[samples.surface]
    order = np.argsort(room_of, kind="stable")
    rooms_sorted = room_of[order]
    bounds = np.searchsorted(rooms_sorted, np.arange(len(layout.rooms) + 1))
    by_room: dict[int, list[Box]] = {}
    for box in boxes:
        by_room.setdefault(box.room, []).append(box)
    for room in layout.rooms:
        idx = order[bounds[room.id] : bounds[room.id + 1]]
        stations = np.nonzero(scanner_room == room.id)[0]
        if len(idx) == 0 or len(stations) == 0:
            continue
        polygon = room.polygon
        convex = polygon.convex_hull.area - polygon.area < 1e-3 * polygon.area
        edges = None if convex else pocket_edges(polygon_edges(polygon), polygon_edges(polygon.convex_hull))
        xyz, normal = samples.xyz[idx], table.normal[samples.surface[idx]]
        room_boxes = by_room.get(room.id, [])
        per_station = [scanner_weights(xyz, normal, scanners[[s]], room_boxes, edges, max_range) for s in stations]
        if len(stations) == 1:
            weight[idx], best[idx] = per_station[0], stations[0]
        else:
            stacked = np.stack(per_station)
            weight[idx] = stacked.max(axis=0)
            best[idx] = stations[stacked.argmax(axis=0)]
    return weight, best


def _holes(rng, xyz: np.ndarray, count: tuple[int, int]) -> np.ndarray:
    """Spheres (x, y, z, r) of missing points, centred on surface points."""
    n = int(rng.integers(count[0], count[1] + 1)) if len(xyz) else 0
    if n == 0:
        return np.zeros((0, 4))
    centres = xyz[rng.integers(len(xyz), size=n)]
    return np.column_stack([centres, rng.uniform(0.15, 0.6, n)])


def _in_holes(xyz: np.ndarray, holes: np.ndarray) -> np.ndarray:
    inside = np.zeros(len(xyz), bool)
    for x, y, z, r in holes:
        inside |= (xyz[:, 0] - x) ** 2 + (xyz[:, 1] - y) ** 2 + (xyz[:, 2] - z) ** 2 < r * r
    return inside


def _shade(rng, table: sf.SurfaceTable, surface: np.ndarray) -> np.ndarray:
    """Surface colour lit by a soft light from above, plus sensor colour noise."""
    light = np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])
    lit = 0.78 + 0.22 * np.abs(table.normal @ light)  # per surface, so cheap
    colour = (table.colour * lit[:, None])[surface]
    return colour + rng.normal(0, 4.0, colour.shape)


def _outliers(rng, layout: Layout, n_outliers: int, n_spill: int):
    """Stray returns in and around the flat, and things outside seen through the windows."""
    x0, y0, x1, y1 = layout.footprint.bounds
    ceiling = layout.ceiling
    stray = np.column_stack(
        [
            rng.uniform(x0 - 0.5, x1 + 0.5, n_outliers),
            rng.uniform(y0 - 0.5, y1 + 0.5, n_outliers),
            rng.uniform(-0.2, ceiling + 0.2, n_outliers),
        ]
    )
    spill = np.zeros((0, 3))
    if n_spill and layout.windows:
        chosen = rng.choice(len(layout.windows), size=min(len(layout.windows), int(rng.integers(1, 4))), replace=False)
        per = np.array_split(np.arange(n_spill), len(chosen))
        pieces = []
        inside = prep(layout.footprint)
        for w_index, ids in zip(chosen, per):
            w = layout.windows[w_index]
            u = (w.end - w.start) / max(w.width, 1e-9)
            n = np.array([-u[1], u[0]])
            mid = (w.start + w.end) / 2
            if inside.contains(Point(mid + n * (w.thickness / 2 + 0.2))):
                n = -n  # point outward
            k = len(ids)
            depth = rng.uniform(0.5, 4.0, k)
            lateral = rng.uniform(-0.5, 0.5, k) * (w.width + depth)
            xy = mid + np.outer(depth, n) + np.outer(lateral, u)
            pieces.append(np.column_stack([xy, rng.uniform(0.0, 2.6, k)]))
        spill = np.vstack(pieces)
    xyz = np.vstack([stray, spill])
    colour = rng.uniform(30, 230, (len(xyz), 3))
    return xyz, colour


def _pose(rng, config: ScanConfig) -> tuple[float, np.ndarray]:
    if rng.random() < config.rotate_probability:
        yaw = rng.uniform(-math.pi, math.pi)
    else:
        yaw = math.pi / 2 * int(rng.integers(4))
    if rng.random() < config.translate_probability:
        xy = rng.uniform(-config.translation, config.translation, 2)
    else:
        xy = rng.uniform(-3.0, 3.0, 2)
    z = rng.uniform(-1.8, 0.5)  # many scanners put the origin at the first station
    return float(yaw), np.array([xy[0], xy[1], z])


def _rigid(xyz: np.ndarray, yaw: float, translation: np.ndarray) -> np.ndarray:
    """Rotate about z by ``yaw``, then translate."""
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.empty_like(xyz)
    out[:, 0] = c * xyz[:, 0] - s * xyz[:, 1] + translation[0]
    out[:, 1] = s * xyz[:, 0] + c * xyz[:, 1] + translation[1]
    out[:, 2] = xyz[:, 2] + translation[2]
    return out


def turned_and_moved(xy: np.ndarray, yaw: float, translation: np.ndarray) -> np.ndarray:
    """(x, y) turned by ``yaw`` about the origin, then moved by ``translation[:2]``: a layout's frame to
    its scan's (a flat's, or a whole building's)."""
    c, s = math.cos(yaw), math.sin(yaw)
    xy = np.asarray(xy, dtype=np.float64)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([c * x - s * y + translation[0], s * x + c * y + translation[1]], axis=-1)
