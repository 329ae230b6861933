"""Plant, controller and recorder on three emulated hosts (network namespaces on one bridge), through
launch_scripts/run_multihost.sh: equivalence with the batch run, a cut link, link conditions, the
harness's refusals, and that every namespace is removed after."""

import json
import os
import random
import re
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from mcap.reader import make_reader

from shems_analysis.cli import _LABELS as TABLE_LABELS
from shems_analysis.report import evaluate
from shems_controller.laws import make_law
from shems_msgs_py.contract import BODY_ACCEL, DAMPING_CMD, EXCITATION, MOUNT_STATE
from shems_msgs_py.log import read_log
from shems_sim.runner import simulate
from tests.ros_fixtures import BIN, next_domain

SCRIPT = Path(__file__).resolve().parents[1] / "launch_scripts" / "run_multihost.sh"
#: the harness starts real nodes on DDS: a ROS test (tests/conftest.py)
pytestmark = pytest.mark.ros


def _probe(*commands: list[str]) -> str | None:
    """None when the commands work in a fresh namespace (``NS`` stands for its name), else the reason."""
    name = f"shems-probe-{os.getpid()}-{random.randrange(10**6)}"
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    made = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    if made.returncode:
        return f"network namespaces not allowed here: {made.stderr.strip()}"
    try:
        for command in commands:
            done = subprocess.run([name if c == "NS" else c for c in command], capture_output=True, text=True)
            if done.returncode:
                return f"{' '.join(command[:4])}...: {done.stderr.strip()}"
        return None
    finally:
        subprocess.run(["ip", "netns", "del", name], capture_output=True)


NETNS = "needs root (network namespaces)" if os.geteuid() != 0 else _probe()
needs_netns = pytest.mark.skipif(NETNS is not None, reason=str(NETNS))
# the kernel's netem qdisc, tried on a namespace's loopback
NETEM = (
    NETNS
    or (None if shutil.which("tc") else "no 'tc' command")
    or _probe(["tc", "-n", "NS", "qdisc", "add", "dev", "lo", "root", "netem", "delay", "1ms"])
)


def _namespaces_of(pid: int) -> list[str]:
    """The namespaces left by the harness run with process id ``pid`` (it names them shems-<pid>-...)."""
    listed = (
        subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout if shutil.which("ip") else ""
    )
    return [line.split()[0] for line in listed.splitlines() if line.startswith(f"shems-{pid}-")]


def _harness(
    tmp_path: Path, *args: str, timeout: float = 150, reader_leaves: bool = False
) -> subprocess.CompletedProcess:
    """Run the harness to its end on a domain of the test range; every namespace it made must be gone.
    ``reader_leaves``: the reader of its standard output goes away after the first line (``| head -1``), which
    is then the output."""
    env = dict(os.environ, PATH=f"{BIN}:{os.environ['PATH']}", ROS_DOMAIN_ID=next_domain())
    proc = subprocess.Popen(
        ["bash", str(SCRIPT), "--out", str(tmp_path), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        if reader_leaves:
            bound = threading.Timer(timeout, proc.send_signal, (2,))  # the read of the first line is bounded too
            bound.start()
            try:
                out = proc.stdout.readline()
                proc.stdout.close()
            finally:
                bound.cancel()
            err = proc.communicate(timeout=timeout)[1]
        else:
            out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:  # (a timeout: SIGINT is the harness's Ctrl-C, it cleans up itself)
            proc.send_signal(2)
            out, err = proc.communicate(timeout=30)
    assert _namespaces_of(proc.pid) == [], "namespaces left behind"
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _assert_equals_batch(log: Path, params, law: str, duration: float, tmp_path: Path) -> None:
    """Every step exactly once, and the body accelerations equal to the batch run's (the same core, same order)."""
    batch_log = tmp_path / "batch.mcap"
    simulate(params.replace(simulation={"duration": duration}), make_law(law, 0.0, 2000.0), batch_log)
    steps = round(duration * 1000)
    dist, batch = read_log(log), read_log(batch_log)
    for topic in (MOUNT_STATE, BODY_ACCEL, DAMPING_CMD):
        assert sorted(s.step for s in dist.samples[topic]) == list(range(steps)), topic
    assert dist.statuses[-1]["state"] == "finished" and dist.statuses[-1]["counters"]["failsafe_steps"] == 0
    ordered = sorted(dist.samples[BODY_ACCEL], key=lambda s: s.step)
    np.testing.assert_allclose(
        [s.body for s in ordered], [s.body for s in batch.samples[BODY_ACCEL]], rtol=0, atol=1e-9
    )
    expected, got = evaluate(batch_log), evaluate(log)
    for name in ("a_wb", "a_wphi", "a_wtheta"):
        assert abs(got.metrics[name].rms - expected.metrics[name].rms) <= 1e-9, name


@pytest.mark.parametrize(
    "subnet,message",
    [
        ("10.0.0.0/24", "outside 198.18.0.0/15"),
        ("192.168.1.0/24", "outside 198.18.0.0/15"),
        ("198.17.255.0/24", "outside 198.18.0.0/15"),
        ("198.20.0.0/24", "outside 198.18.0.0/15"),
        ("198.18.0.0/14", "outside 198.18.0.0/15"),  # a wider network reaches beyond the range
        ("198.19.255.252/30", "no room for three hosts"),
        ("198.18.0.5/24", "host bits set"),
        ("198.18.300.0/24", "not an IPv4 address"),
        ("198.18.0.0", "expected an IPv4 network"),
    ],
)
def test_refuses_addresses_outside_the_benchmarking_range(tmp_path, subnet, message):
    proc = _harness(tmp_path, "--subnet", subnet, "--duration", "1")
    assert proc.returncode == 2 and message in proc.stderr and "--subnet" in proc.stderr, proc.stderr
    assert not list(tmp_path.iterdir())  # refused before anything was made


@pytest.mark.parametrize(
    "args,message",
    [
        (["--mode", "fast"], "--mode: expected lockstep or realtime"),
        (["--duration", "0"], "--duration: expected seconds > 0"),
        (["--cut", "3"], "--cut: expected T:D"),
        (["--cut", "1:0"], "--cut: the duration D must be > 0"),
        (["--loss", "150%"], "--loss: at most 100%"),
        (["--delay", "2 ms"], "--delay: expected a time"),
        (["--jitter", "1ms"], "--jitter needs --delay"),
        (["--discovery", "mdns"], "--discovery: expected subnet or static"),
        (["--law"], "--law needs a value"),
    ],
)
def test_bad_options_exit_2(tmp_path, args, message):
    proc = _harness(tmp_path, *args)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


@needs_netns
def test_lockstep_across_three_hosts_equals_batch(tmp_path, params):
    # the last /29 of the range: the address arithmetic at its edge; discovery by multicast over the bridge
    proc = _harness(tmp_path, "--law", "fuzzy3", "--duration", "1.5", "--subnet", "198.19.255.248/29")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "plant 198.19.255.249, controller 198.19.255.250, recorder 198.19.255.251 (subnet discovery" in proc.stdout
    assert TABLE_LABELS["fuzzy3"] in proc.stdout and re.search(r"plant counters: .*\bfailsafe_steps 0\b", proc.stdout)
    _assert_equals_batch(tmp_path / "fuzzy3_lockstep.mcap", params, "fuzzy3", 1.5, tmp_path)


@needs_netns
def test_a_reader_that_goes_away_ends_neither_the_harness_nor_its_run(tmp_path):
    """``run_multihost.sh | head -1``: the run goes on to its end and its log is whole, the harness ends quietly
    with 1 as the commands do, its namespaces removed (once it died at its second line, before the plant)."""
    proc = _harness(tmp_path, "--law", "passive", "--duration", "0.5", reader_leaves=True)
    assert proc.stdout.startswith("run_multihost.sh: hosts plant ") and proc.returncode == 1, proc.stderr
    assert proc.stderr == ""
    content = read_log(tmp_path / "passive_lockstep.mcap")
    assert content.complete and sorted(s.step for s in content.samples[BODY_ACCEL]) == list(range(500))


def _failsafe_stretches(plant_log: str) -> list[range]:
    """The steps the plant ran on fail-safe damping, from its log lines (start, and the step commands came back)."""
    starts = [int(k) for k in re.findall(r"step (\d+): no valid command", plant_log)]
    ends = [int(k) for k in re.findall(r"step (\d+): commands back", plant_log)]
    assert len(starts) == len(ends), plant_log
    return [range(a, b) for a, b in zip(starts, ends)]


@needs_netns
def test_cut_link_gives_counted_failsafe_steps_and_a_readable_log(tmp_path):
    # static peers: the multicast-free discovery, which must also survive the cut
    proc = _harness(tmp_path, "--law", "fuzzy9", "--duration", "2.0", "--discovery", "static", "--cut", "0.5:1.0")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    cut = re.search(r"link of plant down at simulation time ([\d.]+) s for 1.0 s of wall time", proc.stdout)
    assert cut and "link of plant up again" in proc.stdout, proc.stdout
    content = read_log(tmp_path / "fuzzy9_lockstep.mcap")
    assert content.complete and not content.warnings
    final = content.statuses[-1]
    counters = final["counters"]
    assert final["state"] == "finished" and counters["steps"] == 2000
    # a 1 s cut outlasts the 0.5 s command timeout of a lockstep step: fail-safe steps, each counted
    assert counters["failsafe_steps"] >= 1 and counters["commands"] + counters["failsafe_steps"] == 2000
    events = [s.get("event") for s in content.statuses]
    assert "failsafe_start" in events and "failsafe_end" in events
    stretches = _failsafe_stretches((tmp_path / "plant.log").read_text())  # each ended: the run resumed
    failsafe = {k for r in stretches for k in r}
    assert len(failsafe) == counters["failsafe_steps"] and min(failsafe) >= float(cut.group(1)) * 1000
    # the recorder lost at most the samples of the cut (commands of fail-safe steps may never have been
    # sent), and shems-rms says so when it lost body samples
    for topic in (MOUNT_STATE, BODY_ACCEL, EXCITATION, DAMPING_CMD):
        assert set(range(2000)) - {s.step for s in content.samples[topic]} <= failsafe, topic
    missing = set(range(2000)) - {s.step for s in content.samples[BODY_ACCEL]}
    assert ("gaps in the steps" in proc.stderr) == bool(missing), proc.stderr
    assert TABLE_LABELS["fuzzy9"] in proc.stdout  # shems-rms read the log to its end


@needs_netns
def test_a_cut_at_the_end_is_repaired_before_the_nodes_exit(tmp_path):
    """The plant's link goes down 0.1 s before the end for 3 s: the plant loses the controller, ends on
    fail-safe damping while cut off, and its final status reaches the recorder with the repairs after the
    link is back. The plant waits for the acknowledgements and the recorder for the final step's samples,
    so every step is recorded (once the recorder quit 0.5 s after the final status and lost the tail)."""
    proc = _harness(tmp_path, "--law", "fuzzy3", "--duration", "1.0", "--cut", "0.9:3.0")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    log = tmp_path / "fuzzy3_lockstep.mcap"
    content = read_log(log)
    final = content.statuses[-1]
    assert final["state"] == "finished" and final["counters"]["failsafe_steps"] >= 3
    for topic in (MOUNT_STATE, BODY_ACCEL, EXCITATION):
        assert sorted(s.step for s in content.samples[topic]) == list(range(1000)), topic
    assert final["last_command_step"] in {s.step for s in content.samples[DAMPING_CMD]}
    with open(log, "rb") as f:
        account = json.loads(
            next(m.metadata["json"] for m in make_reader(f).iter_metadata() if m.name == "shems_recorder")
        )
    assert account["missing"] == {}, account


@needs_netns
def test_a_cut_that_never_happens_is_an_error_that_says_why(tmp_path):
    """A cut asked for after the run's end: the run itself is fine, but not the experiment asked for."""
    proc = _harness(tmp_path, "--law", "passive", "--duration", "0.3", "--cut", "5:1")
    assert proc.returncode == 1 and "--cut 5:1: the link was never cut" in proc.stderr, proc.stderr + proc.stdout
    assert "Traceback" not in proc.stderr


@pytest.mark.skipif(NETEM is None, reason="this kernel has the netem qdisc (see the delay/loss test)")
def test_link_conditions_without_netem_exit_2_before_any_node(tmp_path):
    if NETNS is not None:
        pytest.skip(NETNS)
    proc = _harness(tmp_path, "--delay", "2ms", "--loss", "1%", "--duration", "1")
    # (the script's message for a machine without tc on the PATH, and for a kernel without netem)
    expected = "need the netem qdisc" if shutil.which("tc") else "need 'tc'"
    assert proc.returncode == 2 and expected in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert not list(tmp_path.glob("*.log")) and not list(tmp_path.glob("*.mcap"))  # no node was started


@pytest.mark.skipif(NETEM is not None, reason=f"no tc netem here: {NETEM}")
def test_lockstep_with_delay_and_loss_equals_batch(tmp_path, params):
    proc = _harness(
        tmp_path, "--law", "fuzzy3", "--duration", "1.0", "--delay", "2ms", "--jitter", "0.5ms", "--loss", "1%"
    )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    _assert_equals_batch(tmp_path / "fuzzy3_lockstep.mcap", params, "fuzzy3", 1.0, tmp_path)
