import numpy as np
import pytest
import torch

from frinet_cli.errors import ConfigError
from frinet_cli.model.matcher import match_rooms, matched_target
from frinet_cli.model.union import HardUnion, SoftUnion, get_union

SOFT, HARD = SoftUnion(), HardUnion(gamma=0.01)


def test_cost_matches_the_elementwise_definition():
    torch.manual_seed(0)
    pred, gt = torch.rand(3, 50) * 1.4 - 0.2, (torch.rand(2, 50) > 0.5).float()
    soft = ((pred[:, None] - gt[None]) ** 2).mean(-1)
    hard = ((1 - gt[None]) * (1 - pred[:, None].clamp(max=1)) + gt[None] * pred[:, None].clamp(min=0)).mean(-1)
    torch.testing.assert_close(SOFT.matching_cost(pred, gt), soft)
    torch.testing.assert_close(HARD.matching_cost(pred, gt), hard)


def test_cost_is_the_loss_of_one_pair():
    """The matching cost of a (prediction, GT room) pair is the union's reconstruction loss on them."""
    torch.manual_seed(1)
    pred, gt = torch.rand(1, 40) * 1.4 - 0.2, (torch.rand(1, 40) > 0.5).float()
    t, w = torch.rand(4, 2), torch.rand(2, 1)
    for union in (SOFT, HARD):
        loss = union.loss(pred, gt, t, w)["reconstruction"]
        torch.testing.assert_close(union.matching_cost(pred, gt)[0, 0], loss)


def test_hungarian_recovers_a_permutation_and_pads_empty_rooms():
    gt = torch.tensor([[1, 1, 0, 0, 0, 0], [0, 0, 1, 1, 0, 0]], dtype=torch.float32)
    soft = torch.zeros(1, 4, 6)
    soft[0, 3] = gt[0] * 0.9
    soft[0, 1] = gt[1] * 0.8
    (rows, cols), = match_rooms(soft, [gt], SOFT)
    assert dict(zip(rows.tolist(), cols.tolist())) == {3: 0, 1: 1}
    target = matched_target(soft, [gt], [(rows, cols)])
    assert torch.equal(target[0, 3], gt[0]) and torch.equal(target[0, 1], gt[1])
    assert target[0, 0].sum() == 0 and target[0, 2].sum() == 0
    hard = 1 - soft  # hard union: 0 inside
    (rows_h, cols_h), = match_rooms(hard, [gt], HARD)
    assert dict(zip(rows_h.tolist(), cols_h.tolist())) == {3: 0, 1: 1}
    (rows_e, cols_e), = match_rooms(soft, [torch.zeros(0, 6)], SOFT)
    assert len(rows_e) == len(cols_e) == 0


def test_soft_loss_known_values():
    occ = torch.tensor([[[1.0, 0.5]]])
    target = torch.tensor([[[1.0, 0.0]]])
    t = torch.tensor([[-0.5, 0.3], [1.25, 1.0]])
    w = torch.tensor([[0.0], [1.5]])
    out = SOFT.loss(occ, target, t, w)
    assert out["reconstruction"].item() == 0.125          # (0 + 0.25) / 2
    assert out["selection"].item() == 0.75               # 0.5 below 0 + 0.25 above 1
    assert out["merge"].item() == 1.5                    # |0 - 1| + |1.5 - 1|
    assert out["loss"].item() == 0.125 + 0.75 + 1.5


def test_hard_loss_known_values():
    # Inside points want S* = 0, outside points want S* >= 1.
    occ = torch.tensor([[[0.0, 0.25, 2.0, 0.5]]])
    target = torch.tensor([[[1.0, 1.0, 0.0, 0.0]]])
    t = torch.tensor([0.005, -0.02, 0.01, 0.6])
    out = HARD.loss(occ, target, t)
    assert np.isclose(out["reconstruction"].item(), (0 + 0.25 + 0 + 0.5) / 4)
    assert np.isclose(out["selection"].item(), 0.005 + 0.02 + 0.99 + 0.4)


def test_unions_have_opposite_polarity():
    """Soft: 1 = inside, from 1/2 up; hard: 0 = inside, within gamma of 0 (a negative S* is inside too)."""
    soft = torch.tensor([1.0, 0.5, 0.49, 0.0])
    hard = torch.tensor([-0.1, 0.009, 0.011, 2.0])
    assert SOFT.inside(soft).tolist() == [True, True, False, False]
    assert HARD.inside(hard).tolist() == [True, True, False, False]
    assert SOFT.room_score(soft[None]).item() == 1.0 and HARD.room_score(hard[None]).item() == 1.0


def test_unions_by_name_carry_the_models_gamma():
    assert get_union("soft", 0.05) == SoftUnion() and get_union("hard", 0.05) == HardUnion(gamma=0.05)
    with pytest.raises(ConfigError, match="union"):
        get_union("fuzzy", 0.01)
