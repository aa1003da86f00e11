"""IFC4 building models (IfcOpenShell's ``api``): the plan as walls, spaces, doors and windows in a storey.

IfcProject (SI metres, square and cubic metres) -> IfcSite -> IfcBuilding -> one IfcBuildingStorey per
storey (:func:`write_ifc_building` takes a building's storeys; :func:`write_ifc` one plan) at its floor's
elevation (the scan's floor level, 0 without one), each with

* an **IfcWall** per :class:`~frinet_cli.core.walls.Wall`: its centre line as the 'Axis' and a 'Body'
  swept solid of its length, thickness and height; ``Pset_WallCommon.IsExternal`` and a
  ``FRINET_Wall`` set saying whether the thickness and height were measured, and from what;
* an **IfcSpace** per room: its outline extruded by its height, named by its label, with
  ``Qto_SpaceBaseQuantities`` (net floor area, height, perimeter) and ``FRINET_Space`` (height source);
* an **IfcOpeningElement** per door and window, voiding its wall (IfcRelVoidsElement), filled
  (IfcRelFillsElement) by an **IfcDoor** or **IfcWindow** with its measured ``OverallWidth`` and
  ``OverallHeight``, placed at its sill height above the storey floor.

Coordinates are the scan's frame in metres whatever ``units`` the other writers take (IFC names its own
unit). GlobalIds are stable: derived from the plan's content, so the same plan gives the same ids.
"""

from __future__ import annotations

import hashlib
import json
import uuid
import warnings
from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.core.openings import Opening
from frinet_cli.core.walls import Wall, WallConfig
from frinet_cli.errors import OutputError
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, check_out_units

SCHEMA = "IFC4"
FILLING_M = 0.05  # a door leaf's or window pane's thickness in the model (the scan measures neither)
DEFAULT_HEIGHT_M = WallConfig().default_height_m  # a room read from a plan that never had walls attached
OPENING_CLEARANCE_M = 0.02  # an opening's box stands this far out of each wall face, so it cuts clean


class PlanWarning(UserWarning):
    """Something a writer wrote that the user should know about (an empty plan)."""


def write_ifc(plan: Floorplan, path: str | Path, units: str = DEFAULT_OUT_UNITS, project: str = "frinet plan") -> Path:
    """Write ``plan`` as an IFC4 model. ``units`` is accepted for the common writer interface and checked;
    an IFC file states its own unit (metres). A plan without rooms writes an empty, valid project and
    warns (:class:`PlanWarning`)."""
    return write_ifc_building([plan], path, units, project)


def write_ifc_building(
    plans: list[Floorplan], path: str | Path, units: str = DEFAULT_OUT_UNITS, project: str = "frinet plan"
) -> Path:
    """Write a building's storeys (``plans``, lowest first) as one IFC4 model, a storey each."""
    check_out_units(units)
    if not any(plan.rooms for plan in plans):
        warnings.warn("the plan has no rooms: the IFC file holds an empty project", PlanWarning, stacklevel=2)
    model = build_model(plans, project)
    with atomic_path(path) as tmp:
        try:
            model.write(str(tmp))
        except (OSError, RuntimeError) as exc:
            raise OutputError(f"cannot write the IFC file ({exc.__class__.__name__})", path) from None
    return Path(path)


def build_model(plans: list[Floorplan], project_name: str = "frinet plan"):
    """The storeys' plans as one in-memory ``ifcopenshell.file``."""
    import ifcopenshell
    import ifcopenshell.api

    model = ifcopenshell.file(schema=SCHEMA)
    run = ifcopenshell.api.run
    project = run("root.create_entity", model, ifc_class="IfcProject", name=project_name)
    units = [run("unit.add_si_unit", model, unit_type=kind) for kind in ("LENGTHUNIT", "AREAUNIT", "VOLUMEUNIT")]
    run("unit.assign_unit", model, units=units)
    model3d = run("context.add_context", model, context_type="Model")
    body = run("context.add_context", model, context_type="Model", context_identifier="Body",
               target_view="MODEL_VIEW", parent=model3d)  # fmt: skip
    axis = run("context.add_context", model, context_type="Model", context_identifier="Axis",
               target_view="GRAPH_VIEW", parent=model3d)  # fmt: skip
    site = run("root.create_entity", model, ifc_class="IfcSite", name="Site")
    building = run("root.create_entity", model, ifc_class="IfcBuilding", name="Building")
    run("aggregate.assign_object", model, products=[site], relating_object=project)
    run("aggregate.assign_object", model, products=[building], relating_object=site)
    for product in (site, building):
        run("geometry.edit_object_placement", model, product=product)
    for index, plan in enumerate(plans or [Floorplan()]):
        number = plan.storey if plan.storey is not None else index
        storey = run("root.create_entity", model, ifc_class="IfcBuildingStorey", name=f"Storey {number}")
        elevation = plan.levels.floor_z if plan.levels is not None else 0.0
        storey.Elevation = float(elevation)
        run("aggregate.assign_object", model, products=[storey], relating_object=building)
        level = _placement((0.0, 0.0), (1.0, 0.0), elevation)
        run("geometry.edit_object_placement", model, product=storey, matrix=level)
        context = _Context(model, run, storey, body, axis, elevation)
        for room in plan.rooms:
            context.space(room)
        for wall in plan.walls:
            element = context.wall(wall)
            for opening in wall.openings:
                context.opening(opening, wall, element)
    _stable_ids(model, plans)
    return model


class _Context:
    def __init__(self, model, run, storey, body, axis, elevation: float):
        self.model, self.run, self.storey, self.body, self.axis = model, run, storey, body, axis
        self.elevation = float(elevation)

    def space(self, room) -> None:
        run, model = self.run, self.model
        space = run("root.create_entity", model, ifc_class="IfcSpace", name=str(room.id))
        space.LongName = room.label
        run("aggregate.assign_object", model, products=[space], relating_object=self.storey)
        level = _placement((0.0, 0.0), (1.0, 0.0), self.elevation)
        run("geometry.edit_object_placement", model, product=space, matrix=level)
        outline = [tuple(map(float, p)) for p in room.coords]
        height = float(room.height_m) if room.height_m else DEFAULT_HEIGHT_M
        solid = run("geometry.add_slab_representation", model, context=self.body, depth=height, polyline=outline)
        run("geometry.assign_representation", model, product=space, representation=solid)
        qto = run("pset.add_qto", model, product=space, name="Qto_SpaceBaseQuantities")
        run("pset.edit_qto", model, qto=qto, properties={
            "NetFloorArea": round(room.area_m2, 6), "GrossFloorArea": round(room.area_m2, 6),
            "Height": round(height, 4), "NetPerimeter": round(room.perimeter_m, 6),
        })  # fmt: skip
        pset = run("pset.add_pset", model, product=space, name="FRINET_Space")
        run("pset.edit_pset", model, pset=pset, properties={
            "HeightSource": str(room.height_source or "default"), "HeightMeasured": bool(room.height_measured),
            "Source": room.source, "Score": float(room.score),
        })  # fmt: skip

    def wall(self, wall: Wall):
        run, model = self.run, self.model
        element = run("root.create_entity", model, ifc_class="IfcWall", name="Wall", predefined_type="STANDARD")
        run("spatial.assign_container", model, products=[element], relating_structure=self.storey)
        run("geometry.edit_object_placement", model, product=element,
            matrix=_placement(wall.start, wall.direction, self.elevation))  # fmt: skip
        solid = run("geometry.add_wall_representation", model, context=self.body, length=wall.length,
                    height=wall.height_m, thickness=wall.thickness_m, offset=-wall.thickness_m / 2)  # fmt: skip
        run("geometry.assign_representation", model, product=element, representation=solid)
        centre = run("geometry.add_axis_representation", model, context=self.axis,
                     axis=[(0.0, 0.0), (wall.length, 0.0)])  # fmt: skip
        run("geometry.assign_representation", model, product=element, representation=centre)
        common = run("pset.add_pset", model, product=element, name="Pset_WallCommon")
        run("pset.edit_pset", model, pset=common, properties={"IsExternal": wall.exterior})
        pset = run("pset.add_pset", model, product=element, name="FRINET_Wall")
        run("pset.edit_pset", model, pset=pset, properties={
            "ThicknessMeasured": wall.thickness_measured, "ThicknessSource": wall.thickness_source,
            "HeightMeasured": wall.height_measured, "Thickness": round(wall.thickness_m, 4),
            "RoomLeft": int(wall.rooms[0]), "RoomRight": int(wall.rooms[1]),
        })  # fmt: skip
        return element

    def opening(self, opening: Opening, wall: Wall, element) -> None:
        """The opening's void in ``element`` and the door or window filling it, in the wall's own frame."""
        run, model = self.run, self.model
        ends = np.array([opening.start, opening.end]) - np.asarray(wall.start)
        along = sorted(float(t) for t in ends @ wall.direction)
        width = along[1] - along[0]
        height = max(opening.head - opening.sill, 0.01)
        origin = np.asarray(wall.start) + along[0] * wall.direction
        z = self.elevation + opening.sill
        void = run("root.create_entity", model, ifc_class="IfcOpeningElement", name=f"{opening.kind} opening")
        run("geometry.edit_object_placement", model, product=void, matrix=_placement(origin, wall.direction, z))
        depth = wall.thickness_m + 2 * OPENING_CLEARANCE_M
        box = run("geometry.add_wall_representation", model, context=self.body, length=width, height=height,
                  thickness=depth, offset=-depth / 2)  # fmt: skip
        run("geometry.assign_representation", model, product=void, representation=box)
        run("feature.add_feature", model, feature=void, element=element)
        kind = "IfcDoor" if opening.kind == "door" else "IfcWindow"
        filling = run("root.create_entity", model, ifc_class=kind, name=opening.kind.capitalize(),
                      predefined_type=opening.kind.upper())  # fmt: skip
        filling.OverallWidth, filling.OverallHeight = round(width, 4), round(height, 4)
        run("spatial.assign_container", model, products=[filling], relating_structure=self.storey)
        run("geometry.edit_object_placement", model, product=filling, matrix=_placement(origin, wall.direction, z))
        pane = run("geometry.add_wall_representation", model, context=self.body, length=width, height=height,
                   thickness=FILLING_M, offset=-FILLING_M / 2)  # fmt: skip
        run("geometry.assign_representation", model, product=filling, representation=pane)
        run("feature.add_filling", model, opening=void, element=filling)
        pset = run("pset.add_pset", model, product=filling, name="FRINET_Opening")
        run("pset.edit_pset", model, pset=pset, properties={
            "SillHeight": round(opening.sill, 4), "HeadHeight": round(opening.head, 4), "FacesSeen": int(opening.faces),
        })  # fmt: skip


def _placement(origin, direction, z: float) -> np.ndarray:
    """A 4x4 placement: local x along ``direction`` (horizontal), z up, at ``origin`` and height ``z``."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / max(np.linalg.norm(d), 1e-12)
    matrix = np.eye(4)
    matrix[:2, 0] = d
    matrix[:2, 1] = (-d[1], d[0])
    matrix[:3, 3] = (float(origin[0]), float(origin[1]), float(z))
    return matrix


def _stable_ids(model, plans: list[Floorplan]) -> None:
    """GlobalIds from the plan's content and each entity's place in the build, so that the same plan gives
    the same ids (IfcOpenShell draws random ones)."""
    import ifcopenshell.guid

    from frinet_cli.writers.geojson import plan_to_geojson

    content = json.dumps([plan_to_geojson(p) for p in plans], sort_keys=True, default=str).encode("utf-8")
    namespace = uuid.UUID(hashlib.sha256(content).hexdigest()[:32])
    for index, entity in enumerate(sorted(model.by_type("IfcRoot"), key=lambda e: e.id())):
        entity.GlobalId = ifcopenshell.guid.compress(uuid.uuid5(namespace, f"{index}:{entity.is_a()}").hex)
