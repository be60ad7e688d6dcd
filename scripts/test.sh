#!/usr/bin/env bash
# test.sh [--fast] [PYTEST ARGS...]: the test command. Sets up when needed, lints, then runs
# pytest over tests/ and every package's test/ in an isolated ROS environment: a ROS_DOMAIN_ID no
# other amos-ros run on this machine holds, localhost-only discovery, logs in a temporary folder.
# --fast: only the tests that start no ROS graph and are not slow (the pure modules, seconds).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
cd "$AMOS_ROOT"

"$here/setup.sh"
amos_activate
amos_claim_domain
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS
scratch="$(mktemp -d /tmp/amos-test.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT
export ROS_LOG_DIR="$scratch/ros_log"
# What a bring-up keeps in ROS_HOME (the learned weight) stays in the run's scratch folder too.
export ROS_HOME="$scratch/ros_home"
export AMOS_TEST_SCRATCH="$scratch"
export MPLBACKEND=Agg

amos_say "test: ruff check and format check"
ruff check --no-cache . || amos_die "ruff check found problems (fix them or run: ruff check --fix .)"
ruff format --no-cache --check . || amos_die "ruff format found unformatted files (run: ruff format .)"

tier=()
if [ "${1:-}" = "--fast" ]; then
  shift
  tier=(-m "not graph and not slow")
fi
amos_say "test: pytest (ROS_DOMAIN_ID=$ROS_DOMAIN_ID, ROS_LOG_DIR=$ROS_LOG_DIR)"
python -m pytest tests amos_ws/src/*/test "${tier[@]}" "$@"
