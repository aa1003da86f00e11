import os
import subprocess
import sys

import ezdxf
import pytest

from frinet_cli.core import Floorplan, Room
from frinet_cli.writers import write_geojson


def frinet(*args, cwd=None):
    command = [sys.executable, "-m", "frinet_cli.cli", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def plan_file(tmp_path):
    plan = Floorplan([Room.from_coords([[0, 0], [3, 0], [3, 2], [0, 2]], id=0, label="office")])
    return write_geojson(plan, tmp_path / "plan.geojson")


@pytest.mark.parametrize("fmt", ["dxf", "svg", "geojson"])
def test_export_writes_each_format(plan_file, tmp_path, fmt):
    out = tmp_path / f"out.{fmt}"
    result = frinet("export", plan_file, "--format", fmt, "--out", out)
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 0
    if fmt == "dxf":
        doc = ezdxf.readfile(out)
        assert doc.header["$INSUNITS"] == 6 and not doc.audit().has_errors


def test_version_and_help():
    assert frinet("--version").stdout.strip().startswith("frinet ")
    result = frinet("export", "--help")
    assert result.returncode == 0 and "--format" in result.stdout


@pytest.mark.parametrize(
    "content, message",
    [("not json at all", "not JSON"), ('{"type": "FeatureCollection", "features": []}', "no Polygon")],
)
def test_bad_plan_gives_one_line_error_and_no_file(tmp_path, content, message):
    bad = tmp_path / "bad.geojson"
    bad.write_text(content)
    result = frinet("export", bad, "--format", "dxf", "--out", tmp_path / "x.dxf")
    assert result.returncode == 1
    assert message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.dxf").exists()


def test_unknown_format_is_a_usage_error(plan_file):
    result = frinet("export", plan_file, "--format", "docx")
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_missing_or_read_only_output_folder(plan_file, tmp_path):
    result = frinet("export", plan_file, "--format", "svg", "--out", tmp_path / "nope" / "x.svg")
    assert result.returncode == 1 and "does not exist" in result.stderr
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user that can write anywhere (root): permission cannot be denied")
        result = frinet("export", plan_file, "--format", "svg", "--out", locked / "x.svg")
        assert result.returncode == 1 and "not writable" in result.stderr
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o700)
