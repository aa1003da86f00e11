"""The phase schedule as data: optimizer groups, the LR drop, and wall-clock budgets per phase.

Every phase gets a fresh AdamW and LR schedule (as the official code builds them per phase run), so the
parameters a phase adds (T/W rows for the diagonals) are trained from its first step.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from frinet_cli.model.config import LearningRates, PhaseConfig, TrainConfig

GROUPS = ("backbone", "encoder", "decoder", "sampling_offsets")


def group_of(name: str) -> str:
    """Official grouping by parameter name: sampling offsets first, then backbone / room decoder."""
    if "sampling_offsets" in name:
        return "sampling_offsets"
    if name.startswith("backbone."):
        return "backbone"
    if name.startswith("room_decoder."):
        return "decoder"
    return "encoder"  # transformer, input projections, queries, level embedding


def build_optimizer(model: nn.Module, lr: LearningRates, weight_decay: float) -> torch.optim.AdamW:
    """AdamW over the parameters that currently require gradients, one group per module family."""
    groups: dict[str, list] = {g: [] for g in GROUPS}
    for name, param in model.named_parameters():
        if param.requires_grad:
            groups[group_of(name)].append(param)
    param_groups = [
        {"params": params, "lr": getattr(lr, name), "base_lr": getattr(lr, name), "name": name}
        for name, params in groups.items() if params
    ]
    # The fused kernel updates every parameter in one pass instead of a dozen element-wise ops each
    # (a third of the optimizer's time on a CPU); it exists for CPU and CUDA tensors.
    fused = all(p.device.type in ("cpu", "cuda") for g in param_groups for p in g["params"])
    return torch.optim.AdamW(param_groups, weight_decay=weight_decay, fused=fused)


def phase_budgets_s(train: TrainConfig, phase_indices: list[int], explicit_minutes: list[float] | None
                    ) -> dict[int, float]:
    """Seconds allowed per phase (0 = unlimited): explicit minutes, or the run budget split by the
    selected phases' ``time_fraction`` (renormalised over the phases this run trains)."""
    if explicit_minutes is not None:
        return {i: 60.0 * m for i, m in zip(phase_indices, explicit_minutes)}
    if train.time_budget_min <= 0:
        return {i: 0.0 for i in phase_indices}
    fractions = [train.phases[i].time_fraction for i in phase_indices]
    total = sum(fractions) or float(len(fractions))
    return {i: 60.0 * train.time_budget_min * (f or 1.0) / total for i, f in zip(phase_indices, fractions)}


@dataclass
class LRSchedule:
    """The phase's rate: a linear rise over ``warmup_steps``, then x ``lr_drop_factor`` once the phase's
    progress reaches ``lr_drop_at``.

    Progress is the larger of the step fraction and the time fraction (when a budget applies), so a
    budget-limited phase still gets its low-LR tail. Once dropped it stays dropped (resumable state);
    the warm-up depends on the phase's step alone, so a resumed run gets the same rates.
    """

    phase: PhaseConfig
    total_steps: int
    budget_s: float
    dropped: bool = False

    def progress(self, step: int, elapsed_s: float) -> float:
        by_steps = step / self.total_steps if self.total_steps else 1.0
        by_time = elapsed_s / self.budget_s if self.budget_s > 0 else 0.0
        return max(by_steps, by_time)

    def factor(self, step: int) -> float:
        """Multiplier of the base rates for the step after ``step`` steps of the phase."""
        warmup = self.phase.warmup_steps
        rising = min(1.0, (step + 1) / warmup) if warmup else 1.0
        return rising * (self.phase.lr_drop_factor if self.dropped else 1.0)

    def update(self, optimizer: torch.optim.Optimizer, step: int, elapsed_s: float) -> None:
        if not self.dropped and self.progress(step, elapsed_s) >= self.phase.lr_drop_at:
            self.dropped = True
        self.apply(optimizer, step)

    def apply(self, optimizer: torch.optim.Optimizer, step: int) -> None:
        factor = self.factor(step)
        for group in optimizer.param_groups:
            group["lr"] = group["base_lr"] * factor
