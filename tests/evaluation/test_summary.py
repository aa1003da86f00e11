"""Aggregation over scenes: macro means, F1 from the mean P and R, failed scenes as zeros."""

from __future__ import annotations

import numpy as np
import pytest

from frinet_cli.evaluation.metrics import evaluate_scene
from frinet_cli.evaluation.protocol import STRUCTURED3D
from frinet_cli.evaluation.summary import f1_score, summarize

A = np.array([[10, 10], [100, 10], [100, 100], [10, 100]])
FAR = np.array([[150, 150], [230, 150], [230, 230], [150, 230]])


def test_f1_comes_from_the_averaged_precision_and_recall():
    missing = evaluate_scene([A, FAR], [A], STRUCTURED3D)  # P 1, R 0.5
    extra = evaluate_scene([A], [A, FAR], STRUCTURED3D)  # P 0.5, R 1
    s = summarize([missing, extra])
    assert (s.n_scenes, s.room.precision, s.room.recall) == (2, 0.75, 0.75)
    assert s.room.f1 == pytest.approx(0.75)  # the mean of the per-scene F1s would be 2/3
    assert s.corner.f1 == pytest.approx(0.75) and s.angle.f1 == pytest.approx(0.75)
    assert s.room_iou is None


def test_a_scene_counted_as_zero_pulls_every_mean_down():
    perfect = evaluate_scene([A], [A], STRUCTURED3D)
    s = summarize([perfect, None, None, None], with_room_iou=True)
    assert (s.room.precision, s.room.recall, s.room.f1) == (0.25, 0.25, 0.25)
    assert s.room_iou == pytest.approx(8281 / 8282 / 4)


def test_zero_rules():
    assert f1_score(0.0, 0.0) == 0.0
    empty = summarize([])
    assert (empty.n_scenes, empty.room.f1) == (0, 0.0)
