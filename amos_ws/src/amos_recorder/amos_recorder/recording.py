"""The experiment's per-tick table (pure Python): one row per control tick, written as CSV."""

from __future__ import annotations

import csv
import math
from collections import deque
from pathlib import Path

from amos_common.names import Scenario

#: Columns of timeseries.csv, in order, with their meaning (also in the README).
COLUMNS: dict[str, str] = {
    "t": "simulated time of the tick, s",
    "aw_raw": "raw auditory-wind reading, 0..1",
    "ir7_raw": "raw rear infrared reading, 0..1",
    "cs": "conditioned stimulus (preprocessed AW), 0/1",
    "us": "unconditioned stimulus (preprocessed IR7), 0/1",
    "rho1": "plastic weight",
    "v": "learner output",
    "m_tc": "motor command of the right front TC joint TR1 (the paper's M) answering the tick, rad",
    "forward_speed": "body displacement along its heading over the last tick / tick, m/s",
    "predator_distance": "tail tip to predator, m (inf when none)",
    "attack": "current attack, 1-based (0 before the first)",
    "phase": "scenario phase code (see sim/scenario)",
    "x": "body position x, m",
    "y": "body position y, m",
    "obstacle_distance": "robot (any link) to the nearest wall or box, m (inf in the open world)",
    "sound_on": "the speaker's sound is playing, 0/1 (sim/scenario)",
    "approach_speed": "the current attack's approach speed, m/s (sim/scenario)",
    "ended_by": "why the current or last attack ended, code (sim/scenario)",
}
#: The sim/scenario fields the table keeps, each a column of the same name.
SCENARIO_COLUMNS = ("attack", "phase", "sound_on", "approach_speed", "ended_by")


def scenario_columns(scenario: Scenario) -> dict[str, float]:
    """The table's columns from one decoded sim/scenario message."""
    return {name: getattr(scenario, name) for name in SCENARIO_COLUMNS}


#: How many closed rows back a late answer to a tick may still be recorded in its row.
ANSWER_REACH = 28


class TickTable:
    """Collects the newest value of each column and closes a row once per tick.

    The answer to a tick (the joint command stamped with its time) goes to that tick's row
    (:meth:`answer`), even when it arrives after the next tick has begun; like the bridge in
    lockstep, a tick takes its first answer only."""

    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []
        self._current: dict[str, float] = {name: math.nan for name in COLUMNS}
        self._open = False
        self._answered: deque[float] = deque(maxlen=ANSWER_REACH + 1)

    def update(self, **values: float) -> None:
        _check_columns(values)
        for name, value in values.items():
            self._current[name] = float(value)

    def answer(self, t: float, **values: float) -> bool:
        """Record ``values`` as the answer to the tick at sim time ``t``: in the open row, or in
        one of the last ``ANSWER_REACH`` rows when it comes late. A second answer to the same
        tick, or one to a tick not in reach (stray, unstamped, not yet begun), is ignored;
        returns whether the answer was taken. A tick without an answer repeats the previous
        one's values."""
        _check_columns(values)
        if t in self._answered:
            return False
        if self._open and self._current["t"] == t:
            self.update(**values)
        else:
            row = next((r for r in reversed(self.rows[-ANSWER_REACH:]) if r["t"] == t), None)
            if row is None:
                return False
            row.update({name: float(value) for name, value in values.items()})
            if self._open and self._current["t"] > t and self._current["t"] not in self._answered:
                self.update(**values)  # the open row, unanswered so far, repeats the newest
        self._answered.append(t)
        return True

    def start_tick(self, t: float) -> None:
        """A new tick began at sim time ``t``: close the previous row first."""
        self.close_tick()
        self._current["t"] = float(t)
        self._open = True

    def close_tick(self) -> None:
        if self._open:
            self.rows.append(dict(self._current))
            self._open = False

    def column(self, name: str) -> list[float]:
        return [row[name] for row in self.rows]

    def write_csv(self, path: Path) -> None:
        with open(path, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(COLUMNS))
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: f"{v:.6g}" for k, v in row.items()})


def _check_columns(values: dict[str, float]) -> None:
    for name in values:
        if name not in COLUMNS:
            raise ValueError(f"unknown column {name!r}")


def read_csv(path: Path) -> dict[str, list[float]]:
    """Columns of a timeseries.csv as lists of floats."""
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        columns: dict[str, list[float]] = {name: [] for name in reader.fieldnames or []}
        for row in reader:
            for name, value in row.items():
                columns[name].append(float(value))
    return columns
