"""The choices of the stages after the network, shared by every command that predicts."""

from __future__ import annotations

from dataclasses import dataclass, field

from frinet_cli.choices import EvidenceSource, FitMode
from frinet_cli.errors import ConfigError
from frinet_cli.fitting import FIT_VIEWS, FitConfig
from frinet_cli.fitting.config import ImageEvidenceConfig
from frinet_cli.inference.windows import WindowConfig

__all__ = ["EvidenceSource", "FitMode", "PlanConfig"]


@dataclass(frozen=True)
class PlanConfig:
    """``views``: the network's passes (the image and its turned or mirrored copies) a fitted plan draws
    on; FRI-Net alone and the walls' rooms use the image alone. ``openings``: doors and windows from the
    scan's evidence, attached to the final rooms; ``walls``: the walls with their thickness and the rooms'
    heights; ``check``: how much of the scanned floor the rooms cover, and of the rooms the scan saw. The
    last three are what a deliverable needs and the room metrics do not: ``evaluate`` leaves them out."""

    fit: FitMode = FitMode.evidence
    fit_config: FitConfig = field(default_factory=FitConfig)
    views: int = FIT_VIEWS
    evidence: EvidenceSource = EvidenceSource.auto
    openings: bool = True
    walls: bool = True
    check: bool = True
    windows: WindowConfig = field(default_factory=WindowConfig)  # a floor larger than the network's view
    image_evidence: ImageEvidenceConfig = field(default_factory=ImageEvidenceConfig)  # walls an image shows

    def __post_init__(self) -> None:
        # Python callers may name the choices by their values; the Enum is what the stages compare.
        try:
            object.__setattr__(self, "fit", FitMode(self.fit))
            object.__setattr__(self, "evidence", EvidenceSource(self.evidence))
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        if not 1 <= self.views <= 8:
            raise ConfigError(f"views must be 1 to 8, got {self.views}")

    @classmethod
    def scoring(cls, **choices) -> PlanConfig:
        """The rooms alone, as the room metrics score them: no openings, walls or plan check."""
        return cls(**{"openings": False, "walls": False, "check": False, **choices})

    @property
    def network_views(self) -> int:
        """How many passes of the network the plan draws on."""
        return self.views if self.fit is FitMode.evidence else 1
