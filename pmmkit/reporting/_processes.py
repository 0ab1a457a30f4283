"""The cores the plot processes may use (pmmkit.reporting.render's forked helpers and the plot
process of pmmkit.reporting.plot_process), counted once, and the warnings relay they share
with the analysis' workers (:mod:`pmmkit._processes`). No matplotlib here: the caller of the
plot process does not import it."""

from __future__ import annotations

import os

from pmmkit._processes import caught_warnings, reissue, usable_cores

__all__ = ["cores", "caught_warnings", "reissue"]


def cores() -> int:
    """The cores this process may run on; ``PMMKIT_PLOT_WORKERS`` (an integer >= 1)
    overrides the count."""
    env = os.environ.get("PMMKIT_PLOT_WORKERS", "").strip()
    if env:
        try:
            return max(int(env), 1)
        except ValueError:
            return 1
    return usable_cores()
