"""The predator scenario around a robot that stands still, recorded tick by tick from the pure
simulation (no ROS): what the scenario and protocol tests of amos_sim_bridge read."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
from amos_sim_bridge.predator import ScenarioConfig
from amos_sim_bridge.simulation import AmosSimulation


def shared_unless_mutating(fixture_name: str, config: object) -> str:
    """A fixture scope: one recording for the module's tests, but one per test under mutmut
    (which sets MUTANT_UNDER_TEST). mutmut credits the calls made while a fixture is set up to
    the first test that asks for it and runs only that test against their mutants; per test,
    every test that reads the recording is run against them (docs/testing.md)."""
    return "function" if os.environ.get("MUTANT_UNDER_TEST") else "module"


@dataclass
class Timeline:
    time: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    attack: list[int] = field(default_factory=list)
    sound: list[bool] = field(default_factory=list)
    tone: list[float] = field(default_factory=list)
    distance: list[float] = field(default_factory=list)
    ir7: list[float] = field(default_factory=list)
    aw: list[float] = field(default_factory=list)
    ended_by: list[str] = field(default_factory=list)
    approach_speed: list[float] = field(default_factory=list)
    base: list[np.ndarray] = field(default_factory=list)
    #: Ticks recorded with the scenario finished.
    finished_steps: int = 0

    def array(self, name: str) -> np.ndarray:
        return np.asarray(getattr(self, name))

    def where(self, phase: str, attack: int) -> np.ndarray:
        return (self.array("phase") == phase) & (self.array("attack") == attack)

    def first(self, mask: np.ndarray) -> float:
        return float(self.array("time")[np.flatnonzero(mask)[0]])

    def last(self, mask: np.ndarray) -> float:
        return float(self.array("time")[np.flatnonzero(mask)[-1]])


def record(
    scenario: ScenarioConfig, seconds: float, seed: int = 1, after_finish: int = 0
) -> Timeline:
    """Step a simulation of ``scenario`` for at most ``seconds``, or until ``after_finish``
    ticks after the first tick with the scenario finished."""
    sim = AmosSimulation(scenario=scenario, seed=seed)
    line = Timeline()
    try:
        for _ in range(round(seconds * sim.config.rate_hz)):
            sim.step()
            status = sim.scenario_status()
            reading = sim.sensors()
            line.time.append(sim.time)
            line.phase.append(status.phase)
            line.attack.append(status.attack)
            line.sound.append(status.sound_on)
            line.tone.append(status.tone_hz)
            line.distance.append(sim.predator_distance())
            line.ir7.append(reading.ir7)
            line.aw.append(reading.aw)
            line.ended_by.append(status.ended_by)
            line.approach_speed.append(status.approach_speed_m_s)
            line.base.append(sim.body_pose()[0])
            if status.finished:
                line.finished_steps += 1
                if line.finished_steps > after_finish:
                    break
    finally:
        sim.close()
    return line
