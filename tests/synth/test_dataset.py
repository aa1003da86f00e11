"""frinet synth end to end: the dataset layout, the loader round trip, resuming, the command line."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.data import FloorplanDataset
from frinet_cli.data.coco import read_coco
from frinet_cli.data.folders import read_transform
from frinet_cli.errors import ConfigError, OutputError, UsageError
from frinet_cli.pointcloud.io import read_points
from frinet_cli.synth.dataset import (
    SynthConfig,
    default_split_counts,
    generate_dataset,
    scene_plan,
    write_scene,
)

SMALL = dict(points=20_000, image_size=128)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("synth") / "ds"
    config = SynthConfig(count=4, seed=7, split_counts=(2, 1, 1), units="mixed", preview=True, **SMALL)
    reports = generate_dataset(root, config)
    return root, config, reports


def test_split_counts_follow_structured3d():
    assert default_split_counts(3500) == (3000, 250, 250)
    assert default_split_counts(50) == (42, 4, 4)
    assert default_split_counts(1) == (1, 0, 0)
    plan = scene_plan(SynthConfig(count=5, split_counts=(3, 1, 1)))
    assert plan == [(0, "train"), (1, "train"), (2, "train"), (3, "val"), (4, "test")]


def test_layout_on_disk(dataset):
    root, config, reports = dataset
    assert [r.scene_id for r in reports] == [0, 1, 2, 3] and not any(r.skipped for r in reports)
    for scene_id, split in scene_plan(config):
        name = f"{scene_id:05d}"
        for path in (f"scans/{split}/{name}.ply", f"gt/{split}/{name}.json", f"{split}/{name}.png",
                     f"height/{split}/{name}.png", f"transforms/{split}/{name}.json",
                     f"preview/{split}/{name}.png"):  # fmt: skip
            assert (root / path).is_file(), path
        gt = json.loads((root / "gt" / split / f"{name}.json").read_text())
        assert gt["scene_id"] == scene_id and gt["units"] == "m" and set(gt["tags"]) >= {"manhattan", "rotated"}
        assert gt["scan"]["points"] == 20_000 and gt["scan"]["units"] in ("m", "mm")
    units = {json.loads(p.read_text())["scan"]["units"] for p in root.glob("gt/*/*.json")}
    assert units == {"m", "mm"}  # "mixed": this seed writes scene 1 in millimetres
    manifest = json.loads((root / "dataset.json").read_text())
    assert manifest["name"] == "frinet-synthetic" and manifest["complete"]
    assert manifest["counts"] == {"train": 2, "val": 1, "test": 1}
    assert not list(root.rglob("*.tmp*"))  # atomic writes leave nothing behind


def test_loader_returns_the_ground_truth_polygons(dataset):
    root, config, _ = dataset
    for split in ("train", "val", "test"):
        ds = FloorplanDataset(root, split, channels=2)
        for i, image in enumerate(ds.images):
            gt = json.loads((root / "gt" / split / f"{image.image_id:05d}.json").read_text())
            transform = read_transform(root / "transforms" / split / f"{image.image_id:05d}.json")
            sample = ds[i]
            assert sample["image"].shape == (2, 128, 128)
            assert len(sample["polygons"]) == len(gt["rooms"])
            for polygon, room in zip(sample["polygons"], gt["rooms"]):
                expected = transform.world_to_pixel(np.asarray(room["polygon"]))
                assert np.abs(polygon - expected).max() < 0.5  # stored to 1e-4 px
                back = transform.pixel_to_world(polygon)
                np.testing.assert_allclose(back, room["polygon"], atol=1e-3)  # metres again
            assert sample["labels"].tolist() == [r["category_id"] for r in gt["rooms"]]


def test_images_show_the_walls_where_the_gt_says(dataset):
    root, _, _ = dataset
    (image,) = read_coco(root / "annotations" / "val.json")
    ds = FloorplanDataset(root, "val", channels=2)
    density = ds[0]["image"][0].numpy()
    on_edges, inside = [], []
    for polygon in image.rooms:
        for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
            for t in np.linspace(0.1, 0.9, 9):
                x, y = np.round(a + (b - a) * t).astype(int)
                on_edges.append(density[max(y - 1, 0) : y + 2, max(x - 1, 0) : x + 2].max())
        centre = np.round(polygon.mean(axis=0)).astype(int)
        inside.append(density[centre[1], centre[0]])
    assert np.median(on_edges) > 3 * np.median(inside)


def test_resume_skips_finished_scenes_and_redoes_broken_ones(dataset):
    root, config, _ = dataset
    before = (root / "scans" / "train" / "00001.ply").read_bytes()
    (root / "transforms" / "train" / "00001.json").unlink()
    reports = generate_dataset(root, config)
    assert [r.skipped for r in reports] == [True, False, True, True]
    assert (root / "scans" / "train" / "00001.ply").read_bytes() == before  # same scene again, bit for bit


def test_resume_with_other_settings_is_refused(dataset):
    root, config, _ = dataset
    other = SynthConfig(count=4, seed=8, split_counts=(2, 1, 1), units="mixed", **SMALL)
    with pytest.raises(ConfigError, match="seed"):
        generate_dataset(root, other)


def test_refuses_a_folder_with_other_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="not empty"):
        generate_dataset(tmp_path, SynthConfig(count=1, **SMALL))


def test_scan_only_dataset_and_workers(tmp_path):
    config = SynthConfig(count=3, seed=2, images=False, points=5_000)
    one = generate_dataset(tmp_path / "one", config)
    two = generate_dataset(tmp_path / "two", config, workers=2)
    assert [r.scene_id for r in one] == [r.scene_id for r in two] == [0, 1, 2]
    for scene_id, split in scene_plan(config):
        name = f"gt/{split}/{scene_id:05d}.json"
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()
    assert not (tmp_path / "one" / "annotations").exists()


def test_write_scene_alone(tmp_path):
    config = SynthConfig(count=1, images=False, points=5_000)
    (tmp_path / "scans" / "train").mkdir(parents=True)
    (tmp_path / "gt" / "train").mkdir(parents=True)
    report = write_scene(tmp_path, "train", 0, config)
    assert report.points == 5_000 and report.rooms >= 1 and not report.skipped
    assert write_scene(tmp_path, "train", 0, config).skipped


def test_bad_configs():
    with pytest.raises(UsageError):
        SynthConfig(count=0)
    with pytest.raises(UsageError):
        SynthConfig(count=5, split_counts=(3, 1, 0))
    with pytest.raises(UsageError):
        SynthConfig(count=2, images=False, preview=True)


def test_command_line(tmp_path):
    runner = CliRunner()
    out = tmp_path / "cli"
    result = runner.invoke(app, ["synth", str(out), "--count", "2", "--points", "5000", "--no-images"])
    assert result.exit_code == 0, result.output
    assert len(list((out / "gt" / "train").glob("*.json"))) == 2
    help_text = runner.invoke(app, ["synth", "--help"]).output
    assert "--split-counts" in help_text and "--workers" in help_text and "--preview" in help_text


@pytest.mark.parametrize(
    "args, code, message",
    [
        (["--count", "2", "--preview", "--no-images"], 2, "--preview"),
        (["--split-counts", "1,2"], 2, "TRAIN,VAL,TEST"),
        (["--count", "3", "--split-counts", "1,1,2"], 2, "adding up to 3"),
        ([], 2, "--count"),
        (["--count", "3", "--scenes", "2:5"], 2, "FIRST:LAST"),
        (["--count", "3", "--scenes", "2"], 2, "FIRST:LAST"),
    ],
)
def test_command_line_errors_are_one_line(tmp_path, args, code, message):
    result = subprocess.run(
        [sys.executable, "-m", "frinet_cli.cli", "synth", str(tmp_path / "out"), *args],
        capture_output=True,
        text=True,
    )
    assert result.returncode == code
    assert result.stderr.startswith("error:") and message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_a_millimetre_scan_divided_by_1000_is_in_the_gt_frame(dataset):
    root, _, _ = dataset
    gt = json.loads((root / "gt" / "train" / "00001.json").read_text())
    assert gt["scan"]["units"] == "mm"
    points, _ = read_points(root / "scans" / "train" / "00001.ply")
    xy = points[:, :2] / 1000.0
    rooms = np.concatenate([np.asarray(r["polygon"]) for r in gt["rooms"]])
    inside = (xy >= rooms.min(axis=0) - 0.5) & (xy <= rooms.max(axis=0) + 0.5)
    assert inside.all(axis=1).mean() > 0.95  # all but outliers and things seen through windows


def test_writing_one_split_keeps_the_annotations_of_the_others(tmp_path):
    root = tmp_path / "ds"
    test_only = SynthConfig(count=3, seed=3, split_counts=(1, 1, 1), only_splits=("test",), **SMALL)
    generate_dataset(root, test_only)
    assert len(read_coco(root / "annotations" / "test.json")) == 1
    generate_dataset(root, SynthConfig(count=3, seed=3, split_counts=(1, 1, 1), only_splits=("val",), **SMALL))
    # The val-only run annotates its own split without emptying the test split written before it.
    assert len(read_coco(root / "annotations" / "test.json")) == 1
    assert len(read_coco(root / "annotations" / "val.json")) == 1
    assert len(read_coco(root / "annotations" / "train.json")) == 0


def test_a_scene_range_writes_those_scenes_as_the_full_run_does_and_annotates_all_on_disk(tmp_path, dataset):
    full_root, config, _ = dataset
    root = tmp_path / "ds"
    late = generate_dataset(root, dataclasses.replace(config, scene_range=(2, 4)))
    assert [(r.scene_id, r.split) for r in late] == [(2, "val"), (3, "test")]
    for split, scene_id in [("val", 2), ("test", 3)]:
        for path in [f"scans/{split}/{scene_id:05d}.ply", f"{split}/{scene_id:05d}.png"]:
            assert (root / path).read_bytes() == (full_root / path).read_bytes(), path
    assert not (root / "scans" / "train" / "00000.ply").exists()
    generate_dataset(root, dataclasses.replace(config, scene_range=(0, 1)))
    assert [image.image_id for image in read_coco(root / "annotations" / "train.json")] == [0]
    assert [image.image_id for image in read_coco(root / "annotations" / "val.json")] == [2]
    assert [image.image_id for image in read_coco(root / "annotations" / "test.json")] == [3]


def test_a_dataset_from_before_a_new_setting_resumes_at_that_settings_default(tmp_path):
    root = tmp_path / "ds"
    config = SynthConfig(count=1, seed=4, **SMALL)
    generate_dataset(root, config)
    manifest = json.loads((root / "dataset.json").read_text())
    del manifest["settings"]["layout"]["single_room_area"]  # as written before the field existed
    (root / "dataset.json").write_text(json.dumps(manifest))
    assert [r.skipped for r in generate_dataset(root, config)] == [True]
    changed = dataclasses.replace(config, layout=dataclasses.replace(config.layout, single_room_area=(5.0, 9.0)))
    (root / "dataset.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="layout"):
        generate_dataset(root, changed)


def test_annotate_only_writes_the_annotations_of_the_scenes_on_disk(tmp_path):
    root = tmp_path / "ds"
    args = ["synth", str(root), "--split-counts", "2,1,1", "--points", "20000", "--size", "128", "--seed", "5"]
    runner = CliRunner()
    assert runner.invoke(app, [*args, "--only-splits", "train"]).exit_code == 0
    (root / "transforms" / "train" / "00001.json").unlink()  # as if the run had stopped after scene 0
    (root / "annotations" / "train.json").unlink()
    result = runner.invoke(app, [*args, "--annotate-only"])
    assert result.exit_code == 0, result.output
    assert [image.image_id for image in read_coco(root / "annotations" / "train.json")] == [0]
    other = runner.invoke(app, [*args[:-1], "6", "--annotate-only"])  # another seed: not this dataset
    assert other.exit_code != 0 and "other settings" in (other.output + str(other.exception))
