"""The motor neuron layer to the letter of the module docstring, and the leg and joint look-ups
(amos_cpg.motor): the survivors of scripts/mutate.sh motor (docs/testing.md). The expected
joint angles are the docstring's formulas applied to the controller's own PSN and VRN outputs
(the layer below, tested in test_psn and test_vrn), worked in the test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_common.robot import (
    BACKBONE_JOINT,
    JOINT_LIMITS,
    JOINT_NAMES,
    LEG_POSITIONS,
    TAIL_JOINT,
    TRIPOD_A,
)
from amos_cpg.motor import (
    GaitParams,
    LocomotionController,
    LocomotionInputs,
    lateral_drive,
    lateral_sign,
    tc_command_index,
    tripod_sign,
)

#: Offsets that differ by leg position and joint, so that each one shows where it is added.
GAIT = GaitParams(
    tc_offset_front=0.1,
    tc_offset_middle=-0.05,
    tc_offset_hind=-0.15,
    ctr_offset=0.05,
    fti_offset=-0.1,
    fti_amplitude=-0.2,
    ctr_bias=-1.5,
    fti_bias=-2.5,
)


def _expected_legs(g: GaitParams, p10: float, o_right: float, o_left: float, o_f: float):
    """TC, CTr, FTi of each leg from the docstring: s_k = +1 for {R1, L2, R3}, e_k = +1 left."""
    angles = {}
    for side, o in (("R", o_right), ("L", o_left)):
        for index, position in LEG_POSITIONS.items():
            leg = f"{side}{index}"
            s = 1.0 if leg in TRIPOD_A else -1.0
            e = 1.0 if side == "L" else -1.0
            t = math.tanh(-g.tc_weight * s * o)
            c = math.tanh(g.ctr_weight * s * p10 + g.ctr_bias)
            f = math.tanh(g.fti_weight * s * p10 + g.fti_bias)
            lateral = math.tanh(g.lateral_weight * s * e * o_f)
            angles[f"T{leg}"] = getattr(g, f"tc_offset_{position}") + g.tc_amplitude * t
            angles[f"C{leg}"] = g.ctr_offset + g.ctr_amplitude * (c + 1.0) / 2.0
            angles[f"F{leg}"] = (
                g.fti_offset + g.fti_amplitude * (f + 1.0) / 2.0 + g.lateral_amplitude * lateral
            )
    return angles


@pytest.mark.parametrize("pattern", ["forward", "sideways_left", "diagonal_forward_right"])
def test_each_joint_follows_the_docstrings_premotor_neuron_and_linear_map(pattern: str) -> None:
    controller = LocomotionController(gait=GAIT, pattern=pattern)
    for _ in range(60):
        q = controller.step(0.5)
        p10, _ = controller.psn_outputs
        o_right, o_left = controller.vrn_outputs
        expected = _expected_legs(GAIT, p10, o_right, o_left, controller.lateral_vrn_output)
        for name, angle in expected.items():
            assert q[JOINT_NAMES.index(name)] == pytest.approx(angle, abs=1e-12), name


def test_the_lateral_drive_is_clipped_to_one() -> None:
    # y_F = clip(1 − I2 − 2·I1, 0, 1): I2 = −1 would give 2.
    assert lateral_drive(LocomotionInputs(0.0, -1.0, 1.0, 0.0, 0.0)) == 1.0


def test_the_default_tc_joint_is_tr1() -> None:
    assert tc_command_index() == JOINT_NAMES.index("TR1")


def test_an_unknown_joint_is_refused_listing_the_tc_joints() -> None:
    message = (
        r"^unknown TC joint 'CR1'; expected one of \['TR1', 'TR2', 'TR3', 'TL1', 'TL2', 'TL3'\]$"
    )
    with pytest.raises(ValueError, match=message):
        tc_command_index("CR1")


@pytest.mark.parametrize("look_up", [tripod_sign, lateral_sign])
@pytest.mark.parametrize("leg", ["R9", "L0", "X1"])
def test_an_unknown_leg_is_refused_listing_the_legs(look_up, leg: str) -> None:
    message = rf"^unknown leg '{leg}'; expected one of \('R1', 'L2', 'R3', 'L1', 'R2', 'L3'\)$"
    with pytest.raises(ValueError, match=message):
        look_up(leg)


def test_a_non_finite_gait_field_is_refused_by_its_name() -> None:
    with pytest.raises(ValueError, match=r"^gait\.tc_amplitude must be a finite number, got nan$"):
        GaitParams(tc_amplitude=math.nan).validate()


def test_a_held_joint_exactly_at_either_limit_fits() -> None:
    # "refuses ranges that do not fit": a range that ends on a joint's limit fits it.
    GaitParams(
        backbone_offset=JOINT_LIMITS[BACKBONE_JOINT][1], tail_offset=JOINT_LIMITS[TAIL_JOINT][0]
    ).validate()
    GaitParams(
        backbone_offset=JOINT_LIMITS[BACKBONE_JOINT][0], tail_offset=JOINT_LIMITS[TAIL_JOINT][1]
    ).validate()


def test_before_the_first_step_the_inputs_are_those_of_v_0_and_the_layers_are_silent() -> None:
    # escape at v = 0 (amos_cpg.patterns): I1 = 0, I2 = 1, I3 = 1, I4 = I5 = −(1 + 0)/2.
    controller = LocomotionController()
    assert controller.inputs == LocomotionInputs(0.0, 1.0, 1.0, -0.5, -0.5)
    assert controller.vrn_outputs == (0.0, 0.0)
    assert controller.lateral_vrn_output == 0.0
    np.testing.assert_array_equal(controller.premotor, np.zeros(18))
    np.testing.assert_array_equal(controller.lateral_premotor, np.zeros(6))


_HOLD = "the reflex input I1 \\(weight 25\\) would no longer hold a static posture"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        # |p10| < 1 and |o_VRN| <= 0.70 bound each premotor neuron's rhythmic input; 17 at most.
        ({"tc_weight": 30.0}, rf"^gait tc_weight·0\.70 = 21 exceeds 17: {_HOLD}$"),
        ({"lateral_weight": 30.0}, rf"^gait lateral_weight·0\.70 = 21 exceeds 17: {_HOLD}$"),
        ({"ctr_weight": 16.0}, rf"^gait ctr_weight \+ \|ctr_bias\| = 18 exceeds 17: {_HOLD}$"),
        ({"fti_weight": 16.0}, rf"^gait fti_weight \+ \|fti_bias\| = 18 exceeds 17: {_HOLD}$"),
        # TC: 1.0 ± 0.43; CTr: 1.2 .. 1.2 + 0.35; FTi: 1.0 + 0 − s .. 1.0 + 0.2 + s with the
        # lateral stroke s = 0.45·tanh(0.70) = 0.272.
        (
            {"tc_offset_front": 1.0},
            r"^gait tc_offset_front ± tc_amplitude spans 0\.570\.\.1\.430 rad, outside the "
            r"limits of joint TR1 \(-1\.222\.\.1\.222 rad\)$",
        ),
        (
            {"ctr_offset": 1.2},
            r"^gait ctr_offset \.\. ctr_offset \+ ctr_amplitude spans 1\.200\.\.1\.550 rad, "
            r"outside the limits of joint CR1 \(-1\.309\.\.1\.309 rad\)$",
        ),
        (
            {"fti_offset": 1.0},
            r"^gait fti_offset \.\. fti_offset \+ fti_amplitude, ± the lateral stroke spans "
            r"0\.728\.\.1\.472 rad, outside the limits of joint FR1 \(-1\.200\.\.1\.200 rad\)$",
        ),
        (
            {"backbone_offset": 1.0},
            r"^gait backbone_offset spans 1\.000\.\.1\.000 rad, outside the limits of joint BJ "
            r"\(-0\.785\.\.0\.785 rad\)$",
        ),
        (
            {"tail_offset": -1.0},
            r"^gait tail_offset spans -1\.000\.\.-1\.000 rad, outside the limits of joint TAIL "
            r"\(-0\.785\.\.0\.785 rad\)$",
        ),
        (  # a flexing swing: −1.0 − 0.2 − s .. −1.0 + 0 + s
            {"fti_offset": -1.0, "fti_amplitude": -0.2},
            r"^gait fti_offset \.\. fti_offset \+ fti_amplitude, ± the lateral stroke spans "
            r"-1\.472\.\.-0\.728 rad, outside the limits of joint FR1 \(-1\.200\.\.1\.200 rad\)$",
        ),
    ],
)
def test_a_gait_beyond_a_limit_is_refused_saying_which_and_by_how_much(changes, message) -> None:
    with pytest.raises(ValueError, match=message):
        GaitParams(**changes).validate()


def test_a_premotor_drive_of_exactly_17_is_accepted() -> None:
    GaitParams(ctr_weight=15.0, ctr_bias=-2.0).validate()  # 15 + |−2| = 17: "at most 17"


def test_zero_amplitudes_are_accepted() -> None:
    # ">= 0 (the network sets the direction)": a joint without stroke is a valid gait.
    GaitParams(tc_amplitude=0.0, ctr_amplitude=0.0, lateral_amplitude=0.0).validate()
