import numpy as np
import pytest
from shapely import Polygon, box

from frinet_cli.data.augment import augment_image, restore_points
from frinet_cli.errors import ConfigError, InputError, UsageError
from frinet_cli.inference import Predictor
from frinet_cli.inference.predictor import SYMMETRIES


def test_known_rectangle_comes_back_exactly_in_pixels_and_metres(rectangle_checkpoint, rect_px, image, transform):
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, device="cpu")
    prediction = predictor.predict_image(image, transform)
    assert len(prediction.pixel_polygons) == 1  # four identical room slots are one room
    pixel = Polygon(prediction.pixel_polygons[0])
    assert pixel.symmetric_difference(box(*rect_px)).area < 1e-6
    room = prediction.floorplan.rooms[0]
    expected_world = Polygon(transform.pixel_to_world(np.asarray(box(*rect_px).exterior.coords)))
    assert room.polygon.symmetric_difference(expected_world).area < 1e-9
    assert room.polygon.exterior.is_ccw and room.score > 0.85  # the gamma band widens S* by ~2.5 px
    assert prediction.floorplan.units == "m" and prediction.floorplan.transform == transform
    assert set(prediction.timings) >= {"network", "polygons"}


def test_predictor_rejects_wrong_image_shapes(rectangle_checkpoint, transform):
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, device="cpu")
    with pytest.raises(InputError, match="expects a \\[1, H, W\\]"):
        predictor.predict_image(np.zeros((2, 256, 256), np.float32), transform)
    with pytest.raises(InputError, match="square"):
        predictor.predict_image(np.zeros((1, 256, 128), np.float32), transform)
    with pytest.raises(InputError, match="non-finite"):
        predictor.predict_image(np.full((1, 256, 256), np.nan, np.float32), transform)


def test_checkpoint_errors_are_clear(tmp_path):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError):
        Predictor.from_checkpoint(junk, device="cpu")
    with pytest.raises(UsageError, match="device"):
        Predictor.from_checkpoint(junk, device="tpu")


def test_the_views_are_the_eight_symmetries_of_the_square():
    image = np.arange(16.0).reshape(1, 4, 4)
    copies = {augment_image(symmetry, image).tobytes() for symmetry in SYMMETRIES}
    assert len(copies) == 8 and SYMMETRIES[0].identity


def test_other_views_are_the_rooms_of_turned_images_mapped_back(rectangle_checkpoint, rect_px, image, transform):
    # The rectangle model draws the same rectangle on any image, so each view's room, mapped back, is that
    # rectangle turned the other way.
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, device="cpu")
    views = predictor.other_views(image, transform, 8)
    assert len(views) == 7 and all(len(rooms) == 1 for rooms in views)
    rectangle = np.asarray(box(*rect_px).exterior.coords)
    for symmetry, rooms in zip(SYMMETRIES[1:], views):
        expected = Polygon(restore_points(symmetry, rectangle, image.shape[-1], image.shape[-1]))
        drawn = Polygon(transform.world_to_pixel(rooms[0].coords))
        assert drawn.symmetric_difference(expected).area < 1e-6
        assert rooms[0].score == predictor.predict_image(image, transform).floorplan.rooms[0].score
    assert predictor.other_views(image, transform, 1) == []
    with pytest.raises(ConfigError, match="views must be 1 to 8"):
        predictor.other_views(image, transform, 9)
