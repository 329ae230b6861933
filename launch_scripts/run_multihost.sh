#!/usr/bin/env bash
# Plant, controller and recorder on three emulated hosts (Linux network namespaces on one bridge),
# optional link conditions on the way, then the plant's counters and shems-rms of the log.
# Usage: run_multihost.sh [--law L] [--duration S] [--mode lockstep|realtime] [--out DIR] [--params FILE]
#          [--subnet 198.18.X.Y/P] [--discovery subnet|static] [--cut T:D] [--delay 2ms] [--jitter 0.5ms] [--loss 1%]
# Needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN: `ip netns` mounts). Exit 2 when it cannot run.
#
# Topology: four namespaces per run, named shems-<pid>-<random>-{switch,plant,controller,recorder}.
# "switch" holds a bridge br0 with one port per host; each host has lo and eth0 (its end of a veth),
# an address of --subnet (default 198.18.0.0/24: plant .1, controller .2, recorder .3). Nothing is
# added to the host's own network namespace (the veths are created inside the namespaces), so two runs
# never clash and a run leaves nothing behind: every namespace (with its links) and every process is
# removed on exit, on failure, on Ctrl-C and on SIGTERM.
#
# Addresses: only the benchmarking range 198.18.0.0/15 (RFC 2544), which is never routed on the
# Internet nor used on a LAN, so the emulated hosts cannot collide with a real network.
#
# Discovery (--discovery): "subnet" (default) is the ROS 2 default on a LAN,
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET: Fast DDS finds the other hosts by multicast (239.255.0.1)
# over the bridge, with no host list to maintain, which is what a deployment on one switched LAN
# does out of the box. "static" is the multicast-free set-up for networks that drop multicast
# (Wi-Fi, VPNs, clouds): ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST plus ROS_STATIC_PEERS with the three
# addresses (unicast discovery only). Both are tested.
# Transport: FASTDDS_BUILTIN_TRANSPORTS=UDPv4. The namespaces share /dev/shm, so Fast DDS would
# otherwise take its shared-memory transport between the "hosts" (they look like one machine to it)
# and the data would bypass the emulated network: a link cut or netem would then change nothing.
#
# Link conditions: --delay/--jitter/--loss apply tc netem on the controller's link, in both
# directions (the controller's eth0 and its switch port): --delay 2ms adds 4 ms to the plant <->
# controller round trip. A kernel without the netem qdisc makes the script exit 2 before any node
# starts. --cut T:D takes the plant's switch port down (the plant's host is unplugged: no state to the
# controller, so no command back, and no sample to the recorder) when the plant's /clock first shows
# a simulation time >= T s, for D s of wall time. The /clock watcher runs on the plant's host and is
# discovered with the nodes; it prints the simulation time it saw when it cut the link.
set -euo pipefail
# every failure path says why: a command that fails under `set -e` names itself and its line
trap 'echo "run_multihost.sh: error: line $LINENO: \`$BASH_COMMAND\` failed with exit $?" >&2' ERR
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
me=run_multihost.sh
law=fuzzy9; duration=10.0; mode=lockstep; out="$root/runs/multihost"; params=""
subnet=198.18.0.0/24; discovery=subnet; cut=""; delay=""; jitter=""; loss=""
die() { echo "$me: $*" >&2; exit 2; }
# a reader of standard output that goes away (`| head -1`) ends neither this script nor the run: the script's own
# lines are then dropped (say), and the closing shems-rms ends quietly with 1, as every command does
trap '' PIPE
say() { [ -z "$*" ] || echo "$@" 2>/dev/null || true; }
need_value() { [ $# -ge 2 ] || die "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --law|--duration|--mode|--out|--params|--subnet|--discovery|--cut|--delay|--jitter|--loss) need_value "$@" ;;&
    --law) law="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --mode) mode="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --params) params="$2"; shift 2 ;;
    --subnet) subnet="$2"; shift 2 ;;
    --discovery) discovery="$2"; shift 2 ;;
    --cut) cut="$2"; shift 2 ;;
    --delay) delay="$2"; shift 2 ;;
    --jitter) jitter="$2"; shift 2 ;;
    --loss) loss="$2"; shift 2 ;;
    -h|--help) sed -n 2,6p "$0"; exit 0 ;;
    *) die "unknown option $1" ;;
  esac
done

# -- option checks (before anything is created) ---------------------------------------------------
number='^[0-9]+([.][0-9]+)?$'
[[ "$duration" =~ $number ]] && [[ ! "$duration" =~ ^0+([.]0+)?$ ]] || die "--duration: expected seconds > 0, got '$duration'"
case "$mode" in lockstep|realtime) ;; *) die "--mode: expected lockstep or realtime, got '$mode'" ;; esac
case "$discovery" in subnet|static) ;; *) die "--discovery: expected subnet or static, got '$discovery'" ;; esac
[ -z "$params" ] || [ -r "$params" ] || die "--params: cannot read '$params'"
[ ! -e "$out" ] || [ -d "$out" ] || die "--out: '$out' is not a directory"
cut_at=""; cut_for=""
if [ -n "$cut" ]; then
  [[ "$cut" =~ ^([0-9]+([.][0-9]+)?):([0-9]+([.][0-9]+)?)$ ]] || die "--cut: expected T:D (simulation s : wall s), got '$cut'"
  cut_at="${BASH_REMATCH[1]}"; cut_for="${BASH_REMATCH[3]}"
  [[ ! "$cut_for" =~ ^0+([.]0+)?$ ]] || die "--cut: the duration D must be > 0, got '$cut'"
fi
time_unit='^[0-9]+([.][0-9]+)?(us|ms|s)$'
[ -z "$delay" ] || [[ "$delay" =~ $time_unit ]] || die "--delay: expected a time such as 2ms, 500us, got '$delay'"
[ -z "$jitter" ] || [[ "$jitter" =~ $time_unit ]] || die "--jitter: expected a time such as 0.5ms, got '$jitter'"
[ -z "$jitter" ] || [ -n "$delay" ] || die "--jitter needs --delay (netem varies the delay by the jitter)"
if [ -n "$loss" ]; then
  [[ "$loss" =~ ^([0-9]+([.][0-9]+)?)%$ ]] || die "--loss: expected a percentage such as 1%, got '$loss'"
  awk -v p="${BASH_REMATCH[1]}" 'BEGIN { exit !(p <= 100) }' || die "--loss: at most 100%, got '$loss'"
fi
# --subnet: a.b.c.d/p inside 198.18.0.0/15, with room for the three hosts (p <= 29)
[[ "$subnet" =~ ^([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})/([0-9]{1,2})$ ]] \
  || die "--subnet: expected an IPv4 network a.b.c.d/p, got '$subnet'"
octets=("${BASH_REMATCH[@]:1:4}"); prefix="${BASH_REMATCH[5]}"
for o in "${octets[@]}"; do [ "$((10#$o))" -le 255 ] || die "--subnet: '$subnet' is not an IPv4 address"; done
address=0; for o in "${octets[@]}"; do address=$(( (address << 8) | 10#$o )); done
(( prefix <= 32 )) || die "--subnet: prefix /$prefix is not an IPv4 prefix"
mask=$(( (0xFFFFFFFF << (32 - prefix)) & 0xFFFFFFFF ))
network=$(( address & mask ))
(( prefix >= 15 && (network & 0xFFFE0000) == 0xC6120000 )) \
  || die "--subnet: $subnet is outside 198.18.0.0/15, the only range this harness uses (RFC 2544 benchmarking addresses)"
(( prefix <= 29 )) || die "--subnet: /$prefix leaves no room for three hosts (at most /29)"
(( address == network )) || die "--subnet: $subnet has host bits set (the network is $((network >> 24)).$(((network >> 16) & 255)).$(((network >> 8) & 255)).$((network & 255))/$prefix)"
host_address() { local a=$((network + $1)); echo "$((a >> 24)).$(((a >> 16) & 255)).$(((a >> 8) & 255)).$((a & 255))"; }
hosts=(plant controller recorder)
declare -A addr=([plant]="$(host_address 1)" [controller]="$(host_address 2)" [recorder]="$(host_address 3)")

# -- can it run here? -----------------------------------------------------------------------------
command -v ip >/dev/null || die "cannot run: no 'ip' command (install iproute2)"
if [ "$(id -u)" -ne 0 ]; then
  caps=$((16#$(awk '/^CapEff/ { print $2 }' /proc/self/status)))
  (( (caps >> 12) & 1 && (caps >> 21) & 1 )) \
    || die "cannot run: network namespaces need root (or CAP_NET_ADMIN and CAP_SYS_ADMIN); run it with sudo"
fi
if [ -n "$delay$jitter$loss" ]; then command -v tc >/dev/null || die "cannot run: --delay/--jitter/--loss need 'tc' (iproute2)"; fi
if [ -z "${ROS_DISTRO:-}" ]; then
  "$root/launch_scripts/setup.sh"
  export PATH="$root/.venv/bin:$PATH"
fi

# -- the network ------------------------------------------------------------------------------------
run="shems-$$-$RANDOM"
declare -A ns=([switch]="$run-switch" [plant]="$run-plant" [controller]="$run-controller" [recorder]="$run-recorder")
made=()   # namespaces this run created, removed by cleanup
pids=()   # processes this run started
alive() { for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && return 0; done; return 1; }
stop_processes() {
  # SIGINT (a clean close: the recorder indexes its file), after 5 s SIGTERM, after 5 s more SIGKILL
  local sig
  for sig in INT TERM KILL; do
    alive || break
    for p in "${pids[@]}"; do kill -"$sig" "$p" 2>/dev/null || true; done
    for _ in $(seq 50); do alive || break; sleep 0.1; done
  done
  wait 2>/dev/null || true
}
cleanup() {
  stop_processes
  local n p
  for n in "${made[@]}"; do
    for p in $(ip netns pids "$n" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done  # only ours live there
    ip netns del "$n" 2>/dev/null || true
  done
  made=()
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT
trap 'cleanup; exit 143' TERM
make_namespace() {
  local err
  err=$(ip netns add "$1" 2>&1) || die "cannot run: network namespaces are not available here (ip netns add: $err)"
  made+=("$1")
}
for n in switch "${hosts[@]}"; do make_namespace "${ns[$n]}"; done
sw="${ns[switch]}"
# a plain switch: multicast snooping off, so the discovery multicast is flooded to every port as an
# unmanaged LAN switch does (with snooping on and no IGMP querier, delivery depends on the joins seen)
ip -n "$sw" link add br0 type bridge mcast_snooping 0
ip -n "$sw" link set br0 up
for h in "${hosts[@]}"; do
  ip -n "$sw" link add "$h" type veth peer name eth0 netns "${ns[$h]}"
  ip -n "$sw" link set "$h" master br0 up
  ip -n "${ns[$h]}" link set lo up   # DDS talks to the participants of its own host over loopback
  ip -n "${ns[$h]}" addr add "${addr[$h]}/$prefix" dev eth0
  ip -n "${ns[$h]}" link set eth0 multicast on up
  # the discovery multicast (239.255.0.1) leaves by eth0: the hosts have no default route
  ip -n "${ns[$h]}" route add 224.0.0.0/4 dev eth0
done
if [ -n "$delay$jitter$loss" ]; then
  netem=(netem)
  [ -z "$delay" ] || netem+=(delay "$delay" ${jitter:+"$jitter"})
  [ -z "$loss" ] || netem+=(loss "$loss")
  for end in "${ns[controller]} eth0" "$sw controller"; do
    read -r n dev <<<"$end"
    err=$(tc -n "$n" qdisc add dev "$dev" root "${netem[@]}" 2>&1) \
      || die "cannot run: --delay/--jitter/--loss need the netem qdisc, which this kernel lacks (tc: $err)"
  done
fi

# -- the nodes --------------------------------------------------------------------------------------
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"
export FASTDDS_BUILTIN_TRANSPORTS=UDPv4
if [ "$discovery" = subnet ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; unset ROS_STATIC_PEERS
else
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_STATIC_PEERS="${addr[plant]};${addr[controller]};${addr[recorder]}"
fi
mkdir -p "$out"
log="$out/${law}_${mode}.mcap"
extra=()
[ -n "$params" ] && extra=(--params-file "$params")
# `ip netns exec` execs the command, so $! is the node's own pid and the signals of cleanup reach it
# (not through a shell function: a backgrounded function is a subshell that would not pass them on)
ip netns exec "${ns[recorder]}" shems-recorder --ros-args -p output:="$log" >"$out/recorder.log" 2>&1 & pids+=($!)
recorder=$!
if [ -n "$cut" ]; then
  ip netns exec "${ns[plant]}" python3 - "$cut_at" "$cut_for" "$sw" plant <<'EOF' >"$out/cut.log" 2>&1 & pids+=($!)
"""Wait until /clock shows a simulation time >= T s, then take the switch port down for D s of wall time."""
import subprocess, sys, time
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from shems_msgs_py import cdr
from shems_msgs_py.node import init

at_ns, wall, switch, port = round(float(sys.argv[1]) * 1e9), float(sys.argv[2]), sys.argv[3], sys.argv[4]
stop = init(sys.argv[:1])  # (its own arguments are not ROS arguments)
node = rclpy.create_node("shems_link_cut")
seen = []


def on_clock(data: bytes) -> None:
    t_ns = cdr.decode_clock(data)
    if t_ns >= at_ns and not seen:  # cut at once: the plant runs thousands of steps per second
        subprocess.run(["ip", "-n", switch, "link", "set", port, "down"], check=True)
        seen.append(t_ns)


# best effort: the plant's reliable writer never waits for this reader
sub = node.create_subscription(Clock, "/clock", on_clock, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
                               raw=True)
print("watching /clock", flush=True)  # (the harness starts the plant after this line)
while not sub.get_publisher_count() and not stop:
    rclpy.spin_once(node, timeout_sec=0.05)
print("matched the plant's /clock", flush=True)  # (and the controller after this one: the plant then waits for it)
while not seen and not stop:
    rclpy.spin_once(node, timeout_sec=0.1)
if seen:
    print(f"link of {port} down at simulation time {seen[0] / 1e9:.3f} s for {wall} s of wall time", flush=True)
    end = time.monotonic() + wall
    while time.monotonic() < end and not stop:  # (a Ctrl-C of the harness ends the cut early)
        time.sleep(0.05)
    subprocess.run(["ip", "-n", switch, "link", "set", port, "up"], check=True)
    print(f"link of {port} up again", flush=True)
node.destroy_node()
rclpy.try_shutdown()
EOF
  # start the plant once the watcher is up, and the controller (which the plant waits for) once the watcher has
  # matched the plant's /clock: the run cannot pass the cut time before the watcher sees it (a run of 1-2 s of
  # wall time otherwise could, on a loaded machine, and the link was never cut)
  for _ in $(seq 300); do grep -q "^watching" "$out/cut.log" 2>/dev/null && break; sleep 0.1; done
  grep -q "^watching" "$out/cut.log" || die "the link-cut watcher did not start: $(cat "$out/cut.log")"
fi
say "$me: hosts plant ${addr[plant]}, controller ${addr[controller]}, recorder ${addr[recorder]} ($discovery discovery," \
     "domain $ROS_DOMAIN_ID${delay:+, delay $delay}${jitter:+ jitter $jitter}${loss:+, loss $loss}${cut:+, cut $cut})"
say "$me: plant in $mode mode, law $law, $duration s -> $log"
ip netns exec "${ns[plant]}" shems-plant --ros-args -p wait_for_recorder:=true -p mode:="$mode" -p simulation.duration:="$duration" \
  "${extra[@]}" >"$out/plant.log" 2>&1 &
plant=$!
pids+=("$plant")
if [ -n "$cut" ]; then
  for _ in $(seq 200); do grep -q "^matched" "$out/cut.log" 2>/dev/null && break; sleep 0.1; done
  grep -q "^matched" "$out/cut.log" || die "the link-cut watcher did not match the plant's /clock within 20 s: $(cat "$out/cut.log")"
fi
ip netns exec "${ns[controller]}" shems-controller --ros-args -p law:="$law" >"$out/controller.log" 2>&1 & pids+=($!)
status=0
wait "$plant" || status=$?   # (a background wait, so that Ctrl-C reaches the trap at once)
# the recorder exits by itself once it holds what the final status names, at most 10 s (DRAIN_TIMEOUT) after
# it; give it 15 s, then stop it cleanly
for _ in $(seq 150); do kill -0 "$recorder" 2>/dev/null || break; sleep 0.1; done
cleanup
trap - INT TERM
[ ! -s "$out/cut.log" ] || say "$({ grep -v -E "^(watching|matched)" "$out/cut.log" || true; } | sed "s/^/$me: cut: /")"
say "$({ grep -E "finished:|fail-safe|commands back|rejected|error" "$out/plant.log" || true; } | sed "s/^/$me: plant: /")"
[ "$status" -eq 0 ] || { echo "$me: plant exited with $status: $(grep -m1 -E 'error|ERROR|Traceback' "$out/plant.log" || tail -n 1 "$out/plant.log") (its output: $out/plant.log)" >&2; exit "$status"; }
if [ -n "$cut" ] && ! grep -q "^link of plant down" "$out/cut.log"; then
  # the experiment asked for did not happen: the run is not what was asked for
  echo "$me: error: --cut $cut: the link was never cut (the watcher saw no /clock >= $cut_at s; its output: $(tail -n 3 "$out/cut.log" | tr '\n' ' '))" >&2
  exit 1
fi
[ -s "$log" ] || { echo "$me: error: no log $log (the recorder's output: $(tail -n 3 "$out/recorder.log" | tr '\n' ' '))" >&2; exit 1; }
counters=$(python3 - "$log" <<'EOF'
"""The plant's final counters from the log, and in real time its command-age distribution."""
import sys
import numpy as np
from shems_msgs_py.log import read_log

content = read_log(sys.argv[1], [])
final = next((s for s in reversed(content.statuses) if s.get("state") in ("finished", "failed")), None)
if final is None or not isinstance(final.get("counters"), dict):
    sys.exit(f"run_multihost.sh: error: {sys.argv[1]} holds no final /shems/status of the plant "
             f"({len(content.statuses)} statuses; {'; '.join(content.warnings) or 'no read warnings'})")
print("plant counters: " + ", ".join(f"{k} {v}" for k, v in final["counters"].items()))
if "command_age_steps" in final:
    ages = {int(k): v for k, v in final["command_age_steps"].items()}
    sample = np.repeat(list(ages), list(ages.values()))
    p50, p99 = np.percentile(sample, [50, 99])
    print(f"command age (control periods): p50 {p50:.0f}, p99 {p99:.0f}, max {sample.max()}")
EOF
)
say "$counters"
shems-rms "$log" || exit $?  # (1 without a word when the reader went away: not the ERR trap's "failed")
