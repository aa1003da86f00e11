#!/usr/bin/env bash
# Install frinet into ./.venv on a fresh Debian/Ubuntu machine: system libraries open3d needs, then the
# package with its dev extra. Safe to re-run; does nothing that is already done.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

# open3d-cpu's pybind links these; headless machines often lack them.
need=()
for lib in libusb-1.0.so.0:libusb-1.0-0 libGL.so.1:libgl1 libEGL.so.1:libegl1 libX11.so.6:libx11-6 libgomp.so.1:libgomp1; do
  so=${lib%%:*}; pkg=${lib##*:}
  ldconfig -p 2>/dev/null | grep -q "$so" || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "installing system libraries: ${need[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
# torch/torchvision first, as a matched pair; FRINET_TORCH overrides (e.g. a CUDA index or a pinned pair).
"$VENV/bin/python" -m pip install -q ${FRINET_TORCH:-torch torchvision} 2>&1 | grep -v "^WARNING: Location" || true
"$VENV/bin/python" -m pip install -q -e '.[dev]' 2>&1 | grep -v "^WARNING: Location" || true
"$VENV/bin/python" -c "import torch, torchvision, open3d, frinet_cli" \
  || { echo "error: frinet did not install cleanly (see messages above)" >&2; exit 1; }
touch "$VENV/.installed"
