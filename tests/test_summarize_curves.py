"""benchmarks/summarize_curves.py: a run folder's metrics.jsonl becomes one compact summary."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "summarize_curves.py"


@pytest.fixture(scope="module")
def summarize_curves():
    spec = importlib.util.spec_from_file_location("summarize_curves", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_run(folder: Path, losses: list[float], validations: dict[int, float]) -> Path:
    """A run folder as ``frinet train`` leaves it: a train record per step, a val record now and then."""
    folder.mkdir(parents=True)
    lines = []
    for step, loss in enumerate(losses, 1):
        lines.append({"type": "train", "phase": 2, "epoch": 0, "step": step, "lr": 1e-4, "images_per_s": 10.0 + step,
                      "wall_s": 36.0 * step, "cpu_s": 30.0 * step, "loss": loss, "reconstruction": loss / 2,
                      "selection": loss / 2})
        if step in validations:
            lines.append({"type": "val", "phase": 2, "epoch": step // 2, "step": step, "wall_s": 36.0 * step + 1,
                          "cpu_s": 30.0 * step, "best": True, "images": 4, "occupancy_iou": validations[step],
                          "room_recall": 0.5, "room_precision": 0.75})
    (folder / "metrics.jsonl").write_text("\n".join(json.dumps(r) for r in lines) + "\n")
    return folder


def test_a_run_becomes_its_summary(summarize_curves, tmp_path):
    run = write_run(tmp_path / "finetune", [0.04, 0.03, 0.01, 0.02, 0.015, 0.012], {2: 0.41, 4: 0.63, 6: 0.58})
    out = tmp_path / "training-runs.json"
    assert summarize_curves.main([str(run), "--out", str(out), "--points", "3"]) == 0
    summary = json.loads(out.read_text())["runs"]["finetune"]
    assert summary["phases"] == [2] and (summary["first_step"], summary["last_step"]) == (1, 6)
    assert summary["train_records"] == 6 and summary["validations"] == 3
    assert summary["wall_hours"] == round((36.0 * 6 + 1) / 3600, 3) and summary["cpu_hours"] == 0.05
    assert summary["images_per_s_median"] == 13.5
    assert summary["loss"] | {"mean_by_stretch": None} == {"first": 0.04, "last": 0.012, "lowest": 0.01,
                                                             "lowest_step": 3, "mean_by_stretch": None}
    assert summary["loss"]["mean_by_stretch"] == [[2, 0.035], [4, 0.015], [6, 0.0135]]
    assert summary["reconstruction"]["lowest"] == 0.005
    assert summary["validation"]["rows"] == [[2, 1, 0.41, 0.5, 0.75], [4, 2, 0.63, 0.5, 0.75],
                                             [6, 3, 0.58, 0.5, 0.75]]
    assert summary["validation"]["best_occupancy_iou"] == {"step": 4, "value": 0.63}


def test_runs_already_summarised_stay_and_a_rerun_replaces_its_own(summarize_curves, tmp_path):
    out = tmp_path / "training-runs.json"
    first = write_run(tmp_path / "a", [0.05, 0.04], {2: 0.2})
    second = write_run(tmp_path / "b", [0.03, 0.02], {2: 0.4})
    assert summarize_curves.main([str(first), "--out", str(out)]) == 0
    assert summarize_curves.main([str(second / "metrics.jsonl"), "--name", "b", "--out", str(out)]) == 0
    assert sorted(json.loads(out.read_text())["runs"]) == ["a", "b"]
    (first / "metrics.jsonl").write_text(json.dumps({"type": "train", "phase": 2, "step": 9, "loss": 0.5}) + "\n")
    assert summarize_curves.main([str(first), "--out", str(out)]) == 0
    runs = json.loads(out.read_text())["runs"]
    assert runs["a"]["last_step"] == 9 and runs["b"]["last_step"] == 2
    assert len(out.read_text().splitlines()) == 4  # one line per run between the header and the closing line


def test_a_broken_log_is_one_line_error_and_writes_nothing(summarize_curves, tmp_path, capsys):
    run = tmp_path / "broken"
    run.mkdir()
    (run / "metrics.jsonl").write_text('{"type": "train", "step": 1, "loss": 0.1}\n{"type": "tra\n')
    out = tmp_path / "training-runs.json"
    assert summarize_curves.main([str(run), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "line 2 is not JSON" in err and len(err.splitlines()) == 1
    assert not out.exists()
    assert summarize_curves.main([str(tmp_path / "absent"), "--out", str(out)]) == 1
    assert "no metrics.jsonl" in capsys.readouterr().err and not out.exists()
