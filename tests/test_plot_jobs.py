"""Figures drawn on every core (pmmkit.reporting.render.PlotJobs) are the files a serial run
writes, byte for byte, in the order queued; failures and warnings reach the caller as they
would serially."""

import warnings

import numpy as np
import pytest

from pmmkit.errors import InputError
from pmmkit.reporting import plots, render


def _zigzag(k: int):
    t = np.linspace(0, 200, 4001)
    h = {"t": t, "psi": (10 + k) * np.sin(t / 20), "delta": 10 * np.sign(np.cos(t / 20)),
         "r": 0.8 * np.cos(t / 20)}
    return plots.plot_zigzag({f"run {k}": h}, title=f"z{k}", heading=10.0)


def _queue(jobs, directory):
    for k in range(5):
        jobs.add(directory / f"z{k}", _zigzag, k)
    jobs.add(directory / "none", lambda: None)  # no figure: no file


@pytest.mark.parametrize("workers", ["2", "3"])
def test_parallel_files_are_the_serial_files(tmp_path, monkeypatch, workers):
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "1")
    serial = render.PlotJobs(dpi=60)
    _queue(serial, tmp_path / "serial")
    assert render.plot_workers(len(serial)) == 1
    a = serial.run()
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", workers)
    steps = []
    par = render.PlotJobs(dpi=60, progress=lambda *x: steps.append(x))
    _queue(par, tmp_path / "par")
    assert render.plot_workers(len(par)) == int(workers)
    b = par.run()
    assert [p.name for p in a] == [p.name for p in b] == [f"z{k}.png" for k in range(5)]
    for pa, pb in zip(a, b):
        assert pa.read_bytes() == pb.read_bytes()
    assert not (tmp_path / "par" / "none.png").exists()
    assert sorted(s[0] for s in steps) == [f"plot z{k}" for k in range(5)]


def _fails():
    raise InputError("no such run")


def _warns():
    warnings.warn("a plot's warning", UserWarning)
    return _zigzag(0)


def test_a_failure_in_a_helper_raises_in_the_caller(tmp_path, monkeypatch):
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    jobs = render.PlotJobs(dpi=50)
    for k in range(3):
        jobs.add(tmp_path / f"z{k}", _zigzag, k)
    jobs.add(tmp_path / "bad", _fails)
    with pytest.raises(InputError, match="no such run"):
        jobs.run()


def test_warnings_of_helpers_are_given_again(tmp_path, monkeypatch):
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    jobs = render.PlotJobs(dpi=50)
    for k in range(4):
        jobs.add(tmp_path / f"w{k}", _warns)
    with pytest.warns(UserWarning, match="a plot's warning") as rec:
        out = jobs.run()
    assert len(out) == 4
    assert sum("a plot's warning" in str(w.message) for w in rec) == 4


def test_started_jobs_can_be_stopped(tmp_path, monkeypatch):
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    jobs = render.PlotJobs(dpi=50)
    for k in range(4):
        jobs.add(tmp_path / f"s{k}", _zigzag, k)
    jobs.start()
    with pytest.raises(RuntimeError):
        jobs.start()
    jobs.close()  # (after an error elsewhere: the helpers are ended)
    assert jobs.wait() == []  # nothing queued any more


def test_drawing_while_the_body_runs(tmp_path, monkeypatch):
    """``with jobs.drawing():`` the files exist when the body ends; a body that raises ends the
    helpers, and the error is the body's."""
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    jobs = render.PlotJobs(dpi=50)
    _queue(jobs, tmp_path / "ok")
    with jobs.drawing():
        (tmp_path / "table.csv").write_text("x\n")
    assert sorted(p.name for p in (tmp_path / "ok").iterdir()) == [f"z{k}.png"
                                                                     for k in range(5)]
    for k in range(4):
        jobs.add(tmp_path / "bad" / f"z{k}", _zigzag, k)
    with pytest.raises(KeyError, match="the body's"):
        with jobs.drawing():
            raise KeyError("the body's")
    assert jobs._workers is None and jobs.wait() == []  # helpers ended, nothing left


def test_serial_where_forking_is_not_safe(monkeypatch):
    monkeypatch.delenv("PMMKIT_PLOT_WORKERS", raising=False)
    assert render.plot_workers(1) == 1
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    assert render.plot_workers(10) == 2
    import threading

    stop = threading.Event()
    t = threading.Thread(target=stop.wait, daemon=False)
    t.start()
    try:
        assert render.plot_workers(10) == 1  # a thread that may hold a lock: serial
    finally:
        stop.set()
        t.join()
    d = threading.Thread(target=stop.wait, daemon=True)  # (a progress bar's monitor)
    stop.clear()
    d.start()
    try:
        assert render.plot_workers(10) == 2
    finally:
        stop.set()
        d.join()
