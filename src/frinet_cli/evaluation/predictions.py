"""Saved predictions, one file per scene (docs/architecture.md, *Dataset layout*), read into pixel polygons.

* ``<id>.json``: ``{"rooms": [[[x, y], ...], ...]}`` in pixel coordinates of the scene's image. Any method
  can be scored this way, e.g. RoomFormer's ``.npy`` outputs converted to this JSON.
* ``<id>.geojson``: a plan written by frinet (read with :func:`frinet_cli.writers.geojson.read_geojson`),
  in metres, mapped to pixels with the dataset's transform sidecar for the scene or, when there is
  none, with the plan's own ``ImageTransform``.

``<id>`` may be ``03250``, ``3250`` or ``scene_03250``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from frinet_cli.atomic import write_text
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import FormatError, InputError
from frinet_cli.evaluation.groundtruth import scene_id_from_name
from frinet_cli.evaluation.raster import MAX_COORDINATE
from frinet_cli.jsonfile import read_json
from frinet_cli.writers.geojson import read_geojson

PREDICTION_SUFFIXES = (".json", ".geojson")


def find_prediction_files(folder: str | Path) -> dict[int, Path]:
    """Scene id -> prediction file; two files for one scene is an error, other files are ignored."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("predictions folder does not exist", folder)
    found: dict[int, Path] = {}
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() not in PREDICTION_SUFFIXES or not path.is_file():
            continue
        scene_id = scene_id_from_name(path.name)
        if scene_id is None:
            continue
        if scene_id in found:
            names = f"{found[scene_id].name} and {path.name}"
            raise InputError(f"two prediction files for scene {scene_id}: {names}", folder)
        found[scene_id] = path
    return found


def _polygon(value, path: Path, where: str) -> np.ndarray:
    try:
        poly = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise FormatError(f"{where} is not a list of [x, y] points", path) from None
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) == 0:
        raise FormatError(f"{where} must be a non-empty list of [x, y] points, got shape {poly.shape}", path)
    if not np.all(np.isfinite(poly)) or np.abs(poly).max() > MAX_COORDINATE:
        raise FormatError(f"{where} has non-finite or out-of-range coordinates", path)
    return poly


def _json_rooms(data, path: Path) -> list[np.ndarray]:
    if not isinstance(data, dict) or not isinstance(data.get("rooms"), list):
        raise FormatError('expected {"rooms": [[[x, y], ...], ...]} in pixel coordinates', path)
    return [_polygon(room, path, f"room {i}") for i, room in enumerate(data["rooms"])]


def _geojson_rooms(data, path: Path, fallback: ImageTransform | None) -> list[np.ndarray]:
    """Rooms of a frinet plan in pixels. A plan without any room is an empty prediction (it scores 0),
    not a broken file, so it is recognised before the writers' reader, which rejects it."""
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise FormatError("expected a GeoJSON FeatureCollection", path)
    features = data.get("features") if isinstance(data.get("features"), list) else []
    kinds = {(f.get("geometry") or {}).get("type") for f in features if isinstance(f, dict)}
    if not kinds & {"Polygon", "MultiPolygon"}:
        return []
    plan = read_geojson(path)
    # Metres are the common frame: the dataset's own transform puts the plan on the GT's pixel grid even
    # when the plan came from a fresh preprocess (whose RANSAC/alignment may differ slightly).
    transform = fallback or plan.transform
    if transform is None:
        raise FormatError("plan has no transform and the dataset has no transform sidecar for this scene", path)
    return [_polygon(transform.world_to_pixel(room.coords), path, f"room {room.id}") for room in plan.rooms]


def read_prediction(path: str | Path, transform: ImageTransform | None = None) -> list[np.ndarray]:
    """Pixel polygons ``(k, 2)`` of one prediction file; ``transform`` is the dataset's, for GeoJSON plans."""
    path = Path(path)
    data = read_json(path, "prediction")
    if path.suffix.lower() == ".geojson":
        return _geojson_rooms(data, path, transform)
    return _json_rooms(data, path)


def write_prediction(path: str | Path, polygons: list[np.ndarray]) -> Path:
    """Save pixel polygons in the ``<id>.json`` format (atomically), e.g. after a checkpoint run."""
    rooms = [np.asarray(p, dtype=np.float64).reshape(-1, 2).tolist() for p in polygons]
    return write_text(path, json.dumps({"rooms": rooms}))
