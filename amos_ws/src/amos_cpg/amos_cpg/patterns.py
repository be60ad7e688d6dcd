"""The walking patterns: each one a setting of the input neurons I1..I5 (docs/locomotion.md).

A pattern is written as what the legs should do, a :class:`Motion` in units of the stride
drive ``D``:

* ``right``, ``left``: the TC stroke of that side's three legs, +1 forward, −1 backward, 0 none;
* ``lateral``: the FTi stroke of all six legs, +1 towards the left, −1 towards the right;
* ``reflex``: the self-protective reflex (I1).

The learner output v sets the drive, and with it the stride of every pattern (the CPG sets the
frequency)::

    escape:  D = (1 + v_loc)/2,  v_loc = clip(v, 0, 1)      paper:  D = 1 − v

and the motion sets the inputs (R = D·right, Lf = D·left, L = D·lateral)::

    I1 = reflex
    I2 = 1 − |L|                   the FTi VRN's drive is y_F = 1 − I2 = |L|
    I3 = 1 if L ≥ 0 else 0         the PSN: FTi lags CTr by π/2 (left) or leads it (right)
    σ  = +1 if I3 = 1 else −1      I3 = 0 swaps the PSN outputs, which also reverses the TC
    I4 = −σ·R,  I5 = −σ·Lf         stepping: σ keeps the TC stroke in the asked direction

``forward`` is the experiment's setting, I1 = 0, I2 = 1, I3 = 1, I4 = I5 = −D, exactly the
profiles' inputs of docs/model.md §4 (:func:`drive_inputs`).

Reactive obstacle avoidance (cpg_node ``reactive``) changes the motion before it becomes inputs,
with the obstacle neurons' outputs ``o_L``, ``o_R`` in [0, 1] (``amos_preprocess.obstacle``):

* a pattern that steps forward (right + left > 0) turns away: R ← R·(1 − 2·o_L) and
  Lf ← Lf·(1 − 2·o_R): an obstacle on the left reverses the right legs' stroke (a turn to the
  right on the spot at o_L = 1) and one on the right the left legs';
* a pattern that walks sideways steps away: L ← L·(1 − 2·o_ahead), o_ahead = o_L when walking
  left, o_R when walking right (o = 1 reverses the lateral stroke);
* the other patterns (backward, turning on the spot, stepping on the spot) ignore them; in
  ``reflex`` the changed drive has no effect (I1 saturates every premotor neuron).
"""

from __future__ import annotations

from dataclasses import dataclass

from amos_common.validation import finite

from amos_cpg.cpg import DEFAULT_PROFILE, check_profile, local_drive
from amos_cpg.inputs import LocomotionInputs

#: Stroke of the inner side in a curve, as a fraction of the outer side's.
CURVE_INNER_STROKE = 0.3


@dataclass(frozen=True)
class Motion:
    """What the legs do, in units of the stride drive D (see the module docstring)."""

    right: float
    left: float
    lateral: float = 0.0
    reflex: float = 0.0

    @property
    def steps_forward(self) -> bool:
        return self.right + self.left > 0.0


#: The public pattern names (docs/interfaces.md), in the order the docs list them.
PATTERN_MOTIONS: dict[str, Motion] = {
    "forward": Motion(1.0, 1.0),
    "backward": Motion(-1.0, -1.0),
    "turn_left": Motion(1.0, -1.0),
    "turn_right": Motion(-1.0, 1.0),
    "curve_left": Motion(1.0, CURVE_INNER_STROKE),
    "curve_right": Motion(CURVE_INNER_STROKE, 1.0),
    "sideways_left": Motion(0.0, 0.0, lateral=1.0),
    "sideways_right": Motion(0.0, 0.0, lateral=-1.0),
    "diagonal_forward_left": Motion(1.0, 1.0, lateral=1.0),
    "diagonal_forward_right": Motion(1.0, 1.0, lateral=-1.0),
    "step_on_spot": Motion(0.0, 0.0),
    "reflex": Motion(1.0, 1.0, reflex=1.0),
}
PATTERNS: tuple[str, ...] = tuple(PATTERN_MOTIONS)
DEFAULT_PATTERN = "forward"


def check_pattern(pattern: str) -> str:
    """Return ``pattern`` if it is a known walking pattern, else raise ``ValueError``."""
    if pattern not in PATTERN_MOTIONS:
        raise ValueError(
            f"unknown walking pattern {pattern!r}; expected one of {', '.join(PATTERNS)}"
        )
    return pattern


def stride_drive(v: float, profile: str = DEFAULT_PROFILE) -> float:
    """The stride drive D of learner output ``v``: (1 + v_loc)/2 (escape) or 1 − v (paper)."""
    check_profile(profile)
    v = finite("v", v)
    return 1.0 - v if profile == "paper" else (1.0 + local_drive(v)) / 2.0


def motion_inputs(motion: Motion, drive: float) -> LocomotionInputs:
    """The inputs I1..I5 that make the legs do ``motion`` with stride drive ``drive``."""
    drive = finite("drive", drive)
    lateral = drive * motion.lateral
    i3 = 1.0 if lateral >= 0.0 else 0.0
    sign = 1.0 if i3 == 1.0 else -1.0
    # (+ 0.0 turns a −0.0 into 0.0, for readable inputs; it changes no other number.)
    return LocomotionInputs(
        i1=motion.reflex,
        i2=1.0 - abs(lateral),
        i3=i3,
        i4=-sign * drive * motion.right + 0.0,
        i5=-sign * drive * motion.left + 0.0,
    )


def avoiding(motion: Motion, obstacle_left: float, obstacle_right: float) -> Motion:
    """``motion`` turned or stepped away from the obstacles (module docstring), o in [0, 1]."""
    left = _unit("obstacle_left", obstacle_left)
    right = _unit("obstacle_right", obstacle_right)
    if motion.steps_forward:
        return Motion(
            motion.right * (1.0 - 2.0 * left),
            motion.left * (1.0 - 2.0 * right),
            motion.lateral,
            motion.reflex,
        )
    if motion.lateral != 0.0:
        ahead = left if motion.lateral > 0.0 else right
        return Motion(
            motion.right, motion.left, motion.lateral * (1.0 - 2.0 * ahead), motion.reflex
        )
    return motion


def pattern_inputs(
    pattern: str,
    v: float,
    profile: str = DEFAULT_PROFILE,
    obstacles: tuple[float, float] | None = None,
) -> LocomotionInputs:
    """The inputs I1..I5 of ``pattern`` at learner output ``v``; with ``obstacles``
    (o_L, o_R) the reactive avoidance acts first."""
    motion = PATTERN_MOTIONS[check_pattern(pattern)]
    if obstacles is not None:
        motion = avoiding(motion, *obstacles)
    return motion_inputs(motion, stride_drive(v, profile))


def drive_inputs(v: float, profile: str = DEFAULT_PROFILE) -> LocomotionInputs:
    """The inputs I1..I5 the learner output ``v`` sets for the escape experiment (``forward``).

    paper:  I1 = 0, I2 = 1, I3 = 1, I4 = I5 = −1 + v   (forward only; zero TC swing at v = 1)
    escape: I1 = 0, I2 = 1, I3 = 1, I4 = I5 = −(1 + v_loc)/2 with v_loc = clip(v, 0, 1)
    """
    return pattern_inputs(DEFAULT_PATTERN, v, profile)


def _unit(name: str, value: float) -> float:
    number = finite(name, value)
    if not 0.0 <= number <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {number}")
    return number
