"""The one domain claim, from Python and from the scripts."""

from __future__ import annotations

import io
import subprocess
from pathlib import Path

from amos_experiment import domains
from amos_experiment.domains import DOMAIN_LOCK, DOMAINS, DomainClaim, write_candidates

COMMON_SH = Path(__file__).resolve().parents[4] / "scripts" / "lib" / "common.sh"


def test_the_candidates_are_every_domain_with_its_lock_in_order() -> None:
    stream = io.StringIO()
    write_candidates(stream)
    lines = stream.getvalue().splitlines()
    assert lines == [f"{domain} {DOMAIN_LOCK.format(domain)}" for domain in DOMAINS]
    assert lines[0] == "101 /tmp/amos-ros-domain-101.lock"
    assert lines[-1].startswith("232 ")


def test_two_claims_in_one_process_take_two_domains() -> None:
    with DomainClaim() as first, DomainClaim() as second:
        assert first != second
        assert {first, second} <= set(DOMAINS)


def test_the_script_claim_skips_a_domain_python_holds() -> None:
    with DomainClaim() as held:
        script = (
            f"source {COMMON_SH}; amos_claim_domain; echo $ROS_DOMAIN_ID; "
            f"flock -n /tmp/amos-ros-domain-{held}.lock true && echo free || echo held"
        )
        out = subprocess.run(
            ["bash", "-c", script], capture_output=True, text=True, check=True, timeout=60
        ).stdout.split()
    assert int(out[0]) != held and int(out[0]) in DOMAINS
    assert out[1] == "held"


def test_the_module_prints_the_candidates() -> None:
    out = subprocess.run(
        ["python", "-m", domains.__name__], capture_output=True, text=True, check=True
    ).stdout
    assert out.splitlines()[0] == "101 /tmp/amos-ros-domain-101.lock"
