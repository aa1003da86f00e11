"""Which torch device a command runs on: one resolver for training and inference."""

from __future__ import annotations

import torch

from frinet_cli.errors import UsageError

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(choice: str, local_rank: int = 0) -> torch.device:
    """``auto`` | ``cpu`` | ``cuda`` | ``cuda:N`` -> a device; ``cuda`` picks the local rank's GPU."""
    explicit_index = choice.startswith("cuda:") and choice[5:].isdigit()
    if choice not in DEVICES and not explicit_index:
        raise UsageError(f"--device must be one of {', '.join(DEVICES)} or cuda:N, got {choice!r}")
    if choice.startswith("cuda") and not torch.cuda.is_available():
        raise UsageError(f"--device {choice} was asked for but no CUDA device is available")
    if explicit_index:
        return torch.device(choice)
    if choice == "cuda" or (choice == "auto" and torch.cuda.is_available()):
        return torch.device("cuda", local_rank % max(torch.cuda.device_count(), 1))
    return torch.device("cpu")
