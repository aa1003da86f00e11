"""The documents: a README a newcomer reads in minutes, links that resolve, nothing that points outside the
repository, and a quick start that runs as written on the bundled example."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCUMENTS = [README, ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]
# Written by other changes of the same release; until they land, links to them may not resolve yet.
PENDING = {"docs/buildings.md", "docs/outputs.md", "docs/inputs.md"}
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
OUTSIDE = re.compile(
    r"\.\./shared|/work/|\bcontracts? [A-G]\b|design note|design\.md|eval-protocol|eval protocol|frinet-official"
    r"|formats-ecosystem|user-needs\.md|evidence-fitting\.md|research/|\bissue \d+",
    re.IGNORECASE,
)


def _anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(encoding="utf-8"), flags=re.DOTALL)
    return {_anchor(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.MULTILINE)}


def test_readme_is_short_and_starts_with_the_two_commands():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines; the rest belongs in docs/"
    assert lines[0].startswith("# ")
    block = lines[lines.index("```") + 1:]
    block = block[: block.index("```")]
    assert [line.split("#")[0].split() for line in block] == [["make", "demo"], ["make", "test"]]
    assert "```" not in lines[1:lines.index("```")] and not any(line.strip() for line in lines[1:lines.index("```")])


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(document):
    text = re.sub(r"```.*?```", "", document.read_text(encoding="utf-8"), flags=re.DOTALL)
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # https:, mailto: ...
            continue
        file_part, _, anchor = target.partition("#")
        path = (document.parent / file_part).resolve() if file_part else document
        name = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)
        if not path.exists():
            if name not in PENDING:
                broken.append(target)
            continue
        if anchor and path.suffix == ".md" and anchor not in _anchors(path):
            broken.append(target)
    assert broken == [], f"{document.name}: links that point nowhere: {broken}"


def test_no_document_or_docstring_refers_outside_the_repository():
    sources = [*DOCUMENTS, *(ROOT / "src").rglob("*.py"), *(ROOT / "tests").rglob("*.py"),
               *(ROOT / "benchmarks").glob("*.py"), *(ROOT / "scripts").glob("*"), ROOT / "pyproject.toml"]
    found = []
    for path in sources:
        if path == Path(__file__).resolve() or not path.is_file():
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if OUTSIDE.search(line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()[:100]}")
    assert found == []


def _quick_start() -> list[list[str]]:
    """The README's first code block under "Quick start": the commands on the bundled example."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Quick start"):]
    block = section[section.index("```") + 3:]
    block = block[: block.index("```")]
    return [shlex.split(line, comments=True) for line in block.strip().splitlines() if line.strip()]


def _outputs(command: list[str]) -> list[str]:
    return [command[i + 1] for i, word in enumerate(command[:-1]) if word in ("--out", "-o", "--preview")]


def test_the_quick_start_runs_as_written_on_the_bundled_example(tmp_path):
    from frinet_cli.inference import bundled_checkpoint

    commands = _quick_start()
    assert [c[:2] for c in commands] == [["frinet", "preprocess"], ["frinet", "predict"], ["frinet", "export"]]
    assert all("examples/scan.ply" in c for c in commands[:1])
    if bundled_checkpoint() is None:
        pytest.skip("this build has no bundled model")
    frinet = Path(sys.executable).with_name("frinet")  # the entry point installed beside this interpreter
    assert frinet.is_file(), f"no frinet entry point beside {sys.executable}"
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)  # "copy or link examples/"
    for command in commands:
        result = subprocess.run([str(frinet), *command[1:]], cwd=tmp_path, capture_output=True, text=True,
                                timeout=300)
        assert result.returncode == 0, f"{shlex.join(command)}: {result.stderr}"
        for output in _outputs(command):
            assert (tmp_path / output).is_file() and (tmp_path / output).stat().st_size > 0, output
    plan = json.loads((tmp_path / "plan.geojson").read_text())
    rooms = [f for f in plan["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(rooms) == 8 and plan["frinet"]["units"] == "m"
    svg = ElementTree.parse(tmp_path / "plan.svg").getroot()
    assert svg.tag.endswith("svg") and svg.get("viewBox")
