"""Figures made and saved on every core: the plots of a command as one list of jobs.

Drawing a figure is pure Python inside matplotlib (ticks, text, layout), one core each, and the
figures of a command do not depend on one another. :class:`PlotJobs` collects them (a
function that makes the figure, and the file it goes to) and :meth:`PlotJobs.run` makes and
saves them in this process and in forked copies of it (``fork``: the children inherit the
analysis and the figures' inputs, nothing is pickled but the paths written back). Every
figure is drawn by the same code with the same matplotlib state whichever process draws it,
so the files are the same as those of a serial run, byte for byte.

The processes take the next job from a shared counter (the figures differ in cost). Serial,
in this process, where forking is not safe or not worth it: a single figure or a single core,
a platform without ``fork`` (or macOS, where system frameworks do not survive it), a backend
other than Agg (a notebook's inline figures), other Python threads running (daemon threads
aside, such as a progress bar's monitor), or ``PMMKIT_PLOT_WORKERS=1``. A child that dies
leaves its figures to this process. While a figure is made the cyclic garbage collector
waits (:func:`_young_garbage`). Each process draws inside
:func:`pmmkit.reporting.plots.figure_templates`: a record plot of the same layout as one drawn
before in that process is filled into the same figure (the same pixels as a new one,
tests/test_figure_templates.py), so the files do not depend on which process drew them.
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import matplotlib

from pmmkit._progress import step
from pmmkit.reporting import plots
from pmmkit.reporting._processes import caught_warnings, cores, reissue

__all__ = ["PlotJobs", "plot_workers"]


def plot_workers(n_jobs: int) -> int:
    """Processes to draw ``n_jobs`` figures with (1: serial, in this process).

    The cores this process may run on, at most one per figure; ``PMMKIT_PLOT_WORKERS`` (an
    integer >= 1) overrides the core count.
    """
    n = cores()
    if (n < 2 or n_jobs < 2 or not sys.platform.startswith("linux")
            or matplotlib.get_backend().lower() != "agg" or _threads_running()):
        return 1
    return min(n, n_jobs)


def _threads_running() -> bool:
    """Python threads besides this one that may hold a lock a child needs: any but daemon
    threads (a progress bar's monitor sleeps in one)."""
    main = threading.main_thread()
    return threading.current_thread() is not main or any(
        t is not main and not t.daemon for t in threading.enumerate())


class PlotJobs:
    """Figures to make and save as PNG (and SVG), all at once on every core.

    Parameters
    ----------
    dpi : int, optional
        Resolution of the PNG files (default :data:`pmmkit.reporting.plots.DEFAULT_DPI`).
    svg : bool
        Write SVG files too.
    progress : callable, optional
        Called as each file is written (``plot <stem>``, step kind ``"plot"``).
    """

    def __init__(self, *, dpi: int | None = None, svg: bool = False, progress=None):
        self.dpi = plots.DEFAULT_DPI if dpi is None else int(dpi)
        self.svg = svg
        self.progress = progress
        self._jobs: list[tuple[Path, Callable, tuple, dict]] = []
        self._running = self._workers = None

    def __len__(self) -> int:
        return len(self._jobs)

    def add(self, path: str | Path, make: Callable, *args, **kwargs) -> None:
        """Queue ``make(*args, **kwargs)``, a Figure (or None: no file) saved to ``path``
        (its suffix becomes .png)."""
        self._jobs.append((Path(path), make, args, kwargs))

    def run(self) -> list[Path]:
        """Make and save every queued figure; the PNG files written, in the order queued.
        The queue is emptied."""
        self.start()
        return self.wait()

    def start(self) -> None:
        """Start the forked helpers on the queued figures (they begin at once), so that this
        process can write other files meanwhile; :meth:`wait` then draws here too and
        returns the files. Figures queued after this wait for the next start."""
        if self._running is not None:
            raise RuntimeError("PlotJobs.start: already started; wait() first")
        jobs, self._jobs = self._jobs, []
        n = plot_workers(len(jobs))
        self._running = jobs
        self._workers = _Workers(jobs, n, self._do) if n > 1 else None

    def wait(self) -> list[Path]:
        """Make the started figures not yet made (here, with the helpers), wait for the
        helpers; the PNG files written, in the order queued."""
        if self._running is None:
            self.start()
        jobs, workers = self._running, self._workers
        with plots.figure_templates():  # (figures of one layout made once per process)
            try:
                results = {} if workers is None else workers.finish(
                    lambda i, result: self._done(jobs, i, result))
            except BaseException:
                self.close()
                raise
            if workers is not None:
                workers.close(kill=False)  # (each has said it is done)
            self._running = self._workers = None
            for i in range(len(jobs)):  # serial, or what a child left (failed: fails again)
                if i not in results:
                    results[i] = self._done(jobs, i, self._do(jobs[i], capture=False))
        return [Path(results[i]) for i in range(len(jobs)) if results[i] is not None]

    @contextmanager
    def drawing(self):
        """The queued figures drawn while the body of the ``with`` runs: :meth:`start` on
        entry, :meth:`wait` when the body ends, :meth:`close` (the helpers stopped, nothing
        waited for) when it raises."""
        self.start()
        try:
            yield self
        except BaseException:
            self.close()
            raise
        self.wait()

    def close(self) -> None:
        """Stop the helpers of :meth:`start` without waiting for their figures (after an
        error); nothing when none runs."""
        if self._workers is not None:
            self._workers.close(kill=True)
        self._running = self._workers = None

    def _do(self, job, capture: bool = True) -> tuple[str | None, list]:
        """Make and save one figure: (the PNG path or None, the warnings it gave when
        ``capture``, to be given again in the parent)."""
        path, make, args, kwargs = job
        if not capture:
            with _young_garbage():
                fig = make(*args, **kwargs)
                out = None if fig is None else str(plots.save(fig, path, svg=self.svg,
                                                             dpi=self.dpi))
                del fig
            return out, []
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = self._do(job, capture=False)[0]
        return out, caught_warnings(caught)

    def _done(self, jobs, i: int, result) -> str | None:
        out, caught = result
        reissue(caught)  # where the filters of the caller see them
        if out is not None:
            step(self.progress, f"plot {Path(out).stem}", "plot")
        return out


@contextmanager
def _young_garbage():
    """The cyclic garbage collector off while a figure is made and saved, then one collection
    of the youngest generation: a figure is some 50 000 objects in reference cycles, and
    left to the collector's thresholds they set off full collections of every object of the
    process (a fifth of the time of the demo's plots); collected once, after the figure is
    closed, only the figure's own objects are looked at."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
        gc.collect(0)


class _Workers:
    """``n - 1`` forked children taking jobs from a shared counter, as this process does in
    :meth:`finish`."""

    def __init__(self, jobs, n: int, do):
        import multiprocessing as mp  # deferred: only a parallel run needs it

        ctx = mp.get_context("fork")
        for stream in (sys.stdout, sys.stderr):  # a child flushes them as it exits
            if stream is not None:
                stream.flush()
        self.jobs, self.do = jobs, do
        self.counter = ctx.Value("i", 0)
        self.children = []
        for _ in range(n - 1):
            recv, send = ctx.Pipe(duplex=False)
            p = ctx.Process(target=_child, args=(jobs, self.counter, send, do), daemon=True)
            try:
                with warnings.catch_warnings():  # (Python >= 3.12 warns of any daemon thread)
                    warnings.filterwarnings("ignore", "This process", DeprecationWarning)
                    p.start()
            except OSError:  # no process to be had: the figures are drawn with fewer
                recv.close()
                break
            finally:
                send.close()
            self.children.append((p, recv))

    def finish(self, done) -> dict:
        """Jobs here until none is left, then the children's; {index: done(index, result)} of
        the jobs finished (a dead child's, or a failed one, are missing)."""
        results: dict = {}
        open_ = list(self.children)

        def drain(block: bool) -> None:
            for item in list(open_):
                recv = item[1]
                while block or recv.poll():
                    try:
                        msg = recv.recv()
                    except (EOFError, OSError):  # the child is gone: its jobs are redone
                        msg = None
                    if msg is None:
                        open_.remove(item)
                        break
                    i, ok, payload = msg
                    if ok:  # (a failed job is made again in this process, to raise there)
                        results[i] = done(i, payload)

        while (i := _next(self.counter)) < len(self.jobs):
            results[i] = done(i, self.do(self.jobs[i]))
            drain(block=False)
        drain(block=True)
        return results

    def close(self, kill: bool) -> None:
        """Wait for the children (``kill``: end them first)."""
        for p, recv in self.children:
            if kill:
                p.kill()
            p.join(timeout=30)
            if p.is_alive():
                p.kill()
                p.join()
            recv.close()
        self.children = []


def _next(counter) -> int:
    with counter.get_lock():
        i = counter.value
        counter.value += 1
    return i


def _child(jobs, counter, send, do) -> None:
    # Ctrl-C is the parent's: it ends the children (no traceback from each)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with plots.figure_templates():  # (figures of one layout made once in this process)
            while (i := _next(counter)) < len(jobs):
                try:
                    send.send((i, True, do(jobs[i])))
                except Exception:  # noqa: BLE001 - made again by the parent, which raises it
                    send.send((i, False, traceback.format_exc()))
                    break
            send.send(None)
    finally:
        send.close()
        # out without multiprocessing's flush of stdout and stderr (the child writes neither):
        # a daemon thread of the parent (a progress bar) may have held a stream's lock when
        # it forked, and a flush would then wait for ever
        os._exit(0)
