"""Query grids and ground-truth occupancy."""

import numpy as np
import pytest

from frinet_cli.data.occupancy import grid_queries, occupancy, random_queries, rasterize
from frinet_cli.errors import ConfigError


def test_official_grid_for_256_and_64():
    q = grid_queries(256, 256, 64)
    assert q.shape == (4096, 2)
    axis = np.arange(1, 256, 4)
    np.testing.assert_array_equal(np.unique(q[:, 0]), axis)
    np.testing.assert_array_equal(np.unique(q[:, 1]), axis)
    assert q[0].tolist() == [1, 1] and q[1].tolist() == [1, 5]  # x is the slow index, as the official code


def test_grid_generalises_to_other_sizes():
    assert np.unique(grid_queries(128, 128, 64)[:, 0]).tolist() == list(range(1, 128, 2))
    assert np.unique(grid_queries(64, 64, 64)[:, 0]).tolist() == list(range(64))
    with pytest.raises(ConfigError):
        grid_queries(32, 32, 64)


def test_random_queries_cover_the_image_area():
    q = random_queries(20000, 100, 50, np.random.default_rng(0))
    assert q[:, 0].min() >= -0.5 and q[:, 1].min() >= -0.5  # each bound on its own: lists compare lexicographically
    assert q[:, 0].max() < 49.5 and q[:, 1].max() < 99.5
    assert q[:, 0].min() < -0.4 and q[:, 1].min() < -0.4 and q[:, 0].max() > 49 and q[:, 1].max() > 99


def test_boundary_counts_as_inside():
    square = np.array([[2.0, 2.0], [6.0, 2.0], [6.0, 6.0], [2.0, 6.0]])
    mask = rasterize(square, 10, 10)
    assert mask.sum() == 25 and mask[2, 2] and mask[6, 6] and not mask[7, 6]
    occ = occupancy([square], np.array([[2.0, 4.0], [6.0, 6.0], [6.01, 4.0], [4.0, 1.99]]))
    assert occ.tolist() == [[1, 1, 0, 0]]


def test_self_crossing_room_is_repaired():
    bow_tie = np.array([[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]])
    occ = occupancy([bow_tie], np.array([[3.5, 2.0], [2.0, 3.5]]))
    assert occ.tolist() == [[1, 0]]
