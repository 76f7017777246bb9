#!/usr/bin/env bash
# One-time set-up on a Debian machine: the system programs the tests and the studio use (XFOIL,
# Chromium, a virtual X server), then a virtual environment in .venv with WingStudio installed.
# Safe to run again: it installs only what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(xfoil xvfb xauth chromium fonts-dejavu-core)
need_apt=()
command -v xfoil >/dev/null || need_apt+=(xfoil)
command -v Xvfb >/dev/null || need_apt+=(xvfb xauth)
command -v chromium >/dev/null || need_apt+=(chromium fonts-dejavu-core)
if ((${#need_apt[@]})); then
  if [ "$(id -u)" -eq 0 ]; then
    echo "setup: installing Debian packages: ${need_apt[*]}"
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y "${need_apt[@]}"
  else
    echo "setup: missing Debian packages: ${need_apt[*]}" >&2
    echo "setup: not root, so they were not installed. Run as root, or:" >&2
    echo "         sudo apt-get update && sudo apt-get install -y ${APT_PACKAGES[*]}" >&2
    echo "setup: the studio still runs without XFOIL (approximate coefficients, labelled so);" >&2
    echo "       the test suite needs all of them." >&2
    [ "${WINGSTUDIO_SETUP_REQUIRE_SYSTEM:-0}" = 1 ] && exit 1
  fi
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($PY --version)"
  "$PY" -m venv .venv
fi
stamp=.venv/.wingstudio-installed
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: installing Python packages into .venv"
  .venv/bin/python -m pip install --quiet --upgrade pip
  # WINGSTUDIO_SETUP_COMPILE=0 (scripts/test.sh): pip does not compile the packages' bytecode;
  # Python writes it as each module is first imported (unless PYTHONDONTWRITEBYTECODE is set)
  compile=()
  [ "${WINGSTUDIO_SETUP_COMPILE:-1}" = 0 ] && compile=(--no-compile)
  .venv/bin/python -m pip install --quiet "${compile[@]}" -e '.[test]'
  echo "$want" > "$stamp"
fi
