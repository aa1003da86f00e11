"""A plan made from the network's rooms alone (``--fit none``) keeps the plan rules when it is a plan to
hand over; evaluate's scoring keeps the network's rooms as they are."""

from __future__ import annotations

import numpy as np
from shapely import box

from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.evaluation.plan_rules import measure_plan
from frinet_cli.inference import PlanConfig
from frinet_cli.inference.pipeline import Pipeline
from frinet_cli.inference.predictor import Prediction
from frinet_cli.inference.scene import SceneInput

TRANSFORM = ImageTransform.fit((-1, -1), (9, 6), 64)


class _Network:
    """Two rooms the second of which lies half over the first (the network drew one room twice)."""

    input_channels, uses_height = 1, False

    def predict_image(self, image, transform=None):
        rooms = [Room(box(0, 0, 4, 4), id=0, label="room 1"), Room(box(2, 0, 8, 4), id=1, label="room 2")]
        pixels = [TRANSFORM.world_to_pixel(room.coords) for room in rooms]
        return Prediction(Floorplan(rooms, transform=TRANSFORM), pixels, {})

    def other_views(self, image, transform, views):
        return []


def _scene() -> SceneInput:
    return SceneInput(np.zeros((64, 64), np.float32), None, TRANSFORM)


def test_a_plan_of_the_networks_rooms_keeps_the_rules():
    result = Pipeline(_Network(), PlanConfig(fit="none", check=False)).run(_scene())
    plan = result.prediction.floorplan
    assert measure_plan(plan).keeps()
    assert [room.area_m2 for room in plan.rooms] == [16.0, 16.0]  # the later room gave up the shared 8 m²
    assert len(result.prediction.pixel_polygons) == 2
    np.testing.assert_allclose(result.prediction.pixel_polygons[1], TRANSFORM.world_to_pixel(plan.rooms[1].coords))


def test_scoring_keeps_the_networks_rooms_as_drawn():
    plan = Pipeline(_Network(), PlanConfig.scoring(fit="none")).run(_scene()).prediction.floorplan
    assert measure_plan(plan).max_overlap_m2 == 8.0
