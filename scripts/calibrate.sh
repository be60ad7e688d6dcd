#!/usr/bin/env bash
# calibrate.sh [--port DEV] [--baud-rate B] [--servo-ids 1,...,20] [--directions FILE |
#   --ask-directions] [--out FILE]: with torque off, the robot placed in the standing posture by
# hand, read every servo and write a params file for hardware_bridge_node (docs/hardware.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/common.sh"
"$here/setup.sh"
amos_activate
exec "$here/ros2run.sh" amos_hardware calibrate "$@"
