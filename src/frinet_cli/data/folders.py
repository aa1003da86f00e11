"""Where things are in a dataset folder (Structured3D/RoomFormer layout) and how to read them.

```
ROOT/<split>/<file_name>                 8-bit density images (file names from the COCO file)
ROOT/height/<split>/<file_name>          wall-height images; FRI-Net's flat ROOT/height/<file_name> also works
ROOT/annotations/<split>.json            COCO polygons in pixels
ROOT/transforms/<split>/<stem>.json      pixel <-> metre transform per image (synthetic data)
```
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import FormatError, InputError


@dataclass(frozen=True)
class DatasetFolder:
    root: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "root", Path(self.root))
        if not self.root.is_dir():
            raise InputError("dataset folder does not exist", self.root)

    def annotations(self, split: str) -> Path:
        return self.root / "annotations" / f"{split}.json"

    def image(self, split: str, file_name: str) -> Path:
        return self.root / split / file_name

    def height(self, split: str, file_name: str) -> Path | None:
        """The wall-height image beside an image, or None when the dataset has none."""
        for candidate in (self.root / "height" / split / file_name, self.root / "height" / file_name):
            if candidate.is_file():
                return candidate
        return None

    def transform(self, split: str, file_name: str) -> Path | None:
        path = self.root / "transforms" / split / f"{Path(file_name).stem}.json"
        return path if path.is_file() else None

    def splits(self) -> list[str]:
        folder = self.root / "annotations"
        return sorted(p.stem for p in folder.glob("*.json")) if folder.is_dir() else []


def read_gray(path: str | Path) -> np.ndarray:
    """An image as (H, W) float32 in [0, 1]: 8- or 16-bit grey, or colour converted to grey."""
    path = Path(path)
    try:
        with Image.open(path) as image:
            image.load()
            mode = image.mode
            if mode in ("I;16", "I;16B", "I;16L"):
                return np.asarray(image, dtype=np.float32) / 65535.0
            if mode == "I":
                return np.clip(np.asarray(image, dtype=np.float32) / 65535.0, 0, 1)
            if mode == "F":
                return np.clip(np.asarray(image, dtype=np.float32), 0, 1)
            if mode != "L":
                image = image.convert("L")
            return np.asarray(image, dtype=np.float32) / 255.0
    except FileNotFoundError:
        raise InputError("image file is missing", path) from None
    except UnidentifiedImageError:
        raise FormatError("not an image in a format frinet reads (PNG, 8 or 16 bit)", path) from None
    except (OSError, ValueError):
        raise FormatError("not a readable image (truncated or corrupt)", path) from None


def read_transform(path: str | Path) -> ImageTransform:
    """An ImageTransform sidecar; a bad file raises FormatError naming it."""
    path = Path(path)
    try:
        return ImageTransform.from_json(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("transform file is missing", path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"transform file is not readable ({exc})", path) from None
    except FormatError as exc:
        raise FormatError(exc.reason, path) from None
