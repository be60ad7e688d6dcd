"""ClosedLoop: the one offline "command the controller, step the simulator" loop."""

from __future__ import annotations

import numpy as np
import pytest
from amos_cpg.motor import LocomotionController
from amos_sim_bridge.simulation import AmosSimulation, SimConfig
from amos_studies.closed_loop import ClosedLoop, window_ticks


def _sim() -> AmosSimulation:
    return AmosSimulation(SimConfig(), scenario=None, seed=3)


def test_a_tick_is_the_command_then_the_step() -> None:
    by_hand_sim, controller = _sim(), LocomotionController()
    with by_hand_sim:
        for _ in range(20):
            by_hand_sim.apply_command(controller.step(0.5))
            by_hand_sim.step()
        expected = by_hand_sim.body_pose()
    with ClosedLoop(_sim(), LocomotionController()) as loop:
        loop.run(0.5, 5)
        assert list(loop.walk(0.5, 15)) == list(range(15))
        position, orientation = loop.sim.body_pose()
    assert np.array_equal(position, expected[0])
    assert np.array_equal(orientation, expected[1])


def test_obstacles_reach_the_controller() -> None:
    seen = []

    class Recording(LocomotionController):
        def step(self, v: float, obstacles: tuple[float, float] | None = None) -> np.ndarray:
            seen.append((v, obstacles))
            return super().step(v, obstacles)

    with ClosedLoop(_sim(), Recording()) as loop:
        loop.tick(0.25, (0.5, 0.0))
        loop.tick(1.0)
    assert seen == [(0.25, (0.5, 0.0)), (1.0, None)]


def test_leaving_the_block_closes_the_simulation() -> None:
    sim = _sim()
    with ClosedLoop(sim, LocomotionController()):
        pass
    assert sim._client is None


def test_window_ticks() -> None:
    assert window_ticks(14.0, 4.0, 12.0) == (56, 168)
    assert window_ticks(14.0, 0.0, 1.0) == (0, 14)
    for settle_s, duration_s in ((0.0, 0.0), (-1.0, 1.0)):
        with pytest.raises(ValueError, match="duration_s > 0"):
            window_ticks(14.0, settle_s, duration_s)
