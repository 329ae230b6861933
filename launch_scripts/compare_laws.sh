#!/usr/bin/env bash
# Run fuzzy3 (SHEMs[11], Table 1), fuzzy9 (improved SHEMs, Table 2) and passive (PHEMs) on the default
# scenario, distributed (three ROS 2 processes per law, lockstep), print the paper's Table 3 layout
# (Table 1, Table 2, Decrease (%), then passive and the decreases against it) with the law diagnostics,
# and write the plots and table3.txt / table3.json to OUT (default runs/compare). --batch runs the
# in-process simulator instead; --window S sets the time-history plot window (default 1 s);
# --strict fails on a run that was interrupted or had fail-safe steps.
# Usage: compare_laws.sh [--duration S] [--out DIR] [--batch] [--window S] [--strict]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration=10.0
out="$root/runs/compare"
batch=0
rms_options=()
die() { echo "compare_laws.sh: error: $*" >&2; exit 2; }
need_value() { [ $# -ge 2 ] || die "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --duration|--out|--window) need_value "$@" ;;&
    --duration) duration="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --batch) batch=1; shift ;;
    --window) rms_options+=(--window "$2"); shift 2 ;;
    --strict) rms_options+=(--strict); shift ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "compare_laws.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ ! -e "$out" ] || [ -d "$out" ] || die "--out: '$out' is not a directory"
"$root/launch_scripts/setup.sh"
bin="$root/.venv/bin"
mkdir -p "$out"
logs=()
for law in fuzzy3 fuzzy9 passive; do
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
"$bin/shems-rms" "${logs[@]}" "${rms_options[@]}" --json > "$out/table3.json"
"$bin/shems-rms" "${logs[@]}" "${rms_options[@]}" --diagnostics --plot "$out" | tee -p "$out/table3.txt"
