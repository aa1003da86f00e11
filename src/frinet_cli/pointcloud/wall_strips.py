"""Walls that left no face of their own, found as the strip they hide in the floor and the ceiling.

A wall stands on the floor and reaches the ceiling, so neither is seen under or over it: along a wall,
the floor and ceiling points have a gap a wall's thickness wide, with points right up to it on both
sides. That stays true where both of the wall's faces are missing from the scan (glass, a side the
scanner never faced, a stretch the operator skipped). Furniture hides the floor but not the ceiling
above it, and a scanner's shadow on the floor has its ceiling seen, so a gap in both at once, straight
and with seen surface on either side, is a wall's footprint.

The search runs along the walls' own directions (:func:`~frinet_cli.pointcloud.walls.wall_directions`): the floor and
ceiling points are binned in windows along a direction and in centimetres across it, and a window's run of
(nearly) empty bins, where the density on either side would have put enough points that the emptiness
is no chance, is a piece of strip. Pieces at the same offset in successive windows chain into a strip;
the ceiling alone carries one on over a door (its floor is seen, its lintel hides the ceiling). Each
strip long enough gives the two faces of its wall, at the points' edges on either side, each looking
away from the strip into its room.
"""

from __future__ import annotations

import numpy as np

from frinet_cli.core.evidence import WallFace

_STRIDE_M = 0.4  # along a direction: windows of twice this, this far apart, each make one profile across
_BIN_M = 0.01  # across: the profile's resolution
_WIDTH_M = (0.06, 0.4)  # a wall's thickness, thinnest to thickest and then some
_FLANK_M = 0.1  # the neighbours on each side that must be well filled: points right up to the wall...
_FLANK_FILLED = 0.4  # ...in this fraction of their bins
_DENSITY_M = 0.3  # the surface's density on each side is measured over this much...
_FLANK_DENSITY = 0.3  # ...and must be this many points per bin at least (a sparse surface's empty runs are chance)
_EXPECTED_POINTS = 7.0  # points the flanks' density would put in a window's gap: its emptiness is no chance...
_TRACK_EXPECTED = 20.0  # ...and in the whole strip's (a sparse surface has chance gaps, but not in a row)
_STRAY = 0.1  # points in the gap, of those the flanks would put there: strays, or a wall's foot
_FLOOR_DENSITY = 0.1  # points per bin of the floor alone beside a gap: the floor was seen there...
_FLOOR_SHARE = 0.3  # ...in this share of a strip's windows (a beam hides a band of ceiling, but no floor)
_CHAIN_OFFSET_M = 0.03  # successive windows' pieces this close in offset are one strip
_DOOR_M = 1.2  # the ceiling alone carries a strip on this far: over a door (its lintel hides the ceiling)
_MIN_LENGTH_M = 1.0  # metres: shorter strips are left out
_CELLS_PER_PASS = 8_000_000  # profile bins built at once: a whole floor's profiles, a window row band at a time


def hidden_wall_faces(floor_xy: np.ndarray, ceiling_xy: np.ndarray, normal_angles: list[float],
                      z_span: tuple[float, float], min_length_m: float = _MIN_LENGTH_M) -> list[WallFace]:
    """The faces of wall strips in the floor and ceiling points (metres), searched along the walls whose
    horizontal normals point at ``normal_angles`` (radians; the flat's wall directions); each spans
    ``z_span`` and has no points of its own."""
    found: list[WallFace] = []
    if len(floor_xy) + len(ceiling_xy) < 100:
        return found
    for angle in normal_angles:
        along = np.mod(angle + np.pi / 2, np.pi)  # the walls' own direction, in [0, 180) degrees
        direction = np.array([np.cos(along), np.sin(along)])
        normal = np.array([-direction[1], direction[0]])
        frame = np.stack([direction, normal], axis=1)
        for along0, along1, lower, upper in _strips(floor_xy @ frame, ceiling_xy @ frame, min_length_m):
            for offset, looks in ((lower, -1.0), (upper, 1.0)):
                start = along0 * direction + offset * normal
                end = along1 * direction + offset * normal
                found.append(
                    WallFace((float(start[0]), float(start[1])), (float(end[0]), float(end[1])),
                             (float(looks * normal[0]), float(looks * normal[1])), *z_span, 0)
                )  # fmt: skip
    return found


def _strips(floor: np.ndarray, ceiling: np.ndarray, min_length_m: float):
    """(along0, along1, lower, upper) of the strips in the points' (along, across) coordinates: the
    strip's span along and its two edges across. A strip is found in the floor and ceiling points
    together, and runs on where the ceiling alone still shows it: over a door, whose floor is seen but
    whose lintel hides the ceiling."""
    both = np.concatenate([floor, ceiling])
    a0, c0 = both[:, 0].min(), both[:, 1].min() - _DENSITY_M
    n_blocks = int((both[:, 0].max() - a0) // _STRIDE_M) + 2
    n_bins = int((both[:, 1].max() - c0) // _BIN_M) + 1 + int(np.ceil(_DENSITY_M / _BIN_M))

    def keyed(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each point's (block along, bin across), in block order."""
        blocks = np.floor((points[:, 0] - a0) / _STRIDE_M).astype(np.int64)
        bins = np.floor((points[:, 1] - c0) / _BIN_M).astype(np.int64)
        order = np.argsort(blocks, kind="stable")
        return blocks[order], bins[order]

    def windows(points: tuple[np.ndarray, np.ndarray], first: int, last: int) -> np.ndarray:
        """Windows ``first`` .. ``last - 1``: window k is blocks k and k + 1."""
        blocks, bins = points
        a, b = np.searchsorted(blocks, [first, last + 1])
        rows = last - first + 1
        counts = np.bincount((blocks[a:b] - first) * n_bins + bins[a:b], minlength=rows * n_bins)
        counts = counts.reshape(rows, n_bins)
        return counts[:-1] + counts[1:]

    # Each window's profile is searched on its own: a band of windows at a time bounds the memory of a
    # floor of any size.
    floor_keyed, ceiling_keyed = keyed(floor), keyed(ceiling)
    seen_by_both: list = []
    seen_by_ceiling: list = []
    band = max(1, _CELLS_PER_PASS // n_bins)
    for first in range(0, n_blocks - 1, band):
        last = min(first + band, n_blocks - 1)
        floor_windows, ceiling_windows = windows(floor_keyed, first, last), windows(ceiling_keyed, first, last)
        seen_by_both += _with_floor_seen(_pieces(floor_windows + ceiling_windows), floor_windows)
        seen_by_ceiling += _pieces(ceiling_windows)
    both, ceiling = both[np.argsort(both[:, 0], kind="stable")], ceiling[np.argsort(ceiling[:, 0], kind="stable")]

    def between(points: np.ndarray, start: float, stop: float) -> np.ndarray:
        """The points (sorted along) with start <= along < stop."""
        return points[np.searchsorted(points[:, 0], start) : np.searchsorted(points[:, 0], stop)]

    for first, last, spans in _tracks(seen_by_both, seen_by_ceiling, min_length_m):
        along0, along1 = a0 + first * _STRIDE_M, a0 + (last + 2) * _STRIDE_M
        lo = float(np.median([s[0] for s in spans])) * _BIN_M + c0
        hi = float(np.median([s[1] for s in spans])) * _BIN_M + c0
        across = between(both, along0, along1)[:, 1]
        across = across[(across > lo - _FLANK_M) & (across < hi + _FLANK_M)]
        below, above = across[across < (lo + hi) / 2], across[across >= (lo + hi) / 2]
        lower = float(np.percentile(below, 98)) if len(below) else lo
        upper = float(np.percentile(above, 2)) if len(above) else hi
        # its ends: the last ceiling points in the strip just before it and the first just after, else
        # the windows' edges
        inside = (lower + _BIN_M, upper - _BIN_M)
        before = _along_within(between(ceiling, along0 - _STRIDE_M, along0 + _STRIDE_M), *inside)
        after = _along_within(between(ceiling, along1 - _STRIDE_M, along1 + _STRIDE_M), *inside)
        along0 = float(before.max()) if len(before) else along0
        along1 = float(after.min()) if len(after) else along1
        if along1 - along0 >= min_length_m:
            yield along0, along1, lower, upper


def _along_within(points: np.ndarray, low: float, high: float) -> np.ndarray:
    """The along coordinates of the points whose across coordinate lies strictly between low and high."""
    return points[(points[:, 1] > low) & (points[:, 1] < high), 0]


def _tracks(seen_by_both: list, seen_by_ceiling: list, min_length_m: float):
    """Pieces at about the same offset in successive windows, chained: (first window, last window,
    pieces where both surfaces show the strip), where both show it over ``min_length_m``. The ceiling
    alone carries a track on for a door's width at most, past the last window where both show it, at
    either end. Pieces are (lo, hi, expected points) and, where both surfaces show them, whether the
    floor was seen beside them."""
    carry = int(round(_DOOR_M / _STRIDE_M))
    open_tracks: list[list] = []  # [[window, piece, by_both], ...]
    done = []
    for window, (found, ceiling_only) in enumerate(zip(seen_by_both, seen_by_ceiling)):
        candidates = [(piece, True) for piece in found] + [(piece, False) for piece in ceiling_only]
        taken: set[int] = set()
        still_open = []
        for track in open_tracks:
            _, (lo, hi, *_), _ = track[-1]
            match = next(
                (
                    k
                    for k, ((l2, h2, *_), _) in enumerate(candidates)
                    if k not in taken
                    and abs(l2 - lo) * _BIN_M <= _CHAIN_OFFSET_M
                    and abs(h2 - hi) * _BIN_M <= _CHAIN_OFFSET_M
                ),
                None,
            )
            if match is None:
                done.append(track)
                continue
            taken.add(match)
            track.append((window, *candidates[match]))
            still_open.append(track)
        still_open.extend([(window, piece, by_both)] for k, (piece, by_both) in enumerate(candidates) if k not in taken)
        open_tracks = still_open
    for track in done + open_tracks:
        by_both = [entry for entry in track if entry[2]]
        if not by_both:
            continue
        first, last = by_both[0][0], by_both[-1][0]
        # the windows overlap by half: each point of the strip's surroundings counts twice
        if (last - first + 2) * _STRIDE_M < min_length_m or sum(e[1][2] for e in by_both) / 2 < _TRACK_EXPECTED:
            continue
        # a beam or a light rail hides a straight band of the ceiling too, but a wall also hides the floor,
        # which the scan must have seen beside it somewhere along the strip
        if sum(e[1][3] for e in by_both) < _FLOOR_SHARE * len(by_both):
            continue
        windows = [entry[0] for entry in track]
        yield max(windows[0], first - carry), min(windows[-1], last + carry), [entry[1] for entry in by_both]


def _with_floor_seen(pieces: list[list[tuple]], floor: np.ndarray) -> list[list[tuple]]:
    """The pieces, each marked whether the floor was seen on both of its sides (4th element)."""
    wide = int(round(_DENSITY_M / _BIN_M))
    return [
        [
            (lo, hi, e, min(row[lo - wide : lo].mean(), row[hi : hi + wide].mean()) >= _FLOOR_DENSITY)
            for lo, hi, e in found
        ]
        for row, found in zip(floor, pieces)
    ]


def _pieces(windows: np.ndarray) -> list[list[tuple[int, int]]]:
    """Per window (row of ``windows``, points per bin): the bins (lo, hi, expected points) of each gap a
    wall's thickness wide, nearly empty, between flanks filled well enough that the gap's emptiness is no
    chance; ``expected``: the points the flanks' density would have put in it."""
    flank, wide = int(round(_FLANK_M / _BIN_M)), int(round(_DENSITY_M / _BIN_M))
    n_windows, n_bins = windows.shape
    points = np.concatenate([np.zeros((n_windows, 1)), np.cumsum(windows, axis=1)], axis=1)
    filled = np.concatenate([np.zeros((n_windows, 1)), np.cumsum(windows > 0, axis=1)], axis=1)
    covered = np.zeros((n_windows, n_bins + 1), dtype=np.int64)
    # everything that depends on a gap's start only, for starts lo = wide .. n_bins - 1
    left = (points[:, wide:n_bins] - points[:, : n_bins - wide]) / wide
    left_filled = (filled[:, wide:n_bins] - filled[:, wide - flank : n_bins - flank]) >= _FLANK_FILLED * flank
    for width in range(int(round(_WIDTH_M[0] / _BIN_M)), int(round(_WIDTH_M[1] / _BIN_M)) + 1):
        count = n_bins - width - 2 * wide + 1  # starts with the gap and its right flank inside the profile
        if count <= 0:
            continue
        lo, hi = slice(wide, wide + count), slice(wide + width, wide + width + count)
        inside = points[:, hi] - points[:, lo]
        right = (points[:, wide + width + wide : wide + width + wide + count] - points[:, hi]) / wide
        density = np.minimum(left[:, :count], right)  # points per bin
        expected = density * width
        ok = (
            (expected >= _EXPECTED_POINTS)
            & (density >= _FLANK_DENSITY)
            & (inside <= _STRAY * expected)
            & left_filled[:, :count]
            & (filled[:, wide + width + flank : wide + width + flank + count] - filled[:, hi] >= _FLANK_FILLED * flank)
        )
        covered[:, lo] += ok
        covered[:, hi] -= ok
    gap = np.cumsum(covered, axis=1)[:, :n_bins] > 0
    out = []
    for row, counts in zip(gap, windows):
        edges = np.diff(np.concatenate([[0], row.view(np.int8), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        out.append([
            (int(a), int(b), min(counts[a - wide : a].mean(), counts[b : b + wide].mean()) * (b - a))
            for a, b in zip(starts, stops) if (b - a) * _BIN_M <= _WIDTH_M[1]
        ])  # fmt: skip
    return out
