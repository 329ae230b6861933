"""What the analysis commands (``shems-rms``, ``shems-frf``) share: option types and the ``--plot`` step
(the Unix conventions for output are :func:`shems_msgs_py.commands.guarded`'s)."""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType
from typing import Any

from shems_msgs_py.files import output_status


def bounded(kind: type, minimum: float, *, strict: bool = False, unit: str = "") -> Callable[[str], Any]:
    """An argparse ``type``: the text as a finite ``kind`` (float or int) >= ``minimum`` (> with ``strict``);
    otherwise an error that says what was expected (argparse then exits 2 with it on stderr)."""
    relation = ">" if strict else ">="
    expected = (
        f"{'an integer' if kind is int else 'a finite number'}{' of ' + unit if unit else ''} {relation} {minimum:g}"
    )

    def convert(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return convert


def directory(text: str) -> str:
    """An argparse type: a directory path, not empty (``--plot ""`` once wrote no figure and said nothing)."""
    if not text:
        raise argparse.ArgumentTypeError("expected a directory, got an empty path")
    return text


class PlotDirError(ValueError):
    """A ``--plot`` directory that cannot be written; the message names the option."""


def check_plot_dir(option: str, out: str) -> None:
    """Create the figure directory ``out`` now, before any output, so that a bad one is an error up front
    rather than after the table; PlotDirError naming ``option`` if it cannot be made or written."""
    try:
        Path(out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PlotDirError(f"{option}: cannot create the directory {out} ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK):
        raise PlotDirError(f"{option}: the directory {out} is not writable")


def write_figures(prog: str, module: str, out: str, write: Callable[[ModuleType], Iterable[Path]]) -> int:
    """The ``--plot`` step: import the plotting ``module`` of this package (it needs matplotlib), call
    ``write(module)`` and name each file written on stderr. Exit status 0, or 2 with the reason on stderr
    (matplotlib missing, ``out`` not writable; 1 for a full disk, :func:`~shems_msgs_py.files.output_status`)."""
    try:
        plots = importlib.import_module(module, __package__)
    except ImportError as exc:
        print(f"{prog}: error: --plot needs matplotlib (pip install 'shems[plot]'): {exc}", file=sys.stderr)
        return 2
    try:
        written = list(write(plots))
    except OSError as exc:
        print(f"{prog}: error: --plot: cannot write the figures to {out}: {exc.strerror or exc}", file=sys.stderr)
        return output_status(exc)
    for path in written:
        print(f"{prog}: wrote {path}", file=sys.stderr)
    return 0
