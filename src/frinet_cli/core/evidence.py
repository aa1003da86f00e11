"""What the scan itself says about the plan, kept beside the model's input: the contract between the
preprocess (or an image-only reader) and the fitting stage.

* **Wall faces**: each scanned face of a wall as a segment in world metres (the scan's frame), with the
  unit normal that points into the space it was seen from. A wall seen from both rooms has two faces,
  one per room, a wall thickness apart; a room's edge belongs on the face that looks into it.
* **Hidden wall faces**: the faces of walls found only as the strip they hide in the floor and the
  ceiling (:mod:`frinet_cli.pointcloud.wall_strips`), as wall faces with no points of their own. Many
  lie on a scanned face too; the fitting keeps those that no scanned face runs along.
* **Free space**: image pixels where the floor was seen.
* **Footprint**: image pixels inside the building: floor and ceiling both seen (gaps closed, holes filled).
  Points seen through windows or on a landing outside have no ceiling above them and fall outside it.
* **Seen**: image pixels where anything at all was scanned. Outside the footprint, a seen pixel is known
  to lie outside the building; an unseen one is merely unknown (a scanner's shadow, an unvisited corner).
* **Openings**: the doors and windows measured in the wall faces (:mod:`frinet_cli.core.openings`).

Everything is plain arrays so that a ``.frinet.npz`` stays loadable with ``allow_pickle=False``.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path
from frinet_cli.core.openings import Opening, openings_from_array, openings_to_array
from frinet_cli.errors import FormatError

FACE_COLUMNS = ("x0", "y0", "x1", "y1", "nx", "ny", "z_min", "z_max", "points")
NPZ_KEYS = {"faces": "evidence_faces", "free": "evidence_free", "footprint": "evidence_footprint"}
SEEN_KEY = "evidence_seen"  # optional, as openings
OPENINGS_KEY = "evidence_openings"  # optional: files written before openings were detected lack it
HIDDEN_KEY = "evidence_hidden_faces"  # optional, as openings


@dataclass(frozen=True)
class WallFace:
    """A vertical wall face seen from one side, as a segment in world metres."""

    start: tuple[float, float]
    end: tuple[float, float]
    normal: tuple[float, float]  # unit, horizontal, pointing into the free space the face was seen from
    z_min: float = 0.0
    z_max: float = 0.0
    points: int = 0  # supporting points (analysis voxels, or wall pixels for image evidence)

    @property
    def length(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def offset(self) -> float:
        """``normal . p + offset = 0`` on the face."""
        return -float(self.normal[0] * self.start[0] + self.normal[1] * self.start[1])

    @property
    def direction(self) -> np.ndarray:
        return np.array([-self.normal[1], self.normal[0]])

    def row(self) -> list[float]:
        return [*self.start, *self.end, *self.normal, self.z_min, self.z_max, float(self.points)]

    @classmethod
    def from_row(cls, row) -> WallFace:
        x0, y0, x1, y1, nx, ny, z_min, z_max, points = (float(v) for v in row)
        return cls((x0, y0), (x1, y1), (nx, ny), z_min, z_max, int(points))


@dataclass
class SceneEvidence:
    """Wall faces (world metres) plus the free-space and footprint masks (pixels of the model image)."""

    faces: list[WallFace]
    free: np.ndarray  # (H, W) bool
    footprint: np.ndarray  # (H, W) bool
    source: str = "scan"  # "scan": metric wall planes; "image": walls found in the density/height images
    notes: list[str] = field(default_factory=list)
    openings: list[Opening] = field(default_factory=list)
    seen: np.ndarray | None = None  # (H, W) bool; None: unknown everywhere outside the footprint
    hidden_faces: list[WallFace] = field(default_factory=list)

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {
            NPZ_KEYS["faces"]: _face_array(self.faces),
            HIDDEN_KEY: _face_array(self.hidden_faces),
            NPZ_KEYS["free"]: self.free.astype(np.uint8),
            NPZ_KEYS["footprint"]: self.footprint.astype(np.uint8),
            "evidence_source": np.array(self.source),
            OPENINGS_KEY: openings_to_array(self.openings),
        } | ({SEEN_KEY: self.seen.astype(np.uint8)} if self.seen is not None else {})

    @classmethod
    def from_arrays(cls, arrays, shape: tuple[int, int]) -> SceneEvidence | None:
        """The evidence stored by :meth:`to_arrays`; None when the file predates it."""
        if not all(key in arrays for key in NPZ_KEYS.values()):
            return None
        faces = _checked_faces(arrays[NPZ_KEYS["faces"]])
        hidden = _checked_faces(arrays[HIDDEN_KEY]) if HIDDEN_KEY in arrays else np.zeros((0, len(FACE_COLUMNS)))
        free = np.asarray(arrays[NPZ_KEYS["free"]]).astype(bool)
        footprint = np.asarray(arrays[NPZ_KEYS["footprint"]]).astype(bool)
        if free.shape != shape or footprint.shape != shape:
            raise FormatError(f"evidence masks {free.shape}/{footprint.shape} do not match the image {shape}")
        source = str(arrays["evidence_source"]) if "evidence_source" in arrays else "scan"
        seen = np.asarray(arrays[SEEN_KEY]).astype(bool) if SEEN_KEY in arrays else None
        if seen is not None and seen.shape != shape:
            raise FormatError(f"evidence mask {seen.shape} does not match the image {shape}")
        try:
            openings = openings_from_array(arrays[OPENINGS_KEY]) if OPENINGS_KEY in arrays else []
        except ValueError as exc:
            raise FormatError(str(exc)) from None
        return cls([WallFace.from_row(r) for r in faces], free, footprint, source, openings=openings, seen=seen,
                   hidden_faces=[WallFace.from_row(r) for r in hidden])


def _face_array(faces: list[WallFace]) -> np.ndarray:
    return np.array([f.row() for f in faces], dtype=np.float64).reshape(-1, len(FACE_COLUMNS))


def _checked_faces(value) -> np.ndarray:
    faces = np.asarray(value, dtype=np.float64)
    if faces.ndim != 2 or faces.shape[1] != len(FACE_COLUMNS) or not np.isfinite(faces).all():
        raise FormatError(f"wall faces must be a finite (K, {len(FACE_COLUMNS)}) array, got {faces.shape}")
    return faces


def write_evidence(path: str | Path, evidence: SceneEvidence) -> Path:
    """Evidence alone as a plain ``.npz`` (the evidence arrays of a ``.frinet.npz``), written atomically."""
    path = Path(path)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **evidence.to_arrays())
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getvalue())
    return path


def read_evidence(path: str | Path, shape: tuple[int, int]) -> SceneEvidence | None:
    """What :func:`write_evidence` wrote, for an image of ``shape`` (H, W); None when there is no file."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            return SceneEvidence.from_arrays({key: data[key] for key in data.files}, shape)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise FormatError(f"not a readable evidence file ({exc.__class__.__name__})", path) from None
