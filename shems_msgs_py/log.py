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
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import zstandard

from . import cdr
from .contract import MESSAGE_DEFINITIONS, RUN_INFO, STATUS, TOPICS, Qos, channel_metadata, contract_topic
from .files import open_input
from .mcap_scan import CHANNEL, CHUNK, DATA_END, FOOTER, HEADER, MAGIC, MESSAGE, SCHEMA, Note, scan
from .run_info import encode_json
from .samples import BodyAccel, DampingCommand, ExcitationSample, MountState, SampleError

#: Name of the MCAP metadata record holding the run information (key ``json``).
RUN_INFO_METADATA = "shems_run_info"

SAMPLE_TYPES: dict[str, type[MountState | BodyAccel | ExcitationSample | DampingCommand]] = {
    "/shems/mount_state": MountState,
    "/shems/body_accel": BodyAccel,
    "/shems/excitation": ExcitationSample,
    "/shems/damping_cmd": DampingCommand,
}


#: Largest log read, bytes: the reader holds the whole file in memory, so the limit is that of a run's
#: memory (``shems_plant.plausibility.MEMORY_LIMIT``, 2 GiB); the default run's log is ~2 MB per simulated
#: second (all topics at 1 kHz), so this is about 15 minutes of simulated driving, beyond any ride study.
MAX_LOG_BYTES = 2 * 1024**3
#: Most bytes the chunks of one log may decompress to, all together: four times the largest log. Our logs'
#: zstd chunks hold 2.6 times their size (measured on a 5 s fuzzy9 run), so a log within MAX_LOG_BYTES stays
#: within it; a few kB of zstd can declare gigabytes, and every chunk's declared size is checked against
#: what is left before it is decompressed.
MAX_UNCOMPRESSED_BYTES = 4 * MAX_LOG_BYTES


class LogError(RuntimeError):
    """A log that cannot be read at all (missing, not MCAP)."""


class LogWriter:
    """Writes contract messages to an MCAP file, chunk by chunk, from pre-encoded records.

    The records are the ones the ``mcap`` library's writer produces for the same calls (same chunking,
    message indexes, chunk indexes, statistics, summary and summary offsets, zstd level 3, chunk and
    data-section CRCs), at about a quarter of its CPU time per message: a message is one struct pack and two
    appends to the open chunk. The schemas and channels open the first chunk and are repeated in the
    summary.

    Args:
        path: output file; parent directories are created.
        chunk_size: uncompressed bytes after which a chunk is closed. Each chunk reaches the operating
            system as soon as it is closed (the file is unbuffered), so a killed writer loses at most the
            open chunk.
        topics: topic name -> (ROS type name, QoS) of the channels; the contract's names if None (the
            recorder passes the names the topics resolved to in its namespace, remappings included).
    """

    def __init__(
        self, path: str | Path, chunk_size: int = 256 * 1024, topics: Mapping[str, tuple[str, Qos]] | None = None
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.count = 0  #: messages written
        self._chunk_size = chunk_size
        self._compress = zstandard.ZstdCompressor(level=3).compress  # the mcap writer's level
        self._channels: dict[str, _Channel] = {}
        self._schemas: list[bytes] = []  # Schema records, for the summary
        registrations: list[bytes] = []  # Schema and Channel records in registration order, open chunk 1
        schema_ids: dict[str, int] = {}
        for topic, (type_name, qos) in (TOPICS if topics is None else topics).items():
            if type_name not in schema_ids:
                schema_ids[type_name] = len(schema_ids) + 1
                definition = MESSAGE_DEFINITIONS[type_name].encode()
                self._schemas.append(
                    _record(
                        SCHEMA,
                        _U16.pack(schema_ids[type_name]),
                        _string(type_name),
                        _string("ros2msg"),
                        _U32.pack(len(definition)),
                        definition,
                    )
                )
                registrations.append(self._schemas[-1])
            channel = _Channel(
                len(self._channels) + 1,
                _record(
                    CHANNEL,
                    struct.pack("<HH", len(self._channels) + 1, schema_ids[type_name]),
                    _string(topic),
                    _string("cdr"),
                    _string_map(channel_metadata(type_name, qos)),
                ),
            )
            self._channels[topic] = channel
            registrations.append(channel.record)
        self._chunk = bytearray(b"".join(registrations))
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._message_counts: dict[int, int] = {}  # channel id -> messages, in order of the first message
        self._start_time: int | None = None  # log_time range of all messages, ns
        self._end_time = 0
        self._offset = 0  # bytes written to the file
        self._crc = 0  # CRC-32 of the file so far (magic included, as the mcap readers check it)
        self._file: IO[bytes] = open(self.path, "wb", buffering=0)
        self._closed = False
        self._emit(MAGIC + _record(HEADER, _string("ros2"), _string("shems")))

    def write(self, topic: str, time_ns: int, data: bytes) -> None:
        """Append the CDR bytes of one message of ``topic`` at simulation time ``time_ns``."""
        try:
            channel = self._channels[topic]
            head = _MESSAGE.pack(MESSAGE, 22 + len(data), channel.id, channel.sequence, time_ns, time_ns)
        except KeyError:
            why = "the log is closed" if self._closed else f"no channel for topic {topic!r}"
            raise LogError(f"{self.path}: {why}") from None
        except struct.error:  # nothing is changed: the log stays as it was
            raise LogError(f"{self.path}: {topic}: log time {time_ns!r} ns is not a time (0 .. 2^64 - 1)") from None
        chunk = self._chunk
        channel.index += (time_ns, len(chunk))
        chunk += head
        chunk += data
        channel.sequence += 1
        self.count += 1
        if len(chunk) > self._chunk_size:
            self._close_chunk()

    def write_rows(self, topics: Sequence[str], times_ns: np.ndarray, payloads: Sequence[np.ndarray]) -> None:
        """Append, for every time ``times_ns[k]`` (K,) in turn, one message of each of ``topics`` in order, the
        CDR bytes of ``topics[i]``'s message being the row ``payloads[i][k]`` ((K, L_i) uint8).

        The file is byte for byte the one of the K * len(topics) :meth:`write` calls in that order (same
        chunks, indexes and sequence numbers), at a small part of their cost: the records are built as
        one array and a chunk is cut where :meth:`write` would close it.
        """
        try:
            channels = [self._channels[topic] for topic in topics]
        except KeyError as exc:
            why = "the log is closed" if self._closed else f"no channel for topic {exc.args[0]!r}"
            raise LogError(f"{self.path}: {why}") from None
        if len(set(topics)) < len(topics):
            raise LogError(f"{self.path}: write_rows: a topic given twice in {list(topics)}")
        times = np.asarray(times_ns)
        if (
            times.ndim != 1
            or len(payloads) != len(channels)
            or any(not isinstance(p, np.ndarray) or p.dtype != np.uint8 for p in payloads)
            or any(p.ndim != 2 or p.shape[0] != times.size for p in payloads)
        ):
            raise LogError(f"{self.path}: write_rows needs K times and (K, L) uint8 payloads, one per topic")
        if times.size and not (times.dtype.kind in "iu" and times.min() >= 0):
            raise LogError(f"{self.path}: log times must be integers in 0 .. 2^64 - 1 ns, got {times.dtype} values")
        count = times.size
        layout = []
        for i, payload in enumerate(payloads):
            layout += [(f"head{i}", _MESSAGE_ROW), (f"data{i}", np.uint8, (payload.shape[1],))]
        rows = np.empty(count, dtype=np.dtype(layout))
        for i, (channel, payload) in enumerate(zip(channels, payloads)):
            head = rows[f"head{i}"]
            head["opcode"], head["length"], head["channel"] = MESSAGE, 22 + payload.shape[1], channel.id
            head["sequence"] = channel.sequence + np.arange(count)
            head["log_time"] = head["publish_time"] = times
            rows[f"data{i}"] = payload
        block = rows.tobytes()
        # offsets of the messages in the block, message m = k * len(topics) + i
        sizes = np.array([_MESSAGE.size + p.shape[1] for p in payloads])
        ends = (np.arange(count)[:, None] * sizes.sum() + np.cumsum(sizes)[None, :]).ravel()
        first = 0  # first message not yet in a chunk
        while first < ends.size:
            base = int(ends[first - 1]) if first else 0
            opened = len(self._chunk)
            # write() closes the chunk after the first message that takes it beyond chunk_size
            last = min(int(np.searchsorted(ends, self._chunk_size - opened + base, side="right")), ends.size - 1)
            for i, channel in enumerate(channels):
                k = np.arange(-(-(first - i) // len(channels)), (last - i) // len(channels) + 1)
                entries = np.empty((k.size, 2), dtype=np.uint64)
                entries[:, 0] = times[k]
                entries[:, 1] = opened + ends[k * len(channels) + i] - sizes[i] - base
                channel.index += entries.ravel().tolist()
                channel.sequence += k.size
            self._chunk += block[base : ends[last]]
            self.count += last + 1 - first
            first = last + 1
            if len(self._chunk) > self._chunk_size:  # counts first: a failed write leaves them true
                self._close_chunk()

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

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An MCAP metadata record ``name`` holding the string map ``data``, written at once (before the
        open chunk, as the mcap writer does)."""
        record = _record(_METADATA, _string(name), _string_map(data))
        self._metadata_indexes.append(
            _record(_METADATA_INDEX, struct.pack("<QQ", self._offset, len(record)), _string(name))
        )
        self._emit(record)

    def close(self) -> None:
        """Write the open chunk, the summary and the footer and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        channels = self._channels
        try:
            self._close_chunk()
            self._emit(_record(DATA_END, _U32.pack(self._crc)))
            counts = b"".join(struct.pack("<HQ", cid, n) for cid, n in self._message_counts.items())
            statistics = _record(
                _STATISTICS,
                struct.pack(
                    "<QHIIIIQQI",
                    self.count,
                    len(self._schemas),
                    len(channels),
                    0,
                    len(self._metadata_indexes),
                    len(self._chunk_indexes),
                    self._start_time or 0,
                    self._end_time,
                    len(counts),
                ),
                counts,
            )
            groups = [
                (SCHEMA, self._schemas),
                (CHANNEL, [c.record for c in channels.values()]),
                (_STATISTICS, [statistics]),
                (_CHUNK_INDEX, self._chunk_indexes),
                (_ATTACHMENT_INDEX, []),
                (_METADATA_INDEX, self._metadata_indexes),
            ]
            summary: list[bytes] = []
            offsets: list[bytes] = []
            position = summary_start = self._offset
            for opcode, records in groups:
                summary.append(b"".join(records))
                offsets.append(_record(_SUMMARY_OFFSET, struct.pack("<BQQ", opcode, position, len(summary[-1]))))
                position += len(summary[-1])
            footer = _RECORD.pack(FOOTER, 20) + struct.pack("<QQ", summary_start, position)
            summary_crc = zlib.crc32(footer, zlib.crc32(b"".join(summary + offsets)))
            self._emit(b"".join(summary + offsets) + footer + _U32.pack(summary_crc) + MAGIC)
        finally:
            self._channels = {}  # later writes fail with "the log is closed"
            self._file.close()

    def _close_chunk(self) -> None:
        """Compress the open chunk and write it with its message indexes (nothing if it holds no message)."""
        chunk = self._chunk
        used = [c for c in self._channels.values() if c.index]
        if not used:
            return
        used.sort(key=lambda c: c.index[1])  # the order of their first message in the chunk
        start = min(min(c.index[0::2]) for c in used)
        end = max(0, max(max(c.index[0::2]) for c in used))
        compressed = self._compress(chunk)
        record = _record(
            CHUNK,
            struct.pack("<QQQI", start, end, len(chunk), zlib.crc32(chunk)),
            _string("zstd"),
            _U64.pack(len(compressed)),
            compressed,
        )
        indexes: list[bytes] = []
        position = self._offset + len(record)
        offsets = bytearray()
        for channel in used:
            offsets += struct.pack("<HQ", channel.id, position)
            indexes.append(
                _record(
                    _MESSAGE_INDEX,
                    struct.pack(f"<HI{len(channel.index)}Q", channel.id, 8 * len(channel.index), *channel.index),
                )
            )
            position += len(indexes[-1])
            self._message_counts.setdefault(channel.id, 0)
            self._message_counts[channel.id] += len(channel.index) // 2
            channel.index = []
        self._chunk_indexes.append(
            _record(
                _CHUNK_INDEX,
                struct.pack("<QQQQI", start, end, self._offset, len(record), len(offsets)),
                offsets,
                _U64.pack(position - self._offset - len(record)),
                _string("zstd"),
                struct.pack("<QQ", len(compressed), len(chunk)),
            )
        )
        self._start_time = start if self._start_time is None else min(start, self._start_time)
        self._end_time = max(end, self._end_time)
        self._chunk = bytearray()
        self._emit(record + b"".join(indexes))

    def _emit(self, data: bytes) -> None:
        """Hand ``data`` to the operating system (no user-space buffer), keeping offset and CRC."""
        self._crc = zlib.crc32(data, self._crc)
        self._offset += len(data)
        view = memoryview(data)
        while view:
            view = view[self._file.write(view) :]

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Channel:
    """A channel of the writer: id, Channel record, next sequence number, open chunk's (log_time, offset)s."""

    __slots__ = ("id", "index", "record", "sequence")

    def __init__(self, channel_id: int, record: bytes) -> None:
        self.id = channel_id
        self.record = record
        self.sequence = 0
        self.index: list[int] = []  # log_time, offset, log_time, offset, ... of the open chunk


# MCAP records (https://mcap.dev/spec): opcode u8, content length u64, fields little endian; strings and
# maps prefixed by their byte length u32. The opcodes the reader needs too come from mcap_scan.
_MESSAGE_INDEX, _CHUNK_INDEX, _ATTACHMENT_INDEX, _STATISTICS, _METADATA, _METADATA_INDEX, _SUMMARY_OFFSET = (
    0x07,
    0x08,
    0x0A,
    0x0B,
    0x0C,
    0x0D,
    0x0E,
)
_RECORD = struct.Struct("<BQ")
_MESSAGE = struct.Struct("<BQHIQQ")  # record head, channel_id, sequence, log_time, publish_time
_MESSAGE_ROW = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


def _record(opcode: int, *fields: bytes | bytearray) -> bytes:
    body = b"".join(fields)
    return _RECORD.pack(opcode, len(body)) + body


def _string(text: str) -> bytes:
    raw = text.encode()
    return _U32.pack(len(raw)) + raw


def _string_map(items: Mapping[str, str]) -> bytes:
    body = b"".join(_string(key) + _string(value) for key, value in items.items())
    return _U32.pack(len(body)) + body


@dataclass
class LogContent:
    """Everything read from a log.

    Attributes:
        samples: topic -> list of typed samples in file order (the four array topics).
        run_info: the run information of the run_info channel (a JSON object; sections that are not
            objects are dropped with a warning), or None.
        statuses: the status messages that are JSON objects, in order.
        run_ids: the distinct run ids that the run_info and status messages name, in order (a recorder's log
            holds one run; a batch log names none; more than one means the data of several runs are mixed).
        counts: topic -> number of messages read (decodable or not).
        warnings: every problem met while reading, each naming its layer (compression, CRC, record,
            schema, CDR, JSON, sample) and where.
        complete: False when messages may be missing (a truncated file, a skipped chunk or record); an
            undecodable message or a damaged record that holds no message (metadata, index) leaves it True.
        damage: the problems of the file itself (layers compression, CRC, record, schema), lost messages or
            not: a damaged metadata record, index or summary is here though ``complete`` stays True.
    """

    samples: dict[str, list] = field(default_factory=dict)
    run_info: dict[str, Any] | None = None
    statuses: list[dict[str, Any]] = field(default_factory=list)
    run_ids: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    complete: bool = True
    damage: list[str] = field(default_factory=list)


def iter_raw(path: str | Path, problems: list[Note] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """Yield ``(topic, log_time_ns, data)`` of every message that can be read, in file order.

    Damage is stepped over where the format allows (see :mod:`shems_msgs_py.mcap_scan`): a chunk that
    fails to decompress or its CRC is skipped, the reading goes on with the next intact record, and each
    problem is appended to ``problems`` as a :class:`Note` (warned if ``problems`` is None). A file that is
    not MCAP at all raises LogError.
    """
    path = Path(path)
    try:
        with open_input(path) as file:  # a regular file only; the magic first, then a bounded read
            if file.read(len(MAGIC)) != MAGIC:
                raise LogError(f"{path}: not an MCAP file (bad magic)")
            data = MAGIC + file.read(MAX_LOG_BYTES + 1 - len(MAGIC))
    except OSError as exc:
        raise LogError(f"{path}: cannot open ({exc.strerror})") from None
    if len(data) > MAX_LOG_BYTES:
        raise LogError(f"{path}: larger than the limit of {MAX_LOG_BYTES} bytes for a log (MAX_LOG_BYTES)")
    notes: list[Note] = [] if problems is None else problems
    schemas = {topic: type_name for topic, (type_name, _qos) in TOPICS.items()}
    yield from scan(data, schemas, notes, MAX_UNCOMPRESSED_BYTES)
    if problems is None:
        for note in notes:
            warnings.warn(f"{path}: {note}", stacklevel=2)


def read_log(path: str | Path, sample_topics: Iterable[str] | None = None) -> LogContent:
    """Read a log (see :class:`LogContent`); decode only ``sample_topics`` of the array topics (all if None).

    Raises:
        LogError: the file cannot be opened or is not MCAP.
    """
    content = LogContent(samples={topic: [] for topic in SAMPLE_TYPES})
    wanted = set(SAMPLE_TYPES if sample_topics is None else sample_topics)
    notes: list[Note] = []
    bad: dict[tuple[str, str], list[str]] = {}  # (topic, layer) -> reasons, reported once per pair
    remapped: dict[str, str] = {}  # channel name -> contract topic, from the run information's topics map
    pending: list[tuple[str, int, bytes]] = []  # messages of channels no contract topic names (yet)

    run_info_complete = False  # the run information taken has parameters and a law

    run_ids: set[str] = set()  # content.run_ids as a set (a crafted log may name many)

    def _note_run(document: dict[str, Any]) -> None:
        run_id = document.get("run_id")
        if isinstance(run_id, str) and run_id and run_id not in run_ids:
            run_ids.add(run_id)
            content.run_ids.append(run_id)

    def take(topic: str, time_ns: int, data: bytes) -> None:
        nonlocal run_info_complete
        content.counts[topic] = content.counts.get(topic, 0) + 1
        try:
            if topic in wanted:
                content.samples[topic].append(SAMPLE_TYPES[topic].decode(data))
            elif topic == RUN_INFO:
                # the first run_info, or the first with parameters and a law after strays without (a recorder
                # keeps what anyone publishes there, e.g. ``ros2 topic pub`` of '{}' before the plant's)
                document = _json_object(data, "run_info")
                _note_run(document)
                if content.run_info is not None and run_info_complete:
                    return
                complete = "parameters" in document and "law" in document
                if content.run_info is not None and not complete:
                    return
                content.run_info, run_info_complete = _run_info(document, notes), complete
                remapped.update(_topic_map(content.run_info, notes))
            elif topic == STATUS:
                content.statuses.append(_json_object(data, "status"))
                _note_run(content.statuses[-1])
        except _Undecodable as exc:
            bad.setdefault((topic, exc.layer), []).append(f"{exc} at {time_ns / 1e9:.3f} s")
        except SampleError as exc:
            layer = "CDR" if str(exc).startswith("malformed") else "sample"
            bad.setdefault((topic, layer), []).append(f"{exc} at {time_ns / 1e9:.3f} s")

    for name, time_ns, data in iter_raw(path, notes):
        # a remapped log names its channels in run_info's topics map; a namespaced one (/car1/shems/...) reads
        # as the contract's topics; a channel neither names waits for the run information
        topic = remapped.get(name) or contract_topic(name)
        if topic is None:
            pending.append((name, time_ns, data))
        else:
            take(topic, time_ns, data)
    if pending and content.run_info is None:  # the run information may be on a remapped channel itself
        firsts = {name: data for name, _t, data in reversed(pending)}  # each channel's first message
        info_channel = next((name for name, data in firsts.items() if _names_itself(name, data)), None)
        if info_channel is not None:
            remapped[info_channel] = RUN_INFO
    for name, time_ns, data in sorted(pending, key=lambda m: remapped.get(m[0]) != RUN_INFO):
        take(remapped.get(name, name), time_ns, data)
    for (topic, layer), reasons in bad.items():
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        notes.append(
            Note(layer, f"{topic}: {len(reasons)} undecodable messages skipped; first: {reasons[0]}{more}", lost=False)
        )
    content.warnings = [str(n) for n in notes]
    content.complete = not any(n.lost for n in notes)
    content.damage = [str(n) for n in notes if n.layer not in _MESSAGE_LAYERS]
    return content


#: Layers of the problems of one message's content, not of the file (see :class:`LogContent`).
_MESSAGE_LAYERS = ("CDR", "JSON", "sample")


def _topic_map(info: dict[str, Any], notes: list[Note]) -> dict[str, str]:
    """Channel name -> contract topic from the run information's ``topics`` map (contract topic -> the name
    the plant's topic resolved to, remappings included, as the plant writes it); {} when there is none. A
    map that is not contract topics to distinct names is noted and ignored."""
    topics = info.get("topics")
    if topics is None:
        return {}
    if (
        not isinstance(topics, dict)
        or not all(isinstance(name, str) and topic in TOPICS for topic, name in topics.items())
        or len(set(topics.values())) != len(topics)
    ):
        notes.append(Note("JSON", "run_info: topics is not a map of contract topics to distinct names: ignored", False))
        return {}
    return {name: topic for topic, name in topics.items()}


def _names_itself(name: str, data: bytes) -> bool:
    """True if the message of channel ``name`` is run information whose topics map gives it ``name``."""
    try:
        topics = _json_object(data, "run_info").get("topics")
    except _Undecodable:
        return False
    return isinstance(topics, dict) and topics.get(RUN_INFO) == name


class _Undecodable(ValueError):
    def __init__(self, layer: str, text: str) -> None:
        super().__init__(text)
        self.layer = layer


def _json_object(data: bytes, what: str) -> dict[str, Any]:
    """The JSON object in a std_msgs/String message; _Undecodable naming the layer otherwise."""
    try:
        text = cdr.decode_string(data)
    except (cdr.CdrError, UnicodeDecodeError) as exc:
        raise _Undecodable("CDR", f"{what}: malformed string ({exc})") from None
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise _Undecodable("JSON", f"{what}: not JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise _Undecodable("JSON", f"{what}: a JSON {type(obj).__name__}, expected an object")
    return obj


#: Parts of the run information that are JSON objects when present: (path, key).
_RUN_INFO_OBJECTS = ((), "parameters"), ((), "law"), (("law",), "settings")


def _run_info(info: dict[str, Any], notes: list[Note]) -> dict[str, Any]:
    """The run information with every part that should be an object but is not dropped (noted), as are
    the sections of ``parameters`` that are not objects, so readers can rely on the structure."""
    for parents, key in _RUN_INFO_OBJECTS:
        holder = info
        for parent in parents:
            holder = holder.get(parent, {})
        if key in holder and not isinstance(holder[key], dict):
            name = ".".join((*parents, key))
            notes.append(
                Note(
                    "JSON",
                    f"run_info: {name} is a {type(holder[key]).__name__}, expected an object: ignored",
                    lost=False,
                )
            )
            del holder[key]
    for section, value in list(info.get("parameters", {}).items()):
        if not isinstance(value, dict):
            notes.append(
                Note(
                    "JSON",
                    f"run_info: parameters.{section} is a {type(value).__name__}, expected an object: ignored",
                    lost=False,
                )
            )
            del info["parameters"][section]
    return info
