"""The C allocator of the ``pmmkit`` process: glibc told to keep the memory it has freed.

The analysis works on arrays of ~1 MB (a record channel of 1e5 samples) and a few of ~10 MB
(its regressor rows), allocated and freed run after run. glibc's malloc serves a request from
its heap below its *mmap threshold* and from a fresh ``mmap`` above it, and gives the top of its
heap back to the system when more than its *trim threshold* is free there. Both thresholds
start low (128 kB) and rise only when a large block is freed (to its size, up to 32 MB, the trim
threshold to twice that), so how often freed pages go back to the system, and must be faulted
in again (zeroed by the kernel) at the next run, depends on the largest array the process has
happened to free: a nominal-motion analysis of 100 runs x 1e5 samples faulted in ~1 GB of pages
in one process and none in another.

:func:`tune_allocator` sets both thresholds from the start to where glibc's own rule takes them
at most: ``M_MMAP_THRESHOLD`` 32 MB and ``M_TRIM_THRESHOLD`` 64 MB (``mallopt``). The process
then keeps up to 64 MB of freed memory for its next arrays. It is called in processes pmmkit
owns: the ``pmmkit`` program, and the analysis' forked worker processes
(:mod:`pmmkit.derivatives.analysis`, gone with their pool; measured there: 0.85-0.9x their
CPU time with default thresholds). The library never calls it in its caller's process (a
program that imports pmmkit keeps its own allocator settings). It
is a no-op where the C library is not glibc (macOS, Windows, musl), and when the environment
sets glibc's malloc variables (``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TRIM_THRESHOLD_``,
``MALLOC_TOP_PAD_``, ``MALLOC_MMAP_MAX_`` or a ``glibc.malloc`` tunable in ``GLIBC_TUNABLES``):
the user's choice stands. ``PMMKIT_MALLOC=default`` leaves glibc's defaults. See
docs/performance.md.
"""

from __future__ import annotations

import os
import sys

__all__ = ["tune_allocator", "MMAP_THRESHOLD", "TRIM_THRESHOLD"]

#: mallopt parameter numbers (glibc's malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
#: bytes: glibc's largest dynamic mmap threshold on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX)...
MMAP_THRESHOLD = 32 * 1024 * 1024
#: ... and the trim threshold its dynamic rule pairs with it (twice the mmap threshold)
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD
#: Environment variables by which a user sets glibc's malloc: then nothing is changed.
_USER_SETTINGS = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_",
                  "MALLOC_MMAP_MAX_")


def _glibc(loader=None):
    """The process's C library through ctypes when it is glibc, else None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        libc = (loader or ctypes.CDLL)(None)  # the C library the interpreter is linked to
        libc.gnu_get_libc_version  # (glibc only: musl has no such function)  # noqa: B018
        return libc
    except (OSError, AttributeError, ImportError):
        return None


def tune_allocator(environ=None, loader=None) -> bool:
    """Set glibc's mmap and trim thresholds for the pmmkit process (module docstring).

    Parameters
    ----------
    environ : mapping, optional
        The environment consulted (default ``os.environ``).
    loader : callable, optional
        Opens the C library (default ``ctypes.CDLL``; for tests).

    Returns
    -------
    bool
        True when both thresholds were set; False when nothing was changed (not glibc, the
        user's own malloc settings in the environment, ``PMMKIT_MALLOC=default``, or mallopt
        refused).
    """
    env = os.environ if environ is None else environ
    if env.get("PMMKIT_MALLOC", "").strip().lower() == "default":
        return False
    if any(k in env for k in _USER_SETTINGS) or "glibc.malloc" in env.get("GLIBC_TUNABLES", ""):
        return False
    libc = _glibc(loader)
    if libc is None:
        return False
    # the mmap threshold first: setting either stops glibc's dynamic adjustment of both
    ok = libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
    return bool(ok and libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1)
