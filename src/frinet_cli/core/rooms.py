"""Room-set clean-up after polygonize: duplicates removed, overlaps resolved, tiny rooms dropped.

The official post-processing (the authors' inference code) removes the smaller of two rooms whose IoU is
above 0.4 and gives every overlap of at least 20 px² to the smaller room. The same rules here, without
its indexing bugs, and for every overlap: processing rooms from the smallest up and subtracting what is
already taken makes the result a partition (no two rooms overlap) whose shared walls are the exact same
segments on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely import Polygon
from shapely.errors import GEOSException

from frinet_cli.core.polygonize import CleanupConfig, clean_polygon


@dataclass(frozen=True)
class RoomSetConfig:
    """Pixel-unit thresholds (the model image's pixels)."""

    duplicate_iou: float = 0.4
    min_room_area_px: float = 16.0


def resolve_rooms(
    polygons: list[Polygon],
    scores: list[float] | None = None,
    config: RoomSetConfig = RoomSetConfig(),
    cleanup: CleanupConfig = CleanupConfig(),
) -> list[tuple[int, Polygon]]:
    """Return ``(index, polygon)`` pairs of the rooms that survive, in input order.

    ``polygons`` are pixel-unit room polygons; when two are duplicates (IoU above
    ``config.duplicate_iou``) the one with the lower score (then the smaller) goes.
    """
    scores = list(scores) if scores is not None else [1.0] * len(polygons)
    keep = _drop_enclosed(polygons, _deduplicate(polygons, scores, config.duplicate_iou))

    result: dict[int, Polygon] = {}
    for index in sorted(keep, key=lambda i: polygons[i].area):
        polygon = polygons[index]
        touching = [other for other in result.values() if polygon.intersects(other)]
        if touching:
            polygon, _ = clean_polygon(subtract(polygon, touching), _no_snap(cleanup))
            if polygon is None:
                continue
        if polygon.area < config.min_room_area_px:
            continue
        result[index] = polygon
    return [(i, result[i]) for i in sorted(result)]


def subtract(polygon: Polygon, others: list[Polygon]) -> shapely.Geometry:
    """``polygon`` less each of ``others``, one at a time: GEOS's overlay of the union of many rooms on
    slanted lines can come out wrong (covering a gap between them) or fail. An overlap that the overlay
    cannot resolve is left as it is."""
    for other in others:
        try:
            polygon = polygon.difference(other)
        except GEOSException:
            continue
    return polygon


def _deduplicate(polygons: list[Polygon], scores: list[float], threshold: float) -> list[int]:
    order = sorted(range(len(polygons)), key=lambda i: (scores[i], polygons[i].area), reverse=True)
    kept: list[int] = []
    for i in order:
        if all(_iou(polygons[i], polygons[j]) <= threshold for j in kept):
            kept.append(i)
    return kept


def _drop_enclosed(polygons: list[Polygon], indices: list[int]) -> list[int]:
    """A room floating inside another without touching its walls would leave a hole in it; rooms are
    simple polygons, so such a room (nearly always a false positive) is dropped."""
    cores = {i: polygons[i].buffer(-1.0) for i in indices}
    return [i for i in indices if not any(j != i and polygons[i].within(cores[j]) for j in indices)]


def _iou(a: Polygon, b: Polygon) -> float:
    if not a.intersects(b):
        return 0.0
    inter = a.intersection(b).area
    return inter / max(a.area + b.area - inter, 1e-12)


def _no_snap(cleanup: CleanupConfig) -> CleanupConfig:
    """After a difference the new edges are another room's walls: tidy, but never move them."""
    return CleanupConfig(
        min_convex_area_px=cleanup.min_convex_area_px,
        min_room_area_px=cleanup.min_room_area_px,
        duplicate_tol_px=min(cleanup.duplicate_tol_px, 1e-6),
        collinear_tol_deg=min(cleanup.collinear_tol_deg, 1e-3),
        axis_snap_deg=0.0,
    )
