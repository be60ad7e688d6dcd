"""The tables the studies write into the docs, from rows whose figures are worked by hand:
science.study_seeds over a fake sweep, and the gait table's cells (gaits.py)."""

from __future__ import annotations

from pathlib import Path

from amos_studies.gaits import (
    PatternRun,
    SidewaysCheck,
    TableRow,
    sideways_markdown,
    table_markdown,
)
from amos_studies.science import Context, study_seeds


class _CannedSweep(Context):
    """A Context whose sweeps return the given rows instead of running experiments."""

    def __init__(self, rows: list[dict], out: Path) -> None:
        super().__init__(out=out, jobs=1, scheduler=None, figures=out, say=lambda _: None)
        self.rows = rows
        self.asked: list[str] = []

    def sweep(self, name, grid, jobs=None):
        self.asked.append(name)
        return self.rows


def _seed_row(attacks: int, lead_s: float, closest_m: float, status: str = "ok") -> dict:
    return {
        "status": status,
        "attacks_to_learn": attacks,
        "per_attack.escape_lead_s": f";;{lead_s}",
        "per_attack.min_distance_m": f"{closest_m};0.3;",
        "per_attack.rho1_after": "0.35;0.7;0.7",
    }


def test_the_seeds_table_gives_median_and_range_of_the_ok_runs_and_counts_the_failed(
    tmp_path: Path,
) -> None:
    rows = [
        _seed_row(3, 1.5, 0.12),
        _seed_row(3, 2.0, 0.10),
        _seed_row(4, 1.0, 0.14),
        _seed_row(9, 9.0, 0.99, status="failed"),  # left out of every figure
    ]
    ctx = _CannedSweep(rows, tmp_path)
    table = study_seeds(ctx)["seeds"]
    assert ctx.asked == ["seeds"]
    # Three ok runs: with the inverted-CDF percentiles the 2.5 % and 97.5 % points of three
    # values are the smallest and the largest, the median the second smallest.
    assert "| attacks to learn | 3 [3, 4] |" in table
    assert "| ρ1 after attacks 1, 2, 3 | 0.35, 0.70, 0.70 (all seeds) |" in table
    assert "| escape lead in attack 3 (s) | 1.500 [1.000, 2.000] |" in table
    assert "| closest approach in attack 1 (m) | 0.1200 [0.1000, 0.1400] |" in table
    assert table.endswith("1 of 4 runs failed and are left out.")


def test_the_seeds_table_says_when_seeds_end_with_different_weights(tmp_path: Path) -> None:
    rows = [
        _seed_row(3, 1.5, 0.12),
        {**_seed_row(3, 1.5, 0.12), "per_attack.rho1_after": "0;0.35;0.7"},
    ]
    table = study_seeds(_CannedSweep(rows, tmp_path))["seeds"]
    assert "(differs between seeds)" in table
    assert "| attacks to learn | 3 (all seeds) |" in table
    assert "failed" not in table


def _run(seed: int, vx: float, vy: float, yaw: float, slip: float, contacts: int, fell: bool):
    return PatternRun("forward", 1.0, seed, vx, vy, yaw, slip, contacts, fell)


def test_a_gait_row_is_the_mean_and_half_the_range_over_seeds() -> None:
    row = TableRow(
        "forward",
        1.0,
        [_run(0, 0.10, -0.004, 2.0, 0.010, 0, False), _run(1, 0.14, 0.002, -1.0, 0.020, 3, True)],
    )
    # vx 0.12 ± 0.02, vy -0.001 ± 0.003, yaw +0.5 ± 1.5 °/s, slip 0.015, 3 contact ticks in
    # all, one of the two runs fell.
    expected = (
        "| `forward` | 1 | +0.120 ± 0.020 | -0.001 ± 0.003 | +0.5 ± 1.5 | 0.015 | 3 | 1 of 2 |"
    )
    lines = table_markdown([row]).splitlines()
    assert lines[0].startswith("| pattern | v | vx (m/s)")
    assert lines[2] == expected


def test_a_mean_that_rounds_to_zero_is_written_without_a_sign_and_no_fall_is_no() -> None:
    row = TableRow("on_the_spot", 0.0, [_run(0, 0.0004, -0.0004, -0.04, 0.0, 0, False)])
    assert table_markdown([row]).splitlines()[2] == (
        "| `on_the_spot` | 0 | 0.000 ± 0.000 | 0.000 ± 0.000 | 0.0 ± 0.0 | 0.000 | 0 | no |"
    )


def test_the_sideways_table_gives_the_share_of_the_forward_speed_at_the_same_v() -> None:
    forward = TableRow("forward", 1.0, [_run(0, 0.10, 0.0, 0.0, 0.0, 0, False)])
    check = SidewaysCheck("sideways_left", 1.0, 2.0, 40.0, 12.34, 0.05)
    lines = sideways_markdown([check], [forward]).splitlines()
    # 0.05 m/s against forward's 0.10 m/s at v = 1: half.
    assert lines[2] == "| `sideways_left` | 1 | 40.0 | 0.050 | 50% | 12.3 |"
