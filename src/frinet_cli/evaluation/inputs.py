"""Model inputs for the checkpoint path: the density (and wall-height) images of a dataset scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.data.folders import read_gray
from frinet_cli.errors import FormatError, InputError
from frinet_cli.pointcloud.result import model_channels


def model_input(density_path: str | Path, height_path: str | Path | None, channels: int,
                use_height: bool = True) -> np.ndarray:
    """``[C, H, W]`` float32 input of a scene, as :func:`model_channels` builds it."""
    if channels == 2 and height_path is None:
        raise InputError("the model needs a wall-height map (2 channels) and this scene has none", density_path)
    density = read_gray(density_path)
    height = read_gray(height_path) if height_path is not None and use_height else None
    if height is not None and height.shape != density.shape:
        raise FormatError(f"height map is {height.shape}, the density map is {density.shape}", height_path)
    return model_channels(density, height, channels, use_height)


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
