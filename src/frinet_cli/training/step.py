"""One optimizer step: forward, Hungarian matching, the phase union's loss, backward, AdamW.

The trainer and the benchmarks run this same function, so a profile or a throughput number is the
trainer's. Which precision a step runs in is decided once from the device (:meth:`StepOptions.for_device`).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from frinet_cli.model.config import TrainConfig
from frinet_cli.model.frinet import FRINet
from frinet_cli.model.matcher import match_rooms, matched_target


def cpu_has_native_bf16() -> bool:
    """AMX-BF16 or AVX512-BF16: bfloat16 convolutions and matrix products beat float32 on this CPU.

    Without them oneDNN emulates bfloat16 and autocast would make a step slower, not faster.
    """
    checks = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
    return any(getattr(torch.cpu, name, lambda: False)() for name in checks)


@dataclass(frozen=True)
class StepOptions:
    device: torch.device
    autocast_dtype: torch.dtype | None = None  # the network's precision under autocast; None = float32
    grad_clip: float = 0.0

    @classmethod
    def for_device(cls, train: TrainConfig, device: torch.device) -> StepOptions:
        """The trainer's choice when ``train.amp``: bfloat16 (float16 on an older GPU) where the device
        computes it natively, float32 elsewhere."""
        dtype = None
        if train.amp and device.type == "cuda":
            dtype = torch.bfloat16 if torch.cuda.is_bf16_supported() else torch.float16
        elif train.amp and device.type == "cpu" and cpu_has_native_bf16():
            dtype = torch.bfloat16
        return cls(device, dtype, train.grad_clip)

    @classmethod
    def baseline(cls, device: torch.device) -> StepOptions:
        return cls(device)

    def describe(self) -> str:
        return f"{self.device.type}, {'float32' if self.autocast_dtype is None else self.autocast_dtype}"


def train_step(net: nn.Module, model: FRINet, optimizer: torch.optim.Optimizer,
               scaler: torch.amp.GradScaler | None, batch: dict, options: StepOptions) -> dict[str, float]:
    """``net`` is ``model`` or its DDP wrapper. Returns the loss terms as floats."""
    device, dtype = options.device, options.autocast_dtype
    images = batch["image"].to(device, non_blocking=True)
    query = batch["query"].to(device, non_blocking=True)
    gt = [g.to(device) for g in batch["occupancy"]]
    with torch.autocast(device.type, dtype=dtype, enabled=dtype is not None):
        out = net(images, query)
    occupancy, union = out["occupancy"], model.union
    target = matched_target(occupancy, gt, match_rooms(occupancy.detach(), gt, union))
    decoder = model.room_decoder
    losses = union.loss(occupancy, target, decoder.selection, decoder.merge)
    optimizer.zero_grad(set_to_none=True)
    if scaler is not None:
        scaler.scale(losses["loss"]).backward()
        scaler.unscale_(optimizer)
    else:
        losses["loss"].backward()
    if options.grad_clip > 0:
        torch.nn.utils.clip_grad_norm_([p for p in model.parameters() if p.requires_grad], options.grad_clip)
    if scaler is not None:
        scaler.step(optimizer)
        scaler.update()
    else:
        optimizer.step()
    return {k: float(v.detach()) for k, v in losses.items()}
