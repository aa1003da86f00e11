"""The arrangement's lines: the network's edges join it, except where a wall line already runs."""

from __future__ import annotations

import dataclasses

from shapely import LineString, box

from frinet_cli.core.evidence import WallFace
from frinet_cli.fitting import FitConfig
from frinet_cli.fitting.arrangement import (
    cells_of,
    face_pairs,
    network_edges,
    two_faced,
    wall_lines,
    walls_between_rooms,
)

CONFIG = FitConfig()


def _walls(x_end_of_bottom: float = 4.0):
    """A 4 x 3 m room's four faces; the bottom one scanned from x = 0 to ``x_end_of_bottom``."""
    corners = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)]
    normals = [(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)]
    ends = list(zip(corners, corners[1:] + corners[:1]))
    ends[0] = ((0.0, 0.0), (x_end_of_bottom, 0.0))
    return [WallFace(a, b, n, 0.0, 2.5, 200) for (a, b), n in zip(ends, normals)]


def _cells(lines, edges):
    segments = [s for line in lines for s in line.segments(CONFIG.extend_m)] + edges
    return cells_of(segments, box(-2, -2, 6, 5))


def test_a_network_outline_a_few_millimetres_inside_the_faces_cuts_no_sliver():
    lines = wall_lines(_walls(), CONFIG)
    network = box(0.005, 0.004, 3.996, 2.995)
    assert network_edges([network], lines, CONFIG) == []
    cells = _cells(lines, network_edges([network], lines, CONFIG))
    room = [c for c in cells if c.intersects(box(1, 1, 3, 2))]
    assert len(room) == 1 and abs(room[0].area - 12.0) < 1e-6
    assert min(2 * c.area / c.length for c in cells) > 0.05  # nothing millimetres thin


def test_two_lines_a_rounding_error_apart_are_one_boundary_not_a_gap():
    """Two lines that meet at one end and lie 1e-12 m apart at the other (one wall line reached from two
    sides) bound a sliver too thin to be a cell: the cells on either side must still share a boundary."""
    frame = box(0, 0, 4, 3)
    lines = [LineString([(2.0, 3.0), (2.0, 0.0)]), LineString([(2.0, 3.0), (2.0 + 1e-12, 0.0)])]
    cells = cells_of(lines, frame)
    assert sorted(round(c.area, 9) for c in cells) == [6.0, 6.0]
    left, right = cells
    assert abs(left.boundary.intersection(right.boundary).length - 3.0) < 1e-6


def test_a_network_edge_away_from_a_wall_or_past_its_scanned_end_stays():
    lines = wall_lines(_walls(x_end_of_bottom=1.5), CONFIG)
    network = box(0.3, 0.005, 3.995, 2.995)  # left edge 30 cm off its wall; bottom one past the face's end
    edges = network_edges([network], lines, CONFIG)
    starts = sorted(tuple(round(v, 3) for v in e.coords[0]) for e in edges)
    assert len(edges) == 2
    assert any(abs(e.coords[0][0] - 0.3) < 1e-9 and abs(e.coords[1][0] - 0.3) < 1e-9 for e in edges), starts
    assert any(abs(e.coords[0][1] - 0.005) < 1e-9 and abs(e.coords[1][1] - 0.005) < 1e-9 for e in edges), starts


def test_a_wall_is_two_faced_only_with_a_full_height_face_a_wall_thickness_away():
    outer = _walls()  # a room's four faces, 2.5 m tall, nothing behind them
    wall = [WallFace((2.0, 0.0), (2.0, 3.0), (-1.0, 0.0), 0.0, 2.5, 200),  # a partition across the room...
            WallFace((2.12, 3.0), (2.12, 0.0), (1.0, 0.0), 0.0, 2.5, 200)]  # ...seen from both sides
    cupboard = [WallFace((0.5, 2.4), (1.5, 2.4), (0.0, -1.0), 0.0, 1.2, 80)]  # its front, 0.6 m off the top wall
    low_pair = [WallFace((3.0, 1.0), (3.0, 2.0), (-1.0, 0.0), 0.0, 0.9, 50),
                WallFace((3.2, 2.0), (3.2, 1.0), (1.0, 0.0), 0.0, 0.9, 50)]  # a sideboard: both sides, 0.9 m
    faces = outer + wall + cupboard + low_pair
    lines = wall_lines(faces, CONFIG)
    flags = two_faced(lines, face_pairs(faces, CONFIG), CONFIG)

    def flag_at(x: float, y: float) -> bool:
        return next(f for line, f in zip(lines, flags) if abs(line.normal @ (x, y) + line.offset) < 1e-6)

    assert flag_at(2.0, 1.0) and flag_at(2.12, 1.0)  # the partition's two faces
    assert not any(flag_at(*p) for p in ((0.0, 1.0), (4.0, 1.0), (1.0, 0.0), (1.0, 3.0)))  # the outer walls
    assert not flag_at(1.0, 2.4) and not flag_at(3.0, 1.5) and not flag_at(3.2, 1.5)


def test_the_wall_thickness_that_pairs_two_faces_is_the_configs():
    """The partition's faces are 12 cm apart: a wall's two faces by default, not under a 10 cm limit."""
    wall = [WallFace((2.0, 0.0), (2.0, 3.0), (-1.0, 0.0), 0.0, 2.5, 200),
            WallFace((2.12, 3.0), (2.12, 0.0), (1.0, 0.0), 0.0, 2.5, 200)]  # fmt: skip
    faces = _walls() + wall
    assert face_pairs(faces, CONFIG).paired.sum() == 2  # each face of the partition the other's partner
    thin = dataclasses.replace(CONFIG, wall_thickness_max_m=0.1)
    assert face_pairs(faces, thin).paired.sum() == 0
    assert face_pairs(faces, dataclasses.replace(CONFIG, other_face_min_m=3.5)).paired.sum() == 0  # 3 m side by side


def test_a_wall_between_rooms_is_where_its_two_faces_run_side_by_side_only():
    """One face runs 1.5 m on past the end of its wall (a plane fitted across a cupboard's front beyond
    it): the wall between the rooms is the 2 m the other face shares, not the whole face."""
    long_face = WallFace((0.0, 2.0), (3.5, 2.0), (0.0, 1.0), 0.0, 2.5, 300)
    other_face = WallFace((2.0, 2.12), (0.0, 2.12), (0.0, -1.0), 0.0, 2.5, 200)
    lone = WallFace((5.0, 0.0), (5.0, 3.0), (-1.0, 0.0), 0.0, 2.5, 200)  # an outer wall: no other face
    low = [WallFace((6.0, 0.0), (6.0, 1.0), (-1.0, 0.0), 0.0, 0.9, 50),
           WallFace((6.2, 1.0), (6.2, 0.0), (1.0, 0.0), 0.0, 0.9, 50)]  # a sideboard's two sides  # fmt: skip
    stretches = walls_between_rooms(face_pairs([long_face, other_face, lone, *low], CONFIG))
    spans = sorted((round(s.bounds[0], 6), round(s.bounds[2], 6), round(s.bounds[1], 6)) for s in stretches)
    assert spans == [(0.0, 2.0, 2.0), (0.0, 2.0, 2.12)]
