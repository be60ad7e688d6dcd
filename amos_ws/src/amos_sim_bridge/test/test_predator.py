"""The predator scenario around a standing robot: approach, stand-off, give-up, attacks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_sim_bridge.predator import ScenarioConfig
from amos_sim_bridge.sensors import REAR_IR_RANGE_M
from amos_sim_bridge.simulation import AmosSimulation, SimConfig
from scenario_timeline import Timeline, record, shared_unless_mutating

#: A short scenario: two attacks from 0.6 m on a robot that stands still.
QUICK = ScenarioConfig(
    attacks=2,
    start_distance_m=0.6,
    first_attack_at_s=0.5,
    give_up_after_s=1.5,
    pause_s=1.0,
    retreat_distance_m=0.7,
    max_attack_s=20.0,
)
MAX_RUN_S = 40.0


def _run(scenario: ScenarioConfig, seconds: float = MAX_RUN_S, after_finish: int = 5) -> Timeline:
    return record(scenario, seconds, after_finish=after_finish)


@pytest.fixture(scope=shared_unless_mutating)
def attacks() -> Timeline:
    return _run(QUICK)


def test_attacks_go_waiting_approach_retreat_pause_and_finish(attacks: Timeline) -> None:
    sequence = []
    for phase, attack in zip(attacks.phase, attacks.attack):
        if not sequence or sequence[-1] != (phase, attack):
            sequence.append((phase, attack))
    assert sequence == [
        ("waiting", 0),
        ("approach", 1),
        ("retreat", 1),
        ("pause", 1),
        ("approach", 2),
        ("retreat", 2),
        ("finished", 2),
    ]
    assert attacks.finished_steps > 1, "the simulation keeps stepping once finished"


def test_ir7_rises_as_the_predator_approaches(attacks: Timeline) -> None:
    approach = attacks.where("approach", 1)
    distance = np.array(attacks.distance)[approach]
    ir7 = np.array(attacks.ir7)[approach]
    assert distance[0] == pytest.approx(QUICK.start_distance_m, abs=0.02)
    assert ir7[0] < 0.1
    assert np.corrcoef(distance, ir7)[0, 1] < -0.9
    expected = 1.0 - QUICK.stop_distance_m / REAR_IR_RANGE_M
    # Measured 0.731 against 0.714 here (seed 0): the ray and the distance do not run between
    # exactly the same points (the ray hits the speaker's curved side, the distance is
    # horizontal), and the IR noise has sigma 0.01. 0.08 (2.8 cm of the 0.35 m range) leaves
    # room for both and still fails a reading that ignores the predator.
    assert ir7[-1] == pytest.approx(expected, abs=0.08)


def test_the_predator_stops_at_the_stand_off_and_never_pushes_the_robot(attacks: Timeline) -> None:
    assert min(attacks.distance) >= QUICK.stop_distance_m - 0.02
    drift = np.linalg.norm(np.array(attacks.base)[:, :2] - attacks.base[0][:2], axis=1)
    assert drift.max() < 0.01


def test_the_predator_gives_up_when_it_no_longer_closes_in(attacks: Timeline) -> None:
    approach_s = attacks.where("approach", 1).sum() / SimConfig().rate_hz
    closing_s = (QUICK.start_distance_m - QUICK.stop_distance_m) / QUICK.approach_speed_m_s
    assert approach_s == pytest.approx(closing_s + QUICK.give_up_after_s, abs=1.0)
    assert approach_s < QUICK.max_attack_s
    tick_s = 1 / SimConfig().rate_hz
    for attack in (1, 2):
        # Closing in, as predator.py defines it: a new smallest distance by min_progress_m. The
        # approach ends give_up_after_s after the last tick that closed in, to a tick (the
        # timeline records the distance after the step the monitor saw).
        ticks = np.flatnonzero(attacks.where("approach", attack))
        smallest, last_progress_s = attacks.distance[ticks[0]], attacks.time[ticks[0]]
        for k in ticks:
            if attacks.distance[k] < smallest - QUICK.min_progress_m:
                smallest, last_progress_s = attacks.distance[k], attacks.time[k]
        ended_s = attacks.time[ticks[-1] + 1]
        assert ended_s - last_progress_s == pytest.approx(QUICK.give_up_after_s, abs=1.5 * tick_s)


def test_the_sound_is_on_only_while_approaching(attacks: Timeline) -> None:
    for phase, sound in zip(attacks.phase, attacks.sound):
        assert sound == (phase == "approach")
    aw = np.array(attacks.aw)
    approach = np.array([p == "approach" for p in attacks.phase])
    assert aw[approach].min() >= 0.6
    retreat_tail = np.array([p in ("pause", "finished") for p in attacks.phase])
    assert aw[retreat_tail].mean() < 0.05


def test_aw_stays_low_for_a_1_khz_tone_even_at_the_stand_off() -> None:
    quiet = _run(ScenarioConfig(**{**QUICK.as_dict(), "tones_hz": (1000.0,), "attacks": 1}), 8.0)
    approach = np.array([p == "approach" for p in quiet.phase])
    aw = np.array(quiet.aw)[approach]
    assert aw.mean() <= 0.15
    assert aw.max() <= 0.25
    assert min(quiet.distance) < 0.2, "the speaker did come close"


def test_tones_are_cycled_over_the_attacks() -> None:
    config = ScenarioConfig(tones_hz=(300.0, 1000.0))
    assert [config.tone_of(k) for k in (1, 2, 3)] == [300.0, 1000.0, 300.0]


def test_an_attack_starts_behind_the_tail_along_the_heading() -> None:
    yaw = 0.6
    scenario = ScenarioConfig(**{**QUICK.as_dict(), "first_attack_at_s": 0.2})
    sim = AmosSimulation(SimConfig(start_yaw_rad=yaw), scenario=scenario)
    try:
        for _ in range(round(2.0 * sim.config.rate_hz)):  # due at 0.2 s: 2 s is plenty
            if sim.scenario_status().phase != "waiting":
                break
            sim.step()
        assert sim.scenario_status().phase != "waiting", "no attack began"
        offset = sim.predator.position()[:2] - sim.tail_tip_position()[:2]
        heading = np.array([math.cos(yaw), math.sin(yaw)])
        assert offset @ heading == pytest.approx(
            -(QUICK.start_distance_m + QUICK.speaker_radius_m), abs=0.03
        )
        assert abs(offset @ np.array([-heading[1], heading[0]])) < 0.02
    finally:
        sim.close()


def test_without_a_predator_the_distance_is_infinite_and_the_scenario_never_finishes() -> None:
    sim = AmosSimulation(scenario=None)
    sim.step()
    status = sim.scenario_status()
    assert sim.predator_distance() == math.inf
    assert not status.finished and not status.sound_on and status.attack == 0
    sim.close()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"attacks": -1}, "attacks"),
        ({"tones_hz": ()}, "tones_hz"),
        ({"approach_speed_m_s": 0.0}, "approach_speed_m_s"),
        ({"stop_distance_m": 2.0}, "stop_distance_m"),
        ({"pause_s": -1.0}, "pause_s"),
        ({"give_up_after_s": math.nan}, "give_up_after_s"),
    ],
)
def test_invalid_scenarios_are_refused_with_a_reason(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ScenarioConfig(**{**ScenarioConfig().as_dict(), **change}).validate()
