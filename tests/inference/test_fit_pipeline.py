"""The predict pipeline with and without the fitting stage, on the hand-set rectangle model."""

from __future__ import annotations

import numpy as np
import shapely
from shapely import Polygon

from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.inference import FitMode, PlanConfig, Predictor
from frinet_cli.inference.pipeline import PredictOptions, predict_file
from frinet_cli.pointcloud.result import PreprocessResult
from frinet_cli.writers import read_geojson


def _walls_around(polygon: Polygon, transform, by: float = 0.15) -> SceneEvidence:
    """Wall faces ``by`` metres outside ``polygon`` (the network drew the room inside its walls)."""
    room = shapely.geometry.polygon.orient(polygon.buffer(by, join_style="mitre"), 1.0)
    ring = np.asarray(room.exterior.coords)
    faces = []
    for a, b in zip(ring[:-1], ring[1:]):
        d = (b - a) / np.linalg.norm(b - a)
        faces.append(WallFace(tuple(a), tuple(b), (-d[1], d[0]), 0.0, 2.5, 100))
    ys, xs = np.mgrid[0 : transform.height, 0 : transform.width]
    world = transform.pixel_to_world(np.stack([xs.ravel(), ys.ravel()], axis=1))
    inside = shapely.contains_xy(room.buffer(0.1, join_style="mitre"), world[:, 0], world[:, 1]).reshape(xs.shape)
    floor = shapely.contains_xy(room, world[:, 0], world[:, 1]).reshape(xs.shape)  # seen up to the walls
    return SceneEvidence(faces, floor, inside, seen=inside), room


def _npz(tmp_path, image, transform, evidence) -> PreprocessResult:
    density = image[0]
    result = PreprocessResult(density, np.zeros_like(density), transform, {"test": True}, evidence)
    return result.save(tmp_path / "scene.frinet.npz")


def test_fit_none_is_frinets_own_output(rectangle_checkpoint, image, transform, tmp_path):
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, "cpu")
    plain = predictor.predict_image(image, transform).floorplan
    evidence, _ = _walls_around(plain.rooms[0].polygon, transform)
    source = _npz(tmp_path, image, transform, evidence)
    options = PredictOptions(device="cpu", plan=PlanConfig(fit=FitMode.none))
    result = predict_file(source, [tmp_path / "plan.geojson"], None, options, predictor)
    rooms = read_geojson(tmp_path / "plan.geojson").rooms
    assert len(rooms) == len(plain.rooms) == 1
    np.testing.assert_allclose(rooms[0].coords, plain.rooms[0].coords, atol=1e-9)
    assert rooms[0].source == "network" and rooms[0].support is None
    assert "fit" not in result.timings
    # the network drew the room 15 cm inside the walls the floor was seen up to: the plan check says so
    assert len(result.warnings) == 1 and result.warnings[0].startswith("check: ")


def test_fitted_room_moves_onto_its_walls(rectangle_checkpoint, image, transform, tmp_path):
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, "cpu")
    plain = predictor.predict_image(image, transform).floorplan
    evidence, walls = _walls_around(plain.rooms[0].polygon, transform)
    source = _npz(tmp_path, image, transform, evidence)
    result = predict_file(source, [tmp_path / "plan.geojson"], None, PredictOptions(device="cpu"), predictor)
    rooms = read_geojson(tmp_path / "plan.geojson").rooms
    assert len(rooms) == 1 and rooms[0].source == "both" and rooms[0].support > 0.99
    assert rooms[0].polygon.hausdorff_distance(walls) < 1e-6  # on the walls to the arrangement's 1 µm grid
    assert rooms[0].polygon.area > plain.rooms[0].polygon.area
    assert result.timings["fit"] > 0 and not result.warnings


def test_the_fitting_draws_on_eight_views_unless_told_one(rectangle_checkpoint, image, transform, tmp_path):
    predictor = Predictor.from_checkpoint(rectangle_checkpoint, "cpu")
    plain = predictor.predict_image(image, transform).floorplan
    evidence, walls = _walls_around(plain.rooms[0].polygon, transform)
    source = _npz(tmp_path, image, transform, evidence)
    for views, timed in ((8, True), (1, False)):
        out = tmp_path / f"plan{views}.geojson"
        options = PredictOptions(device="cpu", plan=PlanConfig(views=views))
        result = predict_file(source, [out], None, options, predictor)
        assert result.prediction.floorplan.provenance["fit"]["views"] == views
        assert ("other views" in result.timings) == timed
        rooms = read_geojson(out).rooms  # the views' mirrored rectangles lie off the walls and the building
        assert len(rooms) == 1 and rooms[0].polygon.hausdorff_distance(walls) < 1e-6
