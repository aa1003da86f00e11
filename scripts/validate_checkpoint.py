"""The trainer's validation metrics for any checkpoint on a dataset's val split.

Gives a run's starting point (e.g. the bundled model before a fine-tune) on the same yardstick, images
and grid as the validation records in ``metrics.jsonl``::

    python scripts/validate_checkpoint.py src/frinet_cli/models/frinet-cpu.pt data/synth-v1
"""

from __future__ import annotations

import argparse
import json

import torch
from torch.utils.data import DataLoader, Subset

from frinet_cli.checkpoints import load_checkpoint
from frinet_cli.data import collate_rooms
from frinet_cli.training.datasets import validation_dataset
from frinet_cli.training.validation import validate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("data", help="dataset folder with annotations/<split>.json")
    parser.add_argument("--split", default="val")
    parser.add_argument("--images", type=int, default=None,
                        help="first N images (default: the checkpoint's val_max_images, 0 = all)")
    args = parser.parse_args()
    model, config, _ = load_checkpoint(args.checkpoint)
    t = config.train
    val = validation_dataset(args.data, config, args.split)
    limit = t.val_max_images if args.images is None else args.images
    if limit and len(val) > limit:
        val = Subset(val, range(limit))
    loader = DataLoader(val, batch_size=t.batch_size, shuffle=False, collate_fn=collate_rooms, num_workers=0)
    print(json.dumps(validate(model, loader, t.metrics, torch.device("cpu"))))


if __name__ == "__main__":
    main()
