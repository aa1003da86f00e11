"""Generator invariants over many seeds: valid, disjoint rooms inside the footprint, openings on walls."""

import collections

import numpy as np
import pytest
from shapely import LineString, Point

from frinet_cli.data.categories import ROOM_TYPES, room_category_id
from frinet_cli.synth.layout import LayoutConfig, generate_layout

SEEDS = range(150)
NARROW = ("corridor", "balcony")  # strips 1-1.9 m deep; every other room is 2-8 m


@pytest.fixture(scope="module")
def layouts():
    return [generate_layout(seed) for seed in SEEDS]


def test_rooms_are_valid_disjoint_and_inside_the_footprint(layouts):
    for layout in layouts:
        assert 1 <= len(layout.rooms) <= 12
        for room in layout.rooms:
            p = room.polygon
            assert p.is_valid and not p.interiors and p.exterior.is_ccw, layout.seed
            assert p.area >= 3.0
            assert layout.footprint.buffer(1e-6).contains(p)
            if room.label not in NARROW:  # about 2 m wide everywhere: opening by 1.8 m keeps the room
                opened = p.buffer(-0.9, join_style="mitre").buffer(0.9, join_style="mitre")
                assert p.difference(opened).area <= 0.1 * p.area, layout.seed
            assert room.label in ROOM_TYPES and room.category_id == room_category_id(room.label)
            assert 2.3 <= room.ceiling <= 3.2
        for i, a in enumerate(layout.rooms):
            for b in layout.rooms[i + 1 :]:
                assert a.polygon.intersection(b.polygon).area < 1e-9, layout.seed
                assert a.polygon.distance(b.polygon) >= 0.095  # a wall (10 cm or more) between any two rooms


def test_room_sizes_are_those_of_flats(layouts):
    longest = []
    for layout in layouts:
        for room in layout.rooms:
            x0, y0, x1, y1 = room.polygon.bounds
            assert min(x1 - x0, y1 - y0) >= (0.8 if room.label in NARROW else 1.8)
            if room.label != "corridor":
                longest.append(max(x1 - x0, y1 - y0))
    assert max(longest) <= 10.4  # an L-shaped living room may run on a little
    assert np.mean(np.array(longest) <= 8.2) > 0.97  # rooms are 2-8 m


def test_doors_and_windows_sit_in_walls_between_their_rooms(layouts):
    for layout in layouts:
        rooms = {r.id: r.polygon for r in layout.rooms}
        for opening in layout.doors + layout.windows:
            assert 0.5 <= opening.width <= 2.9
            assert 0.0 <= opening.bottom < opening.top <= max(r.ceiling for r in layout.rooms)
            segment = LineString(opening.segment)
            for room in opening.rooms:
                if room >= 0:  # the opening lies half a wall thickness from the room's face
                    gap = rooms[room].exterior.distance(segment.interpolate(0.5, normalized=True))
                    assert gap == pytest.approx(opening.thickness / 2, abs=2e-3)
            if -1 in opening.rooms:  # on the facade: on the outline's centre line
                assert layout.outline.exterior.distance(segment) < 1e-6
            for other in layout.rooms:
                assert not other.polygon.intersects(Point(segment.interpolate(0.5, normalized=True)))


def test_multi_room_flats_are_connected_by_doors(layouts):
    reached = []
    for layout in layouts:
        if len(layout.rooms) < 2:
            continue
        graph = collections.defaultdict(set)
        for door in layout.doors:
            a, b = door.rooms
            graph[a].add(b)
            graph[b].add(a)
        seen, todo = set(), [layout.rooms[0].id]
        while todo:
            room = todo.pop()
            if room not in seen:
                seen.add(room)
                todo.extend(graph[room])
        reached.append(len(seen - {-1}) / len(layout.rooms))
    assert np.mean(reached) > 0.97


def test_mix_of_plans(layouts):
    tags = collections.Counter(k for layout in layouts for k, v in layout.tags.items() if v)
    labels = collections.Counter(r.label for layout in layouts for r in layout.rooms)
    assert 0.15 <= tags["diagonal_walls"] / len(layouts) <= 0.35  # about a quarter
    assert tags["manhattan"] + tags["diagonal_walls"] == len(layouts)
    assert tags["single_room"] >= 3
    for label in ("living room", "bedroom", "kitchen", "bathroom", "corridor", "balcony"):
        assert labels[label] > 0, label
    counts = collections.Counter(len(layout.rooms) for layout in layouts)
    assert max(counts) >= 10 and min(counts) == 1


def test_a_layout_is_fully_determined_by_its_seed():
    a, b = generate_layout(123), generate_layout(123)
    assert [r.polygon.wkt for r in a.rooms] == [r.polygon.wkt for r in b.rooms]
    assert [r.label for r in a.rooms] == [r.label for r in b.rooms]
    assert [d.segment.tolist() for d in a.doors] == [d.segment.tolist() for d in b.doors]
    assert [r.polygon.wkt for r in generate_layout(124).rooms] != [r.polygon.wkt for r in a.rooms]


def test_config_bounds_the_room_count():
    config = LayoutConfig(min_rooms=1, max_rooms=1)
    assert all(len(generate_layout(s, config).rooms) == 1 for s in range(10))
    everything_diagonal = LayoutConfig(non_axis_fraction=1.0)
    assert sum(generate_layout(s, everything_diagonal).tags["diagonal_walls"] for s in range(20)) >= 17
