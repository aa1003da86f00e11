import numpy as np

from frinet_cli.core.transform import ImageTransform
from frinet_cli.pointcloud.raster import density_image, height_image, pixel_index

# 10 x 10 pixels, 1 pixel per metre; world (0, 0) is pixel (0, 9): y flips.
GRID = ImageTransform(10, 10, 1.0, 1.0, 0.0, 9.0)


def test_points_go_to_the_nearest_pixel_centre():
    xy = np.array([[0.0, 0.0], [0.49, 0.0], [0.51, 0.0], [9.0, 9.0], [-0.6, 0.0], [3.0, 12.0]])
    np.testing.assert_array_equal(pixel_index(xy, GRID), [90, 90, 91, 9, -1, -1])


def test_density_counts_and_normalises_by_the_maximum():
    xy = np.array([[2.0, 3.0]] * 4 + [[5.0, 5.0]] * 2 + [[50.0, 0.0]])
    density = density_image(xy, GRID)
    assert density.dtype == np.float32 and density.shape == (10, 10)
    assert density[6, 2] == 1.0 and density[4, 5] == 0.5 and density.sum() == 1.5


def test_height_is_the_highest_wall_point_relative_to_floor_and_ceiling():
    xyz = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 2.0], [4.0, 4.0, 5.0], [6.0, 6.0, -3.0]])
    height = height_image(xyz, GRID, floor_z=0.0, ceiling_z=4.0)
    assert height[8, 1] == 0.5 and height[5, 4] == 1.0 and height[3, 6] == 0.0
    assert np.count_nonzero(height) == 2
    assert not height_image(np.empty((0, 3)), GRID, 0.0, 1.0).any()
