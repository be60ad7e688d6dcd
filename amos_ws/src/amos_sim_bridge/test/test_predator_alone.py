"""The predator on its own (amos_sim_bridge.predator.Predator): a Bullet world with the speaker
and nothing else, and a tail tip the test moves, so that the scenario's rules are seen without a
robot in the way: where the speaker waits, its size and colour, the generator its jitters draw
from, its speeds, and the sounds of the pause protocols (backward, unpaired). Expected values are
the module docstring's and the fields' descriptions, worked by hand; timings within a tick
(each rule is checked once a tick, at 14 Hz)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pybullet
import pytest
from amos_sim_bridge.predator import HOVER_M, Predator, ScenarioConfig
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
    phase: str
    attack: int
    sound: bool
    distance: float
    ended_by: str


class Alone:
    """The speaker in an empty world; ``tip`` (the robot's tail tip) may be moved between ticks."""

    def __init__(self, config: ScenarioConfig, rng: np.random.Generator | None = None) -> None:
        self.client = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self.client.setPhysicsEngineParameter(fixedTimeStep=TICK_S / SUBSTEPS, numSubSteps=1)
        self.client.setGravity(0.0, 0.0, -9.81)
        self.tip = TIP.copy()
        self.predator = Predator(self.client, config, self.tip, HEADING, TICK_S, rng=rng)
        self.ticks: list[Tick] = []

    def step(self) -> Tick:
        for _ in range(SUBSTEPS):
            self.client.stepSimulation()
        time = (len(self.ticks) + 1) * TICK_S
        self.predator.update(time, self.tip, HEADING)
        status = self.predator.status(time)
        tick = Tick(
            time,
            status.phase,
            status.attack,
            status.sound_on,
            self.predator.distance(self.tip),
            status.ended_by,
        )
        self.ticks.append(tick)
        return tick

    def run_until(self, done, seconds: float = 60.0) -> Tick:
        for _ in range(round(seconds / TICK_S)):
            tick = self.step()
            if done(tick):
                return tick
        raise AssertionError(f"not within {seconds} s; the last tick: {self.ticks[-1]}")

    def first(self, condition) -> Tick:
        return next(t for t in self.ticks if condition(t))

    def close(self) -> None:
        self.client.disconnect()


@pytest.fixture
def alone():
    made: list[Alone] = []

    def make(config: ScenarioConfig = QUICK, rng: np.random.Generator | None = None) -> Alone:
        made.append(Alone(config, rng))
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
