"""Door and window scores: the metric rule and RoomFormer's window_door rule with its quirks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from frinet_cli.evaluation.openings import KindCounts, metric_matches, roomformer_matched, score_openings

DOOR = np.array([[0.0, 0.0], [0.9, 0.0]])


def shifted(segment, dx=0.0, dy=0.0, grow=0.0):
    a, b = segment
    return np.array([a + [dx - grow / 2, dy], b + [dx + grow / 2, dy]])


def test_metric_rule_centre_width_and_wall():
    assert metric_matches([shifted(DOOR, dx=0.25)], [DOOR]) == [(0, 0)]
    assert metric_matches([shifted(DOOR, dx=0.35)], [DOOR]) == []  # centre 0.35 m away
    assert metric_matches([shifted(DOOR, grow=0.2)], [DOOR]) == [(0, 0)]  # 22 % wider
    assert metric_matches([shifted(DOOR, grow=0.3)], [DOOR]) == []  # 33 % wider
    across = np.array([[0.45, -0.45], [0.45, 0.45]])  # same centre, the crossing wall
    assert metric_matches([across], [DOOR]) == []
    assert metric_matches([shifted(DOOR, dy=0.28)], [DOOR]) == []  # a parallel wall, not this one


def test_metric_rule_is_one_to_one_closest_first():
    pred = [shifted(DOOR, dx=0.2), shifted(DOOR, dx=0.05)]
    assert metric_matches(pred, [DOOR]) == [(1, 0)]


def test_roomformer_rule_is_not_one_to_one():
    """One prediction close to two GT lines counts once in the numerator of both P and R."""
    gt = [np.array([[0.0, 0.0], [20.0, 0.0]]), np.array([[0.0, 3.0], [20.0, 3.0]])]
    pred = [np.array([[20.0, 1.5], [0.0, 1.5]])]  # both endpoints within 10 px of both lines (reversed order too)
    assert roomformer_matched(pred, gt) == 1
    far = [np.array([[0.0, 0.0], [20.0, 10.0]])]  # one endpoint exactly 10 px away: strictly less is required
    assert roomformer_matched(far, gt[:1]) == 0


def test_a_scene_without_gt_lines_is_left_out_of_roomformer_recall():
    """The official code divides by zero there; here the scene adds to precision only."""
    counts = score_openings({"door": [DOOR], "window": []}, {"door": [], "window": []}, lambda s: s * 100)
    door, window = counts["door"], counts["window"]
    assert door.roomformer_precisions == [0.0] and door.roomformer_recalls == []
    assert window.roomformer_precisions == [] and window.roomformer_recalls == []
    total = KindCounts()
    total.add(door)
    total.add(score_openings({"door": [DOOR]}, {"door": [DOOR]}, lambda s: s * 100)["door"])
    summary = total.summary()
    assert summary["roomformer"]["precision"] == pytest.approx(0.5)  # (0 + 1) / 2 scenes with predictions
    assert summary["roomformer"]["recall"] == 1.0 and summary["roomformer"]["scenes_in_recall"] == 1
    assert summary["metric"]["precision"] == 0.5 and summary["metric"]["recall"] == 1.0  # pooled counts
    assert summary["metric"]["median_width_error_m"] == 0.0


def test_a_synthetic_split_is_scored_from_its_evidence_files(tmp_path):
    """What ``frinet evaluate`` reports: the evidence's openings against the GT file's, per split."""
    from frinet_cli.core.evidence import SceneEvidence, write_evidence
    from frinet_cli.core.openings import Opening
    from frinet_cli.core.transform import ImageTransform
    from frinet_cli.evaluation.groundtruth import GroundTruthScene
    from frinet_cli.evaluation.openings import score_split_openings

    transform = ImageTransform.fit((0.0, 0.0), (10.0, 10.0), size=64, margin=0.1)
    gt = {"scene_id": 3, "rooms": [{"polygon": [[0, 0], [4, 0], [4, 3]]}],
          "doors": [[[4.0, 1.0], [4.0, 1.9]]], "windows": [[[1.0, 0.0], [2.4, 0.0]], [[0.0, 1.0], [0.0, 2.0]]]}
    (tmp_path / "gt" / "test").mkdir(parents=True)
    (tmp_path / "gt" / "test" / "00003.json").write_text(json.dumps(gt))
    found = [Opening("door", (4.0, 1.02), (4.0, 1.9), (1.0, 0.0), 0.1, 0.0, 2.0),
             Opening("window", (1.0, 0.0), (2.4, 0.0), (0.0, 1.0), 0.2, 0.9, 2.1)]
    mask = np.zeros((64, 64), bool)
    (tmp_path / "evidence" / "test").mkdir(parents=True)
    write_evidence(tmp_path / "evidence" / "test" / "00003.npz", SceneEvidence([], mask, mask, openings=found))
    scene = GroundTruthScene(3, [], shape=(64, 64), transform=transform, file_name="00003.png")
    summary = score_split_openings(tmp_path, "test", [scene])
    assert summary["scenes"] == 1
    door = summary["door"]["metric"]
    assert door["tp"] == 1 and door["median_width_error_m"] == pytest.approx(0.02)
    assert summary["window"]["metric"]["recall"] == 0.5 and summary["window"]["metric"]["precision"] == 1.0
    assert score_split_openings(tmp_path, "val", [scene]) is None  # no evidence there
