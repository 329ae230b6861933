"""LogWriter against the ``mcap`` library: the same calls give the same file, byte for byte; kill safety."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import SeekingReader
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from shems_msgs_py.contract import (
    DATA_QOS,
    FLOAT64_MULTI_ARRAY,
    LATCHED_QOS,
    MESSAGE_DEFINITIONS,
    STRING,
    TOPICS,
    channel_metadata,
)
from shems_msgs_py.log import RUN_INFO_METADATA, LogError, LogWriter, iter_raw

#: Namespaced topics of another type order (the channel set a remapped recorder registers).
NAMESPACED = {
    "/car1/shems/status": (STRING, LATCHED_QOS),
    "/car1/shems/body_accel": (FLOAT64_MULTI_ARRAY, DATA_QOS),
    "/car1/shems/damping_cmd": (FLOAT64_MULTI_ARRAY, DATA_QOS),
}


def mcap_library_file(path: Path, topics, calls, chunk_size: int) -> bytes:
    """The file the mcap library's writer makes of ``calls``, registered the way LogWriter documents."""
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD, enable_data_crcs=True)
        writer.start(profile="ros2", library="shems")
        schemas, channels, sequence = {}, {}, {}
        for topic, (type_name, qos) in topics.items():
            if type_name not in schemas:
                schemas[type_name] = writer.register_schema(
                    type_name, "ros2msg", MESSAGE_DEFINITIONS[type_name].encode()
                )
            channels[topic] = writer.register_channel(
                topic, "cdr", schemas[type_name], channel_metadata(type_name, qos)
            )
            sequence[topic] = 0
        for call in calls:
            if call[0] == "metadata":
                writer.add_metadata(RUN_INFO_METADATA, {"json": call[1]})
            else:
                _, topic, time_ns, data = call
                writer.add_message(
                    channels[topic], log_time=time_ns, data=data, publish_time=time_ns, sequence=sequence[topic]
                )
                sequence[topic] += 1
        writer.finish()
    return path.read_bytes()


def shems_file(path: Path, topics, calls, chunk_size: int) -> bytes:
    with LogWriter(path, chunk_size=chunk_size, topics=topics) as writer:
        for call in calls:
            if call[0] == "metadata":
                writer.add_run_info_metadata(call[1])
            else:
                writer.write(*call[1:])
    assert writer.count == sum(call[0] == "message" for call in calls)
    return path.read_bytes()


def calls_strategy(topics):
    message = st.tuples(
        st.just("message"), st.sampled_from(sorted(topics)), st.integers(0, 2**40), st.binary(max_size=400)
    )
    metadata = st.tuples(st.just("metadata"), st.text(max_size=40))
    return st.lists(st.one_of(message, message, message, metadata), max_size=300)


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_same_calls_same_bytes_as_the_mcap_writer(tmp_path_factory, data):
    """Random message sizes, topics, unordered times and metadata, chunk sizes from one message per chunk
    up to a single chunk; the contract's channels and namespaced ones."""
    topics = data.draw(st.sampled_from([None, NAMESPACED]))
    calls = data.draw(calls_strategy(TOPICS if topics is None else topics))
    chunk_size = data.draw(st.sampled_from([1, 700, 4096, 256 * 1024]))
    tmp = tmp_path_factory.mktemp("w")
    theirs = mcap_library_file(tmp / "mcap.mcap", TOPICS if topics is None else topics, calls, chunk_size)
    ours = shems_file(tmp / "shems.mcap", topics, calls, chunk_size)
    assert ours == theirs


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_rows_of_messages_same_bytes_as_the_mcap_writer(tmp_path_factory, data):
    """write_rows (a batch run's block of steps, one message per topic and step) against the mcap library's
    writer given the same messages one by one: blocks of 0..60 steps of 1..4 topics with fixed sizes per
    topic, single messages and metadata between blocks, chunk sizes from one message per chunk up."""
    topics = sorted(TOPICS)
    chunk_size = data.draw(st.sampled_from([1, 300, 700, 4096, 256 * 1024]))
    blocks = data.draw(
        st.lists(
            st.tuples(
                st.lists(
                    st.tuples(st.sampled_from(topics), st.integers(0, 90)),
                    min_size=1,
                    max_size=4,
                    unique_by=lambda column: column[0],
                ),
                st.lists(st.integers(0, 2**40), max_size=60),
                st.integers(0, 255),
                st.one_of(st.none(), st.text(max_size=20)),
            ),
            max_size=6,
        )
    )
    calls = []
    tmp = tmp_path_factory.mktemp("w")
    with LogWriter(tmp / "shems.mcap", chunk_size=chunk_size) as writer:
        for columns, times, fill, metadata in blocks:
            payloads = [
                (np.arange(len(times) * size, dtype=np.uint8) + fill).reshape(len(times), size) for _, size in columns
            ]
            writer.write_rows([topic for topic, _ in columns], np.array(times, dtype=np.uint64), payloads)
            for k, time_ns in enumerate(times):
                calls += [("message", topic, time_ns, p[k].tobytes()) for (topic, _), p in zip(columns, payloads)]
            if metadata is not None:
                writer.add_run_info_metadata(metadata)
                calls.append(("metadata", metadata))
    assert writer.count == sum(call[0] == "message" for call in calls)
    theirs = mcap_library_file(tmp / "mcap.mcap", TOPICS, calls, chunk_size)
    assert (tmp / "shems.mcap").read_bytes() == theirs


def test_rows_refused_clearly(tmp_path):
    with LogWriter(tmp_path / "r.mcap") as writer:
        with pytest.raises(LogError, match="no channel for topic '/nope'"):
            writer.write_rows(["/nope"], np.zeros(1, dtype=np.int64), [np.zeros((1, 3), dtype=np.uint8)])
        with pytest.raises(LogError, match=r"integers in 0 \.\. 2\^64 - 1"):
            writer.write_rows([sorted(TOPICS)[0]], np.array([-1]), [np.zeros((1, 3), dtype=np.uint8)])
        with pytest.raises(LogError, match="twice"):
            writer.write_rows(
                [sorted(TOPICS)[0]] * 2, np.zeros(1, dtype=np.int64), [np.zeros((1, 3), dtype=np.uint8)] * 2
            )
        with pytest.raises(LogError, match="one per topic"):
            writer.write_rows([sorted(TOPICS)[0]], np.zeros(2, dtype=np.int64), [np.zeros((1, 3), dtype=np.uint8)])
        with pytest.raises(LogError, match="uint8 payloads"):
            writer.write_rows([sorted(TOPICS)[0]], np.zeros(1, dtype=np.int64), [np.full((1, 3), 1.7)])
    assert writer.count == 0


def test_records_and_index_as_the_mcap_readers_see_them(tmp_path):
    """The record stream (CRCs checked) and the indexed read agree with what was written."""
    calls = [
        ("message", topic, 1000 * k, bytes([k % 256]) * (k % 97))
        for k in range(2000)
        for topic in ("/shems/body_accel", "/shems/damping_cmd")
    ]
    calls.insert(0, ("metadata", '{"seed": 1}'))  # before the first message: before the first chunk
    ours = shems_file(tmp_path / "a.mcap", None, calls, 4096)
    assert ours == mcap_library_file(tmp_path / "b.mcap", TOPICS, calls, 4096)
    with open(tmp_path / "a.mcap", "rb") as stream:  # chunks opened, chunk and data-section CRCs checked
        inside = [type(r).__name__ for r in StreamReader(stream, skip_magic=False, validate_crcs=True).records]
    with open(tmp_path / "a.mcap", "rb") as stream:
        records = list(StreamReader(stream, skip_magic=False, emit_chunks=True).records)
    kinds = [type(r).__name__ for r in records]
    assert kinds[:3] == ["Header", "Metadata", "Chunk"] and kinds[-2:] == ["SummaryOffset", "Footer"]
    # schemas as first needed, in TOPICS order: Clock, Float64MultiArray (4 channels), String (2 channels)
    assert inside[2:12] == ["Schema", "Channel", "Schema"] + ["Channel"] * 4 + ["Schema", "Channel", "Channel"]
    pairs = sum(len(r.message_index_offsets) for r in records if type(r).__name__ == "ChunkIndex")
    assert inside.count("Message") == 4000 and inside.count("MessageIndex") == pairs  # one per channel and chunk
    assert kinds.count("Chunk") > 10 and kinds.count("Chunk") == kinds.count("ChunkIndex")
    statistics = next(r for r in records if type(r).__name__ == "Statistics")
    assert statistics.message_count == 4000 and statistics.chunk_count == kinds.count("Chunk")
    assert (statistics.message_start_time, statistics.message_end_time) == (0, 1999 * 1000)
    with open(tmp_path / "a.mcap", "rb") as stream:
        reader = SeekingReader(stream, validate_crcs=True)  # reads through the summary, chunk and message indexes
        indexed = [(c.topic, m.log_time, m.data, m.sequence) for _s, c, m in reader.iter_messages(log_time_order=False)]
        window = [m.log_time for _s, _c, m in reader.iter_messages(starting_at=500_000, ending_before=501_000)]
    written = [(topic, t, data) for kind, topic, t, data in (c for c in calls if c[0] == "message")]
    assert [row[:3] for row in indexed] == written
    assert [row[3] for row in indexed if row[0] == "/shems/damping_cmd"] == list(range(2000))
    assert window == [500_000, 500_000]


def test_unknown_topic_is_a_clear_error(tmp_path):
    with LogWriter(tmp_path / "a.mcap") as writer, pytest.raises(LogError, match="no channel for topic '/other'"):
        writer.write("/other", 0, b"")


KILLED = """
import os, signal, sys
from shems_msgs_py.log import LogWriter
writer = LogWriter(sys.argv[1], chunk_size=2000)
for k in range(1000):
    writer.write("/shems/body_accel", 1000 * k, k.to_bytes(4, "little") * 25)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_killed_writer_loses_at_most_the_open_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    done = subprocess.run([sys.executable, "-c", KILLED, str(path)], timeout=60)
    assert done.returncode == -signal.SIGKILL
    problems: list = []
    read = list(iter_raw(path, problems))
    assert problems and all(note.lost for note in problems) and "truncated" in str(problems[-1])
    per_chunk = 2000 // (31 + 100) + 1  # messages in one chunk: 31 bytes of record head + 100 of data
    assert 1000 - per_chunk <= len(read) < 1000
    assert [data for _t, _time, data in read] == [k.to_bytes(4, "little") * 25 for k in range(len(read))]
    assert os.path.getsize(path) > 0


def test_a_time_that_is_no_time_is_refused_and_the_log_stays_whole(tmp_path):
    path = tmp_path / "a.mcap"
    with LogWriter(path, chunk_size=100) as writer:
        writer.write("/shems/body_accel", 1000, b"first")
        for bad in (-1, 2**64):
            with pytest.raises(LogError, match=rf"/shems/body_accel: log time {bad} ns is not a time"):
                writer.write("/shems/body_accel", bad, b"bad")
        writer.write("/shems/body_accel", 2000, b"second")
    with pytest.raises(LogError, match="the log is closed"):
        writer.write("/shems/body_accel", 3000, b"late")
    problems: list = []
    read = list(iter_raw(path, problems))
    assert read == [("/shems/body_accel", 1000, b"first"), ("/shems/body_accel", 2000, b"second")]
    assert not problems


def test_a_write_that_fails_midway_leaves_true_counts(tmp_path, monkeypatch):
    """An OS error while a chunk of a block is written: the writer's counts and sequences are those of the
    messages handed to the file so far, as with write() per message (no message counted twice or lost)."""
    topics = sorted(TOPICS)[:2]
    payloads = [np.zeros((50, 40), dtype=np.uint8), np.ones((50, 10), dtype=np.uint8)]
    counts = []
    for rows in (True, False):
        writer = LogWriter(tmp_path / f"{rows}.mcap", chunk_size=300)
        emitted = []

        def failing_emit(data, emitted=emitted, real=writer._emit):
            if len(emitted) == 3:
                raise OSError("disk full")
            emitted.append(data)
            real(data)

        monkeypatch.setattr(writer, "_emit", failing_emit)
        with pytest.raises(OSError, match="disk full"):
            if rows:
                writer.write_rows(topics, np.arange(50), payloads)
            else:
                for k in range(50):
                    for topic, payload in zip(topics, payloads):
                        writer.write(topic, k, payload[k].tobytes())
        counts.append((writer.count, [writer._channels[t].sequence for t in topics]))
    assert counts[0] == counts[1] and counts[0][0] > 0
