"""The predator scenario: a portable speaker that sneaks up behind the robot, N times.

The speaker is a dynamic cylinder held by a force-limited fixed constraint whose pivot the
scenario moves once per tick (it never teleports near the robot: only at the start of an attack,
``start_distance_m`` away). Each attack:

0. ``lead`` (only with ``sound_lead_s`` > 0 and a protocol whose sound starts with the attack):
   the speaker sounds at its start point for ``sound_lead_s`` before it moves.
1. ``approach``: the pivot heads for the point ``stop_distance_m`` behind the tail tip, along the
   robot's heading, at the attack's approach speed (it never pushes the robot: the stand-off is
   kept, backing off at ``retreat_speed_m_s`` if the robot backs up).
2. The approach ends by the ``attack_end`` rule (protocols.py): ``pursuit`` (default) when the
   robot has outrun the speaker or been caught, ``give_up`` (the older rule) when the speaker has
   not closed in for ``give_up_after_s`` or after ``max_attack_s``. Then ``retreat``: moving away
   at ``retreat_speed_m_s`` until ``retreat_distance_m`` away.
3. ``pause`` for ``pause_s`` (the speaker stands still), then the next attack.

When the sound plays is the ``protocol`` (protocols.py): in the default ``delay`` it is on from
the start of the attack until it ends, as before the protocols existed. After the last retreat
(and any sound the protocol plays in the pause) the phase is ``finished`` (silent, still).

With the jitters at 0 (the default) the scenario draws nothing at random; otherwise each attack's
start distance, approach speed and pause are drawn from ``rng`` (seeded by the simulation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from amos_common.fields import described
from amos_common.names import SCENARIO_PROTOCOLS
from amos_common.validation import finite
from amos_description.geometry import horizontal

from amos_sim_bridge.protocols import (
    ATTACK_END_RULES,
    CS_ONLY_STAND_OFF_M,
    DEFAULT_ATTACK_END,
    DEFAULT_PROTOCOL,
    OTHER_TONE_HZ,
    SOUND_IN_PAUSE,
    SOUND_WITH_ATTACK,
    ApproachMonitor,
    ClosingSpeed,
    check_protocol,
    pause_sound_duration,
    stand_off,
    trace_sound_ends,
)
from amos_sim_bridge.sensors import SoundSource

#: A retreat ends after this long even if the robot keeps up with the speaker.
MAX_RETREAT_S = 10.0
#: The scenario's random draws come from this stream of the simulation's seed (the sensor noise
#: has its own), so that turning a jitter on leaves the noise as it was.
SCENARIO_RNG_STREAM = 1
#: The speaker floats this far above the ground (its constraint carries its weight), so that
#: ground friction does not make its motion jerky.
HOVER_M = 0.003


def scenario_rng(seed: int) -> np.random.Generator:
    """The scenario's random generator for the simulation seed ``seed``."""
    return np.random.default_rng([int(seed), SCENARIO_RNG_STREAM])


@dataclass(frozen=True)
class ScenarioConfig:
    """The predator scenario (distances from the tail tip to the speaker's surface)."""

    attacks: int = described(6, "number of attacks")
    tones_hz: tuple[float, ...] = described(
        (300.0,), "tone of each attack, cycled when shorter than attacks", "Hz"
    )
    start_distance_m: float = described(
        1.0, "an attack starts this far behind the tail tip, along the robot's heading", "m"
    )
    approach_speed_m_s: float = described(
        0.14, "speed at which the speaker approaches (walking faster is escaping)", "m/s"
    )
    give_up_after_s: float = described(
        2.5,
        "the speaker gives up after this long without closing in (pursuit: only when it stands "
        "at its stand-off, having caught the robot)",
        "s",
    )
    max_attack_s: float = described(
        40.0, "give_up rule: the speaker gives up after this long in any case", "s"
    )
    pause_s: float = described(4.0, "pause between the end of a retreat and the next attack", "s")
    first_attack_at_s: float = described(3.0, "sim time of the first attack", "s")
    stop_distance_m: float = described(
        0.10, "stand-off: the speaker stops this far behind the tail tip (inside IR7's range)", "m"
    )
    min_progress_m: float = described(
        0.01, "closing in means a new smallest distance, closer by more than this much", "m"
    )
    retreat_speed_m_s: float = described(0.3, "speed of the speaker's retreat", "m/s")
    retreat_distance_m: float = described(1.5, "a retreat ends this far from the robot", "m")
    sound_level: float = described(
        1.0, "sound level of the speaker (1 = the reference the AW mapping is calibrated for)"
    )
    speaker_mass_kg: float = described(0.5, "mass of the speaker body", "kg")
    speaker_radius_m: float = described(0.05, "radius of the speaker cylinder", "m")
    speaker_height_m: float = described(0.20, "height of the speaker cylinder", "m")
    speaker_max_force_n: float = described(
        12.0, "the constraint moving the speaker never exerts more than this", "N"
    )
    park_distance_m: float = described(
        3.0, "before the first attack the speaker waits this far behind the robot's start", "m"
    )
    protocol: str = described(
        DEFAULT_PROTOCOL,
        "conditioning protocol: when the sound plays relative to the approach (docs/science.md)",
        choices=SCENARIO_PROTOCOLS,
    )
    sound_lead_s: float = described(
        0.0,
        "the sound starts this long before the approach (the speaker sounds at its start "
        "point); delay, trace, cs_only, other_tone",
        "s",
    )
    sound_duration_s: float = described(
        0.0,
        "how long the sound plays; 0 = until the attack ends (backward, unpaired: as long as "
        "the approach lasted)",
        "s",
    )
    trace_gap_s: float = described(
        0.0,
        "trace: the sound stops this long before the speaker is due at half IR7's range (about "
        "the US onset); backward: the sound starts this long after the attack ends",
        "s",
    )
    attack_end: str = described(
        DEFAULT_ATTACK_END,
        "pursuit: the speaker keeps coming until the robot outruns it or it has caught the "
        "robot; give_up: the older rule (give_up_after_s without closing in, or max_attack_s)",
        choices=ATTACK_END_RULES,
    )
    outrun_margin_m: float = described(
        0.05,
        "pursuit: the robot has outrun the speaker once the gap exceeds the attack's closest "
        "approach by this much",
        "m",
    )
    pursuit_timeout_s: float = described(
        60.0,
        "pursuit: when the robot has neither outrun the speaker nor been caught after this long, "
        "the speaker closes in at retreat_speed_m_s and catches it (ended_by timeout)",
        "s",
    )
    start_distance_jitter_m: float = described(
        0.0,
        "each attack starts at start_distance_m plus a uniform draw within +- this (seeded)",
        "m",
    )
    approach_speed_jitter: float = described(
        0.0,
        "each attack's approach speed is approach_speed_m_s times 1 plus a uniform draw within "
        "+- this (seeded; 0.1 = +-10 %)",
    )
    pause_jitter_s: float = described(
        0.0, "each pause is pause_s plus a uniform draw within +- this (seeded)", "s"
    )

    def validate(self) -> None:
        if self.attacks < 0:
            raise ValueError(f"scenario: attacks must be >= 0, got {self.attacks}")
        if len(self.tones_hz) == 0 or any(not t > 0 for t in self.tones_hz):
            raise ValueError(
                f"scenario: tones_hz must be positive frequencies, got {self.tones_hz}"
            )
        check_protocol(self.protocol, self.attack_end)
        positive = (
            "outrun_margin_m",
            "pursuit_timeout_s",
            "start_distance_m",
            "approach_speed_m_s",
            "give_up_after_s",
            "max_attack_s",
            "stop_distance_m",
            "retreat_speed_m_s",
            "speaker_mass_kg",
            "speaker_radius_m",
            "speaker_height_m",
            "speaker_max_force_n",
            "park_distance_m",
        )
        for name in positive:
            if not finite(f"scenario: {name}", getattr(self, name)) > 0:
                raise ValueError(f"scenario: {name} must be > 0, got {getattr(self, name)!r}")
        for name in (
            "pause_s",
            "first_attack_at_s",
            "min_progress_m",
            "sound_level",
            "sound_lead_s",
            "sound_duration_s",
            "trace_gap_s",
            "start_distance_jitter_m",
            "approach_speed_jitter",
            "pause_jitter_s",
        ):
            if not finite(f"scenario: {name}", getattr(self, name)) >= 0:
                raise ValueError(f"scenario: {name} must be >= 0, got {getattr(self, name)!r}")
        closest_start = self.start_distance_m - self.start_distance_jitter_m
        if stand_off(self.protocol, self.stop_distance_m) >= closest_start:
            raise ValueError(
                f"scenario: the stand-off (stop_distance_m, or {CS_ONLY_STAND_OFF_M} m in "
                f"cs_only) must be smaller than start_distance_m - start_distance_jitter_m "
                f"({closest_start} m)"
            )
        if self.approach_speed_jitter >= 1.0:
            raise ValueError(
                f"scenario: approach_speed_jitter must be below 1, got {self.approach_speed_jitter}"
            )
        if self.retreat_distance_m <= self.stop_distance_m:
            raise ValueError(
                f"scenario: retreat_distance_m ({self.retreat_distance_m}) must exceed "
                f"stop_distance_m ({self.stop_distance_m})"
            )

    def tone_of(self, attack: int) -> float:
        """The tone (Hz) of attack number ``attack`` (1-based; 0 gives the first tone); 1 kHz
        throughout with the protocol ``other_tone``."""
        if self.protocol == "other_tone":
            return OTHER_TONE_HZ
        return float(self.tones_hz[max(attack - 1, 0) % len(self.tones_hz)])

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class ScenarioStatus:
    """Where the scenario is. ``phase`` is one of ``amos_common.names.SCENARIO_PHASES``;
    ``attack`` the 1-based current (or last) attack, 0 before the first; ``tone_hz`` the tone of
    the current attack (of the first one while waiting)."""

    attack: int
    phase: str
    sound_on: bool
    tone_hz: float
    finished: bool
    #: Smallest predator distance (m) in the current or last attack (inf before the first).
    min_distance_m: float = math.inf
    #: Seconds since the current phase began.
    phase_elapsed_s: float = 0.0
    protocol: str = DEFAULT_PROTOCOL
    #: Why the current or last attack ended (amos_common.names.ATTACK_ENDINGS).
    ended_by: str = "none"
    #: The current (or last) attack's approach speed, m/s (0 before the first).
    approach_speed_m_s: float = 0.0


class Predator:
    """The speaker body, its constraint and the attack state machine."""

    def __init__(
        self,
        client: Any,
        config: ScenarioConfig,
        tail_tip: np.ndarray,
        heading: np.ndarray,
        tick_s: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        config.validate()
        self.config = config
        self._client = client
        self._tick_s = tick_s
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._z = HOVER_M + config.speaker_height_m / 2
        shape = client.createCollisionShape(
            client.GEOM_CYLINDER, radius=config.speaker_radius_m, height=config.speaker_height_m
        )
        visual = client.createVisualShape(
            client.GEOM_CYLINDER,
            radius=config.speaker_radius_m,
            length=config.speaker_height_m,
            rgbaColor=[0.8, 0.15, 0.15, 1.0],
        )
        park = horizontal(tail_tip) - horizontal(heading) * (
            config.park_distance_m + config.speaker_radius_m
        )
        self._pivot = park.copy()
        self.body = client.createMultiBody(
            baseMass=config.speaker_mass_kg,
            baseCollisionShapeIndex=shape,
            baseVisualShapeIndex=visual,
            basePosition=self._pivot3(),
        )
        self._constraint = client.createConstraint(
            self.body, -1, -1, -1, client.JOINT_FIXED, [0, 0, 0], [0, 0, 0], self._pivot3()
        )
        client.changeConstraint(self._constraint, maxForce=config.speaker_max_force_n)
        self.attack = 0
        self.phase = "waiting"
        self._phase_start = 0.0
        self._stand_off = stand_off(config.protocol, config.stop_distance_m)
        self._approach_speed = 0.0
        self._approach_s = 0.0
        self._pause_s = config.pause_s
        self._monitor: ApproachMonitor | None = None
        self._closing = ClosingSpeed()
        self.ended_by = "none"
        # The sound: on now; until when; a start scheduled for later (pause protocols).
        self._sound = False
        self._sound_until = math.inf
        self._sound_due = math.inf
        self._sound_due_s = 0.0
        self._silent_since = 0.0

    # --- queries -----------------------------------------------------------------------

    def position(self) -> np.ndarray:
        """World position of the speaker's centre."""
        return np.asarray(self._client.getBasePositionAndOrientation(self.body)[0], dtype=float)

    def distance(self, tail_tip: np.ndarray) -> float:
        """Horizontal distance from the tail tip to the speaker's side surface (m)."""
        axis = float(np.linalg.norm(horizontal(self.position()) - horizontal(tail_tip)))
        return axis - self.config.speaker_radius_m

    @property
    def sound_on(self) -> bool:
        return self._sound

    def sound_sources(self) -> list[SoundSource]:
        if not self.sound_on:
            return []
        return [
            SoundSource(self.position(), self.config.tone_of(self.attack), self.config.sound_level)
        ]

    def status(self, time: float) -> ScenarioStatus:
        return ScenarioStatus(
            attack=self.attack,
            phase=self.phase,
            sound_on=self.sound_on,
            tone_hz=self.config.tone_of(self.attack),
            finished=self.phase == "finished",
            min_distance_m=self._monitor.min_distance_m if self._monitor else math.inf,
            phase_elapsed_s=time - self._phase_start,
            protocol=self.config.protocol,
            ended_by=self.ended_by,
            approach_speed_m_s=self._approach_speed,
        )

    # --- the state machine (once per tick, after the physics) --------------------------

    def update(self, time: float, tail_tip: np.ndarray, heading: np.ndarray) -> None:
        """Advance the scenario to ``time`` given the robot's tail tip and heading (world)."""
        config = self.config
        tip = horizontal(tail_tip)
        forward = horizontal(heading)
        norm = float(np.linalg.norm(forward))
        forward = forward / norm if norm > 1e-9 else np.array([1.0, 0.0])
        elapsed = time - self._phase_start
        self._update_sound(time)

        if self.phase == "waiting":
            if time >= config.first_attack_at_s and config.attacks > 0:
                self._start_attack(time, tip, forward)
            elif time >= config.first_attack_at_s:
                self._finish(time)
        elif self.phase == "lead":
            if elapsed >= config.sound_lead_s:
                self._begin_approach(time, self.distance(tail_tip))
        elif self.phase == "approach":
            distance = self.distance(tail_tip)
            closing = self._closing.update(time, distance)
            if (
                config.protocol == "trace"
                and self._sound
                and trace_sound_ends(distance, closing, config.trace_gap_s)
            ):
                self._sound_off(time)
            assert self._monitor is not None
            ending = self._monitor.update(time, distance)
            if ending != "none":
                self._end_attack(time, ending)
            else:
                self._approach(tip, forward, lunge=self._monitor.lunging)
        elif self.phase == "retreat":
            if self.distance(tail_tip) >= config.retreat_distance_m or elapsed >= MAX_RETREAT_S:
                last = self.attack >= config.attacks
                if last and not self._sound_pending() and config.protocol not in SOUND_IN_PAUSE:
                    self._finish(time)
                else:
                    self._start_pause(time)
            else:
                away = self._pivot - tip
                length = float(np.linalg.norm(away))
                direction = away / length if length > 1e-9 else -forward
                self._move_pivot(self._pivot + direction * config.retreat_speed_m_s * self._tick_s)
        elif self.phase == "pause":
            if self._sound:
                # Keep the distance while sounding, so that the robot hears it as loud as when
                # the speaker turned away.
                self._move_towards(
                    tip - forward * (config.retreat_distance_m + config.speaker_radius_m),
                    config.retreat_speed_m_s,
                )
            quiet = not self._sound_pending() and time - self._silent_since >= self._pause_s
            if quiet and elapsed >= self._pause_s:
                if self.attack >= config.attacks:
                    self._finish(time)
                else:
                    self._start_attack(time, tip, forward)

    def _set_phase(self, phase: str, time: float) -> None:
        self.phase = phase
        self._phase_start = time

    def _finish(self, time: float) -> None:
        self._sound_off(time)
        self._set_phase("finished", time)

    def _jittered(self, value: float, jitter: float) -> float:
        return value + float(self._rng.uniform(-jitter, jitter)) if jitter > 0 else value

    def _start_attack(self, time: float, tip: np.ndarray, forward: np.ndarray) -> None:
        config = self.config
        self.attack += 1
        self.ended_by = "none"
        start_distance = self._jittered(config.start_distance_m, config.start_distance_jitter_m)
        self._approach_speed = config.approach_speed_m_s * self._jittered(
            1.0, config.approach_speed_jitter
        )
        start = tip - forward * (start_distance + config.speaker_radius_m)
        # Teleporting is safe here: the start lies start_distance_m from the robot.
        self._pivot = start
        self._client.resetBasePositionAndOrientation(self.body, self._pivot3(), [0, 0, 0, 1])
        self._client.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
        self._move_pivot(start)
        if config.protocol in SOUND_WITH_ATTACK:
            duration = config.sound_duration_s
            self._sound_on(time, duration if duration > 0 else math.inf)
            if config.sound_lead_s > 0:
                self._monitor = None
                self._set_phase("lead", time)
                return
        self._begin_approach(time, start_distance)

    def _begin_approach(self, time: float, distance: float) -> None:
        config = self.config
        self._monitor = ApproachMonitor(
            rule=config.attack_end,
            start_time=time,
            start_distance_m=distance,
            stand_off_m=self._stand_off,
            give_up_after_s=config.give_up_after_s,
            max_attack_s=config.max_attack_s,
            min_progress_m=config.min_progress_m,
            outrun_margin_m=config.outrun_margin_m,
            pursuit_timeout_s=config.pursuit_timeout_s,
        )
        self._closing = ClosingSpeed()
        self._set_phase("approach", time)

    def _end_attack(self, time: float, ending: str) -> None:
        config = self.config
        self.ended_by = ending
        self._approach_s = time - self._monitor.start_time
        if config.protocol in SOUND_WITH_ATTACK:
            self._sound_off(time)  # the sound never outlasts its attack
        elif config.protocol == "backward":
            self._schedule_sound(time + config.trace_gap_s)
        self._set_phase("retreat", time)

    def _start_pause(self, time: float) -> None:
        config = self.config
        self._pause_s = max(0.0, self._jittered(config.pause_s, config.pause_jitter_s))
        if config.protocol == "unpaired":
            self._schedule_sound(time + float(self._rng.uniform(0.0, config.pause_s)))
        self._set_phase("pause", time)

    # --- the sound -------------------------------------------------------------------------

    def _sound_on(self, time: float, duration_s: float) -> None:
        self._sound = True
        self._sound_until = time + duration_s

    def _sound_off(self, time: float) -> None:
        if self._sound:
            self._silent_since = time
        self._sound = False
        self._sound_until = math.inf

    def _schedule_sound(self, at: float) -> None:
        self._sound_due = at
        self._sound_due_s = pause_sound_duration(self.config.sound_duration_s, self._approach_s)

    def _sound_pending(self) -> bool:
        return self._sound or math.isfinite(self._sound_due)

    def _update_sound(self, time: float) -> None:
        if time >= self._sound_due:
            self._sound_due = math.inf
            self._sound_on(time, self._sound_due_s)
        if self._sound and time >= self._sound_until:
            self._sound_off(time)

    # --- moving the speaker ----------------------------------------------------------------

    def _approach(self, tip: np.ndarray, forward: np.ndarray, lunge: bool = False) -> None:
        config = self.config
        target = tip - forward * (self._stand_off + config.speaker_radius_m)
        surface = float(np.linalg.norm(self._pivot - tip)) - config.speaker_radius_m
        fast = lunge or surface < self._stand_off
        speed = config.retreat_speed_m_s if fast else self._approach_speed
        self._move_towards(target, speed)

    def _move_towards(self, target: np.ndarray, speed: float) -> None:
        offset = target - self._pivot
        length = float(np.linalg.norm(offset))
        if length < 1e-9:
            return
        step = min(length, speed * self._tick_s)
        self._move_pivot(self._pivot + offset / length * step)

    def _move_pivot(self, pivot: np.ndarray) -> None:
        self._pivot = np.asarray(pivot, dtype=float)
        self._client.changeConstraint(
            self._constraint,
            jointChildPivot=self._pivot3(),
            jointChildFrameOrientation=[0, 0, 0, 1],
            maxForce=self.config.speaker_max_force_n,
        )

    def _pivot3(self) -> list[float]:
        return [float(self._pivot[0]), float(self._pivot[1]), self._z]
