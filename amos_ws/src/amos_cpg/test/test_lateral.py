"""The lateral (sideways) pathway: the PSN's FTi signal, the FTi VRN and the side wiring."""

import numpy as np
import pytest
from amos_common.names import TICK_RATE_HZ
from amos_common.robot import JOINT_NAMES, LEGS
from amos_cpg.motor import GaitParams, LocomotionController, lateral_sign
from amos_cpg.patterns import PATTERNS

WARMUP = 200
LATERAL = ("sideways_left", "sideways_right", "diagonal_forward_left", "diagonal_forward_right")


def _run(pattern, v=0.0, ticks=600, overrides=None):
    controller = LocomotionController(pattern=pattern, overrides=overrides)
    commands, lateral, premotor = [], [], []
    for _ in range(ticks):
        commands.append(controller.step(v))
        lateral.append(controller.lateral_premotor)
        premotor.append(controller.premotor)
    return (np.array(commands)[WARMUP:], np.array(lateral)[WARMUP:], np.array(premotor)[WARMUP:])


def _joint(q, name):
    return q[:, JOINT_NAMES.index(name)]


def _foot_shift_in_stance(q, leg):
    """Mean lateral speed of the foot relative to the body while the leg is down, from the FTi
    command: +FTi extends the tibia, so the foot moves outward (+y on the left, −y on the
    right); rad/tick times that sign."""
    gait = GaitParams()
    down = _joint(q, f"C{leg}") < gait.ctr_offset + 0.05 * gait.ctr_amplitude
    outward = 1.0 if leg[0] == "L" else -1.0
    return outward * np.gradient(_joint(q, f"F{leg}"))[down].mean()


def test_the_side_wiring_is_plus_one_on_the_left_and_minus_one_on_the_right():
    assert [lateral_sign(leg) for leg in LEGS] == [-1, -1, -1, 1, 1, 1]
    with pytest.raises(ValueError, match="unknown leg"):
        lateral_sign("X1")


@pytest.mark.parametrize("pattern", [p for p in PATTERNS if p not in LATERAL])
def test_with_i2_one_the_lateral_pathway_is_silent(pattern):
    """y_F = 1 − I2 = 0: the FTi VRN gives exactly 0 (vrn(x, 0) = 0), so FTi is only the
    clearance pulse, the same on both sides (today's forward gait, unchanged)."""
    q, lateral, premotor = _run(pattern)
    assert np.all(lateral == 0.0)
    gait = GaitParams()
    f = premotor[:, [i for i, name in enumerate(_LEG_JOINTS) if name[0] == "F"]]
    expected = gait.fti_offset + gait.fti_amplitude * (f + 1.0) / 2.0
    fti = q[:, [JOINT_NAMES.index(name) for name in _LEG_JOINTS if name[0] == "F"]]
    np.testing.assert_array_equal(fti, expected)


_LEG_JOINTS = [name for name in JOINT_NAMES if name not in ("BJ", "TAIL")]


@pytest.mark.parametrize(("pattern", "toward"), [("sideways_left", -1), ("sideways_right", 1)])
def test_in_sideways_walking_every_stance_foot_pushes_the_same_way(pattern, toward):
    """The lateral strokes of the two sides add: every foot on the ground moves the same way
    relative to the body (−y: the body goes +y, left), though the legs are mirrored."""
    q, _, _ = _run(pattern)
    shifts = [_foot_shift_in_stance(q, leg) for leg in LEGS]
    assert all(toward * shift > 0.004 for shift in shifts), shifts


def test_without_the_side_wiring_the_lateral_strokes_would_cancel():
    """The mutant: the right legs wired like the left ones (e = +1 everywhere)."""
    import amos_cpg.motor as motor

    original = motor.lateral_sign
    motor.lateral_sign = lambda leg: 1
    try:
        q, _, _ = _run("sideways_left")
    finally:
        motor.lateral_sign = original
    shifts = {leg: _foot_shift_in_stance(q, leg) for leg in LEGS}
    assert all(shifts[f"L{i}"] * shifts[f"R{i}"] < 0 for i in (1, 2, 3)), shifts


def _lag_ticks(leading, lagging):
    """The shift (ticks) at which ``lagging`` best matches ``leading``, in (−period/2, period/2]."""
    best, best_corr = 0, -np.inf
    for lag in range(-7, 8):
        a = leading[max(0, -lag) : len(leading) - max(0, lag)]
        b = lagging[max(0, lag) : len(lagging) - max(0, -lag)]
        corr = np.corrcoef(a, b)[0, 1]
        if corr > best_corr:
            best, best_corr = lag, corr
    return best


@pytest.mark.parametrize(("pattern", "sign"), [("sideways_left", 1), ("sideways_right", -1)])
def test_the_psn_makes_fti_lag_ctr_by_a_quarter_period_or_lead_it_by_i3(pattern, sign):
    """I3 = 1: the FTi stroke lags the CTr signal by π/2; I3 = 0: it leads it (paper §3.3).
    At v = 0 (0.66 Hz, 14 Hz ticks) a quarter period is 5.3 ticks."""
    controller = LocomotionController(pattern=pattern)
    ctr, fti = [], []
    for _ in range(600):
        controller.step(0.0)
        ctr.append(controller.psn_outputs[0])
        fti.append(controller.lateral_vrn_output)
    lag = _lag_ticks(np.array(ctr[WARMUP:]), np.array(fti[WARMUP:]))
    quarter = TICK_RATE_HZ / 0.66 / 4
    assert sign * lag == pytest.approx(quarter, abs=1.0)


def test_the_stride_of_the_lateral_stroke_grows_with_v():
    """y_F = 1 − I2 goes 0.5 → 1 from v = 0 to v = 1: the FTi VRN gives 0.47 → 0.70 of its
    rhythm (docs/model.md §3), so the FTi swing grows about 1.4 times."""
    rest, _, _ = _run("sideways_left", 0.0)
    fast, _, _ = _run("sideways_left", 1.0)
    swing = [np.ptp(_joint(q, "FL2")) for q in (rest, fast)]
    assert swing[1] > 1.3 * swing[0]


def test_the_reflex_silences_the_lateral_stroke_too():
    q, lateral, _ = _run("sideways_left", overrides={"i1": 1.0})
    assert np.all(lateral == 0.0)
    assert np.ptp(q, axis=0).max() < 1e-6
