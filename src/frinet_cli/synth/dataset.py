"""Write a synthetic dataset in the model-ready layout (docs/architecture.md), resumably and in parallel.

```
ROOT/scans/<split>/<id>.ply, gt/<split>/<id>.json       raw scans and world ground truth
ROOT/<split>/<id>.png, height/<split>/<id>.png          8-bit density and wall-height images
ROOT/transforms/<split>/<id>.json                       the ImageTransform of each image
ROOT/evidence/<split>/<id>.npz                          the preprocess's scene evidence (wall faces, footprint)
ROOT/annotations/<split>.json                           COCO polygons in pixels (as Structured3D's)
ROOT/preview/<split>/<id>.png                           density with the ground truth drawn (optional)
ROOT/dataset.json                                       what was generated, with which settings
```

Scene ``i`` is drawn from ``(seed, i)`` alone, so a dataset is the same whatever the number of workers
and however often it was interrupted; finished scenes are skipped, every file is written atomically and
the transform (or, without images, the ground truth) is written last, as the scene's completion mark.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
from PIL import Image

from frinet_cli import __version__
from frinet_cli.atomic import atomic_path, write_text
from frinet_cli.core.evidence import write_evidence
from frinet_cli.core.transform import ImageTransform
from frinet_cli.data.coco import CocoImage, write_coco
from frinet_cli.errors import ConfigError, FrinetError, OutputError, UsageError
from frinet_cli.synth.ground_truth import ground_truth, read_ground_truth, write_ground_truth
from frinet_cli.synth.layout import Layout, LayoutConfig, generate_layout
from frinet_cli.synth.ply import write_ply
from frinet_cli.synth.preview import preview_image
from frinet_cli.synth.realism import RealismConfig, draw_capture
from frinet_cli.synth.scan import Scan, ScanConfig, synthesize_scan
from frinet_cli.synth.styles import StyleConfig, draw_styles

DATASET_NAME = "frinet-synthetic"
SPLITS = ("train", "val", "test")
STRUCTURED3D_SPLIT = (3000, 250, 250)  # scenes 0-2999 train, 3000-3249 val, 3250-3499 test
MANIFEST = "dataset.json"
MM_FRACTION = 0.2  # of scenes written in millimetres when units == "mixed"
GENERATORS = (1, 2, 3)  # 1: the original scenes, draw for draw; 2: adds synth.realism's switches; 3: synth.styles


@dataclass(frozen=True)
class SynthConfig:
    """A synthetic dataset: how many scenes, from which seed, and what to write for each."""

    count: int
    seed: int = 0
    split_counts: tuple[int, int, int] | None = None  # train, val, test; default Structured3D's ratios
    points: int = 200_000
    units: str = "m"  # "m", "mm" or "mixed" (a fifth of the scenes in mm)
    images: bool = True  # run the preprocess and write the model-ready images and annotations
    preview: bool = False
    image_size: int = 256
    only_splits: tuple[str, ...] | None = None  # write these splits alone (scene ids unchanged); None = all
    scene_range: tuple[int, int] | None = None  # write scene ids first <= id < last alone; None = all
    generator: int = 1  # one of GENERATORS
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    scan: ScanConfig = field(default_factory=ScanConfig)  # its points and units are set from the above
    realism: RealismConfig = field(default_factory=RealismConfig)  # generator 2's switches
    styles: StyleConfig = field(default_factory=StyleConfig)  # generator 3's: phone LiDAR, open plan

    def __post_init__(self) -> None:
        if self.count < 1:
            raise UsageError(f"--count must be at least 1, got {self.count}")
        if self.split_counts is not None:
            if len(self.split_counts) != 3 or min(self.split_counts) < 0 or sum(self.split_counts) != self.count:
                raise UsageError(f"--split-counts {self.split_counts} must be three counts adding up to {self.count}")
        if self.units not in ("m", "mm", "mixed"):
            raise UsageError(f"--units must be m, mm or mixed, got {self.units!r}")
        if self.points < 1000:
            raise UsageError(f"--points must be at least 1000, got {self.points}")
        if self.preview and not self.images:
            raise UsageError("--preview draws on the preprocessed images; it cannot be combined with --no-images")
        if self.only_splits is not None and (not self.only_splits or set(self.only_splits) - set(SPLITS)):
            raise UsageError(f"--only-splits must name some of {', '.join(SPLITS)}, got {','.join(self.only_splits)}")
        if self.scene_range is not None:
            first, last = self.scene_range
            if not 0 <= first < last <= self.count:
                raise UsageError(f"--scenes {first}:{last} must be FIRST:LAST with 0 <= FIRST < LAST <= {self.count}")
        if not 32 <= self.image_size <= 4096:
            raise UsageError(f"--size must be between 32 and 4096, got {self.image_size}")
        if self.generator not in GENERATORS:
            raise UsageError(f"--generator must be one of {', '.join(map(str, GENERATORS))}, got {self.generator}")

    def counts(self) -> dict[str, int]:
        return dict(zip(SPLITS, self.split_counts or default_split_counts(self.count)))

    def settings(self) -> dict:
        """Everything that decides the scenes' content; a resumed run must match it."""
        realism = {"realism": asdict(self.realism)} if self.generator >= 2 else {}
        if self.generator >= 3:
            realism["styles"] = asdict(self.styles)
        return json.loads(
            json.dumps(
                {
                    "generator_version": str(self.generator),
                    "seed": self.seed,
                    "counts": self.counts(),
                    "points": self.points,
                    "units": self.units,
                    "image_size": self.image_size,
                    "layout": asdict(self.layout),
                    "scan": asdict(self.scan_config("m")),
                    "preprocess": asdict(self.preprocess_config("m")),
                }
                | realism
            )
        )

    def scan_config(self, units: str) -> ScanConfig:
        return replace(self.scan, points=self.points, units=units)

    def preprocess_config(self, units: str):
        from frinet_cli.pointcloud.preprocess import PreprocessConfig

        return PreprocessConfig(size=self.image_size, units=units)


@dataclass
class SceneReport:
    scene_id: int
    split: str
    skipped: bool
    points: int = 0
    rooms: int = 0
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)  # generate, write_scan, preprocess, write_images


def default_split_counts(count: int) -> tuple[int, int, int]:
    """Structured3D's 3000/250/250 proportions, with val and test the same size."""
    held_out = round(count * STRUCTURED3D_SPLIT[1] / sum(STRUCTURED3D_SPLIT))
    return count - 2 * held_out, held_out, held_out


def scene_plan(config: SynthConfig) -> list[tuple[int, str]]:
    """(scene id, split) for every scene to write: ids run through train, then val, then test, as in
    Structured3D, whether or not ``config.only_splits`` or ``config.scene_range`` leave some scenes out (so
    a test split made alone holds the same scenes as the full dataset's)."""
    first, last = config.scene_range or (0, config.count)
    plan, next_id = [], 0
    for split, n in config.counts().items():
        if config.only_splits is None or split in config.only_splits:
            plan.extend((next_id + i, split) for i in range(n) if first <= next_id + i < last)
        next_id += n
    return plan


def scene_seed(seed: int, scene_id: int) -> int:
    """The seed of one scene, independent of every other scene."""
    return int(np.random.SeedSequence([seed, scene_id]).generate_state(1, dtype=np.uint32)[0])


def make_scene(config: SynthConfig, scene_id: int) -> tuple[int, Layout, Scan]:
    """Scene ``scene_id`` of the dataset: its seed, layout and scan (nothing written). Generator 2
    draws its switches from a stream of their own, so layout and scan keep generator 1's streams;
    generator 3 draws its two from another, so a scene with neither is generator 2's."""
    seed = scene_seed(config.seed, scene_id)
    capture = draw_capture(np.random.default_rng([seed, 3]), config.realism) if config.generator >= 2 else None
    styles = draw_styles(np.random.default_rng([seed, 4]), config.styles) if config.generator >= 3 else None
    if styles is not None:
        capture = styles.capture(capture)
    layout_config = config.layout if capture is None else capture.layout_config(config.layout)
    open_plan = None
    if styles is not None:
        layout_config = styles.layout_config(layout_config)
        open_plan = config.styles.open_plan if styles.open_plan else None
    layout = generate_layout(np.random.default_rng([seed, 0]), layout_config, open_plan)
    units = config.units
    if units == "mixed":
        units = "mm" if np.random.default_rng([seed, 2]).random() < MM_FRACTION else "m"
    scan_config = config.scan_config(units)
    if capture is not None:
        capture.label_rooms(layout)
        scan_config = capture.scan_config(scan_config)
    if styles is not None:
        scan_config = styles.scan_config(scan_config)
    scan = synthesize_scan(layout, scan_config, np.random.default_rng([seed, 1]), capture, styles)
    return seed, layout, scan


@dataclass(frozen=True)
class ScenePaths:
    scan: Path
    gt: Path
    density: Path
    height: Path
    transform: Path
    evidence: Path
    preview: Path

    @classmethod
    def of(cls, root: Path, split: str, scene_id: int) -> ScenePaths:
        name = f"{scene_id:05d}"
        return cls(
            root / "scans" / split / f"{name}.ply",
            root / "gt" / split / f"{name}.json",
            root / split / f"{name}.png",
            root / "height" / split / f"{name}.png",
            root / "transforms" / split / f"{name}.json",
            root / "evidence" / split / f"{name}.npz",
            root / "preview" / split / f"{name}.png",
        )


def scene_done(root: Path, split: str, scene_id: int, config: SynthConfig) -> bool:
    paths = ScenePaths.of(root, split, scene_id)
    if not paths.gt.is_file() or not paths.scan.is_file():
        return False
    if config.images and not paths.transform.is_file():
        return False
    return not config.preview or paths.preview.is_file()


def write_scene(root: str | Path, split: str, scene_id: int, config: SynthConfig) -> SceneReport:
    """Generate and write one scene (all of its files); a finished scene is skipped."""
    root = Path(root)
    if scene_done(root, split, scene_id, config):
        return SceneReport(scene_id, split, skipped=True)
    start = time.perf_counter()
    timings: dict[str, float] = {}
    tick = time.perf_counter()
    seed, layout, scan = make_scene(config, scene_id)
    gt = ground_truth(scene_id, seed, layout, scan, config.generator)
    timings["generate"] = time.perf_counter() - tick
    paths = ScenePaths.of(root, split, scene_id)
    tick = time.perf_counter()
    file_points = scan.file_points()
    write_ply(paths.scan, file_points, scan.colors)
    write_ground_truth(paths.gt, gt)
    timings["write_scan"] = time.perf_counter() - tick
    if config.images:
        _write_images(paths, scene_id, gt, file_points, scan, config, timings)
    return SceneReport(
        scene_id, split, False, len(scan.points), len(layout.rooms), time.perf_counter() - start, timings
    )


def _write_images(
    paths: ScenePaths, scene_id: int, gt: dict, file_points, scan: Scan, config: SynthConfig, timings
) -> None:
    from frinet_cli.pointcloud.preprocess import preprocess

    tick = time.perf_counter()
    try:
        result = preprocess(file_points.astype(np.float64), config.preprocess_config(scan.units), scan.colors)
    except FrinetError as exc:
        raise type(exc)(f"scene {scene_id}: preprocessing failed: {exc.reason}", paths.scan) from None
    timings["preprocess"] = time.perf_counter() - tick
    tick = time.perf_counter()
    _write_png(paths.density, result.density)
    _write_png(paths.height, result.height)
    if result.evidence is not None:
        write_evidence(paths.evidence, result.evidence)
    if config.preview:
        image = coco_image(scene_id, gt, result.transform)
        picture = preview_image(
            result.density, result.height, image.rooms, image.categories, image.doors, image.windows
        )
        _save_png(paths.preview, picture)
    write_text(paths.transform, result.transform.to_json())  # last: marks the scene as complete
    timings["write_images"] = time.perf_counter() - tick


def coco_image(scene_id: int, gt: dict, transform: ImageTransform) -> CocoImage:
    """A scene's ground truth in the pixels of its image."""
    rooms = [transform.world_to_pixel(np.asarray(r["polygon"], dtype=np.float64)) for r in gt["rooms"]]
    return CocoImage(
        image_id=scene_id,
        file_name=f"{scene_id:05d}.png",
        width=transform.width,
        height=transform.height,
        rooms=rooms,
        categories=[int(r["category_id"]) for r in gt["rooms"]],
        doors=[transform.world_to_pixel(np.asarray(d, dtype=np.float64)) for d in gt.get("doors", [])],
        windows=[transform.world_to_pixel(np.asarray(w, dtype=np.float64)) for w in gt.get("windows", [])],
    )


def write_annotations(root: str | Path, config: SynthConfig) -> dict[str, int]:
    """``annotations/<split>.json`` for every split, from the ground truth and transforms on disk.

    Every scene of the full plan that is on disk counts, so a run limited by ``only_splits`` or
    ``scene_range`` keeps the annotations of the scenes an earlier run wrote, and an interrupted split is
    annotated as far as it got.
    """
    root = Path(root)
    written = {}
    by_split: dict[str, list[int]] = {s: [] for s in SPLITS}
    for scene_id, split in scene_plan(replace(config, only_splits=None, scene_range=None)):
        by_split[split].append(scene_id)
    for split, ids in by_split.items():
        images = []
        for scene_id in ids:
            paths = ScenePaths.of(root, split, scene_id)
            if not paths.transform.is_file():
                continue
            transform = ImageTransform.from_json(paths.transform.read_text(encoding="utf-8"))
            images.append(coco_image(scene_id, read_ground_truth(paths.gt), transform))
        write_coco(root / "annotations" / f"{split}.json", images)
        written[split] = len(images)
    return written


def prepare_root(root: str | Path, config: SynthConfig) -> int:
    """Create the folders and check a dataset already there matches; returns the scenes already done."""
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise OutputError("output path exists and is not a folder", root)
    manifest = root / MANIFEST
    if manifest.is_file():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ConfigError(f"cannot read the existing dataset description ({exc})", manifest) from None
        stored = _with_later_defaults(old.get("settings") or {}, config)
        if stored != config.settings():
            diff = sorted(k for k in config.settings() if stored.get(k) != config.settings()[k])
            raise ConfigError(
                f"this folder holds a dataset made with other settings ({', '.join(diff)}); "
                "use the same options to resume it, or another folder",
                manifest,
            )
    elif root.is_dir() and any(root.iterdir()):
        raise OutputError("output folder is not empty and holds no frinet dataset (no dataset.json)", root)
    folders = (
        ["scans", "gt"]
        + (["", "height", "transforms", "evidence"] if config.images else [])
        + (["preview"] if config.preview else [])
    )
    for folder in folders:
        for split in SPLITS:
            (root / folder / split).mkdir(parents=True, exist_ok=True)
    if config.images:
        (root / "annotations").mkdir(exist_ok=True)
    write_manifest(root, config, complete=False)
    return sum(scene_done(root, split, i, config) for i, split in scene_plan(config))


def _with_later_defaults(stored: dict, config: SynthConfig) -> dict:
    """A manifest's settings with the fields that later versions added filled in at their defaults.

    A new field's default keeps the old behaviour (generator 1's scenes stay byte for byte), so a dataset
    written before the field existed resumes under a config that leaves it at its default.
    """
    defaults = SynthConfig(count=config.count, generator=config.generator).settings()
    filled = dict(stored)
    for key, value in defaults.items():
        if isinstance(value, dict) and isinstance(stored.get(key), dict):
            filled[key] = {name: stored[key].get(name, default) for name, default in value.items()} | stored[key]
    return filled


def write_manifest(root: Path, config: SynthConfig, complete: bool, extra: dict | None = None) -> Path:
    doc = {
        "name": DATASET_NAME,
        "generator_version": str(config.generator),
        "frinet_version": __version__,
        "seed": config.seed,
        "counts": config.counts(),
        "complete": complete,
        "images": config.images,
        "settings": config.settings(),
    } | (extra or {})
    return write_text(Path(root) / MANIFEST, json.dumps(doc, indent=1))


def generate_dataset(
    root: str | Path, config: SynthConfig, workers: int = 1, on_scene: Callable[[SceneReport], None] | None = None
) -> list[SceneReport]:
    """Write every scene of ``config`` under ``root`` (resuming), then the annotations and manifest."""
    root = Path(root)
    prepare_root(root, config)
    tasks = [(str(root), split, scene_id, config) for scene_id, split in scene_plan(config)]
    reports: list[SceneReport] = []
    if workers <= 1:
        for task in tasks:
            report = _write_scene_task(task)
            reports.append(report)
            if on_scene:
                on_scene(report)
    else:
        # spawn: the parent may hold threads (the progress bar) that fork would copy mid-flight. An
        # executor, unlike multiprocessing.Pool, notices a worker that dies (killed for memory).
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = [pool.submit(_write_scene_task, task) for task in tasks]
            try:
                for future in as_completed(futures):
                    report = future.result()
                    reports.append(report)
                    if on_scene:
                        on_scene(report)
            except BrokenProcessPool:
                raise OutputError(
                    "a worker process died (out of memory?); run the same command again to resume", root
                ) from None
            finally:
                for future in futures:
                    future.cancel()
    tags = _tag_counts(root, config)
    counts = write_annotations(root, config) if config.images else {}
    write_manifest(root, config, complete=True, extra={"annotated": counts, "tags": tags})
    return sorted(reports, key=lambda r: r.scene_id)


def _write_scene_task(task) -> SceneReport:
    root, split, scene_id, config = task
    return write_scene(root, split, scene_id, config)


def _tag_counts(root: Path, config: SynthConfig) -> dict[str, int]:
    counts: dict[str, int] = {}
    for scene_id, split in scene_plan(config):
        gt = read_ground_truth(ScenePaths.of(root, split, scene_id).gt)
        for tag, value in gt.get("tags", {}).items():
            counts[tag] = counts.get(tag, 0) + int(bool(value))
    return counts


def _write_png(path: Path, image: np.ndarray) -> None:
    _save_png(path, Image.fromarray(np.round(np.clip(image, 0, 1) * 255).astype(np.uint8)))


def _save_png(path: Path, picture: Image.Image) -> None:
    with atomic_path(path) as tmp:
        picture.save(tmp, format="PNG")
