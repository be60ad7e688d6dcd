#!/usr/bin/env bash
# Set up amos-ros on this machine: a Python environment with ROS 2 Jazzy, then colcon build.
# Idempotent: a rerun with nothing changed only checks and returns in seconds.
set -euo pipefail
source "$(dirname "$0")/lib/common.sh"
cd "$AMOS_ROOT"

step() { amos_say "setup: $*"; }
fail() { amos_die "setup failed at step '$1': $2"; }

stamp_of() { # a hash of what a step depends on
  cat "$@" 2>/dev/null | sha256sum | cut -d' ' -f1
}

# 1. Python environment.
if amos_system_ros; then
  step "ROS 2 Jazzy is sourced ($(command -v ros2 || echo 'no ros2 CLI')): using it, venv with system site-packages"
  venv_flags=(--system-site-packages)
  # colcon stays in the venv, so that the built executables run on the venv's python (which
  # sees both the system's rclpy and the venv's pybullet).
  requirements=$(grep -vE '^ros-jazzy-' requirements.txt)
  mode=system
else
  step "no sourced ROS 2 Jazzy: using ROS 2 Jazzy wheels from PyPI in .venv"
  venv_flags=()
  requirements=$(cat requirements.txt)
  mode=wheels
fi
req_stamp=$(printf '%s\n%s\n' "$mode" "$requirements" | sha256sum | cut -d' ' -f1)
if [ ! -x "$AMOS_VENV/bin/python" ]; then
  step "creating .venv"
  python3 -m venv "${venv_flags[@]}" "$AMOS_VENV" || fail "venv" "python3 -m venv failed (is python3-venv installed?)"
fi
if [ "$(cat "$AMOS_VENV/.amos-requirements" 2>/dev/null)" != "$req_stamp" ]; then
  step "installing pinned requirements into .venv (about a minute the first time)"
  printf '%s\n' "$requirements" > "$AMOS_VENV/requirements.amos.txt"
  "$AMOS_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r "$AMOS_VENV/requirements.amos.txt" || fail "requirements" "pip install failed; see the output above"
  echo "$req_stamp" > "$AMOS_VENV/.amos-requirements"
else
  step "requirements up to date"
fi

# 2. Build the workspace.
set +u
source "$AMOS_VENV/bin/activate"
set -u
src_stamp=$( (cd "$AMOS_WS/src" && find . -type f ! -path '*/__pycache__/*' ! -name '*.pyc' \
  -print0 | sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1)
src_stamp="$src_stamp-$req_stamp"
if [ "$(cat "$AMOS_WS/.amos-build" 2>/dev/null)" != "$src_stamp" ] || [ ! -f "$AMOS_INSTALL/setup.bash" ]; then
  step "colcon build of amos_ws"
  (cd "$AMOS_WS" && colcon --log-base log build --event-handlers console_cohesion- summary+ \
     > "$AMOS_WS/colcon-build.log" 2>&1) \
    || { tail -n 40 "$AMOS_WS/colcon-build.log" >&2; fail "colcon build" "see amos_ws/colcon-build.log"; }
  echo "$src_stamp" > "$AMOS_WS/.amos-build"
else
  step "workspace build up to date"
fi
step "done (activate with: source scripts/activate.sh)"
