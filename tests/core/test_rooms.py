import pytest
import shapely
from shapely import box

from frinet_cli.core.rooms import resolve_rooms


def test_duplicates_keep_the_better_scored_room():
    a, b = box(0, 0, 50, 50), box(2, 2, 52, 52)
    kept = resolve_rooms([a, b], scores=[0.5, 0.9])
    assert [i for i, _ in kept] == [1]


def test_overlap_goes_to_the_smaller_room_and_rooms_tile_exactly():
    large, small = box(0, 0, 100, 60), box(80, 40, 120, 90)
    kept = dict(resolve_rooms([large, small]))
    assert kept[1].equals(small)
    assert kept[0].area == pytest.approx(large.area - large.intersection(small).area)
    assert kept[0].intersection(kept[1]).area == pytest.approx(0.0, abs=1e-9)
    # shared wall: the union has no slivers or gaps relative to the inputs
    assert shapely.union(kept[0], kept[1]).area == pytest.approx(shapely.union(large, small).area)


def test_enclosed_and_tiny_rooms_are_dropped_but_a_closet_on_a_wall_is_kept():
    outer, floating, speck = box(0, 0, 100, 100), box(40, 40, 60, 60), box(200, 200, 202, 202)
    kept = dict(resolve_rooms([outer, floating, speck]))
    assert set(kept) == {0} and kept[0].equals(outer)
    closet = box(0, 0, 20, 20)  # shares two walls with the outer room
    kept = dict(resolve_rooms([outer, closet]))
    assert set(kept) == {0, 1} and not kept[0].interiors
    assert kept[0].area == pytest.approx(100 * 100 - 20 * 20)
