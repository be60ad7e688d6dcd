"""``experiment.sh --robot emulated`` (issue 19, item 6): the default learning experiment through
hardware_bridge_node and ``bus_emulator --physics sim``, in real time, learns and escapes as in
simulation: caught in attacks 1 and 2 (rho1 0.35, then 0.70), escaped on the sound alone from
attack 3 on. "Caught" is a US onset (the predator came within IR7 range): under the default
attack end (pursuit) every attack ends ``outrun``, the caught ones after the reflex escape.

The run is in real time, so a host that holds up the bridge's process for a few ticks (seen on
a CI machine running two suites at once) trips the default 0.3 s Bus Watchdog, and the bridge
then rightly holds its standing posture. This test is about learning over the bus, not about
the watchdog, so it runs with the longest watchdog the parameter takes (2.5 s); the watchdog's
own behaviour is tested in test_hardware_bridge_node (a bridge that falls silent, arming over a
slow link) and in the emulator's tests.
"""

from __future__ import annotations

import json

import pytest
from amos_experiment import emulated
from amos_hardware.hardware_bridge_node import PARAMETERS as BRIDGE_PARAMETERS

pytestmark = [pytest.mark.graph, pytest.mark.slow]

#: The upper end of hardware_bridge_node's bus_watchdog_s (2.5 s, docs/parameters.md).
LONGEST_BUS_WATCHDOG_S = next(s.maximum for s in BRIDGE_PARAMETERS if s.name == "bus_watchdog_s")


@pytest.mark.timeout(emulated.STARTUP_TIMEOUT_S * 4 + 6 * emulated.SECONDS_PER_ATTACK)
def test_the_emulated_robot_learns_and_escapes_as_in_simulation(tmp_path) -> None:
    result = emulated.run_emulated(
        tmp_path, seed=0, attacks=6, bus_watchdog_s=LONGEST_BUS_WATCHDOG_S, out=lambda _line: None
    )

    assert result == json.loads((tmp_path / "metrics.json").read_text())
    assert result["robot"] == "emulated" and result["finished"], result
    # Checked first: a bridge that held its standing posture stopped walking, and then no
    # figure below means anything (it did while the emulator stepped PyBullet in the process
    # that answers the bus: docs/experiment.md).
    assert not result["bridge_held"], result["bridge_first_errors"]
    attacks = result["attacks"]
    assert [a["index"] for a in attacks] == [1, 2, 3, 4, 5, 6], attacks
    for attack, rho1 in zip(attacks[:2], (0.35, 0.70)):
        assert attack["caught"], attack
        assert attack["rho1_after"] == pytest.approx(rho1, abs=0.01), attack
    for attack in attacks[2:]:
        assert attack["escaped_on_the_sound"] and attack["ended_by"] == "outrun", attack
        assert attack["rho1_after"] == pytest.approx(0.70, abs=0.01), attack
    assert result["escaped_from_attack"] == 3

    assert result["exit_codes"][emulated.BRIDGE] == 0, result["exit_codes"]
    bridge_log = (tmp_path / f"{emulated.BRIDGE}.log").read_text().splitlines()
    # The line close() logs on the way out (not the "...open; torque off..." of the start).
    assert any(line.endswith(f"]: {emulated.TORQUE_OFF_LINE}") for line in bridge_log), bridge_log
