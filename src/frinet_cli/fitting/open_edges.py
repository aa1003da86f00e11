"""Open room edges moved to where the scan stops seeing the room.

Where no wall supports a network room's edge (a room open to a larger space, a wall the scan missed), the
network guesses where the room ends, and two scans of one room guess differently: one real scan's room
runs a metre past the last ceiling it saw, the other's stops two metres short of it. The footprint (floor
and ceiling both seen) still shows the room's extent there: the ceiling steps down or ends.

Each open edge moves along its normal to the footprint's edge in front of or behind it, the offset where
the footprint covers half the edge, when that lies between ``open_edge_min_shift_m`` and
``open_edge_shift_m`` away. Closer, the network's line is as good as the mask's pixels (a missing wall
keeps the network's line). An open plan, whose footprint runs on past the network's line, keeps it too,
as does an edge that would move over another network room (two rooms with an open boundary) or across a
full-height wall face. Corners are re-cut as the crossings of the moved edge lines with their
neighbours', so a rectangle stays a rectangle.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import Polygon
from shapely.geometry.polygon import orient

from frinet_cli.core.evidence import WallFace
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.arrangement import WallLine, edge_supported
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.simplify import crossing


def open_edges_to_footprint(
    rooms: list[Polygon], lines: list[WallLine], faces: list[WallFace], footprint: np.ndarray,
    transform: ImageTransform, config: FitConfig,
) -> list[Polygon]:  # fmt: skip
    """``rooms`` with each edge that no wall supports moved onto the footprint's edge (see the module)."""
    if config.open_edge_shift_m <= 0 or not footprint.any():
        return list(rooms)
    spans = [f.z_max - f.z_min for f in faces]
    tallest = max(spans, default=0.0)
    walls = [shapely.LineString([f.start, f.end]) for f, span in zip(faces, spans)
             if tallest == 0 or span >= config.tall_face_fraction * tallest]  # fmt: skip
    blockers = shapely.STRtree(walls)
    return [
        _moved(room, _Others(rooms, index), blockers, lines, footprint, transform, config)
        for index, room in enumerate(rooms)
    ]


class _Others:
    """The union of every room but one, made only when an outward move needs it (most edges lie on
    walls or stay where they are)."""

    def __init__(self, rooms: list[Polygon], index: int):
        self.rooms, self.index, self.union = rooms, index, None

    def __call__(self):
        if self.union is None:
            self.union = shapely.union_all([other for k, other in enumerate(self.rooms) if k != self.index])
        return self.union


def _moved(room: Polygon, others: _Others, blockers, lines, footprint: np.ndarray, transform: ImageTransform,
           config: FitConfig) -> Polygon:
    ring = np.asarray(orient(room, 1.0).exterior.coords)[:-1]
    if len(ring) < 3:
        return room
    edge_lines, moved = [], False
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            return room
        unit = (b - a) / length
        inward = np.array([-unit[1], unit[0]])
        shift = 0.0
        if length >= config.open_edge_min_m and not edge_supported(a, b, inward, lines, config):
            shift = _footprint_edge(a, b, -inward, footprint, transform, config)
            if abs(shift) < config.open_edge_min_shift_m:
                shift = 0.0  # the mask's edge holds a wall's thickness and a pixel: no better than the network
            elif _sweeps(a, b, -shift * inward, others() if shift > 0 else None, blockers, config):
                shift = 0.0  # across a wall, or into the next room: the two share an open boundary
        moved |= shift != 0.0
        edge_lines.append((a - shift * inward, unit))  # shift > 0: outwards
    if not moved:
        return room
    corners = [crossing(p, u, q, v) for (p, u), (q, v) in zip([edge_lines[-1], *edge_lines[:-1]], edge_lines)]
    if any(corner is None for corner in corners):
        return room
    result = Polygon(np.array(corners, dtype=np.float64))
    if not result.is_valid or result.area < 0.5 * room.area or shapely.get_num_coordinates(result) != len(ring) + 1:
        return room
    return result


def _sweeps(a: np.ndarray, b: np.ndarray, offset: np.ndarray, others, blockers, config: FitConfig) -> bool:
    """Whether moving the edge a-b by ``offset`` would sweep over another network room (``others``, when
    given) or across a full-height wall face (its ends left out: the walls beside the edge touch it)."""
    swept = Polygon([a, b, b + offset, a + offset])
    too_much = config.open_edge_swept_overlap * swept.area
    if others is not None and not others.is_empty and swept.intersection(others).area > too_much:
        return True
    trim = config.open_edge_trim
    lo, hi = a + trim * (b - a), a + (1 - trim) * (b - a)
    inner = Polygon([lo, hi, hi + offset, lo + offset])
    return len(blockers.query(inner, predicate="intersects")) > 0


def _footprint_edge(a: np.ndarray, b: np.ndarray, outward: np.ndarray, footprint: np.ndarray,
                    transform: ImageTransform, config: FitConfig) -> float:
    """The offset (metres, > 0 outwards) of the footprint's edge from the edge a-b: the first offset,
    stepping away from the edge, where the footprint's cover of the edge crosses one half; 0 when there
    is none within ``open_edge_shift_m``."""
    max_shift, trim = config.open_edge_shift_m, config.open_edge_trim
    step = 0.5 * transform.metres_per_pixel
    count = max(2, int(np.linalg.norm(b - a) / step))
    along = a + np.linspace(trim, 1 - trim, count)[:, None] * (b - a)
    height, width = footprint.shape

    def cover(offsets: np.ndarray) -> np.ndarray:
        """The footprint's cover of the edge moved by each offset (all offsets in one pass)."""
        points = along[None] + offsets[:, None, None] * outward
        px = np.rint(transform.world_to_pixel(points.reshape(-1, 2))).astype(int)
        ok = (px[:, 0] >= 0) & (px[:, 0] < width) & (px[:, 1] >= 0) & (px[:, 1] < height)
        hit = np.zeros(len(px), dtype=bool)
        hit[ok] = footprint[px[ok, 1], px[ok, 0]]
        return hit.reshape(len(offsets), count).sum(axis=1) / count

    inside = cover(np.zeros(1))[0] >= 0.5
    direction = 1.0 if inside else -1.0  # inside the footprint: look outwards for its edge, else inwards
    offsets = direction * step * np.arange(1, int(max_shift / step) + 1)
    if not len(offsets):
        return 0.0
    crossed = np.flatnonzero((cover(offsets) >= 0.5) != inside)
    if not len(crossed):
        return 0.0
    offset = float(offsets[crossed[0]])
    return offset - direction * step / 2 if inside else offset
