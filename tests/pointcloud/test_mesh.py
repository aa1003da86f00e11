"""Meshes in: each format read to an even sample of its surfaces, broken files refused in one line, and a
mesh of a synthetic scene giving the rooms its point cloud gives."""

from __future__ import annotations

import json
import struct
import sys

import numpy as np
import pytest
import shapely

from frinet_cli.errors import FormatError, FrinetError
from frinet_cli.pointcloud.io import read_points
from frinet_cli.pointcloud.mesh import MeshSampling, read_mesh
from frinet_cli.pointcloud.open3d_lib import load_open3d, missing_library_reason

W, D, H = 5.0, 4.0, 2.5  # the box room, metres
CORNERS = np.array([[x, y, z] for z in (0.0, H) for y in (0.0, D) for x in (0.0, W)])
FACES = [  # the six sides as quads of corner indices
    (0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5),
]  # fmt: skip
TRIANGLES = np.array([t for a, b, c, d in FACES for t in ((a, b, c), (a, c, d))])
# red runs with x, green with y, blue with z: a linear colour, so the interpolated colour of a point is known
COLOURS = (CORNERS / [W, D, H]).astype(np.float32)


def write_obj(path, vertices, triangles, colours=None):
    rows = [f"v {x:.6f} {y:.6f} {z:.6f}" + ("" if colours is None else " {:.6f} {:.6f} {:.6f}".format(*colours[i]))
            for i, (x, y, z) in enumerate(vertices)]  # fmt: skip
    rows += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles]
    path.write_text("\n".join(rows) + "\n")
    return path


def write_off(path, vertices, triangles):
    rows = ["OFF", f"{len(vertices)} {len(triangles)} 0"]
    rows += [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices] + [f"3 {a} {b} {c}" for a, b, c in triangles]
    path.write_text("\n".join(rows) + "\n")
    return path


def write_stl(path, vertices, triangles):
    rows = ["solid room"]
    for tri in triangles:
        rows += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices[tri]]
        rows += ["endloop", "endfacet"]
    path.write_text("\n".join([*rows, "endsolid room"]) + "\n")
    return path


def write_ply_mesh(path, vertices, triangles, colours=None):
    """Binary PLY with a face element, as mesh exports write it."""
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")] + ([] if colours is None else [(c, "u1") for c in "rgb"])
    table = np.zeros(len(vertices), dtype=fields)
    table["x"], table["y"], table["z"] = vertices.T
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}"]
    header += [f"property float {a}" for a in "xyz"]
    if colours is not None:
        rgb = np.round(colours * 255).astype(np.uint8)
        table["r"], table["g"], table["b"] = rgb.T
        header += ["property uchar red", "property uchar green", "property uchar blue"]
    header += [f"element face {len(triangles)}", "property list uchar int vertex_indices", "end_header"]
    faces = np.zeros(len(triangles), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"], faces["i"] = 3, triangles
    path.write_bytes(("\n".join(header) + "\n").encode() + table.tobytes() + faces.tobytes())
    return path


def write_glb(path, vertices, triangles, colours=None, translation=None):
    """A one-mesh binary glTF 2.0 with positions, indices and (optionally) COLOR_0 and a node translation."""
    blobs = [np.asarray(vertices, np.float32).tobytes(), np.asarray(triangles, np.uint32).tobytes()]
    if colours is not None:
        blobs.append(np.asarray(colours, np.float32).tobytes())
    offsets = np.cumsum([0] + [len(b) for b in blobs])
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": len(vertices), "type": "VEC3",
         "min": np.min(vertices, axis=0).tolist(), "max": np.max(vertices, axis=0).tolist()},
        {"bufferView": 1, "componentType": 5125, "count": int(np.size(triangles)), "type": "SCALAR"},
    ]  # fmt: skip
    attributes = {"POSITION": 0}
    if colours is not None:
        accessors.append({"bufferView": 2, "componentType": 5126, "count": len(vertices), "type": "VEC3"})
        attributes["COLOR_0"] = 2
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0} | ({} if translation is None else {"translation": list(translation)})],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": 1}]}],
        "buffers": [{"byteLength": int(offsets[-1])}],
        "bufferViews": [{"buffer": 0, "byteOffset": int(o), "byteLength": len(b)} for o, b in zip(offsets, blobs)],
        "accessors": accessors,
    }  # fmt: skip
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary = b"".join(blobs)
    binary += b"\0" * (-len(binary) % 4)
    with open(path, "wb") as handle:
        handle.write(struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + 8 + len(binary)))
        handle.write(struct.pack("<I4s", len(text), b"JSON") + text)
        handle.write(struct.pack("<I4s", len(binary), b"BIN\0") + binary)
    return path


WRITERS = {
    "obj": lambda p: write_obj(p, CORNERS, TRIANGLES, COLOURS),
    "glb": lambda p: write_glb(p, CORNERS, TRIANGLES, COLOURS),
    "ply": lambda p: write_ply_mesh(p, CORNERS, TRIANGLES, COLOURS),
    "stl": lambda p: write_stl(p, CORNERS, TRIANGLES),
    "off": lambda p: write_off(p, CORNERS, TRIANGLES),
}
COLOURED = {"obj": 1e-5, "glb": 1e-5, "ply": 1 / 255}  # tolerance of each format's colours


def _side_counts(points: np.ndarray, tolerance: float) -> list[tuple[int, float]]:
    """(points on it, its area) for each side of the box room."""
    out = []
    for axis, size in ((0, W), (1, D), (2, H)):
        other = [a for a in range(3) if a != axis]
        area = float(np.prod([(W, D, H)[a] for a in other]))
        for level in (0.0, size):
            out.append((int(np.sum(np.abs(points[:, axis] - level) < tolerance)), area))
    return out


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_a_box_room_mesh_reads_to_even_points_on_its_sides(tmp_path, fmt):
    path = WRITERS[fmt](tmp_path / f"room.{fmt}")
    points, colours = read_points(path)
    density = MeshSampling().density
    tolerance = 1e-5 if fmt == "glb" or fmt == "ply" else 1e-6  # float32 vertices
    assert np.all(points >= -tolerance) and np.all(points <= np.array([W, D, H]) + tolerance)
    on_a_side = np.zeros(len(points), bool)
    for axis, size in ((0, W), (1, D), (2, H)):
        on_a_side |= (np.abs(points[:, axis]) < tolerance) | (np.abs(points[:, axis] - size) < tolerance)
    assert on_a_side.all()  # every point on the surface
    for count, area in _side_counts(points, tolerance):
        assert abs(count / area - density) <= 0.1 * density  # within 10 % of the stated density, side by side
    # evenly spread within a side too: the floor's four quarters hold a quarter each
    floor = points[np.abs(points[:, 2]) < tolerance]
    quarters = np.histogram2d(floor[:, 0], floor[:, 1], bins=2, range=[[0, W], [0, D]])[0]
    assert np.all(np.abs(quarters / len(floor) - 0.25) < 0.02)
    if fmt in COLOURED:
        assert colours is not None and colours.dtype == np.float32
        np.testing.assert_allclose(colours, points / [W, D, H], atol=COLOURED[fmt] + 1e-6)
    else:
        assert colours is None


def test_sampling_is_seeded_and_the_density_is_per_square_metre(tmp_path):
    metres = write_obj(tmp_path / "room.obj", CORNERS, TRIANGLES)
    millimetres = write_obj(tmp_path / "room_mm.obj", CORNERS * 1000, TRIANGLES)
    first, _ = read_mesh(metres)
    again, _ = read_mesh(metres)
    np.testing.assert_array_equal(first, again)
    other, _ = read_mesh(metres, sampling=MeshSampling(seed=1))
    assert not np.array_equal(first, other)
    surface = 2 * (W * D + W * H + D * H)
    thin, _ = read_mesh(metres, sampling=MeshSampling(density=200.0))
    assert abs(len(thin) / surface - 200.0) < 20.0
    in_mm, _ = read_mesh(millimetres)  # the units read from its size: the same number of points per m²
    assert abs(len(in_mm) - len(first)) < 0.01 * len(first)
    capped, _ = read_mesh(metres, sampling=MeshSampling(max_points=5000))
    assert abs(len(capped) - 5000) < 100


def test_a_gltf_node_transform_is_applied(tmp_path):
    path = write_glb(tmp_path / "moved.glb", CORNERS, TRIANGLES, translation=(10.0, -2.0, 0.0))
    points, _ = read_points(path)
    np.testing.assert_allclose(points.min(axis=0), [10.0, -2.0, 0.0], atol=1e-3)
    np.testing.assert_allclose(points.max(axis=0), [10.0 + W, -2.0 + D, H], atol=1e-3)


def test_a_ply_without_faces_stays_a_point_cloud(tmp_path):
    path = write_ply_mesh(tmp_path / "cloud.ply", CORNERS, TRIANGLES[:0])
    points, _ = read_points(path)
    np.testing.assert_allclose(points, CORNERS, atol=1e-6)  # its vertices, as before


BROKEN = {
    "empty obj": ("room.obj", b"# exported, but nothing in it\n", "no triangles could be read"),
    "obj without faces": ("room.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles could be read"),
    "face index out of range": ("room.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "no valid triangles"),
    "glb garbage": ("room.glb", b"glTF\x02\x00\x00\x00garbage", "no triangles could be read"),
    "gltf not json": ("room.gltf", b"{ this is not json", "no triangles could be read"),
    "stl cut short": ("room.stl", b"solid room\nfacet normal 0 0 0\nouter loop\nvertex 0 0", "no triangles"),
    "off cut short": ("room.off", b"OFF\n8 12 0\n0 0 0\n1 0 0\n", "triangles"),
    "zero-area triangles": ("room.off", b"OFF\n3 1 0\n0 0 0\n1 1 1\n2 2 2\n3 0 1 2\n", "no area"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_mesh_files_are_refused_in_one_line(tmp_path, case):
    name, content, reason = BROKEN[case]
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(FormatError, match=reason) as info:
        read_points(path)
    assert info.value.path == str(path) and "\n" not in str(info.value)


def test_a_truncated_ply_mesh_is_refused(tmp_path):
    path = write_ply_mesh(tmp_path / "room.ply", CORNERS, TRIANGLES)
    path.write_bytes(path.read_bytes()[:-30])  # the last faces cut off: Open3D keeps the rest, silently
    with pytest.raises(FormatError, match="truncated PLY"):
        read_points(path)


def test_an_empty_mesh_file_is_refused(tmp_path):
    (tmp_path / "room.glb").write_bytes(b"")
    with pytest.raises(FormatError, match="scan is empty"):
        read_points(tmp_path / "room.glb")


def test_a_missing_system_library_is_named_with_its_package(monkeypatch):
    reason = missing_library_reason("libusb-1.0.so.0: cannot open shared object file: No such file or directory")
    assert "libusb-1.0.so.0" in reason and "apt-get install libusb-1.0-0" in reason

    class Refuse:
        def find_spec(self, name, path=None, target=None):
            if name == "open3d":
                raise ImportError("libGL.so.1: cannot open shared object file: No such file or directory")
            return None

    monkeypatch.delitem(sys.modules, "open3d", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Refuse(), *sys.meta_path])
    with pytest.raises(FrinetError, match="libGL.so.1.*apt-get install libgl1"):
        load_open3d()


def _usd_box(path):
    pytest.importorskip("pxr")
    from pxr import Gf, Usd, UsdGeom, UsdUtils

    stage = Usd.Stage.CreateNew(str(path.with_suffix(".usda")))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)  # centimetres, stated
    mesh = UsdGeom.Mesh.Define(stage, "/room")
    mesh.GetPointsAttr().Set([Gf.Vec3f(*(100 * p).tolist()) for p in CORNERS])
    mesh.GetFaceVertexCountsAttr().Set([4] * len(FACES))
    mesh.GetFaceVertexIndicesAttr().Set([i for face in FACES for i in face])
    stage.GetRootLayer().Save()
    assert UsdUtils.CreateNewUsdzPackage(str(path.with_suffix(".usda")), str(path))
    return path


def test_a_usdz_reads_in_metres_from_its_stated_units(tmp_path):
    path = _usd_box(tmp_path / "room.usdz")
    points, colours = read_points(path)
    assert colours is None
    assert np.all(points >= -1e-6) and np.all(points <= np.array([W, D, H]) + 1e-6)
    for count, area in _side_counts(points, 1e-5):
        assert abs(count / area - MeshSampling().density) <= 0.1 * MeshSampling().density


def test_without_usd_core_a_usdz_says_what_to_do(tmp_path, monkeypatch):
    path = tmp_path / "room.usdz"
    path.write_bytes(b"PK\x03\x04 not really")
    monkeypatch.setitem(sys.modules, "pxr", None)  # as if usd-core were not installed
    with pytest.raises(FormatError, match="pip install usd-core, or export the scan from the app as OBJ, GLB or PLY"):
        read_points(path)


# --- a mesh export of a synthetic scene gives the rooms of the scene's point cloud ---------------------------


@pytest.fixture(scope="module")
def scene_plans(tmp_path_factory):
    """The rooms predicted from a synthetic two-room scene's scan and from its surfaces' mesh, in OBJ, GLB
    and PLY: walls, window panes and reveals as rectangles, floors and ceilings triangulated, in the scan's
    frame. No furniture: a mesh and a scan of the same furniture see different sides of it."""
    from frinet_cli.inference import Predictor
    from frinet_cli.inference.pipeline import PredictOptions, predict_file
    from frinet_cli.synth import surfaces as sf
    from frinet_cli.synth.layout import LayoutConfig, generate_layout
    from frinet_cli.synth.ply import write_ply
    from frinet_cli.synth.scan import ScanConfig, synthesize_scan
    from frinet_cli.synth.scene import MissingWalls, Style, scene_flats, scene_rectangles

    folder = tmp_path_factory.mktemp("mesh_scene")
    layout = generate_layout(np.random.default_rng(3), LayoutConfig(min_rooms=2, max_rooms=2, non_axis_fraction=0.0))
    config = ScanConfig(
        points=80_000, clutter="none", missing_wall_probability=0.0, holes=(0, 0), window_spill_probability=0.0,
        outlier_fraction=(0.0, 0.0), ceiling_missing_probability=0.0,
    )  # fmt: skip
    scan = synthesize_scan(layout, config, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    style = Style(rng, layout)
    rects = scene_rectangles(rng, layout, [], style, MissingWalls(0.0))
    vertices, triangles = [], []
    for origin, u, v, kind in zip(rects.origin, rects.u, rects.v, rects.kind):
        if kind in (sf.WALL, sf.REVEAL, sf.GLASS):
            n = len(vertices)
            vertices += [origin, origin + u, origin + u + v, origin + v]
            triangles += [(n, n + 1, n + 2), (n, n + 2, n + 3)]
    for flat in scene_flats(layout, style, 1.0, 1.0):
        for piece in shapely.get_parts(shapely.constrained_delaunay_triangles(flat.polygon)):
            n = len(vertices)
            vertices += [(x, y, flat.z) for x, y in np.asarray(piece.exterior.coords)[:3]]
            triangles.append((n, n + 1, n + 2))
    vertices = np.asarray(vertices, dtype=np.float64)
    c, s = np.cos(scan.yaw), np.sin(scan.yaw)
    vertices = np.c_[c * vertices[:, 0] - s * vertices[:, 1], s * vertices[:, 0] + c * vertices[:, 1], vertices[:, 2]]
    vertices += scan.translation
    triangles = np.asarray(triangles)
    sources = {
        "scan": write_ply(folder / "scan.ply", scan.points, scan.colors),
        "obj": write_obj(folder / "scene.obj", vertices, triangles),
        "glb": write_glb(folder / "scene.glb", vertices, triangles),
        "ply": write_ply_mesh(folder / "scene.ply", vertices, triangles),
    }
    predictor = Predictor.from_checkpoint(None, "cpu")
    options = PredictOptions(device="cpu")
    results = {
        name: predict_file(path, [folder / f"{name}.geojson"], None, options, predictor)
        for name, path in sources.items()
    }
    return results


@pytest.mark.parametrize("fmt", ["obj", "glb", "ply"])
def test_a_mesh_of_a_scene_gives_the_rooms_of_its_scan(scene_plans, fmt):
    scanned = [room.polygon for room in scene_plans["scan"].prediction.floorplan.rooms]
    meshed = [room.polygon for room in scene_plans[fmt].prediction.floorplan.rooms]
    assert len(scanned) == len(meshed) == 2
    assert not scene_plans[fmt].warnings
    for room in scanned:
        assert min(room.hausdorff_distance(other) for other in meshed) <= 0.02
    for name in ("scan", fmt):  # the check without ground truth finds both plans whole (core.coverage)
        plan = scene_plans[name].prediction.floorplan
        assert plan.provenance["check"]["floor_covered"] >= 0.97 and all(room.scanned for room in plan.rooms)
