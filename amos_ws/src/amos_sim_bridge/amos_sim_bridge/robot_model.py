"""The AMOS-like hexapod: one table of dimensions, masses and limits that generates the URDF.

``python -m amos_sim_bridge.robot_model`` rewrites ``urdf/amos.urdf`` from :data:`ROBOT`; a test
checks that the committed file equals the generated one, so the table is the only source.

Frames follow REP 103: x forward, y left, z up. The robot is two body parts joined by the active
backbone joint ``BJ``: ``body_front`` (the base link, carrying the front legs) and ``body_rear``
(the middle and hind legs and the tail). Each leg has three servos (names from
``amos_common.names.LEG_JOINT_NAMES``) mirrored so that on both sides

- positive ``T*`` (TC, vertical axis) swings the leg forward,
- positive ``C*`` (CTr, longitudinal axis) lifts it,
- positive ``F*`` (FTi, longitudinal axis) extends the tibia (foot moves outward),

and a passive prismatic joint ``tibia_spring_<leg>`` along the tibia (positive = longer) whose
spring-damper force the simulation applies every physics step. ``BJ`` (lateral axis): positive
bends the front part up relative to the rear part. ``TAIL`` (lateral axis): positive raises the
tail tip. The tail tip link ``tail_tip`` carries IR7 and AW.

All joint positions zero is the standing posture: coxa and femur horizontal and straight
outward, tibia vertical, body and tail level.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from amos_common.names import (
    BACKBONE_JOINT,
    JOINT_NAMES,
    LEG_INDICES,
    SIDES,
    TAIL_JOINT,
)


def _urdf_path() -> Path:
    """urdf/amos.urdf of the source tree, or of the installed package (share/amos_sim_bridge)."""
    source = Path(__file__).resolve().parent.parent / "urdf" / "amos.urdf"
    if source.is_file():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("amos_sim_bridge")) / "urdf" / "amos.urdf"
    except (ImportError, LookupError, ValueError):
        return source


#: The generated model (urdf/ in the package source; installed to share/amos_sim_bridge/urdf).
URDF_PATH = _urdf_path()

BASE_LINK = "body_front"
REAR_LINK = "body_rear"
TAIL_LINK = "tail"
TAIL_TIP_LINK = "tail_tip"
ROBOT_NAME = "amos"

#: Legs in the order of the foot-contact sensors FC1..FC6: R1 R2 R3 L1 L2 L3.
LEGS: tuple[str, ...] = tuple(f"{side}{index}" for side in SIDES for index in LEG_INDICES)


def coxa_link(leg: str) -> str:
    return f"coxa_{leg}"


def femur_link(leg: str) -> str:
    return f"femur_{leg}"


def tibia_link(leg: str) -> str:
    return f"tibia_{leg}"


def foot_link(leg: str) -> str:
    return f"foot_{leg}"


def spring_joint(leg: str) -> str:
    """The passive compliant element in the tibia of ``leg`` (e.g. ``tibia_spring_R1``)."""
    return f"tibia_spring_{leg}"


SPRING_JOINT_NAMES: tuple[str, ...] = tuple(spring_joint(leg) for leg in LEGS)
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
    #: Joint limits (rad) by joint name, zero = standing; None takes the locomotion
    #: controller's table ``amos_cpg.motor.JOINT_LIMITS`` (the one source), at generation time.
    joint_limits: dict[str, tuple[float, float]] | None = None

    def limits(self) -> dict[str, tuple[float, float]]:
        """The joint limits (rad) by name this table generates."""
        return joint_limits() if self.joint_limits is None else dict(self.joint_limits)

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


def joint_limits() -> dict[str, tuple[float, float]]:
    """Joint limits (rad) by name, from the locomotion controller's table (the one source)."""
    from amos_cpg.motor import JOINT_LIMITS

    return {
        name: (float(JOINT_LIMITS[name][0]), float(JOINT_LIMITS[name][1])) for name in JOINT_NAMES
    }


# --- inertia of the primitive shapes --------------------------------------------------------


def box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    """Principal moments (ixx, iyy, izz) of a solid box with edges ``size`` along x, y, z."""
    x, y, z = size
    return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)


def cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Principal moments of a solid cylinder whose axis is z."""
    side = mass * (3 * radius * radius + length * length) / 12
    return (side, side, mass * radius * radius / 2)


def sphere_inertia(mass: float, radius: float) -> tuple[float, float, float]:
    moment = 2 * mass * radius * radius / 5
    return (moment, moment, moment)


# --- URDF generation -------------------------------------------------------------------------


def _num(value: float) -> str:
    text = f"{value:.9g}"
    return "0" if text == "-0" else text


def _vec(values: tuple[float, ...] | list[float]) -> str:
    return " ".join(_num(v) for v in values)


class _UrdfWriter:
    def __init__(self, robot: RobotTable) -> None:
        self.robot = robot
        self.root = ET.Element("robot", name=ROBOT_NAME)
        for name, rgba in (
            ("body", (0.25, 0.3, 0.35, 1)),
            ("leg", (0.85, 0.55, 0.1, 1)),
            ("foot", (0.1, 0.1, 0.1, 1)),
            ("tail", (0.2, 0.5, 0.8, 1)),
        ):
            material = ET.SubElement(self.root, "material", name=name)
            ET.SubElement(material, "color", rgba=_vec(rgba))

    def link(
        self,
        name: str,
        mass: float,
        inertia: tuple[float, float, float],
        com: tuple[float, float, float],
        visuals: list[tuple[ET.Element, tuple[float, float, float], tuple[float, float, float]]],
        collisions: list[tuple[ET.Element, tuple[float, float, float]]],
        material: str,
        contact: dict[str, float] | None = None,
    ) -> None:
        link = ET.SubElement(self.root, "link", name=name)
        if contact:
            element = ET.SubElement(link, "contact")
            for key, value in contact.items():
                ET.SubElement(element, key, value=_num(value))
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vec(com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_num(mass))
        ixx, iyy, izz = inertia
        ET.SubElement(
            inertial,
            "inertia",
            ixx=_num(ixx),
            ixy="0",
            ixz="0",
            iyy=_num(iyy),
            iyz="0",
            izz=_num(izz),
        )
        for geometry, xyz, rpy in visuals:
            visual = ET.SubElement(link, "visual")
            ET.SubElement(visual, "origin", xyz=_vec(xyz), rpy=_vec(rpy))
            visual.append(geometry)
            ET.SubElement(visual, "material", name=material)
        for geometry, xyz in collisions:
            collision = ET.SubElement(link, "collision")
            ET.SubElement(collision, "origin", xyz=_vec(xyz), rpy="0 0 0")
            collision.append(_copy(geometry))

    def joint(
        self,
        name: str,
        kind: str,
        parent: str,
        child: str,
        xyz: tuple[float, float, float],
        axis: tuple[float, float, float] | None = None,
        limits: tuple[float, float] | None = None,
        effort: float = 0.0,
        velocity: float = 0.0,
    ) -> None:
        joint = ET.SubElement(self.root, "joint", name=name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=_vec(xyz), rpy="0 0 0")
        if axis is not None:
            ET.SubElement(joint, "axis", xyz=_vec(axis))
        if limits is not None:
            ET.SubElement(
                joint,
                "limit",
                lower=_num(limits[0]),
                upper=_num(limits[1]),
                effort=_num(effort),
                velocity=_num(velocity),
            )
            ET.SubElement(joint, "dynamics", damping="0", friction="0")

    def text(self) -> str:
        tree = ET.ElementTree(self.root)
        ET.indent(tree, space="  ")
        body = ET.tostring(self.root, encoding="unicode")
        header = (
            '<?xml version="1.0"?>\n'
            "<!-- GENERATED by `python -m amos_sim_bridge.robot_model` from the table in\n"
            "     amos_sim_bridge/robot_model.py: edit the table, not this file.\n"
            "     Zero joint positions = the standing posture (femur horizontal, tibia\n"
            "     vertical). -->\n"
        )
        return header + body + "\n"


def _box(size: tuple[float, float, float]) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "box", size=_vec(size))
    return geometry


def _cylinder(radius: float, length: float) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "cylinder", radius=_num(radius), length=_num(length))
    return geometry


def _sphere(radius: float) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "sphere", radius=_num(radius))
    return geometry


def _copy(element: ET.Element) -> ET.Element:
    return ET.fromstring(ET.tostring(element))


_NO_ROTATION = (0.0, 0.0, 0.0)


def urdf_text(robot: RobotTable | None = None) -> str:
    """The URDF of ``robot`` (default :data:`ROBOT`) as a string."""
    robot = ROBOT if robot is None else robot
    robot.validate()
    limits = robot.limits()
    writer = _UrdfWriter(robot)
    width, height = robot.body_width_m, robot.body_height_m
    half_front = robot.front_length_m / 2

    front_size = (robot.front_length_m, width, height)
    writer.link(
        BASE_LINK,
        robot.front_mass_kg,
        box_inertia(robot.front_mass_kg, front_size),
        (0.0, 0.0, 0.0),
        [(_box(front_size), (0.0, 0.0, 0.0), _NO_ROTATION)],
        [(_box(front_size), (0.0, 0.0, 0.0))],
        "body",
        {"lateral_friction": robot.body_lateral_friction},
    )
    rear_size = (robot.rear_length_m, width, height)
    rear_centre = (-robot.rear_length_m / 2, 0.0, 0.0)
    writer.link(
        REAR_LINK,
        robot.rear_mass_kg,
        box_inertia(robot.rear_mass_kg, rear_size),
        rear_centre,
        [(_box(rear_size), rear_centre, _NO_ROTATION)],
        [(_box(rear_size), rear_centre)],
        "body",
        {"lateral_friction": robot.body_lateral_friction},
    )
    writer.joint(
        BACKBONE_JOINT,
        "revolute",
        BASE_LINK,
        REAR_LINK,
        (-half_front, 0.0, 0.0),
        axis=(0.0, -1.0, 0.0),
        limits=limits[BACKBONE_JOINT],
        effort=robot.backbone_torque_nm,
        velocity=robot.servo_speed_rad_s,
    )

    for leg in LEGS:
        _add_leg(writer, robot, leg, limits)

    tail_size = (robot.tail_length_m, robot.segment_thickness_m, robot.segment_thickness_m)
    tail_centre = (-robot.tail_length_m / 2, 0.0, 0.0)
    writer.link(
        TAIL_LINK,
        robot.tail_mass_kg,
        box_inertia(robot.tail_mass_kg, tail_size),
        tail_centre,
        [(_box(tail_size), tail_centre, _NO_ROTATION)],
        [(_box(tail_size), tail_centre)],
        "tail",
    )
    writer.joint(
        TAIL_JOINT,
        "revolute",
        REAR_LINK,
        TAIL_LINK,
        (-robot.rear_length_m, 0.0, 0.0),
        axis=(0.0, 1.0, 0.0),
        limits=limits[TAIL_JOINT],
        effort=robot.tail_torque_nm,
        velocity=robot.servo_speed_rad_s,
    )
    tip = robot.tail_tip_size_m
    writer.link(
        TAIL_TIP_LINK,
        robot.tail_tip_mass_kg,
        box_inertia(robot.tail_tip_mass_kg, (tip, tip, tip)),
        (0.0, 0.0, 0.0),
        [(_box((tip, tip, tip)), (0.0, 0.0, 0.0), _NO_ROTATION)],
        [],
        "foot",
    )
    writer.joint("tail_tip_mount", "fixed", TAIL_LINK, TAIL_TIP_LINK, (-robot.tail_length_m, 0, 0))
    return writer.text()


def leg_mount_xyz(robot: RobotTable, leg: str) -> tuple[str, tuple[float, float, float]]:
    """The body link a leg hangs from and the TC joint's position in that link's frame."""
    side, index = leg[0], int(leg[1])
    sign = 1.0 if side == "L" else -1.0
    x = robot.leg_x_m[index - 1]
    if index == 1:
        return BASE_LINK, (x, sign * robot.body_width_m / 2, 0.0)
    # The rear link's frame sits at the backbone joint, half a front part behind the front legs.
    return REAR_LINK, (x + robot.front_length_m / 2, sign * robot.body_width_m / 2, 0.0)


def _add_leg(
    writer: _UrdfWriter, robot: RobotTable, leg: str, limits: dict[str, tuple[float, float]]
) -> None:
    side = leg[0]
    sign = 1.0 if side == "L" else -1.0  # +1: the leg points to +y (left)
    thick = robot.segment_thickness_m
    parent, mount = leg_mount_xyz(robot, leg)

    coxa_size = (thick, robot.coxa_length_m, thick)
    coxa_centre = (0.0, sign * robot.coxa_length_m / 2, 0.0)
    writer.link(
        coxa_link(leg),
        robot.coxa_mass_kg,
        box_inertia(robot.coxa_mass_kg, coxa_size),
        coxa_centre,
        [(_box(coxa_size), coxa_centre, _NO_ROTATION)],
        [],
        "leg",
    )
    # Axis -z on the left, +z on the right: positive TC swings the foot forward on both sides.
    name = f"T{leg}"
    writer.joint(
        name,
        "revolute",
        parent,
        coxa_link(leg),
        mount,
        axis=(0.0, 0.0, -sign),
        limits=limits[name],
        effort=robot.servo_torque_nm(name),
        velocity=robot.servo_speed_rad_s,
    )

    femur_size = (thick, robot.femur_length_m, thick)
    femur_centre = (0.0, sign * robot.femur_length_m / 2, 0.0)
    writer.link(
        femur_link(leg),
        robot.femur_mass_kg,
        box_inertia(robot.femur_mass_kg, femur_size),
        femur_centre,
        [(_box(femur_size), femur_centre, _NO_ROTATION)],
        [],
        "leg",
    )
    # Axis +x on the left, -x on the right: positive CTr lifts the femur on both sides.
    name = f"C{leg}"
    writer.joint(
        name,
        "revolute",
        coxa_link(leg),
        femur_link(leg),
        (0.0, sign * robot.coxa_length_m, 0.0),
        axis=(sign, 0.0, 0.0),
        limits=limits[name],
        effort=robot.servo_torque_nm(name),
        velocity=robot.servo_speed_rad_s,
    )

    upper = robot.spring_from_knee_m
    tibia_radius = thick / 2
    tibia_centre = (0.0, 0.0, -upper / 2)
    writer.link(
        tibia_link(leg),
        robot.tibia_mass_kg,
        cylinder_inertia(robot.tibia_mass_kg, tibia_radius, upper),
        tibia_centre,
        [(_cylinder(tibia_radius, upper), tibia_centre, _NO_ROTATION)],
        [],
        "leg",
    )
    # Same axis as CTr: positive FTi swings the foot outward (extends the tibia).
    name = f"F{leg}"
    writer.joint(
        name,
        "revolute",
        femur_link(leg),
        tibia_link(leg),
        (0.0, sign * robot.femur_length_m, 0.0),
        axis=(sign, 0.0, 0.0),
        limits=limits[name],
        effort=robot.servo_torque_nm(name),
        velocity=robot.servo_speed_rad_s,
    )

    lower = robot.tibia_length_m - upper
    foot_radius = robot.foot_radius_m
    rod_radius = tibia_radius * 0.8
    rod_centre = (0.0, 0.0, -lower / 2)
    rod_mass = robot.foot_mass_kg / 2
    rod_i = cylinder_inertia(rod_mass, rod_radius, lower)
    ball_i = sphere_inertia(robot.foot_mass_kg - rod_mass, foot_radius)
    # Both halves about the foot link's centre of mass (the parallel-axis terms along z).
    com_z = -FOOT_COM_FRACTION * lower
    lever_rod = (rod_centre[2] - com_z) ** 2 * rod_mass
    lever_ball = (-lower - com_z) ** 2 * (robot.foot_mass_kg - rod_mass)
    foot_inertia = (
        rod_i[0] + ball_i[0] + lever_rod + lever_ball,
        rod_i[1] + ball_i[1] + lever_rod + lever_ball,
        rod_i[2] + ball_i[2],
    )
    writer.link(
        foot_link(leg),
        robot.foot_mass_kg,
        foot_inertia,
        (0.0, 0.0, com_z),
        [
            (_cylinder(rod_radius, lower), rod_centre, _NO_ROTATION),
            (_sphere(foot_radius), (0.0, 0.0, -lower), _NO_ROTATION),
        ],
        [(_sphere(foot_radius), (0.0, 0.0, -lower))],
        "foot",
        {
            "lateral_friction": robot.foot_lateral_friction,
            "spinning_friction": robot.foot_spinning_friction,
        },
    )
    writer.joint(
        spring_joint(leg),
        "prismatic",
        tibia_link(leg),
        foot_link(leg),
        (0.0, 0.0, -upper),
        axis=(0.0, 0.0, -1.0),
        limits=robot.spring_travel_m,
        effort=1000.0,
        velocity=10.0,
    )


def write_urdf(path: Path = URDF_PATH, robot: RobotTable | None = None) -> Path:
    """Write the generated URDF to ``path`` and return the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(urdf_text(robot), encoding="utf-8")
    return path


ROBOT = RobotTable()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else URDF_PATH
    written = write_urdf(path)
    print(
        f"wrote {written} (total mass {ROBOT.total_mass_kg:.2f} kg, "
        f"standing height {ROBOT.standing_height_m:.3f} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
