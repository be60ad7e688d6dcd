"""The table of the AMOS-like hexapod: dimensions (m), masses (kg), servos and contacts.

The URDF (``robot_model``) and the simulation read every number of the robot from
:data:`ROBOT`; the joint names and limits come from ``amos_common.robot``.
"""

from __future__ import annotations

from dataclasses import dataclass

from amos_common.robot import BACKBONE_JOINT, JOINT_LIMITS, JOINT_NAMES, TAIL_JOINT

#: The foot link's centre of mass sits this fraction of the way from the spring to the foot
#: centre (half its mass is the rod, half the ball).
FOOT_COM_FRACTION = 0.75


@dataclass(frozen=True)
class RobotTable:
    """Dimensions (m), masses (kg), servo limits and contact parameters of the model."""

    # Body: two boxes of the same cross-section, front part first.
    body_width_m: float = 0.10
    body_height_m: float = 0.06
    front_length_m: float = 0.14
    rear_length_m: float = 0.28
    front_mass_kg: float = 0.9
    rear_mass_kg: float = 1.5
    #: Leg attachment along the body, measured from the front legs (front, middle, hind).
    leg_x_m: tuple[float, float, float] = (0.0, -0.15, -0.32)
    # Leg segments: coxa (TC to CTr) and femur (CTr to FTi) outward, tibia (FTi to foot centre)
    # down. The compliant element sits ``spring_from_knee_m`` below the knee.
    coxa_length_m: float = 0.05
    femur_length_m: float = 0.09
    tibia_length_m: float = 0.12
    spring_from_knee_m: float = 0.07
    segment_thickness_m: float = 0.025
    foot_radius_m: float = 0.012
    coxa_mass_kg: float = 0.07
    femur_mass_kg: float = 0.10
    tibia_mass_kg: float = 0.05
    #: Mass below the compliant element (lower tibia and foot); it also bounds the explicit
    #: spring-damper's stable stiffness and damping at the physics rate (see simulation.py).
    foot_mass_kg: float = 0.06
    # Tail: a bar straight back from the rear end, at body-centre height.
    tail_length_m: float = 0.10
    tail_mass_kg: float = 0.08
    tail_tip_mass_kg: float = 0.01
    tail_tip_size_m: float = 0.02
    # Compliant tibia element: travel (m), stiffness (N/m) and damping (N s/m).
    spring_travel_m: tuple[float, float] = (-0.02, 0.005)
    spring_stiffness_n_m: float = 3000.0
    spring_damping_n_s_m: float = 40.0
    # Servos: maximum torque (N m) by joint kind and nominal no-load speed (rad/s).
    tc_torque_nm: float = 2.5
    ctr_torque_nm: float = 3.0
    fti_torque_nm: float = 2.0
    backbone_torque_nm: float = 8.0
    tail_torque_nm: float = 1.0
    servo_speed_rad_s: float = 2.0
    # Contact (Bullet multiplies the two bodies' coefficients; the ground uses 1.0).
    foot_lateral_friction: float = 1.0
    foot_spinning_friction: float = 0.002
    body_lateral_friction: float = 0.5
    #: Joint limits (rad) by joint name, zero = standing; None takes the robot's table
    #: ``amos_common.robot.JOINT_LIMITS`` (the one source, shared with the controller).
    joint_limits: dict[str, tuple[float, float]] | None = None

    def limits(self) -> dict[str, tuple[float, float]]:
        """The joint limits (rad) by name this table generates."""
        source = JOINT_LIMITS if self.joint_limits is None else self.joint_limits
        return {name: (float(low), float(high)) for name, (low, high) in source.items()}

    @property
    def standing_height_m(self) -> float:
        """Height of the body centre (and every leg and tail joint) when standing unloaded."""
        return self.tibia_length_m + self.foot_radius_m

    @property
    def foot_centre_below_com_m(self) -> float:
        """How far the foot sphere's centre lies below the foot link's centre of mass."""
        return (1.0 - FOOT_COM_FRACTION) * (self.tibia_length_m - self.spring_from_knee_m)

    @property
    def total_mass_kg(self) -> float:
        leg = self.coxa_mass_kg + self.femur_mass_kg + self.tibia_mass_kg + self.foot_mass_kg
        return (
            self.front_mass_kg
            + self.rear_mass_kg
            + 6 * leg
            + self.tail_mass_kg
            + self.tail_tip_mass_kg
        )

    @property
    def tail_tip_behind_front_m(self) -> float:
        """Distance from the front legs' axis back to the tail tip, standing."""
        return self.front_length_m / 2 + self.rear_length_m + self.tail_length_m

    def servo_torque_nm(self, joint: str) -> float:
        """Maximum torque of the servo ``joint`` (a name from ``JOINT_NAMES``)."""
        if joint == BACKBONE_JOINT:
            return self.backbone_torque_nm
        if joint == TAIL_JOINT:
            return self.tail_torque_nm
        kind = {"T": self.tc_torque_nm, "C": self.ctr_torque_nm, "F": self.fti_torque_nm}
        if joint not in JOINT_NAMES:
            raise ValueError(f"unknown joint {joint!r}; expected one of {', '.join(JOINT_NAMES)}")
        return kind[joint[0]]

    def validate(self) -> None:
        lengths = {
            name: getattr(self, name)
            for name in (
                "body_width_m",
                "body_height_m",
                "front_length_m",
                "rear_length_m",
                "coxa_length_m",
                "femur_length_m",
                "tibia_length_m",
                "foot_radius_m",
                "tail_length_m",
            )
        }
        for name, value in lengths.items():
            if not value > 0:
                raise ValueError(f"robot table: {name} must be > 0, got {value}")
        if not 0 < self.spring_from_knee_m < self.tibia_length_m:
            raise ValueError(
                "robot table: spring_from_knee_m must lie inside the tibia "
                f"(0 < {self.spring_from_knee_m} < {self.tibia_length_m})"
            )
        lower, upper = self.spring_travel_m
        if not lower < 0 < upper:
            raise ValueError(
                f"robot table: spring_travel_m must bracket 0, got {self.spring_travel_m}"
            )
        limits = self.limits()
        missing = set(JOINT_NAMES) - set(limits)
        if missing:
            raise ValueError(f"robot table: no joint limits for {', '.join(sorted(missing))}")
        for name in JOINT_NAMES:
            low, high = limits[name]
            if not low < 0 < high:
                raise ValueError(
                    f"robot table: limits of {name} must bracket the standing posture 0, "
                    f"got ({low}, {high})"
                )


ROBOT = RobotTable()
