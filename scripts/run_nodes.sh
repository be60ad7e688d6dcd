#!/usr/bin/env bash
# run_nodes.sh [--lockstep] [--no-predator] [-- EXTRA_ROS_ARGS...]: start the whole graph, each
# node as `ros2 run` would, from this shell. Every output line is prefixed with its node's name;
# Ctrl-C (or SIGTERM) stops them all cleanly.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
"$here/setup.sh" >/dev/null 2>&1 || "$here/setup.sh"
amos_activate

mode=realtime
bridge_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --lockstep) mode=lockstep ;;
    --no-predator) bridge_args+=(-p scenario.enabled:=false) ;;
    --) shift; break ;;
    *) amos_die "unknown option $1 (use --lockstep, --no-predator, -- ROS_ARGS)" ;;
  esac
  shift
done
extra=("$@")

pids=()
start() { # start NAME PKG EXE [ROS ARGS]
  local name=$1 pkg=$2 exe=$3
  shift 3
  local params="$AMOS_INSTALL/$pkg/share/$pkg/config/$pkg.yaml"
  "$here/ros2run.sh" "$pkg" "$exe" --ros-args --params-file "$params" "$@" "${extra[@]}" \
    > >(sed -u "s/^/[$name] /") 2>&1 &
  pids+=("$!")
}
stop() {
  trap - INT TERM
  amos_say "stopping ${#pids[@]} nodes"
  kill -INT "${pids[@]}" 2>/dev/null || true
  wait "${pids[@]}" 2>/dev/null || true
}
trap stop INT TERM

amos_say "ROS_DOMAIN_ID=$ROS_DOMAIN_ID discovery=$ROS_AUTOMATIC_DISCOVERY_RANGE mode=$mode"
start preprocess amos_preprocess preprocess_node
start ico amos_learning ico_node
start cpg amos_cpg cpg_node
start sim amos_sim_bridge sim_bridge_node -p mode:="$mode" "${bridge_args[@]}"
amos_say "running; watch with: ./scripts/echo.sh /amos/learning/rho1 (Ctrl-C stops all)"
wait "${pids[@]}" || true
