"""The predator scenario's settings (amos_sim_bridge.predator.ScenarioConfig): every refusal by
the field it names and at the edge the field's description states, the tones, the scenario's
random stream. Pure: no simulation. Expected messages are the module's own wording, the limits
those of each field's description (docs/parameters.md)."""

from __future__ import annotations

import math
import re
from dataclasses import fields, replace

import numpy as np
import pytest
from amos_sim_bridge.predator import SCENARIO_RNG_STREAM, ScenarioConfig, scenario_rng
from amos_sim_bridge.protocols import CS_ONLY_STAND_OFF_M, OTHER_TONE_HZ

BASE = ScenarioConfig()

#: Fields that must be > 0 ("scenario: NAME must be > 0").
POSITIVE = (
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
#: Fields that must be >= 0.
NON_NEGATIVE = (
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
)


def _refused(config: ScenarioConfig, message: str) -> None:
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        config.validate()


def test_the_defaults_are_a_valid_scenario() -> None:
    BASE.validate()


@pytest.mark.parametrize("name", POSITIVE)
def test_a_field_that_must_be_positive_refuses_zero_and_nan_by_name(name: str) -> None:
    _refused(replace(BASE, **{name: 0.0}), f"scenario: {name} must be > 0, got 0.0")
    _refused(
        replace(BASE, **{name: math.nan}), f"scenario: {name} must be a finite number, got nan"
    )


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_a_field_that_must_not_be_negative_takes_zero_and_refuses_less(name: str) -> None:
    replace(BASE, **{name: 0.0}).validate()
    _refused(replace(BASE, **{name: -1e-9}), f"scenario: {name} must be >= 0, got -1e-09")
    _refused(
        replace(BASE, **{name: math.inf}), f"scenario: {name} must be a finite number, got inf"
    )


def test_no_attack_is_a_scenario_and_fewer_is_refused() -> None:
    replace(BASE, attacks=0).validate()
    _refused(replace(BASE, attacks=-1), "scenario: attacks must be >= 0, got -1")


@pytest.mark.parametrize("tones", [(), (0.0,), (300.0, -1.0), (math.nan,)])
def test_tones_must_be_positive_frequencies(tones: tuple) -> None:
    _refused(
        replace(BASE, tones_hz=tones),
        f"scenario: tones_hz must be positive frequencies, got {tones}",
    )
    replace(BASE, tones_hz=(300.0, 0.5)).validate()  # below 1 Hz is still positive


def test_the_stand_off_must_lie_inside_the_closest_start() -> None:
    # start 0.6 m less a jitter of 0.1 m: the closest start is 0.5 m, which a stand-off of 0.5 m
    # reaches already; at 0.09 m of jitter it does not.
    close = replace(BASE, start_distance_m=0.6, stop_distance_m=0.5, start_distance_jitter_m=0.1)
    _refused(
        close,
        "scenario: the stand-off (stop_distance_m, or "
        f"{CS_ONLY_STAND_OFF_M} m in cs_only) must be smaller than start_distance_m - "
        "start_distance_jitter_m (0.5 m)",
    )
    replace(close, start_distance_jitter_m=0.09).validate()


def test_in_cs_only_the_stand_off_is_outside_ir7s_range_and_must_fit_too() -> None:
    inside = CS_ONLY_STAND_OFF_M - 0.01
    with pytest.raises(ValueError, match="stand-off"):
        replace(BASE, protocol="cs_only", start_distance_m=inside).validate()
    replace(BASE, protocol="delay", start_distance_m=inside).validate()


def test_the_approach_speed_jitter_stays_below_one() -> None:
    replace(BASE, approach_speed_jitter=0.999).validate()
    _refused(
        replace(BASE, approach_speed_jitter=1.0),
        "scenario: approach_speed_jitter must be below 1, got 1.0",
    )


def test_the_retreat_must_go_beyond_the_stand_off() -> None:
    replace(BASE, retreat_distance_m=BASE.stop_distance_m + 1e-6).validate()
    _refused(
        replace(BASE, retreat_distance_m=BASE.stop_distance_m),
        f"scenario: retreat_distance_m ({BASE.stop_distance_m}) must exceed stop_distance_m "
        f"({BASE.stop_distance_m})",
    )


def test_each_attack_has_its_tone_cycled_and_other_tone_is_1_khz_throughout() -> None:
    config = replace(BASE, tones_hz=(300.0, 500.0, 700.0))
    assert [config.tone_of(k) for k in range(0, 8)] == [
        300.0,  # 0: before the first attack, the first tone
        300.0,
        500.0,
        700.0,
        300.0,
        500.0,
        700.0,
        300.0,
    ]
    other = replace(config, protocol="other_tone")
    assert {other.tone_of(k) for k in range(0, 5)} == {OTHER_TONE_HZ} == {1000.0}


def test_as_dict_holds_every_field_by_name() -> None:
    assert BASE.as_dict() == {f.name: getattr(BASE, f.name) for f in fields(BASE)}
    assert ScenarioConfig(**BASE.as_dict()) == BASE


def test_the_scenario_draws_from_its_own_stream_of_the_seed() -> None:
    assert SCENARIO_RNG_STREAM == 1  # a regression pin: another stream changes every jittered run
    expected = np.random.default_rng([7, 1]).uniform(size=4)
    assert np.array_equal(scenario_rng(7).uniform(size=4), expected)
    assert not np.array_equal(scenario_rng(8).uniform(size=4), expected)
