"""The console commands of ``[project.scripts]``: each runs its module's ``main`` in a process whose BLAS is
single-threaded unless the user chose otherwise, under :func:`guarded` (the Unix conventions for output).

Every product shems computes per step is small (at most 32 x 44 per scenario); a multi-threaded BLAS
wakes its threads for them and, on the 2-core machine, cost the 10 s batch run 60 % more CPU time
(0.72 against 0.45 s for the plant's steps, ``benchmarks/README.md``) and takes cores from the other nodes
of a distributed run. The variable must be set before NumPy is first imported, so each command imports
its module only after setting it; ``python -m`` runs of the modules keep the environment as it is (their
``__main__`` blocks call :func:`guarded` too).
"""

from __future__ import annotations

import errno
import os
import sys
from collections.abc import Callable
from importlib import import_module
from typing import Any

from .files import EXIT_BAD_PATH, EXIT_ENVIRONMENT, output_status

#: The exit status of a command ended by Ctrl-C (SIGINT): 128 + 2, as a shell reports it.
EXIT_INTERRUPTED = 130
#: The variables OpenBLAS takes its thread count from, in its order; any one set is the user's choice.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


class _StdoutFailure(Exception):
    """A write to standard output failed (not an OSError, so that no handler of a file's errors takes it)."""

    def __init__(self, error: OSError) -> None:
        super().__init__(error.strerror or str(error))
        self.error = error


class _Stdout:
    """``sys.stdout`` whose failing writes raise :class:`_StdoutFailure` (the stream's other attributes as they are)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise _StdoutFailure(exc) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise _StdoutFailure(exc) from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _fill_closed_descriptors() -> bool:
    """Put /dev/null on a closed fd 0, 1 or 2 (so that no file this process opens becomes its stdout, and no
    child writes into one); True if stdout (fd 1) was closed."""
    closed = []
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            closed.append(fd)
    for fd in closed:
        devnull = os.open(os.devnull, os.O_RDWR)
        if devnull != fd:
            os.dup2(devnull, fd)
            os.close(devnull)
    return 1 in closed


def _silence_stdout() -> None:
    """Point fd 1 at /dev/null, so that the interpreter's final flush of what is left cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def guarded(prog: str, main: Callable[[], int], *, needs_stdout: bool = True) -> int:
    """``main()``'s exit status, with the Unix conventions for output (exit statuses in
    :mod:`shems_msgs_py.files`):

    - a closed standard output (``>&-``) is refused before anything runs (exit 2) when the command writes
      its results there (``needs_stdout``); a node only gets /dev/null in its place;
    - a reader that goes away (``| head -1``) ends the command quietly with status 1;
    - a failing standard output (``> /dev/full``) is one line ``PROG: error: standard output: REASON``,
      exit 1;
    - any OSError that leaves ``main`` (an output file that cannot be written) is one line naming the file
      and the OS error, exit 2 for a bad path, 1 for a failing system; never a traceback;
    - Ctrl-C (a KeyboardInterrupt that leaves ``main``) is one line ``PROG: interrupted``, exit 130; every
      output file is whole or absent (:mod:`shems_msgs_py.files`), a log is closed as far as it got.
    """
    if _fill_closed_descriptors() and needs_stdout:
        print(f"{prog}: error: standard output is closed (>&-); redirect it to a file or /dev/null", file=sys.stderr)
        return EXIT_BAD_PATH
    original = sys.stdout
    # Python sets sys.stdout to None when fd 1 was closed at its start; a node then writes to /dev/null
    sys.stdout = _Stdout(original if original is not None else open(os.devnull, "w"))  # noqa: SIM115 (lives as long as the process)
    try:
        status = main()
        sys.stdout.flush()  # a pipe or file is block-buffered: the last write happens here
        return status
    except _StdoutFailure as failure:
        _silence_stdout()
        if failure.error.errno != errno.EPIPE:
            print(f"{prog}: error: standard output: {failure}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return output_status(exc)
    finally:
        sys.stdout = original


def _command(module: str, prog: str, needs_stdout: bool = True) -> Callable[[], int]:
    """The console command ``prog`` that runs ``module``'s ``main()`` (imported when the command runs)."""

    def run() -> int:
        if not any(name in os.environ for name in _BLAS_THREADS):
            os.environ["OPENBLAS_NUM_THREADS"] = "1"
        return guarded(prog, lambda: import_module(module).main(), needs_stdout=needs_stdout)

    return run


shems_sim = _command("shems_sim.cli", "shems-sim")
shems_rms = _command("shems_analysis.cli", "shems-rms")
shems_frf = _command("shems_analysis.frf_cli", "shems-frf")
shems_plant = _command("shems_plant.node", "shems-plant", needs_stdout=False)
shems_controller = _command("shems_controller.node", "shems-controller", needs_stdout=False)
shems_recorder = _command("shems_recorder.node", "shems-recorder", needs_stdout=False)
shems_foxglove = _command("shems_foxglove.node", "shems-foxglove", needs_stdout=False)
shems_study = _command("shems_study.cli", "shems-study")
shems_report = _command("shems_study.findings", "shems-report")
