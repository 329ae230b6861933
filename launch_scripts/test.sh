#!/usr/bin/env bash
# Set up if needed, then lint (ruff), check the formatting (ruff format), type-check (mypy, the packages
# listed in pyproject.toml) and run the test suite (extra arguments go to pytest). Stops at the first failure.
# The tests run on two pytest-xdist workers (SHEMS_TEST_WORKERS; 1: in this process), the tests of a module
# with a shared fixture on one worker; a ROS test runs on a DDS domain of its worker's own slice of
# SHEMS_TEST_DOMAINS (tests/ros_fixtures.py), so two never share one.
# --quick: the pure tests only (no ROS, no fuzz), for the edit loop. Measured on this 2-core VM on 2026-12-22 (its
# speed varies by a third within an hour, so compare back-to-back runs): at 05a13e1 the whole suite 4 min 30 s of
# pytest, --quick 79 s (107 s at 0532c23, the commit before the BLAS rule below).
# Usage: test.sh [--quick] [PYTEST ARGUMENTS...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
quick=()
if [ "${1:-}" = "--quick" ]; then
  quick=(-m "not ros and not fuzz")
  shift
fi
"$root/launch_scripts/setup.sh"
cd "$root"
bin="$root/.venv/bin"
"$bin/ruff" check .
"$bin/ruff" format --check .
"$bin/mypy"
# One BLAS thread per process, the rule of the console commands (shems_msgs_py/commands.py): every product of
# the engine is small, and two workers each with OpenBLAS's threads spin on 2 cores (a third of the CPU time of
# --quick went to the spinning; the times above)
if [ -z "${OPENBLAS_NUM_THREADS:-}${GOTO_NUM_THREADS:-}${OMP_NUM_THREADS:-}" ]; then
  export OPENBLAS_NUM_THREADS=1
fi
workers="${SHEMS_TEST_WORKERS:-2}"
parallel=()
if [ "$workers" -gt 1 ]; then
  parallel=(-n "$workers" --dist loadgroup)
fi
exec "$bin/python" -m pytest "${quick[@]}" "${parallel[@]}" "$@"
