"""The console commands: each runs its module's main() with single-threaded BLAS unless the user set it."""

import importlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import tomllib

from shems_msgs_py import commands

SCRIPTS = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["scripts"]


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_every_console_script_runs_a_main_through_commands(script, monkeypatch):
    module, _, function = SCRIPTS[script].partition(":")
    assert module == "shems_msgs_py.commands"
    ran = []
    real_import = importlib.import_module

    def fake_import(name):
        assert callable(real_import(name).main), name  # the module exists and has its main
        ran.append(name)
        return SimpleNamespace(main=lambda: 7)

    for name in commands._BLAS_THREADS:
        monkeypatch.setenv(name, "x")  # recorded by monkeypatch, so that the deletion is undone afterwards
        monkeypatch.delenv(name)
    monkeypatch.setattr(commands, "import_module", fake_import)
    assert getattr(commands, function)() == 7
    assert len(ran) == 1 and os.environ["OPENBLAS_NUM_THREADS"] == "1"


@pytest.mark.parametrize("name", ["OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS"])
def test_a_users_blas_setting_is_kept(monkeypatch, name):
    for other in commands._BLAS_THREADS:
        monkeypatch.setenv(other, "x")
        monkeypatch.delenv(other)
    monkeypatch.setenv(name, "4")
    monkeypatch.setattr(commands, "import_module", lambda module: SimpleNamespace(main=lambda: 0))
    assert commands.shems_sim() == 0
    assert os.environ[name] == "4" and all(os.environ.get(o) is None for o in commands._BLAS_THREADS if o != name)


def test_importing_the_commands_does_not_import_numpy():
    """The thread count is read when NumPy is first imported: the commands module must come before it."""
    code = "import sys, shems_msgs_py.commands; print('numpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "False\n"


def test_ctrl_c_leaving_main_is_one_line_and_status_130(capsys):
    def interrupted() -> int:
        raise KeyboardInterrupt

    assert commands.guarded("shems-x", interrupted) == commands.EXIT_INTERRUPTED == 130
    captured = capsys.readouterr()
    assert captured.err == "\nshems-x: interrupted\n" and captured.out == ""


def test_ctrl_c_of_shems_sim_keeps_the_log_marked_interrupted(tmp_path):
    """SIGINT mid-run (what Ctrl-C sends): one line, exit 130, and the log holds the steps so far with a final
    status that says interrupted (the plant node's convention), which shems-rms reports."""
    from shems_analysis.report import evaluate

    log = tmp_path / "run.mcap"
    command = [str(Path(sys.executable).parent / "shems-sim"), "--duration", "1000", "--quiet", "--out", str(log)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (log.exists() and log.stat().st_size > 100_000):
            time.sleep(0.05)  # the run is on: its first blocks of steps are in the log
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130 and err == "\nshems-sim: interrupted\n" and out == "", err
    run = evaluate(log).run
    assert run.state == "interrupted" and run.marks[0].startswith("interrupted at step "), run.marks
