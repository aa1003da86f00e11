"""Wall faces found in a density image alone, on a hand-drawn flat whose faces lie on known pixels."""

from __future__ import annotations

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting.config import ImageEvidenceConfig
from frinet_cli.fitting.image_evidence import image_evidence

TRANSFORM = ImageTransform(128, 128, 20.0, 20.0, 0.0, 128.0)  # 5 cm pixels, world (0, 0) at pixel (0, 128)
WALL, FLOOR = 200.0, 12.0


def _flat() -> np.ndarray:
    """Two rooms side by side: a face's points fill the column or row of pixels it runs through. Room A
    spans columns 20-60, room B 63-100 (the wall between them 3 pixels thick), rows 20-100."""
    density = np.zeros((128, 128), np.float32)
    density[21:100, 21:60] = FLOOR
    density[21:100, 64:100] = FLOOR
    density[20:101, [20, 60, 63, 100]] = WALL
    density[[20, 100], 20:101] = WALL
    return density


def _faces_in_pixels(evidence):
    out = []
    for face in evidence.faces:
        (x0, y0), (x1, y1) = TRANSFORM.world_to_pixel(np.array([face.start, face.end]))
        nx, ny = face.normal[0], -face.normal[1]  # the image's rows grow downwards
        out.append(((x0 + x1) / 2, (y0 + y1) / 2, abs(x1 - x0) < abs(y1 - y0), round(nx), round(ny)))
    return out


@pytest.mark.parametrize(
    ("column", "facing"), [(20, 1), (60, -1), (63, 1), (100, -1)]
)  # fmt: skip
def test_each_wall_face_runs_through_the_centre_of_its_pixels(column, facing):
    faces = _faces_in_pixels(image_evidence(_flat(), None, TRANSFORM))
    on_column = [f for f in faces if f[2] and abs(f[0] - column) < 1.5 and f[3] == facing]
    assert len(on_column) == 1  # one face, looking into its room
    assert on_column[0][0] == pytest.approx(column, abs=0.05)  # not half a pixel into the room


def test_the_outer_walls_face_only_their_rooms_and_the_rows_too():
    evidence = image_evidence(_flat(), None, TRANSFORM)
    faces = _faces_in_pixels(evidence)
    assert not [f for f in faces if f[2] and abs(f[0] - 20) < 1.5 and f[3] == -1]  # nothing outside the flat
    for row, facing in ((20, 1), (100, -1)):
        along = [f for f in faces if not f[2] and abs(f[1] - row) < 1.5]
        assert along and all(f[4] == facing for f in along)
        assert all(f[1] == pytest.approx(row, abs=0.05) for f in along)
    assert evidence.source == "image" and evidence.notes == ["walls from the density alone"]


def test_the_search_takes_its_thresholds_from_its_config():
    """The flat's walls run 80 pixels: no wall is that short by default, every one under a 100-pixel minimum."""
    assert len(image_evidence(_flat(), None, TRANSFORM).faces) >= 6
    assert image_evidence(_flat(), None, TRANSFORM, config=ImageEvidenceConfig(min_run_px=100.0)).faces == []
