"""Behaviour of the ICO learner neuron (model.md section 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from amos_learning.ico import DEFAULT_RHO1_MAX, IcoLearner
from hypothesis import given
from hypothesis import strategies as st

CS_ON, CS_OFF = 1.0, 0.0
US_ON, US_OFF = 1.0, 0.0


def paired_attack(learner: IcoLearner) -> list[float]:
    """CS alone, then CS with US (the predator comes close), then both off; returns v per tick."""
    ticks = [(US_OFF, CS_ON)] * 5 + [(US_ON, CS_ON)] * 10 + [(US_OFF, CS_OFF)] * 5
    return [learner.step(u0, u1) for u0, u1 in ticks]


def test_each_paired_attack_adds_mu_to_rho1() -> None:
    learner = IcoLearner(mu=0.35)
    rho1_after_attacks = []
    for _ in range(3):
        paired_attack(learner)
        rho1_after_attacks.append(learner.rho1)
    assert rho1_after_attacks == pytest.approx([0.35, 0.70, 1.05], abs=1e-12)


def test_us_onset_while_cs_is_on_adds_exactly_mu() -> None:
    learner = IcoLearner(mu=0.35)
    learner.step(US_OFF, CS_ON)
    learner.step(US_ON, CS_ON)
    assert learner.rho1 == pytest.approx(0.35, abs=1e-12)


def test_us_alone_does_not_change_rho1() -> None:
    learner = IcoLearner()
    for u0 in [0, 1, 1, 0, 1, 0, 0, 1]:
        learner.step(float(u0), CS_OFF)
    assert learner.rho1 == 0.0


def test_cs_alone_does_not_change_rho1() -> None:
    learner = IcoLearner()
    for _ in range(50):
        learner.step(US_OFF, CS_ON)
    assert learner.rho1 == 0.0


def test_us_offset_does_not_change_rho1() -> None:
    learner = IcoLearner(rho1=0.5)
    learner.step(US_ON, CS_ON)
    rho1_while_on = learner.rho1
    learner.step(US_OFF, CS_ON)
    assert learner.rho1 == rho1_while_on


def test_us_that_stays_on_changes_rho1_only_at_its_onset() -> None:
    learner = IcoLearner(mu=0.35)
    learner.step(US_OFF, CS_ON)
    learner.step(US_ON, CS_ON)
    for _ in range(100):
        learner.step(US_ON, CS_ON)
    assert learner.rho1 == pytest.approx(0.35, abs=1e-12)


def test_disabled_learning_leaves_rho1_unchanged() -> None:
    learner = IcoLearner(rho1=0.2, learning_enabled=False)
    for _ in range(3):
        paired_attack(learner)
    assert learner.rho1 == 0.2


def test_enabling_learning_again_resumes_learning() -> None:
    learner = IcoLearner(learning_enabled=False)
    paired_attack(learner)
    learner.learning_enabled = True
    paired_attack(learner)
    assert learner.rho1 == pytest.approx(0.35, abs=1e-12)


def test_rho1_stops_at_its_ceiling_however_many_attacks_are_paired() -> None:
    """docs/model.md D13: each paired attack adds mu until rho1_max, then nothing; v on the sound
    alone is then rho1_max and never more (the paper's rule would reach 0.35 * 30 = 10.5)."""
    learner = IcoLearner(mu=0.35, rho1_max=1.2)
    rho1_after_attacks = []
    for _ in range(30):
        paired_attack(learner)
        rho1_after_attacks.append(learner.rho1)
    assert rho1_after_attacks[:4] == pytest.approx([0.35, 0.70, 1.05, 1.2], abs=1e-12)
    assert set(rho1_after_attacks[3:]) == {1.2}
    assert learner.step(US_OFF, CS_ON) == 1.2
    assert learner.step(US_ON, CS_ON) == pytest.approx(1.0 + 1.2)  # rho0 + rho1_max at most


def test_default_ceiling_leaves_room_for_the_papers_four_attacks() -> None:
    """docs/model.md §4: the paper profile is caught four times (rho1 = 1.40) before it walks
    forward on the sound; the default ceiling must not cut that short."""
    learner = IcoLearner(mu=0.35)
    for _ in range(4):
        paired_attack(learner)
    assert learner.rho1 == pytest.approx(1.40, abs=1e-12)
    assert learner.rho1_max == DEFAULT_RHO1_MAX >= 1.40


def test_an_infinite_ceiling_is_the_papers_unbounded_rule() -> None:
    learner = IcoLearner(mu=0.35, rho1_max=math.inf)
    for _ in range(30):
        paired_attack(learner)
    assert learner.rho1 == pytest.approx(0.35 * 30, abs=1e-9)


def test_a_ceiling_below_the_learned_rho1_is_refused_and_nothing_is_unlearned() -> None:
    learner = IcoLearner(mu=0.35)
    paired_attack(learner)
    paired_attack(learner)
    with pytest.raises(ValueError, match="below the learned rho1"):
        learner.rho1_max = 0.5
    assert (learner.rho1, learner.rho1_max) == (pytest.approx(0.70), DEFAULT_RHO1_MAX)
    learner.rho1_max = 0.70  # at the learned weight: accepted, and learning stops there
    paired_attack(learner)
    assert learner.rho1 == pytest.approx(0.70)


def test_a_weight_above_the_ceiling_is_refused() -> None:
    with pytest.raises(ValueError, match="must not exceed rho1_max"):
        IcoLearner(rho1=2.5, rho1_max=2.0)
    learner = IcoLearner(rho1_max=1.0)
    with pytest.raises(ValueError, match="must not exceed rho1_max"):
        learner.reset(1.5)
    assert learner.rho1 == 0.0


def test_mu_of_one_learns_in_one_trial() -> None:
    learner = IcoLearner(mu=1.0)
    paired_attack(learner)
    assert learner.rho1 == pytest.approx(1.0)
    assert learner.step(US_OFF, CS_ON) == pytest.approx(1.0)


def test_zero_mu_never_learns() -> None:
    learner = IcoLearner(mu=0.0)
    paired_attack(learner)
    assert learner.rho1 == 0.0


@pytest.mark.parametrize(
    ("rho1", "u0", "u1", "expected_v"),
    [
        (0.0, 0.0, 0.0, 0.0),
        (0.0, 1.0, 0.0, 1.0),
        (0.0, 0.0, 1.0, 0.0),
        (0.7, 0.0, 1.0, 0.7),
        (0.7, 0.0, 0.0, 0.0),
        (1.05, 0.0, 1.0, 1.05),
        (0.5, 0.0, 0.5, 0.25),
    ],
)
def test_v_is_the_weighted_sum_of_us_and_cs(
    rho1: float, u0: float, u1: float, expected_v: float
) -> None:
    learner = IcoLearner(rho1=rho1)
    learner.step(u0, CS_OFF)  # u0 becomes the previous US, so the next tick is no onset
    assert learner.step(u0, u1) == pytest.approx(expected_v)
    assert learner.v == pytest.approx(expected_v)


def test_v_uses_rho1_updated_in_the_same_tick() -> None:
    learner = IcoLearner(mu=0.35, rho0=1.0, rho1=0.0)
    learner.step(US_OFF, CS_ON)
    assert learner.step(US_ON, CS_ON) == pytest.approx(1.0 + 0.35)


def test_v_over_a_paired_attack_has_golden_values() -> None:
    learner = IcoLearner(mu=0.35, rho0=1.0, rho1=0.35)
    v = paired_attack(learner)
    assert v[:5] == pytest.approx([0.35] * 5)
    assert v[5:15] == pytest.approx([1.0 + 0.70] * 10)
    assert v[15:] == pytest.approx([0.0] * 5)


def test_rho0_scales_the_reflex() -> None:
    learner = IcoLearner(rho0=2.0)
    assert learner.step(US_ON, CS_OFF) == pytest.approx(2.0)


def test_graded_us_rise_adds_mu_times_cs_times_rise() -> None:
    learner = IcoLearner(mu=0.5)
    learner.step(0.2, CS_OFF)
    learner.step(0.6, 0.8)
    assert learner.rho1 == pytest.approx(0.5 * 0.8 * (0.6 - 0.2))


def test_us_already_on_at_the_first_sample_counts_as_an_onset() -> None:
    learner = IcoLearner(mu=0.35)
    learner.step(US_ON, CS_ON)
    assert learner.rho1 == pytest.approx(0.35)


def test_previous_u0_follows_the_last_sample() -> None:
    learner = IcoLearner()
    assert learner.previous_u0 == 0.0
    learner.step(1.0, 0.0)
    assert learner.previous_u0 == 1.0


def test_reset_sets_rho1_without_faking_an_onset() -> None:
    learner = IcoLearner(mu=0.35)
    learner.step(US_ON, CS_ON)
    learner.reset(0.0)
    assert learner.rho1 == 0.0
    learner.step(US_ON, CS_ON)
    assert learner.rho1 == 0.0


@given(
    st.lists(
        st.tuples(st.sampled_from([0.0, 1.0]), st.sampled_from([0.0, 1.0])),
        max_size=200,
    ),
    st.floats(min_value=0.0, max_value=2.0),
)
def test_rho1_grows_by_mu_per_paired_onset_and_never_decreases(
    ticks: list[tuple[float, float]], mu: float
) -> None:
    learner = IcoLearner(mu=mu)
    paired_onsets = 0
    previous_us = 0.0
    previous_rho1 = learner.rho1
    for u0, u1 in ticks:
        learner.step(u0, u1)
        if u0 > previous_us and u1 == 1.0:
            paired_onsets += 1
        previous_us = u0
        assert learner.rho1 >= previous_rho1
        previous_rho1 = learner.rho1
    # Each paired onset adds mu, up to the ceiling (docs/model.md §2, D13).
    assert learner.rho1 == pytest.approx(min(mu * paired_onsets, DEFAULT_RHO1_MAX))


@pytest.mark.parametrize(
    ("u0", "u1", "message"),
    [
        (math.nan, 0.0, "u0"),
        (0.0, math.inf, "u1"),
        (-0.1, 0.0, r"u0 \(US\) must lie in \[0, 1\]"),
        (0.0, 1.5, r"u1 \(CS\) must lie in \[0, 1\]"),
        (0.0, -1.0, "u1"),
    ],
)
def test_bad_input_is_refused_and_state_is_unchanged(u0: float, u1: float, message: str) -> None:
    learner = IcoLearner(rho1=0.3)
    learner.step(0.0, 1.0)
    state_before = (learner.rho1, learner.previous_u0, learner.v)
    with pytest.raises(ValueError, match=message):
        learner.step(u0, u1)
    assert (learner.rho1, learner.previous_u0, learner.v) == state_before


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("mu", -0.1),
        ("mu", math.nan),
        ("rho0", math.inf),
        ("rho1", math.nan),
        ("rho1_max", -0.1),
        ("rho1_max", math.nan),
        ("learning_enabled", 1),
        ("learning_enabled", "yes"),
    ],
)
def test_bad_setting_is_refused_and_old_value_kept(name: str, value: object) -> None:
    learner = IcoLearner()
    old_value = getattr(learner, name)
    with pytest.raises(ValueError, match=name):
        setattr(learner, name, value)
    assert getattr(learner, name) == old_value


@pytest.mark.parametrize(
    "arguments",
    [{"mu": -1.0}, {"rho0": math.nan}, {"rho1": math.inf}, {"learning_enabled": None}],
)
def test_bad_constructor_argument_is_refused(arguments: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        IcoLearner(**arguments)  # type: ignore[arg-type]


def test_reset_refuses_non_finite_rho1() -> None:
    learner = IcoLearner(rho1=0.7)
    with pytest.raises(ValueError, match="rho1"):
        learner.reset(math.nan)
    assert learner.rho1 == 0.7


def test_settings_take_effect() -> None:
    learner = IcoLearner()
    learner.mu = 0.5
    learner.rho0 = 0.8
    learner.rho1 = 0.1
    learner.learning_enabled = False
    assert (learner.mu, learner.rho0, learner.rho1, learner.learning_enabled) == (
        0.5,
        0.8,
        0.1,
        False,
    )


def test_numpy_scalars_are_accepted_as_inputs() -> None:
    learner = IcoLearner(mu=np.float32(0.5))
    learner.step(np.float32(0.0), np.float64(1.0))
    assert learner.step(np.float32(1.0), np.float32(1.0)) == pytest.approx(1.5)


def test_a_sample_taken_without_learning_primes_the_derivative() -> None:
    learner = IcoLearner()
    assert learner.step(u0=1.0, u1=1.0, learn=False) == 1.0
    assert learner.rho1 == 0.0
    learner.step(u0=1.0, u1=1.0)  # the US stays on: no onset
    assert learner.rho1 == 0.0
