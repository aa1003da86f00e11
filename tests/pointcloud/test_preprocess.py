import json
import zipfile

import numpy as np
import pytest

from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import ConfigError, FormatError, InputError, OutputError
from frinet_cli.pointcloud.io import file_sha256
from frinet_cli.pointcloud.preprocess import PreprocessConfig, PreprocessResult, preprocess, preprocess_file

YAW = 0.4
OFFSET = np.array([100.0, -50.0, 3.0])


def to_room_frame(world_xy):
    """Undo the test scene's rotation and offset: world metres -> the room's own frame."""
    c, s = np.cos(YAW), np.sin(YAW)
    return (world_xy - OFFSET[:2]) @ np.array([[c, s], [-s, c]]).T


def distance_to_walls(room_xy, box_rooms):
    """Distance from each point to the nearest wall segment of the test scene (door gap ignored)."""
    x, y = room_xy[:, 0], room_xy[:, 1]
    inside_x = np.clip(x, 0, 8.0)
    inside_y = np.clip(y, 0, 6.0)
    to_vertical = np.min([np.hypot(x - wx, y - inside_y) for wx in box_rooms.wall_xs], axis=0)
    to_horizontal = np.min([np.hypot(x - inside_x, y - wy) for wy in box_rooms.wall_ys], axis=0)
    return np.minimum(to_vertical, to_horizontal)


@pytest.fixture(scope="module")
def scene(box_rooms):
    return box_rooms(n=150_000, yaw=YAW, offset=OFFSET, clutter=True)


@pytest.fixture(scope="module")
def result(scene):
    return preprocess(scene)


def test_walls_are_found_where_the_scan_has_them(result, box_rooms):
    transform = result.transform
    rows, cols = np.nonzero(result.height > 0)
    wall_world = transform.pixel_to_world(np.c_[cols, rows])
    # Precision: every wall pixel lies on a wall of the scene (within 1.5 pixels), so the table is not a wall.
    error = distance_to_walls(to_room_frame(wall_world), box_rooms)
    assert np.quantile(error, 0.99) < 1.5 * transform.metres_per_pixel
    # Recall: every wall of the scene, sampled each 5 cm, has a wall pixel within one pixel.
    t = np.arange(0.0, 1.0, 0.005)
    samples = np.concatenate(
        [np.c_[np.full_like(t, wx), t * 6.0] for wx in (0.0, 8.0)]
        + [np.c_[t * 8.0, np.full_like(t, wy)] for wy in (0.0, 6.0)]
    )
    c, s = np.cos(YAW), np.sin(YAW)
    world = samples @ np.array([[c, s], [-s, c]]) + OFFSET[:2]
    wall_pixels = np.c_[cols, rows]
    nearest = np.min(
        np.linalg.norm(transform.world_to_pixel(world)[:, None, :] - wall_pixels[None, :, :], axis=2), axis=1
    )
    assert np.quantile(nearest, 0.98) <= 1.0
    # Full-height walls reach the ceiling.
    assert np.median(result.height[result.height > 0]) > 0.9


def test_alignment_undoes_the_scan_rotation(result):
    assert result.meta["yaw"] == pytest.approx(-YAW, abs=np.radians(0.5))
    assert result.transform.yaw == result.meta["yaw"]


def test_floor_ceiling_units_and_counts(result):
    meta = result.meta
    assert meta["floor_z"] == pytest.approx(OFFSET[2], abs=0.01)
    assert meta["ceiling_z"] == pytest.approx(OFFSET[2] + 2.6, abs=0.01)
    assert meta["units"] == "m" and meta["unit_scale"] == 1.0 and meta["walls_found"]
    assert meta["counts"]["points"] == 150_000 and len(meta["wall_planes"]) >= 6
    assert meta["params"] == PreprocessConfig().to_dict()
    json.dumps(meta)


def test_images_are_float32_in_unit_range(result):
    for image in (result.density, result.height, result.fused()):
        assert image.dtype == np.float32 and image.shape == (256, 256)
        assert image.min() >= 0 and image.max() <= 1
    assert result.density.max() == 1.0
    np.testing.assert_array_equal(result.channels(1)[0], np.maximum(result.density, result.height))
    np.testing.assert_array_equal(result.channels(2), np.stack([result.density, result.height]))
    np.testing.assert_array_equal(result.channels(1, use_height=False)[0], result.density)
    with pytest.raises(ConfigError):
        result.channels(2, use_height=False)
    with pytest.raises(ConfigError):
        result.channels(3)


def test_pixel_world_pixel_round_trip_after_save_and_load(result, tmp_path):
    loaded = PreprocessResult.load(result.save(tmp_path / "scan.frinet.npz"))
    assert loaded.transform == result.transform
    grid = np.stack(np.meshgrid(np.arange(-0.5, 256, 0.25), np.arange(-0.5, 256, 0.25)), axis=-1).reshape(-1, 2)
    world = loaded.transform.pixel_to_world(grid)
    assert np.abs(loaded.transform.world_to_pixel(world) - grid).max() * loaded.transform.metres_per_pixel < 1e-6
    back = result.transform.pixel_to_world(loaded.transform.world_to_pixel(world))
    assert np.abs(back - world).max() < 1e-6


def test_saved_file_is_plain_npz(result, tmp_path):
    path = result.save(tmp_path / "scan.frinet.npz")
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == [
            "density", "evidence_faces", "evidence_footprint", "evidence_free", "evidence_hidden_faces",
            "evidence_openings", "evidence_seen", "evidence_source",
            "height", "meta",
            "transform",
        ]  # fmt: skip
        assert data["density"].dtype == np.float32 and data["height"].dtype == np.float32
        assert ImageTransform.from_json(str(data["transform"])) == result.transform
        assert json.loads(str(data["meta"])) == result.meta
    loaded = PreprocessResult.load(path)
    np.testing.assert_array_equal(loaded.density, result.density)
    np.testing.assert_array_equal(loaded.height, result.height)
    assert loaded.evidence.faces == result.evidence.faces
    assert loaded.evidence.hidden_faces == result.evidence.hidden_faces
    np.testing.assert_array_equal(loaded.evidence.footprint, result.evidence.footprint)
    assert [p.name for p in tmp_path.iterdir()] == ["scan.frinet.npz"]  # no temporary left behind


def test_load_refuses_what_is_not_a_preprocess_file(tmp_path, result):
    np.savez(tmp_path / "other.npz", density=np.zeros((4, 4), np.float32))
    with pytest.raises(FormatError, match="no height, transform, meta"):
        PreprocessResult.load(tmp_path / "other.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(FormatError):
        PreprocessResult.load(tmp_path / "junk.npz")
    with pytest.raises(OutputError, match=".npz"):
        result.save(tmp_path / "scan.png")
    with zipfile.ZipFile(tmp_path / "other.npz") as archive:
        assert archive.namelist() == ["density.npy"]


def test_units_and_up_axis_give_the_same_image(scene, result):
    in_mm = preprocess(scene * 1000.0)
    assert in_mm.meta["units"] == "mm" and in_mm.meta["unit_scale"] == 0.001
    assert in_mm.transform.scale_x == pytest.approx(result.transform.scale_x, rel=1e-9)
    assert in_mm.transform.offset_x == pytest.approx(result.transform.offset_x, abs=1e-6)
    assert np.mean(np.abs(in_mm.density - result.density)) < 1e-3
    y_up = np.c_[scene[:, 0], scene[:, 2], -scene[:, 1]]  # the same scan written with y up
    from_y = preprocess(y_up, PreprocessConfig(up="y"))
    assert from_y.meta["axes"] == "x, -z, y"
    np.testing.assert_allclose(
        [from_y.transform.scale_x, from_y.transform.offset_x, from_y.transform.offset_y, from_y.transform.yaw],
        [result.transform.scale_x, result.transform.offset_x, result.transform.offset_y, result.transform.yaw],
        atol=1e-9,
    )
    np.testing.assert_array_equal(from_y.height > 0, result.height > 0)


def test_stretch_and_no_align(scene):
    config = PreprocessConfig(stretch=True, align=False, size=128)
    stretched = preprocess(scene, config)
    transform = stretched.transform
    assert transform.yaw == 0.0 and transform.scale_x != transform.scale_y
    rows, cols = np.nonzero(stretched.density)
    # RoomFormer's projection: the box plus 10 % per side fills the image on both axes.
    assert cols.min() == pytest.approx(128 / 12 - 0.5, abs=1.5) and rows.min() == pytest.approx(128 / 12 - 0.5, abs=1.5)
    assert 127 - cols.max() == pytest.approx(128 / 12 - 0.5, abs=1.5)


def test_result_is_deterministic(scene, result):
    again = preprocess(scene)
    np.testing.assert_array_equal(again.density, result.density)
    np.testing.assert_array_equal(again.height, result.height)
    assert again.transform == result.transform


def test_preprocess_file_records_the_input(tmp_path, scene):
    import open3d as o3d

    path = tmp_path / "scan.ply"
    o3d.io.write_point_cloud(str(path), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene)))
    timings = {}
    result = preprocess_file(path, timings=timings)
    assert result.meta["input"] == {
        "file": "scan.ply",
        "format": "ply",
        "bytes": path.stat().st_size,
        "sha256": file_sha256(path),
    }
    assert set(timings) == {"read", "clean", "normals", "region_growing", "ransac", "rasterise", "evidence"}


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda s: np.full((5000, 3), np.nan), "only 0 finite points"),
        (lambda s: s[:900], "only 900 finite points"),
        (lambda s: s[:, :2], "2-D data"),
        (lambda s: np.c_[s[:, :2], np.zeros(len(s))], "2-D data"),
        (lambda s: np.c_[s[:, :2], s[:, 2] * 0.05], "too flat"),
        (lambda s: s * 300.0, "more than 1000 m"),
        (lambda s: s * 0.05, "less than 1 m"),
        (lambda s: np.ones((2000, 3, 1)), "must be an (N, 3) array"),
    ],
)
def test_bad_point_clouds_are_refused_with_a_reason(scene, make, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        preprocess(make(scene), PreprocessConfig(units="m"))


def test_no_vertical_structure(box_rooms):
    no_walls = box_rooms(n=30_000, walls=False)
    with pytest.raises(InputError, match="no vertical structure"):
        preprocess(no_walls)
    density_only = preprocess(no_walls, PreprocessConfig(allow_no_walls=True))
    assert not density_only.height.any() and density_only.density.any()
    assert density_only.meta["walls_found"] is False and density_only.transform.yaw == 0.0


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "few.xyz"
    np.savetxt(path, np.random.default_rng(0).random((50, 3)))
    with pytest.raises(InputError) as info:
        preprocess_file(path)
    assert info.value.path == str(path) and "only 50 finite points" in info.value.reason


def test_config_is_validated():
    with pytest.raises(ConfigError):
        PreprocessConfig(units="feet").validate()
    with pytest.raises(ConfigError):
        PreprocessConfig(size=0).validate()
    with pytest.raises(ConfigError, match="unknown"):
        PreprocessConfig.from_dict({"size": 64, "colour": True})
    assert PreprocessConfig.from_dict(PreprocessConfig(size=64).to_dict()) == PreprocessConfig(size=64)


def test_things_seen_through_a_window_do_not_shrink_the_plan(box_rooms):
    rooms = box_rooms(n=60_000)
    rng = np.random.default_rng(5)
    outside = rng.random((3000, 3)) * [1.0, 1.0, 2.0] + [10.0, 2.0, 0.2]  # a bush 2 m outside the x = 8 wall
    plain = preprocess(rooms)
    with_bush = preprocess(np.r_[rooms, outside])
    assert with_bush.transform.scale_x == pytest.approx(plain.transform.scale_x, rel=0.01)
    assert with_bush.meta["counts"]["outlier_voxels"] < 100  # dense: not a statistical outlier, just not framed
