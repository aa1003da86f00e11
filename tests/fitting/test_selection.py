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
