"""Open network edges moved onto the footprint's edge (``fitting/open_edges.py``)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely import box

from frinet_cli.core.evidence import WallFace
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting import FitConfig
from frinet_cli.fitting.arrangement import wall_lines
from frinet_cli.fitting.open_edges import open_edges_to_footprint

TRANSFORM = ImageTransform.fit((-0.5, -0.5), (8.5, 3.5), size=128)
SEEN = box(0.0, 0.0, 5.0, 3.0)  # floor and ceiling seen up to x = 5
FACES = [  # bottom, top and left walls; nothing at x = 5
    WallFace((0.0, 0.0), (5.0, 0.0), (0.0, 1.0), 0.0, 2.5, 200),
    WallFace((5.0, 3.0), (0.0, 3.0), (0.0, -1.0), 0.0, 2.5, 200),
    WallFace((0.0, 3.0), (0.0, 0.0), (1.0, 0.0), 0.0, 2.5, 200),
]


def footprint_of(region) -> np.ndarray:
    ys, xs = np.mgrid[0 : TRANSFORM.height, 0 : TRANSFORM.width]
    world = TRANSFORM.pixel_to_world(np.stack([xs.ravel(), ys.ravel()], axis=1))
    return shapely.contains_xy(region, world[:, 0], world[:, 1]).reshape(xs.shape)


def moved(rooms, faces=FACES, config=FitConfig()):
    return open_edges_to_footprint(rooms, wall_lines(faces, config), faces, footprint_of(SEEN), TRANSFORM, config)


@pytest.mark.parametrize("right", [3.5, 6.5])
def test_the_open_edge_moves_onto_the_footprints_edge_and_the_others_stay(right):
    (room,) = moved([box(0.1, 0.1, right, 2.9)])
    x0, y0, x1, y1 = room.bounds
    assert (x0, y0, y1) == pytest.approx((0.1, 0.1, 2.9))  # supported by walls: the network's lines
    assert x1 == pytest.approx(5.0, abs=TRANSFORM.metres_per_pixel)
    assert len(room.exterior.coords) == 5


def test_an_edge_near_the_footprints_edge_or_too_far_from_it_stays():
    near, far = box(0.1, 0.1, 4.7, 2.9), box(0.1, 0.1, 1.5, 2.9)  # 0.3 m and 3.5 m from x = 5
    assert [r.bounds for r in moved([near])] == [near.bounds]
    assert [r.bounds for r in moved([far])] == [far.bounds]
    assert [r.bounds for r in moved([far], config=FitConfig(open_edge_shift_m=0))] == [far.bounds]


def test_an_edge_does_not_move_over_the_next_network_room_or_across_a_wall():
    left, right = box(0.1, 0.1, 3.5, 2.9), box(3.5, 0.1, 4.9, 2.9)
    assert [r.bounds for r in moved([left, right])][0] == left.bounds
    wall = WallFace((4.2, 0.0), (4.2, 3.0), (-1.0, 0.0), 0.0, 2.5, 200)  # a full-height wall in between
    assert [r.bounds for r in moved([left], faces=[*FACES, wall])] == [left.bounds]
    sofa = WallFace((4.2, 0.5), (4.2, 2.5), (-1.0, 0.0), 0.0, 0.8, 50)  # a low face does not stop it
    assert moved([left], faces=[*FACES, sofa])[0].bounds[2] == pytest.approx(5.0, abs=TRANSFORM.metres_per_pixel)
