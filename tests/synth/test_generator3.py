"""Generator 3: generator 2 plus phone-LiDAR captures and open-plan flats, on small scenes with known
answers; generators 1 and 2 are left as they were."""

import dataclasses
import hashlib
import json

import numpy as np
import pytest
from shapely import LineString, Polygon, contains_xy
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.synth import surfaces as sf
from frinet_cli.synth.dataset import SynthConfig, make_scene
from frinet_cli.synth.ground_truth import GENERATOR_2_TAGS, TAGS, ground_truth
from frinet_cli.synth.open_plan import shape_of
from frinet_cli.synth.phone import PhoneEffects
from frinet_cli.synth.realism import SWITCHES, RealismConfig
from frinet_cli.synth.styles import StyleConfig

POINTS = 20_000
# sha256 of the points and the ground-truth JSON of generator 2's scenes of V2_CONFIG, made by the generator as
# it was before generator 3 existed (commit abedcd6): generator 3 must leave generator 2 as it was.
V2_CONFIG = SynthConfig(count=4, seed=12, generator=2, points=5000)
V2_HASHES = {
    0: (
        "a2966986fac26dc7460be34f78f7c20ebe9eb74daaef835c9e5c27d686bc7f8d",
        "9d29fe15344074c2b88212869a3cf9ced22ba4c225b64a958b4887311064dc2d",
    ),
    1: (
        "84e370b897daccb28915d6ca041daa0e3099f644ccb60e57df77526a01b0c7a6",
        "b660c511a2f50098515ad3c3fb6d903f713811f0a1736d0a0bfd70c2f6f9016c",
    ),
    2: (
        "0f913fe498aab282d9fd75fc7e483b89b2ee5329f7df718d729c6bb853757407",
        "ddc9c59417ce694391b69caf4c1d84df5bcae44b9a6f6f1f1eb2f7ed3625ccf9",
    ),
    3: (
        "f1d7c53e37cd74104ff4bd8f75e7509330c7c7e43510ddeb0cfac52b91b3e371",
        "6e53d4bcc7ec44a57df2f4fbe64a22805ad4acbd6b849ae23205870aab3d8331",
    ),
}  # fmt: skip
QUIET = RealismConfig(**{s: dataclasses.replace(getattr(RealismConfig(), s), probability=0.0) for s in SWITCHES})


def styles(phone: float = 0.0, open_plan: float = 0.0, **open_settings) -> StyleConfig:
    c = StyleConfig()
    return StyleConfig(dataclasses.replace(c.phone_lidar, probability=phone),
                       dataclasses.replace(c.open_plan, probability=open_plan, **open_settings))  # fmt: skip


def scene(style: StyleConfig, scene_id: int = 0, seed: int = 5, realism: RealismConfig = QUIET, points=POINTS):
    config = SynthConfig(count=scene_id + 1, seed=seed, generator=3, points=points, realism=realism, styles=style)
    _, layout, scan = make_scene(config, scene_id)
    return layout, scan, ground_truth(scene_id, seed, layout, scan, generator=3)


def test_generator_2_makes_the_same_scenes_as_before():
    for scene_id, expected in V2_HASHES.items():
        seed, layout, scan = make_scene(V2_CONFIG, scene_id)
        gt = ground_truth(scene_id, seed, layout, scan, generator=2)
        got = (hashlib.sha256(scan.points.tobytes()).hexdigest(), hashlib.sha256(json.dumps(gt).encode()).hexdigest())
        assert got == expected, scene_id
        assert set(gt["tags"]) == set(GENERATOR_2_TAGS)


def test_generator_3_without_its_switches_is_generator_2():
    for scene_id in range(2):
        config = SynthConfig(count=2, seed=7, generator=2, points=5000)
        _, _, v2 = make_scene(config, scene_id)
        _, _, v3 = make_scene(dataclasses.replace(config, generator=3, styles=styles()), scene_id)
        assert np.array_equal(v2.points, v3.points)
        assert set(v2.tags) == set(GENERATOR_2_TAGS) - {"manhattan", "diagonal_walls", "rotated", "heavy_clutter",
                                                         "single_room"}  # fmt: skip
        assert v3.tags == v2.tags | {"phone_lidar": False, "open_plan": False}
    assert TAGS[-2:] == ("phone_lidar", "open_plan")


def _open_scene(shape: str, **settings):
    for scene_id in range(12):
        layout, scan, gt = scene(styles(open_plan=1.0, **settings), scene_id=scene_id)
        if layout.open_plan.shape == shape:
            return layout, scan, gt
    pytest.fail(f"no {shape}-shaped open plan in 12 scenes")


def test_open_plan_l_room_is_one_room_with_no_wall_at_the_step():
    layout, scan, gt = _open_scene("L", stub_probability=0.0)
    plan = layout.open_plan
    assert gt["tags"]["open_plan"] and gt["scan"]["capture"]["open_plan"]["shape"] == "L"
    assert len(gt["rooms"]) == len(layout.rooms)
    room = Polygon(gt["rooms"][plan.room]["polygon"])
    assert len(room.exterior.coords) - 1 == 6 and shape_of(layout.rooms[plan.room].polygon) == "L"
    assert room.convex_hull.area > room.area + 0.1  # in the scan's frame (turned) an L too: not convex
    assert abs(room.area - sum(p.area for p in plan.parts)) < 0.05 * room.area  # the parts, one room
    walls = scan.points[scan.kind == sf.WALL, :2]
    for line in plan.removed:
        inner = LineString(scan.to_scan_frame(np.asarray(line.coords)))
        a, b = np.asarray(inner.coords)[[0, -1]]
        u = (b - a) / inner.length
        middle = LineString([a + u * 0.3, b - u * 0.3])  # clear of the walls it ran between
        assert room.buffer(-0.05).contains(middle)  # no ground-truth edge where the wall was
        near = contains_xy(middle.buffer(0.08), walls[:, 0], walls[:, 1])
        assert near.sum() == 0, f"{near.sum()} wall points where the wall was taken away"


def test_open_plan_stubs_are_wall_and_counters_are_furniture_inside_the_room():
    layout, scan, gt = _open_scene("L", stub_probability=1.0, peninsula_probability=1.0)
    plan = layout.open_plan
    room = Polygon(gt["rooms"][plan.room]["polygon"])
    record = gt["scan"]["capture"]["open_plan"]
    assert record["stubs"] == len(plan.stubs) >= 1
    walls = scan.points[scan.kind == sf.WALL, :2]
    furniture = scan.points[scan.kind == sf.FURNITURE, :2]
    for footprint in plan.stub_footprints():
        stub = Polygon(scan.to_scan_frame(np.asarray(footprint.exterior.coords)))
        assert room.buffer(0.01).contains(stub)  # inside the room's outline, not a notch in it
        assert contains_xy(stub.buffer(0.03), walls[:, 0], walls[:, 1]).sum() > 20
    if record["peninsula"]:
        line = LineString(scan.to_scan_frame(np.asarray(max(plan.removed, key=lambda g: g.length).coords)))
        assert contains_xy(line.buffer(1.0), furniture[:, 0], furniture[:, 1]).sum() > 50
    assert record["counters"] + record["peninsula"] + record["island"] >= 1


def test_phone_lidar_dense_floor_and_ceiling_range_and_drift():
    realism = QUIET
    layout, scan, gt = scene(styles(phone=1.0), scene_id=1, realism=realism)
    record = gt["scan"]["capture"]["phone_lidar"]
    assert gt["tags"]["phone_lidar"] and gt["scan"]["clutter"] == "heavy"
    assert 3.0 <= record["max_range_m"] <= 5.0 and record["positions"] == gt["scan"]["stations"] >= 3
    floor_area = sum(r.polygon.area for r in layout.rooms)
    wall_area = sum(r.polygon.length * r.ceiling for r in layout.rooms)
    per_m2 = {k: np.sum(scan.kind == k) / a for k, a in ((sf.FLOOR, floor_area), (sf.CEILING, floor_area),
                                                         (sf.WALL, wall_area))}  # fmt: skip
    assert per_m2[sf.FLOOR] > 2.5 * per_m2[sf.WALL] and per_m2[sf.CEILING] > 2.5 * per_m2[sf.WALL]
    seen = np.isin(scan.kind, (sf.WALL, sf.FLOOR, sf.CEILING, sf.FURNITURE, sf.REVEAL, sf.GLASS))
    distance = np.linalg.norm(scan.points[seen, None, :] - scan.scanners[None, :, :], axis=2).min(axis=1)
    assert distance.max() <= record["max_range_m"] + record["drift_m"] + 0.05  # noise and mesh: a few cm

    still = styles(phone=1.0)
    still = dataclasses.replace(still, phone_lidar=dataclasses.replace(still.phone_lidar, drift=(0.0, 0.0),
                                                                       drift_yaw_deg=(0.0, 0.0)))  # fmt: skip
    _, steady, _ = scene(still, scene_id=1, realism=realism)
    shift = np.linalg.norm(scan.points[:, :2] - steady.points[:, :2], axis=1)
    assert 0.01 < shift.max() < record["drift_m"] + 0.05
    first, last = scan.scanners[0, :2], scan.scanners[-1, :2]
    near_first = np.linalg.norm(steady.points[:, :2] - first, axis=1) < 0.5
    near_last = np.linalg.norm(steady.points[:, :2] - last, axis=1) < 0.5
    assert np.median(shift[near_first]) < 0.005 < np.median(shift[near_last])  # it accumulates along the walk
    rooms = [Polygon(r["polygon"]) for r in gt["rooms"]]
    walked = max(rooms, key=lambda r: contains_xy(r, *scan.scanners[:, :2].T).sum())
    on = (scan.kind == sf.FLOOR) & contains_xy(walked.buffer(-0.3), *scan.points[:, :2].T)
    assert np.percentile(shift[on], 95) - np.percentile(shift[on], 5) > 0.002  # not one rigid offset per room


def test_phone_mesh_gathers_points_at_vertices_coarser_away_from_the_walk():
    table = sf.SurfaceTable(np.array([[0.0, 0.0, 1.0]]), np.zeros(1, int), np.array([sf.FLOOR]), np.zeros((1, 3)))
    rng = np.random.default_rng(0)
    effects = PhoneEffects(rng, StyleConfig().phone_lidar, np.array([[0.0, 0.0, 1.4]]), table)
    xyz = np.column_stack([rng.uniform(0, 4, 20000), rng.uniform(-0.5, 0.5, 20000), np.zeros(20000)])
    moved = effects.mesh(sf.Samples(xyz, np.zeros(len(xyz), int)), np.zeros(len(xyz), int)).xyz
    assert np.all(moved[:, 2] == 0.0)  # still on the floor
    h = effects.mesh_spacing
    for lo, hi, level in ((0.0, 0.8, 1.0), (3.5, 4.0, 2.5)):
        band = (xyz[:, 0] >= lo) & (xyz[:, 0] < hi)
        vertices = len(np.unique(np.round(moved[band, :2], 4), axis=0))
        assert vertices <= 1.3 * (hi - lo + h * level) * (1 + h * level) / (h * level) ** 2 < band.sum() / 2


def test_command_line_capture_and_layout(tmp_path):
    runner = CliRunner()
    out = tmp_path / "v3"
    args = ["synth", str(out), "--count", "1", "--points", "5000", "--no-images", "--generator", "3",
            "--capture", "phone", "--layout", "open-plan"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    manifest = json.loads((out / "dataset.json").read_text())
    assert manifest["generator_version"] == "3"
    assert manifest["tags"]["phone_lidar"] == manifest["tags"]["open_plan"] == 1
    assert manifest["settings"]["styles"]["phone_lidar"]["probability"] == 1.0
    result = runner.invoke(app, ["synth", str(tmp_path / "x"), "--count", "1", "--capture", "phone"])
    assert result.exit_code != 0 and "--generator 3" in str(result.exception)  # the CLI's main prints it, exit 2
    result = runner.invoke(app, ["synth", str(tmp_path / "y"), "--count", "1", "--generator", "3", "--layout", "loft"])
    assert result.exit_code != 0 and "open-plan" in str(result.exception)


def test_accuracy_benchmark_reports_both_kinds_as_subsets(tmp_path):
    import importlib.util
    from pathlib import Path

    from frinet_cli.synth.ground_truth import write_ground_truth

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "accuracy.py"
    spec = importlib.util.spec_from_file_location("accuracy_benchmark", script)
    accuracy = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(accuracy)
    assert {"phone_lidar", "open_plan", "open_plan_non_convex", "open_plan_stubs"} <= set(accuracy.SUBSETS)
    _, _, gt = _open_scene("L", stub_probability=1.0)
    tags = accuracy._scene_tags(write_ground_truth(tmp_path / "00000.json", gt))
    assert tags["open_plan"] and tags["open_plan_non_convex"] and tags["open_plan_stubs"] and not tags["phone_lidar"]
