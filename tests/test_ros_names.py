"""ROS names, identity and rosbag2 conventions with real node processes: two cars in one domain, remapping
of every topic, the recorder's timing, QoS adaptation and refusals, type hashes."""

import json
import time

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from mcap.reader import make_reader

from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import (
    BODY_ACCEL,
    CLOCK,
    DAMPING_CMD,
    LAW,
    STATUS,
    TOPICS,
    TYPE_HASHES,
    rosbag2_qos_yaml,
)
from shems_msgs_py.log import iter_raw, read_log
from shems_msgs_py.samples import DampingCommand
from shems_sim.runner import simulate
from tests.ros_fixtures import nodes, probe, ros_env, spin_until  # noqa: F401


def _channels(path) -> dict[str, dict]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.chunk_indexes  # closed with its index
    return {c.topic: c.metadata for c in summary.channels.values()}


def test_two_cars_in_one_domain_equal_their_batch_runs(nodes, tmp_path, params):
    laws = {"/car1": "fuzzy3", "/car2": "passive"}
    for ns, law in laws.items():
        car = ns.strip("/")
        nodes.start("recorder", "-r", f"__ns:={ns}", "-p", f"output:={tmp_path / car}.mcap", key=f"{car}_recorder")
        nodes.start("controller", "-r", f"__ns:={ns}", "-p", f"law:={law}", key=f"{car}_controller")
        nodes.start(
            "plant",
            "-r",
            f"__ns:={ns}",
            "-p",
            "simulation.duration:=1.0",
            "-p",
            "wait_for_recorder:=true",
            key=f"{car}_plant",
        )
    for ns, law in laws.items():
        car = ns.strip("/")
        assert nodes.procs[f"{car}_plant"].wait(timeout=120) == 0, nodes.output(f"{car}_plant")
        assert nodes.procs[f"{car}_recorder"].wait(timeout=20) == 0
        log = tmp_path / f"{car}.mcap"
        assert set(_channels(log)) == {ns + topic for topic in TOPICS}
        content = read_log(log)
        assert content.run_info["law"]["name"] == law and content.run_info["node"] == f"{ns}/shems_plant"
        assert (
            len({s["run_id"] for s in content.statuses})
            == 1
            == len({content.run_info["run_id"], content.statuses[0]["run_id"]})
        )
        assert content.statuses[-1]["state"] == "finished" and content.statuses[-1]["counters"]["rejected"] == 0
        batch = tmp_path / f"batch_{car}.mcap"
        simulate(params.replace(simulation={"duration": 1.0}), make_law(law, 0.0, 2000.0), batch)
        ordered = sorted(content.samples[BODY_ACCEL], key=lambda s: s.step)
        np.testing.assert_array_equal([s.body for s in ordered], [s.body for s in read_log(batch).samples[BODY_ACCEL]])


def test_every_topic_remapped_on_all_nodes(nodes, tmp_path):
    """The run completes under remapped names, the log uses them, and its times are the plant's own (a
    2 ms control period: log time = /clock = each message's t)."""
    remap = {topic: f"/remapped{topic.replace('/shems', '')}_x" for topic in TOPICS}
    args = [a for topic, name in remap.items() for a in ("-r", f"{topic}:={name}")]
    log = tmp_path / "remapped.mcap"
    nodes.start("recorder", *args, "-p", f"output:={log}")
    nodes.start("controller", *args, "-p", "law:=fuzzy9")
    plant = nodes.start(
        "plant",
        *args,
        "-p",
        "simulation.duration:=0.5",
        "-p",
        "simulation.control_period:=0.002",
        "-p",
        "wait_for_recorder:=true",
    )
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=20) == 0
    assert set(_channels(log)) == set(remap.values())
    times: dict[str, list[int]] = {}
    for topic, time_ns, data in iter_raw(log):
        times.setdefault(topic, []).append(time_ns)
        if topic == remap[CLOCK]:
            assert time_ns == cdr.decode_clock(data)
        elif topic == remap[DAMPING_CMD]:
            assert time_ns == round(DampingCommand.decode(data).t * 1e9)
    assert sorted(times[remap[CLOCK]]) == [k * 2_000_000 for k in range(250)]
    assert sorted(times[remap[BODY_ACCEL]]) == sorted(times[remap[CLOCK]])
    info = json.loads(cdr.decode_string(next(d for t, _, d in iter_raw(log) if t == remap["/shems/run_info"])))
    assert info["topics"] == {t: name for t, name in remap.items() if t != LAW}  # (the law record: the controller's)
    assert _law_records_under(log, remap[LAW])[0]["law"] == "fuzzy9"


def _run_info_document(params, run_id: str, n_steps: int) -> dict:
    """A run_info as the plant writes it (the recorder takes its run only from a complete one)."""
    from shems_msgs_py.run_info import run_info

    law = {"name": "fuzzy9", "settings": {}}
    return run_info(params.to_dict(), law, "lockstep", node="/x", run_id=run_id, n_steps=n_steps, period_ns=10**6)


def test_recorder_survives_bad_messages_and_refuses_another_run(nodes, probe, tmp_path, params):
    """Volatile publishers (as ``ros2 topic pub``) are recorded; non-object status JSON, times that are no
    time and a second run id do not stop the recorder, are counted by reason, and the file closes indexed."""
    from std_msgs.msg import Float64MultiArray, String

    log = tmp_path / "bad.mcap"
    status = probe.create_publisher(String, STATUS, 10)  # volatile, reliable: the `ros2 topic pub` default
    run_info = probe.create_publisher(String, "/shems/run_info", 10)
    commands = probe.create_publisher(Float64MultiArray, DAMPING_CMD, 10)
    recorder = nodes.start("recorder", "-p", f"output:={log}")
    assert spin_until(probe, lambda: all(p.get_subscription_count() for p in (status, run_info, commands)), 60)

    def string(text):
        return cdr.encode_string(text)

    sent = [
        (run_info, string(json.dumps(_run_info_document(params, "A", 10)))),
        (status, string(json.dumps({"state": "running", "run_id": "A", "step": 0, "counters": {}}))),
        (status, string("[1]")),
        (status, string("null")),
        (status, string("{not json")),
        (run_info, string(json.dumps(_run_info_document(params, "B", 10)))),  # another run
        (commands, DampingCommand(5, 0.005, np.full(4, 10.0)).encode()),
        (commands, DampingCommand.codec.encode(np.array([2e13, 2e13, 1.0, 1.0, 1.0, 1.0]))),  # t is no time
        (commands, DampingCommand.codec.encode(np.array([1.0, np.nan, 1.0, 1.0, 1.0, 1.0]))),
        (commands, string("not an array")),
    ]
    for publisher, data in sent:
        publisher.publish(data)
        spin_until(probe, lambda: False, 0.02)
    spin_until(probe, lambda: False, 0.5)
    status.publish(string(json.dumps({"state": "finished", "run_id": "A", "step": 9, "counters": {}})))
    assert recorder.wait(timeout=20) == 0, nodes.output("recorder")
    with open(log, "rb") as f:
        reader = make_reader(f)
        account = json.loads(
            reader.get_summary()
            and next(m.metadata["json"] for m in reader.iter_metadata() if m.name == "shems_recorder")
        )
    assert account["written"] == len(sent) - 1 + 1  # all but the other run's, plus the final status
    assert account["run_id"] == "A" and list(account["dropped"].values()) == [1], account
    assert "another run (run id B" in next(iter(account["dropped"]))
    untimed = account["recorded_at_latest_time"]
    assert sum(v for k, v in untimed.items() if k.startswith("/shems/status")) == 3
    assert sum(v for k, v in untimed.items() if k.startswith(DAMPING_CMD)) == 3
    content = read_log(log)
    assert content.complete and content.counts[DAMPING_CMD] == 4 and content.statuses[-1]["state"] == "finished"
    # the valid command, and the one whose step (2e13, > 2^64 ns at 1 ms) once crashed the recorder, at the
    # latest time; the NaN, the non-array and the broken JSON are recorded too, and read_log names them
    assert [s.step for s in content.samples[DAMPING_CMD]] == [5, 2 * 10**13]
    assert sum("undecodable" in w for w in content.warnings) == 3  # NaN, not an array, status "{not json"
    assert "dropped 1" in nodes.output("recorder")


def test_type_hashes_and_qos_metadata_as_rosbag2_writes_them(probe):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, String

    for cls, type_name in (
        (Float64MultiArray, "std_msgs/msg/Float64MultiArray"),
        (String, "std_msgs/msg/String"),
        (Clock, "rosgraph_msgs/msg/Clock"),
    ):
        topic = "/hash_" + cls.__name__.lower()
        probe.create_publisher(cls, topic, 1)
        (info,) = probe.get_publishers_info_by_topic(topic)
        assert info.topic_type == type_name and str(info.topic_type_hash) == TYPE_HASHES[type_name]
    (profile,) = yaml.safe_load(rosbag2_qos_yaml(TOPICS[STATUS][1]))
    assert profile["history"] == "keep_last" and profile["reliability"] == "reliable"
    assert profile["durability"] == "transient_local" and profile["liveliness"] == "automatic"
    assert profile["deadline"] == {"sec": 9223372036, "nsec": 854775807}


def test_recorder_drains_until_the_final_steps_are_in(nodes, probe, tmp_path, params):
    """The final status comes before the data (as after a link cut at the end): samples arriving 1.5 s later
    (three times the old 0.5 s quiet time) are recorded; those that never come are named in the recorder's
    account after DRAIN_TIMEOUT, and the file closes indexed."""
    from std_msgs.msg import Float64MultiArray, String

    from shems_msgs_py.contract import DRAIN_TIMEOUT, MOUNT_STATE
    from shems_msgs_py.node import qos_profile
    from shems_msgs_py.samples import BodyAccel

    log = tmp_path / "drain.mcap"
    run_id = "drain-test"
    pubs = {
        topic: probe.create_publisher(
            String if topic in (STATUS, "/shems/run_info") else Float64MultiArray, topic, qos_profile(topic)
        )
        for topic in (STATUS, "/shems/run_info", BODY_ACCEL)
    }
    recorder = nodes.start("recorder", "-p", f"output:={log}")
    assert spin_until(probe, lambda: all(p.get_subscription_count() for p in pubs.values()), 60)
    pubs["/shems/run_info"].publish(cdr.encode_string(json.dumps(_run_info_document(params, run_id, 100))))
    pubs[STATUS].publish(
        cdr.encode_string(
            json.dumps(
                {
                    "state": "finished",
                    "run_id": run_id,
                    "step": 100,
                    "counters": {},
                    "last_step": 99,
                    "last_time_ns": 99_000_000,
                    "last_command_step": None,
                }
            )
        )
    )
    start = time.monotonic()
    spin_until(probe, lambda: False, 1.5)
    assert recorder.poll() is None  # still draining
    for k in range(90):  # steps 90..99 never come
        pubs[BODY_ACCEL].publish(BodyAccel(k, k * 1e-3, np.array([0.1, 0.2, 0.3]), np.zeros(3)).encode())
    assert recorder.wait(timeout=DRAIN_TIMEOUT + 10) == 0, nodes.output("recorder")
    assert time.monotonic() - start >= DRAIN_TIMEOUT - 0.5
    content = read_log(log)
    assert content.complete and [s.step for s in content.samples[BODY_ACCEL]] == list(range(90))
    with open(log, "rb") as f:
        account = json.loads(
            next(m.metadata["json"] for m in make_reader(f).iter_metadata() if m.name == "shems_recorder")
        )
    # the plant topics the probe never published lack every step; body_accel its last ten
    assert account["missing"][BODY_ACCEL] == {"steps": 10, "first": 90}
    assert account["missing"][MOUNT_STATE] == {"steps": 100, "first": 0} and DAMPING_CMD not in account["missing"]
    assert "closed without samples the plant published" in nodes.output("recorder")
    # the loss is in the log itself, after the plant's final status (issue 22: shems-rms marks it)
    assert content.statuses[-1] == {
        "state": "recorder_loss",
        "run_id": run_id,
        "node": "/shems_recorder",
        "missing": account["missing"],
    }


def _law_records_under(log, name: str) -> list[dict]:
    """The controller's law record (``name``: /shems/law or its remapped name) of a log, in order."""
    return [json.loads(cdr.decode_string(d)) for t, _, d in iter_raw(log) if t == name]


def _law_records(log) -> list[dict]:
    return _law_records_under(log, LAW)


def test_live_c_max_change_takes_effect_from_a_logged_step(nodes, probe, tmp_path):
    """``ros2 param set /shems_controller c_max 1500`` mid-run (here through the same SetParameters service):
    the law record says from which step; every command before it is the old constant damping (the middle of
    [0, 2000]: 1000), every one from it on the new (the middle of [0, 1500]: 750, derived again because
    c_constant is unset). A c_max above the plant's c_semi_max (2000) is refused with the reason."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from tests.ros_fixtures import start_seen_run, watch_clock

    log = tmp_path / "live.mcap"
    clock = watch_clock(probe)
    nodes.start("controller", "-p", "law:=constant")
    plant = start_seen_run(nodes, probe, ("-p", f"output:={log}"), ("-p", "simulation.duration:=3.0"))
    client = AsyncParameterClient(probe, "shems_controller")
    assert client.wait_for_services(timeout_sec=30)
    assert spin_until(probe, lambda: clock[0] >= 300_000_000, 60)  # the plant's limits are in from its run_info

    def set_c_max(value: float):
        future = client.set_parameters([Parameter("c_max", value=value)])
        rclpy.spin_until_future_complete(probe, future, timeout_sec=10)
        return future.result().results[0]

    refused = set_c_max(2500.0)
    accepted = set_c_max(1500.0)
    assert (
        not refused.successful and "c_max: 2500.0 N s/m above the plant's limit c_semi_max = 2000.0" in refused.reason
    )
    assert accepted.successful, accepted.reason
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    records = _law_records(log)
    assert [r["revision"] for r in records] == [0, 1] and records[0]["from_step"] == 0
    assert records[0]["settings"] == {"c_min": 0.0, "c_max": 2000.0, "c_constant": 1000.0}
    change = records[1]
    assert change["changes"] == {"c_max": 1500.0} and change["settings"]["c_constant"] == 750.0
    k = change["from_step"]
    assert 300 <= k < 3000
    content = read_log(log)
    commands = {c.step: c.c_semi for c in content.samples[DAMPING_CMD]}
    assert sorted(commands) == list(range(3000)) and content.statuses[-1]["counters"]["failsafe_steps"] == 0
    assert all(np.all(commands[s] == 1000.0) for s in range(k)) and all(
        np.all(commands[s] == 750.0) for s in range(k, 3000)
    )
    assert "from step" in nodes.output("controller") and "parameter change refused" in nodes.output("controller")


@pytest.mark.parametrize("law", ["constant", "skyhook"])
def test_derived_setting_follows_the_users_c_max_as_in_the_batch_run(nodes, tmp_path, params, law):
    """c_constant / c_sky are unset unless given: with ``-p c_max:=800.0`` the law derives them from [0, 800]
    (400 / 800), as shems-sim does, and the run equals the batch run with c_max = 800."""
    log = tmp_path / f"{law}.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", f"law:={law}", "-p", "c_max:=800.0")
    plant = nodes.start("plant", "-p", "simulation.duration:=1.0", "-p", "wait_for_recorder:=true")
    assert plant.wait(timeout=120) == 0, nodes.output("plant") + nodes.output("controller")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    reference = make_law(law, 0.0, 800.0)
    assert _law_records(log)[0]["settings"] == reference.settings()
    batch = tmp_path / f"batch_{law}.mcap"
    simulate(params.replace(simulation={"duration": 1.0}), reference, batch)
    dist = sorted(read_log(log).samples[BODY_ACCEL], key=lambda s: s.step)
    np.testing.assert_array_equal([s.body for s in dist], [s.body for s in read_log(batch).samples[BODY_ACCEL]])


@pytest.mark.parametrize(
    "plant_args,changes",
    [
        # both ends out: [0, 3000] against the plant's [100, 2000] (one at a time, each end was checked against
        # the other's old value and both were refused)
        (("-p", "mounts.c_semi_min:=100.0", "-p", "failsafe_damping:=100.0"), {"c_min": 100.0, "c_max": 2000.0}),
        ((), {"c_max": 2000.0}),  # only c_max out (once logged a spurious refusal of the unchanged c_min)
    ],
)
def test_controller_range_clipped_to_the_plants_limits_in_one_change(nodes, tmp_path, plant_args, changes):
    """``law:=constant -p c_max:=3000.0``: the law record of the clip says which ends changed and from which
    step; every command from it is the middle of the clipped range (c_constant is derived), every one before
    it the middle of [0, 3000] (1500, within the plant's limits), and nothing is refused."""
    log = tmp_path / "clip.mcap"
    nodes.start("recorder", "-p", f"output:={log}")
    nodes.start("controller", "-p", "law:=constant", "-p", "c_max:=3000.0")
    plant = nodes.start("plant", "-p", "simulation.duration:=1.0", "-p", "wait_for_recorder:=true", *plant_args)
    assert plant.wait(timeout=120) == 0, nodes.output("plant") + nodes.output("controller")
    assert nodes.procs["recorder"].wait(timeout=30) == 0
    content = read_log(log)
    records = _law_records(log)
    assert [r["revision"] for r in records] == [0, 1] and records[0]["settings"]["c_max"] == 3000.0
    clip = records[1]
    assert clip["reason"] == "clipped to the plant's limits" and clip["changes"] == changes
    assert clip["run_id"] == content.run_info["run_id"]
    c_min, c_max = changes.get("c_min", 0.0), changes["c_max"]
    assert clip["settings"] == {"c_min": c_min, "c_max": c_max, "c_constant": (c_min + c_max) / 2}
    commands = {c.step: c.c_semi for c in content.samples[DAMPING_CMD]}
    k = clip["from_step"]
    assert sorted(commands) == list(range(1000)) and content.statuses[-1]["counters"]["failsafe_steps"] == 0
    assert all(np.all(commands[s] == 1500.0) for s in range(k))
    assert all(np.all(commands[s] == (c_min + c_max) / 2) for s in range(k, 1000))
    nodes.procs["controller"].send_signal(2)
    nodes.procs["controller"].wait(timeout=20)
    assert "clipped to the plant's limits" in nodes.output("controller")
    assert "refused" not in nodes.output("controller")


def test_one_controller_answers_two_consecutive_runs_as_their_batch_runs(nodes, tmp_path, params):
    """A controller that outlives a run answers the next one: the second plant's run_info (another run id, more
    steps) is adopted, the law record is published again for it (from step 0), and both runs equal their batch
    runs with no fail-safe step (it once refused the second run's run_info and every state beyond the first
    run's 1000 steps)."""
    nodes.start("controller", "-p", "law:=fuzzy3")
    for run, duration in enumerate((1.0, 2.0)):
        log = tmp_path / f"run{run}.mcap"
        nodes.start("recorder", "-p", f"output:={log}", key=f"recorder{run}")
        plant = nodes.start(
            "plant", "-p", f"simulation.duration:={duration}", "-p", "wait_for_recorder:=true", key=f"plant{run}"
        )
        assert plant.wait(timeout=120) == 0, nodes.output(f"plant{run}") + nodes.output("controller")
        assert nodes.procs[f"recorder{run}"].wait(timeout=30) == 0
        content = read_log(log)
        final = content.statuses[-1]
        assert final["state"] == "finished" and final["counters"]["failsafe_steps"] == 0, final
        batch = tmp_path / f"batch{run}.mcap"
        simulate(params.replace(simulation={"duration": duration}), make_law("fuzzy3", 0.0, 2000.0), batch)
        dist = sorted(content.samples[BODY_ACCEL], key=lambda s: s.step)
        np.testing.assert_array_equal([s.body for s in dist], [s.body for s in read_log(batch).samples[BODY_ACCEL]])
    ours = [r for r in _law_records(log) if r["run_id"] == content.run_info["run_id"]]
    assert [(r["reason"], r["from_step"], r["revision"]) for r in ours] == [("new run", 0, 0)]
    assert ours[0]["settings"] == make_law("fuzzy3", 0.0, 2000.0).settings()
    assert nodes.procs["controller"].poll() is None
    output = nodes.output("controller")
    assert f"new run {content.run_info['run_id']} (2000 steps" in output and "ignored" not in output
    assert "rejected" not in output


def test_stray_strings_before_the_run_do_not_take_the_recorder_over(nodes, probe, tmp_path):
    """A status "finished" of run "fake" (the recorder once ended on it with one message), a bare run_info of
    run "fake" (it once refused the real run as "another run" and never ended) and a transient-local law
    record of an old run (as a controller that outlived a run leaves): the run recorded is the real plant's,
    whole, and the strays are refused as another run's."""
    from std_msgs.msg import String

    from shems_msgs_py.node import qos_profile

    log = tmp_path / "hijack.mcap"
    volatile = qos_profile(DAMPING_CMD, late_joiner=False, depth=100)  # as `ros2 topic pub`
    status = probe.create_publisher(String, STATUS, volatile)
    run_info = probe.create_publisher(String, "/shems/run_info", volatile)
    law = probe.create_publisher(String, LAW, qos_profile(LAW))
    recorder = nodes.start("recorder", "-p", f"output:={log}")
    assert spin_until(probe, lambda: all(p.get_subscription_count() for p in (status, run_info, law)), 60)
    status.publish(String(data=json.dumps({"run_id": "fake", "state": "finished"})))
    run_info.publish(String(data=json.dumps({"run_id": "fake", "n_steps": 5, "period_ns": 1000000})))
    law.publish(String(data=json.dumps({"law": "passive", "settings": {}, "from_step": 0, "run_id": "old"})))
    spin_until(probe, lambda: False, 1.0)
    assert recorder.poll() is None  # still recording: no run has ended
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = nodes.start("plant", "-p", "simulation.duration:=1.0", "-p", "wait_for_recorder:=true")
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert recorder.wait(timeout=30) == 0, nodes.output("recorder")
    content = read_log(log)
    run_id = content.run_info["run_id"]
    assert run_id != "fake" and {s["run_id"] for s in content.statuses} == {run_id}
    assert content.complete and sorted(s.step for s in content.samples[BODY_ACCEL]) == list(range(1000))
    assert content.statuses[-1]["state"] == "finished"
    with open(log, "rb") as f:
        account = json.loads(
            next(m.metadata["json"] for m in make_reader(f).iter_metadata() if m.name == "shems_recorder")
        )
    assert account["run_id"] == run_id and account["missing"] == {}
    refused = {k.split(":")[0]: v for k, v in account["dropped"].items() if "another run" in k}
    assert refused == {STATUS: 1, "/shems/run_info": 1, LAW: 1}, account["dropped"]


def test_volatile_publisher_joining_mid_run_loses_no_plant_sample(nodes, probe, tmp_path):
    """A ``ros2 topic pub``-style (volatile) publisher on /shems/body_accel joins mid-run: the recorder
    switches that topic to a volatile subscription make-before-break, so every plant sample is recorded once
    (the old break-before-make switch lost the samples published between the two), and so is the probe's."""
    from std_msgs.msg import Float64MultiArray

    from shems_msgs_py.node import qos_profile
    from shems_msgs_py.samples import BodyAccel
    from tests.ros_fixtures import start_seen_run, watch_clock

    log = tmp_path / "switch.mcap"
    clock = watch_clock(probe)
    nodes.start("controller", "-p", "law:=fuzzy3")
    plant = start_seen_run(nodes, probe, ("-p", f"output:={log}"), ("-p", "simulation.duration:=3.0"))
    assert spin_until(probe, lambda: clock[0] >= 500_000_000, 60)
    publisher = probe.create_publisher(Float64MultiArray, BODY_ACCEL, qos_profile(BODY_ACCEL, late_joiner=False))
    assert spin_until(probe, lambda: publisher.get_subscription_count() > 0, 30)  # the recorder's new one
    publisher.publish(BodyAccel(10**6, 1000.0, np.array([0.1, 0.2, 0.3]), np.zeros(3)).encode())
    assert plant.wait(timeout=120) == 0, nodes.output("plant")
    assert nodes.procs["recorder"].wait(timeout=30) == 0, nodes.output("recorder")
    steps = sorted(s.step for s in read_log(log).samples[BODY_ACCEL])
    assert steps == [*range(3000), 10**6]
    assert "a volatile publisher joined" in nodes.output("recorder")
