"""The predator on its own (amos_sim_bridge.predator.Predator): a Bullet world with the speaker
and nothing else, and a tail tip the test moves, so that the scenario's rules are seen without a
robot in the way: where the speaker waits, its size and colour, the generator its jitters draw
from, its speeds, and the sounds of the pause protocols (backward, unpaired), then each rule of an
attack tick by tick. Expected values are the module docstring's and the fields' descriptions,
worked by hand; timings within a tick (each rule is checked once a tick, at 14 Hz), or exact
where the ticks are 1/16 s (binary fractions: no rounding in any sum of tick times)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import pybullet
import pytest
from amos_sim_bridge.predator import (
    HOVER_M,
    MAX_RETREAT_S,
    Predator,
    ScenarioConfig,
    ScenarioStatus,
)
from amos_sim_bridge.protocols import (
    CS_ONLY_STAND_OFF_M,
    TRACE_REFERENCE_M,
    ClosingSpeed,
    trace_sound_ends,
)
from pybullet_utils import bullet_client

TICK_S = 1.0 / 14.0
SUBSTEPS = 17  # as the simulation: 17 physics steps of 1/238 s a tick
#: A scenario that runs through its attacks in a few simulated seconds around a still tail tip.
QUICK = ScenarioConfig(
    attacks=2,
    start_distance_m=0.6,
    first_attack_at_s=0.2,
    give_up_after_s=0.5,
    pause_s=1.0,
    retreat_distance_m=0.7,
)
TIP = np.array([2.0, 1.0, 0.1])  # off the origin: a sum and a difference of points differ
HEADING = np.array([0.0, 1.0, 0.0])


@dataclass
class Tick:
    time: float
    #: From the tail tip to the speaker's surface (Predator.distance).
    distance: float
    status: ScenarioStatus
    #: The speaker's centre (world).
    position: np.ndarray

    @property
    def phase(self) -> str:
        return self.status.phase

    @property
    def attack(self) -> int:
        return self.status.attack

    @property
    def sound(self) -> bool:
        return self.status.sound_on

    @property
    def ended_by(self) -> str:
        return self.status.ended_by


class Alone:
    """The speaker in an empty world; ``tip`` (the robot's tail tip) and ``heading`` may be
    changed between ticks."""

    def __init__(
        self,
        config: ScenarioConfig,
        rng: np.random.Generator | None = None,
        tick_s: float = TICK_S,
    ) -> None:
        self.tick_s = tick_s
        self.client = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self.client.setPhysicsEngineParameter(fixedTimeStep=tick_s / SUBSTEPS, numSubSteps=1)
        self.client.setGravity(0.0, 0.0, -9.81)
        self.tip = TIP.copy()
        self.heading = HEADING.copy()
        self.predator = Predator(self.client, config, self.tip, HEADING, tick_s, rng=rng)
        self.ticks: list[Tick] = []

    def step(self, before_update: Callable[[], None] | None = None) -> Tick:
        """One tick: the physics, then ``before_update`` (if any), then the scenario's update.
        Tick n is at n * tick_s, so a time a test computes the same way is the tick's exactly."""
        for _ in range(SUBSTEPS):
            self.client.stepSimulation()
        if before_update is not None:
            before_update()
        time = (len(self.ticks) + 1) * self.tick_s
        self.predator.update(time, self.tip, self.heading)
        tick = Tick(
            time,
            self.predator.distance(self.tip),
            self.predator.status(time),
            self.predator.position(),
        )
        self.ticks.append(tick)
        return tick

    def run_until(self, done, seconds: float = 60.0) -> Tick:
        for _ in range(round(seconds / self.tick_s)):
            tick = self.step()
            if done(tick):
                return tick
        raise AssertionError(f"not within {seconds} s; the last tick: {self.ticks[-1]}")

    def close(self) -> None:
        self.client.disconnect()


@pytest.fixture
def alone():
    made: list[Alone] = []

    def make(
        config: ScenarioConfig = QUICK,
        rng: np.random.Generator | None = None,
        tick_s: float = TICK_S,
    ) -> Alone:
        made.append(Alone(config, rng, tick_s))
        return made[-1]

    yield make
    for world in made:
        world.close()


def test_the_speaker_waits_parked_behind_the_robot_hovering_with_its_size_and_colour(alone):
    world = alone()
    body, client = world.predator.body, world.client
    position = np.array(client.getBasePositionAndOrientation(body)[0])
    # park_distance_m (3 m) from its surface to the tail tip, behind it along the heading; its
    # centre speaker_height_m / 2 above the HOVER_M it floats at.
    centre = TIP[:2] - HEADING[:2] * (QUICK.park_distance_m + QUICK.speaker_radius_m)
    assert position == pytest.approx([*centre, HOVER_M + QUICK.speaker_height_m / 2], abs=1e-9)
    assert world.predator.distance(TIP) == pytest.approx(QUICK.park_distance_m, abs=1e-9)
    [collision] = client.getCollisionShapeData(body, -1)
    assert collision[2] == client.GEOM_CYLINDER
    assert collision[3][:2] == pytest.approx((QUICK.speaker_height_m, QUICK.speaker_radius_m))
    [visual] = client.getVisualShapeData(body)
    assert visual[3][:2] == pytest.approx((QUICK.speaker_height_m, QUICK.speaker_radius_m))
    # Drawn red and opaque in the GUI and the videos: a pin of the look, not of the physics.
    assert visual[7] == pytest.approx((0.8, 0.15, 0.15, 1.0), abs=1e-6)


def test_the_speaker_waits_still_where_it_parked_held_with_its_force_limit(alone) -> None:
    # Until the first attack (here at 2 s) nothing moves it: its constraint holds it where it
    # was placed, exerting up to speaker_max_force_n (12 N; its weight is 4.9 N).
    world = alone(replace(QUICK, first_attack_at_s=2.0))
    parked = world.predator.position()
    info = world.client.getConstraintInfo(world.predator._constraint)
    assert info[10] == pytest.approx(QUICK.speaker_max_force_n)  # maxAppliedForce
    while world.step().phase == "waiting":
        assert world.ticks[-1].position == pytest.approx(parked, abs=1e-6)
    assert len(world.ticks) == 28


@pytest.mark.parametrize("seed", [None, 3])
def test_the_jitters_draw_from_the_given_generator_or_else_from_seed_0(alone, seed) -> None:
    # Each attack starts at start_distance_m plus a uniform draw within +- the jitter, the
    # first draw of the generator (the approach speed's is the second).
    config = replace(QUICK, start_distance_jitter_m=0.1)
    world = alone(config, None if seed is None else np.random.default_rng(seed))
    expected = 0.6 + np.random.default_rng(0 if seed is None else seed).uniform(-0.1, 0.1)
    start = world.run_until(lambda t: t.phase == "approach")
    assert start.distance == pytest.approx(expected, abs=1e-9)  # placed there, not yet moved


def test_the_speaker_closes_in_at_the_approach_speed_and_stops_at_the_stand_off(alone) -> None:
    world = alone()
    start = world.run_until(lambda t: t.phase == "approach")
    for _ in range(30):
        world.step()
    # 0.14 m/s: 0.01 m a tick once the body follows its pivot (the first ticks accelerate it).
    closing = -np.diff([t.distance for t in world.ticks[-21:]])
    assert closing.mean() == pytest.approx(QUICK.approach_speed_m_s * TICK_S, rel=0.05)
    world.run_until(lambda t: t.time > start.time + 6.0 or t.phase != "approach")
    assert min(t.distance for t in world.ticks) > QUICK.stop_distance_m - 0.01


def test_when_the_robot_backs_up_the_speaker_backs_off_and_keeps_its_stand_off(alone) -> None:
    world = alone(replace(QUICK, give_up_after_s=5.0))
    world.run_until(lambda t: t.phase == "approach" and t.distance < 0.105)
    # The tail tip now comes at the speaker at 0.2 m/s for 2 s: faster than the approach
    # speed (0.14), slower than the retreat speed (0.3) at which the speaker keeps its distance.
    for _ in range(28):
        world.tip = world.tip - HEADING * 0.2 * TICK_S
        tick = world.step()
        assert tick.phase == "approach"
    closest = min(t.distance for t in world.ticks[-28:])
    assert closest > QUICK.stop_distance_m - 0.03, closest


def _sounds(world: Alone) -> list[tuple[float, float]]:
    """(onset, offset) times of each sound: the first tick on, the first tick off again."""
    spans, onset = [], None
    for tick in world.ticks:
        if tick.sound and onset is None:
            onset = tick.time
        elif not tick.sound and onset is not None:
            spans.append((onset, tick.time))
            onset = None
    return spans


def _phase_spans(world: Alone, phase: str) -> list[tuple[float, float]]:
    """(first tick in ``phase``, first tick after it) of each stretch of that phase."""
    spans, start, previous = [], None, None
    for tick in world.ticks:
        if tick.phase == phase and previous != phase:
            start = tick.time
        elif tick.phase != phase and previous == phase:
            spans.append((start, tick.time))
        previous = tick.phase
    return spans


def test_backward_sounds_after_each_attack_as_long_as_its_approach_and_waits_for_it(alone):
    # "backward: the sound starts trace_gap_s after the attack ends" and lasts as long as the
    # approach did (sound_duration_s 0); the pause ends pause_s after the sound has ended.
    world = alone(replace(QUICK, protocol="backward", trace_gap_s=0.5))
    world.run_until(lambda t: t.phase == "finished")
    approaches = _phase_spans(world, "approach")
    sounds = _sounds(world)
    assert len(approaches) == len(sounds) == 2
    assert {t.ended_by for t in world.ticks if t.phase == "retreat"} == {"caught"}
    attack_starts = [start for start, _ in approaches]
    for k, ((begun, ended), (onset, offset)) in enumerate(zip(approaches, sounds)):
        assert 0.0 <= onset - (ended + 0.5) < TICK_S + 1e-9
        assert offset - onset == pytest.approx(ended - begun, abs=TICK_S + 1e-9)
        assert not any(t.sound for t in world.ticks if begun <= t.time < ended)  # not in the attack
        if k + 1 < len(attack_starts):
            assert attack_starts[k + 1] - offset >= QUICK.pause_s - 1e-9  # pause_s of quiet


def test_unpaired_sounds_at_a_seeded_time_in_each_pause_and_never_in_an_attack(alone) -> None:
    # "unpaired": in each pause, at pause start + uniform(0, pause_s) from the scenario's
    # generator (its only draws with the jitters at 0), as long as the approach lasted.
    config = replace(QUICK, protocol="unpaired", pause_s=2.0)
    world = alone(config, np.random.default_rng(5))
    world.run_until(lambda t: t.phase == "finished")
    draws = np.random.default_rng(5).uniform(0.0, 2.0, size=2)
    pauses = _phase_spans(world, "pause")
    approaches = _phase_spans(world, "approach")
    sounds = _sounds(world)
    assert len(pauses) == len(sounds) == 2
    for (paused, _), draw, (begun, ended), (onset, offset) in zip(
        pauses, draws, approaches, sounds
    ):
        assert 0.0 <= onset - (paused + draw) < TICK_S + 1e-9
        assert offset - onset == pytest.approx(ended - begun, abs=TICK_S + 1e-9)
    for begun, ended in approaches:
        assert not any(t.sound for t in world.ticks if begun <= t.time < ended)


def test_a_pause_shorter_than_a_second_lasts_its_pause_s(alone) -> None:
    world = alone(replace(QUICK, pause_s=0.5))
    world.run_until(lambda t: t.attack == 2)
    [(paused, resumed)] = _phase_spans(world, "pause")
    assert resumed - paused == pytest.approx(0.5, abs=TICK_S + 1e-9)


# --- the rules of one attack, tick by tick -----------------------------------------------------

#: The first tick at or after QUICK's first_attack_at_s (0.2 s): 3 / 14 s.
FIRST_ATTACK_TICK = 3


def _tilt_rad(world: Alone) -> float:
    """The angle between the speaker's axis and the vertical."""
    _, orientation = world.client.getBasePositionAndOrientation(world.predator.body)
    axis_z = world.client.getMatrixFromQuaternion(orientation)[8]
    return float(np.arccos(np.clip(axis_z, -1.0, 1.0)))


def _exact_span(start_tick: int, ticks: int) -> float:
    """A duration that brings tick ``start_tick``'s time exactly onto tick ``start_tick +
    ticks``'s: a rule ``elapsed >= duration`` then holds at that tick and ``>`` only a tick
    later."""
    span = (start_tick + ticks) * TICK_S - start_tick * TICK_S
    assert start_tick * TICK_S + span == (start_tick + ticks) * TICK_S  # the premise
    return span


def test_each_attack_starts_with_the_speaker_upright_and_at_rest_whatever_it_was_doing(alone):
    # The start is a teleport: here the speaker is tipped over and shoved (moving and spinning)
    # before every tick of the wait and the pause; the tick an attack starts, it stands upright
    # (its axis vertical) and still at the start point.
    world = alone()
    client, body = world.client, world.predator.body
    tipped = client.getQuaternionFromEuler([0.7, -0.4, 0.2])

    def shove() -> None:
        if world.predator.phase in ("waiting", "pause"):
            position, _ = client.getBasePositionAndOrientation(body)
            client.resetBasePositionAndOrientation(body, position, tipped)
            client.resetBaseVelocity(body, [0.3, -0.2, 0.1], [1.0, 2.0, 3.0])

    starts = 0
    while starts < QUICK.attacks:
        attack = world.predator.attack
        tick = world.step(shove)
        if tick.attack > attack:
            starts += 1
            linear, angular = client.getBaseVelocity(body)
            assert linear == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
            assert angular == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
            assert _tilt_rad(world) == pytest.approx(0.0, abs=1e-9)
            assert tick.distance == pytest.approx(QUICK.start_distance_m, abs=1e-9)
        assert tick.time < 30.0, "the second attack never started"


def test_the_speaker_stays_upright_while_it_approaches_retreats_and_waits(alone) -> None:
    # The constraint that moves it also holds its axis vertical (measured: a tilt of exactly
    # 0 throughout); a tipped constraint frame would turn it over within a tick or two.
    world = alone()
    worst = 0.0
    while world.step().phase != "finished":
        worst = max(worst, _tilt_rad(world))
    assert worst < 1e-3, worst


def test_with_a_sound_lead_the_speaker_sounds_at_its_start_point_before_it_moves(alone) -> None:
    # "lead: the speaker sounds at its start point for sound_lead_s before it moves": with a
    # lead of exactly 7 ticks, ticks 3..9 are the lead and the approach begins at tick 10 with
    # the distance then as its starting point (the closest so far).
    lead = _exact_span(FIRST_ATTACK_TICK, 7)
    world = alone(replace(QUICK, sound_lead_s=lead))
    begun = world.run_until(lambda t: t.phase == "approach")
    leads = [t for t in world.ticks if t.phase == "lead"]
    assert [round(t.time / TICK_S) for t in leads] == list(range(3, 10))
    assert all(t.sound and t.attack == 1 for t in leads)
    assert all(t.distance == pytest.approx(QUICK.start_distance_m, abs=2e-3) for t in leads)
    assert round(begun.time / TICK_S) == 10 and begun.sound
    assert begun.status.min_distance_m == pytest.approx(begun.distance, abs=1e-12)
    assert begun.status.phase_elapsed_s == 0.0
    ended = world.run_until(lambda t: t.phase == "retreat")
    assert ended.ended_by == "caught" and not ended.sound


def test_a_lead_counts_only_for_a_protocol_whose_sound_starts_with_the_attack(alone) -> None:
    world = alone(replace(QUICK, protocol="backward", sound_lead_s=0.5))
    world.run_until(lambda t: t.attack == 1)
    assert world.ticks[-1].phase == "approach" and not world.ticks[-1].sound


def test_trace_turns_the_sound_off_once_the_speaker_is_due_at_the_reference_within_the_gap(
    alone,
) -> None:
    # The rule of protocols.trace_sound_ends, fed each approach tick's distance and the closing
    # speed over the last second (protocols.ClosingSpeed), from the approach's second tick (at
    # its first the speaker has just been placed): the sound is off from the first tick that
    # rule holds, on before it, and the attack goes on after it.
    world = alone(replace(QUICK, protocol="trace", trace_gap_s=1.0))
    world.run_until(lambda t: t.phase == "retreat")
    approach = [t for t in world.ticks if t.phase == "approach"]
    closing = ClosingSpeed()
    due = next(
        k
        for k, t in enumerate(approach[1:], start=1)
        if trace_sound_ends(t.distance, closing.update(t.time, t.distance), 1.0)
    )
    assert all(t.sound for t in approach[:due])
    assert not any(t.sound for t in approach[due:])
    assert approach[due].distance > TRACE_REFERENCE_M  # ended by the gap, not by arriving
    assert len(approach) > due + 5


def test_status_reports_the_attack_as_it_goes(alone) -> None:
    # Each field against what the test saw: the tone of the attack (tones cycle), the closest
    # distance of the attack (closing in by more than min_progress_m counts), the time in the
    # phase, the protocol and the attack's approach speed.
    config = replace(QUICK, tones_hz=(300.0, 450.0), protocol="trace", trace_gap_s=0.2)
    world = alone(config)
    world.run_until(lambda t: t.phase == "finished")
    phase_start = 0.0  # the wait begins at 0
    closest = math.inf
    for previous, tick in zip(world.ticks, world.ticks[1:]):
        status = tick.status
        if tick.phase != previous.phase:
            phase_start = tick.time
        if tick.phase == "approach" and previous.phase != "approach":
            closest = tick.distance
        elif tick.phase == "approach":
            closest = min(closest, tick.distance)
        assert status.phase_elapsed_s == pytest.approx(tick.time - phase_start, abs=1e-12)
        assert status.tone_hz == (450.0 if tick.attack == 2 else 300.0)
        assert status.protocol == "trace"
        if tick.attack == 0:
            assert status.min_distance_m == math.inf
            assert status.approach_speed_m_s == 0.0
            assert status.ended_by == "none"
        else:
            assert closest <= status.min_distance_m <= closest + config.min_progress_m
            assert status.approach_speed_m_s == config.approach_speed_m_s


def test_the_speaker_retreats_straight_away_from_the_tail_tip_at_the_retreat_speed(alone):
    # The robot turns when the attack ends (its heading now +x, the speaker behind it on -y):
    # the speaker backs away from the tail tip, not against the heading, at retreat_speed_m_s
    # (0.3 m/s: 0.0214 m a tick once its body follows), and pauses from the first tick it is
    # retreat_distance_m (0.7 m) away.
    world = alone()
    world.run_until(lambda t: t.phase == "retreat")
    world.heading = np.array([1.0, 0.0, 0.0])
    world.run_until(lambda t: t.phase == "pause")
    retreat = [t for t in world.ticks if t.phase == "retreat"]
    paused = world.ticks[-1]
    assert all(t.distance < QUICK.retreat_distance_m for t in retreat)
    assert paused.distance >= QUICK.retreat_distance_m
    # Body positions over the retreat's steady part: one straight line away from the tip.
    positions = np.array([t.position[:2] for t in retreat])[8:]
    steps = np.diff(positions, axis=0)
    assert np.linalg.norm(steps, axis=1).mean() == pytest.approx(0.3 * TICK_S, rel=0.05)
    away = positions[-1] - TIP[:2]
    assert away / np.linalg.norm(away) == pytest.approx([0.0, -1.0], abs=0.01)


@pytest.mark.parametrize(
    "heading, behind",
    [
        ((0.0, 2.0, 0.5), (0.0, -1.0)),  # not unit, not level: only its horizontal direction
        ((0.0, 0.0, 1.0), (-1.0, 0.0)),  # no horizontal part: taken as +x
        ((0.0, 1e-9, 0.0), (-1.0, 0.0)),  # a horizontal part of 1e-9 or less counts as none
    ],
)
def test_an_attack_starts_behind_the_tail_along_the_horizontal_heading(
    alone, heading, behind
) -> None:
    world = alone()
    world.heading = np.array(heading)
    start = world.run_until(lambda t: t.attack == 1)
    offset = QUICK.start_distance_m + QUICK.speaker_radius_m
    assert start.position[:2] == pytest.approx(TIP[:2] + np.array(behind) * offset, abs=1e-9)


def test_with_no_attacks_the_scenario_finishes_at_the_first_attack_time(alone) -> None:
    # first_attack_at_s exactly tick 3's time: waiting at ticks 1 and 2, finished from tick 3,
    # silent and without an attack throughout.
    world = alone(replace(QUICK, attacks=0, first_attack_at_s=FIRST_ATTACK_TICK * TICK_S))
    ticks = [world.step() for _ in range(6)]
    assert [t.phase for t in ticks] == ["waiting"] * 2 + ["finished"] * 4
    assert [t.status.phase_elapsed_s for t in ticks[2:4]] == pytest.approx([0.0, TICK_S])
    assert not any(t.sound or t.attack for t in ticks)


def test_each_attack_starts_unended_with_its_own_drawn_approach_speed(alone) -> None:
    # The approach speed is approach_speed_m_s x (1 + a uniform draw within +- the jitter),
    # one draw per attack (the start distance's jitter is 0, so it draws nothing); the last
    # attack's ending is cleared when the next one starts.
    config = replace(QUICK, approach_speed_jitter=0.3)
    world = alone(config, np.random.default_rng(4))
    world.run_until(lambda t: t.phase == "finished")
    draws = np.random.default_rng(4).uniform(-0.3, 0.3, size=2)
    for attack, draw in zip((1, 2), draws):
        approach = [t for t in world.ticks if t.attack == attack and t.phase == "approach"]
        expected = QUICK.approach_speed_m_s * (1.0 + draw)
        speeds = [t.status.approach_speed_m_s for t in approach]
        assert speeds == pytest.approx([expected] * len(speeds), rel=1e-12)
        assert {t.ended_by for t in approach} == {"none"}
    assert {t.ended_by for t in world.ticks if t.phase == "retreat"} == {"caught"}


def test_sound_duration_cuts_the_attack_s_sound_after_exactly_that_long(alone) -> None:
    # On from the attack's first tick (3) for exactly 5 ticks: off from tick 8, the attack
    # going on; and the speaker sounds at its sound_level.
    config = replace(QUICK, sound_duration_s=_exact_span(FIRST_ATTACK_TICK, 5), sound_level=0.5)
    world = alone(config)
    for _ in range(12):
        tick = world.step()
        if tick.sound:
            [source] = world.predator.sound_sources()
            assert source.level == 0.5 and source.frequency_hz == 300.0
            assert source.position == pytest.approx(tick.position, abs=1e-12)
        else:
            assert world.predator.sound_sources() == []
    assert [round(t.time / TICK_S) for t in world.ticks if t.sound] == [3, 4, 5, 6, 7]
    assert world.ticks[-1].phase == "approach"


def test_the_give_up_rule_ends_an_attack_that_no_longer_closes_in(alone) -> None:
    # give_up: at the stand-off in front of a still robot the speaker stops closing in and
    # gives up give_up_after_s later ("gave_up", where pursuit says "caught"); with
    # max_attack_s shorter than that, the attack ends by "timeout" at max_attack_s.
    world = alone(replace(QUICK, attack_end="give_up"))
    ended = world.run_until(lambda t: t.phase == "retreat")
    assert ended.ended_by == "gave_up"
    world = alone(replace(QUICK, attack_end="give_up", max_attack_s=1.0, give_up_after_s=5.0))
    ended = world.run_until(lambda t: t.phase == "retreat")
    begun = next(t for t in world.ticks if t.phase == "approach")
    assert ended.ended_by == "timeout"
    assert 1.0 - 1e-9 <= ended.time - begun.time <= 1.0 + TICK_S + 1e-9  # within a tick


def test_pursuit_lunges_at_the_retreat_speed_once_its_timeout_has_passed(alone) -> None:
    # A robot walking away at 0.12 m/s, a little slower than the approach (0.14): the gap
    # closes at ~0.02 m/s until pursuit_timeout_s (1 s), then at ~0.3 - 0.12 = 0.18 m/s.
    world = alone(replace(QUICK, pursuit_timeout_s=1.0, give_up_after_s=5.0))
    begun = world.run_until(lambda t: t.phase == "approach")

    def walk() -> None:
        world.tip = world.tip + HEADING * 0.12 * TICK_S

    ticks = [world.step(walk) for _ in range(28)]
    gaps = {t.time - begun.time: t.distance for t in ticks}

    def closing(after_s: float) -> float:
        window = [d for s, d in gaps.items() if after_s <= s < after_s + 0.5]
        return (window[0] - window[-1]) / ((len(window) - 1) * TICK_S)

    assert closing(0.4) == pytest.approx(0.02, abs=0.015)
    assert closing(1.4) == pytest.approx(0.18, rel=0.15)


def test_backward_keeps_the_retreat_distance_behind_a_walking_robot_while_it_sounds(alone):
    # In the pause the backward sound plays on; meanwhile the robot walks on at 0.1 m/s and
    # the speaker follows it (at up to retreat_speed_m_s), retreat_distance_m behind the tail.
    world = alone(replace(QUICK, protocol="backward", trace_gap_s=0.5))
    world.run_until(lambda t: t.phase == "pause")

    def walk() -> None:
        world.tip = world.tip + HEADING * 0.1 * TICK_S

    sounding = []
    while world.ticks[-1].phase == "pause":
        tick = world.step(walk)
        if tick.phase == "pause" and tick.sound:
            sounding.append(tick)
    assert len(sounding) > 14
    behind = [t.position[:2] - world.tip[:2] for t in sounding[7:]]
    for offset in behind:
        assert offset / np.linalg.norm(offset) == pytest.approx([0.0, -1.0], abs=0.02)
    assert [t.distance for t in sounding[7:]] == pytest.approx(
        [QUICK.retreat_distance_m] * len(sounding[7:]), abs=0.02
    )


#: A binary fraction: every tick time, and every sum and difference of them, is exact.
BINARY_TICK_S = 1.0 / 16.0


def test_on_exact_ticks_each_timed_rule_holds_at_the_very_tick_it_comes_due(alone) -> None:
    # "at least this long" rules, each seen at the tick its time comes and not one later:
    # backward's sound starts trace_gap_s after the attack and lasts as long as the approach;
    # the next attack waits pause_s after the sound (here it ends in the pause); with delay
    # (silent since the attack ended) the pause lasts exactly pause_s.
    config = replace(QUICK, protocol="backward", trace_gap_s=0.5, pause_s=0.75)
    world = alone(config, tick_s=BINARY_TICK_S)
    world.run_until(lambda t: t.phase == "finished")
    approaches = _phase_spans(world, "approach")
    sounds = _sounds(world)
    [(paused, _), _] = _phase_spans(world, "pause")
    assert len(approaches) == len(sounds) == 2
    for (begun, ended), (onset, offset) in zip(approaches, sounds):
        assert onset == ended + 0.5
        assert offset - onset == ended - begun
    assert paused < sounds[0][1]  # the premise: the sound ends in the pause
    assert approaches[1][0] == sounds[0][1] + 0.75

    world = alone(replace(QUICK, pause_s=0.75), tick_s=BINARY_TICK_S)
    world.run_until(lambda t: t.attack == 2)
    [(paused, resumed)] = _phase_spans(world, "pause")
    assert resumed == paused + 0.75


def test_a_retreat_ends_after_max_retreat_s_when_the_robot_keeps_up(alone) -> None:
    # The robot backs after the retreating speaker at its speed, so the gap never reaches
    # retreat_distance_m; the pause begins exactly MAX_RETREAT_S (10 s) into the retreat.
    world = alone(tick_s=BINARY_TICK_S)
    world.run_until(lambda t: t.phase == "retreat")
    begun = world.ticks[-1].time

    def follow() -> None:
        world.tip = world.tip - HEADING * QUICK.retreat_speed_m_s * BINARY_TICK_S

    while world.ticks[-1].phase == "retreat":
        world.step(follow)
    assert world.ticks[-1].phase == "pause"
    assert world.ticks[-1].time - begun == MAX_RETREAT_S
    assert max(t.distance for t in world.ticks if t.phase == "retreat") < QUICK.retreat_distance_m


def test_cs_only_keeps_its_speaker_outside_ir7_range_and_us_only_is_silent(alone) -> None:
    # cs_only: the speaker stops at CS_ONLY_STAND_OFF_M (IR7's range + 0.15 m), not at
    # stop_distance_m; us_only: no sound at all, and still a pause of pause_s between attacks.
    world = alone(replace(QUICK, protocol="cs_only"))
    world.run_until(lambda t: t.phase == "retreat")
    closest = min(t.distance for t in world.ticks)
    assert closest == pytest.approx(CS_ONLY_STAND_OFF_M, abs=0.01)
    world = alone(replace(QUICK, protocol="us_only", pause_s=0.75), tick_s=BINARY_TICK_S)
    world.run_until(lambda t: t.phase == "finished")
    [(paused, resumed)] = _phase_spans(world, "pause")[:1]
    assert resumed == paused + 0.75
    assert not any(t.sound for t in world.ticks)


def test_silence_before_any_sound_counts_from_the_start_of_the_run(alone) -> None:
    # us_only never sounds, so the quiet a pause waits for began at time 0: an attack and a
    # retreat over within half a second (a close start, caught after one still tick), then a
    # pause of exactly pause_s (measured: 0.4375 to 0.6875 s), before 1 s + pause_s.
    config = replace(
        QUICK,
        protocol="us_only",
        first_attack_at_s=0.0,
        start_distance_m=0.17,
        give_up_after_s=BINARY_TICK_S,
        retreat_distance_m=0.15,
        pause_s=0.25,
    )
    world = alone(config, tick_s=BINARY_TICK_S)
    world.run_until(lambda t: t.attack == 2)
    [(paused, resumed)] = _phase_spans(world, "pause")
    assert resumed < 1.0 + config.pause_s  # the premise: early in the run
    assert resumed == paused + config.pause_s
