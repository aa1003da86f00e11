"""Room hypotheses made of cells, and the exact choice of a non-overlapping set of them.

Two sources propose rooms, each a connected set of usable cells:

* **network**: the cells assigned to one network room (each connected part of them that holds at least
  ``min_part_of_room`` of it on its own, so a network room that spans a thick wall becomes two; a part
  that walls between rooms cut into room-sized pieces over ``divide_min_m`` becomes those pieces), for
  the plan's own rooms and for each other view's (the network on a turned or mirrored image);
* **scan**: the cells that walls enclose, joined across every boundary that is not a scanned wall.

The chosen set maximises one objective, each hypothesis h adding (all in m^2)::

    w(h) = area(h in the building)
         + network_weight * mean_v max_r |h & room r of view v|   agreement with each view's best room
                                                          (another view's only where IoU >= view_vote_iou)
         - unseen_cost * (area of h beyond that room and not seen inside the building)
         - inner_wall_cost * (scanned wall inside h, m)      walls belong between rooms, not in them
         - open_edge_cost * (outline of h on no wall, m)
         - corner_cost * corners(h)

subject to no cell being in two chosen rooms. That is a set-packing integer programme, solved exactly by
scipy's ``milp`` (HiGHS). The network term is what keeps an open kitchen apart from its living room,
where no wall separates them; the inner-wall term splits a network room that swallowed two rooms. The
unseen term keeps a room that the network drew open on one side from running on into the space beyond,
seen only sparsely through the opening: there the scan cannot say where the room ends, and the network's
line stays.
"""

from __future__ import annotations

from collections.abc import Set
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix
from shapely import Polygon
from shapely.errors import GEOSException

from frinet_cli.core.rooms import subtract
from frinet_cli.fitting.cells import Adjacency, Cells, length_on
from frinet_cli.fitting.config import FitConfig
from frinet_cli.fitting.simplify import simplify_outline


@dataclass
class Hypothesis:
    cells: frozenset[int]
    polygon: Polygon
    network_room: int | None  # the plan's network room it agrees with best (None: not one of the plan's)
    network_score: float | None  # that room's score, or the best-agreeing room's of another view (None: scan)
    support: float  # fraction of the outline on scanned walls
    weight: float


def hypotheses(cells: Cells, walls: shapely.Geometry, config: FitConfig) -> list[Hypothesis]:
    by_cells: dict[frozenset[int], Hypothesis] = {}
    widths = cells.widths

    def along(adj: Adjacency) -> bool:
        """Whether the boundary runs along each thin cell it joins, not across its end."""
        return all(widths[c] >= config.wall_cell_width_m or adj.length >= 2 * widths[c] for c in (adj.a, adj.b))

    on_dividers = {c for adj in cells.adjacency if adj.divider >= 0.5 * adj.length for c in (adj.a, adj.b)}

    for view in cells.views:
        for room in range(view.overlap.shape[1]):
            members = set(np.flatnonzero(view.owner == room).tolist())
            room_area = view.overlap[:, room].sum()
            for part in _components(members, cells, lambda adj: True):
                # a part that holds little of the network room is a stray strip (behind furniture, across a
                # wall), not a room of its own; the walls' hypotheses may still claim it
                if view.overlap[list(part), room].sum() >= config.min_part_of_room * room_area:
                    divided = _divided(part, cells, along, config) if on_dividers & part else []
                    for piece in divided or [part]:
                        _add(by_cells, piece, cells, walls, config)
    usable = set(np.flatnonzero(cells.usable).tolist())
    for part in _components(usable, cells, lambda adj: adj.wall < 0.5 * adj.length):
        _add(by_cells, part, cells, walls, config)
    return [h for h in by_cells.values() if h.weight > 0]


def select(candidates: list[Hypothesis], n_cells: int, time_limit: float) -> list[Hypothesis] | None:
    """The best non-overlapping subset (None when the solver did not finish in ``time_limit``)."""
    if not candidates:
        return []
    rows, cols = [], []
    for column, hypothesis in enumerate(candidates):
        rows.extend(hypothesis.cells)
        cols.extend([column] * len(hypothesis.cells))
    packing = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_cells, len(candidates)))
    weights = np.array([h.weight for h in candidates])
    result = milp(
        -weights,
        constraints=LinearConstraint(packing.tocsr(), -np.inf, 1.0),
        integrality=np.ones(len(candidates)),
        bounds=Bounds(0, 1),
        options={"time_limit": time_limit},
    )
    if result.x is None or result.status not in (0,):
        return None
    return [h for h, x in zip(candidates, result.x) if x > 0.5]


def without_overlaps(polygons: list[Polygon]) -> list[Polygon | None]:
    """Each polygon less the ones before it (the outline simplification can move an edge a few centimetres
    into a neighbour), as its largest part; None where nothing is left."""
    kept: list[Polygon] = []
    out: list[Polygon | None] = []
    for polygon in polygons:
        overlapping = [other for other in kept if _overlap(polygon, other) > 1e-6]
        if overlapping:
            polygon = subtract(polygon, overlapping)
            if polygon.geom_type == "MultiPolygon":
                polygon = max(polygon.geoms, key=lambda g: g.area)
            if polygon.geom_type != "Polygon" or polygon.is_empty:
                polygon = None
        out.append(polygon)
        if polygon is not None:
            kept.append(polygon)
    return out


def _overlap(a: Polygon, b: Polygon) -> float:
    try:
        return a.intersection(b).area
    except GEOSException:  # an overlap too thin for the overlay to resolve: left as it is
        return 0.0


def _add(store: dict, part: frozenset[int], cells: Cells, walls, config: FitConfig, split: bool = True) -> None:
    if part in store:  # the network and the walls propose the same room
        return
    polygon = outline(cells, part, config)
    if polygon is None:
        return
    drawn = _drawn(cells, part, polygon)
    left_out = part - drawn
    if cells.area[list(left_out)].sum() >= config.min_room_area_m2:
        # The outline leaves out a room's area of the cells: two rooms that touch only through a sliver
        # of wall, cut apart by the outline's sliver removal. As one hypothesis the packing would hand both
        # rooms' cells to an outline that draws one of them; each piece is a hypothesis of its own instead
        # (once: a piece that loses a room's area again is none).
        if split:
            pieces = ([drawn] if drawn else []) + _components(left_out, cells, lambda adj: True)
            for piece in pieces:
                _add(store, piece, cells, walls, config, split=False)
        return
    if polygon.area < config.min_room_area_m2:
        return
    width = 2 * polygon.area / polygon.length
    if width < config.min_room_width_m:
        return
    if width < config.strip_width_m and _free(cells, part) < config.strip_min_free:
        return  # the space behind or inside furniture along a wall, not a closet: its floor was not seen
    length = polygon.exterior.length
    on_wall = length_on(polygon.exterior, walls)
    support = on_wall / length if length else 0.0
    members = list(part)
    # Each view's best-agreeing room. The network term is their mean, where another view's room counts only
    # if it is this room (IoU >= view_vote_iou): a part of a room that every view draws whole gets the
    # votes of the plan's own view alone, so the views make rooms, not splits.
    agreements = [view.overlap[members].sum(axis=0) if view.overlap.shape[1] else np.zeros(1) for view in cells.views]
    best = [int(a.argmax()) if a.max(initial=0) > 0 else None for a in agreements]
    seen = [b is not None and a[b] >= config.assign_coverage * polygon.area for a, b in zip(agreements, best)]
    votes = []
    for index, (view, a, b) in enumerate(zip(cells.views, agreements, best)):
        if b is None:
            votes.append(0.0)
            continue
        iou = a[b] / (polygon.area + view.overlap[:, b].sum() - a[b])
        votes.append(float(a[b]) if index == 0 or iou >= config.view_vote_iou else 0.0)
    agreement = float(np.mean(votes))
    area = float(sum(cells.area[c] * cells.footprint[c] for c in part))
    reference = seen.index(True) if any(seen) else None
    unseen = 0.0
    if reference is not None:
        overlap = cells.views[reference].overlap[:, best[reference]]
        unseen = float(sum((cells.area[c] - overlap[c]) * (1.0 - cells.footprint[c]) for c in part))
    if support < (config.min_support if reference is not None else config.scan_room_min_support):
        return
    if reference is None and (
        polygon.area < config.scan_room_min_area_m2 or 2 * polygon.area / length < config.scan_room_min_width_m
    ):
        return  # a strip behind furniture or between two wall faces is no room the network missed
    inner = sum(a.wall for a in cells.adjacency if a.a in part and a.b in part)
    weight = (
        area
        + config.network_weight * agreement
        - config.unseen_cost * unseen
        - config.inner_wall_cost * inner
        - config.open_edge_cost * (length - on_wall)
        - config.corner_cost * (len(polygon.exterior.coords) - 1)
    )
    network_room = best[0] if seen[0] else None
    score = None if reference is None else cells.views[reference].scores[best[reference]]
    store[part] = Hypothesis(part, polygon, network_room, score, support, weight)


def _free(cells: Cells, part: frozenset[int]) -> float:
    """The fraction of the cells' area whose floor was seen."""
    members = list(part)
    area = cells.area[members].sum()
    return float((cells.area[members] * cells.free[members]).sum() / area) if area > 0 else 0.0


def outline(cells: Cells, part: frozenset[int], config: FitConfig) -> Polygon | None:
    """The room the cells make: their union, holes filled, edges under ``simplify_m`` removed along the
    lines of their neighbours. The vertices that stay are intersections of arrangement lines, so corners
    are exact."""
    union = shapely.unary_union([cells.polygons[c] for c in part])
    if union.geom_type == "MultiPolygon":
        union = max(union.geoms, key=lambda g: g.area)
    if union.geom_type != "Polygon" or union.is_empty:
        return None
    return simplify_outline(Polygon(union.exterior), config)


def _drawn(cells: Cells, part: frozenset[int], polygon: Polygon) -> frozenset[int]:
    """The cells of ``part`` that ``polygon`` covers (most of each)."""
    return frozenset(c for c in part if cells.polygons[c].intersection(polygon).area >= 0.5 * cells.area[c])


def _divided(part: frozenset[int], cells: Cells, along, config: FitConfig) -> list[frozenset[int]]:
    """The rooms that walls between rooms cut ``part`` into (none where they do not): a network room that
    swallowed its neighbour, seen as one room in every view, across a wall that the scan shows. Cells
    join across any other boundary, a thin cell only along its sides: a strip between the outer wall and
    a line just inside it would otherwise join the two rooms around the end of the wall between them.
    Pieces smaller than a room go to the room they share most other boundary with."""
    if config.divide_min_m <= 0:
        return []
    pieces = _components(part, cells, lambda adj: adj.divider < 0.5 * adj.length and along(adj))
    rooms = [p for p in pieces if cells.area[list(p)].sum() >= config.min_room_area_m2]
    if len(rooms) < 2:
        return []
    piece_of = {c: i for i, p in enumerate(rooms) for c in p}
    if _wall_between(rooms, piece_of, part, cells) < config.divide_min_m:
        return []
    grown = [set(p) for p in rooms]
    for small in (p for p in pieces if p not in rooms):
        shared = np.zeros(len(rooms))
        for adj in cells.adjacency:
            for cell, other in ((adj.a, adj.b), (adj.b, adj.a)):
                if cell in small and other in piece_of:
                    shared[piece_of[other]] += adj.length - adj.divider
        if shared.max() > 0:
            grown[int(shared.argmax())] |= small
    return [frozenset(g) for g in grown]


def _wall_between(rooms, piece_of: dict[int, int], part: frozenset[int], cells: Cells) -> float:
    """Metres of wall between rooms that separate two of ``rooms``: on their shared boundary, or on a
    cell outside ``part`` (the wall's own thickness) that touches both (counted on its shorter side)."""
    direct, through = 0.0, {}
    for adj in cells.adjacency:
        if adj.divider < 0.5 * adj.length:
            continue
        a, b = piece_of.get(adj.a), piece_of.get(adj.b)
        if a is not None and b is not None and a != b:
            direct += adj.divider
        for piece, other in ((a, adj.b), (b, adj.a)):
            if piece is not None and other not in part:
                through.setdefault(other, np.zeros(len(rooms)))[piece] += adj.divider
    return direct + sum(float(np.sort(v)[-2]) for v in through.values() if (v > 0).sum() >= 2)


def _components(members: Set[int], cells: Cells, joins) -> list[frozenset[int]]:
    parent = {m: m for m in members}

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for adj in cells.adjacency:
        if adj.a in parent and adj.b in parent and joins(adj):
            parent[find(adj.a)] = find(adj.b)
    groups: dict[int, set[int]] = {}
    for m in members:
        groups.setdefault(find(m), set()).add(m)
    return [frozenset(g) for g in groups.values()]
