#!/usr/bin/env bash
# The bundled example end to end. Grows with the project: each stage runs once its command exists.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${VENV:-.venv}/bin
OUT=${DEMO_OUT:-demo-out}
mkdir -p "$OUT"
"$BIN/frinet" export examples/plan.geojson --format dxf --out "$OUT/plan.dxf"
"$BIN/frinet" export examples/plan.geojson --format svg --out "$OUT/plan.svg"
"$BIN/frinet" export examples/plan.geojson --format geojson --out "$OUT/plan.geojson"
echo "demo outputs in $OUT/"
