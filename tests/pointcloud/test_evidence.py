"""Wall faces from a plane's points: extents, facing, and steps inside one RANSAC band."""

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.pointcloud.evidence import scene_evidence
from frinet_cli.pointcloud.walls import WallPlane


def _wall_scene(step: float, angle_deg: float = 0.0, noise: float = 0.002):
    """A 6 m wall seen from +y, its face at y = 0 for x < 3 and at y = ``step`` beyond (a thinner wall
    behind), as one plane between them; the floor and ceiling seen in front of it. All turned by
    ``angle_deg`` about the origin."""
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 6.0, 4000)
    y = np.where(x < 3.0, 0.0, step) + rng.normal(0.0, noise, len(x))
    wall = np.column_stack([x, y, rng.uniform(0.0, 2.6, len(x))])
    floor = np.column_stack([rng.uniform(0.0, 6.0, 20000), rng.uniform(0.1, 4.0, 20000)])
    turn = np.radians(angle_deg)
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    wall[:, :2] = wall[:, :2] @ rotation.T
    floor = floor @ rotation.T
    normal = rotation @ np.array([0.0, 1.0])
    offset = -float(normal @ (rotation @ np.array([3.0, step / 2])))
    plane = WallPlane(0, (float(normal[0]), float(normal[1]), 0.0), offset, len(wall), 2.6, 6.0)
    transform = ImageTransform.fit((-7.0, -7.0), (7.0, 7.0), 256)
    evidence = scene_evidence(wall, np.zeros(len(wall), dtype=np.int64), [plane], floor, floor, floor, transform)
    return evidence, rotation


@pytest.mark.parametrize("angle_deg", [0.0, 23.0])
def test_a_stepped_wall_inside_one_plane_gives_a_face_on_each_side_of_the_step(angle_deg):
    evidence, rotation = _wall_scene(step=0.025, angle_deg=angle_deg)
    faces = sorted(evidence.faces, key=lambda f: (rotation.T @ np.asarray(f.start))[0])
    assert len(faces) == 2
    for face, (x0, x1, y) in zip(faces, [(0.0, 3.0, 0.0), (3.0, 6.0, 0.025)]):
        ends = [rotation.T @ np.asarray(face.start), rotation.T @ np.asarray(face.end)]
        start, end = sorted(ends, key=lambda p: p[0])
        assert start[0] == pytest.approx(x0, abs=0.03) and end[0] == pytest.approx(x1, abs=0.03)
        assert start[1] == pytest.approx(y, abs=0.002) and end[1] == pytest.approx(y, abs=0.002)
        assert rotation.T @ np.asarray(face.normal) == pytest.approx([0.0, 1.0], abs=1e-3)  # looks into the room


@pytest.mark.parametrize("step", [0.0, 0.006])
def test_a_flat_wall_or_a_step_below_the_noise_floor_stays_one_face(step):
    evidence, rotation = _wall_scene(step=step, noise=0.004)
    assert len(evidence.faces) == 1
    face = evidence.faces[0]
    assert face.length == pytest.approx(6.0, abs=0.05)
