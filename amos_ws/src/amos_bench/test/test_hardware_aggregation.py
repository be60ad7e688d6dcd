"""The hardware section's aggregation of the bridge's per-second reports (no ROS graph)."""

import math

import pytest
from amos_bench.hardware import aggregate, overrun_in_window


def report(median: float, p99: float, peak: float, overrun_total: float = 0.0) -> dict:
    return {
        "bus_read_ms_median": median,
        "bus_read_ms_p99": p99,
        "bus_read_ms_max": peak,
        "ticks_overrun_total": overrun_total,
    }


def test_median_of_medians_p99_of_p99s_largest_max() -> None:
    reports = [report(float(i), 10.0 + i, 20.0 + i) for i in range(1, 101)]
    figures = aggregate(reports)
    assert figures["reports"] == 100
    assert figures["median_ms"] == pytest.approx(50.5)
    assert figures["p99_ms"] == pytest.approx(109.01)
    assert figures["max_ms"] == pytest.approx(120.0)


def test_seconds_without_ticks_are_left_out() -> None:
    figures = aggregate([report(math.nan, math.nan, math.nan), report(4.0, 6.0, 7.0)])
    assert figures == {"reports": 2, "median_ms": 4.0, "p99_ms": 6.0, "max_ms": 7.0}


def test_no_report_gives_no_figure() -> None:
    assert aggregate([]) == {"reports": 0, "median_ms": None, "p99_ms": None, "max_ms": None}


def test_overrun_counts_only_the_window() -> None:
    assert overrun_in_window(report(1, 1, 1, 3.0), report(1, 1, 1, 5.0)) == 2
    assert overrun_in_window(None, report(1, 1, 1, 5.0)) == 5
