"""Validation pass: occupancy of every room on the validation grid, scored by the configured metrics."""

from __future__ import annotations

import torch
from torch.utils.data import DataLoader

from frinet_cli.model.frinet import FRINet
from frinet_cli.training.metrics import build_metrics, image_rooms


@torch.no_grad()
def validate(model: FRINet, loader: DataLoader, metric_names, device: torch.device) -> dict[str, float]:
    """Float32 (no autocast), so that a run's numbers do not depend on the machine's precision."""
    metrics = build_metrics(metric_names)
    was_training = model.training
    model.eval()
    images = 0
    try:
        for batch in loader:
            out = model(batch["image"].to(device), batch["query"].to(device))
            inside = model.union.inside(out["occupancy"])
            for b, gt in enumerate(batch["occupancy"]):
                rooms = image_rooms(inside[b], gt)
                for metric in metrics:
                    metric.update(rooms)
            images += len(batch["occupancy"])
    finally:
        model.train(was_training)
    return {"images": images} | {m.name: m.compute() for m in metrics}
