#!/usr/bin/env bash
# Creates validation/rocketpy/.venv and installs RocketPy into it (not a dependency
# of the rts build or test command). Run from anywhere:
#   bash validation/rocketpy/setup.sh
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PYTHON="${PYTHON:-python3}"
if [ ! -x "$HERE/.venv/bin/python" ]; then
  "$PYTHON" -m venv "$HERE/.venv"
fi
"$HERE/.venv/bin/python" -m pip install --upgrade pip >/dev/null
# Pinned: the version the numbers in README.md were measured with.
"$HERE/.venv/bin/python" -m pip install "rocketpy==1.13.0"
"$HERE/.venv/bin/python" -c "from importlib.metadata import version; print('rocketpy', version('rocketpy'))"
