"""``frinet synth`` as a library call: the command's options, checked, and the run they ask for.

The command builds :class:`SynthOptions` from its arguments, checks them with :func:`plan_synth` (every
error before any output) and calls :func:`run_synth`, which writes
either a flat dataset (:mod:`frinet_cli.synth.dataset`) or a split of buildings
(:mod:`frinet_cli.synth.building_dataset`) and says what it wrote.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from frinet_cli.errors import UsageError
from frinet_cli.synth.dataset import SceneReport, SynthConfig


@dataclass(frozen=True)
class SynthOptions:
    """The options of ``frinet synth``, as the command line gives them."""

    out_dir: Path
    count: int | None = None
    seed: int = 0
    split_counts: str | None = None  # "TRAIN,VAL,TEST"
    points: int = 200_000
    units: str = "m"
    size: int = 256
    workers: int = 1
    no_images: bool = False
    preview: bool = False
    only_splits: str | None = None  # "val,test"
    scenes: str | None = None  # "FIRST:LAST"
    generator: int = 1
    capture: str | None = None  # "phone": every scene a phone-LiDAR capture (generator 3)
    layout: str | None = None  # "open-plan": every flat open plan (generator 3)
    annotate_only: bool = False
    buildings: int | None = None  # a split of this many buildings instead of flats
    storeys: str = "2-4"  # "N" or "LOW-HIGH"
    flats_per_floor: str = "2-6"
    density: float = 2000.0  # building scan points per m² of floor

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise UsageError(f"--workers must be at least 1, got {self.workers}")

    def synth_config(self) -> SynthConfig:
        counts = _parse_split_counts(self.split_counts)
        count = self.count
        if count is None and counts is None:
            raise UsageError("give --count N (or --split-counts TRAIN,VAL,TEST, or --buildings N)")
        return SynthConfig(
            styles=self._styles(),
            count=sum(counts) if count is None else count,
            seed=self.seed,
            split_counts=counts,
            points=self.points,
            units=self.units,
            images=not self.no_images,
            preview=self.preview,
            image_size=self.size,
            only_splits=tuple(p.strip() for p in self.only_splits.split(",")) if self.only_splits else None,
            scene_range=_parse_scene_range(self.scenes),
            generator=self.generator,
        )

    def _styles(self):
        from frinet_cli.synth.styles import CAPTURES, LAYOUTS, StyleConfig

        for option, value, allowed in (("--capture", self.capture, CAPTURES), ("--layout", self.layout, LAYOUTS)):
            if value is None:
                continue
            if value not in allowed:
                raise UsageError(f"{option} must be one of {', '.join(allowed)}, got {value!r}")
            if self.generator != 3:
                raise UsageError(f"{option} {value} is a kind of scene of generator 3: add --generator 3")
        return StyleConfig().forced(self.capture, self.layout)

    def building_config(self):
        from frinet_cli.synth.building import BuildingConfig
        from frinet_cli.synth.building_dataset import BuildingSplitConfig

        if self.count is not None or self.split_counts is not None:
            raise UsageError("--buildings writes a split of its own: give it without --count or --split-counts")
        flat_only = {"--preview": self.preview, "--only-splits": self.only_splits, "--scenes": self.scenes,
                     "--annotate-only": self.annotate_only, "--units mm": self.units != "m",
                     "--generator 2 or 3": self.generator != 1, "--capture": self.capture,
                     "--layout": self.layout}  # fmt: skip
        given = [name for name, value in flat_only.items() if value]
        if given:
            raise UsageError(f"{', '.join(given)} cannot be combined with --buildings")
        if self.buildings < 1:
            raise UsageError(f"--buildings must be at least 1, got {self.buildings}")
        building = BuildingConfig(
            storeys=_parse_range(self.storeys, "--storeys"),
            flats_per_floor=_parse_range(self.flats_per_floor, "--flats-per-floor"),
            density=self.density,
        )
        return BuildingSplitConfig(count=self.buildings, seed=self.seed, building=building)


@dataclass
class SynthProgress:
    """What the command shows while :func:`run_synth` works: a note (resuming), then (total, already
    done) once the run is planned, then each scene's (or building's) report."""

    note: Callable[[str], None] = lambda line: None
    start: Callable[[int, int], None] = lambda total, done: None
    scene: Callable[[SceneReport], None] = lambda report: None


@dataclass
class SynthPlan:
    """A checked run: its folder is prepared (or, with ``--annotate-only``, already annotated)."""

    options: SynthOptions
    config: object  # SynthConfig, or BuildingSplitConfig with --buildings
    total: int = 0
    done: int = 0
    finished: list[str] | None = None  # the lines of a run that had nothing left to generate


def plan_synth(options: SynthOptions) -> SynthPlan:
    """Check the options and the output folder and prepare it, before anything is shown or generated;
    every problem is raised here as one error."""
    from frinet_cli.atomic import check_output_folder

    out_dir = options.out_dir
    if options.buildings is not None:
        from frinet_cli.synth.building_dataset import prepare_building_root

        config = options.building_config()
        check_output_folder(out_dir)
        return SynthPlan(options, config, config.count, prepare_building_root(out_dir, config))
    from frinet_cli.synth.dataset import prepare_root, scene_plan, write_annotations

    config = options.synth_config()
    check_output_folder(out_dir)
    if options.annotate_only:
        if options.no_images:
            raise UsageError("--annotate-only needs the images: a --no-images dataset has no annotations")
        if not (out_dir / "dataset.json").is_file():
            raise UsageError(f"{out_dir} holds no frinet dataset to annotate")
        prepare_root(out_dir, config)  # refuses a dataset made with other settings
        written = write_annotations(out_dir, config)
        lines = [f"annotated {out_dir}: " + ", ".join(f"{split} {n} scenes" for split, n in written.items())]
        return SynthPlan(options, config, finished=lines)
    done = prepare_root(out_dir, config)
    return SynthPlan(options, config, len(scene_plan(config)), done)


def run_synth(plan: SynthPlan, progress: SynthProgress | None = None) -> list[str]:
    """Generate what ``plan`` holds; returns the lines that say what was written."""
    progress = progress or SynthProgress()
    if plan.finished is not None:
        return plan.finished
    options, out_dir = plan.options, plan.options.out_dir
    noun = "buildings" if options.buildings is not None else "scenes"
    if plan.done:
        progress.note(f"{out_dir}: resuming, {plan.done} of {plan.total} {noun} already written")
    seconds: list[float] = []
    start = time.perf_counter()
    progress.start(plan.total, plan.done)
    if options.buildings is not None:
        from frinet_cli.synth.building_dataset import generate_buildings

        reports = generate_buildings(out_dir, plan.config, options.workers, _timed(progress, seconds))
        elapsed = time.perf_counter() - start
        points = sum(r.points for r in reports if not r.skipped)
        per = f", {statistics.median(seconds):.1f} s per building (median, one worker)" if seconds else ""
        return [f"wrote {out_dir}: {plan.total} buildings ({points} points written) in {elapsed:.1f} s{per}"]
    from frinet_cli.synth.dataset import generate_dataset

    generate_dataset(out_dir, plan.config, workers=options.workers, on_scene=_timed(progress, seconds))
    elapsed = time.perf_counter() - start
    counts_text = ", ".join(f"{k} {v}" for k, v in plan.config.counts().items())
    per_scene = f", {statistics.median(seconds):.2f} s per scene (median, one worker)" if seconds else ""
    lines = [f"wrote {out_dir}: {plan.total} scenes ({counts_text}) in {elapsed:.1f} s{per_scene}"]
    if len(seconds) < plan.total:
        lines.append(f"{plan.total - len(seconds)} scenes were already there and kept")
    return lines


def _timed(progress: SynthProgress, seconds: list[float]) -> Callable[[SceneReport], None]:
    def on_scene(report: SceneReport) -> None:
        if not report.skipped:
            seconds.append(report.seconds)
        progress.scene(report)

    return on_scene


def _parse_range(text: str, option: str) -> tuple[int, int]:
    low, _, high = text.replace(" ", "").partition("-")
    try:
        values = (int(low), int(high or low))
    except ValueError:
        raise UsageError(f"{option} must be N or LOW-HIGH, e.g. 2-4, got {text!r}") from None
    if values[0] > values[1]:
        raise UsageError(f"{option} must be LOW-HIGH with LOW <= HIGH, got {text!r}")
    return values


def _parse_scene_range(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    first, _, last = text.replace(" ", "").partition(":")
    try:
        return int(first), int(last)
    except ValueError:
        raise UsageError(f"--scenes must be FIRST:LAST scene ids, e.g. 2107:3000, got {text!r}") from None


def _parse_split_counts(text: str | None) -> tuple[int, int, int] | None:
    if text is None:
        return None
    parts = text.replace(" ", "").split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        raise UsageError(f"--split-counts must be three integers TRAIN,VAL,TEST, got {text!r}") from None
    if len(values) != 3 or min(values) < 0:
        raise UsageError(f"--split-counts must be three non-negative integers TRAIN,VAL,TEST, got {text!r}")
    return values
