"""frinet export to IFC and PDF, and its PDF options."""

import sys

import ifcopenshell
import pytest
from typer.testing import CliRunner

from frinet_cli.cli import app
from frinet_cli.core import Floorplan, Room
from frinet_cli.writers import write_geojson

pdfplumber = pytest.importorskip("pdfplumber")


@pytest.fixture
def plan_file(tmp_path):
    rooms = [
        Room.from_coords([[0, 0], [4, 0], [4, 3], [0, 3]], id=0, label="living"),
        Room.from_coords([[4.12, 0], [7, 0], [7, 3], [4.12, 3]], id=1, label="bedroom"),
    ]
    return write_geojson(Floorplan(rooms), tmp_path / "plan.geojson")  # no walls: derived when read


def test_export_ifc_derives_the_walls_of_an_old_plan(plan_file, tmp_path):
    result = CliRunner().invoke(app, ["export", str(plan_file), "--format", "ifc"])
    assert result.exit_code == 0, result.output
    assert "derived from its rooms" in result.output
    model = ifcopenshell.open(str(tmp_path / "plan.ifc"))
    assert len(model.by_type("IfcSpace")) == 2 and len(model.by_type("IfcWall")) == 7


def test_export_pdf_at_the_scale_asked(plan_file, tmp_path):
    out = tmp_path / "sheet.pdf"
    args = ["export", str(plan_file), "-f", "pdf", "-o", str(out), "--scale", "100", "--paper", "A3"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    with pdfplumber.open(str(out)) as pdf:
        assert "1:100 on A3" in pdf.pages[0].extract_text()


def _guarded(monkeypatch, capsys, *args):
    from frinet_cli.commands.common import run_guarded

    monkeypatch.setattr(sys, "argv", ["frinet", *map(str, args)])
    return run_guarded(app), capsys.readouterr().err


def test_pdf_options_are_refused_for_other_formats_and_bad_values(plan_file, monkeypatch, capsys):
    code, err = _guarded(monkeypatch, capsys, "export", plan_file, "-f", "dxf", "--scale", "100")
    assert code == 2 and "apply to --format pdf only" in err
    code, err = _guarded(monkeypatch, capsys, "export", plan_file, "-f", "pdf", "--scale", "75")
    assert code == 2 and "--scale must be one of" in err and "Traceback" not in err
