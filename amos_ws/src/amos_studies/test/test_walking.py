"""The locomotion controller walking the simulated robot: tripod contacts, speeds, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from amos_common.robot import LEGS, SENSOR_INDEX, TRIPOD_A
from amos_cpg.motor import LocomotionController
from amos_sim_bridge.predator import ScenarioConfig
from amos_sim_bridge.simulation import AmosSimulation
from amos_studies.gait_check import measure_gait

#: A foot counts as on the ground at this normalised contact reading.
CONTACT_READING = 0.1


@pytest.fixture(scope="module")
def normal_walk() -> np.ndarray:
    """Foot-contact readings (ticks x 6) of the escape controller walking at v = 0."""
    controller = LocomotionController(profile="escape")
    sim = AmosSimulation(scenario=None)
    contacts = []
    try:
        for tick in range(round(8.0 * sim.config.rate_hz)):
            sim.apply_command(controller.step(0.0))
            sim.step()
            if tick >= 2 * sim.config.rate_hz:
                values = sim.sensors().values
                contacts.append(values[SENSOR_INDEX["FC1"] : SENSOR_INDEX["FC6"] + 1])
    finally:
        sim.close()
    return np.array(contacts)


def test_foot_contacts_alternate_between_the_two_tripods(normal_walk: np.ndarray) -> None:
    down = normal_walk > CONTACT_READING
    tripod_a = np.array([leg in TRIPOD_A for leg in LEGS])
    a_only = np.all(down[:, tripod_a], axis=1) & ~np.any(down[:, ~tripod_a], axis=1)
    b_only = np.all(down[:, ~tripod_a], axis=1) & ~np.any(down[:, tripod_a], axis=1)
    assert a_only.mean() > 0.15 and b_only.mean() > 0.15
    # Switches between the two tripods, about twice per CPG cycle (0.66 Hz over 6 s).
    support = np.where(a_only, 1, np.where(b_only, -1, 0))
    phases = support[support != 0]
    switches = np.count_nonzero(np.diff(phases))
    assert 4 <= switches <= 12
    within = np.corrcoef(normal_walk[:, tripod_a].T)
    across = np.corrcoef(normal_walk[:, tripod_a].T, normal_walk[:, ~tripod_a].T)[:3, 3:]
    assert within[np.triu_indices(3, 1)].mean() > 0.3
    assert across.mean() < -0.3


def test_escape_walking_is_more_than_twice_as_fast_as_normal_walking() -> None:
    normal = measure_gait(0.0, duration_s=6.0, settle_s=2.0)
    fast = measure_gait(1.0, duration_s=6.0, settle_s=2.0)
    assert not normal.fell and not fast.fell
    assert fast.speed_m_s > 2.0 * normal.speed_m_s
    assert 0.13 <= fast.speed_m_s <= 0.22, "near the paper's 17 cm/s"
    for gait in (normal, fast):
        assert abs(gait.drift_m_per_m) < 0.15
        assert abs(gait.yaw_deg_per_m) < 15.0


def _trajectory(seed: int) -> tuple[np.ndarray, np.ndarray]:
    scenario = ScenarioConfig(first_attack_at_s=0.5, start_distance_m=0.5)
    sim = AmosSimulation(scenario=scenario, seed=seed)
    controller = LocomotionController(profile="escape")
    poses, readings = [], []
    try:
        for _ in range(70):
            sim.apply_command(controller.step(0.5))
            sim.step()
            position, orientation = sim.body_pose()
            poses.append(np.concatenate([position, orientation, sim.joint_states()[0]]))
            readings.append(np.append(sim.sensors().values, sim.predator_distance()))
    finally:
        sim.close()
    return np.array(poses), np.array(readings)


def test_two_runs_with_the_same_seed_give_the_identical_trajectory() -> None:
    poses_1, readings_1 = _trajectory(seed=7)
    poses_2, readings_2 = _trajectory(seed=7)
    assert np.array_equal(poses_1, poses_2)
    assert np.array_equal(readings_1, readings_2)
    # The seed drives the sensor noise only: the physics is the same, the noise is not.
    poses_3, readings_3 = _trajectory(seed=8)
    assert np.array_equal(poses_1, poses_3)
    assert not np.array_equal(readings_1[:, SENSOR_INDEX["AW"]], readings_3[:, SENSOR_INDEX["AW"]])
