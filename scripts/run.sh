#!/usr/bin/env bash
# Set up (scripts/setup.sh) and start WingStudio on a bundled sample model (default: the glider).
# Extra arguments go to the command, e.g.:  bash scripts/run.sh sample_models/plane/plane.urdf
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
model=${1:-sample_models/glider/glider.urdf}
.venv/bin/wingstudio info "$model"
exec .venv/bin/wingstudio check "$model"
