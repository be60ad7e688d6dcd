"""sim_bridge_node: the simulated AMOS. Owns the tick; publishes the sensors, takes joint commands.

Modes (read-only after start):
- ``realtime``: a wall-clock timer ticks at ``rate_hz``; the newest command is applied each tick.
- ``lockstep``: as fast as the graph answers. The sensors of tick k are published, then the
  simulation waits for the joint command that answers them, the first one stamped with tick k's
  simulated time (cpg_node stamps each command with the tick it answers), before stepping to
  tick k+1; a command stamped otherwise (stale, stray, unstamped) is dropped with a throttled
  warning, neither applied nor taken as the answer. After ``lockstep_timeout_s`` it steps anyway
  with the held command and logs it. Results therefore do not depend on the machine's speed.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from amos_common.diagnostics import (
    WARN,
    DiagnosticsPublisher,
    EventCounts,
    Report,
    counts_report,
)
from amos_common.joint_command import CommandRefusedError, checked_command
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import (
    DEFAULT_NAMESPACE,
    SCENARIO_FIELDS,
    SCENARIO_LABEL,
    TICK_RATE_HZ,
    WARN_THROTTLE_S,
    Frames,
    NodeNames,
    Topics,
    encode_scenario,
)
from amos_common.parameters import ParamSpec, ValidatedParameters, config_of, specs_of
from amos_common.qos import TF_QOS, TICK_QOS
from amos_common.robot import JOINT_NAMES, SENSOR_LABELS
from amos_description.frames import odometry_transform, twist_in_child_frame, with_prefix
from amos_description.robot_model import SPRING_JOINT_NAMES
from amos_description.tf_message import tf_message
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray, MultiArrayDimension
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from amos_sim_bridge.simulation import AmosSimulation, ScenarioConfig, SimConfig
from amos_sim_bridge.world import DEFAULT_WORLD, WORLDS

MODES = ("realtime", "lockstep")
#: How often the lockstep watchdog and the start-up check run (wall clock).
WATCHDOG_PERIOD_S = 0.02


PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec("mode", "realtime", "how the tick is driven", choices=MODES, read_only=True),
    ParamSpec(
        "rate_hz",
        TICK_RATE_HZ,
        "control tick rate",
        unit="Hz",
        minimum=0.5,
        maximum=200.0,
        read_only=True,
    ),
    ParamSpec(
        "physics_hz",
        SimConfig().physics_hz,
        "physics step rate",
        unit="Hz",
        minimum=200.0,
        maximum=2000.0,
        read_only=True,
    ),
    ParamSpec("gui", False, "open the PyBullet GUI (needs a display)", read_only=True),
    ParamSpec("seed", 0, "seed of the sensor noise and the scenario", minimum=0, read_only=True),
    ParamSpec(
        "world",
        DEFAULT_WORLD,
        "open: the ground plane; arena: a walled 4 x 4 m square with boxes placed by the seed",
        choices=WORLDS,
        read_only=True,
    ),
    ParamSpec(
        "lockstep_timeout_s",
        2.0,
        "lockstep: wall time to wait for a command",
        unit="s",
        minimum=0.01,
    ),
    ParamSpec(
        "command_timeout_s",
        0.5,
        "without a command for this long (sim time) the robot holds the standing posture",
        unit="s",
        minimum=0.05,
    ),
    ParamSpec("stop_when_finished", True, "stop ticking once the predator scenario has finished"),
    ParamSpec(
        "lockstep_min_subscribers",
        1,
        "lockstep: before the first tick, wait for this many subscribers of the sensors "
        "(e.g. 2 = the preprocessing and a recorder)",
        minimum=1,
        read_only=True,
    ),
    ParamSpec(
        "lockstep_wait_for_controller",
        True,
        "lockstep: before the first tick, wait until the controller chain is in the graph",
        read_only=True,
    ),
    ParamSpec(
        "frame_prefix",
        "",
        "put before the names of odom, base_link and the predator marker's frame, as "
        "robot_state_publisher's frame_prefix (the launch file gives '<namespace>/' outside "
        "the default namespace)",
        read_only=True,
    ),
    ParamSpec("scenario.enabled", True, "run the predator scenario", read_only=True),
    *specs_of(ScenarioConfig, "scenario", read_only=True),
)


class SimBridgeNode(Node):
    """The simulated AMOS (PyBullet) and its predator scenario as the controller's topics: owns
    the tick, publishes the sensors, joint states, odometry, /clock and sim/scenario, and applies
    joint_commands (in lockstep only the one that answers the current tick)."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.SIM_BRIDGE, **node_options)
        self.params = ValidatedParameters(self, PARAMETERS)
        # One logger per input, so that one faulty input's throttled warning never hides another's.
        self._input_loggers = input_loggers(self, ("joint_commands",))
        scenario = self._scenario_config()
        config = SimConfig(rate_hz=self.params["rate_hz"], physics_hz=self.params["physics_hz"])
        self.sim = AmosSimulation(
            config,
            scenario,
            seed=self.params["seed"],
            gui=self.params["gui"],
            world=self.params["world"],
        )
        self._period = 1.0 / self.params["rate_hz"]
        self._command = self.sim.standing_posture()
        self._last_command_time = -math.inf
        self._holding_safe = False
        self._awaiting = False
        #: Lockstep: the stamp (sec, nanosec) of the tick waiting for its command.
        self._tick_stamp: tuple[int, int] | None = None
        self._deadline = 0.0
        self._started = False
        self._stopped = False
        self._events = EventCounts()
        self._ticks_per_report = max(1, round(self.params["rate_hz"]))

        # The clock's writer first: endpoints are announced in the order they are made, so a
        # recorder matches the clock before the sensors whose subscribers start the first tick.
        self._clock_pub = self.create_publisher(Clock, Topics.CLOCK, TICK_QOS)
        self._aw_pub = self.create_publisher(Float32, Topics.AW, TICK_QOS)
        self._ir7_pub = self.create_publisher(Float32, Topics.IR7, TICK_QOS)
        self._raw_pub = self.create_publisher(Float32MultiArray, Topics.SENSORS_RAW, TICK_QOS)
        self._joint_pub = self.create_publisher(JointState, Topics.JOINT_STATES, TICK_QOS)
        self._odom_pub = self.create_publisher(Odometry, Topics.ODOM, TICK_QOS)
        self._distance_pub = self.create_publisher(Float32, Topics.PREDATOR_DISTANCE, TICK_QOS)
        self._obstacle_pub = self.create_publisher(Float32, Topics.OBSTACLE_DISTANCE, TICK_QOS)
        self._scenario_pub = self.create_publisher(Float32MultiArray, Topics.SCENARIO, TICK_QOS)
        self._marker_pub = (
            self.create_publisher(Marker, Topics.PREDATOR_MARKER, TICK_QOS)
            if self.sim.predator is not None
            else None
        )
        # odom -> base_link, as a ROS driver publishes it; robot_state_publisher adds the links.
        self._tf_pub = self.create_publisher(TFMessage, Topics.TF, TF_QOS)
        self._frame_prefix = prefix = self.params["frame_prefix"]
        self._odom_frame, self._base_frame = prefix + Frames.ODOM, prefix + Frames.BASE
        self._diagnostics = DiagnosticsPublisher(self, self._report, timer=False)
        self._command_sub = self.create_subscription(
            JointState, Topics.JOINT_COMMANDS, self._on_command, TICK_QOS
        )

        if self.params["mode"] == "realtime":
            self.create_timer(self._period, self._tick)
            self._started = True
        else:
            self._start_wall = time.monotonic()
            self.create_timer(WATCHDOG_PERIOD_S, self._lockstep_watchdog)
        self.get_logger().info(
            f"AMOS simulation: mode {self.params['mode']}, {self.params['rate_hz']} Hz, "
            f"{self.sim.substeps} physics substeps per tick, "
            f"predator {'on' if scenario is not None else 'off'}, world {self.params['world']}"
        )

    def _scenario_config(self) -> ScenarioConfig | None:
        if not self.params["scenario.enabled"]:
            return None
        return config_of(ScenarioConfig, self.params.values, "scenario")

    # --- commands -------------------------------------------------------------------------
    def _on_command(self, message: JointState) -> None:
        if self._stopped:
            return  # the scenario has finished: the answer to the last tick changes nothing
        if self.params["mode"] == "lockstep" and not self._answers_this_tick(message):
            self._drop_stray(message)
            return
        target = self._validated_command(message)
        if target is not None:
            self._command = target
            self._last_command_time = self.sim.time
            if self._holding_safe:
                self.get_logger().info("joint commands are back: walking again")
                self._holding_safe = False
        if self._awaiting:
            self._awaiting = False
            self._tick()

    def _answers_this_tick(self, message: JointState) -> bool:
        stamp = (message.header.stamp.sec, message.header.stamp.nanosec)
        return self._awaiting and stamp == self._tick_stamp

    def _drop_stray(self, message: JointState) -> None:
        """A command that does not answer the tick lockstep waits for: neither applied nor taken
        as the answer, so that it can change nothing the run computes."""
        self._events.add("stray_commands")
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        if not self._awaiting:
            why = "no tick is waiting for a command"
        elif stamp == 0.0:
            why = "it is unstamped"
        elif stamp > self.sim.time + 1e6:
            why = "it carries a wall-clock stamp (is it from cpg_node, with a /clock?)"
        elif stamp < self.sim.time:
            why = "it answers an earlier tick"
        else:
            why = "it is not stamped with the current tick"
        self._input_loggers["joint_commands"].warning(
            f"lockstep: joint command stamped {stamp:.3f} s dropped at t = {self.sim.time:.3f} s:"
            f" {why}",
            throttle_duration_sec=WARN_THROTTLE_S,
        )

    def _validated_command(self, message: JointState) -> np.ndarray | None:
        try:
            target = checked_command(message.name, message.position, self._command)
        except CommandRefusedError as error:
            return self._refuse(str(error))
        return np.asarray(target, dtype=float)

    def _refuse(self, reason: str) -> None:
        self._events.add("commands_refused")
        self._input_loggers["joint_commands"].warning(
            f"joint command refused ({reason}); holding the previous one",
            throttle_duration_sec=WARN_THROTTLE_S,
        )
        return None

    # --- ticking --------------------------------------------------------------------------
    def _lockstep_watchdog(self) -> None:
        if self._stopped:
            return
        now = time.monotonic()
        if not self._started:
            ready = self._graph_ready()
            if ready or now - self._start_wall > self.params["lockstep_timeout_s"] * 5:
                self._started = True
                self.get_logger().info(
                    "lockstep: starting" + ("" if ready else " without a full graph (timeout)")
                )
                self._publish_tick()
            return
        if self._awaiting and now > self._deadline:
            self._events.add("lockstep_timeouts")
            self.get_logger().warning(
                f"lockstep: no joint command within {self.params['lockstep_timeout_s']} s at "
                f"t = {self.sim.time:.3f} s; stepping with the held command",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
            self._awaiting = False
            self._tick()

    def _graph_ready(self) -> bool:
        """Lockstep start: every hop of the controller chain has a publisher and a subscriber,
        and every subscriber of the bridge's own sensors and /clock, and every publisher of
        joint commands, has matched the bridge's endpoints."""
        known = self.count_publishers(Topics.JOINT_COMMANDS)
        if known == 0 or self._command_sub.get_publisher_count() < known:
            return False
        if not self._matched(self._ir7_pub, Topics.IR7, self.params["lockstep_min_subscribers"]):
            return False
        if not self.params["lockstep_wait_for_controller"]:
            return True
        chain = (Topics.CS, Topics.US, Topics.V)
        return (
            self._matched(self._aw_pub, Topics.AW)
            and self._matched(self._clock_pub, Topics.CLOCK)
            and all(self.count_publishers(t) > 0 and self.count_subscribers(t) > 0 for t in chain)
        )

    def _matched(self, publisher: Any, topic: str, at_least: int = 1) -> bool:
        """``publisher`` is matched to every subscriber of ``topic`` the graph knows, and they
        are at least ``at_least``. (A bridge made in a process that already knows the graph sees
        the other endpoints before its new ones are matched to them: a tick published, or a
        command sent, then would be lost.)"""
        known = self.count_subscribers(topic)
        return known >= at_least and publisher.get_subscription_count() >= known

    def _tick(self) -> None:
        if self._stopped:
            return
        silent_for = self.sim.time - self._last_command_time
        if silent_for > self.params["command_timeout_s"]:
            if not self._holding_safe:
                self.get_logger().warning(
                    f"no joint command for {self.params['command_timeout_s']} s: "
                    "holding the standing posture"
                )
                self._holding_safe = True
            self._command = self.sim.standing_posture()
        self.sim.apply_command(self._command)
        self.sim.step()
        self._publish_tick()

    def _publish_tick(self) -> None:
        status = self.sim.scenario_status()
        self._publish_state(status)
        if self.sim.tick % self._ticks_per_report == 0:
            self._diagnostics.publish(_stamp(self.sim.time))
        if status.finished and self.params["stop_when_finished"]:
            self._stopped = True
            self.get_logger().info(f"scenario finished at t = {self.sim.time:.2f} s; stopping")
            return
        if self.params["mode"] == "lockstep":
            stamp = _stamp(self.sim.time)
            self._tick_stamp = (stamp.sec, stamp.nanosec)
            self._awaiting = True
            self._deadline = time.monotonic() + self.params["lockstep_timeout_s"]

    def _publish_state(self, status: Any) -> None:
        stamp = _stamp(self.sim.time)
        self._clock_pub.publish(Clock(clock=stamp))
        reading = self.sim.sensors()
        raw = Float32MultiArray()
        raw.layout.dim = [
            MultiArrayDimension(label="sensors:" + " ".join(SENSOR_LABELS), size=20, stride=20)
        ]
        raw.data = [float(x) for x in reading.values]
        self._raw_pub.publish(raw)

        # The 20 servos, then the passive tibia springs: every non-fixed joint of the URDF, so
        # that robot_state_publisher can place every link.
        servo, spring = self.sim.joint_states(), self.sim.spring_states()
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = [*JOINT_NAMES, *SPRING_JOINT_NAMES]
        joints.position, joints.velocity, joints.effort = (
            [float(x) for x in np.concatenate([servo[i], spring[i]])] for i in range(3)
        )
        self._joint_pub.publish(joints)

        xyz, quat = self.sim.body_pose()
        # nav_msgs/Odometry's twist is in child_frame_id (base_link), not in odom.
        linear, angular = twist_in_child_frame(quat, *self.sim.body_twist())
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = self._odom_frame
        odom.child_frame_id = self._base_frame
        pose = odom.pose.pose
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in xyz)
        o = pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quat)
        twist = odom.twist.twist
        twist.linear.x, twist.linear.y, twist.linear.z = (float(v) for v in linear)
        twist.angular.x, twist.angular.y, twist.angular.z = (float(v) for v in angular)
        self._odom_pub.publish(odom)
        odom_tf = with_prefix([odometry_transform(xyz, quat)], self._frame_prefix)
        self._tf_pub.publish(tf_message(odom_tf, stamp))
        if self._marker_pub is not None:
            self._marker_pub.publish(self._predator_marker(stamp, status))

        distance = self.sim.predator_distance()
        self._distance_pub.publish(Float32(data=float(distance)))
        self._obstacle_pub.publish(Float32(data=float(self.sim.obstacle_distance())))
        scenario = Float32MultiArray()
        size = len(SCENARIO_FIELDS)
        scenario.layout.dim = [MultiArrayDimension(label=SCENARIO_LABEL, size=size, stride=size)]
        scenario.data = encode_scenario(
            attack=status.attack,
            phase=status.phase,
            sound_on=status.sound_on,
            tone_hz=status.tone_hz,
            finished=status.finished,
            protocol=status.protocol,
            ended_by=status.ended_by,
            approach_speed=status.approach_speed_m_s,
        )
        self._scenario_pub.publish(scenario)
        # The controller's inputs come last so that every other topic of the tick is out first.
        self._aw_pub.publish(Float32(data=float(reading.aw)))
        self._ir7_pub.publish(Float32(data=float(reading.ir7)))

    def _predator_marker(self, stamp: Time, status: Any) -> Marker:
        """The speaker as a cylinder in the odom frame: red while its sound is on."""
        config = self.sim.scenario_config
        marker = Marker()
        marker.header.stamp = stamp
        marker.header.frame_id = self._odom_frame
        marker.ns = "predator"
        marker.id = 0
        marker.type = Marker.CYLINDER
        marker.action = Marker.ADD
        position = self.sim.predator.position()
        p = marker.pose.position
        p.x, p.y, p.z = (float(v) for v in position)
        marker.pose.orientation.w = 1.0
        diameter = 2.0 * config.speaker_radius_m
        marker.scale.x, marker.scale.y, marker.scale.z = diameter, diameter, config.speaker_height_m
        on = bool(status.sound_on)
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = (
            (0.9, 0.1, 0.1, 1.0) if on else (0.5, 0.5, 0.5, 1.0)
        )
        return marker

    def _report(self) -> Report:
        status = self.sim.scenario_status()
        report = Report(
            values={
                "mode": self.params["mode"],
                "sim_time_s": self.sim.time,
                "tick": self.sim.tick,
                "scenario_phase": status.phase,
                "attack": status.attack,
            }
        )
        counts_report(self._events.take_window(), self._events.total, report)
        report.values["standing"] = self._holding_safe
        if self._holding_safe:
            report.worse(
                WARN,
                f"standing: no joint command for {self.params['command_timeout_s']} s",
            )
        return report

    @property
    def event_totals(self) -> dict[str, int]:
        """What the diagnostics count since start (refused and stray commands, timeouts)."""
        return dict(self._events.total)

    def close(self) -> None:
        self.sim.close()


def _stamp(seconds: float) -> Time:
    whole = int(seconds)
    return Time(sec=whole, nanosec=round((seconds - whole) * 1e9) % 1_000_000_000)


def main(args: list[str] | None = None) -> int:
    return run_node(SimBridgeNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
