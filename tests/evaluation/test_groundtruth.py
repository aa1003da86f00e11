"""Ground-truth readers: MonteFloor's annotation_3d.json and the COCO layout, and their error messages."""

from __future__ import annotations

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import FormatError, InputError
from frinet_cli.evaluation.groundtruth import CocoGroundTruth, scene_id_from_name
from frinet_cli.evaluation.protocol import SCENECAD, STRUCTURED3D, SYNTHETIC
from frinet_cli.evaluation.runner import open_groundtruth
from frinet_cli.evaluation.structured3d import MonteFloorGroundTruth, chain_lines

ROOM_1 = [[20.7, 20.2], [120.0, 20.0], [120.0, 200.0], [20.0, 200.0]]
ROOM_2 = [[126.0, 20.0], [230.0, 20.0], [230.0, 200.0], [126.0, 200.0]]
OUTLINE = [[14.0, 14.0], [236.0, 14.0], [236.0, 206.0], [14.0, 206.0]]


def test_chain_lines_follows_unordered_pairs_and_rejects_open_chains():
    assert chain_lines(np.array([[0, 1], [2, 3], [1, 2], [0, 3]])) == [[0, 1, 2, 3]]
    assert chain_lines(np.array([[0, 1], [1, 2]])) == []  # an unfinished loop is dropped, as in the original
    with pytest.raises(FormatError, match="do not close"):
        chain_lines(np.array([[0, 1], [2, 3]]))


def test_structured3d_scene_rooms_outline_and_wall_mask(tmp_path, s3d_scene):
    s3d_scene(tmp_path, 3250, [ROOM_1, ROOM_2], OUTLINE)
    source = MonteFloorGroundTruth(tmp_path, "test", STRUCTURED3D)
    gt = source.load(3250)
    assert [p.tolist() for p in gt.polygons] == [ROOM_1, ROOM_2]  # door planes and the outline are not rooms
    mask = gt.ignore_mask
    assert mask[100, 123]  # the 5 px wall between the rooms, more than 2 px from both
    assert not mask[100, 122] and not mask[100, 60]  # within 2 px of a room / inside a room
    assert mask[16, 60] and not mask[100, 240]  # the outer wall band / outside the building
    assert gt.image_path is not None and gt.notes == ()
    assert source.absent_ids == [i for i in range(3251, 3500)]


def test_structured3d_without_outline_ignores_nothing_and_says_so(tmp_path, s3d_scene):
    s3d_scene(tmp_path, 3250, [ROOM_1], None)
    gt = MonteFloorGroundTruth(tmp_path, "test", STRUCTURED3D).load(3250)
    assert not gt.ignore_mask.any()
    assert "no outwall" in gt.notes[0]


def test_structured3d_layout_is_found_below_the_given_folder(tmp_path, s3d_scene):
    s3d_scene(tmp_path / "montefloor_data", 3300, [ROOM_1], OUTLINE)
    assert MonteFloorGroundTruth(tmp_path, "test", STRUCTURED3D).scene_ids == [3300]


def test_structured3d_without_data_names_the_layout_and_the_download(tmp_path):
    with pytest.raises(InputError) as exc:
        open_groundtruth(STRUCTURED3D, None, "test")
    assert "annotation_3d.json" in str(exc.value) and "drive.google.com" in str(exc.value)
    (tmp_path / "annotations").mkdir()
    (tmp_path / "annotations" / "test.json").write_text("{}")
    with pytest.raises(InputError, match="COCO stru3d folder"):
        open_groundtruth(STRUCTURED3D, tmp_path, "test")


def test_broken_annotation_is_a_format_error_naming_the_file(tmp_path, s3d_scene):
    folder = s3d_scene(tmp_path, 3250, [ROOM_1], OUTLINE)
    (folder / "annotation_3d.json").write_text('{"junctions": []}')
    with pytest.raises(FormatError) as exc:
        MonteFloorGroundTruth(tmp_path, "test", STRUCTURED3D).load(3250)
    assert exc.value.path.endswith("annotation_3d.json")


def test_coco_rooms_transforms_and_images(tmp_path, coco_dataset):
    transform = ImageTransform(256, 256, 25.0, 25.0, 128.0, 128.0)
    coco_dataset(tmp_path, {7: [ROOM_1, ROOM_2]}, transforms={7: transform}, heights=True)
    source = CocoGroundTruth(tmp_path, "test", SYNTHETIC)
    gt = source.load(7)
    assert [p.tolist() for p in gt.polygons] == [ROOM_1, ROOM_2]  # the door line (category 16) is dropped
    assert gt.transform == transform
    assert gt.image_path == tmp_path / "test" / "00007.png" and gt.height_path is not None


def test_coco_without_annotations_explains_the_layout(tmp_path):
    tmp_path.joinpath("x").mkdir()
    with pytest.raises(InputError, match="annotations"):
        open_groundtruth(SCENECAD, tmp_path, "val")
    with pytest.raises(InputError, match="does not exist"):
        open_groundtruth(SYNTHETIC, tmp_path / "nowhere", "test")


@pytest.mark.parametrize(("name", "expected"), [("03250.json", 3250), ("3250", 3250), ("scene_03250", 3250),
                                                ("scene_03250.geojson", 3250), ("notes.json", None)])
def test_scene_id_from_name(name, expected):
    assert scene_id_from_name(name) == expected
