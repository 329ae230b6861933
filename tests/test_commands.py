"""The console commands: each runs its module's main() with single-threaded BLAS unless the user set it."""

import importlib
import os
import subprocess
import sys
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
