"""PDF drawings at a true scale (reportlab): the plan on A4 or A3 at 1:50, 1:100 or 1:200, with a title
block, a scale bar and a north arrow.

A metre of the plan is exactly ``1000 / scale`` millimetres on the page (1 cm at 1:100), so a printout at
100 % can be measured with a scale rule. By default the writer takes the smallest paper, then the most
detailed scale, then the orientation that holds the drawing (A4 before A3; 1:50 before 1:100 before
1:200); ``paper``, ``scale`` and ``orientation`` fix any of them, and a plan that does not fit what was
asked is an error, never a drawing at another scale than the one printed on it.

What is drawn: the walls cut through (solid), the rooms (a light tint and their area boundary), doors
(leaf and swing) and windows (glazing in the wall gap), each room's name, area and height, wall lengths
and the overall extent, the scale bar and north (the scan frame's +y, drawn up). Lengths are written in
``units``; areas in m² always.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frinet_cli import __version__
from frinet_cli.atomic import atomic_path
from frinet_cli.core import Floorplan
from frinet_cli.errors import OutputError, UsageError
from frinet_cli.writers.annotations import (
    door_symbol,
    drawing_bounds,
    drawn_openings,
    extent_dimensions,
    format_length,
    polygon_rings,
    wall_solids,
    window_lines,
)
from frinet_cli.writers.placement import TextLayout, layout_texts
from frinet_cli.writers.provenance import input_name
from frinet_cli.writers.units import DEFAULT_OUT_UNITS, check_out_units

SCALES = (50, 100, 200)
PAPERS = {"A4": (210.0, 297.0), "A3": (297.0, 420.0)}  # portrait width, height in mm (ISO 216)
ORIENTATIONS = ("landscape", "portrait")
MM = 72.0 / 25.4  # PDF points per millimetre
BORDER_MM = 10.0  # the frame's distance from the paper's edge (ISO 5457 for A4/A3 without binding margin)
TITLE_BLOCK_MM = (110.0, 34.0)  # width, height, in the frame's lower right corner (ISO 7200 style)
ANNOTATION_M = 1.1  # room for the extent dimensions left of and below the plan, in plan metres
WALL_GREY, ROOM_TINT = 0.18, 0.94
LABEL_FONTS = (("Helvetica-Bold", 9.0), ("Helvetica", 7.5))  # a room's name; its area and height
DIMENSION_FONT = ("Helvetica", 6.0)
TEXT_GAP_MM = 1.2  # on paper, between a text and a door's swing or another text


@dataclass(frozen=True)
class Sheet:
    """Where the plan goes: the paper, its orientation and the drawing scale (1:``scale``)."""

    paper: str
    orientation: str
    scale: int

    @property
    def size_mm(self) -> tuple[float, float]:
        width, height = PAPERS[self.paper]
        return (height, width) if self.orientation == "landscape" else (width, height)

    @property
    def drawing_area_mm(self) -> tuple[float, float]:
        """The frame's inside above the title block."""
        width, height = self.size_mm
        return width - 2 * BORDER_MM, height - 2 * BORDER_MM - TITLE_BLOCK_MM[1]

    def mm_per_m(self) -> float:
        return 1000.0 / self.scale

    def fits(self, extent_m: tuple[float, float]) -> bool:
        width, height = self.drawing_area_mm
        return extent_m[0] * self.mm_per_m() <= width - 10 and extent_m[1] * self.mm_per_m() <= height - 10


def choose_sheet(
    plan: Floorplan, paper: str | None = None, scale: int | None = None, orientation: str | None = None
) -> Sheet:
    """The sheet the plan is drawn on: the first that holds it among those ``paper``, ``scale`` and
    ``orientation`` allow (each None: any)."""
    if paper is not None and paper.upper() not in PAPERS:
        raise UsageError(f"--paper must be one of {', '.join(PAPERS)}, got {paper!r}")
    if scale is not None and scale not in SCALES:
        raise UsageError(f"--scale must be one of {', '.join(map(str, SCALES))} (1:N), got {scale}")
    if orientation is not None and orientation not in ORIENTATIONS:
        raise UsageError(f"--orientation must be one of {', '.join(ORIENTATIONS)}, got {orientation!r}")
    extent = _extent_m(plan)
    papers = [paper.upper()] if paper else list(PAPERS)
    scales = [scale] if scale else list(SCALES)
    orientations = [orientation] if orientation else list(ORIENTATIONS)
    for name in papers:
        for ratio in scales:
            for turn in orientations:
                sheet = Sheet(name, turn, ratio)
                if sheet.fits(extent):
                    return sheet
    asked = f"{'/'.join(papers)} at {', '.join(f'1:{s}' for s in scales)}"
    raise UsageError(f"the plan ({extent[0]:.1f} x {extent[1]:.1f} m with its annotations) does not fit {asked}")


def write_pdf(
    plan: Floorplan,
    path: str | Path,
    units: str = DEFAULT_OUT_UNITS,
    scale: int | None = None,
    paper: str | None = None,
    orientation: str | None = None,
    dimensions: bool = True,
    date: dt.date | None = None,
) -> Path:
    """Write ``plan`` as a one-page PDF drawing at 1:``scale`` on ``paper`` (A4, A3) in ``orientation``
    (landscape, portrait); any left None is chosen to fit (:func:`choose_sheet`). ``date`` (today by
    default) goes in the title block."""
    from reportlab.pdfgen.canvas import Canvas

    check_out_units(units)
    sheet = choose_sheet(plan, paper, scale, orientation)
    width_mm, height_mm = sheet.size_mm
    with atomic_path(path) as tmp:
        canvas = Canvas(str(tmp), pagesize=(width_mm * MM, height_mm * MM), invariant=1, pageCompression=1)
        canvas.setTitle(f"Floor plan {Path(path).stem}")
        canvas.setCreator(f"frinet {__version__}")
        canvas.setSubject(f"scale 1:{sheet.scale} on {sheet.paper}")
        _Drawing(canvas, plan, sheet, units).draw(dimensions, date or dt.date.today())
        canvas.showPage()
        try:
            canvas.save()
        except OSError as exc:
            raise OutputError(f"cannot write the PDF ({exc.__class__.__name__})", path) from None
    return Path(path)


def _extent_m(plan: Floorplan) -> tuple[float, float]:
    min_x, min_y, max_x, max_y = drawing_bounds(plan)
    return max_x - min_x + 2 * ANNOTATION_M, max_y - min_y + 2 * ANNOTATION_M


class _Drawing:
    """The plan on one sheet: world metres to page points by the sheet's scale, centred in the drawing area."""

    def __init__(self, canvas, plan: Floorplan, sheet: Sheet, units: str):
        self.c, self.plan, self.sheet, self.units = canvas, plan, sheet, units
        min_x, min_y, max_x, max_y = drawing_bounds(plan)
        area_w, area_h = sheet.drawing_area_mm
        self.k = sheet.mm_per_m() * MM  # points per plan metre
        centre = np.array([(min_x + max_x) / 2, (min_y + max_y) / 2])
        page_centre = np.array([BORDER_MM + area_w / 2, BORDER_MM + TITLE_BLOCK_MM[1] + area_h / 2]) * MM
        self.origin = page_centre - centre * self.k

    def xy(self, points) -> np.ndarray:
        return np.asarray(points, dtype=np.float64) * self.k + self.origin

    def draw(self, dimensions: bool, date: dt.date) -> None:
        layout = self._layout(dimensions and bool(self.plan.rooms))
        self._frame()
        self._rooms()
        self._walls()
        self._openings()
        self._labels(layout)
        if dimensions and self.plan.rooms:
            self._dimensions(layout)
        self._scale_bar()
        self._north()
        self._title_block(date)

    def _path(self, rings, close: bool = True):
        path = self.c.beginPath()
        for ring in rings:
            points = self.xy(ring)
            path.moveTo(*points[0])
            for point in points[1:]:
                path.lineTo(*point)
            if close:
                path.close()
        return path

    def _frame(self) -> None:
        width, height = self.sheet.size_mm
        self.c.setLineWidth(0.5 * MM)
        self.c.rect(BORDER_MM * MM, BORDER_MM * MM, (width - 2 * BORDER_MM) * MM, (height - 2 * BORDER_MM) * MM)

    def _rooms(self) -> None:
        c = self.c
        c.setLineWidth(0.13 * MM)
        c.setStrokeGray(0.55)
        c.setFillGray(ROOM_TINT)
        for room in self.plan.rooms:
            c.drawPath(self._path([room.coords]), stroke=1, fill=1)
        c.setStrokeGray(0)

    def _walls(self) -> None:
        c = self.c
        c.setLineWidth(0.35 * MM)
        c.setFillGray(WALL_GREY)
        for solid in wall_solids(self.plan):
            c.drawPath(self._path(polygon_rings(solid)), stroke=1, fill=1, fillMode=0)  # 0: even-odd
        c.setFillGray(0)

    def _openings(self) -> None:
        c = self.c
        for opening in drawn_openings(self.plan):
            if opening.kind == "door":
                symbol = door_symbol(opening)
                c.setLineWidth(0.25 * MM)
                (x0, y0), (x1, y1) = self.xy(symbol.leaf)
                c.line(x0, y0, x1, y1)
                c.setLineWidth(0.13 * MM)
                c.drawPath(self._path([symbol.arc_points(24)], close=False), stroke=1, fill=0)
            else:
                c.setLineWidth(0.18 * MM)
                for segment in window_lines(opening):
                    (x0, y0), (x1, y1) = self.xy(segment)
                    c.line(x0, y0, x1, y1)

    def _label_lines(self, room) -> list[str]:
        lines = [room.label, f"{room.area_m2:.2f} m²"]
        if room.height_m is not None:
            flag = "" if room.height_measured else " (default)"
            lines.append(f"h {format_length(room.height_m, self.units)}{flag}")
        return lines

    def _layout(self, dimensions: bool) -> TextLayout:
        """The texts' places, clear of the doors' swings (:mod:`frinet_cli.writers.placement`), from the
        sizes the fonts give them on paper, in plan metres."""
        from reportlab.pdfbase.pdfmetrics import stringWidth

        def label_size(room):
            lines = self._label_lines(room)
            fonts = [LABEL_FONTS[0]] + [LABEL_FONTS[1]] * (len(lines) - 1)
            width = max(stringWidth(text, *font) for text, font in zip(lines, fonts)) + 1.0 * MM
            top = 2 * MM + 0.75 * LABEL_FONTS[0][1]  # the name's cap height over its baseline
            bottom = (-1.5 if len(lines) == 2 else -4.8) * MM - 0.25 * LABEL_FONTS[1][1]  # the descenders
            return (width / self.k, (top - bottom) / self.k), (0.0, (top + bottom) / 2 / self.k)

        def dimension_size(dimension):
            text = format_length(dimension.length, self.units)
            return (stringWidth(text, *DIMENSION_FONT) + 0.6 * MM) / self.k, DIMENSION_FONT[1] / self.k

        gap_m = TEXT_GAP_MM / self.sheet.mm_per_m()
        return layout_texts(self.plan, label_size, dimension_size if dimensions else None, gap_m)

    def _labels(self, layout: TextLayout) -> None:
        c = self.c
        for room, anchor in zip(self.plan.rooms, layout.labels):
            x, y = self.xy(anchor)
            lines = self._label_lines(room)
            c.setFont(*LABEL_FONTS[0])
            c.drawCentredString(x, y + 2 * MM, lines[0])
            c.setFont(*LABEL_FONTS[1])
            for text, below in zip(lines[1:], (1.5, 4.8)):
                c.drawCentredString(x, y - below * MM, text)

    def _dimensions(self, layout: TextLayout) -> None:
        c = self.c
        c.setFillGray(0.25)
        c.setFont(*DIMENSION_FONT)
        for dimension, at, across in layout.dimensions:
            line = dimension.line
            d = (line[1] - line[0]) / max(dimension.length, 1e-12)
            self._text_along(line + across * np.array([-d[1], d[0]]), format_length(dimension.length, self.units), at)
        c.setLineWidth(0.13 * MM)
        for dimension in extent_dimensions(self.plan):
            (x0, y0), (x1, y1) = self.xy(dimension.line)
            c.line(x0, y0, x1, y1)  # the dimension line: exactly the measured length at the sheet's scale
            for end, point in zip(self.xy(dimension.line), self.xy([dimension.start, dimension.end])):
                c.line(*end, *point)
            for end in self.xy(dimension.line):  # architectural ticks, 45 degrees across the line
                d = np.array([x1 - x0, y1 - y0]) / max(np.hypot(x1 - x0, y1 - y0), 1e-9)
                tick = (np.array([d[0] - d[1], d[0] + d[1]]) / np.sqrt(2)) * 1.2 * MM
                c.line(*(end - tick), *(end + tick))
            label = dimension.line + (dimension.line - np.array([dimension.start, dimension.end])) * 0.25
            c.setFont("Helvetica", 7)
            self._text_along(label, format_length(dimension.length, self.units))
        c.setFillGray(0)

    def _text_along(self, line_m: np.ndarray, text: str, at: float = 0.5) -> None:
        """``text`` on the line, its middle ``at`` (a fraction) along it, turned along it and upright."""
        (x0, y0), (x1, y1) = self.xy(line_m)
        angle = float(np.degrees(np.arctan2(y1 - y0, x1 - x0)))
        if angle > 90 or angle <= -90:
            angle -= 180 * np.sign(angle)
        self.c.saveState()
        self.c.translate(x0 + at * (x1 - x0), y0 + at * (y1 - y0))
        self.c.rotate(angle)
        self.c.drawCentredString(0, -2, text)
        self.c.restoreState()

    def _scale_bar(self) -> None:
        """Alternating black and white metre blocks, at the drawing area's lower left."""
        c = self.c
        length_m, blocks = {50: (3, 3), 100: (5, 5), 200: (10, 5)}[self.sheet.scale]
        block = length_m / blocks * self.k
        x0, y0 = (BORDER_MM + 6) * MM, (BORDER_MM + TITLE_BLOCK_MM[1] + 8) * MM
        c.setLineWidth(0.2 * MM)
        for i in range(blocks):
            c.setFillGray(0 if i % 2 == 0 else 1)
            c.rect(x0 + i * block, y0, block, 1.6 * MM, stroke=1, fill=1)
        c.setFillGray(0)
        c.setFont("Helvetica", 6.5)
        for i in range(blocks + 1):
            c.drawCentredString(x0 + i * block, y0 + 2.6 * MM, f"{i * length_m / blocks:g}")
        c.drawString(x0 + blocks * block + 2 * MM, y0 + 0.2 * MM, f"m   1:{self.sheet.scale}")

    def _north(self) -> None:
        """An arrow to the scan frame's +y at the drawing area's upper right."""
        c = self.c
        width_mm, height_mm = self.sheet.size_mm
        tip = np.array([width_mm - BORDER_MM - 12, height_mm - BORDER_MM - 8]) * MM
        size = 12 * MM
        left, right, notch = tip + [-size / 3, -size], tip + [size / 3, -size], tip + [0, -0.7 * size]
        for side, fill in ((left, 1), (right, 0)):  # the left half filled, the right half outlined
            path = c.beginPath()
            path.moveTo(*tip)
            path.lineTo(*side)
            path.lineTo(*notch)
            path.close()
            c.drawPath(path, stroke=1, fill=fill)
        c.setFont("Helvetica-Bold", 10)
        c.drawCentredString(tip[0], tip[1] - size - 4.5 * MM, "N")

    def _title_block(self, date: dt.date) -> None:
        c, plan, sheet = self.c, self.plan, self.sheet
        width_mm, _ = sheet.size_mm
        w, h = TITLE_BLOCK_MM
        x, y = (width_mm - BORDER_MM - w) * MM, BORDER_MM * MM
        c.setLineWidth(0.35 * MM)
        c.rect(x, y, w * MM, h * MM)
        storey = getattr(plan, "storey", None)
        levels = plan.levels
        level = f", floor at z {levels.floor_z:+.2f} m" if levels is not None else ""
        measured = sum(wall.thickness_measured for wall in plan.walls)
        rows = [
            ("Source scan", input_name(plan.provenance) or "not recorded"),
            ("Storey", f"{storey if storey is not None else 0}{level}"),
            ("Total area", f"{plan.total_area_m2:.2f} m² in {len(plan.rooms)} room{'s' * (len(plan.rooms) != 1)}"),
            ("Walls", f"{len(plan.walls)}, {measured} measured from both faces (others: outlines or default)"),
            ("Scale", f"1:{sheet.scale} on {sheet.paper} {sheet.orientation}"),
            ("Date", date.isoformat()),
        ]
        c.setFont("Helvetica-Bold", 11)
        c.drawString(x + 3 * MM, y + (h - 6) * MM, "Floor plan")
        c.setFont("Helvetica", 6.5)
        c.drawRightString(x + (w - 3) * MM, y + (h - 6) * MM, f"frinet {__version__}")
        c.setLineWidth(0.13 * MM)
        c.line(x, y + (h - 9) * MM, x + w * MM, y + (h - 9) * MM)
        for i, (name, value) in enumerate(rows):
            row_y = y + (h - 13.5 - i * 3.9) * MM
            c.setFont("Helvetica-Bold", 6.5)
            c.drawString(x + 3 * MM, row_y, name)
            c.setFont("Helvetica", 6.5)
            c.drawString(x + 24 * MM, row_y, value[:80])
