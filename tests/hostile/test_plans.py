"""Malformed and hostile GeoJSON plans, given to ``frinet export`` in every output format and unit."""

from __future__ import annotations

import json

import pytest

RING = [[0, 0], [3, 0], [3, 2], [0, 2], [0, 0]]


def plan(features=None, **frinet) -> str:
    features = [{"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [RING]}, "properties": {}}] \
        if features is None else features
    return json.dumps({"type": "FeatureCollection", "features": features, "frinet": {"units": "m", **frinet}})


def feature(geometry=None, properties=None) -> dict:
    return {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [RING]} if geometry is None else geometry,
            "properties": {} if properties is None else properties}


PLANS = {
    "empty": (b"", "plan is empty"),
    "blank": (b"  \n", "plan is empty"),
    "not json": (b"rooms: 3", "plan is not JSON (Expecting value at line 1 column 1)"),
    "truncated": (plan().encode()[:60], "plan is not JSON"),
    "wrong magic": (b"\x89PNG\r\n\x1a\n" + bytes(64), "plan is not UTF-8 text"),
    "nan coordinate": (plan().replace("[3, 2]", "[NaN, 2]").encode(), "NaN is not a JSON number"),
    "inf coordinate": (plan().replace("[3, 2]", "[1e999, 2]").encode(), "non-finite coordinates"),
    "deeply nested": (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    "array": (b"[1, 2, 3]", "not a GeoJSON object"),
    "no features": (b'{"type": "FeatureCollection"}', "not a GeoJSON FeatureCollection or Feature"),
    "zero rooms": (plan([]).encode(), "no Polygon or MultiPolygon room"),
    "only lines": (plan([feature({"type": "LineString", "coordinates": [[0, 0], [1, 1]]})]).encode(),
                   "no Polygon or MultiPolygon room"),
    "no geometry": (plan([{"type": "Feature", "properties": {}}]).encode(), "feature 0 has no geometry"),
    "short ring": (plan([feature({"type": "Polygon", "coordinates": [[[0, 0], [1, 1]]]})]).encode(),
                   "'Polygon' geometry is not valid GeoJSON"),
    "coordinates not numbers": (plan([feature({"type": "Polygon", "coordinates": [["a", "b", "c", "d"]]})]).encode(),
                                "geometry is not valid GeoJSON"),
    "unknown geometry type": (plan([feature({"type": "Blob", "coordinates": []})]).encode(), "'Blob' geometry"),
    "properties not an object": (plan([feature(properties=[1, 2])]).encode(), "properties must be an object"),
    "score not a number": (plan([feature(properties={"score": "high"})]).encode(), "score 'high' is not a number"),
    "unknown units": (plan(units="furlong").encode(), "unknown plan units 'furlong'"),
    "units not a string": (plan(units=[1, 2]).encode(), "unknown plan units"),
    "transform not an object": (plan(transform="identity").encode(), "frinet.transform is not a valid image transform"),
    "transform missing keys": (plan(transform={"width": 256}).encode(), "frinet.transform is not a valid"),
    "transform zero scale": (plan(transform={"width": 256, "height": 256, "scale_x": 0, "scale_y": 0, "offset_x": 0,
                                             "offset_y": 0}).encode(), "non-finite or non-positive values"),
}


@pytest.mark.parametrize("fmt", ["dxf", "svg", "geojson"])
@pytest.mark.parametrize("case", sorted(PLANS))
def test_malformed_plan(refused, tmp_path, fmt, case):
    content, reason = PLANS[case]
    source = tmp_path / "plan.json"
    source.write_bytes(content)
    refused(1, ["export", source, "-f", fmt, "--out", tmp_path / f"out.{fmt}", "--out-units", "ft"],
            f"error: {source}: ", reason)


def test_plan_folder_missing_and_through_a_file(refused, tmp_path):
    folder = tmp_path / "plan.geojson"
    folder.mkdir()
    refused(1, ["export", folder, "-f", "dxf", "--out", tmp_path / "out.dxf"], "plan is a folder, not a file")
    refused(1, ["export", tmp_path / "absent.geojson", "-f", "dxf", "--out", tmp_path / "out.dxf"],
            "plan does not exist")
    (tmp_path / "notes.txt").write_text("a file")
    refused(1, ["export", tmp_path / "notes.txt" / "plan.geojson", "-f", "svg", "--out", tmp_path / "o.svg"],
            "a folder in its path is a file")


def test_non_utf8_plan_name(refused, tmp_path):
    import os

    source = os.fsdecode(os.fsencode(tmp_path) + b"/plan\xff.geojson")
    with open(source, "w") as handle:
        handle.write("not json")
    line = refused(1, ["export", source, "-f", "dxf", "--out", tmp_path / "out.dxf"], "plan\\xff.geojson: ")
    assert line.isprintable()


def test_unknown_format_and_units_are_usage_errors(refused, plan_file, tmp_path):
    refused(2, ["export", plan_file, "-f", "docx", "--out", tmp_path / "out.docx"], "docx")
    refused(2, ["export", plan_file, "-f", "dxf", "--out-units", "yd", "--out", tmp_path / "out.dxf"],
            "--out-units must be one of m, cm, mm, ft, in")
