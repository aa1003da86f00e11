"""Ground truth, one scene at a time, in pixel coordinates of the scene's 256² image.

Structured3D uses MonteFloor's own GT pack (:mod:`frinet_cli.evaluation.structured3d`). SceneCAD and the
synthetic set use RoomFormer's COCO ``annotations/<split>.json`` (docs/architecture.md, *Dataset layout*; read with
:func:`frinet_cli.data.coco.read_coco`): rooms only, the first ring of each annotation, in file order. The
synthetic set adds ``transforms/<split>/<id>.json`` (an ImageTransform), which gives metres per pixel.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from frinet_cli.core.transform import ImageTransform
from frinet_cli.data.coco import read_coco
from frinet_cli.errors import FormatError, InputError
from frinet_cli.evaluation.protocol import Protocol

CANVAS = (256, 256)  # the official evaluators' fixed canvas (options.height / width)

STRUCTURED3D_DATA_HELP = (
    "Structured3D is scored against MonteFloor's ground-truth pack, laid out as "
    "DIR/<split>/scene_NNNNN/annotation_3d.json (+ density.png), e.g. DIR/test/scene_03250/ ... scene_03499/. "
    "Download it from https://drive.google.com/file/d/1XpKm3vjvw4lOw32pX81w0U0YL_PBuzez "
    "(linked in https://github.com/ywyue/RoomFormer#evaluation), extract it and pass "
    "--data-root path/to/montefloor_data. The model inputs (for --checkpoint) are RoomFormer's processed "
    "stru3d images (https://polybox.ethz.ch/index.php/s/wKYWFsQOXHnkwcG), passed with --images."
)
SCENECAD_DATA_HELP = (
    "SceneCAD is scored on RoomFormer's processed COCO layout: DIR/annotations/val.json and DIR/val/<id>.png. "
    "Download it from https://polybox.ethz.ch/index.php/s/VfrJdPvTgG0EBJG "
    "(see https://github.com/ywyue/RoomFormer#scenecad) and pass --data-root path/to/scenecad."
)
SYNTHETIC_DATA_HELP = (
    "The synthetic set is the folder written by `frinet synth DIR` (e.g. `frinet synth data/synth --count 50`): "
    "DIR/annotations/<split>.json, DIR/<split>/<id>.png and DIR/transforms/<split>/<id>.json. "
    "Pass it with --data-root DIR."
)
DATA_HELP = {"structured3d": STRUCTURED3D_DATA_HELP, "scenecad": SCENECAD_DATA_HELP, "synthetic": SYNTHETIC_DATA_HELP}


@dataclass
class GroundTruthScene:
    """One scene's GT as read from disk, before the protocol's integer cast and area filter."""

    scene_id: int
    polygons: list[np.ndarray]  # (k, 2) float pixel coordinates, x = column, y = row
    shape: tuple[int, int] = CANVAS
    ignore_mask: np.ndarray | None = None  # bool (H, W): pixels left out of the room IoU
    image_path: Path | None = None  # density image: overlay background and model input
    height_path: Path | None = None  # wall-height image, when the dataset has one
    transform: ImageTransform | None = None  # pixels <-> metres, when the dataset records it
    notes: tuple[str, ...] = ()  # what the official loader would have done differently (it would crash)
    file_name: str = ""  # the image's name inside a ``<split>/`` folder of the COCO layout


def scene_id_from_name(name: str) -> int | None:
    """``03250``, ``3250``, ``scene_03250`` (with or without extension) -> 3250; anything else -> None."""
    match = re.fullmatch(r"(?:scene_)?(\d+)", Path(name).name.split(".")[0])
    return int(match.group(1)) if match else None


def image_shape(path: Path) -> tuple[int, int]:
    """(H, W) of an image file without decoding its pixels."""
    try:
        with Image.open(path) as img:
            return img.height, img.width
    except (OSError, ValueError) as exc:
        raise FormatError(f"cannot read image ({exc})", path) from None


class CocoGroundTruth:
    """RoomFormer's COCO layout (docs/architecture.md): ``annotations/<split>.json`` plus optional sidecars."""

    def __init__(self, root: str | Path, split: str, protocol: Protocol):
        self.root, self.split, self.protocol = Path(root), split, protocol
        path = self.root / "annotations" / f"{split}.json"
        if not path.is_file():
            raise InputError(f"no annotations for split {split!r}. {DATA_HELP[protocol.name]}", path)
        self.annotation_path = path
        self.images = {image.image_id: image for image in read_coco(path)}
        self.scene_ids = sorted(self.images)
        self.absent_ids: list[int] = []

    def load(self, scene_id: int) -> GroundTruthScene:
        image = self.images[scene_id]
        shape = (image.height or CANVAS[0], image.width or CANVAS[1])
        image_path = self.root / self.split / image.file_name
        height_path = self.root / "height" / self.split / image.file_name
        transform_path = self.root / "transforms" / self.split / f"{Path(image.file_name).stem}.json"
        transform = None
        if transform_path.is_file():
            try:
                transform = ImageTransform.from_json(transform_path.read_text(encoding="utf-8"))
            except FormatError as exc:
                raise FormatError(exc.reason, transform_path) from None
        return GroundTruthScene(
            scene_id=scene_id,
            polygons=list(image.rooms),
            shape=shape,
            image_path=image_path if image_path.is_file() else None,
            height_path=height_path if height_path.is_file() else None,
            transform=transform,
            file_name=image.file_name,
        )
