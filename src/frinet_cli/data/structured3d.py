"""Structured3D: raw ``annotation_3d.json`` room polygons, and the official splits.

A room is a ``semantics`` entry (its ``type`` is one of the 16 room types, ``door``, ``window`` or
``outwall``) whose member planes include a ``floor`` plane. That plane's lines (``planeLineMatrix``
row) each join two junctions (``lineJunctionMatrix`` row); chaining the pairs gives the floor polygon,
in millimetres. As RoomFormer does, the first closed loop is the room; a door or window floor (a thin
rectangle) becomes the segment joining the midpoints of its two short sides.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from shapely import Polygon

from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.transform import ImageTransform
from frinet_cli.data.categories import ROOM_TYPES, room_category_id
from frinet_cli.data.coco import CocoImage
from frinet_cli.errors import FormatError
from frinet_cli.jsonfile import read_json

MM_PER_M = 1000.0


def structured3d_split(scene_id: int) -> str:
    """The official split of a scene: 0-2999 train, 3000-3249 val, 3250-3499 test."""
    return "train" if scene_id < 3000 else ("val" if scene_id < 3250 else "test")


@dataclass
class Structured3DRoom:
    label: str
    category_id: int
    polygon: np.ndarray  # (k, 2) metres, the annotation's vertex order


@dataclass
class Structured3DAnnotation:
    rooms: list[Structured3DRoom]
    doors: list[np.ndarray]  # (2, 2) metres
    windows: list[np.ndarray]
    skipped: list[str] = field(default_factory=list)  # why some semantics gave no polygon

    def to_floorplan(self) -> Floorplan:
        """The rooms as a :class:`Floorplan` in metres (self-crossing rooms repaired to their largest part)."""
        rooms = []
        for i, room in enumerate(self.rooms):
            polygon = Polygon(room.polygon)
            if not polygon.is_valid:
                polygon = _largest_part(polygon.buffer(0))
            if polygon is not None and not polygon.is_empty:
                rooms.append(Room(polygon, id=i, label=room.label))
        return Floorplan(rooms, provenance={"source": "structured3d annotation_3d.json"})

    def to_coco_image(self, transform: ImageTransform, image_id: int, file_name: str | None = None) -> CocoImage:
        """The annotation in the pixels of an image whose ``transform`` maps these metres to pixels."""
        return CocoImage(
            image_id=image_id,
            file_name=file_name or f"{image_id:05d}.png",
            width=transform.width,
            height=transform.height,
            rooms=[transform.world_to_pixel(r.polygon) for r in self.rooms],
            categories=[r.category_id for r in self.rooms],
            doors=[transform.world_to_pixel(d) for d in self.doors],
            windows=[transform.world_to_pixel(w) for w in self.windows],
        )


def read_annotation_3d(path: str | Path) -> Structured3DAnnotation:
    """Room polygons (metres), doors and windows of one scene's ``annotation_3d.json``."""
    path = Path(path)
    data = read_json(path, "annotation file")
    if not isinstance(data, dict):
        raise FormatError("not a Structured3D annotation: the top level must be an object", path)
    for key in ("junctions", "planes", "semantics", "planeLineMatrix", "lineJunctionMatrix"):
        if not isinstance(data.get(key), list):
            raise FormatError(f"not a Structured3D annotation: no '{key}' list", path)
    try:
        junctions = np.array([j["coordinate"] for j in data["junctions"]], dtype=np.float64).reshape(-1, 3)
        plane_types = [p["type"] for p in data["planes"]]
        plane_lines = np.asarray(data["planeLineMatrix"], dtype=np.int64)
        line_junctions = np.asarray(data["lineJunctionMatrix"], dtype=np.int64)
    except KeyError as exc:
        raise FormatError(f"malformed junctions or planes (an entry has no {str(exc.args[0])[:30]!r})", path) from None
    except (TypeError, ValueError):
        raise FormatError("malformed junctions, planes or matrices (entries of the wrong type)", path) from None
    n_lines = len(data["lines"]) if isinstance(data.get("lines"), list) else line_junctions.shape[0]
    if plane_lines.ndim != 2 or plane_lines.shape != (len(plane_types), n_lines):
        expected = (len(plane_types), n_lines)
        raise FormatError(f"planeLineMatrix is {plane_lines.shape}, expected planes x lines = {expected}", path)
    if line_junctions.ndim != 2 or line_junctions.shape != (n_lines, len(junctions)):
        expected = (n_lines, len(junctions))
        raise FormatError(f"lineJunctionMatrix is {line_junctions.shape}, expected lines x junctions {expected}", path)

    annotation = Structured3DAnnotation([], [], [])
    for index, semantic in enumerate(data["semantics"]):
        if not isinstance(semantic, dict) or not isinstance(semantic.get("planeID"), list):
            raise FormatError(f"semantics[{index}] needs a 'type' and a 'planeID' list", path)
        kind = semantic.get("type")
        if kind == "outwall":
            continue
        if kind not in ROOM_TYPES and kind not in ("door", "window"):
            raise FormatError(f"semantics[{index}] has unknown type {kind!r}", path)
        for plane_id in semantic["planeID"]:
            if not isinstance(plane_id, int) or not 0 <= plane_id < len(plane_types):
                raise FormatError(
                    f"semantics[{index}] refers to plane {plane_id!r}, not among the {len(plane_types)} planes", path
                )
            if plane_types[plane_id] != "floor":
                continue
            pairs = [np.nonzero(line_junctions[line])[0].tolist() for line in np.nonzero(plane_lines[plane_id])[0]]
            if any(len(p) != 2 for p in pairs):
                raise FormatError(f"plane {plane_id}: a line does not join exactly two junctions", path)
            loop = _first_loop(pairs)
            if loop is None:
                annotation.skipped.append(f"semantic {semantic.get('ID', index)} ({kind}): floor lines do not close")
                continue
            xy = junctions[loop, :2] / MM_PER_M
            if kind in ("door", "window"):
                (annotation.doors if kind == "door" else annotation.windows).append(_centre_line(xy))
            else:
                annotation.rooms.append(Structured3DRoom(kind, room_category_id(kind), xy))
    return annotation


def _first_loop(pairs: list[list[int]]) -> list[int] | None:
    """Chain junction pairs into loops and return the first closed one (RoomFormer keeps the first)."""
    remaining = [tuple(p) for p in pairs]
    while remaining:
        start, current = remaining.pop(0)
        loop = [start, current]
        while True:
            k = next((i for i, (a, b) in enumerate(remaining) if current in (a, b)), None)
            if k is None:
                break  # an open chain: try the next loop
            a, b = remaining.pop(k)
            current = b if a == current else a
            if current == start:
                if len(loop) >= 3:
                    return loop
                break
            loop.append(current)
    return None


def _centre_line(corners: np.ndarray) -> np.ndarray:
    """A thin rectangle -> the segment joining the midpoints of its two short sides."""
    if len(corners) != 4:
        corners = np.asarray(Polygon(corners).minimum_rotated_rectangle.exterior.coords)[:4]
    mids = (corners + np.roll(corners, -1, axis=0)) / 2  # midpoints of sides 01, 12, 23, 30
    if np.sum((mids[0] - mids[2]) ** 2) > np.sum((mids[1] - mids[3]) ** 2):
        return np.stack([mids[0], mids[2]])
    return np.stack([mids[1], mids[3]])


def _largest_part(geometry) -> Polygon | None:
    if isinstance(geometry, Polygon):
        return geometry
    parts = [g for g in getattr(geometry, "geoms", []) if isinstance(g, Polygon)]
    return max(parts, key=lambda g: g.area) if parts else None
