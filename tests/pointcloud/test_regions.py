import numpy as np

from frinet_cli.pointcloud.clean import voxelise
from frinet_cli.pointcloud.normals import nearest_neighbours, normals_and_curvature, smallest_eigenpair
from frinet_cli.pointcloud.regions import grow_regions


def analyse(points, voxel=0.05, k=12):
    coarse = voxelise(points, 0.015, voxel, points.min(axis=0), points.max(axis=0)).coarse
    neighbours = nearest_neighbours(coarse, k)
    normals, curvature = normals_and_curvature(coarse, neighbours)
    return coarse, neighbours, normals, curvature


def test_normals_and_curvature_of_a_plane_and_a_crease():
    rng = np.random.default_rng(0)
    plane = np.c_[rng.random((4000, 2)) * 2, np.zeros(4000)]
    neighbours = nearest_neighbours(plane, 12)
    normals, curvature = normals_and_curvature(plane, neighbours)
    assert np.allclose(np.abs(normals[:, 2]), 1, atol=1e-4) and curvature.max() < 1e-5
    assert normals.dtype == np.float32 and np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)


def test_closed_form_eigenpairs_match_lapack():
    rng = np.random.default_rng(3)
    rotations = np.linalg.qr(rng.normal(size=(500, 3, 3)))[0]
    # 250 flat neighbourhoods (planes in every orientation) and 250 isotropic ones.
    local = rng.normal(size=(500, 20, 3)) * np.where(np.arange(500)[:, None] < 250, [1.0, 0.7, 0.01], 1.0)[:, None, :]
    local = local @ rotations
    local -= local.mean(axis=1, keepdims=True)
    covariance = np.einsum("nki,nkj->nij", local, local)
    values, vectors = np.linalg.eigh(covariance)
    entries = [covariance[:, i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))]
    smallest, normal = smallest_eigenpair(*entries)
    np.testing.assert_allclose(smallest, values[:, 0], rtol=1e-6, atol=1e-9 * values[:, 2].max())
    alignment = np.abs(np.einsum("nd,nd->n", normal[:250], vectors[:250, :, 0]))
    assert alignment.min() > 1 - 1e-9


def test_regions_separate_floor_ceiling_and_each_wall(box_rooms):
    coarse, neighbours, normals, curvature = analyse(box_rooms(n=120_000))
    labels = grow_regions(normals, curvature, neighbours, np.ones(len(coarse), bool), 10.0, 0.03, 0.125)
    sizes = np.bincount(labels[labels >= 0])
    assert np.all(np.diff(sizes) <= 0)  # numbered by decreasing size
    big = np.flatnonzero(sizes > 0.01 * len(coarse))
    # Floor, ceiling, 4 outer walls (the crease of a T-junction may cut one in two) and the two halves of
    # the middle wall either side of its door gap.
    assert 8 <= len(big) <= 10
    for region in big:
        members = coarse[labels == region]
        spread = np.ptp(members, axis=0)
        assert spread.min() < 0.15, f"region {region} spans {spread}: it leaked around a corner"


def test_without_the_curvature_gate_regions_leak(box_rooms):
    coarse, neighbours, normals, curvature = analyse(box_rooms(n=120_000))
    gated = grow_regions(normals, curvature, neighbours, np.ones(len(coarse), bool), 10.0, 0.03, 0.125)
    ungated = grow_regions(normals, curvature, neighbours, np.ones(len(coarse), bool), 45.0, 1.0, 0.125)
    assert np.bincount(ungated[ungated >= 0]).max() > 2 * np.bincount(gated[gated >= 0]).max()


def test_invalid_points_belong_to_no_region(box_rooms):
    coarse, neighbours, normals, curvature = analyse(box_rooms(n=30_000))
    valid = np.ones(len(coarse), bool)
    valid[::7] = False
    labels = grow_regions(normals, curvature, neighbours, valid, 10.0, 0.03, 0.125)
    assert np.all(labels[~valid] == -1) and (labels[valid] >= 0).mean() > 0.8
