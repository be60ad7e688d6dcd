#!/usr/bin/env bash
# gaits.sh [--v V ...] [--seeds S ...] [--patterns P ...] [--out DIR] [--docs]
# The gait table: every walking pattern on the simulated robot in lockstep, several seeds,
# without ROS: body-frame velocity, yaw rate, foot slip, leg-to-leg contacts, falls, the 2 m
# sideways check, a figure of every pattern's path and one of each pattern's joint commands.
# Writes DIR (default results/gaits/); --docs also updates docs/gaits.md and its figures.
# About 2 minutes (2 v x 12 patterns x 3 seeds x 16 s simulated, plus the sideways check).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_offline
python -m amos_studies.gaits "$@"
