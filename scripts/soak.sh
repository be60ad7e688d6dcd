#!/usr/bin/env bash
# soak.sh [--minutes N] [--attacks N] [--ceiling-attacks N] [--composed]
#         [--skip-realtime] [--skip-lockstep] [--out FILE]
# The graph run for a long time: the realtime graph for N minutes (default 10) with the predator
# scenario repeating (per node CPU % and resident memory at the start and end, and the slope;
# missed and late ticks; answer latency percentiles), then a lockstep run of 1,000 attacks
# (memory growth per 100 attacks; every attack after learning escaped on the sound) and 200
# paired attacks from rho1 at its ceiling (every one escaped, no input refused). Prints a
# summary and writes results/soak.json (or FILE). Reports; never fails on a figure.
# About 10 + 25 + 6 minutes on two cores (docs/performance.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_measurement soak
# In a process group of its own, so that Ctrl-C and SIGTERM reach it and it stops its nodes.
amos_run_in_group python -m amos_bench.soak --launcher "$here/ros2run.sh" "$@"
