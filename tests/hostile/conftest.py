"""The hostile-input corpus: every file is made by the test that uses it, in tmp_path.

Each case runs the real command line in-process (``run_guarded(app)``, as the console script does) and
checks the error contract of docs/architecture.md: one line ``error: <path>: <reason>`` of bounded length, no traceback,
the documented exit code, and no output file left behind.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

MAX_REASON = 160  # characters after "error: <path>: "


@dataclass
class Run:
    code: int
    out: str
    err: str


@pytest.fixture
def frinet(monkeypatch, capsys, tmp_path):
    """``frinet(*args)`` runs the CLI in this process, in tmp_path, and returns its exit code and output."""
    from frinet_cli.cli import app
    from frinet_cli.commands.common import run_guarded

    monkeypatch.chdir(tmp_path)

    def run(*args) -> Run:
        argv = [os.fsdecode(a) if isinstance(a, bytes) else str(a) for a in args]
        monkeypatch.setattr(sys, "argv", ["frinet", *argv])
        capsys.readouterr()
        code = run_guarded(app)
        out, err = capsys.readouterr()
        return Run(code, out, err)

    return run


def files_under(folder: Path) -> set[Path]:
    return set(Path(folder).rglob("*"))


@pytest.fixture
def refused(frinet, tmp_path):
    """``refused(code, args, *fragments)``: run ``frinet *args`` and check that it failed with exit
    ``code`` and one error line of bounded length holding every fragment (warnings may come before it,
    nothing else), and that it left no file (a partial output, a stray temporary) under tmp_path.
    Returns the error line."""

    def check(code: int, args, *fragments: str) -> str:
        before = files_under(tmp_path)
        run = frinet(*args)
        assert run.code == code, run.err
        lines = [line for line in run.err.splitlines() if line.strip() and not line.startswith("warning: ")]
        assert len(lines) == 1, run.err
        line = lines[0]
        assert line.startswith("error: ") and "Traceback" not in run.err, line
        for fragment in fragments:
            assert fragment in line, line
        reason = line.rsplit(": ", 1)[-1]
        assert len(reason) <= MAX_REASON, line
        assert len(line) <= 200 + 2 * len(str(tmp_path)), line
        left = files_under(tmp_path) - before
        assert not left, f"left behind: {sorted(map(str, left))}"
        return line

    return check


# --- valid inputs that the cases break -------------------------------------------------------------


@pytest.fixture
def npz_file(tmp_path):
    """A valid 256 x 256 .frinet.npz with its metric transform."""
    from frinet_cli.core import ImageTransform
    from frinet_cli.pointcloud.preprocess import PreprocessResult

    density = np.zeros((256, 256), np.float32)
    density[60:151, 40:181] = 0.2  # a floor, with its four walls dense
    density[[60, 150], 40:181] = 1.0
    density[60:151, [40, 180]] = 1.0
    transform = ImageTransform.fit((10.0, 20.0), (22.0, 30.0), 256)
    result = PreprocessResult(density, np.zeros((256, 256), np.float32), transform, {"file": "x.ply"})
    return result.save(tmp_path / "scan.frinet.npz")


@pytest.fixture
def plan_file(tmp_path):
    from frinet_cli.core import Floorplan, Room
    from frinet_cli.writers import write_geojson

    plan = Floorplan([Room.from_coords([[0, 0], [3, 0], [3, 2], [0, 2]], id=0, label="office")])
    return write_geojson(plan, tmp_path / "plan.geojson")


ROOM_PX = [[40.0, 60.0], [180.0, 60.0], [180.0, 150.0], [40.0, 150.0]]


@pytest.fixture
def coco_root(tmp_path):
    """A one-scene synthetic dataset (split test) in the COCO layout, with its transform sidecar."""
    import json

    from PIL import Image

    from frinet_cli.core import ImageTransform

    root = tmp_path / "data"
    for folder in ("annotations", "test", "height/test", "transforms/test"):
        (root / folder).mkdir(parents=True)
    coco = {"images": [{"id": 1, "file_name": "00001.png", "width": 256, "height": 256}],
            "annotations": [{"id": 0, "image_id": 1, "category_id": 2, "segmentation": [sum(ROOM_PX, [])],
                             "area": 0.0, "bbox": [0, 0, 0, 0], "iscrowd": 0}],
            "categories": [{"id": 2, "name": "bedroom"}]}
    (root / "annotations" / "test.json").write_text(json.dumps(coco))
    density = np.zeros((256, 256), np.uint8)
    density[::7, ::5] = 200
    Image.fromarray(density).save(root / "test" / "00001.png")
    Image.fromarray(np.full((256, 256), 40, np.uint8)).save(root / "height" / "test" / "00001.png")
    transform = ImageTransform.fit((0.0, 0.0), (12.0, 12.0), 256)
    (root / "transforms" / "test" / "00001.json").write_text(transform.to_json())
    return root


@pytest.fixture
def disk_full(monkeypatch):
    """Every file write frinet's writers use gets a few bytes onto the disk, then fails with ENOSPC."""
    import errno
    import pathlib

    import ezdxf.document
    from PIL import Image

    def fail(target) -> None:
        with open(target, "wb") as handle:
            handle.write(b"partial")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target))

    monkeypatch.setattr(pathlib.Path, "write_text", lambda self, *args, **kwargs: fail(self))
    monkeypatch.setattr(pathlib.Path, "write_bytes", lambda self, *args, **kwargs: fail(self))
    monkeypatch.setattr(ezdxf.document.Drawing, "saveas", lambda self, target, *args, **kwargs: fail(target))
    monkeypatch.setattr(Image.Image, "save", lambda self, target, *args, **kwargs: fail(target))
