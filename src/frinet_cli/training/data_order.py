"""Reproducible data order: which samples, in which order, with which augmentation seed.

The order of epoch e in phase p is a permutation drawn from ``(seed, phase, epoch)`` alone, and every
sample gets its own seed from the same source. Before a sample is loaded, Python's, NumPy's and
torch's global RNGs are seeded with it (and restored afterwards), so the dataset's random augmentation
depends only on the sample's place in the schedule, not on which worker loads it or whether the run
was interrupted. Resuming at batch k of an epoch is then just starting the batch list at k.
"""

from __future__ import annotations

import random

import numpy as np
import torch
from torch.utils.data import Dataset, Sampler

_SEED_MIX = (1_000_003, 10_007)


def _generator(seed: int, phase: int, epoch: int) -> torch.Generator:
    g = torch.Generator()
    g.manual_seed(seed * _SEED_MIX[0] + phase * _SEED_MIX[1] + epoch)
    return g


class EpochBatches(Sampler):
    """Batches of ``(index, sample_seed)`` for one epoch, for this rank, starting at ``start_batch``.

    Every rank takes an interleaved share of the same permutation; incomplete batches are dropped
    (``drop_last`` as in the official code), so all ranks run the same number of steps.
    """

    def __init__(self, size: int, batch_size: int, seed: int, phase: int, epoch: int, shuffle: bool = True,
                 rank: int = 0, world_size: int = 1, start_batch: int = 0):
        g = _generator(seed, phase, epoch)
        order = torch.randperm(size, generator=g) if shuffle else torch.arange(size)
        sample_seeds = torch.randint(0, 2**31 - 1, (size,), generator=g)
        share = size // world_size
        mine = order[rank : share * world_size : world_size]
        self.batches_per_epoch = share // batch_size
        self.batches = [
            [(int(i), int(sample_seeds[i])) for i in mine[b * batch_size : (b + 1) * batch_size]]
            for b in range(start_batch, self.batches_per_epoch)
        ]

    def __iter__(self):
        return iter(self.batches)

    def __len__(self) -> int:
        return len(self.batches)


def batches_per_epoch(size: int, batch_size: int, world_size: int = 1) -> int:
    return (size // world_size) // batch_size


class SeededSamples(Dataset):
    """Wraps a dataset so that item ``(index, seed)`` is loaded under seeded global RNGs."""

    def __init__(self, dataset: Dataset):
        self.dataset = dataset

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, item):
        index, seed = item
        py_state, np_state = random.getstate(), np.random.get_state()
        with torch.random.fork_rng(devices=[]):
            random.seed(seed)
            np.random.seed(seed)
            torch.manual_seed(seed)
            try:
                return self.dataset[index]
            finally:
                random.setstate(py_state)
                np.random.set_state(np_state)
