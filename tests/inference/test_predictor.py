import numpy as np
import pytest
from shapely import Polygon, box

from frinet_cli.errors import ConfigError, InputError, UsageError
from frinet_cli.inference import Predictor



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
