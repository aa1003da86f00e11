"""A check of a plan against its own scan, for scans without ground truth.

Four questions, answered from the scene evidence alone (:mod:`frinet_cli.core.evidence`):

* **floor covered**: of the scanned floor (the free-space pixels), the share inside a room. A plan that
  leaves a part of what was scanned outside every room has missed a room or cut one short.
* **rooms scanned**: of the rooms' area, the share where floor was scanned. Furniture hides some floor,
  so a right plan stays a little under 1; a room drawn where nothing was scanned pulls it down.
* **outline on walls**: the share of the rooms' outline within ``wall_tolerance_m`` of a scanned wall
  face that runs along it (the rest follows the network's line or the floor's edge).
* **edge error**: for the outline that follows a wall (a parallel face within ``edge_reach_m``), the
  median and 95th percentile of its distance to that face.

Each room is ``scanned`` when at least ``room_scanned_min`` of its area has scanned floor. Pixels count
by their centres; the rooms are widened by ``wall_tolerance_m`` (at least a pixel) for the first share, so
that the pixel staircase along a wall that the rooms end on is not counted as floor left out.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import shapely

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan
from frinet_cli.errors import ConfigError


@dataclass(frozen=True)
class CheckConfig:
    wall_tolerance_m: float = 0.05  # an outline point this close to a scanned face lies on it
    edge_reach_m: float = 0.3  # the edge error is measured where a parallel face is at most this far
    parallel_deg: float = 10.0  # a face runs along an edge when their directions differ by at most this
    sample_step_m: float = 0.02  # the outlines are measured at points this far apart
    room_scanned_min: float = 0.05  # a room with less scanned floor than this share of it is "not scanned"
    uncovered_warning: float = 0.03  # warn when more than this share of the scanned floor is in no room
    unscanned_warning: float = 0.2  # warn when more than this share of the rooms' area has no scanned floor

    def validate(self) -> CheckConfig:
        for name, value in asdict(self).items():
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be positive, got {value}")
        return self


@dataclass
class PlanCheck:
    floor_covered: float | None  # share of the scanned floor inside the rooms; None: no floor was scanned
    rooms_scanned: float | None  # share of the rooms' area with scanned floor; None: no rooms
    outline_on_walls: float | None  # share of the outline on scanned wall faces; None: no rooms
    edge_error_median_m: float | None  # of the outline that follows a wall; None: none does
    edge_error_p95_m: float | None
    room_scanned: list[bool] = field(default_factory=list)  # per room, in the plan's order
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {key: (round(value, 4) if isinstance(value, float) else value) for key, value in asdict(self).items()}

    def summary(self) -> str:
        """One line for ``predict -v``."""
        return describe_check({**self.to_dict(), "rooms_not_scanned": self.room_scanned.count(False)})


def describe_check(values: dict) -> str:
    """One line from a check's numbers (:meth:`PlanCheck.to_dict`, or a plan's ``provenance["check"]``)."""

    def share(key):
        return "n/a" if values.get(key) is None else f"{100 * values[key]:.1f} %"

    def cm(key):
        return "n/a" if values.get(key) is None else f"{100 * values[key]:.1f} cm"

    line = (
        f"scanned floor covered {share('floor_covered')}, rooms scanned {share('rooms_scanned')}, "
        f"outline on walls {share('outline_on_walls')}, edge error {cm('edge_error_median_m')} median / "
        f"{cm('edge_error_p95_m')} p95"
    )
    unscanned = values.get("rooms_not_scanned") or 0
    return line + (f", {unscanned} room(s) not scanned" if unscanned else "")


def check_plan(
    floorplan: Floorplan, evidence: SceneEvidence | None, config: CheckConfig = CheckConfig()
) -> PlanCheck | None:
    """The plan measured against ``evidence``; None when the plan has no transform to the evidence's pixels
    or there is no evidence."""
    config = config.validate()
    if evidence is None or floorplan.transform is None:
        return None
    transform = floorplan.transform
    free = np.asarray(evidence.free, dtype=bool)
    rows, cols = np.nonzero(np.ones_like(free))
    centres = transform.pixel_to_world(np.stack([cols, rows], axis=1).astype(np.float64))
    pixel_area = float(np.prod(_pixel_sides(transform)))
    polygons = [room.polygon for room in floorplan.rooms]
    scanned_flat = free.ravel()

    inside_each = [shapely.contains_xy(p, centres[:, 0], centres[:, 1]) for p in polygons]
    room_scanned = []
    for polygon, inside in zip(polygons, inside_each):
        # a room smaller than a pixel or two holds no pixel centre: measure it by the pixel under its centre
        cells = inside if inside.any() else _pixel_under(polygon, transform, free.shape)
        share = float(scanned_flat[cells].mean()) if cells.any() else 0.0
        room_scanned.append(share >= config.room_scanned_min)
    in_rooms = np.logical_or.reduce(inside_each) if inside_each else np.zeros(len(centres), bool)
    # the masks hold whole pixels: a scanned pixel whose centre lies a pixel beyond a room's wall is that room's
    reach = max(config.wall_tolerance_m, transform.metres_per_pixel)
    widened = shapely.union_all([p.buffer(reach, join_style="mitre") for p in polygons])
    near_rooms = shapely.contains_xy(widened, centres[:, 0], centres[:, 1]) if polygons else in_rooms
    floor_covered = float(near_rooms[scanned_flat].mean()) if scanned_flat.any() else None
    rooms_scanned = float(scanned_flat[in_rooms].mean()) if in_rooms.any() else None

    on_walls, errors = _outline_against_faces(polygons, evidence.faces, config)
    check = PlanCheck(
        floor_covered=floor_covered,
        rooms_scanned=rooms_scanned,
        outline_on_walls=on_walls,
        edge_error_median_m=float(np.median(errors)) if len(errors) else None,
        edge_error_p95_m=float(np.percentile(errors, 95)) if len(errors) else None,
        room_scanned=room_scanned,
    )
    check.warnings = _warnings(check, floorplan, free.sum() * pixel_area, config)
    return check


def record_check(
    floorplan: Floorplan, evidence: SceneEvidence | None, config: CheckConfig = CheckConfig()
) -> PlanCheck | None:
    """:func:`check_plan`, written into the plan: each room's ``scanned`` and ``provenance["check"]``."""
    check = check_plan(floorplan, evidence, config)
    if check is None:
        return None
    for room, scanned in zip(floorplan.rooms, check.room_scanned):
        room.scanned = scanned
    numbers = {k: v for k, v in check.to_dict().items() if k not in ("room_scanned", "warnings")}
    floorplan.provenance["check"] = {**numbers, "rooms_not_scanned": check.room_scanned.count(False)}
    return check


def _warnings(check: PlanCheck, floorplan: Floorplan, scanned_m2: float, config: CheckConfig) -> list[str]:
    """At most one line: what the plan leaves out of the scan, and what it draws outside it."""
    parts = []
    if check.floor_covered is not None and 1 - check.floor_covered > config.uncovered_warning:
        left = (1 - check.floor_covered) * scanned_m2
        parts.append(f"{100 * (1 - check.floor_covered):.0f} % of the scanned floor ({left:.1f} m²) is in no room")
    unscanned = [room for room, scanned in zip(floorplan.rooms, check.room_scanned) if not scanned]
    if unscanned:
        names = ", ".join(room.label for room in unscanned[:3]) + (", ..." if len(unscanned) > 3 else "")
        area = sum(room.area_m2 for room in unscanned)
        parts.append(f"{len(unscanned)} room(s) drawn where no floor was scanned ({names}; {area:.1f} m²)")
    elif check.rooms_scanned is not None and 1 - check.rooms_scanned > config.unscanned_warning:
        parts.append(f"{100 * (1 - check.rooms_scanned):.0f} % of the rooms' area has no scanned floor")
    return ["check: " + "; ".join(parts)] if parts else []


def _outline_against_faces(polygons, faces: list[WallFace], config: CheckConfig) -> tuple[float | None, np.ndarray]:
    """(share of the outline on scanned faces, distances of the outline that follows a face to it)."""
    points, directions = [], []
    for polygon in polygons:
        ring = np.asarray(polygon.exterior.coords, dtype=np.float64)
        for a, b in zip(ring[:-1], ring[1:]):
            length = float(np.hypot(*(b - a)))
            if length < 1e-9:
                continue
            n = max(1, int(math.ceil(length / config.sample_step_m)))
            t = (np.arange(n) + 0.5) / n  # midpoints of n equal pieces: each point stands for length / n
            points.append(a + t[:, None] * (b - a))
            directions.append(np.repeat(((b - a) / length)[None], n, axis=0))
    if not points:
        return None, np.zeros(0)
    points, directions = np.concatenate(points), np.concatenate(directions)
    if not faces:
        return 0.0, np.zeros(0)
    starts = np.array([f.start for f in faces], dtype=np.float64)
    ends = np.array([f.end for f in faces], dtype=np.float64)
    along = ends - starts
    lengths = np.maximum(np.hypot(along[:, 0], along[:, 1]), 1e-12)
    units = along / lengths[:, None]
    nearest = np.full(len(points), np.inf)
    for first in range(0, len(points), 4096):  # (points x faces) in blocks, to bound the memory
        p = points[first : first + 4096]
        d = directions[first : first + 4096]
        t = np.clip(np.einsum("pfk,fk->pf", p[:, None, :] - starts[None], units), 0.0, lengths[None])
        foot = starts[None] + t[..., None] * units[None]
        distance = np.hypot(*(p[:, None, :] - foot).transpose(2, 0, 1))
        parallel = np.abs(d @ units.T) >= math.cos(math.radians(config.parallel_deg))
        nearest[first : first + 4096] = np.where(parallel, distance, np.inf).min(axis=1)
    on_walls = float(np.mean(nearest <= config.wall_tolerance_m))
    return on_walls, nearest[nearest <= config.edge_reach_m]


def _pixel_sides(transform) -> tuple[float, float]:
    return 1.0 / transform.scale_x, 1.0 / transform.scale_y


def _pixel_under(polygon, transform, shape: tuple[int, int]) -> np.ndarray:
    """A mask (flattened) of the one pixel under ``polygon``'s representative point."""
    point = np.asarray(polygon.representative_point().coords, dtype=np.float64)
    col, row = np.round(transform.world_to_pixel(point)[0]).astype(int)
    mask = np.zeros(shape, dtype=bool)
    if 0 <= row < shape[0] and 0 <= col < shape[1]:
        mask[row, col] = True
    return mask.ravel()
