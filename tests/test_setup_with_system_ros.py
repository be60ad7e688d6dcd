"""The two README commands where ROS 2 Jazzy is installed and sourced.

There is no /opt/ros on these machines, so the test makes a stand-in for one: the same ROS 2
Jazzy wheels the project pins, installed into a prefix of their own with the tf2_msgs the
workspace built (a Jazzy installation has it, the wheels do not), and a setup.bash that
exports what /opt/ros/jazzy/setup.bash would (ROS_DISTRO, AMENT_PREFIX_PATH, PYTHONPATH,
LD_LIBRARY_PATH; no ros2 CLI, as here). A copy of the project's files is then set up, run and
checked under it: set-up must take rclpy and tf2_msgs from the sourced installation, not from
PyPI nor from a build of its own.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from amos_testing import ROOT, copy_of_the_project, skip_or_fail

pytestmark = pytest.mark.slow
#: What the project's own environment puts into the environment; none of it may leak into
#: the "fresh shell" the stand-in is sourced in.
LEAKED = ("VIRTUAL_ENV", "AMENT_PREFIX_PATH", "PYTHONPATH", "LD_LIBRARY_PATH", "CMAKE_PREFIX_PATH")
KEPT = ("ROS_LOG_DIR", "ROS_AUTOMATIC_DISCOVERY_RANGE")
#: Run with the project's python: where rclpy comes from, and the ROS wheels in its own venv.
WHERE_IS_RCLPY = """\
import importlib.metadata
import sysconfig

import rclpy
import tf2_msgs

print(rclpy.__file__)
print(tf2_msgs.__file__)
own = importlib.metadata.distributions(path=[sysconfig.get_paths()["purelib"]])
print(sorted(d.name for d in own if d.name.startswith("ros-jazzy")))
"""


def _fresh_shell_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in LEAKED}
    env = {k: v for k, v in env.items() if not k.startswith(("COLCON", "_ROS_WHEELS", "ROS_"))}
    # The test run's isolation stays: its log folder and localhost-only discovery.
    env.update({k: os.environ[k] for k in KEPT if k in os.environ})
    ours = (str(ROOT / ".venv"), str(ROOT / "amos_ws"))
    env["PATH"] = os.pathsep.join(
        part for part in env["PATH"].split(os.pathsep) if not part.startswith(ours)
    )
    return env


def _run(command: str, cwd: Path, env: dict[str, str], timeout_s: float) -> str:
    result = subprocess.run(
        ["bash", "-c", command],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 0, f"{command!r} exited {result.returncode}:\n{output[-4000:]}"
    return output


def _system_ros(prefix: Path, env: dict[str, str]) -> Path:
    """Install the pinned ROS 2 wheels into ``prefix`` and write its setup.bash."""
    pins = [
        line.strip()
        for line in (ROOT / "requirements.txt").read_text().splitlines()
        if line.startswith("ros-jazzy-")
    ]
    python = shutil.which("python3", path=env["PATH"])
    assert python is not None
    _run(f"{python} -m venv {prefix}", ROOT, env, 120)
    install = subprocess.run(
        [f"{prefix}/bin/pip", "install", "--quiet", "--disable-pip-version-check", *pins],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if install.returncode != 0:
        output = install.stdout + install.stderr
        offline = ("No matching distribution", "Could not find a version", "connection", "resolve")
        if any(phrase.lower() in output.lower() for phrase in offline):
            skip_or_fail(f"the pinned ROS 2 wheels cannot be downloaded here: {output[-300:]}")
        raise AssertionError(f"pip install of the ROS 2 pins failed:\n{output[-4000:]}")
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = prefix / "lib" / version / "site-packages"
    # A Jazzy installation has tf2_msgs; the wheels have none. The stand-in gets the one the
    # workspace built on the same wheels from upstream's definitions (it is relocatable: its
    # libraries and modules are found through LD_LIBRARY_PATH and PYTHONPATH, set below).
    built = ROOT / "amos_ws" / "install" / "tf2_msgs"
    if not (built / "lib" / version / "site-packages" / "tf2_msgs").is_dir():
        skip_or_fail(f"no tf2_msgs for {version} built in the workspace to give the stand-in")
    shutil.copytree(built, prefix, symlinks=True, dirs_exist_ok=True)
    libs = ":".join(str(p) for p in sorted(site.glob("ros_*.libs")))
    setup = prefix / "setup.bash"
    setup.write_text(
        "export ROS_DISTRO=jazzy ROS_VERSION=2 ROS_PYTHON_VERSION=3\n"
        f"export AMENT_PREFIX_PATH={prefix}\n"
        f'export PYTHONPATH={site}"${{PYTHONPATH:+:$PYTHONPATH}}"\n'
        f'export LD_LIBRARY_PATH={prefix}/lib:{libs}"${{LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}}"\n'
        # The wheels' .pth sets LD_LIBRARY_PATH by re-executing python; from PYTHONPATH it
        # does not run, and the line above has done its work.
        "export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1\n"
    )
    return setup


# Two pip installs (the stand-in's ROS wheels, then the project's other pins), a colcon build
# and an experiment: several minutes on a loaded 2-core machine, beyond the default 300 s.
@pytest.mark.timeout(1200)
def test_setup_and_experiment_use_a_sourced_ros_installation(tmp_path: Path) -> None:
    env = _fresh_shell_env()
    setup_bash = _system_ros(tmp_path / "ros", env)
    project = tmp_path / "project"
    copy_of_the_project(project)
    sourced = f"source {setup_bash} && "

    output = _run(sourced + "./scripts/setup.sh", project, env, 900)
    assert "ROS 2 Jazzy is sourced" in output
    assert not (project / "amos_ws" / "build" / "tf2_msgs").exists()  # the system's is used
    venv_config = (project / ".venv" / "pyvenv.cfg").read_text()
    assert "include-system-site-packages = true" in venv_config
    where_script = tmp_path / "where_is_rclpy.py"
    where_script.write_text(WHERE_IS_RCLPY)
    where = _run(
        sourced + f"source scripts/activate.sh >/dev/null 2>&1 && python {where_script}",
        project,
        env,
        120,
    ).splitlines()
    assert where[-3].startswith(str(tmp_path / "ros")), where  # rclpy of the sourced install
    assert where[-2].startswith(str(tmp_path / "ros")), where  # and its tf2_msgs
    assert where[-1] == "[]", where  # and no ROS wheel of its own in the project's venv

    out = tmp_path / "run"
    _run(sourced + f"./scripts/experiment.sh --attacks 1 --out {out}", project, env, 600)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["attacks"][0]["us_onsets"] == 1
    assert metrics["attacks"][0]["rho1_after"] == pytest.approx(0.35)
