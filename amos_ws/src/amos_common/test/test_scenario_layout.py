import pytest
from amos_common.names import (
    ATTACK_ENDINGS,
    SCENARIO_FIELDS,
    SCENARIO_LABEL,
    SCENARIO_PHASES,
    SCENARIO_PROTOCOLS,
    Scenario,
    decode_scenario,
    encode_scenario,
)


def _encoded() -> list[float]:
    return encode_scenario(
        attack=3,
        phase="retreat",
        sound_on=True,
        tone_hz=300.0,
        finished=False,
        protocol="trace",
        ended_by="outrun",
        approach_speed=0.25,
    )


def test_the_layout_is_the_one_the_readers_have_always_read() -> None:
    assert SCENARIO_FIELDS == (
        "attack",
        "phase",
        "sound_on",
        "tone_hz",
        "finished",
        "protocol",
        "ended_by",
        "approach_speed",
    )
    assert _encoded() == [
        3.0,
        float(SCENARIO_PHASES.index("retreat")),
        1.0,
        300.0,
        0.0,
        float(SCENARIO_PROTOCOLS.index("trace")),
        float(ATTACK_ENDINGS.index("outrun")),
        0.25,
    ]


def test_decode_reads_what_encode_writes() -> None:
    scenario = decode_scenario(_encoded())
    assert scenario == Scenario(3.0, 2.0, 1.0, 300.0, 0.0, 1.0, 1.0, 0.25)
    assert scenario.phase_name == "retreat"
    assert not scenario.is_finished
    assert decode_scenario([*_encoded()[:4], 1.0, *_encoded()[5:]]).is_finished


def test_decode_ignores_fields_appended_by_a_newer_writer_and_refuses_missing_ones() -> None:
    assert decode_scenario([*_encoded(), 9.0]) == decode_scenario(_encoded())
    with pytest.raises(ValueError, match="carries 4 values, expected 8"):
        decode_scenario(_encoded()[:4])


def test_the_label_names_every_field_and_code() -> None:
    assert SCENARIO_LABEL.startswith("scenario:attack phase ")
    assert "phases:" + ",".join(SCENARIO_PHASES) in SCENARIO_LABEL
    assert "endings:" + ",".join(ATTACK_ENDINGS) in SCENARIO_LABEL
