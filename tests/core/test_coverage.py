"""The check without ground truth, on hand-made evidence whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely import box

from frinet_cli.core.coverage import CheckConfig, check_plan, record_check
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.transform import ImageTransform
from frinet_cli.errors import ConfigError
from frinet_cli.writers.geojson import plan_to_geojson, read_geojson, write_geojson

# 200 x 200 pixels of 5 cm: world x = col / 20, y = (200 - row) / 20
TRANSFORM = ImageTransform(width=200, height=200, scale_x=20.0, scale_y=20.0, offset_x=0.0, offset_y=200.0)
SCANNED = box(0.5, 0.5, 6.5, 4.5)  # the room that was scanned: 6 x 4 m


def _mask(polygon) -> np.ndarray:
    rows, cols = np.mgrid[0:200, 0:200]
    world = TRANSFORM.pixel_to_world(np.stack([cols.ravel(), rows.ravel()], axis=1).astype(float))
    return shapely.contains_xy(polygon, world[:, 0], world[:, 1]).reshape(200, 200)


def _faces(polygon) -> list[WallFace]:
    ring = np.asarray(shapely.geometry.polygon.orient(polygon, 1.0).exterior.coords)
    faces = []
    for a, b in zip(ring[:-1], ring[1:]):
        d = (b - a) / np.linalg.norm(b - a)
        faces.append(WallFace(tuple(a), tuple(b), (-d[1], d[0]), 0.0, 2.6, 100))
    return faces


EVIDENCE = SceneEvidence(_faces(SCANNED), _mask(SCANNED), _mask(SCANNED.buffer(0.1)))


def _plan(*polygons) -> Floorplan:
    rooms = [Room(p, id=i, label=f"room {i + 1}") for i, p in enumerate(polygons)]
    return Floorplan(rooms=rooms, transform=TRANSFORM)


def test_a_plan_on_its_scan_covers_it_all():
    check = check_plan(_plan(SCANNED), EVIDENCE)
    assert check.floor_covered == 1.0 and check.rooms_scanned == 1.0
    assert check.outline_on_walls == 1.0
    assert check.edge_error_median_m < 1e-9 and check.edge_error_p95_m < 1e-9
    assert check.room_scanned == [True] and check.warnings == []


def test_a_room_cut_short_leaves_scanned_floor_out_and_says_so():
    check = check_plan(_plan(box(0.5, 0.5, 3.5, 4.5)), EVIDENCE)
    # pixels up to 5 cm beyond the room count as covered: columns to x = 3.55 of the scanned 0.5-6.5
    assert check.floor_covered == pytest.approx(60 / 119, abs=1e-9)  # pixel columns, centres inside
    assert check.rooms_scanned == 1.0
    assert check.outline_on_walls == pytest.approx((3 + 3 + 4) / 14, abs=0.01)  # the cut side is on no wall
    assert check.warnings == ["check: 50 % of the scanned floor (11.7 m²) is in no room"]


def test_a_room_where_nothing_was_scanned_is_marked_and_named():
    check = check_plan(_plan(SCANNED, box(7.5, 0.5, 9.5, 2.5)), EVIDENCE)
    assert check.room_scanned == [True, False]
    assert check.summary() == (
        "scanned floor covered 100.0 %, rooms scanned 86.1 %, outline on walls 71.4 %, "
        "edge error 0.0 cm median / 0.0 cm p95, 1 room(s) not scanned"
    )
    assert check.floor_covered == 1.0
    assert check.rooms_scanned == pytest.approx(24 / 28, abs=0.005)
    assert check.warnings == ["check: 1 room(s) drawn where no floor was scanned (room 2; 4.0 m²)"]


def test_the_edge_error_is_the_distance_of_the_outline_to_its_walls():
    shifted = shapely.affinity.translate(SCANNED, 0.03, 0.0)  # 3 cm off along x
    check = check_plan(_plan(shifted), EVIDENCE)
    assert check.outline_on_walls == 1.0  # within the 5 cm tolerance
    # 8 m of the 20 m outline (the two sides across x) lie 3 cm off, the rest on the walls
    assert check.edge_error_median_m < 0.005
    assert check.edge_error_p95_m == pytest.approx(0.03, abs=1e-6)
    far = check_plan(_plan(shapely.affinity.translate(SCANNED, 0.2, 0.0)), EVIDENCE)
    assert far.outline_on_walls == pytest.approx(11.9 / 20, abs=0.01)  # the sides across x are 20 cm off
    assert far.edge_error_p95_m == pytest.approx(0.2, abs=1e-6)


def test_faces_across_an_edge_do_not_count_as_its_wall():
    """A face that crosses an edge at a right angle meets it at one point; it is not the edge's wall."""
    across = [WallFace((3.0, 0.0), (3.0, 5.0), (1.0, 0.0), 0.0, 2.6, 100)]
    evidence = SceneEvidence(across, EVIDENCE.free, EVIDENCE.footprint)
    check = check_plan(_plan(SCANNED), evidence)
    assert check.outline_on_walls == 0.0 and check.edge_error_median_m is None


def test_the_far_face_of_a_wall_is_not_the_rooms_wall():
    """The face 3 cm away but looking out of the room (the wall's other side, seen from outside)."""
    outer = [WallFace((0.5, 0.47), (6.5, 0.47), (0.0, -1.0), 0.0, 2.6, 100)]
    check = check_plan(_plan(SCANNED), SceneEvidence(outer, EVIDENCE.free, EVIDENCE.footprint))
    assert check.outline_on_walls == 0.0 and check.edge_error_median_m is None
    inner = [WallFace((0.5, 0.47), (6.5, 0.47), (0.0, 1.0), 0.0, 2.6, 100)]
    check = check_plan(_plan(SCANNED), SceneEvidence(inner, EVIDENCE.free, EVIDENCE.footprint))
    assert check.outline_on_walls == pytest.approx(6 / 20, abs=0.01)
    assert check.edge_error_median_m == pytest.approx(0.03, abs=1e-6)


def test_the_check_is_written_into_the_plan_and_its_geojson(tmp_path):
    plan = _plan(SCANNED, box(7.5, 0.5, 9.5, 2.5))
    check = record_check(plan, EVIDENCE)
    assert [room.scanned for room in plan.rooms] == [True, False]
    assert plan.provenance["check"]["rooms_scanned"] == round(check.rooms_scanned, 4)
    assert plan.provenance["check"]["rooms_not_scanned"] == 1
    document = plan_to_geojson(plan)
    assert [f["properties"]["scanned"] for f in document["features"]] == [True, False]
    assert document["frinet"]["provenance"]["check"]["floor_covered"] == 1.0
    back = read_geojson(write_geojson(plan, tmp_path / "plan.geojson"))
    assert [room.scanned for room in back.rooms] == [True, False]


def test_no_evidence_no_check_and_an_empty_plan():
    assert check_plan(_plan(SCANNED), None) is None
    assert check_plan(Floorplan(rooms=[Room(SCANNED)]), EVIDENCE) is None  # no transform
    empty = check_plan(_plan(), EVIDENCE)
    assert empty.floor_covered == 0.0 and empty.rooms_scanned is None and empty.outline_on_walls is None
    assert empty.warnings == ["check: 100 % of the scanned floor (23.5 m²) is in no room"]


def test_the_config_is_checked():
    with pytest.raises(ConfigError, match="wall_tolerance_m"):
        CheckConfig(wall_tolerance_m=0.0).validate()


def test_floor_hidden_under_the_scanner_counts_where_the_ceiling_above_was_seen():
    """A tripod scanner leaves a disc of floor unseen beneath itself; the ceiling over it was scanned. A
    closed room beside it (inside the building's footprint) had nothing scanned at all."""
    closet = box(6.7, 0.5, 8.0, 2.0)
    building = SCANNED.union(closet).buffer(0.1, join_style="mitre")
    free = _mask(SCANNED) & ~_mask(shapely.Point(3.0, 2.5).buffer(1.0))
    evidence = SceneEvidence(_faces(SCANNED), free, _mask(building), seen=_mask(SCANNED.buffer(0.05)))
    check = check_plan(_plan(SCANNED, closet), evidence)
    assert check.room_scanned == [True, False]
    assert check.rooms_scanned == pytest.approx(SCANNED.area / (SCANNED.area + closet.area), abs=0.01)
    assert check.floor_covered == 1.0
    without_seen = check_plan(_plan(SCANNED), SceneEvidence(evidence.faces, free, evidence.footprint))
    assert without_seen.rooms_scanned == pytest.approx(1 - np.pi / SCANNED.area, abs=0.01)  # the disc of 1 m


def test_a_room_not_scanned_is_drawn_hatched_in_the_svg(tmp_path):
    import xml.etree.ElementTree as ET

    from frinet_cli.writers.svg import write_svg

    plan = _plan(SCANNED, box(7.5, 0.5, 9.5, 2.5))
    record_check(plan, EVIDENCE)
    root = ET.parse(write_svg(plan, tmp_path / "plan.svg")).getroot()
    ns = {"svg": "http://www.w3.org/2000/svg"}
    fills = {p.get("id"): p.get("fill") for p in root.iterfind(".//svg:g[@id='rooms']/svg:polygon", ns)}
    assert fills["room-1"] == "url(#unscanned)" and fills["room-0"].startswith("#")
    assert root.find(".//svg:defs/svg:pattern[@id='unscanned']", ns) is not None
