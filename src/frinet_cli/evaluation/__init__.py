"""Floorplan metrics: the exact MonteFloor/RoomFormer protocols (Structured3D, SceneCAD), frinet's synthetic
protocol, and reports that show what the official scripts leave out (failed and missing scenes).

Typical use from Python::

    from frinet_cli.evaluation import evaluate_predictions
    result = evaluate_predictions("structured3d", "montefloor_data", "predictions/")
    print(result.official.corner.f1, [s.scene_id for s in result.missing])
"""

from frinet_cli.evaluation.metrics import SceneMetrics, evaluate_scene
from frinet_cli.evaluation.protocol import SCENECAD, STRUCTURED3D, SYNTHETIC, Protocol, get_protocol
from frinet_cli.evaluation.room_errors import RoomErrors, room_errors
from frinet_cli.evaluation.runner import (
    EvaluationResult,
    SceneRecord,
    evaluate_checkpoint,
    evaluate_predictions,
    evaluate_predictor,
)
from frinet_cli.evaluation.summary import PRF, Summary, summarize

__all__ = [
    "PRF",
    "SCENECAD",
    "STRUCTURED3D",
    "SYNTHETIC",
    "EvaluationResult",
    "Protocol",
    "RoomErrors",
    "SceneMetrics",
    "SceneRecord",
    "Summary",
    "evaluate_checkpoint",
    "evaluate_predictions",
    "evaluate_predictor",
    "evaluate_scene",
    "get_protocol",
    "room_errors",
    "summarize",
]
