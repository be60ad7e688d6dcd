"""What metrics.json adds in a world with walls and boxes (amos_experiment.metrics
path_length, obstacle_summary), on tracks whose answers are worked by hand (3-4-5 triangles);
no fast test reached them before (scripts/mutate.sh metrics, docs/testing.md)."""

from __future__ import annotations

import math

import pytest
from amos_experiment.metrics import TOUCH_DISTANCE_M, obstacle_summary, path_length


def _track(points: dict[int, tuple[float, float]], length: int) -> tuple[list[float], list[float]]:
    """x, y of ``length`` ticks: the given ticks at the given points, every other far away
    (100, -100), where a path through them would be long."""
    x = [100.0] * length
    y = [-100.0] * length
    for tick, (px, py) in points.items():
        x[tick], y[tick] = px, py
    return x, y


def test_the_path_goes_through_every_14th_point_the_sway_between_left_out() -> None:
    # (0, 0) -> (3, 4) -> (6, 8): 5 + 5 m; the 26 ticks in between are not on the path.
    x, y = _track({0: (0.0, 0.0), 14: (3.0, 4.0), 28: (6.0, 8.0)}, 29)
    assert path_length(x, y) == pytest.approx(10.0, abs=1e-12)


def test_the_path_takes_any_spacing_and_skips_points_without_a_position() -> None:
    # every 1: (0, 0) -> (3, 4) -> (3, 0) = 5 + 4; a point with a NaN or inf coordinate is
    # left out (its neighbours are joined directly).
    assert path_length([0.0, 3.0, 3.0], [0.0, 4.0, 0.0], every=1) == pytest.approx(9.0)
    assert path_length([0.0, math.nan, 3.0], [0.0, 1.0, 4.0], every=1) == pytest.approx(5.0)
    assert path_length([0.0, 1.0, 3.0], [0.0, math.inf, 4.0], every=1) == pytest.approx(5.0)


@pytest.mark.parametrize(("x", "y"), [([], []), ([1.0], [2.0]), ([1.0, math.nan], [2.0, 0.0])])
def test_a_path_of_fewer_than_two_points_has_no_length(x, y) -> None:
    assert path_length(x, y, every=1) == 0.0


def test_the_obstacle_summary_counts_touches_at_the_contact_margin_and_rounds() -> None:
    distances = [math.inf, 0.5, TOUCH_DISTANCE_M, 0.0021, math.nan, 0.00123456, 0.3]
    x, y = _track({0: (0.0, 0.0), 14: (2.504, 0.0)}, 15)
    summary = obstacle_summary({"obstacle_distance": distances + [1.0] * 8, "x": x, "y": y})
    assert summary == {
        "min_obstacle_distance_m": 0.0012,  # rounded to 0.1 mm
        "obstacle_touch_ticks": 2,  # 0.002 (at the margin) and 0.00123; not 0.0021
        "path_length_m": 2.5,  # 2.504 m rounded to the centimetre
    }


def test_without_a_finite_distance_there_is_no_closest_approach() -> None:
    summary = obstacle_summary(
        {"obstacle_distance": [math.inf, math.nan], "x": [0.0, 0.123], "y": [0.0, 0.0]}
    )
    assert summary == {
        "min_obstacle_distance_m": None,
        "obstacle_touch_ticks": 0,
        "path_length_m": 0.0,  # two ticks, but every 14th: one point
    }
