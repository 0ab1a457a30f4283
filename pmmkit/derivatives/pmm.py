"""PMM tests (pure sway, pure yaw, yaw with drift): run coefficients and derivatives.

Prime system with the carriage speed U: v' = v/U, r' = r L/U, vdot' = vdot L/U^2,
rdot' = rdot L^2/U^2, w' = w L/U, forces / (0.5 rho L^2 U^2), moment / (0.5 rho L^3 U^2).
theta = w (t - t0). Force model per channel (F = Y or N; X even):

pure sway, v' = -va cos(theta), vdot' = va w' sin(theta):
    F' = F0 + Fv v' + Fvdot vdot' + Fvvv v'^3;   X' = X0 + Xvv v'^2 + Xvvvv v'^4
    With v'^3 = -va^3 (3/4 cos theta + 1/4 cos 3 theta) the harmonics a_k (cos), b_k (sin) give
    Fvvv = -4 a3 / va^3,  Fv = -(a1 - 3 a3) / va  (= -(a1 + 3/4 Fvvv va^3)/va: the cubic's share
    of the first harmonic is removed),  Fvdot = b1 / (va w');
    X: Xvvvv = 8 a4 / va^4, Xvv = (2 a2 - 8 a4) / va^2, X0 = mean - a2 + a4 (with 3 harmonics
    only: Xvv = 2 a2 / va^2, X0 = mean - a2, assuming Xvvvv = 0).
pure yaw, r' = ra sin(theta), rdot' = ra w' cos(theta), r'^3 = ra^3 (3/4 sin - 1/4 sin 3 theta):
    Frrr = -4 b3 / ra^3,  Fr = (b1 + 3 b3) / ra,  Frdot = a1 / (ra w');  Xrr = -2 a2 / ra^2,
    X0 = mean + a2.
yaw with drift (constant v0'), coefficients of the run at its drift:
    F' = F_0 + F_r r' + F_rdot rdot' + F_rr r'^2 + F_rrr r'^3 with F_r = Fr + Fvvr v0'^2,
    F_rr = Fvrr v0', F_rrr = Frrr, F_0 = F(v0') static part; X' = X_0 + X_r r' + X_rr r'^2 with
    X_r = Xvr v0', X_rr = Xrr. Harmonics: F_r = (b1 + 3 b3)/ra, F_rrr = -4 b3/ra^3,
    F_rr = -2 a2/ra^2, F_0 = mean + a2, F_rdot = a1/(ra w'); X_r = b1/ra.
    Across drift angles: F_r on [1, v0'^2] -> Fr, Fvvr; F_rr on v0' -> Fvrr; X_r on v0' -> Xvr;
    F_0 on [v0', 1, v0'^3] -> Fv, F0, Fvvv (as static drift).

Two paths per run:

* ``fourier``: the harmonic coefficients (over whole periods, with wave sinusoids) mapped by the
  relations above. Exact for the nominal sinusoidal motion.
* ``time_domain``: least squares of the force model directly on the measured v'(t), vdot'(t),
  r'(t), rdot'(t) (used by default when the record has motion channels), so a drive phase
  offset or the non-sinusoidal r(t) of a real yaw mechanism does not bias the cubic terms.

Both carry per-cycle and HAC standard errors. Several runs of a kind are combined by weighted
least squares (inverse variance) with the scatter of the runs as a check (:mod:`regression`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from pmmkit._rows import cols_dot
from pmmkit.cyclefit import LinearFit, _solve_gram, fit_rows
from pmmkit.derivatives.regression import regress_runs, weighted_mean
from pmmkit.derivatives.results import DerivativeTable, Refusal, RunResult
from pmmkit.derivatives.runs import PreparedRun
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.harmonics import DEFAULT_HARMONICS, Window, fit_harmonics

__all__ = ["analyse_pmm_run", "combine_pure_sway", "combine_pure_yaw", "combine_yaw_drift",
           "fourier_run_coefficients", "nominal_amplitude_prime", "PMM_METHODS"]

PMM_METHODS = ("auto", "fourier", "time_domain")


def _window(prep: PreparedRun) -> Window:
    T = 2.0 * math.pi / prep.omega
    return Window(t_a=prep.window[0], t_b=prep.window[1], period=T, n_periods=prep.n_cycles)


def _fourier_maps(kind: str, channel: str, names, va_or_ra: float, wp: float, q: float,
                  n_harm: int):
    """(coefficient names, matrix) mapping SI harmonic coefficients to prime run coefficients."""
    idx = {n: i for i, n in enumerate(names)}
    p = len(names)
    rows, out = [], []

    def row(**coef):
        r = np.zeros(p)
        for k, c in coef.items():
            r[idx[k]] = c / q
        return r

    a = va_or_ra
    F = channel
    if kind == "pure_sway":
        if F == "X":
            if n_harm >= 4:
                out = ["X0", "Xvv", "Xvvvv"]
                rows = [row(mean=1.0, cos2=-1.0, cos4=1.0), row(cos2=2 / a ** 2, cos4=-8 / a ** 2),
                        row(cos4=8 / a ** 4)]
            else:
                out = ["X0", "Xvv"]
                rows = [row(mean=1.0, cos2=-1.0), row(cos2=2 / a ** 2)]
        else:
            out = [f"{F}0", f"{F}v", f"{F}vdot", f"{F}vvv"]
            rows = [row(mean=1.0), row(cos1=-1 / a, cos3=3 / a), row(sin1=1 / (a * wp)),
                    row(cos3=-4 / a ** 3)]
    elif kind == "pure_yaw":
        if F == "X":
            out = ["X0", "Xrr"]
            rows = [row(mean=1.0, cos2=1.0), row(cos2=-2 / a ** 2)]
        else:
            out = [f"{F}0", f"{F}r", f"{F}rdot", f"{F}rrr"]
            rows = [row(mean=1.0), row(sin1=1 / a, sin3=3 / a), row(cos1=1 / (a * wp)),
                    row(sin3=-4 / a ** 3)]
    else:  # yaw_drift
        if F == "X":
            out = ["X_0", "X_r", "X_rr"]
            rows = [row(mean=1.0, cos2=1.0), row(sin1=1 / a), row(cos2=-2 / a ** 2)]
        else:
            out = [f"{F}_0", f"{F}_r", f"{F}_rdot", f"{F}_rr", f"{F}_rrr"]
            rows = [row(mean=1.0, cos2=1.0), row(sin1=1 / a, sin3=3 / a), row(cos1=1 / (a * wp)),
                    row(cos2=-2 / a ** 2), row(sin3=-4 / a ** 3)]
    return out, np.array(rows)


def nominal_amplitude_prime(kind: str, amplitude: float, omega: float, U: float,
                            L: float) -> float:
    """Prime amplitude of the nominal motion: va' = y0a w / U (pure sway, y0a in m) or
    ra' = psia w L / U (pure yaw, yaw with drift; psia in deg), with w in rad/s, U in m/s, L in m.
    """
    if kind == "pure_sway":
        return amplitude * omega / U
    return math.radians(amplitude) * omega * L / U


def fourier_run_coefficients(kind: str, harmonics, amp: float, wp: float, q: float, L: float
                             ) -> tuple[dict, list[str]]:
    """Run coefficients (prime) of a PMM run from its harmonic coefficients (Fourier relations).

    The one implementation of the relations of the module docstring, used for harmonics fitted
    to a record (:func:`analyse_pmm_run`) and for harmonics delivered in a summary table
    (:mod:`pmmkit.derivatives.tables`).

    Parameters
    ----------
    kind : {"pure_sway", "pure_yaw", "yaw_drift"}
    harmonics : mapping of str to CoefficientEstimate
        Per channel X, Y, N: ``mean, cos1, sin1, ..., cosK, sinK`` (K >= 3) of
        F(t) = mean + sum a_k cos(k w (t - t0)) + b_k sin(k w (t - t0)) with the motion of
        CONVENTIONS.md; N (N m for N) or, with ``q = 1``, prime.
    amp : float
        va' (pure sway) or ra' (yaw kinds), see :func:`nominal_amplitude_prime`.
    wp : float
        Reduced frequency w' = w L / U.
    q : float
        Force denominator 0.5 rho L^2 U^2 (N), or 1 for prime harmonics.
    L : float
        Moment arm of the moment denominator q L (m), or 1 for prime harmonics.

    Returns
    -------
    coefficients : dict of str to CoefficientEstimate
        Per channel, the run coefficients (names in the module docstring) with the
        covariance (and per-cycle estimates) of the harmonics propagated.
    notes : list of str
    """
    out = {}
    for ch in ("X", "Y", "N"):
        h = harmonics[ch]
        n_harm = sum(1 for n in h.names if n.startswith("cos") and n[3:].isdigit())
        names, M = _fourier_maps(kind, ch, h.names, amp, wp, q * (L if ch == "N" else 1.0),
                                 n_harm)
        out[ch] = h.derive(M, names)
    notes = []
    if kind == "pure_sway" and "Xvvvv" not in out["X"].names:
        notes.append("Xvvvv not identified with 3 harmonics (Xvv assumes Xvvvv = 0); use "
                     "n_harmonics >= 4 (or give the 4th harmonic of X in a harmonics table)")
    return out, notes


def _time_domain_design(kind: str, channel: str, s: dict):
    """(names, columns) of the force model on the measured prime states."""
    one = np.ones_like(s["v"])
    F = channel
    if kind == "pure_sway":
        v = s["v"]
        v2 = v * v
        if F == "X":
            return ["X0", "Xvv", "Xvvvv"], [one, v2, v2 * v2]
        return [f"{F}0", f"{F}v", f"{F}vdot", f"{F}vvv"], [one, v, s["vdot"], v2 * v]
    r = s["r"]
    r2 = r * r
    if kind == "pure_yaw":
        if F == "X":
            return ["X0", "Xrr"], [one, r2]
        return [f"{F}0", f"{F}r", f"{F}rdot", f"{F}rrr"], [one, r, s["rdot"], r2 * r]
    if F == "X":
        return ["X_0", "X_r", "X_rr"], [one, r, r2]
    return ([f"{F}_0", f"{F}_r", f"{F}_rdot", f"{F}_rr", f"{F}_rrr"],
            [one, r, s["rdot"], r2, r2 * r])


def analyse_pmm_run(prep: PreparedRun, *, n_harmonics: int = DEFAULT_HARMONICS,
                    method: str = "auto", _warnings: list | None = None) -> RunResult:
    """Harmonic and (with measured motion) time-domain analysis of one PMM run.

    Parameters
    ----------
    prep : PreparedRun
        From :func:`pmmkit.derivatives.runs.prepare_run`.
    n_harmonics : int
        Harmonics fitted (>= 3; 4 identifies Xvvvv in pure sway).
    method : {"auto", "fourier", "time_domain"}
        ``auto``: time domain when the motion was measured (or is the non-sinusoidal motion of
        a real yaw mechanism), else Fourier.

    Returns
    -------
    RunResult
        ``coefficients`` per channel in prime units (see the module docstring for the names).
    """
    if method not in PMM_METHODS:
        raise InputError(f"method must be one of {', '.join(PMM_METHODS)}, got {method!r}")
    kind = prep.kind
    win = _window(prep)
    pre = f"run {prep.label!r} ({kind})"
    beats = _beat_warnings(prep, n_harmonics)
    if _warnings is None:
        for msg in beats:
            warnings.warn(msg, PmmkitWarning, stacklevel=2)
    else:  # emitted by the caller, in run order
        _warnings.extend(beats)
    notes = list(prep.notes) + beats
    keep: list = []  # Gram, weights and regressor rows of the harmonic fit, reused below
    harm = fit_harmonics(prep.t, {"X": prep.X, "Y": prep.Y, "N": prep.N}, prep.omega,
                         n_harmonics=n_harmonics, t0=prep.t0, extra_frequencies=prep.extra,
                         window=win, where=pre, _keep=keep,
                         _trig=prep.motion.__dict__.get("_trig"))
    G_h, w, H = keep
    mo = prep.motion
    wp = prep.omega * prep.L / prep.U
    measured = prep.motion.source == "measured"
    amp = nominal_amplitude_prime(kind, prep.amplitude, prep.omega, prep.U, prep.L)
    sig = "v" if kind == "pure_sway" else "r"
    if measured:
        # first harmonic of the measured v' (or r'): least squares on mean + harmonics 1..3 of
        # the harmonic fit's own regressors, Gram and weights (= harmonic_coefficients)
        c = _harmonic_projection(G_h, H, w, mo.prime(prep.L, prep.U)[sig][win.slice(prep.t)], 3)
        amp = math.hypot(c[1], c[2])
    # mean v' is v0' = -sin(beta) for nominal yaw with drift, the measured mean otherwise
    # (the prime states v/U and r L/U of Motion.prime, without the others)
    states = {"v": float(np.mean(mo.v / prep.U)), "r": float(np.mean(mo.r * prep.L / prep.U)),
              ("va" if sig == "v" else "ra"): amp, "omega_prime": wp}
    # measured or non-sinusoidal nominal motion: fit the model to the actual kinematics
    use_td = method == "time_domain" or (method == "auto" and not prep.sinusoidal)
    coefs, fits = {}, {}
    fourier, fourier_notes = fourier_run_coefficients(kind, harm, amp, wp, prep.q, prep.L)
    for ch in ("X", "Y", "N"):
        coefs[ch], fits[ch] = fourier[ch], harm[ch]
    if use_td:
        # the wave sinusoids are the last rows of the harmonic regressors
        n_wave = 2 * len(prep.extra)
        if H.shape[1] == prep.t.size:
            wave_rows = H[H.shape[0] - n_wave:]
        else:  # (the window holds every prepared sample, but be safe)
            wave_rows = [f(W * prep.t) for W in prep.extra.values() for f in (np.cos, np.sin)]
        wave_names = [n for lab in prep.extra for n in (f"{lab}_cos", f"{lab}_sin")]
        # the harmonic fit's trapezoid weights, when it had the same samples and window
        same = H.shape[1] == prep.t.size and (win.t_a, win.t_b) == tuple(prep.window)
        td_weights = w if same else None
        Fprime = prep.prime_forces()
        # Y and N share the force model's regressors: one fit of both channels
        for chs in (("X",), ("Y", "N")):
            names, cols = _time_domain_design(kind, chs[0], mo.prime(prep.L, prep.U))
            p = len(cols) + n_wave
            rows = np.empty((p + len(chs), prep.t.size))
            for i, col in enumerate(cols):
                rows[i] = col
            rows[len(cols):p] = wave_rows
            for i, ch in enumerate(chs):
                rows[p + i] = Fprime[ch]
            tds = fit_rows(prep.t, rows, p, names + wave_names, window=prep.window,
                           cycle_edges=prep.edges, channels=chs, weights=td_weights,
                           what=f"{pre}: time-domain fit of {' and '.join(chs)}")
            for ch, fit in zip(chs, tds):
                if ch != chs[0]:
                    fit = _renamed(fit, chs[0], ch)
                    names_ch = [_rename(n, chs[0], ch) for n in names]
                else:
                    names_ch = names
                coefs[ch], fits[ch] = fit.select(names_ch), fit
    if not use_td:
        notes += fourier_notes
    return RunResult(label=prep.label, kind=kind, U=prep.U, omega=prep.omega,
                     method="time_domain" if use_td else "fourier", window=prep.window,
                     n_periods=prep.n_cycles, states=states, coefficients=coefs, fits=fits,
                     harmonics=harm, motion_source=prep.motion.source, L=prep.L, notes=notes)


def _harmonic_projection(G: np.ndarray, H: np.ndarray, w: np.ndarray, y: np.ndarray,
                         n_harm: int) -> np.ndarray:
    """Least-squares mean, cos1, sin1, ..., cos_n, sin_n of y on the first 1 + 2 n rows of the
    harmonic regressors H, with their weighted Gram G and weights w (as
    :func:`pmmkit.harmonics.harmonic_coefficients`)."""
    p = 1 + 2 * n_harm
    Hp = H[:p]
    rhs = cols_dot(Hp, w * y)[:, None]

    def design():
        sw = np.sqrt(w)
        return (Hp * sw).T, (y * sw)[:, None]

    coef = _solve_gram(G[:p, :p], rhs, design)[0]
    if coef is None:
        raise InputError("the motion cannot be represented by harmonics over the window")
    return coef[:, 0]


def _rename(name: str, old: str, new: str) -> str:
    return new + name[len(old):] if name.startswith(old) else name


def _renamed(fit: LinearFit, old: str, new: str) -> LinearFit:
    """The fit of channel ``new`` on the regressors named for channel ``old`` (Yv -> Nv)."""
    fit.names = tuple(_rename(n, old, new) for n in fit.names)
    return fit


def _beat_warnings(prep: PreparedRun, n_harmonics: int) -> list[str]:
    """Warn when a wave frequency is too close to a PMM harmonic to be separated by the window.

    Two sinusoids w1, w2 are separable by least squares over a window D when they drift apart
    by at least a couple of cycles, |w1 - w2| D >= 4 pi; the message says what D would do.
    """
    from pmmkit.waves import record_length_to_separate

    out = []
    D = prep.window[1] - prep.window[0]
    for lab, W in prep.extra.items():
        k = int(round(W / prep.omega))
        if not 1 <= k <= n_harmonics:
            continue
        need = float(record_length_to_separate(W, k * prep.omega, cycles=2.0))
        if D < need:
            msg = (f"run {prep.label!r}: wave frequency {lab} = {W:.4g} rad/s is close to PMM "
                   f"harmonic {k} ({k * prep.omega:.4g} rad/s): over the {D:.4g} s window they are "
                   f"hard to separate; a window of at least {need:.4g} s (or another PMM "
                   "frequency) would separate them")
            out.append(msg)
    return out


def _method_text(results) -> str:
    ms = sorted({r.method for r in results})
    return "+".join(ms)


def _collect(results, channel, name):
    vals = [r.coefficients[channel] for r in results]
    y = [v[name] for v in vals]
    se = [v.error(name) for v in vals]
    dof = [float(v.dof[v.names.index(name)]) for v in vals]
    return y, se, dof


def _combine_means(results, source, names_by_channel) -> tuple[list, list]:
    ders, refused = [], []
    method = f"{_method_text(results)} per run, inverse-variance weighted mean over runs"
    for ch, names in names_by_channel.items():
        for name in names:
            have = [r for r in results if name in r.coefficients[ch].names]
            if not have:
                continue
            y, se, dof = _collect(have, ch, name)
            ders.append(weighted_mean(y, se, dof, [r.label for r in have], name, source=source,
                                      method=method))
    return ders, refused


def combine_pure_sway(results: list[RunResult]) -> DerivativeTable:
    """Yv, Yvdot, Yvvv, Nv, Nvdot, Nvvv, X0, Xvv (and Xvvvv) from pure sway runs."""
    ders, refused = _combine_means(results, "pure_sway", {
        "Y": ["Yv", "Yvdot", "Yvvv"], "N": ["Nv", "Nvdot", "Nvvv"],
        "X": ["X0", "Xvv", "Xvvvv"]})
    if not any("Xvvvv" in r.coefficients["X"].names for r in results):
        refused.append(Refusal("Xvvvv", "pure_sway", "needs the 4th harmonic of X "
                               "(n_harmonics >= 4; X_cos4, X_sin4 in a harmonics table) or "
                               "the time-domain method",
                               tuple(r.label for r in results)))
    return DerivativeTable(ders, refused, results)


def combine_pure_yaw(results: list[RunResult]) -> DerivativeTable:
    """Yr, Yrdot, Yrrr, Nr, Nrdot, Nrrr, X0, Xrr from pure yaw runs."""
    ders, refused = _combine_means(results, "pure_yaw", {
        "Y": ["Yr", "Yrdot", "Yrrr"], "N": ["Nr", "Nrdot", "Nrrr"], "X": ["X0", "Xrr"]})
    return DerivativeTable(ders, refused, results)


def _magnitudes(v0) -> str:
    mags = sorted({round(math.degrees(math.asin(min(abs(x), 1.0))), 2) for x in v0})
    return ", ".join(f"{m:g}" for m in mags) + " deg"


def _yaw_drift_hints(F: str, mags: str) -> dict:
    if F == "X":
        return {"Xvr": "needs yaw-drift runs at non-zero drift",
                "Xvv": f"needs yaw-drift runs at >= 2 distinct |drift| (have {mags}) and at "
                       "least 3 runs",
                "Xvvvv": f"needs yaw-drift runs at >= 3 distinct |drift| (have {mags}) and at "
                         "least 4 runs"}
    return {f"{F}vvr": f"F_r = {F}r + {F}vvr v0'^2 is known at |drift| = {mags} only: needs "
                       "yaw-drift runs at >= 2 distinct |drift| (or a pure yaw run) and at "
                       "least 3 runs",
            f"{F}vrr": "needs yaw-drift runs at non-zero drift",
            f"{F}vvv": f"needs >= 2 distinct non-zero |drift| (have {mags}) and one more run "
                       "than terms",
            f"{F}v": "needs yaw-drift runs at non-zero drift"}


def combine_yaw_drift(results: list[RunResult], *, symmetric: bool = False,
                      preps: list[PreparedRun] | None = None) -> DerivativeTable:
    """Cross terms and yaw derivatives from yaw-with-drift runs at several drift angles.

    Fourier runs: Yr, Yvvr (F_r on [1, v0'^2]), Yvrr (F_rr on v0'), Yrrr, Yrdot (weighted
    means), Yv, Y0, Yvvv (F_0 on v0', like static drift; needs drift on both sides unless
    ``symmetric``), the same for N; Xvr (X_r on v0'), Xrr, X0, Xvv, Xvvvv.
    Time-domain runs (measured motion; ``preps`` given): the same derivatives from one joint
    least-squares fit of the force model to the actual v(t), r(t) of all runs
    (:mod:`pmmkit.derivatives.timedomain`), which stays exact when v(t) is not constant.
    """
    src = "yaw_drift"
    labels = [r.label for r in results]
    v0 = np.array([r.states["v"] for r in results])
    mags = _magnitudes(v0)
    ders, refused = [], []
    tol = 1e-9
    both = bool(np.any(v0 > tol) and np.any(v0 < -tol))
    if preps is not None and any(r.method == "time_domain" for r in results):
        from pmmkit.derivatives.timedomain import joint_fit

        method = "time_domain: joint least squares of the force model over the runs"
        for F in ("Y", "N", "X"):
            d, rf = joint_fit(preps, F, source=src, method=method, odd_static=both or symmetric,
                              symmetric=symmetric, hints=_yaw_drift_hints(F, mags))
            ders += d
            refused += rf
            if F != "X" and not (both or symmetric):
                why = ("needs yaw-drift runs at non-zero drift" if not np.any(np.abs(v0) > tol)
                       else "drift angles all on one side: the static part needs runs at "
                            "positive and negative drift (or symmetric=True)")
                refused.append(Refusal(f"{F}v", src, why, tuple(labels)))
        return DerivativeTable(ders, refused, results)
    method = f"{_method_text(results)} per run, weighted regression across drift angles"
    for F in ("Y", "N"):
        y, se, dof = _collect(results, F, f"{F}_r")
        d, rf = regress_runs(y, se, dof, labels, [(f"{F}r", np.ones_like(v0)),
                                                  (f"{F}vvr", v0 ** 2)],
                             source=src, method=method, weighted=True, hints={
                                 f"{F}vvr": f"F_r = {F}r + {F}vvr v0'^2 is known at |drift| = "
                                            f"{mags} only: needs yaw-drift runs at >= 2 "
                                            "distinct |drift| (or a pure yaw run) and at least "
                                            "3 runs"})
        ders += d
        refused += rf
        y, se, dof = _collect(results, F, f"{F}_rr")
        d, rf = regress_runs(y, se, dof, labels, [(f"{F}vrr", v0)], source=src, method=method,
                             weighted=True, hints={f"{F}vrr": "needs yaw-drift runs at non-zero "
                                                              "drift"})
        ders += d
        refused += rf
        for name in (f"{F}rrr", f"{F}rdot"):
            y, se, dof = _collect(results, F, f"{F}_{name[1:]}")
            ders.append(weighted_mean(y, se, dof, labels, name, source=src, method=method))
        y, se, dof = _collect(results, F, f"{F}_0")
        if both or symmetric:
            cols = [(f"{F}v", v0)] + ([(f"{F}0", np.ones_like(v0))] if both and not symmetric
                                      else []) + [(f"{F}vvv", v0 ** 3)]
            d, rf = regress_runs(y, se, dof, labels, cols, source=src, method=method,
                                 weighted=True, hints={
                                     f"{F}vvv": f"needs >= 2 distinct non-zero |drift| (have "
                                                f"{mags}) and one more run than terms",
                                     f"{F}v": "needs yaw-drift runs at non-zero drift"})
            ders += d
            refused += rf
        elif not np.any(np.abs(v0) > tol):
            refused.append(Refusal(f"{F}v", src, "needs yaw-drift runs at non-zero drift",
                                   tuple(labels)))
        else:
            refused.append(Refusal(f"{F}v", src, "drift angles all on one side: the mean of "
                                   f"{F} at drift needs runs at positive and negative drift "
                                   "(or symmetric=True)", tuple(labels)))
    y, se, dof = _collect(results, "X", "X_r")
    d, rf = regress_runs(y, se, dof, labels, [("Xvr", v0)], source=src, method=method,
                         weighted=True, hints={"Xvr": "needs yaw-drift runs at non-zero drift"})
    ders += d
    refused += rf
    y, se, dof = _collect(results, "X", "X_rr")
    ders.append(weighted_mean(y, se, dof, labels, "Xrr", source=src, method=method))
    y, se, dof = _collect(results, "X", "X_0")
    d, rf = regress_runs(y, se, dof, labels, [("X0", np.ones_like(v0)), ("Xvv", v0 ** 2),
                                              ("Xvvvv", v0 ** 4)],
                         source=src, method=method, weighted=True, hints={
                             "Xvv": f"needs yaw-drift runs at >= 2 distinct |drift| (have {mags})"
                                    " and at least 3 runs",
                             "Xvvvv": f"needs yaw-drift runs at >= 3 distinct |drift| (have "
                                      f"{mags}) and at least 4 runs"})
    ders += d
    refused += rf
    return DerivativeTable(ders, refused, results)
