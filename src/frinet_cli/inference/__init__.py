"""From a model-ready image to a metric floorplan: the network pass, the room post-processing, and the one
pipeline (input -> evidence -> network -> fitting -> plan) that every command that predicts runs."""

from frinet_cli.inference.plan_config import EvidenceSource, FitMode, PlanConfig
from frinet_cli.inference.predictor import InferenceConfig, Prediction, Predictor, RoomPredictor, bundled_checkpoint

__all__ = [
    "EvidenceSource",
    "FitMode",
    "InferenceConfig",
    "PlanConfig",
    "Prediction",
    "Predictor",
    "RoomPredictor",
    "bundled_checkpoint",
]
