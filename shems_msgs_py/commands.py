"""The console commands of ``[project.scripts]``: each runs its module's ``main`` in a process whose BLAS is
single-threaded unless the user chose otherwise.

Every product shems computes per step is small (at most 34 x 40 per scenario); a multi-threaded BLAS
wakes its threads for them and, on the 2-core machine, cost the 10 s batch run 60 % more CPU time
(0.72 against 0.45 s for the plant's steps, ``benchmarks/README.md``) and takes cores from the other nodes
of a distributed run. The variable must be set before NumPy is first imported, so these functions import
their module only after setting it; ``python -m`` runs of the modules keep the environment as it is.
"""

from __future__ import annotations

import os
from importlib import import_module

#: The variables OpenBLAS takes its thread count from, in its order; any one set is the user's choice.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def _run(module: str) -> int:
    if not any(name in os.environ for name in _BLAS_THREADS):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
    return import_module(module).main()


def shems_sim() -> int:
    return _run("shems_sim.cli")


def shems_rms() -> int:
    return _run("shems_analysis.cli")


def shems_frf() -> int:
    return _run("shems_analysis.frf_cli")


def shems_plant() -> int:
    return _run("shems_plant.node")


def shems_controller() -> int:
    return _run("shems_controller.node")


def shems_recorder() -> int:
    return _run("shems_recorder.node")


def shems_study() -> int:
    return _run("shems_study.cli")


def shems_report() -> int:
    return _run("shems_study.findings")
