"""The two rules every plan keeps (:mod:`frinet_cli.fitting.invariants`), measured on the plan as written.

* **Overlap**: no two rooms of a storey share more than :attr:`PlanRules.max_overlap_m2` (0.1 m²).
* **Area**: each room's ``area_m2`` is its drawn polygon's area to :attr:`PlanRules.area_tolerance_m2`
  (0.01 m²).

Both are read from the GeoJSON the writer makes of the plan (:func:`~frinet_cli.writers.geojson.plan_to_geojson`,
the file ``predict`` saves), not from the plan in memory, so that what a reader of the file sees is what
is measured: each room is its feature's exterior ring, its area the stated ``area_m2``. A plan is one
storey; a building's storeys are measured one plan at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

from shapely import Polygon

from frinet_cli.core.floorplan import Floorplan
from frinet_cli.fitting.invariants import PlanRules


@dataclass(frozen=True)
class PlanRuleMeasure:
    """One plan's worst pair of rooms and worst room."""

    rooms: int
    max_overlap_m2: float  # the largest area two of its rooms share
    max_area_error_m2: float  # the largest |area_m2 - drawn area| of a room

    def keeps(self, rules: PlanRules | None = None) -> bool:
        rules = rules or PlanRules()
        return self.max_overlap_m2 <= rules.max_overlap_m2 and self.max_area_error_m2 <= rules.area_tolerance_m2


def measure_plan(plan: Floorplan) -> PlanRuleMeasure:
    """Both rules' measures on ``plan`` as its GeoJSON states it (coordinates in metres)."""
    from frinet_cli.writers.geojson import plan_to_geojson  # the writers are not needed for the rest

    return measure_geojson(plan_to_geojson(plan, units="m"))


def measure_geojson(data: dict) -> PlanRuleMeasure:
    """Both rules' measures on a plan's GeoJSON (a FeatureCollection as ``predict`` writes it, in metres):
    each room feature's exterior ring against its ``area_m2``, and each pair of rooms of one storey (a
    building's features name theirs in ``storey``)."""
    storeys: dict[object, list[tuple[Polygon, float]]] = {}
    for feature in data["features"]:
        if feature["geometry"]["type"] != "Polygon":
            continue
        drawn = Polygon(feature["geometry"]["coordinates"][0])  # a reader draws the exterior ring
        properties = feature["properties"]
        storeys.setdefault(properties.get("storey"), []).append((drawn, float(properties["area_m2"])))
    rooms = [room for storey in storeys.values() for room in storey]
    area_error = max((abs(stated - drawn.area) for drawn, stated in rooms), default=0.0)
    overlap = max(
        (a.intersection(b).area for storey in storeys.values() for (a, _), (b, _) in combinations(storey, 2)),
        default=0.0,
    )
    return PlanRuleMeasure(len(rooms), float(overlap), float(area_error))


@dataclass
class PlanRuleCounts:
    """The measures over a split's plans: how many break each rule, and the worst of each."""

    rules: PlanRules = field(default_factory=PlanRules)
    plans: int = 0
    overlapping: list[int] = field(default_factory=list)  # scene ids of plans with an overlap past the rule
    misstated: list[int] = field(default_factory=list)  # scene ids with an area past the tolerance
    max_overlap_m2: float = 0.0
    max_area_error_m2: float = 0.0

    def add(self, scene_id: int, plan: Floorplan) -> PlanRuleMeasure:
        measure = measure_plan(plan)
        self.plans += 1
        if measure.max_overlap_m2 > self.rules.max_overlap_m2:
            self.overlapping.append(scene_id)
        if measure.max_area_error_m2 > self.rules.area_tolerance_m2:
            self.misstated.append(scene_id)
        self.max_overlap_m2 = max(self.max_overlap_m2, measure.max_overlap_m2)
        self.max_area_error_m2 = max(self.max_area_error_m2, measure.max_area_error_m2)
        return measure

    def summary(self) -> dict:
        return {
            "plans": self.plans,
            "max_overlap_rule_m2": self.rules.max_overlap_m2, "area_tolerance_m2": self.rules.area_tolerance_m2,
            "plans_overlapping": len(self.overlapping), "plans_misstating_area": len(self.misstated),
            "max_overlap_m2": round(self.max_overlap_m2, 6), "max_area_error_m2": round(self.max_area_error_m2, 9),
            "overlapping_scenes": self.overlapping[:20], "misstating_scenes": self.misstated[:20],
        }  # fmt: skip

    def describe(self, name: str) -> str:
        return (
            f"{name}: plan rules over {self.plans} plans: {len(self.overlapping)} with two rooms sharing over "
            f"{self.rules.max_overlap_m2} m² (largest shared {self.max_overlap_m2:.4f} m²), "
            f"{len(self.misstated)} with a room's area_m2 off its polygon's by over {self.rules.area_tolerance_m2} m² "
            f"(largest {self.max_area_error_m2:.2g} m²)"
        )
