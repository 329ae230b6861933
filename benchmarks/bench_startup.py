"""Start-up: whole ``shems-sim`` processes against a bare ``python -c "import numpy"`` process, same run.

Measured (wall and CPU time of the process, best of alternating rounds):
  * peer: ``python -c "import numpy"`` (the floor of any process of this package);
  * ``shems-sim --help``;
  * ``shems-sim --law passive --duration 10 --out run.mcap --quiet`` (10,000 steps, 50,003 messages logged).
Goal: the 10 s run in <= 0.5 s wall, i.e. real-time factor >= 20 including start-up and log.
Then the imports that cost most before the first step (``python -X importtime``, cumulative, ms).
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROUNDS = 5
#: the console script of this venv (what a user runs), else the module
SIM = (
    [str(Path(sys.executable).with_name("shems-sim"))]
    if Path(sys.executable).with_name("shems-sim").exists()
    else [sys.executable, "-m", "shems_sim.cli"]
)


def measure(command: list[str]) -> tuple[float, float]:
    """Seconds of wall time and of CPU time (user + system) of one process running ``command`` to its end.

    The CPU time is what the process itself needs, less disturbed by other load on a shared machine.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, timeout=120)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def import_costs(module: str, top: int = 10) -> list[tuple[float, str]]:
    """The ``top`` imports of ``module`` with the largest cumulative import time (ms), two levels deep."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", f"import {module}"],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    costs = []
    for line in done.stderr.splitlines():
        fields = line.removeprefix("import time:").split("|")
        if len(fields) == 3 and fields[1].strip().isdigit():
            level = (len(fields[2]) - len(fields[2].lstrip()) - 1) // 2  # 0: the module itself
            if level <= 2:  # what the module imports, and what those import
                costs.append((int(fields[1]) / 1000, "  " * level + fields[2].strip()))
    return sorted(costs, reverse=True)[:top]


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        commands = {
            'python -c "import numpy"': [sys.executable, "-c", "import numpy"],
            "shems-sim --help": SIM + ["--help"],
            "shems-sim --law passive --duration 10 --out run.mcap": SIM
            + ["--law", "passive", "--duration", "10", "--out", str(Path(tmp) / "run.mcap"), "--quiet"],
        }
        walls: dict[str, list[float]] = {name: [] for name in commands}
        cpus: dict[str, list[float]] = {name: [] for name in commands}
        for _ in range(ROUNDS):
            for name, command in commands.items():
                wall, cpu = measure(command)
                walls[name].append(wall)
                cpus[name].append(cpu)
    peer_wall, peer_cpu = min(walls['python -c "import numpy"']), min(cpus['python -c "import numpy"'])
    print(f"whole processes, best of {ROUNDS} alternating rounds: wall s (x the numpy process), CPU s (x)")
    for name in commands:
        wall, cpu = min(walls[name]), min(cpus[name])
        print(f"  {name:55s} {wall:6.3f} ({wall / peer_wall:4.1f}x)   {cpu:6.3f} ({cpu / peer_cpu:4.1f}x)")
    run = min(walls["shems-sim --law passive --duration 10 --out run.mcap"])
    print(f"  10 s run incl. start-up and log: real-time factor {10 / run:.1f} (goal >= 20, i.e. <= 0.5 s)")
    for module in ("shems_sim.cli", "shems_sim.runner"):
        print(f"largest cumulative imports of {module} (ms):")
        for ms, name in import_costs(module):
            print(f"  {ms:7.1f}  {name}")


if __name__ == "__main__":
    main()
