"""A small URDF writer: links with inertia, visuals and collisions, and joints (no robot here).

Numbers are written with 9 significant digits, so the same table always gives the same text.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

Vector = tuple[float, float, float]
#: A visual: geometry, origin xyz and rpy in the link frame.
Visual = tuple[ET.Element, Vector, Vector]
#: A collision: geometry and origin xyz in the link frame.
Collision = tuple[ET.Element, Vector]

NO_ROTATION: Vector = (0.0, 0.0, 0.0)


def number(value: float) -> str:
    text = f"{value:.9g}"
    return "0" if text == "-0" else text


def vector(values: tuple[float, ...] | list[float]) -> str:
    return " ".join(number(v) for v in values)


def box(size: Vector) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "box", size=vector(size))
    return geometry


def cylinder(radius: float, length: float) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "cylinder", radius=number(radius), length=number(length))
    return geometry


def sphere(radius: float) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, "sphere", radius=number(radius))
    return geometry


def _copy(element: ET.Element) -> ET.Element:
    return ET.fromstring(ET.tostring(element))


class UrdfWriter:
    """Builds one ``<robot>`` element; :meth:`text` gives the file with a generated-by header."""

    def __init__(
        self, robot_name: str, materials: dict[str, tuple[float, float, float, float]], header: str
    ) -> None:
        self.root = ET.Element("robot", name=robot_name)
        self._header = header
        for name, rgba in materials.items():
            material = ET.SubElement(self.root, "material", name=name)
            ET.SubElement(material, "color", rgba=vector(rgba))

    def link(
        self,
        name: str,
        mass: float,
        inertia: Vector,
        com: Vector,
        visuals: list[Visual],
        collisions: list[Collision],
        material: str,
        contact: dict[str, float] | None = None,
    ) -> None:
        link = ET.SubElement(self.root, "link", name=name)
        if contact:
            element = ET.SubElement(link, "contact")
            for key, value in contact.items():
                ET.SubElement(element, key, value=number(value))
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=vector(com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=number(mass))
        ixx, iyy, izz = inertia
        ET.SubElement(
            inertial,
            "inertia",
            ixx=number(ixx),
            ixy="0",
            ixz="0",
            iyy=number(iyy),
            iyz="0",
            izz=number(izz),
        )
        for geometry, xyz, rpy in visuals:
            visual = ET.SubElement(link, "visual")
            ET.SubElement(visual, "origin", xyz=vector(xyz), rpy=vector(rpy))
            visual.append(geometry)
            ET.SubElement(visual, "material", name=material)
        for geometry, xyz in collisions:
            collision = ET.SubElement(link, "collision")
            ET.SubElement(collision, "origin", xyz=vector(xyz), rpy="0 0 0")
            collision.append(_copy(geometry))

    def massless_link(self, name: str) -> None:
        """A link with no inertia, visual or collision: a frame only (e.g. REP 105's base_link)."""
        ET.SubElement(self.root, "link", name=name)

    def joint(
        self,
        name: str,
        kind: str,
        parent: str,
        child: str,
        xyz: Vector,
        axis: Vector | None = None,
        limits: tuple[float, float] | None = None,
        effort: float = 0.0,
        velocity: float = 0.0,
    ) -> None:
        joint = ET.SubElement(self.root, "joint", name=name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=vector(xyz), rpy="0 0 0")
        if axis is not None:
            ET.SubElement(joint, "axis", xyz=vector(axis))
        if limits is not None:
            ET.SubElement(
                joint,
                "limit",
                lower=number(limits[0]),
                upper=number(limits[1]),
                effort=number(effort),
                velocity=number(velocity),
            )
            ET.SubElement(joint, "dynamics", damping="0", friction="0")

    def text(self) -> str:
        tree = ET.ElementTree(self.root)
        ET.indent(tree, space="  ")
        return self._header + ET.tostring(self.root, encoding="unicode") + "\n"
