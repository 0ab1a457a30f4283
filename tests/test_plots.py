"""Plots are written as PNG files with the expected axes labels (no display needed)."""

import numpy as np
import pandas as pd
import pytest

from pmmkit.reporting import plots


def test_plots_write_png(tmp_path):
    t = np.linspace(0, 10, 200)
    f = plots.plot_harmonic_fit(t, {"Y": (np.sin(t) + 0.1, np.sin(t))}, title="sway", window=(2, 8))
    assert f.axes[0].get_ylabel() == "Y (N)"
    p = plots.save(f, tmp_path / "a")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    x = np.linspace(-0.17, 0.17, 9)
    f = plots.plot_static_fit(x, {"Y": -0.01 * x}, {"Y": (x, -0.01 * x, -0.011 * x, -0.009 * x)},
                              xlabel="v' = -sin(beta)", title="static drift")
    assert plots.save(f, tmp_path / "b").exists()

    cmp = pd.DataFrame({"name": ["Yv", "Nr"], "source": ["pure_sway", "pure_yaw"],
                        "deep": [-0.0116, -0.00222], "deep se": [1e-4, np.nan],
                        "shallow": [-0.0179, -0.0065], "shallow se": [2e-4, 1e-4]})
    assert plots.save(plots.plot_derivatives(cmp, ["deep", "shallow"], title="d"),
                      tmp_path / "c").exists()

    th = np.linspace(0, 2 * np.pi, 100)
    tr = pd.DataFrame({"x": 3 * np.sin(th) * 100, "y": 3 * (1 - np.cos(th)) * 100})
    f = plots.plot_turning({"calm": tr}, 100.0, title="turn",
                           indices={"calm": {"advance_m": 300, "transfer_m": 300,
                                             "tactical_diameter_m": 600}})
    assert f.axes[0].get_xlabel().startswith("y / L")
    assert plots.save(f, tmp_path / "d", svg=True).with_suffix(".svg").exists()

    h = pd.DataFrame({"t": t, "psi": 12 * np.sin(t), "delta": 10 * np.sign(np.sin(t))})
    assert plots.save(plots.plot_zigzag({"calm": h}, title="z", overshoots={"calm": [(1.57, 12)]}),
                      tmp_path / "e").exists()


# -- decimation for drawing ------------------------------------------------------------------
def _reference_decimate(x, y, n_columns):
    """Plain loop over the pixel columns: first, last, smallest and largest sample of each."""
    lo, hi = x[0], x[-1]
    col = np.clip(((x - lo) / (hi - lo) * n_columns).astype(int), 0, n_columns - 1)
    keep = set()
    for c in np.unique(col):
        idx = np.flatnonzero(col == c)
        block = y[idx]
        keep |= {idx[0], idx[-1], idx[np.argmin(block)],
                 idx[len(block) - 1 - np.argmax(block[::-1])]}
    keep = np.array(sorted(keep))
    return x[keep], y[keep]


def test_decimate_matches_the_plain_reference():
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0, 50, 20001))
    y = np.cumsum(rng.normal(size=x.size))
    for n in (1, 7, 300, 1000):
        xd, yd = plots.decimate_minmax(x, y, n)
        xr, yr = _reference_decimate(x, y, n)
        np.testing.assert_array_equal(xd, xr)
        np.testing.assert_array_equal(yd, yr)
        assert xd.size <= 4 * n


def test_decimate_keeps_every_peak_and_short_lines():
    x = np.linspace(0.0, 100.0, 1_000_001)
    y = np.sin(x)
    y[123_457] = 50.0  # one-sample spike
    y[876_543] = -40.0
    xd, yd = plots.decimate_minmax(x, y, 800)
    assert yd.max() == 50.0 and yd.min() == -40.0
    assert xd[np.argmax(yd)] == x[123_457]
    assert xd.size <= 4 * 800 and np.all(np.diff(xd) >= 0)
    assert xd[0] == x[0] and xd[-1] == x[-1]
    # per column the drawn extremes are those of the whole record
    col = np.minimum((x / 100.0 * 800).astype(int), 799)
    cold = np.minimum((xd / 100.0 * 800).astype(int), 799)
    np.testing.assert_array_equal(np.maximum.reduceat(y, np.flatnonzero(np.r_[1, np.diff(col)])),
                                  np.maximum.reduceat(yd, np.flatnonzero(np.r_[1, np.diff(cold)])))
    short = np.arange(10.0)
    xs, ys = plots.decimate_minmax(short, short ** 2, 5)
    np.testing.assert_array_equal(xs, short)


# -- the figures a report shows --------------------------------------------------------------
def test_record_plot_shows_ramp_up_motion_and_waves(tmp_path):
    t = np.linspace(0, 60, 6001)
    fit = 100 * np.sin(0.5 * t)
    wave = 10 * np.sin(3.1 * t)
    meas = fit + np.where(t < 12, -50 * np.exp(-t / 3), 0.0) + 0.5 * np.cos(7 * t)
    f = plots.plot_harmonic_fit(t, {"Y": (meas, fit)}, title="sway", window=(12.5, 50.3),
                                motion={"y0 (m)": (0.3 * np.sin(0.5 * t), 0.3 * np.sin(0.5 * t))},
                                wave_parts={"Y": wave})
    labels = [a.get_ylabel() for a in f.axes]
    assert labels[:3] == ["y0 (m)", "Y (N)", "Y resid.\n(N)"]
    sig, res = f.axes[1], f.axes[2]
    assert sig.get_xlim() == (0.0, 60.0)  # the whole record, not only the window
    names = [line.get_label() for line in sig.get_lines()]
    assert "record" in names and "fit: manoeuvring part\n(mean + PMM harmonics)" in names
    # the residual is drawn inside the window only, on its own axis
    rline = res.get_lines()[0]
    rx, ry = rline.get_xdata(), rline.get_ydata()
    assert np.all(np.isnan(ry[(rx < 12.5) | (rx > 50.3)]))
    assert np.nanmax(np.abs(ry)) < 1.0
    # the fit is drawn over the record
    z = {line.get_label(): line.get_zorder() for line in sig.get_lines()}
    assert z["fit: manoeuvring + wave parts"] > z["record"]
    p = plots.save(f, tmp_path / "rec", dpi=80)
    w, h = _png_size(p)
    assert abs(w - f.get_figwidth() * 80) < 1 and abs(h - f.get_figheight() * 80) < 1


def _png_size(path):
    import struct

    head = path.read_bytes()[:24]
    return struct.unpack(">II", head[16:24])


def test_turning_plot_labels_the_distances_and_draws_outlines():
    L = 100.0
    th = np.linspace(0, 3 * np.pi, 600)
    R = 300.0
    tr = {"t": th * 10, "x": R * np.sin(th), "y": R * (1 - np.cos(th)), "psi": np.degrees(th)}
    ind = {"calm": {"advance_m": R, "transfer_m": R, "tactical_diameter_m": 2 * R,
                    "steady_diameter_m": 2 * R, "time_90_s": np.pi / 2 * 10,
                    "time_180_s": np.pi * 10}}
    f = plots.plot_turning({"calm": tr}, L, title="turn", indices=ind, beam=15.0,
                           subtitle="35 deg rudder to starboard")
    ax = f.axes[0]
    texts = [t.get_text() for t in ax.texts]
    for what in ("advance", "transfer", "tactical diameter", "steady diameter"):
        assert any(t.startswith(what) for t in texts), what
    assert "tactical diameter 6.00 L" in texts and "transfer 3.00 L" in texts
    # outlines: the start (approach) and every 45 deg up to 540 deg
    assert len(ax.patches) == 1 + 13
    # an outline is the ship to scale: its longest extent is L
    verts = ax.patches[0].get_path().vertices
    assert np.ptp(verts[:, 1]) == pytest.approx(1.0)
    assert "35 deg rudder" in ax.get_title()
    assert ax.get_legend() is not None


def test_zigzag_plot_switching_lines_overshoots_and_yaw_rate():
    t = np.linspace(0, 200, 2001)
    h = {"t": t, "psi": 16 * np.sin(t / 20), "delta": 10 * np.sign(np.cos(t / 20)),
         "r": 0.8 * np.cos(t / 20)}
    f = plots.plot_zigzag({"calm": h}, title="z", heading=10.0,
                          overshoots={"calm": [(31.4, 16.0), (94.2, -16.0)]})
    ax, axr = f.axes
    assert axr.get_ylabel() == "yaw rate r (deg/s)"
    levels = sorted(line.get_ydata()[0] for line in ax.get_lines()
                    if line.get_linestyle() == ":")
    assert levels == [-10.0, 10.0]
    texts = [x.get_text() for x in ax.texts]
    assert "1: 6.0 deg" in texts and "2: 6.0 deg" in texts


@pytest.mark.slow
def test_cycle_amplitude_yaw_drift_and_time_history_plots(tmp_path):
    ph = np.arange(72) * 5 + 2.5
    one = {"Y": (np.sin(np.radians(ph)), 0.1 + 0 * ph, np.sin(np.radians(ph)))}
    f = plots.plot_pmm_cycle(ph, {"a": one, "b": one}, title="c",
                             motion={"a": ("y0 (m)", np.cos(np.radians(ph)))})
    assert f.axes[0].get_xlim() == (0.0, 360.0) and f.axes[0].get_ylabel() == "Y (N)"
    assert len(f.axes[0].get_lines()) == 4  # mean and fit of each run
    a = np.array([0.07, 0.14])
    f = plots.plot_amplitude_dependence(
        {"Y (Yv)": {"amplitude": a, "value": [-0.0116, -0.0121], "se": [1e-5, 1e-5],
                    "label": "Yv' (-)", "curve": (a, a * 0, a * 0 - 1, a * 0 + 1)}},
        title="amp", xlabel="va'")
    assert f.axes[0].get_ylabel() == "Yv' (-)"
    r = np.linspace(-0.4, 0.4, 30)
    f = plots.plot_yaw_drift([{"label": "p4", "drift_deg": 4.0, "r": r, "Y": 0.01 * r,
                               "N": -0.01 * r, "Y_model": 0.01 * r, "N_model": None}],
                             title="yd")
    assert [x.get_xlabel() for x in f.axes[:2]] == ["r' = r L / U (-)"] * 2
    h = {"t": np.arange(10.0), "x": np.arange(10.0), "y": np.zeros(10), "psi": np.zeros(10),
         "delta": np.zeros(10), "r": np.zeros(10), "U": np.ones(10)}
    assert plots.save(plots.plot_time_history(h, title="ck", L=5.0), tmp_path / "th",
                      svg=True).with_suffix(".svg").exists()


def test_a_refined_trajectory_is_a_finer_integration_and_the_files_follow(tmp_path, cli):
    """Zig-zags were polygons (one sample per 0.2 L/U0): the refined output lies on a finer
    integration of the same run within its error, and the indices do not change."""
    from pmmkit.models import load_model
    from pmmkit.simulation.manoeuvres import zigzag

    m = load_model("s175")
    tr, ind = zigzag(m, 10, 10)
    fine = tr.refined(4)
    assert fine.t.size == 4 * (tr.t.size - 1) + 1
    np.testing.assert_array_equal(fine.psi[:, ::4], tr.psi)  # the samples kept
    ref, _ = zigzag(m, 10, 10, dt=float(tr.t[1] - tr.t[0]) / 4)
    n = min(fine.t.size, ref.t.size)
    assert np.max(np.abs(np.degrees(fine.psi[0, :n] - ref.psi[0, :n]))) < 0.02
    r = cli(["simulate", "s175", "--maneuver", "zigzag", "--rudder", "10", "--out",
             tmp_path / "z", "--output-step", "0.5"])
    assert r.status == 0, r.err
    rows = pd.read_csv(tmp_path / "z" / "trajectory.csv")
    assert float(np.diff(rows["t"]).max()) <= 0.5 + 1e-9
    import json
    got = json.loads((tmp_path / "z" / "indices.json").read_text())
    assert got["overshoot_1_deg"] == pytest.approx(float(ind["overshoot_1_deg"][0]), rel=1e-9)


@pytest.mark.parametrize("n", [4, 5, 9, 150])
def test_the_refinement_kernels_are_scipys_splines(n):
    """Trajectory.refined's Hermite and not-a-knot slopes (numpy, no scipy.interpolate import)
    against scipy's CubicHermiteSpline and CubicSpline: equal steps, random steps and a short
    last step (a run cut at its end event)."""
    from scipy.interpolate import CubicHermiteSpline, CubicSpline

    from pmmkit.simulation.integration import _hermite, _spline_slopes

    rng = np.random.default_rng(n)
    k = 4
    for t in (0.7 * np.arange(n), np.cumsum(rng.uniform(0.5, 1.5, n)),
              np.r_[np.arange(n - 1.0), n - 2 + 0.05]):
        y, m = rng.normal(size=(3, n)), rng.normal(size=(3, n))
        te = np.concatenate([(t[:-1, None] + np.arange(k) / k * np.diff(t)[:, None]).ravel(),
                             t[-1:]])
        slopes = _spline_slopes(t, y)
        np.testing.assert_allclose(slopes, CubicSpline(t, y, axis=1)(t, 1), rtol=0,
                                   atol=1e-12)
        np.testing.assert_allclose(_hermite(t, y, slopes, k), CubicSpline(t, y, axis=1)(te),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(_hermite(t, y, m, k),
                                   CubicHermiteSpline(t, y, m, axis=1)(te), rtol=0, atol=1e-12)


def test_a_turn_writes_its_time_history_and_a_monte_carlo_names_its_manoeuvre(tmp_path, cli):
    r = cli(["simulate", "s175", "--rudder", "10", "--out", tmp_path / "t"])
    assert r.status == 0 and (tmp_path / "t" / "turning_history.png").exists()
    f = plots.plot_turn_history(pd.read_csv(tmp_path / "t" / "trajectory.csv"), title="t",
                                U0=10.29, L=175.0)
    labels = [t.get_text() for a in f.axes for t in a.get_legend().get_texts()]
    assert {"drift angle beta", "r' = r L / U", "u / U0"} <= set(labels)
