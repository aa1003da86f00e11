"""A PNG preview: the model's input image with the predicted rooms drawn on it (pixel space), the doors
and windows, and a scale bar when the metres per pixel are known."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path
from frinet_cli.writers.annotations import format_length, scale_bar_length

COLOURS = ((228, 26, 28), (55, 126, 184), (77, 175, 74), (152, 78, 163), (255, 127, 0), (166, 86, 40),
           (247, 129, 191), (0, 150, 150), (120, 120, 0), (90, 90, 90))
OPENING_COLOURS = {"door": (178, 24, 43), "window": (33, 102, 172)}


def write_preview(
    image: np.ndarray,
    pixel_polygons: list[np.ndarray],
    path: str | Path,
    labels: list[str] | None = None,
    upscale: int = 2,
    openings: list[tuple[str, np.ndarray]] = (),
    metres_per_pixel: float | None = None,
) -> Path:
    """``image`` (H, W) in [0, 1]; polygons in its pixel coordinates (integers = pixel centres); ``openings``
    as (kind, (2, 2) pixel segment); ``metres_per_pixel`` adds a scale bar."""
    from PIL import Image, ImageDraw

    grey = (np.clip(np.asarray(image, dtype=np.float64), 0, 1) * 255).astype(np.uint8)
    size = (grey.shape[1] * upscale, grey.shape[0] * upscale)
    canvas = Image.fromarray(grey).convert("RGB").resize(size, Image.NEAREST)
    overlay = Image.new("RGBA", canvas.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)
    for index, ring in enumerate(pixel_polygons):
        colour = COLOURS[index % len(COLOURS)]
        points = [((x + 0.5) * upscale, (y + 0.5) * upscale) for x, y in np.asarray(ring)]
        draw.polygon(points, fill=colour + (70,), outline=colour + (255,), width=2)
        if labels:
            cx, cy = np.mean(points, axis=0)
            draw.text((cx, cy), labels[index], fill=(255, 255, 255, 255), anchor="mm")
    for kind, segment in openings:
        ends = [((x + 0.5) * upscale, (y + 0.5) * upscale) for x, y in np.asarray(segment)]
        draw.line(ends, fill=OPENING_COLOURS[kind] + (255,), width=max(3, 2 * upscale))
    if metres_per_pixel:
        _scale_bar(draw, canvas.size, metres_per_pixel / upscale)
    composed = Image.alpha_composite(canvas.convert("RGBA"), overlay).convert("RGB")
    with atomic_path(path) as tmp:
        composed.save(tmp, format="PNG")
    return Path(path)


def _scale_bar(draw, size: tuple[int, int], metres_per_canvas_pixel: float) -> None:
    """A black-and-white bar of a round length in the lower-left corner, with its length."""
    length_m = scale_bar_length(size[0] * metres_per_canvas_pixel)
    pixels = length_m / metres_per_canvas_pixel
    x0, y1 = 12, size[1] - 12
    y0 = y1 - 8
    draw.rectangle((x0 - 4, y0 - 16, x0 + pixels + 4, y1 + 4), fill=(255, 255, 255, 200))
    draw.rectangle((x0, y0, x0 + pixels / 2, y1), fill=(0, 0, 0, 255), outline=(0, 0, 0, 255))
    draw.rectangle((x0 + pixels / 2, y0, x0 + pixels, y1), fill=(255, 255, 255, 255), outline=(0, 0, 0, 255))
    draw.text((x0 + pixels / 2, y0 - 2), format_length(length_m, "m"), fill=(0, 0, 0, 255), anchor="mb")
