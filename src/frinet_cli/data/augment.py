"""Flips and quarter turns applied exactly to an image, its polygons and its query points.

Pixel coordinates have integer pixel centres, so a horizontal flip maps x to ``W - 1 - x`` (the image
column ``x`` becomes column ``W - 1 - x``); the official code maps x to ``W - x`` and shifts its labels by
one pixel. A quarter turn is ``numpy.rot90`` / ``torch.rot90`` on the (row, column) axes, which sends
pixel ``(x, y)`` to ``(y, W - 1 - x)`` in an image of size W x H -> H x W. Order: h-flip, v-flip, turns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Augmentation:
    hflip: bool = False
    vflip: bool = False
    quarter_turns: int = 0  # 0-3, counter-clockwise as the image is displayed

    @property
    def identity(self) -> bool:
        return not self.hflip and not self.vflip and self.quarter_turns % 4 == 0


def sample_augmentation(rng: np.random.Generator, square: bool = True) -> Augmentation:
    """The official choice: each flip with p = 0.5, then 0/90/180/270 degrees (0/180 for non-square images)."""
    hflip, vflip = bool(rng.random() < 0.5), bool(rng.random() < 0.5)
    turns = int(rng.integers(4)) if square else 2 * int(rng.integers(2))
    return Augmentation(hflip, vflip, turns)


def augment_points(aug: Augmentation, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """(n, 2) pixel coordinates (x, y) of an image ``width`` x ``height``, transformed like the image."""
    p = np.array(points, dtype=np.float64, copy=True)
    if aug.hflip:
        p[:, 0] = width - 1 - p[:, 0]
    if aug.vflip:
        p[:, 1] = height - 1 - p[:, 1]
    w = width
    for _ in range(aug.quarter_turns % 4):
        p = np.column_stack([p[:, 1], w - 1 - p[:, 0]])
        w, height = height, w
    return p


def restore_points(aug: Augmentation, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """The inverse of :func:`augment_points`: (n, 2) pixel coordinates in the augmented image -> the same
    points in the original image of ``width`` x ``height``."""
    p = np.array(points, dtype=np.float64, copy=True)
    widths = [width if turn % 2 == 0 else height for turn in range(aug.quarter_turns % 4)]  # before each turn
    for w in reversed(widths):  # a turn sends (x, y) to (y, w - 1 - x)
        p = np.column_stack([w - 1 - p[:, 1], p[:, 0]])
    if aug.vflip:
        p[:, 1] = height - 1 - p[:, 1]
    if aug.hflip:
        p[:, 0] = width - 1 - p[:, 0]
    return p


def augment_image(aug: Augmentation, image):
    """A (C, H, W) numpy array or torch tensor transformed by ``aug`` (a copy)."""
    is_numpy = isinstance(image, np.ndarray)
    if aug.hflip:
        image = image[..., ::-1] if is_numpy else image.flip(-1)
    if aug.vflip:
        image = image[..., ::-1, :] if is_numpy else image.flip(-2)
    turns = aug.quarter_turns % 4
    if turns:
        image = np.rot90(image, turns, axes=(-2, -1)) if is_numpy else image.rot90(turns, dims=(-2, -1))
    return np.ascontiguousarray(image) if is_numpy else image.contiguous()


def augmented_size(aug: Augmentation, width: int, height: int) -> tuple[int, int]:
    """(width, height) after ``aug``."""
    return (height, width) if aug.quarter_turns % 2 else (width, height)
