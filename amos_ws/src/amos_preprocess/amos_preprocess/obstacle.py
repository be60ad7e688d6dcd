"""Obstacle detection: the infrared readings IR1..IR6 -> obstacle_left, obstacle_right in [0, 1].

Two recurrent logistic neurons, one per side, in the style of the authors' later obstacle
avoidance (docs/preprocessing.md): each excites itself (hysteresis, and a memory that outlasts a
flickering reading) and inhibits the other (a winner-take-all, so that a robot facing a corner
turns one way and does not dither). Updated synchronously once per control tick::

    x_L(t) = max(IR2, IR4, IR6)        x_R(t) = max(IR1, IR3, IR5)      (readings 1 − d/range)
    a_L(t+1) = W_in·x_L(t) + W_s·σ(a_L(t)) − W_x·σ(a_R(t)) + Θ
    a_R(t+1) = W_in·x_R(t) + W_s·σ(a_R(t)) − W_x·σ(a_L(t)) + Θ
    o_S(t+1) = clip((σ(a_S(t+1)) − θ_O) / (1 − θ_O), 0, 1)              S = L, R

σ is the logistic function of the other preprocessing networks. With W_s = 6 a neuron alone is
bistable for drives c = W_in·x + Θ between its two folds, −3.415 (below it the "on" state
vanishes) and −2.585 (above it the "off" state vanishes). With W_in = 5.5 and Θ = −3.685 the
thresholds measured on slow ramps (``measure_obstacle_characteristics``, docs/preprocessing.md)
are x ≈ 0.213 on and x ≈ 0.045 off: on at about 0.32 m from a front or front-side sensor, off
beyond about 0.38 m. At rest the output is exactly 0 (σ below θ_O); when on it rises towards 1
as the obstacle comes closer.
W_x = 6 lets a side that is on hold the other one off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

from amos_common.fields import described
from amos_common.validation import finite

from amos_preprocess.hysteresis import sigmoid

#: The infrared sensors of each side (labels of ``amos_common.robot.SENSOR_LABELS``):
#: the front one, the one on the front part's side and the one on the rear part's side.
LEFT_SENSORS: tuple[str, ...] = ("IR2", "IR4", "IR6")
RIGHT_SENSORS: tuple[str, ...] = ("IR1", "IR3", "IR5")
#: The sensors on the rear part's sides.
REAR_SIDE_SENSORS: tuple[str, ...] = ("IR5", "IR6")
#: IR1..IR6, the order :meth:`ObstacleNetwork.step` takes them in.
OBSTACLE_SENSORS: tuple[str, ...] = ("IR1", "IR2", "IR3", "IR4", "IR5", "IR6")

#: Ticks of the slow ramps and holds used by :func:`measure_obstacle_characteristics`.
_RAMP_STEP_PER_TICK = 1e-4
_HOLD_TICKS = 200
_MAX_WAIT_TICKS = 10_000


@dataclass(frozen=True)
class ObstacleWeights:
    """Weights of the two obstacle neurons (the same for both sides); ROS parameters
    ``obstacle.<field>``."""

    input_weight: float = described(
        5.5, "W_in: side input x (the nearest of the side's three IR readings) -> its neuron"
    )
    rear_side_weight: float = described(
        0.5,
        "g_r: the rear part's side readings (IR5, IR6) count this much in the side input; "
        "in [0, 1]",
    )
    self_weight: float = described(
        6.0, "W_s: self-connection; above 4 it makes the neuron bistable (hysteresis, memory)"
    )
    cross_weight: float = described(
        6.0, "W_x: inhibition of each neuron by the other (winner-take-all); must be >= 0"
    )
    bias: float = described(-3.685, "Theta: bias of both neurons; sets the on-threshold")
    output_threshold: float = described(
        0.5, "theta_O: the output is (sigma - theta_O)/(1 - theta_O), clipped to [0, 1]"
    )

    def validate(self) -> None:
        """Raise ValueError naming the first field that is not a usable weight."""
        for field in fields(self):
            finite(f"obstacle.{field.name}", getattr(self, field.name))
        if self.input_weight <= 0.0:
            raise ValueError(
                f"obstacle.input_weight must be > 0 so that a reading excites its neuron, "
                f"got {self.input_weight}"
            )
        for name in ("self_weight", "cross_weight"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"obstacle.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.rear_side_weight <= 1.0:
            raise ValueError(
                f"obstacle.rear_side_weight must lie in [0, 1], got {self.rear_side_weight}"
            )
        if not 0.0 < self.output_threshold < 1.0:
            raise ValueError(
                "obstacle.output_threshold must lie strictly between 0 and 1, "
                f"got {self.output_threshold}"
            )


DEFAULT_OBSTACLE_WEIGHTS = ObstacleWeights()


def side_inputs(readings: Sequence[float], rear_side_weight: float = 1.0) -> tuple[float, float]:
    """(x_L, x_R) from IR1..IR6 (each clipped to [0, 1]): the nearest reading of each side,
    the rear part's ones (IR5, IR6) scaled by ``rear_side_weight``."""
    if len(readings) != len(OBSTACLE_SENSORS):
        raise ValueError(
            f"need the {len(OBSTACLE_SENSORS)} readings {', '.join(OBSTACLE_SENSORS)}, "
            f"got {len(readings)}"
        )
    by_label = {
        label: min(max(finite(label, value), 0.0), 1.0)
        * (rear_side_weight if label in REAR_SIDE_SENSORS else 1.0)
        for label, value in zip(OBSTACLE_SENSORS, readings)
    }
    return (
        max(by_label[label] for label in LEFT_SENSORS),
        max(by_label[label] for label in RIGHT_SENSORS),
    )


class ObstacleNetwork:
    """The two obstacle neurons with their state; starts (and ``reset``) at rest, outputs 0."""

    def __init__(self, weights: ObstacleWeights = DEFAULT_OBSTACLE_WEIGHTS) -> None:
        weights.validate()
        self._weights = weights
        self._a = _resting_activations(weights)
        self._outputs = (0.0, 0.0)

    @property
    def weights(self) -> ObstacleWeights:
        return self._weights

    @property
    def activations(self) -> tuple[float, float]:
        """(a_L, a_R) after the last step."""
        return self._a

    @property
    def outputs(self) -> tuple[float, float]:
        """(o_L, o_R) of the last step, each in [0, 1]."""
        return self._outputs

    def reset(self) -> None:
        self._a = _resting_activations(self._weights)
        self._outputs = (0.0, 0.0)

    def step(self, readings: Sequence[float]) -> tuple[float, float]:
        """One tick with the readings IR1..IR6; returns (o_L, o_R).

        Raises ValueError for a missing or non-finite reading, leaving the state unchanged.
        """
        return self.step_sides(*side_inputs(readings, self._weights.rear_side_weight))

    def step_sides(self, x_left: float, x_right: float) -> tuple[float, float]:
        """One tick with the side inputs x_L, x_R in [0, 1] directly."""
        x_left, x_right = finite("x_left", x_left), finite("x_right", x_right)
        w = self._weights
        s_left, s_right = sigmoid(self._a[0]), sigmoid(self._a[1])
        a_left = w.input_weight * x_left + w.self_weight * s_left - w.cross_weight * s_right
        a_right = w.input_weight * x_right + w.self_weight * s_right - w.cross_weight * s_left
        self._a = (a_left + w.bias, a_right + w.bias)
        self._outputs = (self._output(self._a[0]), self._output(self._a[1]))
        return self._outputs

    def _output(self, activation: float) -> float:
        theta = self._weights.output_threshold
        return min(max((sigmoid(activation) - theta) / (1.0 - theta), 0.0), 1.0)


def _resting_activations(weights: ObstacleWeights) -> tuple[float, float]:
    # Both sides silent: iterate the symmetric map from the bias (it converges to "off").
    a = weights.bias
    for _ in range(500):
        a = (weights.self_weight - weights.cross_weight) * sigmoid(a) + weights.bias
    return a, a


def _ticks_until(network: ObstacleNetwork, x_left: float, x_right: float, on: bool) -> float:
    for tick in range(_MAX_WAIT_TICKS):
        left, _ = network.step_sides(x_left, x_right)
        if (left > 0.0) == on:
            return float(tick + 1)
    return math.inf


def measure_obstacle_characteristics(
    weights: ObstacleWeights = DEFAULT_OBSTACLE_WEIGHTS,
) -> dict[str, float]:
    """The switching behaviour of one side (the other side's reading 0 unless stated).

    - ``on_threshold`` / ``off_threshold``: x_L at which o_L becomes > 0 on a slow up-ramp
      from rest, and 0 again on the slow down-ramp after a hold at 1 (nan if never);
    - ``step_on_ticks``: from rest, x_L steps to 1: ticks until o_L > 0 (counting the step's);
    - ``release_ticks``: after a hold at 1, x_L drops to 0: ticks until o_L = 0;
    - ``shortest_pulse_ticks``: the fewest ticks at x_L = 1 (from rest) that switch o_L on,
      during the pulse or in the 100 ticks at 0 after it (pulses of 1 to 19 ticks; inf if
      none does);
    - ``held_off_by_other``: 1.0 if, with o_R on, x_L = 1 for 200 ticks leaves o_L at 0;
    - ``tie_winner_output``: both sides step to 1 together, left 1 tick earlier; o_R after 200
      ticks (0 means the earlier side won and held the other off).
    """
    weights.validate()
    network = ObstacleNetwork(weights)
    steps = round(1.0 / _RAMP_STEP_PER_TICK)
    on_threshold = off_threshold = math.nan
    for k in range(steps + 1):
        x = k * _RAMP_STEP_PER_TICK
        if network.step_sides(x, 0.0)[0] > 0.0:
            on_threshold = x
            break
    for _ in range(_HOLD_TICKS):
        network.step_sides(1.0, 0.0)
    for k in range(steps, -1, -1):
        x = k * _RAMP_STEP_PER_TICK
        if network.step_sides(x, 0.0)[0] == 0.0:
            off_threshold = x
            break

    network.reset()
    step_on = _ticks_until(network, 1.0, 0.0, on=True)
    for _ in range(_HOLD_TICKS):
        network.step_sides(1.0, 0.0)
    release = _ticks_until(network, 0.0, 0.0, on=False)

    shortest = math.inf
    for pulse in range(1, 20):
        network.reset()
        ever_on = False
        for tick in range(pulse + 100):
            ever_on |= network.step_sides(1.0 if tick < pulse else 0.0, 0.0)[0] > 0.0
        if ever_on:
            shortest = float(pulse)
            break

    network.reset()
    for _ in range(_HOLD_TICKS):
        network.step_sides(0.0, 1.0)
    left_on = False
    for _ in range(_HOLD_TICKS):
        left_on |= network.step_sides(1.0, 1.0)[0] > 0.0

    network.reset()
    network.step_sides(1.0, 0.0)
    for _ in range(_HOLD_TICKS):
        _, right = network.step_sides(1.0, 1.0)

    return {
        "on_threshold": on_threshold,
        "off_threshold": off_threshold,
        "hysteresis_width": on_threshold - off_threshold,
        "step_on_ticks": step_on,
        "release_ticks": release,
        "shortest_pulse_ticks": shortest,
        "held_off_by_other": 0.0 if left_on else 1.0,
        "tie_winner_output": right,
    }
