"""Wall thickness and room height errors against a known truth."""

import numpy as np
import pytest
from shapely import box

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.walls import attach_walls
from frinet_cli.evaluation.walls import WallTruth, wall_errors


def test_measured_walls_and_room_heights_are_scored_against_the_truth():
    rooms = [Room(box(0, 0, 4, 3), id=0), Room(box(4.15, 0, 7, 3), id=1)]
    faces = [
        WallFace((4, 0), (4, 3), (-1, 0), 0.05, 2.55, 500),
        WallFace((4.15, 0), (4.15, 3), (1, 0), 0.05, 2.55, 500),
    ]
    empty = np.zeros((2, 2), dtype=bool)
    plan = attach_walls(Floorplan(rooms), SceneEvidence(faces, empty, empty), StoreyLevels(0.0, 2.6))
    truth = WallTruth(
        segments=[np.array([[4.075, -0.2], [4.075, 3.2]]), np.array([[-0.1, -0.1], [7.1, -0.1]])],
        thicknesses=[0.17, 0.2],
        rooms=[box(0, 0, 4, 3), box(4.15, 0, 7, 3)],
        heights=[2.62, 2.5],
    )
    errors = wall_errors(plan, truth)
    assert errors.thickness == pytest.approx([0.02])  # only the interior wall had both faces scanned
    assert errors.height == pytest.approx([0.02, 0.1])
    summary = errors.summary()
    assert summary["thickness_measured_walls"] == 1 and summary["walls"] == len(plan.walls)
    assert summary["height_median_error_m"] == pytest.approx(0.06)
    assert summary["thickness_p90_error_m"] == pytest.approx(0.02)
    assert summary["height_p90_error_m"] == pytest.approx(0.092)  # np.percentile's linear rule: 0.02 + 0.9 * 0.08
    assert "median error 2.0 cm, p90 2.0 cm over 1 walls" in errors.describe()
