"""Broken preprocessed inputs (.frinet.npz) and density images (.png), given to ``frinet predict``."""

from __future__ import annotations

import io

import numpy as np
import pytest


def png_bytes(array: np.ndarray) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(array).save(buffer, format="PNG")
    return buffer.getvalue()


def npz_bytes(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def nan_npz(valid: bytes) -> bytes:
    with np.load(io.BytesIO(valid)) as data:
        arrays = {key: data[key] for key in data.files}
    arrays["density"] = np.full_like(arrays["density"], np.nan)
    return npz_bytes(**arrays)


NPZ = {
    "empty": (lambda valid: b"", "input is empty"),
    "wrong magic": (lambda valid: b"\x93NUMPY" + bytes(100), "not a .frinet.npz file"),
    "truncated": (lambda valid: valid[: len(valid) // 2], "not a readable .npz file"),
    "foreign npz": (lambda valid: npz_bytes(points=np.zeros((3, 3))), "not a frinet preprocess file"),
    "nan density": (nan_npz, "NaN or infinite pixels"),
}


@pytest.mark.parametrize("case", sorted(NPZ))
def test_broken_preprocessed_input(refused, npz_file, rectangle_checkpoint, tmp_path, case):
    make, reason = NPZ[case]
    source = tmp_path / "broken.frinet.npz"
    source.write_bytes(make(npz_file.read_bytes()))
    refused(1, ["predict", source, "--checkpoint", rectangle_checkpoint, "--out", tmp_path / "plan.dxf"],
            f"error: {source}: ", reason)


DENSITY = png_bytes(np.zeros((256, 256), np.uint8))
PNG = {
    "empty": (b"", [], 1, "image is empty"),
    "wrong magic": (b"GIF89a" + bytes(100), [], 1, "not a PNG image"),
    "truncated": (DENSITY[: len(DENSITY) // 2], [], 1, "not a readable image (truncated or corrupt)"),
    "no pixel size": (DENSITY, None, 2, "needs --metres-per-pixel"),
    "negative pixel size": (DENSITY, ["--metres-per-pixel", "-0.05"], 2, "must be a positive number"),
    "nan pixel size": (DENSITY, ["--metres-per-pixel", "nan"], 2, "must be a positive number"),
    "height not a png": (DENSITY, ["--height-image", "height.png"], 1, "height image is not a PNG image"),
    "height of another size": (DENSITY, ["--height-image", "small.png"], 1, "height image is (64, 64)"),
}


@pytest.mark.parametrize("case", sorted(PNG))
def test_broken_density_image(refused, rectangle_checkpoint, tmp_path, case):
    content, extra, code, reason = PNG[case]
    source = tmp_path / "broken.png"
    source.write_bytes(content)
    (tmp_path / "height.png").write_bytes(b"not an image at all")
    (tmp_path / "small.png").write_bytes(png_bytes(np.zeros((64, 64), np.uint8)))
    options = ["--metres-per-pixel", "0.05"] + (extra or []) if extra is not None else []
    refused(code, ["predict", source, "--checkpoint", rectangle_checkpoint, "--out", tmp_path / "plan.svg", *options],
            reason)
