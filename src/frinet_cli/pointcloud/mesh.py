"""Meshes (the usual export of phone scanning apps) read as an even sample of their surfaces.

A mesh's vertices are not a sample of its surfaces: a flat wall is two triangles and four vertices,
a chair a thousand. So each triangle gets points in proportion to its area, at ``MeshSampling.density``
points per square metre, uniformly inside it, with colours interpolated from the vertex colours where
the file has them (a texture is not sampled). The draw is seeded: the same file gives the same points.

Readers: Open3D's ``read_triangle_mesh`` for OBJ, glTF/GLB, PLY with faces, STL and OFF; USD / USDZ
(Apple RoomPlan's export) through ``usd-core`` when it is installed (157 MB, so not a dependency).
Points come back in the file's own units and axes, as the point-cloud readers' do (a USD file that states
its units: in metres); the density is per square metre of the units
:func:`~frinet_cli.pointcloud.units.decide_units` reads from the mesh's size (or ``MeshSampling.units``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frinet_cli.errors import ConfigError, FormatError
from frinet_cli.pointcloud.open3d_lib import load_open3d
from frinet_cli.pointcloud.ply import read_ply_header
from frinet_cli.pointcloud.units import UNIT_SCALES, decide_units

OPEN3D_MESH_EXTENSIONS = (".obj", ".glb", ".gltf", ".stl", ".off")
USD_EXTENSIONS = (".usdz", ".usd", ".usda", ".usdc")
MESH_EXTENSIONS = (*OPEN3D_MESH_EXTENSIONS, *USD_EXTENSIONS)  # and a PLY that has faces


@dataclass(frozen=True)
class MeshSampling:
    """How a mesh becomes points."""

    # points per square metre of surface: the laser scans in shared/realscans hold about 1,000 per m² of
    # their room's surfaces, the synthetic scans 360-2,000 (200,000 points per flat)
    density: float = 1000.0
    seed: int = 0
    units: str = "auto"  # of the file, for the density only: "m" | "cm" | "mm" | "auto" (from its size)
    max_points: int = 5_000_000  # a larger mesh is sampled more thinly, to this many points

    def validate(self) -> MeshSampling:
        if not self.density > 0:
            raise ConfigError(f"mesh sampling density must be positive, got {self.density}")
        if self.units not in (*UNIT_SCALES, "auto"):
            raise ConfigError(f"mesh units must be one of {', '.join([*UNIT_SCALES, 'auto'])}, got {self.units!r}")
        if self.max_points < 1:
            raise ConfigError(f"max_points must be at least 1, got {self.max_points}")
        return self


@dataclass
class TriangleMesh:
    vertices: np.ndarray  # (V, 3) float64, file units
    triangles: np.ndarray  # (T, 3) int64 into vertices
    colors: np.ndarray | None = None  # (V, 3) float32 in [0, 1]


def is_mesh_ply(path: Path) -> bool:
    """A PLY whose header declares faces: a mesh, to be sampled, not a point cloud."""
    return any(e.name == "face" and e.count > 0 for e in read_ply_header(path).elements)


def read_mesh(
    path: str | Path, with_colors: bool = True, sampling: MeshSampling = MeshSampling()
) -> tuple[np.ndarray, np.ndarray | None]:
    """Points (N, 3) float64 sampled evenly over the mesh's surfaces and, when the file has vertex
    colours and ``with_colors``, their colours (N, 3) float32 in [0, 1]."""
    sampling = sampling.validate()
    path = Path(path)
    mesh = read_triangles(path)
    scale = _metres_per_unit(mesh.vertices, sampling.units)
    area = triangle_areas(mesh.vertices, mesh.triangles) * scale**2
    total = float(area.sum())
    if not total > 0:
        raise FormatError("the mesh's triangles have no area", path)
    density = min(sampling.density, sampling.max_points / total)
    colors = mesh.colors if with_colors else None
    return sample_triangles(mesh.vertices, mesh.triangles, area * density, np.random.default_rng(sampling.seed), colors)


def read_triangles(path: Path) -> TriangleMesh:
    """The triangles of a mesh file, with non-finite and out-of-range ones dropped."""
    suffix = path.suffix.lower()
    mesh = _read_usd(path) if suffix in USD_EXTENSIONS else _read_open3d(path)
    finite = np.isfinite(mesh.vertices).all(axis=1)
    triangles = mesh.triangles
    valid = ((triangles >= 0) & (triangles < len(mesh.vertices))).all(axis=1)
    triangles = triangles[valid]
    triangles = triangles[finite[triangles].all(axis=1)]
    if len(triangles) == 0:
        if len(mesh.vertices):
            raise FormatError("the mesh has vertices but no valid triangles (a truncated file?)", path)
        raise FormatError(f"no triangles could be read (not a valid {suffix} file, or one without faces?)", path)
    return TriangleMesh(mesh.vertices, triangles, mesh.colors)


def triangle_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_triangles(
    vertices: np.ndarray, triangles: np.ndarray, expected: np.ndarray, rng: np.random.Generator,
    colors: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:  # fmt: skip
    """``expected[i]`` points on average in triangle ``i``, rounded up or down at random (so small
    triangles get their share), each uniform inside its triangle."""
    counts = np.floor(expected + rng.random(len(expected))).astype(np.int64)
    index = np.repeat(np.arange(len(triangles)), counts)
    root = np.sqrt(rng.random(len(index)))
    second = rng.random(len(index))
    weights = np.stack([1.0 - root, root * (1.0 - second), root * second], axis=1)
    corners = triangles[index]
    points = sum(weights[:, k : k + 1] * vertices[corners[:, k]] for k in range(3))
    sampled_colors = None
    if colors is not None:
        sampled_colors = sum(weights[:, k : k + 1] * colors[corners[:, k]] for k in range(3)).astype(np.float32)
    return np.ascontiguousarray(points, dtype=np.float64), sampled_colors


def _metres_per_unit(vertices: np.ndarray, units: str) -> float:
    # the size rule is the preprocess's own; candidate units are a factor of 10 apart, so which axis
    # is up (unknown here) does not change the choice for an interior
    return decide_units(vertices, units).scale


def _read_open3d(path: Path) -> TriangleMesh:
    o3d = load_open3d()
    suffix = path.suffix.lower()
    promised = _ply_face_count(path) if suffix == ".ply" else None
    mesh = o3d.io.read_triangle_mesh(str(path))  # an unreadable file gives an empty mesh, not an exception
    vertices = np.asarray(mesh.vertices, dtype=np.float64).copy()
    triangles = np.asarray(mesh.triangles, dtype=np.int64).copy()
    if promised is not None and 0 < len(triangles) < promised:
        # Open3D keeps the faces read before a truncated PLY ends, with only a warning
        read = len(triangles)
        raise FormatError(f"truncated PLY: the header promises {promised} faces but {read} could be read", path)
    colors = np.asarray(mesh.vertex_colors, dtype=np.float32).copy() if mesh.has_vertex_colors() else None
    return TriangleMesh(vertices, triangles, colors)


def _ply_face_count(path: Path) -> int:
    return sum(e.count for e in read_ply_header(path).elements if e.name == "face")


def _read_usd(path: Path) -> TriangleMesh:
    try:
        from pxr import Usd, UsdGeom
    except ImportError:
        raise FormatError(
            "reading USD/USDZ needs the usd-core package (157 MB, not installed by default): "
            "pip install usd-core, or export the scan from the app as OBJ, GLB or PLY",
            path,
        ) from None
    try:
        stage = Usd.Stage.Open(str(path))
    except Exception:  # pxr raises its own Tf.ErrorException, which is not importable by name
        stage = None
    if stage is None:
        raise FormatError(f"not a readable {path.suffix.lower()} file", path)
    vertices, triangles, colors, offset = [], [], [], 0
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        mesh = UsdGeom.Mesh(prim)
        points = np.asarray(mesh.GetPointsAttr().Get() or [], dtype=np.float64).reshape(-1, 3)
        counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get() or [], dtype=np.int64)
        indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get() or [], dtype=np.int64)
        if len(points) == 0 or len(counts) == 0 or counts.sum() != len(indices):
            continue
        matrix = np.asarray(mesh.ComputeLocalToWorldTransform(Usd.TimeCode.Default()), dtype=np.float64)
        points = points @ matrix[:3, :3] + matrix[3, :3]  # USD matrices act on row vectors
        vertices.append(points)
        triangles.append(_fan(counts, indices) + offset)
        colors.append(_display_color(mesh, len(points)))
        offset += len(points)
    if not vertices:
        return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    # units stated in the file go on as metres (the size rule need not guess them); unstated, USD's
    # fallback is centimetres, which RoomPlan-style exports in metres would contradict: leave those as they are
    stated = stage.HasAuthoredMetadata("metersPerUnit") and UsdGeom.GetStageMetersPerUnit(stage) > 0
    merged = np.concatenate(vertices) * (UsdGeom.GetStageMetersPerUnit(stage) if stated else 1.0)
    color = np.concatenate(colors) if all(c is not None for c in colors) else None
    return TriangleMesh(merged, np.concatenate(triangles), color)


def _fan(counts: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Polygons (``counts`` corners each, listed in ``indices``) as triangle fans."""
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rows = [
        np.stack([np.full(n - 2, indices[s]), indices[s + 1 : s + n - 1], indices[s + 2 : s + n]], axis=1)
        for s, n in zip(starts, counts)
        if n >= 3
    ]
    return np.concatenate(rows) if rows else np.zeros((0, 3), dtype=np.int64)


def _display_color(mesh, n_points: int) -> np.ndarray | None:
    from pxr import UsdGeom

    primvar = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("displayColor")
    if not primvar or primvar.GetInterpolation() not in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.varying):
        return None
    values = np.asarray(primvar.ComputeFlattened() or [], dtype=np.float32).reshape(-1, 3)
    return np.clip(values, 0.0, 1.0) if len(values) == n_points else None
