#!/usr/bin/env bash
# The bundled example end to end: scan -> preprocess -> predict (bundled model) -> DXF/SVG/GeoJSON/IFC/PDF/PNG
# -> evaluate against the exact ground truth. Outputs go to $DEMO_OUT (default demo-out/).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${VENV:-.venv}/bin
OUT=${DEMO_OUT:-demo-out}
mkdir -p "$OUT/predictions"

echo "== 1. preprocess: examples/scan.ply -> density + wall-height image"
"$BIN/frinet" preprocess examples/scan.ply --out "$OUT/scan.frinet.npz" --preview "$OUT/scan-preprocessed.png"

echo "== 2. predict: rooms in metres with the bundled model"
"$BIN/frinet" predict "$OUT/scan.frinet.npz" --out "$OUT/plan.dxf" --out "$OUT/plan.svg" \
  --out "$OUT/plan.geojson" --out "$OUT/plan.ifc" --out "$OUT/plan.pdf" --preview "$OUT/plan.png"

echo "== 2b. doors, windows and dimensions, measured in the scan: the DXF opens cleanly with ezdxf.recover"
"$BIN/python" - "$OUT/plan.dxf" "$OUT/plan.geojson" <<'PY'
import json, sys
from collections import Counter
from ezdxf import recover
doc, auditor = recover.readfile(sys.argv[1])
layers = Counter(entity.dxf.layer for entity in doc.modelspace())
features = json.load(open(sys.argv[2], encoding="utf-8"))["features"]
kinds = Counter(f["properties"]["kind"] for f in features if f["geometry"]["type"] == "LineString")
walls = sum(1 for f in features if f["properties"].get("kind") == "wall")
print(f"ezdxf.recover: {len(auditor.errors)} errors; entities on A-WALL {layers['A-WALL']}, A-DOOR {layers['A-DOOR']}, "
      f"A-GLAZ {layers['A-GLAZ']}, A-ANNO-DIMS {layers['A-ANNO-DIMS']}; plan.geojson: {walls} walls, "
      f"{kinds['door']} doors, {kinds['window']} windows")
sys.exit(1 if auditor.has_errors else 0)
PY

echo "== 2c. the IFC model passes ifcopenshell.validate and has a solid for every wall, space, door and window"
"$BIN/python" - "$OUT/plan.ifc" <<'PY'
import sys
import ifcopenshell, ifcopenshell.geom, ifcopenshell.validate
model = ifcopenshell.open(sys.argv[1])
logger = ifcopenshell.validate.json_logger()
ifcopenshell.validate.validate(model, logger)
settings = ifcopenshell.geom.settings()
kinds = ("IfcWall", "IfcSpace", "IfcDoor", "IfcWindow")
solids = {k: sum(bool(ifcopenshell.geom.create_shape(settings, e).geometry.faces) for e in model.by_type(k)) for k in kinds}
print(f"ifcopenshell.validate: {len(logger.statements)} problems; " + ", ".join(
    f"{k} {solids[k]}/{len(model.by_type(k))} solids" for k in kinds))
sys.exit(1 if logger.statements or any(solids[k] != len(model.by_type(k)) for k in kinds) else 0)
PY

echo "== 3. evaluate against the ground truth (examples/dataset, RoomFormer metrics)"
cp "$OUT/plan.geojson" "$OUT/predictions/00000.geojson"
"$BIN/frinet" evaluate --dataset synthetic --data-root examples/dataset --split test \
  --predictions "$OUT/predictions" --json "$OUT/scores.json" --report "$OUT/report"

echo "== 4. export: the ground-truth plan as DXF, for comparison in a CAD viewer"
"$BIN/frinet" export examples/plan.geojson --format dxf --out "$OUT/ground-truth.dxf"

echo "demo outputs in $OUT/: plan.dxf plan.svg plan.geojson plan.ifc plan.pdf plan.png (walls, rooms, doors, windows," \
  "dimensions)" \
  "scores.json report/index.html"
