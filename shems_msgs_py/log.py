"""MCAP log of a run, in the ``ros2`` profile, written by the batch simulator and the recorder alike.

Channels carry the CDR bytes of the contract topics (message encoding ``cdr``, schema encoding
``ros2msg`` with full definitions, ``offered_qos_profiles`` metadata), so rosbag2, Foxglove and
independent readers open the files. log_time and publish_time are the sample's simulation time.
The run information is stored both as the ``/shems/run_info`` channel and as a metadata record.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, Mapping

from mcap.writer import CompressionType, Writer

from . import cdr
from .run_info import encode_json
from .contract import MESSAGE_DEFINITIONS, RUN_INFO, STATUS, TOPICS, Qos, channel_metadata, contract_topic
from .mcap_scan import MAGIC, Note, scan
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
        run_info: the run information of the run_info channel (a JSON object; sections that are not
            objects are dropped with a warning), or None.
        statuses: the status messages that are JSON objects, in order.
        counts: topic -> number of messages read (decodable or not).
        warnings: every problem met while reading, each naming its layer (compression, CRC, record,
            schema, CDR, JSON, sample) and where.
        complete: False when messages may be missing (a truncated file, a skipped chunk or record); an
            undecodable message or a damaged record that holds no message (metadata, index) leaves it True.
    """

    samples: dict[str, list] = field(default_factory=dict)
    run_info: dict[str, Any] | None = None
    statuses: list[dict[str, Any]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    complete: bool = True


def iter_raw(path: str | Path, problems: list[Note] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """Yield ``(topic, log_time_ns, data)`` of every message that can be read, in file order.

    Damage is stepped over where the format allows (see :mod:`shems_msgs_py.mcap_scan`): a chunk that
    fails to decompress or its CRC is skipped, the reading goes on with the next intact record, and each
    problem is appended to ``problems`` as a :class:`Note` (warned if ``problems`` is None). A file that is
    not MCAP at all raises LogError.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LogError(f"{path}: cannot open ({exc.strerror})") from None
    if not data.startswith(MAGIC):
        raise LogError(f"{path}: not an MCAP file (bad magic)")
    notes: list[Note] = [] if problems is None else problems
    yield from scan(data, {topic: type_name for topic, (type_name, _qos) in TOPICS.items()}, notes)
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
    for name, time_ns, data in iter_raw(path, notes):
        topic = contract_topic(name) or name  # a namespaced log (/car1/shems/...) reads as the contract's topics
        content.counts[topic] = content.counts.get(topic, 0) + 1
        try:
            if topic in wanted:
                content.samples[topic].append(SAMPLE_TYPES[topic].decode(data))
            elif topic == RUN_INFO and content.run_info is None:
                content.run_info = _run_info(_json_object(data, "run_info"), notes)
            elif topic == STATUS:
                content.statuses.append(_json_object(data, "status"))
        except _Undecodable as exc:
            bad.setdefault((topic, exc.layer), []).append(f"{exc} at {time_ns / 1e9:.3f} s")
        except SampleError as exc:
            layer = "CDR" if str(exc).startswith("malformed") else "sample"
            bad.setdefault((topic, layer), []).append(f"{exc} at {time_ns / 1e9:.3f} s")
    for (topic, layer), reasons in bad.items():
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        notes.append(Note(layer, f"{topic}: {len(reasons)} undecodable messages skipped; first: {reasons[0]}{more}",
                          lost=False))
    content.warnings = [str(n) for n in notes]
    content.complete = not any(n.lost for n in notes)
    return content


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
            notes.append(Note("JSON", f"run_info: {name} is a {type(holder[key]).__name__}, expected an object: "
                                      "ignored", lost=False))
            del holder[key]
    for section, value in list(info.get("parameters", {}).items()):
        if not isinstance(value, dict):
            notes.append(Note("JSON", f"run_info: parameters.{section} is a {type(value).__name__}, expected an "
                                      "object: ignored", lost=False))
            del info["parameters"][section]
    return info
