"""The reactive avoidance between its ends, the reflex kept through it, and the refusals by
name (amos_cpg.patterns): the survivors of scripts/mutate.sh patterns (docs/testing.md).
The expected strokes are the module docstring's R·(1 − 2·o_L), Lf·(1 − 2·o_R) and
L·(1 − 2·o_ahead), worked by hand."""

from __future__ import annotations

import math

import pytest
from amos_cpg.patterns import (
    PATTERN_MOTIONS,
    Motion,
    avoiding,
    check_pattern,
    motion_inputs,
    stride_drive,
)


def test_a_forward_pattern_scales_each_sides_stroke_by_one_minus_twice_the_other_obstacle():
    # o_L = 0.75: R = 1·(1 − 1.5) = −0.5; o_R = 0.25: Lf = 1·(1 − 0.5) = 0.5.
    assert avoiding(PATTERN_MOTIONS["forward"], 0.75, 0.25) == Motion(-0.5, 0.5)


def test_a_sideways_pattern_scales_its_stroke_by_one_minus_twice_the_obstacle_ahead():
    # Walking left, o_L = 0.25: L = 1·(1 − 0.5) = 0.5; walking right, o_R = 0.75:
    # L = −1·(1 − 1.5) = 0.5.
    assert avoiding(PATTERN_MOTIONS["sideways_left"], 0.25, 0.0).lateral == 0.5
    assert avoiding(PATTERN_MOTIONS["sideways_right"], 0.0, 0.75).lateral == 0.5


@pytest.mark.parametrize(
    "motion",
    [PATTERN_MOTIONS["reflex"], Motion(0.0, 0.0, lateral=1.0, reflex=1.0)],
    ids=["stepping_forward", "sideways"],
)
def test_the_reflex_is_kept_through_the_avoidance(motion: Motion) -> None:
    assert avoiding(motion, 0.5, 0.5).reflex == 1.0


@pytest.mark.parametrize(
    ("obstacles", "message"),
    [
        ((math.nan, 0.0), r"^obstacle_left must be a finite number, got nan$"),
        ((0.0, math.inf), r"^obstacle_right must be a finite number, got inf$"),
        ((1.5, 0.0), r"^obstacle_left must lie in \[0, 1\], got 1\.5$"),
        ((0.0, -0.5), r"^obstacle_right must lie in \[0, 1\], got -0\.5$"),
    ],
)
def test_an_obstacle_output_outside_0_1_is_refused_by_its_name(obstacles, message) -> None:
    with pytest.raises(ValueError, match=message):
        avoiding(PATTERN_MOTIONS["forward"], *obstacles)


def test_a_non_finite_drive_or_learner_output_is_refused_by_its_name() -> None:
    with pytest.raises(ValueError, match=r"^drive must be a finite number, got nan$"):
        motion_inputs(PATTERN_MOTIONS["forward"], math.nan)
    with pytest.raises(ValueError, match=r"^v must be a finite number, got nan$"):
        stride_drive(math.nan, "paper")


def test_a_leg_side_without_stroke_gets_a_plain_zero_not_minus_zero() -> None:
    # step_on_spot: I4 = −σ·D·0 = −0.0 in IEEE arithmetic; the inputs carry +0.0 ("+ 0.0 turns
    # a −0.0 into 0.0, for readable inputs").
    inputs = motion_inputs(PATTERN_MOTIONS["step_on_spot"], 1.0)
    assert math.copysign(1.0, inputs.i4) == 1.0
    assert math.copysign(1.0, inputs.i5) == 1.0


def test_an_unknown_pattern_is_refused_listing_the_public_names_in_the_docs_order() -> None:
    names = (
        "forward, backward, turn_left, turn_right, curve_left, curve_right, sideways_left, "
        "sideways_right, diagonal_forward_left, diagonal_forward_right, step_on_spot, reflex"
    )
    message = rf"^unknown walking pattern 'run'; expected one of {names}$"
    with pytest.raises(ValueError, match=message):
        check_pattern("run")
