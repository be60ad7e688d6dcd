"""Sweeps: a grid of learning experiments x seeds, several at once, resumable.

    python -m amos_studies.sweep --out DIR [--mu 0.2,0.35 --protocol delay,trace ...]
        [--seeds 20 --seed-start 100] [--attacks N] [--stop-when-learned]
        [--set EXE:NAME=VALUE ...] [--jobs 2 | --scheduler ADDRESS] [--processes]

(``scripts/sweep.sh`` runs it in the project's environment.) Every grid point is run once per
seed, each run in a process of its own with a ROS domain of its own (claimed as
``amos_experiment.domains`` says, as scripts/lib/common.sh claims them, so sweeps, experiments
and test runs on one machine never share one), and written to ``DIR/runs/<run id>/``:
spec.json, run.log, metrics.json, timeseries.csv (and, with ``--keep-recordings``, the
recording bag/ and figure.png), result.json.

- Several at once: ``--jobs N`` runs (default 2) on this machine, or, with ``--scheduler
  ADDRESS``, as tasks of an existing Dask cluster (Dask's distributed scheduler; each worker
  host claims its own domains, and discovery stays on each host).
- Progress: a bar with runs done, failed and running, the elapsed time and an ETA from the
  throughput so far.
- Resumable: a run whose result.json says ``ok`` is not repeated; failed runs are.
- A run that fails (the experiment raises, a node dies, the run times out, or its recording
  lost ticks) is reported in its row and in the summary; the others go on. A run whose
  recording lost ticks (a stalled machine) is repeated once before it counts as failed.
- The results: ``sweep.csv`` (one row per run), ``summary.csv`` (per grid point over the
  seeds: median and the central 95 % interval) and ``summary.png``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

from amos_experiment.domains import DomainClaim
from amos_experiment.node_launch import kill_group, start_node

#: Grid dimensions: name -> (where the value goes, parameter name, type). "config" is a field
#: of ExperimentConfig; "bridge" and "ico" are node parameters.
DIMENSIONS: dict[str, tuple[str, str, type]] = {
    "mu": ("config", "mu", float),
    "profile": ("config", "profile", str),
    "approach_speed": ("bridge", "scenario.approach_speed_m_s", float),
    "sound_lead": ("bridge", "scenario.sound_lead_s", float),
    "sound_duration": ("bridge", "scenario.sound_duration_s", float),
    "trace_gap": ("bridge", "scenario.trace_gap_s", float),
    "protocol": ("bridge", "scenario.protocol", str),
    "attack_end": ("bridge", "scenario.attack_end", str),
    "input_filter": ("ico", "input_filter", str),
    "rho1_initial": ("ico", "rho1_initial", float),
}
#: Wall-clock limit of one run (s) unless --timeout says otherwise.
DEFAULT_RUN_TIMEOUT_S = 1800.0
#: Child processes of the runs under way in this process (stopped if the sweep is interrupted).
_RUNNING: set[subprocess.Popen] = set()
#: Figures of metrics.json copied into each row of sweep.csv.
ROW_METRICS = (
    "attacks_to_learn",
    "rho1_final",
    "us_onsets_total",
    "paired_us_onsets_total",
    "cs_escapes",
    "timeouts",
    "speed_normal_m_s",
    "speed_fast_m_s",
    "sim_time_s",
    "ticks_missing",
)
#: Per-attack figures of metrics.json, written as one ';'-separated column each.
ATTACK_METRICS = (
    "us_onsets",
    "rho1_after",
    "delta_rho1",
    "cs_escape",
    "cs_onset_to_us_s",
    "cs_offset_to_us_s",
    "sound_onset_to_us_s",
    "sound_offset_to_us_s",
    "escape_lead_s",
    "min_distance_m",
    "ended_by",
    "approach_speed_m_s",
)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a grid point, a seed and the settings every run of the sweep shares."""

    values: tuple[tuple[str, Any], ...]
    seed: int
    attacks: int
    #: (executable, parameter, value) given to every run.
    fixed: tuple[tuple[str, str, Any], ...] = ()
    stop_when_learned: bool = False
    in_process: bool = True
    keep_recordings: bool = False
    timeout_s: float = DEFAULT_RUN_TIMEOUT_S

    def as_dict(self) -> dict[str, Any]:
        return {
            "values": [list(item) for item in self.values],
            "seed": self.seed,
            "attacks": self.attacks,
            "fixed": [list(item) for item in self.fixed],
            "stop_when_learned": self.stop_when_learned,
            "in_process": self.in_process,
            "keep_recordings": self.keep_recordings,
            "timeout_s": self.timeout_s,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        return cls(
            values=tuple((str(k), v) for k, v in data["values"]),
            seed=int(data["seed"]),
            attacks=int(data["attacks"]),
            fixed=tuple((str(e), str(n), v) for e, n, v in data["fixed"]),
            stop_when_learned=bool(data["stop_when_learned"]),
            in_process=bool(data["in_process"]),
            keep_recordings=bool(data["keep_recordings"]),
            timeout_s=float(data["timeout_s"]),
        )

    def run_id(self) -> str:
        """Readable and unique: the grid point, the seed, and a hash of everything that makes
        the run (so a run of another sweep with other fixed settings never counts as done)."""
        what = {k: v for k, v in self.as_dict().items() if k not in ("keep_recordings",)}
        digest = hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()[:8]
        point = "_".join(f"{name}-{value}" for name, value in self.values)
        return f"{point + '_' if point else ''}seed-{self.seed}_{digest}"

    def experiment_config(self) -> Any:
        """The ExperimentConfig of this run."""
        from amos_experiment.experiment import ExperimentConfig

        config: dict[str, Any] = {"seed": self.seed, "attacks": self.attacks}
        bridge: dict[str, Any] = {}
        ico: dict[str, Any] = {}
        for executable, name, value in self.fixed:
            (bridge if executable == "sim_bridge_node" else ico)[name] = value
        for name, value in self.values:
            where, key, _ = DIMENSIONS[name]
            {"config": config, "bridge": bridge, "ico": ico}[where][key] = value
        return ExperimentConfig(
            **config,
            bridge_parameters=bridge,
            ico_parameters=ico,
            stop_when_learned=self.stop_when_learned,
            draw_figure=self.keep_recordings,
            timeout_s=self.timeout_s,
        )


@dataclass
class Grid:
    """Values of each swept dimension (a dimension not named keeps its default), the seeds,
    and what every run shares."""

    dimensions: dict[str, list[Any]] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=lambda: [0])
    attacks: int = 6
    fixed: tuple[tuple[str, str, Any], ...] = ()
    stop_when_learned: bool = False
    in_process: bool = True
    keep_recordings: bool = False
    timeout_s: float = DEFAULT_RUN_TIMEOUT_S

    def runs(self) -> list[RunSpec]:
        for name in self.dimensions:
            if name not in DIMENSIONS:
                raise ValueError(
                    f"unknown sweep dimension {name!r}; known: {', '.join(DIMENSIONS)}"
                )
        names = list(self.dimensions)
        specs = []
        for point in product(*(self.dimensions[n] for n in names)):
            for seed in self.seeds:
                specs.append(
                    RunSpec(
                        values=tuple(zip(names, point)),
                        seed=seed,
                        attacks=self.attacks,
                        fixed=self.fixed,
                        stop_when_learned=self.stop_when_learned,
                        in_process=self.in_process,
                        keep_recordings=self.keep_recordings,
                        timeout_s=self.timeout_s,
                    )
                )
        return specs


# --- one run ------------------------------------------------------------------------------


def _last_lines(path: Path, lines: int = 3) -> str:
    """The last non-empty lines of a log, the last first (where a traceback says what failed)."""
    try:
        text = [line for line in path.read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    return " <- ".join(line.strip() for line in reversed(text[-lines:]))


def run_one(spec_data: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """Run one experiment in a child process with a domain of its own; return its row.

    Never raises for a failing experiment: the row says ``failed`` and why. This is the task a
    Dask worker runs (``run_dir`` must be a path the worker can write).
    """
    spec = RunSpec.from_dict(spec_data)
    folder = Path(run_dir)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(json.dumps(spec.as_dict(), indent=2) + "\n")
    for stale in ("metrics.json", "result.json"):
        (folder / stale).unlink(missing_ok=True)
    started = time.monotonic()
    started_at = time.time()
    error = None
    with DomainClaim() as domain:
        environment = dict(os.environ)
        environment.update(
            ROS_DOMAIN_ID=str(domain),
            ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
            or "LOCALHOST",
            ROS_LOG_DIR=str(folder / "ros_log"),
            PYTHONUNBUFFERED="1",
            MPLBACKEND="Agg",
        )
        environment.pop("ROS_STATIC_PEERS", None)
        command = [sys.executable, "-m", "amos_studies.sweep", "--run-one", str(folder)]
        process = start_node(command, folder / "run.log", env=environment)
        _RUNNING.add(process)
        try:
            code = process.wait(timeout=spec.timeout_s + 120.0)
        except subprocess.TimeoutExpired:
            kill_group(process)
            process.wait()
            code = None
            error = f"timed out after {spec.timeout_s + 120.0:.0f} s"
        finally:
            _RUNNING.discard(process)
    metrics_path = folder / "metrics.json"
    metrics = json.loads(metrics_path.read_text()) if metrics_path.exists() else None
    if error is None:
        error = run_failure(code, metrics, lambda: _last_lines(folder / "run.log"))
    row = make_row(spec, metrics, error, time.monotonic() - started)
    row.update(domain=domain, started_at=round(started_at, 3), finished_at=round(time.time(), 3))
    (folder / "result.json").write_text(json.dumps(row, indent=2) + "\n")
    return row


def run_failure(
    code: int | None, metrics: dict[str, Any] | None, log_tail: Callable[[], str]
) -> str | None:
    """Why a finished run does not count (None: it does): it failed (exit status, no
    metrics), or its recording has a gap, whose ticks would be missing from every figure."""
    if code != 0 or metrics is None:
        return f"exit status {code}: {log_tail()} (see run.log)"
    if metrics.get("ticks_missing", 0) > 0:
        return f"recording incomplete: {metrics['ticks_missing']} ticks missing"
    return None


def make_row(
    spec: RunSpec, metrics: dict[str, Any] | None, error: str | None, wall_s: float
) -> dict[str, Any]:
    """One row of sweep.csv."""
    row: dict[str, Any] = {"run_id": spec.run_id(), "status": "failed" if error else "ok"}
    row.update(dict(spec.values))
    row["seed"] = spec.seed
    row["attacks"] = spec.attacks
    for name in ROW_METRICS:
        row[name] = metrics.get(name) if metrics else None
    for name in ATTACK_METRICS:
        per_attack = [a.get(name) for a in metrics["attacks"]] if metrics else []
        row[f"per_attack.{name}"] = ";".join("" if v is None else str(v) for v in per_attack)
    row["run_wall_s"] = round(wall_s, 2)
    row["error"] = (error or "").replace("\n", " | ")[:500]
    return row


def _run_in_this_process(folder: Path) -> int:
    """The child of :func:`run_one`: the experiment of folder/spec.json, written to folder."""
    from amos_experiment.experiment import run
    from amos_recorder.bag import BAG_FOLDER

    spec = RunSpec.from_dict(json.loads((folder / "spec.json").read_text()))
    config = spec.experiment_config()
    print(f"run {spec.run_id()} in ROS domain {os.environ.get('ROS_DOMAIN_ID')}", flush=True)
    run(config, folder, in_process=spec.in_process)
    if not spec.keep_recordings:
        shutil.rmtree(folder / BAG_FOLDER, ignore_errors=True)
    return 0


# --- the sweep ----------------------------------------------------------------------------


def _format_time(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"


class Progress:
    """The progress bar: done (resumed, failed), running, elapsed and an ETA."""

    def __init__(self, total: int, resumed: int, stream: Any = sys.stderr, width: int = 30):
        self.total = total
        self.resumed = resumed
        self.done = resumed
        self.failed = 0
        self.running = 0
        self.started = time.monotonic()
        self._stream = stream
        self._width = width
        self._tty = hasattr(stream, "isatty") and stream.isatty()
        self._last_print = -math.inf
        self.running_label = "running"

    def eta_s(self, now: float | None = None) -> float:
        """Seconds left at the throughput of this session so far (runs resumed from an
        earlier session do not count); inf before the first run has finished."""
        finished_here = self.done - self.resumed
        elapsed = (time.monotonic() if now is None else now) - self.started
        if finished_here == 0 or elapsed <= 0:
            return math.inf
        return (self.total - self.done) * elapsed / finished_here

    def line(self, now: float | None = None) -> str:
        filled = round(self._width * self.done / self.total) if self.total else self._width
        bar = "#" * filled + "-" * (self._width - filled)
        now = time.monotonic() if now is None else now
        return (
            f"[{bar}] {self.done}/{self.total} runs ({self.resumed} resumed, {self.failed} "
            f"failed), {self.running} {self.running_label}, "
            f"elapsed {_format_time(now - self.started)}, ETA {_format_time(self.eta_s(now))}"
        )

    def show(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_print < (2.0 if self._tty else 60.0):
            return
        self._last_print = now
        end = "\r" if self._tty and self.done < self.total else "\n"
        print(self.line(), end=end, file=self._stream, flush=True)


def _load_result(folder: Path) -> dict[str, Any] | None:
    try:
        row = json.loads((folder / "result.json").read_text())
    except (OSError, ValueError):
        return None
    return row if row.get("status") == "ok" else None


def run_sweep(
    grid: Grid,
    out_dir: Path,
    *,
    jobs: int = 2,
    scheduler: str | None = None,
    out: Callable[[str], None] = print,
    progress_stream: Any = sys.stderr,
) -> list[dict[str, Any]]:
    """Run every run of ``grid`` not done yet in ``out_dir``; write sweep.csv, summary.csv and
    summary.png; return the rows (one per run, in grid order)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = grid.runs()
    ids = [spec.run_id() for spec in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("the grid names some runs twice (repeated values or seeds)")
    rows: dict[str, dict[str, Any]] = {}
    for run_id in ids:
        done = _load_result(out_dir / "runs" / run_id)
        if done is not None:
            rows[run_id] = done
    todo = [(spec, run_id) for spec, run_id in zip(specs, ids) if run_id not in rows]
    commit = source_commit()
    (out_dir / "grid.json").write_text(
        json.dumps({**_grid_record(grid), "commit": commit}, indent=2) + "\n"
    )
    progress = Progress(len(specs), len(rows), progress_stream)
    if scheduler:
        progress.running_label = "submitted"
    out(
        f"sweep: {len(specs)} runs ({len(rows)} already done in {out_dir}), "
        + (f"on the Dask cluster at {scheduler}" if scheduler else f"{jobs} at once here")
    )
    started = time.monotonic()
    submit, shutdown = _executor(jobs, scheduler)
    try:
        at_once = jobs if scheduler is None else None
        _run_all(todo, out_dir, ids, rows, commit, submit, progress, at_once, out)
    except BaseException:
        for process in list(_RUNNING):
            kill_group(process)
        raise
    finally:
        shutdown()
    ran_here = {run_id for _, run_id in todo}
    return _finish(grid, out_dir, [rows[i] for i in ids if i in rows], ran_here, started, out)


def _run_all(
    todo: list[tuple[RunSpec, str]],
    out_dir: Path,
    ids: list[str],
    rows: dict[str, dict[str, Any]],
    commit: str | None,
    submit: Callable[..., Any],
    progress: Progress,
    at_once: int | None,
    out: Callable[[str], None],
) -> None:
    """Submit every run of ``todo``, then take each as it finishes into ``rows`` and sweep.csv;
    a run whose recording came out incomplete runs once more. ``at_once``: how many run at a
    time (None: as many as were submitted, on Dask)."""

    def running() -> int:
        return len(pending) if at_once is None else min(len(pending), at_once)

    retried: set[str] = set()
    pending = {
        submit(spec.as_dict(), str(out_dir / "runs" / run_id)): (spec, run_id)
        for spec, run_id in todo
    }
    progress.running = running()
    progress.show(force=True)
    while pending:
        finished = [future for future in pending if future.done()]
        if not finished:
            time.sleep(0.5)
            progress.show()
            continue
        for future in finished:
            spec, run_id = pending.pop(future)
            row = _row_of(future, spec)
            if row["error"].startswith("recording incomplete") and run_id not in retried:
                retried.add(run_id)
                out(f"\nsweep: {run_id}: {row['error']}; running it again")
                pending[submit(spec.as_dict(), str(out_dir / "runs" / run_id))] = (spec, run_id)
                continue
            row["commit"] = commit
            _save_row(out_dir / "runs" / run_id, row)
            rows[run_id] = row
            progress.done += 1
            if row["status"] != "ok":
                progress.failed += 1
                out(f"\nsweep: run {run_id} failed: {row['error'][:300]}")
            progress.running = running()
            _write_csv(out_dir / "sweep.csv", [rows[i] for i in ids if i in rows])
        progress.show(force=True)


def _finish(
    grid: Grid,
    out_dir: Path,
    ordered: list[dict[str, Any]],
    ran_here_ids: set[str],
    started: float,
    out: Callable[[str], None],
) -> list[dict[str, Any]]:
    """sweep.csv, summary.csv, summary.png and timing.json of the rows; ``ordered`` back."""
    elapsed = time.monotonic() - started
    _write_csv(out_dir / "sweep.csv", ordered)
    summary = summarise(ordered, list(grid.dimensions))
    _write_csv(out_dir / "summary.csv", summary)
    from amos_studies import sweep_plots

    sweep_plots.summary_plot(summary, list(grid.dimensions), out_dir / "summary.png")
    ran_here = [r for r in ordered if r["run_id"] in ran_here_ids]
    busy = sum(float(r["run_wall_s"]) for r in ran_here)
    failed = [r for r in ordered if r["status"] != "ok"]
    out(
        f"sweep: {len(ran_here)} runs in {_format_time(elapsed)} "
        f"(the runs' own times add up to {_format_time(busy)}: "
        f"{busy / elapsed if elapsed > 0 else 0:.2f} runs at once on average); "
        f"{len(failed)} failed; results in {out_dir / 'sweep.csv'}"
    )
    record = {
        "elapsed_s": round(elapsed, 1),
        "runs": len(ran_here),
        "run_time_sum_s": round(busy, 1),
    }
    (out_dir / "timing.json").write_text(json.dumps(record, indent=2) + "\n")
    return ordered


def _grid_record(grid: Grid) -> dict[str, Any]:
    return {
        "dimensions": grid.dimensions,
        "seeds": grid.seeds,
        "attacks": grid.attacks,
        "fixed": [list(item) for item in grid.fixed],
        "stop_when_learned": grid.stop_when_learned,
        "in_process": grid.in_process,
    }


def source_commit() -> str:
    """The git commit of the working tree this process runs in, with ``+dirty`` when tracked
    files differ from it ("unknown" outside a git tree)."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def _row_of(future: Any, spec: RunSpec) -> dict[str, Any]:
    try:
        return future.result()
    except Exception as error:  # the worker itself failed (a Dask worker that died, ...)
        return make_row(spec, None, f"{type(error).__name__}: {error}", 0.0)


def _save_row(folder: Path, row: dict[str, Any]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "result.json").write_text(json.dumps(row, indent=2) + "\n")


def _executor(jobs: int, scheduler: str | None) -> tuple[Callable[..., Any], Callable[[], None]]:
    """``submit(spec_data, run_dir) -> future`` and ``shutdown()``, here or on Dask."""
    if scheduler:
        from distributed import Client

        client = Client(scheduler, timeout="30s")

        def submit_dask(spec_data: dict[str, Any], run_dir: str) -> Any:
            # pure=False: a resubmitted run is a new task, not the cached old one.
            return client.submit(run_one, spec_data, run_dir, pure=False, retries=0)

        def close_dask() -> None:
            client.close()

        return submit_dask, close_dask
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    pool = ThreadPoolExecutor(max_workers=jobs)

    def submit_here(spec_data: dict[str, Any], run_dir: str) -> Any:
        return pool.submit(run_one, spec_data, run_dir)

    def close_here() -> None:
        pool.shutdown(wait=True, cancel_futures=True)

    return submit_here, close_here


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    if not rows:
        return
    names: list[str] = []
    for row in rows:
        names += [name for name in row if name not in names]
    with open(path.with_suffix(".tmp"), "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    path.with_suffix(".tmp").replace(path)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


# --- statistics over seeds ----------------------------------------------------------------

#: The central 95 % of the seeds' values: percentiles 2.5 and 97.5 of the observed values
#: (method inverted_cdf, so the bounds are values some seed gave; with 20 seeds they are the
#: smallest and the largest).
INTERVAL = (2.5, 97.5)
#: Figures summarised per grid point; attacks_to_learn of a run that never learned counts as
#: infinite (more than the attacks it had).
SUMMARISED = ("attacks_to_learn", "rho1_final", "paired_us_onsets_total", "cs_escapes")


def number_or_inf(value: Any) -> float:
    """A figure of a result row as a number; missing (None or "") counts as infinite."""
    if value is None or value == "":
        return math.inf
    return float(value)


def spread(values: Iterable[float]) -> dict[str, float]:
    """Median and the central 95 % interval (see INTERVAL) of ``values``."""
    import numpy as np

    data = np.asarray(list(values), dtype=float)
    if data.size == 0:
        return {"median": math.nan, "low": math.nan, "high": math.nan}
    low, median, high = np.percentile(data, [INTERVAL[0], 50.0, INTERVAL[1]], method="inverted_cdf")
    return {"median": float(median), "low": float(low), "high": float(high)}


def summarise(rows: Sequence[dict[str, Any]], dimensions: Sequence[str]) -> list[dict[str, Any]]:
    """One row per grid point: n runs ok and failed, and per figure its median and interval."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(str(row.get(d)) for d in dimensions), []).append(row)
    summary = []
    for key, members in groups.items():
        ok = [r for r in members if r["status"] == "ok"]
        entry: dict[str, Any] = dict(zip(dimensions, key))
        entry["runs_ok"] = len(ok)
        entry["runs_failed"] = len(members) - len(ok)
        entry["never_learned"] = sum(1 for r in ok if r.get("attacks_to_learn") in (None, ""))
        for name in SUMMARISED:
            values = [number_or_inf(r.get(name)) for r in ok]
            for stat, value in spread(values).items():
                entry[f"{name}.{stat}"] = value
        summary.append(entry)
    return summary


# --- command line -------------------------------------------------------------------------


def _values(text: str, kind: type) -> list[Any]:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"no values in {text!r}")
    return [kind(item) for item in items]


def parse_fixed(items: Sequence[str]) -> tuple[tuple[str, str, Any], ...]:
    from amos_experiment.run_experiment import parse_parameters

    parsed = parse_parameters(list(items))
    return tuple(
        (exe, name, value) for exe, values in parsed.items() for name, value in values.items()
    )


def grid_from_options(options: argparse.Namespace) -> Grid:
    dimensions = {}
    for name, (_, _, kind) in DIMENSIONS.items():
        text = getattr(options, name)
        if text is not None:
            dimensions[name] = _values(text, kind)
    seeds = (
        _values(options.seed_list, int)
        if options.seed_list
        else list(range(options.seed_start, options.seed_start + options.seeds))
    )
    return Grid(
        dimensions=dimensions,
        seeds=seeds,
        attacks=options.attacks,
        fixed=parse_fixed(options.set),
        stop_when_learned=options.stop_when_learned,
        in_process=not options.processes,
        keep_recordings=options.keep_recordings,
        timeout_s=options.timeout,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sweep.sh",
        description="Run a grid of learning experiments over seeds.",
        epilog="sweep.sh --science --out DIR [--docs docs] runs the studies of docs/science.md "
        "and draws their figures and tables (python -m amos_studies.science --help).",
    )
    parser.add_argument("--out", type=Path, required=False, help="output folder (resumable)")
    for name, (_, key, kind) in DIMENSIONS.items():
        parser.add_argument(
            f"--{name.replace('_', '-')}",
            dest=name,
            metavar="V1,V2,...",
            help=f"values of {key} ({kind.__name__})",
        )
    parser.add_argument("--seeds", type=int, default=20, help="seeds per grid point (20)")
    parser.add_argument("--seed-start", type=int, default=100, help="first seed (100)")
    parser.add_argument("--seed-list", help="explicit seeds, comma-separated")
    parser.add_argument("--attacks", type=int, default=6, help="attacks per run (at most)")
    parser.add_argument(
        "--stop-when-learned",
        action="store_true",
        help="end each run at its first escape on the sound alone",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="EXE:NAME=VALUE",
        help="a parameter of every run, e.g. sim_bridge_node:scenario.pause_s=2 (repeatable)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="runs at once on this machine (2)")
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://...)")
    parser.add_argument(
        "--processes",
        action="store_true",
        help="start the nodes of each run as processes (default: all in the run's process)",
    )
    parser.add_argument(
        "--keep-recordings", action="store_true", help="keep the bag/ recording and figure.png"
    )
    parser.add_argument(
        "--timeout", type=float, default=DEFAULT_RUN_TIMEOUT_S, help="wall-clock limit of a run (s)"
    )
    parser.add_argument("--run-one", type=Path, help=argparse.SUPPRESS)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    options = parser.parse_args(argv)
    if options.run_one is not None:
        return _run_in_this_process(options.run_one)
    if options.out is None:
        parser.error("--out DIR is required")
    if options.attacks < 1:
        parser.error("--attacks must be at least 1")
    try:
        grid = grid_from_options(options)
        rows = run_sweep(grid, options.out, jobs=options.jobs, scheduler=options.scheduler)
    except (ValueError, argparse.ArgumentTypeError) as error:
        parser.error(str(error))
    except KeyboardInterrupt:
        print("\nsweep: interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
    return 0 if all(r["status"] == "ok" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
