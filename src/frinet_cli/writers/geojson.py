"""GeoJSON (RFC 7946) plans: the canonical saved form of a floorplan.

Coordinates are **local Cartesian** in the scan's frame, in metres unless the plan was written with
other output units, not WGS84 longitude/latitude: RFC 7946 §4 allows other coordinate systems by prior
arrangement, and the top-level ``frinet`` member states it (units, the pixel transform, provenance) so
that no reader can mistake them. The transform and the ``area_m2`` / ``perimeter_m`` properties stay in
metres whatever the units of the coordinates. Doors and windows are LineString features
(:mod:`frinet_cli.writers.geojson_openings`), and so are the walls (:mod:`frinet_cli.writers.geojson_walls`);
rooms carry their ``height_m`` and its ``height_source``, and ``frinet.levels`` the storey's floor and
ceiling. A plan written before walls existed gets them derived from its rooms when it is read, with a
warning. The provenance names input files by name and sha256 (:func:`~frinet_cli.writers.provenance.public_provenance`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import shapely
from shapely import Polygon
from shapely.geometry import shape

from frinet_cli import __version__
from frinet_cli.atomic import write_text
from frinet_cli.core import Floorplan, ImageTransform, Room
from frinet_cli.core.floorplan import HEIGHT_SOURCES, ROOM_SOURCES, StoreyLevels
from frinet_cli.core.walls import attach_walls
from frinet_cli.errors import FormatError
from frinet_cli.jsonfile import read_json
from frinet_cli.writers.geojson_openings import is_opening_feature, opening_feature, read_opening_feature
from frinet_cli.writers.geojson_walls import is_wall_feature, read_wall_feature, wall_feature
from frinet_cli.writers.provenance import public_provenance
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, UNIT_NAMES, check_out_units, from_metres, read_units, to_metres


def coordinate_note(units: str) -> str:
    return f"local Cartesian {UNIT_NAMES[units]} in the scan's own frame (x east-like, y north-like); not WGS84"


def plan_to_geojson(plan: Floorplan, units: str = DEFAULT_OUT_UNITS) -> dict:
    check_out_units(units)
    features = []
    for room in plan.rooms:
        ring = from_metres(room.polygon.exterior.coords, units).tolist()  # closed, counter-clockwise
        features.append(
            {
                "type": "Feature",
                "id": room.id,
                "geometry": {"type": "Polygon", "coordinates": [ring]},
                "properties": {
                    "id": room.id,
                    "label": room.label,
                    "area_m2": round(room.area_m2, 6),
                    "perimeter_m": round(room.perimeter_m, 6),
                    "score": float(room.score),
                    "source": room.source,
                    "support": room.support,
                    "scanned": room.scanned,
                    "height_m": None if room.height_m is None else round(room.height_m, 4),
                    "height_source": room.height_source,
                },
            }
        )
    features.extend(opening_feature(opening, units) for opening in plan.openings)
    features.extend(wall_feature(wall, plan.openings, units) for wall in plan.walls)
    levels = plan.levels
    return {
        "type": "FeatureCollection",
        "features": features,
        "frinet": {
            "version": __version__,
            "units": units,
            "coordinates": coordinate_note(units),
            "transform": None if plan.transform is None else plan.transform.to_dict(),
            "provenance": public_provenance(plan.provenance),
            "levels": None if levels is None else {
                "floor_z": round(levels.floor_z, 4), "ceiling_z": round(levels.ceiling_z, 4),
                "measured": levels.measured,
            },
        },
    }  # fmt: skip


def write_geojson(plan: Floorplan, path: str | Path, units: str = DEFAULT_OUT_UNITS) -> Path:
    """Write ``plan`` with its coordinates in ``units`` (m, cm, mm, ft, in), named in ``frinet.units``."""
    return write_text(path, json.dumps(plan_to_geojson(plan, units), indent=1) + "\n")


def read_geojson(path: str | Path, warnings: list[str] | None = None) -> Floorplan:
    """Read any GeoJSON of Polygon / MultiPolygon features into a Floorplan.

    Repairs rather than rejects: an invalid ring (a bow-tie) goes through ``shapely.make_valid`` and its
    largest part is kept; holes are dropped (a room is a simple polygon); each part of a MultiPolygon
    becomes its own room. Every repair is appended to ``warnings``. A file with no usable room is an
    error. Coordinates in the units that ``frinet.units`` names (metres without it) come back in metres.
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError("no such file", path)
    return geojson_to_plan(read_json(path, "plan"), path, warnings)


def geojson_to_plan(data, path: Path, warnings: list[str] | None = None) -> Floorplan:
    """A GeoJSON object already read (from ``path``, which the errors name) as a Floorplan; see
    :func:`read_geojson`."""
    warnings = [] if warnings is None else warnings
    if not isinstance(data, dict):
        raise FormatError("not a GeoJSON object", path)
    if data.get("type") == "Feature":
        features = [data]
    elif data.get("type") == "FeatureCollection" and isinstance(data.get("features"), list):
        features = data["features"]
    else:
        raise FormatError("not a GeoJSON FeatureCollection or Feature", path)

    meta = data.get("frinet") if isinstance(data.get("frinet"), dict) else {}
    units = read_units(meta.get("units", "m"), path)
    transform = _transform(meta.get("transform"), path)

    rooms: list[Room] = []
    openings = []
    wall_features = []
    for index, feature in enumerate(features):
        if is_opening_feature(feature):
            openings.append(read_opening_feature(feature, index, units, path))
        elif is_wall_feature(feature):
            wall_features.append((index, feature))
        else:
            rooms.extend(_feature_rooms(feature, index, len(rooms), units, path, warnings))
    if not rooms:
        raise FormatError("no Polygon or MultiPolygon room in the file", path)
    walls = [read_wall_feature(feature, index, units, openings, path) for index, feature in wall_features]
    plan = Floorplan(
        rooms=rooms, transform=transform, provenance=dict(meta.get("provenance") or {}), openings=openings,
        walls=walls, levels=_levels(meta.get("levels"), path),
    )  # fmt: skip
    if not walls:
        warnings.append("the plan has no walls (written before walls existed, or elsewhere): derived from its "
                        "rooms, thicknesses from the outlines or the stated defaults, none measured")  # fmt: skip
        plan = attach_walls(plan)
    return plan


def _levels(data, path: Path) -> StoreyLevels | None:
    if data is None:
        return None
    try:
        levels = StoreyLevels(float(data["floor_z"]), float(data["ceiling_z"]), data.get("measured") is True)
    except (TypeError, ValueError, KeyError, AttributeError):
        raise FormatError("frinet.levels needs a numeric floor_z and ceiling_z", path) from None
    if not (np.isfinite(levels.floor_z) and np.isfinite(levels.ceiling_z)) or levels.ceiling_z <= levels.floor_z:
        raise FormatError("frinet.levels: the ceiling must lie above the floor", path)
    return levels


def _transform(data, path: Path) -> ImageTransform | None:
    if not data:
        return None
    if not isinstance(data, dict):
        raise FormatError("frinet.transform is not a valid image transform", path)
    try:
        return ImageTransform.from_dict(data)
    except OverflowError:
        raise FormatError("frinet.transform is not a valid image transform", path) from None
    except FormatError as exc:
        if exc.reason.startswith("image transform"):  # values out of range: the transform's own words
            raise FormatError(f"frinet.transform: {exc.reason}", path) from None
        raise FormatError("frinet.transform is not a valid image transform", path) from None


def _feature_rooms(feature, index: int, next_id: int, units: str, path: Path, warnings: list[str]) -> list[Room]:
    if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
        raise FormatError(f"feature {index} has no geometry", path)
    props = feature.get("properties") or {}
    if not isinstance(props, dict):
        raise FormatError(f"feature {index}: properties must be an object", path)
    try:
        score = float(props.get("score", 1.0))
    except (TypeError, ValueError):
        raise FormatError(f"feature {index}: score {str(props.get('score'))[:20]!r} is not a number", path) from None
    try:
        geometry = shape(feature["geometry"])
    except (ValueError, TypeError, AttributeError, KeyError, IndexError, shapely.errors.ShapelyError):
        kind = str(feature["geometry"].get("type"))[:20]
        raise FormatError(f"feature {index}: its {kind!r} geometry is not valid GeoJSON", path) from None
    if geometry.geom_type not in ("Polygon", "MultiPolygon"):
        warnings.append(f"feature {index}: {geometry.geom_type} skipped (only polygons are rooms)")
        return []
    if not np.isfinite(shapely.get_coordinates(geometry)).all():
        raise FormatError(f"feature {index}: non-finite coordinates", path)
    if units != "m":
        geometry = shapely.transform(geometry, lambda xy: to_metres(xy, units))
    if geometry.is_valid:
        parts = [g for g in getattr(geometry, "geoms", [geometry]) if g.area > 0]
    else:  # e.g. a bow-tie: repair, and keep the largest area of the repair as the room
        reason = shapely.is_valid_reason(geometry)
        repaired = shapely.make_valid(geometry)
        parts = sorted(
            (g for g in getattr(repaired, "geoms", [repaired]) if isinstance(g, Polygon) and g.area > 0),
            key=lambda g: g.area,
            reverse=True,
        )[:1]
        warnings.append(f"feature {index}: invalid polygon ({reason}) repaired, largest part kept")
    feature_id = props.get("id", feature.get("id"))
    rooms = []
    for part in parts:
        if part.interiors:
            warnings.append(f"feature {index}: holes dropped (a room is a simple polygon)")
        room_id = int(feature_id) if len(parts) == 1 and _is_int(feature_id) else next_id + len(rooms)
        label = str(props.get("label", props.get("name", "room")))
        rooms.append(Room(Polygon(part.exterior), id=room_id, label=label, score=score, **_provenance(props)))
    return rooms


def _provenance(props: dict) -> dict:
    """``source`` and ``support`` as the fitting stage wrote them, ``scanned`` as the check did; a plan from
    elsewhere has none of them."""
    out = {}
    if props.get("source") in ROOM_SOURCES:
        out["source"] = props["source"]
    support = props.get("support")
    if isinstance(support, int | float) and not isinstance(support, bool) and 0 <= support <= 1:
        out["support"] = float(support)
    if isinstance(props.get("scanned"), bool):
        out["scanned"] = props["scanned"]
    height = props.get("height_m")
    if isinstance(height, int | float) and not isinstance(height, bool) and 0 < height < 100:
        out["height_m"] = float(height)
        out["height_source"] = props["height_source"] if props.get("height_source") in HEIGHT_SOURCES else "default"
    return out


def _is_int(value) -> bool:
    try:
        int(value)
    except (TypeError, ValueError, OverflowError):
        return False
    return True
