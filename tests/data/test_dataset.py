"""FloorplanDataset on small folders built here: Structured3D-like, SceneCAD-like, with and without height."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image

from frinet_cli.data import FloorplanDataset, collate_rooms
from frinet_cli.data.occupancy import occupancy, rasterize
from frinet_cli.errors import ConfigError, FormatError, InputError

FIXTURES = Path(__file__).parent / "fixtures"


def _folder(tmp_path: Path, fixture: str, split: str, height: bool = False, flat_height: bool = False) -> Path:
    root = tmp_path / "data"
    (root / "annotations").mkdir(parents=True)
    shutil.copy(FIXTURES / fixture, root / "annotations" / f"{split}.json")
    rng = np.random.default_rng(0)
    for entry in json.loads((FIXTURES / fixture).read_text())["images"]:
        for folder in [root / split] + ([root / "height" / ("" if flat_height else split)] if height else []):
            folder.mkdir(parents=True, exist_ok=True)
            pixels = rng.integers(0, 120 if folder.parent.name != "height" else 256, (256, 256), dtype=np.uint8)
            Image.fromarray(pixels).save(folder / entry["file_name"])
    return root


def test_structured3d_sample_matches_the_contract(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "test")
    ds = FloorplanDataset(root, split="test")
    assert len(ds) == 2
    sample = ds[0]
    assert sample["image"].shape == (1, 256, 256) and sample["image"].dtype == torch.float32
    assert 0 <= float(sample["image"].min()) and float(sample["image"].max()) <= 1
    assert sample["query"].shape == (4096, 2) and sample["occupancy"].shape == (2, 4096)  # doors and windows left out
    assert sample["image_id"] == 3250 and sample["labels"].tolist() == [0, 2]
    pixels = np.asarray(Image.open(root / "test" / "03250.png"), dtype=np.float32) / 255
    np.testing.assert_allclose(sample["image"][0].numpy(), pixels)
    # occupancy at the grid = the rasterised polygon read at the grid pixels
    mask = rasterize(sample["polygons"][0], 256, 256)
    cols, rows = sample["query"].numpy().astype(int).T
    np.testing.assert_array_equal(sample["occupancy"][0].numpy().astype(bool), mask[rows, cols])


def test_height_channel_fused_or_stacked(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "train", height=True)
    density = np.asarray(Image.open(root / "train" / "03251.png"), dtype=np.float32) / 255
    height = np.asarray(Image.open(root / "height" / "train" / "03251.png"), dtype=np.float32) / 255
    fused = FloorplanDataset(root, "train", channels=1)[1]["image"]
    np.testing.assert_allclose(fused[0].numpy(), np.maximum(density, height))
    both = FloorplanDataset(root, "train", channels=2)[1]["image"]
    np.testing.assert_allclose(both.numpy(), np.stack([density, height]))
    density_only = FloorplanDataset(root, "train", channels=1, use_height=False)[1]["image"]
    np.testing.assert_allclose(density_only[0].numpy(), density)
    with pytest.raises(ConfigError, match="height"):
        FloorplanDataset(root, "train", channels=2, use_height=False)


def test_flat_height_folder_of_the_official_code(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "train", height=True, flat_height=True)
    assert FloorplanDataset(root, "train", channels=2)[0]["image"].shape == (2, 256, 256)


def test_density_only_data_works_but_not_with_two_channels(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "val")
    assert FloorplanDataset(root, "val", channels=1)[0]["image"].shape == (1, 256, 256)
    with pytest.raises(ConfigError, match="height"):
        FloorplanDataset(root, "val", channels=2)


def test_scenecad_folder_loads(tmp_path):
    root = _folder(tmp_path, "scenecad_coco.json", "val")
    ds = FloorplanDataset(root, "val")
    assert [ds[i]["image_id"] for i in range(len(ds))] == [1101, 47000]
    assert ds[1]["occupancy"].shape == (1, 4096)


def test_augmentation_moves_image_polygons_and_queries_together(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "train")
    plain = FloorplanDataset(root, "train")
    augmented = FloorplanDataset(root, "train", augment=True, seed=3)
    seen_moves = set()
    for epoch in range(6):
        augmented.set_epoch(epoch)
        sample = augmented[1]
        base = plain[1]
        # the occupancy was computed before moving: it must equal the moved polygon at the moved queries
        np.testing.assert_array_equal(
            sample["occupancy"].numpy(), occupancy(sample["polygons"], sample["query"].numpy())
        )
        np.testing.assert_array_equal(sample["occupancy"].numpy(), base["occupancy"].numpy())
        # and the image pixel under each moved query is the original pixel under the original query
        q0 = base["query"].numpy().astype(int)
        q1 = sample["query"].numpy().round().astype(int)
        np.testing.assert_array_equal(
            sample["image"][0].numpy()[q1[:, 1], q1[:, 0]], base["image"][0].numpy()[q0[:, 1], q0[:, 0]]
        )
        seen_moves.add(tuple(sample["query"][0].tolist()))
    assert len(seen_moves) > 1  # epochs draw different augmentations


def test_grid_queries_stay_on_pixel_centres_when_flipped(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "train")
    sample = FloorplanDataset(root, "train", augment=True, seed=0)[0]
    q = sample["query"].numpy()
    np.testing.assert_array_equal(q, np.round(q))
    assert q.min() >= 0 and q.max() <= 255


def test_random_queries_and_resampling(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "test")
    ds = FloorplanDataset(root, "test", query="random", n_random=1000, image_size=128)
    sample = ds[0]
    assert sample["image"].shape == (1, 128, 128) and sample["query"].shape == (1000, 2)
    original = FloorplanDataset(root, "test")[0]["polygons"][0]
    np.testing.assert_allclose(sample["polygons"][0], (original + 0.5) / 2 - 0.5)
    np.testing.assert_array_equal(sample["occupancy"].numpy(), occupancy(sample["polygons"], sample["query"].numpy()))


def test_collate(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "test")
    ds = FloorplanDataset(root, "test")
    batch = collate_rooms([ds[0], ds[1]])
    assert batch["image"].shape == (2, 1, 256, 256) and batch["query"].shape == (2, 4096, 2)
    assert [o.shape[0] for o in batch["occupancy"]] == [2, 1]
    assert batch["image_id"].tolist() == [3250, 3251]
    loader = torch.utils.data.DataLoader(ds, batch_size=2, collate_fn=collate_rooms)
    assert next(iter(loader))["image"].shape == (2, 1, 256, 256)


def test_missing_and_broken_files_are_named(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "test")
    with pytest.raises(InputError, match="no annotations for split 'train'"):
        FloorplanDataset(root, "train")
    (root / "test" / "03251.png").unlink()
    with pytest.raises(InputError) as info:
        FloorplanDataset(root, "test")
    assert info.value.path.endswith("03251.png")
    (root / "test" / "03251.png").write_bytes(b"not a png")
    ds = FloorplanDataset(root, "test")
    with pytest.raises(FormatError) as info:
        ds[1]
    assert info.value.path.endswith("03251.png")
    Image.fromarray(np.zeros((100, 100), np.uint8)).save(root / "test" / "03251.png")
    with pytest.raises(FormatError, match="annotations say 256x256"):
        ds[1]


def test_bad_options(tmp_path):
    root = _folder(tmp_path, "structured3d_coco.json", "test")
    with pytest.raises(ConfigError):
        FloorplanDataset(root, "test", channels=3)
    with pytest.raises(ConfigError):
        FloorplanDataset(root, "test", query="spiral")
    with pytest.raises(InputError):
        FloorplanDataset(tmp_path / "nowhere", "test")
