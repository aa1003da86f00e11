"""The other views' open edges: one line where enough of them agree, and the split it makes possible."""

from __future__ import annotations

import pytest
from shapely import box

from frinet_cli.core.evidence import WallFace
from frinet_cli.fitting import FitConfig
from frinet_cli.fitting.arrangement import wall_lines
from frinet_cli.fitting.view_edges import agreed_open_edges

SPLITS = [4.0, 4.05, 3.95, 4.1, 3.9, 4.02, 4.3]  # where each of the seven views puts the unscanned wall
MERGED = [box(0.2, 0.2, 7.8, 2.8)]  # the plan's own pass: one room over both


def _views_split_at(xs):
    return [[box(0.2, 0.2, x, 2.8), box(x, 0.2, 7.8, 2.8)] for x in xs]


def _outer_walls():
    """An 8 x 3 m outline; the wall across it at x = 4 was not scanned."""
    corners = [(0.0, 0.0), (8.0, 0.0), (8.0, 3.0), (0.0, 3.0)]
    normals = [(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)]
    return [WallFace(a, b, n, 0.0, 2.5, 200) for a, b, n in zip(corners, corners[1:] + corners[:1], normals)]


def test_a_line_most_views_draw_joins_once_at_their_median():
    lines = wall_lines(_outer_walls(), FitConfig())
    segments = agreed_open_edges(_views_split_at(SPLITS), MERGED, lines, FitConfig())
    assert len(segments) == 1
    (x0, y0), (x1, y1) = segments[0].coords
    assert x0 == pytest.approx(4.02, abs=1e-6) and x1 == pytest.approx(4.02, abs=1e-6)
    # the views' common extent (y 0.2 to 2.8), extended like any open edge
    assert sorted((y0, y1)) == pytest.approx([0.2 - FitConfig().extend_m, 2.8 + FitConfig().extend_m])


def test_too_few_views_or_a_line_the_plan_has_adds_nothing():
    lines = wall_lines(_outer_walls(), FitConfig())
    scattered = [4.0, 4.05, 3.0, 5.0, 6.0, 2.0, 7.0]  # two of the seven views agree
    assert agreed_open_edges(_views_split_at(scattered), MERGED, lines, FitConfig()) == []
    assert len(agreed_open_edges(_views_split_at(scattered), MERGED, lines, FitConfig(view_edge_quorum=0.25))) == 1
    own_split = [box(0.2, 0.2, 4.0, 2.8), box(4.0, 0.2, 7.8, 2.8)]
    assert agreed_open_edges(_views_split_at(SPLITS), own_split, lines, FitConfig()) == []
    assert agreed_open_edges(_views_split_at(SPLITS), MERGED, lines, FitConfig(view_edge_quorum=0)) == []
