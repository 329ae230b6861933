#!/usr/bin/env bash
# Create .venv in the repository and install shems with the ROS 2 (Jazzy wheels), test, plot, study-dask and live
# extras, and put the venv's ament index on AMENT_PREFIX_PATH in its activate script. Where npm is, install the
# Foxglove test client's pinned packages (tests/foxglove_client, from its package-lock.json).
# Idempotent: a second run only re-checks the editable install (fast).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
stamp="$venv/.shems-installed"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if [ ! -f "$stamp" ] || [ "$root/pyproject.toml" -nt "$stamp" ]; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -e "$root[ros,test,plot,study-dask,live]"
  touch "$stamp"
fi
# `source .venv/bin/activate` also makes the venv's ament index discoverable (see ros_env.sh)
grep -q "shems: ament index" "$venv/bin/activate" || cat >> "$venv/bin/activate" <<'ACTIVATE'
# shems: ament index of the venv (share/ament_index, from the ROS wheels) for `ros2 interface` / `ros2 pkg`
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
ACTIVATE
# the Node.js client of the Foxglove bridge's tests (@foxglove/ws-protocol and ws, as locked)
client="$root/tests/foxglove_client"
if command -v npm >/dev/null && { [ ! -f "$client/node_modules/.package-lock.json" ] || [ "$client/package-lock.json" -nt "$client/node_modules/.package-lock.json" ]; }; then
  (cd "$client" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
