"""Runs analysed in forked worker processes (pmmkit.derivatives.analysis, ``workers=``): the
same numbers, warnings and errors as in one process, and no process left behind."""

from __future__ import annotations

import multiprocessing
import os
import warnings
from pathlib import Path

import pytest

from pmmkit.derivatives import analyse_runs
import pmmkit._processes as P
from pmmkit.derivatives import analysis as A
from pmmkit.errors import InputError, PmmkitWarning

pytestmark = pytest.mark.skipif(not A._fork_is_safe(), reason="worker processes need fork")


@pytest.fixture(scope="module")
def campaign():
    from tests._snapshot import synthetic_campaign

    return synthetic_campaign()


def _children() -> list[int]:
    """Live or zombie child processes of this process (Linux /proc)."""
    me, out = os.getpid(), []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == me:
                out.append(int(d.name))
    return out


class _RoomyFs:
    f_blocks, f_bavail, f_frsize = 1 << 30, 1 << 30, 4096


def _tables(res):
    cov = res.covariance()
    return res.to_frame().to_csv(), cov.keys, cov.matrix.tobytes()


@pytest.mark.slow
def test_workers_give_the_same_numbers(campaign):
    from tests._snapshot import numbers

    pairs, ship, cond = campaign
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for method in ("auto", "fourier"):  # time-domain yaw-drift rows; re-prepared runs
            one = analyse_runs(pairs, ship, cond, method=method, warn=False)
            two = analyse_runs(pairs, ship, cond, method=method, warn=False, workers=2)
            assert numbers(one) == numbers(two)
            assert _tables(one) == _tables(two)
            assert [r.notes for r in one.runs] == [r.notes for r in two.runs]
    assert _children() == []


def _offset_that(action):
    """A force_offset calling ``action(label)`` for every prepared run (in the worker)."""
    def offset(prep):
        action(prep.label)
    return offset


def test_worker_warnings_reach_the_caller_in_run_order(campaign):
    pairs, ship, cond = campaign
    pairs = pairs[:6]

    def say(label):
        warnings.warn(f"prepared {label}", PmmkitWarning, stacklevel=2)

    got = {}
    for n in (1, 2):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            analyse_runs(pairs, ship, cond, warn=False, workers=n,
                         force_offset=_offset_that(say))
        got[n] = [(w.category, str(w.message)) for w in caught]
    assert [m for _, m in got[1] if m.startswith("prepared")] == [
        f"prepared {run.label}" for run, _ in pairs]
    assert got[1] == got[2]
    assert _children() == []


class _Unpicklable(InputError):
    """An error that cannot travel back from a worker (its constructor takes two arguments)."""

    def __init__(self, label, why):
        super().__init__(f"{label}: {why}")


@pytest.mark.parametrize("error", [InputError, _Unpicklable])
def test_the_first_failing_run_in_order_raises(campaign, error):
    pairs, ship, cond = campaign
    pairs = pairs[:8]
    bad = {pairs[3][0].label, pairs[6][0].label}

    def fail(label):
        if label in bad:
            raise (error(f"run {label} refused") if error is InputError
                   else error(label, "refused"))

    for n in (1, 2):
        with pytest.raises(error, match=pairs[3][0].label):
            analyse_runs(pairs, ship, cond, warn=False, workers=n,
                         force_offset=_offset_that(fail))
    assert _children() == []


def test_a_worker_that_dies_is_replaced_by_this_process(campaign):
    from tests._snapshot import numbers

    pairs, ship, cond = campaign
    pairs = pairs[:6]
    parent = os.getpid()

    def die(label):
        if label == pairs[2][0].label and os.getpid() != parent:
            os._exit(3)  # (a worker killed, e.g. by the out-of-memory killer)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = analyse_runs(pairs, ship, cond, warn=False)
        two = analyse_runs(pairs, ship, cond, warn=False, workers=2,
                           force_offset=_offset_that(die))
    assert numbers(one) == numbers(two)
    assert _children() == []


def test_worker_count(monkeypatch):
    monkeypatch.delenv("PMMKIT_WORKERS", raising=False)
    monkeypatch.setattr(P, "_others_running", lambda: None)  # (the load average decides)
    monkeypatch.setattr(A, "_usable_cores", lambda: 2)
    monkeypatch.setattr(P.os, "getloadavg", lambda: (0.2, 0.2, 0.2))
    assert A.analysis_workers(100, 10**7) == 2
    assert A.analysis_workers(100) == 2
    assert A.analysis_workers(2 * A.MIN_RUNS_PER_WORKER - 1, 10**7) == 1  # few runs
    assert A.analysis_workers(100, A.MIN_SAMPLES_FOR_WORKERS - 1) == 1  # little to fit
    monkeypatch.setattr(P.os, "getloadavg", lambda: (1.1, 1.0, 1.0))
    assert A.analysis_workers(100, 10**7) == 1  # the other core busy
    monkeypatch.setattr(A, "_usable_cores", lambda: 8)
    assert A.analysis_workers(100, 10**7) == 7
    monkeypatch.setattr(A, "_usable_cores", lambda: 1)
    monkeypatch.setattr(P.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert A.analysis_workers(100, 10**7) == 1  # one core
    monkeypatch.setenv("PMMKIT_WORKERS", "3")
    assert A.analysis_workers(100) == 3
    assert A.analysis_workers(2) == 2  # no more workers than runs
    monkeypatch.setenv("PMMKIT_WORKERS", "auto")
    assert A.analysis_workers(100, 10**7) == 1
    monkeypatch.setattr(A, "_fork_is_safe", lambda: False)
    monkeypatch.setenv("PMMKIT_WORKERS", "4")
    assert A.analysis_workers(100) == 1  # no fork: this process
    for bad in ("two", "0", "-1"):
        monkeypatch.setenv("PMMKIT_WORKERS", bad)
        with pytest.raises(InputError, match="PMMKIT_WORKERS"):
            A.analysis_workers(100)


def test_time_domain_samples_count_only_measured_motion_pmm_runs(campaign):
    pairs, _, _ = campaign
    expect = sum(rec.n_samples for run, rec in pairs
                 if run.kind != "static_drift" and "psi" in rec.channels or "y" in rec.channels)
    assert expect > 0
    assert A._time_domain_samples(pairs, {"prefer_measured": True}) == expect
    assert A._time_domain_samples(pairs, {"prefer_measured": False}) == 0
    assert A._time_domain_samples(pairs, {"method": "fourier"}) == 0


def test_bad_workers_argument_is_an_input_error(campaign):
    pairs, ship, cond = campaign
    for bad in (0, 1.5, "2", True):
        with pytest.raises(InputError, match="workers"):
            analyse_runs(pairs[:2], ship, cond, workers=bad)


def test_pool_uses_fork_and_leaves_no_children(campaign, monkeypatch):
    # the records reach the workers as inherited memory: the pool must fork, whatever the
    # platform's default start method
    seen = []
    real = multiprocessing.get_context

    def spy(method=None):
        seen.append(method)
        return real(method)

    monkeypatch.setattr(A.multiprocessing, "get_context", spy)
    pairs, ship, cond = campaign
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyse_runs(pairs[:4], ship, cond, warn=False, workers=2)
    assert seen == ["fork"]
    assert multiprocessing.active_children() == [] and _children() == []


@pytest.mark.slow
def test_cli_workers_write_the_same_files(tmp_path):
    from pmmkit.cli import main
    from pmmkit.datasets import dataset_path

    toml = str(dataset_path("campaigns/s175_deep_calm/campaign.toml"))
    out = {}
    for n in ("1", "2"):
        d = tmp_path / n
        assert main(["analyze", toml, "--out", str(d), "--no-plots", "-q",
                     "--workers", n]) == 0
        out[n] = {p.name: p.read_bytes() for p in d.iterdir()
                  if p.suffix in (".csv", ".md", ".tex")}
    assert out["1"] == out["2"] and "derivatives.csv" in out["1"]
    assert _children() == []


def test_cli_workers_must_be_positive(capsys):
    from pmmkit.cli import main

    assert main(["analyze", "x.toml", "--out", "o", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err



def test_analyse_campaign_takes_the_workers_the_environment_sets(monkeypatch):
    from pmmkit.datasets import dataset_path
    from pmmkit.derivatives.driver import analyse_campaign

    calls = []
    real = A._analyse_in_processes

    def spy(pairs, ship, condition, opts, workers):
        calls.append(workers)
        return real(pairs, ship, condition, opts, workers)

    monkeypatch.setattr(A, "_analyse_in_processes", spy)
    toml = dataset_path("campaigns/s175_deep_calm/campaign.toml")
    nominal = {"prefer_measured": False}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        monkeypatch.setenv("PMMKIT_WORKERS", "2")
        two = analyse_campaign(toml, overrides=nominal, budget=False)
        assert calls == [2]  # the variable's count, whatever the motion
        one = analyse_campaign(toml, overrides=nominal, budget=False, workers=1)
        assert calls == [2]  # the argument wins
        monkeypatch.setenv("PMMKIT_WORKERS", "1")
        analyse_campaign(toml, overrides=nominal, budget=False)
        monkeypatch.delenv("PMMKIT_WORKERS")
        analyse_campaign(toml, budget=False)  # automatic: a small campaign stays here
    assert calls == [2]
    assert _tables(one.results) == _tables(two.results)
    assert _children() == []


@pytest.mark.slow
def test_joint_fit_rows_come_back_through_shared_memory(campaign, monkeypatch, tmp_path):
    # the time-domain yaw-drift runs' rows (~12 MB a run in a real campaign) are mapped from
    # the workers' files, not pickled; the directory is gone afterwards, and the numbers are
    # those of one process
    from tests._snapshot import numbers

    import pmmkit._processes as P

    monkeypatch.setattr(P, "SHM_ROOT", str(tmp_path))
    monkeypatch.setattr(P.os, "statvfs", lambda d: _RoomyFs)  # (tmp_path: a disk)
    mapped = []
    real = A._RowsOnly.unshare

    def spy(self):
        was = self._shared is not None
        real(self)
        if was:
            mapped.append([rr.R for rr in self._joint_rows.values()])

    monkeypatch.setattr(A._RowsOnly, "unshare", spy)
    pairs, ship, cond = campaign
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = analyse_runs(pairs, ship, cond, warn=False)
        two = analyse_runs(pairs, ship, cond, warn=False, workers=2)
    n_td = sum(1 for r in two.runs if r.kind == "yaw_drift" and r.method == "time_domain")
    assert n_td >= 2 and len(mapped) == n_td
    for carriage, total in mapped:
        assert carriage is total  # (one array, as in the worker)
        assert not carriage.flags.writeable and not carriage.flags.owndata
    assert numbers(one) == numbers(two) and _tables(one) == _tables(two)
    assert list(tmp_path.iterdir()) == []


def test_a_full_shared_memory_leaves_the_rows_to_the_pipe(campaign, monkeypatch):
    # a container's /dev/shm is often 64 MB: a file that cannot be written whole is removed
    # and the rows are pickled as before, with the same numbers
    import pmmkit._processes as P
    from tests._snapshot import numbers

    def full(arrays, directory):
        return None

    monkeypatch.setattr(A, "put_arrays", full)
    pairs, ship, cond = campaign
    td = [p for p in pairs if p[0].kind == "yaw_drift"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = analyse_runs(td, ship, cond, warn=False)
        two = analyse_runs(td, ship, cond, warn=False, workers=2)
    assert numbers(one) == numbers(two)
    assert P.put_arrays is not full


def test_put_and_take_arrays_round_trip(tmp_path, monkeypatch):
    import errno

    import numpy as np

    import pmmkit._processes as P

    monkeypatch.setattr(P.os, "statvfs", lambda d: _RoomyFs)  # (tmp_path: a disk)
    a = np.arange(12.0).reshape(3, 4)
    b = np.array([1, 2, 3], dtype=np.int32)
    c = np.empty((0, 5))
    h = P.put_arrays([a, b, c, a[:, 1]], str(tmp_path))
    assert h is not None and len(list(tmp_path.iterdir())) == 1
    ra, rb, rc, rcol = P.take_arrays(h)
    assert list(tmp_path.iterdir()) == []  # (the name removed once mapped)
    np.testing.assert_array_equal(ra, a)
    np.testing.assert_array_equal(rb, b)
    np.testing.assert_array_equal(rcol, a[:, 1])
    assert rb.dtype == np.int32 and rc.shape == (0, 5) and not ra.flags.writeable
    assert all(off % 64 == 0 for off, _, _ in h[1])

    class Full:  # a file system that fills up part way through
        def __init__(self, f):
            self.f, self.n = f, 0

        def __getattr__(self, k):
            return getattr(self.f, k)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, data):
            self.n += 1
            if self.n > 1:
                raise OSError(errno.ENOSPC, "No space left on device")
            return self.f.write(data)

    import os

    real = os.fdopen
    P_os = P.os
    try:
        P_os.fdopen = lambda fd, *a, **k: Full(real(fd, *a, **k))
        assert P.put_arrays([a, b], str(tmp_path)) is None
    finally:
        P_os.fdopen = real
    assert list(tmp_path.iterdir()) == []


def test_put_arrays_leave_half_the_file_system_free(tmp_path, monkeypatch):
    import numpy as np

    import pmmkit._processes as P

    class Vfs:  # 2 MB, of which 1.5 MB free
        f_blocks, f_bavail, f_frsize = 512, 384, 4096

    monkeypatch.setattr(P.os, "statvfs", lambda d: Vfs)
    assert P.put_arrays([np.zeros(60_000)], str(tmp_path)) is not None  # 0.48 MB
    Vfs.f_bavail -= 118  # (what it took)
    assert P.put_arrays([np.zeros(60_000)], str(tmp_path)) is None  # would leave < 1 MB
    assert P.put_arrays([np.zeros(4_000)], str(tmp_path)) is not None  # 32 kB
    assert len(list(tmp_path.iterdir())) == 2


def test_shared_directory_is_removed_and_absent_without_shm(tmp_path, monkeypatch):
    import pmmkit._processes as P

    monkeypatch.setattr(P, "SHM_ROOT", str(tmp_path))
    with P.shared_directory() as d:
        assert d is not None and Path(d).parent == tmp_path
        (Path(d) / "left.arrays").write_bytes(b"x")
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(P, "SHM_ROOT", str(tmp_path / "missing"))
    with P.shared_directory() as d:
        assert d is None


def test_idle_cores_count_the_tasks_running_now(monkeypatch, tmp_path):
    # the other processes' running tasks now, not the last minute's load average: a command
    # right after another sees the cores the ended one left free
    loadavg = tmp_path / "loadavg"
    monkeypatch.setattr(P, "_LOADAVG", str(loadavg))
    monkeypatch.setattr(P.os, "getloadavg", lambda: (1.3, 1.1, 1.0))
    monkeypatch.setattr(P, "_own_running", lambda: 1)
    loadavg.write_text("1.30 1.10 1.00 1/245 9999\n")  # only this process runs
    assert P._others_running() == 0.0 and P.idle_cores(2) == 2
    loadavg.write_text("1.30 1.10 1.00 2/245 9999\n")  # one other task
    assert P.idle_cores(2) == 1 and P.idle_cores(8) == 7
    seq = iter(["0.1 0.1 0.1 1/9 1\n", "0.1 0.1 0.1 9/9 1\n", "0.1 0.1 0.1 1/9 1\n"])
    monkeypatch.setattr(P, "open", lambda *a, **k: __import__("io").StringIO(next(seq)),
                        raising=False)
    assert P._others_running() == 0.0  # (a blip in one sample of three: the median)
    monkeypatch.delattr(P, "open")
    loadavg.unlink()  # no such file: the load average
    assert P._others_running() is None and P.idle_cores(2) == 1


def test_own_running_threads_are_not_other_jobs(monkeypatch, tmp_path):
    # this process' threads in state R, read from each thread's stat (a command name may
    # hold blanks and parentheses)
    for tid, stat in (("11", "11 (python) R 1 2"), ("12", "12 (pool (a) b) S 1 2"),
                      ("13", "13 (x) R 1"), ("14", "garbage")):
        (tmp_path / tid).mkdir()
        (tmp_path / tid / "stat").write_text(stat)
    monkeypatch.setattr(P, "_TASKS", str(tmp_path))
    assert P._own_running() == 2
    monkeypatch.setattr(P, "_TASKS", str(tmp_path / "missing"))
    assert P._own_running() == 1
    monkeypatch.undo()
    assert P._own_running() >= 1  # (this thread, reading)
