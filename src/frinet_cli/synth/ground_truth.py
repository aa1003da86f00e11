"""Ground truth of a synthetic scene (docs/architecture.md): rooms, doors and windows in the scan's frame.

Polygons are inner wall faces in metres, counter-clockwise, without the closing vertex, in the same
frame as the scan's points after their unit conversion (a millimetre scan divided by 1000).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from frinet_cli.atomic import write_text
from frinet_cli.errors import FormatError
from frinet_cli.jsonfile import read_json
from frinet_cli.synth.layout import Layout
from frinet_cli.synth.realism import SWITCHES
from frinet_cli.synth.scan import Scan
from frinet_cli.synth.styles import STYLE_SWITCHES

GENERATOR_1_TAGS = ("manhattan", "diagonal_walls", "rotated", "heavy_clutter", "single_room")
GENERATOR_2_TAGS = GENERATOR_1_TAGS + SWITCHES
TAGS = GENERATOR_2_TAGS + STYLE_SWITCHES  # each generator has its own and the earlier ones'; a missing tag reads false


def scene_tags(layout: Layout, scan: Scan) -> dict[str, bool]:
    """Subsets for accuracy reports: plan shape (layout) and capture conditions (scan); generator 2
    adds one tag per switch of :mod:`frinet_cli.synth.realism`, generator 3 those of
    :mod:`frinet_cli.synth.styles`."""
    off_axis = abs((np.degrees(scan.yaw) + 45.0) % 90.0 - 45.0)
    return dict(layout.tags) | {"rotated": bool(off_axis > 1.0), "heavy_clutter": scan.clutter == "heavy"} | scan.tags


def ground_truth(scene_id: int, seed: int, layout: Layout, scan: Scan, generator: int = 1) -> dict:
    def world(coords) -> list[list[float]]:
        return np.round(scan.to_scan_frame(np.asarray(coords, dtype=np.float64)), 6).tolist()

    gt = {
        "scene_id": int(scene_id),
        "generator_version": str(generator),
        "seed": int(seed),
        "units": "m",
        "rooms": [
            {
                "id": room.id,
                "label": room.label,
                "category_id": room.category_id,
                "polygon": world(np.asarray(room.polygon.exterior.coords)[:-1]),
            }
            for room in layout.rooms
        ],
        "doors": [world(d.segment) for d in layout.doors],
        "windows": [world(w.segment) for w in layout.windows],
        "tags": scene_tags(layout, scan),
        "scan": {
            "yaw": float(scan.yaw),
            "translation": [float(v) for v in scan.translation],
            "units": scan.units,
            "points": int(len(scan.points)),
            "clutter": scan.clutter,
            "ceiling_height": float(layout.ceiling),
            "stations": int(len(scan.scanners)),
        },
    }
    if scan.capture is not None:
        gt["scan"]["capture"] = scan.capture
    return gt


def write_ground_truth(path: str | Path, gt: dict) -> Path:
    return write_text(path, json.dumps(gt, indent=1))


def read_ground_truth(path: str | Path) -> dict:
    """A ground-truth file, checked enough that later steps can trust its shape."""
    path = Path(path)
    gt = read_json(path, "ground-truth file")
    if not isinstance(gt, dict) or not isinstance(gt.get("rooms"), list) or "scene_id" not in gt:
        raise FormatError("ground truth needs 'scene_id' and a 'rooms' list", path)
    for i, room in enumerate(gt["rooms"]):
        polygon = np.asarray(room.get("polygon", []), dtype=float) if isinstance(room, dict) else np.zeros(0)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
            raise FormatError(f"room {i} needs a polygon of 3+ [x, y] points", path)
    return gt
