"""Outline simplification that keeps every edge on its own line.

Douglas-Peucker drops a vertex and joins its neighbours by a new, slanted edge: a 12 cm step where a
room's boundary passes from one face of a wall to the next becomes a diagonal no wall has. Here an edge
shorter than the tolerance goes by moving its neighbours instead:

* a *jog* (the neighbours parallel, as in a step): the shorter neighbour is moved onto the longer one's
  line, and its far end becomes the crossing of that line with the edge before it;
* a *notch corner* (the neighbours not parallel, as in a chamfer): both ends become the crossing of the
  two neighbours' lines.

Every vertex that stays is therefore still a crossing of lines the outline already had, so the corners of
a fitted room remain intersections of wall lines.
"""

from __future__ import annotations

import numpy as np
from shapely import Polygon

from frinet_cli.fitting.config import FitConfig


def simplify_outline(polygon: Polygon, config: FitConfig) -> Polygon:
    """``polygon`` without edges shorter than ``simplify_m``, nor slivers, spikes and cracks narrower than
    twice ``simplify_kink_m`` (where cells of a room meet a wall at a shallow angle, their union has them,
    and each would count as corners). Short edges go shortest first; one that cannot go (its neighbours'
    lines cross too far away, or the outline would turn invalid or change its area by more than a strip of
    ``simplify_m`` along its outline) is left, and the next one is tried."""
    tolerance, kink = config.simplify_m, config.simplify_kink_m
    parallel_sin = np.sin(np.radians(config.simplify_parallel_deg))
    ring = _without_collinear(np.asarray(_without_slivers(polygon, kink).exterior.coords)[:-1], kink)
    if len(ring) < 3 or not Polygon(ring).is_valid:
        return polygon
    budget = tolerance * polygon.exterior.length
    while len(ring) > 4:
        lengths = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
        for edge in np.argsort(lengths, kind="stable"):
            if lengths[edge] >= tolerance:
                return Polygon(ring)
            changed = _drop_edge(ring, int(edge), tolerance, parallel_sin)
            if changed is None:
                continue
            changed = _without_collinear(changed, kink)
            if len(changed) >= 3 and _acceptable(Polygon(changed), polygon.area, budget):
                ring = changed
                break
        else:
            break
    return Polygon(ring)


def _acceptable(candidate: Polygon, area: float, budget: float) -> bool:
    return candidate.is_valid and abs(candidate.area - area) <= budget


def _without_slivers(polygon: Polygon, kink: float) -> Polygon:
    """``polygon`` opened and closed by ``kink``: mitred joins put every corner back where its two lines
    cross, so only parts narrower than twice that change."""
    # a vertex between two exactly collinear edges makes the mitre divide by zero (numpy warns from
    # inside the buffer); the checks below refuse a result that lost the room
    with np.errstate(divide="ignore", invalid="ignore"):
        opened = polygon.buffer(-kink, join_style="mitre").buffer(kink, join_style="mitre")
        cleaned = opened.buffer(kink, join_style="mitre").buffer(-kink, join_style="mitre")
    if cleaned.geom_type == "MultiPolygon":
        cleaned = max(cleaned.geoms, key=lambda g: g.area)
    if cleaned.geom_type != "Polygon" or cleaned.is_empty or cleaned.area < 0.5 * polygon.area:
        return polygon
    # the buffers' round trip moves the corners that stay by a few 1e-16 m: put them back exactly
    ring = np.asarray(cleaned.exterior.coords)
    original = np.asarray(polygon.exterior.coords)
    nearest = np.linalg.norm(ring[:, None, :] - original[None, :, :], axis=2)
    snap = nearest.min(axis=1) < 1e-9
    ring[snap] = original[nearest.argmin(axis=1)[snap]]
    return Polygon(ring)


def _drop_edge(ring: np.ndarray, i: int, tolerance: float, parallel_sin: float) -> np.ndarray | None:
    """The ring without its edge i -> i+1, or None when the neighbours' lines do not allow it."""
    n = len(ring)
    p_prev, a, b, p_next = ring[(i - 1) % n], ring[i], ring[(i + 1) % n], ring[(i + 2) % n]
    before, after = a - p_prev, p_next - b
    if cross(_unit(before), _unit(after)) ** 2 > parallel_sin**2:
        corner = crossing(p_prev, before, b, after)
        if corner is None or np.linalg.norm(corner - a) > 2 * tolerance:
            return None
        out = ring.copy()
        out[i] = corner
        return np.delete(out, (i + 1) % n, axis=0)
    # A jog: the shorter neighbour moves onto the longer one's line.
    if np.linalg.norm(before) >= np.linalg.norm(after):
        # keep the edge before; the edge after slides onto its line: b and p_next go, and the edge after
        # that one now starts where it crosses the kept line
        p_after2 = ring[(i + 3) % n]
        corner = crossing(a, before, p_next, p_after2 - p_next)
        if corner is None or np.linalg.norm(corner - p_next) > 2 * tolerance:
            return None
        out = ring.copy()
        out[(i + 2) % n] = corner
        return np.delete(out, [i % n, (i + 1) % n], axis=0)
    p_before2 = ring[(i - 2) % n]
    corner = crossing(b, after, p_before2, p_prev - p_before2)
    if corner is None or np.linalg.norm(corner - p_prev) > 2 * tolerance:
        return None
    out = ring.copy()
    out[(i - 1) % n] = corner
    return np.delete(out, [i % n, (i + 1) % n], axis=0)


def _without_collinear(ring: np.ndarray, deviation: float) -> np.ndarray:
    """The ring without repeated vertices and without vertices within ``deviation`` of the straight line
    between their neighbours (two wall lines a degree apart meet in such a kink, which no plan shows)."""
    ring = list(ring)
    k = 0
    while k < len(ring) and len(ring) > 3:
        a, v, b = np.asarray(ring[k - 1]), np.asarray(ring[k]), np.asarray(ring[(k + 1) % len(ring)])
        chord = b - a
        span = float(np.linalg.norm(chord))
        off = abs(cross(chord, v - a)) / span if span > 1e-9 else 0.0
        inside = span > 1e-9 and 0.0 <= float(np.dot(v - a, chord)) <= span * span
        if np.linalg.norm(v - a) < 1e-9 or (off <= deviation and inside):
            del ring[k]
            k = max(k - 1, 0)
        else:
            k += 1
    return np.asarray(ring)


def crossing(p: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
    """Where the line through ``p`` along ``u`` meets the one through ``q`` along ``v``; None if parallel."""
    denominator = cross(u, v)
    if abs(denominator) < 1e-12:
        return None
    t = cross(q - p, v) / denominator
    return p + t * u


def cross(u: np.ndarray, v: np.ndarray) -> float:
    """The z of the 2-D cross product: the sine of the angle between unit vectors."""
    return float(u[0] * v[1] - u[1] * v[0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)
