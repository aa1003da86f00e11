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

echo "== 3. evaluate against the ground truth (examples/dataset, RoomFormer metrics)"
cp "$OUT/plan.geojson" "$OUT/predictions/00000.geojson"
"$BIN/frinet" evaluate --dataset synthetic --data-root examples/dataset --split test \
  --predictions "$OUT/predictions" --json "$OUT/scores.json" --report "$OUT/report"

echo "== 4. export: the ground-truth plan as DXF, for comparison in a CAD viewer"
"$BIN/frinet" export examples/plan.geojson --format dxf --out "$OUT/ground-truth.dxf"

echo "demo outputs in $OUT/: plan.dxf plan.svg plan.geojson plan.png scores.json report/index.html"
