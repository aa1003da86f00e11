"""A building's storeys written together: in one file where the format holds several storeys, one file per
storey where it does not.

* GeoJSON: one FeatureCollection; every room, door and window feature has ``storey`` (0 = the lowest) and
  ``frinet.storeys`` lists each storey's floor and ceiling elevations (metres, the scan's z), its
  levels, pixel transform and provenance. :func:`read_storeys` reads it back, storey by storey.
* IFC: one model, an IfcBuildingStorey per storey at its elevation (:func:`~frinet_cli.writers.ifc.write_ifc_building`).
* SVG, PDF, DXF and any other format: one file per storey, named ``plan.storey-N.ext`` so that a
  user sees which is which (:func:`storey_path`).

A plan of one storey is written exactly as :func:`frinet_cli.writers.write_plan` writes it.
"""

from __future__ import annotations

import json
from pathlib import Path

from frinet_cli.atomic import write_text
from frinet_cli.core import Floorplan
from frinet_cli.errors import FormatError, OutputError
from frinet_cli.jsonfile import read_json
from frinet_cli.writers import write_plan
from frinet_cli.writers.dxf import write_dxf_storeys
from frinet_cli.writers.geojson import geojson_to_plan, plan_to_geojson
from frinet_cli.writers.ifc import write_ifc_building
from frinet_cli.writers.units import DEFAULT_OUT_UNITS

GEOJSON_SUFFIXES = (".geojson", ".json")
PER_STOREY = ("transform", "provenance", "levels")  # members of a plan's frinet object that each storey has


def storey_path(path: str | Path, storey: int | None) -> Path:
    """``plan.svg`` -> ``plan.storey-1.svg``: the file of one storey of a building."""
    path = Path(path)
    return path.with_name(f"{path.stem}.storey-{storey if storey is not None else 0}{path.suffix}")


def write_storeys(plans: list[Floorplan], path: str | Path, **options) -> list[Path]:
    """Write a building's storeys (``plans``, lowest first) to ``path``; returns the files written.
    ``options`` go to the format's writer; a ``background`` option is a list with one image per storey."""
    path = Path(path)
    if not plans:
        raise OutputError("no storey to write", path)
    backgrounds = options.pop("background", None)
    if path.suffix.lower() in GEOJSON_SUFFIXES and (len(plans) > 1 or plans[0].storey is not None):
        return [write_storeys_geojson(plans, path, options.get("units", DEFAULT_OUT_UNITS))]
    if path.suffix.lower() == ".ifc" and len(plans) > 1:  # one building model, a storey each
        return [write_ifc_building(plans, path, **options)]
    if len(plans) == 1:
        if backgrounds is not None:
            options["background"] = backgrounds[0]
        return [write_plan(plans[0], path, **options)]
    if path.suffix.lower() == ".dxf":
        return [write_dxf_storeys(plans, path, **options)]
    if path.suffix.lower() == ".ifc":
        return [write_ifc_building(plans, path, **options)]
    written = []
    for index, plan in enumerate(plans):
        extra = {"background": backgrounds[index]} if backgrounds is not None else {}
        written.append(write_plan(plan, storey_path(path, plan.storey), **options, **extra))
    return written


def storeys_to_geojson(plans: list[Floorplan], units: str = DEFAULT_OUT_UNITS) -> dict:
    """One FeatureCollection of every storey's features, each with its ``storey``; a single storey keeps
    its transform and provenance at the top, as a plan of no named storey has them."""
    features, storeys, meta = [], [], None
    for plan in plans:
        collection = plan_to_geojson(plan, units)
        for feature in collection["features"]:
            feature.setdefault("properties", {})["storey"] = plan.storey
            features.append(feature)
        meta = meta or dict(collection["frinet"])
        storeys.append(
            {
                "index": plan.storey,
                "floor_z": plan.levels.floor_z if plan.levels is not None else None,
                "ceiling_z": plan.levels.ceiling_z if plan.levels is not None else None,
                "rooms": len(plan.rooms),
                "area_m2": round(plan.total_area_m2, 6),
                **{key: collection["frinet"].get(key) for key in PER_STOREY},
            }
        )
    if len(plans) > 1:  # each storey has its own image, so its own transform, and its own levels
        for key in PER_STOREY:
            meta.pop(key, None)
    meta["storeys"] = storeys
    return {"type": "FeatureCollection", "features": features, "frinet": meta}


def write_storeys_geojson(plans: list[Floorplan], path: str | Path, units: str = DEFAULT_OUT_UNITS) -> Path:
    return write_text(path, json.dumps(storeys_to_geojson(plans, units), indent=1) + "\n")


def read_storeys(path: str | Path, warnings: list[str] | None = None) -> list[Floorplan]:
    """A saved plan as its storeys, lowest first: one plan for a file of one storey (or none named)."""
    path = Path(path)
    if not path.is_file():
        raise FormatError("no such file", path)
    data = read_json(path, "plan")
    meta = data.get("frinet") if isinstance(data, dict) and isinstance(data.get("frinet"), dict) else {}
    listed = meta.get("storeys")
    if not isinstance(listed, list) or len(listed) < 2:
        plan = geojson_to_plan(data, path, warnings)
        if isinstance(listed, list) and listed and isinstance(listed[0], dict):
            plan.storey = _index(listed[0].get("index"), path)
        return [plan]
    features = data.get("features") if isinstance(data.get("features"), list) else []
    plans = []
    for entry in listed:
        if not isinstance(entry, dict):
            raise FormatError("frinet.storeys holds a non-object", path)
        index = _index(entry.get("index"), path)
        own = [f for f in features if isinstance(f, dict) and (f.get("properties") or {}).get("storey") == index]
        part = {
            "type": "FeatureCollection",
            "features": own,
            "frinet": {**meta, **{key: entry.get(key) for key in PER_STOREY}},
        }
        plan = geojson_to_plan(part, path, warnings)
        plan.storey = index
        plans.append(plan)
    return plans


def _index(value, path: Path) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise FormatError(f"a storey's index must be a whole number >= 0, got {value!r}", path)
    return value
