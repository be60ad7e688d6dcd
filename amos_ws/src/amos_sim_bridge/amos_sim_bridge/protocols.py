"""Conditioning protocols and the attack-ending rules of the predator scenario (pure Python).

An attack is the speaker's approach from behind; the CS is its sound (heard through AW), the US
the speaker coming close enough for the rear infrared IR7. The protocol says when the sound
plays relative to the approach (docs/science.md, "Protocols"):

=============  ===============================================================================
delay          the sound starts ``sound_lead_s`` before the approach and lasts
               ``sound_duration_s`` (0: until the attack ends). The default, the paper's setup.
trace          as delay, but the sound stops ``trace_gap_s`` before the speaker is due at half
               IR7's range, where IR7 reads 0.5 and the preprocessing switches the US on
               (predicted from how fast it closes in): CS, a silent gap, then US.
backward       a silent approach; the sound starts ``trace_gap_s`` after the attack ends (US
               first, then CS) and lasts ``sound_duration_s`` (0: as long as the approach did).
unpaired       a silent approach; the sound plays in the pause between attacks, at a random
               time drawn from the seed, for ``sound_duration_s`` (0: as long as the approach).
cs_only        the sound as in delay, but the speaker keeps outside IR7's range: no US.
us_only        a silent approach: the US alone.
other_tone     as delay, with a 1 kHz tone (AW is tuned to 300 Hz).
=============  ===============================================================================

Sound played in the pause (backward, unpaired) is followed by ``pause_s`` of silence before the
next attack, and the speaker stays ``retreat_distance_m`` behind the robot while it plays.

How an attack ends (``attack_end``; docs/science.md, "How an attack ends"):

- ``pursuit`` (default): the speaker keeps coming until the robot has outrun it, i.e. the gap
  has grown ``outrun_margin_m`` beyond the closest approach of this attack, or until it has
  caught the robot: it stands within ``CATCH_MARGIN_M`` of its stand-off and has not closed in
  for ``give_up_after_s``. A robot slower than the speaker is therefore always reached: the US
  always comes while the robot cannot escape. A robot that keeps the speaker's pace so closely
  that neither happens within ``pursuit_timeout_s`` is caught all the same: the speaker then
  closes in at ``retreat_speed_m_s`` (its hand lunges) and the attack ends as ``timeout``.
- ``give_up`` (the behaviour before this rule): the speaker gives up when it has not closed in
  for ``give_up_after_s``, or after ``max_attack_s``. A robot a little slower than the speaker
  is then never reached within ``max_attack_s``: no US, and learning stalls below the escape
  threshold (the learning trap).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from amos_common.names import SCENARIO_PROTOCOLS

from amos_sim_bridge.sensors import REAR_IR_RANGE_M

ATTACK_END_RULES = ("pursuit", "give_up")
DEFAULT_PROTOCOL = SCENARIO_PROTOCOLS[0]
DEFAULT_ATTACK_END = ATTACK_END_RULES[0]
#: The tone of ``other_tone`` (AW's band-pass gives it at most 0.1).
OTHER_TONE_HZ = 1000.0
#: ``cs_only``: the speaker's stand-off, 0.15 m outside IR7's range.
CS_ONLY_STAND_OFF_M = REAR_IR_RANGE_M + 0.15
#: ``pursuit``: the speaker has caught the robot when it stands within this of its stand-off
#: (0.15 m from the tail tip by default, where IR7 reads 0.57, above the US threshold).
CATCH_MARGIN_M = 0.05
#: ``trace``: the closing speed is measured over this long.
CLOSING_WINDOW_S = 1.0
#: ``trace``: the gap is counted to the speaker's arrival here, at half IR7's range, where IR7
#: reads 0.5: about where the preprocessing (on-threshold 0.42 and a 4-tick delay) switches the
#: US on, so that the gap is close to the one between the sound's end and the US onset.
TRACE_REFERENCE_M = REAR_IR_RANGE_M / 2

#: The protocols whose sound starts with the attack (lead, approach).
SOUND_WITH_ATTACK = ("delay", "trace", "cs_only", "other_tone")
#: The protocols whose sound plays in the pause after the attack.
SOUND_IN_PAUSE = ("backward", "unpaired")


def check_protocol(protocol: str, attack_end: str) -> None:
    if protocol not in SCENARIO_PROTOCOLS:
        raise ValueError(
            f"scenario: protocol must be one of {', '.join(SCENARIO_PROTOCOLS)}, got {protocol!r}"
        )
    if attack_end not in ATTACK_END_RULES:
        raise ValueError(
            f"scenario: attack_end must be one of {', '.join(ATTACK_END_RULES)}, got {attack_end!r}"
        )


def stand_off(protocol: str, stop_distance_m: float) -> float:
    """How close the speaker comes (m from the tail tip) under ``protocol``."""
    return max(stop_distance_m, CS_ONLY_STAND_OFF_M) if protocol == "cs_only" else stop_distance_m


class ClosingSpeed:
    """How fast the gap shrinks (m/s, > 0 closing), over the last ``CLOSING_WINDOW_S``."""

    def __init__(self, window_s: float = CLOSING_WINDOW_S) -> None:
        self._window_s = window_s
        self._samples: deque[tuple[float, float]] = deque()

    def update(self, time: float, distance: float) -> float:
        self._samples.append((time, distance))
        while len(self._samples) > 2 and time - self._samples[1][0] >= self._window_s:
            self._samples.popleft()
        t0, d0 = self._samples[0]
        return (d0 - distance) / (time - t0) if time > t0 else 0.0


def trace_sound_ends(distance_m: float, closing_m_s: float, gap_s: float) -> bool:
    """``trace``: whether the speaker is due at ``TRACE_REFERENCE_M`` within ``gap_s`` (or
    already there)."""
    if distance_m <= TRACE_REFERENCE_M:
        return True
    return closing_m_s > 0 and (distance_m - TRACE_REFERENCE_M) <= closing_m_s * gap_s


@dataclass
class ApproachMonitor:
    """Decides when an approach ends (``attack_end`` rule above); one per approach.

    ``update(time, distance)`` returns the ending (a name of
    ``amos_common.names.ATTACK_ENDINGS``), "none" while the approach goes on.
    """

    rule: str
    start_time: float
    start_distance_m: float
    stand_off_m: float
    give_up_after_s: float
    max_attack_s: float
    min_progress_m: float
    outrun_margin_m: float
    pursuit_timeout_s: float

    def __post_init__(self) -> None:
        #: pursuit: the timeout has passed and the speaker closes in fast.
        self.lunging = False
        #: Closing in = a new smallest distance, closer by more than min_progress_m.
        self.min_distance_m = self.start_distance_m
        self.last_progress = self.start_time
        #: The exact closest approach so far (for the outrun margin).
        self.closest_m = self.start_distance_m

    def update(self, time: float, distance: float) -> str:
        if distance < self.min_distance_m - self.min_progress_m:
            self.min_distance_m = distance
            self.last_progress = time
        self.closest_m = min(self.closest_m, distance)
        stalled = time - self.last_progress >= self.give_up_after_s
        elapsed = time - self.start_time
        if self.rule == "give_up":
            if stalled:
                return "gave_up"
            return "timeout" if elapsed >= self.max_attack_s else "none"
        if distance >= self.closest_m + self.outrun_margin_m and not self.lunging:
            return "outrun"
        if stalled and distance <= self.stand_off_m + CATCH_MARGIN_M:
            return "timeout" if self.lunging else "caught"
        if elapsed >= self.pursuit_timeout_s and not self.lunging:
            self.lunging = True
            self.last_progress = time
        return "none"


def pause_sound_duration(sound_duration_s: float, approach_s: float) -> float:
    """Length of a sound played in the pause: ``sound_duration_s``, or, when it is 0, as long as
    the attack's approach lasted (the same exposure to the sound as in delay conditioning)."""
    return sound_duration_s if sound_duration_s > 0 else max(approach_s, 0.0)
