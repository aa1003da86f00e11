"""The protocol's origin-dependent corner "angle" (docs/architecture.md) on hand-made corners."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frinet_cli.evaluation.angles import vertex_angles

EPS = 1e-4


def _closed_form_normal(p, q):
    """The protocol's edge normal, derived by hand: sign(D) (a, b) / (r + eps |D|) with D = c + eps (L + eps)."""
    a, b, c = q[1] - p[1], p[0] - q[0], q[0] * p[1] - p[0] * q[1]
    length, r = math.sqrt(a * a + b * b + c * c), math.hypot(a, b)
    d = c + EPS * (length + EPS)
    sign = math.copysign(1.0, d)
    return sign * a / (r + EPS * abs(d)), sign * b / (r + EPS * abs(d))


def _closed_form_magnitude(prev, cur, nxt):
    n1, n2 = _closed_form_normal(prev, cur), _closed_form_normal(cur, nxt)
    return math.degrees(math.acos(max(-1.0, min(1.0, n1[0] * n2[0] + n1[1] * n2[1]))))


def test_right_angles_read_exactly_ninety():
    square = np.array([[10, 10], [100, 10], [100, 100], [10, 100]])
    angles = vertex_angles(square)
    assert np.allclose(np.abs(angles), 90.0, atol=1e-12)
    assert len(set(np.sign(angles))) == 1


def test_diagonal_wall_reads_the_turn_shrunk_by_the_eps_terms():
    room = np.array([[40, 40], [160, 40], [160, 120], [120, 160], [40, 160]])
    angles = vertex_angles(room)
    expected = _closed_form_magnitude((160, 40), (160, 120), (120, 160))
    assert abs(angles[2]) == pytest.approx(expected, abs=1e-9)
    assert 46.5 < abs(angles[2]) < 47.5  # a 135 degree interior corner reads about 47, not 135 or 45
    assert abs(angles[3]) == pytest.approx(_closed_form_magnitude((160, 120), (120, 160), (40, 160)), abs=1e-9)


def test_orientation_does_not_matter():
    room = np.array([[40, 40], [160, 40], [160, 120], [120, 160], [40, 160]])
    assert np.allclose(vertex_angles(room[::-1]), vertex_angles(room)[::-1], atol=1e-12)


def test_straight_vertex_is_zero_but_a_one_pixel_bend_reads_about_eleven_degrees():
    straight = np.array([[20, 100], [120, 100], [220, 100], [220, 200], [20, 200]])
    bent = straight.copy()
    bent[1] = [120, 101]
    assert vertex_angles(straight)[1] == 0.0
    reading = abs(vertex_angles(bent)[1])
    assert reading == pytest.approx(_closed_form_magnitude((20, 100), (120, 101), (220, 100)), abs=1e-9)
    assert 10.0 < reading < 13.0  # the true bend is 1.15 degrees


def test_convex_and_reflex_corners_have_opposite_signs():
    l_shape = np.array([[20, 20], [120, 20], [120, 60], [60, 60], [60, 120], [20, 120]])
    angles = vertex_angles(l_shape)
    assert np.sign(angles[3]) == -np.sign(angles[0])
