#!/usr/bin/env bash
# run_nodes.sh [--lockstep] [--no-predator] [-- EXTRA_ROS_ARGS...]: start the whole graph, each
# node as `ros2 run` would, from this shell. Every output line is prefixed with its node's name;
# Ctrl-C (or SIGTERM) stops them all cleanly. Each node runs in a process group of its own and
# the stop signal goes to the whole group (the real `ros2 run` passes none on to its node).
# The controller nodes run on the simulation's /clock (use_sim_time); ico_node keeps rho1 in
# $ROS_HOME/amos/<namespace>/rho1.json.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
# Set-up runs once, quiet; its output is shown only when it fails.
setup_log="$(mktemp /tmp/amos-run_nodes-setup.XXXXXX)"
if ! "$here/setup.sh" >"$setup_log" 2>&1; then
  cat "$setup_log" >&2
  rm -f "$setup_log"
  amos_die "set-up failed (its output is above)"
fi
rm -f "$setup_log"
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
# ico_node keeps rho1 in $ROS_HOME/amos/<namespace>/rho1.json (as the launch file and
# amos_controller do); `-- -p weight_file:=PATH` (empty: not stored) decides otherwise.
namespace=amos
for arg in "${extra[@]}"; do
  case "$arg" in __ns:=*) namespace=${arg#__ns:=}; namespace=${namespace#/} ;; esac
done
weight=(-p "weight_file:=${ROS_HOME:-$HOME/.ros}/amos/$namespace/rho1.json")
# Outside the default namespace every TF frame carries "<namespace>/" (as the launch file does).
prefix=()
[ "$namespace" = amos ] || prefix=(-p "frame_prefix:=$namespace/")

groups=()
start() { # start NAME PKG EXE [ROS ARGS]
  local name=$1 pkg=$2 exe=$3
  shift 3
  local params="$AMOS_INSTALL/$pkg/share/$pkg/config/$pkg.yaml"
  amos_start_group "$here/ros2run.sh" "$pkg" "$exe" --ros-args --params-file "$params" "$@" \
    "${extra[@]}" > >(sed -u "s/^/[$name] /") 2>&1
  groups+=("$AMOS_GROUP_PID")
}
stopping=0
stop() {
  trap - INT TERM
  stopping=1
  amos_say "stopping ${#groups[@]} nodes"
  for group in "${groups[@]}"; do kill -s INT -- "-$group" 2>/dev/null || true; done
  for group in "${groups[@]}"; do amos_wait_group "$group"; done
}
trap stop INT TERM

amos_say "ROS_DOMAIN_ID=$ROS_DOMAIN_ID discovery=$ROS_AUTOMATIC_DISCOVERY_RANGE mode=$mode"
sim_time=(-p use_sim_time:=true)
start preprocess amos_preprocess preprocess_node "${sim_time[@]}"
start ico amos_learning ico_node "${sim_time[@]}" "${weight[@]}"
start cpg amos_cpg cpg_node "${sim_time[@]}"
start state amos_description state_publisher "${sim_time[@]}" "${prefix[@]}"
start sim amos_sim_bridge sim_bridge_node -p mode:="$mode" "${bridge_args[@]}" "${prefix[@]}"
amos_say "running; watch with: ./scripts/echo.sh /amos/learning/rho1 (Ctrl-C stops all)"
# `wait` returns early when a signal's trap runs; the trap has then stopped every group.
wait "${groups[@]}" 2>/dev/null || true
[ "$stopping" = 1 ] || stop
