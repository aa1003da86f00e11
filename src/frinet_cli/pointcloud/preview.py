"""A PNG to look at a preprocessed scan: density | wall height | the fused model input, side by side.

The density panel is shown as sqrt(density) so floors stay visible next to the much denser walls; the
height panel colours each wall pixel by its height (dark blue at the floor, yellow at the ceiling); the
third panel is exactly what a one-channel model sees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path, check_writable
from frinet_cli.errors import OutputError
from frinet_cli.pointcloud.result import PreprocessResult

# Anchors of a perceptually ordered ramp (viridis-like), for heights 0, 1/3, 2/3, 1.
_RAMP = np.array([[68, 1, 84], [49, 104, 142], [53, 183, 121], [253, 231, 37]], dtype=np.float32)
_GAP = 4


def preview_image(result: PreprocessResult) -> np.ndarray:
    """(H, 3W + gaps, 3) uint8."""
    walls = _ramp(result.height)
    walls[result.height <= 0] = 0
    gap = np.full((result.height.shape[0], _GAP, 3), 128, dtype=np.uint8)
    return np.concatenate([_grey(np.sqrt(result.density)), gap, walls, gap, _grey(result.fused())], axis=1)


def save_preview(result: PreprocessResult, path: str | Path) -> Path:
    from PIL import Image

    path = checked_preview_path(path)
    with atomic_path(path) as tmp:
        Image.fromarray(preview_image(result)).save(tmp, format="PNG")
    return path


def checked_preview_path(path: str | Path) -> Path:
    path = check_writable(path)
    if path.suffix.lower() != ".png":
        raise OutputError("the preview must be a .png file", path)
    return path


def _grey(image: np.ndarray) -> np.ndarray:
    return np.repeat((np.clip(image, 0, 1) * 255).round().astype(np.uint8)[..., None], 3, axis=2)


def _ramp(values: np.ndarray) -> np.ndarray:
    position = np.clip(values, 0, 1) * (len(_RAMP) - 1)
    low = np.minimum(position.astype(np.int64), len(_RAMP) - 2)
    t = (position - low)[..., None]
    return ((1 - t) * _RAMP[low] + t * _RAMP[low + 1]).round().astype(np.uint8)
