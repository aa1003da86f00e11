"""Room edges put back on their own wall faces, steps included.

The arrangement merges faces within ``merge_offset_m`` into one least-squares line, and the outline
simplification removes edges shorter than ``simplify_m``: both keep millimetre noise from making
corners. But a room's side often *is* stepped by a few centimetres: where the walls behind it change
thickness (a 12 cm partition meeting a 20 cm one), its face jumps at the junction. The scan shows both
faces to the millimetre. Here each outline edge is split where the faces along it change offset by at
least ``step_min_m`` (and at most ``step_max_m``) and a wall joins its wall from behind, at that wall's
middle; faces that step with no wall joining there (a radiator, a scan's drift) give one level between
them. Each piece is moved onto its own faces and the corners are recomputed as crossings of the pieces'
lines. An edge that faces run along for less than half its length, or one whose faces lie side by side a
step apart, stays where it is.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from shapely import Polygon

from frinet_cli.core.evidence import WallFace
from frinet_cli.fitting.arrangement import room_edges
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.simplify import cross, crossing


def on_their_faces(polygon: Polygon, faces: Sequence[WallFace], config: FitConfig) -> Polygon:
    """``polygon`` with each edge on the faces that run along it, stepped where they step; the polygon
    unchanged where the result would be invalid, or a corner would move by more than a few ``step_max_m``."""
    if config.step_max_m <= 0 or not faces:
        return polygon
    edges = list(room_edges(polygon))  # (a, b, length, unit, inward), counter-clockwise
    n = len(edges)
    if n < 3:
        return polygon
    face_ends = np.array([[f.start, f.end] for f in faces], dtype=np.float64)  # (m, 2, 2)
    face_normals = np.array([f.normal for f in faces], dtype=np.float64)
    pieces = [_pieces(a, length, unit, inward, face_ends, face_normals, config) for a, _, length, unit, inward in edges]
    if all(len(p) == 1 and p[0][1] == 0.0 for p in pieces):
        return polygon
    out = []
    for i, (a, _, _, unit, inward) in enumerate(edges):
        prev_a, _, _, prev_unit, prev_inward = edges[i - 1]
        # the corner: the previous edge's last piece crossing this edge's first
        p = prev_a + pieces[i - 1][-1][1] * prev_inward
        q = a + pieces[i][0][1] * inward
        corner = crossing(p, prev_unit, q, unit) if abs(cross(prev_unit, unit)) > 1e-3 else None
        if corner is None:
            corner = q
        if np.linalg.norm(corner - a) > 3 * config.step_max_m:
            return polygon
        out.append(corner)
        for (s_end, offset), (_, next_offset) in zip(pieces[i][:-1], pieces[i][1:]):
            out.append(a + s_end * unit + offset * inward)
            out.append(a + s_end * unit + next_offset * inward)
    stepped = Polygon(out)
    if not stepped.is_valid or abs(stepped.area - polygon.area) > config.step_max_m * polygon.exterior.length:
        return polygon
    return stepped


def _pieces(a: np.ndarray, length: float, unit: np.ndarray, inward: np.ndarray, face_ends: np.ndarray,
            face_normals: np.ndarray, config: FitConfig) -> list[tuple[float, float]]:  # fmt: skip
    """The edge from ``a`` (``length`` along ``unit``, the room on the ``inward`` side) as consecutive
    pieces ``(end along the edge, offset into the room)``; the last one ends at the edge's end.
    ``[(length, 0.0)]``: the edge stays as it is."""
    unchanged = [(length, 0.0)]
    facing = face_normals @ inward >= np.cos(np.radians(config.step_parallel_deg))
    if not facing.any():
        return unchanged
    along = (face_ends[facing] - a) @ unit  # (k, 2)
    across = (face_ends[facing] - a) @ inward
    lo = np.clip(along.min(axis=1), 0.0, length)
    hi = np.clip(along.max(axis=1), 0.0, length)
    offset = across.mean(axis=1)
    near = (np.abs(offset) <= config.step_max_m) & (hi - lo >= config.step_min_run_m)
    if not near.any():
        return unchanged
    order = np.argsort(lo[near], kind="stable")
    runs: list[list[float]] = []  # [start, end, offset, length] per run of faces at one offset
    for start, end, off in zip(lo[near][order], hi[near][order], offset[near][order]):
        if runs and abs(off - runs[-1][2]) < config.step_min_m:
            runs[-1] = _joined(runs[-1], [start, end, off, end - start])
        elif runs and start < runs[-1][1] - config.step_side_by_side_m:
            return unchanged  # two faces side by side, a step apart: which one bounds the room is unclear
        else:
            runs.append([start, end, off, end - start])
    if sum(r[3] for r in runs) < config.step_min_cover * length:
        return unchanged
    joints = _junctions(a, unit, inward, face_ends, face_normals, config)
    pieces: list[tuple[float, float]] = []
    run = runs[0]
    for following in runs[1:]:
        middle = (run[1] + following[0]) / 2
        near = joints[np.abs(joints - middle) <= config.junction_reach_m]
        joint = float(near[np.argmin(np.abs(near - middle))]) if len(near) else None
        start = pieces[-1][0] if pieces else 0.0
        if joint is not None and min(joint - start, length - joint) >= config.step_min_run_m:
            # a wall joins behind the step (not at the edge's end, where a corner's faces blur): the step
            # is where it meets this one
            pieces.append((joint, run[2]))
            run = following
        else:  # no wall changes here: one level for both
            run = _joined(run, following)
    pieces.append((length, run[2]))
    return pieces


def _joined(run: list[float], other: list[float]) -> list[float]:
    """Two runs ``[start, end, offset, length]`` (``other`` starting later) as one, at their faces'
    length-weighted offset."""
    weight = run[3] + other[3]
    return [run[0], max(run[1], other[1]), (run[2] * run[3] + other[2] * other[3]) / weight, weight]


def _junctions(a: np.ndarray, unit: np.ndarray, inward: np.ndarray, face_ends: np.ndarray,
               face_normals: np.ndarray, config: FitConfig) -> np.ndarray:  # fmt: skip
    """Where walls join the edge's wall from behind, along the edge: the middles of the walls whose faces
    run away from it, square to it, on its far side (a face alone counts as its wall's middle)."""
    square = np.abs(face_normals @ unit) >= np.cos(np.radians(config.junction_angle_deg))
    if not square.any():
        return np.zeros(0)
    along = ((face_ends[square] - a) @ unit).mean(axis=1)
    across = (face_ends[square] - a) @ inward  # (k, 2): < 0 behind the edge
    near_end, far_end = across.max(axis=1), across.min(axis=1)
    running_away = near_end - far_end >= config.junction_min_length_m
    behind = (near_end <= -config.junction_gap_min_m) & (near_end >= -config.junction_gap_max_m) & running_away
    faces = along[behind]
    if len(faces) < 2:
        return faces
    # two faces a wall's thickness apart are that wall's two sides: its middle is where it joins
    faces = np.sort(faces)
    middles, k = [], 0
    while k < len(faces):
        if k + 1 < len(faces) and faces[k + 1] - faces[k] <= config.junction_wall_m:
            middles.append((faces[k] + faces[k + 1]) / 2)
            k += 2
        else:
            middles.append(faces[k])
            k += 1
    return np.asarray(middles)
