#!/usr/bin/env bash
# The tuning that produced shems_controller/comfort_tuned.yaml (the comfort law's defaults): shems-study tune
# on TRAINING conditions only (class C road, speeds 40-130 km/h every 5 km/h, 1780 rpm) and training seeds 1-4;
# the test study of the findings report (shems_study/comfort_study.py) uses other speeds, road classes, engine
# speeds and seeds. One road class suffices for training: a law that is a constant damping per run leaves the
# model linear, so the class (a factor on the road's amplitude) scales every figure alike. Tuned: the two mount
# pairs' windows and the ramp, and the cap on both pairs that falls with the speed (cap_speed, cap_ramp,
# cap_damping), with a_wb held to passive's and pitch and roll within +1 % of passive on every training speed
# (--limit: issue 19's goals; above ~100 km/h every damping that lowers a_wb raises pitch). Not tuned, by
# design: window_damping stays 0 (inside a window the law is the passive law exactly; the spectral prediction
# finds c_min best there) and outside_damping 1 (c_max: wherever damping helps at all and pitch allows, the spectral prediction finds
# the most damping best, docs/findings/FINDINGS.md).
# Writes OUT (default runs/tune_comfort/: tuned.yaml, tuned_ros.yaml, tune.json); about 15 min on two loaded cores.
# Usage: tune_comfort.sh [OUT]
set -euo pipefail
case "${1:-}" in
  -h|--help) sed -n 2,14p "$0"; exit 0 ;;
  -*) echo "tune_comfort.sh: error: unknown option $1 (usage: tune_comfort.sh [OUT])" >&2; exit 2 ;;
esac
[ $# -le 1 ] || { echo "tune_comfort.sh: error: at most one argument, the output directory" >&2; exit 2; }
out="${1:-}"
[ -z "$out" ] || [ "${out#/}" != "$out" ] || out="$PWD/$out"  # a relative OUT is the caller's, not the root's
cd "$(dirname "${BASH_SOURCE[0]}")/.."
speeds=$(seq -s, 40 5 130)
exec nice -n 10 "${SHEMS_BIN:-.venv/bin}/shems-study" tune --law comfort \
    --vary law.front_window_center=60:100 --vary law.front_window_half_width=0:20 \
    --vary law.rear_window_center=60:100 --vary law.rear_window_half_width=0:20 --vary law.window_ramp=0:15 \
    --vary law.cap_speed=90:130 --vary law.cap_ramp=0:30 --vary law.cap_damping=0:1 \
    --limit a_wb=0 --limit a_wphi=1 --limit a_wtheta=1 \
    --grid "road.speed_kmh=${speeds}" --train-seeds 1-4 --test-seeds 5-6 --duration 5 \
    --objective a_wb --maxiter 8 --popsize 4 --optimizer-seed 1 --out "${out:-runs/tune_comfort}"
