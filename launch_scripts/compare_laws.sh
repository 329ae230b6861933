#!/usr/bin/env bash
# Run passive (PHEMs), fuzzy3 (SHEMs, Table 1) and fuzzy9 (improved SHEMs, Table 2) on the default
# scenario, distributed (three ROS 2 processes per law, lockstep), print the paper's Table 3 layout
# and write the plots to OUT (default runs/compare). --batch runs the in-process simulator instead.
# Usage: compare_laws.sh [--duration S] [--out DIR] [--batch]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration=10.0
out="$root/runs/compare"
batch=0
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --batch) batch=1; shift ;;
    -h|--help) sed -n 2,6p "$0"; exit 0 ;;
    *) echo "compare_laws.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
"$root/launch_scripts/setup.sh"
bin="$root/.venv/bin"
mkdir -p "$out"
logs=()
for law in passive fuzzy3 fuzzy9; do
  if [ "$batch" -eq 1 ]; then
    log="$out/${law}_batch.mcap"
    "$bin/shems-sim" --law "$law" --quiet --duration "$duration" --out "$log" >/dev/null
  else
    log="$out/${law}_lockstep.mcap"
    echo "compare_laws.sh: $law ($duration s, distributed lockstep)" >&2
    "$root/launch_scripts/run_distributed.sh" --law "$law" --duration "$duration" --out "$out" >/dev/null
  fi
  logs+=("$log")
done
"$bin/shems-rms" "${logs[@]}" --plot "$out"
