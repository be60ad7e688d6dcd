"""The one claim of a ROS domain: an amos-ros run on this host takes a ROS_DOMAIN_ID no other
holds, by an flock on a lock file per id, held for as long as the run lives.

Python (the sweep's runs) claims with :class:`DomainClaim`; the scripts (``amos_claim_domain``
in scripts/lib/common.sh) read the ids and their lock files from ``python -m
amos_experiment.domains`` (one ``ID LOCK`` line each, in the order to try them) and flock them
from the shell, so that the lock lives as long as the shell. The range and the lock path are
written here only.
"""

from __future__ import annotations

import fcntl
import sys
from typing import IO

#: ROS domains a run may claim, tried in this order.
DOMAINS = range(101, 233)
#: The lock file that claims a domain (``.format(id)``).
DOMAIN_LOCK = "/tmp/amos-ros-domain-{}.lock"


class DomainClaim:
    """A ROS_DOMAIN_ID no other amos-ros run on this host holds, for the ``with`` block."""

    def __enter__(self) -> int:
        for domain in DOMAINS:
            handle = open(DOMAIN_LOCK.format(domain), "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            self._handle = handle
            self.domain = domain
            return domain
        raise RuntimeError(f"no free ROS_DOMAIN_ID in {DOMAINS.start}..{DOMAINS.stop - 1}")

    def __exit__(self, *exc: object) -> None:
        self._handle.close()


def write_candidates(stream: IO[str]) -> None:
    """One ``ID LOCK`` line per domain, in the order a claim tries them."""
    for domain in DOMAINS:
        stream.write(f"{domain} {DOMAIN_LOCK.format(domain)}\n")


if __name__ == "__main__":
    write_candidates(sys.stdout)
