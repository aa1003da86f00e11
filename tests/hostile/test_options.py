"""Wrong option values for every command: a usage error (exit 2) in one line, before any work."""

from __future__ import annotations

import pytest

USAGE = {
    "synth split counts": (["synth", "{tmp}/s", "--split-counts", "a,b,c"], "--split-counts must be three integers"),
    "synth count": (["synth", "{tmp}/s", "--count", "0"], "--count must be at least 1"),
    "synth workers": (["synth", "{tmp}/s", "--count", "1", "--workers", "0"], "--workers must be at least 1"),
    "preprocess units": (["preprocess", "{tmp}/scan.ply", "--units", "yards"], "'yards' is not one of"),
    "preprocess up": (["preprocess", "{tmp}/scan.ply", "--up", "x"], "'x' is not one of"),
    "train phases": (["train", "--data", "{tmp}", "--out", "{tmp}/run", "--phases", "0,one"],
                     "--phases takes comma-separated integers"),
    "train phase minutes": (["train", "--data", "{tmp}", "--out", "{tmp}/run", "--phase-minutes", "10,-1"],
                            "--phase-minutes values must be > 0"),
    "predict units": (["predict", "{tmp}/scan.ply", "--units", "furlong"], "'furlong' is not one of"),
    "predict out units": (["predict", "{tmp}/scan.ply", "--out-units", "yd"], "--out-units must be one of"),
    "predict pixel size": (["predict", "{tmp}/d.png", "--metres-per-pixel", "small"],
                           "Invalid value for '--metres-per-pixel'"),
    "predict batch formats": (["predict", "{tmp}", "--out-dir", "{tmp}/plans", "--formats", "geojson,docx"],
                              "--formats: unknown format 'docx'"),
    "predict batch with --out": (["predict", "{tmp}", "--out", "{tmp}/p.dxf"], "batch mode writes to --out-dir"),
    "evaluate dataset": (["evaluate", "-d", "nowhere"], "'nowhere' is not one of"),
    "evaluate two sources": (["evaluate", "-d", "synthetic", "--predictions", "p", "--checkpoint", "c"],
                             "exactly one of --predictions"),
    "export format": (["export", "{tmp}/plan.geojson", "-f", "docx"], "'docx' is not one of"),
    "unknown option": (["export", "{tmp}/plan.geojson", "-f", "dxf", "--colour", "red"], "No such option: --colour"),
}


@pytest.mark.parametrize("case", sorted(USAGE))
def test_wrong_option_values_are_usage_errors(refused, tmp_path, case):
    args, reason = USAGE[case]
    (tmp_path / "scan.ply").write_bytes(b"ply\n")
    (tmp_path / "d.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "plan.geojson").write_text("{}")
    (tmp_path / "annotations").mkdir()
    (tmp_path / "annotations" / "train.json").write_text("{}")
    line = refused(2, [a.format(tmp=tmp_path) for a in args], reason)
    assert line.startswith("error: ")
