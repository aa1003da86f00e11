"""SceneCAD as RoomFormer distributes it: ``{train,val}/<id:06d>.png`` and one room per image.

The image id of ScanNet scan ``sceneAAAA_BB`` is ``AAAA * 100 + BB`` (``scene0011_01`` -> 1101, file
``001101.png``); the only category is 0, ``room``. There is no test split.
"""

from __future__ import annotations

import re
from pathlib import Path

from frinet_cli.data.coco import CocoImage, read_coco
from frinet_cli.errors import FormatError, InputError

SCENECAD_SPLITS = ("train", "val")
_SCENE = re.compile(r"^scene(\d{4})_(\d{2})$")


def scenecad_image_id(scene: str) -> int:
    """``scene0011_01`` -> 1101."""
    match = _SCENE.match(scene)
    if match is None:
        raise InputError(f"not a ScanNet scan name (sceneAAAA_BB): {scene!r}")
    return int(match.group(1)) * 100 + int(match.group(2))


def scenecad_scene_name(image_id: int) -> str:
    """1101 -> ``scene0011_01``."""
    if not 0 <= image_id < 1_000_000:
        raise InputError(f"not a SceneCAD image id: {image_id}")
    return f"scene{image_id // 100:04d}_{image_id % 100:02d}"


def scenecad_file_name(image_id: int) -> str:
    return f"{image_id:06d}.png"


def read_scenecad(path: str | Path) -> list[CocoImage]:
    """A SceneCAD COCO file, checked to hold exactly one room (category 0) per image."""
    path = Path(path)
    images = read_coco(path)
    for image in images:
        if len(image.rooms) != 1:
            raise FormatError(f"image {image.image_id} has {len(image.rooms)} rooms; SceneCAD has exactly one", path)
        if image.categories[0] != 0:
            raise FormatError(
                f"image {image.image_id}: SceneCAD's only category is 0 (room), got {image.categories[0]}", path
            )
    return images
