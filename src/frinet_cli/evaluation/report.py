"""A visual report: one PNG overlay per scene (GT vs prediction on the density map) and an HTML index
sorted worst first, so the scenes that pull the average down are the first ones a reader sees."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from frinet_cli.atomic import atomic_path, write_text
from frinet_cli.data.folders import read_gray
from frinet_cli.errors import OutputError
from frinet_cli.evaluation.openings import openings_html
from frinet_cli.evaluation.runner import EvaluationResult, SceneRecord
from frinet_cli.evaluation.summary import Summary, f1_score

SCALE = 2  # overlay pixels per image pixel
GT_COLOUR = (20, 160, 60)
MISSED_GT_FILL = (230, 60, 60, 70)
IGNORED_FILL = (120, 140, 200, 90)
PRED_TP = (30, 90, 230)
PRED_OVERLAP = (240, 150, 0)
PRED_FP = (220, 30, 30)
VERTEX_TP = (30, 90, 230)
VERTEX_FP = (220, 30, 30)

STYLE = (
    "body{font-family:sans-serif;margin:1.5em} table{border-collapse:collapse} "
    "td,th{border:1px solid #ccc;padding:3px 6px;text-align:right;vertical-align:middle} "
    "td:nth-child(3){text-align:left}"
)
LEGEND = (
    "green: ground truth (red tint: GT room no prediction matched); blue: room true positive; "
    "orange: matched but overlapping another prediction; red: unmatched prediction; "
    "filled dot: corner true positive, hollow red: corner false positive; blue-grey: wall pixels the IoU ignores."
)


def _to_canvas(poly: np.ndarray) -> list[tuple[float, float]]:
    # integer pixel coordinates are pixel centres
    return [((x + 0.5) * SCALE, (y + 0.5) * SCALE) for x, y in np.asarray(poly, dtype=np.float64)]


def _background(record: SceneRecord, shape: tuple[int, int]) -> Image.Image:
    """The density (and wall-height) map, dark points on a light page; blank without an image."""
    height, width = shape
    grey = np.full((height, width), 255, dtype=np.uint8)
    gt = record.gt
    if gt is not None and gt.image_path is not None:
        # density counts are heavy-tailed (most occupied pixels hold a few points): sqrt makes them visible
        value = np.sqrt(np.clip(read_gray(gt.image_path), 0, 1))
        if gt.height_path is not None:
            walls = read_gray(gt.height_path)
            value = np.maximum(value, walls) if walls.shape == value.shape else value
        if value.shape == shape:
            grey = (255 - 170 * value).astype(np.uint8)
    img = Image.fromarray(grey, mode="L").convert("RGBA")
    return img.resize((width * SCALE, height * SCALE), Image.Resampling.NEAREST)


def render_overlay(record: SceneRecord) -> Image.Image:
    """The scene's overlay as a Pillow image (RGB)."""
    shape = record.gt.shape if record.gt is not None else (256, 256)
    img = _background(record, shape)
    layer = Image.new("RGBA", img.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    if record.gt is not None and record.gt.ignore_mask is not None:
        mask = np.kron(record.gt.ignore_mask.astype(np.uint8), np.ones((SCALE, SCALE), np.uint8)) * IGNORED_FILL[3]
        tint = Image.new("RGBA", img.size, IGNORED_FILL[:3] + (0,))
        tint.putalpha(Image.fromarray(mask, mode="L"))
        layer = Image.alpha_composite(layer, tint)
        draw = ImageDraw.Draw(layer)
    m = record.metrics
    gt_polys = m.gt_polygons if m is not None else (record.gt.polygons if record.gt is not None else [])
    for g, poly in enumerate(gt_polys):
        points = _to_canvas(poly)
        if len(points) < 2:
            continue
        missed = m is None or m.gt_to_pred[g] < 0
        if missed:
            draw.polygon(points, fill=MISSED_GT_FILL)
        draw.line(points + points[:1], fill=GT_COLOUR + (255,), width=5)
    if m is not None:
        for p, poly in enumerate(m.pred_polygons):
            points = _to_canvas(poly)
            colour = PRED_TP if m.pred_room_tp[p] else PRED_OVERLAP if m.pred_to_gt[p] >= 0 else PRED_FP
            if len(points) >= 2:
                draw.line(points + points[:1], fill=colour + (255,), width=2)
            for (x, y), tp in zip(points, m.pred_corner_tp[p], strict=True):
                r = 3
                if tp:
                    draw.ellipse((x - r, y - r, x + r, y + r), fill=VERTEX_TP + (255,))
                else:
                    draw.ellipse((x - r, y - r, x + r, y + r), outline=VERTEX_FP + (255,), width=1)
    return Image.alpha_composite(img, layer).convert("RGB")


def _pct(value: float | None) -> str:
    return "" if value is None else f"{100 * value:.1f}"


def _summary_rows(result: EvaluationResult) -> str:
    rows = []
    for name, summary in (("official", result.official), ("all scenes (missing/failed = 0)", result.all_scenes)):
        cells = [name, str(summary.n_scenes)]
        for prf in (summary.room, summary.corner, summary.angle):
            cells += [_pct(prf.precision), _pct(prf.recall), _pct(prf.f1)]
        if summary.room_iou is not None:
            cells.append(_pct(summary.room_iou))
        rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    return "\n".join(rows)


def _scene_row(record: SceneRecord, image_name: str | None) -> str:
    m = record.metrics
    thumb = f'<a href="{image_name}"><img src="{image_name}" width="192"></a>' if image_name else ""
    cells = [thumb, f"{record.scene_id:05d}", record.status]
    if m is not None:
        for p, r in ((m.room_precision, m.room_recall), (m.corner_precision, m.corner_recall),
                     (m.angle_precision, m.angle_recall)):
            cells.append(f"{_pct(p)} / {_pct(r)} / {_pct(f1_score(p, r))}")
        cells.append(f"{m.n_pred} / {m.n_gt}")
        errors = record.corner_errors_cm
        cells.append(f"{np.median(errors):.1f}" if errors is not None and len(errors) else "")
        cells.append(html.escape(record.room_errors.unmatched()))
    else:
        cells += ["", "", "", "", "", ""]
    cells.append(html.escape(record.reason or ""))
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def _summary_header(summary: Summary) -> str:
    head = ["", "scenes"] + [f"{k} {q}" for k in ("room", "corner", "angle") for q in ("P", "R", "F1")]
    if summary.room_iou is not None:
        head.append("IoU")
    return "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"


def write_report(result: EvaluationResult, out_dir: str | Path) -> Path:
    """Write ``scene_NNNNN.png`` for every scene with GT and ``index.html``; returns the index path."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the report folder ({exc.strerror})", out) from None
    ordered = sorted(result.scenes, key=lambda r: (r.score, r.scene_id))
    rows = []
    for record in ordered:
        name = None
        if record.gt is not None:
            name = f"scene_{record.scene_id:05d}.png"
            with atomic_path(out / name) as tmp:
                render_overlay(record).save(tmp, format="PNG")
        rows.append(_scene_row(record, name))
    lists = []
    for title, ids in (("excluded by the protocol", result.excluded),
                       ("missing ground truth", result.absent_groundtruth),
                       ("prediction files not scored", result.unused_predictions)):
        if ids:
            lists.append(f"<p><b>{html.escape(title)}</b> ({len(ids)}): {', '.join(f'{i:05d}' for i in ids)}</p>")
    cm = result.corner_error_cm()
    if cm is not None and cm["n"]:
        lists.append(f"<p><b>corner error</b> over {cm['n']} matched corners: median {cm['median']:.1f} cm, "
                     f"mean {cm['mean']:.1f} cm, 90th percentile {cm['p90']:.1f} cm</p>")
    unmatched = result.room_errors.unmatched()
    if unmatched:
        lists.append(f"<p><b>rooms not matched</b>: {html.escape(unmatched)}</p>")
    if result.openings is not None:
        lists.append(openings_html(result.openings))
    title = f"{html.escape(result.dataset)} / {html.escape(result.split)}"
    counts = (f"scenes: {len(result.scenes)} (scored {len(result.scored)}, missing {len(result.missing)}, "
              f"failed {len(result.failed)}); GT rooms under the area filter: {result.gt_rooms_dropped}")
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>frinet evaluation: {title}</title>
<style>{STYLE}</style>
</head><body>
<h1>{title}</h1>
<p>source: {html.escape(result.source)}; {counts}</p>
<table>{_summary_header(result.official)}
{_summary_rows(result)}</table>
{''.join(lists)}
<p>{html.escape(LEGEND)}</p>
<h2>Scenes, worst first</h2>
<table><tr><th>overlay</th><th>scene</th><th>status</th><th>room P / R / F1</th><th>corner P / R / F1</th>
<th>angle P / R / F1</th><th>pred / GT rooms</th><th>median corner error (cm)</th><th>rooms not matched</th>
<th>note</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""
    return write_text(out / "index.html", page)
