"""The COCO floorplan files RoomFormer and FRI-Net use (``annotations/{train,val,test}.json``).

``images[]`` = ``{id, file_name, width, height}``; ``annotations[]`` = ``{id, image_id, category_id,
segmentation: [[x0, y0, x1, y1, ...]], area, bbox, iscrowd}`` in pixel coordinates of the image
(x = column, y = row). Rooms are categories 0-15; doors (16) and windows (17) are 2-point segments. A
polygon is one flat ring without the closing vertex; only the first ring of a segmentation is used.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from shapely import Polygon

from frinet_cli.atomic import write_text
from frinet_cli.data.categories import DOOR_ID, STRUCTURED3D_CATEGORIES, WINDOW_ID
from frinet_cli.errors import FormatError
from frinet_cli.jsonfile import read_json


@dataclass
class CocoImage:
    """One image's entry and its annotations, coordinates in pixels."""

    image_id: int
    file_name: str
    width: int | None = None
    height: int | None = None
    rooms: list[np.ndarray] = field(default_factory=list)  # (k, 2) float64
    categories: list[int] = field(default_factory=list)  # one per room
    doors: list[np.ndarray] = field(default_factory=list)  # (2, 2)
    windows: list[np.ndarray] = field(default_factory=list)  # (2, 2)


def read_coco(path: str | Path) -> list[CocoImage]:
    """All images of a COCO floorplan file, in file order; a malformed file raises FormatError."""
    path = Path(path)
    data = read_json(path, "annotation file")
    if not isinstance(data, dict) or not isinstance(data.get("images"), list):
        raise FormatError("not a COCO file: no 'images' list", path)
    annotations = data.get("annotations", [])
    if not isinstance(annotations, list):
        raise FormatError("'annotations' must be a list", path)

    images: dict[int, CocoImage] = {}
    for i, entry in enumerate(data["images"]):
        image = _image(entry, i, path)
        if image.image_id in images:
            raise FormatError(f"image id {image.image_id} appears twice", path)
        images[image.image_id] = image
    for i, entry in enumerate(annotations):
        _add_annotation(images, entry, i, path)
    return list(images.values())


def _image(entry, index: int, path: Path) -> CocoImage:
    if not isinstance(entry, dict):
        raise FormatError(f"images[{index}] is not an object", path)
    image_id, file_name = entry.get("id"), entry.get("file_name")
    if not _is_int(image_id) or not isinstance(file_name, str) or not file_name:
        raise FormatError(f"images[{index}] needs an integer 'id' and a 'file_name'", path)
    size = []
    for key in ("width", "height"):
        value = entry.get(key)
        if value is not None and (not _is_int(value) or value <= 0):
            raise FormatError(f"images[{index}] has a bad {key}: {value!r}", path)
        size.append(None if value is None else int(value))
    return CocoImage(int(image_id), file_name, size[0], size[1])


def _add_annotation(images: dict[int, CocoImage], entry, index: int, path: Path) -> None:
    where = f"annotations[{index}]"
    if not isinstance(entry, dict):
        raise FormatError(f"{where} is not an object", path)
    image_id, category = entry.get("image_id"), entry.get("category_id")
    if not _is_int(image_id) or not _is_int(category):
        raise FormatError(f"{where} needs integer 'image_id' and 'category_id'", path)
    if int(image_id) not in images:
        raise FormatError(f"{where} refers to image {image_id}, which is not in 'images'", path)
    segmentation = entry.get("segmentation")
    if not isinstance(segmentation, list) or not segmentation or not isinstance(segmentation[0], list):
        raise FormatError(f"{where} needs 'segmentation': [[x0, y0, x1, y1, ...]]", path)
    flat = segmentation[0]
    if len(flat) % 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in flat):
        raise FormatError(f"{where} segmentation must be an even number of x, y values", path)
    coords = np.asarray(flat, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(coords)):
        raise FormatError(f"{where} segmentation has non-finite values", path)
    image = images[int(image_id)]
    category = int(category)
    if category in (DOOR_ID, WINDOW_ID):
        if len(coords) != 2:
            raise FormatError(f"{where} is a door or window and needs exactly 2 points, got {len(coords)}", path)
        (image.doors if category == DOOR_ID else image.windows).append(coords)
    elif 0 <= category < DOOR_ID:
        if len(coords) < 3:
            raise FormatError(f"{where} is a room and needs at least 3 points, got {len(coords)}", path)
        image.rooms.append(coords)
        image.categories.append(category)
    else:
        raise FormatError(f"{where} has category {category}; rooms are 0-15, door 16, window 17", path)


def coco_document(
    images: list[CocoImage], categories: list[dict] = STRUCTURED3D_CATEGORIES, min_room_area: float = 0.0
) -> dict:
    """The JSON document for ``images``; rooms under ``min_room_area`` px^2 are left out (RoomFormer: 100)."""
    out_images, annotations = [], []
    for image in images:
        width, height = image.width or 256, image.height or 256
        out_images.append({"file_name": image.file_name, "id": image.image_id, "width": width, "height": height})
        for polygon, category in zip(image.rooms, image.categories):
            area = float(Polygon(polygon).area)
            if area < min_room_area:
                continue
            annotations.append(_annotation(len(annotations), image.image_id, category, polygon, area, width, height))
        for category, segments in ((DOOR_ID, image.doors), (WINDOW_ID, image.windows)):
            for segment in segments:
                annotations.append(_annotation(len(annotations), image.image_id, category, segment, 0.0, width, height))
    return {"images": out_images, "annotations": annotations, "categories": list(categories)}


def write_coco(path: str | Path, images: list[CocoImage], **kwargs) -> Path:
    """Write a COCO floorplan file atomically (see :func:`coco_document` for the options)."""
    return write_text(path, json.dumps(coco_document(images, **kwargs)))


def _annotation(ann_id: int, image_id: int, category: int, coords: np.ndarray, area: float, width: int, height: int):
    coords = np.asarray(coords, dtype=np.float64)
    lo = np.maximum(coords.min(axis=0) - 2, 0)
    hi = np.minimum(coords.max(axis=0) + 2, [width - 1, height - 1])
    return {
        "segmentation": [[round(float(v), 4) for v in coords.ravel()]],
        "area": round(area, 4),
        "iscrowd": 0,
        "image_id": int(image_id),
        "bbox": [round(float(v), 4) for v in (lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])],
        "category_id": int(category),
        "id": int(ann_id),
    }


def _is_int(value) -> bool:
    if isinstance(value, bool):
        return False
    return isinstance(value, int) or (isinstance(value, float) and math.isfinite(value) and value.is_integer())
