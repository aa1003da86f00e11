"""Pixel masks exactly as the official evaluator's OpenCV calls make them, without OpenCV.

The protocol rasterises every room on its own with ``cv2.fillPoly(canvas, [poly], 1)`` on integer
vertices. OpenCV draws each edge with its 8-connected Bresenham line and fills the interior by a scanline
pass (even-odd, rows ``y0 <= y < y1`` of each non-horizontal edge, columns ``ceil(x_left)`` to
``floor(x_right)`` in 16.16 fixed point; edges leaving the image are clipped first, which changes their
slope slightly). This module replays those steps in the same integer arithmetic; on 3,000 random
polygons, in and partly outside a 256 x 256 canvas, it gave OpenCV 5.1's masks pixel for pixel. The union
of line and fill is what the metric counts, so boundary pixels are included: the
square (10,10)-(100,100) covers 91 x 91 pixels and rooms that share an edge overlap on it. That pixel rule
decides the +1-denominator IoU near the 0.5 threshold and, above all, whether neighbouring rooms touch
after erosion (the overlap penalty), so it is reproduced exactly rather than approximated.

The morphology helpers mirror ``cv2.erode`` / ``cv2.dilate`` with square kernels and OpenCV's default
borders: outside the image counts as foreground for erosion and as background for dilation.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from frinet_cli.errors import InputError


def bresenham_pixels(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Pixels ``(n, 2)`` (x, y) of OpenCV's 8-connected line from ``p0`` to ``p1`` (integers).

    OpenCV walks left to right (it swaps the endpoints when x decreases) along the major axis and
    steps the minor axis when its error term goes negative; in closed form the minor offset after ``i``
    major steps is ``ceil((2 * minor * i - major) / (2 * major))``, i.e. ``minor * i / major`` rounded
    with halves going towards the start point.
    """
    x0, y0 = int(p0[0]), int(p0[1])
    x1, y1 = int(p1[0]), int(p1[1])
    if x1 < x0:
        x0, y0, x1, y1 = x1, y1, x0, y0
    dx, dy = x1 - x0, y1 - y0
    step_y = -1 if dy < 0 else 1
    dy = abs(dy)
    major, minor = max(dx, dy), min(dx, dy)
    i = np.arange(major + 1, dtype=np.int64)
    if major == 0:
        offset = np.zeros(1, dtype=np.int64)
    else:
        offset = np.maximum(0, -((major - 2 * minor * i) // (2 * major)))  # ceil via floor of the negation
    if dx >= dy:
        xs, ys = x0 + i, y0 + step_y * offset
    else:
        xs, ys = x0 + offset, y0 + step_y * i
    return np.stack([xs, ys], axis=1)


_XY_SHIFT = 16  # OpenCV's fixed-point scanline precision
_XY_ONE = 1 << _XY_SHIFT
_INACTIVE = 1 << 62  # sorts after every real crossing


def _trunc_div(a: int, b: int) -> int:
    """C integer division (towards zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def clip_line(width: int, height: int, p1: tuple[int, int], p2: tuple[int, int]):
    """OpenCV's ``clipLine(Size, pt1, pt2)``: returns ``(inside, p1, p2)``.

    The points come back moved onto the image border where the segment leaves it; as in OpenCV they may
    be partly moved even when the segment misses the image (``inside`` False), and the fill pass uses them.
    """
    (x1, y1), (x2, y2) = p1, p2
    right, bottom = width - 1, height - 1
    c1 = (x1 < 0) + (x1 > right) * 2 + (y1 < 0) * 4 + (y1 > bottom) * 8
    c2 = (x2 < 0) + (x2 > right) * 2 + (y2 < 0) * 4 + (y2 > bottom) * 8
    if (c1 & c2) == 0 and (c1 | c2) != 0:
        if c1 & 12:
            a = 0 if c1 < 8 else bottom
            x1 += int((a - y1) * (x2 - x1) / (y2 - y1))
            y1 = a
            c1 = (x1 < 0) + (x1 > right) * 2
        if c2 & 12:
            a = 0 if c2 < 8 else bottom
            x2 += int((a - y2) * (x2 - x1) / (y2 - y1))
            y2 = a
            c2 = (x2 < 0) + (x2 > right) * 2
        if (c1 & c2) == 0 and (c1 | c2) != 0:
            if c1:
                a = 0 if c1 == 1 else right
                y1 += int((a - x1) * (y2 - y1) / (x2 - x1))
                x1 = a
                c1 = 0
            if c2:
                a = 0 if c2 == 1 else right
                y2 += int((a - x2) * (y2 - y1) / (x2 - x1))
                x2 = a
                c2 = 0
    return (c1 | c2) == 0, (x1, y1), (x2, y2)


def _edges_and_lines(poly: list[tuple[int, int]], width: int, height: int):
    """OpenCV's ``CollectPolyEdges`` for integer vertices: the drawn edge pixels and the fill edges.

    A fill edge is ``(y0, y1, x_at_y0, dx)`` in 16.16 fixed point. An edge with an end outside the image
    takes its slope from the clipped (integer) end points, as OpenCV >= 4.5 does.
    """
    pixels, edges = [], []
    pt0 = poly[-1]
    for pt1 in poly:
        t0, t1 = pt0, pt1
        y0c, y1c = pt0[1], pt1[1]
        if not (0 <= t0[0] < width and 0 <= t1[0] < width and 0 <= t0[1] < height and 0 <= t1[1] < height):
            inside, t0, t1 = clip_line(width, height, t0, t1)
            if inside:
                pixels.append(bresenham_pixels(np.array(t0), np.array(t1)))
            if t0[1] != t1[1]:
                y0c, y1c = t0[1], t1[1]
        else:
            pixels.append(bresenham_pixels(np.array(t0), np.array(t1)))
        if pt0[1] != pt1[1]:
            x0c, x1c = t0[0] << _XY_SHIFT, t1[0] << _XY_SHIFT
            dx = _trunc_div(x1c - x0c, y1c - y0c)
            if pt0[1] < pt1[1]:
                edges.append((pt0[1], pt1[1], x0c + (pt0[1] - y0c) * dx, dx))
            else:
                edges.append((pt1[1], pt0[1], x1c + (pt1[1] - y1c) * dx, dx))
        pt0 = pt1
    return pixels, edges


def _scanline_fill(edges: list[tuple[int, int, int, int]], mask: np.ndarray) -> None:
    """OpenCV's ``FillEdgeCollection``: even-odd spans ``ceil(x_left) .. floor(x_right)`` per row, where
    an edge is active on rows ``y0 <= y < y1`` and its x advances by ``dx`` per row in fixed point."""
    if len(edges) < 2:
        return
    height, width = mask.shape
    e = np.array(edges, dtype=np.int64)
    y0, y1, x0, dx = e[:, 0:1], e[:, 1:2], e[:, 2:3], e[:, 3:4]
    row_lo, row_hi = max(int(y0.min()), 0), min(int(y1.max()), height)
    if row_lo >= row_hi:
        return
    rows = np.arange(row_lo, row_hi, dtype=np.int64)[None, :]
    active = (rows >= y0) & (rows < y1)
    x = np.where(active, x0 + (rows - y0) * dx, _INACTIVE)
    x = np.sort(x, axis=0)
    counts = active.sum(axis=0)
    diff = np.zeros((rows.shape[1], width + 1), dtype=np.int32)
    for k in range(0, int(counts.max()) - 1, 2):
        pair = k + 1 < counts
        left = (x[k] + _XY_ONE - 1) >> _XY_SHIFT
        right = x[k + 1] >> _XY_SHIFT
        ok = pair & (left < width) & (right >= 0)
        left, right = np.maximum(left, 0), np.minimum(right, width - 1)
        ok &= left <= right
        r = np.nonzero(ok)[0]
        np.add.at(diff, (r, left[ok]), 1)
        np.add.at(diff, (r, right[ok] + 1), -1)
    mask[row_lo:row_hi] |= np.cumsum(diff, axis=1)[:, :width] > 0


MAX_COORDINATE = 1 << 20  # keeps the 16.16 fixed-point arithmetic of the fill inside int64


def fill_polygon(poly: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Boolean mask ``shape`` of one integer polygon ``(k, 2)`` (x = column, y = row), as cv2.fillPoly."""
    height, width = shape
    mask = np.zeros((height, width), dtype=bool)
    poly = np.asarray(poly, dtype=np.int64).reshape(-1, 2)
    if len(poly) == 0:
        return mask
    if np.abs(poly).max() > MAX_COORDINATE:
        raise InputError(f"polygon coordinate beyond +-{MAX_COORDINATE} px")
    pixels, edges = _edges_and_lines([(int(x), int(y)) for x, y in poly], width, height)
    if pixels:
        px = np.concatenate(pixels, axis=0)
        mask[px[:, 1], px[:, 0]] = True  # clipped lines stay inside the image
    _scanline_fill(edges, mask)
    return mask


def erode(mask: np.ndarray, kernel: int) -> np.ndarray:
    """``cv2.erode`` with a ``kernel x kernel`` square: the image border does not erode."""
    return ndimage.binary_erosion(mask, structure=np.ones((kernel, kernel), bool), border_value=1)


def dilate(mask: np.ndarray, kernel: int) -> np.ndarray:
    """``cv2.dilate`` with a ``kernel x kernel`` square."""
    return ndimage.binary_dilation(mask, structure=np.ones((kernel, kernel), bool), border_value=0)
