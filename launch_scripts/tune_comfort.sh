#!/usr/bin/env bash
# The tuning that produced shems_controller/comfort_tuned.yaml (the comfort law's defaults): shems-study tune
# on TRAINING conditions only (class C road, 1780 rpm, training seeds 1-4); the test study of the findings
# report (shems_study/comfort_study.py) uses other speeds, road classes, engine speeds and seeds. One road class
# suffices for training: a law that is a constant damping per run leaves the model linear, so the class (a
# factor on the road's amplitude) scales every figure alike. Four stages, each with a_wb held to passive's and
# pitch and roll within +1 % of passive on every training speed (--limit: issue 19's goals; above ~100 km/h
# every damping that lowers a_wb raises pitch):
#   1. speeds 40-130 km/h every 5 km/h: the two mount pairs' windows, the ramp and the cap on both pairs that
#      falls with the speed (cap_speed, cap_ramp, cap_damping), eight settings (OUT/stage1/);
#   2. speeds 90-130 km/h every 5 km/h: the cap alone, the windows and ramp held at stage 1's (--settings): eight
#      settings in few generations leave the cap far from converged (at 107 km/h well below what pitch allows);
#   3. speeds 60-100 km/h every 2.5 km/h: both windows and the ramp, the cap held at stage 2's, searched near
#      stage 1's windows: on the 5 km/h grid a window's edge anywhere between two grid speeds scores the same
#      (round 2's test at 92 km/h found the front pair's edge 3 km/h late), a grid twice as fine pins it closer;
#   4. the same grid, the front window and the ramp alone (stage 3 moved the rear window and left the front one
#      short of converged).
# Not tuned, by design: window_damping stays 0 (inside a window the law is the passive law exactly; the
# spectral prediction finds c_min best there) and outside_damping 1 (c_max: wherever damping helps at all and
# pitch allows, the spectral prediction finds the most damping best, docs/findings/FINDINGS.md).
# Writes OUT (default runs/tune_comfort/): stage1/, stage2/, stage3/ and, from stage 4, tuned.yaml (every tuned
# setting), tuned_ros.yaml, tune.json; about 20 + 4 + 8 + 7 min on two loaded cores. --stage1 FILE
# runs stages 2-4 from stage 1's tuned.yaml FILE.
# Usage: tune_comfort.sh [--stage1 FILE] [OUT]
set -euo pipefail
stage1=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n 2,24p "$0"; exit 0 ;;
    --stage1) [ $# -ge 2 ] || { echo "tune_comfort.sh: error: --stage1 needs a file" >&2; exit 2; }
              stage1="$2"; shift 2 ;;
    -*) echo "tune_comfort.sh: error: unknown option $1 (usage: tune_comfort.sh [--stage1 FILE] [OUT])" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -le 1 ] || { echo "tune_comfort.sh: error: at most one argument, the output directory" >&2; exit 2; }
out="${1:-}"
[ -z "$out" ] || [ "${out#/}" != "$out" ] || out="$PWD/$out"  # a relative OUT is the caller's, not the root's
[ -z "$stage1" ] || [ "${stage1#/}" != "$stage1" ] || stage1="$PWD/$stage1"
[ -z "$stage1" ] || [ -f "$stage1" ] || { echo "tune_comfort.sh: error: --stage1: no file $stage1" >&2; exit 2; }
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${out:-runs/tune_comfort}"
tune=(nice -n 10 "${SHEMS_BIN:-.venv/bin}/shems-study" tune --law comfort
      --limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1
      --train-seeds 1-4 --test-seeds 5-6 --duration 5 --objective a_wb --optimizer-seed 1)
if [ -z "$stage1" ]; then
  "${tune[@]}" \
      --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20 \
      --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15 \
      --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1 \
      --grid "road.speed_kmh=$(seq -s, 40 5 130)" --maxiter 8 --popsize 4 --out "$out/stage1"
  stage1="$out/stage1/tuned.yaml"
fi
"${tune[@]}" --settings "$stage1" \
    --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1 \
    --grid "road.speed_kmh=$(seq -s, 90 5 130)" --maxiter 10 --popsize 5 --out "$out/stage2"
fine="road.speed_kmh=$(LC_ALL=C seq -s, 60 2.5 100)"  # (C: a decimal point, not the locale's comma)
"${tune[@]}" --settings "$out/stage2/tuned.yaml" \
    --vary law.front_window_center=70:90 --vary law.front_window_half_width=5:20 \
    --vary law.rear_window_center=65:85 --vary law.rear_window_half_width=5:20 --vary law.window_ramp=0:8 \
    --grid "$fine" --maxiter 8 --popsize 4 --out "$out/stage3"
"${tune[@]}" --settings "$out/stage3/tuned.yaml" \
    --vary law.front_window_center=70:90 --vary law.front_window_half_width=5:20 --vary law.window_ramp=0:8 \
    --grid "$fine" --maxiter 10 --popsize 5 --out "$out"
