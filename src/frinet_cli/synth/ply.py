"""Binary little-endian PLY output: float32 x, y, z and uchar red, green, blue per vertex."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path


def write_ply(path: str | Path, points: np.ndarray, colors: np.ndarray | None = None) -> Path:
    """Write ``points`` (N, 3) and optional ``colors`` (N, 3, uint8) atomically."""
    points = np.asarray(points, dtype=np.float32)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    table = np.empty(len(points), dtype=fields)
    table["x"], table["y"], table["z"] = points[:, 0], points[:, 1], points[:, 2]
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by frinet synth",
        f"element vertex {len(points)}",
        "property float x",
        "property float y",
        "property float z",
    ]
    if colors is not None:
        colors = np.asarray(colors, dtype=np.uint8)
        table["red"], table["green"], table["blue"] = colors[:, 0], colors[:, 1], colors[:, 2]
        header += ["property uchar red", "property uchar green", "property uchar blue"]
    header.append("end_header")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(("\n".join(header) + "\n").encode("ascii"))
            f.write(table.tobytes())
    return Path(path)
