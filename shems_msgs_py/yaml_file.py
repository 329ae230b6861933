"""Reading a YAML file a user gives (vehicle parameters, a study specification, a ROS parameter file),
checked at the edge before and while it is parsed: size, UTF-8, nesting depth, alias expansion, duplicate
keys, YAML's safe schema. One reader for the plant, the nodes and the tools alike."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Protocol

import yaml

from .files import read_input
from .values import show


class ParameterError(ValueError):
    """An invalid parameter set or parameter file; the message names the offending field or file position."""


#: Largest parameter file read, bytes. The shipped defaults are 4 kB and a complete parameter set with
#: comments stays below 20 kB; 1 MiB is 50x that and bounds the parser's time and memory before it starts.
MAX_FILE_BYTES = 1024**2
#: Deepest nesting of a document (collections inside collections). The schema has three levels (group,
#: field, list); 32 is far above it and far below the recursion limit that PyYAML's recursive composer
#: hits otherwise (a RecursionError at ~1000 levels of ``[[[...]]]``).
MAX_DEPTH = 32
#: Most nodes of a document with every alias expanded. The defaults have ~90 nodes; 10000 admits any
#: real file and refuses "billion laughs" documents (a few hundred bytes whose aliases expand to 1e9
#: nodes), which would otherwise exhaust memory in any consumer that walks the data.
MAX_NODES = 10_000


class _Mark(Protocol):
    """A position in a YAML stream, 0-based: ``yaml.Mark`` or its libyaml twin (events may carry either)."""

    line: int
    column: int


def _position(mark: _Mark | None) -> str:
    """``, line L, column C`` (1-based) of ``mark``; empty when the parser gave no position."""
    return f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""


def _where(first: yaml.Node, second: yaml.Node) -> str:
    """``line L`` of ``first``, with its column when ``second`` is on the same line (``{a: 1, a: 2}``)."""
    mark = first.start_mark
    same = mark.line == second.start_mark.line
    return f"line {mark.line + 1}" + (f", column {mark.column + 1}" if same else "")


class _DocumentError(Exception):
    """A parameter document refused while it is composed; ``mark`` is its position."""

    def __init__(self, message: str, mark: _Mark | None) -> None:
        super().__init__(message)
        self.mark = mark


class _CheckedLoader(yaml.SafeLoader):
    """SafeLoader that bounds nesting (:data:`MAX_DEPTH`) and alias expansion (:data:`MAX_NODES`) while
    composing, and refuses duplicate mapping keys naming the key and both lines (PyYAML keeps the last)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0
        self._expanded: dict[str, int] = {}  # anchor -> expanded node count of its (complete) node

    def _count(self, nodes: int, mark: _Mark | None) -> None:
        self._nodes += nodes
        if self._nodes > MAX_NODES:
            raise _DocumentError(f"more than {MAX_NODES} values with aliases expanded (an alias bomb?)", mark)

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) and event.anchor is not None:  # the parser always names one
            if event.anchor in self.anchors and event.anchor not in self._expanded:
                raise _DocumentError(f"alias *{event.anchor} refers to a collection that contains it", event.start_mark)
            self._count(self._expanded.get(event.anchor, 0), event.start_mark)
            return super().compose_node(parent, index)
        collection = isinstance(event, yaml.CollectionStartEvent)
        self._depth += collection
        if self._depth > MAX_DEPTH:
            raise _DocumentError(f"collections nested deeper than {MAX_DEPTH} levels", event.start_mark)
        before = self._nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        if event.anchor is not None:
            self._expanded[event.anchor] = self._nodes - before
        self._depth -= collection
        return node

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, yaml.Node] = {}  # key -> its key node (a node built twice, through an alias, is no duplicate)
        merge: yaml.Node | None = None
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                if merge is not None and merge is not key_node:
                    raise _DocumentError(
                        f"a second merge key << (first at {_where(merge, key_node)})", key_node.start_mark
                    )
                merge = key_node
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node)
            except TypeError:  # unhashable: the base class names it
                continue
            if first is not key_node:
                raise _DocumentError(
                    f"duplicate key {show(key)} (first at {_where(first, key_node)})", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


# YAML 1.1 (PyYAML) reads 1e-3 and 1.0e300 as strings: its floats need a dot and a signed exponent. Every
# other YAML and JSON tool, and YAML 1.2, reads them as numbers; so does this loader (dot optional, sign
# optional once there is an exponent), so that ``z_scale: 1e-3`` is a number and not a type error.
_CheckedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789")
)


def read_yaml(path: str | Path) -> Any:
    """The YAML document of the file ``path``, checked at the edge; ParameterError naming file and position.

    Refused: a file that cannot be read, is not a regular file (a FIFO, socket or device: checked before it
    is opened) or exceeds :data:`MAX_FILE_BYTES` (checked before reading), text that is not UTF-8, invalid
    YAML, nesting beyond :data:`MAX_DEPTH`, more than :data:`MAX_NODES` values with aliases expanded,
    duplicate mapping keys (on one line too) or merge keys ``<<``, and tags outside YAML's safe schema.
    """
    try:
        data = read_input(path, MAX_FILE_BYTES)  # a FIFO or device refused before it is opened
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read parameter file ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ParameterError(f"{path}: larger than the limit of {MAX_FILE_BYTES} bytes for a parameter file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{path}: not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start}); a parameter file is YAML"
        ) from None
    loader = None
    try:
        loader = _CheckedLoader(text)  # its reader refuses control characters at once
        return loader.get_single_data()
    except _DocumentError as exc:
        raise ParameterError(f"{path}{_position(exc.mark)}: {exc}") from None
    except yaml.MarkedYAMLError as exc:
        where = _position(exc.problem_mark or exc.context_mark)
        raise ParameterError(
            f"{path}{where}: not valid YAML ({exc.context + ', ' if exc.context else ''}{exc.problem})"
        ) from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: not valid YAML ({exc})") from None
    except ValueError as exc:  # an integer of more than 4300 digits (Python's int conversion limit)
        raise ParameterError(f"{path}: not a usable YAML value ({exc})") from None
    finally:
        if loader is not None:
            loader.dispose()
