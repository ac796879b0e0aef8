#!/usr/bin/env bash
# Create the venv and install the project with its ROS 2 (PyPI wheels) and test extras at the
# exact versions of constraints.txt (what the whole suite last passed with; scripts/lock.py
# writes it), then check the venv holds exactly those. FSW_LATEST=1 installs the newest versions
# the package indexes serve instead, into .venv-latest (scripts/venv.sh). As root, install
# nftables for the cross-host tests when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh
PYTHON=${PYTHON:-python3}
fresh=0
if [ ! -x "$FSW_VENV/bin/python" ]; then
  "$PYTHON" -m venv "$FSW_VENV"
  fresh=1
fi
install=("$FSW_VENV/bin/python" -m pip install -q)
if [ "${FSW_LATEST:-0}" = 1 ]; then
  install+=(--upgrade --upgrade-strategy eager)
else
  install+=(-c constraints.txt)
fi
# The build tools are the venv's own (pinned like the rest), so the project builds without
# build isolation.
"${install[@]}" pip setuptools wheel
"${install[@]}" --no-build-isolation ".[ros,test]"
if [ "${FSW_LATEST:-0}" != 1 ] && ! "$FSW_VENV/bin/python" scripts/lock.py --check; then
  if [ "$fresh" = 1 ]; then
    echo "setup: the new $FSW_VENV differs from constraints.txt (above)" >&2
    exit 1
  fi
  echo "setup: $FSW_VENV differs from constraints.txt (above); rm -r $FSW_VENV for the tested versions" >&2
fi
# nftables drops packets on the cross-host tests' links (tests/test_cross_host.py); without it
# (not root, no apt-get, no network) those tests skip and say why.
if ! command -v nft >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  apt-get install -y -qq nftables >/dev/null 2>&1 \
    || { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq nftables >/dev/null 2>&1; } \
    || echo "setup: nftables not installed; the lossy-link tests will skip"
fi
