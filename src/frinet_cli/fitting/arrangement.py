"""The arrangement: wall lines, extended across small gaps, cut the plane into cells.

Faces of one wall line (split by a floor-to-ceiling opening, or found as two RANSAC planes a few
millimetres apart) are merged into one least-squares line first, so that collinear walls stay exactly
collinear and no corner gets a millimetre jog. Each line keeps the extents of its faces, extended by
``extend_m`` at both ends: far enough to meet the wall that closes a corner and to bridge a door-sized
gap, not so far as to cut through a room. The network's room edges join the arrangement too; those that no
wall face supports (an open kitchen, a wall the scanner never saw) are extended like wall lines, so a
room boundary there follows the network. Shapely nodes the segments (``unary_union``) and ``polygonize``
returns the cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import LineString, Polygon

from frinet_cli.core.evidence import WallFace
from frinet_cli.fitting.config import FitConfig

_NODING_GRID_M = 1e-6  # the lines are noded on this grid: two lines a rounding error apart are one, not a sliver


@dataclass
class WallLine:
    """One wall line: a unit normal into the room it faces, an offset (n . p + offset = 0), and the
    intervals of the line (in its own coordinate ``t`` along ``direction``) where faces were scanned."""

    normal: np.ndarray
    offset: float
    intervals: list[tuple[float, float]]

    @property
    def direction(self) -> np.ndarray:
        return np.array([-self.normal[1], self.normal[0]])

    def point(self, t: float) -> np.ndarray:
        return -self.offset * self.normal + t * self.direction

    def segments(self, extend: float) -> list[LineString]:
        return [LineString([self.point(a), self.point(b)]) for a, b in self._extended(extend)]

    def carries(self, a: np.ndarray, b: np.ndarray, extend: float, tolerance: float) -> bool:
        """Whether the segment a-b lies on this line's extended segments (within ``tolerance``)."""
        if max(abs(self.normal @ a + self.offset), abs(self.normal @ b + self.offset)) > tolerance:
            return False
        lo, hi = sorted((float(a @ self.direction), float(b @ self.direction)))
        return any(start <= lo and hi <= end for start, end in self._extended(extend))

    def _extended(self, extend: float) -> list[list[float]]:
        return merged_intervals([(start - extend, end + extend) for start, end in self.intervals])

    def scanned(self) -> list[LineString]:
        return [LineString([self.point(a), self.point(b)]) for a, b in self.intervals]

    def takes(self, face: WallFace, config: FitConfig) -> bool:
        """Whether ``face`` belongs on this line: parallel within ``merge_angle_deg``, facing the same way,
        its middle within ``merge_offset_m``."""
        middle = (np.asarray(face.start) + np.asarray(face.end)) / 2
        return (np.asarray(face.normal, dtype=np.float64) @ self.normal >= np.cos(np.radians(config.merge_angle_deg))
                and abs(self.normal @ middle + self.offset) <= config.merge_offset_m)  # fmt: skip


def merged_intervals(intervals) -> list[list[float]]:
    """The union of (start, end) intervals on a line, as disjoint sorted [start, end] pairs."""
    merged: list[list[float]] = []
    for start, end in sorted(intervals):
        if merged and start <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], end)
        else:
            merged.append([start, end])
    return merged


def wall_lines(faces: list[WallFace], config: FitConfig) -> list[WallLine]:
    """Faces grouped into lines: parallel within ``merge_angle_deg``, facing the same way, and within
    ``merge_offset_m`` of the group's line; each group refitted by weighted least squares."""
    order = sorted(range(len(faces)), key=lambda i: -faces[i].length * max(faces[i].points, 1))
    groups: list[list[WallFace]] = []
    lines: list[WallLine] = []
    # The lines' normals and offsets as arrays: a vectorised pre-test finds the few lines that may take a
    # face (a whole floor has hundreds of them), and ``takes`` decides, in the lines' order.
    normals, offsets = np.zeros((len(faces), 2)), np.zeros(len(faces))
    for index in order:
        face = faces[index]
        for k in _may_take(normals[: len(lines)], offsets[: len(lines)], face, config):
            if lines[k].takes(face, config):
                groups[k].append(face)
                lines[k] = _fitted_line(groups[k])
                normals[k], offsets[k] = lines[k].normal, lines[k].offset
                break
        else:
            line = _fitted_line([face])
            normals[len(lines)], offsets[len(lines)] = line.normal, line.offset
            groups.append([face])
            lines.append(line)
    return lines


def _may_take(normals: np.ndarray, offsets: np.ndarray, face: WallFace, config: FitConfig) -> np.ndarray:
    """Indices, ascending, of the lines (normals, offsets) that pass :meth:`WallLine.takes`' tests
    loosened by a rounding error: a superset of those that take ``face``."""
    slack = 1e-9
    middle = (np.asarray(face.start, dtype=np.float64) + np.asarray(face.end, dtype=np.float64)) / 2
    parallel = normals @ np.asarray(face.normal, dtype=np.float64) >= np.cos(np.radians(config.merge_angle_deg)) - slack
    return np.flatnonzero(parallel & (np.abs(normals @ middle + offsets) <= config.merge_offset_m + slack))


def _fitted_line(faces: list[WallFace]) -> WallLine:
    """The line through the faces' end points weighted by their length and support."""
    weights = np.array([f.length * max(f.points, 1) for f in faces], dtype=np.float64)
    normals = np.array([f.normal for f in faces], dtype=np.float64)
    normal = (normals * weights[:, None]).sum(axis=0)
    normal /= np.linalg.norm(normal)
    ends = np.array([[f.start, f.end] for f in faces], dtype=np.float64)  # (k, 2, 2)
    offset = -float(((ends @ normal).mean(axis=1) * weights).sum() / weights.sum())
    direction = np.array([-normal[1], normal[0]])
    intervals = [tuple(sorted((float(e[0] @ direction), float(e[1] @ direction)))) for e in ends]
    return WallLine(normal, offset, intervals)


def edge_supported(a: np.ndarray, b: np.ndarray, inward: np.ndarray, lines: list[WallLine], config: FitConfig) -> bool:
    """Whether the room edge a-b (``inward``: its unit normal into the room) lies on a wall line that
    faces into the same room, close and parallel enough, over enough of its length."""
    length = float(np.linalg.norm(b - a))
    if length == 0:
        return True
    if not lines:
        return False
    normals = np.array([line.normal for line in lines])
    distance = normals @ ((a + b) / 2) + [line.offset for line in lines]  # > 0: the edge lies in front of the face
    near = ((normals @ inward >= np.cos(np.radians(config.support_angle_deg)))
            & (-config.support_behind_m <= distance) & (distance <= config.support_distance_m))  # fmt: skip
    for index in np.flatnonzero(near):
        line = lines[index]
        lo, hi = sorted((float(a @ line.direction), float(b @ line.direction)))
        covered = sum(max(0.0, min(hi, end) - max(lo, start)) for start, end in line.intervals)
        if covered >= config.support_overlap * (hi - lo):
            return True
    return False


def network_edges(rooms: list[Polygon], lines: list[WallLine], config: FitConfig) -> list[LineString]:
    """Every edge of the network's rooms: one that no wall face supports is extended like a wall line
    (the room's boundary follows the network there); a supported one is kept as it is, so that the
    network's outline is itself a union of cells wherever the walls end short of it. An edge that lies on
    a wall line's segment already is left out: beside it, it would cut a cell a few millimetres thin, both
    of whose sides would count as that wall."""
    edges = []
    for polygon in rooms:
        for a, b, _length, unit, inward in room_edges(polygon):
            if any(line.carries(a, b, config.extend_m, config.on_line_m) for line in lines):
                continue
            # A supported edge still runs on a little: corners must be crossings, which noding finds
            # exactly, not end points on a neighbour's extension, which it may miss by a rounding error.
            reach = config.overshoot_m if edge_supported(a, b, inward, lines, config) else config.extend_m
            edges.append(LineString([a - reach * unit, b + reach * unit]))
    return edges


def room_edges(polygon: Polygon):
    """Each edge of the room's outline as (a, b, length, unit direction, unit normal into the room), going
    counter-clockwise; zero-length edges left out."""
    ring = np.asarray(shapely.geometry.polygon.orient(polygon, 1.0).exterior.coords)
    for a, b in zip(ring[:-1], ring[1:]):
        length = float(np.linalg.norm(b - a))
        if length < 1e-6:
            continue
        unit = (b - a) / length
        yield a, b, length, unit, np.array([-unit[1], unit[0]])  # counter-clockwise: the room on the left


def walls_top(faces: list[WallFace]) -> float | None:
    """The height the walls reach (the 90th percentile of the faces' tops; furniture stays below it), or
    None where no face has heights (faces found in an image)."""
    tops = [f.z_max for f in faces if f.z_max > f.z_min]
    return float(np.percentile(tops, 90)) if tops else None


def two_faced(lines: list[WallLine], pairs: FacePairs, config: FitConfig) -> list[bool]:
    """Whether each line carries one face of a wall whose other face was scanned too: a parallel face
    (within ``merge_angle_deg``) a wall's thickness behind or in front of it (``wall_thickness_min_m`` to
    ``wall_thickness_max_m``), alongside it for ``other_face_min_m`` at least, both reaching up to within
    ``wall_top_margin_m`` of the walls' tops (faces without heights, found in an image, count as full
    height). Such a wall stands between two rooms; a building's outer wall, a partition seen from one side
    or a cupboard against a wall does not. Which way the other face looks is not asked: beside a barely
    visited room, too few floor points decide it, and it may come out turned."""
    faced = [f for f, hit in zip(pairs.tall, pairs.paired.any(axis=1)) if hit]
    normals = np.array([line.normal for line in lines], dtype=np.float64).reshape(-1, 2)
    offsets = np.array([line.offset for line in lines], dtype=np.float64)
    both = [False] * len(lines)
    for face in faced:
        for k in _may_take(normals, offsets, face, config):
            both[k] = both[k] or lines[k].takes(face, config)
    return both


def walls_between_rooms(pairs: FacePairs) -> list[LineString]:
    """The stretches of the faces where the wall's other face was scanned alongside (as in
    :func:`two_faced`): each face clipped to where a partner runs beside it, so that a face that runs on
    past its wall's end (a plane fitted across a cupboard front beyond it) does not carry the wall on."""
    stretches = []
    for i, face in enumerate(pairs.tall):
        start = np.asarray(face.start, dtype=np.float64)
        direction = face.direction
        base = float(start @ direction)
        for lo, hi in merged_intervals([tuple(pairs.overlap[i, j]) for j in np.flatnonzero(pairs.paired[i])]):
            stretches.append(LineString([start + (lo - base) * direction, start + (hi - base) * direction]))
    return stretches


@dataclass(frozen=True)
class FacePairs:
    """Which tall faces are the two faces of one wall, measured once for :func:`two_faced` and
    :func:`walls_between_rooms`."""

    tall: list[WallFace]  # the faces reaching to within ``wall_top_margin_m`` of the walls' tops
    overlap: np.ndarray  # (i, j, 2): the interval face j shares with face i, along face i's direction
    paired: np.ndarray  # (i, j) bool: faces i and j are the two faces of one wall


def face_pairs(faces: list[WallFace], config: FitConfig) -> FacePairs:
    """The two faces of each wall: parallel, a wall's thickness apart, side by side along
    ``other_face_min_m`` or more, both tall (faces without heights count as tall)."""
    top = walls_top(faces)
    tall = [f for f in faces if top is None or f.z_max <= f.z_min or f.z_max >= top - config.wall_top_margin_m]
    if not tall:
        return FacePairs([], np.zeros((0, 0, 2)), np.zeros((0, 0), dtype=bool))
    cos_limit = np.cos(np.radians(config.merge_angle_deg))
    normals = np.array([f.normal for f in tall], dtype=np.float64)  # (n, 2)
    starts = np.array([f.start for f in tall], dtype=np.float64)
    ends = np.array([f.end for f in tall], dtype=np.float64)
    directions = np.stack([-normals[:, 1], normals[:, 0]], axis=1)
    offsets = -(normals * starts).sum(axis=1)
    parallel = np.abs(normals @ normals.T) >= cos_limit  # [i, j]: face j parallel to face i, either way
    # behind[i, j, k]: how far end k of face j lies behind face i (in front: negative)
    behind = -(np.einsum("id,jkd->ijk", normals, np.stack([starts, ends], axis=1)) + offsets[:, None, None])
    gap = np.abs(behind)
    thick = ((gap >= config.wall_thickness_min_m) & (gap <= config.wall_thickness_max_m)).all(axis=2)
    own = np.sort(np.stack([(starts * directions).sum(1), (ends * directions).sum(1)], axis=1), axis=1)  # (n, 2)
    theirs = np.sort(np.einsum("id,jkd->ijk", directions, np.stack([starts, ends], axis=1)), axis=2)  # (i, j, 2)
    overlap = np.stack(
        [np.maximum(own[:, None, 0], theirs[..., 0]), np.minimum(own[:, None, 1], theirs[..., 1])], axis=2
    )
    paired = parallel & thick & (overlap[..., 1] - overlap[..., 0] >= config.other_face_min_m)
    return FacePairs(tall, overlap, paired)


def reach_out(segments: list[LineString], others: list[LineString], reaches: list[float],
              overshoot: float) -> list[LineString]:  # fmt: skip
    """Each segment run on at both ends to the first line it meets within its own reach (a wall that the
    scan saw end short of the corner still closes its room), and ``overshoot`` past it, so that the meeting
    is a crossing; a segment that meets nothing keeps its length."""
    lines = [*segments, *others]
    tree = shapely.STRtree(lines)
    result = []
    for index, (segment, reach) in enumerate(zip(segments, reaches)):
        a, b = (np.asarray(p, dtype=np.float64) for p in segment.coords)
        length = float(np.linalg.norm(b - a))
        if length == 0:
            continue
        unit = (b - a) / length
        ends = []
        for point, direction in ((a, -unit), (b, unit)):
            ray = LineString([point + 1e-6 * direction, point + reach * direction])
            best = None
            for hit in tree.query(ray, predicate="intersects"):
                if hit == index:
                    continue
                crossing = ray.intersection(lines[hit])
                if crossing.is_empty:
                    continue
                for p in shapely.get_coordinates(crossing):
                    distance = float((p - point) @ direction)
                    if best is None or distance < best:
                        best = distance
            ends.append(point + (best + overshoot) * direction if best is not None else point)
        result.append(LineString(ends))
    return result


def cells_of(segments: list[LineString], frame: Polygon) -> list[Polygon]:
    """Polygonize the noded segments and the frame's outline; cells are returned largest first."""
    pieces = [*segments, frame.exterior]
    lines = shapely.MultiLineString([list(p.coords) for p in pieces])
    noded = shapely.unary_union(lines, grid_size=_NODING_GRID_M)
    cells = [c for c in shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))) if c.area > 1e-6]
    return sorted(cells, key=lambda c: -c.area)



@dataclass(frozen=True)
class Tile:
    """A part of a large plan fitted on its own: ``core`` (x0, y0, x1, y1; the outer tiles run on to
    infinity) is its share of the plane, ``reach`` holds the walls and the network rooms that the rooms
    it owns are fitted to."""

    core: tuple[float, float, float, float]
    reach: tuple[float, float, float, float]

    def owns(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.core
        return x0 <= x < x1 and y0 <= y < y1

    def near(self, faces: list[WallFace]) -> list[WallFace]:
        """The faces whose bounding box meets ``reach``."""
        x0, y0, x1, y1 = self.reach
        return [f for f in faces if min(f.start[0], f.end[0]) <= x1 and max(f.start[0], f.end[0]) >= x0
                and min(f.start[1], f.end[1]) <= y1 and max(f.start[1], f.end[1]) >= y0]  # fmt: skip


def face_tiles(faces: list[WallFace], rooms: list[Polygon], max_faces: int, margin: float) -> list[Tile]:
    """Tiles whose cores hold at most ``max_faces`` face midpoints each, where that leaves them wider
    than twice ``margin``: the plane cut at the median midpoint across its longer side, and each half
    again, as a k-d tree does. A tile reaches ``margin`` past its core and past every room of ``rooms``
    (the network's) whose centroid it owns, so that it sees all the walls of a long corridor too."""
    middles = np.array([[(f.start[0] + f.end[0]) / 2, (f.start[1] + f.end[1]) / 2] for f in faces]).reshape(-1, 2)
    if not len(middles):
        return [Tile((-np.inf, -np.inf, np.inf, np.inf), (-np.inf, -np.inf, np.inf, np.inf))]
    lowest, highest = middles.min(axis=0), middles.max(axis=0)
    centroids = np.array([p.centroid.coords[0] for p in rooms]).reshape(-1, 2)
    bounds = np.array([p.bounds for p in rooms]).reshape(-1, 4)
    tiles: list[Tile] = []

    def split(index: np.ndarray, core: list[float]) -> None:
        points = middles[index]
        x0, y0, x1, y1 = core
        box_ = np.array([max(x0, lowest[0]), max(y0, lowest[1]), min(x1, highest[0]), min(y1, highest[1])])
        axis = int(np.argmax(box_[2:] - box_[:2]))
        cut = float(np.median(points[:, axis])) if len(points) else 0.0
        below = points[:, axis] < cut
        wide = box_[axis + 2] - box_[axis] > 4 * margin  # narrower, each half would reach over most of it
        if len(index) <= max_faces or not wide or below.all() or not below.any():
            owned = (centroids[:, 0] >= x0) & (centroids[:, 0] < x1) & (centroids[:, 1] >= y0) & (centroids[:, 1] < y1)
            if owned.any():
                box_ = np.concatenate([np.minimum(box_[:2], bounds[owned, :2].min(axis=0)),
                                       np.maximum(box_[2:], bounds[owned, 2:].max(axis=0))])  # fmt: skip
            tiles.append(Tile((x0, y0, x1, y1), tuple(float(v) for v in (*box_[:2] - margin, *box_[2:] + margin))))
            return
        low, high = list(core), list(core)
        low[axis + 2], high[axis] = cut, cut
        split(index[below], low)
        split(index[~below], high)

    split(np.arange(len(faces)), [-np.inf, -np.inf, np.inf, np.inf])
    return tiles
