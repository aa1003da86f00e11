"""Walls that left no face: the thin unseen strip a wall leaves in the scanned floor.

A wall whose both faces are missing from a scan (glass, a side the scanner never faced) still shows:
the floor on either side was scanned up to it, and under it there is no floor. Averaged along the wall,
the free-space mask has a valley a wall's thickness wide there, with well seen floor on both sides, and
nothing else was seen there either (no ceiling: the wall reached it). A scanner's shadow across the
floor has its ceiling seen, and is no wall.
Each such strip gives the two faces it implies, one looking into each room, in the image's axes (the
preprocess turns the image to the walls' main directions).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from frinet_cli.core.evidence import WallFace
from frinet_cli.core.transform import ImageTransform

_MAX_WIDTH_M = 0.4  # the thickest wall, and then some
_VALLEY = 0.3  # at most this much of the floor seen along a strip...
_FLOOR = 0.7  # ...and at least this much just beside it, on both sides...
_UNSEEN = 0.5  # ...and at most this much of anything (ceiling, clutter) seen over the strip


def floor_gap_faces(free: np.ndarray, footprint: np.ndarray, seen: np.ndarray | None, transform: ImageTransform,
                    min_length_m: float) -> list[WallFace]:
    """The faces of the walls whose strips cross the seen floor, in world metres (none without a
    ``seen`` mask: a shadow could not be told from a wall)."""
    if seen is None:
        return []
    px = transform.metres_per_pixel
    max_width = max(1, int(np.ceil(_MAX_WIDTH_M / px)))
    window = max(2, int(np.ceil(min_length_m / 2 / px)))  # the average along a strip: half its least length
    faces = []
    for axis in (0, 1):  # 0: strips down the image's columns, 1: along its rows
        grid, inside, anything = (free, footprint, seen) if axis == 0 else (free.T, footprint.T, seen.T)
        for lo, hi, start, end in _strips(grid, inside, anything, max_width, window):
            middle = (start + end) / 2
            for edge, step in ((lo - 0.5, -1.0), (hi + 0.5, 1.0)):  # pixel edges of the strip, outwards
                pixel = np.array([[edge, start - 0.5], [edge, end + 0.5], [edge + step, middle]])
                world = transform.pixel_to_world(pixel if axis == 0 else pixel[:, ::-1])
                along = world[1] - world[0]
                normal = world[2] - (world[0] + world[1]) / 2
                normal -= along * (normal @ along) / (along @ along)
                normal /= np.linalg.norm(normal)
                faces.append(WallFace(tuple(world[0]), tuple(world[1]), tuple(normal), 0.0, 0.0, 0))
    return faces


def _strips(free: np.ndarray, inside: np.ndarray, seen: np.ndarray, max_width: int, window: int):
    """(lo, hi, start, end) in pixels of the strips that run down the columns."""
    height, _ = free.shape
    anything = ndimage.uniform_filter1d(seen.astype(np.float64), size=window, axis=0, mode="constant")
    floor = ndimage.uniform_filter1d(free.astype(np.float64), size=window, axis=0, mode="constant")
    held = ndimage.uniform_filter1d(inside.astype(np.float64), size=window, axis=0, mode="constant")
    left, right = np.zeros_like(floor), np.zeros_like(floor)  # the best seen floor within a wall's width
    for k in range(1, max_width + 2):
        left[:, k:] = np.maximum(left[:, k:], floor[:, :-k])
        right[:, :-k] = np.maximum(right[:, :-k], floor[:, k:])
    valley = (floor <= _VALLEY) & (anything <= _UNSEEN) & (left >= _FLOOR) & (right >= _FLOOR) & (held >= 0.9)
    labels, _ = ndimage.label(valley)
    for index, (rows, cols) in enumerate(ndimage.find_objects(labels), start=1):
        if rows.stop - rows.start < window or cols.stop - cols.start > max_width:
            continue  # a valley a window long is a strip of two windows: the average spans one
        columns = np.flatnonzero((labels[rows, cols] == index).any(axis=0))
        half = window // 2
        start, end = max(rows.start - half, 0), min(rows.stop - 1 + half, height - 1)
        yield cols.start + int(columns[0]), cols.start + int(columns[-1]), start, end
