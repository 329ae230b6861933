"""The Foxglove WebSocket server of the bridge: the official SDK (``foxglove-sdk``, the ``live`` extra).

The SDK's server speaks the subprotocol ``foxglove.sdk.v1`` only (a client offering just the older
``foxglove.websocket.v1`` gets HTTP 400): the Foxglove app offers it; ``@foxglove/ws-protocol``'s
``FoxgloveClient`` is given a WebSocket opened with it (``tests/foxglove_client/client.js``).

Every client has its own outbox of ``BACKLOG`` messages in the SDK; a client that does not keep up loses the
oldest of them (``send_lossy`` in the SDK), so the bridge's ROS side never waits for a client. The SDK does not
tell how many a client lost; it logs an ``outbox for client ADDRESS full`` notice (at most one every 30 s per
process), which :class:`SdkLog` counts per client address.

foxglove-sdk 0.30.3 sends a new channel's advertisement before the channel is in the client's map, so a client
that subscribes at once is sometimes refused (``Unknown channel ID``) and has to subscribe again (docs/foxglove.md).
"""

from __future__ import annotations

import logging
import re
import threading
from collections import Counter
from collections.abc import Callable

import foxglove
from foxglove import Channel, Schema, StatusLevel
from foxglove.websocket import ChannelView, Client, ServerListener, WebSocketServer

#: Messages queued per client before the oldest is dropped: the SDK's default, about 0.2 s of every channel.
BACKLOG = 1024
#: Wall s the server is given to stop.
STOP_TIMEOUT = 2.0
_OUTBOX_FULL = re.compile(r"outbox for client (\S+) full")


class SdkLog(logging.Handler):
    """The SDK's log records (Rust ``tracing`` through Python logging) to ``write`` (level, text), counting the
    outbox-full notices in ``overflows`` (client address -> notices)."""

    def __init__(self, write: Callable[[int, str], None], overflows: Counter) -> None:
        super().__init__(logging.INFO)
        self.write, self.overflows = write, overflows

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        full = _OUTBOX_FULL.search(text)
        if full:
            self.overflows[full.group(1)] += 1
            text = f"{text}: it loses the oldest messages of its outbox ({BACKLOG} messages)"
        self.write(record.levelno, f"foxglove-sdk: {text}")


class _Subscriptions(ServerListener):
    """The SDK's subscription callbacks: which clients subscribe to which channel (a server listener)."""

    def __init__(self) -> None:
        self.by_client: dict[int, set[int]] = {}

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.by_client.setdefault(client.id, set()).add(channel.id)

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        channels = self.by_client.get(client.id, set())
        channels.discard(channel.id)
        if not channels:
            self.by_client.pop(client.id, None)


class FoxgloveServer:
    """A :class:`shems_foxglove.core.Sink` served over the Foxglove WebSocket protocol on ``host:port``.

    Raises:
        OSError: the address cannot be bound (in use, not an address of this machine), with the SDK's reason.
    """

    def __init__(self, host: str, port: int, name: str, log: SdkLog) -> None:
        sdk_logger = logging.getLogger("foxglove")
        sdk_logger.addHandler(log)
        sdk_logger.propagate = False  # (set_log_level configures the root logger when nothing has)
        foxglove.set_log_level(logging.INFO)
        self.subscriptions = _Subscriptions()
        try:
            self.server: WebSocketServer = foxglove.start_server(
                name=name,
                host=host,
                port=port,
                server_listener=self.subscriptions,
                message_backlog_size=BACKLOG,
            )
        except RuntimeError as exc:
            reason = str(exc).removeprefix("FoxgloveError: ").removeprefix("Failed to bind port: ")
            raise OSError(f"cannot listen on {host}:{port}: {reason}") from None
        self.channels: dict[str, Channel] = {}

    @property
    def port(self) -> int:
        """The port the server listens on (the one chosen when 0 was asked for)."""
        return self.server.port

    @property
    def subscribed_clients(self) -> int:
        """Clients subscribed to at least one channel."""
        return len(self.subscriptions.by_client)

    def advertise(self, name: str, schema_name: str, definition: bytes) -> None:
        self.channels[name] = Channel(
            name, message_encoding="cdr", schema=Schema(name=schema_name, encoding="ros2msg", data=definition)
        )

    def unadvertise(self, name: str) -> None:
        self.channels.pop(name).close()

    def log(self, name: str, data: bytes, time_ns: int) -> None:
        self.channels[name].log(data, log_time=time_ns)

    def new_session(self, run_id: str) -> None:
        """A new run: the clients reset (their session id is the run id) and are told."""
        self.server.clear_session(run_id)
        self.server.publish_status(f"run {run_id}", StatusLevel.Info, id="shems_run")

    def stop(self) -> bool:
        """Stop serving; False when the SDK's server did not stop in STOP_TIMEOUT (it waits for ever on a client
        that does not read: seen with foxglove-sdk 0.30.3), in which case it is left to the end of the process."""
        for channel in self.channels.values():
            channel.close()
        stopping = threading.Thread(target=self.server.stop, daemon=True)
        stopping.start()
        stopping.join(STOP_TIMEOUT)
        return not stopping.is_alive()
