#!/usr/bin/env bash
# Mutation testing of the pure algorithm modules with mutmut 3 (pinned in requirements.txt).
#   ./scripts/mutate.sh [--fresh] [--jobs N] [--list] [MODULE...]
# MODULE is a short name (window) or package.module (amos_learning.window); none: every module
# of the list below. Each module runs against the fast tier of its own package's tests
# (test/ with -m "not graph and not slow"); the script prints killed / survived / timeout per
# module, then the survivors by name (inspect one with the `show` line it prints).
#
# Nothing in amos_ws/src is ever written: each module gets a scratch project
# mutants/PACKAGE.MODULE/ (git-ignored) holding a copy of the package's sources and tests, and
# mutmut copies that again into mutants/PACKAGE.MODULE/mutants/ before it mutates anything.
# An interrupted run leaves only that scratch folder behind. Never use `mutmut apply` (it
# writes a mutant into the scratch copy's sources and that copy is reused by the next run).
# Results are cached per mutant in the scratch folder: a rerun with nothing changed takes
# seconds; --fresh drops the cache. The run is niced (nice -n 15): the machine is shared.
# --jobs N: mutmut's worker processes (--max-children; default 2); --jobs 1 leaves a core free.
# One module takes seconds to a couple of minutes: ./scripts/mutate.sh window
set -euo pipefail
source "$(dirname "$0")/lib/common.sh"
cd "$AMOS_ROOT"

# PACKAGE MODULE [FUNCTIONS]: FUNCTIONS (comma-separated, optional) restricts the score of a
# module to those functions and classes (sweep: its pure parts, not the process pool).
MODULES="\
amos_preprocess hysteresis
amos_preprocess obstacle
amos_learning ico
amos_learning filters
amos_learning window
amos_learning weight_store
amos_cpg cpg
amos_cpg psn
amos_cpg vrn
amos_cpg inputs
amos_cpg patterns
amos_cpg motor
amos_sim_bridge protocols
amos_sim_bridge predator
amos_experiment metrics
amos_studies sweep RunSpec,Grid,make_row,_format_time,Progress,number_or_inf,spread,summarise,_values,parse_fixed,grid_from_options
amos_hardware calibration
amos_hardware safety
amos_hardware health
amos_hardware control_table"

fresh=0
jobs=2
wanted=()
while [ $# -gt 0 ]; do
  case "$1" in
    --fresh) fresh=1 ;;
    --jobs)
      jobs=${2:-}
      [[ "$jobs" =~ ^[1-9][0-9]*$ ]] || amos_die "--jobs needs a number of workers (1, 2, ...)"
      shift ;;
    --list) printf '%s\n' "$MODULES"; exit 0 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    -*) amos_die "unknown option $1 (use --fresh, --jobs N, --list or MODULE...)" ;;
    *) wanted+=("$1") ;;
  esac
  shift
done

amos_activate
python -c 'import mutmut, sys; sys.exit(0 if mutmut.__version__.startswith("3.") else 1)' \
  2>/dev/null || amos_die "mutmut 3 is not installed in .venv: run ./scripts/setup.sh"

selected=()
if [ ${#wanted[@]} -eq 0 ]; then
  while IFS= read -r line; do selected+=("$line"); done <<< "$MODULES"
else
  for name in "${wanted[@]}"; do
    match=$(awk -v n="$name" '$2 == n || $1 "." $2 == n' <<< "$MODULES")
    [ -n "$match" ] || amos_die "unknown module '$name' (see --list)"
    selected+=("$match")
  done
fi

scratch_root="$AMOS_ROOT/mutants"
summary="$scratch_root/summary.tsv"
mkdir -p "$scratch_root"
: > "$summary"
# A mutant that reached the source tree would carry mutmut's trampolines (x_NAME__mutmut_N).
amos_leak_check() {
  if grep -rlI --include='*.py' '__mutmut_' "$AMOS_WS/src" >&2; then
    amos_die "mutate: the files above in amos_ws/src hold mutmut code: restore them (git diff)"
  fi
}
amos_leak_check

for entry in "${selected[@]}"; do
  read -r pkg mod functions <<< "$entry"
  if [ ! -f "$AMOS_WS/src/$pkg/$pkg/$mod.py" ]; then
    # The packages are being split up: a module that moved is found in its new package.
    moved=$(cd "$AMOS_WS/src" && compgen -G "*/*/$mod.py" | awk -F/ '$1 == $2' || true)
    [ "$(wc -w <<< "$moved")" = 1 ] || amos_die "no $pkg/$mod.py, and not one other package has it: ${moved:-none}"
    amos_say "mutate: $pkg.$mod is now ${moved%%/*}.$mod"
    pkg=${moved%%/*}
  fi
  src="$AMOS_WS/src/$pkg"
  work="$scratch_root/$pkg.$mod"
  [ "$fresh" = 1 ] && rm -rf "$work"
  mkdir -p "$work"
  # A fresh copy of sources and tests (cp -p keeps the times mutmut's cache compares).
  rm -rf "${work:?}/$pkg" "$work/test" "$work/helpers"
  cp -Rp "$src/$pkg" "$work/$pkg"
  cp -Rp "$src/test" "$work/test"
  mkdir -p "$work/helpers"
  find "$AMOS_ROOT/tests" -maxdepth 1 -name '*.py' ! -name 'test_*' ! -name conftest.py \
    -exec cp -p {} "$work/helpers/" \;
  cp -p "$AMOS_ROOT/conftest.py" "$work/conftest.py"
  find "$work" -name __pycache__ -prune -exec rm -rf {} +
  # The tests that talk to the bus emulator over a pseudo-terminal (test_emulator*, and
  # test_calibrate through calibrate.main) wait for replies with the SDK's wall-clock timeouts:
  # at nice 15 on a loaded machine the replies come late (seen: COMM_RX_TIMEOUT where a corrupt
  # reply was due, calibrate.main returning 1) and mutmut refuses a clean run that fails. They
  # are left out of the calibration, safety and health runs (test_calibration, test_safety and
  # test_health test those directly); control_table keeps them.
  # Likewise amos_experiment's test_node_launch (it stops real processes and waits for them
  # on the wall clock; seen failing at load 5: a process reported stuck that had stopped) is
  # left out of the metrics run, which test_metrics tests directly.
  ignore=""
  if [ "$pkg" = amos_hardware ] && [ "$mod" != control_table ]; then
    ignore=', "--ignore-glob=test/test_emulator*.py", "--ignore=test/test_calibrate.py"'
  elif [ "$pkg" = amos_experiment ] && [ "$mod" = metrics ]; then
    ignore=', "--ignore=test/test_node_launch.py"'
  fi
  # mutmut stops a mutant's tests at 30 x (their estimated time + timeout_constant) of CPU; the
  # estimate leaves out fixture set-up, so predator's tests, whose simulated recordings are set
  # up per test under mutmut, overran its default (1 s) without looping (183 of 673 "timeouts"
  # on 2026-12-21, docs/testing.md). Changing it reruns only the timeouts.
  timeout_constant=1.0
  [ "$mod" = predator ] && timeout_constant=10.0
  cat > "$work/pyproject.toml" <<EOF
# Written by scripts/mutate.sh; the pytest settings follow the repository's pyproject.toml.
[tool.mutmut]
source_paths = ["$pkg"]
only_mutate = ["$pkg/$mod.py"]
pytest_add_cli_args = ["-q", "-p", "no:cacheprovider", "-m", "not graph and not slow", "--timeout=300"$ignore]
pytest_add_cli_args_test_selection = ["test/"]
use_git_change_detection = false
also_copy = ["helpers", "conftest.py"]
timeout_constant = $timeout_constant

[tool.pytest.ini_options]
addopts = "--import-mode=importlib --strict-markers"
markers = [
    "graph: starts ROS nodes (in-process or as processes)",
    "slow: takes more than a few seconds",
    "reliability: bad input, crashes, restarts, isolation",
]
testpaths = ["test"]
pythonpath = ["helpers"]
filterwarnings = ["ignore:module 'sre_:DeprecationWarning"]
EOF
  amos_say "mutate: $pkg.$mod (scratch $work)"
  started=$SECONDS
  status=0
  (cd "$work" && nice -n 15 mutmut run --max-children "$jobs") > "$work/run.log" 2>&1 || status=$?
  if [ "$status" != 0 ]; then
    tail -n 30 "$work/run.log" >&2
    amos_say "mutate: mutmut failed on $pkg.$mod (exit $status); log: $work/run.log"
    printf '%s\t%s\n' "$pkg.$mod" "error" >> "$summary"
    continue
  fi
  (cd "$work" && python - "$pkg" "$mod" "$functions" "$((SECONDS - started))" >> "$summary") <<'EOF'
import json
import sys

from mutmut.stats import status_by_exit_code

pkg, mod, functions, seconds = sys.argv[1:]
meta = json.load(open(f"mutants/{pkg}/{mod}.py.meta", encoding="utf-8"))
keep = set(filter(None, functions.split(",")))
counts = {}
survivors = []
for key, code in sorted(meta["exit_code_by_key"].items()):
    # key: pkg.mod.x_function__mutmut_N or pkg.mod.xǁClassǁmethod__mutmut_N
    name = key.rsplit(".", 1)[1].split("__mutmut_")[0]
    owner = name[2:].split("ǁ")[0] if name.startswith("xǁ") else name[2:]
    if keep and owner not in keep:
        continue
    status = status_by_exit_code[code]
    counts[status] = counts.get(status, 0) + 1
    if status not in ("killed", "timeout"):
        survivors.append(f"{key}: {status}")
total = sum(counts.values())
killed = counts.get("killed", 0)
other = total - killed - counts.get("survived", 0) - counts.get("timeout", 0)
print(
    f"{pkg}.{mod}\t{total}\t{killed}\t{counts.get('survived', 0)}\t{counts.get('timeout', 0)}"
    f"\t{other}\t{100.0 * killed / total if total else 0:.1f}\t{seconds}\t{';'.join(survivors)}"
)
EOF
done

amos_leak_check

printf '\n%-34s %6s %7s %8s %7s %6s %7s %5s\n' module total killed survived timeout other killed% s
while IFS=$'\t' read -r name total killed survived timeout other pct seconds survivors; do
  if [ "$total" = error ]; then printf '%-34s  mutmut failed\n' "$name"; continue; fi
  printf '%-34s %6s %7s %8s %7s %6s %6s%% %5s\n' \
    "$name" "$total" "$killed" "$survived" "$timeout" "$other" "$pct" "$seconds"
done < "$summary"
while IFS=$'\t' read -r name total _ _ _ _ _ _ survivors; do
  [ "$total" != error ] && [ -n "$survivors" ] || continue
  printf '\nsurvivors of %s (see one: cd mutants/%s && mutmut show NAME):\n' "$name" "$name"
  tr ';' '\n' <<< "$survivors" | sed 's/^/  /'
done < "$summary"
