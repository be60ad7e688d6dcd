#!/usr/bin/env bash
# sweep.sh --out DIR [--mu 0.2,0.35 --protocol delay,trace ... --seeds 20] [--jobs 2 | --scheduler ADDRESS]
# A grid of learning experiments over seeds, several at once, each run in a ROS domain of its
# own; resumable (rerun the same command to go on); writes DIR/sweep.csv (one row per run),
# DIR/summary.csv and DIR/summary.png. With --scheduler the runs go to an existing Dask
# cluster. `sweep.sh --help` lists every option; docs/science.md shows what it is for.
# sweep.sh --science --out DIR runs the studies of docs/science.md and draws their figures.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
amos_prepare_offline
if [ "${1:-}" = "--science" ]; then
  shift
  exec python -m amos_studies.science "$@"
fi
exec python -m amos_studies.sweep "$@"
