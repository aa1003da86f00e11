"""The training sample (docs/architecture.md, *Dataset layout*): image, query points, GT room occupancy and polygons.

One loader for Structured3D and SceneCAD as RoomFormer distributes them and for frinet's synthetic
data: all three are ``<split>/<file>.png`` images with ``annotations/<split>.json`` COCO polygons, and
optionally ``height/`` images. Doors and windows are not rooms and are left out of the occupancy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from PIL import Image

from frinet_cli.data.augment import augment_image, augment_points, sample_augmentation
from frinet_cli.data.coco import CocoImage, read_coco
from frinet_cli.data.folders import DatasetFolder, read_gray
from frinet_cli.data.occupancy import grid_queries, occupancy, random_queries
from frinet_cli.errors import ConfigError, FormatError, InputError
from frinet_cli.pointcloud.result import model_channels


class FloorplanDataset(torch.utils.data.Dataset):
    """Samples of one split of a dataset folder.

    ``channels``: 1 = the fused input max(density, height) (density alone without a height folder or
    with ``use_height`` off), 2 = [density, height]. The height images are not read when unused.
    ``query``: "grid" (the official fixed ``grid_size``^2 grid) or "random" (``n_random`` uniform points
    per sample). ``augment``: random flips and quarter turns applied exactly
    to image, polygons and queries. ``image_size``: resample images (and coordinates) to this square size.
    Randomness comes from ``(seed, epoch, index, visit)``; call :meth:`set_epoch` once per epoch.
    """

    def __init__(
        self,
        root: str | Path,
        split: str = "train",
        channels: int = 1,
        use_height: bool = True,
        query: str = "grid",
        grid_size: int = 64,
        n_random: int = 4096,
        augment: bool = False,
        image_size: int | None = None,
        seed: int = 0,
    ):
        if channels not in (1, 2):
            raise ConfigError(f"channels must be 1 (fused) or 2 (density, height), got {channels}")
        if query not in ("grid", "random"):
            raise ConfigError(f"query must be 'grid' or 'random', got {query!r}")
        if query == "random" and n_random < 1:
            raise ConfigError(f"n_random must be positive, got {n_random}")
        self.folder = DatasetFolder(root)
        self.split = split
        self.channels = channels
        self.query = query
        self.grid_size = grid_size
        self.n_random = n_random
        self.augment = augment
        self.image_size = image_size
        self.seed = seed
        self.epoch = 0
        self._visits: dict[int, int] = {}
        annotations = self.folder.annotations(split)
        if not annotations.is_file():
            found = ", ".join(self.folder.splits()) or "none"
            raise InputError(f"no annotations for split '{split}' (splits found: {found})", annotations)
        self.images: list[CocoImage] = read_coco(annotations)
        for image in self.images:
            path = self.folder.image(split, image.file_name)
            if not path.is_file():
                raise InputError(f"image listed in {annotations.name} is missing", path)
        self.has_height = (use_height and bool(self.images)
                           and self.folder.height(split, self.images[0].file_name) is not None)
        if channels == 2 and not self.has_height:
            raise ConfigError(f"channels=2 needs wall-height images in {self.folder.root / 'height'}; use channels=1")

    def __len__(self) -> int:
        return len(self.images)

    def set_epoch(self, epoch: int) -> None:
        """Draw new augmentations and random queries for the next epoch.

        The visit counts restart too, so that a resumed run (a fresh process) draws exactly what the
        uninterrupted run drew in the same epoch.
        """
        self.epoch = int(epoch)
        self._visits = {}

    def __getitem__(self, index: int) -> dict:
        entry = self.images[index]
        image = self._load_image(entry)
        _, height, width = image.shape
        polygons = [p.copy() for p in entry.rooms]
        if self.image_size is not None and (height, width) != (self.image_size, self.image_size):
            image, polygons = _resample(image, polygons, self.image_size)
            _, height, width = image.shape
        visit = self._visits.get(index, 0)
        self._visits[index] = visit + 1
        rng = np.random.default_rng([self.seed, self.epoch, index, visit])
        if self.query == "grid":
            queries = grid_queries(height, width, self.grid_size)
        else:
            queries = random_queries(self.n_random, height, width, rng)
        occ = occupancy(polygons, queries)
        if self.augment:
            aug = sample_augmentation(rng, square=height == width)
            image = augment_image(aug, image)
            queries = augment_points(aug, queries, width, height)
            polygons = [augment_points(aug, p, width, height) for p in polygons]
        return {
            "image": torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32)),
            "query": torch.from_numpy(np.asarray(queries, dtype=np.float32)),
            "occupancy": torch.from_numpy(occ),
            "polygons": polygons,
            "labels": torch.as_tensor(entry.categories, dtype=torch.long),
            "image_id": entry.image_id,
        }

    def _load_image(self, entry: CocoImage) -> np.ndarray:
        path = self.folder.image(self.split, entry.file_name)
        density = read_gray(path)
        expected = (entry.height, entry.width)
        if None not in expected and density.shape != expected:
            raise FormatError(f"image is {density.shape[1]}x{density.shape[0]}, "
                              f"annotations say {entry.width}x{entry.height}", path)
        height_path = self.folder.height(self.split, entry.file_name) if self.has_height else None
        if height_path is None:
            if self.has_height:
                missing = self.folder.root / "height" / self.split / entry.file_name
                raise InputError("wall-height image is missing", missing)
            return density[None]
        height = read_gray(height_path)
        if height.shape != density.shape:
            raise FormatError(f"wall-height image is {height.shape}, its density image {density.shape}", height_path)
        return model_channels(density, height, self.channels)


def collate_rooms(batch: list[dict]) -> dict:
    """Stack images and queries; rooms stay per sample (their number varies)."""
    return {
        "image": torch.stack([b["image"] for b in batch]),
        "query": torch.stack([b["query"] for b in batch]),
        "occupancy": [b["occupancy"] for b in batch],
        "polygons": [b["polygons"] for b in batch],
        "labels": [b["labels"] for b in batch],
        "image_id": torch.as_tensor([b["image_id"] for b in batch], dtype=torch.long),
    }


def _resample(image: np.ndarray, polygons: list[np.ndarray], size: int):
    """Area-resample every channel to size x size; coordinates follow as (p + 0.5) * scale - 0.5."""
    _, height, width = image.shape
    channels = [
        np.asarray(Image.fromarray(c.astype(np.float32), mode="F").resize((size, size), Image.BOX), dtype=np.float32)
        for c in image
    ]
    scale = np.array([size / width, size / height])
    return np.stack(channels), [(p + 0.5) * scale - 0.5 for p in polygons]
