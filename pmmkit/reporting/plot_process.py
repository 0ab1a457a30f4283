"""A plot process started before the work, so that matplotlib's import overlaps it.

Importing matplotlib and pyplot costs ~0.2 s of CPU, as much as a whole ``pmmkit simulate``
of a bundled ship without its plot. A command that knows at its start that it will draw calls
:func:`start` first: a forked child imports :mod:`pmmkit.reporting.render` (matplotlib with
Agg) on the second core while this process works, then waits. :meth:`PlotProcess.draw` hands
it the figures, the child makes and saves them with :class:`~pmmkit.reporting.render.PlotJobs`
(on every core, as this process would have) and answers with the files written and the
warnings they gave, which are given again here.

The child was forked before the data of the figures existed, so a job is pickled: a
module-level function and plain data (arrays, numbers, strings), not a closure. This module
imports neither matplotlib nor numpy.

:func:`start` gives None where :class:`~pmmkit.reporting.render.PlotJobs` would draw serially
in this process (one core, ``PMMKIT_PLOT_WORKERS=1``, no ``fork`` or not Linux, other Python
threads running) or where the backend is not this module's to choose (matplotlib already
imported, ``MPLBACKEND`` other than Agg); the caller then draws with ``PlotJobs`` itself. So
does :meth:`PlotProcess.draw` (returns None) when the child cannot take the jobs: it died, a
job could not be pickled or failed, so that an error is raised by this process, as without
the plot process. Every figure is drawn by the same code either way: the same files, byte for
byte (tests/test_plot_jobs.py, tests/test_plot_process.py).
"""

from __future__ import annotations

import os
import signal
import sys
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path

from pmmkit.reporting._processes import caught_warnings, cores, reissue

__all__ = ["PlotProcess", "start"]


def _may_fork() -> bool:
    """Whether a plot process may be forked now (the conditions of ``PlotJobs``, told without
    importing matplotlib)."""
    import threading

    if not sys.platform.startswith("linux") or cores() < 2:
        return False
    if "matplotlib" in sys.modules:  # the caller's matplotlib (a backend chosen, figures open)
        return False
    backend = os.environ.get("MPLBACKEND", "").strip().lower()
    if backend not in ("", "agg"):
        return False
    main = threading.main_thread()
    return threading.current_thread() is main and all(
        t is main or t.daemon for t in threading.enumerate())


def start() -> PlotProcess | None:
    """Fork the plot process (it starts importing matplotlib at once), or None where the
    figures are better drawn in this process (see the module's description)."""
    if not _may_fork():
        return None
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    for stream in (sys.stdout, sys.stderr):  # (the child must not write what is buffered)
        if stream is not None:
            stream.flush()
    recv, send = ctx.Pipe(duplex=True)
    # not a daemon: it forks the helpers of PlotJobs (multiprocessing gives a daemon no
    # children); it ends when this end of the pipe closes, which close() and exit do
    p = ctx.Process(target=_serve, args=(send, recv))
    try:
        with warnings.catch_warnings():  # (Python >= 3.12 warns of any daemon thread)
            warnings.filterwarnings("ignore", "This process", DeprecationWarning)
            p.start()
    except OSError:  # no process to be had: drawn here
        recv.close()
        send.close()
        return None
    send.close()
    return PlotProcess(p, recv)


class PlotProcess:
    """The forked plot process of :func:`start`: :meth:`draw` once, or :meth:`close`.

    Parameters
    ----------
    process : multiprocessing.Process
        The child, running :func:`_serve`.
    conn : multiprocessing.connection.Connection
        This end of the pipe to it.
    """

    def __init__(self, process, conn):
        self._process, self._conn = process, conn
        self._answered = False

    def draw(self, jobs: list[tuple[Path, Callable, tuple, dict]], *, dpi: int | None = None,
             svg: bool = False) -> list[Path] | None:
        """Make and save ``jobs`` in the plot process: (path, function, args, kwargs) each, the
        function returning a Figure (or None: no file), as
        :meth:`pmmkit.reporting.render.PlotJobs.add` takes them. The PNG files written, in
        the order of the jobs, their warnings given here; None when the plot process could
        not make them all (nothing to trust of what it wrote: the caller draws every job
        itself). The process is closed either way.
        """
        import pickle

        try:
            if self._conn is None:
                return None
            try:
                self._conn.send(([(str(p), f, a, k) for p, f, a, k in jobs], dpi, svg))
                answer = self._conn.recv()
                self._answered = True  # (it exits by itself now)
            except (EOFError, OSError, pickle.PicklingError, AttributeError, TypeError):
                return None  # the child is gone, or a job is not plain data
            if answer[0] != "ok":
                return None  # failed there: made again by the caller, to raise here
            _, paths, caught = answer
            reissue(caught)
            return [Path(p) for p in paths]
        finally:
            self.close()

    def close(self) -> None:
        """End the plot process and wait for it: killed unless it has answered (the command
        failed, drew nothing or was interrupted: neither its import nor its figures are
        waited for)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
            if self._process is not None and not self._answered:
                self._process.kill()
        if self._process is not None:
            self._process.join(timeout=30)
            if self._process.is_alive():
                self._process.kill()
                self._process.join()
            self._process = None

    def __enter__(self) -> PlotProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _serve(conn, parent_end) -> None:
    """The plot process: matplotlib imported, then the jobs made when they come."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it ends this
    parent_end.close()  # (inherited: held open here, the parent's close would never be seen)
    try:
        with warnings.catch_warnings(record=True) as imported:  # (given again with the jobs')
            warnings.simplefilter("always")
            render = _import_render()  # what this process is for, while the parent works

        try:
            message = conn.recv()
        except (EOFError, OSError):  # closed without jobs (the command failed or drew none)
            return
        try:
            jobs, dpi, svg = message
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                plot_jobs = render.PlotJobs(dpi=dpi, svg=svg)
                for path, make, args, kwargs in jobs:
                    plot_jobs.add(path, make, *args, **kwargs)
                paths = plot_jobs.run()
            answer = ("ok", [str(p) for p in paths], caught_warnings([*imported, *caught]))
        except Exception:  # noqa: BLE001 - made again by the parent, which raises it
            answer = ("failed", traceback.format_exc())
        conn.send(answer)
    finally:
        conn.close()
        # out without multiprocessing's clean-up (flushes of streams this process never
        # wrote, whose locks another thread of the parent may have held at the fork)
        os._exit(0)


#: The matplotlib versions whose import :func:`_import_render` shortens (the code of
#: ``matplotlib.artist`` read: ``kwdoc`` is called by name at class creation, and only for
#: docstrings); another version is imported as it comes.
KWDOC_SKIPPED_ON = ((3, 11),)


def _import_render():
    """:mod:`pmmkit.reporting.render` imported, in the plot process, without the property
    lists matplotlib writes into the docstrings of its artists' ``set`` methods.

    Every Artist class made at import formats the docstring of its ``set`` from the docstrings
    of all its setters (``matplotlib.artist.kwdoc``), 0.05-0.09 s of the ~0.2 s the import of
    pyplot takes. Nobody reads a docstring in this process (it draws the jobs it is given and
    exits), so ``kwdoc`` gives one line instead while pyplot is imported, and is itself again
    afterwards. Only docstrings are made of it; the signatures, aliases and properties of the
    artists, and so the figures, are matplotlib's own (tests/test_plot_process.py). Only on
    :data:`KWDOC_SKIPPED_ON`, the versions whose code was read; never in a user's process.
    """
    import matplotlib
    import matplotlib.artist as artist

    version = tuple(int(p) for p in matplotlib.__version__.split(".")[:2] if p.isdigit())
    kwdoc = getattr(artist, "kwdoc", None)
    if version not in KWDOC_SKIPPED_ON or not callable(kwdoc):
        from pmmkit.reporting import render
        return render
    artist.kwdoc = _one_line_kwdoc
    try:
        from pmmkit.reporting import render
    finally:
        artist.kwdoc = kwdoc
    return render


def _one_line_kwdoc(artist) -> str:
    """What a docstring of the plot process says in place of an artist's properties."""
    return "Properties: (not listed in pmmkit's plot process)"
