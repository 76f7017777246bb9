#!/usr/bin/env bash
# Set up (scripts/setup.sh), lint (ruff), type-check (mypy) and run the whole test suite: unit,
# real XFOIL/AVL/DART, browser, the docstrings' examples, the layer order. The tests run on every
# core (pytest-xdist; `-n 0` among the arguments runs them in one process) and the 25 slowest are
# listed. Each stage prints when it ended, and the last line the whole run's wall time, so a slow
# CI log says where the time went.
set -euo pipefail
cd "$(dirname "$0")/.."
# Python's bytecode: written as modules are first imported, whatever PYTHONDONTWRITEBYTECODE
# says (this machine sets it). The suite starts hundreds of Python processes (studio servers,
# their workers, AVL workers, exports killed on purpose), and with it set each compiled every
# module it imports again; so the set-up skips pip's compiling of all 15,000 installed files
# (about 45 s of one core) and the run compiles the 2,000 it imports once (about 5 s), into
# .venv and the checkout's __pycache__ folders (ignored by git).
unset PYTHONDONTWRITEBYTECODE
WINGSTUDIO_SETUP_REQUIRE_SYSTEM=1 WINGSTUDIO_SETUP_COMPILE=0 bash scripts/setup.sh
echo "test.sh: set-up done after ${SECONDS} s"
export WINGSTUDIO_CACHE_DIR="${WINGSTUDIO_CACHE_DIR:-$(mktemp -d -t wingstudio-cache.XXXXXX)}"
.venv/bin/ruff check wingstudio tests examples benchmarks scripts
echo "test.sh: lint done after ${SECONDS} s"
# the compiled simulator's cache, written on the core the type check leaves free
# (scripts/warm_kernels.py says why)
.venv/bin/python scripts/warm_kernels.py &
warm=$!
trap 'kill "${warm}" 2>/dev/null || true' EXIT   # a failed type check or a ^C takes it along
PYTHON=.venv/bin/python bash scripts/typecheck.sh
echo "test.sh: type check done after ${SECONDS} s"
wait "${warm}" || echo "test.sh: warm_kernels.py failed; each test process compiles what it flies"
echo "test.sh: compiled code cached after ${SECONDS} s"
# pytest under a runner that kills what the suite leaves running and gives up on a pytest that
# hangs after its session (scripts/run_tests.py says why)
status=0
.venv/bin/python scripts/run_tests.py -n auto --dist loadgroup --durations=25 "$@" || status=$?
echo "test.sh: tests done after ${SECONDS} s (set-up, lint, type check and tests), status ${status}"
exit "${status}"
