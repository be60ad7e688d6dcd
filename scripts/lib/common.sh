# Sourced by the scripts in scripts/: paths, messages, the environment of the workspace.
# shellcheck shell=bash

AMOS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
AMOS_VENV="$AMOS_ROOT/.venv"
AMOS_WS="$AMOS_ROOT/amos_ws"
AMOS_INSTALL="$AMOS_WS/install"

amos_say() { printf '[amos] %s\n' "$*" >&2; }
# Print the error and end the script; in an interactive shell (one that sourced activate.sh)
# return 1 instead: exiting there would close the user's terminal. A caller that must stop
# there too writes `amos_die ...; return 1`.
amos_die() {
  printf '[amos] error: %s\n' "$*" >&2
  case $- in
    *i*) return 1 ;;
  esac
  exit 1
}

# True when a ROS 2 Jazzy installation is sourced in this shell and its rclpy imports (with
# the interpreter $1, default python3).
amos_system_ros() {
  [ "${ROS_DISTRO:-}" = "jazzy" ] && [ -z "${AMOS_IGNORE_SYSTEM_ROS:-}" ] \
    && "${1:-python3}" -c 'import rclpy' >/dev/null 2>&1
}

# Defaults that keep a run on this machine: localhost discovery unless the user opted
# into a network by setting ROS_AUTOMATIC_DISCOVERY_RANGE (e.g. SUBNET) themselves.
amos_isolation_defaults() {
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
  export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
  export PYTHONUNBUFFERED=1
}

# Activate the venv and the built workspace. Fails with a hint when set-up has not run. The
# two activation scripts read unset variables, so `set -u` is off while they run and then as
# the caller had it (a script's `set -u` stays on, a user's shell gets none).
amos_activate() {
  [ -x "$AMOS_VENV/bin/python" ] || { amos_die "no .venv: run ./scripts/setup.sh first"; return 1; }
  [ -f "$AMOS_INSTALL/setup.bash" ] \
    || { amos_die "workspace not built: run ./scripts/setup.sh first"; return 1; }
  local nounset=
  case $- in
    *u*) nounset=1 ;;
  esac
  set +u
  # shellcheck disable=SC1091
  source "$AMOS_VENV/bin/activate"
  # shellcheck disable=SC1091
  source "$AMOS_INSTALL/setup.bash"
  if [ -n "$nounset" ]; then
    set -u
  fi
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$AMOS_VENV:"*) ;;
    *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$AMOS_VENV" ;;
  esac
  amos_isolation_defaults
}

# Claim a ROS_DOMAIN_ID no other amos-ros run on this machine holds, for as long as this
# shell lives (an flock on a file per id, released when the shell exits). The ids and their
# lock files are amos_experiment.domains', the claim sweeps make too: call after amos_activate.
amos_claim_domain() {
  local id lock candidate candidates
  mapfile -t candidates < <(python -m amos_experiment.domains)
  [ "${#candidates[@]}" -gt 0 ] || amos_die "no ROS domains from python -m amos_experiment.domains"
  for candidate in "${candidates[@]}"; do
    read -r id lock <<< "$candidate"
    exec {AMOS_DOMAIN_FD}>"$lock" || continue
    if flock -n "$AMOS_DOMAIN_FD"; then
      export ROS_DOMAIN_ID="$id"
      return 0
    fi
    exec {AMOS_DOMAIN_FD}>&-
  done
  amos_die "no free ROS_DOMAIN_ID in ${candidates[0]%% *}..${candidates[-1]%% *}"
}

# What a run needs: set up when needed, activate, and a ROS_DOMAIN_ID of its own unless the
# user chose one (the id must be read before activation, which defaults it).
amos_prepare_run() {
  local user_domain="${ROS_DOMAIN_ID:-}"
  "$AMOS_ROOT/scripts/setup.sh"
  amos_activate
  if [ -z "$user_domain" ]; then
    amos_claim_domain
  fi
  cd "$AMOS_ROOT"
}

# What a script that runs the simulation without ROS needs (gaits.sh, arena.sh, sweep.sh's
# runner): set up when needed, activate, work from the project root, draw figures headless.
amos_prepare_offline() {
  "$AMOS_ROOT/scripts/setup.sh"
  amos_activate
  cd "$AMOS_ROOT"
  export MPLBACKEND=Agg
}

# What a measuring script needs (bench.sh, soak.sh; NAME names it): amos_prepare_run, the node
# logs in a temporary folder removed on exit (unless ROS_LOG_DIR is set), and a line saying the
# conditions of the measurement.
amos_prepare_measurement() {
  local name="$1"
  amos_prepare_run
  AMOS_SCRATCH="$(mktemp -d "/tmp/amos-$name.XXXXXX")"
  trap 'rm -rf "$AMOS_SCRATCH"' EXIT
  export ROS_LOG_DIR="${ROS_LOG_DIR:-$AMOS_SCRATCH/ros_log}"
  amos_say "$name: ROS_DOMAIN_ID=$ROS_DOMAIN_ID, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
}

# Seconds a process group gets to end after the signal that stops it, before SIGKILL
# (beyond the 10 s a node gives its own teardown: amos_common.lifecycle.STOP_TIMEOUT_S).
AMOS_GROUP_STOP_TIMEOUT_S=15

# Start "$@" in a process group of its own (job control); prints nothing, sets AMOS_GROUP_PID.
# A signal sent to that group reaches every process in it, which the real `ros2 run` needs:
# it forwards no signal to the node it starts.
amos_start_group() {
  set -m
  "$@" &
  AMOS_GROUP_PID=$!
  set +m
}

# Wait until the process group led by $1 is empty (its leader may end before the node it
# started); SIGKILL it after AMOS_GROUP_STOP_TIMEOUT_S.
amos_wait_group() {
  local group=$1 waited=0
  while kill -0 -- "-$group" 2>/dev/null; do
    if [ "$waited" -ge $((AMOS_GROUP_STOP_TIMEOUT_S * 10)) ]; then
      amos_say "process group $group still running ${AMOS_GROUP_STOP_TIMEOUT_S} s after the stop: killing it"
      kill -KILL -- "-$group" 2>/dev/null || true
      break
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
}

# Run "$@" in a process group of its own until it ends; SIGINT or SIGTERM sent to this shell
# goes on to the whole group as SIGINT, what a terminal's Ctrl-C sends (on SIGTERM the real
# `ros2 run` dies at once and loses its node's exit status; on SIGINT it waits for the node).
# The shell returns the command's status once the group is empty.
amos_run_in_group() {
  amos_start_group "$@"
  local group=$AMOS_GROUP_PID rc=0
  trap 'kill -s INT -- "-$group" 2>/dev/null || true' INT TERM
  while :; do
    wait "$group" && rc=0 || rc=$?
    kill -0 "$group" 2>/dev/null || break  # a trapped signal ends `wait` early: wait again
  done
  amos_wait_group "$group"
  trap - INT TERM
  return "$rc"
}
