"""Doors, windows, dimension texts, a scale bar and a north arrow in an SVG plan.

Coordinates are the SVG writer's: output units, y flipped (SVG y = -world y). Arcs are polylines
(SVG Tiny has no arc command). North is the scan frame's +y, drawn up.
"""

from __future__ import annotations

import numpy as np

from frinet_cli.core import Floorplan
from frinet_cli.writers.annotations import (
    door_symbol,
    drawing_bounds,
    drawn_openings,
    extent_dimensions,
    format_length,
    polygon_rings,
    scale_bar_length,
    wall_solids,
    window_lines,
)
from frinet_cli.writers.placement import TextLayout
from frinet_cli.writers.units import UNITS_PER_METRE

DOOR_COLOUR, WINDOW_COLOUR, DIMENSION_COLOUR = "#b2182b", "#2166ac", "#444444"
WALL_COLOUR = "#3a3a3a"  # the cut walls' poché: dark enough to read as solid, light enough for a printer


def _svg(points: np.ndarray, scale: float) -> list[tuple[float, float]]:
    return [(float(x * scale), float(-y * scale)) for x, y in np.asarray(points).reshape(-1, 2)]


def openings_group(drawing, plan: Floorplan, units: str, stroke_m: float):
    scale = UNITS_PER_METRE[units]
    group = drawing.g(id="openings", fill="none", stroke_linecap="round")
    for index, opening in enumerate(drawn_openings(plan)):
        if opening.kind == "door":
            symbol = door_symbol(opening)
            door = drawing.g(id=f"door-{index}", stroke=DOOR_COLOUR, stroke_width=stroke_m * scale)
            door.add(drawing.line(*_svg(symbol.leaf, scale)))
            door.add(drawing.polyline(_svg(symbol.arc_points(), scale), stroke_width=0.5 * stroke_m * scale))
            group.add(door)
        else:
            window = drawing.g(id=f"window-{index}", stroke=WINDOW_COLOUR, stroke_width=0.6 * stroke_m * scale)
            for segment in window_lines(opening):
                window.add(drawing.line(*_svg(segment, scale)))
            group.add(window)
    return group


def walls_group(drawing, plan: Floorplan, units: str, stroke_m: float):
    """The wall solids, cut through: one even-odd path each (a hole where a wall rings a room)."""
    scale = UNITS_PER_METRE[units]
    group = drawing.g(id="walls", fill=WALL_COLOUR, stroke="#000000", stroke_width=0.5 * stroke_m * scale)
    for index, solid in enumerate(wall_solids(plan)):
        commands = []
        for ring in polygon_rings(solid):
            points = _svg(ring, scale)
            commands += [f"M {points[0][0]:.6f} {points[0][1]:.6f}"]
            commands += [f"L {x:.6f} {y:.6f}" for x, y in points[1:]] + ["Z"]
        group.add(drawing.path(" ".join(commands), id=f"wall-{index}", fill_rule="evenodd"))
    return group


def dimensions_group(drawing, plan: Floorplan, units: str, font: float, stroke_m: float, layout: TextLayout):
    """Each wall's length as text along the wall inside its room (where ``layout`` puts it, clear of the
    doors' swings), and the overall extent with its lines."""
    scale = UNITS_PER_METRE[units]
    group = drawing.g(id="dimensions", font_family="sans-serif", text_anchor="middle", fill=DIMENSION_COLOUR)
    for dimension, at, across in layout.dimensions:
        line = dimension.line
        d = (line[1] - line[0]) / max(dimension.length, 1e-12)
        line = line + across * np.array([-d[1], d[0]])
        middle = line[0] + at * (line[1] - line[0])
        line = line - (line[0] + line[1]) / 2 + middle  # the text's line, its middle where the text goes
        group.add(_along(drawing, line, format_length(dimension.length, units), font, scale))
    for dimension in extent_dimensions(plan):
        line = _svg(dimension.line, scale)
        group.add(drawing.line(*line, stroke=DIMENSION_COLOUR, stroke_width=0.4 * stroke_m * scale))
        for end, point in zip(line, (dimension.start, dimension.end)):  # extension lines and ticks
            group.add(
                drawing.line(end, _svg(point, scale)[0], stroke=DIMENSION_COLOUR, stroke_width=0.2 * stroke_m * scale)
            )
        label_line = dimension.line + (dimension.line - np.array([dimension.start, dimension.end])) * 0.45
        group.add(_along(drawing, label_line, format_length(dimension.length, units), font, scale))
    return group


def _along(drawing, line_m: np.ndarray, text: str, font: float, scale: float):
    """``text`` centred on ``line_m`` (metres), turned along it and kept upright."""
    (x0, y0), (x1, y1) = _svg(line_m, scale)
    angle = float(np.degrees(np.arctan2(y1 - y0, x1 - x0)))
    if angle > 90 or angle <= -90:
        angle -= 180 * np.sign(angle)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    label = drawing.text(text, insert=(cx, cy), font_size=font, dominant_baseline="middle")
    label["transform"] = f"rotate({angle:.3f} {cx:.6f} {cy:.6f})"
    return label


def scale_bar_and_north(drawing, plan: Floorplan, units: str, font: float, stroke_m: float):
    """A scale bar under the plan's lower-left corner and a north arrow at its upper right."""
    scale = UNITS_PER_METRE[units]
    min_x, min_y, max_x, max_y = drawing_bounds(plan)
    group = drawing.g(id="scale", font_family="sans-serif", font_size=font, fill="#000000")
    length = scale_bar_length(max_x - min_x)
    thick = 0.12
    x0, y0 = min_x, min_y - 1.35  # below the overall width dimension
    half = length / 2
    for k, colour in enumerate(("#000000", "#ffffff")):
        group.add(
            drawing.rect(
                (float((x0 + k * half) * scale), float(-(y0 + thick) * scale)),
                (float(half * scale), float(thick * scale)),
                fill=colour, stroke="#000000", stroke_width=0.3 * stroke_m * scale,
            )
        )  # fmt: skip
    for x, text in ((x0, "0"), (x0 + length, format_length(length, units))):
        insert = (float(x * scale), float(-(y0 - 0.1) * scale + font))
        group.add(drawing.text(text, insert=insert, text_anchor="middle"))
    tip = np.array([max_x + 0.6, max_y])
    size = 0.6
    arrow = np.array([tip, tip + [-size / 3, -size], tip + [0, -0.7 * size], tip + [size / 3, -size]])
    group.add(drawing.polygon(_svg(arrow, scale), fill="#000000"))
    label = _svg(tip + [0, -size - 0.1], scale)[0]
    group.add(drawing.text("N", insert=label, text_anchor="middle", dominant_baseline="hanging"))
    return group
