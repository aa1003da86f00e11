"""Doors and windows measured from the scan: gaps in a wall's face that the scan saw through.

The preprocess's wall faces (RANSAC planes, their inliers' extent and facing) are joined per plane into
wall lines. Per line, the fine points within ``tolerance`` of the plane are counted on a 5 cm grid of
the line's coordinates (``u`` along it, ``z`` above the floor). A cell is **empty** when no point lies
in the smallest box around it that the wall's local density would fill with a few points (scan
density varies tenfold along a wall), and **hidden** when points stand right in front of it
(``_FRONT_M``: a bookcase, a wardrobe, a desk): a hidden cell is not a gap, and furniture in front of a
wall makes no opening. A connected, roughly rectangular patch of empty cells is an **opening** when:

1. **it is framed on the same plane**: wall points above it (the lintel) and beside it on both sides (the
   jambs) and, unless it reaches the floor, below it (the sill, where some wall is enough); beside and
   below it, and above a window, the wall may be hidden by furniture instead (a window over a desk, a
   kitchen window behind wall cabinets). A gap that reaches the ceiling is missing coverage (glass, a
   mirror, an unscanned stretch), and one that ends under ``_MIN_HEAD_M`` (doors and windows end above
   head height) is the wall behind low furniture. An opening beside an unseen patch of wall makes one
   gap with it that is not a rectangle: the opening is then the gap's largest rectangle of empty cells.
2. **the faces agree**: behind it, within a wall's thickness, there is no solid surface. Where the
   wall's other face was scanned from the other room, a shadow on this face shows that face through
   the gap, and the two faces disagree; a window pane or blind is far sparser than a wall.
3. **it was seen through, not shadowed**: a door shows the floor beyond the wall plane (the threshold,
   the next room) or its reveals (an entrance with nothing scanned outside); a gap from the floor is
   never a window, which has a sill. A window shows its reveals: the wall's thickness in its rim (jambs,
   lintel underside, sill top, just behind the plane), crowded there rather than spread over the gap as
   a surface behind it would be. A shadow (an occluder between the wall and the scanner) or a patch the
   scan missed has no reveal: the wall there is solid, only unseen.

The edges are measured on the points just in front of the plane (behind it the reveals sit exactly on
the edges): the change point of the point counts in 1 cm bins across each rough edge, which is unbiased
under scanner noise and is not moved by furniture hiding the wall further away. Detections on the two
faces of one wall (antiparallel planes a wall's thickness apart, overlapping) are one opening: their
edges are averaged and it lies midway, on the wall's centre line, a door if either face saw the floor
through it. Seen from one face only, it lies half the reveal depth (the scene's median reveal depth
when it has none) behind the face; a plane inside the wall behind a face that looks the same way (a
window's glass) measures the pane, so its gap is left out. Sill and head are metres above the floor (a
door's sill is 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from frinet_cli.core.evidence import WallFace
from frinet_cli.core.openings import Opening

_CELL_M = 0.05  # metres: the grid on a face (along, up)
_FLOOR_CLEARANCE_M = 0.06  # metres above the floor level where wall points start (floor points are noise-blurred)
_CEILING_CLEARANCE_M = 0.05  # metres under the ceiling level, likewise
_EXPECTED_IN_BOX = 4.0  # points the wall's density puts in a box before its emptiness means a gap
_LOCAL_M = (1.6, 0.7)  # metres (along, up) over which the wall's local density is taken
_MIN_WIDTH_M = 0.4  # metres: narrower gaps are not doors or windows (a missing strip, a pipe)
_MIN_HEIGHT_M = 0.35  # metres
_EMPTY_INSIDE_SHARE = 0.05  # of the points the wall would have: at most this many inside a measured opening
_MIN_FILL_SHARE = 0.5  # of the gap's bounding box that must be empty cells (a gap is a rectangle)
_FRAME_M = 0.25  # metres: the strips of wall around a gap that must be seen (lintel, jambs, sill)
_FRAME_SEEN_SHARE = 0.6  # of a frame strip's pieces that must hold a wall point
# Under a window only some: a sofa, a bed or a radiator further into the room shadows most of that wall,
# and a gap that went on down would reach the floor instead.
_SILL_SEEN_SHARE = 0.1
_PIECE_M = 0.1  # metres
_DEPTH_M = 0.45  # metres behind a face searched for reveals and solid surfaces (walls are thinner)
_RIM_M = 0.06  # metres: how far from a gap's edge a reveal point may lie
_MIN_REVEAL = 0.15  # reveal points per point expected on an edge strip of the rim width
_SOLID_SHARE = 0.6  # of the wall's density: more points than this in the gap's interior behind it is a surface
_FRONT_M = (0.08, 0.6)  # metres in front of a face where furniture hides the wall (a bookcase, a wardrobe)
_HIDDEN_POINTS = 2  # points in front within a 3-cell box that make a cell hidden rather than empty
_MIN_REVEAL_POINTS = 5
_RIM_CONTRAST = 2.0  # reveal points per area on the rim, at least this many times those behind the interior
_MIN_HEAD_M = 1.8  # metres: a door or a window ends higher; a gap that ends lower is the wall behind furniture
_EDGE_WINDOW_M = 0.15  # metres each side of a rough edge over which points are counted
_EDGE_BIN_M = 0.01  # metres
_SAME_PLANE_COS = 0.995  # faces whose normals agree this well (6 degrees)...
_SAME_PLANE_OFFSET_M = 0.04  # ...and whose ends lie this close to one plane are one wall line
_LINE_EXTENSION_M = 1.2  # metres searched past a wall line's known ends (an opening and its far jamb)
_SAME_FACE_OFFSET_M = 0.04  # metres: planes closer than this are one face seen twice
_PAIR_DISTANCE_M = 0.45  # metres: the farthest apart two faces of one wall can be
_PARALLEL_COS = 0.95
_THICKNESS_M = (0.06, 0.4)  # metres: the range a wall thickness measured from reveals is clipped to


@dataclass(frozen=True)
class _FaceFrame:
    """A face's coordinates: ``u`` along it from its start, ``w`` along its normal (into the room)."""

    face: WallFace
    origin: np.ndarray
    direction: np.ndarray
    normal: np.ndarray

    @classmethod
    def of(cls, face: WallFace) -> _FaceFrame:
        """``u`` runs from the face's start to its end: a face's facing may be either side of that line."""
        start, end = np.asarray(face.start, dtype=np.float64), np.asarray(face.end, dtype=np.float64)
        direction = (end - start) / max(float(np.linalg.norm(end - start)), 1e-12)
        return cls(face, start, direction, np.asarray(face.normal, dtype=np.float64))

    def uw(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = xy - self.origin
        return d @ self.direction, d @ self.normal

    def world(self, u: float, w: float = 0.0) -> np.ndarray:
        return self.origin + u * self.direction + w * self.normal


@dataclass(frozen=True)
class _Gap:
    """An opening measured on one face, in that face's coordinates (``z`` above the floor)."""

    face: int
    kind: str
    u0: float
    u1: float
    sill: float
    head: float
    depth: float | None  # reveal depth (the wall's thickness), when the reveals were deep enough to tell


def detect_openings(
    points: np.ndarray, faces: list[WallFace], floor_z: float, ceiling_z: float, tolerance: float = 0.04
) -> list[Opening]:
    """Doors and windows in world metres from ``points`` (N, 3; the scan's fine points, z up) and the
    scan's wall ``faces``; sill and head are metres above ``floor_z``."""
    if not len(faces) or len(points) == 0:
        return []
    points = np.asarray(points, dtype=np.float64)
    above = points[:, 2] - floor_z
    height = ceiling_z - floor_z
    frames = [_FaceFrame.of(face) for face in _wall_lines(faces)]
    index = _PlanIndex(points[:, :2])
    gaps: list[_Gap] = []
    for number, frame in enumerate(frames):
        rows = index.rows_near(frame, _DEPTH_M, _FRONT_M[1])
        gaps.extend(_FaceScan(number, frame, points[rows, :2], above[rows], height, tolerance).gaps())
    return _merged(gaps, frames)


class _PlanIndex:
    """The points binned on a coarse plan grid, so that each wall line reads only the points around it:
    projecting every point on every line made the stage grow with walls times points (a whole floor's
    hundreds of wall lines over millions of points)."""

    cell = 0.25  # metres

    def __init__(self, xy: np.ndarray):
        self.origin = xy.min(axis=0) if len(xy) else np.zeros(2)
        cells = np.floor((xy - self.origin) / self.cell).astype(np.int64)
        self.shape = (int(cells[:, 0].max()) + 1, int(cells[:, 1].max()) + 1) if len(xy) else (1, 1)
        keys = cells[:, 1] * self.shape[0] + cells[:, 0]
        self.order = np.argsort(keys, kind="stable")
        self.starts = np.searchsorted(keys[self.order], np.arange(self.shape[0] * self.shape[1] + 1))

    def rows_near(self, frame: _FaceFrame, behind: float, ahead: float) -> np.ndarray:
        """Indices, ascending, of a superset of the points with ``u`` in [0, length] and ``w`` in
        [-behind, ahead]: those of the cells that this rectangle may touch (a slanted wall's bounding box
        would hold several times its points). Ascending rows keep every later sum in the order of the
        whole cloud, so the results are those of a scan of all points."""
        corners = np.array([frame.world(u, w) for u in (0.0, frame.face.length) for w in (-behind, ahead)])
        lo = np.maximum(np.floor((corners.min(axis=0) - self.origin) / self.cell).astype(np.int64), 0)
        hi = np.minimum(np.floor((corners.max(axis=0) - self.origin) / self.cell).astype(np.int64),
                        np.array(self.shape) - 1)  # fmt: skip
        if (lo > hi).any():
            return np.zeros(0, dtype=np.int64)
        x, y = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
        u, w = frame.uw(self.origin + (np.stack([x.ravel(), y.ravel()], axis=1) + 0.5) * self.cell)
        reach = self.cell * np.sqrt(0.5)  # a cell touches the rectangle only if its centre is this close
        touching = (u >= -reach) & (u <= frame.face.length + reach) & (w >= -behind - reach) & (w <= ahead + reach)
        keys = (y.ravel() * self.shape[0] + x.ravel())[touching]
        first, last = self.starts[keys], self.starts[keys + 1]
        sizes = last - first
        # the concatenated ranges [first, last) of every touching cell, without a Python loop
        offsets = np.repeat(first - np.cumsum(sizes) + sizes, sizes) + np.arange(int(sizes.sum()))
        return np.sort(self.order[offsets])


def _wall_lines(faces: list[WallFace]) -> list[WallFace]:
    """The faces joined per plane and facing, spanning all of them and ``_LINE_EXTENSION_M`` beyond.

    The preprocess cuts a face where its analysis points stop, and the wall beside a window or a door
    is often too small a region to be a plane of its own: the opening then falls between two faces of
    one plane, or just past a face's end. Its points are still there in the fine cloud."""
    lines: list[tuple[WallFace, float, float]] = []  # (first face, u from, u to) in the first face's frame
    # Every line's frame, as arrays: a vectorised first pass over all lines picks the few that may take
    # a face (a whole floor has hundreds of lines and faces), and the exact test below decides.
    origins, normals = np.zeros((len(faces), 2)), np.zeros((len(faces), 2))
    slack = 1e-9
    for face in sorted(faces, key=lambda f: -f.length):
        frame = _FaceFrame.of(face)
        ends = np.array([face.start, face.end])
        n = len(lines)
        near = normals[:n] @ frame.normal >= _SAME_PLANE_COS - slack
        for end in ends:
            near &= np.abs(np.einsum("kd,kd->k", end - origins[:n], normals[:n])) <= _SAME_PLANE_OFFSET_M + slack
        for k in np.flatnonzero(near):
            first, lo, hi = lines[k]
            reference = _FaceFrame.of(first)
            if reference.normal @ frame.normal < _SAME_PLANE_COS:
                continue
            u, w = reference.uw(ends)
            if np.abs(w).max() <= _SAME_PLANE_OFFSET_M:
                lines[k] = (first, min(lo, u.min()), max(hi, u.max()))
                break
        else:
            origins[n], normals[n] = frame.origin, frame.normal
            lines.append((face, 0.0, face.length))
    out = []
    for first, lo, hi in lines:
        frame = _FaceFrame.of(first)
        start, end = frame.world(lo - _LINE_EXTENSION_M), frame.world(hi + _LINE_EXTENSION_M)
        out.append(WallFace(_pair(start), _pair(end), first.normal, first.z_min, first.z_max, first.points))
    return out


@dataclass(frozen=True)
class _Points:
    u: np.ndarray
    z: np.ndarray
    depth: np.ndarray | None = None  # metres behind the face

    def inside(self, u0: float, u1: float, z0: float, z1: float) -> np.ndarray:
        return (self.u >= u0) & (self.u < u1) & (self.z >= z0) & (self.z < z1)

    def count(self, u0: float, u1: float, z0: float, z1: float) -> int:
        return int(self.inside(u0, u1, z0, z1).sum())


class _FaceScan:
    """One wall line's points, split by where they lie from its plane, and the tests of the module note."""

    def __init__(self, index: int, frame: _FaceFrame, xy: np.ndarray, z: np.ndarray, height: float, tolerance: float):
        self.index, self.frame, self.length = index, frame, frame.face.length
        self.z_top = height - _CEILING_CLEARANCE_M
        u, w = frame.uw(xy)
        near = (u >= 0) & (u <= self.length) & (w >= -_DEPTH_M) & (w <= _FRONT_M[1])
        u, w, z = u[near], w[near], z[near]
        in_height = (z >= _FLOOR_CLEARANCE_M) & (z <= self.z_top)
        self.face = _Points(u[(np.abs(w) <= tolerance) & in_height], z[(np.abs(w) <= tolerance) & in_height])
        # Edges are measured on the points in front of the plane only: behind it, the reveals (jambs,
        # lintel, sill) add points exactly at the edges, which would pull each edge into the gap.
        front_half = (w >= 0) & (w <= tolerance) & in_height
        self.edges = _Points(u[front_half], z[front_half])
        back = (w < -tolerance) & (w >= -_DEPTH_M)
        self.behind = _Points(u[back], z[back], -w[back])
        close = (w >= _FRONT_M[0]) & (w <= _FRONT_M[1]) & in_height
        self.close = _Points(u[close], z[close])
        self.cols = max(1, int(self.length / _CELL_M))
        self.rows = max(1, int((self.z_top - _FLOOR_CLEARANCE_M) / _CELL_M))
        self.counts = self._grid(self.face)
        self.hidden = ndimage.uniform_filter(self._grid(self.close), size=3, mode="constant") * 9 >= _HIDDEN_POINTS
        self.local = _local_density(self.counts)
        seen = self.local[self.local > 0]
        self.density = float(np.median(seen)) / _CELL_M**2 if len(seen) else 0.0  # points per square metre

    def _grid(self, points: _Points) -> np.ndarray:
        counts, _, _ = np.histogram2d(
            points.u, points.z, bins=(self.cols, self.rows), range=((0, self.length), (_FLOOR_CLEARANCE_M, self.z_top))
        )
        return counts

    def gaps(self) -> list[_Gap]:
        if self.length < _MIN_WIDTH_M + 2 * _FRAME_M or self.density <= 0:
            return []
        empty = _empty_cells(self.counts, self.local) & ~self.hidden
        # an opening breaks the thin bridges of missing points that join a gap to the unseen areas around it
        empty = ndimage.binary_fill_holes(ndimage.binary_opening(empty, structure=np.ones((3, 3))))
        labels, _ = ndimage.label(empty)
        gaps = []
        for component, (su, sz) in enumerate(ndimage.find_objects(labels), start=1):
            mask = labels[su, sz] == component
            gap = None
            # as a whole, a gap that is no rectangle, or is open to the ceiling (missing coverage: glass,
            # a mirror), is no opening
            if mask.mean() >= _MIN_FILL_SHARE and sz.stop < self.rows:
                gap = self._cells_opening(su.start, su.stop, sz.start, sz.stop)
            if gap is None:
                # An opening beside an unseen stretch of wall (a shadow next to a window, a patch
                # the scan missed) is one component with it: the opening is its largest rectangle.
                i0, i1, j0, j1 = _largest_rectangle(mask)
                if (i1 - i0, j1 - j0) != mask.shape and sz.start + j1 < self.rows:
                    gap = self._cells_opening(su.start + i0, su.start + i1, sz.start + j0, sz.start + j1)
            if gap is not None:
                gaps.append(gap)
        return gaps

    def _cells_opening(self, i0: int, i1: int, j0: int, j1: int) -> _Gap | None:
        """The opening, if any, in the empty cells [i0, i1) along and [j0, j1) up."""
        # the empty test shrank the gap by a cell or more on each side: the edges are measured anyway
        u0, u1 = (i0 - 1) * _CELL_M, (i1 + 1) * _CELL_M
        b, t = _FLOOR_CLEARANCE_M + (j0 - 1) * _CELL_M, _FLOOR_CLEARANCE_M + (j1 + 1) * _CELL_M
        return self._opening(u0, u1, b, t, reaches_floor=j0 == 0)

    def _opening(self, u0, u1, b, t, reaches_floor: bool) -> _Gap | None:
        measured = self._measured(u0, u1, b, t, reaches_floor)
        if measured is None:
            return None
        u0, u1, b, t = measured
        if u1 - u0 < _MIN_WIDTH_M or t - b < _MIN_HEIGHT_M or not self._rectangular(u0, u1, b, t):
            return None
        if not self._framed(u0, u1, b, t, reaches_floor):
            return None
        if self._solid_behind(u0, u1, b, t):
            return None
        if t < _MIN_HEAD_M and (reaches_floor or not self._lintel_hidden(u0, u1, t)):
            return None  # a low gap: the wall behind a sofa, a table or a bed, unseen under its top
        depth = self._reveal_depth(u0, u1, b, t, reaches_floor)
        # Seen through: a door shows the floor beyond it or its reveals, a window its reveals. A gap from
        # the floor with reveals but no floor beyond is a door too (the entrance, or a next room the
        # scanner saw at too shallow an angle), not a window whose lower wall the scan missed: windows
        # have a sill, and under it the wall is either seen or hidden by furniture, not empty.
        if reaches_floor and (depth is not None or self._floor_beyond(u0, u1)):
            return _Gap(self.index, "door", u0, u1, b, t, depth)
        if reaches_floor or depth is None:
            return None  # nothing seen through it: a shadow, or a patch the scan missed
        return _Gap(self.index, "window", u0, u1, b, t, depth)

    def _measured(self, u0, u1, b, t, reaches_floor: bool):
        """The gap's edges measured on the points across each rough edge (see :func:`_edge`)."""
        inner_b, inner_t = max(b, _FLOOR_CLEARANCE_M) + _CELL_M, t - _CELL_M
        if inner_t - inner_b < _CELL_M or u1 - u0 < 2 * _CELL_M:
            return None
        along = self.edges.u[self.edges.inside(-1, self.length + 1, inner_b, inner_t)]
        left, right = _edge(along, u0, -1.0, 0.0, self.length), _edge(along, u1, 1.0, 0.0, self.length)
        if right - left < 3 * _CELL_M:
            return None
        up = self.edges.z[self.edges.inside(left + _CELL_M, right - _CELL_M, -1, self.z_top + 1)]
        head = _edge(up, t, 1.0, _FLOOR_CLEARANCE_M, self.z_top)
        if reaches_floor:
            return left, right, 0.0, head
        sill = _edge(up, b, -1.0, _FLOOR_CLEARANCE_M, self.z_top)
        if self._hidden_fraction(left, right, max(_FLOOR_CLEARANCE_M, b - _FRAME_M), b) >= 0.5:
            sill = b  # furniture hides the wall under the gap: the sill lies at or below its top
        return left, right, sill, head

    def _rectangular(self, u0, u1, b, t) -> bool:
        """The measured rectangle holds (almost) no wall point: a door or a window is a rectangle, while a
        round hole in the coverage (a glossy patch, clutter the scan dropped) leaves wall in its corners."""
        z0, z1 = max(b, _FLOOR_CLEARANCE_M) + _CELL_M, t - _CELL_M
        area = max(u1 - u0 - 2 * _CELL_M, 0.0) * max(z1 - z0, 0.0)
        return self.face.count(u0 + _CELL_M, u1 - _CELL_M, z0, z1) <= _EMPTY_INSIDE_SHARE * self.density * area

    def _framed(self, u0, u1, b, t, reaches_floor: bool) -> bool:
        """Wall seen above, on both sides and (for a window) below the gap, on the same plane; beside and
        below it, and above a window, furniture in front may hide the wall instead (a window over a desk,
        a kitchen window behind wall cabinets). A strip is seen when most of its 10 cm pieces hold a wall
        point (under a window, some of them): the wall just under a ceiling, seen at a grazing angle, is
        sparse, but an open stretch up to the ceiling has no point at all."""
        z0 = max(b, _FLOOR_CLEARANCE_M)
        # the lintel must be seen, unless something hangs in front of it (a window behind wall cabinets)
        strips = [(u0, u1, t, min(self.z_top, t + _FRAME_M), not reaches_floor, _FRAME_SEEN_SHARE)]
        strips += [(max(0.0, u0 - _FRAME_M), u0, z0, t, True, _FRAME_SEEN_SHARE)]
        strips += [(u1, min(self.length, u1 + _FRAME_M), z0, t, True, _FRAME_SEEN_SHARE)]
        if not reaches_floor:
            strips.append((u0, u1, max(_FLOOR_CLEARANCE_M, b - _FRAME_M), b, True, _SILL_SEEN_SHARE))
        for s_u0, s_u1, s_z0, s_z1, may_hide, seen in strips:
            if (s_u1 - s_u0) * (s_z1 - s_z0) < 0.25 * _CELL_M**2:
                return False
            if self._coverage(s_u0, s_u1, s_z0, s_z1) >= seen:
                continue
            if not (may_hide and self._hidden_fraction(s_u0, s_u1, s_z0, s_z1) >= 0.5):
                return False
        return True

    def _lintel_hidden(self, u0, u1, t) -> bool:
        """Furniture hangs in front of the wall above the gap: the head lies at or above its bottom."""
        return self._hidden_fraction(u0, u1, t, min(self.z_top, t + _FRAME_M)) >= 0.5

    def _coverage(self, u0, u1, z0, z1) -> float:
        """The fraction of a strip's ``_PIECE_M`` pieces, along its longer side, that hold a wall point."""
        along_u = u1 - u0 >= z1 - z0
        lo, hi = (u0, u1) if along_u else (z0, z1)
        pieces = max(1, int(round((hi - lo) / _PIECE_M)))
        inside = self.face.inside(u0, u1, z0, z1)
        values = self.face.u[inside] if along_u else self.face.z[inside]
        counts, _ = np.histogram(values, bins=pieces, range=(lo, hi))
        return float((counts > 0).mean())

    def _hidden_fraction(self, u0, u1, z0, z1) -> float:
        i0, i1 = int(np.clip(u0 / _CELL_M, 0, self.cols - 1)), int(np.clip(np.ceil(u1 / _CELL_M), 1, self.cols))
        j0 = int(np.clip((z0 - _FLOOR_CLEARANCE_M) / _CELL_M, 0, self.rows - 1))
        j1 = int(np.clip(np.ceil((z1 - _FLOOR_CLEARANCE_M) / _CELL_M), j0 + 1, self.rows))
        return float(self.hidden[i0:i1, j0:j1].mean()) if i1 > i0 else 0.0

    def _interior(self, u0, u1, b, t) -> tuple[float, float, float, float]:
        return u0 + _RIM_M, u1 - _RIM_M, max(b, _FLOOR_CLEARANCE_M) + _RIM_M, t - _RIM_M

    def _solid_behind(self, u0, u1, b, t) -> bool:
        """A surface within a wall thickness behind the gap: the wall's other face, seen from the other
        side where this face was shadowed (a window pane or blind is much sparser)."""
        i_u0, i_u1, i_z0, i_z1 = self._interior(u0, u1, b, t)
        area = max(i_u1 - i_u0, 0.0) * max(i_z1 - i_z0, 0.0)
        return self.behind.count(i_u0, i_u1, i_z0, i_z1) > _SOLID_SHARE * self.density * area

    def _reveal_depth(self, u0, u1, b, t, reaches_floor: bool) -> float | None:
        """The wall's thickness seen in the gap's rim (jambs, lintel underside, sill top): the depth of
        the reveal points, or None when there are too few of them."""
        z0 = max(b, _FLOOR_CLEARANCE_M)
        i_u0, i_u1, i_z0, i_z1 = self._interior(u0, u1, b, t)
        interior = self.behind.inside(i_u0, i_u1, i_z0, i_z1)
        below = 0 if reaches_floor else _RIM_M
        rim = self.behind.inside(u0 - _RIM_M, u1 + _RIM_M, z0 - below, t + _RIM_M) & ~interior
        rim_length = 2 * (t - z0) + (u1 - u0) * (1 if reaches_floor else 2)
        if rim.sum() < max(_MIN_REVEAL_POINTS, _MIN_REVEAL * self.density * _RIM_M * rim_length):
            return None
        # reveals crowd the rim; a surface behind the gap (the wall's other face) spreads over all of it
        interior_area = max(i_u1 - i_u0, _CELL_M) * max(i_z1 - i_z0, _CELL_M)
        if rim.sum() / (2 * _RIM_M * rim_length) < _RIM_CONTRAST * interior.sum() / interior_area:
            return None
        return float(np.quantile(self.behind.depth[rim], 0.9))

    def _floor_beyond(self, u0, u1) -> bool:
        """The floor seen through a door: points at floor level behind the face plane, inside the gap."""
        floor = self.behind.inside(u0 + _RIM_M, u1 - _RIM_M, -1.0, _FLOOR_CLEARANCE_M)
        return int(floor.sum()) >= _MIN_REVEAL_POINTS


def _largest_rectangle(mask: np.ndarray) -> tuple[int, int, int, int]:
    """The largest all-true rectangle of ``mask`` as (i0, i1, j0, j1), half-open (the histogram method
    along the first axis)."""
    best, best_area = (0, 0, 0, 0), 0
    heights = np.zeros(mask.shape[1], dtype=np.int64)
    for i in range(mask.shape[0]):
        heights = np.where(mask[i], heights + 1, 0)
        stack: list[int] = []
        for j in range(len(heights) + 1):
            h = heights[j] if j < len(heights) else 0
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = int(heights[top]) * (j - left)
                if area > best_area:
                    best_area, best = area, (i + 1 - int(heights[top]), i + 1, left, j)
            stack.append(j)
    return best


def _local_density(counts: np.ndarray) -> np.ndarray:
    """Per cell, the points per cell of the densest 7-cell box within ``_LOCAL_M`` metres: the wall's own
    density beside or above a gap, which varies along a face by a factor of ten (distance, incidence)."""
    sums = ndimage.uniform_filter(counts, size=7, mode="constant") * 49
    return ndimage.maximum_filter(sums, size=(int(_LOCAL_M[0] / _CELL_M) | 1, int(_LOCAL_M[1] / _CELL_M) | 1)) / 49


def _empty_cells(counts: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Cells where the wall is missing: no point in the smallest box around the cell (3, 5 or 7 cells
    wide) that the local density would fill with ``_EXPECTED_IN_BOX`` points. Where even the 7-cell box
    would stay nearly empty, the cell tells nothing and is not empty (the later hole filling takes it
    when empty cells enclose it, as in the middle of a wide window)."""
    empty = np.zeros(counts.shape, dtype=bool)
    decided = np.zeros(counts.shape, dtype=bool)
    for k in (3, 5, 7):
        here = ~decided & (local * k * k >= _EXPECTED_IN_BOX)
        empty |= here & (ndimage.uniform_filter(counts, size=k, mode="nearest") * k * k < 0.5)
        decided |= here
    return empty


def _edge(values: np.ndarray, rough: float, solid_side: float, lo: float, hi: float) -> float:
    """Where the solid on ``solid_side`` (-1: below ``rough``, +1: above) stops: the change point of the point
    counts in fine bins across the rough edge (the split that best explains them as a denser side and an
    emptier one). Only ``_EDGE_WINDOW_M`` metres either side count, so that furniture hiding some of the
    wall further away does not move the edge, as it would move an estimate from the wall's density."""
    a, c = max(lo, rough - _EDGE_WINDOW_M), min(hi, rough + _EDGE_WINDOW_M)
    bins = max(2, int(round((c - a) / _EDGE_BIN_M)))
    counts, _ = np.histogram(values, bins=bins, range=(a, c))
    if solid_side > 0:
        counts = counts[::-1]
    total = np.cumsum(counts, dtype=np.float64)
    squares = np.cumsum(counts.astype(np.float64) ** 2)
    k = np.arange(1, bins)  # solid bins before the split
    left_mean, right_mean = total[k - 1] / k, (total[-1] - total[k - 1]) / (bins - k)
    cost = (squares[k - 1] - k * left_mean**2) + (squares[-1] - squares[k - 1] - (bins - k) * right_mean**2)
    cost[left_mean <= right_mean] = np.inf
    if not np.isfinite(cost).any():
        return float(np.clip(rough, a, c))
    split = int(k[np.argmin(cost)]) * (c - a) / bins
    return float(a + split if solid_side < 0 else c - split)


def _merged(gaps: list[_Gap], frames: list[_FaceFrame]) -> list[Opening]:
    """One opening per gap, or per group of gaps that are one opening: seen on the two faces of a wall,
    or twice on one face (the preprocess can split a wall's points between two coincident planes)."""
    groups: list[list[int]] = []
    for i, gap in enumerate(gaps):
        frame = frames[gap.face]
        group = next((g for g in groups if _same_opening(gaps[g[0]], frames[gaps[g[0]].face], gap, frame)), None)
        if group is None:
            groups.append([i])
        else:
            group.append(i)
    depths = [g.depth for g in gaps if g.depth is not None]
    typical = float(np.clip(np.median(depths), *_THICKNESS_M)) if depths else 0.0
    return [_opening([gaps[i] for i in group], frames, typical) for group in groups]


def _opening(group: list[_Gap], frames: list[_FaceFrame], typical_thickness: float) -> Opening:
    """The opening a group of gaps measures, on the wall's centre line: midway between the outermost face
    planes it was seen on, or, seen on one plane, half the reveal depth behind it. The planes are told
    apart by where they lie, not by their facing, which the preprocess can get wrong for one face."""
    group = _front_gaps(group, frames)
    first = frames[group[0].face]
    ends, offsets = [], []
    for gap in group:
        frame = frames[gap.face]
        pair = sorted((frame.world(gap.u0), frame.world(gap.u1)), key=lambda p: float(p @ first.direction))
        ends.append([float((p - first.origin) @ first.direction) for p in pair])
        offsets.append(float((frame.origin - first.origin) @ first.normal))
    u0, u1 = np.mean(ends, axis=0)
    spread = max(offsets) - min(offsets)
    if spread > _SAME_FACE_OFFSET_M:  # both faces: the thickness is their distance
        thickness, middle = spread, (max(offsets) + min(offsets)) / 2
    else:
        depths = [g.depth for g in group if g.depth is not None]
        thickness = float(np.clip(np.mean(depths), *_THICKNESS_M)) if depths else typical_thickness
        middle = float(np.mean(offsets)) - thickness / 2  # behind the face: the room is on its normal's side
    a, b = first.world(u0, middle), first.world(u1, middle)
    doors = [g for g in group if g.kind == "door"]
    kind = "door" if doors else "window"
    sill = 0.0 if doors else float(np.mean([g.sill for g in group]))
    head = float(np.mean([g.head for g in (doors or group)]))
    faces = 2 if spread > _SAME_FACE_OFFSET_M else 1
    return Opening(kind, _pair(a), _pair(b), _pair(first.normal), float(thickness), sill, head, faces)


def _front_gaps(group: list[_Gap], frames: list[_FaceFrame]) -> list[_Gap]:
    """The gaps not on a plane that lies behind another facing the same way: such a plane is inside the
    wall (a window's glass, a blind, dense enough to be a plane), and its gap measures the pane, not the
    opening. A door has no pane: its planes are the wall's faces, whichever way the preprocess made them
    face."""
    if any(gap.kind == "door" for gap in group):
        return group

    def behind(gap: _Gap) -> bool:
        frame = frames[gap.face]
        return any(
            frames[other.face].normal @ frame.normal >= _PARALLEL_COS
            and (frames[other.face].origin - frame.origin) @ frame.normal > _SAME_FACE_OFFSET_M
            for other in group
        )

    return [gap for gap in group if not behind(gap)] or group


def _same_opening(a: _Gap, frame_a: _FaceFrame, b: _Gap, frame_b: _FaceFrame) -> bool:
    """Gaps whose intervals overlap by half, on parallel planes at most a wall's thickness apart: the same
    opening seen from both faces of a wall, or twice on one face (the preprocess can split a wall's points
    between two coincident planes). Their kinds may differ: one side may not see the floor beyond."""
    if abs(float(frame_a.normal @ frame_b.normal)) < _PARALLEL_COS:
        return False
    u, w = frame_a.uw(np.array([frame_b.world(b.u0), frame_b.world(b.u1)]))
    if abs(w.mean()) > _PAIR_DISTANCE_M:
        return False
    overlap = min(a.u1, u.max()) - max(a.u0, u.min())
    return overlap >= 0.5 * min(a.u1 - a.u0, b.u1 - b.u0)


def _pair(xy) -> tuple[float, float]:
    return (float(xy[0]), float(xy[1]))
