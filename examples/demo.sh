#!/usr/bin/env bash
# The bundled example end to end: scan -> preprocess -> predict (bundled model) -> DXF/SVG/GeoJSON/PNG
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
  --out "$OUT/plan.geojson" --preview "$OUT/plan.png"

echo "== 2b. doors, windows and dimensions, measured in the scan: the DXF opens cleanly with ezdxf.recover"
"$BIN/python" - "$OUT/plan.dxf" "$OUT/plan.geojson" <<'PY'
import json, sys
from collections import Counter
from ezdxf import recover
doc, auditor = recover.readfile(sys.argv[1])
layers = Counter(entity.dxf.layer for entity in doc.modelspace())
features = json.load(open(sys.argv[2], encoding="utf-8"))["features"]
kinds = Counter(f["properties"]["kind"] for f in features if f["geometry"]["type"] == "LineString")
print(f"ezdxf.recover: {len(auditor.errors)} errors; entities on DOORS {layers['DOORS']}, WINDOWS {layers['WINDOWS']}, "
      f"DIMENSIONS {layers['DIMENSIONS']}; plan.geojson: {kinds['door']} doors, {kinds['window']} windows")
sys.exit(1 if auditor.has_errors else 0)
PY

echo "== 3. evaluate against the ground truth (examples/dataset, RoomFormer metrics)"
cp "$OUT/plan.geojson" "$OUT/predictions/00000.geojson"
"$BIN/frinet" evaluate --dataset synthetic --data-root examples/dataset --split test \
  --predictions "$OUT/predictions" --json "$OUT/scores.json" --report "$OUT/report"

echo "== 4. export: the ground-truth plan as DXF, for comparison in a CAD viewer"
"$BIN/frinet" export examples/plan.geojson --format dxf --out "$OUT/ground-truth.dxf"

echo "demo outputs in $OUT/: plan.dxf plan.svg plan.geojson plan.png (rooms, doors, windows, dimensions)" \
  "scores.json report/index.html"
