"""The offline closed loop: the locomotion controller and the simulated robot alternating in this
one process, without ROS, in the order of the node graph's lockstep (the controller answers the
last tick's sensors, the simulation steps on that command).

It lives here, not in either package, because the simulator (``amos_sim_bridge``) must not import
the controller (``amos_cpg``), nor the controller the simulator. The gait check, the gait table,
the arena and the lockstep benchmark walk the robot through it.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from amos_cpg.motor import LocomotionController
    from amos_sim_bridge.simulation import AmosSimulation


class ClosedLoop:
    """``controller`` commands ``sim``, one control tick at a time.

    A context manager: leaving the ``with`` block closes the simulation.
    """

    def __init__(self, sim: AmosSimulation, controller: LocomotionController) -> None:
        self.sim = sim
        self.controller = controller

    def tick(self, v: float, obstacles: tuple[float, float] | None = None) -> None:
        """One tick: the controller's command at learner output ``v`` (with the obstacle
        neurons' ``obstacles``, None: avoidance off), then one simulation step."""
        self.sim.apply_command(self.controller.step(v, obstacles))
        self.sim.step()

    def run(self, v: float, ticks: int) -> None:
        """``ticks`` ticks at ``v`` (settling, warming up)."""
        for _ in range(ticks):
            self.tick(v)

    def walk(self, v: float, ticks: int) -> Iterator[int]:
        """``ticks`` ticks at ``v``, yielding the tick's index after each, for the caller to
        measure the robot there."""
        for index in range(ticks):
            self.tick(v)
            yield index

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> ClosedLoop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def window_ticks(rate_hz: float, settle_s: float, duration_s: float) -> tuple[int, int]:
    """The ticks of settling and of measuring in a walk of ``settle_s`` then ``duration_s``
    at ``rate_hz``; ValueError unless ``duration_s > 0`` and ``settle_s >= 0``."""
    if duration_s <= 0 or settle_s < 0:
        raise ValueError(f"need duration_s > 0 and settle_s >= 0, got {duration_s}, {settle_s}")
    return round(settle_s * rate_hz), round(duration_s * rate_hz)
