"""The building's footprint as a room, for scans whose walls enclose nothing.

A single room whose walls were mostly not scanned (glass, a side never faced) gives the arrangement no
closed cell, and a network that saw no room there leaves the plan empty. The footprint (floor and
ceiling both seen) still outlines the room to a pixel: its largest connected part becomes the room.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy import ndimage
from shapely import Polygon, box
from shapely.geometry.polygon import orient

from frinet_cli.core.evidence import WallFace
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.simplify import cross, crossing, simplify_outline


def footprint_room(footprint: np.ndarray, transform: ImageTransform, faces: list[WallFace],
                   config: FitConfig) -> Polygon | None:  # fmt: skip
    """The largest connected part of ``footprint`` (image pixels) as a polygon in world metres, without
    the thin spikes the mask sends out along wall lines (``footprint_spike_m``) and without its staircase,
    each edge moved onto the wall face that runs along it (the mask may hold the wall's thickness); None
    when that part is smaller than ``scan_room_min_area_m2``."""
    min_area_m2 = config.scan_room_min_area_m2
    radius = max(1, round(config.footprint_spike_m / transform.metres_per_pixel))
    # a square element keeps a rectangle's corners square (the image is turned to the walls' axes)
    opened = ndimage.binary_opening(footprint, structure=np.ones((2 * radius + 1,) * 2, bool))
    labels, count = ndimage.label(opened)
    if count == 0:
        return None
    sizes = np.bincount(labels.ravel())[1:]
    part = labels == 1 + int(np.argmax(sizes))
    pixel = _pixel_outline(part)
    if pixel is None:
        return None
    world = Polygon(transform.pixel_to_world(np.asarray(pixel.exterior.coords)))
    if not world.is_valid or world.area < min_area_m2:
        return None
    # about a pixel's staircase: what the rasterised mask adds to a straight wall
    smooth = world.simplify(1.5 * transform.metres_per_pixel, preserve_topology=True)
    smooth = simplify_outline(Polygon(smooth.exterior), config)
    snapped = _onto_faces(smooth, faces, config)
    if snapped is not None and snapped.is_valid and abs(snapped.area - smooth.area) < 0.2 * smooth.area:
        smooth = snapped
    return smooth if smooth.is_valid and smooth.area >= min_area_m2 else None


def _onto_faces(polygon: Polygon, faces: list[WallFace], config: FitConfig) -> Polygon | None:
    """Each edge of ``polygon`` on the line of the face that runs along it (``footprint_snap_*``), corners
    re-cut as the crossings of consecutive edge lines (edges without a face keep their own line)."""
    snap_sin = np.sin(np.radians(config.footprint_snap_angle_deg))
    ring = np.asarray(orient(polygon, 1.0).exterior.coords)[:-1]
    lines = []  # (point, unit direction) per edge
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        length = float(np.linalg.norm(b - a))
        unit = (b - a) / length
        best, best_overlap = (a, unit), 0.0
        for face in faces:
            start, end = np.asarray(face.start), np.asarray(face.end)
            along = end - start
            if np.linalg.norm(along) == 0 or abs(cross(unit, along / np.linalg.norm(along))) > snap_sin:
                continue
            normal = np.array([-unit[1], unit[0]])
            if abs((start - a) @ normal) > config.footprint_snap_m:
                continue
            lo, hi = sorted(((start - a) @ unit, (end - a) @ unit))
            overlap = max(0.0, min(hi, length) - max(lo, 0.0)) / length
            if overlap >= config.footprint_snap_overlap and overlap > best_overlap:
                best, best_overlap = (start, unit), overlap
        lines.append(best)
    corners = [crossing(p, u, q, v) for (p, u), (q, v) in zip([lines[-1], *lines[:-1]], lines)]
    if any(corner is None for corner in corners):
        return None
    return Polygon(np.array(corners, dtype=np.float64))


def _pixel_outline(mask: np.ndarray) -> Polygon | None:
    """The outer boundary of a connected mask, holes filled: the union of its pixels' squares (pixel
    centres at integer coordinates), one rectangle per run of a row."""
    rows = []
    for y in np.flatnonzero(mask.any(axis=1)):
        row = np.concatenate([[0], mask[y].astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(row))
        rows.extend(box(a - 0.5, y - 0.5, b - 0.5, y + 0.5) for a, b in zip(edges[::2], edges[1::2]))
    union = shapely.union_all(rows)
    if union.geom_type == "MultiPolygon":
        union = max(union.geoms, key=lambda g: g.area)
    return Polygon(union.exterior) if union.geom_type == "Polygon" and not union.is_empty else None
