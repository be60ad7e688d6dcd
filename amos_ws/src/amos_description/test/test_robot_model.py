"""The generated URDF: valid XML, the interface's joint names, limits, masses, the two roots."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
from amos_common.robot import JOINT_LIMITS, JOINT_NAMES, LEG_JOINT_NAMES, LEGS
from amos_description import robot_model
from amos_description.inertia import box_inertia, cylinder_inertia
from amos_description.robot_model import (
    PYBULLET_URDF_PATH,
    SPRING_JOINT_NAMES,
    TAIL_TIP_LINK,
    URDF_PATH,
    foot_link,
    urdf_text,
)
from amos_description.robot_table import ROBOT, RobotTable


@pytest.fixture(scope="module")
def urdf() -> ET.Element:
    return ET.parse(URDF_PATH).getroot()


@pytest.mark.parametrize(("path", "ros_root"), [(URDF_PATH, True), (PYBULLET_URDF_PATH, False)])
def test_committed_urdfs_equal_the_generated_ones(path, ros_root: bool) -> None:
    assert path.read_text(encoding="utf-8") == urdf_text(ros_root=ros_root), (
        f"urdf/{path.name} is stale: run `python -m amos_description.robot_model`"
    )


def test_the_description_hangs_from_a_massless_base_link_and_pybullet_gets_the_same_robot() -> None:
    description = ET.parse(URDF_PATH).getroot()
    simulated = ET.parse(PYBULLET_URDF_PATH).getroot()
    root = description.find(f"link[@name='{robot_model.ROOT_LINK}']")
    assert root is not None and len(root) == 0  # no inertial: REP 105's frame only
    joint = description.find(f"joint[@name='{robot_model.ROOT_JOINT}']")
    assert joint.get("type") == "fixed"
    assert joint.find("child").get("link") == robot_model.BASE_LINK
    assert joint.find("origin").get("xyz") == "0 0 0"
    # Everything else is the robot PyBullet simulates, element for element.
    description.remove(root)
    description.remove(joint)
    assert ET.tostring(description) == ET.tostring(simulated)


def test_urdf_has_the_interface_joints_plus_the_passive_springs(urdf: ET.Element) -> None:
    joints = {j.get("name"): j.get("type") for j in urdf.findall("joint")}
    movable = {name for name, kind in joints.items() if kind != "fixed"}
    assert movable == set(JOINT_NAMES) | set(SPRING_JOINT_NAMES)
    assert all(joints[name] == "revolute" for name in JOINT_NAMES)
    assert all(joints[name] == "prismatic" for name in SPRING_JOINT_NAMES)
    assert set(LEG_JOINT_NAMES) <= movable


def test_every_joint_names_existing_links_and_the_tree_has_one_root(urdf: ET.Element) -> None:
    links = {link.get("name") for link in urdf.findall("link")}
    children = [j.find("child").get("link") for j in urdf.findall("joint")]
    parents = [j.find("parent").get("link") for j in urdf.findall("joint")]
    assert set(children) | set(parents) <= links
    assert len(children) == len(set(children))
    assert links - set(children) == {robot_model.ROOT_LINK}
    assert TAIL_TIP_LINK in links
    assert {foot_link(leg) for leg in LEGS} <= links


def test_servo_limits_come_from_the_controller_table(urdf: ET.Element) -> None:
    for joint in urdf.findall("joint"):
        name = joint.get("name")
        if name not in JOINT_NAMES:
            continue
        limit = joint.find("limit")
        lower, upper = float(limit.get("lower")), float(limit.get("upper"))
        assert (lower, upper) == pytest.approx(JOINT_LIMITS[name], abs=1e-6)
        assert lower < 0 < upper, f"{name}: zero (standing) must lie inside the limits"
        assert float(limit.get("effort")) > 0
        assert float(limit.get("velocity")) > 0


def test_every_link_has_positive_mass_and_inertia(urdf: ET.Element) -> None:
    total = 0.0
    for link in urdf.findall("link"):
        if link.get("name") == robot_model.ROOT_LINK:
            continue  # the massless REP 105 frame (tested above); PyBullet never sees it
        inertial = link.find("inertial")
        assert inertial is not None, link.get("name")
        mass = float(inertial.find("mass").get("value"))
        inertia = inertial.find("inertia")
        moments = [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")]
        assert mass > 0 and all(m > 0 for m in moments), link.get("name")
        # Triangle inequality of principal moments: a physical rigid body.
        a, b, c = moments
        assert a + b >= c * 0.999 and b + c >= a * 0.999 and a + c >= b * 0.999
        total += mass
    assert 2.0 <= total <= 8.0
    assert total == pytest.approx(ROBOT.total_mass_kg)


def test_feet_collide_as_spheres_with_friction(urdf: ET.Element) -> None:
    for leg in LEGS:
        link = urdf.find(f"link[@name='{foot_link(leg)}']")
        spheres = link.findall("collision/geometry/sphere")
        assert len(spheres) == 1
        assert float(spheres[0].get("radius")) == pytest.approx(ROBOT.foot_radius_m)
        assert float(link.find("contact/lateral_friction").get("value")) > 0.5


def test_box_and_cylinder_inertia_formulas() -> None:
    assert box_inertia(12.0, (1.0, 2.0, 3.0)) == pytest.approx((13.0, 10.0, 5.0))
    ixx, iyy, izz = cylinder_inertia(2.0, 0.5, 1.0)
    assert (ixx, iyy, izz) == pytest.approx((2 * (0.75 + 1) / 12, 2 * (0.75 + 1) / 12, 0.25))


def test_robot_table_refuses_a_spring_outside_the_tibia() -> None:
    with pytest.raises(ValueError, match="spring_from_knee_m"):
        RobotTable(spring_from_knee_m=0.5).validate()
    with pytest.raises(ValueError, match="bracket the standing posture"):
        RobotTable(joint_limits={name: (0.1, 1.0) for name in JOINT_NAMES}).validate()
