"""The storeys of a scan: floor and ceiling slabs found from its horizontal surfaces.

A scan of a building shows its storeys as horizontal surfaces that span much of the footprint: floors
(walls stand on them) and ceilings (walls end under them), a floor's ceiling 1.8-8 m above it and the
next floor a slab's thickness above that ceiling. A storey is a floor with its ceiling or, where the
ceiling was not scanned, with the next floor's underside.

The cloud is counted once into voxels (``voxel``) and the voxels into columns (``cell`` x ``cell`` in
plan, one voxel per layer), through a voxel bitmap filled a slice of layers at a time: the cost is a
pass over the points (no sort) and then the size of that grid, and the memory beyond the cloud is its
voxel keys (4 bytes a point) and the bitmap slice (``bitmap_bytes``). In every column a layer is
*horizontal* when it holds many more voxels than the layers a little above or below it (a wall has the
same count in every layer; a floor piles up in one). A level is a height at which horizontal columns
cover a large part of the building in a solid patch: the patch must survive an erosion by one column,
which a wall's top edge or a shelf does not, and cover ``min_area_fraction`` of the largest level, which
stair treads, a landing, a gallery's edge or furniture tops do not. Each level faces up (a floor: the
wall voxels are above it) or down (a ceiling: they are below it).

Floors closer together than ``min_storey_height`` are one storey; when they are more than
``split_level_offset`` apart, each over its own part of the plan, the storey is a split level: it is
reported (``StoreyReport.split_levels`` and a warning) and kept as one storey from its lowest floor to
its highest ceiling, not guessed into two. A double-height hall is the part of a storey's floor whose
ceiling is the next storey's; it makes no storey of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frinet_cli.errors import InputError


@dataclass(frozen=True)
class StoreyConfig:
    """How storeys are found. Lengths in metres."""

    voxel: float = 0.05  # voxel edge; also the height of one layer of the column grid
    cell: float = 0.5  # plan size of a column
    spike_ratio: float = 2.0  # a horizontal layer holds this many times the voxels of the quieter side
    min_voxels: int = 3  # and at least this many more voxels than that side
    edge_ratio: float = 1.0  # ... and this many times those of the busier side (a wall's end is not a level)
    min_area_fraction: float = 0.2  # of the largest level's area: smaller levels are furniture, stairs
    min_core_area: float = 0.5  # m^2 left after eroding the level's columns by one (a solid patch)
    min_storey_height: float = 1.8  # floor to ceiling; floors closer than this are one storey
    max_storey_height: float = 8.0  # a double-height hall of a one-storey building still fits
    split_level_offset: float = 0.3  # floors of one storey further apart than this: a split level
    max_slab: float = 0.6  # a ceiling and the floor above it are at most this far apart
    facing_margin: float = 0.2  # a level faces up when above/(above+below) >= 0.5 + margin
    unseen_slab: float = 0.25  # ceiling = next floor minus this, for a storey whose ceiling was not scanned
    crop_margin: float = 0.1  # storey_points keeps this much below the floor and above the ceiling
    normal_tilt_deg: float = 25.0  # with normals given: a point on a horizontal surface, within this of vertical
    roof_coverage: float = 0.3  # of a floor's columns under a ceiling, for a second floor of a storey to count
    wall_gap: float = 0.2  # empty height that ends a storey's walls, for the top (bottom) of walls
    min_wall_share: float = 0.2  # of a floor's columns with points 1.0-1.6 m up, for a storey with no ceiling
    max_grid_cells: int = 40_000_000  # the column grid's size; the cell grows for a larger scan
    bitmap_bytes: int = 64_000_000  # the voxel bitmap is filled this many bytes' worth of layers at a time

    def __post_init__(self) -> None:
        for name in ("voxel", "cell", "min_storey_height", "max_storey_height", "max_slab"):
            if getattr(self, name) <= 0:
                raise InputError(f"storey setting {name} must be positive, got {getattr(self, name)}")
        if self.max_storey_height <= self.min_storey_height:
            raise InputError("storey setting max_storey_height must exceed min_storey_height")


@dataclass(frozen=True)
class Storey:
    """One storey: z in metres, in the frame of the points given to :func:`find_storeys`."""

    index: int  # 0 = the lowest
    floor_z: float  # the floor's level (the lowest floor of a split level)
    ceiling_z: float  # the ceiling over the largest part of the storey
    area_m2: float  # the floor's area, counted in columns of ``StoreyConfig.cell``
    point_count: int  # input points between bottom_z and top_z
    ceiling_source: str = "ceiling"  # "ceiling" | "next floor" (not scanned) | "top of walls" (no ceiling)
    bottom_z: float = 0.0  # the slab storey_points keeps: the floor minus a margin ...
    top_z: float = 0.0  # ... to the highest ceiling plus a margin, never into the next storey's slab
    floor_source: str = "floor"  # "floor" | "bottom of walls" (no floor scanned)

    @property
    def height(self) -> float:
        return self.ceiling_z - self.floor_z

    def as_dict(self) -> dict:
        """The storey for a plan file's header (GeoJSON, the printed table): plain JSON values."""
        return {
            "index": self.index,
            "floor_z": self.floor_z,
            "ceiling_z": self.ceiling_z,
            "height_m": round(self.height, 4),
            "area_m2": self.area_m2,
            "points": self.point_count,
            "ceiling_source": self.ceiling_source,
            "floor_source": self.floor_source,
        }


@dataclass(frozen=True)
class Level:
    """A horizontal surface spanning a large part of the scan."""

    z: float
    area_m2: float
    facing: str | None  # "up" (a floor), "down" (a ceiling); None: neither, and dropped
    up_share: float  # wall voxels above / (above + below); 0.5 is undecided


@dataclass(frozen=True)
class SplitLevel:
    """Floors of one storey at different heights over different parts of its plan."""

    storey: int
    floors_z: tuple[float, ...]
    areas_m2: tuple[float, ...]


@dataclass(frozen=True)
class StoreyReport:
    storeys: tuple[Storey, ...]
    levels: tuple[Level, ...]  # every floor and ceiling found, lowest first
    split_levels: tuple[SplitLevel, ...] = ()
    warnings: tuple[str, ...] = field(default_factory=tuple)


def storey_points(points: np.ndarray, storey: Storey) -> np.ndarray:
    """Mask of the points in ``storey``'s slab (its floor to its ceiling, with the report's margin)."""
    z = np.asarray(points)[:, 2]
    return (z >= storey.bottom_z) & (z <= storey.top_z)


def find_storeys(
    points: np.ndarray, normals: np.ndarray | None = None, config: StoreyConfig = StoreyConfig()
) -> StoreyReport:
    """The storeys of an (N, 3) cloud in metres with z up, lowest first.

    ``normals`` (N, 3), when given, decide which points lie on horizontal surfaces (within about 25
    degrees); without them a column's layer is horizontal by its voxel count alone. Raises
    :class:`InputError` when no storey can be found (an outdoor scan, a single wall).
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputError(f"points must be (N, 3), got {points.shape}")
    horizontal = None
    if normals is not None:
        normals = np.asarray(normals)
        if normals.shape != points.shape:
            raise InputError(f"normals must be {points.shape}, got {normals.shape}")
        horizontal = np.abs(normals[:, 2]) >= np.cos(np.radians(config.normal_tilt_deg))
    # Non-finite rows fall outside every grid and window below, so they need no pass of their own.
    if len(points) < 100:
        raise InputError(f"no storey found: {len(points)} points is too few for a building scan")
    grid = _ColumnGrid.build(points, config, horizontal)
    levels = _levels(grid, points, config)
    return _storeys(levels, grid, points, config)


class _ColumnGrid:
    """Voxel counts per plan column and layer: ``count[cx, cy, layer]``."""

    def __init__(self, count, lower, cell, config, flat_count=None):
        self.count = count  # (nx, ny, nz) int32: occupied voxels
        self.flat_count = flat_count  # the same, of the points on horizontal surfaces (normals given)
        self.lower = lower  # (3,) grid origin
        self.cell = cell
        self.layer = config.voxel

    @classmethod
    def build(cls, points: np.ndarray, config: StoreyConfig, horizontal: np.ndarray | None) -> _ColumnGrid:
        # A robust box: a few stray returns far away must not blow up the grid.
        sample = points[:: max(1, len(points) // 200_000)]
        sample = sample[np.isfinite(sample).all(axis=1)]
        if len(sample) < 100:
            raise InputError("no storey found: the scan has too few finite points")
        lower = np.percentile(sample, 0.05, axis=0) - 1.0
        upper = np.percentile(sample, 99.95, axis=0) + 1.0
        extent = upper - lower
        per_cell = max(1, int(round(config.cell / config.voxel)))  # voxels across a column
        cell = per_cell * config.voxel
        nz = int(extent[2] / config.voxel) + 1
        while (extent[0] / cell + 1) * (extent[1] / cell + 1) * nz > config.max_grid_cells:
            cell *= 1.5  # the voxels widen with the column, so a column always holds per_cell**2 of them
        shape = (int(extent[0] / cell) + 1, int(extent[1] / cell) + 1, nz)
        keys = _voxel_keys(points, lower, cell / per_cell, config.voxel, shape, per_cell)
        count = _occupied(keys, shape, per_cell, config.bitmap_bytes)
        flat = None
        if horizontal is not None:
            outside = np.prod(shape) * per_cell * per_cell
            flat = _occupied(np.where(horizontal, keys, outside), shape, per_cell, config.bitmap_bytes)
        return cls(count, lower, cell, config, flat)

    def layer_z(self, k: int) -> float:
        return float(self.lower[2] + (k + 0.5) * self.layer)


def _voxel_keys(points, lower, voxel_xy: float, voxel_z: float, shape, per_cell: int, block: int = 250_000):
    """Every point's voxel as one integer, the grid's size outside it (and for a non-finite row): layer by
    layer, and within a layer each column's ``per_cell**2`` voxels together, so that counting a column's
    voxels is a sum over a bitmap's last axis. Worked out a block of points at a time, so the only array
    as long as the cloud is the keys themselves (4 bytes a point for a grid under 2**31 voxels)."""
    nx, ny, nz = shape
    per_layer = nx * ny * per_cell * per_cell
    dtype = np.int32 if nz * per_layer < 2**31 - 2 else np.int64
    keys = np.empty(len(points), dtype=dtype)
    for start in range(0, len(points), block):
        chunk = points[start : start + block]
        inside = np.ones(len(chunk), dtype=bool)
        index = []
        for axis, (size, limit) in enumerate(((voxel_xy, nx * per_cell), (voxel_xy, ny * per_cell), (voxel_z, nz))):
            t = chunk[:, axis] - lower[axis]
            t *= 1.0 / size
            inside &= (t >= 0) & (t < limit)  # false for NaN too
            with np.errstate(invalid="ignore"):  # a non-finite row casts to garbage, and is outside
                index.append(t.astype(dtype))
        (cx, sx), (cy, sy) = np.divmod(index[0], per_cell), np.divmod(index[1], per_cell)
        key = index[2] * per_layer + ((cx * ny + cy) * per_cell + sx) * per_cell + sy
        key[~inside] = nz * per_layer
        keys[start : start + len(key)] = key
    return keys


def _occupied(keys, shape, per_cell: int, budget: int, block: int = 1_000_000) -> np.ndarray:
    """Occupied voxels per column and layer, (nx, ny, nz) int32: a voxel bitmap a few layers at a time
    (the slices sized to ``budget`` bytes), so the cost is linear in the points and memory follows the
    grid, not the point count."""
    nx, ny, nz = shape
    per_layer = nx * ny * per_cell * per_cell
    step = max(1, budget // per_layer)
    count = np.zeros((nx, ny, nz), dtype=np.int32)
    for first in range(0, nz, step):
        last = min(nz, first + step)
        low, high = first * per_layer, last * per_layer
        # One slot past the slice takes the points outside the grid, so that the whole cloud's keys
        # scatter without a copy when the grid fits in one slice.
        bitmap = np.zeros(high - low + 1, dtype=bool)
        if step >= nz:
            bitmap[keys] = True
        else:
            for i in range(0, len(keys), block):
                part = keys[i : i + block]
                bitmap[part[(part >= low) & (part < high)] - low] = True
        per_column = bitmap[:-1].reshape(last - first, nx, ny, per_cell * per_cell).sum(axis=3, dtype=np.int32)
        count[:, :, first:last] = per_column.transpose(1, 2, 0)
        del bitmap  # before the next slice's is allocated
    return count


def _shift(a: np.ndarray, k: int) -> np.ndarray:
    """``a`` moved by ``k`` layers along its last axis: out[..., i] = a[..., i + k], zero past the ends."""
    out = np.zeros_like(a)
    if k > 0:
        out[..., :-k] = a[..., k:]
    elif k < 0:
        out[..., -k:] = a[..., :k]
    else:
        out[...] = a
    return out


def _horizontal_layers(grid: _ColumnGrid, config: StoreyConfig) -> np.ndarray:
    """(nx, ny, nz) bool: the layer of a column where a horizontal surface lies."""
    c = grid.count
    if grid.flat_count is not None:
        f = grid.flat_count
        window = _shift(f, -1) + f + _shift(f, 1)
        peak = (f > 0) & (f >= _shift(f, -1)) & (f > _shift(f, 1))
        return peak & (window >= config.min_voxels)
    window = _shift(c, -1) + c + _shift(c, 1)
    # One layer 10 cm above and below the window, scaled to its three layers: a wall is as dense there
    # as in the window, and a slab thicker than 15 cm leaves the next surface out of both.
    above, below = 3 * _shift(c, 2), 3 * _shift(c, -2)
    peak = (c > 0) & (c >= _shift(c, -1)) & (c > _shift(c, 1))
    # Denser than the quieter side by far (a floor against the slab under it), and than the busier side
    # too (which the top or bottom edge of a wall is not).
    spike = window >= config.spike_ratio * np.minimum(above, below) + config.min_voxels
    return peak & spike & (window >= config.edge_ratio * np.maximum(above, below))


def _erode(mask: np.ndarray) -> np.ndarray:
    """A 2-D mask eroded by one column (3 x 3)."""
    padded = np.pad(mask, 1)
    out = mask.copy()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            out &= padded[1 + dx : padded.shape[0] - 1 + dx, 1 + dy : padded.shape[1] - 1 + dy]
    return out


def _dilate(mask: np.ndarray) -> np.ndarray:
    padded = np.pad(mask, 1)
    out = mask.copy()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            out |= padded[1 + dx : padded.shape[0] - 1 + dx, 1 + dy : padded.shape[1] - 1 + dy]
    return out


@dataclass
class _Found:
    level: Level
    layer: int
    mask: np.ndarray  # (nx, ny) columns of the level


def _levels(grid: _ColumnGrid, points: np.ndarray, config: StoreyConfig) -> list[_Found]:
    flags = _horizontal_layers(grid, config)
    cell_area = grid.cell**2
    profile = flags.sum(axis=(0, 1)).astype(np.float64)
    # A surface's columns peak in neighbouring layers (noise, and where in its layer the surface lies).
    smooth = profile + _shift(profile, -1) + _shift(profile, 1)
    candidates = []
    for k in np.argsort(-smooth, kind="stable"):
        if smooth[k] * cell_area < config.min_core_area:
            break
        if any(abs(int(k) - j) <= 2 for j in candidates):
            continue  # one level per 10 cm: the thinnest slab is thicker than that
        candidates.append(int(k))
    near = flags | _shift(flags, -1) | _shift(flags, 1)
    found = []
    for k in candidates:
        mask = near[:, :, k]
        core = _erode(mask)
        if core.sum() * cell_area < config.min_core_area:
            continue
        found.append((k, mask, float(mask.sum() * cell_area)))
    if not found:
        return []
    largest = max(area for _, _, area in found)
    vertical = np.where(flags | _shift(flags, -1) | _shift(flags, 1), 0, grid.count)
    heights = _Heights(points, grid)
    levels = []
    for k, mask, area in found:
        if area < config.min_area_fraction * largest:
            continue
        around = _dilate(mask)
        column = vertical[around]  # (m, nz)
        above = int(column[:, k + 2 : k + 5].sum())
        below = int(column[:, max(k - 4, 0) : max(k - 1, 0)].sum())
        share = above / (above + below) if above + below else 0.5
        facing = "up" if share >= 0.5 else "down"
        z = heights.refined(mask, grid.layer_z(k))
        levels.append(_Found(Level(z, area, facing, round(share, 3)), k, mask))
    levels.sort(key=lambda f: f.level.z)
    return levels


class _Heights:
    """A sample of the points (up to 500 000) with the column each lies in, to measure levels' heights."""

    def __init__(self, points: np.ndarray, grid: _ColumnGrid):
        sample = points[:: max(1, len(points) // 500_000)]
        nx, ny = grid.count.shape[:2]
        tx = (sample[:, 0] - grid.lower[0]) / grid.cell
        ty = (sample[:, 1] - grid.lower[1]) / grid.cell
        inside = (tx >= 0) & (tx < nx) & (ty >= 0) & (ty < ny) & np.isfinite(sample[:, 2])  # NaN: outside
        self.z = sample[inside, 2]
        self.column = tx[inside].astype(np.int64) * ny + ty[inside].astype(np.int64)
        self.layer = grid.layer

    def refined(self, mask: np.ndarray, centre: float) -> float:
        """The median height of the points within 7.5 cm of ``centre`` over the level's columns,
        re-centred twice (a surface near a layer's edge is half outside the first window)."""
        on = mask.ravel()[self.column]
        z = self.z[on]
        for _ in range(3):
            near = z[np.abs(z - centre) <= 1.5 * self.layer]
            if len(near) == 0:
                break
            centre = float(np.median(near))
        return centre


def _storeys(levels: list[_Found], grid: _ColumnGrid, points: np.ndarray, config: StoreyConfig) -> StoreyReport:
    levels = _settle_facing(levels, config)
    floors = [f for f in levels if f.level.facing == "up"]
    ceilings = [f for f in levels if f.level.facing == "down"]
    groups = _floor_groups(_roofed(floors, ceilings, config), config)
    drafts, warnings, splits, used = [], [], [], []
    for g, group in enumerate(groups):
        next_floor = groups[g + 1][0].level.z if g + 1 < len(groups) else np.inf
        draft, own = _draft(group, next_floor, ceilings, grid, config)
        if draft is not None:
            drafts.append(draft)
            used.extend(own)
    drafts += _floorless(ceilings, used, floors, grid, config)
    drafts.sort(key=lambda d: d[0])
    drafts = [d for i, d in enumerate(drafts) if i == 0 or d[0] > drafts[i - 1][2]]  # never overlapping
    if not drafts:
        raise InputError(
            "no storey found: the scan has no floor with a ceiling or walls above it "
            "(an outdoor scan, a single wall, or a scan in the wrong units or with another axis up?)"
        )
    storeys = []
    for i, (low, ceiling, top, area, source, group, floor_source) in enumerate(drafts):
        prev_top = drafts[i - 1][2] if i else -np.inf
        next_low = drafts[i + 1][0] if i + 1 < len(drafts) else np.inf
        bottom_z = max(low - config.crop_margin, (prev_top + low) / 2)
        top_z = min(top + config.crop_margin, (top + next_low) / 2)
        count = _count_between(points[:, 2], bottom_z, top_z)
        storeys.append(
            Storey(i, round(low, 4), round(ceiling, 4), round(area, 2), count, source, round(bottom_z, 4),
                   round(top_z, 4), floor_source)
        )  # fmt: skip
        offsets = [f.level.z for f in group]
        if len(group) > 1 and max(offsets) - min(offsets) > config.split_level_offset:
            splits.append(SplitLevel(i, tuple(round(z, 3) for z in offsets),
                                     tuple(round(f.level.area_m2, 1) for f in group)))  # fmt: skip
            floors_text = ", ".join(f"{f.level.z:.2f} m ({f.level.area_m2:.0f} m²)" for f in group)
            warnings.append(
                f"storey {i} is a split level: floors at {floors_text}; kept as one storey from "
                f"{low:.2f} m to {top:.2f} m"
            )
        if floor_source == "bottom of walls":
            warnings.append(f"storey {i}: no floor seen; its floor is taken at the bottom of its walls")
        if source == "next floor":
            warnings.append(
                f"storey {i}: no ceiling seen; its top is taken {config.unseen_slab} m under the next floor"
            )
        elif source == "top of walls":
            warnings.append(f"storey {i}: no ceiling seen; its top is taken at the top of its walls")
    return StoreyReport(tuple(storeys), tuple(f.level for f in levels), tuple(splits), tuple(warnings))


def _settle_facing(levels: list[_Found], config: StoreyConfig) -> list[_Found]:
    """The levels with a facing: one seen about as much from above as from below takes it from the slab
    (a ceiling has a floor just above it, a floor a ceiling just below); one that stays undecided is
    dropped (walls on both sides and no slab: furniture tops or a half-height partition, not a level)."""
    undecided = [f for f in levels if abs(f.level.up_share - 0.5) < config.facing_margin]
    decided = [f for f in levels if f not in undecided]
    for f in undecided:
        below = [g for g in decided if 0 < f.level.z - g.level.z <= config.max_slab and g.level.facing == "down"]
        above = [g for g in decided if 0 < g.level.z - f.level.z <= config.max_slab and g.level.facing == "up"]
        facing = "up" if below and not above else "down" if above and not below else None
        f.level = Level(f.level.z, f.level.area_m2, facing, f.level.up_share)
    return [f for f in levels if f.level.facing is not None]


def _floor_groups(floors: list[_Found], config: StoreyConfig) -> list[list[_Found]]:
    """Floors closer than a storey's height above the group's lowest belong to one storey (a split level)."""
    groups: list[list[_Found]] = []
    for f in floors:
        if groups and f.level.z - groups[-1][0].level.z < config.min_storey_height:
            groups[-1].append(f)
        else:
            groups.append([f])
    return groups


def _draft(
    group: list[_Found], next_floor: float, ceilings: list[_Found], grid: _ColumnGrid, config: StoreyConfig
) -> tuple[tuple | None, list[_Found]]:
    """The storey on one group of floors, ``(low, ceiling, top, area, source, group, "floor")``, and the
    ceilings it takes as its own; ``None`` where nothing that makes a storey stands on the floors."""
    low = group[0].level.z
    high = max(f.level.z for f in group)
    own = [
        c for c in ceilings
        if low + config.min_storey_height <= c.level.z < next_floor
        and c.level.z - high >= config.min_storey_height / 2
        and c.level.z - low <= config.max_storey_height
    ]  # fmt: skip
    if own:
        ceiling = max(own, key=lambda c: c.level.area_m2).level.z
        top = max(c.level.z for c in own)
        source = "ceiling"
    elif _wall_share(grid, group) < config.min_wall_share:
        return None, []  # no ceiling and hardly a wall: ground seen through a window or under an open sky
    elif np.isfinite(next_floor):
        walls = _top_of_walls(grid, group, config)
        if walls is None or walls - low < config.min_storey_height:
            return None, []  # no walls stand on it: ground seen through a window, far under the storey
        ceiling = top = next_floor - config.unseen_slab
        source = "next floor"
    else:
        ceiling = _top_of_walls(grid, group, config)
        if ceiling is None or not (config.min_storey_height <= ceiling - low <= config.max_storey_height):
            return None, []  # a floor with nothing built on it
        top = ceiling
        source = "top of walls"
    if ceiling - low < config.min_storey_height:
        return None, []
    area = float(np.logical_or.reduce([f.mask for f in group]).sum() * grid.cell**2)
    return (low, ceiling, top, area, source, group, "floor"), own


def _floorless(ceilings, used, floors, grid: _ColumnGrid, config: StoreyConfig) -> list[tuple]:
    """Storeys of ceilings with no floor under them (a phone held high sees little of the floor): the
    floor is taken where the walls under the ceiling end."""
    orphans = [
        c for c in ceilings
        if c not in used
        and not any(config.min_storey_height / 2 <= c.level.z - f.level.z <= config.max_storey_height for f in floors)
    ]  # fmt: skip
    groups: list[list[_Found]] = []
    for c in orphans:
        if groups and c.level.z - groups[-1][0].level.z < config.min_storey_height:
            groups[-1].append(c)
        else:
            groups.append([c])
    drafts = []
    for group in groups:
        main = max(group, key=lambda c: c.level.area_m2)
        low = _bottom_of_walls(grid, group, config)
        if low is None or not config.min_storey_height <= main.level.z - low <= config.max_storey_height:
            continue
        area = float(np.logical_or.reduce([c.mask for c in group]).sum() * grid.cell**2)
        drafts.append((low, main.level.z, max(c.level.z for c in group), area, "ceiling", [], "bottom of walls"))
    return drafts


def _bottom_of_walls(grid: _ColumnGrid, group: list[_Found], config: StoreyConfig) -> float | None:
    """Where the walls under a ceiling end, going down: walls seen by a phone held high thin out
    towards the floor, so the run of layers under the ceiling is followed to its first ``wall_gap``
    without voxels, and the floor put where all but 1 % of the run's voxels lie above."""
    mask = np.logical_or.reduce([c.mask for c in group])
    k1 = min(c.layer for c in group) - 2
    if k1 <= 0:
        return None
    profile = grid.count[mask][:, :k1].sum(axis=0)[::-1]  # from under the ceiling downwards
    filled = np.flatnonzero(profile > 0)
    if len(filled) == 0:
        return None
    gaps = np.flatnonzero(np.diff(filled) > config.wall_gap / grid.layer)
    run = profile[: (filled[gaps[0]] if len(gaps) else filled[-1]) + 1]
    last = int(np.searchsorted(np.cumsum(run), 0.99 * run.sum()))
    return grid.layer_z(k1 - 1 - last) - grid.layer / 2


def _count_between(z: np.ndarray, low: float, high: float, block: int = 1_000_000) -> int:
    """Points with low <= z <= high, a block at a time (no mask as long as the cloud)."""
    return sum(int(np.count_nonzero((part >= low) & (part <= high))) for part in
               (z[i : i + block] for i in range(0, len(z), block)))  # fmt: skip


def _roofed(floors: list[_Found], ceilings: list[_Found], config: StoreyConfig) -> list[_Found]:
    """Of floors less than a storey apart, those under a ceiling of their own: ground seen through a
    window or an open landing outside is a floor-like level a metre under the storey's, but roofless."""
    keep = []
    for f in floors:
        near = [g for g in floors if g is not f and abs(g.level.z - f.level.z) < config.min_storey_height]
        if not near:
            keep.append(f)
            continue
        over = [
            c.mask for c in ceilings
            if config.min_storey_height / 2 <= c.level.z - f.level.z <= config.max_storey_height
        ]  # fmt: skip
        covered = np.logical_or.reduce(over).astype(bool) & f.mask if over else np.zeros_like(f.mask)
        if covered.sum() >= config.roof_coverage * f.mask.sum() or f.level.area_m2 >= max(
            g.level.area_m2 for g in near
        ):
            keep.append(f)
    return keep


def _wall_share(grid: _ColumnGrid, group: list[_Found]) -> float:
    """The share of a floor's columns (and their neighbours) with points 1.0-1.6 m over it: rooms have
    walls and furniture everywhere, ground outside has a tree or a facade here and there."""
    mask = _dilate(np.logical_or.reduce([f.mask for f in group]))
    k = min(f.layer for f in group)
    band = grid.count[mask][:, k + int(round(1.0 / grid.layer)) : k + int(round(1.6 / grid.layer))]
    return float(np.mean(band.sum(axis=1) > 0)) if band.size else 0.0


def _top_of_walls(grid: _ColumnGrid, group: list[_Found], config: StoreyConfig) -> float | None:
    """Where the walls over a floor end, going up: the run of layers over it is followed to its first
    ``wall_gap`` without voxels (furniture tops and a phone's thin coverage leave sparse layers, not
    empty ones), and its top is the highest layer of the run with a tenth of the voxels of a typical
    layer of its walls (a few stray returns above the walls do not reach that)."""
    # The floor's own columns, not their neighbours: a facade or trees outside rise past the roof.
    mask = np.logical_or.reduce([f.mask for f in group])
    k0 = min(f.layer for f in group) + 3
    profile = grid.count[mask][:, k0:].sum(axis=0)
    filled = np.flatnonzero(profile > 0)
    if len(filled) == 0:
        return None
    gaps = np.flatnonzero(np.diff(filled) > config.wall_gap / grid.layer)
    run = profile[: (filled[gaps[0]] if len(gaps) else filled[-1]) + 1]
    # A typical layer of its walls, from the height every storey's walls reach (a long thin tail of
    # stray returns over a storey without a ceiling must not lower it).
    typical = np.median(run[: max(1, int(config.min_storey_height / grid.layer) - 3)])
    last = int(np.flatnonzero(run >= 0.1 * typical)[-1])
    return grid.layer_z(k0 + last)  # the walls end somewhere in that layer: its middle
