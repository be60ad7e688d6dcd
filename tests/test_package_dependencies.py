"""Every package.xml declares what its code imports, with rosdep keys that resolve.

Each module's imports (all of them, also those inside functions or try blocks) are parsed; an
import of another ROS package must be a dependency of that name, an import of a Python library
must be declared with its rosdep key. Keys of Python libraries are those of ros/rosdistro
(rosdep/python.yaml, read at commit 000730dc5f916eb05b15d3f183bd1c17bf1b4722) or, for those
it lacks, this repository's rosdep/amos.yaml. A declared Python key nothing imports fails too.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from amos_testing import ROOT, UPSTREAM_PACKAGES

SRC = ROOT / "amos_ws" / "src"
#: The project's packages; the upstream ones the workspace rebuilds (tf2_msgs) are ROS packages.
PACKAGES = sorted(
    p.name
    for p in SRC.iterdir()
    if (p / "package.xml").is_file() and p.name not in UPSTREAM_PACKAGES
)
#: Python import name -> rosdep key, as rosdistro's python.yaml spells them.
ROSDISTRO_KEYS = {
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pybullet": "python3-pybullet-pip",
    "pybullet_utils": "python3-pybullet-pip",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "serial": "python3-serial",
    "rosbags": "python3-rosbags-pip",
}
#: Keys this repository defines (rosdep/amos.yaml), for libraries rosdistro has no key for.
OWN_KEYS = {
    "imageio_ffmpeg": "python3-imageio-ffmpeg-pip",
    "distributed": "python3-distributed-pip",
    "dynamixel_sdk": "python3-dynamixel-sdk-pip",
}
#: ROS packages the code imports (their rosdep key is the package name).
ROS_PACKAGES = {
    "rclpy",
    "ament_index_python",
    "launch",
    "launch_ros",
    "builtin_interfaces",
    "rcl_interfaces",
    "std_msgs",
    "std_srvs",
    "sensor_msgs",
    "nav_msgs",
    "geometry_msgs",
    "rosgraph_msgs",
    "diagnostic_msgs",
    "visualization_msgs",
    "tf2_msgs",
}
#: ROS packages a launch file starts rather than imports (amos_bringup: robot_state_publisher
#: where it is installed).
STARTED_PACKAGES = {"robot_state_publisher"}


#: The repository's test rig (tests/amos_testing.py, tests/scenario_timeline.py), which some
#: package tests use: not a dependency a package could declare.
TEST_RIG = {"amos_testing", "scenario_timeline"}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"__future__"} - TEST_RIG


def _key(module: str) -> str:
    if module in ROS_PACKAGES or module in PACKAGES:
        return module
    key = ROSDISTRO_KEYS.get(module) or OWN_KEYS.get(module)
    assert key, f"no rosdep key known for the import {module!r}: add it to this test"
    return key


def _declared(package: str) -> tuple[set[str], set[str]]:
    manifest = ET.parse(SRC / package / "package.xml").getroot()
    run = {e.text for tag in ("depend", "exec_depend") for e in manifest.findall(tag)}
    test = {e.text for e in manifest.findall("test_depend")}
    return run, test


def _code(package: str) -> tuple[set[str], set[str]]:
    root = SRC / package
    modules = [*(root / package).rglob("*.py"), *(root / "launch").glob("*.py")]
    tests = list((root / "test").glob("*.py"))
    used = set().union(*(_imports(p) for p in modules)) - {package}
    tested = set().union(*(_imports(p) for p in tests)) - {package} if tests else set()
    return {_key(m) for m in used}, {_key(m) for m in tested}


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_is_declared_in_package_xml(package: str) -> None:
    run, test = _declared(package)
    used, tested = _code(package)
    assert used - run == set(), f"{package}/package.xml lacks exec_depend {sorted(used - run)}"
    missing = tested - run - test
    assert missing == set(), f"{package}/package.xml lacks test_depend {sorted(missing)}"


@pytest.mark.parametrize("package", PACKAGES)
def test_every_declared_python_library_is_imported(package: str) -> None:
    run, test = _declared(package)
    used, tested = _code(package)
    python_keys = {k for k in run | test if k.startswith("python3-")}
    assert python_keys - used - tested == set(), f"{package} declares unused {python_keys}"


def test_every_declared_key_is_a_package_or_a_rosdep_key() -> None:
    own = set(yaml.safe_load((ROOT / "rosdep" / "amos.yaml").read_text()))
    assert own == set(OWN_KEYS.values())
    known = ROS_PACKAGES | STARTED_PACKAGES | set(PACKAGES) | set(ROSDISTRO_KEYS.values()) | own
    for package in PACKAGES:
        run, test = _declared(package)
        assert (run | test) - known == set(), package
