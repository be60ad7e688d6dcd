# Source this file to get the amos-ros environment in your shell: source scripts/activate.sh
# It leaves your shell's options as they were (no `set -u`), and when set-up has not run it
# prints what to do and returns 1 instead of closing the terminal.
# shellcheck shell=bash
source "$(dirname "${BASH_SOURCE[0]}")/lib/common.sh"
amos_activate
