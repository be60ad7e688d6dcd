"""What the experiment shows, computed from the per-tick table (pure numpy).

Definitions (also in the README):
- An attack is the ticks whose scenario attack index is k and whose phase is lead, approach or
  retreat.
- Escaping (fast walking, judged by behaviour, not by v): the robot's forward speed, averaged
  over the last ``ESCAPE_WINDOW_S``, is above the predator's approach speed, so the gap grows.
  (Judging by v would mislead: in the paper profile a v of 0.7 walks the robot backwards.)
- The predator is within IR7 range when the raw IR7 reading is above ``IR7_IN_RANGE`` (0.1,
  ten times the sensor noise: the predator inside 90 % of the IR7 range).
- A US onset is a tick where US goes 0 -> 1.
- ``cs_escape``: the escape began in the attack before any US onset (or with none), with the
  CS on.
- ``escape_lead_s``: (time the predator first came within IR7 range) - (time fast walking
  began); when the predator never came within IR7 range, the end of the attack stands for that
  time, so the figure is the escape's head start over the whole attack. Negative: the escape
  began only after the predator was in range (a reflex escape). None: no escape.
- Speeds: mean forward speed over ticks where v has stayed below ``NORMAL_V`` (normal) or at or
  above 1 (fast) for ``STEADY_S`` seconds.
- Timing of the pairing, per attack: ``cs_onset_to_us_s`` = first US onset - the CS onset before
  it within the attack (the interval T of the learning window; None without both);
  ``cs_offset_to_us_s`` = first US onset - the CS offset before it when the CS was already off
  again (a trace gap as the learner saw it; None when the CS was on at the US onset or never on);
  ``sound_onset_to_us_s``, ``sound_offset_to_us_s`` the same for the speaker's sound itself
  (``sound_on``), before the preprocessing delayed and prolonged it.
- ``paired_us_onsets``: US onsets with the CS on (the onsets the unfiltered rule learns from).
- ``ticks_missing``: ticks the recording lacks (the simulated span at the median tick, minus the
  rows recorded). Not 0 when the recorder could not keep up with the graph (a stalled machine):
  the run's figures are then not to be trusted (the sweep repeats such runs).
- When the table has the scenario's per-attack approach speed (``approach_speed``), each attack's
  escape is judged against it; otherwise against ``escape_speed_m_s``.
- Each figure is rounded as docs/experiment.md states ("precision").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from amos_common.names import ATTACK_ENDINGS, SCENARIO_PHASES

#: About one gait cycle at normal walking (0.66 Hz): the speed swings within a stride.
ESCAPE_WINDOW_S = 1.6
NORMAL_V = 0.05
IR7_IN_RANGE = 0.1
STEADY_S = 1.5
_ATTACK_PHASES = tuple(SCENARIO_PHASES.index(p) for p in ("lead", "approach", "retreat"))


def _onsets(signal: np.ndarray) -> np.ndarray:
    """Indices i where signal goes from < 0.5 at i-1 to >= 0.5 at i."""
    high = signal >= 0.5
    return np.flatnonzero(high[1:] & ~high[:-1]) + 1


def escaped_on_the_sound(attack: Mapping[str, Any]) -> bool:
    """An attack of :func:`attack_metrics` that the robot fled on the sound alone: a CS escape
    and no US onset (the predator never came into IR7 range)."""
    return bool(attack["cs_escape"]) and attack["us_onsets"] == 0


def _steady_mask(v: np.ndarray, t: np.ndarray, condition: np.ndarray) -> np.ndarray:
    mask = np.zeros_like(condition)
    since = -math.inf
    for i in range(len(v)):
        if not condition[i]:
            since = -math.inf
            continue
        if since == -math.inf:
            since = t[i]
        mask[i] = t[i] - since >= STEADY_S
    return mask


def _mean_or_none(values: np.ndarray) -> float | None:
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else None


def _window_mean(values: np.ndarray, t: np.ndarray, window_s: float) -> np.ndarray:
    """Mean of ``values`` over the last ``window_s`` seconds (fewer ticks at the start)."""
    ticks = max(1, round(window_s / np.median(np.diff(t)))) if t.size > 1 else 1
    cumulative = np.concatenate(([0.0], np.cumsum(np.nan_to_num(values))))
    counts = np.minimum(np.arange(1, values.size + 1), ticks)
    return (cumulative[1:] - cumulative[np.arange(values.size) + 1 - counts]) / counts


def attack_metrics(
    columns: Mapping[str, Sequence[float]], escape_speed_m_s: float
) -> list[dict[str, Any]]:
    """Per-attack figures; ``escape_speed_m_s`` is the predator's approach speed."""
    data = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    t = data["t"]
    threshold = np.full(t.shape, float(escape_speed_m_s))
    if "approach_speed" in data:
        known = np.isfinite(data["approach_speed"]) & (data["approach_speed"] > 0)
        threshold[known] = data["approach_speed"][known]
    escaping = _window_mean(data["forward_speed"], t, ESCAPE_WINDOW_S) > threshold
    in_attack = np.isin(data["phase"], _ATTACK_PHASES)
    results = []
    for k in sorted({int(a) for a in data["attack"][in_attack] if a >= 1}):
        idx = np.flatnonzero(in_attack & (data["attack"] == k))
        first, last = idx[0], idx[-1]
        window = slice(first, last + 1)
        us = data["us"][window]
        # An onset at the window's first tick counts only if the US was off just before it.
        previous_us = data["us"][first - 1] if first > 0 else 0.0
        us_onsets = _onsets(np.concatenate(([previous_us], us)))
        fast = np.flatnonzero(escaping[window])
        in_range = np.flatnonzero(data["ir7_raw"][window] > IR7_IN_RANGE)
        escape_start = t[first + fast[0]] if fast.size else None
        cs_at_escape = bool(fast.size and data["cs"][first + fast[0]] >= 0.5)
        first_us = t[first + us_onsets[0] - 1] if us_onsets.size else None
        cs_escape = bool(
            escape_start is not None
            and cs_at_escape
            and (first_us is None or escape_start < first_us)
        )
        reached = t[first + in_range[0]] if in_range.size else t[last]
        distances = data["predator_distance"][window]
        finite = distances[np.isfinite(distances)]
        cs = data["cs"][window] >= 0.5
        onset_to_us, offset_to_us = _pairing_timing(t[window], cs, us_onsets - 1)
        sound_onset_to_us = sound_offset_to_us = None
        if "sound_on" in data:
            sound = np.nan_to_num(data["sound_on"][window]) >= 0.5
            sound_onset_to_us, sound_offset_to_us = _pairing_timing(t[window], sound, us_onsets - 1)
        rho1_before = data["rho1"][first - 1] if first > 0 else 0.0
        ended = data["ended_by"][last] if "ended_by" in data else math.nan
        results.append(
            {
                "index": k,
                "start_s": round(float(t[first]), 3),
                "end_s": round(float(t[last]), 3),
                "us_onsets": int(us_onsets.size),
                "rho1_after": round(float(data["rho1"][last]), 6),
                "min_distance_m": round(float(finite.min()), 4) if finite.size else None,
                "cs_escape": cs_escape,
                "escape_lead_s": None
                if escape_start is None
                else round(float(reached - escape_start), 3),
                "delta_rho1": round(float(data["rho1"][last] - np.nan_to_num(rho1_before)), 6),
                "paired_us_onsets": int(sum(cs[i - 1] for i in us_onsets)),
                "cs_onset_to_us_s": onset_to_us,
                "cs_offset_to_us_s": offset_to_us,
                "sound_onset_to_us_s": sound_onset_to_us,
                "sound_offset_to_us_s": sound_offset_to_us,
                "approach_speed_m_s": round(float(threshold[last]), 4),
                "ended_by": ATTACK_ENDINGS[int(ended)] if math.isfinite(ended) else None,
            }
        )
    return results


def _pairing_timing(
    t: np.ndarray, cs: np.ndarray, us_onsets: np.ndarray
) -> tuple[float | None, float | None]:
    """(first US onset - CS onset before it, first US onset - CS offset before it) in one
    attack's window; ``us_onsets`` are indices into the window."""
    if us_onsets.size == 0:
        return None, None
    at = int(us_onsets[0])
    before = cs[: at + 1]
    rises = _onsets(before)
    starts = np.concatenate(([0], rises)) if before.size and before[0] else rises
    onset = round(float(t[at] - t[starts[-1]]), 3) if starts.size else None
    if before[-1] or not before.any():
        return onset, None
    falls = _onsets(~before)
    return onset, round(float(t[at] - t[falls[-1]]), 3)


def summary(
    columns: Mapping[str, Sequence[float]],
    *,
    profile: str,
    mu: float,
    seed: int,
    wall_time_s: float,
    escape_speed_m_s: float,
    conditions: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """metrics.json: per-attack figures and the overall ones; ``conditions`` (e.g. the protocol
    and the input filter of the run) are added as they are."""
    data = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    attacks = attack_metrics(columns, escape_speed_m_s)
    learned = [a["index"] for a in attacks if escaped_on_the_sound(a)]
    t, v, speed = data["t"], data["v"], data["forward_speed"]
    normal = _steady_mask(v, t, v < NORMAL_V)
    fast = _steady_mask(v, t, v >= 1.0)
    sim_time = float(t[-1] - t[0]) if t.size > 1 else 0.0
    tick = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    expected = round(sim_time / tick) + 1 if tick > 0 else t.size
    return {
        "attacks": attacks,
        "attacks_to_learn": learned[0] if learned else None,
        "speed_normal_m_s": _round(_mean_or_none(speed[normal])),
        "speed_fast_m_s": _round(_mean_or_none(speed[fast])),
        "escape_speed_m_s": escape_speed_m_s,
        "realtime_factor": round(sim_time / wall_time_s, 2) if wall_time_s > 0 else None,
        "sim_time_s": round(sim_time, 2),
        "wall_time_s": round(wall_time_s, 2),
        "profile": profile,
        "mu": mu,
        "seed": seed,
        "rho1_final": _round(float(data["rho1"][-1]) if t.size else None, 6),
        "us_onsets_total": sum(a["us_onsets"] for a in attacks),
        "paired_us_onsets_total": sum(a["paired_us_onsets"] for a in attacks),
        "cs_escapes": len(learned),
        "timeouts": sum(1 for a in attacks if a["ended_by"] == "timeout"),
        "ticks_recorded": int(t.size),
        "ticks_missing": int(max(expected - t.size, 0)),
        **dict(conditions or {}),
    }


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(value, digits)


#: The robot touches a wall or box when it comes this close (m): Bullet's contact margin.
TOUCH_DISTANCE_M = 0.002
#: What :func:`obstacle_summary` adds to metrics.json in a world with walls and boxes.
OBSTACLE_KEYS = ("min_obstacle_distance_m", "obstacle_touch_ticks", "path_length_m")


def path_length(x: Sequence[float], y: Sequence[float], every: int = 14) -> float:
    """Length (m) of the path through every ``every``-th point (one a second at 14 Hz): the
    distance walked, without the sway within a stride."""
    points = np.column_stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)])[::every]
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def obstacle_summary(columns: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """How close the robot came to the walls and boxes, how many ticks it touched them
    (distance at most ``TOUCH_DISTANCE_M``) and how far it walked."""
    distance = np.asarray(columns["obstacle_distance"], dtype=float)
    finite = distance[np.isfinite(distance)]
    return {
        "min_obstacle_distance_m": round(float(finite.min()), 4) if finite.size else None,
        "obstacle_touch_ticks": int(np.count_nonzero(finite <= TOUCH_DISTANCE_M)),
        "path_length_m": round(path_length(columns["x"], columns["y"]), 2),
    }
