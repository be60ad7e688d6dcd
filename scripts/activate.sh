# Source this file to get the amos-ros environment in your shell: source scripts/activate.sh
# shellcheck shell=bash
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.sh"
amos_activate
