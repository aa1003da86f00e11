"""The cv2.fillPoly / erode / dilate emulation against answers measured with OpenCV 5.1 (opencv-python-headless)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from frinet_cli.errors import InputError
from frinet_cli.evaluation.raster import bresenham_pixels, dilate, erode, fill_polygon

# pixel count and sha256(np.packbits(mask))[:16] of cv2.fillPoly(np.zeros((256, 256)), [poly], 1.)
OPENCV_MASKS = {
    "square": ([[10, 10], [100, 10], [100, 100], [10, 100]], 8281, "dd9b7155c1ed2c37"),
    "triangle": ([[20, 30], [200, 60], [90, 220]], 16326, "dcf6dd095b273409"),
    "diagonal_room": ([[40, 40], [160, 40], [160, 120], [120, 160], [40, 160]], 13821, "510fa026622e52e5"),
    "bowtie": ([[10, 10], [100, 100], [100, 10], [10, 100]], 4231, "c14b4beff33a5f10"),
    "clipped": ([[-30, 20], [120, -15], [300, 140], [60, 290]], 49370, "e796b9fbc52e48d9"),
    "thin": ([[5, 5], [250, 7]], 246, "d3b95ae303931885"),
}


@pytest.mark.parametrize("name", sorted(OPENCV_MASKS))
def test_fill_matches_opencv(name):
    poly, count, digest = OPENCV_MASKS[name]
    mask = fill_polygon(np.array(poly), (256, 256))
    assert int(mask.sum()) == count
    assert hashlib.sha256(np.packbits(mask).tobytes()).hexdigest()[:16] == digest


def test_boundary_pixels_are_inside_and_shared_edges_overlap():
    left = fill_polygon(np.array([[10, 10], [100, 10], [100, 100], [10, 100]]), (256, 256))
    right = fill_polygon(np.array([[100, 10], [190, 10], [190, 100], [100, 100]]), (256, 256))
    assert left.sum() == 91 * 91
    assert (left & right).sum() == 91  # the shared column x = 100


def _opencv_line_iterator(p0, p1):
    """OpenCV's LineIterator (8-connected, left to right) stepped one pixel at a time."""
    (x0, y0), (x1, y1) = p0, p1
    if x1 < x0:
        x0, y0, x1, y1 = x1, y1, x0, y0
    dx, dy = x1 - x0, abs(y1 - y0)
    sy = -1 if y1 < y0 else 1
    steep = dy > dx
    major, minor = (dy, dx) if steep else (dx, dy)
    err, x, y, out = major - 2 * minor, x0, y0, []
    for _ in range(major + 1):
        out.append((x, y))
        step_minor = err < 0
        err += -2 * minor + (2 * major if step_minor else 0)
        if steep:
            y += sy
            x += 1 if step_minor else 0
        else:
            x += 1
            y += sy if step_minor else 0
    return out


def test_closed_form_line_equals_stepped_iterator():
    rng = np.random.default_rng(3)
    for _ in range(300):
        p0, p1 = rng.integers(0, 40, 2), rng.integers(0, 40, 2)
        assert [tuple(p) for p in bresenham_pixels(p0, p1).tolist()] == _opencv_line_iterator(tuple(p0), tuple(p1))


def test_line_pixels_measured_with_opencv():
    expected = [[2, 3], [3, 3], [4, 4], [5, 4], [6, 5], [7, 5], [8, 5], [9, 6], [10, 6], [11, 6],
                [12, 7], [13, 7], [14, 8], [15, 8]]
    assert bresenham_pixels(np.array([2, 3]), np.array([15, 8])).tolist() == expected
    assert bresenham_pixels(np.array([15, 8]), np.array([2, 3])).tolist() == expected


def test_erosion_keeps_the_image_border_and_dilation_grows_by_half_the_kernel():
    corner = fill_polygon(np.array([[0, 0], [50, 0], [50, 50], [0, 50]]), (256, 256))
    assert erode(corner, 5).sum() == 49 * 49  # measured with cv2.erode: the border does not erode
    dot = np.zeros((20, 20), bool)
    dot[10, 10] = True
    assert dilate(dot, 5).sum() == 25


def test_empty_and_absurd_polygons():
    assert fill_polygon(np.zeros((0, 2)), (8, 8)).sum() == 0
    assert fill_polygon(np.array([[3, 4]]), (8, 8)).sum() == 1
    with pytest.raises(InputError):
        fill_polygon(np.array([[0, 0], [1 << 25, 0], [0, 5]]), (8, 8))
