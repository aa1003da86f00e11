"""From a model-ready image to a metric floorplan: the network pass and the room post-processing."""

from frinet_cli.inference.predictor import InferenceConfig, Prediction, Predictor, bundled_checkpoint

__all__ = ["InferenceConfig", "Prediction", "Predictor", "bundled_checkpoint"]
