"""Known answers of the fitting stage on hand-made scenes: exact wall faces, masks drawn from the rooms."""

from __future__ import annotations

import time

import numpy as np
import pytest
import shapely
from shapely import Polygon, box
from shapely.errors import GEOSException

from frinet_cli import fitting
from frinet_cli.core.evidence import SceneEvidence, WallFace
from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.core.transform import ImageTransform
from frinet_cli.fitting import FitConfig, fit_floorplan

WALL = 0.12  # metres between the two faces of an interior wall


def faces_of(rect: tuple[float, float, float, float], skip: tuple[str, ...] = ()) -> list[WallFace]:
    """The four inner faces of a rectangular room, normals pointing into it."""
    x0, y0, x1, y1 = rect
    sides = {
        "bottom": ((x0, y0), (x1, y0), (0.0, 1.0)),
        "top": ((x1, y1), (x0, y1), (0.0, -1.0)),
        "left": ((x0, y1), (x0, y0), (1.0, 0.0)),
        "right": ((x1, y0), (x1, y1), (-1.0, 0.0)),
    }
    return [WallFace(a, b, n, 0.0, 2.5, 200) for name, (a, b, n) in sides.items() if name not in skip]


def evidence_for(
    rooms: list[Polygon], faces: list[WallFace], transform: ImageTransform, extra_free=()
) -> SceneEvidence:
    """Footprint: the rooms and their walls; free space: the rooms (plus ``extra_free`` areas seen beyond)."""
    inside = shapely.unary_union(rooms)
    footprint = mask_of(inside.buffer(WALL, join_style="mitre"), transform)
    free = mask_of(shapely.unary_union([inside, *extra_free]), transform)
    return SceneEvidence(faces, free, footprint)


def mask_of(region, transform: ImageTransform) -> np.ndarray:
    """The image pixels whose centres lie in ``region``."""
    ys, xs = np.mgrid[0 : transform.height, 0 : transform.width]
    world = transform.pixel_to_world(np.stack([xs.ravel(), ys.ravel()], axis=1))
    return shapely.contains_xy(region, world[:, 0], world[:, 1]).reshape(xs.shape)


def plan_of(polygons: list[Polygon], transform: ImageTransform) -> Floorplan:
    return Floorplan([Room(p, id=i, score=0.9) for i, p in enumerate(polygons)], transform=transform)


def shrunk(rect, by: float = 0.2) -> Polygon:
    return box(*rect).buffer(-by, join_style="mitre")


def same(a: Polygon, b: Polygon, tol: float = 1e-6) -> bool:
    return a.symmetric_difference(b).area < tol and a.hausdorff_distance(b) < 1e-6


ROOM_A = (0.0, 0.0, 4.0, 3.0)
ROOM_B = (4.0 + WALL, 0.0, 8.0, 3.0)
TRANSFORM = ImageTransform.fit((-0.5, -0.5), (8.5, 3.5), size=128)


def test_rooms_sharing_a_wall_end_on_its_two_faces():
    faces = faces_of(ROOM_A) + faces_of(ROOM_B)
    evidence = evidence_for([box(*ROOM_A), box(*ROOM_B)], faces, TRANSFORM)
    result = fit_floorplan(plan_of([shrunk(ROOM_A), shrunk(ROOM_B)], TRANSFORM), evidence)
    rooms = result.floorplan.rooms
    assert not result.warnings
    assert len(rooms) == 2
    assert same(rooms[0].polygon, box(*ROOM_A)) and same(rooms[1].polygon, box(*ROOM_B))
    assert all(r.source == "both" and r.support == pytest.approx(1.0) for r in rooms)
    assert rooms[0].polygon.intersection(rooms[1].polygon).area == 0


def test_a_missing_wall_keeps_the_network_line():
    faces = faces_of(ROOM_A, skip=("top",))
    network = shrunk(ROOM_A)  # its top edge at y = 2.8, where no wall was scanned
    evidence = evidence_for([box(*ROOM_A)], faces, TRANSFORM)
    room = fit_floorplan(plan_of([network], TRANSFORM), evidence).floorplan.rooms
    assert len(room) == 1
    assert same(room[0].polygon, box(0.0, 0.0, 4.0, 2.8))
    assert room[0].support == pytest.approx(9.6 / 13.6, abs=0.005)  # 2 x 2.8 + 4 of 13.6 m on walls


def test_an_l_shaped_room_gets_its_notch_from_the_walls():
    outline = Polygon([(0, 0), (5, 0), (5, 2), (3, 2), (3, 4), (0, 4)])
    ring = np.asarray(outline.exterior.coords)
    faces = []
    for a, b in zip(ring[:-1], ring[1:]):
        d = (b - a) / np.linalg.norm(b - a)
        faces.append(WallFace(tuple(a), tuple(b), (-d[1], d[0]), 0.0, 2.5, 200))
    transform = ImageTransform.fit((-0.5, -0.5), (5.5, 4.5), size=128)
    evidence = evidence_for([outline], faces, transform)
    network = box(0.2, 0.2, 4.8, 3.8)  # the network drew a rectangle over the notch
    rooms = fit_floorplan(plan_of([network], transform), evidence).floorplan.rooms
    assert len(rooms) == 1
    assert same(rooms[0].polygon, outline)
    assert len(rooms[0].coords) == 6


def test_a_room_seen_through_a_door_is_not_a_room_and_the_door_is_closed():
    door = (1.5, 2.4)  # a floor-to-ceiling gap in the right wall of room A
    faces = [f for f in faces_of(ROOM_A) if f.normal != (-1.0, 0.0)]
    faces += [WallFace((4.0, 0.0), (4.0, door[0]), (-1.0, 0.0), 0.0, 2.5, 80),
              WallFace((4.0, door[1]), (4.0, 3.0), (-1.0, 0.0), 0.0, 2.5, 40)]  # fmt: skip
    beyond = box(4.0 + WALL, 1.0, 6.5, 3.0)  # floor seen through the door, no walls around it
    evidence = evidence_for([box(*ROOM_A), beyond], faces, TRANSFORM)
    rooms = fit_floorplan(plan_of([shrunk(ROOM_A)], TRANSFORM), evidence).floorplan.rooms
    assert len(rooms) == 1
    assert same(rooms[0].polygon, box(*ROOM_A))


def test_a_room_the_network_missed_comes_from_the_walls_and_a_room_outside_goes():
    faces = faces_of(ROOM_A) + faces_of(ROOM_B)
    evidence = evidence_for([box(*ROOM_A), box(*ROOM_B)], faces, TRANSFORM)
    outside = box(1.0, 3.6, 3.0, 4.4)  # on clutter beyond the building
    rooms = fit_floorplan(plan_of([shrunk(ROOM_A), outside], TRANSFORM), evidence).floorplan.rooms
    assert [r.source for r in rooms] == ["both", "scan"]
    assert same(rooms[1].polygon, box(*ROOM_B))
    assert all(not r.polygon.intersects(outside) for r in rooms)


def test_a_network_room_across_a_wall_is_split_on_it():
    faces = faces_of(ROOM_A) + faces_of(ROOM_B)
    evidence = evidence_for([box(*ROOM_A), box(*ROOM_B)], faces, TRANSFORM)
    merged = box(0.2, 0.2, 7.8, 2.8)
    rooms = fit_floorplan(plan_of([merged], TRANSFORM), evidence).floorplan.rooms
    assert sorted(round(r.area_m2, 6) for r in rooms) == sorted([box(*ROOM_A).area, box(*ROOM_B).area])


# The open-plan rule (tests/fitting/test_open_plan.py) merges two rooms no wall divides; OPEN_CUTS turns it
# off where a test is about how the fit draws such a cut.
OPEN_CUTS = FitConfig(open_merge_max_wall=0)


def test_an_open_plan_split_with_no_wall_follows_the_network():
    open_plan = (0.0, 0.0, 8.0, 3.0)
    faces = faces_of(open_plan)
    evidence = evidence_for([box(*open_plan)], faces, TRANSFORM)
    kitchen, living = box(0.2, 0.2, 3.0, 2.8), box(3.0, 0.2, 7.8, 2.8)
    rooms = fit_floorplan(plan_of([kitchen, living], TRANSFORM), evidence, OPEN_CUTS).floorplan.rooms
    assert len(rooms) == 2
    assert same(rooms[0].polygon, box(0.0, 0.0, 3.0, 3.0)) and same(rooms[1].polygon, box(3.0, 0.0, 8.0, 3.0))


def test_diagonal_walls_stay_diagonal_and_corners_are_line_intersections():
    outline = Polygon([(0, 0), (4, 0), (4, 2), (2.5, 3.5), (0, 3.5)])
    ring = np.asarray(outline.exterior.coords)
    faces = []
    for a, b in zip(ring[:-1], ring[1:]):
        d = (b - a) / np.linalg.norm(b - a)
        # scanned faces stop short of the corners, as RANSAC extents do
        faces.append(WallFace(tuple(a + 0.05 * d), tuple(b - 0.05 * d), (-d[1], d[0]), 0.0, 2.5, 200))
    transform = ImageTransform.fit((-0.5, -0.5), (4.5, 4.0), size=128)
    evidence = evidence_for([outline], faces, transform)
    network = outline.buffer(-0.2, join_style="mitre")
    rooms = fit_floorplan(plan_of([network], transform), evidence).floorplan.rooms
    assert len(rooms) == 1
    assert same(rooms[0].polygon, outline, tol=1e-6)


def test_without_evidence_or_walls_the_network_rooms_come_back_with_a_warning():
    plan = plan_of([shrunk(ROOM_A)], TRANSFORM)
    result = fit_floorplan(plan, None)
    assert result.floorplan is plan and "no scene evidence" in result.warnings[0]
    one_wall = evidence_for([box(*ROOM_A)], faces_of(ROOM_A)[:1], TRANSFORM)
    result = fit_floorplan(plan, one_wall)
    assert result.floorplan is plan and "only 1 wall face" in result.warnings[0]
    no_transform = Floorplan(plan.rooms)
    assert fit_floorplan(no_transform, one_wall).floorplan is no_transform


L_ROOM = Polygon([(0, 0), (6, 0), (6, 3), (3, 3), (3, 1.5), (0, 1.5)])


def test_a_room_whose_walls_were_not_scanned_comes_from_the_footprint():
    """No closed cell and no network room: the footprint's outline is the room, not an empty plan."""
    faces = [
        WallFace((0.0, 0.0), (3.0, 0.0), (0.0, 1.0), 0.0, 2.5, 200),
        WallFace((6.0, 0.5), (6.0, 2.0), (-1.0, 0.0), 0.0, 2.5, 200),
    ]
    evidence = evidence_for([L_ROOM], faces, TRANSFORM)
    result = fit_floorplan(plan_of([], TRANSFORM), evidence)
    rooms = result.floorplan.rooms
    assert len(rooms) == 1 and rooms[0].source == "scan" and 0 < rooms[0].support < 0.5
    building = L_ROOM.buffer(WALL, join_style="mitre")  # the footprint holds the walls' thickness
    pixel = TRANSFORM.metres_per_pixel
    assert L_ROOM.difference(rooms[0].polygon).area < 1e-9  # no less than the room...
    # ...no more than its walls
    assert rooms[0].polygon.difference(building.buffer(pixel, join_style="mitre")).area < 1e-9
    assert len(rooms[0].polygon.exterior.coords) - 1 == 6  # the L's corners, no pixel staircase
    xs, ys = np.asarray(rooms[0].polygon.exterior.coords).T
    assert np.isclose(ys, 0.0).any() and np.isclose(xs, 6.0).any()  # on the two scanned faces, exactly
    assert "footprint is the room" in result.warnings[-1]


def test_when_the_walls_support_no_room_the_network_rooms_stay():
    faces = faces_of(ROOM_A, skip=("left", "right"))
    outside = evidence_for([box(*ROOM_A)], faces, TRANSFORM)
    outside.footprint[:] = False  # nothing inside the building: every cell is outside
    plan = plan_of([shrunk(ROOM_A)], TRANSFORM)
    result = fit_floorplan(plan, outside)
    assert result.floorplan is plan and "support none of the rooms" in result.warnings[-1]
    empty = fit_floorplan(plan_of([], TRANSFORM), outside)
    assert empty.floorplan.rooms == [] and "footprint holds none" in empty.warnings[-1]


def test_a_geometry_failure_inside_the_fitting_keeps_the_network_rooms(monkeypatch):
    def overlay_fails(*args, **kwargs):
        raise GEOSException("TopologyException: side location conflict")

    monkeypatch.setattr(fitting, "describe_cells", overlay_fails)
    faces = faces_of(ROOM_A)
    plan = plan_of([shrunk(ROOM_A)], TRANSFORM)
    result = fit_floorplan(plan, evidence_for([box(*ROOM_A)], faces, TRANSFORM))
    assert result.floorplan is plan and "geometry failed" in result.warnings[-1]


def test_a_wall_missing_from_both_faces_splits_the_rooms_on_its_hidden_faces():
    """No face of the wall between A and B was scanned, and the network drew one room over both: the
    wall's two faces found in the floor and ceiling it hides split them, each room on its own face."""
    room_a, room_b = (0.0, 0.0, 4.0, 5.0), (4.0 + WALL, 0.0, 8.0, 5.0)  # a 5 m wall between them
    transform = ImageTransform.fit((-0.5, -0.5), (8.5, 5.5), size=128)
    faces = faces_of(room_a, skip=("right",)) + faces_of(room_b, skip=("left",))
    evidence = evidence_for([box(*room_a), box(*room_b)], faces, transform)
    evidence.hidden_faces = [
        WallFace((4.0, 0.05), (4.0, 4.95), (-1.0, 0.0), 0.0, 2.6, 0),
        WallFace((4.0 + WALL, 4.95), (4.0 + WALL, 0.05), (1.0, 0.0), 0.0, 2.6, 0),
    ]
    merged = box(0.2, 0.2, 7.8, 4.8)
    rooms = fit_floorplan(plan_of([merged], transform), evidence).floorplan.rooms
    assert len(rooms) == 2
    a, b = sorted(rooms, key=lambda r: r.polygon.centroid.x)
    assert a.polygon.bounds[2] == pytest.approx(room_a[2], abs=1e-6)
    assert b.polygon.bounds[0] == pytest.approx(room_b[0], abs=1e-6)
    for config in (FitConfig(hidden_wall_min_m=0), FitConfig(hidden_wall_min_m=5.0)):  # off; the wall too short
        assert len(fit_floorplan(plan_of([merged], transform), evidence, config).floorplan.rooms) == 1


def two_rooms_with_the_wall_between_scanned_to(scanned_to: float, depth: float):
    """Rooms A and B, 4 m wide and ``depth`` deep, side by side; the wall between them scanned on both
    faces from y = 0 to ``scanned_to``; the network's two rooms drawn 0.2-0.3 m inside their walls."""
    room_a, room_b = (0.0, 0.0, 4.0, depth), (4.0 + WALL, 0.0, 8.0, depth)
    transform = ImageTransform.fit((-0.5, -0.5), (8.5, depth + 0.5), size=128)
    faces = faces_of(room_a, skip=("right",)) + faces_of(room_b, skip=("left",))
    faces += [WallFace((4.0, 0.0), (4.0, scanned_to), (-1.0, 0.0), 0.0, 2.5, 200),
              WallFace((4.0 + WALL, scanned_to), (4.0 + WALL, 0.0), (1.0, 0.0), 0.0, 2.5, 200)]  # fmt: skip
    evidence = evidence_for([box(*room_a), box(*room_b)], faces, transform)
    network = plan_of([box(0.2, 0.2, 3.7, depth - 0.2), box(4.42, 0.2, 7.8, depth - 0.2)], transform)
    return room_a, room_b, evidence, network


def test_a_hidden_wall_counts_where_both_its_faces_were_scanned_along_less_than_half_of_it():
    """The wall between A and B, 8 m long, was scanned on both faces along its first 2.2 m only, and found
    all along in the floor and ceiling it hides. The two faces side by side cover 2.2 m of it, not 4.4:
    under half, so the hidden wall stands, and A and B end on it all along, not on the network's lines
    0.3 m short of it past the scanned stretch."""
    room_a, room_b, evidence, network = two_rooms_with_the_wall_between_scanned_to(2.2, depth=8.0)
    evidence.hidden_faces = [
        WallFace((4.0, 0.05), (4.0, 7.95), (-1.0, 0.0), 0.0, 2.6, 0),
        WallFace((4.0 + WALL, 7.95), (4.0 + WALL, 0.05), (1.0, 0.0), 0.0, 2.6, 0),
    ]
    a, b = sorted(fit_floorplan(network, evidence).floorplan.rooms, key=lambda r: r.polygon.centroid.x)
    assert same(a.polygon, box(*room_a))
    assert same(b.polygon, box(*room_b))


def test_a_wall_scanned_from_both_sides_runs_on_across_its_missing_stretch():
    """The wall between A and B was scanned, both faces, only along its first 2.6 m of 6, and the network
    drew the two rooms 0.3 m short of it: the wall runs on to the far wall (2.8 m past its faces'
    extension, beyond the ``reach_m`` of a single face): A ends on its face all along, and B is a
    rectangle on the wall's line."""
    room_a, room_b, evidence, network = two_rooms_with_the_wall_between_scanned_to(2.6, depth=6.0)
    # a wall along 2.6 m of the 6 m between the rooms: the open-plan rule would make them one room
    rooms = fit_floorplan(network, evidence, OPEN_CUTS).floorplan.rooms
    assert len(rooms) == 2
    a, b = sorted(rooms, key=lambda r: r.polygon.centroid.x)
    assert same(a.polygon, box(*room_a))
    assert len(b.polygon.exterior.coords) == 5  # a rectangle...
    assert b.polygon.bounds[0] in (pytest.approx(4.0), pytest.approx(4.0 + WALL))  # ...on the wall's line
    short = FitConfig(wall_reach_m=FitConfig().reach_m, open_merge_max_wall=0)  # run on as a single face
    a, b = sorted(fit_floorplan(network, evidence, short).floorplan.rooms, key=lambda r: r.polygon.centroid.x)
    assert not same(a.polygon, box(*room_a))  # above the wall's end the network's line stays


@pytest.mark.parametrize("floor_seen", [False, True])
def test_a_strip_behind_a_full_height_cupboard_is_no_room_unless_its_floor_was_seen(floor_seen):
    """A cupboard's full-height front runs 0.7 m in front of room A's top wall, and the network drew a room
    in the strip behind it too. With its floor unseen (the cupboard's inside) the strip is no room; a
    closet as narrow whose floor the scanner saw is one."""
    room, strip = (0.0, 0.0, 4.0, 2.3), (0.0, 2.3, 4.0, 3.0)  # the strip: 0.6 m wide by 2 area / perimeter
    faces = faces_of((0.0, 0.0, 4.0, 3.0), skip=()) + [WallFace((4.0, 2.3), (0.0, 2.3), (0.0, -1.0), 0.0, 2.5, 200)]
    seen_floor = box(*room) if not floor_seen else box(0.0, 0.0, 4.0, 3.0)
    evidence = SceneEvidence(faces, mask_of(seen_floor, TRANSFORM),
                             mask_of(box(0.0, 0.0, 4.0, 3.0).buffer(WALL, join_style="mitre"), TRANSFORM))  # fmt: skip
    network = plan_of([shrunk(room), box(0.1, 2.35, 3.9, 2.95)], TRANSFORM)
    rooms = fit_floorplan(network, evidence).floorplan.rooms
    assert same(rooms[0].polygon, box(*room))
    assert len(rooms) == (2 if floor_seen else 1)
    if floor_seen:  # its side of the cupboard's back was not scanned: the network's line stays there
        assert rooms[1].polygon.intersection(box(*strip)).area / rooms[1].polygon.union(box(*strip)).area > 0.9
    else:
        assert len(fit_floorplan(network, evidence, FitConfig(strip_width_m=0)).floorplan.rooms) == 2  # rule off


@pytest.mark.parametrize("counter_y, is_wall", [(2.0, False), (0.2, True)])
def test_a_low_face_across_a_narrow_room_is_furniture_and_one_along_its_wall_is_not(counter_y, is_wall):
    """A counter's front, 1 m high against 2.5 m walls, runs across a 1.5 m wide room, and its fitted plane
    runs 0.2 m on into the walls at both ends: furniture, though most of its length lies within 0.25 m of
    the network's outline or beyond it. The same face 0.2 m from the room's bottom wall may be that wall,
    seen only low."""
    rect = (0.0, 0.0, 1.5, 4.0)
    counter = WallFace((1.7, counter_y), (-0.2, counter_y), (0.0, -1.0), 0.0, 1.0, 80)
    transform = ImageTransform.fit((-0.5, -0.5), (2.0, 4.5), size=128)
    evidence = evidence_for([box(*rect)], faces_of(rect) + [counter], transform)
    result = fit_floorplan(plan_of([shrunk(rect, 0.15)], transform), evidence)
    assert result.stats["wall_faces"] == (5 if is_wall else 4)
    assert len(result.floorplan.rooms) == 1


def test_a_pathological_arrangement_is_bounded_in_time():
    rng = np.random.default_rng(0)
    faces = []
    for _ in range(1000):
        a = rng.uniform(0, 8, 2) * [1, 3 / 8]
        angle = rng.uniform(0, np.pi)
        d = np.array([np.cos(angle), np.sin(angle)])
        faces.append(WallFace(tuple(a), tuple(a + rng.uniform(0.3, 3) * d), (-d[1], d[0]), 0.0, 2.5, 50))
    evidence = evidence_for([box(0, 0, 8, 3)], faces, TRANSFORM)
    start = time.perf_counter()
    result = fit_floorplan(plan_of([shrunk(ROOM_A)], TRANSFORM), evidence, FitConfig(time_limit_s=2.0))
    assert time.perf_counter() - start < 10.0
    assert not any("fitting to the longest" in w for w in result.warnings)  # no face is dropped any more
    assert any("crossings" in w for w in result.warnings) and result.floorplan.rooms[0].source == "network"


def test_config_refuses_negative_values():
    with pytest.raises(Exception, match="extend_m"):
        FitConfig(extend_m=-1).validate()
    with pytest.raises(Exception, match="enclosure_rays"):
        FitConfig(enclosure_rays=0).validate()  # a cell's enclosure is a fraction of its rays


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (0.0, -0.3)])
def test_a_room_open_to_a_sparsely_seen_space_stays_the_network_room(shift):
    """A room open on one side: its side walls run on into a larger space that the scanner saw only
    through the opening (about half its pixels in the footprint), up to a far wall. However the network's
    open edge falls, the room must not take in the space beyond."""
    room, hall = (0.0, 0.0, 4.0, 3.0), (0.0, 0.0, 8.0, 3.0)
    faces = [f for f in faces_of(hall) if f.normal != (1.0, 0.0)] + [faces_of(room)[2]]  # no wall at x = 4
    evidence = evidence_for([box(*room)], faces, TRANSFORM)
    ys, xs = np.mgrid[0 : TRANSFORM.height, 0 : TRANSFORM.width]
    evidence.footprint |= mask_of(box(4.0, 0.0, 8.0, 3.0), TRANSFORM) & ((xs + ys) % 2 == 0)  # every other pixel
    network = shapely.affinity.translate(shrunk(room), *shift)
    rooms = fit_floorplan(plan_of([network], TRANSFORM), evidence, FitConfig()).floorplan.rooms
    assert len(rooms) == 1
    assert rooms[0].polygon.bounds[2] <= 4.0 + 0.3 + 1e-6  # ends at the network's open edge, not at x = 8
    assert rooms[0].area_m2 >= 0.9 * network.intersection(box(*hall)).area


@pytest.mark.parametrize("network_right", [3.0, 5.0])
def test_an_open_edge_moves_to_where_the_scan_stops_seeing_the_room(network_right):
    """No wall at x = 4 and nothing seen beyond it: the network's open edge, a metre short of that or a
    metre past it, moves onto the footprint's edge."""
    room = (0.0, 0.0, 4.0, 3.0)
    faces = faces_of(room, skip=("right",))
    evidence = evidence_for([box(*room)], faces, TRANSFORM)
    network = box(0.2, 0.2, network_right, 2.8)
    rooms = fit_floorplan(plan_of([network], TRANSFORM), evidence).floorplan.rooms
    assert len(rooms) == 1
    x0, y0, x1, y1 = rooms[0].polygon.bounds
    assert (x0, y0, y1) == pytest.approx((0.0, 0.0, 3.0), abs=1e-6)
    assert x1 == pytest.approx(4.0 + WALL, abs=TRANSFORM.metres_per_pixel)  # the footprint holds the wall's width
    assert len(rooms[0].coords) == 4


def test_an_open_edge_inside_a_seen_open_plan_keeps_the_network_line():
    open_plan = (0.0, 0.0, 8.0, 3.0)
    evidence = evidence_for([box(*open_plan)], faces_of(open_plan), TRANSFORM)
    kitchen, living = box(0.2, 0.2, 3.0, 2.8), box(3.0, 0.2, 7.8, 2.8)
    rooms = fit_floorplan(plan_of([kitchen, living], TRANSFORM), evidence, OPEN_CUTS).floorplan.rooms
    assert [r.polygon.bounds for r in rooms] == [(0.0, 0.0, 3.0, 3.0), (3.0, 0.0, 8.0, 3.0)]


def test_an_open_edge_does_not_move_across_a_wall():
    """Room A's network edge stops 1 m short of its right wall; beyond that wall a narrow room ends the
    footprint 2.2 m out. The edge must not jump across the wall to that end."""
    room_a, narrow = (0.0, 0.0, 4.0, 3.0), (4.0 + WALL, 0.0, 5.1, 3.0)
    faces = faces_of(room_a) + faces_of(narrow)
    evidence = evidence_for([box(*room_a), box(*narrow)], faces, TRANSFORM)
    rooms = fit_floorplan(plan_of([box(0.2, 0.2, 3.0, 2.8)], TRANSFORM), evidence).floorplan.rooms
    assert same(rooms[0].polygon, box(*room_a))
    assert all(r.polygon.intersection(box(*room_a)).area < 1e-6 for r in rooms[1:])


def test_a_room_only_the_other_views_draw_is_fitted_from_them():
    # room B's own walls seen in stretches, with door-sized gaps: too little wall for a room of the walls alone
    stretches = [piece for face in faces_of(ROOM_B, skip=("left",)) for piece in _with_gaps(face, 0.55)]
    faces = faces_of(ROOM_A) + stretches
    evidence = evidence_for([box(*ROOM_A), box(*ROOM_B)], faces, TRANSFORM)
    plan = plan_of([shrunk(ROOM_A)], TRANSFORM)
    alone = fit_floorplan(plan, evidence).floorplan.rooms
    assert len(alone) == 1
    views = [[Room(shrunk(ROOM_A), id=0, score=0.9), Room(shrunk(ROOM_B), id=1, score=0.7)]] * 7
    result = fit_floorplan(plan, evidence, other_views=views)
    rooms = result.floorplan.rooms
    assert len(rooms) == 2 and same(rooms[0].polygon, box(*ROOM_A))
    found = rooms[1].polygon
    assert found.intersection(box(*ROOM_B)).area / found.union(box(*ROOM_B)).area > 0.85
    assert rooms[1].source == "both" and rooms[1].score == 0.7
    assert result.floorplan.provenance["fit"]["views"] == 8


def test_the_other_views_outvote_a_split_that_no_wall_supports():
    open_plan = (0.0, 0.0, 8.0, 3.0)
    evidence = evidence_for([box(*open_plan)], faces_of(open_plan), TRANSFORM)
    plan = plan_of([box(0.2, 0.2, 3.0, 2.8), box(3.0, 0.2, 7.8, 2.8)], TRANSFORM)
    assert len(fit_floorplan(plan, evidence, OPEN_CUTS).floorplan.rooms) == 2
    whole = [[Room(shrunk(open_plan), id=0, score=0.9)]] * 7
    rooms = fit_floorplan(plan, evidence, OPEN_CUTS, other_views=whole).floorplan.rooms
    assert len(rooms) == 1 and same(rooms[0].polygon, box(*open_plan))


VIEW_SPLITS = [4.0, 4.05, 3.95, 4.1, 3.9, 4.02, 4.3]  # where each other view puts an unscanned wall


def test_the_views_split_a_room_at_a_wall_the_scan_missed():
    walls = faces_of(ROOM_A, skip=("right",)) + faces_of(ROOM_B, skip=("left",))  # missed from both faces
    evidence = evidence_for([box(*ROOM_A), box(*ROOM_B)], walls, TRANSFORM)
    plan = plan_of([box(0.2, 0.2, 7.8, 2.8)], TRANSFORM)  # the plan's own pass merged the two rooms
    half_wall = WALL / 2  # each view draws the two rooms a wall's thickness apart, about its split
    views = [[Room(box(0.2, 0.2, x - half_wall, 2.8), id=0, score=0.8),
              Room(box(x + half_wall, 0.2, 7.8, 2.8), id=1, score=0.8)] for x in VIEW_SPLITS]  # fmt: skip
    config = FitConfig(view_edge_quorum=0, open_merge_max_wall=0)
    without = fit_floorplan(plan, evidence, config, other_views=views).floorplan.rooms
    assert len(without) == 1  # no line to split on: the arrangement had only the plan's own edges
    rooms = fit_floorplan(plan, evidence, OPEN_CUTS, other_views=views).floorplan.rooms
    assert len(rooms) == 2
    # the wall was missed from both faces and found in no floor or ceiling gap: nothing in the scan divides
    # the two rooms; the default keeps the views' split, the open-plan rule (opt-in) makes them one, the
    # price it pays on generator 2's missing walls
    assert len(fit_floorplan(plan, evidence, other_views=views).floorplan.rooms) == 2
    open_plan = FitConfig(open_plan=True)
    assert len(fit_floorplan(plan, evidence, open_plan, other_views=views).floorplan.rooms) == 1
    left, right = sorted(rooms, key=lambda r: r.polygon.centroid.x)
    faces = [x + side * half_wall for x in VIEW_SPLITS for side in (-1, 1)]  # both rooms' open edges: one line
    assert left.polygon.bounds[2] == pytest.approx(np.median(faces), abs=1e-6)
    assert left.polygon.union(right.polygon).area == pytest.approx(8.0 * 3.0, abs=1e-6)
    assert left.polygon.intersection(right.polygon).area < 1e-9


def _with_gaps(face: WallFace, gap: float) -> list[WallFace]:
    """The face less ``gap`` at each end and ``2 gap`` in its middle, as two faces."""
    a, b = np.asarray(face.start), np.asarray(face.end)
    length = float(np.linalg.norm(b - a))
    u = (b - a) / length
    cuts = [(gap, length / 2 - gap), (length / 2 + gap, length - gap)]
    return [WallFace(tuple(a + s * u), tuple(a + e * u), face.normal, face.z_min, face.z_max, 50) for s, e in cuts]


def test_a_wall_that_changes_thickness_where_another_joins_it_gives_its_room_the_step():
    # the room's south side: a 15 cm wall to x = 3, a 12.5 cm one beyond, where a 10 cm wall joins from the
    # south between two rooms; the two faces lie 2.5 cm apart, closer than the arrangement's merge distance
    room = (0.0, 0.0, 6.0, 3.0)
    south_west, south_east = (0.0, -3.0, 2.95, -0.15), (3.05, -3.0, 6.0, -0.125)
    faces = faces_of(room, skip=("bottom",)) + faces_of(south_west) + faces_of(south_east)
    faces += [WallFace((0.0, 0.0), (3.0, 0.0), (0.0, 1.0), 0.0, 2.5, 200),
              WallFace((3.0, 0.025), (6.0, 0.025), (0.0, 1.0), 0.0, 2.5, 200)]  # fmt: skip
    truth = Polygon([(0.0, 0.0), (3.0, 0.0), (3.0, 0.025), (6.0, 0.025), (6.0, 3.0), (0.0, 3.0)])
    transform = ImageTransform.fit((-0.5, -3.5), (6.5, 3.5), size=128)
    evidence = evidence_for([truth, box(*south_west), box(*south_east)], faces, transform)
    plan = plan_of([shrunk(room), shrunk(south_west), shrunk(south_east)], transform)
    stepped = fit_floorplan(plan, evidence).floorplan.rooms[0].polygon
    assert same(stepped, truth)
    level = fit_floorplan(plan, evidence, FitConfig(step_max_m=0.0)).floorplan.rooms[0].polygon
    assert len(level.exterior.coords) == 5  # on the merged line between the two faces
