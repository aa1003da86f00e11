"""The two real scans of one room (``--scans DIR``): fitted plans, their previews side by side, and how
well the two plans agree once the second scan is registered onto the first.

    python scripts/realscans.py [--scans DIR] [--checkpoint C] [--preview docs/realscans-fitted.png]

Registration: each scan's points between 0.3 m and 2.4 m above its floor (walls and furniture, not the
floor and ceiling, which let a scan slide along them) are counted on a 4 cm grid; the second grid, turned
in 1-degree steps, is cross-correlated with the first (FFT), and the best turn and shift start Open3D's
point-to-plane ICP on 5 cm voxels. The fitted rooms of the second scan are moved by that transform and
compared with the first scan's: areas, the sides of their minimum rotated rectangles, and their IoU.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import shapely
from PIL import Image
from scipy.signal import fftconvolve

from frinet_cli.inference.pipeline import PredictOptions, predict_file
from frinet_cli.pointcloud.io import read_points

ROOT = Path(__file__).resolve().parents[1]
GRID_M, GRID_CELLS = 0.04, 500


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=Path, default=ROOT.parent / "shared" / "realscans")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--preview", type=Path, default=None, help="write both previews side by side here")
    args = parser.parse_args()
    scans = sorted(args.scans.glob("pcl_room_scan*.pcd"))
    if len(scans) != 2:
        raise SystemExit(f"expected the two pcl_room_scan*.pcd files in {args.scans}")
    options = PredictOptions(checkpoint=args.checkpoint, device="cpu")
    rooms, previews = [], []
    with tempfile.TemporaryDirectory() as folder:
        for scan in scans:
            preview = Path(folder) / f"{scan.stem}.png"
            result = predict_file(scan, [], preview, options)
            plan = result.prediction.floorplan
            rooms.append([room.polygon for room in plan.rooms])
            previews.append(Image.open(preview).convert("RGB"))
            for room in plan.rooms:
                sides = _sides(room.polygon)
                print(f"{scan.name}: {room.label} {room.area_m2:.1f} m², {sides[0]:.2f} x {sides[1]:.2f} m, "
                      f"source {room.source}, support {room.support:.2f}")
            for warning in result.warnings:
                print(f"{scan.name}: warning: {warning}")
    if args.preview is not None:
        width = sum(p.width for p in previews)
        sheet = Image.new("RGB", (width, max(p.height for p in previews)))
        x = 0
        for preview in previews:
            sheet.paste(preview, (x, 0))
            x += preview.width
        args.preview.parent.mkdir(parents=True, exist_ok=True)
        sheet.save(args.preview)
        print(f"wrote {args.preview}")

    first, second = (read_points(scan)[0] for scan in scans)
    transform, fitness, rmse = register(second, first)
    moved = [shapely.transform(room, lambda xy: xy @ transform[:2, :2].T + transform[:2, 3]) for room in rooms[1]]
    a, b = shapely.union_all(rooms[0]), shapely.union_all(moved)
    iou = a.intersection(b).area / a.union(b).area if not a.union(b).is_empty else 0.0
    turn = np.degrees(np.arctan2(transform[1, 0], transform[0, 0]))
    print(f"registration of {scans[1].name} onto {scans[0].name}: turn {turn:.1f}°, shift "
          f"({transform[0, 3]:.2f}, {transform[1, 3]:.2f}) m, ICP fitness {fitness:.2f}, rmse {100 * rmse:.1f} cm")
    print(f"fitted rooms: IoU {iou:.3f} ({a.area:.1f} and {b.area:.1f} m²)")


def register(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The 4x4 rigid transform (a turn about z and a shift) taking ``source`` onto ``target``."""
    import open3d as o3d

    grid = _grid(target, 0.0)
    best = None
    for degrees in np.arange(0.0, 360.0, 1.0):
        other = _grid(source, np.radians(degrees))
        correlation = fftconvolve(grid - grid.mean(), (other - other.mean())[::-1, ::-1], mode="same")
        peak = np.unravel_index(int(correlation.argmax()), correlation.shape)
        if best is None or correlation[peak] > best[0]:
            best = (correlation[peak], degrees, peak)
    _, degrees, (row, col) = best
    turn = np.radians(degrees)
    initial = np.eye(4)
    initial[:2, :2] = [[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]]
    initial[:2, 3] = (np.array([col, row]) - GRID_CELLS // 2) * GRID_M

    def cloud(points):
        c = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64))).voxel_down_sample(0.05)
        c.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.2, max_nn=30))
        return c

    src, dst = cloud(source), cloud(target)
    transform = initial
    for threshold in (0.3, 0.1, 0.05):
        transform = o3d.pipelines.registration.registration_icp(
            src, dst, threshold, transform, o3d.pipelines.registration.TransformationEstimationPointToPlane()
        ).transformation
    check = o3d.pipelines.registration.evaluate_registration(src, dst, 0.08, transform)
    return np.asarray(transform), float(check.fitness), float(check.inlier_rmse)


def _grid(points: np.ndarray, turn: float) -> np.ndarray:
    floor = np.percentile(points[:, 2], 2)
    tall = points[(points[:, 2] > floor + 0.3) & (points[:, 2] < floor + 2.4), :2]
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    cells = np.floor(tall @ rotation.T / GRID_M).astype(int) + GRID_CELLS // 2
    ok = ((cells >= 0) & (cells < GRID_CELLS)).all(axis=1)
    counts = np.zeros((GRID_CELLS, GRID_CELLS))
    np.add.at(counts, (cells[ok, 1], cells[ok, 0]), 1)
    return np.log1p(counts)


def _sides(polygon) -> tuple[float, float]:
    ring = np.asarray(polygon.minimum_rotated_rectangle.exterior.coords)
    lengths = sorted(np.linalg.norm(np.diff(ring[:3], axis=0), axis=1), reverse=True)
    return float(lengths[0]), float(lengths[1])


if __name__ == "__main__":
    main()
