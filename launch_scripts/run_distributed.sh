#!/usr/bin/env bash
# Start plant, controller and recorder as three ROS 2 processes on a fresh domain id, wait for the
# plant to finish, let the recorder close, print shems-rms of the log.
# Usage: run_distributed.sh [--law L] [--duration S] [--mode lockstep|realtime] [--out DIR] [--params FILE]
#                           [--namespace NS] [--foxglove [PORT]] [--discovery S]
# The log and the nodes' logs go to DIR (default runs/distributed), under DIR/NS with a namespace.
# --foxglove: the bridge shems-foxglove serves the run live on ws://127.0.0.1:PORT (default 8765) for Foxglove.
# Uses a sourced ROS 2 install if there is one (ROS_DISTRO set), else the repository's .venv. A domain it
# picks must have no participants; in a domain given by ROS_DOMAIN_ID, no shems node may be in NS already.
# --discovery: wall s to look at the domain's graph for those before starting (default 3; the look ends as soon
# as one is seen). Longer on a loaded machine or a slow network, where discovery takes longer.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
law=fuzzy9; duration=10.0; mode=lockstep; out="$root/runs/distributed"; params=""; namespace="/"; foxglove=""
discovery=3.0
die() { echo "run_distributed.sh: error: $*" >&2; exit 2; }
need_value() { [ $# -ge 2 ] || die "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --law|--duration|--mode|--out|--params|--namespace|--discovery) need_value "$@" ;;&
    --law) law="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --mode) mode="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --params) params="$2"; shift 2 ;;
    --namespace) namespace="/${2#/}"; shift 2 ;;
    --discovery) discovery="$2"; shift 2 ;;
    --foxglove) if [[ "${2:-}" =~ ^[0-9]+$ ]]; then foxglove="$2"; shift 2; else foxglove=8765; shift; fi ;;
    -h|--help) sed -n 2,11p "$0"; exit 0 ;;
    *) echo "run_distributed.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
# the script's own options are checked before any node starts (a plant that refuses them ends the run too, but
# only after the other nodes have started)
[[ "$discovery" =~ ^[0-9]+([.][0-9]*)?$ ]] || die "--discovery takes wall seconds (a number >= 0), not '$discovery'"
[[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]] && [[ ! "$duration" =~ ^0+([.]0+)?$ ]] \
  || die "--duration: expected simulated seconds > 0, got '$duration'"
case "$mode" in lockstep|realtime) ;; *) die "--mode: expected lockstep or realtime, got '$mode'" ;; esac
[ ! -e "$out" ] || [ -d "$out" ] || die "--out: '$out' is not a directory"
if [ -z "${ROS_DISTRO:-}" ]; then
  "$root/launch_scripts/setup.sh"
  source "$root/launch_scripts/ros_env.sh"
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# the ROS graph of a domain as "namespace/name" lines, after --discovery s (the plant's own look for a namesake
# is discovery_settle, 3 s; 1.5 s missed a node of the domain on a loaded 2-core machine, and 3 s once did under
# the full test suite), or as soon as a node whose "namespace/name" matches the regular expression $1 is seen
graph() { python3 -c 'import re, sys, time, rclpy
rclpy.init(); n = rclpy.create_node("shems_domain_probe"); end = time.monotonic() + float(sys.argv[1])
def names(): return [f"{ns.rstrip(chr(47))}/{name}" for name, ns in n.get_node_names_and_namespaces() if name != "shems_domain_probe"]
while time.monotonic() < end and not any(re.fullmatch(sys.argv[2], name) for name in names()): rclpy.spin_once(n, timeout_sec=0.1)
print("\n".join(names()))
n.destroy_node(); rclpy.try_shutdown()' "$discovery" "$1"; }
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  for _ in 1 2 3 4 5; do
    export ROS_DOMAIN_ID=$(( (RANDOM % 100) + 100 ))
    [ -z "$(graph '.*')" ] && break
    echo "run_distributed.sh: domain $ROS_DOMAIN_ID is in use, trying another" >&2; unset ROS_DOMAIN_ID
  done
  [ -n "${ROS_DOMAIN_ID:-}" ] || { echo "run_distributed.sh: error: no free ROS domain found" >&2; exit 2; }
else
  names="${namespace%/}/shems_(plant|controller|recorder)"
  taken=$(graph "$names" | grep -x -E "$names" || true)
  if [ -n "$taken" ]; then
    echo "run_distributed.sh: error: domain $ROS_DOMAIN_ID already runs $(echo $taken) (another run? use --namespace)" >&2
    exit 2
  fi
fi
# each car its own directory (runs/distributed/car1/...), so that two cars never share a log or a node log
[ "$namespace" = / ] || out="$out/${namespace#/}"
mkdir -p "$out"
log="$out/${law}_${mode}.mcap"
extra=(-r "__ns:=$namespace")
[ -n "$params" ] && extra+=(--params-file "$params")
pids=()
# stop what is still running: SIGTERM (the nodes close cleanly on it as on SIGINT), after 5 s SIGKILL. Not
# SIGINT: a non-interactive bash starts its background jobs with SIGINT ignored, and a node still importing
# (before it installs its handler) lost it and ran on for the 5 s (seen: 5.6 s of 3 fail-fast runs in 5)
alive() { for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && return 0; done; return 1; }
cleanup() {
  local sig
  for sig in TERM KILL; do
    for p in "${pids[@]}"; do kill -"$sig" "$p" 2>/dev/null || true; done
    for _ in $(seq 50); do alive || break; sleep 0.1; done
    alive || break
  done
  wait 2>/dev/null || true
}
trap 'cleanup; exit 130' INT TERM
# a reader of standard output that goes away (`| head -1`) ends neither this script nor the run: the script's
# own lines are then dropped (say), tee -p goes on writing plant.log, and the closing shems-rms ends quietly
# with 1, as every command does (docs/bad-input.md)
trap '' PIPE
say() { echo "$@" 2>/dev/null || true; }
# the first line of a node's log that tells what went wrong (an error line, else its last line)
first_error() { grep -m1 -E 'error|ERROR|Error|Traceback' "$1" || tail -n 1 "$1"; }
if [ -n "$foxglove" ]; then
  # the bridge first, so that it shows the run from its start; a port in use ends the run before it starts
  shems-foxglove --ros-args -r "__ns:=$namespace" -p port:="$foxglove" >"$out/foxglove.log" 2>&1 & bridge=$!; pids+=($bridge)
  until grep -q "serving" "$out/foxglove.log" 2>/dev/null; do
    if ! kill -0 "$bridge" 2>/dev/null; then
      code=0; wait "$bridge" || code=$?
      echo "run_distributed.sh: shems-foxglove exited with $code: $(first_error "$out/foxglove.log")" >&2
      exit 2
    fi
    sleep 0.1
  done
  say "live view: open ws://127.0.0.1:$foxglove in Foxglove (Open connection > Foxglove WebSocket); layout: docs/foxglove/shems-layout.json"
fi
shems-recorder --ros-args -r "__ns:=$namespace" -p output:="$log" >"$out/recorder.log" 2>&1 & recorder=$!; pids+=($recorder)
shems-controller --ros-args -r "__ns:=$namespace" -p law:="$law" >"$out/controller.log" 2>&1 & controller=$!; pids+=($controller)
say "domain $ROS_DOMAIN_ID, namespace $namespace: plant in $mode mode, law $law, $duration s -> $log"
shems-plant --ros-args -p wait_for_recorder:=true -p mode:="$mode" -p simulation.duration:="$duration" "${extra[@]}" \
  > >(tee -p "$out/plant.log") 2>&1 &
plant=$!; pids+=("$plant")
# watch all three: the plant ending ends the run; the controller ending before it, or the recorder failing, is a
# failure, reported within 0.1 s with the first error line of the node that failed. (The recorder ends with 0
# once it holds the whole run, which may be while the plant still waits for the acknowledgements of its last
# samples.)
failed=""; status=0; recorded=""
while [ -z "$failed" ]; do
  if ! kill -0 "$plant" 2>/dev/null; then
    wait "$plant" || status=$?
    [ "$status" -eq 0 ] || failed=plant
    break
  fi
  for name in controller recorder; do
    pid=${!name}
    [ "$name" != recorder ] || [ -z "$recorded" ] || continue
    if ! kill -0 "$pid" 2>/dev/null; then
      code=0; wait "$pid" || code=$?
      if [ "$name" = recorder ] && [ "$code" -eq 0 ]; then recorded=yes; continue; fi
      failed=$name; status=$code; [ "$status" -ne 0 ] || status=1
    fi
  done
  [ -n "$failed" ] || sleep 0.1
done
if [ -n "$failed" ]; then
  # the error first, then the clean stop of the others (a few tenths of a second); the plant's log is written
  # by tee, flushed once the others are stopped and waited for
  [ "$failed" != plant ] || cleanup
  echo "run_distributed.sh: $failed exited with $status: $(first_error "$out/$failed.log")" >&2
  cleanup; trap - INT TERM
  exit "$status"
fi
# the recorder exits by itself once it holds what the final status names, at most 10 s (DRAIN_TIMEOUT) after
# it; give it 15 s, then stop it cleanly
for _ in $(seq 150); do kill -0 "$recorder" 2>/dev/null || break; sleep 0.1; done
cleanup
trap - INT TERM
shems-rms "$log"
