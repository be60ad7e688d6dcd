"""The walking patterns as settings of I1..I5, and the reactive avoidance (amos_cpg.patterns)."""

import math

import numpy as np
import pytest
from amos_cpg.cpg import PROFILES
from amos_cpg.inputs import LocomotionInputs
from amos_cpg.motor import LocomotionController, drive_inputs
from amos_cpg.patterns import (
    CURVE_INNER_STROKE,
    PATTERN_MOTIONS,
    PATTERNS,
    Motion,
    avoiding,
    check_pattern,
    motion_inputs,
    pattern_inputs,
    stride_drive,
)

#: The public names (docs/interfaces.md): they must keep these exact spellings.
PUBLIC_NAMES = (
    "forward",
    "backward",
    "turn_left",
    "turn_right",
    "curve_left",
    "curve_right",
    "sideways_left",
    "sideways_right",
    "diagonal_forward_left",
    "diagonal_forward_right",
    "step_on_spot",
    "reflex",
)


def test_the_patterns_are_the_public_names_with_forward_first():
    assert PATTERNS == PUBLIC_NAMES


def test_an_unknown_pattern_is_refused_with_the_valid_names():
    with pytest.raises(ValueError) as refused:
        check_pattern("moonwalk")
    for name in PUBLIC_NAMES:
        assert name in str(refused.value)
    with pytest.raises(ValueError, match="unknown walking pattern"):
        LocomotionController(pattern="moonwalk")


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("v", [-1.0, 0.0, 0.17, 0.35, 0.7, 1.0, 1.35, 3.0])
def test_forward_is_exactly_the_profiles_experiment_setting(profile, v):
    """docs/model.md §4: paper I4 = I5 = −1 + v; escape −(1 + v_loc)/2; I1 = 0, I2 = I3 = 1."""
    expected = -1.0 + v if profile == "paper" else -(1.0 + min(max(v, 0.0), 1.0)) / 2.0
    assert pattern_inputs("forward", v, profile) == LocomotionInputs(0, 1, 1, expected, expected)
    assert drive_inputs(v, profile) == pattern_inputs("forward", v, profile)


# Golden inputs at v = 0, escape (D = 0.5), from the mapping in amos_cpg/patterns.py:
# I1 = reflex, I2 = 1 − |L|, I3 = 1 if L >= 0 else 0, I4 = −σ·R, I5 = −σ·Lf.
GOLDEN_AT_REST = {
    "forward": (0, 1, 1, -0.5, -0.5),
    "backward": (0, 1, 1, 0.5, 0.5),
    "turn_left": (0, 1, 1, -0.5, 0.5),
    "turn_right": (0, 1, 1, 0.5, -0.5),
    "curve_left": (0, 1, 1, -0.5, -0.5 * CURVE_INNER_STROKE),
    "curve_right": (0, 1, 1, -0.5 * CURVE_INNER_STROKE, -0.5),
    "sideways_left": (0, 0.5, 1, 0, 0),
    "sideways_right": (0, 0.5, 0, 0, 0),
    "diagonal_forward_left": (0, 0.5, 1, -0.5, -0.5),
    # I3 = 0 swaps the PSN outputs, which reverses the TC stepping: I4, I5 > 0 walk forward.
    "diagonal_forward_right": (0, 0.5, 0, 0.5, 0.5),
    "step_on_spot": (0, 1, 1, 0, 0),
    "reflex": (1, 1, 1, -0.5, -0.5),
}


@pytest.mark.parametrize("pattern", PATTERNS)
def test_every_pattern_sets_its_documented_inputs(pattern):
    assert pattern_inputs(pattern, 0.0) == LocomotionInputs(*GOLDEN_AT_REST[pattern])


@pytest.mark.parametrize("pattern", PATTERNS)
def test_v_sets_the_stride_of_every_pattern(pattern):
    """The drive D = (1 + v_loc)/2 doubles from v = 0 to v = 1; every stroke scales with it."""
    assert stride_drive(0.0) == 0.5 and stride_drive(1.0) == 1.0
    rest, fast = pattern_inputs(pattern, 0.0), pattern_inputs(pattern, 1.0)
    for name in ("i4", "i5"):
        assert getattr(fast, name) == pytest.approx(2 * getattr(rest, name))
    # The lateral drive y_F = 1 − I2 doubles too (0.5 → 1 in the lateral patterns).
    assert 1 - fast.i2 == pytest.approx(2 * (1 - rest.i2))
    assert (rest.i1, rest.i3) == (fast.i1, fast.i3)


def test_a_lateral_motion_sets_i3_by_its_direction_and_i2_by_its_size():
    assert motion_inputs(Motion(0, 0, lateral=0.75), 1.0) == LocomotionInputs(0, 0.25, 1, 0, 0)
    assert motion_inputs(Motion(0, 0, lateral=-0.75), 1.0) == LocomotionInputs(0, 0.25, 0, 0, 0)


def test_an_obstacle_on_one_side_reverses_the_other_sides_stroke_in_forward_patterns():
    forward = PATTERN_MOTIONS["forward"]
    assert avoiding(forward, 1.0, 0.0) == Motion(-1.0, 1.0)  # left obstacle: turn right
    assert avoiding(forward, 0.0, 1.0) == Motion(1.0, -1.0)  # right obstacle: turn left
    assert avoiding(forward, 0.0, 0.0) == forward
    half = avoiding(forward, 0.25, 0.0)
    assert half.right == pytest.approx(0.5) and half.left == 1.0
    curve = avoiding(PATTERN_MOTIONS["curve_left"], 0.0, 1.0)
    assert curve.left == pytest.approx(-CURVE_INNER_STROKE) and curve.right == 1.0


def test_an_obstacle_ahead_reverses_a_sideways_walk_and_one_behind_does_not():
    left, right = PATTERN_MOTIONS["sideways_left"], PATTERN_MOTIONS["sideways_right"]
    assert avoiding(left, 1.0, 0.0).lateral == -1.0
    assert avoiding(left, 0.0, 1.0) == left
    assert avoiding(right, 0.0, 1.0).lateral == 1.0
    assert avoiding(right, 1.0, 0.0) == right
    diagonal = avoiding(PATTERN_MOTIONS["diagonal_forward_left"], 1.0, 0.0)
    assert diagonal == Motion(-1.0, 1.0, lateral=1.0)  # it turns away; the TC rule acts


@pytest.mark.parametrize("pattern", ["backward", "turn_left", "turn_right", "step_on_spot"])
def test_patterns_that_neither_step_forward_nor_sideways_ignore_obstacles(pattern):
    motion = PATTERN_MOTIONS[pattern]
    assert avoiding(motion, 1.0, 1.0) == motion


@pytest.mark.parametrize("bad", [-0.1, 1.1, math.nan, math.inf])
def test_obstacle_outputs_outside_zero_one_are_refused(bad):
    with pytest.raises(ValueError):
        avoiding(PATTERN_MOTIONS["forward"], bad, 0.0)
    with pytest.raises(ValueError):
        LocomotionController().step(0.0, (0.0, bad))


def test_overrides_win_over_the_pattern_and_the_avoidance():
    controller = LocomotionController(pattern="sideways_left", overrides={"i3": 0.0, "i4": 0.3})
    controller.step(1.0, (1.0, 0.0))
    assert controller.inputs == LocomotionInputs(0.0, 0.0, 0.0, 0.3, 0.0)


def test_the_pattern_can_change_between_ticks_and_the_rhythm_continues():
    controller = LocomotionController()
    for _ in range(50):
        controller.step(0.0)
    before = controller.cpg_outputs
    controller.pattern = "turn_left"
    controller.step(0.0)
    assert controller.inputs == LocomotionInputs(0, 1, 1, -0.5, 0.5)
    assert not np.array_equal(controller.cpg_outputs, before)
    assert np.linalg.norm(controller.cpg_outputs) > 0.5  # not restarted from (0.1, 0.1)
