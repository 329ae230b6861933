"""A damage-tolerant scan of the records of an MCAP file (the reader side of :mod:`shems_msgs_py.log`).

MCAP records are length-prefixed (opcode u8, length u64, body), so a reader can step over one it cannot
use and go on with the next. This scan does that where the ``mcap`` library's readers stop at the first
damage: a chunk that fails to decompress or fails its CRC is skipped as a whole (its bytes are known to be
wrong but not where, so none of its messages is trusted), a record that does not parse is skipped, and
after a corrupt length field the scan looks for the next record that parses as a chunk with a valid CRC.
Every problem becomes a :class:`Note` naming the layer (``compression``, ``CRC``, ``record``,
``schema``) and where in the file it is; ``lost`` says whether messages may be missing because of it.

Channels are also taken from the summary section, so messages survive the loss of the chunk that held
the channel records (the writer puts them in the first chunk).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import zstandard

MAGIC = b"\x89MCAP0\r\n"

HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, DATA_END = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F
#: Opcodes the MCAP specification defines (0x01 .. 0x0F); 0x80 .. 0xFF are private records, which a reader
#: skips. Any other opcode cannot occur in a valid file, so it marks a corrupt length before it.
_DEFINED = range(0x01, 0x10)
_PRIVATE = range(0x80, 0x100)
_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<QQQI")  # message start time, end time, uncompressed size, uncompressed CRC
#: Largest uncompressed chunk accepted (bytes). The writers of this project use 64-256 kB chunks; a corrupt
#: size field must not make the reader allocate gigabytes.
MAX_CHUNK_BYTES = 1 << 28


class RecordError(ValueError):
    """A record whose body does not parse."""


@dataclass(frozen=True)
class Note:
    """A problem met while reading a log.

    Attributes:
        layer: compression, CRC, record, CDR, JSON or schema.
        text: what and where.
        lost: True if messages may be missing because of it.
    """

    layer: str
    text: str
    lost: bool = True

    def __str__(self) -> str:
        return f"{self.layer}: {self.text}"


@dataclass(frozen=True)
class Channel:
    """The parts of a channel record the reader uses."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str


class _Body:
    """Sequential little-endian reads from one record body; RecordError when it is too short."""

    def __init__(self, data: memoryview) -> None:
        self.data, self.pos = data, 0

    def take(self, n: int) -> memoryview:
        if n < 0 or self.pos + n > len(self.data):
            raise RecordError(f"field of {n} bytes runs past the end of the record")
        part = self.data[self.pos : self.pos + n]
        self.pos += n
        return part

    def unpack(self, fmt: struct.Struct) -> tuple:
        return fmt.unpack(self.take(fmt.size))

    def string(self) -> str:
        (n,) = self.unpack(_U32)
        try:
            return str(self.take(n), "utf-8")
        except UnicodeDecodeError as exc:
            raise RecordError(f"string is not UTF-8 ({exc.reason})") from None


_U32, _U64, _U16 = struct.Struct("<I"), struct.Struct("<Q"), struct.Struct("<H")


def _channel(body: memoryview) -> Channel:
    b = _Body(body)
    (channel_id,), (schema_id,) = b.unpack(_U16), b.unpack(_U16)
    return Channel(channel_id, schema_id, b.string(), b.string())


def _schema(body: memoryview) -> tuple[int, str]:
    b = _Body(body)
    (schema_id,) = b.unpack(_U16)
    return schema_id, b.string()


def _records(
    data: memoryview, start: int, where: Callable[[int], str], notes: list[Note]
) -> Iterator[tuple[int, int, memoryview]]:
    """``(opcode, offset, body)`` of the records of ``data`` from ``start``; a corrupt length is noted and
    the scan goes on at the next record that parses as a chunk with a valid CRC (none: the scan ends).

    The search starts just after the previous record's start, not at the damage: when the previous
    record's own length was the corrupt one, the next real record begins before the point it led to.
    """
    pos, end, previous = start, len(data), start - 1
    while pos < end:
        if end - pos < _RECORD_HEAD.size:
            notes.append(Note("record", f"{where(pos)}: ends inside a record header (the log is truncated)"))
            return
        opcode, length = _RECORD_HEAD.unpack_from(data, pos)
        body_end = pos + _RECORD_HEAD.size + length
        if body_end > end or not (opcode in _DEFINED or opcode in _PRIVATE):
            if body_end > end and opcode in _DEFINED:
                what = f"record 0x{opcode:02x} of {length} bytes runs past the end of the file"
            else:
                what = f"invalid record (opcode 0x{opcode:02x}, length {length})"
            resume = _next_chunk(data, previous + 1)
            if resume is None:
                notes.append(
                    Note(
                        "record",
                        f"{where(pos)}: {what}: the log is truncated or corrupt from here (no intact chunk follows)",
                    )
                )
                return
            notes.append(Note("record", f"{where(pos)}: {what}: reading on at the chunk at byte {resume}"))
            pos = previous = resume
            continue
        yield opcode, pos, data[pos + _RECORD_HEAD.size : body_end]
        previous, pos = pos, body_end


def _next_chunk(data: memoryview, pos: int) -> int | None:
    """Offset of the next record from ``pos`` on that parses as a chunk whose CRC holds, or None."""
    raw = data.obj if isinstance(data.obj, bytes) and len(data.obj) == len(data) else data.tobytes()
    while True:
        pos = raw.find(b"\x06", pos)
        if pos < 0 or len(raw) - pos < _RECORD_HEAD.size:
            return None
        _opcode, length = _RECORD_HEAD.unpack_from(raw, pos)
        if pos + _RECORD_HEAD.size + length <= len(raw):
            try:
                _chunk_records(data[pos + _RECORD_HEAD.size : pos + _RECORD_HEAD.size + length], MAX_CHUNK_BYTES)
                return pos
            except (RecordError, _ChunkError):
                pass
        pos += 1


class _ChunkError(ValueError):
    def __init__(self, layer: str, text: str) -> None:
        super().__init__(text)
        self.layer = layer


def _chunk_records(body: memoryview, budget: int) -> tuple[int, int, bytes]:
    """``(start_time, end_time, records)`` of a chunk body, decompressed and CRC-checked. Its declared
    uncompressed size is checked against MAX_CHUNK_BYTES and ``budget`` (what is left of the log's
    uncompressed limit) before anything is decompressed, and decompression stops at that size."""
    b = _Body(body)
    start, stop, size, crc = b.unpack(_CHUNK_HEAD)
    compression = b.string()
    (n,) = b.unpack(_U64)
    payload = b.take(n)
    if b.pos != len(body):
        raise RecordError(f"the record is {len(body) - b.pos} bytes longer than its content")
    if size > MAX_CHUNK_BYTES:
        raise _ChunkError("record", f"uncompressed size {size} bytes exceeds the limit of {MAX_CHUNK_BYTES}")
    if size > budget:
        raise _ChunkError(
            "record", f"uncompressed size {size} bytes exceeds what is left ({budget}) of the log's uncompressed limit"
        )
    if compression == "zstd":
        try:
            records = zstandard.ZstdDecompressor().decompress(payload, max_output_size=size)
        except zstandard.ZstdError as exc:
            raise _ChunkError("compression", f"zstd decompression failed ({exc})") from None
    elif compression == "lz4":
        try:
            import lz4.frame

            records = lz4.frame.LZ4FrameDecompressor().decompress(payload, max_length=size + 1)
        except ImportError:
            raise _ChunkError("compression", "lz4 chunk, but the lz4 package is not installed") from None
        except RuntimeError as exc:
            raise _ChunkError("compression", f"lz4 decompression failed ({exc})") from None
    elif compression == "":
        records = bytes(payload)
    else:
        raise _ChunkError("compression", f"unknown compression {compression!r}")
    if len(records) != size:
        raise _ChunkError("compression", f"decompressed to {len(records)} bytes, the chunk says {size}")
    if crc != 0 and zlib.crc32(records) != crc:
        raise _ChunkError("CRC", f"CRC mismatch (stored {crc:08x}, computed {zlib.crc32(records):08x})")
    return start, stop, records


def _summary_channels(data: memoryview) -> dict[int, Channel]:
    """Channels of the summary section, found through the footer; {} when there is none or it is damaged."""
    footer_at = len(data) - len(MAGIC) - _RECORD_HEAD.size - 20
    if footer_at < len(MAGIC) or bytes(data[-len(MAGIC) :]) != MAGIC:
        return {}
    opcode, length = _RECORD_HEAD.unpack_from(data, footer_at)
    summary_start = _U64.unpack_from(data, footer_at + _RECORD_HEAD.size)[0]
    if opcode != FOOTER or length != 20 or not len(MAGIC) <= summary_start < footer_at:
        return {}
    channels: dict[int, Channel] = {}
    ignored: list[Note] = []  # damage in the summary is reported by the main scan's data-section check
    for opcode, _pos, body in _records(data[:footer_at], summary_start, str, ignored):
        if opcode == CHANNEL:
            try:
                channel = _channel(body)
            except (RecordError, struct.error):
                continue
            channels.setdefault(channel.id, channel)
    return channels


def scan(
    data: bytes, expected_schemas: dict[str, str], notes: list[Note], max_uncompressed: int
) -> Iterator[tuple[str, int, bytes]]:
    """``(topic, log_time_ns, data)`` of every message that can be read from the bytes of an MCAP file.

    Args:
        data: the whole file (starting with the magic, which the caller has checked).
        expected_schemas: topic -> schema name; a channel of such a topic with another schema or a message
            encoding other than ``cdr`` is refused (its messages skipped, noted).
        notes: problems are appended here.
        max_uncompressed: most bytes all chunks together may decompress to; a chunk beyond it is skipped and
            noted, unopened (a few kB of zstd can declare and hold gigabytes).
    """
    view = memoryview(data)
    channels: dict[int, Channel] = {}
    schemas: dict[int, str] = {}
    refused: set[int] = set()
    unknown: dict[int, list[tuple[int, bytes]]] = {}
    summary: dict[int, Channel] | None = None
    data_end_seen = False

    def where(pos: int) -> str:
        return f"byte {pos}"

    def add_channel(channel: Channel) -> None:
        if channel.id in channels:
            return
        channels[channel.id] = channel
        wanted = expected_schemas.get(channel.topic)
        schema = schemas.get(channel.schema_id)
        if wanted is not None and (channel.message_encoding != "cdr" or (schema is not None and schema != wanted)):
            refused.add(channel.id)
            notes.append(
                Note(
                    "schema",
                    f"channel {channel.topic} has schema {schema!r} and encoding "
                    f"{channel.message_encoding!r}, expected {wanted!r} in 'cdr': its messages "
                    "are skipped",
                )
            )

    def messages(records: Iterator[tuple[int, int, memoryview]], context: str) -> Iterator[tuple[str, int, bytes]]:
        for opcode, pos, body in records:
            try:
                if opcode == SCHEMA:
                    schema_id, name = _schema(body)
                    schemas.setdefault(schema_id, name)
                elif opcode == CHANNEL:
                    add_channel(_channel(body))
                elif opcode == MESSAGE:
                    channel_id, _seq, log_time, _pub = _MESSAGE_HEAD.unpack_from(body)
                    payload = bytes(body[_MESSAGE_HEAD.size :])
                    if channel_id in channels:
                        if channel_id not in refused:
                            yield channels[channel_id].topic, log_time, payload
                    else:
                        unknown.setdefault(channel_id, []).append((log_time, payload))
            except (RecordError, struct.error) as exc:
                notes.append(Note("record", f"{context}{where(pos)}: malformed record 0x{opcode:02x} skipped ({exc})"))

    budget = max_uncompressed
    for opcode, pos, body in _records(view, len(MAGIC), where, notes):
        if opcode == CHUNK:
            try:
                start, stop, records = _chunk_records(body, budget)
                budget -= len(records)
            except RecordError as exc:
                notes.append(Note("record", f"{where(pos)}: malformed chunk skipped ({exc})"))
                continue
            except _ChunkError as exc:
                times = _chunk_times(body)
                notes.append(Note(exc.layer, f"chunk at {where(pos)}{times}: {exc}; its messages are skipped"))
                continue
            inner: list[Note] = []
            context = f"chunk at {where(pos)} ({start / 1e9:.3f}-{stop / 1e9:.3f} s), inner "
            yield from messages(_records(memoryview(records), 0, where, inner), context)
            notes.extend(Note(n.layer, context + n.text) for n in inner)
        elif opcode in (SCHEMA, CHANNEL, MESSAGE):
            yield from messages(iter([(opcode, pos, body)]), "")
        elif opcode == DATA_END:
            data_end_seen = True
            (stored,) = _U32.unpack_from(body) if len(body) >= 4 else (0,)
            if stored != 0 and zlib.crc32(view[:pos]) != stored:
                # damage noted before (a skipped chunk or record) changes this CRC too: it then says no more
                cause = (
                    "from the damage noted before (and perhaps more)"
                    if any(n.layer not in ("CDR", "JSON", "sample") for n in notes)  # (a message's own note is not)
                    else "damage outside the chunks (e.g. in a metadata or index record); the chunks' own CRCs passed"
                )
                notes.append(Note("CRC", f"data section CRC mismatch: {cause}", lost=False))
            problem = _summary_problem(view, pos + _RECORD_HEAD.size + len(body))
            if problem:
                notes.append(Note("record", f"{problem}; the messages are read from the data section", lost=False))
            break
    if not data_end_seen and not any(n.lost for n in notes):
        notes.append(
            Note("record", "the log is truncated: it ends without its data-end record (the writer did not close it)")
        )
    if unknown:
        summary = _summary_channels(view)
        for channel_id, pending in unknown.items():
            channel = summary.get(channel_id)
            if channel is None:
                notes.append(
                    Note(
                        "record",
                        f"{len(pending)} messages on channel {channel_id}, which no intact "
                        "channel record defines: skipped",
                    )
                )
                continue
            add_channel(channel)
            if channel_id not in refused:
                notes.append(
                    Note(
                        "record",
                        f"{len(pending)} messages of {channel.topic} read with the channel "
                        "record of the summary (the chunk that defined it is damaged)",
                        lost=False,
                    )
                )
                for log_time, payload in pending:
                    yield channel.topic, log_time, payload


_FOOTER = struct.Struct("<BQQQI")  # record head, summary start, summary offset start, summary CRC


def _summary_problem(data: memoryview, data_end: int) -> str:
    """What is wrong with the part after the data-end record at ``data_end`` (summary, footer, magic), or ''.

    The footer closes the file: opcode, length 20, the summary's start (0: none) and its CRC-32 over the
    bytes from that start to the CRC field (0: not computed), then the magic."""
    footer_at = len(data) - len(MAGIC) - _FOOTER.size
    if footer_at < data_end or bytes(data[-len(MAGIC) :]) != MAGIC:
        return f"the summary or footer after byte {data_end} is cut (the file does not end with a footer and magic)"
    opcode, length, summary_start, _offsets, crc = _FOOTER.unpack_from(data, footer_at)
    if opcode != FOOTER or length != 20 or not (summary_start == 0 or data_end <= summary_start <= footer_at):
        return f"the footer at byte {footer_at} is damaged (opcode 0x{opcode:02x}, length {length})"
    if summary_start and crc and zlib.crc32(data[summary_start : footer_at + _FOOTER.size - 4]) != crc:
        return f"summary CRC mismatch (summary at bytes {summary_start}-{footer_at}): the summary is damaged"
    return ""


def _chunk_times(body: memoryview) -> str:
    """`` (a-b s)``: the time range a chunk claims, for notes (empty if even that is unreadable)."""
    if len(body) < 16:
        return ""
    start, stop = struct.unpack_from("<QQ", body)
    return f" ({start / 1e9:.3f}-{stop / 1e9:.3f} s)"
