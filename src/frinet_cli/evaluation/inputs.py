"""Model inputs for the checkpoint path: the density (and wall-height) images of a dataset scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from frinet_cli.errors import ConfigError, FormatError, InputError

_EIGHT_BIT_MODES = {"L", "P", "LA", "RGB", "RGBA"}
_SIXTEEN_BIT_MODES = {"I;16", "I;16B", "I;16L"}


def read_gray(path: str | Path) -> np.ndarray:
    """(H, W) float32 in [0, 1] from an 8-bit (or 16-bit) PNG, as RoomFormer's loader scales it."""
    path = Path(path)
    try:
        with Image.open(path) as img:
            if img.mode in _SIXTEEN_BIT_MODES:
                return (np.asarray(img, dtype=np.float64) / 65535.0).astype(np.float32)
            if img.mode not in _EIGHT_BIT_MODES:
                raise FormatError(f"unsupported image mode {img.mode!r}; expected an 8-bit grey PNG", path)
            return np.asarray(img.convert("L"), dtype=np.float32) / 255.0
    except FileNotFoundError:
        raise InputError("image not found", path) from None
    except OSError as exc:
        raise FormatError(f"cannot read image ({exc})", path) from None


def model_input(density_path: str | Path, height_path: str | Path | None, channels: int) -> np.ndarray:
    """``[C, H, W]`` float32 input: 1 channel = max(density, height) (density alone without a height map),
    2 channels = [density, height]."""
    if channels not in (1, 2):
        raise ConfigError(f"the model asks for {channels} input channels; frinet images have 1 or 2")
    density = read_gray(density_path)
    height = read_gray(height_path) if height_path is not None else None
    if height is not None and height.shape != density.shape:
        raise FormatError(f"height map is {height.shape}, the density map is {density.shape}", height_path)
    if channels == 1:
        return (density if height is None else np.maximum(density, height))[None]
    if height is None:
        raise InputError("the model needs a wall-height map (2 channels) and this scene has none", density_path)
    return np.stack([density, height])


def scene_image_paths(
    scene_id: int, file_name: str, split: str, default_image: Path | None, default_height: Path | None,
    images_root: str | Path | None,
) -> tuple[Path, Path | None]:
    """Density and optional height image of a scene: ``images_root`` in the COCO layout when given
    (``<root>/<split>/<name>``, ``<root>/height/<split>/<name>``), else the dataset's own images."""
    if images_root is not None:
        root = Path(images_root)
        density = root / split / file_name
        height = root / "height" / split / file_name
        if not density.is_file():
            raise InputError(f"no input image for scene {scene_id}", density)
        return density, height if height.is_file() else None
    if default_image is None:
        raise InputError(f"scene {scene_id} has no input image in the dataset; pass --images")
    return default_image, default_height
