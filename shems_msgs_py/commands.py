"""The console commands of ``[project.scripts]``: each runs its module's ``main`` in a process whose BLAS is
single-threaded unless the user chose otherwise.

Every product shems computes per step is small (at most 34 x 40 per scenario); a multi-threaded BLAS
wakes its threads for them and, on the 2-core machine, cost the 10 s batch run 60 % more CPU time
(0.72 against 0.45 s for the plant's steps, ``benchmarks/README.md``) and takes cores from the other nodes
of a distributed run. The variable must be set before NumPy is first imported, so each command imports
its module only after setting it; ``python -m`` runs of the modules keep the environment as it is.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from importlib import import_module

#: The variables OpenBLAS takes its thread count from, in its order; any one set is the user's choice.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def _command(module: str) -> Callable[[], int]:
    """The console command that runs ``module``'s ``main()`` (imported when the command runs)."""

    def run() -> int:
        if not any(name in os.environ for name in _BLAS_THREADS):
            os.environ["OPENBLAS_NUM_THREADS"] = "1"
        return import_module(module).main()

    return run


shems_sim = _command("shems_sim.cli")
shems_rms = _command("shems_analysis.cli")
shems_frf = _command("shems_analysis.frf_cli")
shems_plant = _command("shems_plant.node")
shems_controller = _command("shems_controller.node")
shems_recorder = _command("shems_recorder.node")
shems_foxglove = _command("shems_foxglove.node")
shems_study = _command("shems_study.cli")
shems_report = _command("shems_study.findings")
