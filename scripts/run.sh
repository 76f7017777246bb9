#!/usr/bin/env bash
# Set up (scripts/setup.sh) and open WingStudio in the browser on a bundled sample model.
#   bash scripts/run.sh                                  # the sample glider
#   bash scripts/run.sh sample_models/plane/plane.urdf   # another model
# Then open http://127.0.0.1:8080 (set WINGSTUDIO_PORT to change the port). Ctrl-C stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
model=${1:-sample_models/glider/glider.urdf}
.venv/bin/wingstudio check "$model" || true
exec .venv/bin/wingstudio serve "$model" --port "${WINGSTUDIO_PORT:-8080}"
