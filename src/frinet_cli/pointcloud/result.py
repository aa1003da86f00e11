"""The preprocess output: density and wall-height images, their transform and provenance (``.frinet.npz``)."""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path, check_writable
from frinet_cli.core.evidence import SceneEvidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import ConfigError, FormatError, InputError, OutputError

OUTPUT_SUFFIX = ".frinet.npz"
_NPZ_KEYS = ("density", "height", "transform", "meta")


def model_channels(density: np.ndarray, height: np.ndarray | None, n: int, use_height: bool = True) -> np.ndarray:
    """The model's [n, H, W] input from the two images: ``n == 1`` is the official fused
    max(density, height), or density alone when ``use_height`` is off (the paper's "w/o pre-processing"
    ablation) or there is no height map; ``n == 2`` is [density, height]."""
    if n == 1:
        if height is None or not use_height:
            return density[None]
        return np.maximum(density, height)[None]
    if n == 2:
        if height is None or not use_height:
            raise ConfigError("a 2-channel model needs the wall-height map")
        return np.stack([density, height])
    raise ConfigError(f"a preprocessed image has 1 (fused) or 2 (density, height) channels, not {n}")


@dataclass
class PreprocessResult:
    density: np.ndarray  # (H, W) float32 in [0, 1]
    height: np.ndarray  # (H, W) float32 in [0, 1], the wall-height map
    transform: ImageTransform  # world metres <-> pixels
    meta: dict = field(default_factory=dict)  # JSON-able provenance
    evidence: SceneEvidence | None = None  # wall faces, free space, footprint (None: a file older than them)

    def fused(self) -> np.ndarray:
        """The official single-channel input: pixel-wise max of density and height, (H, W) float32."""
        return np.maximum(self.density, self.height)

    def channels(self, n: int, use_height: bool = True) -> np.ndarray:
        """Model input, as :func:`model_channels` builds it."""
        return model_channels(self.density, self.height, n, use_height)

    def save(self, path: str | Path) -> Path:
        """Write ``.frinet.npz`` atomically; it loads with ``allow_pickle=False``."""
        path = checked_output_path(path)
        buffer = io.BytesIO()
        np.savez_compressed(
            buffer,
            density=self.density.astype(np.float32),
            height=self.height.astype(np.float32),
            transform=np.array(self.transform.to_json()),
            meta=np.array(json.dumps(self.meta)),
            **(self.evidence.to_arrays() if self.evidence is not None else {}),
        )
        with atomic_path(path) as tmp:
            tmp.write_bytes(buffer.getvalue())
        return path

    @classmethod
    def load(cls, path: str | Path) -> PreprocessResult:
        path = Path(path)
        if not path.is_file():
            raise InputError("no such file", path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [key for key in _NPZ_KEYS if key not in data.files]
                if missing:
                    raise FormatError(f"not a frinet preprocess file: no {', '.join(missing)}", path)
                density, height = data["density"], data["height"]
                transform_text, meta_text = str(data["transform"]), str(data["meta"])
                stored = {key: data[key] for key in data.files if key.startswith("evidence_")}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise FormatError(f"not a readable .npz file ({exc.__class__.__name__}: {exc})", path) from None
        try:
            transform = ImageTransform.from_json(transform_text)
            meta = json.loads(meta_text)
        except (FormatError, json.JSONDecodeError) as exc:
            raise FormatError(f"bad transform or meta ({exc})", path) from None
        shape = (transform.height, transform.width)
        if density.shape != shape or height.shape != shape:
            raise FormatError(f"images {density.shape}/{height.shape} do not match the transform's {shape}", path)
        try:
            evidence = SceneEvidence.from_arrays(stored, shape)
        except FormatError as exc:
            raise FormatError(f"bad scene evidence ({exc.reason})", path) from None
        return cls(
            density.astype(np.float32, copy=False), height.astype(np.float32, copy=False), transform, meta, evidence
        )


def checked_output_path(path: str | Path) -> Path:
    """``path`` if a ``.frinet.npz`` can be written there (numpy would append ``.npz`` to any other name)."""
    path = check_writable(path)
    if path.suffix.lower() != ".npz":
        raise OutputError(f"the output must be a .npz file (e.g. scan{OUTPUT_SUFFIX})", path)
    return path


def storey_output_path(path: str | Path, storey: int) -> Path:
    """``scan.frinet.npz`` -> ``scan.storey-1.frinet.npz``: one storey's file of a building scan."""
    path = Path(path)
    stem = path.name[: -len(OUTPUT_SUFFIX)] if path.name.endswith(OUTPUT_SUFFIX) else path.stem
    return path.with_name(f"{stem}.storey-{storey}{OUTPUT_SUFFIX}")


def default_output_path(scan: str | Path) -> Path:
    """``scan.ply`` -> ``scan.frinet.npz`` beside it."""
    scan = Path(scan)
    return scan.with_name(scan.stem + OUTPUT_SUFFIX)
