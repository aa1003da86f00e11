import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely import Polygon

from frinet_cli.core.polygonize import clip_convex, polygonize_room
from frinet_cli.core.transform import ImageTransform, pixel_to_query

SIZE = 256


def halfplanes(polygon_px: np.ndarray) -> np.ndarray:
    """The lines (query space, inside iff a x + b y + c <= 0) whose intersection is a convex polygon."""
    q = pixel_to_query(np.asarray(polygon_px, dtype=float), SIZE)
    if Polygon(q).exterior.is_ccw is False:
        q = q[::-1]
    lines = []
    for p0, p1 in zip(q, np.roll(q, -1, axis=0)):
        d = p1 - p0
        normal = np.array([d[1], -d[0]])  # outward for a counter-clockwise ring
        lines.append([normal[0], normal[1], -normal @ p0])
    return np.array(lines)


def room_from_convexes(*convexes):
    lines = [halfplanes(c) for c in convexes]
    selection = np.zeros((sum(len(block) for block in lines), len(lines)), dtype=bool)
    row = 0
    for column, block in enumerate(lines):
        selection[row : row + len(block), column] = True
        row += len(block)
    return np.vstack(lines), selection


def test_rectangle():
    lines, sel = room_from_convexes([[10, 20], [100, 20], [100, 80], [10, 80]])
    room = polygonize_room(lines, sel, SIZE)
    assert room.convexes == 1
    assert shapely.equals_exact(
        room.pixel.normalize(), Polygon([[10, 20], [100, 20], [100, 80], [10, 80]]).normalize(), 1e-9
    )


def test_boundary_level_moves_every_edge_out_by_level_over_slope():
    lines, sel = room_from_convexes([[10, 20], [100, 20], [100, 80], [10, 80]])
    slope = 32.0  # the line value grows by 32 per query unit (= SIZE pixels)
    lines = lines / np.linalg.norm(lines[:, :2], axis=1, keepdims=True) * slope
    room = polygonize_room(lines, sel, SIZE, level=0.5)
    grow = 0.5 / slope * SIZE  # 4 px
    expected = Polygon(
        [[10 - grow, 20 - grow], [100 + grow, 20 - grow], [100 + grow, 80 + grow], [10 - grow, 80 + grow]]
    )
    assert shapely.equals_exact(room.pixel.normalize(), expected.normalize(), 1e-9)
    assert shapely.equals_exact(
        polygonize_room(lines, sel, SIZE).pixel.normalize(),
        Polygon([[10, 20], [100, 20], [100, 80], [10, 80]]).normalize(),
        1e-9,
    )


def test_l_shape_from_two_convexes():
    lines, sel = room_from_convexes(
        [[10, 10], [100, 10], [100, 50], [10, 50]], [[10, 10], [40, 10], [40, 120], [10, 120]]
    )
    room = polygonize_room(lines, sel, SIZE)
    expected = Polygon([[10, 10], [100, 10], [100, 50], [40, 50], [40, 120], [10, 120]])
    assert room.convexes == 2
    assert len(room.pixel.exterior.coords) - 1 == 6
    assert room.pixel.symmetric_difference(expected).area < 1e-6


def test_chamfered_corner_keeps_its_45_degree_edge():
    chamfer = [[10, 10], [100, 10], [100, 60], [70, 90], [10, 90]]
    lines, sel = room_from_convexes(chamfer)
    room = polygonize_room(lines, sel, SIZE)
    coords = np.asarray(room.pixel.exterior.coords)[:-1]
    assert len(coords) == 5
    edges = np.diff(np.vstack([coords, coords[:1]]), axis=0)
    angles = sorted(round(math.degrees(math.atan2(abs(e[1]), abs(e[0])))) for e in edges)
    assert angles == [0, 0, 45, 90, 90]


def test_world_polygon_uses_transform_and_is_counter_clockwise():
    t = ImageTransform.fit((0.0, 0.0), (10.0, 10.0), SIZE, yaw=0.4)
    lines, sel = room_from_convexes([[10, 20], [100, 20], [100, 80], [10, 80]])
    room = polygonize_room(lines, sel, SIZE, transform=t)
    assert room.world.exterior.is_ccw
    assert room.world.area == pytest.approx(room.pixel.area * t.metres_per_pixel**2)


def test_degenerate_inputs_give_no_polygon():
    lines, sel = room_from_convexes([[10, 20], [100, 20], [100, 80], [10, 80]])
    assert polygonize_room(lines, np.zeros_like(sel), SIZE) is None  # nothing selected
    parallel = np.array([[1.0, 0, -0.1], [-1.0, 0, -0.2]])  # a vertical strip: unbounded in y
    assert polygonize_room(parallel, np.ones((2, 1), bool), SIZE) is None
    empty = np.array([[1.0, 0, 0.1], [-1.0, 0, 0.1]])  # x <= -0.1 and x >= 0.1
    assert polygonize_room(empty, np.ones((2, 1), bool), SIZE) is None
    zero = np.array([[0.0, 0.0, 1.0]])  # 0 x + 0 y + 1 <= 0 never holds
    assert polygonize_room(zero, np.ones((1, 1), bool), SIZE) is None
    assert polygonize_room(np.zeros((0, 3)), np.zeros((0, 4), bool), SIZE) is None


def test_non_finite_line_drops_only_its_convex():
    lines, sel = room_from_convexes(
        [[10, 10], [50, 10], [50, 50], [10, 50]], [[100, 100], [150, 100], [150, 150], [100, 150]]
    )
    lines[0, 0] = np.nan
    room = polygonize_room(lines, sel, SIZE)
    assert room.pixel.area == pytest.approx(50 * 50)


def test_two_disjoint_convexes_keep_the_largest_part():
    lines, sel = room_from_convexes(
        [[10, 10], [30, 10], [30, 30], [10, 30]], [[100, 100], [200, 100], [200, 200], [100, 200]]
    )
    room = polygonize_room(lines, sel, SIZE)
    assert room.dropped_parts == 1 and room.pixel.area == pytest.approx(100 * 100)


def test_near_axis_edges_are_snapped():
    lines, sel = room_from_convexes([[10, 10], [100, 10.8], [100, 60], [10, 60]])
    coords = np.asarray(polygonize_room(lines, sel, SIZE).pixel.exterior.coords)
    edges = np.diff(coords, axis=0)
    assert np.all((np.abs(edges[:, 0]) < 1e-9) | (np.abs(edges[:, 1]) < 1e-9))


def test_clip_convex_rejects_shapes_reaching_the_box():
    assert clip_convex(np.array([[1.0, 0.0, -0.2]])) is None  # one half-plane is unbounded


@st.composite
def convex_polygons(draw, centre=(128.0, 128.0)):
    """Jittered regular polygons: generic convex shapes with no near-duplicate or near-collinear vertices
    (which the clean-up rightly merges) and no edge within 3 degrees of an axis (which it snaps)."""
    n = draw(st.integers(3, 8))
    radius = draw(st.floats(20, 60))
    rotation = draw(st.floats(0, 2 * math.pi))
    jitter = np.array(draw(st.lists(st.floats(-0.25, 0.25), min_size=n, max_size=n)))
    angles = rotation + (np.arange(n) + jitter) * 2 * math.pi / n
    coords = np.c_[centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles)]
    edges = np.roll(coords, -1, axis=0) - coords
    axis_angle = np.degrees(np.arctan2(np.abs(edges[:, 1]), np.abs(edges[:, 0])))
    assume(np.all((axis_angle > 3) & (axis_angle < 87)))
    return coords


@settings(max_examples=60, deadline=None)
@given(convex_polygons(), convex_polygons(centre=(150.0, 140.0)))
def test_property_union_of_convexes_round_trips(a, b):
    expected = shapely.union_all([Polygon(a), Polygon(b)])
    assume(expected.geom_type == "Polygon")
    ring = np.asarray(expected.exterior.coords)
    assume(np.linalg.norm(np.diff(ring, axis=0), axis=1).min() > 2.0)  # no sub-pixel notch to clean away
    lines, sel = room_from_convexes(a, b)
    room = polygonize_room(lines, sel, SIZE)
    iou = room.pixel.intersection(expected).area / room.pixel.union(expected).area
    assert iou > 0.999


@settings(max_examples=60, deadline=None)
@given(convex_polygons())
def test_property_single_convex_round_trips(a):
    lines, sel = room_from_convexes(a)
    room = polygonize_room(lines, sel, SIZE)
    expected = Polygon(a)
    assert room.pixel.intersection(expected).area / room.pixel.union(expected).area > 0.999
