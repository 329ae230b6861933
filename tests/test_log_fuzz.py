"""Damaged logs: each example of issue 11 as a regression test, then hypothesis fuzzing of a real log with
byte flips, cuts and crafted records, and of valid MCAP with crafted message contents -> figures over the
good samples or a named error, never a traceback."""

import json
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from shems_analysis.cli import _json_ready, table
from shems_analysis.report import ReportError, evaluate
from shems_controller.laws import make_law
from shems_msgs_py import cdr
from shems_msgs_py.contract import BODY_ACCEL, RUN_INFO, STATUS
from shems_msgs_py.log import LogError, LogWriter, iter_raw, read_log
from shems_msgs_py.samples import BodyAccel
from shems_sim.runner import simulate

CHUNK_PAYLOAD = 9 + 28 + 4 + len("zstd") + 8  # record head, times/size/crc, compression string, records length


@pytest.fixture(scope="module")
def log(params, tmp_path_factory):
    """A 0.6 s fuzzy3 run in small chunks (about 0.05 s each), with its bytes, chunk and metadata offsets."""
    folder = tmp_path_factory.mktemp("fuzz")
    simulate(params.replace(simulation={"duration": 0.6}), make_law("fuzzy3", 0, 2000), folder / "default.mcap")
    path = folder / "run.mcap"
    with LogWriter(path, chunk_size=16 * 1024) as writer:  # the same messages in small chunks
        for topic, time_ns, data in iter_raw(folder / "default.mcap"):
            if topic == RUN_INFO:
                writer.write_raw_run_info(time_ns, data)
            else:
                writer.write(topic, time_ns, data)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    chunks = sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)
    metadata = [(m.offset, m.length) for m in summary.metadata_indexes]
    assert len(chunks) >= 4 and metadata
    return path, path.read_bytes(), chunks, metadata[0]


def _steps(path: Path) -> list[int]:
    return [s.step for s in read_log(path, [BODY_ACCEL]).samples[BODY_ACCEL]]


def test_flip_that_breaks_zstd_skips_only_that_chunk(log, tmp_path):
    path, data, chunks, _ = log
    offset, _length = chunks[2]
    bad = bytearray(data)
    bad[offset + CHUNK_PAYLOAD] ^= 0xFF  # the zstd frame magic: decompression fails before any CRC check
    broken = tmp_path / "zstd.mcap"
    broken.write_bytes(bad)
    content = read_log(broken, [BODY_ACCEL])
    assert not content.complete
    assert any(w.startswith("compression: chunk at byte") and "zstd" in w for w in content.warnings), content.warnings
    steps, full = _steps(broken), _steps(path)
    assert 0 < len(steps) < len(full) and steps[0] == 0 and steps[-1] == full[-1]  # before and after the chunk
    e = evaluate(broken)
    assert e.row()["bridged_samples"] == len(full) - len(steps) and "damaged log" in e.run.marks[-1]


def test_flip_in_a_chunk_fails_its_crc_and_the_rest_is_read(log, tmp_path):
    path, data, chunks, _ = log
    offset, length = chunks[0]  # the chunk that holds the channel records
    bad = bytearray(data)
    record = bytes(bad[offset + CHUNK_PAYLOAD : offset + length])
    # recompress-free damage: change the stored CRC, so the content is (by its own check) wrong
    bad[offset + 9 + 24 : offset + 9 + 28] = struct.pack("<I", zlib.crc32(record) ^ 1)
    broken = tmp_path / "crc.mcap"
    broken.write_bytes(bad)
    content = read_log(broken, [BODY_ACCEL])
    assert any(w.startswith("CRC: chunk at byte") for w in content.warnings)
    assert any("read with the channel record of the summary" in w for w in content.warnings)
    assert (
        len(content.samples[BODY_ACCEL]) > 0.5 * len(_steps(path)) and content.run_info is None
    )  # run_info was in chunk 0


def test_corrupt_length_resumes_at_the_next_chunk(log, tmp_path):
    path, data, chunks, _ = log
    offset, _length = chunks[1]
    bad = bytearray(data)
    bad[offset + 1 : offset + 9] = struct.pack("<Q", 7)  # a length that lands mid-chunk
    broken = tmp_path / "length.mcap"
    broken.write_bytes(bad)
    content = read_log(broken, [BODY_ACCEL])
    assert any("reading on at the chunk at byte" in w for w in content.warnings), content.warnings
    assert _steps(broken)[-1] == _steps(path)[-1]


@pytest.mark.parametrize("where,layers", [(-20, {"CRC"}), (1, {"record", "CRC"})])
def test_flip_in_the_unused_metadata_record_keeps_the_whole_log(log, tmp_path, where, layers):
    """A flip in the metadata record's JSON (-20 from its end: nothing reads it, the data-section CRC tells)
    or in its length field (named, reading goes on at the next chunk); no message is lost either way."""
    path, data, _, (offset, length) = log
    bad = bytearray(data)
    bad[offset + (length if where < 0 else 0) + where] ^= 0x40
    broken = tmp_path / "meta.mcap"
    broken.write_bytes(bad)
    content = read_log(broken, [BODY_ACCEL])
    assert {w.split(":")[0] for w in content.warnings} == layers and content.complete == (where < 0)
    assert _steps(broken) == _steps(path)
    assert evaluate(broken).metrics["a_wb"].rms == evaluate(path).metrics["a_wb"].rms


def test_log_cut_before_the_first_chunk_ends_says_it_is_damaged(log, tmp_path):
    _, data, chunks, _ = log
    offset, length = chunks[0]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: offset + length // 2])
    content = read_log(cut)
    assert not content.complete and "truncated" in content.warnings[0]
    with pytest.raises(ReportError, match="the log is damaged: record: .*truncated"):
        evaluate(cut)


def _check(path: Path, clean_steps: int):
    """The contract on a damaged log: figures over the good samples (the evaluation, returned), or a named
    error (None)."""
    try:
        e = evaluate(path)
    except (LogError, ReportError) as exc:
        assert str(exc)
        return None
    assert all(np.isfinite(m.rms) for m in e.metrics.values())
    assert np.count_nonzero(e.series.good) <= clean_steps
    if e.diagnostics is not None:
        assert np.all(np.isfinite(e.diagnostics.c_semi_mean))
    return e


#: Examples per fuzz test: 25 keep the normal run to a few seconds; SHEMS_FUZZ_EXAMPLES=300 searches deeper.
FUZZ_EXAMPLES = int(os.environ.get("SHEMS_FUZZ_EXAMPLES", "25"))
FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@FUZZ
@given(flips=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=6))
def test_fuzz_byte_flips(log, tmp_path, flips):
    path, data, _, _ = log
    bad = bytearray(data)
    for where, mask in flips:
        bad[int(where * len(bad))] ^= mask
    target = tmp_path / "flip.mcap"
    target.write_bytes(bad)
    _check(target, len(_steps(path)))


@FUZZ
@given(keep=st.floats(0, 1))
def test_fuzz_cuts(log, tmp_path, keep):
    path, data, _, _ = log
    target = tmp_path / "cut.mcap"
    target.write_bytes(data[: int(keep * len(data))])
    _check(target, len(_steps(path)))


@FUZZ
@given(
    at=st.integers(0, 10**9),
    opcode=st.integers(0, 255),
    length=st.one_of(st.integers(0, 64), st.integers(0, 2**64 - 1)),
    body=st.binary(max_size=64),
)
def test_fuzz_crafted_records(log, tmp_path, at, opcode, length, body):
    """A record with any opcode, length field and body, inserted at a record boundary."""
    path, data, chunks, (meta_offset, _) = log
    boundaries = [8, meta_offset] + [offset for offset, _ in chunks]
    where = boundaries[at % len(boundaries)]
    target = tmp_path / "crafted.mcap"
    target.write_bytes(data[:where] + struct.pack("<BQ", opcode, length) + body + data[where:])
    _check(target, len(_steps(path)))


# --- crafted valid MCAP: every record intact, the messages' contents odd ---

odd_floats = st.floats() | st.sampled_from([0.0, -0.0, 1e308, -1e308, 1e-308, 2.0**63, 1e11, -1.0])
odd_steps = st.integers(0, 2**63) | odd_floats
json_scalars = st.none() | st.booleans() | st.integers() | odd_floats | st.text(max_size=5)
json_keys = st.sampled_from(
    [
        "law",
        "name",
        "settings",
        "c_min",
        "c_max",
        "mode",
        "parameters",
        "simulation",
        "duration",
        "control_period",
        "road",
        "speed_kmh",
        "road_class",
        "excitation",
        "rpm",
        "mounts",
        "k_en",
        "topics",
        "state",
        "step",
        "counters",
        "failsafe_steps",
        "reason",
        "command_age_steps",
        "/shems/body_accel",
        "/shems/run_info",
    ]
) | st.text(max_size=4)
json_trees = st.recursive(
    json_scalars, lambda c: st.lists(c, max_size=3) | st.dictionaries(json_keys, c, max_size=4), max_leaves=20
)


def _set(tree: dict, path: list[str], value) -> dict:
    """``tree`` with the value at the key path replaced (created where missing)."""
    holder = tree
    for key in path[:-1]:
        if not isinstance(holder.get(key), dict):
            holder[key] = {}
        holder = holder[key]
    holder[path[-1]] = value
    return tree


@FUZZ
@given(
    body=st.lists(st.tuples(odd_steps, odd_floats, st.tuples(odd_floats, odd_floats, odd_floats)), max_size=4),
    info_edits=st.lists(st.tuples(st.lists(json_keys, min_size=1, max_size=3), json_trees), max_size=3),
    info_whole=st.none() | json_trees,
    statuses=st.lists(json_trees, max_size=3),
    log_time=st.integers(0, 2**64 - 1),
)
def test_fuzz_crafted_messages_in_a_valid_log(log, tmp_path, body, info_edits, info_whole, statuses, log_time):
    """Intact MCAP whose messages hold odd steps, times, values, run_info shapes and statuses: figures over
    the good samples that print as finite numbers or None (no 309-digit integer, no NaN in JSON), or a
    named error."""
    path, _, _, _ = log
    info = json.loads(cdr.decode_string(next(d for t, _, d in iter_raw(path) if t == RUN_INFO)))
    for keys, value in info_edits:
        _set(info, keys, value)
    target = tmp_path / "odd.mcap"
    with LogWriter(target) as w:
        for topic, time_ns, data in iter_raw(path):
            w.write(
                topic,
                time_ns,
                cdr.encode_string(json.dumps(info if info_whole is None else info_whole))
                if topic == RUN_INFO
                else data,
            )
        for step, t, accel in body:
            w.write(BODY_ACCEL, log_time, BodyAccel(step, t, np.array(accel), np.zeros(3)).encode())
        for status in statuses:
            w.write(STATUS, log_time, cdr.encode_string(json.dumps(status)))
    e = _check(target, len(_steps(path)) + len(body))
    if e is None:
        return
    row = e.row()
    json.dumps(_json_ready(row), allow_nan=False)
    assert all(len(repr(v)) < 100 for v in row.values() if not isinstance(v, str)), row
    assert "nan" not in table([row]).split("\n", 2)[2].lower().split("(")[0]
