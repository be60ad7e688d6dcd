"""The learning experiment from the command line: run the graph through the predator scenario,
then write and print the report (the run itself: :mod:`amos_experiment.experiment`).

    python -m amos_experiment.run_experiment [--profile escape|paper] [--compare] [--attacks N]
        [--mu X] [--seed S] [--protocol P] [--input-filter F] [--param EXE:NAME=VALUE ...]
        [--realtime] [--out DIR] [--in-process] [--composed] [--video]
        [--world open|arena] [--reactive] [--pattern NAME]

By default the four nodes run as separate processes, started as ``ros2 run`` would start them
(the package prefix from the ament index, then lib/PKG/EXE), and this process records. With
``--composed`` the three controller nodes run in one process (amos_bringup's amos_controller)
beside the bridge's; with ``--in-process`` every node is spun in this one process instead.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from datetime import datetime
from pathlib import Path
from typing import Any

from amos_common.lifecycle import StopSignals
from amos_common.names import DEFAULT_NAMESPACE, SCENARIO_PROTOCOLS, NodeNames
from amos_cpg.cpg import DEFAULT_PROFILE, PROFILES
from amos_cpg.patterns import PATTERNS
from amos_learning.filters import INPUT_FILTERS
from amos_learning.ico_node import MU_MAX
from amos_sim_bridge.world import WORLDS

from amos_experiment import emulated, figure, metrics, video
from amos_experiment.experiment import ExperimentConfig, StopRequestedError, check_stop, run


def _print_summary(result: dict[str, Any], out_dir: Path) -> None:
    print(f"results in {out_dir}")
    for attack in result["attacks"]:
        print(
            f"  attack {attack['index']}: US onsets {attack['us_onsets']}, "
            f"rho1 after {attack['rho1_after']:.2f}, closest {attack['min_distance_m']} m, "
            f"CS escape {attack['cs_escape']}, lead {attack['escape_lead_s']} s"
        )
    for key in (
        "attacks_to_learn",
        "speed_normal_m_s",
        "speed_fast_m_s",
        "realtime_factor",
        "wall_time_s",
        "profile",
        "mu",
        "seed",
        "world",
        "pattern",
        "reactive",
        *(key for key in metrics.OBSTACLE_KEYS if key in result),
        "protocol",
        "input_filter",
        "attack_end",
    ):
        print(f"  {key}: {result.get(key)}")


def parse_parameters(items: list[str]) -> dict[str, dict[str, Any]]:
    """``EXE:NAME=VALUE`` items (VALUE read as YAML, as ROS reads ``-p``) by executable; only
    sim_bridge_node and ico_node take extra parameters here."""
    import yaml

    result: dict[str, dict[str, Any]] = {}
    for item in items:
        target, equals, value = item.partition("=")
        executable, colon, name = target.partition(":")
        if not equals or not colon or not name:
            raise ValueError(f"--param wants EXE:NAME=VALUE, got {item!r}")
        if executable not in (NodeNames.SIM_BRIDGE, NodeNames.ICO):
            raise ValueError(f"--param: only sim_bridge_node and ico_node, got {executable!r}")
        result.setdefault(executable, {})[name] = yaml.safe_load(value)
    return result


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    _add_what_runs(parser)
    _add_how_it_runs(parser)
    return parser


def _add_what_runs(parser: argparse.ArgumentParser) -> None:
    """The options of the experiment itself: the controller, the scenario, the world."""
    defaults = ExperimentConfig()
    parser.add_argument("--profile", choices=PROFILES, default=DEFAULT_PROFILE)
    parser.add_argument("--compare", action="store_true", help="run both profiles side by side")
    parser.add_argument("--attacks", type=int, default=defaults.attacks)
    parser.add_argument("--mu", type=float, default=defaults.mu)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument(
        "--protocol",
        choices=SCENARIO_PROTOCOLS,
        default=None,
        help="conditioning protocol of the scenario (default delay; docs/science.md)",
    )
    parser.add_argument(
        "--input-filter",
        choices=INPUT_FILTERS,
        default=None,
        help="ico_node's input filter (default none)",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="EXE:NAME=VALUE",
        help="a node parameter, e.g. sim_bridge_node:scenario.sound_lead_s=2 (repeatable)",
    )
    parser.add_argument("--realtime", action="store_true", help="14 Hz wall clock, not lockstep")
    parser.add_argument("--world", choices=WORLDS, default=defaults.world)
    parser.add_argument("--pattern", choices=PATTERNS, default=defaults.pattern)
    parser.add_argument(
        "--reactive", action="store_true", help="obstacle avoidance on (cpg_node reactive)"
    )


def _add_how_it_runs(parser: argparse.ArgumentParser) -> None:
    """The options of where the nodes run and where the results go."""
    parser.add_argument("--namespace", default=DEFAULT_NAMESPACE, help="namespace of the graph")
    parser.add_argument("--out", type=Path, default=None, help="default results/<timestamp>/")
    parser.add_argument("--in-process", action="store_true", help="spin all nodes in one process")
    parser.add_argument(
        "--composed",
        action="store_true",
        help="the three controller nodes in one process (ros2 run amos_bringup amos_controller)",
    )
    parser.add_argument(
        "--video", action="store_true", help="also render video.mp4 of the run (CPU renderer)"
    )
    parser.add_argument(
        "--launcher",
        default="",
        help="command that starts a node as LAUNCHER PKG EXE ARGS (default: as ros2 run does)",
    )
    parser.add_argument(
        "--launcher-for",
        action="append",
        default=[],
        metavar="EXE=COMMAND",
        help="launcher of one executable, e.g. sim_bridge_node='ip netns exec robot ...'",
    )
    parser.add_argument(
        "--results-root", type=Path, default=Path("results"), help=argparse.SUPPRESS
    )
    parser.add_argument(
        "--robot",
        choices=("sim", "emulated"),
        default="sim",
        help="emulated: through hardware_bridge_node and bus_emulator --physics sim (realtime)",
    )


def _out_dir(options: argparse.Namespace) -> Path:
    """--out, or a new results/<timestamp>/ that results/latest then links to."""
    if options.out is not None:
        return options.out
    out_dir = options.results_root / datetime.now().strftime("%Y%m%d-%H%M%S")
    latest = options.results_root / "latest"
    out_dir.mkdir(parents=True, exist_ok=True)
    if latest.is_symlink() or latest.exists():
        latest.unlink()
    latest.symlink_to(out_dir.name)
    return out_dir


def _run_emulated(options: argparse.Namespace, out_dir: Path) -> int:
    with StopSignals() as stop:
        result = emulated.run_emulated(
            out_dir,
            seed=options.seed,
            mu=options.mu,
            attacks=options.attacks,
            profile=options.profile,
            namespace=options.namespace,
            launcher=tuple(options.launcher.split()),
            stop_signal=lambda: stop.received,
        )
    emulated.print_summary(result, out_dir)
    return 130 if result["stopped"] else 0


def _config(options: argparse.Namespace, extra: dict[str, dict[str, Any]]) -> ExperimentConfig:
    """The run the options ask for (``extra``: the --param values, by executable)."""
    if options.protocol is not None:
        extra.setdefault(NodeNames.SIM_BRIDGE, {})["scenario.protocol"] = options.protocol
    if options.input_filter is not None:
        extra.setdefault(NodeNames.ICO, {})["input_filter"] = options.input_filter
    return ExperimentConfig(
        profile=options.profile,
        bridge_parameters=extra.get(NodeNames.SIM_BRIDGE, {}),
        ico_parameters=extra.get(NodeNames.ICO, {}),
        attacks=options.attacks,
        mu=options.mu,
        seed=options.seed,
        realtime=options.realtime,
        namespace=options.namespace,
        world=options.world,
        pattern=options.pattern,
        reactive=options.reactive,
        composed=options.composed,
        launcher=tuple(options.launcher.split()),
        launchers={
            exe: tuple(command.split())
            for exe, _, command in (item.partition("=") for item in options.launcher_for)
        },
    )


def _run_profiles(options: argparse.Namespace, base: ExperimentConfig, out_dir: Path) -> int:
    """One run, or with --compare one per profile and the figure of both."""
    profiles = PROFILES if options.compare else (options.profile,)
    runs = []
    # Ctrl-C and SIGTERM (e.g. from a script or a service manager) stop the run the same way:
    # every node process is stopped and the recording closed before this process exits. The
    # handlers only record the signal; the run acts on it between two spins. A handler that
    # raised could fire inside rclpy's C++ (a message being deserialized), which turns the
    # exception into a TypeError and the stop into a crash.
    with StopSignals() as stop:
        for profile in profiles:
            run_dir = out_dir / profile if options.compare else out_dir
            try:
                check_stop(lambda: stop.received)
                result = run(
                    replace(base, profile=profile),
                    run_dir,
                    in_process=options.in_process,
                    stop_signal=lambda: stop.received,
                )
            except StopRequestedError as stopped:
                print(f"{stopped}: stopped; every node stopped, partial results in {run_dir}")
                return 130
            _print_summary(result.metrics, run_dir)
            runs.append((result.columns, result.metrics))
            if options.video:
                started = time.monotonic()
                path = video.render(run_dir)
                print(f"video: {path} (rendered in {time.monotonic() - started:.1f} s)")
        if options.compare:
            figure.draw(runs, out_dir / "figure.png")
            print(f"comparison figure: {out_dir / 'figure.png'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    options = parser.parse_args(argv)
    if options.attacks < 1:
        parser.error("--attacks must be at least 1")
    if not math.isfinite(options.mu) or not 0 <= options.mu <= MU_MAX:
        parser.error(f"--mu must be a number in [0, {MU_MAX:g}] (ico_node's range)")
    out_dir = _out_dir(options)
    if options.robot == "emulated":
        return _run_emulated(options, out_dir)
    try:
        extra = parse_parameters(options.param)
    except ValueError as error:
        parser.error(str(error))
    return _run_profiles(options, _config(options, extra), out_dir)


if __name__ == "__main__":
    sys.exit(main())
