#!/usr/bin/env bash
# arena.sh [--minutes M] [--seeds S ...] [--v V] [--pattern P] [--out DIR] [--docs]
# Obstacle avoidance measured: in each seed's walled arena, M simulated minutes (default 10)
# with the reactive avoidance on and then off, in lockstep without ROS: path length, closest
# approach to a wall or box, ticks touching one, and a figure of the paths. Writes DIR (default
# results/arena/); --docs also updates docs/arena.md and docs/figure_arena.png.
# About 1 minute of wall time per simulated 10 minutes and run on an idle core.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_offline
python -m amos_studies.arena "$@"
