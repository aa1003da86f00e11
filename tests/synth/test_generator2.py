"""Generator versions: version 1 reproduces its scenes byte for byte; each switch of version 2 does what
it says, on small scenes with known answers, and is recorded as a ground-truth tag."""

import dataclasses
import hashlib
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from shapely import Point, Polygon, contains_xy
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.dataset import ScenePaths, SynthConfig, generate_dataset, make_scene, scene_plan
from frinet_cli.synth.ground_truth import GENERATOR_1_TAGS, GENERATOR_2_TAGS, ground_truth
from frinet_cli.synth.layout import LayoutConfig, generate_layout
from frinet_cli.synth.realism import SWITCHES, RealismConfig, draw_capture
from frinet_cli.synth.scene import MissingWalls, _missing_walls

# sha256 of the PLY and the ground-truth JSON of each scene of V1_CONFIG, written by the generator as it was
# before version 2 existed (commit 1cc36c8). Floating point on another CPU or numpy could change them; on
# this project's machine they must not.
V1_CONFIG = SynthConfig(count=6, seed=11, split_counts=(4, 1, 1), images=False, points=5000, units="mixed")
V1_HASHES = {
    0: (
        "5e71bdb75e2cc90ba935e20d73824572bd2643964de1f4160ad3a11c465b6ce0",
        "d0b67492eb8f95134ce8f03eed410ef85656b70b5c583509b71c3ca79df18ce7",
    ),
    1: (
        "8caf936fda5c65bbd5a1d08eeb5beed2aaf18b67609f485f635a0af5f0b43979",
        "6b3ff0476612d28f3f6d05daba0cc972f053b41fde6d18663c1d2f90d7b87730",
    ),
    2: (
        "07918fd5eed758090b0ad4ed535d45a5fb9974fa570085e0de859e53837af273",
        "26266e15fedfb435dfc4aae9f23d89498cec7d68bbc862051f088b42e7633fa8",
    ),
    3: (
        "b0489896bb73437e7e0338c0197076a953889c518a62679738eafa7b03a060e8",
        "b91b7ec348ebcc8dca95afde5b4cd170d02f1ddce999cee3e1e7d083adaae1ee",
    ),
    4: (
        "79285541e749f3274c62de84c2be7a99e9c5d58b019eb1e41dd88fb7bf517c2b",
        "d5cebbd2498b096977b8f519a4d3f22ac35a02847c2b755995d1d8a0a9a3ed67",
    ),
    5: (
        "ce37f0266dbbc500ac3b77475f50a171abaf974e9ee921b60a6b57576fbab675",
        "04843d75d287fd65e67541606fdb07dc33d13613eda7caa9a7329d1ca42c6d32",
    ),
}  # fmt: skip
POINTS = 20_000


def only(switch: str, **settings) -> RealismConfig:
    """Generator 2 with one switch always on (its ``settings`` changed) and every other one off."""
    fields = {}
    for name in SWITCHES:
        spec = getattr(RealismConfig(), name)
        fields[name] = dataclasses.replace(
            spec, **({"probability": float(name == switch)} | (settings if name == switch else {}))
        )
    return RealismConfig(**fields)


def scene(realism: RealismConfig, scene_id: int = 0, seed: int = 3, points: int = POINTS):
    config = SynthConfig(count=scene_id + 1, seed=seed, generator=2, points=points, realism=realism)
    _, layout, scan = make_scene(config, scene_id)
    return layout, scan, ground_truth(scene_id, seed, layout, scan, generator=2)


def rooms_of(gt) -> list[Polygon]:
    return [Polygon(r["polygon"]) for r in gt["rooms"]]


def test_generator_1_writes_the_same_bytes_as_before(tmp_path):
    generate_dataset(tmp_path, V1_CONFIG)
    for scene_id, split in scene_plan(V1_CONFIG):
        paths = ScenePaths.of(tmp_path, split, scene_id)
        got = (hashlib.sha256(paths.scan.read_bytes()).hexdigest(), hashlib.sha256(paths.gt.read_bytes()).hexdigest())
        assert got == V1_HASHES[scene_id], scene_id
        gt = json.loads(paths.gt.read_text())
        assert gt["generator_version"] == "1" and set(gt["tags"]) == set(GENERATOR_1_TAGS)
    settings = json.loads((tmp_path / "dataset.json").read_text())["settings"]
    assert settings["generator_version"] == "1" and "realism" not in settings


def test_generator_2_dataset_records_its_version_and_every_tag(tmp_path):
    config = SynthConfig(count=3, seed=4, generator=2, points=POINTS, images=False)
    generate_dataset(tmp_path, config)
    manifest = json.loads((tmp_path / "dataset.json").read_text())
    assert manifest["generator_version"] == manifest["settings"]["generator_version"] == "2"
    assert set(manifest["settings"]["realism"]) == set(SWITCHES)
    assert set(manifest["tags"]) == set(GENERATOR_2_TAGS)
    for scene_id, split in scene_plan(config):
        gt = json.loads(ScenePaths.of(tmp_path, split, scene_id).gt.read_text())
        assert gt["generator_version"] == "2" and set(gt["tags"]) == set(GENERATOR_2_TAGS)
        assert gt["tags"]["exterior_clutter"] == (gt["scan"]["capture"]["exterior"]["points"] > 0)
    with pytest.raises(Exception, match="generator_version"):  # resuming it as generator 1 is refused
        generate_dataset(tmp_path, dataclasses.replace(config, generator=1))


def test_switches_are_drawn_with_their_probabilities():
    rng = np.random.default_rng(0)
    captures = [draw_capture(rng) for _ in range(4000)]
    share = {s: np.mean([c.on(s) for c in captures]) for s in SWITCHES}
    config = RealismConfig()
    assert abs(share["large_room"] - config.large_room.probability) < 0.015
    assert abs(share["registration_drift"] - config.registration_drift.probability) < 0.03
    assert share["exterior_clutter"] > config.exterior_clutter.probability  # single viewpoints add some
    for c in captures:
        assert not (c.on("large_room") and c.on("narrow_room"))
        assert not (c.single_room and c.on("wide_sizes")) and not (c.on("single_viewpoint") and c.on("aimed_high"))
    nothing = RealismConfig(**{s: dataclasses.replace(getattr(config, s), probability=0.0) for s in SWITCHES})
    assert not any(draw_capture(rng, nothing).drawn for _ in range(50))


def test_exterior_clutter_lies_outside_the_flat_and_is_never_a_room():
    settings = dict(
        entrance_probability=1.0, walked_out_probability=1.0, balcony_probability=1.0, outdoors_probability=1.0
    )
    layout, scan, gt = scene(only("exterior_clutter", **settings))
    off = only("exterior_clutter", probability=0.0)
    plain_layout, _, plain_gt = scene(off)
    same = [np.asarray(r.polygon.exterior.coords).tolist() for r in plain_layout.rooms]
    assert [np.asarray(r.polygon.exterior.coords).tolist() for r in layout.rooms] == same  # no room added
    assert len(gt["rooms"]) == len(plain_gt["rooms"]) == len(layout.rooms)
    assert gt["tags"]["exterior_clutter"] and not plain_gt["tags"]["exterior_clutter"]
    exterior = scan.points[scan.kind == sf.EXTERIOR]
    assert len(exterior) == gt["scan"]["capture"]["exterior"]["points"] > 0.01 * POINTS
    assert {"landing", "corridor"} & set(gt["scan"]["capture"]["exterior"]["pieces"])
    assert gt["scan"]["capture"]["exterior"]["walked_out"] and not plain_gt["scan"]["capture"]["exterior"]["walked_out"]
    inner = [room.buffer(-0.06) for room in rooms_of(gt)]  # 3 sigma of the noise inside the inner faces
    assert not any(contains_xy(room, *exterior[:, :2].T).any() for room in inner)
    footprint = Polygon(scan.to_scan_frame(np.asarray(layout.footprint.exterior.coords))).buffer(-0.1)  # 5 sigma
    assert not contains_xy(footprint, *exterior[:, :2].T).any()  # not even in the walls
    door = next(d for d in layout.doors if -1 in d.rooms)
    near_door = np.linalg.norm(exterior[:, :2] - scan.to_scan_frame(door.segment.mean(axis=0)), axis=1) < 3.5
    assert near_door.sum() > 100  # the landing or corridor outside the entrance


def test_aimed_high_has_a_dense_ceiling_and_a_sparse_floor():
    _, high, gt = scene(only("aimed_high"), scene_id=1)
    _, level, _ = scene(only("aimed_high", probability=0.0), scene_id=1)

    def floor_per_ceiling(scan):
        return np.sum(scan.kind == sf.FLOOR) / max(np.sum(scan.kind == sf.CEILING), 1)

    assert gt["tags"]["aimed_high"] and gt["scan"]["capture"]["max_range_m"] <= 6.0
    assert floor_per_ceiling(high) < 0.25 * floor_per_ceiling(level)


def test_single_viewpoint_is_one_station_in_one_room_with_density_falling_off():
    layout, scan, gt = scene(only("single_viewpoint", exterior_probability=0.0))
    assert gt["scan"]["stations"] == 1 and len(gt["rooms"]) == 1 and gt["tags"]["single_viewpoint"]
    station = scan.scanners[0, :2]
    floor = scan.points[scan.kind == sf.FLOOR, :2]
    room = rooms_of(gt)[0]
    distance = np.linalg.norm(floor - station, axis=1)

    def per_m2(lo, hi):  # floor points per square metre of floor between two distances of the station
        ring = Point(station).buffer(hi).difference(Point(station).buffer(lo)).intersection(room)
        return np.sum((distance >= lo) & (distance < hi)) / max(ring.area, 1e-9)

    assert per_m2(0.5, 1.5) > 4 * per_m2(3.0, 5.0)  # one station: nothing fills in the far floor


def test_barely_visited_rooms_have_few_points():
    layout, scan, gt = scene(only("barely_visited", rooms=(1, 1)), scene_id=1)
    ((room_id, mode),) = gt["scan"]["capture"]["barely_visited"].items()
    polygons = rooms_of(gt)
    solid = scan.points[np.isin(scan.kind, (sf.FLOOR, sf.CEILING, sf.FURNITURE))]

    def per_m2(polygon):
        return contains_xy(polygon, *solid[:, :2].T).sum() / polygon.area

    visited = [per_m2(p) for i, p in enumerate(polygons) if i != int(room_id)]
    assert per_m2(polygons[int(room_id)]) < 0.2 * np.median(visited), mode


def test_large_and_narrow_rooms():
    for scene_id in range(3):
        _, _, gt = scene(only("large_room"), scene_id=scene_id, points=5000)
        (room,) = rooms_of(gt)
        assert room.area >= 30 and gt["tags"]["large_room"] and gt["tags"]["single_room"]
        _, _, gt = scene(only("narrow_room"), scene_id=scene_id, points=5000)
        (room,) = rooms_of(gt)
        rect = np.asarray(room.minimum_rotated_rectangle.exterior.coords)
        short, long = sorted(np.linalg.norm(np.diff(rect[:3], axis=0), axis=1))
        assert short <= 3.2 and long >= 2.8 * short and gt["rooms"][0]["label"] == "corridor"


def test_wide_sizes_widen_the_room_area_range():
    capture = draw_capture(np.random.default_rng(0), only("wide_sizes"))
    config = capture.layout_config(LayoutConfig())
    assert config.room_area == RealismConfig().wide_sizes.room_area
    means = []
    for seed in range(40):
        layout = generate_layout(seed, config)
        if len(layout.rooms) >= 3:
            means.append(np.mean([r.polygon.area for r in layout.rooms]))
    assert min(means) < 7.0 and max(means) > 17.0  # generator 1 draws 9-17 m² per room at the centre lines


def test_registration_drift_moves_one_room_rigidly():
    realism = only("registration_drift", rooms=(1, 1), offset=(0.05, 0.05), rotation_deg=(0.0, 0.0))
    layout, scan, gt = scene(realism, scene_id=1)
    (drift,) = gt["scan"]["capture"]["registration_drift"]
    c, s = math.cos(scan.yaw), math.sin(scan.yaw)
    offset = np.array([[c, -s], [s, c]]) @ np.asarray(drift["offset_m"])  # into the scan's frame
    assert abs(np.linalg.norm(offset) - 0.05) < 1e-3
    walls = scan.points[scan.kind == sf.WALL, :2]
    checked = 0
    for index, room in enumerate(gt["rooms"]):
        polygon = np.asarray(room["polygon"])
        for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
            length = float(np.linalg.norm(b - a))
            if length < 2.0:
                continue
            u = (b - a) / length
            inward = np.array([-u[1], u[0]])
            along, across = (walls - a) @ u, (walls - a) @ inward
            near = (along > 0.3) & (along < length - 0.3) & (np.abs(across) < 0.07)
            if near.sum() < 30:
                continue
            expected = float(offset @ inward) if index == drift["room"] else 0.0
            assert abs(np.median(across[near]) - expected) < 0.015, (index, expected)
            checked += index == drift["room"]
    assert checked >= 2


def test_missing_wall_segments_leave_both_faces_of_the_wall():
    layout = next(lay for lay in (generate_layout(s) for s in range(20)) if len(lay.rooms) >= 4)
    spec = MissingWalls(1.0, count=(3, 3), span=(1.0, 1.0), from_floor=1.0, both_faces=True)
    cut = _missing_walls(np.random.default_rng(0), layout, spec)
    one_face = _missing_walls(np.random.default_rng(0), layout, dataclasses.replace(spec, both_faces=False))
    assert set(one_face) < set(cut)  # the same draws, plus the other faces
    for room, k in cut:
        if (room, k) in one_face:
            continue
        ax, ay, bx, by = np.asarray(layout.rooms[room].polygon.exterior.coords)[[k, k + 1]].ravel()
        mid = np.array([(ax + bx) / 2, (ay + by) / 2])
        # another room's face lies across the wall, less than 0.4 m away
        assert min(r.polygon.exterior.distance(Point(mid)) for r in layout.rooms if r.id != room) < 0.4


def test_command_line_generator_option(tmp_path):
    runner = CliRunner()
    out = tmp_path / "v2"
    result = runner.invoke(
        app, ["synth", str(out), "--count", "1", "--points", "5000", "--no-images", "--generator", "2"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads((out / "dataset.json").read_text())["generator_version"] == "2"
    result = subprocess.run(
        [sys.executable, "-m", "frinet_cli.cli", "synth", str(tmp_path / "v4"), "--count", "1", "--generator", "4"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and result.stderr.startswith("error:") and "--generator" in result.stderr
    assert "--generator" in runner.invoke(app, ["synth", "--help"]).output
