"""Flips and quarter turns move image pixels, polygons and query points identically."""

import itertools

import numpy as np
import shapely
import torch
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely import Polygon

from frinet_cli.data.augment import Augmentation, augment_image, augment_points, augmented_size, restore_points
from frinet_cli.data.occupancy import occupancy, rasterize

ALL = [Augmentation(h, v, k) for h, v, k in itertools.product([False, True], [False, True], range(4))]


def test_a_marked_pixel_lands_where_its_coordinates_go():
    width, height = 7, 5
    for aug in ALL:
        for x, y in [(0, 0), (6, 0), (2, 3), (6, 4)]:
            image = np.zeros((1, height, width))
            image[0, y, x] = 1
            moved = augment_image(aug, image)
            assert moved.shape[1:] == augmented_size(aug, width, height)[::-1]
            (ny, nx) = np.argwhere(moved[0])[0]
            np.testing.assert_array_equal(augment_points(aug, np.array([[x, y]]), width, height), [[nx, ny]])


def test_torch_and_numpy_images_agree():
    image = np.random.default_rng(0).random((2, 6, 6))
    for aug in ALL:
        np.testing.assert_array_equal(augment_image(aug, torch.from_numpy(image)).numpy(), augment_image(aug, image))


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(ALL),
    st.lists(st.tuples(st.floats(5, 58), st.floats(5, 58)), min_size=3, max_size=6),
)
def test_occupancy_travels_with_its_points(aug, corners):
    """Occupancy of transformed queries = transformed polygon rasterised at the transformed queries."""
    size = 64
    polygon = np.array(corners)
    polygon = polygon[np.argsort(np.arctan2(*(polygon - polygon.mean(0)).T[::-1]))]  # a simple (star) polygon
    assume(Polygon(polygon).area > 1.0)
    ys, xs = np.mgrid[0:size:3, 0:size:3]
    queries = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)
    # A point exactly on a slanted edge is decided by rounding; everywhere else the answer is exact.
    clear = shapely.distance(Polygon(polygon).exterior, shapely.points(queries)) > 1e-6
    before = occupancy([polygon], queries)
    after = occupancy([augment_points(aug, polygon, size, size)], augment_points(aug, queries, size, size))
    np.testing.assert_array_equal(before[:, clear], after[:, clear])


def test_occupancy_on_axis_aligned_edges_is_exact_under_every_augmentation():
    size = 16
    polygon = np.array([[2.0, 3.0], [9.0, 3.0], [9.0, 7.0], [5.0, 7.0], [5.0, 12.0], [2.0, 12.0]])  # an L
    ys, xs = np.mgrid[0:size, 0:size]
    queries = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)  # every pixel centre, edges included
    before = occupancy([polygon], queries)
    for aug in ALL:
        moved_polygon = augment_points(aug, polygon, size, size)
        moved_queries = augment_points(aug, queries, size, size)
        np.testing.assert_array_equal(occupancy([moved_polygon], moved_queries), before)
        # and the moved occupancy is the rasterised moved polygon, read at the moved queries
        mask = rasterize(moved_polygon, size, size)
        cols, rows = moved_queries.astype(int).T
        np.testing.assert_array_equal(mask[rows, cols], before[0].astype(bool))


def test_points_round_trip_through_inverse_turns():
    points = np.random.default_rng(1).random((10, 2)) * [9, 4]
    there = augment_points(Augmentation(quarter_turns=1), points, 10, 5)
    back = augment_points(Augmentation(quarter_turns=3), there, 5, 10)
    np.testing.assert_allclose(back, points)


def test_restore_points_undoes_every_augmentation():
    points = np.random.default_rng(2).random((10, 2)) * [9, 4]
    for aug in ALL:
        there = augment_points(aug, points, 10, 5)
        np.testing.assert_allclose(restore_points(aug, there, 10, 5), points)
