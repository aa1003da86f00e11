"""Small on-disk datasets the evaluation tests build for themselves."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from frinet_cli.core.transform import ImageTransform


def write_structured3d_scene(
    root: Path, scene_id: int, rooms: list[list], outline: list | None, split: str = "test",
    room_type: str = "bedroom", density: bool = True,
) -> Path:
    """A minimal Structured3D ``annotation_3d.json``: one floor plane per room, one wall plane per outline
    edge (its floor line and a ceiling line), and a door plane that the reader must skip."""
    junctions, lines, plane_lines, planes, semantics = [], [], [], [], []

    def junction(x, y, z):
        junctions.append({"ID": len(junctions), "coordinate": [float(x), float(y), float(z)]})
        return len(junctions) - 1

    def line(a, b):
        lines.append((a, b))
        return len(lines) - 1

    def plane(kind, line_ids):
        planes.append({"ID": len(planes), "type": kind})
        plane_lines.append(line_ids)
        return len(planes) - 1

    for poly in rooms:
        ids = [junction(x, y, 0) for x, y in poly]
        floor = plane("floor", [line(ids[i], ids[(i + 1) % len(ids)]) for i in range(len(ids))])
        semantics.append({"ID": len(semantics), "type": room_type, "planeID": [floor]})
    if outline is not None:
        floor_ids = [junction(x, y, 0) for x, y in outline]
        top_ids = [junction(x, y, 2800) for x, y in outline]
        walls = []
        for i in range(len(outline)):
            j = (i + 1) % len(outline)
            walls.append(plane("wall", [line(floor_ids[i], floor_ids[j]), line(top_ids[i], top_ids[j])]))
        semantics.append({"ID": len(semantics), "type": "outwall", "planeID": walls})
    door_ids = [junction(x, y, z) for x, y, z in ((1, 1, 0), (3, 1, 0), (3, 1, 2000), (1, 1, 2000))]
    door = plane("wall", [line(door_ids[i], door_ids[(i + 1) % 4]) for i in range(4)])
    semantics.append({"ID": len(semantics), "type": "door", "planeID": [door]})

    plane_line = np.zeros((len(planes), len(lines)), dtype=int)
    for p, ids in enumerate(plane_lines):
        plane_line[p, ids] = 1
    line_junction = np.zeros((len(lines), len(junctions)), dtype=int)
    for i, (a, b) in enumerate(lines):
        line_junction[i, [a, b]] = 1
    annos = {"junctions": junctions, "planes": planes, "semantics": semantics,
             "planeLineMatrix": plane_line.tolist(), "lineJunctionMatrix": line_junction.tolist()}
    folder = root / split / f"scene_{scene_id:05d}"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "annotation_3d.json").write_text(json.dumps(annos))
    if density:
        Image.fromarray(np.zeros((256, 256), np.uint8)).save(folder / "density.png")
    return folder


def write_coco_dataset(
    root: Path, scenes: dict[int, list[list]], split: str = "test",
    transforms: dict[int, ImageTransform] | None = None, images: bool = True, heights: bool = False,
) -> Path:
    """docs/architecture.md's layout: ``annotations/<split>.json`` (+ images, height maps and transform sidecars)."""
    (root / "annotations").mkdir(parents=True, exist_ok=True)
    coco = {"images": [], "annotations": [], "categories": [{"id": 0, "name": "living room"}]}
    for scene_id, rooms in scenes.items():
        name = f"{scene_id:05d}.png"
        coco["images"].append({"id": scene_id, "file_name": name, "width": 256, "height": 256})
        for poly in rooms:
            flat = [float(v) for xy in poly for v in xy]
            coco["annotations"].append({"id": len(coco["annotations"]), "image_id": scene_id, "category_id": 2,
                                        "segmentation": [flat], "area": 0.0, "bbox": [0, 0, 0, 0], "iscrowd": 0})
        coco["annotations"].append({"id": len(coco["annotations"]), "image_id": scene_id, "category_id": 16,
                                    "segmentation": [[5.0, 5.0, 9.0, 5.0]], "area": 0.0, "bbox": [0, 0, 0, 0],
                                    "iscrowd": 0})
        if images:
            (root / split).mkdir(parents=True, exist_ok=True)
            density = np.zeros((256, 256), np.uint8)
            density[::7, ::5] = 200
            Image.fromarray(density).save(root / split / name)
        if heights:
            (root / "height" / split).mkdir(parents=True, exist_ok=True)
            height = np.full((256, 256), 40, np.uint8)
            Image.fromarray(height).save(root / "height" / split / name)
        if transforms and scene_id in transforms:
            (root / "transforms" / split).mkdir(parents=True, exist_ok=True)
            (root / "transforms" / split / f"{scene_id:05d}.json").write_text(transforms[scene_id].to_json())
    (root / "annotations" / f"{split}.json").write_text(json.dumps(coco))
    return root


def write_predictions(folder: Path, scenes: dict[int, list[list]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for scene_id, rooms in scenes.items():
        (folder / f"{scene_id:05d}.json").write_text(json.dumps({"rooms": [np.asarray(r).tolist() for r in rooms]}))
    return folder


@pytest.fixture
def s3d_scene():
    return write_structured3d_scene


@pytest.fixture
def coco_dataset():
    return write_coco_dataset


@pytest.fixture
def predictions_folder():
    return write_predictions
