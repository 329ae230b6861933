"""The launch scripts' own option checks: a missing or bad value is exit 2 with one line naming the option,
before anything is set up or started. (Was: ``--law`` without a value ended in bash's "unbound variable",
exit 1; ``--duration abc`` started the recorder, which cut the earlier run's log, before the plant refused
it; ``--out FILE`` was mkdir's own message, exit 1.)"""

import subprocess
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "launch_scripts"


@pytest.mark.parametrize(
    "script, argv, message",
    [
        ("run_distributed.sh", ["--law"], "run_distributed.sh: error: --law needs a value"),
        (
            "run_distributed.sh",
            ["--duration", "abc"],
            "run_distributed.sh: error: --duration: expected simulated seconds > 0, got 'abc'",
        ),
        (
            "run_distributed.sh",
            ["--duration", "0.0"],
            "run_distributed.sh: error: --duration: expected simulated seconds > 0, got '0.0'",
        ),
        (
            "run_distributed.sh",
            ["--mode", "fast"],
            "run_distributed.sh: error: --mode: expected lockstep or realtime, got 'fast'",
        ),
        ("run_distributed.sh", ["--out", "FILE"], "run_distributed.sh: error: --out: 'FILE' is not a directory"),
        ("compare_laws.sh", ["--window"], "compare_laws.sh: error: --window needs a value"),
        ("compare_laws.sh", ["--out", "FILE"], "compare_laws.sh: error: --out: 'FILE' is not a directory"),
        ("run_multihost.sh", ["--out", "FILE"], "run_multihost.sh: --out: 'FILE' is not a directory"),
    ],
)
def test_a_bad_option_is_exit_2_naming_it_before_anything_runs(tmp_path, script, argv, message):
    file = tmp_path / "a-file"
    file.write_text("not a directory\n")
    argv = [str(file) if a == "FILE" else a for a in argv]
    proc = subprocess.run(
        ["bash", str(SCRIPTS / script), *argv], capture_output=True, text=True, timeout=30, cwd=tmp_path
    )
    assert proc.returncode == 2 and proc.stderr == message.replace("FILE", str(file)) + "\n", proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # nothing made
