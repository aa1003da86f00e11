import json
import subprocess
import sys

import ezdxf
import numpy as np
import pytest
from shapely import Polygon, box

from frinet_cli.core import ImageTransform
from frinet_cli.pointcloud.preprocess import PreprocessResult


def frinet(*args, cwd=None):
    command = [sys.executable, "-m", "frinet_cli.cli", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def npz(tmp_path):
    # A plain floor: no wall for the fitting to snap the hand-set model's rectangle to (and quick to search).
    density = np.zeros((256, 256), np.float32)
    density[30:220, 30:220] = 0.3
    transform = ImageTransform.fit((10.0, 20.0), (22.0, 30.0), 256, yaw=0.2)
    result = PreprocessResult(density, np.zeros((256, 256), np.float32), transform, {"file": "x.ply"})
    return result.save(tmp_path / "scan.frinet.npz"), transform


def test_predict_writes_metric_dxf_geojson_and_preview(npz, rectangle_checkpoint, rect_px, tmp_path):
    path, transform = npz
    outs = [tmp_path / "plan.dxf", tmp_path / "plan.geojson", tmp_path / "plan.svg"]
    args = ["predict", path, "--checkpoint", rectangle_checkpoint, "--preview", tmp_path / "p.png"]
    for out in outs:
        args += ["--out", out]
    result = frinet(*args)
    assert result.returncode == 0, result.stderr
    expected = Polygon(transform.pixel_to_world(np.asarray(box(*rect_px).exterior.coords)))
    plan = json.loads((tmp_path / "plan.geojson").read_text())
    rooms = [f for f in plan["features"] if f["properties"].get("kind") not in ("wall", "door", "window")]
    assert plan["frinet"]["units"] == "m" and len(rooms) == 1
    assert {f["properties"]["kind"] for f in plan["features"] if f not in rooms} == {"wall"}
    room = Polygon(rooms[0]["geometry"]["coordinates"][0])
    assert room.symmetric_difference(expected).area < 1e-6
    corners = np.array([[-0.5, -0.5], [255.5, -0.5], [255.5, 255.5], [-0.5, 255.5]])
    scan_extent = Polygon(transform.pixel_to_world(corners))
    assert room.within(scan_extent)
    doc = ezdxf.readfile(tmp_path / "plan.dxf")
    assert doc.header["$INSUNITS"] == 6 and not doc.audit().has_errors
    (outline,) = doc.modelspace().query("LWPOLYLINE[layer=='A-AREA']")
    assert Polygon([v[:2] for v in outline.vertices()]).symmetric_difference(expected).area < 1e-6
    assert (tmp_path / "p.png").stat().st_size > 0 and (tmp_path / "plan.svg").stat().st_size > 0


def test_predict_without_input_uses_the_one_npz_here(npz, rectangle_checkpoint, tmp_path):
    result = frinet("predict", "--checkpoint", rectangle_checkpoint, "--out", "plan.geojson", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "scan.frinet.npz" in result.stderr and (tmp_path / "plan.geojson").exists()
    (tmp_path / "other.frinet.npz").write_bytes(npz[0].read_bytes())
    result = frinet("predict", "--checkpoint", rectangle_checkpoint, "--out", "p2.geojson", cwd=tmp_path)
    assert result.returncode == 2 and "2 .frinet.npz files" in result.stderr


def test_predict_batch_lists_failures(npz, rectangle_checkpoint, tmp_path):
    (tmp_path / "broken.frinet.npz").write_bytes(b"garbage")
    result = frinet("predict", tmp_path, "--out-dir", tmp_path / "plans", "--formats", "geojson,dxf",
                    "--checkpoint", rectangle_checkpoint)
    assert result.returncode == 1
    assert (tmp_path / "plans" / "scan.geojson").exists() and (tmp_path / "plans" / "scan.dxf").exists()
    assert "broken.frinet.npz" in result.stderr and not (tmp_path / "plans" / "broken.geojson").exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--out", "plan.docx"], "unknown output extension"),
        (["--out", "missing/plan.dxf"], "does not exist"),
    ],
)
def test_predict_bad_outputs(npz, rectangle_checkpoint, tmp_path, extra, message):
    result = frinet("predict", npz[0], "--checkpoint", rectangle_checkpoint, *extra, cwd=tmp_path)
    assert result.returncode == 1 and message in result.stderr and "Traceback" not in result.stderr
    assert not any(p.suffix in (".docx", ".dxf") for p in tmp_path.rglob("*"))


def test_predict_refuses_hostile_checkpoint(npz, tmp_path):
    import pickle

    class Evil:
        def __reduce__(self):
            return (print, ("pwned",))

    hostile = tmp_path / "evil.pt"
    hostile.write_bytes(pickle.dumps({"model": Evil()}))
    result = frinet("predict", npz[0], "--checkpoint", hostile, "--out", tmp_path / "p.geojson")
    assert result.returncode == 1 and "pwned" not in result.stdout + result.stderr
    assert not (tmp_path / "p.geojson").exists()


def test_png_input_needs_metres_per_pixel(rectangle_checkpoint, tmp_path):
    from PIL import Image

    Image.fromarray((np.random.default_rng(1).random((256, 256)) * 255).astype(np.uint8)).save(tmp_path / "d.png")
    density = tmp_path / "d.png"
    result = frinet("predict", density, "--checkpoint", rectangle_checkpoint, "--out", tmp_path / "p.geojson")
    assert result.returncode == 2 and "--metres-per-pixel" in result.stderr
    result = frinet("predict", tmp_path / "d.png", "--checkpoint", rectangle_checkpoint, "--metres-per-pixel", "0.05",
                    "--out", tmp_path / "p.geojson")
    assert result.returncode == 0, result.stderr
    area = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["properties"]["area_m2"]
    assert area == pytest.approx(140 * 90 * 0.05**2, rel=1e-6)
