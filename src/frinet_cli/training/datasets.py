"""The training and validation datasets of a run, built from the model-ready folder (contract C/D)."""

from __future__ import annotations

from pathlib import Path

from frinet_cli.errors import InputError
from frinet_cli.model.config import Preset


def training_datasets(root: str | Path, config: Preset):
    """(train set, val set or None, collate) at the model's resolution and the preset's query grid.

    The datasets resize images to ``config.model.image_size`` and give queries and polygons in the
    pixel coordinates of the resized image, which the model maps to query space exactly.
    """
    from frinet_cli.data import FloorplanDataset, collate_rooms

    root = Path(root)
    if not (root / "annotations" / "train.json").is_file():
        raise InputError("not a dataset folder: no annotations/train.json (make one with 'frinet synth')", root)
    model, train = config.model, config.train
    common = dict(channels=model.in_channels, use_height=model.use_height, grid_size=train.grid_size,
                  image_size=model.image_size, seed=train.seed)
    train_set = FloorplanDataset(root, split="train", augment=train.augment, query=train.query,
                                 n_random=train.grid_size**2, **common)
    val_set = None
    if (root / "annotations" / "val.json").is_file():
        val_set = FloorplanDataset(root, split="val", augment=False, query="grid", **common)
    return train_set, val_set, collate_rooms
