"""Input neurons, motor neurons and the whole locomotion network, one tick at a time.

Signal flow per tick (docs/model.md §3)::

    v, pattern ─► I1..I5 (amos_cpg.patterns; reactive: turned away from obstacles; overrides)
    v ─► CPG (c0, c1) ─► PSN (p10, p11; I3 swaps) ─┬─► p10 ─► CTr premotor, FTi clearance
                                                  └─► x = tanh(g_x·p11)
    x, I4  ─► VRN_R ─┐
    x, I5  ─► VRN_L ─┴─► TC premotor neurons
    x, y_F ─► VRN_F ───► lateral premotor neurons (FTi stroke),   y_F = clip(1 − I2 − 2·I1, 0, 1)

The PSN's outputs lead or lag each other by a quarter period according to I3 (p10 leads with
I3 = 1), so the CTr signal and the FTi stroke do too (the paper's PSN); the TC joints get the
same rhythm as the FTi stroke, so I3 = 0 also reverses the TC stepping.

Motor neurons (the paper's Fig. 1(c) weights are not in its text; this is our tripod design).
For leg ``k`` with tripod sign ``s_k = +1`` for {R1, L2, R3} and ``−1`` for {L1, R2, L3}, side
sign ``e_k = +1`` on the left and ``−1`` on the right, and the VRN output ``o`` of its side, each
joint has tanh premotor neurons followed by a linear map onto the joint angle (rad; 0 = the
standing posture)::

    TC:   t = tanh(−w_T·s_k·o − 25·I1)           TC  = tc_offset_<pos> + tc_amplitude·t
    CTr:  c = tanh( w_C·s_k·p10 + θ_C + 25·I1)   CTr = ctr_offset + ctr_amplitude·(c + 1)/2
    FTi:  f = tanh( w_F·s_k·p10 + θ_F − 25·I1)   FTi = fti_offset + fti_amplitude·(f + 1)/2
          l = tanh( w_L·s_k·e_k·o_F)                   + lateral_amplitude·l
    BJ  = backbone_offset,  TAIL = tail_offset        (held; not used for walking)

(``<pos>`` = front, middle or hind; ``w_T, w_C, θ_C, w_F, θ_F, w_L`` are ``GaitParams`` fields.)

* TC gets the VRN output through an inhibitory weight, so y = −1 (forward) makes every leg's TC
  follow ``s_k·x``. ``w_T = 1`` keeps the premotor neuron out of saturation (|t| ≤ 0.60), so the
  VRN's 0.47 vs 0.70 at |y| = 0.5 vs 1 reaches the joints.
* CTr and the FTi clearance get p10 through a steep neuron (w = 10, θ = −2): it rests at −1
  (foot down at the offset, flat stance) except around the peak of ``s_k·p10``, so a leg is up
  for about 40 % of the cycle and both tripods stand together at every hand-over.
  The CPG's o1 leads o2 by a quarter period, so with I3 = 1 the leg is up while its TC swings
  forward (CTr leads TC by ≈ 90°). ``fti_amplitude`` is signed: > 0 extends the tibia in swing.
* The lateral stroke l follows p11, a quarter period after (I3 = 1) or before (I3 = 0) the
  lift. The side sign e_k mirrors it: the legs are mirrored (+FTi moves a left foot to +y, a
  right one to −y), so with e_k every stance foot pushes the body the same way and the strokes
  of the two sides add: I3 = 1 walks left, I3 = 0 right. With I2 = 1 (every pattern but the
  sideways and diagonal ones) y_F = 0 and l = 0 exactly: FTi is the clearance alone.
* The two tripods get opposite signs, hence anti-phase; both sides use the same convention
  (positive TC = forward, CTr = up, FTi = extension).
* I1 = 1 (self-protective reflex) drives every premotor neuron into saturation (±25 against
  rhythmic inputs of at most 17, checked by ``GaitParams.validate``) and silences the lateral
  stroke: all legs lifted (the body drops onto its belly), swung back by ``tc_amplitude``,
  tibiae at their standing angle; no oscillation reaches the joints (it is below 1e-6 rad).

The walking patterns and their inputs: ``amos_cpg.patterns`` and docs/locomotion.md.

The commands are finally clipped to ``JOINT_LIMITS``; ``GaitParams.validate`` already refuses
ranges that do not fit, so the clip is only a guard.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np
from amos_common.fields import described
from amos_common.robot import (
    BACKBONE_JOINT,
    JOINT_LIMITS,
    JOINT_NAMES,
    LEG_INDICES,
    LEG_JOINT_NAMES,
    LEG_POSITIONS,
    LEGS,
    SIDES,
    TAIL_JOINT,
    TRIPOD_A,
    TRIPOD_B,
)
from amos_common.validation import finite

from amos_cpg.cpg import DEFAULT_PROFILE, So2Cpg
from amos_cpg.inputs import INPUT_NAMES, LocomotionInputs, check_overrides
from amos_cpg.patterns import DEFAULT_PATTERN, check_pattern, drive_inputs, pattern_inputs
from amos_cpg.psn import PhaseSwitchingNetwork
from amos_cpg.vrn import vrn

__all__ = [
    "INPUT_NAMES",
    "GaitParams",
    "LocomotionController",
    "LocomotionInputs",
    "drive_inputs",
    "lateral_sign",
    "tc_command_index",
    "tripod_sign",
]

#: Weight of the reflex input I1 onto every premotor neuron (saturates them).
REFLEX_WEIGHT = 25.0
#: The FTi VRN's drive y_F = clip(1 − I2 − LATERAL_REFLEX_WEIGHT·I1, 0, 1): I2 = 1 (the paper's
#: forward setting) and the reflex I1 = 1 both silence the lateral stroke.
LATERAL_REFLEX_WEIGHT = 2.0
#: The largest VRN output, vrn(±1, ±1): it bounds the premotor input from a VRN.
VRN_MAX_OUTPUT = 0.70
#: Largest rhythmic input |weight·signal| + |bias| a premotor neuron may get, so that I1 = 1
#: still saturates it (tanh(25 − 17) differs from 1 by 2e-7).
MAX_RHYTHMIC_DRIVE = 17.0

_LOWER = np.array([JOINT_LIMITS[name][0] for name in JOINT_NAMES])
_UPPER = np.array([JOINT_LIMITS[name][1] for name in JOINT_NAMES])
_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}


def tripod_sign(leg: str) -> int:
    """+1 for the legs of ``TRIPOD_A``, −1 for those of ``TRIPOD_B`` (e.g. ``"R1"``)."""
    if leg in TRIPOD_A:
        return 1
    if leg in TRIPOD_B:
        return -1
    raise ValueError(f"unknown leg {leg!r}; expected one of {TRIPOD_A + TRIPOD_B}")


def lateral_sign(leg: str) -> int:
    """+1 for a left leg, −1 for a right one: the FTi wiring that makes the lateral strokes of
    the two (mirrored) sides push the body the same way."""
    if leg[:1] == "L" and leg in TRIPOD_A + TRIPOD_B:
        return 1
    if leg[:1] == "R" and leg in TRIPOD_A + TRIPOD_B:
        return -1
    raise ValueError(f"unknown leg {leg!r}; expected one of {TRIPOD_A + TRIPOD_B}")


def lateral_drive(inputs: LocomotionInputs) -> float:
    """The FTi VRN's drive y_F = clip(1 − I2 − 2·I1, 0, 1)."""
    return min(max(1.0 - inputs.i2 - LATERAL_REFLEX_WEIGHT * inputs.i1, 0.0), 1.0)


def tc_command_index(joint: str = "TR1") -> int:
    """Index of a TC joint (``TR1`` … ``TL3``) in ``JOINT_NAMES``."""
    if not (len(joint) == 3 and joint[0] == "T" and joint in _INDEX):
        tc_joints = [name for name in LEG_JOINT_NAMES if name[0] == "T"]
        raise ValueError(f"unknown TC joint {joint!r}; expected one of {tc_joints}")
    return _INDEX[joint]


@dataclass(frozen=True)
class GaitParams:
    """The joint-space mapping of the premotor activity and the motor neuron weights.

    Angles in radians (0 = the URDF's standing posture); the ``*_weight``, ``*_bias`` and
    ``vrn_x_gain`` fields are dimensionless synaptic weights. Only these defaults are tuned for
    the simulated robot; the network around them is fixed.
    """

    tc_amplitude: float = described(
        0.43,
        "TC angle per unit TC premotor activity; the full VRN output (0.70) gives "
        "tanh(tc_weight*0.70) = 0.60 of it (tuned in simulation: about 0.17 m/s at v = 1)",
        "rad",
    )
    tc_offset_front: float = described(0.0, "TC centre of the front legs", "rad")
    tc_offset_middle: float = described(0.0, "TC centre of the middle legs", "rad")
    tc_offset_hind: float = described(0.0, "TC centre of the hind legs", "rad")
    ctr_amplitude: float = described(
        0.35, "CTr lift in swing (premotor +1) above ctr_offset (premotor -1, stance)", "rad"
    )
    ctr_offset: float = described(0.0, "CTr angle in stance", "rad")
    fti_amplitude: float = described(
        0.2, "FTi change in swing, signed: > 0 extends the tibia, < 0 flexes it", "rad"
    )
    fti_offset: float = described(0.0, "FTi angle in stance", "rad")
    backbone_offset: float = described(0.0, "backbone joint BJ, held", "rad")
    tail_offset: float = described(0.0, "TAIL joint, held", "rad")
    vrn_x_gain: float = described(
        3.5, "gain of the VRN's rhythmic input x = tanh(vrn_x_gain*p11) (near 1 at the peaks)"
    )
    tc_weight: float = described(
        1.0, "TC premotor weight from the VRN output (inhibitory: t = tanh(-tc_weight*s*o))"
    )
    ctr_weight: float = described(
        10.0, "CTr premotor weight: c = tanh(ctr_weight*s*p10 + ctr_bias); steep, flat stance"
    )
    ctr_bias: float = described(-2.0, "CTr premotor bias")
    fti_weight: float = described(
        10.0, "FTi premotor weight: f = tanh(fti_weight*s*p10 + fti_bias), in phase with CTr"
    )
    fti_bias: float = described(-2.0, "FTi premotor bias")
    lateral_amplitude: float = described(
        0.45,
        "FTi angle per unit lateral premotor activity (the sideways stroke); the full FTi VRN "
        "output (0.70) gives tanh(lateral_weight*0.70) = 0.60 of it",
        "rad",
    )
    lateral_weight: float = described(
        1.0,
        "lateral premotor weight from the FTi VRN output: l = tanh(lateral_weight*s*e*o_F), "
        "e = +1 left, -1 right",
    )

    def validate(self) -> None:
        """Raise ``ValueError`` unless every field is finite and every range fits its limits."""
        for field in fields(self):
            finite(f"gait.{field.name}", getattr(self, field.name))
        for name in ("tc_amplitude", "ctr_amplitude", "lateral_amplitude"):
            if getattr(self, name) < 0.0:
                raise ValueError(
                    f"gait.{name} must be >= 0 (the network sets the direction), "
                    f"got {getattr(self, name)}"
                )
        for name in ("vrn_x_gain", "tc_weight", "ctr_weight", "fti_weight", "lateral_weight"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"gait.{name} must be > 0, got {getattr(self, name)}")
        # |p10| < 1 and |o_VRN| <= VRN_MAX_OUTPUT bound the rhythmic input of each premotor neuron
        drives = {
            "tc_weight·0.70": self.tc_weight * VRN_MAX_OUTPUT,
            "lateral_weight·0.70": self.lateral_weight * VRN_MAX_OUTPUT,
            "ctr_weight + |ctr_bias|": self.ctr_weight + abs(self.ctr_bias),
            "fti_weight + |fti_bias|": self.fti_weight + abs(self.fti_bias),
        }
        for what, drive in drives.items():
            if drive > MAX_RHYTHMIC_DRIVE:
                raise ValueError(
                    f"gait {what} = {drive:g} exceeds {MAX_RHYTHMIC_DRIVE:g}: the reflex input I1 "
                    f"(weight {REFLEX_WEIGHT:g}) would no longer hold a static posture"
                )
        for leg, position in LEG_POSITIONS.items():
            offset = getattr(self, f"tc_offset_{position}")
            self._check_range(
                f"TR{leg}",
                f"tc_offset_{position} ± tc_amplitude",
                offset - self.tc_amplitude,
                offset + self.tc_amplitude,
            )
        self._check_range(
            "CR1",
            "ctr_offset .. ctr_offset + ctr_amplitude",
            self.ctr_offset,
            self.ctr_offset + self.ctr_amplitude,
        )
        stroke = self.lateral_amplitude * math.tanh(self.lateral_weight * VRN_MAX_OUTPUT)
        self._check_range(
            "FR1",
            "fti_offset .. fti_offset + fti_amplitude, ± the lateral stroke",
            self.fti_offset + min(0.0, self.fti_amplitude) - stroke,
            self.fti_offset + max(0.0, self.fti_amplitude) + stroke,
        )
        self._check_range(
            BACKBONE_JOINT, "backbone_offset", self.backbone_offset, self.backbone_offset
        )
        self._check_range(TAIL_JOINT, "tail_offset", self.tail_offset, self.tail_offset)

    @staticmethod
    def _check_range(joint: str, what: str, low: float, high: float) -> None:
        lower, upper = JOINT_LIMITS[joint]
        if min(low, high) < lower or max(low, high) > upper:
            raise ValueError(
                f"gait {what} spans {min(low, high):.3f}..{max(low, high):.3f} rad, outside the "
                f"limits of joint {joint} ({lower:.3f}..{upper:.3f} rad)"
            )


class LocomotionController:
    """CPG → PSN → VRNs → motor neurons; :meth:`step` once per tick returns 20 joint targets.

    ``profile`` selects the CPG weights and the drive inputs (``escape`` or ``paper``);
    ``gait`` the joint mapping; ``overrides`` fixes any of ``"i1"`` … ``"i5"`` instead of
    ``drive_inputs(v, profile)``. All three can be changed between ticks; the network keeps
    its state.
    """

    def __init__(
        self,
        profile: str = DEFAULT_PROFILE,
        gait: GaitParams = GaitParams(),
        overrides: Mapping[str, float] | None = None,
        pattern: str = DEFAULT_PATTERN,
    ) -> None:
        self._cpg = So2Cpg(profile)
        self._psn = PhaseSwitchingNetwork()
        self.gait = gait
        self.overrides = overrides
        self.pattern = pattern
        self._inputs = self._resolve_inputs(0.0, None)
        self._vrn_outputs = (0.0, 0.0)
        self._lateral_vrn_output = 0.0
        self._premotor = np.zeros(len(LEG_JOINT_NAMES))
        self._lateral_premotor = np.zeros(len(LEGS))
        self._legs = [
            (
                side,
                leg,
                tripod_sign(f"{side}{leg}"),
                lateral_sign(f"{side}{leg}"),
                LEG_POSITIONS[leg],
            )
            for side in SIDES
            for leg in LEG_INDICES
        ]

    @property
    def pattern(self) -> str:
        """The walking pattern (``amos_cpg.patterns.PATTERNS``); takes effect at the next step."""
        return self._pattern

    @pattern.setter
    def pattern(self, pattern: str) -> None:
        self._pattern = check_pattern(pattern)

    @property
    def profile(self) -> str:
        return self._cpg.profile

    @profile.setter
    def profile(self, profile: str) -> None:
        self._cpg.profile = profile

    @property
    def gait(self) -> GaitParams:
        return self._gait

    @gait.setter
    def gait(self, gait: GaitParams) -> None:
        if not isinstance(gait, GaitParams):
            raise ValueError(f"gait must be a GaitParams, got {type(gait).__name__}")
        gait.validate()
        self._gait = gait

    @property
    def overrides(self) -> dict[str, float]:
        """Fixed input values by name (``"i1"`` … ``"i5"``), each in [−1, 1] (a copy)."""
        return dict(self._overrides)

    @overrides.setter
    def overrides(self, overrides: Mapping[str, float] | None) -> None:
        self._overrides = check_overrides(overrides)

    @property
    def inputs(self) -> LocomotionInputs:
        """The inputs I1..I5 used by the last step."""
        return self._inputs

    @property
    def cpg_outputs(self) -> np.ndarray:
        """CPG outputs (o1, o2) after the last step."""
        return self._cpg.outputs

    @property
    def psn_outputs(self) -> tuple[float, float]:
        """PSN outputs (p10, p11) after the last step."""
        return self._psn.outputs

    @property
    def vrn_outputs(self) -> tuple[float, float]:
        """VRN outputs (right, left) of the last step."""
        return self._vrn_outputs

    @property
    def lateral_vrn_output(self) -> float:
        """Output o_F of the FTi VRN of the last step."""
        return self._lateral_vrn_output

    @property
    def lateral_premotor(self) -> np.ndarray:
        """The lateral premotor activities l of the last step, one per leg in ``LEGS`` order."""
        return self._lateral_premotor.copy()

    @property
    def premotor(self) -> np.ndarray:
        """Premotor activities (t, c, f) of the last step, in ``LEG_JOINT_NAMES`` order."""
        return self._premotor.copy()

    def reset(self) -> None:
        """Restart the CPG from its initial state and clear the PSN."""
        self._cpg.reset()
        self._psn.reset()

    def _resolve_inputs(self, v: float, obstacles: tuple[float, float] | None) -> LocomotionInputs:
        values = pattern_inputs(self._pattern, v, self.profile, obstacles).as_dict()
        values.update(self._overrides)
        return LocomotionInputs(**values)

    def step(self, v: float, obstacles: tuple[float, float] | None = None) -> np.ndarray:
        """One tick at learner output ``v``: joint positions (rad) in ``JOINT_NAMES`` order.

        ``obstacles`` = (o_L, o_R) in [0, 1], the obstacle neurons' outputs, turns on the
        reactive avoidance of ``amos_cpg.patterns`` for this tick (None: off). Raises
        ``ValueError`` for a non-finite ``v`` or obstacle outside [0, 1]; the state is then
        left untouched.
        """
        v = finite("v", v)
        inputs = self._resolve_inputs(v, obstacles)
        g = self._gait
        c0, c1 = self._cpg.step(v)
        p10, p11 = self._psn.step(c0, c1, inputs.i3)
        x = math.tanh(g.vrn_x_gain * p11)
        o_vrn = {"R": vrn(x, inputs.i4), "L": vrn(x, inputs.i5)}
        # The FTi VRN: the same rhythm x times the lateral drive; 0 exactly when I2 = 1.
        o_lateral = vrn(x, lateral_drive(inputs))
        reflex = REFLEX_WEIGHT * inputs.i1

        positions = np.empty(len(JOINT_NAMES))
        premotor = {}
        for side, leg, s, e, position in self._legs:
            t = math.tanh(-g.tc_weight * s * o_vrn[side] - reflex)
            c = math.tanh(g.ctr_weight * s * p10 + g.ctr_bias + reflex)
            f = math.tanh(g.fti_weight * s * p10 + g.fti_bias - reflex)
            lateral = math.tanh(g.lateral_weight * s * e * o_lateral)
            premotor[f"T{side}{leg}"], premotor[f"C{side}{leg}"] = t, c
            premotor[f"F{side}{leg}"], premotor[f"{side}{leg}"] = f, lateral
            tc_offset = getattr(g, f"tc_offset_{position}")
            positions[_INDEX[f"T{side}{leg}"]] = tc_offset + g.tc_amplitude * t
            positions[_INDEX[f"C{side}{leg}"]] = g.ctr_offset + g.ctr_amplitude * (c + 1.0) / 2.0
            positions[_INDEX[f"F{side}{leg}"]] = (
                g.fti_offset + g.fti_amplitude * (f + 1.0) / 2.0 + g.lateral_amplitude * lateral
            )
        positions[_INDEX[BACKBONE_JOINT]] = g.backbone_offset
        positions[_INDEX[TAIL_JOINT]] = g.tail_offset

        self._inputs = inputs
        self._vrn_outputs = (o_vrn["R"], o_vrn["L"])
        self._lateral_vrn_output = o_lateral
        self._premotor = np.array([premotor[name] for name in LEG_JOINT_NAMES])
        self._lateral_premotor = np.array([premotor[leg] for leg in LEGS])
        return np.clip(positions, _LOWER, _UPPER)
