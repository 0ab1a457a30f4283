"""What pmmkit's forked processes share (the analysis' worker processes,
:mod:`pmmkit.derivatives.analysis`; the plot processes, :mod:`pmmkit.reporting.render` and
:mod:`pmmkit.reporting.plot_process`): the cores this process may use, and the warnings of one
process given again in another, where the caller's filters see them."""

from __future__ import annotations

import os
import sys
import warnings

__all__ = ["usable_cores", "caught_warnings", "reissue"]


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it, else
    the machine's cores)."""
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
