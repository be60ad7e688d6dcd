"""scripts/doctor.sh says in one line what is wrong and how to fix it."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from amos_testing import ROOT, environment

DOCTOR = str(ROOT / "scripts" / "doctor.sh")


def _doctor(**changes: str | None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [DOCTOR], env=environment(**changes), capture_output=True, text=True, timeout=300
    )


def _problems(result: subprocess.CompletedProcess) -> list[str]:
    return [line for line in result.stdout.splitlines() if line.startswith("PROBLEM")]


def test_the_test_environment_has_no_problem() -> None:
    result = _doctor()
    assert result.returncode == 0, result.stdout + result.stderr
    assert _problems(result) == []
    assert result.stdout.splitlines()[-1] == "0 problems"
    assert any("executables run on" in line for line in result.stdout.splitlines())


def test_each_problem_is_one_line_with_its_fix() -> None:
    result = _doctor(ROS_DOMAIN_ID="300", ROS_AUTOMATIC_DISCOVERY_RANGE=None)
    assert result.returncode == 1
    problems = _problems(result)
    assert len(problems) == 2, result.stdout
    assert "ROS_DOMAIN_ID=300" in problems[0] and "-- fix: export ROS_DOMAIN_ID=" in problems[0]
    assert "discovery reaches the whole subnet" in problems[1]
    assert "fix: export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST" in problems[1]


def test_a_middleware_that_is_not_installed_is_named() -> None:
    problems = _problems(_doctor(RMW_IMPLEMENTATION="rmw_not_here"))
    assert any("RMW_IMPLEMENTATION=rmw_not_here is not installed" in p for p in problems)
    assert any(p.startswith("PROBLEM rclpy does not import") for p in problems)
    assert not any("numpy" in p.split("--")[0] for p in problems)  # numpy is fine


def test_an_interpreter_without_the_packages_is_named_for_every_executable(
    tmp_path: Path,
) -> None:
    # python3 on PATH is a bare interpreter (this machine's /usr/bin/python3 has no rclpy):
    # what a node started with `#!/usr/bin/env python3` outside the environment would run on.
    bare = tmp_path / "bin"
    bare.mkdir()
    (bare / "python3").write_text('#!/bin/sh\nexec /usr/bin/env -i /usr/bin/python3 -I "$@"\n')
    (bare / "python3").chmod(0o755)
    result = _doctor(PATH=f"{bare}{os.pathsep}{os.environ['PATH']}")
    problems = [p for p in _problems(result) if "runs on" in p]
    assert any("lib/amos_sim_bridge/sim_bridge_node" in p for p in problems), result.stdout
    assert all("cannot import" in p and "fix: source scripts/activate.sh" in p for p in problems)
    assert len(problems) >= 5
