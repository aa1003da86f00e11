"""A floor larger than the network's view: windows over the image, rooms merged across their edges."""

from __future__ import annotations

import numpy as np
import pytest
from shapely import Polygon, box

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.inference import PlanConfig, Prediction
from frinet_cli.inference.pipeline import Pipeline
from frinet_cli.inference.scene import SceneInput
from frinet_cli.inference.windows import WindowConfig, needs_windows, predict_in_windows, window_origins

METRES_PER_PIXEL = 0.055


class SeesTheRooms:
    """A network that draws exactly the rooms it is shown: each true room, clipped to the window."""

    input_channels, uses_height = 1, True

    def __init__(self, rooms: list[Polygon]):
        self.rooms, self.calls = rooms, 0

    def predict_image(self, image, transform=None):
        self.calls += 1
        size = image.shape[-1]
        corners = np.array([[-0.5, -0.5], [size - 0.5, -0.5], [size - 0.5, size - 0.5], [-0.5, size - 0.5]])
        view = Polygon(transform.pixel_to_world(corners))
        rooms = []
        for room in self.rooms:
            part = room.intersection(view)
            if part.geom_type == "Polygon" and part.area > 0.01:
                rooms.append(Room(part, id=len(rooms), score=0.9))
        pixels = [transform.world_to_pixel(room.coords) for room in rooms]
        return Prediction(Floorplan(rooms, transform=transform), pixels, {"network": 0.0})

    def other_views(self, image, transform, views):
        return [self.predict_image(image, transform).floorplan.rooms for _ in range(views - 1)]


def _floor(rooms: list[Polygon]) -> tuple[np.ndarray, ImageTransform]:
    x0, y0, x1, y1 = np.array([room.bounds for room in rooms]).T
    lower, upper = np.array([x0.min(), y0.min()]) - 1.0, np.array([x1.max(), y1.max()]) + 1.0
    width, height = (int(np.ceil(v)) for v in (upper - lower) / METRES_PER_PIXEL)
    scale = 1 / METRES_PER_PIXEL
    transform = ImageTransform(width, height, scale, scale, -scale * lower[0], scale * upper[1])
    return np.zeros((1, height, width), np.float32), transform


def test_window_origins_cover_the_length_with_the_overlap():
    assert window_origins(200, 256, 96) == [0]
    origins = window_origins(1000, 256, 96)
    assert origins[0] == 0 and origins[-1] == 1000 - 256
    assert all(0 < b - a <= 256 - 96 for a, b in zip(origins, origins[1:]))
    assert not needs_windows((1, 256, 256)) and needs_windows((1, 300, 256)) and needs_windows((1, 200, 100))


def test_rooms_cut_by_window_edges_are_merged_into_the_rooms_of_the_floor():
    # Two rows of flats' rooms over 30 x 13 m (about 580 x 270 px: six windows), and a 20 m corridor that no
    # window sees whole.
    rooms = [box(x, y, x + 5.8, y + 4.8) for x in (0.0, 6.0, 12.0, 18.0, 24.0) for y in (0.0, 7.0)]
    rooms.append(box(0.0, 5.0, 20.0, 6.8))
    image, transform = _floor(rooms)
    network = SeesTheRooms(rooms)
    prediction, views = predict_in_windows(network, image, transform, views=3)

    assert network.calls > 4 and prediction.floorplan.provenance["windows"]["count"] == network.calls // 3
    found = prediction.floorplan.rooms
    assert len(found) == len(rooms)
    for truth in rooms:
        best = max(found, key=lambda room: room.polygon.intersection(truth).area)
        assert best.polygon.symmetric_difference(truth).area < 0.01 * truth.area
    assert len(views) == 2 and all(len(view) == len(rooms) for view in views)
    for a in found:  # disjoint
        assert all(a is b or a.polygon.intersection(b.polygon).area < 1e-6 for b in found)
    np.testing.assert_allclose(prediction.pixel_polygons[0], transform.world_to_pixel(found[0].coords))


@pytest.mark.parametrize("config", [WindowConfig(), WindowConfig(overlap=160)])
def test_the_pipeline_predicts_a_large_floor_in_windows(config):
    rooms = [box(x, 0.0, x + 9.0, 7.0) for x in (0.0, 9.3, 18.6)]
    image, transform = _floor(rooms)
    scene = SceneInput(image[0], None, transform)
    result = Pipeline(SeesTheRooms(rooms), PlanConfig.scoring(fit="none", windows=config)).run(scene)
    assert len(result.prediction.floorplan.rooms) == 3
    assert result.prediction.floorplan.transform == transform
