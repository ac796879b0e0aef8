#!/usr/bin/env bash
# Set up the venv (project + ROS 2 Jazzy wheels + test tools at the versions of constraints.txt;
# FSW_LATEST=1: the newest, in .venv-latest) and run the whole test suite: on FSW_TEST_WORKERS
# (default 2) pytest-xdist workers, each with a ROS domain of its own (tests/conftest.py), a
# module's tests on one worker and the slowest modules first; then the tests with a wall-clock
# bound (marker serial) alone. Each phase ends with its slowest tests. With arguments, one
# plain pytest run of those (e.g. bash scripts/test.sh tests/test_fit.py).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/venv.sh
source "$FSW_VENV/bin/activate"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export AMENT_PREFIX_PATH="$FSW_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
ruff check .
if [ $# -gt 0 ]; then
  exec python -m pytest -q --durations=25 "$@"
fi
# The paper's reproduction for the committed parameters, figures included (kept in out/paper;
# tests/test_docs_commands.py checks the docs' list of its files against it).
mkdir -p out
fsw-paper --output out/paper
status=0
python -m pytest -q -n "${FSW_TEST_WORKERS:-2}" --dist loadfile --no-loadscope-reorder \
  -m "not serial" --durations=25 || status=$?
mapfile -t serial < <(grep -l "pytest.mark.serial" tests/test_*.py)
python -m pytest -q -m serial --durations=10 "${serial[@]}" || status=$?
exit "$status"
