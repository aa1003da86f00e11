import numpy as np
import torch

from frinet_cli.model.losses import hard_loss, phase_loss, soft_loss
from frinet_cli.model.matcher import match_rooms, matched_target, occupancy_cost


def test_cost_matches_the_elementwise_definition():
    torch.manual_seed(0)
    pred, gt = torch.rand(3, 50) * 1.4 - 0.2, (torch.rand(2, 50) > 0.5).float()
    soft = ((pred[:, None] - gt[None]) ** 2).mean(-1)
    hard = ((1 - gt[None]) * (1 - pred[:, None].clamp(max=1)) + gt[None] * pred[:, None].clamp(min=0)).mean(-1)
    torch.testing.assert_close(occupancy_cost(pred, gt, "soft"), soft)
    torch.testing.assert_close(occupancy_cost(pred, gt, "hard"), hard)


def test_hungarian_recovers_a_permutation_and_pads_empty_rooms():
    gt = torch.tensor([[1, 1, 0, 0, 0, 0], [0, 0, 1, 1, 0, 0]], dtype=torch.float32)
    soft = torch.zeros(1, 4, 6)
    soft[0, 3] = gt[0] * 0.9
    soft[0, 1] = gt[1] * 0.8
    (rows, cols), = match_rooms(soft, [gt], "soft")
    assert dict(zip(rows.tolist(), cols.tolist())) == {3: 0, 1: 1}
    target = matched_target(soft, [gt], [(rows, cols)])
    assert torch.equal(target[0, 3], gt[0]) and torch.equal(target[0, 1], gt[1])
    assert target[0, 0].sum() == 0 and target[0, 2].sum() == 0
    hard = 1 - soft  # hard union: 0 inside
    (rows_h, cols_h), = match_rooms(hard, [gt], "hard")
    assert dict(zip(rows_h.tolist(), cols_h.tolist())) == {3: 0, 1: 1}
    (rows_e, cols_e), = match_rooms(soft, [torch.zeros(0, 6)], "soft")
    assert len(rows_e) == len(cols_e) == 0


def test_soft_loss_known_values():
    occ = torch.tensor([[[1.0, 0.5]]])
    target = torch.tensor([[[1.0, 0.0]]])
    t = torch.tensor([[-0.5, 0.3], [1.25, 1.0]])
    w = torch.tensor([[0.0], [1.5]])
    out = soft_loss(occ, target, t, w)
    assert out["reconstruction"].item() == 0.125          # (0 + 0.25) / 2
    assert out["selection"].item() == 0.75               # 0.5 below 0 + 0.25 above 1
    assert out["merge"].item() == 1.5                    # |0 - 1| + |1.5 - 1|
    assert out["loss"].item() == 0.125 + 0.75 + 1.5


def test_hard_loss_known_values():
    # Inside points want S* = 0, outside points want S* >= 1.
    occ = torch.tensor([[[0.0, 0.25, 2.0, 0.5]]])
    target = torch.tensor([[[1.0, 1.0, 0.0, 0.0]]])
    t = torch.tensor([0.005, -0.02, 0.01, 0.6])
    out = hard_loss(occ, target, t, gamma=0.01)
    assert np.isclose(out["reconstruction"].item(), (0 + 0.25 + 0 + 0.5) / 4)
    assert np.isclose(out["selection"].item(), 0.005 + 0.02 + 0.99 + 0.4)
    same = phase_loss("hard", occ, target, t, None, 0.01)
    assert same["loss"].item() == out["loss"].item()
