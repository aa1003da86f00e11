"""The evidence contract: plain arrays in, the same evidence out, and older files still readable."""

import numpy as np
import pytest

from frinet_cli.core.evidence import SceneEvidence, WallFace, read_evidence, write_evidence
from frinet_cli.errors import FormatError


def _evidence() -> SceneEvidence:
    mask = np.zeros((4, 5), bool)
    mask[1:3, 1:4] = True
    return SceneEvidence(
        [WallFace((0.0, 0.0), (4.0, 0.0), (0.0, 1.0), 0.1, 2.5, 300)], mask, mask.copy(), seen=mask.copy(),
        hidden_faces=[WallFace((2.0, 0.0), (2.0, 3.0), (-1.0, 0.0), 0.1, 2.5, 0)],
    )  # fmt: skip


def test_evidence_survives_a_file_round_trip_with_its_hidden_walls(tmp_path):
    path = write_evidence(tmp_path / "scene.npz", _evidence())
    back = read_evidence(path, (4, 5))
    assert back.faces == _evidence().faces and back.hidden_faces == _evidence().hidden_faces
    np.testing.assert_array_equal(back.footprint, _evidence().footprint)
    with np.load(path, allow_pickle=False) as data:  # plain arrays only
        assert data["evidence_hidden_faces"].shape == (1, 9)


def test_a_file_written_before_hidden_walls_reads_with_none():
    arrays = _evidence().to_arrays()
    del arrays["evidence_hidden_faces"]
    assert SceneEvidence.from_arrays(arrays, (4, 5)).hidden_faces == []


def test_malformed_hidden_walls_are_a_format_error():
    arrays = _evidence().to_arrays()
    arrays["evidence_hidden_faces"] = np.array([[0.0, 1.0, np.nan]])
    with pytest.raises(FormatError, match="wall faces"):
        SceneEvidence.from_arrays(arrays, (4, 5))
