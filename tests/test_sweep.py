"""scripts/sweep.sh's engine on tiny grids: several runs at once, resume, a failing run, Dask."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from amos_studies.sweep import (
    Grid,
    Progress,
    main,
    make_row,
    read_csv,
    run_failure,
    run_sweep,
    spread,
    summarise,
)

pytestmark = [pytest.mark.graph, pytest.mark.slow]

#: The shortest real experiment: one attack from 0.6 m, 0.5 s after the start, no pause.
TINY = (
    ("sim_bridge_node", "scenario.first_attack_at_s", 0.5),
    ("sim_bridge_node", "scenario.start_distance_m", 0.6),
    ("sim_bridge_node", "scenario.retreat_distance_m", 0.7),
)


def tiny(**dimensions) -> Grid:
    return Grid(dimensions=dimensions, seeds=[7], attacks=1, fixed=TINY, timeout_s=300.0)


def quiet(_: str) -> None:
    pass


@pytest.fixture(scope="module")
def first_sweep(tmp_path_factory) -> tuple[Path, list[dict]]:
    out = tmp_path_factory.mktemp("sweep")
    return out, run_sweep(tiny(mu=[0.35, 1.0]), out, jobs=2, out=quiet)


def test_two_runs_at_once_each_in_its_own_domain_with_one_row_each(first_sweep) -> None:
    out, rows = first_sweep
    assert [row["status"] for row in rows] == ["ok", "ok"], [row["error"] for row in rows]
    # One paired attack: the US onset while the sound plays adds exactly mu (model.md §2).
    assert [row["rho1_final"] for row in rows] == pytest.approx([0.35, 1.0], abs=1e-5)
    assert rows[0]["domain"] != rows[1]["domain"]
    # Both were running at once: each started before the other finished. Wall-clock stamps, but
    # not a race with the machine's speed: two runs on two workers start together, and a slower
    # machine only lengthens the overlap; this fails only when one waits for the other.
    assert max(r["started_at"] for r in rows) < min(r["finished_at"] for r in rows)
    table = read_csv(out / "sweep.csv")
    assert [row["run_id"] for row in table] == [row["run_id"] for row in rows]
    assert [float(row["mu"]) for row in table] == [0.35, 1.0]
    summary = read_csv(out / "summary.csv")
    assert [int(row["runs_ok"]) for row in summary] == [1, 1]
    assert (out / "summary.png").stat().st_size > 1000
    for row in rows:
        run_dir = out / "runs" / row["run_id"]
        assert json.loads((run_dir / "metrics.json").read_text())["mu"] == float(row["mu"])
        assert not (run_dir / "bag").exists()  # the recording is not kept unless asked for


def test_a_resumed_sweep_repeats_no_run_that_is_done(first_sweep) -> None:
    out, rows = first_sweep
    before = {r["run_id"]: (out / "runs" / r["run_id"] / "result.json").read_text() for r in rows}
    said: list[str] = []
    grid = tiny(mu=[0.35, 1.0])
    grid.seeds = [7, 8]
    again = run_sweep(grid, out, jobs=2, out=said.append)
    assert "4 runs (2 already done" in said[0]
    assert len(again) == 4 and all(r["status"] == "ok" for r in again)
    for run_id, text in before.items():
        assert (out / "runs" / run_id / "result.json").read_text() == text
    assert len(read_csv(out / "sweep.csv")) == 4


def test_a_failing_run_is_reported_and_the_others_finish(tmp_path: Path, capsys) -> None:
    code = main(
        [
            "--out",
            str(tmp_path),
            "--approach-speed",
            "0.14,-1",
            "--seed-list",
            "7",
            "--attacks",
            "1",
            *[f"--set={exe}:{name}={value}" for exe, name, value in TINY],
        ]
    )
    assert code == 1
    rows = {float(row["approach_speed"]): row for row in read_csv(tmp_path / "sweep.csv")}
    assert rows[0.14]["status"] == "ok" and rows[0.14]["rho1_final"] == "0.35"
    assert rows[-1.0]["status"] == "failed"
    assert "approach_speed_m_s" in rows[-1.0]["error"]
    assert "failed" in capsys.readouterr().out
    summary = {float(row["approach_speed"]): row for row in read_csv(tmp_path / "summary.csv")}
    assert summary[-1.0]["runs_failed"] == "1" and summary[0.14]["runs_ok"] == "1"


def test_the_same_sweep_runs_on_a_local_dask_cluster(tmp_path: Path, first_sweep) -> None:
    from distributed import LocalCluster

    _, local = first_sweep
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0"
    ) as cluster:
        rows = run_sweep(
            tiny(mu=[0.35, 1.0]), tmp_path, scheduler=cluster.scheduler_address, out=quiet
        )
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["error"] for r in rows]
    # Lockstep and the same seeds: the cluster's runs give the local runs' results.
    for name in ("rho1_final", "us_onsets_total", "per_attack.min_distance_m"):
        assert [r[name] for r in rows] == [r[name] for r in local]
    assert (tmp_path / "sweep.csv").exists()


# --- the pure parts -----------------------------------------------------------------------


def test_a_grid_is_every_point_times_every_seed_with_stable_unique_ids() -> None:
    grid = Grid(dimensions={"mu": [0.2, 0.5], "protocol": ["delay", "trace"]}, seeds=[1, 2, 3])
    runs = grid.runs()
    assert len(runs) == 12 and len({r.run_id() for r in runs}) == 12
    assert [r.run_id() for r in runs] == [r.run_id() for r in grid.runs()]
    other = Grid(dimensions=grid.dimensions, seeds=grid.seeds, attacks=3)
    assert not {r.run_id() for r in runs} & {r.run_id() for r in other.runs()}
    config = runs[1].experiment_config()
    assert config.mu == 0.2 and config.seed == 2
    assert config.bridge_parameters["scenario.protocol"] == "delay"
    with pytest.raises(ValueError, match="unknown sweep dimension"):
        Grid(dimensions={"learning_rate": [1]}).runs()


def test_a_run_with_a_gap_in_its_recording_fails_and_is_repeated_on_resume() -> None:
    """A run whose metrics say ticks are missing is a failed row (so summaries leave it out
    and a resumed sweep runs it again: only ``ok`` rows are kept), as is a run that exited
    with an error or wrote no metrics; a whole recording is ok."""
    whole = {"ticks_missing": 0, "attacks": []}
    assert run_failure(0, whole, lambda: "") is None
    gap = run_failure(0, {**whole, "ticks_missing": 3}, lambda: "")
    assert gap == "recording incomplete: 3 ticks missing"
    assert run_failure(1, whole, lambda: "Traceback ...") == (
        "exit status 1: Traceback ... (see run.log)"
    )
    assert run_failure(0, None, lambda: "no metrics").startswith("exit status 0: no metrics")
    spec = Grid(dimensions={"mu": [0.35]}, seeds=[7]).runs()[0]
    row = make_row(spec, {**whole, "ticks_missing": 3}, gap, 1.0)
    assert row["status"] == "failed" and row["error"] == gap


def test_the_interval_holds_the_central_95_percent_of_seeds() -> None:
    # inverted_cdf percentiles of 20 values: 2.5 % -> the smallest, 97.5 % -> the largest,
    # the median the 10th smallest.
    values = [3.0] * 17 + [4.0, 4.0, 9.0]
    assert spread(values) == {"median": 3.0, "low": 3.0, "high": 9.0}
    rows = [{"status": "ok", "mu": 0.2, "attacks_to_learn": None, "rho1_final": 0.4}] * 3
    entry = summarise(rows, ["mu"])[0]
    assert entry["never_learned"] == 3 and entry["attacks_to_learn.median"] == float("inf")


def test_the_eta_follows_the_throughput_of_this_session() -> None:
    progress = Progress(total=10, resumed=2)
    assert "ETA --:--" in progress.line(now=progress.started + 5.0)
    progress.done = 4  # two runs finished here in 30 s: 6 more take 90 s
    assert progress.eta_s(now=progress.started + 30.0) == pytest.approx(90.0)
    assert "4/10 runs (2 resumed" in progress.line(now=progress.started + 30.0)
