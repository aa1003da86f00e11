"""SVG plans (svgwrite): one user unit = one output unit (metres by default), y flipped so north is up.

The description names the unit (``units: mm; 1 user unit = 1 mm; ...``); there is one group per layer:
rooms, labels, and (:mod:`frinet_cli.writers.svg_annotations`) walls (solid, with their thickness),
openings, dimensions and the scale bar with the north arrow.
"""

from __future__ import annotations

import base64
import io
from pathlib import Path

import numpy as np
import svgwrite

from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.writers.annotations import drawing_bounds, format_length
from frinet_cli.writers.placement import layout_texts
from frinet_cli.writers.provenance import room_provenance
from frinet_cli.writers.svg_annotations import dimensions_group, openings_group, scale_bar_and_north, walls_group
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, UNITS_PER_METRE, check_out_units, from_metres

ANNOTATION_MARGIN_M = 1.9  # room for the extent dimensions and the scale bar below and left of the plan
PALETTE = ("#8dd3c7", "#ffffb3", "#bebada", "#fb8072", "#80b1d3", "#fdb462", "#b3de69", "#fccde5", "#d9d9d9", "#bc80bd")


def write_svg(
    plan: Floorplan,
    path: str | Path,
    background: np.ndarray | None = None,
    pixels_per_metre: float = 50.0,
    margin_m: float = 0.5,
    stroke_m: float = 0.05,
    units: str = DEFAULT_OUT_UNITS,
    dimensions: bool = False,
) -> Path:
    """Write ``plan`` as SVG in ``units`` (m, cm, mm, ft, in). ``background`` (H x W in [0, 1]) is drawn under
    the rooms when the plan has a transform that places it. The size in pixels does not depend on the unit.
    The plan's openings are drawn; ``dimensions`` adds wall lengths, the extent, a scale bar and north."""
    scale = UNITS_PER_METRE[check_out_units(units)]
    if dimensions and plan.rooms:
        margin_m = max(margin_m, ANNOTATION_MARGIN_M)
    margin = margin_m * scale
    min_x, min_y, max_x, max_y = (value * scale for value in drawing_bounds(plan))
    min_x, min_y, max_x, max_y = min_x - margin, min_y - margin, max_x + margin, max_y + margin
    width, height = max_x - min_x, max_y - min_y
    pixels_per_unit = pixels_per_metre / scale
    drawing = svgwrite.Drawing(
        size=(f"{width * pixels_per_unit:.1f}px", f"{height * pixels_per_unit:.1f}px"),
        viewBox=f"{min_x:.6f} {-max_y:.6f} {width:.6f} {height:.6f}",
        profile="tiny",
        debug=False,
    )
    drawing.set_desc(title="frinet floorplan", desc=f"units: {units}; 1 user unit = 1 {units}; SVG y = -world y")
    if background is not None and plan.transform is not None:
        drawing.add(_background_image(drawing, background, plan, scale))
    rooms = drawing.g(id="rooms")
    labels = drawing.g(id="labels", font_family="sans-serif", text_anchor="middle")
    font = max(0.15 * scale, min(0.4 * scale, 0.03 * max(width, height)))
    if any(room.scanned is False for room in plan.rooms):  # hatched: the check found no floor scanned there
        hatch = drawing.pattern(id="unscanned", size=(0.2 * scale, 0.2 * scale), patternUnits="userSpaceOnUse")
        hatch.add(drawing.line((0, 0.2 * scale), (0.2 * scale, 0), stroke="#555555", stroke_width=0.02 * scale))
        drawing.defs.add(hatch)
    small = max(0.2 * scale, 0.6 * font)  # the dimensions' text
    dimensioned = dimensions and bool(plan.rooms)
    dimension_text = _dimension_size(small / scale, units) if dimensioned else None
    layout = layout_texts(plan, _label_size(font / scale, small / scale), dimension_text)
    for index, room in enumerate(plan.rooms):
        points = [(float(x), float(-y)) for x, y in from_metres(room.coords, units)]
        outline = drawing.polygon(
            points,
            id=f"room-{room.id}",
            fill="url(#unscanned)" if room.scanned is False else PALETTE[index % len(PALETTE)],
            fill_opacity=0.6,
            stroke="#222222",
            stroke_width=stroke_m * scale,  # in user units: vector-effect is not honoured by every renderer
            stroke_linejoin="miter",
        )
        outline.set_desc(title=room.label, desc=room_provenance(room))
        rooms.add(outline)
        anchor_x, anchor_y = from_metres(layout.labels[index], units)  # clear of the doors' swings
        size = label_font(room, font / scale, small / scale) * scale
        text = drawing.text("", insert=(anchor_x, -anchor_y), font_size=size)
        text.add(drawing.tspan(room.label, x=[anchor_x], dy=[0]))
        text.add(drawing.tspan(f"{room.area_m2:.1f} m²", x=[anchor_x], dy=[size * 1.2]))
        labels.add(text)
    drawing.add(rooms)
    if plan.walls:
        drawing.add(walls_group(drawing, plan, units, stroke_m))
    if plan.openings:
        drawing.add(openings_group(drawing, plan, units, stroke_m))
    if dimensioned:
        drawing.add(dimensions_group(drawing, plan, units, small, stroke_m, layout))
        drawing.add(scale_bar_and_north(drawing, plan, units, small, stroke_m))
    drawing.add(labels)
    with atomic_path(path) as tmp:
        tmp.write_text(drawing.tostring(), encoding="utf-8")
    return Path(path)


CHAR_WIDTH = 0.6  # of the font size: a character's advance in a sans-serif font, as browsers render it


def label_font(room, font_m: float, least_m: float) -> float:
    """A room label's font size (metres): the plan's, smaller in a room too narrow for it (the label at
    most half the room's narrower side wide), never under ``least_m`` (the dimensions' size)."""
    min_x, min_y, max_x, max_y = room.polygon.bounds
    chars = max(len(room.label), len(f"{room.area_m2:.1f} m²"))
    return max(least_m, min(font_m, 0.5 * min(max_x - min_x, max_y - min_y) / (CHAR_WIDTH * chars)))


def _label_size(font_m: float, least_m: float):
    """A label's box (metres) and its centre from the anchor: the name on the anchor's baseline, the area
    1.2 lines under it (:mod:`frinet_cli.writers.placement`)."""

    def size(room):
        font = label_font(room, font_m, least_m)
        width = CHAR_WIDTH * font * max(len(room.label), len(f"{room.area_m2:.1f} m²"))
        top, bottom = 0.75 * font, -1.45 * font
        return (width, top - bottom), (0.0, (top + bottom) / 2)

    return size


def _dimension_size(font_m: float, units: str):
    def size(dimension):
        return CHAR_WIDTH * font_m * len(format_length(dimension.length, units)), font_m

    return size


def _background_image(drawing: svgwrite.Drawing, image: np.ndarray, plan: Floorplan, scale: float):
    """The model's input image placed exactly by the plan's pixel -> world transform (times ``scale``, the
    output units per metre)."""
    from PIL import Image

    grey = (np.clip(1.0 - np.asarray(image, dtype=np.float64), 0, 1) * 255).astype(np.uint8)  # dark = dense
    buffer = io.BytesIO()
    Image.fromarray(grey).save(buffer, format="PNG")
    href = "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")
    height, width = grey.shape
    # The image element spans pixel-corner space [0, W] x [0, H]; pixel centres sit at +0.5.
    t = plan.transform
    origin = t.pixel_to_world(np.array([-0.5, -0.5])) * scale
    ex = t.pixel_to_world(np.array([0.5, -0.5])) * scale - origin
    ey = t.pixel_to_world(np.array([-0.5, 0.5])) * scale - origin
    matrix = (ex[0], -ex[1], ey[0], -ey[1], origin[0], -origin[1])  # world -> SVG flips y
    element = drawing.image(href, insert=(0, 0), size=(width, height), opacity=0.5, id="background")
    element["transform"] = "matrix({:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g})".format(*matrix)
    element["preserveAspectRatio"] = "none"
    return element
