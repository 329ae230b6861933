"""The MCAP log: round trip, independent decoders, determinism, corrupt files; CDR equals rclpy's."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, CLOCK, DAMPING_CMD, MOUNT_STATE, TOPICS
from shems_msgs_py.log import LogError, read_log
from shems_msgs_py.samples import BodyAccel, DampingCommand, MountState, SampleError
from shems_sim.runner import simulate


@pytest.fixture(scope="module")
def short(params):
    return params.replace(simulation={"duration": 0.5})


@pytest.fixture(scope="module")
def run_log(short, tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    result = simulate(short, make_law("constant", 0, 2000, c_constant=700.0), path)
    return path, result


def test_reader_returns_what_was_written(run_log):
    path, result = run_log
    content = read_log(path)
    assert content.complete and not content.warnings
    body = content.samples[BODY_ACCEL]
    assert [s.step for s in body] == list(range(result.steps))
    np.testing.assert_array_equal(np.array([s.body for s in body]), result.body_accel)
    np.testing.assert_array_equal(np.array([s.c_semi for s in content.samples[DAMPING_CMD]]), result.c_semi)
    assert content.run_info["law"] == {
        "name": "constant",
        "settings": {"c_min": 0.0, "c_max": 2000.0, "c_constant": 700.0},
    }
    assert content.run_info["parameters"]["simulation"]["duration"] == 0.5
    assert content.statuses[-1]["state"] == "finished"


def test_mcap_ros2_decodes_every_message(run_log):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, result = run_log
    seen = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            if channel.topic == MOUNT_STATE:
                assert [d.label for d in decoded.layout.dim][0] == "step"
                assert decoded.data[0] * 1e6 == message.log_time  # step * 1 ms in ns
        metadata = list(reader.iter_metadata())
    assert seen[CLOCK] == seen[MOUNT_STATE] == result.steps
    assert metadata[0].name == "shems_run_info" and json.loads(metadata[0].metadata["json"])["seed"] == 1


def test_rosbags_reads_the_same_values(run_log):
    from rosbags.highlevel import AnyReader

    path, result = run_log
    with AnyReader([Path(path)]) as reader:
        connections = [c for c in reader.connections if c.topic == BODY_ACCEL]
        values = [reader.deserialize(raw, c.msgtype).data for c, _t, raw in reader.messages(connections=connections)]
        topics = {c.topic for c in reader.connections}
    assert topics == set(TOPICS)
    np.testing.assert_array_equal(np.array(values)[:, 2:5], result.body_accel)


def test_same_seed_same_bytes_other_seed_other_road(short, tmp_path):
    law = make_law("passive", 0, 2000)
    digest = lambda p: hashlib.sha256(Path(p).read_bytes()).hexdigest()
    simulate(short, law, tmp_path / "a.mcap")
    simulate(short, law, tmp_path / "b.mcap")
    assert digest(tmp_path / "a.mcap") == digest(tmp_path / "b.mcap")
    other = simulate(short.replace(simulation={"seed": 2}), law, tmp_path / "c.mcap")
    first = simulate(short, law)
    assert not np.allclose(other.body_accel, first.body_accel)


def test_truncated_log_keeps_the_readable_part(run_log, tmp_path):
    path, result = run_log
    data = Path(path).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    content = read_log(cut)
    assert not content.complete and "truncated" in content.warnings[0]
    steps = [s.step for s in content.samples[BODY_ACCEL]]
    assert 0 < len(steps) < result.steps and steps == list(range(len(steps)))


def test_not_an_mcap_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"hello world, not a log")
    with pytest.raises(LogError, match="not an MCAP file"):
        read_log(bad)
    with pytest.raises(LogError, match="cannot open"):
        read_log(tmp_path / "missing.mcap")


def test_codec_rejects_bad_messages():
    good = DampingCommand(3, 0.003, np.array([1.0, 2.0, 3.0, 4.0])).encode()
    assert DampingCommand.decode(good).step == 3
    with pytest.raises(SampleError, match="wrong length"):
        DampingCommand.decode(MountState.codec.encode(np.zeros(14)))  # another layout entirely
    with pytest.raises(SampleError, match="non-finite value in c_semi"):
        DampingCommand.decode(DampingCommand(3, 0.003, np.array([1.0, np.nan, 3.0, 4.0])).encode())
    with pytest.raises(SampleError, match="malformed"):
        DampingCommand.decode(good[:20])
    with pytest.raises(SampleError, match="step"):
        DampingCommand.decode(DampingCommand(-1, 0.0, np.zeros(4)).encode())


def test_codec_reads_any_valid_encoding_of_its_layout():
    """Bytes other than the codec's own (here data_offset = 7) take the general parser, same values."""
    values = np.array([5.0, 0.005, 10.0, 20.0, 30.0, 40.0])
    codec = DampingCommand.codec
    layout = cdr.encode_layout(codec.dims, data_offset=7)
    other = layout + cdr.float64_array_prefix(codec.dims, codec.size)[len(layout) :] + values.astype("<f8").tobytes()
    own = DampingCommand(5, 0.005, values[2:]).encode()
    assert other != own and len(other) == len(own)
    np.testing.assert_array_equal(codec.decode(other), values)
    relabelled = other.replace(b"c_semi", b"c_semX")
    with pytest.raises(SampleError, match="unexpected layout: step.1., t.1., c_semX"):
        codec.decode(relabelled)


def test_plant_messages_cut_from_the_row_are_the_samples_encoded(short):
    """The plant node's per-step path (``Plant.observe_encoded``) gives the bytes of its samples' ``encode()``."""
    from shems_plant.plant import Plant

    plant = Plant(short)
    for k in range(50):
        assert plant.observe_encoded() == tuple(sample.encode() for sample in plant.observe()), k
        plant.advance(np.full(4, 300.0 * (k % 5)))


def test_cdr_bytes_match_rclpy_serialisation():
    rclpy_serialization = pytest.importorskip("rclpy.serialization")
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

    sample = BodyAccel(12, 0.012, np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, 3.0]))
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label=label, size=size, stride=size) for label, size in BodyAccel.codec.fields
    ]
    msg.data = sample.values().tolist()
    theirs = rclpy_serialization.serialize_message(msg)
    # same length and layout; Fast CDR leaves its alignment padding uninitialised, so compare decodes
    assert len(theirs) == len(sample.encode())
    assert rclpy_serialization.deserialize_message(sample.encode(), Float64MultiArray) == msg
    np.testing.assert_array_equal(BodyAccel.decode(theirs).values(), sample.values())
    assert rclpy_serialization.serialize_message(String(data='{"a": 1}')) == cdr.encode_string('{"a": 1}')
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = 3, 500
    assert rclpy_serialization.serialize_message(clock) == cdr.encode_clock(3_000_000_500)
    decoded = rclpy_serialization.deserialize_message(sample.encode(), Float64MultiArray)
    assert list(decoded.data) == sample.values().tolist()
