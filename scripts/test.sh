#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the whole test suite: unit, real XFOIL/AVL/DART, browser.
# Each stage prints when it ended, so a slow CI log says where the time went.
set -euo pipefail
cd "$(dirname "$0")/.."
WINGSTUDIO_SETUP_REQUIRE_SYSTEM=1 bash scripts/setup.sh
echo "test.sh: set-up done after ${SECONDS} s"
export WINGSTUDIO_CACHE_DIR="${WINGSTUDIO_CACHE_DIR:-$(mktemp -d -t wingstudio-cache.XXXXXX)}"
PYTHON=.venv/bin/python bash scripts/typecheck.sh
echo "test.sh: type check done after ${SECONDS} s"
# pytest under a runner that kills what the suite leaves running and gives up on a pytest that
# hangs after its session (scripts/run_tests.py says why)
exec .venv/bin/python scripts/run_tests.py "$@"
