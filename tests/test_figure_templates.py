"""A record figure drawn from a kept template (pmmkit.reporting.plots.figure_templates) is the
figure drawn fresh, byte for byte; nothing of the run drawn before it shows."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pmmkit.reporting import plots


def _run(k: int):
    """A PMM record whose scale, length, window and motion differ with ``k``."""
    t = np.linspace(0.0, 40.0 + 25.0 * k, 3000 + 1500 * k)
    amp = 10.0 ** (2 - 2 * k)  # 100 N, then 0.01 N: other ticks, an offset on the axis
    fit = amp * np.sin(0.6 * t) - 3.0 * amp * k
    meas = fit + 0.05 * amp * np.cos(9.0 * t) + np.where(t < 8 + 4 * k, -amp * np.exp(-t), 0)
    signals = {ch: (s * meas, s * fit) for ch, s in (("X", 0.2), ("Y", 1.0), ("N", 3.0))}
    window = (8.0 + 4 * k, t[-1] - 3.0 - 2.0 * k)
    motion = {"psi (deg)": ((5 + 10 * k) * np.sin(0.6 * t), (5 + 10 * k) * np.sin(0.6 * t + 0.2)),
              "y0 (m)": ((0.1 + k) * np.cos(0.6 * t), None)}
    if k == 1:  # a pure sway run: one motion panel, no right axis
        motion = {"y0 (m)": motion["y0 (m)"]}
    return dict(t=t, signals=signals, window=window, motion=motion,
                title=f"run {k}: record of {t[-1]:.0f} s")


def _png(fig, path):
    _limits_follow_the_data(fig)
    return plots.save(fig, path, dpi=60).read_bytes()


def _limits_follow_the_data(fig):
    """Every axes shows all of its lines (the zero line included) and is not much wider
    (matplotlib's 5 % margins); the x axis is the whole record."""
    for ax in fig.axes:
        lines = [ln for ln in ax.get_lines() if ln.get_visible()]
        if not ax.get_visible():
            continue
        ys = np.concatenate([ln.get_ydata() for ln in lines])
        ys = ys[np.isfinite(ys)]
        lo, hi = ax.get_ylim()
        assert lo <= ys.min() and ys.max() <= hi
        assert hi - lo <= 1.15 * (ys.max() - ys.min())
        x = lines[0].get_xdata()
        assert ax.get_xlim() == (x[0], x[-1])


def test_a_figure_from_a_template_is_the_fresh_figure(tmp_path):
    fresh = [_png(plots.plot_harmonic_fit(**_run(k)), tmp_path / f"fresh{k}") for k in (0, 1)]
    with plots.figure_templates():
        a = plots.plot_harmonic_fit(**_run(0))
        first = _png(a, tmp_path / "tpl0")
        b = plots.plot_harmonic_fit(**_run(1))
        assert b is a  # the same layout (one or two motion axes): the kept figure again
        second = _png(b, tmp_path / "tpl1")
        again = _png(plots.plot_harmonic_fit(**_run(0)), tmp_path / "tpl0b")
    assert first == fresh[0]
    assert second == fresh[1]
    assert again == fresh[0]


def test_templates_are_per_layout_and_closed_at_the_end():
    before = set(plt.get_fignums())
    with plots.figure_templates():
        a = plots.plot_harmonic_fit(**_run(0))
        other = dict(_run(0), window=None)  # no discarded spans: another layout
        b = plots.plot_harmonic_fit(**other)
        assert b is not a
        waves = dict(_run(0), wave_parts={"Y": np.zeros_like(_run(0)["t"])})
        assert plots.plot_harmonic_fit(**waves) not in (a, b)
        assert len(set(plt.get_fignums()) - before) == 3
    assert set(plt.get_fignums()) == before


def test_without_templates_every_call_is_a_new_figure(tmp_path):
    a = plots.plot_harmonic_fit(**_run(0))
    b = plots.plot_harmonic_fit(**_run(0))
    assert a is not b
    num = a.number
    plots.save(a, tmp_path / "a", dpi=40)
    assert num not in plt.get_fignums()  # saved and closed, as always
    plt.close(b)


def test_save_keeps_a_template_open_until_the_end(tmp_path):
    with plots.figure_templates():
        a = plots.plot_harmonic_fit(**_run(0))
        plots.save(a, tmp_path / "a", dpi=40)
        assert a.number in plt.get_fignums()
        num = a.number
    assert num not in plt.get_fignums()


def _record_job(k: int, marks):
    """A record figure, and a file telling whether it was made with kept figures."""
    (marks / f"{k}.txt").write_text(str(plots._kept() is not None))
    return plots.plot_harmonic_fit(**_run(k % 2))


@pytest.mark.parametrize("workers", ["1", "2"])
def test_plot_jobs_keep_figures_in_every_process(tmp_path, monkeypatch, workers):
    from pmmkit.reporting import render

    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", workers)
    marks = tmp_path / "marks"
    marks.mkdir()
    jobs = render.PlotJobs(dpi=40)
    for k in range(6):
        jobs.add(tmp_path / f"r{k}", _record_job, k, marks)
    assert len(jobs.run()) == 6
    assert sorted(p.read_text() for p in marks.iterdir()) == ["True"] * 6
    assert plots._kept() is None  # (none kept after the run)


def test_kept_figures_belong_to_the_thread_that_keeps_them():
    import threading

    seen = []
    with plots.figure_templates():
        a = plots.plot_harmonic_fit(**_run(0))
        t = threading.Thread(target=lambda: seen.append(plots._kept()))
        t.start()
        t.join()
        b = plots.plot_harmonic_fit(**_run(0))
        assert b is a  # (kept here)
    assert seen == [None]  # another thread makes new figures
