#!/usr/bin/env bash
# Reproduces the findings report's section "Can the paper's Table 3 be reproduced?" (issue 18): fits the declared
# uncertain car (shems_plant/plausible.yaml) to the paper's Table 1 row with the rotational figures unweighted
# (the choice the fit prefers) and with ISO 2631-1's We (the default, for comparison), and unweighted again with the
# isotropic left/right track coherence (road.track_coherence) instead of independent tracks; checks every fit in the
# time domain on held-out seeds, predicts Table 2, searches the largest decrease in the box, and writes
#   runs/calibration/{none,We,isotropic}/calibrated_car.yaml, calibration.json (each fit), runs/calibration/SECTION.md, and the
#   snapshot the findings report renders: runs/calibration/calibration.json + calibrated_car.yaml (copy both to
#   docs/findings/ to update the committed snapshot).
# Usage: launch_scripts/calibrate.sh [--workers N] [--scheduler tcp://HOST:PORT]
# Time: 5.7 min wall on 2026-12-22 at commit a0b01cc on the quiet 2-core machine (23.4 min at 49dc0e4 while three
# other jobs shared it, load ~5);
# see the section's header.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/shems-study ] || bash launch_scripts/setup.sh
out=runs/calibration
start=$(date +%s)
stamp=$(mktemp); trap 'rm -f "$stamp"' EXIT
# one fit into $out/DIR; its exit 1 is "no fit within the tolerance" (the best found is written all the same), so
# the script goes on only on 0, or on 1 with a calibration.json the fit has just written: a bad option (2), Ctrl-C
# (130) or a failure that wrote nothing stops it before SECTION.md is made of an earlier run's files
fit() {
  local dir="$out/$1" code=0
  shift
  .venv/bin/shems-study calibrate --out "$dir" "$@" || code=$?
  if [ "$code" -gt 1 ] || ! [ "$dir/calibration.json" -nt "$stamp" ]; then
    echo "calibrate.sh: error: the fit into $dir ended with exit $code; SECTION.md not written" >&2
    exit $(( code > 1 ? code : 1 ))
  fi
}
fit none --rotational-weighting none --starts 8 --bound-samples 24 "$@"
fit We --rotational-weighting We --starts 3 --bound-samples 0 "$@"
fit isotropic --rotational-weighting none --track-coherence isotropic --starts 3 --bound-samples 0 "$@"
elapsed=$(( $(date +%s) - start ))
.venv/bin/python -m shems_study.calibration_report "$out/none/calibration.json" "$out/We/calibration.json" \
    --coherence "$out/isotropic/calibration.json" --elapsed "$elapsed" --snapshot "$out/calibration.json" > "$out/SECTION.md"
cp "$out/none/calibrated_car.yaml" "$out/calibrated_car.yaml"
echo "calibrate.sh: ${elapsed} s; $out/SECTION.md"
