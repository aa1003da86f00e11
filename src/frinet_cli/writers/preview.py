"""A PNG preview: the model's input image with the predicted rooms drawn on it (pixel space)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path

COLOURS = ((228, 26, 28), (55, 126, 184), (77, 175, 74), (152, 78, 163), (255, 127, 0), (166, 86, 40),
           (247, 129, 191), (0, 150, 150), (120, 120, 0), (90, 90, 90))


def write_preview(
    image: np.ndarray,
    pixel_polygons: list[np.ndarray],
    path: str | Path,
    labels: list[str] | None = None,
    upscale: int = 2,
) -> Path:
    """``image`` (H, W) in [0, 1]; polygons in its pixel coordinates (integers = pixel centres)."""
    from PIL import Image, ImageDraw

    grey = (np.clip(np.asarray(image, dtype=np.float64), 0, 1) * 255).astype(np.uint8)
    canvas = Image.fromarray(grey).convert("RGB").resize((grey.shape[1] * upscale, grey.shape[0] * upscale), Image.NEAREST)
    overlay = Image.new("RGBA", canvas.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)
    for index, ring in enumerate(pixel_polygons):
        colour = COLOURS[index % len(COLOURS)]
        points = [((x + 0.5) * upscale, (y + 0.5) * upscale) for x, y in np.asarray(ring)]
        draw.polygon(points, fill=colour + (70,), outline=colour + (255,), width=2)
        if labels:
            cx, cy = np.mean(points, axis=0)
            draw.text((cx, cy), labels[index], fill=(255, 255, 255, 255), anchor="mm")
    composed = Image.alpha_composite(canvas.convert("RGBA"), overlay).convert("RGB")
    with atomic_path(path) as tmp:
        composed.save(tmp, format="PNG")
    return Path(path)
