"""The FRI-Net model: backbone, deformable transformer, room-wise decoder, matcher and losses."""

from frinet_cli.model.config import ModelConfig, PhaseConfig, Preset, TrainConfig, get_preset
from frinet_cli.model.frinet import FRINet

__all__ = ["FRINet", "ModelConfig", "PhaseConfig", "Preset", "TrainConfig", "get_preset"]
