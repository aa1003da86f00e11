"""The command line as a whole: -v/-q on either side of the command, help texts wrapped by the terminal,
and README and --help naming the same options."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
README, CLI_DOC = ROOT / "README.md", ROOT / "docs" / "cli.md"


def commands():
    from typer.main import get_command

    from frinet_cli.cli import app

    return get_command(app)


def run_in_process(monkeypatch, capsys, *args):
    from frinet_cli.cli import app
    from frinet_cli.commands.common import run_guarded

    monkeypatch.setattr(sys, "argv", ["frinet", *map(str, args)])
    code = run_guarded(app)
    return code, *capsys.readouterr()


@pytest.fixture
def npz(tmp_path):
    from frinet_cli.core import ImageTransform
    from frinet_cli.pointcloud.preprocess import PreprocessResult

    density = np.zeros((256, 256), np.float32)
    density[60:151, 40:181] = 0.3
    transform = ImageTransform.fit((0.0, 0.0), (12.0, 12.0), 256)
    result = PreprocessResult(density, np.zeros_like(density), transform, {"file": "x.ply"})
    return result.save(tmp_path / "s.frinet.npz")


@pytest.mark.parametrize("where", ["after", "before"])
def test_verbose_prints_stage_times_on_either_side(monkeypatch, capsys, npz, rectangle_checkpoint, tmp_path, where):
    command = ["predict", npz, "--checkpoint", rectangle_checkpoint, "--out", tmp_path / "p.geojson"]
    args = [*command, "-v"] if where == "after" else ["-v", *command]
    code, _, err = run_in_process(monkeypatch, capsys, *args)
    assert code == 0, err
    assert re.search(r"load model:\s+[\d.]+ ms", err) and re.search(r"network:\s+[\d.]+ ms", err)
    code, _, err = run_in_process(monkeypatch, capsys, *command)  # and not without -v: nothing carries over
    assert code == 0 and "network:" not in err


def test_quiet_after_the_command_and_traceback_only_with_verbose(monkeypatch, capsys, npz, rectangle_checkpoint,
                                                                 tmp_path):
    command = ["predict", npz, "--checkpoint", rectangle_checkpoint, "--out", tmp_path / "p.geojson"]
    code, _, err = run_in_process(monkeypatch, capsys, *command, "-q")
    assert code == 0 and "wrote" not in err
    code, _, err = run_in_process(monkeypatch, capsys, "export", tmp_path / "absent.geojson", "-f", "dxf")
    assert code == 1 and "Traceback" not in err
    code, _, err = run_in_process(monkeypatch, capsys, "export", tmp_path / "absent.geojson", "-f", "dxf", "-v")
    assert code == 1 and "Traceback" in err and err.strip().splitlines()[-1].startswith("error: ")


def test_no_command_reads_sys_argv_behind_typer():
    source = "\n".join(p.read_text() for p in (Path(__file__).parents[2] / "src/frinet_cli/commands").glob("*.py"))
    assert "sys.argv" not in source


@pytest.mark.parametrize("name", ["", "synth", "preprocess", "train", "predict", "evaluate", "export"])
def test_help_is_wrapped_by_the_terminal(name):
    result = subprocess.run([sys.executable, "-m", "frinet_cli.cli", *([name] if name else []), "--help"],
                            capture_output=True, text=True, env={"COLUMNS": "80", "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert all(len(line) <= 80 for line in lines)
    if not name:
        return
    doc = inspect.getdoc(commands().commands[name].callback)
    examples = [line.strip() for line in doc.splitlines() if line.startswith("    frinet ")]
    assert examples
    for example in (e for e in examples if len(e) <= 75):  # one that fits 80 columns stays on one line, indented
        assert any(line.strip() == example and line.startswith("     frinet") for line in lines), example
    first_sentence = " ".join(doc.split("\n\n")[1].split()[:12])  # prose reflowed: no break after 3 words
    text = " ".join(" ".join(lines).split())
    assert first_sentence in text


def test_docs_and_help_name_the_same_options():
    """docs/cli.md (the option reference) names every option, and every frinet command line in the README
    and docs/ uses only options that exist (flags of the benchmark scripts are theirs)."""
    section = CLI_DOC.read_text()
    docs = "\n".join(p.read_text() for p in [README, *sorted((ROOT / "docs").glob("*.md"))])
    flag = r"(?<![\w-])(--[a-z][a-z0-9-]*)(?![\w_])"
    documented = set(re.findall(flag, section))
    command_lines = re.findall(r"`(frinet [^`]*)`", docs) + re.findall(r"^frinet .*$", docs, re.MULTILINE)
    used = {f for line in command_lines for f in re.findall(flag, line)}
    group = commands()
    offered = {opt for param in group.params for opt in param.opts + param.secondary_opts}
    for command in group.commands.values():
        offered |= {opt for param in command.params for opt in param.opts + param.secondary_opts}
    offered = {opt for opt in offered if opt.startswith("--")} | {"--help"}  # click adds --help itself
    assert sorted(offered - documented) == []
    assert sorted(documented - offered) == []
    assert sorted(used - offered) == []


def test_file_names_are_printed_as_they_are(monkeypatch, capsys, npz, rectangle_checkpoint, tmp_path):
    source = npz.rename(tmp_path / "flat[red]2.frinet.npz")  # Rich markup, were it not escaped
    out = tmp_path / "plan[bold].geojson"
    code, _, err = run_in_process(monkeypatch, capsys, "predict", source, "--checkpoint", rectangle_checkpoint,
                                  "--out", out)
    assert code == 0, err
    assert f"wrote {out}" in err and out.is_file()


def test_the_views_option_defaults_to_the_fittings_views():
    from frinet_cli.commands.common import DEFAULT_VIEWS
    from frinet_cli.fitting import FIT_VIEWS
    from frinet_cli.inference.predictor import SYMMETRIES

    assert DEFAULT_VIEWS == FIT_VIEWS <= len(SYMMETRIES)
