"""What the plot processes share (pmmkit.reporting.render's forked helpers and the plot process
of pmmkit.reporting.plot_process): the cores they may use, counted once, and the warnings of
one process given again in another, where the caller's filters see them. No matplotlib here:
the caller of the plot process does not import it."""

from __future__ import annotations

import os
import sys
import warnings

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
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def caught_warnings(caught) -> list[tuple]:
    """Recorded warnings (``warnings.catch_warnings(record=True)``) as picklable tuples
    (message, category, filename, lineno), for :func:`reissue` in another process."""
    return [(str(w.message), w.category, w.filename, w.lineno) for w in caught]


def reissue(caught) -> None:
    """Give the warnings of :func:`caught_warnings` again where the caller's filters see
    them, as from the module that gave them (its registry: a warning shown once is shown
    once here too)."""
    for message, category, filename, lineno in caught:
        module = _module_of(filename)
        # (module=None given is taken as a module named None, which no filter lets through:
        # a warning of code without a file, such as python -c's, was lost)
        where = {} if module is None else {
            "module": module.__name__,
            "registry": vars(module).setdefault("__warningregistry__", {})}
        warnings.warn_explicit(message, category, filename, lineno, **where)


def _module_of(filename: str):
    """The loaded module of a source file, or None."""
    for module in list(sys.modules.values()):
        if getattr(module, "__file__", None) == filename:
            return module
    return None
