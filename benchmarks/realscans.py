"""Every real scan in a folder outside the repository (``--dir``) predicted, with the check that needs no ground truth.

For each scan (any extension ``frinet predict`` reads) the bundled model (or ``--checkpoint``) and the
default fit give a plan; the table has its rooms and their area, the check's numbers
(:mod:`frinet_cli.core.coverage`: scanned floor covered, rooms' area scanned, outline on scanned walls,
edge error against them, rooms with no scanned floor), the warnings and the seconds. A scan passes the
line the real-scan issue set when it covers at least 97 % of its scanned floor, at least 90 % of its rooms'
area is scanned, the edge error is at most 5 cm (its median; the table says whether its 95th percentile is
too) and the fit did not fall back.

Run: ``.venv/bin/python benchmarks/realscans.py`` (about 15 s a scan on 2 cores). Prints the table, writes
``benchmarks/results/realscans.json`` and the previews side by side in ``docs/realscans.png``.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

from PIL import Image, ImageDraw

from frinet_cli.atomic import write_bytes, write_text
from frinet_cli.errors import FrinetError
from frinet_cli.inference import Predictor
from frinet_cli.inference.pipeline import PredictOptions, predict_file
from frinet_cli.pointcloud.io import SUPPORTED_EXTENSIONS

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "realscans.json"
PREVIEW = ROOT / "docs" / "realscans.png"
# the line a real scan's plan must keep
MIN_FLOOR_COVERED, MIN_ROOMS_SCANNED, MAX_EDGE_ERROR_M = 0.97, 0.90, 0.05
FALLBACK = "fitting skipped"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", type=Path, default=ROOT.parent / "shared" / "realscans")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--preview", type=Path, default=PREVIEW)
    args = parser.parse_args()
    scans = sorted(p for p in args.dir.glob("*") if p.suffix.lower() in SUPPORTED_EXTENSIONS)
    if not scans:
        raise SystemExit(f"no scans in {args.dir}")
    options = PredictOptions(checkpoint=args.checkpoint, device="cpu")
    predictor = Predictor.from_checkpoint(args.checkpoint, "cpu")
    rows, previews = [], []
    with tempfile.TemporaryDirectory() as folder:
        for scan in scans:
            preview = Path(folder) / f"{scan.stem}.png"
            start = time.perf_counter()
            try:
                result = predict_file(scan, [], preview, options, predictor)
            except FrinetError as exc:  # one scan that fails is a row of the table, not the end of the run
                rows.append({"scan": scan.name, "error": exc.reason, "passes": False})
                continue
            rows.append(_row(scan, result, time.perf_counter() - start))
            previews.append((scan.name, Image.open(preview).convert("RGB")))
    print(_table(rows))
    document = {
        "scans": rows,
        "line": {"min_floor_covered": MIN_FLOOR_COVERED, "min_rooms_scanned": MIN_ROOMS_SCANNED,
                 "max_edge_error_m": MAX_EDGE_ERROR_M, "no_fallback": True},
        "checkpoint": str(args.checkpoint or "bundled"),
        "machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine()},
    }  # fmt: skip
    write_text(args.out, json.dumps(document, indent=1) + "\n")
    print(f"wrote {args.out}")
    if previews:
        write_bytes(args.preview, _sheet(previews))
        print(f"wrote {args.preview}")


def _row(scan: Path, result, seconds: float) -> dict:
    plan = result.prediction.floorplan
    check = plan.provenance.get("check") or {}
    fallback = any(w.startswith(FALLBACK) for w in result.warnings)
    covered = (check.get("floor_covered") or 0.0) >= MIN_FLOOR_COVERED
    scanned = (check.get("rooms_scanned") or 0.0) >= MIN_ROOMS_SCANNED

    def within(key: str) -> bool:
        return check.get(key) is not None and check[key] <= MAX_EDGE_ERROR_M

    passes = covered and scanned and within("edge_error_median_m") and not fallback
    return {
        "scan": scan.name,
        "rooms": len(plan.rooms),
        "area_m2": round(plan.total_area_m2, 2),
        "room_areas_m2": [round(room.area_m2, 2) for room in plan.rooms],
        "check": check,
        "fallback": fallback,
        "warnings": result.warnings,
        "passes": passes,  # the edge error's median within 5 cm
        "passes_at_p95": passes and within("edge_error_p95_m"),  # and its 95th percentile too
        "seconds": round(seconds, 2),
    }


def _share(value) -> str:
    return "n/a" if value is None else f"{100 * value:.1f}"


def _cm(value) -> str:
    return "n/a" if value is None else f"{100 * value:.1f}"


def _table(rows: list[dict]) -> str:
    lines = [
        "| scan | rooms | area m² | floor covered % | rooms scanned % | outline on walls % | edge error median / "
        "p95 cm | rooms not scanned | fallback | passes (median / p95) | s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if "error" in row:
            lines.append(f"| {row['scan']} | failed: {row['error']} |" + " |" * 9)
            continue
        c = row["check"]
        lines.append(
            f"| {row['scan']} | {row['rooms']} | {row['area_m2']:.1f} | {_share(c.get('floor_covered'))} | "
            f"{_share(c.get('rooms_scanned'))} | {_share(c.get('outline_on_walls'))} | "
            f"{_cm(c.get('edge_error_median_m'))} / {_cm(c.get('edge_error_p95_m'))} | "
            f"{c.get('rooms_not_scanned', 'n/a')} | {'yes' if row['fallback'] else 'no'} | "
            f"{'yes' if row['passes'] else 'no'} / {'yes' if row['passes_at_p95'] else 'no'} | {row['seconds']:.1f} |"
        )
    warnings = [f"- {row['scan']}: {w}" for row in rows for w in row.get("warnings", [])]
    return "\n".join(lines + (["", "warnings:", *warnings] if warnings else []))


def _sheet(previews: list[tuple[str, Image.Image]]) -> bytes:
    """The previews side by side, each under its file name."""
    import io

    band = 24
    width = sum(image.width for _, image in previews)
    height = max(image.height for _, image in previews) + band
    sheet = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(sheet)
    x = 0
    for name, image in previews:
        sheet.paste(image, (x, band))
        draw.text((x + 8, 6), name, fill="black")
        x += image.width
    buffer = io.BytesIO()
    sheet.save(buffer, format="PNG")
    return buffer.getvalue()


if __name__ == "__main__":
    main()
