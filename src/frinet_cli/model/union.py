"""The two unions that assemble a room from its convexes, one object each.

Everything that depends on the union a phase uses lives here: the occupancy, the inside test, the
Hungarian matching cost, the loss and the room score. The rest of the code asks the phase's union and
never compares its name.

* ``soft`` (phases 0 and 1): S+ = clamp(sum_j W_j clamp(1 - C_j, 0, 1), 0, 1), trained towards 1
  inside a room and 0 outside. **1 = inside.**
* ``hard`` (phase 2 and inference): S* = min_j C_j, trained towards 0 inside and >= 1 outside.
  **0 = inside.**

Inside, one rule per union, the same for every caller (validation during training, inference):

* soft: S+ >= 1/2, halfway between its targets (S+ has no exact inside value: it is a weighted sum);
* hard: S* < gamma. S* is exactly 0 inside a convex (every line it selects has ReLU 0 there) and grows
  outside it, so "within gamma of 0" is inside the polygon the inference draws from the lines (at
  outline level 0). gamma is the model's T binarisation threshold; a negative S* (from a slightly
  negative T) is inside too. On the bundled model this is the inference's previous |S*| < gamma to
  the last digit (200 synthetic scenes), where S* < 1/2 (the validation's previous rule) lost 0.2
  room F1 to a few more weak rooms.

A convex that selects no line (its column of T below gamma everywhere) has C = 0 everywhere and would be
inside at every point; the inference leaves such convexes out before asking (``Predictor.predict_image``).
Training never leaves one: the hard loss punishes it at every outside point.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from frinet_cli.errors import ConfigError

SOFT_INSIDE_FROM = 0.5  # halfway between S+'s targets 0 (outside) and 1 (inside)


@dataclass(frozen=True)
class SoftUnion:
    """S+ with the loss L+ (paper eq. 7-9): MSE + the bounds of T + sum |W - 1|."""

    name = "soft"
    uses_merge = True  # W takes part (and trains)

    def occupancy(self, convex: torch.Tensor, merge: torch.Tensor | None) -> torch.Tensor:
        """[B, R, n, convexes] -> [B, R, n] in [0, 1].

        The clamps are ``hardtanh``: the same values, and a backward of one kernel where ``clamp``'s
        takes several (29 vs 79 ms a step for the cpu preset's [8, 14, 1024, 64] tensors on this CPU).
        Their gradients differ only at exactly 0 or 1, where nothing upstream has a gradient anyway
        (C = 0 only where every ReLU of h1 is 0).
        """
        inside = F.hardtanh(1 - convex, 0.0, 1.0)
        return F.hardtanh((inside @ merge).squeeze(-1), 0.0, 1.0)

    def inside(self, occupancy: torch.Tensor) -> torch.Tensor:
        return occupancy >= SOFT_INSIDE_FROM

    def room_score(self, occupancy: torch.Tensor) -> torch.Tensor:
        """[..., n] -> [...] in [0, 1]: how inside the most inside query point is."""
        return occupancy.max(-1).values

    def matching_cost(self, pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
        """pred [..., m, n], gt [..., M, n] in {0, 1} -> mean (S+ - g)^2 as [..., m, M], one matrix product."""
        n = pred.shape[-1]
        return ((pred**2).sum(-1, keepdim=True) - 2 * pred @ gt.transpose(-1, -2)
                + (gt**2).sum(-1)[..., None, :]) / n

    def loss(self, occupancy: torch.Tensor, target: torch.Tensor, selection: torch.Tensor,
             merge: torch.Tensor | None) -> dict[str, torch.Tensor]:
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


@dataclass(frozen=True)
class HardUnion:
    """S* with the loss L* (paper eq. 10-11): hard reconstruction + binarisation of T at ``gamma``."""

    gamma: float = 0.01
    name = "hard"
    uses_merge = False  # W plays no part: the minimum over convexes needs no weights

    def occupancy(self, convex: torch.Tensor, merge: torch.Tensor | None = None) -> torch.Tensor:
        """[B, R, n, convexes] -> [B, R, n], 0 inside a convex and > 0 outside."""
        return convex.min(-1).values

    def inside(self, occupancy: torch.Tensor) -> torch.Tensor:
        return occupancy < self.gamma

    def room_score(self, occupancy: torch.Tensor) -> torch.Tensor:
        return 1 - occupancy.min(-1).values.clamp(0, 1)

    def matching_cost(self, pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
        """mean (1 - g)(1 - min(S*, 1)) + g max(S*, 0) as [..., m, M]: affine in g, one matrix product."""
        n = pred.shape[-1]
        outside = 1 - pred.clamp(max=1)
        inside = pred.clamp(min=0)
        return (outside.sum(-1, keepdim=True) + (inside - outside) @ gt.transpose(-1, -2)) / n

    def loss(self, occupancy: torch.Tensor, target: torch.Tensor, selection: torch.Tensor,
             merge: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """L* = mean[(1 - g)(1 - min(S*, 1)) + g max(S*, 0)]
        + sum_T [1(t < gamma)|t| + 1(t >= gamma)|t - 1|]."""
        reconstruction = ((1 - target) * (1 - occupancy.clamp(max=1)) + target * occupancy.clamp(min=0)).mean()
        binarisation = torch.where(selection < self.gamma, selection.abs(), (selection - 1).abs()).sum()
        return {"loss": reconstruction + binarisation, "reconstruction": reconstruction, "selection": binarisation}


RoomUnion = SoftUnion | HardUnion
UNION_NAMES = (SoftUnion.name, HardUnion.name)


def get_union(name: str, gamma: float) -> RoomUnion:
    """The union a phase config names; ``gamma`` is the model's (``ModelConfig.gamma``)."""
    if name == SoftUnion.name:
        return SoftUnion()
    if name == HardUnion.name:
        return HardUnion(gamma)
    raise ConfigError(f"unknown union {name!r}; choose one of {', '.join(UNION_NAMES)}")
