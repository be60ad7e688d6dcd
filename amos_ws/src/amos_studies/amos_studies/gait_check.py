"""Measure the gait the locomotion controller produces on the simulated robot.

``python -m amos_studies.gait_check`` walks the robot (no predator) with
``amos_cpg.motor.LocomotionController(profile="escape")`` at a fixed learner output v for each
v in {0, 0.35, 0.7, 1} and prints forward speed, lateral drift and yaw per metre walked, foot
slip, body height, whether it fell, and the simulation's cost per tick.

Definitions (all over the measuring window, after ``settle_s`` of walking):

- speed: displacement of the front body part along its initial heading / time (m/s);
- drift: sideways displacement per metre walked (m/m, positive = to the left);
- yaw: heading change per metre walked (deg/m, positive = turning left);
- slip: mean horizontal speed (m/s) of the feet that carry load (normal force above
  ``SLIP_CONTACT_N``), sampled at the end of each tick; ``slip_ratio`` = slip / speed;
- fell: the upside-down detector fired, or the body dropped below ``FALL_HEIGHT_M``, or it
  tilted more than ``FALL_TILT_DEG``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from amos_common.robot import SENSOR_INDEX
from amos_cpg.motor import GaitParams, LocomotionController
from amos_description.geometry import yaw_of
from amos_sim_bridge.simulation import AmosSimulation, SimConfig

from amos_studies.closed_loop import ClosedLoop, window_ticks

#: The learner outputs the check walks at.
DEFAULT_VS: tuple[float, ...] = (0.0, 0.35, 0.7, 1.0)
DEFAULT_SETTLE_S = 4.0
DEFAULT_DURATION_S = 12.0
#: A foot counts as loaded (for slip) above this normal force.
SLIP_CONTACT_N = 2.0
FALL_HEIGHT_M = 0.06
FALL_TILT_DEG = 45.0


@dataclass(frozen=True)
class GaitMeasurement:
    v: float
    speed_m_s: float
    distance_m: float
    drift_m_per_m: float
    yaw_deg_per_m: float
    slip_m_s: float
    slip_ratio: float
    mean_height_m: float
    min_height_m: float
    #: Standard deviation of the body height: bouncing.
    height_std_m: float
    fell: bool
    ms_per_tick: float

    def row(self) -> str:
        return (
            f"{self.v:5.2f} {self.speed_m_s:8.4f} {self.drift_m_per_m:+8.3f} "
            f"{self.yaw_deg_per_m:+8.2f} {self.slip_m_s:8.4f} {self.slip_ratio:6.2f} "
            f"{self.mean_height_m:7.4f} {self.min_height_m:7.4f} {self.height_std_m:7.4f} "
            f"{self.fell!s:>5} "
            f"{self.ms_per_tick:6.2f}"
        )


HEADER = "    v  speed,m/s drift,m/m yaw,°/m slip,m/s slip/v h_mean  h_min   h_std   fell  ms/tick"


def measure_gait(
    v: float,
    duration_s: float = DEFAULT_DURATION_S,
    settle_s: float = DEFAULT_SETTLE_S,
    gait: GaitParams | None = None,
    config: SimConfig | None = None,
    seed: int = 0,
    profile: str = "escape",
) -> GaitMeasurement:
    """Walk at learner output ``v`` for ``settle_s + duration_s`` and measure the window.

    ``gait`` defaults to ``GaitParams()``.
    """
    config = config or SimConfig()
    settle_ticks, ticks = window_ticks(config.rate_hz, settle_s, duration_s)
    controller = LocomotionController(profile=profile, gait=gait or GaitParams())
    with ClosedLoop(AmosSimulation(config, scenario=None, seed=seed), controller) as loop:
        loop.run(v, settle_ticks)
        return _measure_window(loop, v, ticks, duration_s)


def _measure_window(loop: ClosedLoop, v: float, ticks: int, duration_s: float) -> GaitMeasurement:
    """Walk ``ticks`` more ticks at ``v`` and measure them (module docstring)."""
    sim = loop.sim
    start, orientation = sim.body_pose()
    yaw0 = yaw_of(orientation)
    heading = np.array([math.cos(yaw0), math.sin(yaw0)])
    left = np.array([-heading[1], heading[0]])
    heights, slips = [], []
    fell = False
    wall = time.perf_counter()
    for _ in loop.walk(v, ticks):
        position, orientation = sim.body_pose()
        heights.append(position[2])
        fell |= has_fallen(sim)
        slips.extend(foot_slips(sim))
    ms_per_tick = (time.perf_counter() - wall) * 1000.0 / ticks
    end, orientation = sim.body_pose()
    offset = (end - start)[:2]
    forward = float(offset @ heading)
    sideways = float(offset @ left)
    yaw_change = math.degrees(wrap_angle(yaw_of(orientation) - yaw0))
    speed = forward / duration_s
    per_metre = abs(forward) if abs(forward) > 1e-6 else math.nan
    slip = float(np.mean(slips)) if slips else 0.0
    return GaitMeasurement(
        v=v,
        speed_m_s=speed,
        distance_m=forward,
        drift_m_per_m=sideways / per_metre,
        yaw_deg_per_m=yaw_change / per_metre,
        slip_m_s=slip,
        slip_ratio=slip / speed if speed > 1e-6 else math.inf,
        mean_height_m=float(np.mean(heights)),
        min_height_m=float(np.min(heights)),
        height_std_m=float(np.std(heights)),
        fell=fell,
        ms_per_tick=ms_per_tick,
    )


def has_fallen(sim: AmosSimulation) -> bool:
    """The upside-down detector fired, the body dropped below ``FALL_HEIGHT_M`` or it tilted
    more than ``FALL_TILT_DEG`` (at the end of the last tick)."""
    position, orientation = sim.body_pose()
    tilt = math.degrees(math.acos(float(np.clip(_up_z(orientation), -1, 1))))
    upside_down = sim.sensors().values[SENSOR_INDEX["UD"]] > 0.5
    return bool(upside_down or position[2] < FALL_HEIGHT_M or tilt > FALL_TILT_DEG)


def foot_slips(sim: AmosSimulation) -> list[float]:
    """Horizontal speeds (m/s) of the feet that carry load (> ``SLIP_CONTACT_N``) now."""
    loaded = sim.foot_contact_forces() > SLIP_CONTACT_N
    if not np.any(loaded):
        return []
    _, velocities = sim.foot_states()
    return [float(s) for s in np.linalg.norm(velocities[loaded, :2], axis=1)]


def _up_z(quaternion: np.ndarray) -> float:
    x, y, _, _ = quaternion
    return 1 - 2 * (x * x + y * y)


def wrap_angle(angle: float) -> float:
    """``angle`` (rad) wrapped into [−π, π)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def gait_table(
    vs: Sequence[float] = DEFAULT_VS,
    duration_s: float = DEFAULT_DURATION_S,
    settle_s: float = DEFAULT_SETTLE_S,
    gait: GaitParams | None = None,
    seed: int = 0,
) -> list[GaitMeasurement]:
    return [measure_gait(v, duration_s, settle_s, gait=gait, seed=seed) for v in vs]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--v", type=float, nargs="+", default=list(DEFAULT_VS))
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, help="s measured")
    parser.add_argument("--settle", type=float, default=DEFAULT_SETTLE_S, help="s before")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rows = gait_table(args.v, args.duration, args.settle, seed=args.seed)
    print(HEADER)
    for row in rows:
        print(row.row())
    by_v = {row.v: row for row in rows}
    if 0.0 in by_v and 1.0 in by_v and by_v[0.0].speed_m_s > 0:
        print(f"fast/normal = {by_v[1.0].speed_m_s / by_v[0.0].speed_m_s:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
