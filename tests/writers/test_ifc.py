import json
import warnings

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.validate
import numpy as np
import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.openings import OUTSIDE, Opening
from frinet_cli.core.walls import attach_walls
from frinet_cli.writers import write_geojson, write_plan
from frinet_cli.writers.ifc import PlanWarning

T = 0.15


@pytest.fixture
def plan():
    """An L-shaped living room and a bedroom 0.15 m apart, a door between them and two windows."""
    rooms = [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [2, 3], [2, 5], [0, 5]], id=0, label="living"),
        Room.from_coords([[4 + T, 0], [7, 0], [7, 3], [4 + T, 3]], id=1, label="bedroom"),
    ]
    openings = [
        Opening("door", (4 + T / 2, 1.0), (4 + T / 2, 1.9), (-1.0, 0.0), T, 0.0, 2.05, 2, (0, 1)),
        Opening("window", (0.4, 5.1), (1.6, 5.1), (0.0, -1.0), 0.2, 0.9, 2.1, 1, (0, OUTSIDE)),
        Opening("window", (7.1, 0.8), (7.1, 2.0), (-1.0, 0.0), 0.2, 1.0, 2.2, 1, (1, OUTSIDE)),
    ]
    return attach_walls(Floorplan(rooms, openings=openings), None, StoreyLevels(0.3, 2.9))


def _written(plan, tmp_path, name="plan.ifc"):
    path = write_plan(plan, tmp_path / name)
    return path, ifcopenshell.open(str(path))


def _world_shape(entity):
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    shape = ifcopenshell.geom.create_shape(settings, entity)
    verts = np.asarray(shape.geometry.verts).reshape(-1, 3)
    faces = np.asarray(shape.geometry.faces).reshape(-1, 3)
    return verts, faces


def _footprint_area(verts, faces) -> float:
    """The area of the downward-facing triangles: a prism's floor."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    normals = np.cross(b - a, c - a)
    down = normals[:, 2] < 0
    return float(np.abs(normals[down, 2]).sum() / 2)


def test_ifc_validates_and_reloads(plan, tmp_path):
    path, model = _written(plan, tmp_path)
    logger = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(model, logger)
    assert logger.statements == []
    assert model.schema == "IFC4"
    (unit,) = [u for u in model.by_type("IfcSIUnit") if u.UnitType == "LENGTHUNIT"]
    assert unit.Name == "METRE" and unit.Prefix is None
    (storey,) = model.by_type("IfcBuildingStorey")
    assert storey.Elevation == pytest.approx(0.3)
    assert len(model.by_type("IfcProject")) == len(model.by_type("IfcSite")) == len(model.by_type("IfcBuilding")) == 1


def test_counts_and_a_solid_for_every_element(plan, tmp_path):
    _, model = _written(plan, tmp_path)
    assert len(model.by_type("IfcSpace")) == len(plan.rooms)
    assert len(model.by_type("IfcWall")) == len(plan.walls)
    assert len(model.by_type("IfcDoor")) == 1 and len(model.by_type("IfcWindow")) == 2
    for kind in ("IfcWall", "IfcSpace", "IfcDoor", "IfcWindow"):
        for entity in model.by_type(kind):
            verts, faces = _world_shape(entity)
            assert len(faces) >= 12, f"{kind} has no solid"


def test_space_areas_equal_the_geojson_areas(plan, tmp_path):
    _, model = _written(plan, tmp_path)
    features = json.loads(write_geojson(plan, tmp_path / "p.geojson").read_text())["features"]
    areas = {str(f["properties"]["id"]): f["properties"]["area_m2"] for f in features if "area_m2" in f["properties"]}
    for space in model.by_type("IfcSpace"):
        assert _footprint_area(*_world_shape(space)) == pytest.approx(areas[space.Name], abs=0.01)
        verts, _ = _world_shape(space)
        height = next(r for r in plan.rooms if str(r.id) == space.Name).height_m
        assert np.ptp(verts[:, 2]) == pytest.approx(height) and verts[:, 2].min() == pytest.approx(0.3)


def test_walls_have_their_thickness_and_height(plan, tmp_path):
    _, model = _written(plan, tmp_path)
    by_thickness = sorted(w.thickness_m for w in plan.walls)
    got = []
    for element in model.by_type("IfcWall"):
        verts, _ = _world_shape(element)
        assert np.ptp(verts[:, 2]) == pytest.approx(2.6)
        sets = [r.RelatingPropertyDefinition for r in element.IsDefinedBy]
        (pset,) = [s for s in sets if s.Name == "FRINET_Wall"]
        props = {p.Name: p.NominalValue.wrappedValue for p in pset.HasProperties}
        got.append(props["Thickness"])
    assert sorted(got) == pytest.approx(by_thickness)


def test_each_opening_voids_the_wall_it_is_in(plan, tmp_path):
    _, model = _written(plan, tmp_path)
    voids = model.by_type("IfcRelVoidsElement")
    assert len(voids) == len(plan.openings) == len(model.by_type("IfcOpeningElement"))
    for rel in voids:
        opening, wall = rel.RelatedOpeningElement, rel.RelatingBuildingElement
        assert wall.is_a("IfcWall")
        (fill,) = opening.HasFillings
        assert fill.RelatedBuildingElement.is_a() in ("IfcDoor", "IfcWindow")
        opening_verts, _ = _world_shape(opening)
        wall_verts, _ = _world_shape(wall)
        centre = opening_verts.mean(axis=0)
        assert np.all(centre >= wall_verts.min(axis=0) - 1e-6) and np.all(centre <= wall_verts.max(axis=0) + 1e-6)
    widths = sorted(round(e.OverallWidth, 3) for e in model.by_type("IfcDoor") + model.by_type("IfcWindow"))
    assert widths == [0.9, 1.2, 1.2]
    (window,) = [w for w in model.by_type("IfcWindow") if _world_shape(w)[0][:, 0].min() > 7]
    assert _world_shape(window)[0][:, 2].min() == pytest.approx(0.3 + 1.0)  # sill above the storey floor


def test_global_ids_are_stable_for_the_same_input(plan, tmp_path):
    _, first = _written(plan, tmp_path, "a.ifc")
    _, second = _written(plan, tmp_path, "b.ifc")
    ids = [e.GlobalId for e in first.by_type("IfcRoot")]
    assert ids == [e.GlobalId for e in second.by_type("IfcRoot")]
    assert len(set(ids)) == len(ids)


def test_a_plan_without_rooms_writes_an_empty_valid_project_and_warns(tmp_path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = write_plan(Floorplan(), tmp_path / "empty.ifc")
    assert any(issubclass(w.category, PlanWarning) for w in caught)
    model = ifcopenshell.open(str(path))
    logger = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(model, logger)
    assert logger.statements == []
    assert len(model.by_type("IfcProject")) == 1 and not model.by_type("IfcSpace")


def test_a_buildings_storeys_go_in_one_model_a_storey_each(plan, tmp_path):
    from dataclasses import replace

    from frinet_cli.writers.storeys import write_storeys

    upper = replace(plan, storey=1, levels=StoreyLevels(3.2, 5.8))
    upper = attach_walls(upper)
    lower = replace(plan, storey=0)
    (path,) = write_storeys([lower, upper], tmp_path / "building.ifc")
    model = ifcopenshell.open(str(path))
    storeys = sorted(model.by_type("IfcBuildingStorey"), key=lambda s: s.Elevation)
    assert [s.Name for s in storeys] == ["Storey 0", "Storey 1"]
    assert [s.Elevation for s in storeys] == pytest.approx([0.3, 3.2])
    for storey in storeys:
        spaces = [o for rel in storey.IsDecomposedBy for o in rel.RelatedObjects if o.is_a("IfcSpace")]
        walls = [e for rel in storey.ContainsElements for e in rel.RelatedElements if e.is_a("IfcWall")]
        assert len(spaces) == 2 and len(walls) == len(plan.walls)
    (upper_space,) = [s for s in model.by_type("IfcSpace") if _world_shape(s)[0][:, 2].min() > 3 and s.Name == "0"]
    assert _world_shape(upper_space)[0][:, 2].min() == pytest.approx(3.2)
