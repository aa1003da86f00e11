"""The training and validation datasets of a run, built from model-ready folders (docs/architecture.md)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from torch.utils.data import ConcatDataset

from frinet_cli.errors import InputError
from frinet_cli.model.config import Preset


class TrainingMix(ConcatDataset):
    """Several folders' training splits as one; a new epoch reaches every part's augmentation."""

    def set_epoch(self, epoch: int) -> None:
        for part in self.datasets:
            part.set_epoch(epoch)


def training_datasets(roots: str | Path | Sequence[str | Path], config: Preset):
    """(train set, val set or None, collate) at the model's resolution and the preset's query grid.

    With several folders the training splits are concatenated (a folder may bring a validation split
    alone) and the validation split is the first folder's that has one, so a run keeps one fixed
    yardstick however its training data is mixed.
    The datasets resize images to ``config.model.image_size`` and give queries and polygons in the
    pixel coordinates of the resized image, which the model maps to query space exactly.
    """
    from frinet_cli.data import FloorplanDataset, collate_rooms

    roots = [Path(roots)] if isinstance(roots, (str, Path)) else [Path(r) for r in roots]
    train = config.train
    parts, val_set = [], None
    for root in roots:
        if not (root / "annotations" / "train.json").is_file():
            raise InputError("not a dataset folder: no annotations/train.json (make one with 'frinet synth')", root)
        part = FloorplanDataset(root, split="train", augment=train.augment, query=train.query,
                                n_random=train.grid_size**2, **_sample_settings(config))
        if len(part):
            parts.append(part)
        if val_set is None and (root / "annotations" / "val.json").is_file():
            val = validation_dataset(root, config)
            val_set = val if len(val) else None
    if not parts:
        raise InputError("no training images: every dataset folder's train split is empty", roots[0])
    train_set = parts[0] if len(parts) == 1 else TrainingMix(parts)
    return train_set, val_set, collate_rooms


def validation_dataset(root: str | Path, config: Preset, split: str = "val"):
    """A split as the trainer validates on it: no augmentation, the fixed query grid."""
    from frinet_cli.data import FloorplanDataset

    return FloorplanDataset(root, split=split, augment=False, query="grid", **_sample_settings(config))


def _sample_settings(config: Preset) -> dict:
    model, train = config.model, config.train
    return dict(channels=model.in_channels, use_height=model.use_height, grid_size=train.grid_size,
                image_size=model.image_size, seed=train.seed)
