"""ico_node: CS and US in, the plastic weight rho1 and the learner output v out, once per tick.

rho1 is stored in ``weight_file`` whenever it changes (atomically) and restored at start, so a
crash or restart never loses what was learned.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from amos_common.diagnostics import (
    ERROR,
    WARN,
    DiagnosticsPublisher,
    EventCounts,
    Report,
    counts_report,
)
from amos_common.lifecycle import run_node
from amos_common.loggers import input_loggers
from amos_common.names import DEFAULT_NAMESPACE, WARN_THROTTLE_S, NodeNames, Topics
from amos_common.parameters import ParamSpec, ValidatedParameters
from amos_common.qos import LATCHED_QOS, TICK_QOS
from amos_common.tick_clock import tick_clock
from amos_common.ticks import TickJoiner
from amos_common.validation import checked_value
from rclpy.node import Node
from std_msgs.msg import Float32
from std_srvs.srv import Trigger

from amos_learning.filters import (
    DEFAULT_FILTER_HZ,
    DEFAULT_FILTER_Q,
    DEFAULT_INPUT_FILTER,
    INPUT_FILTERS,
    MIN_FILTER_Q,
    Resonator,
)
from amos_learning.ico import DEFAULT_MU, DEFAULT_RHO0, DEFAULT_RHO1_MAX, IcoLearner
from amos_learning.weight_store import WeightStore, default_weight_file

#: Upper ends of the ranges (ours; the paper gives only mu = 0.35 and rho0 = 1). One paired
#: onset adds mu, so a mu of 2 fills the default ceiling in one trial; with rho0 and rho1_max at
#: most 4, v = rho0*u0 + rho1*u1 stays within 8, well inside the V_LIMIT cpg_node accepts.
MU_MAX = 2.0
RHO0_MAX = 4.0
RHO1_LIMIT = 4.0

PARAMETERS = (
    ParamSpec(
        "mu",
        DEFAULT_MU,
        "learning rate: one paired US onset adds mu to rho1",
        minimum=0.0,
        maximum=MU_MAX,
    ),
    ParamSpec(
        "rho0",
        DEFAULT_RHO0,
        "fixed weight of the reflex input u0 (US)",
        minimum=0.0,
        maximum=RHO0_MAX,
    ),
    ParamSpec(
        "rho1_max",
        DEFAULT_RHO1_MAX,
        "ceiling of rho1: learning stops there (docs/model.md D13); never below the learned rho1",
        minimum=0.0,
        maximum=RHO1_LIMIT,
    ),
    ParamSpec(
        "rho1_initial",
        0.0,
        "rho1 at first start and after ~/reset (at most rho1_max)",
        minimum=0.0,
        maximum=RHO1_LIMIT,
    ),
    ParamSpec("learning_enabled", True, "whether rho1 may change"),
    ParamSpec(
        "input_timeout_s",
        1.0,
        "a tick after a longer silence of cs/us is not learned from (stale input); in simulated "
        "time (/clock) wherever a simulation publishes it, else in wall time",
        unit="s",
        minimum=0.01,
    ),
    ParamSpec(
        "input_filter",
        DEFAULT_INPUT_FILTER,
        "none: the inputs as they come (one paired US onset adds mu); resonator: both inputs "
        "through ICO's resonator first, so the change depends on the CS-US interval",
        choices=INPUT_FILTERS,
    ),
    ParamSpec(
        "filter_hz",
        DEFAULT_FILTER_HZ,
        "resonance frequency f of the resonator (input_filter resonator), at the 14 Hz tick",
        unit="Hz",
        minimum=0.01,
        maximum=5.0,
    ),
    ParamSpec(
        "filter_q",
        DEFAULT_FILTER_Q,
        f"quality factor Q of the resonator; must exceed {MIN_FILTER_Q}",
        minimum=MIN_FILTER_Q,
    ),
    ParamSpec(
        "weight_file",
        "",
        "file where rho1 is stored and restored; empty = not stored",
        read_only=True,
    ),
)


class IcoNode(Node):
    """The learner neuron v = rho0*u0 + rho1*u1 with u0 = US, u1 = CS.

    ``store_by_default``: weight_file defaults to $ROS_HOME/amos/<namespace>/rho1.json instead of
    empty (the bring-ups keep the weight: the launch file, run_nodes.sh, amos_controller);
    ``-p weight_file:=...`` or a params file still decides, and empty turns storing off."""

    def __init__(self, store_by_default: bool = False, **node_options: Any) -> None:
        node_options.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NodeNames.ICO, **node_options)
        self._learner = IcoLearner()
        self._filter_settings: tuple[str, float, float] | None = None
        specs = PARAMETERS
        if store_by_default:
            stored = str(default_weight_file(self.get_namespace()))
            specs = tuple(
                replace(spec, default=stored) if spec.name == "weight_file" else spec
                for spec in PARAMETERS
            )
        self.params = ValidatedParameters(self, specs, check=self._check, apply=self._apply)
        self._apply(self.params.values)
        self._store = (
            WeightStore(self.params["weight_file"]) if self.params["weight_file"] else None
        )
        self._unsaved = False
        self._events = EventCounts()
        #: What happened to the weight file at start, for the diagnostics (None: nothing).
        self._store_problem: str | None = None
        self._store_error: str | None = None
        #: (sim time?, time in s) of the last tick, for the staleness check.
        self._last_tick: tuple[bool, float] | None = None
        self._learner.reset(self._initial_rho1())
        self._held = {"cs": 0.0, "us": 0.0}
        # Inputs refused since the last tick: that tick holds a guess and is not learned from.
        self._refused: set[str] = set()
        # One logger per input, so that one faulty input's throttled warning never hides another's.
        self._input_loggers = input_loggers(self, self._held)
        self._joiner = TickJoiner(("cs", "us"))
        # Before the input subscriptions (a waitset executor then takes a tick's clock first).
        self._tick_clock = tick_clock(self)
        self._rho1_pub = self.create_publisher(Float32, Topics.RHO1, LATCHED_QOS)
        self._v_pub = self.create_publisher(Float32, Topics.V, TICK_QOS)
        self.create_subscription(Float32, Topics.CS, lambda m: self._on_input("cs", m), TICK_QOS)
        self.create_subscription(Float32, Topics.US, lambda m: self._on_input("us", m), TICK_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self._diagnostics = DiagnosticsPublisher(self, self._report)
        self._rho1_pub.publish(Float32(data=self._learner.rho1))

    def _check(self, values: dict[str, Any]) -> None:
        """Refuse (ValueError) the resonator's f and Q when they make no filter (checked even
        while input_filter is none, so that a later switch cannot fail), rho1_initial above the
        ceiling, and a ceiling below the learned rho1 (it would unlearn)."""
        Resonator(values["filter_hz"], values["filter_q"])
        if values["rho1_initial"] > values["rho1_max"]:
            raise ValueError(
                f"rho1_initial ({values['rho1_initial']}) must not exceed rho1_max "
                f"({values['rho1_max']})"
            )
        if values["rho1_max"] < self._learner.rho1:
            raise ValueError(
                f"rho1_max = {values['rho1_max']} is below the learned rho1 = "
                f"{self._learner.rho1}; reset rho1 first (~/reset) to lower the ceiling"
            )

    def _apply(self, values: dict[str, Any]) -> None:
        self._learner.rho1_max = values["rho1_max"]
        wanted = (values["input_filter"], values["filter_hz"], values["filter_q"])
        if wanted != self._filter_settings:
            self._learner.set_input_filter(*wanted)
            if self._filter_settings is not None:
                self.get_logger().info(
                    f"input filter now {wanted[0]} (f = {wanted[1]} Hz, Q = {wanted[2]}), "
                    "starting from rest"
                )
            self._filter_settings = wanted
        self._learner.mu = values["mu"]
        self._learner.rho0 = values["rho0"]
        self._learner.learning_enabled = values["learning_enabled"]

    def _initial_rho1(self) -> float:
        initial = self.params["rho1_initial"]
        if self._store is None:
            self.get_logger().info(f"rho1 = {initial} (weight_file empty: not stored)")
            return initial
        result = self._store.load()
        if result.problem is not None and result.moved_to is None:
            # It could not be moved aside: never overwrite what may be a learned weight.
            self.get_logger().error(
                f"weight file {self._store.path} unusable ({result.problem}) and could not be "
                f"moved aside: rho1 will NOT be stored this run; starting from {initial}"
            )
            self._store_problem = f"weight file unusable and not moved aside: {result.problem}"
            self._store = None
            return initial
        if result.problem is not None:
            self.get_logger().error(
                f"weight file {self._store.path} unusable: {result.problem}; "
                f"moved aside to {result.moved_to}; starting from rho1_initial = {initial}"
            )
            self._store_problem = f"weight file unusable, moved aside to {result.moved_to}"
        if result.rho1 is None:
            self.get_logger().info(f"rho1 = {initial} (nothing stored in {self._store.path} yet)")
            return initial
        if result.rho1 > self._learner.rho1_max:
            # A weight learned before the ceiling existed, or under a higher one.
            self.get_logger().warning(
                f"rho1 = {result.rho1} restored from {self._store.path} is above rho1_max = "
                f"{self._learner.rho1_max}: using rho1_max (the file keeps {result.rho1} until "
                "rho1 next changes)"
            )
            return self._learner.rho1_max
        self.get_logger().info(f"rho1 = {result.rho1} restored from {self._store.path}")
        return result.rho1

    def _on_input(self, name: str, message: Float32) -> None:
        try:
            self._held[name] = checked_value(message.data, 0.0, 1.0)
        except ValueError as error:
            self._refused.add(name)
            self._events.add(f"{name}_refused")
            self._input_loggers[name].warning(
                f"{name} refused ({error}); holding {self._held[name]:g}, not learning from "
                "this tick",
                throttle_duration_sec=WARN_THROTTLE_S,
            )
        tick = self._joiner.offer(name, self._held[name])
        if tick is None:
            return
        refused, self._refused = self._refused, set()
        before = self._learner.rho1
        fresh = self._fresh_tick()
        v = self._learner.step(u0=tick["us"], u1=tick["cs"], learn=fresh and not refused)
        if self._learner.rho1 != before:
            at_ceiling = self._learner.rho1 == self._learner.rho1_max
            self.get_logger().info(
                f"US onset with CS on: rho1 {before:.4g} -> {self._learner.rho1:.4g}"
                + (" (the ceiling rho1_max: learning stops here)" if at_ceiling else "")
            )
            self._unsaved = True
        self._save_if_needed()
        self._rho1_pub.publish(Float32(data=self._learner.rho1))
        self._v_pub.publish(Float32(data=v))

    def _fresh_tick(self) -> bool:
        """Whether this tick follows the previous one within ``input_timeout_s``.

        The first tick after a (re)start, or after the input was silent (the node upstream died,
        or the simulation restarted), has no fresh previous US sample: no derivative, so no
        learning, from it. Time is the simulated time of the newest tick (/clock) wherever a
        simulation publishes one, so that a process that stalls in lockstep (the whole graph
        waits for it) makes no silence; the monotonic wall clock where none does."""
        sim_time = self._tick_clock.seconds
        now = sim_time if sim_time is not None else time.monotonic()
        last, self._last_tick = self._last_tick, (sim_time is not None, now)
        if last is None:
            return False
        if last[0] != (sim_time is not None):
            return False  # the first /clock: the two times do not compare
        gap = now - last[1]
        if 0.0 <= gap <= self.params["input_timeout_s"]:
            return True
        self._events.add("silences")
        what = "simulated" if sim_time is not None else "wall"
        reason = (
            f"the simulated clock went back by {-gap:.2f} s (a new simulation?)"
            if gap < 0
            else f"input was silent for {gap:.1f} s ({what} time)"
        )
        self.get_logger().warning(f"{reason}: not learning from the first tick after it")
        return False

    def _save_if_needed(self) -> None:
        if self._store is None:
            self._unsaved = False
            return
        if not self._unsaved:
            return
        try:
            self._store.save(self._learner.rho1)
            self._unsaved = False
            self._store_error = None
        except OSError as error:
            self._store_error = str(error)
            # Keep the learned value in memory and try again next tick.
            self.get_logger().error(
                f"could not store rho1 = {self._learner.rho1} in {self._store.path}: {error}",
                throttle_duration_sec=WARN_THROTTLE_S,
            )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        before = self._learner.rho1
        self._learner.reset(self.params["rho1_initial"])
        self._unsaved = True
        self._save_if_needed()
        self._rho1_pub.publish(Float32(data=self._learner.rho1))
        response.success = not self._unsaved
        response.message = f"rho1 reset from {before:g} to {self._learner.rho1:g}"
        if self._unsaved:
            response.message += f" but not stored in {self._store.path} (see the error log)"
        self.get_logger().info(response.message)
        return response

    def _report(self) -> Report:
        report = Report(
            values={
                "rho1": self._learner.rho1,
                "rho1_max": self._learner.rho1_max,
                "learning_enabled": self._learner.learning_enabled,
                "weight_file": str(self._store.path) if self._store else "(not stored)",
                "weight_unsaved": self._unsaved,
            }
        )
        counts_report(self._events.take_window(), self._events.total, report)
        if self._store_error is not None:
            report.worse(ERROR, f"rho1 not stored: {self._store_error}")
        if self._store_problem is not None:
            report.worse(ERROR if self._store is None else WARN, self._store_problem)
        return report

    def close(self) -> None:
        self._save_if_needed()


def main(args: list[str] | None = None) -> int:
    return run_node(IcoNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
