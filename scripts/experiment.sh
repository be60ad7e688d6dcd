#!/usr/bin/env bash
# experiment.sh [--profile escape|paper] [--compare] [--attacks N] [--mu X] [--seed S]
#               [--realtime] [--out DIR] [--in-process] [--composed] [--video]
#               [--robot sim|emulated]
# The main job: the predator-recognition learning experiment in simulation, headless. Sets up
# on first use, runs the four nodes in lockstep through the predator scenario and writes
# timeseries.csv, metrics.json, figure.png and the rosbag2 bag (bag/) to DIR (default
# results/<timestamp>/, with results/latest pointing at the newest); --video adds video.mp4.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_run
amos_say "experiment: ROS_DOMAIN_ID=$ROS_DOMAIN_ID (watch live with ROS_DOMAIN_ID=$ROS_DOMAIN_ID ./scripts/echo.sh /amos/learning/rho1)"
exec python -m amos_experiment.run_experiment --launcher "$here/ros2run.sh" "$@"
