#!/usr/bin/env bash
# Reproduces the findings report's section "Can the paper's Table 3 be reproduced?" (issue 18): fits the declared
# uncertain car (shems_plant/plausible.yaml) to the paper's Table 1 row with the rotational figures unweighted
# (the choice the fit prefers) and with ISO 2631-1's We (the default, for comparison), checks every fit in the time
# domain on held-out seeds, predicts Table 2, searches the largest decrease in the box, and writes
#   runs/calibration/{none,We}/calibrated_car.yaml, calibration.json   and   runs/calibration/SECTION.md
# Usage: launch_scripts/calibrate.sh [--workers N] [--scheduler tcp://HOST:PORT]   (about 10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/shems-study ] || bash launch_scripts/setup.sh
out=runs/calibration
start=$(date +%s)
.venv/bin/shems-study calibrate --out "$out/none" --rotational-weighting none --starts 8 --bound-samples 24 "$@" || true
.venv/bin/shems-study calibrate --out "$out/We" --rotational-weighting We --starts 3 --bound-samples 0 "$@" || true
elapsed=$(( $(date +%s) - start ))
.venv/bin/python -m shems_study.calibration_report "$out/none/calibration.json" "$out/We/calibration.json" \
    --elapsed "$elapsed" > "$out/SECTION.md"
echo "calibrate.sh: ${elapsed} s; $out/SECTION.md"
