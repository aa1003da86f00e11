"""The per-scene protocol on hand-made cases with answers worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from frinet_cli.errors import InputError
from frinet_cli.evaluation.metrics import evaluate_scene
from frinet_cli.evaluation.protocol import SCENECAD, STRUCTURED3D, Protocol

BIG = np.array([[20, 20], [220, 20], [220, 220], [20, 220]])  # 201 x 201 raster
A = np.array([[10, 10], [100, 10], [100, 100], [10, 100]])  # 91 x 91 raster
B = np.array([[100, 10], [190, 10], [190, 100], [100, 100]])  # shares the column x = 100 with A
FAR = np.array([[150, 150], [230, 150], [230, 230], [150, 230]])


def _prf(m):
    return ((m.room_precision, m.room_recall), (m.corner_precision, m.corner_recall),
            (m.angle_precision, m.angle_recall))


def test_identical_polygons_score_one_and_iou_has_the_plus_one():
    m = evaluate_scene([A, B], [A, B], STRUCTURED3D)
    assert _prf(m) == ((1, 1), (1, 1), (1, 1))
    s = evaluate_scene([A], [A.astype(float)], SCENECAD)
    assert s.room_iou == pytest.approx(8281 / 8282)


@pytest.mark.parametrize(("shift", "corner_tp"), [(9, 4), (10, 4), (11, 3)])
def test_one_corner_moved(shift, corner_tp):
    pred = BIG.copy()
    pred[2, 0] += shift  # (220, 220) -> (220 + shift, 220): the incident wall tilts by about 3 degrees
    m = evaluate_scene([BIG], [pred], STRUCTURED3D)
    assert (m.room_precision, m.room_recall) == (1, 1)
    assert (m.corner_tp, m.n_pred_corners, m.n_gt_corners) == (corner_tp, 4, 4)
    assert m.angle_tp == corner_tp  # a 3 degree tilt passes the 5 degree test; the far corner has no match
    assert m.pred_corner_tp[0].tolist() == [True, True, shift <= 10, True]


def test_missing_room():
    m = evaluate_scene([A, FAR], [A], STRUCTURED3D)
    assert _prf(m) == ((1, 0.5), (1, 0.5), (1, 0.5))
    assert m.gt_to_pred == [0, -1]


def test_extra_room():
    m = evaluate_scene([A], [A, FAR], STRUCTURED3D)
    assert _prf(m) == ((0.5, 1), (0.5, 1), (0.5, 1))
    assert m.pred_to_gt == [0, -1]


def test_two_overlapping_predictions_both_lose():
    m = evaluate_scene([A], [A, A + 3], STRUCTURED3D)
    assert m.pred_overlapping == [True, True]
    assert m.pred_to_gt == [0, -1]
    assert _prf(m) == ((0, 0), (0, 0), (0, 0))


@pytest.mark.parametrize(("start", "overlapping"), [(97, False), (96, True)])
def test_overlap_rule_tolerates_four_shared_columns_after_5x5_erosion(start, overlapping):
    right = np.array([[start, 10], [190, 10], [190, 100], [start, 100]])
    m = evaluate_scene([A, B], [A, right], STRUCTURED3D)
    assert m.pred_overlapping == [overlapping, overlapping]
    assert m.room_tp == (0 if overlapping else 2)


def test_scenecad_erodes_with_3x3():
    right = np.array([[98, 10], [190, 10], [190, 100], [98, 100]])  # 3 shared columns: 5x5 ok, 3x3 not
    assert evaluate_scene([A, B], [A, right], STRUCTURED3D).pred_overlapping == [False, False]
    assert evaluate_scene([A, B], [A, right], SCENECAD).pred_overlapping == [True, True]


def test_diagonal_wall_angle():
    gt = np.array([[40, 40], [160, 40], [160, 120], [120, 160], [40, 160]])
    assert evaluate_scene([gt], [gt], STRUCTURED3D).angle_tp == 5
    straightened = np.array([[40, 40], [160, 40], [160, 160], [40, 160]])  # the diagonal cut is missing
    m = evaluate_scene([gt], [straightened], STRUCTURED3D)
    assert m.room_tp == 1
    # GT (160, 120) and (120, 160) both look at (160, 160), 40 and 40 px away: no corner, no angle.
    assert m.pred_corner_tp[0].tolist() == [True, True, False, True]
    assert m.pred_angle_tp[0].tolist() == [True, True, False, True]
    assert (m.corner_tp, m.n_gt_corners, m.n_pred_corners) == (3, 5, 4)


def test_angle_flag_is_overwritten_by_a_later_gt_vertex():
    # A 2 px notch: its three GT vertices all map to the predicted corner (100, 100). The two convex
    # ones pass the angle test, the reflex one (listed last) fails and overwrites the flag; the corner
    # flag, set once, stays.
    gt = np.array([[98, 100], [10, 100], [10, 10], [100, 10], [100, 98], [98, 98]])
    m = evaluate_scene([gt], [A], STRUCTURED3D)
    assert m.pred_corner_tp[0].tolist() == [True, True, True, True]
    assert m.pred_angle_tp[0].tolist() == [True, True, False, True]
    rotated = np.roll(gt, 1, axis=0)  # now a convex vertex comes last and the flag survives
    assert evaluate_scene([rotated], [A], STRUCTURED3D).pred_angle_tp[0].tolist() == [True] * 4


def test_iou_threshold_is_strict_and_uses_the_plus_one():
    half = np.array([[10, 10], [55, 10], [55, 100], [10, 100]])  # 46 of A's 91 columns
    m = evaluate_scene([A], [half], STRUCTURED3D)
    assert m.gt_best_iou[0] == pytest.approx(46 * 91 / (91 * 91 + 1))
    assert m.gt_to_pred == [0]  # 0.5055 > 0.5
    narrower = np.array([[10, 10], [54, 10], [54, 100], [10, 100]])  # 45 columns: 0.4945
    assert evaluate_scene([A], [narrower], STRUCTURED3D).gt_to_pred == [-1]


def test_ignore_mask_forgives_wall_pixels():
    grown = np.array([[5, 5], [105, 5], [105, 105], [5, 105]])  # 101^2 vs 91^2: IoU 0.81
    walls = np.zeros((256, 256), bool)
    walls[5:106, 5:106] = True
    walls[10:101, 10:101] = False
    m = evaluate_scene([A], [grown], STRUCTURED3D, ignore_mask=walls)
    assert m.gt_best_iou[0] == pytest.approx(8281 / 8282)


def test_largest_gt_chooses_first_and_keeps_a_shared_prediction():
    # One prediction covering two GT rooms well enough for both: the larger GT is its partner.
    small = np.array([[10, 10], [60, 10], [60, 100], [10, 100]])
    large = np.array([[10, 10], [80, 10], [80, 100], [10, 100]])
    m = evaluate_scene([small, large], [large], Protocol(name="t", corner_threshold_px=10, min_gt_area_px=0))
    assert m.gt_to_pred == [0, 0]
    assert m.pred_to_gt == [1]


def test_small_gt_rooms_are_dropped_and_predicting_them_is_a_false_positive():
    tiny = np.array([[200, 200], [208, 200], [208, 208], [200, 208]])  # 64 px^2 < 100
    m = evaluate_scene([A, tiny], [A, tiny], STRUCTURED3D)
    assert (m.n_gt, m.gt_dropped_small) == (1, 1)
    assert (m.room_precision, m.room_recall) == (0.5, 1)


def test_gt_is_truncated_and_predictions_rounded():
    m = evaluate_scene([A + 0.9], [A + 0.6], STRUCTURED3D)
    assert m.gt_polygons[0].tolist() == A.tolist()
    assert m.pred_polygons[0].tolist() == (A + 1).tolist()


def test_no_prediction_and_no_ground_truth():
    m = evaluate_scene([A], [], STRUCTURED3D)
    assert _prf(m) == ((0, 0), (0, 0), (0, 0))
    with pytest.raises(InputError, match="no ground-truth room"):
        evaluate_scene([], [A], STRUCTURED3D)


def test_scenecad_scores_only_the_first_gt_and_reports_its_iou():
    m = evaluate_scene([A, FAR], [A, FAR], SCENECAD)
    assert m.n_gt == 1
    assert (m.room_precision, m.room_recall) == (0.5, 1)
    assert m.room_iou == pytest.approx(8281 / 8282)
    assert evaluate_scene([A], [FAR], SCENECAD).room_iou == 0.0


def test_corner_offsets_are_pred_minus_gt():
    pred = BIG.copy()
    pred[2] += [3, 4]
    m = evaluate_scene([BIG], [pred], STRUCTURED3D)
    assert sorted(np.hypot(*m.corner_offsets_px.T).tolist()) == [0, 0, 0, 5]
