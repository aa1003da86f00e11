import os

import numpy as np
import pytest

from frinet_cli.errors import FormatError, InputError
from frinet_cli.pointcloud.io import SUPPORTED_EXTENSIONS, read_points

RNG = np.random.default_rng(7)
POINTS = RNG.random((1500, 3)) * [5.0, 4.0, 2.5]
RGB8 = (RNG.random((1500, 3)) * 255).round().astype(np.uint8)


def write_open3d(path, points=POINTS, ascii=False):
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.colors = o3d.utility.Vector3dVector(RGB8 / 255.0)
    assert o3d.io.write_point_cloud(str(path), cloud, write_ascii=ascii)
    return path


def write_ply_float32(path, points=POINTS, byte_order="<"):
    """The synthetic-scan layout: float32 x, y, z + uchar red, green, blue, binary."""
    names, types = ("x", "y", "z", "red", "green", "blue"), ("f4", "f4", "f4", "u1", "u1", "u1")
    dtype = np.dtype([(n, byte_order + t) for n, t in zip(names, types, strict=True)])
    table = np.empty(len(points), dtype=dtype)
    for i, axis in enumerate("xyz"):
        table[axis] = points[:, i]
    for i, channel in enumerate(("red", "green", "blue")):
        table[channel] = RGB8[: len(points), i]
    encoding = "binary_little_endian" if byte_order == "<" else "binary_big_endian"
    header = (
        f"ply\nformat {encoding} 1.0\ncomment made by a test\nelement vertex {len(points)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 0\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path.write_bytes(header.encode() + table.tobytes())
    return path


def write_text(path, columns):
    np.savetxt(path, columns, fmt="%.9f")
    return path


def write_pts(path):
    rows = [f"{len(POINTS)}"]
    for p, c in zip(POINTS, RGB8, strict=True):
        rows.append(f"{p[0]:.9f} {p[1]:.9f} {p[2]:.9f} 12 {c[0]} {c[1]} {c[2]}")
    path.write_text("\n".join(rows) + "\n")
    return path


def write_las(path):
    import laspy

    header = laspy.LasHeader(point_format=2, version="1.2")
    header.scales = [1e-4] * 3
    header.offsets = [0.0, 0.0, 0.0]
    las = laspy.LasData(header)
    las.x, las.y, las.z = POINTS.T
    las.red, las.green, las.blue = (RGB8.astype(np.uint16) * 257).T
    las.write(str(path))
    return path


def write_e57(path, poses):
    """One scan per pose (quaternion w, x, y, z; translation), each holding its share of POINTS in its own frame."""
    import pye57

    e57 = pye57.E57(str(path), mode="w")
    for part, (rotation, translation) in zip(np.array_split(np.arange(len(POINTS)), len(poses)), poses, strict=True):
        local = POINTS[part]
        e57.write_scan_raw(
            {"cartesianX": local[:, 0], "cartesianY": local[:, 1], "cartesianZ": local[:, 2],
             "colorRed": RGB8[part, 0], "colorGreen": RGB8[part, 1], "colorBlue": RGB8[part, 2]},
            rotation=np.asarray(rotation, dtype=np.float64), translation=np.asarray(translation, dtype=np.float64),
        )  # fmt: skip
    e57.close()
    return path


WRITERS = {
    "binary.ply": lambda p: write_open3d(p),
    "ascii.ply": lambda p: write_open3d(p, ascii=True),
    "float32.ply": write_ply_float32,
    "big.ply": lambda p: write_ply_float32(p, byte_order=">"),
    "cloud.pcd": lambda p: write_open3d(p),
    "cloud.xyz": lambda p: write_text(p, POINTS),
    "cloud.xyzn": lambda p: write_text(p, np.c_[POINTS, np.zeros_like(POINTS)]),
    "cloud.xyzrgb": lambda p: write_text(p, np.c_[POINTS, RGB8 / 255.0]),
    "cloud.pts": write_pts,
    "cloud.las": write_las,
    "cloud.laz": write_las,
    "cloud.e57": lambda p: write_e57(p, [((1, 0, 0, 0), (0, 0, 0))]),
}


# What each writer keeps: float32 storage, Open3D's 6 significant ASCII digits, LAS's 1e-4 integer scale.
TOLERANCE = {
    "float32.ply": 1e-6,
    "big.ply": 1e-6,
    "cloud.pcd": 1e-6,
    "ascii.ply": 1e-5,
    "cloud.las": 1e-4,
    "cloud.laz": 1e-4,
}


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_every_format_reads_back_the_points(tmp_path, name):
    path = WRITERS[name](tmp_path / name)
    points, colors = read_points(path)
    assert points.dtype == np.float64 and points.shape == POINTS.shape
    tolerance = TOLERANCE.get(name, 1e-8)
    np.testing.assert_allclose(points, POINTS, atol=tolerance)
    if name not in ("cloud.xyz", "cloud.xyzn"):
        assert colors is not None and colors.dtype == np.float32
        np.testing.assert_allclose(colors, RGB8 / 255.0, atol=1 / 255)
    assert read_points(path, with_colors=False)[1] is None


def test_e57_scans_are_merged_with_their_poses(tmp_path):
    half = np.sqrt(0.5)
    poses = [((1, 0, 0, 0), (0, 0, 0)), ((half, 0, 0, half), (10.0, 0.0, 1.0))]  # second: 90 deg about z, shifted
    points, _ = read_points(write_e57(tmp_path / "two.e57", poses))
    first, second = np.array_split(np.arange(len(POINTS)), 2)
    np.testing.assert_allclose(points[: len(first)], POINTS[first], atol=1e-9)
    local = POINTS[second]
    expected = np.c_[10.0 - local[:, 1], local[:, 0], local[:, 2] + 1.0]
    np.testing.assert_allclose(points[len(first) :], expected, atol=1e-9)


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_points(tmp_path / "absent.ply")
    (tmp_path / "scan.npy").write_text("v 0 0 0\n")
    with pytest.raises(FormatError, match="unknown scan extension '.npy'") as info:
        read_points(tmp_path / "scan.npy")
    assert info.value.path.endswith("scan.npy") and all(ext in str(info.value) for ext in SUPPORTED_EXTENSIONS)


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_empty_file(tmp_path, name):
    (tmp_path / name).write_bytes(b"")
    with pytest.raises(FormatError, match="empty"):
        read_points(tmp_path / name)


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_corrupt_file_is_a_format_error(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(os.urandom(4096))
    with pytest.raises(FormatError) as info:
        read_points(path)
    assert info.value.path == str(path) and "\n" not in info.value.reason


@pytest.mark.parametrize(
    "name", ["binary.ply", "float32.ply", "ascii.ply", "cloud.pts", "cloud.laz", "cloud.e57", "cloud.pcd"]
)
def test_truncated_file_is_refused_not_padded(tmp_path, name):
    path = WRITERS[name](tmp_path / name)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(FormatError) as info:
        read_points(path)
    if name.endswith((".ply", ".pts")):
        assert "truncated" in info.value.reason


def test_two_column_text_is_called_2d(tmp_path):
    path = write_text(tmp_path / "plan.xyz", POINTS[:, :2])
    with pytest.raises(FormatError, match="2-D data"):
        read_points(path)


def test_ply_without_z_is_called_2d(tmp_path):
    path = tmp_path / "flat.ply"
    path.write_bytes(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nend_header\n"
        + bytes(16)
    )
    with pytest.raises(FormatError, match="no z coordinate"):
        read_points(path)


@pytest.mark.parametrize("name", ["float32.ply", "big.ply", "cloud.las", "cloud.laz"])
def test_reading_in_small_chunks_gives_the_whole_read(tmp_path, monkeypatch, name):
    from frinet_cli.pointcloud import io, ply

    path = WRITERS[name](tmp_path / name)
    whole, whole_colors = read_points(path)
    monkeypatch.setattr(ply, "CHUNK_ROWS", 7)  # 1500 points: 215 chunks, the last one short
    monkeypatch.setattr(io, "_LAS_CHUNK_POINTS", 7)
    chunked, chunked_colors = read_points(path)
    assert np.array_equal(chunked, whole) and np.array_equal(chunked_colors, whole_colors)
    if name.startswith("cloud.la"):
        import laspy

        assert np.array_equal(chunked, laspy.read(str(path)).xyz)  # laspy's own whole-file read
