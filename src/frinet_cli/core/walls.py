"""Walls made from the rooms, measured in the scan: centre line, thickness, height, rooms and openings.

Rooms are the spaces between the inner faces of their walls, so a wall is what lies between two room
edges that face each other across a gap of at most a wall's thickness (an interior wall), or beyond a room
edge that faces no other room (an exterior wall). Each such stretch becomes one straight :class:`Wall`.

What is measured and what is not, wall by wall:

* **Thickness**: from the scan's two faces of the wall (``evidence.faces``), the one looking into each
  side; ``thickness_source`` "faces" and ``thickness_measured``. With one face or none, an interior wall
  takes the gap between its two room outlines ("rooms"), and an exterior wall, whose outer face a scan from
  inside never sees, the stated default :attr:`WallConfig.exterior_m` ("default"); neither is measured.
* **Height**: the storey's floor to ceiling (:class:`~frinet_cli.core.floorplan.StoreyLevels`, from the
  preprocess's z histogram, or the z range of the points where it found no clear floor or ceiling);
  without the levels, the tallest of its rooms; ``height_measured`` says whether a scan measured it.
* **Room height** (:attr:`Room.height_m`): the storey's floor to the room's ceiling. A room whose wall faces
  all stop well under where the faces reaching the storey's ceiling stop (the preprocess leaves the points
  next to the floor and ceiling levels out of its walls, so those stop a few centimetres short) has a lower
  ceiling of its own, where its faces stop ("room"). Levels from the z range of the points (no clear
  ceiling surface) give "range"; without levels, the z range of its faces ("faces"); without either,
  :attr:`WallConfig.default_height_m` ("default"), flagged by ``height_source``.

The centre line runs on through each junction to the far face of the wall it meets, so that the bodies
(centre line +- half the thickness) close the corners and T-junctions without a gap.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from shapely import LineString, Point

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import THICKNESS_SOURCES, Floorplan, Room, StoreyLevels, Wall
from frinet_cli.core.openings import OUTSIDE, Opening

__all__ = ["THICKNESS_SOURCES", "Wall", "WallConfig", "attach_walls", "derive_walls", "wall_notes"]


@dataclass(frozen=True)
class WallConfig:
    max_thickness_m: float = 0.5  # two room edges further apart than this are not the two sides of one wall
    min_thickness_m: float = 0.03  # two faces closer than this are one face seen twice, not a wall
    parallel_deg: float = 5.0  # room edges and faces within this angle of each other are parallel
    face_reach_m: float = 0.15  # a room edge may lie this far off its face (an unfitted prediction)
    min_length_m: float = 0.05  # shorter stretches are the rounding of a corner, not a wall
    min_face_overlap: float = 0.3  # a face counts for a wall when it runs along this fraction of it (or 1 m)
    min_face_height: float = 0.5  # of the storey height: a lower face is furniture in front of the wall
    # of the storey height: an exterior wall's outer face, seen from outside (a balcony, a landing), runs
    # floor to ceiling; a window's glass, half a wall's thickness out, does not
    outer_face_height: float = 0.8
    exterior_m: float = 0.20  # stated default thickness of an exterior wall with its outer face unseen
    interior_m: float = 0.10  # stated default of an interior wall between two rooms that touch
    default_height_m: float = 2.50  # stated default storey height when the scan gives none
    dropped_ceiling_m: float = 0.05  # a room's faces stopping this far under the rest: a lower ceiling
    junction_m: float = 0.03  # a wall's end this close to another wall's body meets it
    opening_reach_m: float = 0.15  # an opening's centre this far off a wall's face is still in the wall


def attach_walls(
    plan: Floorplan, evidence: SceneEvidence | None = None, levels: StoreyLevels | None = None,
    config: WallConfig = WallConfig(),
) -> Floorplan:  # fmt: skip
    """``plan`` with its walls, its rooms' heights and its storey ``levels`` (kept from the plan when not
    given): the one step every writer's walls come from. ``evidence`` (the scan's wall faces) measures the
    thickness and the rooms' own ceilings; without it every thickness is from the outlines or a default."""
    levels = levels or plan.levels
    faces = _wall_faces(evidence, levels, config)
    rooms = [replace(room, **_room_height(room, faces, levels, config)) for room in plan.rooms]
    storey = _storey_height(rooms, levels, config)
    walls = derive_walls(rooms, faces, config, levels.height_m if levels is not None else None)
    walls = [replace(w, height_m=storey[0], height_measured=storey[1]) for w in _close_junctions(walls, config)]
    walls = _with_openings(walls, plan.openings, config)
    return replace(plan, rooms=rooms, walls=walls, levels=levels)


@dataclass
class _Edge:
    room: int
    a: np.ndarray
    u: np.ndarray  # unit direction; the room lies on its left (rooms are counter-clockwise)
    length: float

    @property
    def n(self) -> np.ndarray:
        """Outward unit normal (to the right of the direction)."""
        return np.array([self.u[1], -self.u[0]])

    def along(self, p) -> np.ndarray:
        return (np.asarray(p) - self.a) @ self.u

    def across(self, p) -> np.ndarray:
        return (np.asarray(p) - self.a) @ self.n


@dataclass
class _Piece:
    """A stretch ``[t0, t1]`` along a room edge with what lies beyond it: another room ``gap`` metres
    away, or nothing (``other`` OUTSIDE)."""

    edge: _Edge
    t0: float
    t1: float
    other: int
    gap: float = 0.0


@dataclass
class _Measured:
    centre: float  # across the edge, from the room's edge outwards
    thickness: float
    source: str


def derive_walls(
    rooms: list[Room], faces: list[WallFace] = (), config: WallConfig = WallConfig(), storey_m: float | None = None
) -> list[Wall]:
    """The straight walls between and around ``rooms``, measured on ``faces`` where they show both sides
    (``storey_m``, the storey height, tells an exterior wall's outer face from a window's glass); heights
    are left at 0 (``attach_walls`` sets them) and the centre lines end at the room corners."""
    edges = [e for room in rooms for e in _edges(room, config)]
    tall = faces if not storey_m else [f for f in faces if f.z_max - f.z_min >= config.outer_face_height * storey_m]
    walls = []
    for piece in _pieces(edges, config):
        measured = _measure(piece, faces, tall, config)
        e = piece.edge
        a = e.a + piece.t0 * e.u + measured.centre * e.n
        b = e.a + piece.t1 * e.u + measured.centre * e.n
        walls.append(
            Wall((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), float(measured.thickness),
                 measured.source == "faces", 0.0, False, (e.room, piece.other), thickness_source=measured.source)
        )  # fmt: skip
    return _merged(walls, config)


def _edges(room: Room, config: WallConfig) -> list[_Edge]:
    coords = room.coords
    out = []
    for a, b in zip(coords, np.roll(coords, -1, axis=0)):
        length = float(np.linalg.norm(b - a))
        if length >= config.min_length_m:
            out.append(_Edge(room.id, a.copy(), (b - a) / length, length))
    return out


def _pieces(edges: list[_Edge], config: WallConfig) -> list[_Piece]:
    """Each edge cut where the room facing it changes; the nearer room wins where two face it. A stretch
    between two rooms is kept once, from the room with the smaller id."""
    cos_parallel = np.cos(np.radians(config.parallel_deg))
    pieces = []
    for edge in edges:
        candidates = []
        for other in edges:
            if other.room == edge.room or float(edge.u @ other.u) > -cos_parallel:
                continue
            ends = np.array([other.a, other.a + other.length * other.u])
            gap = float(edge.across(ends).mean())
            t0, t1 = np.clip(np.sort(edge.along(ends)), 0.0, edge.length)
            if -config.junction_m <= gap <= config.max_thickness_m and t1 - t0 >= config.min_length_m:
                candidates.append((float(t0), float(t1), max(gap, 0.0), other.room))
        cuts = sorted({0.0, edge.length, *(c[0] for c in candidates), *(c[1] for c in candidates)})
        for t0, t1 in zip(cuts[:-1], cuts[1:]):
            if t1 - t0 < 1e-9:
                continue
            mid = (t0 + t1) / 2
            facing = [c for c in candidates if c[0] <= mid <= c[1]]
            gap, other = min(((c[2], c[3]) for c in facing), default=(0.0, OUTSIDE))
            if other != OUTSIDE and other < edge.room:
                continue  # the other room's edge makes this piece
            last = pieces[-1] if pieces else None
            if last is not None and last.edge is edge and last.other == other and abs(last.t1 - t0) < 1e-9:
                last.t1 = t1
            else:
                pieces.append(_Piece(edge, t0, t1, other, gap))
    return [p for p in pieces if p.t1 - p.t0 >= config.min_length_m]


def _measure(piece: _Piece, faces: list[WallFace], tall: list[WallFace], config: WallConfig) -> _Measured:
    """Where the wall's centre lies across the room edge and how thick it is: from the faces that look
    into the room and out of it (into the other room, or outdoors), else from the outlines or a default."""
    inner = _face_position(piece, faces, -1.0, -config.face_reach_m, piece.gap / 2 + 0.01, config)
    if piece.other == OUTSIDE:
        far = (0.04, config.max_thickness_m)
        start = inner if inner is not None else 0.0
        outer = _face_position(piece, tall, 1.0, start + far[0], start + far[1], config)
    else:
        outer = _face_position(piece, faces, 1.0, piece.gap / 2 - 0.01, piece.gap + config.face_reach_m, config)
    if inner is not None and outer is not None and config.min_thickness_m <= outer - inner <= config.max_thickness_m:
        return _Measured((inner + outer) / 2, outer - inner, "faces")
    if piece.other != OUTSIDE:
        if piece.gap >= config.min_thickness_m:
            return _Measured(piece.gap / 2, piece.gap, "rooms")
        return _Measured(piece.gap / 2, config.interior_m, "default")
    face = inner if inner is not None else 0.0
    return _Measured(face + config.exterior_m / 2, config.exterior_m, "default")


def _face_position(piece: _Piece, faces: list[WallFace], facing: float, lo: float, hi: float, config: WallConfig):
    """The position across the edge of the scanned face along ``piece`` whose normal points along
    ``facing`` times the edge's outward normal (-1: into the room), between ``lo`` and ``hi``: the
    overlap-weighted median of such faces, or None where the scan shows none."""
    e = piece.edge
    cos_parallel = np.cos(np.radians(config.parallel_deg))
    span = piece.t1 - piece.t0
    positions, weights = [], []
    for face in faces:
        if float(np.asarray(face.normal) @ e.n) * facing < cos_parallel:
            continue
        ends = np.array([face.start, face.end])
        across = float(e.across(ends).mean())
        if not lo <= across <= hi:
            continue
        t0, t1 = np.sort(e.along(ends))
        overlap = min(t1, piece.t1) - max(t0, piece.t0)
        if overlap >= min(config.min_face_overlap * span, 1.0):
            positions.append(across)
            weights.append(overlap)
    if not positions:
        return None
    return _weighted_median(np.array(positions), np.array(weights))


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cumulative, cumulative[-1] / 2)])


def _merged(walls: list[Wall], config: WallConfig) -> list[Wall]:
    """Collinear walls between the same rooms that touch end to end, as one wall (a room outline may run
    straight on through a vertex)."""
    out: list[Wall] = []
    for wall in walls:
        for k, kept in enumerate(out):
            if _joins(kept, wall, config):
                out[k] = _join(kept, wall)
                break
        else:
            out.append(wall)
    return out


def _joins(a: Wall, b: Wall, config: WallConfig) -> bool:
    if a.rooms != b.rooms or float(a.direction @ b.direction) < np.cos(np.radians(config.parallel_deg)):
        return False
    line = LineString([a.start, a.end])
    return line.distance(Point(b.start)) <= config.junction_m or line.distance(Point(b.end)) <= config.junction_m


def _join(a: Wall, b: Wall) -> Wall:
    d = a.direction
    points = np.array([a.start, a.end, b.start, b.end])
    t = (points - points[0]) @ d
    weights = np.array([a.length, b.length])
    measured = a.thickness_measured and b.thickness_measured
    thickness = float(np.average([a.thickness_m, b.thickness_m], weights=weights))
    start, end = points[np.argmin(t)], points[np.argmax(t)]
    return replace(a, start=tuple(map(float, start)), end=tuple(map(float, end)), thickness_m=thickness,
                   thickness_measured=measured, thickness_source=a.thickness_source if measured else
                   ("faces" if a.thickness_measured or b.thickness_measured else a.thickness_source))  # fmt: skip


def _close_junctions(walls: list[Wall], config: WallConfig) -> list[Wall]:
    """Each wall end that meets another wall's body (a corner or a T) carried on to its far face."""
    bodies = [w.body for w in walls]
    out = []
    for i, wall in enumerate(walls):
        d = wall.direction
        half = np.array([-d[1], d[0]]) * wall.thickness_m / 2
        extend = []
        for end, sign in ((np.asarray(wall.start), -1.0), (np.asarray(wall.end), 1.0)):
            cap = LineString([end - half, end + half])
            reach = 0.0
            for j, other in enumerate(walls):
                sine = abs(float(d[0] * other.direction[1] - d[1] * other.direction[0]))
                if j == i or sine < np.sin(np.radians(20.0)):
                    continue
                if bodies[j].distance(cap) > config.junction_m:
                    continue
                ahead = (np.asarray(bodies[j].centroid.coords[0]) - end) @ d * sign
                if ahead > 0:
                    reach = max(reach, other.thickness_m / sine)
            extend.append(reach)
        start = np.asarray(wall.start) - extend[0] * d
        end = np.asarray(wall.end) + extend[1] * d
        out.append(replace(wall, start=tuple(map(float, start)), end=tuple(map(float, end))))
    return out


def _with_openings(walls: list[Wall], openings: list[Opening], config: WallConfig) -> list[Wall]:
    """Each opening in the wall it lies along and within (the nearest such)."""
    held: list[list[Opening]] = [[] for _ in walls]
    cos_parallel = np.cos(np.radians(10.0))
    for opening in openings:
        if opening.width < 1e-9:
            continue
        d = (np.asarray(opening.end) - np.asarray(opening.start)) / opening.width
        best, best_distance = None, np.inf
        for k, wall in enumerate(walls):
            if abs(float(d @ wall.direction)) < cos_parallel:
                continue
            t = float((opening.centre - np.asarray(wall.start)) @ wall.direction)
            distance = LineString([wall.start, wall.end]).distance(Point(opening.centre))
            if 0 <= t <= wall.length and distance <= wall.thickness_m / 2 + config.opening_reach_m:
                if distance < best_distance:
                    best, best_distance = k, distance
        if best is not None:
            held[best].append(opening)
    return [replace(w, openings=tuple(h)) for w, h in zip(walls, held)]


def _wall_faces(evidence: SceneEvidence | None, levels: StoreyLevels | None, config: WallConfig) -> list[WallFace]:
    """The scanned faces tall enough to be walls (furniture against a wall has faces too)."""
    if evidence is None:
        return []
    faces = [f for f in evidence.faces if f.points > 0]
    tallest = max((f.z_max - f.z_min for f in faces), default=0.0)
    storey = levels.height_m if levels is not None else tallest
    if storey <= 0:  # faces without heights (walls found in an image): every face counts
        return faces
    return [f for f in faces if f.z_max - f.z_min >= config.min_face_height * storey]


def _faces_into(room: Room, faces: list[WallFace], config: WallConfig) -> list[WallFace]:
    """The faces along ``room``'s outline that look into it."""
    ring = room.polygon.exterior
    out = []
    for face in faces:
        mid = (np.asarray(face.start) + np.asarray(face.end)) / 2
        probe = Point(mid + 0.1 * np.asarray(face.normal))
        if ring.distance(Point(mid)) <= config.face_reach_m and room.polygon.contains(probe):
            out.append(face)
    return out


def _room_height(room: Room, faces: list[WallFace], levels: StoreyLevels | None, config: WallConfig) -> dict:
    own = [f for f in _faces_into(room, faces, config) if f.z_max > f.z_min]
    weights = np.array([f.length for f in own])
    if levels is not None:
        ceiling, source = levels.ceiling_z, "storey" if levels.measured else "range"
        if own:
            shortfall = _ceiling_shortfall(faces, levels)
            top = _weighted_median(np.array([f.z_max for f in own]), weights)
            if top < levels.ceiling_z - shortfall - config.dropped_ceiling_m:
                ceiling, source = top, "room"
        return {"height_m": round(ceiling - levels.floor_z, 4), "height_source": source}
    if own:  # no storey levels: the room's own faces (short of the floor and ceiling by the preprocess's band)
        bottom = _weighted_median(np.array([f.z_min for f in own]), weights)
        top = _weighted_median(np.array([f.z_max for f in own]), weights)
        return {"height_m": round(top - bottom, 4), "height_source": "faces"}
    return {"height_m": config.default_height_m, "height_source": "default"}


def _ceiling_shortfall(faces: list[WallFace], levels: StoreyLevels) -> float:
    """How far under the storey's ceiling the faces that reach it stop (the preprocess's band around the
    ceiling level holds no wall points): the median over the faces ending within 0.15 m of it."""
    gaps = [levels.ceiling_z - f.z_max for f in faces if 0 <= levels.ceiling_z - f.z_max <= 0.15]
    return float(np.median(gaps)) if gaps else 0.0


def _storey_height(rooms: list[Room], levels: StoreyLevels | None, config: WallConfig) -> tuple[float, bool]:
    """The walls' height: the storey's floor to ceiling, else the tallest room, and whether it is measured."""
    if levels is not None:
        return round(levels.height_m, 4), True
    heights = [(r.height_m, r.height_measured) for r in rooms if r.height_m is not None]
    return max(heights, default=(config.default_height_m, False))


def wall_notes(plan: Floorplan) -> list[str]:
    """What a command should tell the user about the plan's walls and heights that the scan did not measure."""
    notes = []
    unmeasured = sum(not w.thickness_measured for w in plan.walls)
    if unmeasured:
        notes.append(f"{unmeasured} of {len(plan.walls)} wall thicknesses not measured (one face scanned or none): "
                     "taken from the room outlines or the stated default, flagged measured=false")  # fmt: skip
    if any(r.height_source == "default" for r in plan.rooms):
        notes.append("room heights not measured (no floor, ceiling or wall heights in the input): "
                     f"the stated default {WallConfig().default_height_m:.2f} m, flagged")  # fmt: skip
    return notes
