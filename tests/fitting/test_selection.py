"""Choosing rooms: a hypothesis's outline draws its cells (all but slivers), and the fitted rooms come out
disjoint, however GEOS rounds."""

import numpy as np
from shapely import MultiLineString, Polygon, box

from frinet_cli.fitting.cells import Adjacency, Cells, RoomView
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.selection import hypotheses, without_overlaps


def _cells(polygons: list[Polygon], network_room: Polygon | None = None) -> Cells:
    """The cells, all inside the building and seen, each joined to the next by an open boundary; with
    ``network_room``, one view of the network with that room."""
    n = len(polygons)
    ones = np.ones(n)
    adjacency = [
        Adjacency(i, i + 1, polygons[i].intersection(polygons[i + 1]).length, 0.0) for i in range(n - 1)
    ]
    rooms = [network_room] if network_room is not None else []
    overlap = np.array([[p.intersection(r).area for r in rooms] for p in polygons]).reshape(n, len(rooms))
    owner = np.zeros(n, dtype=np.int64) if rooms else np.full(n, -1)
    view = RoomView(overlap, owner, [1.0] * len(rooms))
    return Cells(polygons, np.array([p.area for p in polygons]), ones, ones, ones.astype(bool), adjacency, [view])


def test_two_rooms_that_touch_only_through_a_sliver_of_wall_are_two_hypotheses_not_one():
    # a 5 cm neck along the floor of a 10 cm wall joins two rooms' cells, and the network drew one room
    # over both; the outline's sliver removal cuts the neck and draws the larger room only, so as one
    # hypothesis the set packing would give that outline both rooms' cells
    left, neck, right = box(0, 0, 4, 4), box(4, 0, 4.1, 0.05), box(4.1, 0, 7, 4)
    cells = _cells([left, neck, right], network_room=box(0, 0, 7, 4))
    walls = MultiLineString([left.exterior, right.exterior])
    found = hypotheses(cells, walls, FitConfig())
    assert not any({0, 2} <= h.cells for h in found)
    assert sorted(round(h.polygon.area, 2) for h in found) == [11.6, 16.0]  # the neck goes with either room


def test_a_sliver_along_a_room_goes_from_its_outline_and_the_room_stays_one_hypothesis():
    room, sliver = box(0, 0, 4, 3), box(4, 1, 4.04, 2)  # 4 cm x 1 m: the wall's side of a face
    cells = _cells([room, sliver], network_room=box(0, 0, 4.04, 3))
    found = hypotheses(cells, MultiLineString([room.exterior]), FitConfig())
    assert [set(h.cells) for h in found] == [{0, 1}]
    assert abs(found[0].polygon.area - room.area) < 0.05


def test_rooms_on_slanted_walls_meeting_in_a_corner_are_made_disjoint_without_an_overlay_failure():
    # seven fitted rooms of a scan turned 23 degrees (generator 2's test scene 3493): the union of the
    # first six, as GEOS computes it, covers 8.9 m² of the seventh, which touches them only at corners,
    # and uniting it raised a TopologyException
    rooms = [
        [(0.07352787461822097, -28.717889239544274), (2.724793557924842, -27.582246857698742),
         (3.931366930659272, -30.390270108223095), (1.2788909944128017, -31.526759807618507)],
        [(-1.199774765310627, -25.75069848116361), (1.5170913698393118, -24.58660533744008),
         (2.7066849391078196, -27.361738689505234), (0.535452692092373, -28.2907397190437),
         (-0.24404332504317017, -27.977849676902828)],
        [(1.7142211817862432, -24.50214130752634), (4.242511752270992, -23.41884696322118),
         (5.499271920526662, -26.166879786511352), (2.9040581177038467, -27.277289001374896)],
        [(2.724793557924842, -27.582246857698742), (5.578928142913281, -26.359707668732398),
         (6.9504456719740935, -29.701496059923883), (4.152076535816278, -30.903921177358143)],
        [(6.950445671974094, -29.701496059923883), (8.070215509433035, -32.304574066166175),
         (5.3690849270009915, -33.4595954441725), (4.255271293855635, -30.85957964733954)],
        [(5.2880584016139345, -25.151380494133978), (8.460491624375772, -23.789959499184853),
         (9.941081399109892, -27.253282324350536), (6.768466490838625, -28.604601640919867)],
        [(2.6138946514614165, -34.637733106017066), (1.2788909944128017, -31.526759807618507),
         (4.035171842945532, -30.34579346964257), (5.3690849270009915, -33.4595954441725)],
    ]  # fmt: skip
    polygons = [Polygon(r) for r in rooms]
    disjoint = without_overlaps(polygons)
    assert all(p is not None and p.is_valid for p in disjoint)
    assert disjoint[-1].area > polygons[-1].area - 0.1  # it overlapped one neighbour by 0.06 m²
    for i, a in enumerate(disjoint):
        assert all(a.intersection(b).area < 1e-6 for b in disjoint[i + 1 :])


def _two_rooms_and_a_wall(between_rooms: bool) -> Cells:
    """Rooms A and B, 4 x 2.9 m, either side of a wall whose two faces lie 2 cm apart (as those found in
    the floor and ceiling a wall hides do), below a 5 cm strip along the outer wall (between its face and
    a line just inside), cut by the wall's lines into three. The network drew one room over A, B and the
    strip: A and B touch only through the strip, end to end, and no outline cuts it off."""
    a, wall, b = box(0, 0, 4, 2.9), box(4, 0, 4.02, 2.9), box(4.02, 0, 8, 2.9)
    strip_a, strip_wall, strip_b = box(0, 2.9, 4, 2.95), box(4, 2.9, 4.02, 2.95), box(4.02, 2.9, 8, 2.95)
    polygons = [a, wall, b, strip_a, strip_wall, strip_b]
    on_divider = 2.9 if between_rooms else 0.0
    adjacency = [
        Adjacency(0, 1, 2.9, 2.9, on_divider), Adjacency(1, 2, 2.9, 2.9, on_divider),  # the wall's two faces
        Adjacency(0, 3, 4.0, 0.0), Adjacency(2, 5, 3.98, 0.0), Adjacency(1, 4, 0.02, 0.0),
        Adjacency(3, 4, 0.05, 0.0), Adjacency(4, 5, 0.05, 0.0),  # the strip's pieces, end to end
    ]  # fmt: skip
    room = box(0, 0, 8, 2.95)
    overlap = np.array([[p.intersection(room).area] for p in polygons])
    owner = np.array([0, -1, 0, 0, 0, 0])  # the wall's own cell is no room's
    usable = owner >= 0
    ones = np.ones(len(polygons))
    area = np.array([p.area for p in polygons])
    return Cells(polygons, area, ones, ones, usable, adjacency, [RoomView(overlap, owner, [1.0])])


def test_a_network_room_over_two_rooms_and_the_wall_between_is_the_two_rooms():
    cells = _two_rooms_and_a_wall(between_rooms=True)
    walls = MultiLineString([box(0, 0, 4, 2.95).exterior, box(4.02, 0, 8, 2.95).exterior])
    found = [sorted(h.cells) for h in hypotheses(cells, walls, FitConfig())]
    assert [0, 3, 4] in found and [2, 5] in found  # A and B (the strip's middle joins A: a tie)
    for config in (FitConfig(divide_min_m=0), FitConfig(divide_min_m=3.0)):  # off; the wall too short
        assert [sorted(h.cells) for h in hypotheses(cells, walls, config)] == [[0, 2, 3, 4, 5]]


def test_a_face_with_no_other_face_beside_it_does_not_divide_a_network_room():
    """One face and no other (a cupboard's front, a partition seen from one room) may be furniture."""
    cells = _two_rooms_and_a_wall(between_rooms=False)
    walls = MultiLineString([box(0, 0, 4, 2.95).exterior, box(4.02, 0, 8, 2.95).exterior])
    assert [sorted(h.cells) for h in hypotheses(cells, walls, FitConfig())] == [[0, 2, 3, 4, 5]]  # one room
