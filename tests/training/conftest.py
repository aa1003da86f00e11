"""Tiny floorplan scenes made in memory, yielding contract-D samples (image, query, occupancy, ...)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import torch
from shapely.geometry import Polygon
from torch.utils.data import Dataset


def rectangle(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def l_shape(x0, y0, x1, y1, cut_x, cut_y) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, cut_y], [cut_x, cut_y], [cut_x, y1], [x0, y1]], dtype=np.float64)


def scene_rooms(index: int, size: int) -> list[np.ndarray]:
    """A deterministic plan of 2-3 rooms in a size x size image."""
    s = size / 128
    plans = [
        [rectangle(20, 20, 60, 100), rectangle(62, 20, 108, 60), rectangle(62, 62, 108, 100)],
        [l_shape(16, 16, 80, 110, 48, 64), rectangle(82, 16, 112, 110)],
        [rectangle(10, 30, 118, 60), rectangle(10, 62, 60, 100)],
        [rectangle(30, 10, 98, 50), l_shape(30, 52, 98, 118, 64, 84)],
    ]
    return [room * s for room in plans[index % len(plans)]]


def draw_walls(rooms: list[np.ndarray], size: int) -> np.ndarray:
    """Density image: bright 2-px walls along every room boundary."""
    image = np.zeros((size, size), dtype=np.float32)
    for room in rooms:
        for a, b in zip(room, np.roll(room, -1, axis=0)):
            t = np.linspace(0, 1, int(np.abs(b - a).max() * 2) + 2)[:, None]
            points = np.rint(a + t * (b - a)).astype(int)
            for dx in (-1, 0):
                for dy in (-1, 0):
                    x = np.clip(points[:, 0] + dx, 0, size - 1)
                    y = np.clip(points[:, 1] + dy, 0, size - 1)
                    image[y, x] = 1.0
    return image


def grid_query(size: int, grid: int) -> np.ndarray:
    stride = size // grid
    offset = round(stride / 4)
    values = np.arange(grid) * stride + offset
    xs, ys = np.meshgrid(values, values, indexing="xy")
    return np.stack([xs.ravel(), ys.ravel()], -1).astype(np.float32)


class ToyScenes(Dataset):
    """Contract-D samples of ``scene_rooms``; ``augment`` flips horizontally with NumPy's global RNG."""

    def __init__(self, count: int = 4, size: int = 128, grid: int = 32, augment: bool = False):
        self.count, self.size, self.grid, self.augment = count, size, grid, augment

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, index: int) -> dict:
        rooms = scene_rooms(index, self.size)
        if self.augment and np.random.rand() < 0.5:
            rooms = [np.stack([self.size - 1 - r[:, 0], r[:, 1]], -1) for r in rooms]
        image = draw_walls(rooms, self.size)
        query = grid_query(self.size, self.grid)
        occupancy = np.stack([
            shapely.intersects_xy(Polygon(r), query[:, 0], query[:, 1]).astype(np.float32) for r in rooms
        ])
        return {
            "image": torch.from_numpy(image)[None],
            "query": torch.from_numpy(query),
            "occupancy": torch.from_numpy(occupancy),
            "polygons": rooms,
            "image_id": index,
        }


def collate(batch: list[dict]) -> dict:
    return {
        "image": torch.stack([b["image"] for b in batch]),
        "query": torch.stack([b["query"] for b in batch]),
        "occupancy": [b["occupancy"] for b in batch],
        "polygons": [b["polygons"] for b in batch],
        "image_id": torch.tensor([b["image_id"] for b in batch], dtype=torch.long),
    }


def tiny_preset(epochs: int = 1, lr: float = 1e-3, **train_changes):
    """A small model and schedule (64^2 images, 16^2 query grid) that trains in seconds on a CPU."""
    import dataclasses

    from frinet_cli.model.config import LearningRates, cpu_preset, three_phases

    base = cpu_preset()
    model = dataclasses.replace(
        base.model, image_size=64, feature_layers=(1, 2), extra_levels=1, d_model=64, n_heads=4, ffn_dim=128,
        enc_layers=1, dec_layers=2, num_rooms=4, queries_per_room=2, lines_per_family=16, convexes=8,
        line_mlp_hidden=128,
    )
    train = dataclasses.replace(
        base.train, batch_size=2, grid_size=16, num_workers=0, time_budget_min=0.0, log_every=1,
        checkpoint_every=1000, val_max_images=0, phases=three_phases(epochs, (0.5, 0.25, 0.25)),
        lr=LearningRates(decoder=lr, encoder=lr, backbone=lr, sampling_offsets=lr / 10),
    )
    train = dataclasses.replace(train, **train_changes)
    return dataclasses.replace(base, name="tiny", model=model, train=train).validate()


class Repeated(Dataset):
    """``times`` copies of a dataset back to back (more steps per epoch, fewer per-epoch overheads)."""

    def __init__(self, dataset: Dataset, times: int):
        self.dataset, self.times = dataset, times

    def __len__(self) -> int:
        return len(self.dataset) * self.times

    def __getitem__(self, index: int):
        return self.dataset[index % len(self.dataset)]


@pytest.fixture
def toy():
    """The helpers above, for tests (importlib import mode: test modules cannot import this file)."""

    class Toy:
        scenes = ToyScenes
        repeated = Repeated

    Toy.collate = staticmethod(collate)
    Toy.preset = staticmethod(tiny_preset)
    return Toy
