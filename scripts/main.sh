#!/usr/bin/env bash
# The main job: set up the venv (scripts/setup.sh), then show the model at the design point and
# reproduce the paper. When the ROS 2 node graph is installed (fsw-demo), fly the design-point
# closed loop too.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/venv.sh
source "$FSW_VENV/bin/activate"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$((1 + $$ % 200))}
export AMENT_PREFIX_PATH="$FSW_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
mkdir -p out
fsw-model eig --velocity 1000
fsw-model locus --from 500 --to 2000 --points 301 --output out/fig01_open_loop_locus.png
fsw-paper --output out/paper
if command -v fsw-demo >/dev/null 2>&1; then
  fsw-demo --output out/demo
fi
echo "results in $PWD/out (paper report: out/paper/report.md)"
