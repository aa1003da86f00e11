"""Doors and windows as GeoJSON LineString features, and back.

Each opening is a two-point LineString on the wall's centre line (in the file's units), with the
properties ``kind`` (door | window), ``width_m``, ``sill_m`` and ``head_m`` (above the floor),
``thickness_m``, ``normal`` (unit, towards ``rooms[0]``), ``rooms`` (ids; -1 is the outside) and
``faces`` (how many faces of the wall saw it). Lengths in the properties are metres whatever the units.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.core.openings import KINDS, Opening
from frinet_cli.errors import FormatError
from frinet_cli.writers.units import from_metres, to_metres


def opening_feature(opening: Opening, units: str) -> dict:
    return {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": from_metres(opening.segment, units).tolist()},
        "properties": {
            "kind": opening.kind,
            "width_m": round(opening.width, 4),
            "sill_m": round(opening.sill, 4),
            "head_m": round(opening.head, 4),
            "thickness_m": round(opening.thickness, 4),
            "normal": [round(v, 6) for v in opening.normal],
            "rooms": list(opening.rooms),
            "faces": opening.faces,
        },
    }


def is_opening_feature(feature) -> bool:
    return (
        isinstance(feature, dict)
        and isinstance(feature.get("properties"), dict)
        and feature["properties"].get("kind") in KINDS
        and isinstance(feature.get("geometry"), dict)
        and feature["geometry"].get("type") == "LineString"
    )


def read_opening_feature(feature: dict, index: int, units: str, path: Path) -> Opening:
    """An opening from a feature :func:`is_opening_feature` accepted; a malformed one is a format error."""
    props = feature["properties"]
    try:
        coords = to_metres(np.asarray(feature["geometry"]["coordinates"], dtype=np.float64), units)
        normal = np.asarray(props.get("normal", [0.0, 0.0]), dtype=np.float64)
        values = [float(props.get(key, 0.0)) for key in ("thickness_m", "sill_m", "head_m")]
        rooms = tuple(int(r) for r in props.get("rooms", []))
        faces = int(props.get("faces", 1))
    except (TypeError, ValueError, OverflowError):
        message = f"feature {index}: a {props['kind']} with malformed coordinates or properties"
        raise FormatError(message, path) from None
    if coords.shape != (2, 2) or normal.shape != (2,) or not (np.isfinite(coords).all() and np.isfinite(values).all()):
        raise FormatError(f"feature {index}: a {props['kind']} needs two finite [x, y] points and a normal", path)
    if not np.isfinite(normal).all() or np.linalg.norm(normal) < 1e-9:  # no facing recorded: square to the line
        d = coords[1] - coords[0]
        normal = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-12)
    normal = normal / np.linalg.norm(normal)
    return Opening(
        props["kind"], (float(coords[0, 0]), float(coords[0, 1])), (float(coords[1, 0]), float(coords[1, 1])),
        (float(normal[0]), float(normal[1])), *values,
        faces=faces, rooms=rooms,
    )  # fmt: skip
