"""A PNG preview: the model's input image with the predicted rooms drawn on it (pixel space), the doors
and windows, and a scale bar when the metres per pixel are known. Given the plan itself (with its pixel
transform), the walls are drawn solid with their thickness and, with ``dimensions``, each room wall's
length and the overall extent, as the SVG shows them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.writers.annotations import (
    extent_dimensions,
    format_length,
    polygon_rings,
    room_dimensions,
    scale_bar_length,
    wall_solids,
)

COLOURS = ((228, 26, 28), (55, 126, 184), (77, 175, 74), (152, 78, 163), (255, 127, 0), (166, 86, 40),
           (247, 129, 191), (0, 150, 150), (120, 120, 0), (90, 90, 90))  # fmt: skip
OPENING_COLOURS = {"door": (178, 24, 43), "window": (33, 102, 172)}
WALL_COLOUR = (235, 235, 235, 240)  # light on the dark scan image, as the dimensions
DIMENSION_COLOUR = (255, 255, 160, 255)  # light on the dark scan image


def write_preview(
    image: np.ndarray,
    pixel_polygons: list[np.ndarray],
    path: str | Path,
    labels: list[str] | None = None,
    upscale: int = 2,
    openings: list[tuple[str, np.ndarray]] = (),
    metres_per_pixel: float | None = None,
    plan: Floorplan | None = None,
    dimensions: bool = False,
) -> Path:
    """``image`` (H, W) in [0, 1]; polygons in its pixel coordinates (integers = pixel centres); ``openings``
    as (kind, (2, 2) pixel segment); ``metres_per_pixel`` adds a scale bar; ``plan`` (with a transform) adds
    its walls, and ``dimensions`` their lengths."""
    from PIL import Image, ImageDraw

    grey = (np.clip(np.asarray(image, dtype=np.float64), 0, 1) * 255).astype(np.uint8)
    size = (grey.shape[1] * upscale, grey.shape[0] * upscale)
    canvas = Image.fromarray(grey).convert("RGB").resize(size, Image.NEAREST)
    overlay = Image.new("RGBA", canvas.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)

    def canvas_points(pixels) -> list[tuple[float, float]]:
        return [((x + 0.5) * upscale, (y + 0.5) * upscale) for x, y in np.asarray(pixels).reshape(-1, 2)]

    for index, ring in enumerate(pixel_polygons):
        colour = COLOURS[index % len(COLOURS)]
        draw.polygon(canvas_points(ring), fill=colour + (70,), outline=colour + (255,), width=2)
    transform = plan.transform if plan is not None else None
    if transform is not None:
        overlay = _draw_walls(overlay, plan, lambda xy: canvas_points(transform.world_to_pixel(np.asarray(xy))))
        draw = ImageDraw.Draw(overlay)
    for kind, segment in openings:
        draw.line(canvas_points(segment), fill=OPENING_COLOURS[kind] + (255,), width=max(3, 2 * upscale))
    if labels:
        for ring, label in zip(pixel_polygons, labels):
            cx, cy = np.mean(canvas_points(ring), axis=0)
            draw.text((cx, cy), label, fill=(255, 255, 255, 255), anchor="mm")
    if transform is not None and dimensions and plan.rooms:
        _draw_dimensions(overlay, plan, lambda xy: canvas_points(transform.world_to_pixel(np.asarray(xy))))
    if metres_per_pixel:
        _scale_bar(draw, canvas.size, metres_per_pixel / upscale)
    composed = Image.alpha_composite(canvas.convert("RGBA"), overlay).convert("RGB")
    with atomic_path(path) as tmp:
        composed.save(tmp, format="PNG")
    return Path(path)


def _draw_walls(overlay, plan: Floorplan, to_canvas):
    """The wall solids, holes kept (a mask per solid: the rooms inside a ring of walls stay see-through)."""
    from PIL import Image, ImageDraw

    for solid in wall_solids(plan):
        mask = Image.new("L", overlay.size, 0)
        pen = ImageDraw.Draw(mask)
        rings = polygon_rings(solid)
        pen.polygon(to_canvas(rings[0]), fill=255)
        for hole in rings[1:]:
            pen.polygon(to_canvas(hole), fill=0)
        overlay.paste(Image.new("RGBA", overlay.size, WALL_COLOUR), (0, 0), mask)
    return overlay


def _draw_dimensions(overlay, plan: Floorplan, to_canvas) -> None:
    """Each room wall's length along it inside the room, and the extent with its lines."""
    from PIL import ImageDraw

    draw = ImageDraw.Draw(overlay)
    for dimension in room_dimensions(plan):
        _text_along(overlay, to_canvas(dimension.line), format_length(dimension.length, "m"))
    for dimension in extent_dimensions(plan):
        line = to_canvas(dimension.line)
        draw.line(line, fill=DIMENSION_COLOUR, width=1)
        for end, point in zip(line, to_canvas(np.array([dimension.start, dimension.end]))):
            draw.line([end, point], fill=DIMENSION_COLOUR, width=1)
        label = dimension.line + (dimension.line - np.array([dimension.start, dimension.end])) * 0.45
        _text_along(overlay, to_canvas(label), format_length(dimension.length, "m"))


def _text_along(overlay, line, text: str) -> None:
    """``text`` centred on the canvas segment ``line``, turned along it and kept upright."""
    from PIL import Image, ImageDraw

    (x0, y0), (x1, y1) = line
    angle = float(np.degrees(np.arctan2(-(y1 - y0), x1 - x0)))  # counter-clockwise, canvas y down
    if angle > 90 or angle <= -90:
        angle -= 180 * np.sign(angle)
    font = _font(11)
    box = ImageDraw.Draw(overlay).textbbox((0, 0), text, font=font)
    label = Image.new("RGBA", (box[2] - box[0] + 4, box[3] - box[1] + 4), (0, 0, 0, 0))
    ImageDraw.Draw(label).text((2 - box[0], 2 - box[1]), text, fill=DIMENSION_COLOUR, font=font)
    label = label.rotate(angle, expand=True, resample=Image.BICUBIC)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    # kept on the canvas: the extent's labels lie outside the plan, near the image's edge
    left = int(np.clip(round(cx - label.width / 2), 0, max(overlay.width - label.width, 0)))
    top = int(np.clip(round(cy - label.height / 2), 0, max(overlay.height - label.height, 0)))
    overlay.alpha_composite(label, (left, top))


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow before 10.1: the bitmap font, one size
        return ImageFont.load_default()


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
