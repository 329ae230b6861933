#!/usr/bin/env bash
# Write the findings report runs/findings/FINDINGS.md with its figures (one to two minutes on two cores):
# Table 3 of the default scenario against the paper's, the spectral prediction per constant damping,
# the bands where mount damping helps or hurts, the law diagnostics and a study over road class, speed,
# rpm and the fuzzy input scales, a sweep of those scales. Prints the main finding (two sentences).
# Usage: findings.sh [--quick] [--out DIR] [--params FILE]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for arg in "$@"; do
  case "$arg" in
    -h|--help) sed -n 2,6p "$0"; exit 0 ;;
  esac
done
"$root/launch_scripts/setup.sh"
cd "$root"
exec "$root/.venv/bin/shems-report" "$@"
