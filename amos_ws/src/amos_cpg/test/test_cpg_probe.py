"""The CPG's start and its frequency probe, to the letter of their docstrings (amos_cpg.cpg):
the survivors of scripts/mutate.sh cpg (docs/testing.md). The expected values are the
docstrings' formulas worked in the test (the weights at v = 0; the probe's mean rotation per
tick over the second half, about the mean output), not the module's output."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_cpg import cpg
from amos_cpg.cpg import (
    FIXED_POINT_TOLERANCE,
    So2Cpg,
    local_drive,
    oscillation_frequency,
    phase_advance,
)


def _second_half(v: float, profile: str, ticks: int) -> np.ndarray:
    """a(t+1) = W(v)·tanh(a(t)) from (0.1, 0.1), W written out from the module docstring."""
    if profile == "paper":
        w = np.array([[0.75 * v + 1.125, 1.5 * v - 0.35], [-1.5 * v + 0.35, 0.75 * v + 1.125]])
    else:
        d = min(max(v, 0.0), 1.0)
        w = np.array([[1.125 + 0.75 * d, -(0.35 + 0.8 * d)], [0.35 + 0.8 * d, 1.125 + 0.75 * d]])
    a = np.array([0.1, 0.1])
    outputs = []
    for _ in range(ticks):
        a = w @ np.tanh(a)
        outputs.append(np.tanh(a))
    return np.array(outputs[ticks // 2 :])


@pytest.mark.parametrize(("v", "ticks"), [(0.5, 100), (0.0, 137), (1.0, 256)])
def test_the_probe_is_the_mean_rotation_over_the_second_half_about_its_mean(v, ticks) -> None:
    """Short runs, where the transient still shows: the first half discarded, the angle
    taken about the mean of the second half, the total turn divided by the steps between
    its first and last sample (n - 1)."""
    outputs = _second_half(v, "escape", ticks)
    centred = outputs - outputs.mean(axis=0)
    angles = np.unwrap(np.arctan2(centred[:, 1], centred[:, 0]))
    expected = (angles[-1] - angles[0]) / (len(angles) - 1)
    assert phase_advance(v, "escape", ticks) == pytest.approx(expected, rel=1e-9)


def test_a_network_still_closing_in_on_its_fixed_point_is_called_settled() -> None:
    """The paper profile at v = 0.25 (its dead zone) after 100 ticks: both outputs still move,
    by less than FIXED_POINT_TOLERANCE peak to peak over the second half; the probe calls that
    a fixed point (0.0), whatever their tiny rotation, though o1 and o2 settle apart."""
    outputs = _second_half(0.25, "paper", 100)
    spread = np.ptp(outputs, axis=0)
    assert 0.0 < spread.max() < FIXED_POINT_TOLERANCE
    assert abs(outputs[-1, 0] - outputs[-1, 1]) > 100 * FIXED_POINT_TOLERANCE
    assert phase_advance(0.25, "paper", ticks=100) == 0.0


def test_a_spread_of_exactly_the_tolerance_is_no_fixed_point(monkeypatch) -> None:
    """ "Peak-to-peak output below which the probe calls the network settled": at exactly
    FIXED_POINT_TOLERANCE it is not. Outputs scripted as the corners of a square of that side,
    visited counter-clockwise about its centre: a quarter turn a tick."""
    side = FIXED_POINT_TOLERANCE
    square = np.array([[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]] * 3)
    assert np.ptp(square, axis=0).max() == FIXED_POINT_TOLERANCE
    monkeypatch.setattr(cpg, "_settled_outputs", lambda v, profile, ticks: square)
    assert phase_advance(0.5) == pytest.approx(math.pi / 2, rel=1e-9)


def test_the_probe_takes_100_ticks_and_refuses_a_float_count() -> None:
    phase_advance(0.0, "escape", ticks=100)  # "at least 100"
    message = r"^ticks must be an integer of at least 100, got 200\.0$"
    with pytest.raises(ValueError, match=message):
        phase_advance(0.0, "escape", ticks=200.0)  # type: ignore[arg-type]


def test_the_frequency_scales_with_any_positive_tick_rate() -> None:
    # f = |phase_advance| · rate / 2π: half a tick per second is a rate like any other.
    expected = abs(phase_advance(0.0, "escape")) * 0.5 / (2.0 * math.pi)
    assert oscillation_frequency(0.0, "escape", rate_hz=0.5) == pytest.approx(expected, rel=1e-12)


def test_a_non_finite_tick_rate_or_drive_is_refused_by_its_name() -> None:
    with pytest.raises(ValueError, match=r"^rate_hz must be a finite number, got nan$"):
        oscillation_frequency(0.0, "escape", rate_hz=math.nan)
    with pytest.raises(ValueError, match=r"^v must be a finite number, got nan$"):
        local_drive(math.nan)


@pytest.mark.parametrize("profile", ["escape", "paper"])
def test_before_the_first_step_the_weights_are_those_of_v_0(profile: str) -> None:
    # Both profiles at v = 0: w11 = w22 = 1.125, w12 = -0.35, w21 = +0.35 (module docstring).
    cpg = So2Cpg(profile)
    np.testing.assert_array_equal(cpg.weights, [[1.125, -0.35], [0.35, 1.125]])


def test_integer_initial_activations_are_held_as_floats() -> None:
    cpg = So2Cpg(initial_state=(1, 0))
    assert cpg.state.dtype == np.float64
    np.testing.assert_array_equal(cpg.state, [1.0, 0.0])
