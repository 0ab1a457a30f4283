"""What pmmkit's forked processes share (the analysis' worker processes,
:mod:`pmmkit.derivatives.analysis`; the plot processes, :mod:`pmmkit.reporting.render` and
:mod:`pmmkit.reporting.plot_process`): the cores this process may use and those idle now, the
warnings of one process given again in another, where the caller's filters see them, and large
arrays handed from a worker to its parent through shared memory instead of a pipe."""

from __future__ import annotations

import contextlib
import mmap
import os
import shutil
import sys
import tempfile
import time
import warnings

import numpy as np

__all__ = ["usable_cores", "idle_cores", "caught_warnings", "reissue", "shared_directory",
           "put_arrays", "take_arrays"]

#: Where :func:`shared_directory` makes its directory: Linux's shared-memory file system (RAM;
#: a file there is mapped, not copied, by the process that reads it)
SHM_ROOT = "/dev/shm"
_ALIGN = 64


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it, else
    the machine's cores)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


#: Where Linux tells the scheduling entities running now (the 4th field of /proc/loadavg)
_LOADAVG = "/proc/loadavg"
#: samples of it, 3 ms apart, whose median counts the other jobs
_RUNNING_SAMPLES = 3
#: this process' threads (their state is the field after the command name in ``stat``)
_TASKS = "/proc/self/task"


def idle_cores(cores: int) -> int:
    """Cores not taken by other jobs now (all of them where the system does not tell).

    Linux: the tasks running at this moment other than this process' own threads, the median
    of a few samples over ~10 ms (:func:`_others_running`). The 1-minute load average, used
    before and still where /proc is not, counts the jobs of the last minute: a ``pmmkit
    analyze`` right after another (a script over campaigns, a benchmark) saw the one that had
    just ended and stayed in one process for a minute (measured: load average 1.3 on an idle
    2-core machine, so 1 worker).
    """
    others = _others_running()
    if others is None:
        try:
            others = os.getloadavg()[0]
        except (AttributeError, OSError):
            return cores
    return min(cores, max(1, int(cores - others + 0.5)))


def _others_running() -> float | None:
    """Runnable tasks of other processes now (median of :data:`_RUNNING_SAMPLES` samples,
    ~3 ms apart, of /proc/loadavg less this process' running threads), or None without that
    file."""
    samples = []
    for i in range(_RUNNING_SAMPLES):
        try:
            with open(_LOADAVG, encoding="ascii") as f:
                running = int(f.read().split()[3].split("/")[0])
        except (OSError, ValueError, IndexError):
            return None
        samples.append(max(0, running - _own_running()))
        if i + 1 < _RUNNING_SAMPLES:
            time.sleep(0.003)
    samples.sort()
    return float(samples[len(samples) // 2])


def _own_running() -> int:
    """This process' threads in the running state (R) now, this one at least."""
    n = 0
    try:
        tasks = os.listdir(_TASKS)
    except OSError:
        return 1
    for tid in tasks:
        try:
            with open(f"{_TASKS}/{tid}/stat", encoding="ascii", errors="replace") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "R":
                    n += 1
        except (OSError, IndexError):
            continue
    return max(n, 1)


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


@contextlib.contextmanager
def shared_directory():
    """A new directory in shared memory (:data:`SHM_ROOT`) for :func:`put_arrays`, removed
    with what is left in it on leaving; None where there is no such file system (the arrays
    then go through the pipe as pickles).

    A worker's result of ~10 MB pickled, written to the pipe, read and unpickled costs four
    copies and fresh pages in both processes (measured: 0.3-0.4 s of the parent's CPU for the
    330 MB of joint-fit rows of 30 yaw-with-drift runs, on the critical path); written once to
    a file here and mapped by the parent it costs one copy.
    """
    path = None
    if os.path.isdir(SHM_ROOT) and os.access(SHM_ROOT, os.W_OK | os.X_OK):
        with contextlib.suppress(OSError):
            path = tempfile.mkdtemp(prefix=f"pmmkit-{os.getpid()}-", dir=SHM_ROOT)
    try:
        yield path
    finally:
        if path is not None:
            shutil.rmtree(path, ignore_errors=True)


def put_arrays(arrays, directory: str) -> tuple | None:
    """Write ``arrays`` (ndarrays) to one new file in ``directory`` for :func:`take_arrays`.

    Returns
    -------
    tuple or None
        (path, [(offset, dtype, shape) per array]), small to pickle; None when the file
        would leave less than half of the file system free (a container's /dev/shm is often
        64 MB, and other programs use it too: a mapped file holds its space until its arrays
        are freed, so all the files of an analysis together stay below that bound) or could
        not be written whole, the partial file removed.
    """
    layout, off = [], 0
    for a in arrays:
        off = -(-off // _ALIGN) * _ALIGN
        layout.append((off, a.dtype.str, a.shape))
        off += a.nbytes
    try:
        st = os.statvfs(directory)
        if st.f_bavail * st.f_frsize - off < st.f_blocks * st.f_frsize // 2:
            return None
    except (OSError, AttributeError):
        return None
    try:
        fd, path = tempfile.mkstemp(dir=directory, suffix=".arrays")
    except OSError:
        return None
    try:
        with os.fdopen(fd, "wb", buffering=0) as f:
            for (o, _, _), a in zip(layout, arrays):
                if not a.nbytes:
                    continue
                f.seek(o)
                # (written, not mapped: a full tmpfs raises ENOSPC here instead of SIGBUS)
                view = memoryview(np.ascontiguousarray(a)).cast("B")
                while view:  # (a raw write may take part of the buffer)
                    view = view[f.write(view):]
            if off > f.tell():
                f.truncate(off)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(path)
        return None
    return path, layout


def take_arrays(handle: tuple) -> list[np.ndarray]:
    """The arrays of :func:`put_arrays`, read-only views of the file mapped into this process
    (the file's name removed at once: its pages live as long as the arrays)."""
    path, layout = handle
    fd = os.open(path, os.O_RDONLY)
    try:
        size = os.fstat(fd).st_size
        flags = mmap.MAP_SHARED | getattr(mmap, "MAP_POPULATE", 0)
        mm = mmap.mmap(fd, size, flags=flags, prot=mmap.PROT_READ) if size else b""
    finally:
        os.close(fd)
        os.unlink(path)
    out = []
    for off, dtype, shape in layout:
        dt = np.dtype(dtype)
        count = int(np.prod(shape, dtype=np.int64))
        out.append(np.frombuffer(mm, dtype=dt, count=count, offset=off).reshape(shape))
    return out
