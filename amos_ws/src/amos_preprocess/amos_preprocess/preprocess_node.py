"""preprocess_node: raw AW and IR7 readings in, binary CS and US out, once per tick."""

from __future__ import annotations

from typing import Any

from amos_common.diagnostics import DiagnosticsPublisher, EventCounts, Report, counts_report
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import DEFAULT_NAMESPACE, WARN_THROTTLE_S, NodeNames, Topics
from amos_common.parameters import ParamSpec, ValidatedParameters, config_of, specs_of
from amos_common.qos import TICK_QOS
from amos_common.robot import SENSOR_INDEX, SENSOR_LABELS
from amos_common.ticks import TickJoiner
from amos_common.validation import checked_value
from rclpy.node import Node
from std_msgs.msg import Float32, Float32MultiArray

from amos_preprocess.hysteresis import HysteresisNetwork, HysteresisWeights
from amos_preprocess.obstacle import OBSTACLE_SENSORS, ObstacleNetwork, ObstacleWeights

#: Raw readings may exceed their range by this fraction of the span (noise) and are clipped;
#: farther out they are refused and the previous reading is held.
RAW_TOLERANCE = 0.1

SENSORS = ("aw", "ir7")


PARAMETERS: tuple[ParamSpec, ...] = (
    *(
        ParamSpec(
            f"{sensor}.raw_{end}", value, f"raw {sensor.upper()} reading mapped onto {value:g}"
        )
        for sensor in SENSORS
        for end, value in (("min", 0.0), ("max", 1.0))
    ),
    *specs_of(HysteresisWeights, "weights"),
    *specs_of(ObstacleWeights, "obstacle"),
)

#: Where IR1..IR6 sit in ``sensors/raw``.
_OBSTACLE_INDEX = [SENSOR_INDEX[label] for label in OBSTACLE_SENSORS]


class PreprocessNode(Node):
    """Two hysteresis networks: AW -> CS (conditioned stimulus), IR7 -> US (unconditioned);
    and the obstacle neurons: IR1..IR6 (from sensors/raw) -> obstacle_left, obstacle_right."""

    def __init__(self, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.PREPROCESS, **node_options)
        self._networks: dict[str, HysteresisNetwork] = {}
        self._ranges: dict[str, tuple[float, float]] = {}
        self._weights: HysteresisWeights | None = None
        self._held = {sensor: 0.0 for sensor in SENSORS}
        # One logger per input, so that one faulty input's throttled warning never hides another's.
        self._input_loggers = input_loggers(self, (*SENSORS, "raw"))
        self._joiner = TickJoiner(SENSORS)
        self._obstacles: ObstacleNetwork | None = None
        self._held_ir = [0.0] * len(OBSTACLE_SENSORS)
        self.params = ValidatedParameters(self, PARAMETERS, check=self._check, apply=self._apply)
        self._apply(self.params.values)
        self._cs_pub = self.create_publisher(Float32, Topics.CS, TICK_QOS)
        self._us_pub = self.create_publisher(Float32, Topics.US, TICK_QOS)
        self._obstacle_pubs = (
            self.create_publisher(Float32, Topics.OBSTACLE_LEFT, TICK_QOS),
            self.create_publisher(Float32, Topics.OBSTACLE_RIGHT, TICK_QOS),
        )
        self.create_subscription(Float32MultiArray, Topics.SENSORS_RAW, self._on_all, TICK_QOS)
        self.create_subscription(Float32, Topics.AW, lambda m: self._on_raw("aw", m), TICK_QOS)
        self.create_subscription(Float32, Topics.IR7, lambda m: self._on_raw("ir7", m), TICK_QOS)
        self._events = EventCounts()
        self._diagnostics = DiagnosticsPublisher(self, self._report)
        self.get_logger().info(
            f"preprocessing {Topics.AW} -> {Topics.CS} and {Topics.IR7} -> {Topics.US}"
        )

    def _report(self) -> Report:
        return counts_report(self._events.take_window(), self._events.total, Report())

    def _check(self, values: dict[str, Any]) -> None:
        """Refuse (ValueError) weights or ranges that make no network."""
        _settings(values)

    def _apply(self, values: dict[str, Any]) -> None:
        """Build both networks from the parameters; a change restarts them from rest."""
        weights, ranges, obstacle = _settings(values)
        if self._obstacles is None or obstacle != self._obstacles.weights:
            self._obstacles = ObstacleNetwork(obstacle)
        if ranges == self._ranges and weights == self._weights:
            return
        self._networks = {
            sensor: HysteresisNetwork(weights, raw_min=low, raw_max=high)
            for sensor, (low, high) in ranges.items()
        }
        self._ranges, self._weights = ranges, weights

    def _on_raw(self, sensor: str, message: Float32) -> None:
        low, high = self._ranges[sensor]
        try:
            raw = checked_value(message.data, low, high, RAW_TOLERANCE * (high - low))
            self._held[sensor] = raw
        except ValueError as error:
            self._events.add(f"{sensor}_refused")
            self._input_loggers[sensor].warning(
                f"{sensor} reading refused ({error}); holding {self._held[sensor]:g}",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
        tick = self._joiner.offer(sensor, self._held[sensor])
        if tick is None:
            return
        cs = self._networks["aw"].step(tick["aw"])
        us = self._networks["ir7"].step(tick["ir7"])
        self._cs_pub.publish(Float32(data=cs))
        self._us_pub.publish(Float32(data=us))

    def _on_all(self, message: Float32MultiArray) -> None:
        """One tick of sensors/raw: IR1..IR6 through the obstacle neurons."""
        try:
            if len(message.data) != len(SENSOR_LABELS):
                raise ValueError(f"{len(message.data)} readings, expected {len(SENSOR_LABELS)}")
            readings = [
                checked_value(message.data[i], 0.0, 1.0, RAW_TOLERANCE) for i in _OBSTACLE_INDEX
            ]
            self._held_ir = readings
        except ValueError as error:
            self._input_loggers["raw"].warning(
                f"sensors/raw refused for IR1..IR6 ({error}); holding the previous readings",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
        for publisher, value in zip(self._obstacle_pubs, self._obstacles.step(self._held_ir)):
            publisher.publish(Float32(data=float(value)))


def _settings(
    values: dict[str, Any],
) -> tuple[HysteresisWeights, dict[str, tuple[float, float]], ObstacleWeights]:
    """The hysteresis weights, each sensor's raw range and the obstacle weights the parameters
    give; raises ValueError with the reason when they make no network."""
    weights = config_of(HysteresisWeights, values, "weights")
    ranges = {}
    for sensor in SENSORS:
        low, high = values[f"{sensor}.raw_min"], values[f"{sensor}.raw_max"]
        if high <= low:
            raise ValueError(f"{sensor}.raw_max ({high}) must be above {sensor}.raw_min ({low})")
        ranges[sensor] = (low, high)
    return weights, ranges, config_of(ObstacleWeights, values, "obstacle")


def main(args: list[str] | None = None) -> int:
    return run_node(PreprocessNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
