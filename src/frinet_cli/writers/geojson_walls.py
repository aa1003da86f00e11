"""Walls as GeoJSON LineString features, and back.

Each wall is a two-point LineString on its centre line (in the file's units) with the properties
``kind: wall``, ``thickness_m``, ``measured`` (whether both faces were scanned; else
``thickness_source`` says "rooms" or "default"), ``height_m``, ``height_measured``, ``rooms`` (the ids on
its left and right, -1 the outside) and ``openings`` (indices of the door and window features in it, in
the order the file lists them). Lengths in the properties are metres whatever the units.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.core.openings import Opening
from frinet_cli.core.walls import THICKNESS_SOURCES, Wall
from frinet_cli.errors import FormatError
from frinet_cli.writers.units import from_metres, to_metres

KIND = "wall"


def wall_feature(wall: Wall, openings: list[Opening], units: str) -> dict:
    return {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": from_metres([wall.start, wall.end], units).tolist()},
        "properties": {
            "kind": KIND,
            "thickness_m": round(wall.thickness_m, 4),
            "measured": wall.thickness_measured,
            "thickness_source": wall.thickness_source,
            "height_m": round(wall.height_m, 4),
            "height_measured": wall.height_measured,
            "rooms": list(wall.rooms),
            "openings": [k for k, o in enumerate(openings) if o in wall.openings],
        },
    }


def is_wall_feature(feature) -> bool:
    return (
        isinstance(feature, dict)
        and isinstance(feature.get("properties"), dict)
        and feature["properties"].get("kind") == KIND
        and isinstance(feature.get("geometry"), dict)
        and feature["geometry"].get("type") == "LineString"
    )


def read_wall_feature(feature: dict, index: int, units: str, openings: list[Opening], path: Path) -> Wall:
    """A wall from a feature :func:`is_wall_feature` accepted (``openings``: the file's, in order)."""
    props = feature["properties"]
    try:
        coords = to_metres(np.asarray(feature["geometry"]["coordinates"], dtype=np.float64), units)
        thickness, height = float(props["thickness_m"]), float(props["height_m"])
        rooms = tuple(int(r) for r in props.get("rooms", [-1, -1]))
        held = tuple(openings[int(k)] for k in props.get("openings", []))
    except (TypeError, ValueError, OverflowError, KeyError, IndexError):
        raise FormatError(f"feature {index}: a wall with malformed coordinates or properties", path) from None
    if coords.shape != (2, 2) or len(rooms) != 2 or not np.isfinite([*coords.ravel(), thickness, height]).all():
        raise FormatError(f"feature {index}: a wall needs two finite [x, y] points, a thickness and a height", path)
    if np.hypot(*(coords[1] - coords[0])) < 1e-6:
        raise FormatError(f"feature {index}: a wall whose two ends are the same point", path)
    if not 0 < thickness <= 2 or height < 0:
        raise FormatError(f"feature {index}: a wall {thickness} m thick and {height} m high", path)
    source = props.get("thickness_source")
    measured = props.get("measured") is True
    source = source if source in THICKNESS_SOURCES else ("faces" if measured else "default")
    return Wall(
        (float(coords[0, 0]), float(coords[0, 1])), (float(coords[1, 0]), float(coords[1, 1])), thickness,
        measured, height, props.get("height_measured") is True, rooms, held, source,
    )  # fmt: skip
