"""Evidence-fitted floorplans: the network proposes the rooms, the scan decides their geometry.

``fit_floorplan(plan, evidence)`` takes FRI-Net's rooms (world metres) and the scene evidence (wall
faces, free space, footprint) and returns rooms whose edges lie on the scanned wall faces:

1. wall faces become merged wall lines, extended across corners and door-sized gaps
   (:mod:`~frinet_cli.fitting.arrangement`), plus the network edges no wall supports, and those that
   enough of the other views agree on (:mod:`~frinet_cli.fitting.view_edges`);
2. the lines cut the plane into cells (shapely's ``polygonize``); each cell is measured against the
   footprint, the free space and the network rooms (:mod:`~frinet_cli.fitting.cells`);
3. network rooms and wall-enclosed regions propose rooms made of cells; one integer programme picks the
   best non-overlapping set (:mod:`~frinet_cli.fitting.selection`), and two chosen rooms with no
   full-height wall along most of the boundary between them become one (:mod:`~frinet_cli.fitting.open_plan`);
4. each chosen room's edges go onto the faces that run along them, stepped where a wall joining from
   behind changes the wall's thickness (:mod:`~frinet_cli.fitting.steps`).

Where the evidence cannot carry a plan (no evidence, fewer than two wall faces, a pathological
arrangement past the time limit), the network's rooms come back unchanged with a warning.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from shapely import Polygon, box
from shapely.errors import GEOSException

from frinet_cli.core.evidence import SceneEvidence
from frinet_cli.core.floorplan import Floorplan, Room
from frinet_cli.fitting.arrangement import (
    cells_of,
    face_pairs,
    face_tiles,
    merged_intervals,
    network_edges,
    reach_out,
    two_faced,
    wall_lines,
    walls_between_rooms,
    walls_top,
)
from frinet_cli.fitting.cells import describe_cells
from frinet_cli.fitting.config import FitConfig, ImageEvidenceConfig
from frinet_cli.fitting.footprint import footprint_room
from frinet_cli.fitting.invariants import plan_to_rules
from frinet_cli.fitting.open_edges import open_edges_to_footprint
from frinet_cli.fitting.open_plan import merge_open_rooms
from frinet_cli.fitting.selection import hypotheses, select, without_overlaps
from frinet_cli.fitting.steps import on_their_faces
from frinet_cli.fitting.view_edges import agreed_open_edges

__all__ = ["FIT_VIEWS", "FitConfig", "FitResult", "ImageEvidenceConfig", "fit_floorplan"]

# The network's passes a fitted plan draws on by default: the image and its turned or mirrored copies,
# all 8 symmetries of the square (the number of passes is an option of the plan's configuration).
FIT_VIEWS = 8


@dataclass
class FitResult:
    floorplan: Floorplan
    warnings: list[str] = field(default_factory=list)
    stats: dict = field(default_factory=dict)


def fit_floorplan(
    plan: Floorplan, evidence: SceneEvidence | None, config: FitConfig = FitConfig(),
    other_views: Sequence[Sequence[Room]] = (),
) -> FitResult:  # fmt: skip
    """Rooms of ``plan`` fitted to ``evidence``; ``plan.transform`` maps the evidence masks' pixels.
    ``other_views``: the network's rooms (world metres) from more passes over the same scene, on turned
    or mirrored copies of its image; each proposes rooms too, and the network term counts their votes."""
    config = config.validate()
    try:
        result = _fit(plan, evidence, config, other_views)
    except GEOSException as error:  # floating-point overlay on a pathological arrangement: keep the plan
        return _fallback(plan, f"the wall arrangement's geometry failed ({error})")
    result.floorplan, dropped = plan_to_rules(result.floorplan)  # no overlaps, no holes drawn filled
    result.stats.update({"rooms_dropped_by_rules": dropped} if dropped else {})
    return result


def _fit(plan: Floorplan, evidence: SceneEvidence | None, config: FitConfig, other_views,
         in_tile: bool = False) -> FitResult:  # fmt: skip
    start = time.perf_counter()
    if evidence is None:
        return _fallback(plan, "no scene evidence for this input (an image without walls to fit to)")
    if plan.transform is None:
        return _fallback(plan, "the plan has no image transform to relate it to the evidence")
    faces = _full_height(evidence.faces, [r.polygon for r in plan.rooms], config)
    hidden = _unscanned_walls(evidence, faces, config)
    faces = sorted(faces + hidden, key=lambda f: -f.length)
    warnings = []
    if (len(faces) > config.max_faces or len(plan.rooms) > config.max_rooms) and not in_tile:
        return _fit_in_tiles(plan, evidence, config, other_views, _faces_per_tile(len(faces), plan, config))
    if len(faces) < 2:
        return _fallback(plan, f"only {len(faces)} wall face(s) found", warnings, evidence, config)

    lines = wall_lines(faces, config)
    # Running lines on and adding the network's edges only adds crossings: an arrangement whose wall lines
    # alone cross too often is refused before that work (quadratic in a pathological tangle of faces).
    crossings = _crossings([s for line in lines for s in line.segments(config.extend_m)])
    if crossings > config.max_crossings:
        reason = f"{crossings} wall-line crossings (more than {config.max_crossings})"
        return _fallback(plan, reason, warnings, evidence, config)
    network = open_edges_to_footprint([room.polygon for room in plan.rooms], lines, faces, evidence.footprint,
                                      plan.transform, config)
    moved_views = [
        open_edges_to_footprint([room.polygon for room in rooms], lines, faces, evidence.footprint, plan.transform,
                                config)
        for rooms in other_views
    ]  # fmt: skip
    edges = network_edges(network, lines, config) + agreed_open_edges(moved_views, network, lines, config)
    # A wall between two rooms (both faces scanned) that stops short in the scan most likely goes on where
    # it lost a stretch; a single face (the outer wall, a furniture front) runs on only ``reach_m``.
    wall_segments, reaches = [], []
    pairs = face_pairs(faces, config)
    for line, both in zip(lines, two_faced(lines, pairs, config)):
        extended = line.segments(config.extend_m)
        wall_segments += extended
        reaches += [config.wall_reach_m if both else config.reach_m] * len(extended)
    segments = reach_out(wall_segments, edges, reaches, config.overshoot_m)
    segments += edges
    crossings = _crossings(segments)
    if crossings > config.max_crossings:
        reason = f"{crossings} wall-line crossings (more than {config.max_crossings})"
        return _fallback(plan, reason, warnings, evidence, config)
    # each face buffered on its own, then merged: buffering the merged lines gives the same band ~7x slower
    walls = shapely.union_all(shapely.buffer([s for line in lines for s in line.scanned()], config.wall_band_m))
    shapely.prepare(walls)  # asked whether it meets each cell boundary and each room outline
    # the walls between rooms: both faces scanned side by side, or found in the floor and ceiling they hide
    kept = set(faces)
    between = walls_between_rooms(pairs) + [shapely.LineString([f.start, f.end]) for f in hidden if f in kept]
    dividers = shapely.union_all(shapely.buffer(between, config.wall_band_m))
    shapely.prepare(dividers)
    frame = _frame(evidence, plan, segments)
    cells = cells_of(segments, frame)
    if time.perf_counter() - start > config.time_limit_s:
        return _fallback(plan, f"the wall arrangement took over {config.time_limit_s:g} s", warnings, evidence, config)
    views = [list(zip(network, [room.score for room in plan.rooms]))]
    for rooms, moved in zip(other_views, moved_views):
        views.append(list(zip(moved, [room.score for room in rooms])))
    described = describe_cells(cells, views, evidence, plan.transform, walls, lines, config, dividers, in_tile)
    candidates = hypotheses(described, walls, config)
    left = config.time_limit_s - (time.perf_counter() - start)
    chosen = select(candidates, len(cells), max(left, 0.1)) if left > 0 else None
    if chosen is None:
        reason = f"room selection did not finish within {config.time_limit_s:g} s"
        return _fallback(plan, reason, warnings, evidence, config)

    chosen = merge_open_rooms(chosen, faces, evidence, walls, config)
    if evidence.source == "scan":  # faces found in an image hold a pixel, not the centimetres of a step
        chosen = [replace(h, polygon=on_their_faces(h.polygon, faces, config)) for h in chosen]
    rooms = _rooms(chosen)
    if not rooms:
        return _fallback(plan, "the scan's walls support none of the rooms", warnings, evidence, config)
    provenance = {**_provenance(config, evidence), "views": 1 + len(other_views)}
    fitted = replace(plan, rooms=rooms, provenance={**plan.provenance, "fit": provenance})
    stats = {
        "wall_faces": len(faces), "wall_lines": len(lines), "cells": len(cells), "hypotheses": len(candidates),
        "network_rooms": len(plan.rooms), "rooms": len(rooms), "seconds": time.perf_counter() - start,
    }  # fmt: skip
    return FitResult(fitted, warnings, stats)


def _crossings(segments: list) -> int:
    return len(shapely.STRtree(segments).query(segments, predicate="crosses")[0]) // 2


def _faces_per_tile(faces: int, plan: Floorplan, config: FitConfig) -> int:
    """The arrangement's cost grows with the square of its faces and the room selection's faster than its
    rooms: a floor is fitted in tiles of half ``max_faces`` faces at most, and of about ``tile_rooms``
    network rooms' worth of faces."""
    rooms_share = faces * config.tile_rooms // max(len(plan.rooms), 1)
    return max(min(config.max_faces // 2, rooms_share), 1)


def _fit_in_tiles(
    plan: Floorplan, evidence: SceneEvidence, config: FitConfig, other_views, faces_per_tile: int
) -> FitResult:
    """A plan with more than ``max_faces`` faces (a whole floor) fitted tile by tile, no face left out:
    an arrangement's cost grows with the square of its faces (every face against every other), the
    tiles' with their number. Each tile fits the network rooms that reach into it to the walls near it
    and keeps the rooms whose centroid lies in its core (:func:`~frinet_cli.fitting.arrangement.face_tiles`)."""
    tiles = face_tiles([*evidence.faces, *evidence.hidden_faces], [room.polygon for room in plan.rooms],
                       faces_per_tile, config.tile_margin_m)  # fmt: skip
    rooms: list[Room] = []
    warnings: list[str] = []
    stats: dict = {"tiles": len(tiles)}
    provenance = None
    for tile in tiles:
        region = box(*tile.reach)

        def near(candidates, region=region):
            return [room for room in candidates if room.polygon.intersects(region)]

        network = near(plan.rooms)
        part = _fit(
            replace(plan, rooms=network),
            replace(evidence, faces=tile.near(evidence.faces), hidden_faces=tile.near(evidence.hidden_faces)),
            config, [near(rooms) for rooms in other_views], in_tile=True,
        )  # fmt: skip
        rooms += [room for room in part.floorplan.rooms if _owned(room, network, tile)]
        warnings += [w for w in part.warnings if w not in warnings]
        for key in ("wall_faces", "wall_lines", "cells", "hypotheses", "rooms"):
            stats[key] = stats.get(key, 0) + part.stats.get(key, 0)
        if provenance is None and "fit" in part.floorplan.provenance:
            provenance = part.floorplan.provenance["fit"]
    rooms = [replace(room, id=index, label=f"room {index + 1}") for index, room in enumerate(rooms)]
    fit = {**(provenance or _provenance(config, evidence)), "tiles": len(tiles)}
    return FitResult(replace(plan, rooms=rooms, provenance={**plan.provenance, "fit": fit}), warnings, stats)


def _owned(room: Room, network: list[Room], tile) -> bool:
    """Whether a room fitted in ``tile`` is the tile's to keep: a network room's fit where the tile owns
    that network room's centroid (a neighbour's room fitted without all of its walls is the neighbour's),
    a room the scan alone proposed where the tile owns its own centroid."""
    if room.source != "scan" and network:
        overlaps = [room.polygon.intersection(other.polygon).area for other in network]
        room = network[int(np.argmax(overlaps))]
    return tile.owns(*room.polygon.centroid.coords[0])


def _full_height(faces, network: list[Polygon], config: FitConfig):
    """The faces that can be walls. A face well inside a network room whose top stays below the walls'
    tops is a wardrobe's or a shelf's front, and would otherwise split its room; a low face near a room's
    outline is kept (a wall whose upper part the scanner did not see). Faces without heights (found in
    an image) all count."""
    ceiling = walls_top(faces)
    if ceiling is None or not network:
        return list(faces)
    rooms = shapely.unary_union(network)
    cores = shapely.unary_union([room.buffer(-config.furniture_inset_m) for room in network])

    def furniture(face) -> bool:
        if face.z_max <= face.z_min or face.z_max >= ceiling - config.wall_top_margin_m:
            return False
        segment = shapely.LineString([face.start, face.end])
        # mostly inside: a shelf or a screen that runs across a room touches its walls at both ends. Measured
        # on the part inside the rooms: a plane fitted across a narrow room runs on into its walls.
        in_rooms = segment.intersection(rooms).length
        return (in_rooms >= config.furniture_inside_fraction * segment.length
                and segment.intersection(cores).length >= config.furniture_inside_fraction * in_rooms)

    return [f for f in faces if not furniture(f)]


def _unscanned_walls(evidence: SceneEvidence, faces, config: FitConfig) -> list:
    """The hidden walls' faces (found in the floor and ceiling the wall hides) of ``hidden_wall_min_m``
    or more, where scanned faces run along less than half of them."""
    if config.hidden_wall_min_m <= 0:
        return []
    found = [f for f in evidence.hidden_faces if f.length >= config.hidden_wall_min_m]
    if not found or not faces:
        return found
    scanned = [shapely.LineString([f.start, f.end]) for f in faces]
    tree = shapely.STRtree(scanned)
    kept = []
    for face in found:
        segment = shapely.LineString([face.start, face.end])
        band = segment.buffer(config.hidden_scanned_m, cap_style="flat")
        near = [scanned[i] for i in tree.query(band, predicate="intersects")]
        if _covered_along(face, near, band) < 0.5 * segment.length:
            kept.append(face)
    return kept


def _covered_along(face, segments, band) -> float:
    """How much of ``face``'s length the parts of ``segments`` inside ``band`` cover, measured along the
    face: the two faces of one wall, side by side, cover its stretch once."""
    start = np.asarray(face.start, dtype=np.float64)
    direction = (np.asarray(face.end, dtype=np.float64) - start) / max(face.length, 1e-12)
    intervals = []
    for piece in shapely.get_parts(shapely.intersection(segments, band)):
        coords = shapely.get_coordinates(piece)
        if len(coords) < 2:
            continue
        t = (coords - start) @ direction
        intervals.append((max(float(t.min()), 0.0), min(float(t.max()), face.length)))
    return sum(hi - lo for lo, hi in merged_intervals(intervals))


def _frame(evidence: SceneEvidence, plan: Floorplan, segments) -> Polygon:
    """A box around everything, a metre out, so that polygonize closes every cell."""
    h, w = evidence.footprint.shape
    corners = plan.transform.pixel_to_world(
        np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    )
    bounds = np.array([corners.min(axis=0), corners.max(axis=0)])
    if segments:
        seg_bounds = np.array(shapely.MultiLineString([list(s.coords) for s in segments]).bounds).reshape(2, 2)
        bounds = np.array([np.minimum(bounds[0], seg_bounds[0]), np.maximum(bounds[1], seg_bounds[1])])
    return box(*(bounds[0] - 1.0), *(bounds[1] + 1.0))


def _rooms(chosen) -> list[Room]:
    """Rooms in the network's order (then the scan's, largest first), with provenance; any overlap left by
    the outline simplification goes to the room already placed."""
    ordered = sorted(
        chosen,
        key=lambda h: (h.network_room is None, h.network_room if h.network_room is not None else -h.polygon.area),
    )
    rooms: list[Room] = []
    for hypothesis, polygon in zip(ordered, without_overlaps([h.polygon for h in ordered])):
        if polygon is None:
            continue
        seen = hypothesis.network_score is not None
        score = hypothesis.network_score if seen else round(hypothesis.support, 4)
        index = len(rooms)
        rooms.append(
            Room(polygon, id=index, label=f"room {index + 1}", score=score, source="both" if seen else "scan",
                 support=round(hypothesis.support, 4))
        )  # fmt: skip
    return rooms


def _fallback(plan: Floorplan, reason: str, warnings: list[str] | None = None,
              evidence: SceneEvidence | None = None, config: FitConfig = FitConfig()) -> FitResult:
    """The network's rooms unchanged; where it has none, the footprint's largest part as one room, so that
    a scan that plainly shows a room never gives an empty plan."""
    warnings = list(warnings or [])
    if plan.rooms or evidence is None or plan.transform is None:
        message = f"fitting skipped: {reason}; the network's rooms are kept"
        return FitResult(plan, [*warnings, message], {"fallback": reason})
    polygon = footprint_room(evidence.footprint, plan.transform, evidence.faces, config)
    if polygon is None:
        message = f"fitting skipped: {reason}; the network found no room and the footprint holds none"
        return FitResult(plan, [*warnings, message], {"fallback": reason})
    walls = shapely.unary_union([shapely.LineString([f.start, f.end]) for f in evidence.faces])
    support = polygon.exterior.intersection(walls.buffer(config.footprint_wall_m)).length / polygon.exterior.length
    room = Room(polygon, id=0, label="room 1", score=round(support, 4), source="scan", support=round(support, 4))
    fitted = replace(plan, rooms=[room], provenance={**plan.provenance, "fit": _provenance(config, evidence)})
    message = f"{reason}, and the network found no room: the scan's footprint is the room"
    return FitResult(fitted, [*warnings, message], {"fallback": reason, "rooms": 1})


def _provenance(config: FitConfig, evidence: SceneEvidence) -> dict:
    return {"method": "evidence", "evidence": evidence.source, "config": config.to_dict()}
