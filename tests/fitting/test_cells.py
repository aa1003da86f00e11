"""The length of a boundary on the scanned walls: the clipped overlay gives the whole overlay's answer."""

import pytest
import shapely
from shapely import LineString

from frinet_cli.fitting.cells import length_on


@pytest.fixture
def walls():
    faces = [LineString([(0, 0), (4, 0)]), LineString([(4, 0), (4, 3)]), LineString([(0, 3), (1.5, 3)])]
    return shapely.union_all(shapely.buffer(faces, 0.01))


@pytest.mark.parametrize(
    "line, expected",
    [
        (LineString([(1, 0), (3, 0)]), 2.0),  # along a face
        (LineString([(-1, 0), (5, 0)]), 4.02),  # past both ends: the band's round caps add 1 cm each
        (LineString([(2, -1), (2, 1)]), 0.02),  # across a face: the band's width
        (LineString([(0, 1), (3, 1)]), 0.0),  # nowhere near a face
        (LineString([(1, 3), (3, 3)]), 0.51),  # half on the short face, then past its end
    ],
)
def test_length_on_walls_matches_the_whole_overlay(walls, line, expected):
    assert length_on(line, walls) == pytest.approx(line.intersection(walls).length, abs=1e-12)
    assert length_on(line, walls) == pytest.approx(expected, abs=2e-3)
