"""The console commands: each runs its module's main() with single-threaded BLAS unless the user set it."""

import importlib
import os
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

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setattr(commands, "import_module", fake_import)
    assert getattr(commands, function)() == 7
    assert len(ran) == 1 and os.environ["OPENBLAS_NUM_THREADS"] == "1"


def test_a_users_blas_setting_is_kept(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "4")
    monkeypatch.setattr(commands, "import_module", lambda name: SimpleNamespace(main=lambda: 0))
    assert commands.shems_sim() == 0
    assert os.environ["OPENBLAS_NUM_THREADS"] == "4"
