#!/usr/bin/env bash
# Set up if needed, then lint (ruff), check the formatting (ruff format), type-check (mypy, the packages
# listed in pyproject.toml) and run the test suite (extra arguments go to pytest). Stops at the first failure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/launch_scripts/setup.sh"
cd "$root"
bin="$root/.venv/bin"
"$bin/ruff" check .
"$bin/ruff" format --check .
"$bin/mypy"
exec "$bin/python" -m pytest "$@"
