#!/usr/bin/env bash
# bench.sh [--quick] [--sections latency,tick,lockstep] [--executor events|single]
#          [--compare-executors] [--out FILE]
# Performance benchmarks of the node graph in one run on this machine: end-to-end latency,
# realtime tick regularity (idle and with a CPU burner), lockstep real-time factors, the
# default experiment's wall time and each node's peak memory. Prints a table and a JSON
# summary, also written to results/bench.json (or FILE). Reports; never fails on a figure.
# About 6 minutes (--quick: about one; --compare-executors: twice as long).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_measurement bench
export MPLBACKEND=Agg
# In a process group of its own, so that Ctrl-C and SIGTERM reach it and it stops its nodes.
amos_run_in_group python -m amos_bench.bench --launcher "$here/ros2run.sh" "$@"
