#!/usr/bin/env bash
# Write the findings report runs/findings/FINDINGS.md with its figures (one to two minutes on two cores):
# Table 3 of the default scenario against the paper's, the spectral prediction per constant damping,
# the bands where mount damping helps or hurts, the law diagnostics and a study over road class, speed,
# rpm and the fuzzy input scales, a sweep of those scales. Prints the main finding (two sentences).
# --snapshot: the full report, then its FINDINGS.md, figures and findings.json (as numbers.json) copied to
# docs/findings/, the snapshot the README quotes.
# Usage: findings.sh [--quick] [--out DIR] [--params FILE] | findings.sh --snapshot
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for arg in "$@"; do
  case "$arg" in
    -h|--help) sed -n 2,8p "$0"; exit 0 ;;
  esac
done
"$root/launch_scripts/setup.sh"
cd "$root"
if [ "${1:-}" = "--snapshot" ]; then
  [ $# -eq 1 ] || { echo "findings.sh: error: --snapshot takes no other option" >&2; exit 2; }
  out="$root/runs/findings"
  "$root/.venv/bin/shems-report" --out "$out"
  cp "$out/FINDINGS.md" "$out"/*.png "$root/docs/findings/"
  cp "$out/findings.json" "$root/docs/findings/numbers.json"
  echo "findings.sh: snapshot in docs/findings/ (README's 'What we found' quotes its summary: update it)" >&2
  exit 0
fi
exec "$root/.venv/bin/shems-report" "$@"
