"""Wall planes: a wall that region growing left in fragments is recovered along the flat's directions."""

import numpy as np

from frinet_cli.pointcloud.walls import WallCriteria, WallPlane, Walls, find_walls, recover_fragmented_walls

CRITERIA = WallCriteria(ransac_distance=0.04, ransac_iterations=200, max_tilt_deg=15.0, min_height=1.0,
                        min_length=0.4, min_points=30, seed=0)


def wall_points(rng, x0, x1, y, heights=(0.0, 2.6), step=0.05, noise=0.005):
    """A wall face along x at offset y (normal +-y), sampled on a grid with a little noise."""
    xs, zs = np.meshgrid(np.arange(x0, x1, step), np.arange(*heights, step))
    points = np.stack([xs.ravel(), np.full(xs.size, y), zs.ravel()], 1)
    return points + rng.normal(0, noise, points.shape)


def test_a_fragmented_wall_is_recovered_and_clutter_is_not():
    rng = np.random.default_rng(0)
    found = wall_points(rng, 0.0, 5.0, 0.0)                    # the regions fitted this wall
    fragmented = wall_points(rng, 0.5, 4.0, 3.0)               # this one they broke into pieces
    # clutter that lines up: small boxes' sides at y = 1.5, each 0.25 m long and 0.5 m high
    clutter = np.concatenate([wall_points(rng, x, x + 0.25, 1.5, heights=(0.0, 0.5)) for x in (0.5, 2.0, 3.5)])
    points = np.concatenate([found, fragmented, clutter])
    normals = np.tile([0.0, 1.0, 0.0], (len(points), 1))
    plane_of = np.full(len(points), -1)
    plane_of[: len(found)] = 0
    walls = Walls(plane_of, [WallPlane(0, (0.0, 1.0, 0.0), 0.0, len(found), 2.6, 5.0)], regions=1)

    recovered = recover_fragmented_walls(points, normals, walls, CRITERIA)

    assert len(recovered.planes) == 2
    plane = recovered.planes[1]
    assert plane.region == -1 and abs(abs(plane.offset) - 3.0) < 0.01  # at y = 3 to a centimetre
    assert abs(plane.length - 3.5) < 0.1
    on_plane = recovered.plane_of == 1
    assert on_plane[len(found) : len(found) + len(fragmented)].mean() > 0.95
    assert not on_plane[len(found) + len(fragmented) :].any()  # the boxes' sides are no wall
    assert (recovered.plane_of[: len(found)] == 0).all()  # the regions' planes are kept as they were


def test_no_direction_from_short_planes_and_nothing_without_walls():
    rng = np.random.default_rng(1)
    slanted = wall_points(rng, 0.0, 3.0, 0.0)
    angle = np.radians(8.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    slanted = slanted @ rotation.T
    normals = np.tile(rotation @ [0.0, 1.0, 0.0], (len(slanted), 1))
    # the only plane the regions found is 1 m long: too short to set a direction for the whole flat
    short = Walls(np.full(len(slanted), -1), [WallPlane(0, (0.0, 1.0, 0.0), 0.0, 40, 2.6, 1.0)], regions=1)
    assert len(recover_fragmented_walls(slanted, normals, short, CRITERIA).planes) == 1
    empty = Walls(np.full(len(slanted), -1), [], regions=0)
    assert recover_fragmented_walls(slanted, normals, empty, CRITERIA) is empty


def test_find_walls_is_repeatable_and_finds_each_wall_of_a_leaky_region():
    """Two walls meeting at a corner in one region (it leaked round the corner), plus scattered clutter:
    sequential RANSAC gives both planes, and the same planes and inliers on every run."""
    rng = np.random.default_rng(3)
    along_x = wall_points(rng, 0.0, 4.0, 0.0)
    along_y = wall_points(rng, 0.0, 3.0, 0.0)[:, [1, 0, 2]]  # the wall x = 0, running along y
    clutter = rng.uniform([0.5, 0.5, 0.0], [3.5, 2.5, 2.0], (400, 3))
    points = np.concatenate([along_x, along_y, clutter])
    labels = np.zeros(len(points), dtype=np.int64)

    runs = [find_walls(points, labels, CRITERIA) for _ in range(3)]

    first = runs[0]
    normals = sorted(tuple(np.round(np.abs(p.normal), 2)) for p in first.planes)
    assert normals == [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    assert all(abs(p.offset) < 0.01 for p in first.planes)  # both through the origin, to a centimetre
    for other in runs[1:]:
        assert np.array_equal(other.plane_of, first.plane_of)
        assert [p.to_dict() for p in other.planes] == [p.to_dict() for p in first.planes]


def test_a_whole_floor_keeps_every_recovered_wall():
    """Past 100 region planes (a floor of flats) the recovered planes are not capped at 200."""
    rng = np.random.default_rng(2)
    fragments = [wall_points(rng, 0.0, 1.0, 0.5 * k, heights=(0.0, 1.2), step=0.1, noise=0.002) for k in range(240)]
    points = np.concatenate(fragments)
    normals = np.tile([0.0, 1.0, 0.0], (len(points), 1))
    regions = [WallPlane(i, (0.0, 1.0, 0.0), -200.0 - i, 200, 2.6, 5.0) for i in range(130)]
    walls = Walls(np.full(len(points), -1), regions, regions=130)
    recovered = recover_fragmented_walls(points, normals, walls, CRITERIA)
    assert len(recovered.planes) - len(regions) == 240
    assert len(recover_fragmented_walls(points, normals, walls, CRITERIA, max_planes=200).planes) == 130 + 200
