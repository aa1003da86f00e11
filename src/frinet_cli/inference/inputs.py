"""What ``predict`` accepts, turned into model-ready channels plus the pixel -> metre transform.

* a point cloud (anything :mod:`frinet_cli.pointcloud` reads): preprocessed on the fly;
* a ``.frinet.npz`` written by ``frinet preprocess``;
* a density PNG (optionally with a wall-height PNG) and ``metres_per_pixel``: for images made elsewhere
  (e.g. RoomFormer's Structured3D density maps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.checks import ZIP_MAGIC, readable_file
from frinet_cli.core import ImageTransform
from frinet_cli.data.folders import read_gray
from frinet_cli.errors import FormatError, UsageError
from frinet_cli.pointcloud.io import check_scan
from frinet_cli.pointcloud.preprocess import PreprocessConfig, PreprocessResult, StoreyScans, preprocess_storeys

NPZ_SUFFIX = ".frinet.npz"
IMAGE_SUFFIXES = (".png",)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def is_preprocessed(path: Path) -> bool:
    return path.name.endswith(NPZ_SUFFIX)


def load_input(
    path: str | Path,
    preprocess_config=None,
    metres_per_pixel: float | None = None,
    height_image: str | Path | None = None,
    timings: dict[str, float] | None = None,
    storey: int | None = None,
) -> StoreyScans:
    """Any accepted input, as one preprocessed image per storey: a scan's storeys (``storey``: that one
    alone), or the one image of a ``.frinet.npz`` or a PNG (a PNG without a height image gets an empty one)."""
    path = check_input(path, metres_per_pixel, height_image)
    if is_preprocessed(path):
        result = PreprocessResult.load(path)
        if not (np.isfinite(result.density).all() and np.isfinite(result.height).all()):
            raise FormatError("the images hold NaN or infinite pixels", path)
        return _one(result, storey, path)
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return _one(_image_input(path, metres_per_pixel, height_image), storey, path)
    return preprocess_storeys(path, preprocess_config or PreprocessConfig(), storey, timings=timings)


def _one(result: PreprocessResult, storey: int | None, path: Path) -> StoreyScans:
    """A single image as its input's storeys; ``storey`` must be the one it is of (0 when it says none)."""
    index = (result.meta.get("storey") or {}).get("index", 0)
    if storey is not None and storey != index:
        raise UsageError(f"--storey {storey}: this input holds storey {index} alone", path)
    return StoreyScans([result], None)


def check_input(path: str | Path, metres_per_pixel: float | None = None, height_image=None) -> Path:
    """Everything about an input that can be known without reading it whole: a readable file of an
    accepted kind whose first bytes (or, for a scan, header) are right, with the options its kind needs."""
    path = Path(path)
    if is_preprocessed(path):
        _check_magic(readable_file(path, "input"), ZIP_MAGIC, "not a .frinet.npz file (not a zip archive)")
    elif path.suffix.lower() in IMAGE_SUFFIXES:
        readable_file(path, "image")
        if metres_per_pixel is None:
            raise UsageError(f"{path}: a density image needs --metres-per-pixel (its pixel size in metres)")
        if not np.isfinite(metres_per_pixel) or metres_per_pixel <= 0:
            raise UsageError(f"--metres-per-pixel must be a positive number, got {metres_per_pixel}")
        _check_magic(path, PNG_MAGIC, "not a PNG image")
        if height_image is not None:
            _check_magic(readable_file(height_image, "height image"), PNG_MAGIC, "height image is not a PNG image")
    else:
        check_scan(path)
    return path


def _check_magic(path: Path, magic: bytes, reason: str) -> None:
    with open(path, "rb") as handle:
        if handle.read(len(magic)) != magic:
            raise FormatError(reason, path)


def _image_input(path: Path, metres_per_pixel: float | None, height_image) -> PreprocessResult:
    density = read_gray(path)
    height = np.zeros_like(density)
    if height_image is not None:
        height = read_gray(Path(height_image))
        if height.shape != density.shape:
            raise FormatError(f"height image is {height.shape[::-1]}, density is {density.shape[::-1]}", height_image)
    rows, cols = density.shape
    if rows != cols:
        raise FormatError(f"image must be square, got {cols}x{rows}", path)
    scale = 1.0 / metres_per_pixel
    # World origin at the image's bottom-left pixel centre, x right, y up.
    transform = ImageTransform(cols, rows, scale, scale, 0.0, rows - 1.0)
    return PreprocessResult(density, height, transform, {"file": path.name, "metres_per_pixel": metres_per_pixel})
