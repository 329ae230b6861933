"""MCAP log of a run, in the ``ros2`` profile, written by the batch simulator and the recorder alike.

Channels carry the CDR bytes of the contract topics (message encoding ``cdr``, schema encoding
``ros2msg`` with full definitions, ``offered_qos_profiles`` metadata), so rosbag2, Foxglove and
independent readers open the files. log_time and publish_time are the sample's simulation time.
The run information is stored both as the ``/shems/run_info`` channel and as a metadata record.
"""

from __future__ import annotations

import json
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, Mapping

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap.writer import CompressionType, Writer

from . import cdr
from .run_info import encode_json
from .contract import MESSAGE_DEFINITIONS, RUN_INFO, STATUS, TOPICS, Qos, channel_metadata, contract_topic
from .samples import BodyAccel, DampingCommand, ExcitationSample, MountState, SampleError

#: Name of the MCAP metadata record holding the run information (key ``json``).
RUN_INFO_METADATA = "shems_run_info"

SAMPLE_TYPES = {
    "/shems/mount_state": MountState,
    "/shems/body_accel": BodyAccel,
    "/shems/excitation": ExcitationSample,
    "/shems/damping_cmd": DampingCommand,
}


class LogError(RuntimeError):
    """A log that cannot be read at all (missing, not MCAP)."""


class LogWriter:
    """Writes contract messages to an MCAP file.

    Args:
        path: output file; parent directories are created.
        chunk_size: bytes per chunk. Each chunk reaches the operating system as soon as it is full
            (the file is unbuffered), so a killed writer loses at most the open chunk.
        topics: topic name -> (ROS type name, QoS) of the channels; the contract's names if None (the
            recorder passes the names the topics resolved to in its namespace, remappings included).
    """

    def __init__(self, path: str | Path, chunk_size: int = 256 * 1024,
                 topics: Mapping[str, tuple[str, Qos]] | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = _DirectFile(self.path)
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="shems")
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self.count = 0  #: messages written
        schemas: dict[str, int] = {}
        for topic, (type_name, qos) in (TOPICS if topics is None else topics).items():
            if type_name not in schemas:
                schemas[type_name] = self._writer.register_schema(
                    type_name, "ros2msg", MESSAGE_DEFINITIONS[type_name].encode()
                )
            self._channels[topic] = self._writer.register_channel(
                topic, "cdr", schemas[type_name], channel_metadata(type_name, qos)
            )
            self._sequence[topic] = 0
        self._closed = False

    def write(self, topic: str, time_ns: int, data: bytes) -> None:
        """Append the CDR bytes of one message of ``topic`` at simulation time ``time_ns``."""
        self._writer.add_message(self._channels[topic], log_time=time_ns, data=data,
                                 publish_time=time_ns, sequence=self._sequence[topic])
        self._sequence[topic] += 1
        self.count += 1

    def write_run_info(self, time_ns: int, info: dict[str, Any]) -> None:
        """Store the run information as the run_info channel and as a metadata record."""
        self.write(RUN_INFO, time_ns, encode_json(info))
        self.add_run_info_metadata(json.dumps(info, sort_keys=True))

    def write_raw_run_info(self, time_ns: int, data: bytes, topic: str = RUN_INFO) -> None:
        """Store an already encoded run_info message (the recorder's path) and its metadata record."""
        self.write(topic, time_ns, data)
        self.add_run_info_metadata(cdr.decode_string(data))

    def add_run_info_metadata(self, text: str) -> None:
        """The run information as the MCAP metadata record ``shems_run_info`` (key ``json``)."""
        self.add_metadata(RUN_INFO_METADATA, {"json": text})

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP metadata record ``name`` holding the string map ``data``."""
        self._writer.add_metadata(name, data)

    def close(self) -> None:
        """Write the summary and index and close the file (idempotent)."""
        if not self._closed:
            self._closed = True
            self._writer.finish()
            self._file.close()

    def __enter__(self) -> "LogWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _DirectFile:
    """A write-only file that hands every write straight to the operating system (no user-space buffer),
    so a killed process loses nothing the MCAP writer has already written out."""

    def __init__(self, path: Path) -> None:
        self._raw: IO[bytes] = open(path, "wb", buffering=0)

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self._raw.write(view):]
        return len(data)

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._raw.close()


@dataclass
class LogContent:
    """Everything read from a log.

    Attributes:
        samples: topic -> list of typed samples in file order (the four array topics).
        run_info: the run information of the run_info channel, or None.
        statuses: the status messages, decoded JSON, in order.
        counts: topic -> number of messages.
        warnings: problems met while reading (truncation, undecodable messages).
        complete: False when the file ended early or was corrupt.
    """

    samples: dict[str, list] = field(default_factory=dict)
    run_info: dict[str, Any] | None = None
    statuses: list[dict[str, Any]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    complete: bool = True


def iter_raw(path: str | Path, problems: list[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """Yield ``(topic, log_time_ns, data)`` of every message that can be read, in file order.

    A truncated or corrupt file stops the iteration at the damage with a note appended to
    ``problems`` (everything before it is yielded); a file that is not MCAP at all raises LogError.
    """
    path = Path(path)
    try:
        stream = open(path, "rb")
    except OSError as exc:
        raise LogError(f"{path}: cannot open ({exc.strerror})") from None
    with stream:
        if stream.read(8) != b"\x89MCAP0\r\n":
            raise LogError(f"{path}: not an MCAP file (bad magic)")
        stream.seek(0)
        reader = NonSeekingReader(stream, validate_crcs=True)
        try:
            for _schema, channel, message in reader.iter_messages(log_time_order=False):
                yield channel.topic, message.log_time, message.data
        except (McapError, EOFError, ValueError, KeyError, OSError, struct.error) as exc:
            note = f"{path}: log is truncated or corrupt after the readable part ({type(exc).__name__}: {exc})"
            if problems is None:
                warnings.warn(note, stacklevel=2)
            else:
                problems.append(note)


def read_log(path: str | Path, sample_topics: Iterable[str] | None = None) -> LogContent:
    """Read a log (see :class:`LogContent`); decode only ``sample_topics`` of the array topics (all if None)."""
    content = LogContent(samples={topic: [] for topic in SAMPLE_TYPES})
    wanted = set(SAMPLE_TYPES if sample_topics is None else sample_topics)
    damage: list[str] = []
    problems: list[str] = []
    for name, _time, data in iter_raw(path, damage):
        topic = contract_topic(name) or name  # a namespaced log (/car1/shems/...) reads as the contract's topics
        content.counts[topic] = content.counts.get(topic, 0) + 1
        try:
            if topic in wanted:
                content.samples[topic].append(SAMPLE_TYPES[topic].decode(data))
            elif topic == RUN_INFO and content.run_info is None:
                content.run_info = json.loads(cdr.decode_string(data))
            elif topic == STATUS:
                content.statuses.append(json.loads(cdr.decode_string(data)))
        except (SampleError, cdr.CdrError, ValueError) as exc:
            problems.append(f"{topic}: undecodable message skipped ({exc})")
    content.warnings = damage + problems
    content.complete = not damage
    return content
