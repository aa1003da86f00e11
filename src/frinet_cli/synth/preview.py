"""A picture to check a synthetic scene by eye: its density image with the ground truth drawn on top."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

# One colour per Structured3D room category (0-15).
_ROOM_COLOURS = [
    (255, 80, 80), (255, 170, 40), (90, 160, 255), (60, 220, 220), (150, 255, 120), (255, 255, 80),
    (255, 120, 220), (180, 130, 255), (255, 200, 150), (160, 160, 160), (110, 200, 110), (130, 220, 255),
    (220, 180, 255), (200, 150, 100), (170, 170, 90), (240, 240, 240),
]  # fmt: skip
_DOOR = (40, 255, 40)
_WINDOW = (0, 200, 255)


def preview_image(
    density: np.ndarray,
    height: np.ndarray | None,
    rooms: list[np.ndarray],
    categories: list[int],
    doors: list[np.ndarray] = (),
    windows: list[np.ndarray] = (),
    scale: int = 2,
) -> Image.Image:
    """Two panels, ``scale`` times the image size: the input alone, and with the ground truth drawn.

    Density is grey (square-root stretched) and wall height magenta; rooms are outlined in a colour per
    category, doors green, windows blue. Polygons are in pixels of ``density``.
    """
    grey = np.sqrt(np.clip(density, 0, 1))
    walls = np.clip(height, 0, 1) if height is not None else np.zeros_like(grey)
    rgb = np.stack([np.maximum(grey, walls * 0.8), grey * (1 - 0.4 * walls), np.maximum(grey, walls * 0.8)], axis=-1)
    plain = Image.fromarray(np.round(rgb * 200).astype(np.uint8))
    plain = plain.resize((plain.width * scale, plain.height * scale), Image.NEAREST)
    image = plain.copy()
    draw = ImageDraw.Draw(image)

    def px(points: np.ndarray) -> list[tuple[float, float]]:
        # Pixel centres stay centres in the enlarged picture: p -> (p + 0.5) * scale - 0.5.
        return [tuple(p) for p in (np.asarray(points, dtype=float) + 0.5) * scale - 0.5]

    for polygon, category in zip(rooms, categories):
        ring = px(polygon)
        draw.line(ring + ring[:1], fill=_ROOM_COLOURS[category % len(_ROOM_COLOURS)], width=1)
    for segments, colour in ((doors, _DOOR), (windows, _WINDOW)):
        for segment in segments:
            draw.line(px(segment), fill=colour, width=3)
    both = Image.new("RGB", (plain.width * 2 + 4, plain.height), (255, 255, 255))
    both.paste(plain, (0, 0))
    both.paste(image, (plain.width + 4, 0))
    return both
