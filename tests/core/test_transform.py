import math

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform, pixel_to_query, query_to_pixel
from frinet_cli.errors import FormatError


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0])
@pytest.mark.parametrize("stretch", [False, True])
def test_world_pixel_round_trip_is_exact(yaw, stretch):
    t = ImageTransform.fit((-3.0, 2.0), (9.0, 7.5), 256, yaw=yaw, stretch=stretch)
    world = np.random.default_rng(0).uniform(-50, 50, size=(1000, 2))
    assert np.abs(t.pixel_to_world(t.world_to_pixel(world)) - world).max() < 1e-9
    px = np.random.default_rng(1).uniform(-1, 257, size=(1000, 2))
    assert np.abs(t.world_to_pixel(t.pixel_to_world(px)) - px).max() < 1e-9


def test_fit_centres_box_with_margin_and_flips_y():
    t = ImageTransform.fit((0.0, 0.0), (10.0, 5.0), 256, margin=0.1)
    corners = t.world_to_pixel(np.array([[0.0, 0.0], [10.0, 5.0]]))
    # 10 m plus 10 % per side spans the 256 px wide image (corner space -0.5 .. 255.5)
    assert corners[0, 0] == pytest.approx(-0.5 + 256 / 12)
    assert corners[1, 0] == pytest.approx(255.5 - 256 / 12)
    assert corners[0, 1] > corners[1, 1]  # world y up = image y down
    assert t.metres_per_pixel == pytest.approx(12 / 256)


def test_stretch_scales_axes_independently():
    t = ImageTransform.fit((0.0, 0.0), (10.0, 5.0), 256, margin=0.0, stretch=True)
    assert t.scale_x == pytest.approx(25.6) and t.scale_y == pytest.approx(51.2)


def test_yaw_rotates_world_into_image_axes():
    t = ImageTransform(256, 256, 10.0, 10.0, 128.0, 128.0, yaw=math.pi / 2)
    # rotating +90 deg maps world +x to rotated +v, which is image -y (up)
    assert np.allclose(t.world_to_pixel(np.array([1.0, 0.0])), [128.0, 118.0])


def test_json_round_trip_and_bad_json():
    t = ImageTransform.fit((1.0, 2.0), (3.0, 4.0), (200, 100), yaw=0.1)
    assert ImageTransform.from_json(t.to_json()) == t
    with pytest.raises(FormatError):
        ImageTransform.from_json("{not json")
    with pytest.raises(FormatError):
        ImageTransform.from_json('{"width": 1}')
    with pytest.raises(FormatError):
        ImageTransform(256, 256, -1.0, 1.0, 0.0, 0.0)


def test_query_space_matches_official_normalisation():
    assert pixel_to_query(np.array([0.0, 255.0]), 256) == pytest.approx([0.5 / 256 - 0.5, 255.5 / 256 - 0.5])
    q = np.linspace(-0.6, 0.6, 11)
    assert query_to_pixel(pixel_to_query(q, 256), 256) == pytest.approx(q)
