"""The pure parts of the sweep (amos_studies.sweep), in the fast tier of their package so that
scripts/mutate.sh sweep reaches them (tests/test_sweep.py runs sweeps: graph and slow).
Expected values are worked by hand from the docstrings and the code's documented formats."""

from __future__ import annotations

import argparse
import io
import math
import re

import pytest
from amos_studies import sweep
from amos_studies.sweep import (
    ATTACK_METRICS,
    ROW_METRICS,
    Grid,
    Progress,
    RunSpec,
    build_parser,
    grid_from_options,
    make_row,
    number_or_inf,
    parse_fixed,
    spread,
    summarise,
)

SPEC = RunSpec(
    values=(("mu", 0.3), ("input_filter", "none")),
    seed=4,
    attacks=2,
    fixed=(("sim_bridge_node", "scenario.pause_s", 2), ("ico_node", "rho1_max", 3.0)),
    stop_when_learned=True,
    in_process=False,
    keep_recordings=True,
    timeout_s=60.0,
)


def test_a_run_spec_goes_through_its_dict_and_back_unchanged() -> None:
    assert RunSpec.from_dict(SPEC.as_dict()) == SPEC
    # From JSON the fields come as text, lists and ints: from_dict gives them their types.
    data = SPEC.as_dict() | {"seed": "4", "attacks": "2", "timeout_s": 60, "in_process": 0}
    assert RunSpec.from_dict(data) == SPEC


def test_the_run_id_names_the_point_and_the_seed_and_hashes_what_makes_the_run() -> None:
    run_id = SPEC.run_id()
    assert re.fullmatch(r"mu-0\.3_input_filter-none_seed-4_[0-9a-f]{8}", run_id)
    bare = RunSpec(values=(), seed=7, attacks=2)
    assert re.fullmatch(r"seed-7_[0-9a-f]{8}", bare.run_id())
    # keep_recordings only keeps files: the same run; anything else makes another run.
    same = RunSpec(**{**vars(SPEC), "keep_recordings": False})
    assert same.run_id() == run_id
    for change in ({"in_process": True}, {"stop_when_learned": False}, {"timeout_s": 61.0}):
        assert RunSpec(**{**vars(SPEC), **change}).run_id() != run_id


def test_the_run_id_is_the_one_earlier_sweeps_gave_the_same_run() -> None:
    # A regression pin, taken from this code at 631c62f: a sweep resumes by run id, so the
    # hash (of the spec's JSON with its keys sorted) must not change between versions.
    assert SPEC.run_id() == "mu-0.3_input_filter-none_seed-4_d4d8be2e"


def test_the_experiment_config_puts_each_value_where_its_dimension_says() -> None:
    config = SPEC.experiment_config()
    assert (config.seed, config.attacks, config.mu) == (4, 2, 0.3)
    assert config.bridge_parameters == {"scenario.pause_s": 2}
    assert config.ico_parameters == {"rho1_max": 3.0, "input_filter": "none"}
    assert config.stop_when_learned is True
    assert config.draw_figure is True  # a kept recording gets its figure
    assert config.timeout_s == 60.0
    other = RunSpec(values=(("approach_speed", 0.2),), seed=1, attacks=1).experiment_config()
    assert other.bridge_parameters == {"scenario.approach_speed_m_s": 0.2}
    assert other.draw_figure is False  # no recording kept, no figure drawn


def test_a_grid_runs_every_point_in_order_with_the_seeds_innermost() -> None:
    grid = Grid(
        dimensions={"mu": [0.1, 0.2], "protocol": ["delay", "trace"]},
        seeds=[5, 6],
        attacks=3,
        fixed=(("ico_node", "rho1_max", 2.0),),
        stop_when_learned=True,
        in_process=False,
        keep_recordings=True,
        timeout_s=9.0,
    )
    runs = grid.runs()
    assert [(dict(r.values)["mu"], dict(r.values)["protocol"], r.seed) for r in runs] == [
        (mu, protocol, seed)
        for mu in (0.1, 0.2)
        for protocol in ("delay", "trace")
        for seed in (5, 6)
    ]
    shared = {
        (r.attacks, r.fixed, r.stop_when_learned, r.in_process, r.keep_recordings, r.timeout_s)
        for r in runs
    }
    assert shared == {(3, (("ico_node", "rho1_max", 2.0),), True, False, True, 9.0)}


def test_an_unknown_dimension_is_refused_listing_the_known_ones() -> None:
    known = ", ".join(sweep.DIMENSIONS)
    with pytest.raises(ValueError, match=rf"^unknown sweep dimension 'speed'; known: {known}$"):
        Grid(dimensions={"speed": [1.0]}).runs()


def test_a_row_holds_the_spec_the_figures_and_the_error_on_one_line() -> None:
    metrics = {name: i for i, name in enumerate(ROW_METRICS)}
    metrics["attacks"] = [
        {"us_onsets": 1, "min_distance_m": None},
        {"us_onsets": 0, "min_distance_m": 0.25},
    ]
    row = make_row(SPEC, metrics, None, 12.345)
    assert row["run_id"] == SPEC.run_id() and row["status"] == "ok"
    assert (row["mu"], row["input_filter"], row["seed"], row["attacks"]) == (0.3, "none", 4, 2)
    assert [row[name] for name in ROW_METRICS] == list(range(len(ROW_METRICS)))
    assert row["per_attack.us_onsets"] == "1;0"
    assert row["per_attack.min_distance_m"] == ";0.25"  # None is an empty field
    assert row["per_attack.ended_by"] == ";"
    assert row["run_wall_s"] == 12.35 and row["error"] == ""
    failed = make_row(SPEC, None, "line one\nline two" + "x" * 600, 1.0)
    assert failed["status"] == "failed"
    assert all(failed[name] is None for name in ROW_METRICS)
    assert all(failed[f"per_attack.{name}"] == "" for name in ATTACK_METRICS)
    assert failed["error"].startswith("line one | line two") and len(failed["error"]) == 500


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (math.inf, "--:--"),
        (math.nan, "--:--"),
        (0.4, "0:00"),
        (59.4, "0:59"),
        (61.0, "1:01"),
        (3599.0, "59:59"),
        (3600.0, "1:00:00"),
        (3725.0, "1:02:05"),
        (7140.0, "1:59:00"),
        (36000.0, "10:00:00"),
    ],
)
def test_times_are_minutes_and_seconds_with_hours_when_there_are_any(seconds, text) -> None:
    assert sweep._format_time(seconds) == text


def test_the_progress_line_shows_the_bar_the_counts_and_the_times() -> None:
    progress = Progress(total=10, resumed=2, stream=io.StringIO(), width=10)
    progress.done, progress.failed, progress.running = 4, 1, 2
    line = progress.line(now=progress.started + 30.0)
    # 4 of 10 done: 4 of 10 bar cells; two finished here in 30 s, six more take 90 s.
    assert line == (
        "[####------] 4/10 runs (2 resumed, 1 failed), 2 running, elapsed 0:30, ETA 1:30"
    )
    empty = Progress(total=0, resumed=0, stream=io.StringIO(), width=4)
    assert empty.line(now=empty.started).startswith("[####] 0/0 runs")
    default = Progress(total=1, resumed=0, stream=io.StringIO())
    assert default.line(now=default.started).startswith("[" + "-" * 30 + "] 0/1 runs")


def test_there_is_no_eta_before_a_run_of_this_session_has_finished() -> None:
    progress = Progress(total=10, resumed=3, stream=io.StringIO())
    assert progress.eta_s(now=progress.started + 100.0) == math.inf  # only resumed ones
    progress.done = 5
    assert progress.eta_s(now=progress.started) == math.inf  # no time has passed
    assert progress.eta_s(now=progress.started + 10.0) == pytest.approx(25.0)  # 5 left at 5 s


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def monotonic(self) -> float:
        return self.now


def test_the_progress_is_printed_at_most_once_a_minute_to_a_file(monkeypatch) -> None:
    clock = _Clock()
    monkeypatch.setattr(sweep, "time", clock)
    stream = io.StringIO()
    progress = Progress(total=4, resumed=0, stream=stream, width=4)
    progress.show()  # the first time: printed
    clock.now += 59.0
    progress.show()  # within the minute: not
    clock.now += 1.0
    progress.show()  # a minute after the last: printed
    progress.show(force=True)  # forced: printed at once
    lines = stream.getvalue().split("\n")
    assert lines[-1] == "" and len(lines) == 4
    assert lines[0] == "[----] 0/4 runs (0 resumed, 0 failed), 0 running, elapsed 0:00, ETA --:--"
    assert lines[1].endswith("elapsed 1:00, ETA --:--")


@pytest.mark.parametrize(
    ("value", "number"), [(None, math.inf), ("", math.inf), ("3", 3.0), (0, 0.0)]
)
def test_a_missing_figure_counts_as_infinite(value, number) -> None:
    assert number_or_inf(value) == number


def test_the_spread_of_no_values_is_nan() -> None:
    assert all(math.isnan(v) for v in spread([]).values())
    assert set(spread([]).keys()) == {"median", "low", "high"}


def test_the_spread_is_taken_from_values_some_seed_gave() -> None:
    # inverted_cdf of 4 values: 2.5 % -> the 1st, 50 % -> the 2nd, 97.5 % -> the 4th.
    assert spread([4.0, 1.0, 3.0, 2.0]) == {"median": 2.0, "low": 1.0, "high": 4.0}


def test_the_summary_has_one_entry_per_point_with_the_failed_and_never_learned_counted() -> None:
    rows = [
        {"status": "ok", "mu": 0.2, "attacks_to_learn": "2", "rho1_final": 0.5},
        {"status": "ok", "mu": 0.2, "attacks_to_learn": "", "rho1_final": 0.4},
        {"status": "ok", "mu": 0.2, "attacks_to_learn": "3", "rho1_final": 0.45},
        {"status": "failed", "mu": 0.2, "attacks_to_learn": "1", "rho1_final": 9.0},
        {"status": "ok", "mu": 0.5, "attacks_to_learn": "1", "rho1_final": 0.9},
    ]
    first, second = summarise(rows, ["mu"])
    assert (first["mu"], first["runs_ok"], first["runs_failed"], first["never_learned"]) == (
        "0.2",
        3,
        1,
        1,
    )
    # The failed run's figures are left out; the run that never learned counts as infinite.
    assert (first["attacks_to_learn.low"], first["attacks_to_learn.high"]) == (2.0, math.inf)
    assert (first["rho1_final.low"], first["rho1_final.high"]) == (0.4, 0.5)
    assert (second["mu"], second["runs_ok"], second["rho1_final.median"]) == ("0.5", 1, 0.9)
    assert math.isinf(second["cs_escapes.median"])  # a figure the rows lack: missing


def test_values_are_split_at_commas_blanks_dropped_and_an_empty_list_refused() -> None:
    assert sweep._values(" 1, 2,,3 ", int) == [1, 2, 3]
    with pytest.raises(argparse.ArgumentTypeError, match=r"^no values in ' , '$"):
        sweep._values(" , ", float)


def test_fixed_settings_are_executable_name_value_triples() -> None:
    fixed = parse_fixed(["sim_bridge_node:scenario.pause_s=2", "ico_node:rho1_max=3.5"])
    assert fixed == (("sim_bridge_node", "scenario.pause_s", 2), ("ico_node", "rho1_max", 3.5))


def test_the_grid_of_a_command_line() -> None:
    options = build_parser().parse_args(
        [
            "--mu",
            "0.1,0.2",
            "--protocol",
            "trace",
            "--seeds",
            "3",
            "--seed-start",
            "7",
            "--attacks",
            "4",
            "--set",
            "ico_node:rho1_max=2",
            "--stop-when-learned",
            "--processes",
            "--keep-recordings",
            "--timeout",
            "99",
        ]
    )
    grid = grid_from_options(options)
    assert grid.dimensions == {"mu": [0.1, 0.2], "protocol": ["trace"]}
    assert grid.seeds == [7, 8, 9]
    assert (grid.attacks, grid.fixed) == (4, (("ico_node", "rho1_max", 2),))
    assert (grid.stop_when_learned, grid.in_process, grid.keep_recordings) == (True, False, True)
    assert grid.timeout_s == 99.0
    listed = grid_from_options(build_parser().parse_args(["--seed-list", "3,1"]))
    assert listed.seeds == [3, 1] and listed.dimensions == {}
    assert (listed.in_process, listed.stop_when_learned, listed.keep_recordings) == (
        True,
        False,
        False,
    )


def test_a_run_spec_run_in_process_goes_through_its_dict_too() -> None:
    spec = RunSpec(**{**vars(SPEC), "in_process": True})
    assert RunSpec.from_dict(spec.as_dict()).in_process is True


class _Terminal(io.StringIO):
    """A stream that says it is a terminal and counts its flushes."""

    flushes = 0

    def isatty(self) -> bool:
        return True

    def flush(self) -> None:
        self.flushes += 1
        super().flush()


def test_on_a_terminal_the_bar_is_redrawn_in_place_every_2_s_and_ends_its_line(
    monkeypatch,
) -> None:
    clock = _Clock()
    monkeypatch.setattr(sweep, "time", clock)
    stream = _Terminal()
    progress = Progress(total=2, resumed=0, stream=stream, width=2)
    progress.show()  # drawn, ending in a carriage return: the next one overwrites it
    clock.now += 1.9
    progress.show()  # within 2 s: not
    clock.now += 0.1
    progress.done = 2
    progress.show()  # 2 s after the last: drawn, and the sweep is done: a newline
    assert stream.getvalue() == (
        "[--] 0/2 runs (0 resumed, 0 failed), 0 running, elapsed 0:00, ETA --:--\r"
        "[##] 2/2 runs (0 resumed, 0 failed), 0 running, elapsed 0:02, ETA 0:00\n"
    )
    assert stream.flushes == 2  # each drawing is flushed at once


def test_the_eta_reads_the_clock_when_no_time_is_given_and_counts_any_elapsed_time(
    monkeypatch,
) -> None:
    clock = _Clock()
    monkeypatch.setattr(sweep, "time", clock)
    progress = Progress(total=4, resumed=0, stream=io.StringIO())
    progress.done = 1
    clock.now += 0.5  # one run in 0.5 s: three more take 1.5 s
    assert progress.eta_s() == pytest.approx(1.5)
