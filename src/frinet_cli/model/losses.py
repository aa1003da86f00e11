"""The per-phase losses, exactly as the paper's eqs. (7)-(11) and the official ``SetCriterion``.

Reconstruction terms are plain means over batch x rooms x points (= the paper's (1/m) sum E[...],
averaged over the batch); the regularisers are *sums* over every entry of the global T and W with
weight 1, as in the released code.
"""

from __future__ import annotations

import torch


def soft_loss(occupancy: torch.Tensor, target: torch.Tensor, selection: torch.Tensor,
              merge: torch.Tensor) -> dict[str, torch.Tensor]:
    """L+ = mean (S+ - target)^2 + sum_T [max(-t, 0) + max(t - 1, 0)] + sum_W |w - 1|."""
    reconstruction = ((occupancy - target) ** 2).mean()
    selection_bounds = (torch.relu(-selection) + torch.relu(selection - 1)).sum()
    merge_term = (merge - 1).abs().sum()
    return {
        "loss": reconstruction + selection_bounds + merge_term,
        "reconstruction": reconstruction,
        "selection": selection_bounds,
        "merge": merge_term,
    }


def hard_loss(occupancy: torch.Tensor, target: torch.Tensor, selection: torch.Tensor,
              gamma: float) -> dict[str, torch.Tensor]:
    """L* = mean[(1 - g)(1 - min(S*, 1)) + g max(S*, 0)] + sum_T [1(t < gamma)|t| + 1(t >= gamma)|t - 1|]."""
    reconstruction = ((1 - target) * (1 - occupancy.clamp(max=1)) + target * occupancy.clamp(min=0)).mean()
    binarisation = torch.where(selection < gamma, selection.abs(), (selection - 1).abs()).sum()
    return {"loss": reconstruction + binarisation, "reconstruction": reconstruction, "selection": binarisation}


def phase_loss(union: str, occupancy: torch.Tensor, target: torch.Tensor, selection: torch.Tensor,
               merge: torch.Tensor, gamma: float) -> dict[str, torch.Tensor]:
    """The loss of the phase's union: ``soft`` -> L+, ``hard`` -> L*. ``selection`` is the T parameter."""
    if union == "soft":
        return soft_loss(occupancy, target, selection, merge)
    return hard_loss(occupancy, target, selection, gamma)
