"""How well the walls and heights are measured, against a synthetic scene's truth.

* **Wall thickness**: each wall whose thickness was measured (both of its faces scanned) against the
  generator's wall along the same centre line (parallel, its middle within :data:`MATCH_M`); the absolute
  difference in metres. Walls flagged ``measured: false`` carry a stated default and are left out.
* **Room height**: each room against the generator's room it overlaps most (IoU above one half): the
  absolute difference of the floor-to-ceiling heights.

The truth comes from the generator itself: a scene is rebuilt from the dataset's seed
(:func:`frinet_cli.synth.dataset.make_scene`), whose layout knows every wall's centre line and thickness
and every room's ceiling; the ground-truth files do not record them, and the scenes are deterministic.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from shapely import LineString, Point, Polygon

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.walls import attach_walls
from frinet_cli.errors import ConfigError, FormatError

MATCH_M = 0.10  # a measured wall's middle this close to a generator's centre line is that wall
PARALLEL_COS = float(np.cos(np.radians(5.0)))


@dataclass(frozen=True)
class WallTruth:
    """The generator's walls (centre-line segments and thicknesses) and rooms (with their heights), in the
    scan's frame."""

    segments: list[np.ndarray]  # (2, 2) each
    thicknesses: list[float]
    rooms: list[Polygon]
    heights: list[float]


@dataclass
class WallErrors:
    """Absolute errors in metres, one per measured wall and one per matched room."""

    thickness: list[float] = field(default_factory=list)
    height: list[float] = field(default_factory=list)
    walls: int = 0  # all walls, measured or not
    rooms: int = 0

    def add(self, other: WallErrors) -> None:
        self.thickness += other.thickness
        self.height += other.height
        self.walls += other.walls
        self.rooms += other.rooms

    def summary(self) -> dict:
        def median(values):
            return float(np.median(values)) if values else None

        def p90(values):
            return float(np.percentile(values, 90)) if values else None

        return {
            "thickness_median_error_m": median(self.thickness), "thickness_p90_error_m": p90(self.thickness),
            "thickness_measured_walls": len(self.thickness), "walls": self.walls,
            "height_median_error_m": median(self.height), "height_p90_error_m": p90(self.height),
            "rooms_matched": len(self.height), "rooms": self.rooms,
        }  # fmt: skip

    def describe(self) -> str:
        """Two lines for a benchmark's output."""
        s = self.summary()

        def cm(value):
            return "n/a" if value is None else f"{100 * value:.1f} cm"

        return (
            f"wall thickness (both faces scanned): median error {cm(s['thickness_median_error_m'])}, p90 "
            f"{cm(s['thickness_p90_error_m'])} over {s['thickness_measured_walls']} walls (of {s['walls']}; the "
            f"others are flagged measured: false)\n"
            f"room height: median error {cm(s['height_median_error_m'])}, p90 {cm(s['height_p90_error_m'])} over "
            f"{s['rooms_matched']} rooms (of {s['rooms']})"
        )


def truth_of(layout, scan) -> WallTruth:
    """A generated scene's walls and rooms (:class:`frinet_cli.synth.layout.Layout` and its
    :class:`~frinet_cli.synth.scan.Scan`) in the scan's frame."""
    segments, thicknesses = [], []
    for wall in layout.walls:
        coords = np.asarray(wall.line.coords, dtype=np.float64)
        for a, b in zip(coords[:-1], coords[1:]):  # the exterior wall is the outline's ring
            segments.append(scan.to_scan_frame(np.array([a, b])))
            thicknesses.append(float(wall.thickness))
    rooms = [Polygon(scan.to_scan_frame(np.asarray(r.polygon.exterior.coords))) for r in layout.rooms]
    return WallTruth(segments, thicknesses, rooms, [float(r.ceiling) for r in layout.rooms])


def wall_errors(plan: Floorplan, truth: WallTruth) -> WallErrors:
    """The errors of ``plan``'s walls and room heights (:func:`frinet_cli.core.walls.attach_walls` made
    them) against ``truth``."""
    errors = WallErrors(walls=len(plan.walls), rooms=len(plan.rooms))
    lines = [LineString(s) for s in truth.segments]
    for wall in plan.walls:
        if not wall.thickness_measured:
            continue
        middle = Point((np.asarray(wall.start) + np.asarray(wall.end)) / 2)
        best, best_distance = None, MATCH_M
        for k, segment in enumerate(truth.segments):
            d = segment[1] - segment[0]
            if abs(float(d @ wall.direction)) < PARALLEL_COS * np.linalg.norm(d):
                continue
            distance = lines[k].distance(middle)
            if distance <= best_distance:
                best, best_distance = k, distance
        if best is not None:
            errors.thickness.append(abs(wall.thickness_m - truth.thicknesses[best]))
    for room in plan.rooms:
        if room.height_m is None:
            continue
        ious = [room.polygon.intersection(p).area / max(room.polygon.union(p).area, 1e-12) for p in truth.rooms]
        if ious and max(ious) > 0.5:
            errors.height.append(abs(room.height_m - truth.heights[int(np.argmax(ious))]))
    return errors


def synthetic_wall_errors(root: str | Path, split: str = "test", limit: int | None = None) -> WallErrors:
    """Walls and heights measured on each scene of a ``frinet synth`` dataset's ``split``, with the rooms
    of the ground truth (so that the measurement alone is scored, not the room prediction): each scene
    rebuilt from its seed, preprocessed as the dataset was, its walls attached, compared with its truth."""
    from frinet_cli.pointcloud.preprocess import preprocess
    from frinet_cli.synth.dataset import make_scene, scene_plan

    config = _synth_config(Path(root))
    total = WallErrors()
    scenes = [i for i, s in scene_plan(config) if s == split][:limit]
    for scene_id in scenes:
        _, layout, scan = make_scene(config, scene_id)
        result = preprocess(scan.file_points().astype(np.float64), config.preprocess_config(scan.units), scan.colors)
        truth = truth_of(layout, scan)
        plan = Floorplan(rooms=[Room(p, id=k) for k, p in enumerate(truth.rooms)], transform=result.transform)
        plan = attach_walls(plan, result.evidence, StoreyLevels.from_meta(result.meta))
        total.add(wall_errors(plan, truth))
    return total


def _synth_config(root: Path):
    """The dataset's generator settings from its manifest, checked to be ones the defaults rebuild."""
    from frinet_cli.synth.dataset import MANIFEST, SynthConfig, _with_later_defaults

    try:
        doc = json.loads((root / MANIFEST).read_text(encoding="utf-8"))
        counts = tuple(int(doc["counts"][s]) for s in ("train", "val", "test"))
        settings = doc["settings"]
        config = SynthConfig(
            count=sum(counts), seed=int(doc["seed"]), split_counts=counts, points=int(settings["points"]),
            units=str(settings["units"]), image_size=int(settings["image_size"]),
            generator=int(doc["generator_version"]),
        )  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise FormatError(f"not a frinet synth dataset ({exc.__class__.__name__})", root / MANIFEST) from None
    if _with_later_defaults(settings, config) != config.settings():
        raise ConfigError("the dataset was made with other layout or scan settings than the defaults", root)
    return config
