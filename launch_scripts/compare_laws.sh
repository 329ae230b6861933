#!/usr/bin/env bash
# Simulate passive (PHEMs), fuzzy3 (SHEMs, Table 1) and fuzzy9 (improved SHEMs, Table 2) on the
# default scenario and print the paper's Table 3 layout; plots go to OUT (default runs/compare).
# Usage: compare_laws.sh [--duration S] [--out DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration=""
out="$root/runs/compare"
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n 2,4p "$0"; exit 0 ;;
    *) echo "compare_laws.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
"$root/launch_scripts/setup.sh"
bin="$root/.venv/bin"
mkdir -p "$out"
logs=()
for law in passive fuzzy3 fuzzy9; do
  "$bin/shems-sim" --law "$law" --quiet ${duration:+--duration "$duration"} --out "$out/$law.mcap" >/dev/null
  logs+=("$out/$law.mcap")
done
"$bin/shems-rms" "${logs[@]}" --plot "$out"
