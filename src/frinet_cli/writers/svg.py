"""SVG plans (svgwrite): viewBox in metres (1 user unit = 1 m, y flipped so north is up), one group per layer."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import numpy as np
import svgwrite

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan

PALETTE = ("#8dd3c7", "#ffffb3", "#bebada", "#fb8072", "#80b1d3", "#fdb462", "#b3de69", "#fccde5", "#d9d9d9", "#bc80bd")


def write_svg(
    plan: Floorplan,
    path: str | Path,
    background: np.ndarray | None = None,
    pixels_per_metre: float = 50.0,
    margin_m: float = 0.5,
    stroke_m: float = 0.05,
) -> Path:
    """Write ``plan`` as SVG. ``background`` (H x W in [0, 1]) is drawn under the rooms when the plan has a
    transform that places it."""
    min_x, min_y, max_x, max_y = plan.bounds()
    min_x, min_y, max_x, max_y = min_x - margin_m, min_y - margin_m, max_x + margin_m, max_y + margin_m
    width, height = max_x - min_x, max_y - min_y
    drawing = svgwrite.Drawing(
        size=(f"{width * pixels_per_metre:.1f}px", f"{height * pixels_per_metre:.1f}px"),
        viewBox=f"{min_x:.6f} {-max_y:.6f} {width:.6f} {height:.6f}",
        profile="tiny",
        debug=False,
    )
    drawing.set_desc(title="frinet floorplan", desc="units: metres; 1 user unit = 1 m; SVG y = -world y")
    if background is not None and plan.transform is not None:
        drawing.add(_background_image(drawing, background, plan))
    rooms = drawing.g(id="rooms")
    labels = drawing.g(id="labels", font_family="sans-serif", text_anchor="middle")
    font = max(0.15, min(0.4, 0.03 * max(width, height)))
    for index, room in enumerate(plan.rooms):
        points = [(float(x), float(-y)) for x, y in room.coords]
        rooms.add(
            drawing.polygon(
                points,
                id=f"room-{room.id}",
                fill=PALETTE[index % len(PALETTE)],
                fill_opacity=0.6,
                stroke="#222222",
                stroke_width=stroke_m,  # in metres: vector-effect is not honoured by every renderer
                stroke_linejoin="miter",
            )
        )
        anchor = room.polygon.representative_point()
        text = drawing.text("", insert=(anchor.x, -anchor.y), font_size=font)
        text.add(drawing.tspan(room.label, x=[anchor.x], dy=[0]))
        text.add(drawing.tspan(f"{room.area_m2:.1f} m²", x=[anchor.x], dy=[font * 1.2]))
        labels.add(text)
    drawing.add(rooms)
    drawing.add(labels)
    with atomic_path(path) as tmp:
        tmp.write_text(drawing.tostring(), encoding="utf-8")
    return Path(path)


def _background_image(drawing: svgwrite.Drawing, image: np.ndarray, plan: Floorplan):
    """The model's input image placed exactly by the plan's pixel -> world transform."""
    from PIL import Image

    grey = (np.clip(1.0 - np.asarray(image, dtype=np.float64), 0, 1) * 255).astype(np.uint8)  # dark = dense
    buffer = io.BytesIO()
    Image.fromarray(grey).save(buffer, format="PNG")
    href = "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")
    height, width = grey.shape
    # The image element spans pixel-corner space [0, W] x [0, H]; pixel centres sit at +0.5.
    t = plan.transform
    origin = t.pixel_to_world(np.array([-0.5, -0.5]))
    ex = t.pixel_to_world(np.array([0.5, -0.5])) - origin
    ey = t.pixel_to_world(np.array([-0.5, 0.5])) - origin
    matrix = (ex[0], -ex[1], ey[0], -ey[1], origin[0], -origin[1])  # world -> SVG flips y
    element = drawing.image(href, insert=(0, 0), size=(width, height), opacity=0.5, id="background")
    element["transform"] = "matrix({:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g})".format(*matrix)
    element["preserveAspectRatio"] = "none"
    return element
