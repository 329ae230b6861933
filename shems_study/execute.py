"""Execution of a study's cases in chunks: in this process, on a local process pool, or on a Dask cluster.

A chunk is a list of cases that one task hands to :func:`shems_study.engine.run_cases`, which advances
them together (vectorized), so a chunk must be large enough for the vectorization to pay and small
enough that every worker gets work and an interruption loses little (see :func:`chunk_size`). The
client receives each finished chunk's rows once and passes them to ``on_rows`` (which writes them), so
a chunk that the cluster re-ran after losing a worker cannot add a row twice.

No scheduling of our own: ``concurrent.futures.ProcessPoolExecutor`` on this machine, Dask distributed
(``--scheduler tcp://HOST:PORT``) across machines; both resubmit nothing themselves except that Dask
re-runs the tasks of a lost worker.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import signal
import socket
import struct
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from shems_msgs_py.values import show

from .engine import Case, run_cases
from .spec import SpecError, StudyCase

#: Most cases per chunk. The engine's throughput grows with the batch up to a few dozen scenarios and
#: then flattens (benchmarks/), while a larger chunk makes the progress coarser and an interruption lose
#: more; 48 is on the flat part.
MAX_CHUNK = 48

#: Called with a finished chunk and the engine's rows of it (input order).
RowsCallback = Callable[[Sequence[StudyCase], list[dict]], None]


class ExecutionError(RuntimeError):
    """A chunk failed (the message names its first case) or the cluster cannot be reached."""


def chunk_size(n_cases: int, workers: int, maximum: int = MAX_CHUNK) -> int:
    """Cases per chunk: at most ``maximum``, and as even as that allows over a whole number of rounds of
    the workers (every worker gets a chunk, and the last round is not one worker's lone chunk)."""
    workers = max(1, workers)
    n_chunks = workers * math.ceil(n_cases / (workers * maximum))
    return max(1, math.ceil(n_cases / n_chunks))


def make_chunks(cases: Sequence[StudyCase], size: int) -> list[list[StudyCase]]:
    """Consecutive chunks of at most ``size`` cases that share the time base (step, control period and
    duration; the engine advances a batch on one time base), in the study's order."""
    groups: dict[tuple[float, float, float], list[StudyCase]] = {}
    for c in cases:
        s = c.case.params.simulation
        groups.setdefault((s.step, s.control_period, s.duration), []).append(c)
    return [group[i : i + size] for group in groups.values() for i in range(0, len(group), size)]


def run_chunk(cases: Sequence[Case], keep_logs: str | None = None, rotational: str = "We") -> list[dict]:
    """The task of a worker: the engine's rows of ``cases`` (top level, so that it pickles by name);
    ``rotational`` the weighting of the pitch and roll figures."""
    return run_cases(list(cases), Path(keep_logs) if keep_logs else None, rotational=rotational)


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the client, which stops them and keeps the finished rows."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def worker_count(text: str) -> int:
    """An argparse type (``--workers``): local worker processes, 1 .. 4 per core of this machine. A case is
    CPU-bound in one process, so more processes than cores only add memory (each a Python process with NumPy
    and SciPy, ~0.1 GB); 4 per core leaves room for oversubscribing a machine whose other load comes and goes,
    and refuses a mistyped count (a pool of 100000 spawned one process per chunk)."""
    value = positive_int(text)
    limit = 4 * local_workers()
    if value > limit:
        raise argparse.ArgumentTypeError(f"expected at most {limit} (4 per core of this machine), got {text!r}")
    return value


def run_local(
    chunks: Sequence[Sequence[StudyCase]],
    on_rows: RowsCallback,
    workers: int,
    keep_logs: str | None = None,
    rotational: str = "We",
) -> None:
    """Run the chunks on ``workers`` processes of this machine (``workers == 1``: in this process).

    KeyboardInterrupt: pending chunks are cancelled, running ones stopped, then the interrupt goes on.
    """
    if workers == 1:
        for chunk in chunks:
            on_rows(chunk, run_chunk([c.case for c in chunk], keep_logs, rotational))
        return
    # spawn, not fork: the client has threads (the progress bar's monitor, BLAS) that fork would copy
    # in whatever state they are
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_sigint)
    futures: dict[Future, Sequence[StudyCase]] = {}
    try:
        futures = {pool.submit(run_chunk, [c.case for c in chunk], keep_logs, rotational): chunk for chunk in chunks}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                on_rows(futures[future], _result(future, futures[future]))
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


def _result(future: Any, chunk: Sequence[StudyCase]) -> list[dict]:
    try:
        return future.result()
    except Exception as exc:
        raise ExecutionError(
            f"a chunk of {len(chunk)} cases (first case {chunk[0].case_id}, "
            f"{chunk[0].case.law}, labels {dict(chunk[0].case.labels)}) failed: "
            f"{type(exc).__name__}: {exc}"
        ) from exc


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel the pending chunks and end the running workers now rather than after their chunks.

    ProcessPoolExecutor has no public way to end running tasks before Python 3.14
    (``terminate_workers``); its worker processes are in ``_processes``.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown() drops the mapping
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5.0)


#: Seconds to reach the scheduler: the TCP connection and the first bytes of its handshake (a scheduler
#: answers a connection at once, in milliseconds on a LAN; 10 s allow a loaded host).
CONNECT_TIMEOUT = 10.0
#: Seconds for the first worker to join a scheduler that has none (a worker started together with the
#: scheduler registers within seconds).
WORKERS_TIMEOUT = 30.0
#: Largest first message of a Dask scheduler, bytes: its handshake (versions, compression, pickle protocol)
#: is ~200 bytes; an HTTP or SSH server's first bytes read as a length of exabytes.
MAX_HANDSHAKE_BYTES = 1024**2


class ClusterError(SpecError):
    """The scheduler of ``--scheduler`` cannot be used (exit 2, bad input); the message names the address and
    the reason."""


def _endpoint(scheduler: str) -> tuple[str, int]:
    """(host, port) of ``tcp://HOST:PORT`` (or ``HOST:PORT``); ClusterError otherwise."""
    rest = scheduler[len("tcp://") :] if scheduler.startswith("tcp://") else scheduler
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")  # an IPv6 address in brackets
    if "://" in rest or not colon or not host or not (port.isdigit() and len(port) <= 5 and 0 < int(port) < 65536):
        raise ClusterError(f"--scheduler: expected tcp://HOST:PORT, got {show(scheduler)}")
    return host, int(port)


def _probe(scheduler: str, timeout: float) -> None:
    """Check that a Dask scheduler listens at ``scheduler``: the connection is made and the scheduler's first
    message (it speaks first) is announced with a plausible length, all within ``timeout`` s. ClusterError
    naming the address and what was found (nothing listening, no answer, a listener of another protocol).
    Dask itself waits forever for a silent listener and allocates whatever length an HTTP answer's first
    bytes read as."""
    host, port = _endpoint(scheduler)
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, port), timeout=timeout) as conn:
            head = b""
            while len(head) < 8:
                conn.settimeout(max(deadline - time.monotonic(), 1e-3))
                part = conn.recv(8 - len(head))
                if not part:
                    raise ClusterError(f"cannot use the Dask scheduler {scheduler}: it closed the connection at once")
                head += part
    except TimeoutError:
        raise ClusterError(
            f"cannot use the Dask scheduler {scheduler}: no Dask answer within {timeout:g} s (CONNECT_TIMEOUT)"
        ) from None
    except OSError as exc:
        raise ClusterError(f"cannot reach the Dask scheduler {scheduler}: {exc.strerror or exc}") from None
    (length,) = struct.unpack("<Q", head)
    if not 0 < length <= MAX_HANDSHAKE_BYTES:
        raise ClusterError(
            f"cannot use the Dask scheduler {scheduler}: the listener there is not a Dask scheduler "
            f"(its first bytes {head!r} are no Dask message)"
        )


def connect(scheduler: str, timeout: float = CONNECT_TIMEOUT, workers_timeout: float = WORKERS_TIMEOUT) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` with at least one worker.

    Bounded in time: ``timeout`` s to connect (:func:`_probe`, then Dask's own connection), ``workers_timeout``
    s for a first worker. ClusterError (exit 2) naming the address and the reason otherwise.
    """
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError("--scheduler needs dask distributed: pip install 'shems[study-dask]'") from None
    _probe(scheduler, timeout)
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError, MemoryError) as exc:
        raise ClusterError(f"cannot reach the Dask scheduler {scheduler}: {show(str(exc))}") from None
    try:
        client.wait_for_workers(1, timeout=workers_timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise ClusterError(
            f"the Dask scheduler {scheduler} has no worker after {workers_timeout:g} s (WORKERS_TIMEOUT): "
            f"start one with: dask worker {scheduler}"
        ) from exc
    return client


def run_dask(
    cases: Sequence[StudyCase],
    on_rows: RowsCallback,
    client: Any,
    chunk: int | None = None,
    keep_logs: str | None = None,
    rotational: str = "We",
) -> dict[str, Any]:
    """Run the cases in chunks as tasks on the Dask cluster of ``client`` (from :func:`connect`; closed here).

    Without ``chunk`` the chunk size is chosen for the cluster's thread count. Dask re-runs the tasks of
    a worker that is lost; each chunk's rows reach ``on_rows`` once. Returns the cluster's description
    (workers, threads, chunking) for study.json. KeyboardInterrupt: the study's tasks are cancelled on
    the cluster, then the interrupt goes on.
    """
    from distributed import as_completed

    futures = []
    try:
        workers = client.scheduler_info().get("workers", {})
        threads = sum(w.get("nthreads", 0) for w in workers.values())
        size = chunk or chunk_size(len(cases), max(1, threads))
        chunks = make_chunks(cases, size)
        by_key = {}
        for i, part in enumerate(chunks):
            # the key names the chunk's content, so that two studies on one cluster never share a task
            future = client.submit(
                run_chunk,
                [c.case for c in part],
                keep_logs,
                rotational,
                pure=False,
                key=f"shems-chunk-{part[0].case_id}-{len(part)}-{i}",
            )
            by_key[future.key] = part
            futures.append(future)
        for future in as_completed(futures):
            on_rows(by_key[future.key], _result(future, by_key[future.key]))
        return {
            "kind": "dask",
            "scheduler": client.scheduler.address,
            "workers": len(workers),
            "threads": threads,
            "chunk_size": size,
            "chunks": len(chunks),
        }
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        client.close()


def run_study(
    cases: Sequence[StudyCase],
    on_rows: RowsCallback,
    *,
    workers: int,
    client: Any = None,
    chunk: int | None = None,
    keep_logs: str | None = None,
    quiet: bool = False,
    rotational: str = "We",
) -> dict[str, Any]:
    """Run ``cases`` in chunks with a progress bar on stderr (cases done, simulated s per wall s, ETA;
    drawn only on a terminal, as tqdm decides, and never with ``quiet``). Returns the executor's
    description for study.json. ``client``: a Dask client from :func:`connect` (run there), else local;
    ``rotational``: the weighting of the pitch and roll figures."""
    from tqdm import tqdm

    start = time.perf_counter()
    simulated = 0.0
    bar = tqdm(total=len(cases), unit="case", file=sys.stderr, disable=True if quiet else None, smoothing=0.1)

    def collect(done: Sequence[StudyCase], rows: list[dict]) -> None:
        nonlocal simulated
        on_rows(done, rows)
        simulated += sum(c.case.params.simulation.duration for c in done)
        bar.set_postfix_str(f"{simulated / max(time.perf_counter() - start, 1e-9):.0f} sim s/s", refresh=False)
        bar.update(len(done))

    try:
        if client is None:
            size = chunk or chunk_size(len(cases), workers)
            chunks = make_chunks(cases, size)
            info: dict[str, Any] = {
                "kind": "local process pool" if workers > 1 else "in process",
                "workers": workers,
                "chunk_size": size,
                "chunks": len(chunks),
            }
            run_local(chunks, collect, workers, keep_logs, rotational)
        else:
            info = run_dask(cases, collect, client, chunk, keep_logs, rotational)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    info.update(wall_s=round(wall, 3), simulated_s=simulated, sim_s_per_wall_s=round(simulated / max(wall, 1e-9), 1))
    return info
