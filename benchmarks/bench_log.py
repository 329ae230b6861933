"""Log writing: us per message of shems' LogWriter against the ``mcap`` library's writer, same messages, same run.

The messages are those of the 10 s default batch run (passive law; 5 messages per step, run_info and
2 statuses: 50,003), read back from a log written first; both writers then write them with the same
chunk size (256 KiB), zstd compression, indexes and CRCs, into unbuffered files. Alternating rounds,
best of each; CPU time of this process (user + system, so the unbuffered writes count), which other
load on a shared machine disturbs less than wall time.
A third contender is ``write_rows``, blocks of 1024 steps as the batch runner writes them.
Goal: <= 2 us per message for LogWriter.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from shems_controller.laws import make_law
from shems_msgs_py.contract import MESSAGE_DEFINITIONS, TOPICS, channel_metadata
from shems_msgs_py.log import LogWriter, iter_raw
from shems_plant.params import defaults
from shems_sim.runner import BLOCK_STEPS, STEP_TOPICS, simulate

CHUNK = 256 * 1024  #: LogWriter's default chunk size, bytes
ROUNDS = 5


def write_shems(path: Path, messages: list[tuple[str, int, bytes]]) -> float:
    """CPU seconds to write ``messages`` with LogWriter (open to close)."""
    start = time.process_time()
    with LogWriter(path, chunk_size=CHUNK) as writer:
        for topic, time_ns, data in messages:
            writer.write(topic, time_ns, data)
    return time.process_time() - start


def write_shems_rows(path: Path, messages: list[tuple[str, int, bytes]]) -> float:
    """CPU seconds to write ``messages`` with LogWriter, the steps as one ``write_rows`` block per 1024 steps
    (as the batch runner does), the other messages one by one; the payload arrays are built beforehand."""
    steps = [m for m in messages if m[0] in STEP_TOPICS]
    others = [m for m in messages if m[0] not in STEP_TOPICS]
    k = len(steps) // len(STEP_TOPICS)
    times = np.array([t for topic, t, _ in steps if topic == STEP_TOPICS[0]], dtype=np.int64)
    payloads = [
        np.frombuffer(b"".join(data for name, _, data in steps if name == topic), dtype=np.uint8).reshape(k, -1)
        for topic in STEP_TOPICS
    ]
    head, tail = others[:-1], others[-1:]  # run_info, law, status before the steps; the final status after
    start = time.process_time()
    with LogWriter(path, chunk_size=CHUNK) as writer:
        for topic, time_ns, data in head:
            writer.write(topic, time_ns, data)
        for first in range(0, k, BLOCK_STEPS):
            block = slice(first, first + BLOCK_STEPS)
            writer.write_rows(STEP_TOPICS, times[block], [p[block] for p in payloads])
        for topic, time_ns, data in tail:
            writer.write(topic, time_ns, data)
    return time.process_time() - start


def write_mcap(path: Path, messages: list[tuple[str, int, bytes]]) -> float:
    """CPU seconds to write ``messages`` with mcap's Writer, registered and called as LogWriter did before."""
    start = time.process_time()
    with open(path, "wb", buffering=0) as raw:
        writer = Writer(_Unbuffered(raw), chunk_size=CHUNK, compression=CompressionType.ZSTD, enable_data_crcs=True)
        writer.start(profile="ros2", library="shems")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        sequence: dict[str, int] = {}
        for topic, (type_name, qos) in TOPICS.items():
            if type_name not in schemas:
                schemas[type_name] = writer.register_schema(
                    type_name, "ros2msg", MESSAGE_DEFINITIONS[type_name].encode()
                )
            channels[topic] = writer.register_channel(
                topic, "cdr", schemas[type_name], channel_metadata(type_name, qos)
            )
            sequence[topic] = 0
        for topic, time_ns, data in messages:
            writer.add_message(
                channels[topic], log_time=time_ns, data=data, publish_time=time_ns, sequence=sequence[topic]
            )
            sequence[topic] += 1
        writer.finish()
    return time.process_time() - start


class _Unbuffered:
    """Every write straight to the OS, as LogWriter does (mcap would wrap a raw file in a BufferedWriter)."""

    def __init__(self, raw) -> None:
        self.raw = raw

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self.raw.write(view) :]
        return len(data)

    def tell(self) -> int:
        return self.raw.tell()


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "run.mcap"
        simulate(defaults(), make_law("passive", 0.0, 2000.0), source)
        messages = list(iter_raw(source))
        ours, rows, theirs = [], [], []
        for _ in range(ROUNDS):
            ours.append(write_shems(Path(tmp) / "shems.mcap", messages))
            rows.append(write_shems_rows(Path(tmp) / "rows.mcap", messages))
            theirs.append(write_mcap(Path(tmp) / "mcap.mcap", messages))
        files = [(Path(tmp) / name).read_bytes() for name in ("shems.mcap", "rows.mcap", "mcap.mcap")]
        same = files[0] == files[1] == files[2]
    n = len(messages)
    print(f"{n} messages of the 10 s default batch run, chunk {CHUNK // 1024} KiB, zstd, best of {ROUNDS}")
    print(f"  shems LogWriter:  {1e6 * min(ours) / n:5.2f} us per message ({min(ours):.3f} s)")
    print(f"  shems write_rows: {1e6 * min(rows) / n:5.2f} us per message ({min(rows):.3f} s)")
    print(f"  mcap Writer:      {1e6 * min(theirs) / n:5.2f} us per message ({min(theirs):.3f} s)")
    print(f"  ratio mcap / shems: {min(theirs) / min(ours):.1f}x (write), {min(theirs) / min(rows):.1f}x (write_rows)")
    print(f"  files identical: {same}")


if __name__ == "__main__":
    main()
