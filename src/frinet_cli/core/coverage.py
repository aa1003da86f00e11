"""A check of a plan against its own scan, for scans without ground truth.

Four questions, answered from the scene evidence alone (:mod:`frinet_cli.core.evidence`):

* **floor covered**: of the scanned floor (the free-space pixels inside the footprint), the share inside a
  room. A plan that leaves a part of what was scanned outside every room has missed a room or cut one
  short.
* **rooms scanned**: of the rooms' area, the share that was scanned: floor seen, or anything seen above
  it inside the building (``evidence.seen`` within the footprint), since a tripod scanner does not see
  the floor beneath itself and furniture hides some, while the ceiling above both is seen; gaps up to
  ``2 * scanned_closing_m`` between the lines of a far scan count as scanned. A room drawn where nothing
  was scanned (a closed toilet, a shaft) pulls it down.
* **outline on walls**: the share of the rooms' outline within ``wall_tolerance_m`` of a scanned wall
  face that runs along it and looks into the room (the rest follows the network's line or the floor's
  edge).
* **edge error**: for the outline that follows a wall (such a face within ``edge_reach_m``), the median
  and 95th percentile of its distance to that face.

Each room is ``scanned`` when at least ``room_scanned_min`` of its inside (``room_inset_m`` in from its
outline, where its own walls were scanned) was scanned in that sense. Pixels count by their centres; the
rooms are widened by ``wall_tolerance_m`` (at least a pixel) for the first share, so that the pixel
staircase along a wall that the rooms end on is not counted as floor left out.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import shapely
from scipy import ndimage

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan
from frinet_cli.errors import ConfigError


@dataclass(frozen=True)
class CheckConfig:
    wall_tolerance_m: float = 0.05  # an outline point this close to a scanned face lies on it
    edge_reach_m: float = 0.3  # the edge error is measured where a parallel face is at most this far
    parallel_deg: float = 10.0  # a face runs along an edge, looking in, when its normal is this close to inward
    sample_step_m: float = 0.02  # the outlines are measured at points this far apart
    room_scanned_min: float = 0.05  # a room with less scanned floor than this share of it is "not scanned"
    room_inset_m: float = 0.1  # ... measured this far (and at least two pixels) inside its outline
    scanned_closing_m: float = 0.3  # gaps this wide between a far scan's lines and rings count as scanned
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
    # floor seen through a doorway or a window, with no ceiling seen above it, lies outside the footprint:
    # the building as the scan shows it ends before it
    free = (np.asarray(evidence.free, dtype=bool) & np.asarray(evidence.footprint, dtype=bool)).ravel()
    above = evidence.free if evidence.seen is None else evidence.free | (evidence.seen & evidence.footprint)
    above = _closed(above, round(config.scanned_closing_m / transform.metres_per_pixel)).ravel()
    rows, cols = np.indices(evidence.free.shape).reshape(2, -1)
    centres = transform.pixel_to_world(np.stack([cols, rows], axis=1).astype(np.float64))
    pixel_area = float(np.prod(_pixel_sides(transform)))
    polygons = [room.polygon for room in floorplan.rooms]

    # a room's walls are scanned along its outline: whether its floor was is asked of its inside alone
    inset = max(config.room_inset_m, 2 * transform.metres_per_pixel)
    room_scanned = []
    for polygon in polygons:
        inside = shapely.contains_xy(polygon.buffer(-inset), centres[:, 0], centres[:, 1])
        if not inside.any():  # narrower than the inset: the pixel under its middle
            inside = _pixel_under(polygon, transform, evidence.free.shape)
        room_scanned.append(bool(inside.any()) and float(above[inside].mean()) >= config.room_scanned_min)
    in_rooms = shapely.contains_xy(shapely.union_all(polygons), centres[:, 0], centres[:, 1]) if polygons else None
    # the masks hold whole pixels: a scanned pixel whose centre lies a pixel beyond a room's wall is that room's
    reach = max(config.wall_tolerance_m, transform.metres_per_pixel)
    widened = shapely.union_all([p.buffer(reach, join_style="mitre") for p in polygons])
    near_rooms = shapely.contains_xy(widened, centres[:, 0], centres[:, 1]) if polygons else np.zeros_like(free)
    floor_covered = float(near_rooms[free].mean()) if free.any() else None
    rooms_scanned = float(above[in_rooms].mean()) if in_rooms is not None and in_rooms.any() else None

    on_walls, errors = _outline_against_faces(polygons, evidence.faces, config)
    check = PlanCheck(
        floor_covered=floor_covered,
        rooms_scanned=rooms_scanned,
        outline_on_walls=on_walls,
        edge_error_median_m=float(np.median(errors)) if len(errors) else None,
        edge_error_p95_m=float(np.percentile(errors, 95)) if len(errors) else None,
        room_scanned=room_scanned,
    )
    check.warnings = _warnings(check, floorplan, int(free.sum()) * pixel_area, config)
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
    normals = np.array([f.normal for f in faces], dtype=np.float64)
    along = ends - starts
    lengths = np.maximum(np.hypot(along[:, 0], along[:, 1]), 1e-12)
    units = along / lengths[:, None]
    inward = np.stack([-directions[:, 1], directions[:, 0]], axis=1)  # the rooms run counter-clockwise
    nearest = np.full(len(points), np.inf)
    for first in range(0, len(points), 4096):  # (points x faces) in blocks, to bound the memory
        p = points[first : first + 4096]
        t = np.clip(np.einsum("pfk,fk->pf", p[:, None, :] - starts[None], units), 0.0, lengths[None])
        foot = starts[None] + t[..., None] * units[None]
        distance = np.hypot(*(p[:, None, :] - foot).transpose(2, 0, 1))
        # an edge's wall is a face that runs along it and looks into the room: not the far face of the wall
        # (seen from the next room or outside), nor one across the edge
        facing = inward[first : first + 4096] @ normals.T >= math.cos(math.radians(config.parallel_deg))
        nearest[first : first + 4096] = np.where(facing, distance, np.inf).min(axis=1)
    on_walls = float(np.mean(nearest <= config.wall_tolerance_m))
    return on_walls, nearest[nearest <= config.edge_reach_m]


def _closed(mask: np.ndarray, radius: int) -> np.ndarray:
    """``mask`` with gaps up to ``2 * radius`` pixels wide closed: a dilation then an erosion by a disk, as
    distance transforms (linear in the pixels, whatever the radius); padded, so the image edge closes none."""
    if radius < 1 or not mask.any():
        return mask
    padded = np.pad(mask, radius + 1)
    grown = ndimage.distance_transform_edt(~padded) <= radius
    closed = ndimage.distance_transform_edt(grown) > radius
    return closed[radius + 1 : -radius - 1, radius + 1 : -radius - 1] | mask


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
