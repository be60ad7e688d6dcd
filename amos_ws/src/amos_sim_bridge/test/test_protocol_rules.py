"""The pure rules of the protocols on numbers worked by hand (amos_sim_bridge.protocols): the
closing speed's window, the trace rule at its edges, the give-up rule's clock, the length of
a sound in the pause; the survivors of scripts/mutate.sh protocols (docs/testing.md)."""

from __future__ import annotations

import pytest
from amos_sim_bridge.protocols import (
    CATCH_MARGIN_M,
    TRACE_REFERENCE_M,
    ApproachMonitor,
    ClosingSpeed,
    check_protocol,
    pause_sound_duration,
    trace_sound_ends,
)


def test_the_closing_speed_is_measured_from_the_newest_sample_at_least_a_window_old() -> None:
    """Window 1 s. The oldest sample is dropped once the one after it is a window old, so the
    speed is taken from the newest sample at least 1 s old (from the first one before that):
    t = 0: one sample, 0; t = 0.5: (1 - 0.95)/0.5 = 0.1; t = 1: (1 - 0.8)/1 = 0.2;
    t = 1.5: from t = 0.5, (0.95 - 0.6)/1 = 0.35; t = 2: from t = 1, (0.8 - 0.2)/1 = 0.6."""
    speed = ClosingSpeed(window_s=1.0)
    samples = [(0.0, 1.0), (0.5, 0.95), (1.0, 0.8), (1.5, 0.6), (2.0, 0.2)]
    measured = [speed.update(t, d) for t, d in samples]
    assert measured == pytest.approx([0.0, 0.1, 0.2, 0.35, 0.6], abs=1e-12)


def test_after_a_gap_in_time_the_speed_is_taken_over_the_last_two_samples() -> None:
    """Samples at 0, 0.1, 0.2 s, then one at 5 s: both older ones after the first are more
    than a window old, so all but the last two go: (0.9 - 0.5)/(5 - 0.2)."""
    speed = ClosingSpeed(window_s=1.0)
    for t, d in [(0.0, 1.0), (0.1, 0.95), (0.2, 0.9)]:
        speed.update(t, d)
    assert speed.update(5.0, 0.5) == pytest.approx(0.4 / 4.8, abs=1e-12)


def test_a_zero_window_still_measures_over_the_last_two_samples() -> None:
    speed = ClosingSpeed(window_s=0.0)
    speed.update(0.0, 1.0)
    speed.update(0.5, 0.9)
    assert speed.update(1.0, 0.6) == pytest.approx(0.6, abs=1e-12)  # (0.9 - 0.6)/0.5


def test_the_trace_sound_ends_with_the_speaker_at_the_reference_or_due_there_exactly() -> None:
    # "due at TRACE_REFERENCE_M within gap_s (or already there)": both ends inclusive. Due
    # exactly: 0.3 m to go at (0.3/2) m/s with a 2 s gap (products by 2 are exact).
    assert trace_sound_ends(TRACE_REFERENCE_M, -0.05, 1.0)  # there, though opening
    distance = TRACE_REFERENCE_M + 0.3
    to_go = distance - TRACE_REFERENCE_M
    assert trace_sound_ends(distance, to_go / 2.0, 2.0)


def _pursuit(start_distance_m: float, stand_off_m: float = 0.1) -> ApproachMonitor:
    return ApproachMonitor(
        rule="pursuit",
        start_time=0.0,
        start_distance_m=start_distance_m,
        stand_off_m=stand_off_m,
        give_up_after_s=1.0,
        max_attack_s=40.0,
        min_progress_m=0.001,
        outrun_margin_m=0.25,
        pursuit_timeout_s=30.0,
    )


def test_a_robot_exactly_the_outrun_margin_beyond_the_closest_approach_has_outrun_it() -> None:
    # "the gap has grown outrun_margin_m beyond the closest approach": 0.5 + 0.25 = 0.75 (exact).
    assert _pursuit(0.5).update(0.5, 0.75) == "outrun"


def test_a_speaker_exactly_the_catch_margin_from_its_stand_off_has_caught_the_robot() -> None:
    # "within CATCH_MARGIN_M of its stand-off and has not closed in for give_up_after_s".
    at_margin = 0.25 + CATCH_MARGIN_M
    watch = _pursuit(at_margin, stand_off_m=0.25)
    assert watch.update(0.5, at_margin) == "none"
    assert watch.update(1.0, at_margin) == "caught"


def test_the_lunge_comes_at_exactly_pursuit_timeout_s_and_restarts_the_give_up_clock() -> None:
    """A speaker that keeps 0.5 mm outside its catch zone (stand-off 0.1 m + 0.05 m) never
    closes in: at 30 s (pursuit_timeout_s, inclusive) it lunges, and the stall is counted
    again from then. 0.5 s later it has come 0.9 mm closer (less than min_progress_m: no
    progress), into the zone, but has stalled only 0.5 s since the lunge: "none"; at 31 s it has
    stalled 1 s (give_up_after_s) in the zone: timeout (caught while lunging)."""
    outside = 0.1 + CATCH_MARGIN_M + 0.0005
    watch = _pursuit(outside)
    endings = [watch.update(0.5 * k, outside) for k in range(1, 60)]
    assert set(endings) == {"none"} and not watch.lunging
    assert watch.update(30.0, outside) == "none" and watch.lunging
    assert watch.update(30.5, outside - 0.0009) == "none"
    assert watch.update(31.0, outside - 0.0009) == "timeout"


def _give_up(
    start_time: float,
    give_up_after_s: float,
    max_attack_s: float = 40.0,
    min_progress_m: float = 0.001,
) -> ApproachMonitor:
    """The give_up rule's monitor of an approach that starts 1.0 m away."""
    return ApproachMonitor(
        rule="give_up",
        start_time=start_time,
        start_distance_m=1.0,
        stand_off_m=0.1,
        give_up_after_s=give_up_after_s,
        max_attack_s=max_attack_s,
        min_progress_m=min_progress_m,
        outrun_margin_m=0.3,
        pursuit_timeout_s=30.0,
    )


def test_the_give_up_rules_clock_starts_at_the_approach() -> None:
    """max_attack_s counts from start_time, not from 0: an approach that starts at t = 100 s
    and keeps closing in (0.1 m/s, progress every tick) ends as timeout at 105 s, not before."""
    watch = _give_up(start_time=100.0, give_up_after_s=2.5, max_attack_s=5.0)
    endings = [watch.update(100.0 + 0.5 * k, 1.0 - 0.05 * k) for k in range(1, 11)]
    assert endings == ["none"] * 9 + ["timeout"]


def test_closing_in_by_exactly_min_progress_m_is_no_progress() -> None:
    """Progress is a new smallest distance closer by more than min_progress_m: a speaker that
    comes exactly 0.25 m closer (1.0 -> 0.75, exact in binary) has not closed in, so the
    give-up clock still runs from the start and it gives up at give_up_after_s (1 s)."""
    watch = _give_up(start_time=0.0, give_up_after_s=1.0, min_progress_m=0.25)
    assert watch.update(0.5, 0.75) == "none"
    assert watch.update(1.0, 0.75) == "gave_up"


@pytest.mark.parametrize(
    ("sound_duration_s", "approach_s", "length"),
    [(2.0, 7.5, 2.0), (0.5, 7.5, 0.5), (0.0, 7.5, 7.5), (0.0, 0.5, 0.5), (0.0, -1.0, 0.0)],
)
def test_a_sound_in_the_pause_lasts_its_duration_or_else_as_long_as_the_approach(
    sound_duration_s: float, approach_s: float, length: float
) -> None:
    assert pause_sound_duration(sound_duration_s, approach_s) == length


def test_an_unknown_protocol_or_ending_rule_is_refused_listing_the_known_ones() -> None:
    # The protocols in the order of the module docstring's table; the two rules of its list.
    protocols = "delay, trace, backward, unpaired, cs_only, us_only, other_tone"
    with pytest.raises(
        ValueError, match=rf"^scenario: protocol must be one of {protocols}, got 'x'$"
    ):
        check_protocol("x", "pursuit")
    with pytest.raises(
        ValueError, match=r"^scenario: attack_end must be one of pursuit, give_up, got 'never'$"
    ):
        check_protocol("delay", "never")
