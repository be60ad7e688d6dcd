"""The locomotion controller walking the simulated robot into the arena's walls (reactive off)."""

from __future__ import annotations

import math

from amos_cpg.motor import LocomotionController
from amos_sim_bridge.simulation import AmosSimulation


def test_a_walking_robot_touches_the_wall_ahead_and_the_distance_says_so():
    """Reactive off: forward at v = 1 from the centre reaches a wall or a box (seed 0) within
    the time it takes to walk the 2 m to the wall, and the distance then reads contact."""
    controller = LocomotionController()
    with AmosSimulation(scenario=None, world="arena", seed=0) as sim:
        closest = math.inf
        for _ in range(round(20 * sim.config.rate_hz)):
            sim.apply_command(controller.step(1.0))
            sim.step()
            closest = min(closest, sim.obstacle_distance())
        assert closest <= 0.002
        assert sim.world_contacts() > 0
