import numpy as np
import pytest

from frinet_cli.pointcloud.align import alignment_yaw, dominant_direction


@pytest.mark.parametrize("direction_deg", [0.0, 7.5, -30.0, 44.0, 89.0, 133.0])
def test_dominant_direction_of_a_manhattan_plan(direction_deg):
    rng = np.random.default_rng(1)
    base = np.radians(direction_deg)
    # Two perpendicular families with arbitrary normal signs and 1 degree of noise.
    angles = base + np.pi / 2 * rng.integers(0, 4, 400) + np.radians(rng.normal(0, 1, 400))
    found = dominant_direction(angles, np.ones(400))
    error = np.mod(found - base + np.pi / 4, np.pi / 2) - np.pi / 4
    assert abs(np.degrees(error)) < 0.3
    assert -np.pi / 4 <= found < np.pi / 4


def test_odd_walls_do_not_pull_the_answer():
    angles = np.r_[np.full(10, np.radians(12.0)), np.full(10, np.radians(102.0)), np.radians([45.0, 57.0])]
    weights = np.r_[np.full(20, 100.0), [60.0, 60.0]]
    assert np.degrees(dominant_direction(angles, weights)) == pytest.approx(12.0, abs=1e-9)


def test_yaw_turns_the_walls_onto_the_axes():
    yaw = alignment_yaw(np.radians([20.0, 110.0]), np.ones(2))
    c, s = np.cos(yaw), np.sin(yaw)
    normal = np.array([np.cos(np.radians(20.0)), np.sin(np.radians(20.0))])
    np.testing.assert_allclose(np.array([[c, -s], [s, c]]) @ normal, [1.0, 0.0], atol=1e-12)


def test_no_walls_means_no_rotation():
    assert dominant_direction(np.array([]), np.array([])) == 0.0
