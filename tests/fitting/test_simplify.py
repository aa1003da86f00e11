"""Outline simplification: short edges go along their neighbours' lines, never as new slanted edges."""

import warnings

import numpy as np
from shapely import Polygon, box

from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.simplify import simplify_outline

CONFIG = FitConfig(simplify_m=0.25)


def corners(polygon: Polygon) -> set[tuple[float, float]]:
    return {(round(x, 6), round(y, 6)) for x, y in np.asarray(polygon.exterior.coords)[:-1]}


def test_a_step_between_two_faces_goes_onto_the_longer_edge():
    # the bottom edge runs on one face for 4 m, then steps 12 cm to the next face for 1 m
    stepped = Polygon([(0, 0), (4, 0), (4, 0.12), (5, 0.12), (5, 3), (0, 3)])
    assert corners(simplify_outline(stepped, CONFIG)) == corners(box(0, 0, 5, 3))


def test_a_chamfer_becomes_the_corner_of_its_neighbours_lines():
    chamfered = Polygon([(0, 0), (4.9, 0), (5, 0.1), (5, 3), (0, 3)])
    assert corners(simplify_outline(chamfered, CONFIG)) == corners(box(0, 0, 5, 3))


def test_a_notch_larger_than_the_tolerance_stays_and_nothing_is_slanted():
    notched = Polygon([(0, 0), (5, 0), (5, 2), (4.4, 2), (4.4, 3), (0, 3)])
    assert corners(simplify_outline(notched, CONFIG)) == corners(notched)
    # a wall line a degree off meets its neighbour in a kink of a few millimetres: straightened
    kinked = Polygon([(0, 0), (2.5, 0.004), (5, 0), (5, 3), (0, 3)])
    simple = simplify_outline(kinked, CONFIG)
    assert len(simple.exterior.coords) == 5
    for (x0, y0), (x1, y1) in zip(simple.exterior.coords[:-1], simple.exterior.coords[1:]):
        assert abs(x1 - x0) < 1e-9 or abs(y1 - y0) < 1e-9  # every edge axis-parallel, as the input's lines


def test_slivers_and_spikes_from_cells_meeting_a_wall_at_a_shallow_angle_go():
    # a 2 cm tab runs 1 m out along the bottom edge, and a 1 cm crack cuts 0.8 m into the top one: the
    # union of a room's cells has such artefacts where a wall line is a hair off the network's edge
    ragged = Polygon([(0, 0), (5, 0), (5, 3), (2.01, 3), (2.01, 2.2), (2.0, 2.2), (2.0, 3), (0, 3), (0, 0.02),
                      (-1, 0.02), (-1, 0)])  # fmt: skip
    assert corners(simplify_outline(ragged, CONFIG)) == corners(box(0, 0, 5, 3))


def test_an_edge_that_cannot_go_does_not_keep_the_others():
    # the 10 cm edge before a wall 10 degrees off the bottom one cannot go (their lines cross 58 cm away);
    # the 12 cm step along the top still goes
    rise = 0.1 + 2 * np.tan(np.radians(10))
    outline = Polygon([(0, 0), (4, 0), (4, 0.1), (6, rise), (6, 3), (3, 3), (3, 3.12), (0, 3.12)])
    simple = simplify_outline(outline, CONFIG)
    assert {(4.0, 0.0), (4.0, 0.1)} <= corners(simple)
    assert len(corners(simple)) == len(outline.exterior.coords) - 1 - 2


def test_a_spike_along_an_edge_goes_without_a_numpy_warning():
    # a room's cell union from generator 1's val scene 3088: the outline runs out along its own top edge
    # to (6.08, 0.10) and back, which made GEOS's mitre divide by zero
    ring = [(2.4339071597127457, 0.09880355687641013), (2.473818226663276, 0.098809514487162),
            (2.54813826676242, 0.0988206083992973), (2.5481396455406133, 0.09803460466656107),
            (2.55922766366527, 0.0980478719728297), (3.2986645635674243, 0.0989326410728652),
            (8.923397471050588, 0.1056628838740461), (8.923404519446022, 0.09977225809636443),
            (6.077352366698521, 0.09934742177398193), (8.923404519446022, 0.09977225809636442),
            (9.093872500418733, 0.09979770421830231), (9.090964919536056, -2.367986904271814),
            (9.09091510438107, -2.410267094472837), (8.864024009738486, -2.4099831449413838),
            (8.707112381222057, -2.409786773270354), (7.467562523782686, -2.4082355021559585),
            (7.32138050258495, -2.40805255836748), (4.372120305912872, -2.4043616199800684),
            (2.558555612415656, -2.4020919811218775), (2.558567985045158, -2.3560637888921443),
            (2.5524445455185583, -2.3560711158595704), (2.552444545518558, -2.3560711158595704),
            (2.5525252603515467, -2.402084434260482), (2.5525303261307655, -2.404972296422986),
            (2.476814143235634, -2.404997707691324), (2.435074588279467, -2.4050117159916735),
            (2.4350518347354106, -2.356211581453165), (2.4339075819744393, 0.09789792092777277)]  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simple = simplify_outline(Polygon(ring), CONFIG)
    assert simple.is_valid and len(simple.exterior.coords) - 1 == 4
    assert abs(simple.area - Polygon(ring).area) < 0.25 * Polygon(ring).length
