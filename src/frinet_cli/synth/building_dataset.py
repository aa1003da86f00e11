"""Write a split of synthetic buildings, resumably and in parallel.

```
ROOT/scans/buildings/<id>.ply      one point cloud per building (metres, z up, as the flat scans)
ROOT/gt/buildings/<id>.json        storeys, rooms per storey and flat, flats' point ranges (docs/buildings.md)
ROOT/buildings.json                what was generated, with which settings
```

Building ``i`` is drawn from ``(seed, i)`` alone; the ground truth is written last, as the building's
completion mark, so an interrupted run resumes with the same command.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field
from pathlib import Path

from frinet_cli import __version__
from frinet_cli.atomic import write_text
from frinet_cli.errors import ConfigError, OutputError
from frinet_cli.jsonfile import read_json
from frinet_cli.synth.building import GENERATOR, BuildingConfig, building_ground_truth, generate_building
from frinet_cli.synth.dataset import SceneReport, scene_seed
from frinet_cli.synth.ply import write_ply

SPLIT = "buildings"
MANIFEST = "buildings.json"


@dataclass(frozen=True)
class BuildingSplitConfig:
    count: int
    seed: int = 0
    building: BuildingConfig = field(default_factory=BuildingConfig)

    def settings(self) -> dict:
        return json.loads(json.dumps({"generator_version": GENERATOR, "seed": self.seed, "count": self.count,
                                      "building": asdict(self.building)}))  # fmt: skip


def building_paths(root: Path, building_id: int) -> tuple[Path, Path]:
    name = f"{building_id:05d}"
    return root / "scans" / SPLIT / f"{name}.ply", root / "gt" / SPLIT / f"{name}.json"


def write_building(root: str | Path, building_id: int, config: BuildingSplitConfig) -> SceneReport:
    """Generate and write one building (its scan, then its ground truth); a finished one is skipped."""
    root = Path(root)
    scan_path, gt_path = building_paths(root, building_id)
    if scan_path.is_file() and gt_path.is_file():
        return SceneReport(building_id, SPLIT, skipped=True)
    start = time.perf_counter()
    seed = scene_seed(config.seed, building_id)
    building = generate_building(seed, config.building)
    gt = building_ground_truth(building_id, seed, building)
    generated = time.perf_counter()
    write_ply(scan_path, building.points.astype("float32"), building.colors)
    write_text(gt_path, json.dumps(gt, indent=1))
    end = time.perf_counter()
    return SceneReport(
        building_id, SPLIT, False, len(building.points), len(building.rooms), end - start,
        {"generate": generated - start, "write_scan": end - generated},
    )  # fmt: skip


def prepare_building_root(root: Path, config: BuildingSplitConfig) -> int:
    """Create the folders, check a split already there matches; returns the buildings already done."""
    if root.exists() and not root.is_dir():
        raise OutputError("output path exists and is not a folder", root)
    manifest = root / MANIFEST
    if manifest.is_file():
        old = read_json(manifest, "building split description")
        if not isinstance(old, dict) or old.get("settings") != config.settings():
            raise ConfigError(
                "this folder holds buildings made with other settings; use the same options to resume, "
                "or another folder",
                manifest,
            )
    elif root.is_dir() and any(root.iterdir()):
        raise OutputError(f"output folder is not empty and holds no frinet building split (no {MANIFEST})", root)
    for folder in ("scans", "gt"):
        (root / folder / SPLIT).mkdir(parents=True, exist_ok=True)
    _write_manifest(root, config, complete=False)
    return sum(all(p.is_file() for p in building_paths(root, i)) for i in range(config.count))


def generate_buildings(
    root: str | Path,
    config: BuildingSplitConfig,
    workers: int = 1,
    on_building: Callable[[SceneReport], None] | None = None,
) -> list[SceneReport]:
    root = Path(root)
    prepare_building_root(root, config)
    reports: list[SceneReport] = []

    def done(report: SceneReport) -> None:
        reports.append(report)
        if on_building:
            on_building(report)

    if workers <= 1:
        for i in range(config.count):
            done(write_building(root, i, config))
    else:
        context = multiprocessing.get_context("spawn")  # as synth.dataset: the parent holds threads
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = [pool.submit(write_building, str(root), i, config) for i in range(config.count)]
            try:
                for future in as_completed(futures):
                    done(future.result())
            except BrokenProcessPool:
                raise OutputError(
                    "a worker process died (out of memory?); run the same command again to resume", root
                ) from None
            finally:
                for future in futures:
                    future.cancel()
    _write_manifest(root, config, complete=True)
    return sorted(reports, key=lambda r: r.scene_id)


def _write_manifest(root: Path, config: BuildingSplitConfig, complete: bool) -> Path:
    doc = {"name": "frinet-synthetic-buildings", "generator_version": GENERATOR, "frinet_version": __version__,
           "count": config.count, "complete": complete, "settings": config.settings()}  # fmt: skip
    return write_text(root / MANIFEST, json.dumps(doc, indent=1))
