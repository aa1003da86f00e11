"""A building's ground truth, read back and cut per storey and per flat, for benchmarks to score.

:func:`storey_truth` and :func:`flat_truth` give the shape of a flat scene's ground truth
(:mod:`frinet_cli.synth.ground_truth`: ``rooms`` with ``polygon``, ``doors`` and ``windows`` as
segments, metres in the scan's frame), so whatever scores a flat scores a storey or one flat of a
building the same way; :func:`flat_points` is the flat's own scan inside the building's (the flat
scanned alone), to predict and score it against.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.errors import FormatError, InputError
from frinet_cli.jsonfile import read_json


def read_building_truth(path: str | Path) -> dict:
    """A building's sidecar, checked enough that the functions below can trust its shape."""
    path = Path(path)
    gt = read_json(path, "building ground-truth file")
    if not isinstance(gt, dict) or not isinstance(gt.get("storeys"), list) or not isinstance(gt.get("flats"), list):
        raise FormatError("building ground truth needs 'storeys' and 'flats' lists", path)
    for storey in gt["storeys"]:
        if not isinstance(storey, dict) or not {"index", "floor_z", "ceiling_z", "rooms"} <= storey.keys():
            raise FormatError("every storey needs 'index', 'floor_z', 'ceiling_z' and 'rooms'", path)
        for room in storey["rooms"]:
            polygon = np.asarray(room.get("polygon", []), dtype=float) if isinstance(room, dict) else np.zeros(0)
            if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
                raise FormatError(f"a room of storey {storey['index']} needs a polygon of 3+ [x, y] points", path)
    return gt


def storey_truth(gt: dict, storey: int) -> dict:
    """Storey ``storey`` as one scene's ground truth: every room of it (flats', corridor, stairs, hall)."""
    level = _storey(gt, storey)
    return _scene(gt, level, lambda item: True, f"storey {storey}")


def flat_truth(gt: dict, flat: str) -> dict:
    """Flat ``flat`` (an id such as ``"1-3"``) as one scene's ground truth: its rooms, doors and windows."""
    record = _flat(gt, flat)
    return _scene(gt, _storey(gt, record["storey"]), lambda item: item.get("flat") == flat, f"flat {flat}")


def flat_points(points: np.ndarray, gt: dict, flat: str) -> np.ndarray:
    """The rows of the building's scan that are flat ``flat``'s own scan: the flat scanned alone."""
    first, end = _flat(gt, flat)["point_range"]
    if end > len(points):
        raise InputError(f"flat {flat}'s points end at row {end}, but the scan has {len(points)}")
    return points[first:end]


def _scene(gt: dict, level: dict, keep, name: str) -> dict:
    rooms = [r for r in level["rooms"] if keep(r)]
    return {
        "scene_id": int(gt.get("building_id", 0)),
        "name": name,
        "units": "m",
        "floor_z": level["floor_z"],
        "ceiling_z": level["ceiling_z"],
        "rooms": [
            {"id": i, "label": r["label"], "category_id": r["category_id"], "polygon": r["polygon"], "flat": r["flat"]}
            for i, r in enumerate(rooms)
        ],
        "doors": [d["segment"] for d in level.get("doors", []) if keep(d)],
        "windows": [w["segment"] for w in level.get("windows", []) if keep(w)],
    }


def _storey(gt: dict, index: int) -> dict:
    for level in gt["storeys"]:
        if level["index"] == index:
            return level
    raise InputError(f"the building has no storey {index} (it has {len(gt['storeys'])})")


def _flat(gt: dict, flat: str) -> dict:
    for record in gt["flats"]:
        if record["id"] == flat:
            return record
    raise InputError(f"the building has no flat {flat!r}")
