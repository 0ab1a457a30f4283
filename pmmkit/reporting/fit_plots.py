"""Plots of a campaign's analysis: every PMM record with its harmonic fit, the averaged cycles,
the first-harmonic coefficients against amplitude, yaw with drift against r' and each static
series with its polynomial fit (PNG, SVG on request).

All take a :class:`pmmkit.derivatives.driver.CampaignAnalysis` (which keeps the records read);
:func:`plot_analysis` writes every one into a directory (``plots/`` of a results directory).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pmmkit.campaign.file import Campaign
from pmmkit.captive.kinematics import nominal_motion
from pmmkit.conventions import parse_name
from pmmkit.derivatives.runs import prepare_run
from pmmkit.errors import InputError
from pmmkit.outputs import atomic_directory
from pmmkit.fitting.harmonics import harmonic_rows
from pmmkit.kinds import PERIODIC_KINDS
from pmmkit.outputs import output_path
from pmmkit.reporting import plots
from pmmkit.reporting.render import PlotJobs

__all__ = ["save_analysis", "plot_analysis", "add_analysis_plots", "plot_run", "plot_cycles",
           "plot_amplitudes", "plot_yaw_drift", "plot_static"]


#: The longest run label a figure shows whole (a longer one squeezes a legend or a title out
#: of the figure: matplotlib then gives up its layout); the file name keeps the whole label.
LABEL_CHARS = 48


def _shown(label: str) -> str:
    """``label`` as a figure shows it: whole, or its start and end around an ellipsis."""
    label = str(label)
    if len(label) <= LABEL_CHARS:
        return label
    tail = LABEL_CHARS // 3
    return label[:LABEL_CHARS - tail - 1] + "\u2026" + label[-tail:]


def plot_run(analysis, label: str):
    """Figure of one PMM run: its whole record (body axes, at O, hydrodynamic) with the
    harmonic fit on top, the discarded ramp-up shaded, the residual on its own axis and
    the drive motion (measured or used, and nominal) above."""
    res, run = _pmm_run(analysis, label)
    record = analysis.records[label]
    win = _prepare(run, record, analysis.campaign, analysis.options)
    note = None
    try:
        # the whole record, the ramp-up included, with the nominal motion (the measured
        # motion is only checked against the drive inside the window); the analysed
        # samples are then those of the analysis itself
        prep = _prepare(_WholeRecord(run, float(record.time[0])), record, analysis.campaign,
                        {**analysis.options, "prefer_measured": False})
    except Exception as exc:  # noqa: BLE001 - a plot must not stop the analysis
        prep, note = win, f"(window only: the ramp-up could not be prepared: {exc})"
    t = prep.t
    i0 = int(np.searchsorted(t, win.t[0] - 1e-12))
    same = t.size >= i0 + win.t.size and np.allclose(t[i0:i0 + win.t.size], win.t)
    fits = {ch: res.harmonics[ch] for ch in ("X", "Y", "N")}
    signals = {}
    for ch in fits:
        y = np.array(getattr(prep, ch), dtype=float)
        if same:
            y[i0:i0 + win.t.size] = getattr(win, ch)
        signals[ch] = (y, fits[ch].predict(t))
    waves = {ch: _wave_part(f, t) for ch, f in fits.items()}
    waves = {ch: w for ch, w in waves.items() if w is not None}
    return plots.plot_harmonic_fit(
        t, signals, window=res.window, motion=_motion_panels(prep, run, record, win),
        wave_parts=waves or None, note=note,
        title=f"{_shown(label)} ({res.kind.replace('_', ' ')}, w' = {res.omega_prime:.3g}, "
              f"{res.n_periods} periods analysed): {analysis.campaign.condition.name}")


def _pmm_run(analysis, label: str):
    res = next((r for r in analysis.results.runs if r.label == label), None)
    run = next((r for r in analysis.campaign.runs if r.label == label), None)
    if res is None or run is None:
        raise InputError(f"no run {label!r}; runs: "
                         + ", ".join(r.label for r in analysis.campaign.runs))
    if res.omega is None or not res.harmonics:
        raise InputError(f"run {label!r} ({res.kind}) is not a PMM run; static runs are "
                         "plotted as a series (plot())")
    if label not in analysis.records:
        raise InputError(f"the record of run {label!r} was released; analyse again")
    return res, run


def plot_cycles(analysis, kind: str):
    """Figure of the PMM runs of one kind: each run's cycle averaged over its analysed
    periods (record mean and scatter against phase) with its harmonic fit; None when the
    kind has no run with a record."""
    labels = [r.label for r in analysis.campaign.runs if r.kind == kind and r.label in
              analysis.records and any(x.label == r.label and x.harmonics
                                   for x in analysis.results.runs)]
    if not labels:
        return None
    runs, motion, centres = {}, {}, None
    for label in labels:
        res, run = _pmm_run(analysis, label)
        prep = _prepare(run, analysis.records[label], analysis.campaign, analysis.options)
        by = {}
        for ch in ("X", "Y", "N"):
            fit = res.harmonics[ch]
            wave = _wave_part(fit, prep.t)
            y = getattr(prep, ch) - (0.0 if wave is None else wave)
            centres, mean, sd = _phase_average(prep.t, y, fit.omega, fit.t0)
            tc = fit.t0 + np.radians(centres) / fit.omega
            fitted = fit.predict(tc) - (0.0 if wave is None else _wave_part(fit, tc))
            by[ch] = (mean, sd, fitted)
        key = f"{_shown(label)} ({res.n_periods} cycles)"
        if key in runs:  # two long labels alike but in the middle: both shown whole
            key = f"{label} ({res.n_periods} cycles)"
        runs[key] = by
        m = prep.motion
        name, values = (("y0 (m)", m.y) if kind == "pure_sway"
                        else ("psi (deg)", np.degrees(m.psi)))
        motion[key] = (
            name, _phase_average(prep.t, values, res.omega, res.harmonics["Y"].t0)[1])
    return plots.plot_pmm_cycle(centres, runs, motion=motion,
                                title=f"{kind.replace('_', ' ')}: cycles averaged over the "
                                      f"analysed periods, {analysis.campaign.condition.name}")


def save_analysis(analysis, directory: str | Path, *, plots: bool = True,
                  dpi: int | None = None, svg: bool = False) -> list[Path]:
    """The results directory of ``pmmkit analyze`` of an analysis (a
    :class:`~pmmkit.derivatives.driver.CampaignAnalysis`): its tables and, with ``plots``,
    the fit plots in ``directory/plots``, all at once or none
    (:func:`pmmkit.outputs.atomic_directory`). Returns the files written, in ``directory``."""
    out = Path(directory)
    with atomic_directory(out) as tmp:
        names = [p.relative_to(tmp) for p in analysis.write(tmp)]
        if plots:
            names += [p.relative_to(tmp) for p in plot_analysis(analysis, tmp / "plots",
                                                                dpi=dpi, svg=svg)]
    return [out / n for n in names]


def plot_analysis(analysis, directory: str | Path, *, progress=None, dpi: int | None = None,
                  svg: bool = False) -> list[Path]:
    """Plots (PNG at ``dpi``, default :data:`pmmkit.reporting.plots.DEFAULT_DPI`; SVG too when
    ``svg``): each PMM run's record with its harmonic fit, motion and residual
    (``fit_<run>``); per PMM kind the runs' averaged cycles (``cycles_<kind>``) and the
    first-harmonic components against amplitude (``amplitude_<kind>``); for yaw with
    drift Y' and N' against r' per drift angle (``yaw_drift_vs_r``); each static series'
    run means with error bars, the polynomial fit and its 95 % band (``fit_<kind>``).
    ``progress`` (optional) is called with each file written. The figures are drawn on every
    core (:class:`pmmkit.reporting.render.PlotJobs`)."""
    jobs = PlotJobs(dpi=dpi, svg=svg, progress=progress)
    add_analysis_plots(jobs, analysis, directory)
    return jobs.run()


def add_analysis_plots(jobs: PlotJobs, analysis, directory: str | Path) -> None:
    """Queue the plots of :func:`plot_analysis` on ``jobs`` (several analyses can then be
    drawn together)."""
    directory = Path(directory)
    pmm = {r.label for r in analysis.results.runs if r.omega is not None and r.harmonics}
    # table rows have no record to plot: only the campaign's runs with records
    for run in analysis.campaign.runs:
        if run.label in pmm and run.label in analysis.records:
            # a label is free text: its file name is made safe (never out of directory)
            jobs.add(output_path(directory, run.label, prefix="fit_", suffix=".png"),
                     plot_run, analysis, run.label)
    for kind in PERIODIC_KINDS:
        jobs.add(directory / f"cycles_{kind}", plot_cycles, analysis, kind)
    for kind in ("pure_sway", "pure_yaw"):
        jobs.add(directory / f"amplitude_{kind}", plot_amplitudes, analysis, kind)
    jobs.add(directory / "yaw_drift_vs_r", plot_yaw_drift, analysis)
    for kind in _STATIC:
        jobs.add(directory / f"fit_{kind}", _plot_static_kind, analysis, kind)


def plot_amplitudes(analysis, kind: str):
    """First-harmonic linear terms of each run of ``kind`` against its amplitude."""
    runs = [r for r in analysis.results.runs if r.kind == kind and r.first_harmonic]
    if len(runs) < 1:
        return None
    state, xlabel = (("va", "va' = y0a w / U (-)") if kind == "pure_sway"
                     else ("ra", "ra' = psia w L / U (-)"))
    a = np.array([r.states[state] for r in runs])
    final = {(d.name, d.source): d for d in analysis.results.derivatives}
    panels = {}
    for ch in ("Y", "N"):
        names = runs[0].first_harmonic[ch].names
        for name in names:
            vals = np.array([r.first_harmonic[ch][name] for r in runs])
            se = np.array([r.first_harmonic[ch].error(name) for r in runs])
            p = {"amplitude": a, "value": vals, "se": se, "label": f"{name}' (-)"}
            af = np.linspace(0.0, a.max() * 1.1, 60)
            if name.endswith("dot"):
                d = final.get((name, kind))
                if d is not None:
                    lo, hi = d.conf_int()
                    p["curve"] = (af, np.full_like(af, d.value), np.full_like(af, lo),
                                  np.full_like(af, hi))
                    p["curve_label"] = f"analysis: {name} = {d.value:.4g}"
                head = f"{ch}: acceleration component / amplitude"
            else:
                share = np.array([r.cubic_share[ch][name] for r in runs])
                c = float(np.mean(share / a ** 2))
                if len(runs) >= 2 and np.ptp(a) > 0 and np.all(se > 0):
                    # weighted least squares of linear + cubic * c a'^2 through the runs,
                    # with the covariance of the runs' own standard errors
                    X = np.column_stack([np.ones_like(a), c * a ** 2])
                    W = 1.0 / se ** 2
                    cov = np.linalg.inv(X.T @ (X * W[:, None]))
                    beta = cov @ (X.T @ (W * vals))
                    Xf = np.column_stack([np.ones_like(af), c * af ** 2])
                    f = Xf @ beta
                    half = 1.96 * np.sqrt(np.einsum("ij,jk,ik->i", Xf, cov, Xf))
                    cubic = name[0] + name[1:] * 3 if len(name) == 2 else name + "(cubic)"
                    p["curve"] = (af, f, f - half, f + half)
                    p["curve_label"] = (f"{name} + {c:.3g} {cubic} a'^2 through the runs: "
                                        f"{name} = {beta[0]:.4g}, {cubic} = {beta[1]:.4g}")
                head = f"{ch}: velocity component / amplitude"
            panels[f"{head} ({name})"] = p
    return plots.plot_amplitude_dependence(
        panels, xlabel=xlabel,
        title=f"{kind.replace('_', ' ')}: first-harmonic coefficients against amplitude, "
              f"{analysis.campaign.condition.name}")


def plot_yaw_drift(analysis):
    """Y' and N' (yaw-acceleration terms taken out) against r' per drift angle."""
    runs = [r for r in analysis.results.runs if r.kind == "yaw_drift" and r.harmonics
            and r.label in analysis.records]
    if not runs:
        return None
    terms = {ch: [d for d in analysis.results.derivatives if d.source == "yaw_drift"
                  and d.name[0] == ch and "u" not in parse_name(d.name).states]
             for ch in ("Y", "N")}
    series = []
    camp = {r.label: r for r in analysis.campaign.runs}
    for res in runs:
        prep = _prepare(camp[res.label], analysis.records[res.label], analysis.campaign,
                        analysis.options)
        U, L = prep.U, prep.L
        m = prep.motion
        r_p = m.r * L / U
        rdot_p = m.rdot * L ** 2 / U ** 2
        v_p = float(np.mean(m.v / U))
        s = {"label": _shown(res.label), "drift_deg": round(float(prep.drift), 6)}
        omega, t0 = res.omega, res.harmonics["Y"].t0
        s["r"] = _phase_average(prep.t, r_p, omega, t0)[1]
        for ch, scale in (("Y", prep.q), ("N", prep.q * L)):
            fit = res.harmonics[ch]
            wave = _wave_part(fit, prep.t)
            force = (getattr(prep, ch) - (0.0 if wave is None else wave)) / scale
            acc = next((d.value for d in terms[ch] if d.name == f"{ch}rdot"), 0.0)
            s[ch] = _phase_average(prep.t, force - acc * rdot_p, omega, t0)[1]
            model = np.zeros_like(s["r"])
            for d in terms[ch]:
                st = parse_name(d.name).states
                if any(x.endswith("dot") for x in st):
                    continue
                term = np.full_like(s["r"], d.value)
                for x in st:
                    term = term * (s["r"] if x == "r" else v_p if x == "v" else 0.0)
                model += term
            s[f"{ch}_model"] = model if terms[ch] else None
        series.append(s)
    return plots.plot_yaw_drift(series, title="yaw with drift: Y' and N' against r' per "
                                              f"drift angle, {analysis.campaign.condition.name}")


def plot_static(analysis) -> list:
    """(file name, figure) of each static series: run means with 95 % error bars, the
    polynomial fit of the design-speed runs and its 95 % band, against beta, delta, r'."""
    return [(f"fit_{kind}", fig) for kind in _STATIC
            if (fig := _plot_static_kind(analysis, kind)) is not None]


#: the static kinds and the state each is plotted against
_STATIC = {"static_drift": "v", "static_rudder": "d", "circular_motion": "r"}


def _plot_static_kind(analysis, kind: str):
    """The figure of one static series of :func:`plot_static`, or None (fewer than two
    runs)."""
    # deferred: statsmodels costs ~0.5 s to import
    import statsmodels.api as sm

    state = _STATIC[kind]
    cond = analysis.campaign.condition.name
    # the runs of the design-speed fit (not those out of range or at other speeds)
    used = {lab for d in analysis.results.derivatives if d.source == kind
            and "u" not in parse_name(d.name).states for lab in d.runs}
    runs = [r for r in analysis.results.runs if r.kind == kind and r.label in used
            and not (kind == "static_drift" and abs(r.states.get("d", 0.0)) > 1e-12)]
    if len(runs) < 2:
        return None
    x = np.array([r.states[state] for r in runs])
    means, errors, curves = {}, {}, {}
    xf = np.linspace(x.min(), x.max(), 101)
    for ch in ("X", "Y", "N"):
        y = np.array([r.coefficients[ch]["mean"] for r in runs])
        se = np.array([r.coefficients[ch].error("mean") for r in runs])
        means[ch], errors[ch] = y, se
        terms = [d for d in analysis.results.derivatives if d.source == kind
                 and d.name[0] == ch and set(parse_name(d.name).states) <= {state}]
        if not terms or len(runs) <= len(terms):
            continue
        powers = [len(parse_name(d.name).states) for d in terms]
        X = np.column_stack([x ** p for p in powers])
        w = 1.0 / np.maximum(se, 1e-12 * max(np.abs(y).max(), 1e-300)) ** 2
        if not np.all(np.isfinite(w)):
            w = np.ones_like(y)  # runs without standard errors (summary tables)
        fit = sm.WLS(y, X, weights=w).fit()
        pred = fit.get_prediction(np.column_stack([xf ** p for p in powers]))
        lo, hi = pred.conf_int(alpha=0.05).T
        curves[ch] = (xf, pred.predicted_mean, lo, hi)
    if kind == "static_drift":
        # v' = -sin(beta): plotted against the drift angle beta in deg, v' on top
        to_x = _beta_deg
        xlabel, secondary = "drift angle beta (deg)", ("v' = -sin(beta) (-)", _v_prime,
                                                          _beta_deg)
    elif kind == "static_rudder":
        to_x = np.degrees
        xlabel, secondary = "rudder angle delta (deg)", None
    else:
        def to_x(a):
            return a
        xlabel, secondary = "r' = L / R (-)", None
    curves = {ch: (to_x(c[0]), *c[1:]) for ch, c in curves.items()}
    return plots.plot_static_fit(to_x(x), means, curves, xlabel=xlabel, errors=errors,
                                secondary=secondary,
                                title=f"{kind.replace('_', ' ')}: {cond}")


def _prepare(run, record, campaign: Campaign, options: Mapping):
    kw = {k: options[k] for k in ("prefer_measured", "yaw_mechanism", "n_wave_harmonics")
          if k in options}
    return prepare_run(run, record, campaign.ship, campaign.condition, **kw)


class _WholeRecord:
    """A run seen over its whole record: analysis window from the first sample, no ramp-up
    discarded (for plots of what the analysis cut away)."""

    def __init__(self, run, t_first: float):
        self._run = run
        self.t_start = t_first
        self.t_end = None
        self.skip_periods = 0.0

    def __getattr__(self, name):
        return getattr(self._run, name)


def _wave_part(fit, t):
    """The wave sinusoids of a harmonic fit (encounter frequency) at ``t``, or None."""
    idx = [i for i, n in enumerate(fit.names) if n.startswith("wave")]
    if not idx:
        return None
    R, _ = harmonic_rows(np.asarray(t, dtype=float), fit.omega, fit.n_harmonics, fit.t0,
                         fit.extra)
    return fit.params[idx] @ R[idx]


def _phase_average(t, y, omega: float, t0: float, bins: int = 72):
    """Bin centres (deg), mean and standard deviation of ``y`` per phase bin of w (t - t0)."""
    phase = np.mod(omega * (np.asarray(t) - t0), 2 * np.pi)
    k = np.minimum((phase / (2 * np.pi) * bins).astype(int), bins - 1)
    n = np.bincount(k, minlength=bins)
    s1 = np.bincount(k, weights=y, minlength=bins)
    s2 = np.bincount(k, weights=y * y, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / n
        sd = np.sqrt(np.maximum(s2 / n - mean ** 2, 0.0))
    return (np.arange(bins) + 0.5) * 360.0 / bins, mean, sd


def _motion_panels(prep, run, record, window_prep) -> dict:
    """The drive motion of a PMM run for its record plot: the motion the analysis used (the
    record's y, psi channels where it has them, else the nominal motion) and the nominal drive
    at the stated phase (the run's t0), so that a drive phase offset shows."""
    t = prep.t
    nominal = None
    try:
        nominal = nominal_motion(prep.kind, t, U=prep.U, drift=prep.drift,
                                 amplitude=prep.amplitude, omega=prep.omega,
                                 t0=float(getattr(run, "t0", 0.0) or 0.0))
    except Exception:  # noqa: BLE001 - the panel then shows the motion used only
        pass
    measured = window_prep.motion.source == "measured"

    def used(name, nominal_values):
        if measured and name in record.channels:
            return np.interp(t, record.time, record[name])
        return nominal_values

    panels = {}
    m = prep.motion
    if prep.kind == "pure_sway":
        panels["y0 (m)"] = (used("y", m.y), None if nominal is None else nominal.y)
    else:
        panels["psi (deg)"] = (np.degrees(used("psi", m.psi)),
                               None if nominal is None else np.degrees(nominal.psi))
        if prep.kind == "pure_yaw":
            panels["y0 (m)"] = (used("y", m.y), None if nominal is None else nominal.y)
    return panels


def _beta_deg(v_prime):
    return -np.degrees(np.arcsin(np.clip(v_prime, -1.0, 1.0)))


def _v_prime(beta_deg):
    return -np.sin(np.radians(beta_deg))
