"""Every walking pattern through the topics: cpg_node's ``pattern`` set at run time (as
``ros2 param set`` does), the simulated robot in lockstep, its motion read from ``sim/odom``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.names import Topics
from amos_common.robot import JOINT_NAMES
from amos_cpg.cpg_node import CpgNode
from amos_cpg.patterns import PATTERNS
from amos_description.geometry import rotation_matrix, yaw_of
from amos_description.robot_table import ROBOT
from amos_testing import VAnswerer, set_parameter, start_bridge
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.graph

RATE_HZ = 14
SETTLE_TICKS = 2 * RATE_HZ
MEASURE_TICKS = 4 * RATE_HZ
#: sim/odom gives the front body part; the robot turns about its middle, near the middle legs.
MIDDLE_BEHIND_BASE_M = -ROBOT.leg_x_m[1]


def _motion(odom: list[Odometry]) -> tuple[float, float, float]:
    """Mean body-frame velocity (vx, vy) of the robot's middle and yaw rate (deg/s)."""
    vx = vy = turned = 0.0
    previous = None
    for message in odom:
        p, q = message.pose.pose.position, message.pose.pose.orientation
        quaternion = (q.x, q.y, q.z, q.w)
        middle = np.array([p.x, p.y, p.z]) - rotation_matrix(quaternion)[:, 0] * (
            MIDDLE_BEHIND_BASE_M
        )
        yaw = yaw_of(quaternion)
        if previous is not None:
            (dx, dy), heading = middle[:2] - previous[0][:2], previous[1]
            vx += math.cos(heading) * dx + math.sin(heading) * dy
            vy += -math.sin(heading) * dx + math.cos(heading) * dy
            turned += (yaw - heading + math.pi) % (2 * math.pi) - math.pi
        previous = (middle, yaw)
    seconds = (len(odom) - 1) / RATE_HZ
    return vx / seconds, vy / seconds, math.degrees(turned) / seconds


# Expected at v = 1 (docs/gaits.md measures vx 0.17 forward, vy 0.11 sideways, 44 °/s turning on
# the spot, 13 °/s in curves): the sign of each motion, and that the others stay small.
# (vx range, vy range, yaw-rate range), m/s and deg/s.
FAST = 0.08
EXPECTED = {
    "forward": ((FAST, 1), (-0.03, 0.03), (-5, 5)),
    "backward": ((-1, -FAST), (-0.03, 0.03), (-5, 5)),
    "turn_left": ((-0.04, 0.04), (-0.04, 0.04), (20, 90)),
    "turn_right": ((-0.04, 0.04), (-0.04, 0.04), (-90, -20)),
    "curve_left": ((0.05, 1), (-1, 1), (5, 30)),
    "curve_right": ((0.05, 1), (-1, 1), (-30, -5)),
    "sideways_left": ((-0.03, 0.03), (0.06, 1), (-5, 5)),
    "sideways_right": ((-0.03, 0.03), (-1, -0.06), (-5, 5)),
    "diagonal_forward_left": ((FAST, 1), (0.04, 1), (-8, 8)),
    "diagonal_forward_right": ((FAST, 1), (-1, -0.04), (-8, 8)),
    "step_on_spot": ((-0.02, 0.02), (-0.02, 0.02), (-3, 3)),
    "reflex": ((-0.02, 0.02), (-0.02, 0.02), (-3, 3)),
}


def test_every_pattern_set_at_run_time_moves_the_robot_its_way(graph) -> None:
    start_bridge(graph)
    graph.add(CpgNode)
    probe = graph.probe()
    odom = probe.record(Topics.ODOM, Odometry)
    states = probe.record(Topics.JOINT_STATES, JointState)
    VAnswerer(probe, v=1.0)
    ctr = [JOINT_NAMES.index(f"C{leg}") for leg in ("R1", "L1", "R2", "L2", "R3", "L3")]
    measured = {}
    for pattern in PATTERNS:  # reflex last: it lowers the body onto its belly
        assert set_parameter(graph, "cpg_node", "pattern", pattern).successful
        start = len(odom)
        end = start + SETTLE_TICKS + MEASURE_TICKS
        graph.spin_until(lambda end=end: len(odom) >= end, 120)
        window = slice(start + SETTLE_TICKS, end)
        measured[pattern] = _motion(odom[window])
        lifts = np.array([np.array(s.position)[ctr] for s in states[window]])
        if pattern == "reflex":  # the protective posture: every leg lifted, nothing moves
            assert np.ptp(lifts, axis=0).max() < 0.02, pattern
            assert lifts.min() > 0.2
        else:  # every leg steps
            assert np.ptp(lifts, axis=0).min() > 0.15, pattern
    for pattern, (vx, vy, yaw) in measured.items():
        (vx_lo, vx_hi), (vy_lo, vy_hi), (yaw_lo, yaw_hi) = EXPECTED[pattern]
        assert vx_lo <= vx <= vx_hi and vy_lo <= vy <= vy_hi and yaw_lo <= yaw <= yaw_hi, (
            pattern,
            measured[pattern],
        )


def test_an_unknown_pattern_is_refused_with_the_valid_names(graph) -> None:
    node = graph.add(CpgNode)
    graph.probe()
    result = set_parameter(graph, "cpg_node", "pattern", "moonwalk")
    assert not result.successful
    assert all(name in result.reason for name in PATTERNS)
    assert node.get_parameter("pattern").value == "forward"
    assert set_parameter(graph, "cpg_node", "pattern", "sideways_left").successful
