"""PDF drawings at a true scale, read back with pdfplumber."""

import datetime as dt

import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.core.floorplan import StoreyLevels
from frinet_cli.core.walls import attach_walls
from frinet_cli.errors import UsageError
from frinet_cli.writers import write_plan
from frinet_cli.writers.pdf import PAPERS, Sheet, choose_sheet

pdfplumber = pytest.importorskip("pdfplumber")
PT_PER_MM = 72 / 25.4


def _plan(width=4.0, depth=3.0, walls=True) -> Floorplan:
    rooms = [Room.from_coords([[0, 0], [width, 0], [width, depth], [0, depth]], id=0, label="studio")]
    plan = Floorplan(rooms, provenance={"input": "/home/someone/scans/flat.ply"})
    return attach_walls(plan, None, StoreyLevels(0.0, 2.5)) if walls else plan


def _read(path):
    pdf = pdfplumber.open(str(path))
    return pdf, pdf.pages[0]


def test_a_metre_is_ten_millimetres_at_1_to_100(tmp_path):
    path = write_plan(_plan(walls=False), tmp_path / "plan.pdf", scale=100, paper="A4", date=dt.date(2026, 1, 2))
    pdf, page = _read(path)
    (width_mm, height_mm) = sorted((page.width / PT_PER_MM, page.height / PT_PER_MM))
    assert (width_mm, height_mm) == pytest.approx(PAPERS["A4"], abs=0.01)
    lines_mm = [((ln["x1"] - ln["x0"]) ** 2 + (ln["bottom"] - ln["top"]) ** 2) ** 0.5 / PT_PER_MM for ln in page.lines]
    # the overall width (4 m) and depth (3 m) dimension lines: 40 and 30 mm on paper
    assert any(abs(length - 40.0) < 0.1 for length in lines_mm)
    assert any(abs(length - 30.0) < 0.1 for length in lines_mm)
    # the scale bar's blocks are 1 m each
    blocks = [r for r in page.rects if abs((r["bottom"] - r["top"]) / PT_PER_MM - 1.6) < 0.05]
    assert len(blocks) == 5 and all(abs((r["x1"] - r["x0"]) / PT_PER_MM - 10.0) < 0.1 for r in blocks)
    text = page.extract_text()
    assert "1:100" in text and "Scale" in text and "2026-01-02" in text
    assert "flat.ply" in text and "/home/someone" not in text
    assert "12.00 m² in 1 room" in text and "1 rooms" not in text  # the total area, in words
    pdf.close()


@pytest.mark.parametrize("scale, block_mm", [(50, 20.0), (200, 10.0)])
def test_other_scales_measure_true(tmp_path, scale, block_mm):
    path = write_plan(_plan(), tmp_path / "plan.pdf", scale=scale)
    pdf, page = _read(path)
    blocks = [r for r in page.rects if abs((r["bottom"] - r["top"]) / PT_PER_MM - 1.6) < 0.05]
    # 1:50 shows 3 m in 1 m blocks (20 mm); 1:200 10 m in 2 m blocks (10 mm)
    assert blocks and all(abs((r["x1"] - r["x0"]) / PT_PER_MM - block_mm) < 0.1 for r in blocks)
    assert f"1:{scale}" in page.extract_text()
    pdf.close()


def test_the_sheet_is_chosen_to_fit():
    assert choose_sheet(_plan(4, 3)).scale == 50 and choose_sheet(_plan(4, 3)).paper == "A4"
    big = choose_sheet(_plan(20, 12))
    assert (big.paper, big.scale) == ("A4", 100) and big.orientation == "landscape"
    assert choose_sheet(_plan(30, 20)) == Sheet("A4", "landscape", 200)  # A4 before A3 at any scale
    assert choose_sheet(_plan(45, 30)) == Sheet("A3", "landscape", 200)
    with pytest.raises(UsageError, match="does not fit"):
        choose_sheet(_plan(100, 80))
    with pytest.raises(UsageError, match="does not fit"):
        choose_sheet(_plan(20, 12), scale=50, paper="A4")
    with pytest.raises(UsageError, match="--scale"):
        choose_sheet(_plan(), scale=75)


def test_a3_landscape_when_asked(tmp_path):
    path = write_plan(_plan(), tmp_path / "plan.pdf", paper="A3", orientation="landscape")
    pdf, page = _read(path)
    assert (page.width / PT_PER_MM, page.height / PT_PER_MM) == pytest.approx((420, 297), abs=0.01)
    pdf.close()
