"""Typed configuration of the FRI-Net model and its three-phase training, and the two presets.

``paper`` reproduces the paper and the authors' released code (``Daisy-1227/FRI-Net``) number for number;
``cpu`` is a smaller design meant to learn a useful model on 2 CPU cores in about 75 minutes (see
:func:`cpu_preset` for the measurements behind each choice).

A checkpoint stores ``Preset.to_dict()`` as JSON, so a model can be rebuilt from a checkpoint alone.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

from frinet_cli.errors import ConfigError

BACKBONES = ("resnet18", "resnet34", "resnet50", "resnet101")
BACKBONE_NORMS = ("frozen_bn", "batch_norm")
LINE_SETS = ("axis", "all")
UNIONS = ("soft", "hard")
QUERY_MODES = ("grid", "random")


@dataclass(frozen=True)
class ModelConfig:
    """Architecture. Field names follow the paper: m = ``num_rooms``, k = ``queries_per_room``,
    l = ``lines_per_family``, u = ``convexes``."""

    image_size: int = 256            # the model takes image_size x image_size (inputs are resized to it)
    # Each f x f block of pixels becomes f^2 channels before the backbone (pixel unshuffle), so it sees
    # an image_size / f grid without the detail that averaging down to that size would blur away.
    space_to_depth: int = 1
    in_channels: int = 1             # 1 = fused max(density, height); 2 = [density, height]
    use_height: bool = True          # False = density alone (the paper's "w/o pre-processing" ablation)
    backbone: str = "resnet50"
    backbone_norm: str = "frozen_bn"  # frozen_bn for pretrained weights; batch_norm trains the statistics
    freeze_stem: bool = True         # official: conv1, bn1 and layer1 never train
    feature_layers: tuple[int, ...] = (2, 3, 4)  # ResNet stages used as levels (strides 8, 16, 32)
    extra_levels: int = 1            # 3x3 stride-2 convs on the last stage (official: one, stride 64)
    d_model: int = 256
    n_heads: int = 8
    ffn_dim: int = 1024
    dropout: float = 0.1
    enc_layers: int = 6
    dec_layers: int = 7              # the last of them also has the intra-room attention
    n_points: int = 4                # deformable sampling points per head and level
    num_rooms: int = 20
    queries_per_room: int = 40
    lines_per_family: int = 256
    convexes: int = 64
    line_mlp_hidden: int = 512
    gamma: float = 0.01              # T binarisation / inside threshold of the hard union
    # The level of every line drawn as a room's outline: 0 = the lines' zero set (the paper's). Training
    # asks S* = 0 inside and >= 1 outside, so a line crosses 0 to 1 over the last gap between query
    # samples; a level between 0 and 1 draws the outline inside that gap instead of at its inner end.
    boundary_level: float = 0.0

    @property
    def num_levels(self) -> int:
        return len(self.feature_layers) + self.extra_levels

    @property
    def backbone_size(self) -> int:
        """The side of the grid the backbone sees."""
        return self.image_size // self.space_to_depth

    @property
    def backbone_channels(self) -> int:
        return self.in_channels * self.space_to_depth**2

    @property
    def num_queries(self) -> int:
        return self.num_rooms * self.queries_per_room

    @property
    def room_code_dim(self) -> int:
        """A room code is the concatenation of its k query embeddings (official: 40 x 256 = 10,240)."""
        return self.queries_per_room * self.d_model

    def validate(self) -> None:
        if self.backbone not in BACKBONES:
            raise ConfigError(f"unknown backbone {self.backbone!r}; choose one of {', '.join(BACKBONES)}")
        if self.backbone_norm not in BACKBONE_NORMS:
            raise ConfigError(f"unknown backbone_norm {self.backbone_norm!r}; choose one of {BACKBONE_NORMS}")
        if self.in_channels not in (1, 2):
            raise ConfigError(f"in_channels must be 1 or 2, got {self.in_channels}")
        if self.in_channels == 2 and not self.use_height:
            raise ConfigError("in_channels 2 is [density, height]; a model without the height map has 1")
        if not self.feature_layers or any(s not in (1, 2, 3, 4) for s in self.feature_layers):
            raise ConfigError(f"feature_layers must be ResNet stages 1-4, got {self.feature_layers}")
        if list(self.feature_layers) != sorted(set(self.feature_layers)):
            raise ConfigError(f"feature_layers must be increasing, got {self.feature_layers}")
        if self.d_model % self.n_heads or self.d_model % 2:
            raise ConfigError(f"d_model {self.d_model} must be even and divisible by n_heads {self.n_heads}")
        if self.d_model % 32:
            raise ConfigError(f"d_model {self.d_model} must be a multiple of 32 (GroupNorm(32) projections)")
        if self.space_to_depth < 1 or self.image_size % self.space_to_depth:
            raise ConfigError(f"space_to_depth must be >= 1 and divide image_size {self.image_size}, "
                              f"got {self.space_to_depth}")
        stride = 2 ** (max(self.feature_layers) + 1 + self.extra_levels)
        size = self.backbone_size
        if size < stride or size % 2 ** (max(self.feature_layers) + 1):
            raise ConfigError(f"image_size {self.image_size} (the backbone's {size}) is too small or not divisible "
                              f"for stride {stride}")
        for name in ("enc_layers", "n_points", "num_rooms", "queries_per_room", "lines_per_family",
                     "convexes", "line_mlp_hidden", "ffn_dim"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not 0 <= self.boundary_level < 1:
            raise ConfigError(f"boundary_level must be in [0, 1), got {self.boundary_level}")
        if self.dec_layers < 1:
            raise ConfigError(f"dec_layers must be >= 1 (the last one holds the room attention), got {self.dec_layers}")


@dataclass(frozen=True)
class PhaseConfig:
    """One training phase as data: which lines build the rooms and which union assembles them.

    ``union`` picks the occupancy and the loss: ``soft`` = S+ with L+ (MSE + T bounds + sum|W - 1|),
    ``hard`` = S* with L* (hard reconstruction + T binarisation).
    """

    name: str
    lines: str                 # "axis" (x- and y-lines only) or "all" (plus diagonal lines)
    union: str                 # "soft" or "hard"
    epochs: int
    lr_drop_at: float = 0.7    # fraction of the phase (epochs, or time when a budget ends it first)
    lr_drop_factor: float = 0.1
    time_fraction: float = 1 / 3  # share of the run's wall-clock budget, when a budget is given
    # Steps over which the rate rises linearly to its full value. A fresh AdamW's first steps have
    # full size whatever the gradient's scale, which can knock a fine-tuned (--init) model back.
    warmup_steps: int = 0

    def validate(self) -> None:
        if self.lines not in LINE_SETS:
            raise ConfigError(f"phase {self.name}: lines must be one of {LINE_SETS}, got {self.lines!r}")
        if self.union not in UNIONS:
            raise ConfigError(f"phase {self.name}: union must be one of {UNIONS}, got {self.union!r}")
        if self.epochs < 0 or not 0 < self.lr_drop_at <= 1 or self.time_fraction < 0 or self.warmup_steps < 0:
            raise ConfigError(f"phase {self.name}: epochs >= 0, 0 < lr_drop_at <= 1, time_fraction >= 0, "
                              "warmup_steps >= 0")


@dataclass(frozen=True)
class LearningRates:
    """AdamW learning rate per module group (official: decoder 2e-4, encoder x0.1, backbone and
    deformable sampling offsets x0.01)."""

    decoder: float = 2e-4           # line MLPs, T, W
    encoder: float = 2e-5           # transformer, input projections, queries, level embedding
    backbone: float = 2e-6
    sampling_offsets: float = 2e-6


@dataclass(frozen=True)
class TrainConfig:
    batch_size: int = 16
    lr: LearningRates = field(default_factory=LearningRates)
    weight_decay: float = 1e-4
    phases: tuple[PhaseConfig, ...] = ()
    grid_size: int = 64              # training query grid per axis (64 x 64 = 4096 points)
    # "grid": the official fixed grid; "random": grid_size^2 uniform points drawn anew at every visit, so
    # that a room's boundary is supervised everywhere and not only at the grid's samples (validation
    # always uses the grid).
    query: str = "grid"
    augment: bool = True
    seed: int = 42
    num_workers: int = 2
    checkpoint_every: int = 500      # optimizer steps between atomic checkpoints
    val_max_images: int = 0          # 0 = the whole validation split
    log_every: int = 10              # optimizer steps between training records in metrics.jsonl
    metrics: tuple[str, ...] = ("occupancy_iou", "room_recall", "room_precision")
    best_metric: str = "occupancy_iou"
    amp: bool = True                 # bf16 autocast where the device has it natively (GPU, AMX CPU)
    grad_clip: float = 0.0           # 0 = off (official: defined but never applied)
    time_budget_min: float = 0.0     # 0 = no wall-clock limit; otherwise split by phase.time_fraction

    def validate(self) -> None:
        if min(self.batch_size, self.grid_size, self.checkpoint_every, self.log_every) < 1:
            raise ConfigError("batch_size, grid_size, checkpoint_every and log_every must be >= 1")
        if self.query not in QUERY_MODES:
            raise ConfigError(f"query must be one of {QUERY_MODES}, got {self.query!r}")
        if not self.phases:
            raise ConfigError("a training config needs at least one phase")
        for phase in self.phases:
            phase.validate()
        if self.best_metric not in self.metrics:
            raise ConfigError(f"best_metric {self.best_metric!r} is not among metrics {self.metrics}")


@dataclass(frozen=True)
class Preset:
    """Everything a run needs: the model, the training schedule, and the preset's name."""

    name: str
    model: ModelConfig
    train: TrainConfig

    def validate(self) -> Preset:
        self.model.validate()
        self.train.validate()
        return self

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Preset:
        return _build(cls, data, "config").validate()


def three_phases(epochs: int, time_fractions: tuple[float, float, float]) -> tuple[PhaseConfig, ...]:
    """The paper's schedule: axis lines with S+, then all lines with S+, then all lines with S*."""
    f0, f1, f2 = time_fractions
    return (
        PhaseConfig("axis-soft", lines="axis", union="soft", epochs=epochs, time_fraction=f0),
        PhaseConfig("all-soft", lines="all", union="soft", epochs=epochs, time_fraction=f1),
        PhaseConfig("all-hard", lines="all", union="hard", epochs=epochs, time_fraction=f2),
    )


def paper_preset() -> Preset:
    """The paper / official-code configuration.

    ResNet-50 (frozen BN, stem and layer1 frozen), d = 256, 8 heads, FFN 1024, 6 encoder + 7 decoder
    layers, 20 rooms x 40 queries, l = 256 lines per family, u = 64 convexes, a 64 x 64 training grid
    (4096 points) on 256^2 images, 600 epochs per phase with the LR x0.1 after 70 %, AdamW with the
    official per-module rates and weight decay 1e-4. Batch 16 is the paper's figure (the released
    scripts use 12).
    """
    return Preset(
        name="paper",
        model=ModelConfig(),
        train=TrainConfig(batch_size=16, phases=three_phases(600, (1 / 3, 1 / 3, 1 / 3))),
    ).validate()


def cpu_preset() -> Preset:
    """A model that learns on 2 CPU cores in about 75 minutes of training on ~3000 synthetic scenes.

    Measured on this project's 2-core machine (numbers in the model report and
    ``benchmarks/results/train_throughput.json``): a phase-0 step at batch 8 took 0.41 s (19.5 images/s)
    with 2 threads in the least loaded timing I got, so 75 minutes are up to ~11k steps (~29 epochs of
    3000 scenes). With other jobs on the cores, 2 threads degrade to 5-11 s a step while 1 thread
    (OMP_NUM_THREADS=1) holds 0.74-1.2 s. Why each number:

    * 128^2 input: the backbone is the largest cost and scales with pixels. 256^2 images on disk are
      area-resampled exactly (pixel centres kept; query space is resolution independent).
    * ResNet-18 cut after layer3 (strides 8, 16 + two stride-2 extra levels = 16^2, 8^2, 4^2, 2^2, 340
      tokens): layer4 holds 75 % of ResNet-18's weights but adds little at 128^2; cutting it and taking
      the extra levels from layer3 made a step 0.69 -> 0.52 s in a side-by-side timing.
    * Trainable BatchNorm and stem: no pretrained weights exist here; identity "frozen" statistics and a
      frozen random stem (the official setting for ImageNet weights) only slow learning from scratch.
    * d = 128, 4 heads, FFN 512, 2 encoder + 3 decoder layers (the last with room attention), no dropout
      (a short run does not over-fit 3000 scenes).
    * 14 rooms x 4 queries (room code 512): synthetic flats have at most 12 rooms.
    * l = 48 lines per family, u = 32 convexes: synthetic rooms have few walls; the decoder's h1 tensor
      (B x m x n x 3l) is the second largest cost (~0.2 s of a step).
    * 32 x 32 training grid (1024 points) on 128^2 = the official stride-4 grid.
    * AdamW 2e-4 for every group except the deformable offsets (2e-5): from-scratch weights need the full
      rate everywhere. Faster T/W rates were tried: at 10x the unmatched rooms' empty targets push every
      convex outside and the soft union dies (occupancy 0 everywhere, no gradient).
    * Phases 50/25/25 % of a 75-minute budget, LR x0.1 after 70 % of each; the 100 epochs per phase
      are an upper bound that the budget cuts short. Measured phase 0 alone on 1200 layouts under heavy
      load from other jobs (~530 steps in 12 min): validation occupancy IoU 0.01 / 0.22 / 0.28 / 0.31
      after 150 / 300 / 450 / 530 steps, still rising.
    """
    model = ModelConfig(
        image_size=128,
        backbone="resnet18",
        backbone_norm="batch_norm",
        freeze_stem=False,
        feature_layers=(2, 3),
        extra_levels=2,
        d_model=128,
        n_heads=4,
        ffn_dim=512,
        dropout=0.0,
        enc_layers=2,
        dec_layers=3,
        num_rooms=14,
        queries_per_room=4,
        lines_per_family=48,
        convexes=32,
        line_mlp_hidden=256,
    )
    train = TrainConfig(
        batch_size=8,
        lr=LearningRates(decoder=2e-4, encoder=2e-4, backbone=2e-4, sampling_offsets=2e-5),
        phases=three_phases(100, (0.5, 0.25, 0.25)),
        grid_size=32,
        num_workers=1,
        checkpoint_every=200,
        val_max_images=100,
        time_budget_min=75.0,
    )
    return Preset(name="cpu", model=model, train=train).validate()


PRESETS = {"paper": paper_preset, "cpu": cpu_preset}


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]()
    except KeyError:
        raise ConfigError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}") from None


def _build(cls, data, where: str):
    """Rebuild a (nested) frozen dataclass from plain JSON data, refusing unknown or missing keys."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected an object, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ConfigError(f"{where}: unknown keys {sorted(unknown)}")
    values = {}
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue  # the field's default applies
        values[f.name] = _convert(hints[f.name], data[f.name], f"{where}.{f.name}")
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _convert(hint, value, where: str):
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, where)
    if origin is tuple:
        (item, *_rest) = typing.get_args(hint)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list")
        return tuple(_convert(item, v, f"{where}[{i}]") for i, v in enumerate(value))
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if hint in (int, str, bool) and type(value) is not hint:
        raise ConfigError(f"{where}: expected {hint.__name__}, got {value!r}")
    return value
