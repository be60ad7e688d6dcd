"""The locomotion network end to end: tripod gait, swing/lift timing, speed, reflex, limits."""

import math
from dataclasses import replace

import numpy as np
import pytest
from amos_common.names import TICK_RATE_HZ
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES, TRIPOD_A, TRIPOD_B
from amos_cpg.cpg import PROFILES
from amos_cpg.motor import (
    GaitParams,
    LocomotionController,
    LocomotionInputs,
    drive_inputs,
    tc_command_index,
)
from hypothesis import given, settings
from hypothesis import strategies as st

WARMUP = 200
LEGS = TRIPOD_A + TRIPOD_B


def _run(v=0.0, profile="escape", ticks=700, overrides=None, gait=None):
    controller = LocomotionController(profile, gait or GaitParams(), overrides)
    q = np.array([controller.step(v) for _ in range(ticks)])
    return q[WARMUP:]


def _joint(q, name):
    return q[:, JOINT_NAMES.index(name)]


def _lift_by_swing_direction(q, leg, gait=None):
    """Mean CTr lift (fraction of ctr_amplitude) while the TC swings forward / backward."""
    gait = gait or GaitParams()
    tc = _joint(q, f"T{leg[0]}{leg[1]}")
    lift = (_joint(q, f"C{leg[0]}{leg[1]}") - gait.ctr_offset) / gait.ctr_amplitude
    velocity = np.gradient(tc)
    moving = 0.1 * np.abs(velocity).max()
    return lift[velocity > moving].mean(), lift[velocity < -moving].mean()


def _amplitude(signal):
    return float(np.ptp(signal) / 2.0)


def _frequency_hz(signal):
    centred = signal - signal.mean()
    ups = np.flatnonzero((centred[:-1] < 0.0) & (centred[1:] >= 0.0))
    return (len(ups) - 1) * TICK_RATE_HZ / (ups[-1] - ups[0])


def _corr(a, b):
    return float(np.corrcoef(a, b)[0, 1])


# --- interface ------------------------------------------------------------------------------


def test_step_returns_twenty_positions_in_joint_name_order():
    q = LocomotionController().step(0.0)
    assert q.shape == (len(JOINT_NAMES),) == (20,)
    assert tc_command_index("TR1") == JOINT_NAMES.index("TR1")
    assert tc_command_index("TL3") == JOINT_NAMES.index("TL3")


@pytest.mark.parametrize("bad", ["BJ", "CR1", "TAIL", "TR4", ""])
def test_tc_command_index_refuses_other_joints(bad):
    with pytest.raises(ValueError, match="TC joint"):
        tc_command_index(bad)


def test_drive_inputs_follow_the_two_profiles():
    assert drive_inputs(0.3, "paper") == LocomotionInputs(0.0, 1.0, 1.0, -0.7, -0.7)
    assert drive_inputs(2.0, "paper").i4 == pytest.approx(1.0)
    assert drive_inputs(0.0, "escape") == LocomotionInputs(0.0, 1.0, 1.0, -0.5, -0.5)
    assert drive_inputs(1.0, "escape") == LocomotionInputs(0.0, 1.0, 1.0, -1.0, -1.0)
    assert drive_inputs(7.0, "escape") == drive_inputs(1.0, "escape")
    assert drive_inputs(-3.0, "escape") == drive_inputs(0.0, "escape")


def test_overrides_replace_only_the_named_inputs():
    controller = LocomotionController(overrides={"i4": 0.25})
    controller.step(1.0)
    assert controller.inputs == LocomotionInputs(0.0, 1.0, 1.0, 0.25, -1.0)
    controller.overrides = None
    controller.step(1.0)
    assert controller.inputs == drive_inputs(1.0, "escape")


def test_profile_gait_and_overrides_can_be_changed_between_ticks():
    controller = LocomotionController()
    controller.step(0.0)
    controller.profile = "paper"
    controller.gait = GaitParams(tc_amplitude=0.3)
    controller.overrides = {"i3": 0.0}
    controller.step(0.0)
    assert controller.profile == "paper"
    assert controller.gait.tc_amplitude == 0.3
    assert controller.inputs.i3 == 0.0
    assert controller.inputs.i4 == -1.0


def test_backbone_and_tail_hold_their_offsets():
    gait = GaitParams(backbone_offset=0.1, tail_offset=-0.2)
    q = _run(1.0, gait=gait, ticks=260)
    assert np.all(_joint(q, "BJ") == 0.1)
    assert np.all(_joint(q, "TAIL") == -0.2)


# --- gait -----------------------------------------------------------------------------------


@pytest.mark.parametrize("v", [0.0, 0.5, 1.0])
def test_tripods_move_in_anti_phase(v):
    q = _run(v)
    for kind in "TCF":
        reference = _joint(q, f"{kind}R1")
        for leg in TRIPOD_A[1:]:
            np.testing.assert_allclose(_joint(q, f"{kind}{leg}"), reference)
        for leg in TRIPOD_B:
            # TC swings sinusoid-like; CTr/FTi are lift pulses shorter than half a period
            assert _corr(reference, _joint(q, f"{kind}{leg}")) < (-0.99 if kind == "T" else -0.6)


@pytest.mark.parametrize("v", [0.0, 0.5, 1.0])
def test_the_two_tripods_are_never_lifted_together(v):
    q = _run(v)
    amplitude = GaitParams().ctr_amplitude
    lifted_a = _joint(q, "CR1") > 0.2 * amplitude
    lifted_b = _joint(q, "CL1") > 0.2 * amplitude
    assert lifted_a.any() and lifted_b.any()
    assert not np.any(lifted_a & lifted_b)


@pytest.mark.parametrize("v", [0.0, 0.5, 1.0])
def test_escape_walking_lifts_each_leg_while_it_swings_forward(v):
    q = _run(v)
    for leg in LEGS:
        forward, backward = _lift_by_swing_direction(q, leg)
        assert forward > 0.7
        assert backward < 0.1


def test_stance_foot_stays_at_the_ctr_offset():
    q = _run(0.0)
    tc, ctr = _joint(q, "TR1"), _joint(q, "CR1")
    stance = np.gradient(tc) < 0.0
    assert np.median(ctr[stance]) < 0.02 * GaitParams().ctr_amplitude


def test_ctr_leads_tc_by_about_a_quarter_period():
    q = _run(0.0)
    tc, ctr = _joint(q, "TR1"), _joint(q, "CR1")
    period = TICK_RATE_HZ / _frequency_hz(tc)
    lags = range(1, int(period))
    best = max(lags, key=lambda lag: _corr(ctr[:-lag], tc[lag:]))
    assert best / period == pytest.approx(0.25, abs=0.07)


def test_escape_tc_swing_grows_at_least_1_3_times_and_speeds_up_from_rest_to_escape():
    rest, escape = _run(0.0), _run(1.0)
    ratio = _amplitude(_joint(escape, "TR1")) / _amplitude(_joint(rest, "TR1"))
    assert 1.3 <= ratio <= 2.0
    # The TC joints follow the CPG: its golden 0.66 and 1.09 Hz (test_cpg.py, where they are
    # derived), counted here from zero crossings of 700 ticks, hence the wider tolerance.
    assert _frequency_hz(_joint(rest, "TR1")) == pytest.approx(0.66, abs=0.03)
    assert _frequency_hz(_joint(escape, "TR1")) == pytest.approx(1.09, abs=0.03)


def test_escape_tc_swing_at_full_drive_is_about_0_6_of_tc_amplitude_and_unsaturated():
    gait = GaitParams(tc_amplitude=0.58, vrn_x_gain=3.5, tc_weight=1.0)
    controller = LocomotionController(gait=gait)
    premotor = []
    positions = []
    for _ in range(600):
        positions.append(controller.step(1.0))
        premotor.append(controller.premotor)
    tc = np.array(positions)[WARMUP:, 0]
    # At full drive the VRN gives 0.696 (test_vrn.py), the TC premotor neuron
    # tanh(1.0·0.696) = 0.602, the joint 0.58·0.602 = 0.349 rad.
    assert _amplitude(tc) == pytest.approx(0.35, abs=0.02)
    assert np.abs(np.array(premotor)[WARMUP:, 0]).max() < 0.65


def test_escape_drive_above_one_moves_the_joints_exactly_as_one():
    np.testing.assert_array_equal(_run(1.0, ticks=300), _run(3.0, ticks=300))


def test_paper_profile_at_full_drive_only_lifts_the_legs():
    """docs/model.md §4 item 2: I4 = I5 = −1 + v is 0 at v = 1, so the VRNs give no TC swing."""
    q = _run(1.0, "paper")
    for leg in LEGS:
        assert np.ptp(_joint(q, f"T{leg}")) == 0.0
        assert np.ptp(_joint(q, f"C{leg}")) > 0.25


def test_paper_profile_at_rest_swings_wider_than_escape_at_rest():
    paper, escape = _run(0.0, "paper"), _run(0.0, "escape")
    assert _amplitude(_joint(paper, "TR1")) > 1.4 * _amplitude(_joint(escape, "TR1"))


def test_paper_profile_freezes_the_robot_in_the_cpg_dead_zone():
    q = _run(0.25, "paper")
    assert np.ptp(q, axis=0).max() < 1e-6


def test_paper_profile_steps_backward_where_its_cpg_rotation_is_reversed():
    q = _run(0.5, "paper")
    forward, backward = _lift_by_swing_direction(q, "R1")
    assert backward > 0.7
    assert forward < 0.1


# --- other walking patterns (overrides of I3..I5) ------------------------------------------


def test_positive_drive_on_both_sides_walks_backward():
    q = _run(0.0, overrides={"i4": 1.0, "i5": 1.0})
    for leg in LEGS:
        forward, backward = _lift_by_swing_direction(q, leg)
        assert backward > 0.7
        assert forward < 0.1


def test_opposite_drives_step_one_side_forward_and_the_other_backward_to_turn():
    q = _run(0.0, overrides={"i4": -1.0, "i5": 1.0})
    for leg in LEGS:
        forward, backward = _lift_by_swing_direction(q, leg)
        if leg.startswith("R"):
            assert forward > 0.7 > 0.1 > backward
        else:
            assert backward > 0.7 > 0.1 > forward


def test_unequal_drives_of_one_sign_give_the_sides_unequal_swings():
    q = _run(0.0, overrides={"i4": -1.0, "i5": -0.3})
    assert _amplitude(_joint(q, "TR1")) > 1.5 * _amplitude(_joint(q, "TL1"))
    _, backward = _lift_by_swing_direction(q, "L1")
    assert backward < 0.1


def test_zero_drive_steps_on_the_spot():
    q = _run(0.0, overrides={"i4": 0.0, "i5": 0.0})
    assert np.ptp(q[:, :3]).max() == 0.0
    assert np.ptp(_joint(q, "CR1")) > 0.25


def test_phase_switch_i3_zero_reverses_the_stepping():
    q = _run(1.0, overrides={"i3": 0.0})
    for leg in LEGS:
        forward, backward = _lift_by_swing_direction(q, leg)
        assert backward > 0.7
        assert forward < 0.1


# --- reflex ---------------------------------------------------------------------------------


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("v", [0.0, 1.0])
def test_reflex_input_holds_a_static_protective_posture(profile, v):
    gait = GaitParams()
    q = _run(v, profile, ticks=400, overrides={"i1": 1.0})
    assert np.ptp(q, axis=0).max() < 1e-6
    tc_offsets = {1: gait.tc_offset_front, 2: gait.tc_offset_middle, 3: gait.tc_offset_hind}
    for leg in LEGS:
        assert _joint(q, f"C{leg}")[0] == pytest.approx(gait.ctr_offset + gait.ctr_amplitude)
        swung_back = tc_offsets[int(leg[1])] - gait.tc_amplitude
        assert _joint(q, f"T{leg}")[0] == pytest.approx(swung_back, abs=1e-6)
        assert _joint(q, f"F{leg}")[0] == pytest.approx(gait.fti_offset, abs=1e-6)


# --- limits and validation ------------------------------------------------------------------

_LOWER = np.array([JOINT_LIMITS[name][0] for name in JOINT_NAMES])
_UPPER = np.array([JOINT_LIMITS[name][1] for name in JOINT_NAMES])
EXTREME_V = [-1e6, -100.0, -1.0, 0.0, 0.17, 0.25, 0.5, 1.0, 1.35, 2.0, 5.0, 100.0, 1e6]


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("v", EXTREME_V)
def test_commands_are_finite_and_within_limits_for_any_constant_drive(profile, v):
    q = _run(v, profile, ticks=260)
    assert np.all(np.isfinite(q))
    assert np.all((q >= _LOWER) & (q <= _UPPER))


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(PROFILES),
    st.lists(st.floats(min_value=-1e3, max_value=1e3), min_size=1, max_size=60),
    st.dictionaries(
        st.sampled_from(["i1", "i2", "i3", "i4", "i5"]), st.floats(min_value=-1.0, max_value=1.0)
    ),
)
def test_commands_are_finite_and_within_limits_for_any_drive_sequence(profile, vs, overrides):
    controller = LocomotionController(profile, overrides=overrides)
    for v in vs:
        q = controller.step(v)
        assert np.all(np.isfinite(q))
        assert np.all((q >= _LOWER) & (q <= _UPPER))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "fast", None])
def test_non_numeric_or_non_finite_v_is_refused_without_advancing(bad):
    controller = LocomotionController()
    controller.step(0.0)
    before = controller.cpg_outputs
    with pytest.raises(ValueError, match="v must be"):
        controller.step(bad)
    np.testing.assert_array_equal(controller.cpg_outputs, before)


def test_unknown_profile_is_refused():
    with pytest.raises(ValueError, match="unknown locomotion profile"):
        LocomotionController("sprint")
    with pytest.raises(ValueError, match="unknown locomotion profile"):
        drive_inputs(0.0, "sprint")
    controller = LocomotionController()
    with pytest.raises(ValueError, match="unknown locomotion profile"):
        controller.profile = "sprint"
    assert controller.profile == "escape"


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"i6": 0.0}, "unknown input override"),
        ({"i4": math.nan}, "finite"),
        ({"i1": 2.0}, r"\[-1, 1\]"),
    ],
)
def test_bad_overrides_are_refused(overrides, message):
    with pytest.raises(ValueError, match=message):
        LocomotionController(overrides=overrides)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"tc_amplitude": math.nan}, "finite"),
        ({"tc_amplitude": -0.1}, ">= 0"),
        ({"ctr_amplitude": -0.1}, ">= 0"),
        ({"vrn_x_gain": 0.0}, "> 0"),
        ({"tc_weight": -1.0}, "> 0"),
        ({"tc_amplitude": 1.1}, "limits of joint TR2"),
        ({"tc_offset_hind": 1.0, "tc_amplitude": 0.3}, "limits of joint TR3"),
        ({"ctr_offset": 1.2}, "limits of joint CR1"),
        ({"fti_amplitude": -1.5}, "limits of joint FR1"),
        ({"backbone_offset": 1.0}, "limits of joint BJ"),
        ({"tail_offset": "up"}, "must be a finite number"),
        ({"ctr_weight": 16.0}, "reflex"),
        ({"fti_bias": -8.0}, "reflex"),
        ({"tc_weight": 30.0}, "reflex"),
    ],
)
def test_invalid_gait_params_are_refused(changes, message):
    gait = replace(GaitParams(), **changes)
    with pytest.raises(ValueError, match=message):
        gait.validate()
    with pytest.raises(ValueError, match=message):
        LocomotionController(gait=gait)


def test_default_gait_params_are_valid_floats():
    gait = GaitParams()
    gait.validate()
    assert all(isinstance(value, float) for value in vars(gait).values())
