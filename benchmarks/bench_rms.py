"""Evaluating a 60 s, 1 kHz log against reading the same file with rosbags alone."""

import time
from pathlib import Path

from rosbags.highlevel import AnyReader

from shems_analysis.report import evaluate
from shems_controller.laws import make_law
from shems_plant.params import defaults
from shems_sim.runner import simulate


def bare_read(path: Path) -> float:
    start = time.perf_counter()
    with AnyReader([path]) as reader:
        for connection, _t, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
    return time.perf_counter() - start


def main() -> None:
    path = Path("/tmp/bench_rms.mcap")
    simulate(defaults().replace(simulation={"duration": 60.0}), make_law("passive", 0, 2000), path)
    t_read = min(bare_read(path) for _ in range(2))
    t_eval = []
    for _ in range(2):
        start = time.perf_counter()
        evaluate(path)
        t_eval.append(time.perf_counter() - start)
    print(
        f"60 s log ({path.stat().st_size / 1e6:.1f} MB): rosbags read+deserialize {t_read:.2f} s, "
        f"shems evaluation {min(t_eval):.2f} s -> ratio {min(t_eval) / t_read:.2f}"
    )


if __name__ == "__main__":
    main()
