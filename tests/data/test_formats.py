"""The real-data formats: RoomFormer's COCO files, raw Structured3D annotations, SceneCAD."""

import json
from pathlib import Path

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.data.coco import CocoImage, coco_document, read_coco, write_coco
from frinet_cli.data.scenecad import read_scenecad, scenecad_file_name, scenecad_image_id, scenecad_scene_name
from frinet_cli.data.structured3d import read_annotation_3d, structured3d_split
from frinet_cli.errors import FormatError, InputError

FIXTURES = Path(__file__).parent / "fixtures"


def test_structured3d_coco_fixture_loads():
    images = read_coco(FIXTURES / "structured3d_coco.json")
    assert [i.image_id for i in images] == [3250, 3251]
    first, second = images
    assert first.file_name == "03250.png" and (first.width, first.height) == (256, 256)
    assert first.categories == [0, 2]  # living room, bedroom
    np.testing.assert_array_equal(first.rooms[0], [[40, 40], [120, 40], [120, 140], [40, 140]])
    np.testing.assert_array_equal(first.doors[0], [[123, 60], [123, 75.5]])
    np.testing.assert_array_equal(first.windows[0], [[60, 37], [90, 37]])
    assert second.categories == [1] and len(second.rooms[0]) == 6 and not second.doors


def test_coco_write_read_round_trip(tmp_path):
    room = np.array([[10.25, 10.0], [50.0, 10.0], [50.0, 40.5], [10.25, 40.5]])
    image = CocoImage(7, "00007.png", 64, 64, [room], [3], [np.array([[10.25, 20.0], [10.25, 28.0]])], [])
    path = write_coco(tmp_path / "train.json", [image])
    (back,) = read_coco(path)
    np.testing.assert_allclose(back.rooms[0], room)
    assert back.categories == [3] and len(back.doors) == 1
    doc = json.loads(path.read_text())
    room_ann = doc["annotations"][0]
    assert room_ann["area"] == pytest.approx(39.75 * 30.5)
    assert room_ann["bbox"] == pytest.approx([8.25, 8.0, 43.75, 34.5])  # envelope + 2 px, clamped to the image
    assert [c["id"] for c in doc["categories"]] == list(range(18))


def test_coco_min_room_area_drops_small_rooms():
    small = np.array([[0, 0], [5, 0], [5, 5], [0, 5]], float)
    doc = coco_document([CocoImage(1, "a.png", 256, 256, [small], [2])], min_room_area=100)
    assert doc["annotations"] == []


@pytest.mark.parametrize(
    "text, reason",
    [
        ("{not json", "not JSON"),
        ('{"annotations": []}', "no 'images' list"),
        ('{"images": [{"id": 1}]}', "needs an integer 'id' and a 'file_name'"),
        ('{"images": [{"id": 1, "file_name": "a.png"}], "annotations": [{"image_id": 2, "category_id": 0,'
         ' "segmentation": [[0, 0, 1, 0, 1, 1]]}]}', "refers to image 2"),
        ('{"images": [{"id": 1, "file_name": "a.png"}], "annotations": [{"image_id": 1, "category_id": 0,'
         ' "segmentation": [[0, 0, 1, 0, 1]]}]}', "even number"),
        ('{"images": [{"id": 1, "file_name": "a.png"}], "annotations": [{"image_id": 1, "category_id": 16,'
         ' "segmentation": [[0, 0, 1, 0, 1, 1]]}]}', "exactly 2 points"),
        ('{"images": [{"id": 1, "file_name": "a.png"}], "annotations": [{"image_id": 1, "category_id": 40,'
         ' "segmentation": [[0, 0, 1, 0, 1, 1]]}]}', "category 40"),
    ],
)  # fmt: skip
def test_malformed_coco_names_the_file(tmp_path, text, reason):
    path = tmp_path / "val.json"
    path.write_text(text)
    with pytest.raises(FormatError) as info:
        read_coco(path)
    assert reason in info.value.reason and info.value.path == str(path)


def test_annotation_3d_fixture_loads_in_metres():
    annotation = read_annotation_3d(FIXTURES / "annotation_3d.json")
    assert [(r.label, r.category_id) for r in annotation.rooms] == [("living room", 0), ("bedroom", 2)]
    np.testing.assert_allclose(annotation.rooms[0].polygon, [[0, 0], [4, 0], [4, 3], [0, 3]])
    np.testing.assert_allclose(annotation.rooms[1].polygon, [[4.1, 0], [7, 0], [7, 3], [4.1, 3]])
    (door,) = annotation.doors
    np.testing.assert_allclose(sorted(door.tolist()), [[4.05, 1.0], [4.05, 1.9]])  # the centre line
    assert annotation.windows == [] and annotation.skipped == []
    plan = annotation.to_floorplan()
    assert [round(r.area_m2, 6) for r in plan.rooms] == [12.0, 8.7]


def test_annotation_3d_to_pixels():
    annotation = read_annotation_3d(FIXTURES / "annotation_3d.json")
    transform = ImageTransform.fit((0, 0), (7, 3), 256, margin=0.1)
    image = annotation.to_coco_image(transform, 3250)
    assert image.file_name == "03250.png" and image.categories == [0, 2]
    np.testing.assert_allclose(transform.pixel_to_world(image.rooms[0]), annotation.rooms[0].polygon, atol=1e-9)


def test_annotation_3d_open_floor_is_skipped_not_fatal(tmp_path):
    data = json.loads((FIXTURES / "annotation_3d.json").read_text())
    data["planeLineMatrix"][1][7] = 0  # the bedroom loses one floor edge
    path = tmp_path / "annotation_3d.json"
    path.write_text(json.dumps(data))
    annotation = read_annotation_3d(path)
    assert [r.label for r in annotation.rooms] == ["living room"]
    assert "bedroom" in annotation.skipped[0]


@pytest.mark.parametrize(
    "edit, reason",
    [
        (lambda d: d.pop("junctions"), "no 'junctions' list"),
        (lambda d: d["planeLineMatrix"].pop(), "planeLineMatrix is"),
        (lambda d: d["semantics"][0]["planeID"].append(99), "refers to plane 99"),
        (lambda d: d["semantics"][1].update(type="spaceship"), "unknown type 'spaceship'"),
        (lambda d: d["lineJunctionMatrix"][0].__setitem__(5, 1), "exactly two junctions"),
    ],
)
def test_malformed_annotation_3d_names_the_file(tmp_path, edit, reason):
    data = json.loads((FIXTURES / "annotation_3d.json").read_text())
    edit(data)
    path = tmp_path / "annotation_3d.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FormatError) as info:
        read_annotation_3d(path)
    assert reason in info.value.reason and info.value.path == str(path)


def test_structured3d_splits():
    assert [structured3d_split(i) for i in (0, 2999, 3000, 3249, 3250, 3499)] == ["train"] * 2 + ["val"] * 2 + [
        "test"
    ] * 2


def test_scenecad_fixture_and_ids():
    images = read_scenecad(FIXTURES / "scenecad_coco.json")
    assert [i.image_id for i in images] == [1101, 47000]
    assert [i.file_name for i in images] == [scenecad_file_name(1101), scenecad_file_name(47000)]
    assert scenecad_scene_name(1101) == "scene0011_01" and scenecad_image_id("scene0470_00") == 47000
    assert len(images[1].rooms[0]) == 6
    with pytest.raises(InputError):
        scenecad_image_id("room12")


def test_scenecad_rejects_two_rooms(tmp_path):
    data = json.loads((FIXTURES / "scenecad_coco.json").read_text())
    extra = dict(data["annotations"][0], id=9)
    data["annotations"].append(extra)
    path = tmp_path / "train.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FormatError, match="exactly one"):
        read_scenecad(path)
