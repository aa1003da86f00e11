"""Structured3D ground truth: MonteFloor's GT pack, read as the official ``S3DLoader`` reads it (docs/architecture.md).

``montefloor_data/<split>/scene_NNNNN/annotation_3d.json`` (+ ``density.png``, used for its size and as
the report background). Every floor plane of a semantic becomes a polygon (the first loop of its chained
lines); the building outline comes from the floor-level lines of the ``outwall`` planes minus the lines
shared with doors and windows; the ignore mask is the filled outline minus the GT rooms dilated by 2 px.
Scenes are found by folder name, not by position in a sorted list, so a missing folder cannot shift every
later scene onto the wrong GT (the official loader's positional mapping would).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.errors import FormatError, InputError
from frinet_cli.evaluation.groundtruth import (
    CANVAS,
    STRUCTURED3D_DATA_HELP,
    GroundTruthScene,
    image_shape,
    scene_id_from_name,
)
from frinet_cli.evaluation.protocol import Protocol, prepare_ground_truth
from frinet_cli.evaluation.raster import dilate, fill_polygon
from frinet_cli.jsonfile import read_json

NON_ROOM_TYPES = frozenset({"outwall", "door", "window"})
SPLIT_RANGES = {"train": range(0, 3000), "val": range(3000, 3250), "test": range(3250, 3500)}


def chain_lines(pairs: np.ndarray) -> list[list[int]]:
    """Loops of junction ids from unordered junction pairs, as the official ``convert_lines_to_vertices``.

    It starts from the first remaining pair, repeatedly follows the first pair that contains the last
    junction (removing every pair that contains it), and closes a loop when it comes back to a junction
    already in it. An open chain is a broken annotation.
    """
    lines = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    loops, loop = [], None
    while len(lines):
        if loop is None:
            loop = lines[0].tolist()
            lines = lines[1:]
        rows, cols = np.nonzero(lines == loop[-1])
        if len(rows) == 0:
            raise FormatError(f"the lines of a plane do not close into a loop (open at junction {loop[-1]})")
        vertex = int(lines[rows[0], 1 - cols[0]])
        lines = np.delete(lines, rows, axis=0)
        if vertex in loop:
            loops.append(loop)
            loop = None
        else:
            loop.append(vertex)
    return loops


def parse_structured3d_annotation(annos: dict) -> list[tuple[str, np.ndarray]]:
    """``(type, (k, 2) pixel polygon)`` for every floor plane and, last, the ``outwall`` outline."""
    try:
        junctions = np.array([j["coordinate"] for j in annos["junctions"]], dtype=np.float64).reshape(-1, 3)
        plane_lines = np.asarray(annos["planeLineMatrix"], dtype=bool)
        line_junctions = np.asarray(annos["lineJunctionMatrix"], dtype=bool)
        planes, semantics = annos["planes"], annos["semantics"]
        floor_planes, outwall_planes = [], None
        for semantic in semantics:
            for plane_id in semantic["planeID"]:
                if planes[plane_id]["type"] == "floor":
                    floor_planes.append((plane_id, semantic["type"]))
            if semantic["type"] == "outwall":
                outwall_planes = semantic["planeID"]  # the last outwall semantic, as in the original
        holes = set()
        for semantic in semantics:
            if semantic["type"] in ("window", "door"):
                for plane_id in semantic["planeID"]:
                    holes.update(np.nonzero(plane_lines[plane_id])[0].tolist())
    except KeyError as exc:
        raise FormatError(f"not a Structured3D annotation_3d.json (no {str(exc.args[0])[:30]!r})") from None
    except (IndexError, TypeError, ValueError):
        raise FormatError("not a Structured3D annotation_3d.json (entries of the wrong type or out of range)") from None

    def pairs_of(line_ids) -> np.ndarray:
        rows = [np.nonzero(line_junctions[i])[0] for i in line_ids]
        if any(len(r) != 2 for r in rows):
            raise FormatError("a line does not join exactly two junctions")
        return np.array(rows, dtype=np.int64).reshape(-1, 2)

    polygons = []
    for plane_id, kind in floor_planes:
        loops = chain_lines(pairs_of(np.nonzero(plane_lines[plane_id])[0]))
        if not loops:
            raise FormatError(f"floor plane {plane_id} has no closed loop")
        polygons.append((kind, junctions[loops[0], :2]))
    if outwall_planes is not None:
        on_floor = set(np.nonzero(np.isclose(junctions[:, 2], 0))[0].tolist())
        floor_lines = []
        for plane_id in outwall_planes:
            line_ids = [i for i in np.nonzero(plane_lines[plane_id])[0] if i not in holes]
            for a, b in pairs_of(line_ids).tolist():
                if a in on_floor and b in on_floor:
                    floor_lines.append((a, b))
        loops = chain_lines(np.array(floor_lines, dtype=np.int64))
        if loops:
            polygons.append(("outwall", junctions[loops[0], :2]))
    return polygons


def wall_ignore_mask(
    rooms: list[np.ndarray], outline: list[np.ndarray], protocol: Protocol, shape: tuple[int, int]
) -> np.ndarray:
    """Filled outline minus the GT rooms dilated with a 5 x 5 square: the wall pixels the IoU ignores."""
    room_map = np.zeros(shape, dtype=bool)
    for poly in prepare_ground_truth(rooms, protocol)[0]:
        room_map |= fill_polygon(poly, shape)
    room_map = dilate(room_map, 5)
    wall_map = np.zeros(shape, dtype=bool)
    for poly in prepare_ground_truth(outline, protocol)[0]:
        wall_map |= fill_polygon(poly, shape)
    return wall_map & ~room_map


class MonteFloorGroundTruth:
    """``montefloor_data/<split>/scene_NNNNN/`` folders (also found below ``DIR/montefloor_data``)."""

    def __init__(self, root: str | Path, split: str, protocol: Protocol):
        self.protocol, self.split = protocol, split
        root = Path(root)
        candidates = [root, root / "montefloor_data", root / "s3d_floorplan_eval" / "montefloor_data"]
        found = next((c for c in candidates if (c / split).is_dir() and self._scene_dirs(c / split)), None)
        if found is None:
            hint = ""
            if (root / "annotations" / f"{split}.json").is_file():
                hint = " (this looks like RoomFormer's COCO stru3d folder: pass it with --images instead)"
            raise InputError(f"no Structured3D ground truth for split {split!r}{hint}. {STRUCTURED3D_DATA_HELP}", root)
        self.root = found
        self.scene_dirs = self._scene_dirs(found / split)
        self.scene_ids = sorted(self.scene_dirs)
        expected = SPLIT_RANGES.get(split)
        self.absent_ids = sorted(set(expected) - set(self.scene_ids)) if expected is not None else []

    @staticmethod
    def _scene_dirs(folder: Path) -> dict[int, Path]:
        out = {}
        for d in folder.iterdir() if folder.is_dir() else ():
            scene_id = scene_id_from_name(d.name) if d.name.startswith("scene_") else None
            if scene_id is not None and d.is_dir():
                out[scene_id] = d
        return out

    def load(self, scene_id: int) -> GroundTruthScene:
        folder = self.scene_dirs[scene_id]
        path = folder / "annotation_3d.json"
        annos = read_json(path, "annotation file")
        if not isinstance(annos, dict):
            raise FormatError("annotation must be a JSON object", path)
        try:
            parsed = parse_structured3d_annotation(annos)
        except FormatError as exc:
            raise FormatError(exc.reason, path) from None
        density = folder / "density.png"
        if density.is_file() and image_shape(density) != CANVAS:
            raise FormatError(f"density map is {image_shape(density)}, the protocol needs {CANVAS}", density)
        rooms = [poly for kind, poly in parsed if kind not in NON_ROOM_TYPES]
        outline = [poly for kind, poly in parsed if kind == "outwall"]
        notes = () if outline else ("no outwall outline in the annotation: no wall pixels ignored",)
        mask = wall_ignore_mask(rooms, outline, self.protocol, CANVAS) if self.protocol.ignore_walls else None
        return GroundTruthScene(
            scene_id=scene_id,
            polygons=rooms,
            shape=CANVAS,
            ignore_mask=mask,
            image_path=density if density.is_file() else None,
            notes=notes,
            file_name=f"{scene_id:05d}.png",
        )


