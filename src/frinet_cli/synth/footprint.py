"""Building outlines (the exterior walls' centre line): rectangles, L, T, U and step shapes.

Non-axis variants cut or extend an outline with walls at 45 degrees and other angles: chamfered
corners, a slanted facade and a bay. All lengths are metres; the outline starts near the origin.
"""

from __future__ import annotations

import math

import numpy as np
from shapely import Polygon, affinity, box
from shapely.geometry.polygon import orient

SHAPES = ("rect", "L", "T", "U", "Z")


def sample_shape(rng: np.random.Generator, n_rooms: int) -> str:
    """Small flats are mostly boxes; large ones are more often L, T, U or stepped."""
    if n_rooms <= 1:
        weights = (0.75, 0.25, 0.0, 0.0, 0.0)
    elif n_rooms <= 3:
        weights = (0.55, 0.35, 0.04, 0.03, 0.03)
    else:
        weights = (0.34, 0.30, 0.14, 0.12, 0.10)
    return SHAPES[rng.choice(len(SHAPES), p=np.asarray(weights) / sum(weights))]


def sample_outline(
    rng: np.random.Generator, area: float, shape: str, min_arm: float, rect_aspect: tuple[float, float] = (1.0, 1.9)
) -> Polygon:
    """An outline of about ``area`` square metres whose arms are at least ``min_arm`` wide; a rectangle's
    long side is ``rect_aspect`` times its short one."""
    if shape == "rect":
        aspect = rng.uniform(*rect_aspect)
        width = math.sqrt(area * aspect)
        outline = box(0.0, 0.0, width, area / width)
    else:
        fill = rng.uniform(0.62, 0.85)
        aspect = rng.uniform(1.0, 1.6)
        width = math.sqrt(area / fill * aspect)
        height = area / fill / width
        width, height = max(width, 2 * min_arm + 1.0), max(height, 2 * min_arm + 1.0)
        outline = _notched(rng, shape, width, height, 1.0 - fill, min_arm)
    quarter_turns = int(rng.integers(4))
    outline = affinity.rotate(outline, 90 * quarter_turns, origin=(0, 0))
    return _snap(orient(outline, 1.0))


def _notched(rng, shape: str, width: float, height: float, removed: float, min_arm: float) -> Polygon:
    """Cut notches out of a width x height box; ``removed`` is the wanted fraction of its area."""
    outer = box(0.0, 0.0, width, height)
    cut_area = removed * width * height
    if shape == "L":
        nw = rng.uniform(0.3, 0.6) * width
        nh = min(cut_area / nw, height - min_arm)
        nw = min(nw, width - min_arm)
        return outer.difference(box(width - nw, height - nh, width + 1, height + 1))
    if shape == "T":
        stem = rng.uniform(max(min_arm, 0.3 * width), max(min_arm, 0.6 * width))
        side = (width - stem) / 2
        shift = rng.uniform(-0.4, 0.4) * side
        depth = min(cut_area / max(2 * side, 1e-6), height - min_arm)
        left, right = side + shift, side - shift
        notches = [box(-1, -1, left, depth), box(width - right, -1, width + 1, depth)]
        return outer.difference(notches[0]).difference(notches[1])
    if shape == "U":
        gap = rng.uniform(0.25, 0.45) * width
        gap = min(gap, width - 2 * min_arm)
        depth = min(cut_area / max(gap, 1e-6), height - min_arm)
        x0 = (width - gap) / 2 + rng.uniform(-0.3, 0.3) * ((width - gap) / 2 - min_arm)
        return outer.difference(box(x0, height - depth, x0 + gap, height + 1))
    # "Z": two opposite corners removed, a stepped outline
    nw = min(rng.uniform(0.25, 0.45) * width, width - min_arm)
    nh = min(cut_area / 2 / nw, (height - min_arm) / 2)
    notch_a = box(-1, -1, nw, nh)
    notch_b = box(width - nw * rng.uniform(0.7, 1.3), height - nh, width + 1, height + 1)
    return outer.difference(notch_a).difference(notch_b)


def _snap(polygon: Polygon, grid: float = 0.01) -> Polygon:
    """Round vertices to the centimetre, as a designer's plan would be."""
    coords = np.round(np.asarray(polygon.exterior.coords) / grid) * grid
    return Polygon(coords).simplify(1e-6)


# --------------------------------------------------------------------------- non-axis features


def chamfer_corner(rng: np.random.Generator, outline: Polygon) -> Polygon | None:
    """Cut one convex corner with a straight wall (45 degrees when the two legs are equal)."""
    coords = np.asarray(outline.exterior.coords)[:-1]
    corners = [i for i in range(len(coords)) if _is_convex(coords, i)]
    rng.shuffle(corners)
    for i in corners:
        prev, here, nxt = coords[i - 1], coords[i], coords[(i + 1) % len(coords)]
        la, lb = np.linalg.norm(prev - here), np.linalg.norm(nxt - here)
        limit = min(2.5, 0.45 * la, 0.45 * lb)
        if limit < 0.7:
            continue
        leg_a = round(rng.uniform(0.7, limit), 2)
        leg_b = leg_a if rng.random() < 0.6 else round(rng.uniform(0.7, limit), 2)
        ua, ub = (prev - here) / la, (nxt - here) / lb
        corner_out = here - (ua + ub) * 0.5  # a point outside the corner, so the cut removes it whole
        cut = _largest(outline.difference(Polygon([here + ua * leg_a, corner_out, here + ub * leg_b])))
        if cut is not None and cut.area > 0.9 * outline.area:
            return _snap(orient(cut, 1.0))
    return None


def slant_side(rng: np.random.Generator, outline: Polygon, min_arm: float) -> Polygon | None:
    """Replace one side of the outline by a facade at an angle (10 to 40 degrees off the axis)."""
    turns = int(rng.integers(4))
    turned = affinity.rotate(outline, -90 * turns, origin=(0, 0))
    x0, y0, x1, y1 = turned.bounds
    span, depth = x1 - x0, y1 - y0
    angle = math.radians(rng.uniform(10.0, 40.0))
    drop = min(span * math.tan(angle), 0.35 * depth, depth - 2 * min_arm)
    if drop < 0.4:
        return None
    slope = drop / span
    # Remove the half plane under the line from (x0, y0 + drop) to (x1, y0).
    cutter = Polygon([(x0 - 1, y0 + drop + slope), (x1 + 1, y0 - slope), (x1 + 1, y0 - 10), (x0 - 1, y0 - 10)])
    if rng.random() < 0.5:
        cutter = affinity.scale(cutter, -1.0, 1.0, origin=((x0 + x1) / 2, 0.0))
    cut = _largest(turned.difference(cutter))
    if cut is None or cut.area < 0.75 * outline.area:
        return None
    return _snap(orient(affinity.rotate(cut, 90 * turns, origin=(0, 0)), 1.0))


def add_bay(rng: np.random.Generator, outline: Polygon) -> Polygon | None:
    """Push a trapezoidal bay with 45-degree sides out of one long straight side."""
    coords = np.asarray(outline.exterior.coords)
    edges = [(coords[i], coords[i + 1]) for i in range(len(coords) - 1)]
    order = rng.permutation(len(edges))
    for k in order:
        a, b = edges[k]
        length = float(np.linalg.norm(b - a))
        if length < 4.0:
            continue
        u = (b - a) / length
        n = np.array([u[1], -u[0]])  # outward for a counter-clockwise outline
        base = rng.uniform(2.0, min(4.0, length - 1.5))
        depth = rng.uniform(0.6, min(1.2, (base - 0.8) / 2))
        start = rng.uniform(0.6, length - base - 0.6)
        p0 = a + u * start
        p3 = p0 + u * base
        p1 = p0 + u * depth + n * depth
        p2 = p3 - u * depth + n * depth
        bay = Polygon([p0 - n * 0.01, p1, p2, p3 - n * 0.01])
        grown = outline.union(bay)
        if isinstance(grown, Polygon) and grown.is_valid and not grown.interiors:
            return _snap(orient(grown, 1.0))
    return None


def _is_convex(coords: np.ndarray, i: int) -> bool:
    prev, here, nxt = coords[i - 1], coords[i], coords[(i + 1) % len(coords)]
    d1, d2 = here - prev, nxt - here
    return float(d1[0] * d2[1] - d1[1] * d2[0]) > 1e-9


def _largest(geometry) -> Polygon | None:
    if geometry.is_empty:
        return None
    if isinstance(geometry, Polygon):
        return geometry
    parts = [g for g in getattr(geometry, "geoms", []) if isinstance(g, Polygon)]
    return max(parts, key=lambda g: g.area) if parts else None
