"""The commands the docs show are the commands that exist: every option of every documented shems command
is one its parser has, every launch script option one the script takes, every ROS parameter one a node
declares; and the documented batch commands run in a quick form (0.1 s runs, one seed, no figures), so a
renamed option, axis or setting cannot leave README.md or docs/ wrong."""

from __future__ import annotations

import argparse
import ast
import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

from shems_analysis.cli import parser as rms_parser
from shems_analysis.frf_cli import main as frf_main
from shems_analysis.frf_cli import parser as frf_parser
from shems_controller.laws import BUILTIN_LAWS
from shems_plant.params import default_dict, flatten
from shems_sim.cli import main as sim_main
from shems_sim.cli import parser as sim_parser
from shems_study.cli import main as study_main
from shems_study.cli import parser as study_parser
from shems_study.findings.cli import parser as report_parser

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "docs" / "findings" / "FINDINGS.md"]
PARSERS = {
    "shems-sim": sim_parser,
    "shems-rms": rms_parser,
    "shems-frf": frf_parser,
    "shems-study": study_parser,
    "shems-report": report_parser,
}
SCRIPTS = ("compare_laws.sh", "findings.sh", "run_distributed.sh", "run_multihost.sh", "test.sh", "setup.sh")


def command_lines(text: str) -> list[str]:
    """Every command of a Markdown text: the lines of its fenced code blocks (continuations joined, comments
    cut) and its inline code spans."""
    out = []
    blocks = re.findall(r"^```[a-z]*\n(.*?)^```", text, re.MULTILINE | re.DOTALL)
    for block in blocks:
        for line in block.replace("\\\n", " ").splitlines():
            out.append(re.sub(r"\s+#.*$", "", line).strip())
    prose = re.sub(r"^```[a-z]*\n.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    out += re.findall(r"`([^`\n]+)`", prose)
    return [line for line in out if line]


def documented() -> list[tuple[str, list[str]]]:
    """(doc name, argv) of every documented call of a shems command or launch script; argv[0] is the command
    (a launch script by its file name); optional groups ``[...]`` are opened, ``&`` dropped; ``...`` (for "as
    above") is kept."""
    calls = []
    for doc in DOCS:
        for line in command_lines(doc.read_text()):
            line = line.replace("[", "").replace("]", "").rstrip("&").strip()
            try:
                words = shlex.split(line)
            except ValueError:
                continue
            words = [w for w in words if w != "sudo" and not re.fullmatch(r"[A-Z_]+=\S*", w)]
            if not words:
                continue
            name = words[0].removeprefix("launch_scripts/")
            if name in PARSERS or name in SCRIPTS:
                calls.append((doc.relative_to(ROOT).as_posix(), [name, *words[1:]]))
    return calls


CALLS = documented()


def options_of(p: argparse.ArgumentParser, words: list[str]) -> tuple[set[str], list[str]]:
    """The option strings of ``p`` or of the subcommand ``words`` starts with, and the words after it."""
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction) and words and words[0] in action.choices:
            return options_of(action.choices[words[0]], words[1:])
    return {o for action in p._actions for o in action.option_strings}, words


def test_the_docs_show_commands():
    """The scan finds the commands (a broken scan would pass every test below vacuously)."""
    names = {argv[0] for _, argv in CALLS}
    assert {"shems-sim", "shems-rms", "shems-frf", "shems-study", "shems-report", "run_distributed.sh"} <= names
    assert len(CALLS) > 40


@pytest.mark.parametrize("doc, argv", [c for c in CALLS if c[1][0] in PARSERS], ids=lambda v: str(v)[:60])
def test_every_documented_option_exists(doc, argv):
    p = PARSERS[argv[0]]()
    known, words = options_of(p, argv[1:])
    if argv[0] == "shems-study" and argv[1:]:
        assert argv[1] in ("run", "summary", "tune", "calibrate") or argv[1].startswith("-"), f"{doc}: {argv}"
    unknown = [w.split("=")[0] for w in words if w.startswith("--") and w.split("=")[0] not in known]
    assert not unknown, f"{doc}: {' '.join(argv)}: no option {unknown}"


@pytest.mark.parametrize("doc, argv", [c for c in CALLS if c[1][0] in SCRIPTS], ids=lambda v: str(v)[:60])
def test_every_documented_script_option_exists(doc, argv):
    script = (ROOT / "launch_scripts" / argv[0]).read_text()
    unknown = [w for w in argv[1:] if w.startswith("--") and not re.search(rf"(^|[\s|(]){re.escape(w)}[)|\s]", script)]
    assert not unknown, f"{doc}: {' '.join(argv)}: {argv[0]} takes no {unknown}"


@pytest.mark.parametrize(
    "doc, argv",
    [c for c in CALLS if c[1][0] in PARSERS and len(c[1]) >= 4 and "..." not in c[1]],
    ids=lambda v: str(v)[:60],
)
def test_every_documented_command_line_parses(doc, argv, capsys):
    """A documented command line (three words or more after the command; ``...`` marks a fragment) is one the
    command takes whole: its options, their values' form, the required ones."""
    try:
        PARSERS[argv[0]]().parse_args(argv[1:])
    except SystemExit:
        pytest.fail(f"{doc}: {' '.join(argv)}: {capsys.readouterr().err.strip().splitlines()[-1]}")


def node_parameters() -> set[str]:
    """Every ROS parameter a node declares: the plant's vehicle values and its own, the controller's law and
    settings, the recorder's output, the Foxglove bridge's (its ``declare_typed`` calls)."""
    tree = ast.parse((ROOT / "shems_plant" / "node.py").read_text())
    table = next(
        n.value for n in tree.body if isinstance(n, ast.AnnAssign) and getattr(n.target, "id", "") == "NODE_PARAMETERS"
    )
    assert isinstance(table, ast.Dict)
    plant = set(flatten(default_dict())) | {ast.literal_eval(k) for k in table.keys}
    controller = {"law", "c_min", "c_max"} | {s.name for law in BUILTIN_LAWS.values() for s in law.SETTINGS}
    bridge = {
        call.args[1].value
        for call in ast.walk(ast.parse((ROOT / "shems_foxglove" / "node.py").read_text()))
        if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "declare_typed"
    }
    assert bridge == {"host", "port", "max_rate_hz"}
    return plant | controller | {"output"} | bridge


def test_every_documented_ros_parameter_exists():
    """``-p NAME:=VALUE`` and ``ros2 param get|set|describe NODE NAME ...`` in the docs name declared parameters."""
    known, used = node_parameters(), []
    for doc in DOCS:
        for line in command_lines(doc.read_text()):
            used += [(doc.name, n) for n in re.findall(r"-p\s+([A-Za-z_][\w.]*):=", line)]
            verb = re.match(r"ros2 param (?:get|set|describe) \S+ (.*)", line)
            if verb:
                names = verb.group(1).split()
                used += [(doc.name, n) for n in (names if "describe" in line else names[:1])]
    assert len(used) > 10
    unknown = [(doc, name) for doc, name in used if name not in known and not name.isupper()]  # NAME: a placeholder
    assert not unknown


#: Values of a quick form: 0.1 s runs, one seed (two for tuning: one to train, one to test), one tuning
#: generation of two members.
SHORT = {
    "--duration": "0.1",
    "--seeds": "1",
    "--train-seeds": "1",
    "--test-seeds": "2",
    "--maxiter": "1",
    "--popsize": "2",
}


def quick(argv: list[str], out: Path) -> list[str] | None:
    """A documented batch command in its quick form (:data:`SHORT`, one worker, every output under ``out``),
    or None when it is not one to run: not a batch command, a placeholder (FILE, NAME, a YAML file, a
    cluster), a law that a plugin adds, or a fragment the parser refuses (its options are checked above)."""
    if argv[0] not in ("shems-sim", "shems-frf") and argv[1:2] not in (["run"], ["tune"]):
        return None
    if any(w in ("FILE", "NAME", "KEY=VALUE") or w.endswith(".yaml") or w.startswith("tcp:") for w in argv):
        return None
    laws = [argv[i + 1] for i, w in enumerate(argv[:-1]) if w in ("--law", "--laws")]
    if any(law not in BUILTIN_LAWS for names in laws for law in names.split(",")):
        return None
    if "--resume" in argv or "..." in argv:  # (a study the quick form does not have; a fragment)
        return None
    words, rest = [argv[0]], list(argv[1:])
    while rest:
        w = rest.pop(0)
        if w == "--plot":  # figures are tested with their commands; here: the run (and frf's --plot DIR)
            if argv[0] == "shems-frf" and rest and not rest[0].startswith("-"):
                rest.pop(0)
            continue
        if w in SHORT and rest:
            words += [w, SHORT[w]]
            rest.pop(0)
        elif w == "--out" and rest:
            words += [w, str(out / ("run.mcap" if argv[0] == "shems-sim" else "out"))]
            rest.pop(0)
        else:
            words.append(w)
    known = options_of(PARSERS[argv[0]](), argv[1:])[0]
    for option, value in SHORT.items():
        if option in known and option not in words and (option in ("--duration", "--seeds") or "tune" in argv):
            words += [option, value]
    if "--workers" in known and "--workers" not in words:
        words += ["--workers", "1"]
    try:
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            PARSERS[argv[0]]().parse_args(words[1:])
    except SystemExit:  # (--help, or a fragment such as `shems-sim --params`)
        return None
    return words


#: each documented batch command once (the first doc that shows it)
RUNNABLE = list({tuple(argv): (doc, argv) for doc, argv in reversed(CALLS) if quick(argv, Path("/unused"))}.values())


def test_the_docs_show_batch_commands_to_run():
    names = {" ".join(argv[:2]) if argv[0] == "shems-study" else argv[0] for _, argv in RUNNABLE}
    assert {"shems-study run", "shems-study tune", "shems-sim", "shems-frf"} <= names


@pytest.mark.parametrize("doc, argv", RUNNABLE, ids=lambda v: str(v)[:60])
def test_documented_batch_commands_run_in_a_quick_form(doc, argv, tmp_path, capsys):
    words = quick(argv, tmp_path)
    assert words is not None
    main = {"shems-sim": sim_main, "shems-frf": frf_main, "shems-study": study_main}[argv[0]]
    code = main(words[1:])
    assert code == 0, f"{doc}: {' '.join(words)}: exit {code}: {capsys.readouterr().err[-500:]}"


def test_the_documented_study_file_runs(tmp_path, capsys):
    """docs/studies.md's study file, as shown, with 0.1 s cases and one seed."""
    text = (ROOT / "docs" / "studies.md").read_text()
    spec = next(b for b in re.findall(r"^```yaml\n(.*?)^```", text, re.MULTILINE | re.DOTALL) if "grid:" in b)
    spec = re.sub(r"^duration: .*$", "duration: 0.1", spec, flags=re.MULTILINE)
    spec = re.sub(r"^seeds: .*$", "seeds: 1", spec, flags=re.MULTILINE)
    (tmp_path / "study.yaml").write_text(spec)
    code = study_main(["run", str(tmp_path / "study.yaml"), "--out", str(tmp_path / "out"), "--workers", "1"])
    assert code == 0, capsys.readouterr().err[-500:]
    assert (tmp_path / "out" / "results.csv").read_text().count("\n") > 2
