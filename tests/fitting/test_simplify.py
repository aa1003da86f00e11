"""Outline simplification: short edges go along their neighbours' lines, never as new slanted edges."""

import numpy as np
from shapely import Polygon, box

from frinet_cli.fitting.simplify import simplify_outline


def corners(polygon: Polygon) -> set[tuple[float, float]]:
    return {(round(x, 6), round(y, 6)) for x, y in np.asarray(polygon.exterior.coords)[:-1]}


def test_a_step_between_two_faces_goes_onto_the_longer_edge():
    # the bottom edge runs on one face for 4 m, then steps 12 cm to the next face for 1 m
    stepped = Polygon([(0, 0), (4, 0), (4, 0.12), (5, 0.12), (5, 3), (0, 3)])
    assert corners(simplify_outline(stepped, 0.25)) == corners(box(0, 0, 5, 3))


def test_a_chamfer_becomes_the_corner_of_its_neighbours_lines():
    chamfered = Polygon([(0, 0), (4.9, 0), (5, 0.1), (5, 3), (0, 3)])
    assert corners(simplify_outline(chamfered, 0.25)) == corners(box(0, 0, 5, 3))


def test_a_notch_larger_than_the_tolerance_stays_and_nothing_is_slanted():
    notched = Polygon([(0, 0), (5, 0), (5, 2), (4.4, 2), (4.4, 3), (0, 3)])
    assert corners(simplify_outline(notched, 0.25)) == corners(notched)
    # a wall line a degree off meets its neighbour in a kink of a few millimetres: straightened
    kinked = Polygon([(0, 0), (2.5, 0.004), (5, 0), (5, 3), (0, 3)])
    simple = simplify_outline(kinked, 0.25)
    assert len(simple.exterior.coords) == 5
    for (x0, y0), (x1, y1) in zip(simple.exterior.coords[:-1], simple.exterior.coords[1:]):
        assert abs(x1 - x0) < 1e-9 or abs(y1 - y0) < 1e-9  # every edge axis-parallel, as the input's lines


def test_slivers_and_spikes_from_cells_meeting_a_wall_at_a_shallow_angle_go():
    # a 2 cm tab runs 1 m out along the bottom edge, and a 1 cm crack cuts 0.8 m into the top one: the
    # union of a room's cells has such artefacts where a wall line is a hair off the network's edge
    ragged = Polygon([(0, 0), (5, 0), (5, 3), (2.01, 3), (2.01, 2.2), (2.0, 2.2), (2.0, 3), (0, 3), (0, 0.02),
                      (-1, 0.02), (-1, 0)])  # fmt: skip
    assert corners(simplify_outline(ragged, 0.25)) == corners(box(0, 0, 5, 3))


def test_an_edge_that_cannot_go_does_not_keep_the_others():
    # the 10 cm edge before a wall 10 degrees off the bottom one cannot go (their lines cross 58 cm away);
    # the 12 cm step along the top still goes
    rise = 0.1 + 2 * np.tan(np.radians(10))
    outline = Polygon([(0, 0), (4, 0), (4, 0.1), (6, rise), (6, 3), (3, 3), (3, 3.12), (0, 3.12)])
    simple = simplify_outline(outline, 0.25)
    assert {(4.0, 0.0), (4.0, 0.1)} <= corners(simple)
    assert len(corners(simple)) == len(outline.exterior.coords) - 1 - 2
