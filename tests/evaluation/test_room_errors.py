"""The kinds of room error on hand-made scenes whose answer is plain to see."""

from __future__ import annotations

import numpy as np
from shapely import box

from frinet_cli.evaluation.metrics import evaluate_scene
from frinet_cli.evaluation.protocol import STRUCTURED3D
from frinet_cli.evaluation.room_errors import (
    GT_KINDS,
    PREDICTION_KINDS,
    RoomErrors,
    building_outline,
    lies_outside,
    room_errors,
)


def _square(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


LEFT, RIGHT = _square(20, 20, 100, 120), _square(100, 20, 200, 120)  # two rooms sharing the wall x = 100
FAR = _square(20, 160, 100, 240)


def _errors(gt, predictions):
    metrics = evaluate_scene(gt, predictions, STRUCTURED3D)
    errors = room_errors(metrics)
    assert sum(errors.gt.values()) == metrics.n_gt and sum(errors.predictions.values()) == metrics.n_pred
    assert errors.gt["matched"] == errors.predictions["matched"] == metrics.room_tp
    return errors.gt, errors.predictions


def _only(counts: dict, **expected) -> bool:
    return counts == {k: expected.get(k, 0) for k in counts}


def test_a_perfect_plan_is_all_matched():
    gt, pred = _errors([LEFT, RIGHT], [LEFT, RIGHT])
    assert _only(gt, matched=2) and _only(pred, matched=2)


def test_one_prediction_over_three_rooms_merges_them():
    rooms = [_square(20, 20, 80, 120), _square(80, 20, 140, 120), _square(140, 20, 200, 120)]
    gt, pred = _errors([*rooms, FAR], [_square(20, 20, 200, 120), FAR])
    assert _only(gt, matched=1, merged=3)
    assert _only(pred, matched=1, merging=1)


def test_a_room_drawn_as_three_parts_is_split_into_pieces():
    parts = [_square(20, 20, 47, 120), _square(47, 20, 73, 120), _square(73, 20, 100, 120)]
    gt, pred = _errors([LEFT, FAR], [*parts, FAR])
    assert _only(gt, matched=1, split=1)
    assert _only(pred, matched=1, piece=3)


def test_a_strip_cut_off_a_matched_room_is_a_piece():
    gt, pred = _errors([LEFT], [_square(20, 20, 100, 100), _square(20, 100, 100, 120)])
    assert _only(gt, matched=1)
    assert _only(pred, matched=1, piece=1)


def test_a_room_nobody_drew_is_missed_and_one_beyond_the_walls_is_outside():
    gt, pred = _errors([LEFT, RIGHT], [LEFT, _square(190, 150, 250, 250)])
    assert _only(gt, matched=1, missed=1)
    assert _only(pred, matched=1, outside=1)


def test_a_room_drawn_too_far_off_is_misdrawn_on_both_sides():
    gt, pred = _errors([LEFT, FAR], [_square(60, 20, 140, 120), FAR])  # half of it in LEFT, half beyond
    assert _only(gt, matched=1, misdrawn=1)
    assert _only(pred, matched=1, misdrawn=1)


def test_two_overlapping_predictions_of_one_room():
    gt, pred = _errors([LEFT], [LEFT, LEFT + 3])
    assert _only(gt, overlapping=1)  # its match is dropped for overlapping the other outline
    assert _only(pred, overlapping=1, piece=1)


def test_totals_add_scene_by_scene_and_keep_every_kind():
    scenes = [evaluate_scene([LEFT, RIGHT], [LEFT], STRUCTURED3D), evaluate_scene([LEFT], [LEFT, FAR], STRUCTURED3D)]
    total = sum((room_errors(m) for m in scenes), RoomErrors())
    assert total.to_dict() == {
        "gt": {**dict.fromkeys(GT_KINDS, 0), "matched": 2, "missed": 1},
        "predictions": {**dict.fromkeys(PREDICTION_KINDS, 0), "matched": 2, "outside": 1},
    }
    assert total.unmatched() == "GT: 1 missed; predictions: 1 outside"
    assert room_errors(scenes[0]).unmatched() == "GT: 1 missed" and room_errors(
        evaluate_scene([LEFT], [LEFT], STRUCTURED3D)).unmatched() == ""


def test_outside_means_more_than_half_beyond_the_grown_building():
    building = building_outline([box(0, 0, 100, 100)])
    assert not lies_outside(box(90, 0, 120, 100), building)  # 18 of its 30 px within the wall + 8 px of growth
    assert lies_outside(box(100, 0, 140, 100), building)
    assert not lies_outside(box(10, 10, 50, 50), building)
