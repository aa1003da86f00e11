"""Texts of a drawing are kept off the doors' swings and off each other; the DXF's overall dimensions are
measured along the building's axes."""

import ezdxf
import numpy as np
import pytest
from shapely import Point, box

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.openings import Opening
from frinet_cli.writers import write_dxf
from frinet_cli.writers.annotations import room_dimensions
from frinet_cli.writers.dxf import _label_size
from frinet_cli.writers.dxf_annotations import dimension_size
from frinet_cli.writers.placement import door_areas, layout_texts, text_box

SIDE = 2.5  # a small room, as a bathroom: its door sweeps the middle of its wall and much of the room


def _room_with_a_door(door: bool = True) -> Floorplan:
    room = Room(box(0, 0, SIDE, SIDE), id=0, label="bath", height_m=2.5, height_source="storey")
    # a 0.8 m door in the middle of the bottom wall, seen from inside: it opens into the room
    openings = [Opening("door", (0.85, -0.05), (1.65, -0.05), (0.0, 1.0), 0.1, 0.0, 2.05, 2, (0, -1))]
    return Floorplan([room], openings=openings if door else [], transform=ImageTransform.fit((-1, -1), (4, 4), 128))


def _boxes(plan: Floorplan, layout) -> tuple[list, list]:
    label_size, dim_size = _label_size(0.2), dimension_size(0.12, "m")
    labels = []
    for room, anchor in zip(plan.rooms, layout.labels):
        (width, height), offset = label_size(room)
        labels.append(text_box(np.asarray(anchor) + offset, width, height))
    dims = []
    for dimension, at, across in layout.dimensions:
        line = dimension.line
        d = (line[1] - line[0]) / dimension.length
        middle = line[0] + at * (line[1] - line[0]) + across * np.array([-d[1], d[0]])
        dims.append(text_box(middle, *dim_size(dimension), np.degrees(np.arctan2(d[1], d[0]))))
    return labels, dims


def test_without_doors_the_texts_stay_in_the_middle():
    plan = _room_with_a_door(door=False)
    layout = layout_texts(plan, _label_size(0.2), dimension_size(0.12, "m"))
    assert [(at, across) for _, at, across in layout.dimensions] == [(0.5, 0.0)] * 4
    assert np.allclose(layout.labels[0], plan.rooms[0].polygon.representative_point().coords[0])


def test_texts_move_off_a_door_swing_and_stay_clear_of_each_other():
    plan = _room_with_a_door()
    swing = door_areas(plan)[0]
    # where the writers used to put them, the bottom wall's length and the label were over the swing
    middle = next(d for d in room_dimensions(plan) if max(d.start[1], d.end[1]) < 1e-9)  # the bottom wall's
    assert swing.intersects(Point((middle.line[0] + middle.line[1]) / 2))
    layout = layout_texts(plan, _label_size(0.2), dimension_size(0.12, "m"))
    labels, dims = _boxes(plan, layout)
    assert len(dims) == 4 and len(labels) == 1
    for text in labels + dims:
        assert not text.intersects(swing)
    for k, text in enumerate(dims):
        assert not labels[0].intersects(text), k
        assert all(not text.intersects(other) for other in dims[k + 1 :])
    assert plan.rooms[0].polygon.contains(labels[0])
    moved = [(at, across) for _, at, across in layout.dimensions if (at, across) != (0.5, 0.0)]
    assert len(moved) == 1  # the bottom wall's, along its wall past the door


def test_the_dxf_writes_its_texts_off_the_swing(tmp_path):
    plan = _room_with_a_door()
    swing = door_areas(plan)[0]
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "p.dxf", dimensions=True))
    msp = doc.modelspace()
    texts = msp.query('TEXT[layer=="A-ANNO-TEXT"]')
    assert [t.dxf.text for t in texts] == ["bath", "6.25 m²", "h 2.50 m"]
    for text in texts:
        assert not swing.intersects(Point(text.dxf.align_point.x, text.dxf.align_point.y))
    dimensions = list(msp.query("DIMENSION"))
    assert len(dimensions) == 6
    room_dims = dimensions[:4]  # the room walls' (aligned), then the overall extent's
    for dimension in room_dims:
        assert not swing.intersects(Point(dimension.dxf.text_midpoint.x, dimension.dxf.text_midpoint.y))
        assert dimension.get_measurement() == pytest.approx(SIDE)


def test_dxf_extent_is_measured_along_the_buildings_axes(tmp_path):
    """A 6 x 4 m flat scanned at 30 degrees to the scan's x axis: the overall dimensions say 6.00 and
    4.00, not their projections on x and y (5.20 and 3.46)."""
    yaw = np.radians(30.0)
    c, s = np.cos(yaw), np.sin(yaw)
    # the building's axes are the world turned by -yaw (extent_dimensions' frame)
    corners = np.array([[0, 0], [6, 0], [6, 4], [0, 4]], dtype=float) @ np.array([[c, s], [-s, c]]).T
    plan = Floorplan([Room.from_coords(corners, id=0)], transform=ImageTransform.fit((-5, -5), (8, 8), 256, yaw=yaw))
    doc = ezdxf.readfile(write_dxf(plan, tmp_path / "p.dxf", dimensions=True))
    extent = list(doc.modelspace().query("DIMENSION"))[-2:]  # after the room walls': the overall ones
    assert sorted(round(d.get_measurement(), 3) for d in extent) == [4.0, 6.0]
