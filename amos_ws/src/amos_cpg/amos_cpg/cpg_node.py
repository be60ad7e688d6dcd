"""cpg_node: the learner output v in, the 20 joint position commands out, once per tick.

Each command is stamped with the simulated time of the tick it answers (the newest /clock,
amos_common.tick_clock), so that the bridge in lockstep steps only on the answer to its current
tick; without a /clock (no simulation) the stamp is the node's clock.
"""

from __future__ import annotations

import math
from typing import Any

from amos_common.diagnostics import DiagnosticsPublisher, EventCounts, Report, counts_report
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import DEFAULT_NAMESPACE, V_LIMIT, WARN_THROTTLE_S, NodeNames, Topics
from amos_common.parameters import ParamSpec, ValidatedParameters, config_of, specs_of
from amos_common.qos import TICK_QOS
from amos_common.robot import JOINT_NAMES
from amos_common.tick_clock import tick_clock
from amos_common.validation import checked_value
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32

from amos_cpg.cpg import DEFAULT_PROFILE, PROFILES
from amos_cpg.motor import INPUT_NAMES, GaitParams, LocomotionController
from amos_cpg.patterns import DEFAULT_PATTERN, PATTERNS

_OBSTACLE_SIDES = ("obstacle_left", "obstacle_right")

PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "profile",
        DEFAULT_PROFILE,
        "locomotion profile: escape (the paper's described behaviour) or paper (as printed)",
        choices=PROFILES,
    ),
    ParamSpec(
        "pattern",
        DEFAULT_PATTERN,
        "walking pattern: a setting of I1..I5 whose stride v sets (docs/locomotion.md)",
        choices=PATTERNS,
    ),
    ParamSpec(
        "reactive",
        False,
        "obstacle avoidance: preprocess/obstacle_left and _right turn or step the pattern away "
        "from obstacles (each tick then waits for them as well as for v)",
    ),
    *(
        ParamSpec(
            name,
            math.nan,
            f"override of input {name.upper()}; .nan = set by the pattern and v (an override "
            "wins over the pattern and the reactive avoidance)",
            minimum=-1.0,
            maximum=1.0,
            nan_means_unset=True,
        )
        for name in INPUT_NAMES
    ),
    *specs_of(GaitParams, "gait"),
)


class CpgNode(Node):
    """SO(2) CPG, phase switching network, velocity regulating networks and motor neurons."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.CPG, **node_options)
        self._controller = LocomotionController()
        self._v = 0.0
        # The obstacle neurons' outputs held (o_L, o_R), and this tick's inputs so far.
        self._obstacles = (0.0, 0.0)
        self._pending: dict[str, float] = {}
        self._reactive = False
        # One logger per input, so that one faulty input's throttled warning never hides another's.
        self._input_loggers = input_loggers(self, ("v", *_OBSTACLE_SIDES))
        self.params = ValidatedParameters(self, PARAMETERS, check=self._check, apply=self._apply)
        self._apply(self.params.values)
        # Created before the input subscriptions: a waitset executor that finds a tick's /clock
        # and its v ready together takes the clock first.
        self._tick_clock = tick_clock(self)
        self._pub = self.create_publisher(JointState, Topics.JOINT_COMMANDS, TICK_QOS)
        self.create_subscription(Float32, Topics.V, self._on_v, TICK_QOS)
        for side, topic in zip(_OBSTACLE_SIDES, (Topics.OBSTACLE_LEFT, Topics.OBSTACLE_RIGHT)):
            self.create_subscription(
                Float32, topic, lambda m, side=side: self._on_obstacle(side, m), TICK_QOS
            )
        self._events = EventCounts()
        self._diagnostics = DiagnosticsPublisher(self, self._report)
        self.get_logger().info(
            f"profile {self._controller.profile}, pattern {self._controller.pattern}, reactive "
            f"{self._reactive}; {Topics.V} -> {Topics.JOINT_COMMANDS}"
        )

    def _check(self, values: dict[str, Any]) -> None:
        """Refuse (ValueError) gait parameters the motor neurons cannot use."""
        config_of(GaitParams, values, "gait")

    def _apply(self, values: dict[str, Any]) -> None:
        self._controller.gait = config_of(GaitParams, values, "gait")
        self._controller.overrides = {
            name: values[name] for name in INPUT_NAMES if not math.isnan(values[name])
        }
        self._controller.profile = values["profile"]
        self._controller.pattern = values["pattern"]
        if values["reactive"] != self._reactive:
            self._pending = {}
        self._reactive = values["reactive"]

    def _on_v(self, message: Float32) -> None:
        try:
            self._v = checked_value(message.data, -V_LIMIT, V_LIMIT)
        except ValueError as error:
            self._events.add("v_refused")
            self._input_loggers["v"].warning(
                f"v refused ({error}); holding {self._v:g}", throttle_duration_sec=WARN_THROTTLE_S
            )
        if not self._reactive:
            self._step(self._v, None)
            return
        if "v" in self._pending:
            # A second v before this tick's obstacle outputs: they are not coming. Step the
            # waiting tick with the held ones rather than stall the loop.
            self.get_logger().warning(
                "reactive: no preprocess/obstacle_left and _right for this tick; using the "
                "last ones (is preprocess_node getting sensors/raw?)",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
            waiting_v = self._pending["v"]
            self._pending = {}
            self._step(waiting_v, self._obstacles)
        self._offer("v", self._v)

    def _on_obstacle(self, side: str, message: Float32) -> None:
        index = _OBSTACLE_SIDES.index(side)
        try:
            value = checked_value(message.data, 0.0, 1.0)
            self._obstacles = tuple(
                value if i == index else held for i, held in enumerate(self._obstacles)
            )
        except ValueError as error:
            self._events.add(f"{side}_refused")
            self._input_loggers[side].warning(
                f"{side} refused ({error}); holding {self._obstacles[index]:g}",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
        if self._reactive:
            self._offer(side, self._obstacles[index])

    def _offer(self, name: str, value: float) -> None:
        """This tick's inputs: step once v and both obstacle outputs have arrived."""
        self._pending[name] = value
        if len(self._pending) == 1 + len(_OBSTACLE_SIDES):
            v = self._pending["v"]
            self._pending = {}
            self._step(v, self._obstacles)

    def _step(self, v: float, obstacles: tuple[float, float] | None) -> None:
        positions = self._controller.step(v, obstacles)
        command = JointState()
        tick = self._tick_clock.stamp
        command.header.stamp = tick if tick is not None else self.get_clock().now().to_msg()
        command.name = list(JOINT_NAMES)
        command.position = [float(p) for p in positions]
        self._pub.publish(command)

    def _report(self) -> Report:
        report = Report(
            values={
                "profile": self._controller.profile,
                "pattern": self._controller.pattern,
                "reactive": self._reactive,
                "v": self._v,
            }
        )
        return counts_report(self._events.take_window(), self._events.total, report)


def main(args: list[str] | None = None) -> int:
    return run_node(CpgNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
