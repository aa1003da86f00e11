"""Hungarian matching of predicted rooms to ground-truth rooms on occupancy (official behaviour).

The cost is the phase union's own reconstruction term, averaged over the query points
(:meth:`SoftUnion.matching_cost`, :meth:`HardUnion.matching_cost`). As in the released
code the assignment is rectangular (m predictions x M_i GT rooms, no empty-room columns); empty rooms
enter only through the loss target, where unmatched predictions get an all-zero occupancy. If an
image has more GT rooms than room slots, the extra GT rooms stay unmatched.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from frinet_cli.model.union import RoomUnion


@torch.no_grad()
def match_rooms(occupancy: torch.Tensor, gt_occupancy: list[torch.Tensor], union: RoomUnion
                ) -> list[tuple[np.ndarray, np.ndarray]]:
    """occupancy [B, m, n]; gt_occupancy: per image [M_i, n]. Returns (pred_idx, gt_idx) per image."""
    matches = []
    for pred, gt in zip(occupancy, gt_occupancy):
        if gt.shape[0] == 0:
            matches.append((np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
            continue
        cost = union.matching_cost(pred.float(), gt.to(pred.device).float()).cpu().numpy()
        rows, cols = linear_sum_assignment(cost)
        matches.append((rows.astype(np.int64), cols.astype(np.int64)))
    return matches


def matched_target(occupancy: torch.Tensor, gt_occupancy: list[torch.Tensor],
                   matches: list[tuple[np.ndarray, np.ndarray]]) -> torch.Tensor:
    """The padded target [B, m, n]: each matched slot holds its GT room, every other slot is empty (0)."""
    target = torch.zeros_like(occupancy)
    for b, (rows, cols) in enumerate(matches):
        if len(rows):
            target[b, torch.as_tensor(rows, device=target.device)] = (
                gt_occupancy[b].to(target.device, target.dtype)[torch.as_tensor(cols, device=target.device)])
    return target
