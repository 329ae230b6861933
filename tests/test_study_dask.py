"""shems-study run --scheduler on a real Dask cluster (a scheduler and two single-thread workers on localhost):
the same rows as the local run, and a worker killed mid-study loses and duplicates nothing."""

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="dask distributed not installed (pip install 'shems[study-dask]')")

from shems_study.cli import main

BIN = Path(sys.executable).parent
STUDY = ["--grid", "road.speed_kmh=40,100", "--laws", "passive,fuzzy9", "--seeds", "1-2", "--duration", "1", "--quiet"]


class Cluster:
    """``dask scheduler`` and ``dask worker`` processes, each ended by :meth:`stop`."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.file = root / "scheduler.json"
        self.procs: dict[str, subprocess.Popen] = {}
        self.env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}

    def start(self, workers: int) -> str:
        self._spawn(
            "scheduler",
            ["scheduler", "--scheduler-file", str(self.file), "--port", "0", "--no-dashboard", "--host", "127.0.0.1"],
        )
        deadline = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(self.file.read_text())["address"]
        for i in range(workers):
            # no nanny: killing the worker process is then losing the worker (a nanny would restart it)
            self._spawn(
                f"worker{i}",
                [
                    "worker",
                    "--scheduler-file",
                    str(self.file),
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
            )
        from distributed import Client

        if workers:
            with Client(address, timeout=30) as client:
                client.wait_for_workers(workers, timeout=60)
        return address

    def _spawn(self, name: str, args: list[str]) -> None:
        log = (self.root / f"{name}.log").open("w")
        self.procs[name] = subprocess.Popen(
            [str(BIN / "dask"), *args], stdout=log, stderr=subprocess.STDOUT, env=self.env
        )

    def stop(self) -> None:
        """Workers first, then the scheduler (a scheduler gone first leaves workers retrying to reach it)."""
        for proc in sorted(self.procs.values(), key=lambda p: p is self.procs["scheduler"]):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """One cluster for the module (started once: a start takes seconds); the worker-loss test comes last."""
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        c.address = c.start(2)
        yield c
    finally:
        c.stop()


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    assert main(["run", *STUDY, "--out", str(out), "--workers", "1"]) == 0
    return (out / "results.csv").read_bytes()


def test_dask_cluster_gives_the_local_rows(tmp_path, cluster, local):
    address = cluster.address
    out = tmp_path / "dask"
    assert main(["run", *STUDY, "--out", str(out), "--scheduler", address, "--chunk-size", "2"]) == 0
    assert (out / "results.csv").read_bytes() == local
    executor = json.loads((out / "study.json").read_text())["executor"]
    assert executor["kind"] == "dask" and executor["workers"] == 2 and executor["chunks"] == 4


def test_a_worker_lost_mid_study_loses_and_duplicates_nothing(tmp_path, cluster, local):
    address = cluster.address
    out = tmp_path / "lost"
    results = out / "results.csv"
    killed = {}

    def kill_one_worker_after_the_first_rows() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not results.exists() or len(results.read_text().splitlines()) < 2):
            time.sleep(0.02)
        killed["rows_then"] = len(results.read_text().splitlines()) - 1 if results.exists() else 0
        cluster.procs["worker0"].kill()

    killer = threading.Thread(target=kill_one_worker_after_the_first_rows)
    killer.start()
    try:
        assert main(["run", *STUDY, "--out", str(out), "--scheduler", address, "--chunk-size", "1"]) == 0
    finally:
        killer.join(timeout=70)
    assert cluster.procs["worker0"].wait(timeout=10) != 0  # it was killed, not finished
    assert killed["rows_then"] < 8, "the worker was killed after the study had finished"
    assert results.read_bytes() == local
    with open(results, newline="") as f:
        ids = [r["case_id"] for r in csv.DictReader(f)]
    assert len(ids) == len(set(ids)) == 8


def test_a_scheduler_without_workers_is_exit_2_within_the_bound(tmp_path):
    """Was: a scheduler without workers made the study wait forever. Now bounded (WORKERS_TIMEOUT, 2 s here)
    and named with the address; the command's exit status for it is 2 (tests/test_bad_inputs2.py)."""
    from shems_study.execute import ClusterError, connect

    empty = Cluster(tmp_path)
    try:
        address = empty.start(0)
        started = time.monotonic()
        with pytest.raises(ClusterError, match=f"the Dask scheduler {address} has no worker after 2 s"):
            connect(address, timeout=10.0, workers_timeout=2.0)
        assert time.monotonic() - started < 15
    finally:
        empty.stop()
