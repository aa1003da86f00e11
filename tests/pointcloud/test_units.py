import numpy as np
import pytest

from frinet_cli.errors import ConfigError
from frinet_cli.pointcloud.units import decide_units, to_z_up


@pytest.mark.parametrize("unit, scale", [("m", 1.0), ("cm", 0.01), ("mm", 0.001)])
def test_auto_recognises_a_room_in_each_unit(rooms, unit, scale):
    decision = decide_units(rooms / scale, "auto")
    assert decision.units == unit and decision.scale == scale
    assert f"read as {unit}" in decision.reason and "height 2.6" in decision.reason


def test_auto_keeps_metres_for_a_tall_building(box_rooms):
    # A 40 m tall atrium would be 0.4 m in centimetres: implausible, so metres win.
    tall = box_rooms(n=5000) * [5.0, 5.0, 15.0]
    assert decide_units(tall, "auto").units == "m"


def test_given_units_are_used_as_given(rooms):
    decision = decide_units(rooms, "mm")
    assert (decision.units, decision.scale, decision.reason) == ("mm", 0.001, "given")
    with pytest.raises(ConfigError):
        decide_units(rooms, "ft")


def test_y_up_becomes_z_up_and_stays_right_handed():
    points = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(to_z_up(points, "y"), [[1.0, -3.0, 2.0]])
    assert to_z_up(points, "z") is points
    basis = to_z_up(np.eye(3), "y")
    assert np.isclose(np.linalg.det(basis), 1.0)
    with pytest.raises(ConfigError):
        to_z_up(points, "x")
