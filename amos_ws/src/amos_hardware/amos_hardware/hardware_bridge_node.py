"""hardware_bridge_node: the real AMOS on a Dynamixel Protocol 2.0 bus, with the simulator's topics.

Each tick (``rate_hz``, wall clock): one read of every servo, one of the sensor board, the
readings published (``joint_states``, ``sensors/raw``, ``sensors/aw``, ``sensors/ir7``, stamped
with the wall clock), then one sync write of the goals. The controller is the same as in
simulation, run with ``use_sim_time:=false``; there is no /clock and no ``sim/*`` topic.

Nothing moves unasked (docs/hardware.md): the robot is limp until ``~/torque_on``;
``~/torque_off`` is latched; a servo that stops answering or reports a hardware error makes the
robot hold its standing posture; the Bus Watchdog stops the servos if this process dies; every
exit turns torque off. A reading the bus did not give is never published.
"""

from __future__ import annotations

import math
import statistics
import time
from typing import Any

import numpy as np
from amos_common.diagnostics import ERROR, WARN, DiagnosticsPublisher, Report
from amos_common.joint_command import CommandRefusedError, checked_command
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import DEFAULT_NAMESPACE, TICK_RATE_HZ, WARN_THROTTLE_S, NodeNames, Topics
from amos_common.parameters import ParamSpec, ValidatedParameters
from amos_common.qos import TICK_QOS
from amos_common.robot import JOINT_NAMES, SENSOR_INDEX, SENSOR_LABELS
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32, Float32MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger

from amos_hardware.calibration import JOINT_COUNT, MAX_SERVO_ID, Calibration
from amos_hardware.control_table import BAUD_RATE_CODES, DEFAULT_BAUD_RATE
from amos_hardware.health import BusHealth, late_tick_warning
from amos_hardware.safety import Mode, TorqueSupervisor
from amos_hardware.servo_bus import (
    PortLostError,
    ServoBus,
    ServoRead,
    ServoRefusedError,
    slow_adapter_advice,
)

#: The standing posture: every joint at zero (docs/interfaces.md, Joints).
STANDING = np.zeros(JOINT_COUNT)
#: Back-off between attempts to open a lost port (s): doubling from the first to the last.
REOPEN_FIRST_S, REOPEN_LAST_S = 0.5, 5.0
#: Reads of every servo ~/torque_on tries before it refuses for a servo that did not answer.
ARM_READ_ATTEMPTS = 3
#: The sensor board's counter unchanged for this long (s) is reported as stale sensors.
SENSORS_STALE_S = 0.25

PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec("port", "/dev/ttyUSB0", "serial device of the servo bus", read_only=True),
    ParamSpec(
        "baud_rate",
        DEFAULT_BAUD_RATE,
        "bus rate, one the servos support: " + ", ".join(str(b) for b in BAUD_RATE_CODES),
        unit="bit/s",
        minimum=min(BAUD_RATE_CODES),
        maximum=max(BAUD_RATE_CODES),
        read_only=True,
    ),
    ParamSpec(
        "servo_ids",
        tuple(range(1, JOINT_COUNT + 1)),
        "Dynamixel ID of each joint, in the order of joint_states",
        minimum=0,
        maximum=MAX_SERVO_ID,
        read_only=True,
    ),
    ParamSpec(
        "servo_directions",
        (1,) * JOINT_COUNT,
        "+1 or -1 per joint: servo angle = offset + direction * joint angle",
        minimum=-1,
        maximum=1,
        read_only=True,
    ),
    ParamSpec(
        "servo_offsets_rad",
        (0.0,) * JOINT_COUNT,
        "servo angle of each joint's zero (the standing posture), from scripts/calibrate.sh",
        unit="rad",
        minimum=-math.pi,
        maximum=math.pi,
        read_only=True,
    ),
    ParamSpec(
        "sensor_board_id",
        100,
        "Dynamixel ID of the sensor board",
        minimum=0,
        maximum=MAX_SERVO_ID,
        read_only=True,
    ),
    ParamSpec(
        "rate_hz",
        TICK_RATE_HZ,
        "control tick rate",
        unit="Hz",
        minimum=1.0,
        maximum=100.0,
        read_only=True,
    ),
    ParamSpec(
        "command_timeout_s",
        0.5,
        "without a valid joint command for this long the robot holds the standing posture",
        unit="s",
        minimum=0.05,
    ),
    ParamSpec(
        "torque_on_start",
        False,
        "arm at start as ~/torque_on would (false: the robot stays limp until ~/torque_on)",
        read_only=True,
    ),
    ParamSpec(
        "arm_duration_s",
        2.0,
        "~/torque_on moves from where the joints are to the standing posture over this time",
        unit="s",
        minimum=0.2,
        maximum=10.0,
    ),
    ParamSpec(
        "bus_watchdog_s",
        0.3,
        "Bus Watchdog period while torque is on: without a packet for this long the servos stop",
        unit="s",
        minimum=0.1,
        maximum=2.5,
        read_only=True,
    ),
)


def _check_combination(values: dict[str, Any]) -> None:
    if values["baud_rate"] not in BAUD_RATE_CODES:
        raise ValueError(
            f"baud_rate must be one of {', '.join(str(b) for b in BAUD_RATE_CODES)}, "
            f"got {values['baud_rate']}"
        )
    calibration = _calibration_of(values)  # raises ValueError with the reason
    if values["sensor_board_id"] in calibration.ids:
        raise ValueError(f"sensor_board_id {values['sensor_board_id']} is also a servo's ID")
    if values["command_timeout_s"] < 1.5 / values["rate_hz"]:
        raise ValueError("command_timeout_s must be at least one and a half ticks")


def _calibration_of(values: dict[str, Any]) -> Calibration:
    return Calibration(
        ids=tuple(values["servo_ids"]),
        directions=tuple(values["servo_directions"]),
        offsets_rad=tuple(values["servo_offsets_rad"]),
    )


class HardwareBridgeNode(Node):
    """The real AMOS (the servo bus and the sensor board) as the controller's topics: publishes
    joint_states and the sensors each tick, writes joint_commands to the servos once armed
    (``~/torque_on``), goes limp on ``~/torque_off`` and holds the standing posture when a servo
    or the commands fail."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.HARDWARE_BRIDGE, **node_options)
        self.params = ValidatedParameters(
            self, PARAMETERS, check=_check_combination, apply=self._apply_parameters
        )
        # One logger per input, so that one faulty input's throttled warning never hides another's.
        self._input_loggers = input_loggers(self, ("joint_commands",))
        self.calibration = _calibration_of(self.params.values)
        self._ids = self.calibration.ids
        self._joint_of = dict(zip(self._ids, JOINT_NAMES))
        self.bus = ServoBus(
            self.params["port"],
            self.params["baud_rate"],
            self._ids,
            self.params["sensor_board_id"],
        )
        self.supervisor = TorqueSupervisor(
            STANDING, self.params["arm_duration_s"], self.params["command_timeout_s"]
        )
        self.health = BusHealth(self._joint_of)
        self._period = 1.0 / self.params["rate_hz"]
        self._target = STANDING.copy()
        self._last_read: ServoRead | None = None
        self._sensor_counter: int | None = None
        self._sensor_changed_at = -math.inf
        self._sensor_board_answers = False
        self._reopen_at = 0.0
        self._reopen_wait = REOPEN_FIRST_S
        self._port_problem = "not opened yet"
        self._adapter_advice: str | None = None
        self._arm_pending = self.params["torque_on_start"]
        self._last_tick_start: float | None = None
        self._read_times: list[float] = []
        self._counts = {"ticks_overrun": 0, "corrupt_replies": 0, "commands_refused": 0}
        self._window = dict.fromkeys(self._counts, 0)

        self._joint_pub = self.create_publisher(JointState, Topics.JOINT_STATES, TICK_QOS)
        self._raw_pub = self.create_publisher(Float32MultiArray, Topics.SENSORS_RAW, TICK_QOS)
        self._aw_pub = self.create_publisher(Float32, Topics.AW, TICK_QOS)
        self._ir7_pub = self.create_publisher(Float32, Topics.IR7, TICK_QOS)
        self._diagnostics = DiagnosticsPublisher(self, self._report)
        self.create_subscription(JointState, Topics.JOINT_COMMANDS, self._on_command, TICK_QOS)
        self.create_service(Trigger, "~/torque_on", self._on_torque_on)
        self.create_service(Trigger, "~/torque_off", self._on_torque_off)
        self.create_service(Trigger, "~/reboot", self._on_reboot)
        self.create_timer(self._period, self._tick)
        self.get_logger().info(
            f"servo bus {self.params['port']} at {self.params['baud_rate']} bit/s, servos "
            f"{list(self._ids)}, sensor board {self.params['sensor_board_id']}, "
            f"{self.params['rate_hz']} Hz; "
            + ("arming at start" if self._arm_pending else "limp until ~/torque_on")
        )
        self._open_bus(time.monotonic())

    def _apply_parameters(self, values: dict[str, Any]) -> None:
        """A change of the two parameters that may change while running (the supervisor was
        built with their start-up values)."""
        self.supervisor.command_timeout_s = values["command_timeout_s"]
        self.supervisor.arm_duration_s = values["arm_duration_s"]

    # --- the port ------------------------------------------------------------------------
    def _open_bus(self, now: float) -> bool:
        try:
            self.bus.open()
            problems = self.bus.configure(self._ids)
        except PortLostError as error:
            self._port_lost(now, str(error))
            return False
        self._port_problem = ""
        self._reopen_wait = REOPEN_FIRST_S
        self.health.forget(self._ids)
        for line in problems:
            self.get_logger().error(f"set-up: {line}")
        self.get_logger().info(f"{self.params['port']} open; torque off on every servo")
        self._adapter_advice = slow_adapter_advice(self.params["port"])
        if self._adapter_advice:
            self.get_logger().warning(self._adapter_advice)
        return True

    def _port_lost(self, now: float, why: str) -> None:
        first = not self._port_problem or self._port_problem == "not opened yet"
        self._port_problem = why
        self.bus.close()
        if self.supervisor.torque_on:
            self.supervisor.go_limp("the port was lost")
        self._reopen_at = now + self._reopen_wait
        if first:
            self.get_logger().error(
                f"servo bus: {why}; trying again every {REOPEN_FIRST_S}..{REOPEN_LAST_S} s, "
                "torque stays off until ~/torque_on"
            )
        self._reopen_wait = min(REOPEN_LAST_S, self._reopen_wait * 2.0)

    # --- commands ------------------------------------------------------------------------
    def _on_command(self, message: JointState) -> None:
        try:
            target = checked_command(message.name, message.position, self._target)
        except CommandRefusedError as error:
            self._count("commands_refused")
            self._input_loggers["joint_commands"].warning(
                f"joint command refused ({error}); holding the previous one",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
            return
        self._target = np.asarray(target)
        self.supervisor.command(time.monotonic(), self._target)

    # --- the tick ------------------------------------------------------------------------
    def _tick(self) -> None:
        start = time.monotonic()
        if self._last_tick_start is not None:
            gap = start - self._last_tick_start
            if gap > 1.5 * self._period:
                self._count("ticks_overrun")
            late = late_tick_warning(gap, self.params["bus_watchdog_s"], self.supervisor.torque_on)
            if late is not None:
                self.get_logger().warning(late, throttle_duration_sec=WARN_THROTTLE_S)
        self._last_tick_start = start
        if not self.bus.is_open:
            if start >= self._reopen_at:
                self._open_bus(start)
            return
        try:
            self._exchange(start)
        except PortLostError as error:
            self._port_lost(time.monotonic(), str(error))
        if time.monotonic() - start > self._period:
            self._count("ticks_overrun")

    def _exchange(self, start: float) -> None:
        read = self.bus.read_servos(time_left_s=self._period / 2)
        self._last_read = read
        self._read_times.append(read.duration_s)
        if read.corrupt:
            self._count("corrupt_replies", read.corrupt)
        for line in self.health.update(start, read):
            self.get_logger().error(line)
        sensors = self.bus.read_sensors()
        stamp = self.get_clock().now().to_msg()
        self._publish_joints(stamp, read)
        self._publish_sensors(start, sensors)
        if self._arm_pending and not self.health.silent():
            self._arm_pending = False
            self._arm(start)
        reason = self.health.hold_reason(start)
        if reason is not None and self.supervisor.mode in (Mode.ARMING, Mode.ARMED):
            self.get_logger().error(f"{reason}: holding the standing posture")
            self.supervisor.hold(reason)
        goal = self.supervisor.goal(start)
        if goal is not None:
            counts = self.calibration.goal_counts(goal)
            answering = set(read.states)
            self.bus.write_goals({i: int(c) for i, c in zip(self._ids, counts) if i in answering})

    def _publish_joints(self, stamp: Any, read: ServoRead) -> None:
        counts = np.full(JOINT_COUNT, np.nan)
        velocity = np.full(JOINT_COUNT, np.nan)
        current = np.full(JOINT_COUNT, np.nan)
        for k, dxl_id in enumerate(self._ids):
            state = read.states.get(dxl_id)
            if state is not None:  # a silent servo's joint is NaN: never a made-up reading
                counts[k], velocity[k], current[k] = state.position, state.velocity, state.current
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = list(JOINT_NAMES)
        joints.position = [float(x) for x in self.calibration.angles_of(counts)]
        joints.velocity = [float(x) for x in self.calibration.velocities_of(velocity)]
        joints.effort = [float(x) for x in self.calibration.efforts_of(current)]
        self._joint_pub.publish(joints)

    def _publish_sensors(self, now: float, sensors: tuple[int, list[float]] | None) -> None:
        self._sensor_board_answers = sensors is not None
        if sensors is None:
            return
        counter, values = sensors
        if counter == self._sensor_counter:
            return  # the board has no new sample: stale readings are not published as new
        self._sensor_counter = counter
        self._sensor_changed_at = now
        raw = Float32MultiArray()
        raw.layout.dim = [
            MultiArrayDimension(
                label="sensors:" + " ".join(SENSOR_LABELS),
                size=len(SENSOR_LABELS),
                stride=len(SENSOR_LABELS),
            )
        ]
        raw.data = [float(v) for v in values]
        self._raw_pub.publish(raw)
        # The controller's inputs last, as the simulator publishes them.
        self._aw_pub.publish(Float32(data=float(values[SENSOR_INDEX["AW"]])))
        self._ir7_pub.publish(Float32(data=float(values[SENSOR_INDEX["IR7"]])))

    # --- arming and E-stop ---------------------------------------------------------------
    def _arm(self, now: float) -> tuple[bool, str]:
        """Clear the watchdog, goal = present position, torque on, watchdog on, then ramp to
        the standing posture. Refused (nothing changed) while a servo is silent or in error."""
        if not self.bus.is_open:
            return False, f"the servo bus is not open ({self._port_problem})"
        try:
            for _attempt in range(ARM_READ_ATTEMPTS):  # a reply missed once does not refuse
                read = self.bus.read_servos(time_left_s=self._period)
                if len(read.states) == len(self._ids):
                    break
            self.health.update(now, read)
            missing = [self._joint_of[i] for i in self._ids if i not in read.states]
            if missing:
                return False, f"not armed: no answer from {', '.join(missing)}"
            in_error = [self._joint_of[i] for i in self.health.in_error()]
            if in_error:
                return False, f"not armed: hardware error on {', '.join(in_error)}: ~/reboot"
            self.bus.clear_watchdog(self._ids)  # a tripped watchdog refuses goals until cleared
            self.bus.hold_present(self._ids, read.states)
            refused = self.bus.set_torque(self._ids, True)
            if not refused:
                refused = self.bus.arm_watchdog(self._ids, self.params["bus_watchdog_s"])
            if refused:
                self.bus.set_torque(self._ids, False)
                names = ", ".join(self._joint_of[i] for i in refused)
                return False, f"not armed: {names} refused torque or watchdog; torque off"
        except (PortLostError, ServoRefusedError) as error:
            self._disarm("arming failed")
            return False, f"not armed: {error}"
        counts = [read.states[i].position for i in self._ids]
        self.supervisor.arm(now, self.calibration.angles_of(counts))
        message = (
            f"torque on, Bus Watchdog {self.params['bus_watchdog_s']} s; moving to the "
            f"standing posture over {self.params['arm_duration_s']} s"
        )
        self.get_logger().info(message)
        return True, message

    def _disarm(self, reason: str) -> list[int]:
        """Torque off on every servo at once; returns the IDs that may still have torque."""
        self.supervisor.go_limp(reason)
        if not self.bus.is_open:
            return []
        try:
            return self.bus.set_torque(self._ids, False)
        except PortLostError as error:
            self._port_lost(time.monotonic(), str(error))
            return []

    def _on_torque_on(self, _request: Trigger.Request, response: Trigger.Response) -> Any:
        response.success, response.message = self._arm(time.monotonic())
        if not response.success:
            self.get_logger().warning(response.message)
        return response

    def _on_torque_off(self, _request: Trigger.Request, response: Trigger.Response) -> Any:
        failed = self._disarm("~/torque_off")
        response.success = not failed
        response.message = (
            "torque off on every servo; commands are not applied until ~/torque_on"
            if not failed
            else "torque off did not reach " + ", ".join(self._joint_of[i] for i in failed)
        )
        self.get_logger().warning(response.message)
        return response

    def _on_reboot(self, _request: Trigger.Request, response: Trigger.Response) -> Any:
        """Reboot the servos in hardware error (and the silent ones), set them up again; torque
        off on every servo."""
        targets = sorted(set(self.health.in_error()) | set(self.health.silent()))
        self._disarm("~/reboot")
        if not self.bus.is_open:
            response.success, response.message = False, "the servo bus is not open"
            return response
        try:
            lost = self.bus.reboot(targets)
            problems = self.bus.configure([i for i in targets if i not in lost])
            self.bus.set_torque(self._ids, False)
        except PortLostError as error:
            self._port_lost(time.monotonic(), str(error))
            response.success, response.message = False, str(error)
            return response
        self.health.forget(targets)
        self.bus.regroup(self._ids)
        names = ", ".join(self._joint_of[i] for i in targets) or "no servo"
        response.success = not lost and not problems
        response.message = f"rebooted {names}; torque off (arm with ~/torque_on)"
        if lost:
            response.message += "; no answer after reboot from " + ", ".join(
                self._joint_of[i] for i in lost
            )
        response.message += "".join(f"; {p}" for p in problems)
        self.get_logger().warning(response.message)
        return response

    # --- diagnostics ---------------------------------------------------------------------
    def _count(self, name: str, amount: int = 1) -> None:
        self._counts[name] += amount
        self._window[name] += amount

    def _report(self) -> Report:
        now = time.monotonic()
        report = Report(values={"port": self.params["port"], "torque": self.supervisor.mode.value})
        report.values["watchdog"] = (
            f"armed {self.params['bus_watchdog_s']} s" if self.supervisor.torque_on else "off"
        )
        if self.supervisor.reason:
            report.values["torque_reason"] = self.supervisor.reason
        times = [1000.0 * t for t in self._read_times]
        self._read_times = []
        report.values["bus_read_ms_median"] = statistics.median(times) if times else math.nan
        report.values["bus_read_ms_p99"] = float(np.percentile(times, 99)) if times else math.nan
        report.values["bus_read_ms_max"] = max(times) if times else math.nan
        for name, total in self._counts.items():
            report.values[name] = self._window[name]
            report.values[f"{name}_total"] = total
        self._window = dict.fromkeys(self._counts, 0)
        report.values.update(self.health.values(now))
        if not self.bus.is_open:
            report.worse(ERROR, f"servo bus not open: {self._port_problem}")
        for line in self.health.problems(now):
            report.worse(ERROR, line)
        if self.bus.is_open and not self._sensor_board_answers:
            report.worse(ERROR, f"sensor board {self.params['sensor_board_id']} does not answer")
        elif self.bus.is_open and now - self._sensor_changed_at > SENSORS_STALE_S:
            report.worse(ERROR, "sensor board stale: its sample counter stopped")
        if self.bus.is_open and self._adapter_advice:
            report.worse(WARN, self._adapter_advice)
        if report.values["corrupt_replies"]:
            report.worse(WARN, f"{report.values['corrupt_replies']} corrupt replies")
        if self.supervisor.mode is Mode.HOLDING:
            report.worse(ERROR, f"holding the standing posture: {self.supervisor.reason}")
        elif self.supervisor.mode is Mode.ARMED and self.supervisor.timed_out:
            report.worse(WARN, "standing: no joint command")
        return report

    def close(self) -> None:
        """Torque off on every servo, then close the port (every exit passes here)."""
        if self.bus.is_open:
            failed = self._disarm("stopping")
            if failed:
                self.get_logger().error(
                    "torque off did not reach " + ", ".join(self._joint_of[i] for i in failed)
                )
            else:
                self.get_logger().info("torque off on every servo")
        self.bus.close()


def main(args: list[str] | None = None) -> int:
    return run_node(HardwareBridgeNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
