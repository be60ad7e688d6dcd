"""The conditioning protocols and the attack-ending rules (protocols.py, predator.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import SCENARIO_PROTOCOLS, TICK_RATE_HZ
from amos_sim_bridge.predator import ScenarioConfig
from amos_sim_bridge.protocols import (
    CS_ONLY_STAND_OFF_M,
    OTHER_TONE_HZ,
    TRACE_REFERENCE_M,
    ApproachMonitor,
    trace_sound_ends,
)
from amos_sim_bridge.sensors import REAR_IR_RANGE_M
from scenario_timeline import Timeline, record, shared_unless_mutating

# --- the attack-ending rules, on synthetic distances ---------------------------------------


def monitor(rule: str, **changes: float) -> ApproachMonitor:
    config = ScenarioConfig()
    values = dict(
        rule=rule,
        start_time=0.0,
        start_distance_m=1.0,
        stand_off_m=config.stop_distance_m,
        give_up_after_s=config.give_up_after_s,
        max_attack_s=config.max_attack_s,
        min_progress_m=config.min_progress_m,
        outrun_margin_m=config.outrun_margin_m,
        pursuit_timeout_s=config.pursuit_timeout_s,
    )
    values.update(changes)
    return ApproachMonitor(**values)


def endings(rule: str, distance_at: callable, seconds: float, **changes: float) -> list[tuple]:
    """(time, ending) of every tick until the approach ends or ``seconds`` pass."""
    watch = monitor(rule, **changes)
    result = []
    for k in range(1, round(seconds * TICK_RATE_HZ) + 1):
        t = k / TICK_RATE_HZ
        ending = watch.update(t, distance_at(t))
        result.append((t, ending))
        if ending != "none":
            break
    return result


def slower_robot(t: float) -> float:
    """A robot 0.012 m/s slower than the speaker: the gap closes from 1 m to IR7's range in
    54 s, and to the 0.1 m stand-off in 75 s."""
    return max(1.0 - 0.012 * t, 0.10)


def test_give_up_ends_an_attack_on_a_slightly_slower_robot_before_any_us() -> None:
    # The learning trap: the speaker closes in all along, but max_attack_s (40 s) ends the
    # attack while the robot is still 0.52 m away, outside IR7's range: no US, no learning.
    t, ending = endings("give_up", slower_robot, 120.0)[-1]
    assert ending == "timeout" and t == pytest.approx(40.0, abs=1 / TICK_RATE_HZ)
    assert slower_robot(t) > REAR_IR_RANGE_M


def test_pursuit_keeps_coming_at_a_slower_robot_until_it_is_caught() -> None:
    # (A pursuit_timeout_s beyond the catch, so that the speaker's lunge does not come first.)
    ticks = endings("pursuit", slower_robot, 200.0, pursuit_timeout_s=120.0)
    t, ending = ticks[-1]
    # Never given up while the gap closes: the attack ends only once the speaker has stood at
    # its stand-off (reached at 75 s) for give_up_after_s (2.5 s).
    assert all(e == "none" for _, e in ticks[:-1])
    assert ending == "caught" and t == pytest.approx(75.0 + 2.5, abs=1.0)


@pytest.mark.parametrize(("rule", "ending"), [("give_up", "gave_up"), ("pursuit", "caught")])
def test_the_speaker_gives_up_exactly_give_up_after_s_after_it_last_closed_in(
    rule: str, ending: str
) -> None:
    # By hand: the gap jumps from 1 m to the stand-off at t = 1 s (tick 14) and stays; that is
    # the last progress, so the speaker stops at 1 + 2.5 = 3.5 s, tick 49, and not a tick before.
    ticks = endings(rule, lambda t: 1.0 if t < 1.0 else 0.10, 10.0, give_up_after_s=2.5)
    assert ticks[-1] == (3.5, ending)
    assert all(e == "none" for _, e in ticks[:-1]) and len(ticks) == 49


def test_pursuit_ends_when_the_robot_outruns_the_speaker_by_the_margin() -> None:
    def faster(t: float) -> float:  # 0.8 s closing to 0.9 m, then pulling away at 0.01 m/s
        return 1.0 - 0.125 * t if t < 0.8 else 0.9 + 0.01 * (t - 0.8)

    t, ending = endings("pursuit", faster, 60.0)[-1]
    assert ending == "outrun"
    assert t == pytest.approx(0.8 + ScenarioConfig().outrun_margin_m / 0.01, abs=0.2)


def test_pursuit_lunges_at_a_robot_that_keeps_its_pace() -> None:
    # The gap neither closes nor opens: after pursuit_timeout_s the speaker closes in fast
    # (the simulation moves it at retreat speed); here the gap then closes at 0.3 m/s.
    watch = monitor("pursuit")
    timeout = ScenarioConfig().pursuit_timeout_s
    t, ending = 0.0, "none"
    while ending == "none" and t < timeout + 30:
        t += 1 / TICK_RATE_HZ
        gap = 0.8 if not watch.lunging else max(0.8 - 0.3 * (t - timeout), 0.10)
        ending = watch.update(t, gap)
    assert watch.lunging and ending == "timeout"
    assert t == pytest.approx(timeout + 0.7 / 0.3 + 2.5, abs=0.5)


def test_trace_ends_the_sound_a_gap_before_the_speaker_is_due_at_half_ir7_range() -> None:
    assert TRACE_REFERENCE_M == pytest.approx(REAR_IR_RANGE_M / 2)
    closing = 0.1  # m/s: due in 1 s from TRACE_REFERENCE_M + 0.1 m
    assert not trace_sound_ends(TRACE_REFERENCE_M + 0.11, closing, 1.0)
    assert trace_sound_ends(TRACE_REFERENCE_M + 0.09, closing, 1.0)
    assert not trace_sound_ends(0.5, -0.05, 1.0)  # opening: never due
    assert trace_sound_ends(TRACE_REFERENCE_M - 0.01, -0.05, 0.0)


# --- the protocols, around a robot that stands still (simulated: the slow tier) -------------


def quick(**changes) -> ScenarioConfig:
    """Two attacks from 0.6 m on a robot that stands still (so it is always caught)."""
    values = dict(
        attacks=2,
        start_distance_m=0.6,
        first_attack_at_s=0.5,
        pause_s=1.0,
        retreat_distance_m=0.7,
    )
    values.update(changes)
    return ScenarioConfig(**values)


def run(scenario: ScenarioConfig, seed: int = 1, seconds: float = 90.0) -> Timeline:
    return record(scenario, seconds, seed=seed)


@pytest.fixture(scope=shared_unless_mutating)
def timelines() -> dict[str, Timeline]:
    return {protocol: run(quick(protocol=protocol)) for protocol in SCENARIO_PROTOCOLS}


def in_attack(line: Timeline) -> np.ndarray:
    return np.isin(line.array("phase"), ("lead", "approach"))


@pytest.mark.slow
def test_delay_sounds_through_the_approach_and_stops_with_the_attack(timelines) -> None:
    line = timelines["delay"]
    sound, approach = line.array("sound"), line.array("phase") == "approach"
    assert np.array_equal(sound, approach)  # as the scenario was before the protocols
    in_range = line.array("ir7") > 0.1
    assert np.all(sound[in_range & approach])  # the sound overlaps the IR7 event
    assert set(line.ended_by) >= {"caught"}  # a robot that stands still is caught


@pytest.mark.slow
def test_trace_stops_the_sound_before_the_speaker_is_close(timelines) -> None:
    line = timelines["trace"]
    sound, distance = line.array("sound"), line.array("distance")
    assert sound.any()
    # trace_gap_s = 0: the sound ends as the speaker reaches half IR7's range, and is never
    # on again in that attack.
    assert distance[sound].min() >= TRACE_REFERENCE_M - 0.02
    for attack in (1, 2):
        on = sound & (line.array("attack") == attack)
        assert np.all(np.diff(np.flatnonzero(on)) == 1)  # one stretch per attack


@pytest.mark.slow
def test_trace_gap_moves_the_end_of_the_sound_earlier() -> None:
    line = run(quick(protocol="trace", trace_gap_s=1.0, attacks=1))
    sound, distance = line.array("sound"), line.array("distance")
    # A standing robot: the speaker closes at approach_speed_m_s, so it stops sounding about
    # 1 s * 0.14 m/s = 0.14 m before half IR7's range.
    assert distance[sound].min() == pytest.approx(TRACE_REFERENCE_M + 0.14, abs=0.03)


@pytest.mark.slow
def test_backward_plays_the_sound_only_after_the_attack(timelines) -> None:
    line = timelines["backward"]
    sound, phase = line.array("sound"), line.array("phase")
    assert not sound[in_attack(line)].any()
    assert sound[np.isin(phase, ("retreat", "pause"))].any()
    # Every sound starts after the IR7 event of its attack.
    for attack in (1, 2):
        mine = line.array("attack") == attack
        assert line.first(mine & sound) > line.first(mine & (line.array("ir7") > 0.1))


@pytest.mark.slow
def test_unpaired_plays_the_sound_in_the_pause_and_silence_precedes_each_attack(timelines):
    line = timelines["unpaired"]
    sound, phase = line.array("sound"), line.array("phase")
    assert not sound[np.isin(phase, ("lead", "approach", "retreat"))].any()
    assert sound[phase == "pause"].sum() > 0
    config = quick()
    start_of_attack_2 = line.first(line.array("attack") == 2)
    assert start_of_attack_2 - line.last(sound & (line.array("attack") == 1)) >= config.pause_s


@pytest.mark.slow
def test_cs_only_sounds_but_never_comes_within_ir7_range(timelines) -> None:
    line = timelines["cs_only"]
    assert line.array("sound").any()
    assert line.array("distance").min() >= CS_ONLY_STAND_OFF_M - 0.02
    assert line.array("ir7").max() < 0.1  # noise only


@pytest.mark.slow
def test_us_only_is_silent(timelines) -> None:
    line = timelines["us_only"]
    assert not line.array("sound").any()
    assert line.array("ir7").max() > 0.5
    assert line.array("aw").max() < 0.15


@pytest.mark.slow
def test_other_tone_plays_1_khz_which_aw_barely_hears(timelines) -> None:
    line = timelines["other_tone"]
    sound = line.array("sound")
    assert sound.any() and set(line.array("tone")[sound]) == {OTHER_TONE_HZ}
    # AW's band-pass (0.8 octave around 300 Hz) passes 1 kHz at exp(-(log2(1000/300))^2 /
    # (2*0.8^2)) = 0.095 of a 300 Hz tone: far below the preprocessing's on-threshold 0.42.
    assert line.array("aw")[sound].max() < 0.25
    assert timelines["delay"].array("aw")[timelines["delay"].array("sound")].min() > 0.6


@pytest.mark.slow
def test_sound_lead_sounds_at_the_start_point_before_the_approach() -> None:
    line = run(quick(sound_lead_s=2.0, attacks=1))
    lead = line.array("phase") == "lead"
    assert line.array("sound")[lead].all()
    assert lead.sum() == pytest.approx(2.0 * TICK_RATE_HZ, abs=1)
    assert np.ptp(line.array("distance")[lead]) < 0.01  # the speaker stands still
    assert line.first(line.array("phase") == "approach") - line.first(lead) == pytest.approx(
        2.0, abs=1.5 / TICK_RATE_HZ
    )


@pytest.mark.slow
def test_sound_duration_cuts_the_sound_short() -> None:
    line = run(quick(sound_duration_s=1.5, attacks=1))
    sound = line.array("sound")
    assert sound.sum() == pytest.approx(1.5 * TICK_RATE_HZ, abs=1)
    assert line.last(sound) < line.first(line.array("ir7") > 0.1)


@pytest.mark.slow
def test_jitter_draws_each_attack_from_the_seed_and_leaves_the_noise_alone() -> None:
    plain = run(quick(attacks=3), seed=5)
    jittered = run(quick(attacks=3, start_distance_jitter_m=0.1, approach_speed_jitter=0.1), seed=5)
    again = run(quick(attacks=3, start_distance_jitter_m=0.1, approach_speed_jitter=0.1), seed=5)
    other = run(quick(attacks=3, start_distance_jitter_m=0.1, approach_speed_jitter=0.1), seed=6)

    def starts(line: Timeline) -> list[tuple[float, float]]:
        result = []
        for attack in (1, 2, 3):
            i = np.flatnonzero(line.array("attack") == attack)[0]
            result.append((line.distance[i], line.approach_speed[i]))
        return result

    assert starts(plain) == [(pytest.approx(0.6, abs=0.005), pytest.approx(0.14))] * 3
    assert starts(jittered) == starts(again)  # drawn from the seed
    assert starts(jittered) != starts(other)
    for distance, speed in starts(jittered):
        assert 0.5 - 0.005 <= distance <= 0.7 + 0.005 and 0.126 <= speed <= 0.154
    assert len({round(d, 3) for d, _ in starts(jittered)}) == 3
    # The sensor noise has its own stream: before the first attack the readings are equal.
    waiting = plain.array("phase") == "waiting"
    assert np.array_equal(plain.array("aw")[waiting], jittered.array("aw")[: waiting.sum()])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"protocol": "forward"}, "protocol"),
        ({"attack_end": "never"}, "attack_end"),
        ({"sound_lead_s": -1.0}, "sound_lead_s"),
        ({"trace_gap_s": math.nan}, "trace_gap_s"),
        ({"approach_speed_jitter": 1.0}, "approach_speed_jitter"),
        ({"protocol": "cs_only", "start_distance_m": 0.5}, "stand-off"),
        ({"start_distance_jitter_m": 0.95}, "stand-off"),
    ],
)
def test_invalid_protocol_settings_are_refused(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ScenarioConfig(**{**ScenarioConfig().as_dict(), **change}).validate()
