"""Generator 3: generator 2 plus two scene kinds, a phone-LiDAR capture and an open-plan flat.

Each is a switch drawn per scene with its probability (from a random stream of its own, after generator
2's switches, which are drawn as before), recorded as a tag of the ground truth and, with what it did,
under ``scan.capture``; a probability of 1 (``frinet synth --capture phone`` / ``--layout open-plan``)
makes a subset of that kind alone. A generator-3 scene with neither switch is the generator-2 scene.

* ``phone_lidar``: :mod:`frinet_cli.synth.phone` (a walked phone, 3-5 m range, drift along the walk,
  a mesh export's sampling); it replaces generator 2's ``aimed_high`` and ``single_viewpoint``;
* ``open_plan``: :mod:`frinet_cli.synth.open_plan` (an L/T/U or stepped living room with the kitchen and
  dining open to it, stubs of wall, counters, islands); a flat of 3+ rooms, so it replaces generator 2's
  single-room switches.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from frinet_cli.synth.layout import LayoutConfig
from frinet_cli.synth.open_plan import OpenPlan
from frinet_cli.synth.phone import PhoneLidar
from frinet_cli.synth.realism import Capture
from frinet_cli.synth.scan_config import ScanConfig


@dataclass(frozen=True)
class StyleConfig:
    """The switches generator 3 adds to generator 2's."""

    phone_lidar: PhoneLidar = field(default_factory=PhoneLidar)
    open_plan: OpenPlan = field(default_factory=OpenPlan)

    def forced(self, capture: str | None = None, layout: str | None = None) -> StyleConfig:
        """Every scene a phone capture (``capture="phone"``) or open plan (``layout="open-plan"``)."""
        config = self
        if capture == "phone":
            config = replace(config, phone_lidar=replace(config.phone_lidar, probability=1.0))
        if layout == "open-plan":
            config = replace(config, open_plan=replace(config.open_plan, probability=1.0))
        return config


STYLE_SWITCHES = tuple(f.name for f in fields(StyleConfig))  # also their ground-truth tags
CAPTURES = ("phone",)  # the values of --capture
LAYOUTS = ("open-plan",)  # the values of --layout


@dataclass(frozen=True)
class Styles:
    """The generator-3 switches one scene drew."""

    config: StyleConfig
    phone: bool
    open_plan: bool

    def capture(self, capture: Capture) -> Capture:
        """Generator 2's switches that cannot go with these left out: a phone is neither held high in
        generator 2's way nor a laser on a tripod; an open-plan flat is not a single room."""
        dropped = set()
        if self.phone:
            dropped |= {"aimed_high", "single_viewpoint"}
        if self.open_plan:
            dropped |= {"large_room", "narrow_room", "single_viewpoint"}
        if not dropped & capture.drawn:
            return capture
        drawn = capture.drawn - dropped
        return replace(capture, drawn=drawn, clutter=capture.clutter if "single_viewpoint" in drawn else None)

    def layout_config(self, base: LayoutConfig) -> LayoutConfig:
        if not self.open_plan:
            return base
        return replace(base, min_rooms=max(base.min_rooms, self.config.open_plan.min_rooms),
                       max_rooms=max(base.max_rooms, self.config.open_plan.min_rooms))  # fmt: skip

    def scan_config(self, base: ScanConfig) -> ScanConfig:
        if not self.phone:
            return base
        phone = self.config.phone_lidar
        return replace(base, noise=phone.noise, floor_density=phone.floor_density,
                       ceiling_density=phone.ceiling_density, ceiling_missing_probability=0.0,
                       saturation_distance=phone.saturation_distance, clutter=phone.clutter,
                       scanner_height=phone.height)  # fmt: skip


def draw_styles(rng: np.random.Generator, config: StyleConfig = StyleConfig()) -> Styles:
    """Which generator-3 switches a scene has: one draw each, whatever the probabilities."""
    phone = rng.random() < config.phone_lidar.probability
    open_plan = rng.random() < config.open_plan.probability
    return Styles(config, bool(phone), bool(open_plan))
