import numpy as np

from frinet_cli.pointcloud.clean import estimate_floor_ceiling, finite_rows, statistical_inliers, voxelise


def test_finite_rows():
    points = np.array([[0, 0, 0], [np.nan, 0, 0], [0, np.inf, 0], [1, 2, 3]], dtype=float)
    np.testing.assert_array_equal(finite_rows(points), [True, False, False, True])


def test_voxelise_keeps_the_centroid_of_each_occupied_voxel():
    rng = np.random.default_rng(0)
    cells = np.array([[0, 0, 0], [0, 0, 1], [3, 2, 1], [5, 5, 5]])
    # 50 points inside each 10 cm cell, and two far outside the box.
    inside = np.repeat(cells, 50, axis=0) * 0.1 + 0.01 + rng.random((200, 3)) * 0.08
    points = np.r_[inside, [[-5.0, 0, 0], [0, 0, 9.0]]][rng.permutation(202)]
    cloud = voxelise(points, fine_size=0.1, coarse_size=0.2, lower=np.zeros(3), upper=np.full(3, 1.0))
    np.testing.assert_allclose(cloud.fine, inside.reshape(4, 50, 3).mean(axis=1), atol=1e-12)
    assert cloud.dropped == 2
    # The two cells sharing a 20 cm voxel are merged; the coarse point is their centroid.
    assert len(cloud.coarse) == 3 and sorted(cloud.coarse_counts) == [1, 1, 2]
    pair = np.flatnonzero(cloud.coarse_counts == 2)[0]
    np.testing.assert_allclose(cloud.coarse[pair], cloud.fine[cloud.coarse_of_fine == pair].mean(axis=0))


def test_voxelise_keeps_a_centroid_past_the_coarse_grid_end():
    # the box is 0.099 wide: the last fine voxel (1.5 cm) ends at 0.105, the last coarse one (5 cm) at 0.1
    points = np.array([[0.01, 0.01, 0.01], [0.1025, 0.01, 0.01]])
    cloud = voxelise(points, 0.015, 0.05, np.zeros(3), np.full(3, 0.099))
    assert len(cloud.fine) == 2 and len(cloud.coarse_of_fine) == 2 and cloud.dropped == 0
    np.testing.assert_allclose(cloud.coarse[cloud.coarse_of_fine[1]], points[1])


def test_statistical_inliers_drop_isolated_points_but_not_surface_edges():
    distances = np.r_[np.full(990, 0.05), np.full(9, 0.07), [3.0]]
    keep = statistical_inliers(distances, std_ratio=3.0, min_distance=0.15)
    assert keep[:999].all() and not keep[999]


def test_floor_and_ceiling_are_the_strongest_levels(box_rooms):
    points = box_rooms(n=20000, offset=(0, 0, 1.25), clutter=True)  # a table top at 2.0 m does not win
    levels = estimate_floor_ceiling(points[:, 2], np.ones(len(points)))
    assert abs(levels.floor_z - 1.25) < 0.005 and abs(levels.ceiling_z - 3.85) < 0.005
    assert levels.floor_source == levels.ceiling_source == "horizontal surface"
    assert levels.height == levels.ceiling_z - levels.floor_z


def test_missing_ceiling_falls_back_to_a_percentile(box_rooms):
    points = box_rooms(n=20000)
    points = points[points[:, 2] < 2.5]  # no ceiling
    levels = estimate_floor_ceiling(points[:, 2], np.ones(len(points)))
    assert abs(levels.floor_z) < 0.005 and levels.ceiling_source == "percentile"
    assert 2.4 < levels.ceiling_z <= 2.5


def test_ground_seen_through_a_window_far_below_is_not_the_floor(box_rooms):
    points = box_rooms(n=20000, offset=(0, 0, 1.25))
    rng = np.random.default_rng(3)
    ground = np.c_[rng.uniform(-20, 20, (6000, 2)), rng.normal(-9.0, 0.02, 6000)]  # a street ten metres down
    z = np.r_[points[:, 2], ground[:, 2]]
    levels = estimate_floor_ceiling(z, np.ones(len(z)))
    assert abs(levels.floor_z - 1.25) < 0.005 and abs(levels.ceiling_z - 3.85) < 0.005
