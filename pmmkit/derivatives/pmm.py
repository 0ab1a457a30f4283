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

Both carry per-cycle and HAC standard errors. (Summary-table rows of a real yaw drive take a
third path, the harmonic-domain least squares h = Phi theta on the drive's kinematics.) Every
run also gets its linear terms from the first harmonic alone and the cubic's share in them.

Several runs of a kind are combined by weighted least squares with the scatter of the runs as
a check (:mod:`regression`): linear terms as the inverse-variance mean, terms of order p >= 2
in the amplitude as the regression of the harmonic c a^p on a^p (:func:`combine_on_amplitude`),
never a mean of ratios. Whether the 3rd harmonic is a cubic force is decided per kind
(``third_harmonic``, :func:`third_harmonic_decision`).
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
from scipy import stats

from pmmkit._format import fmt
from pmmkit.captive.kinematics import nominal_motion
from pmmkit.derivatives.regression import (CROSS_RUN_COND_LIMIT, _welch, fit_links, regress_runs,
                                           weighted_mean)
from pmmkit.derivatives.results import Derivative, Refusal, RunResult
from pmmkit.derivatives.runs import PreparedRun
from pmmkit.derivatives.speed_scaling import (TOTAL_SPEED_METHOD, scale_columns, speed_exponent,
                                              speed_ratio)
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.derivatives.timedomain import joint_fit
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.fitting._rows import cols_dot
from pmmkit.fitting.cyclefit import LinearFit, _solve_gram, fit_rows
from pmmkit.fitting.harmonics import (DEFAULT_HARMONICS, Window, fit_harmonics,
                                      harmonic_coefficients, harmonic_names)
from pmmkit.waves import record_length_to_separate

__all__ = ["analyse_pmm_run", "combine_pure_sway", "combine_pure_yaw", "combine_yaw_drift",
           "fourier_run_coefficients", "nominal_amplitude_prime", "PMM_METHODS",
           "THIRD_HARMONIC_MODES", "amplitude_power", "nominal_design",
           "harmonic_ls_run_coefficients", "first_harmonic_estimates",
           "third_harmonic_decision", "combine_on_amplitude"]

PMM_METHODS = ("auto", "fourier", "time_domain")
THIRD_HARMONIC_MODES = ("auto", "on", "off")
# Samples per period of a nominal motion whose harmonics are taken numerically (a real yaw
# drive's harmonics decay like 0.13^k at psia = 15 deg: aliasing far below rounding).
HARMONIC_LS_SAMPLES = 512
# Level of the 3rd-harmonic consistency test, shared (Bonferroni) by the Y and N channels.
THIRD_HARMONIC_ALPHA = 0.05
# Conditioning limit of a harmonic-domain least-squares design.
HARMONIC_LS_COND_LIMIT = 1e8
SPANS_ZERO = "95 % CI spans zero: not significant"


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
    (:mod:`pmmkit.derivatives.summary_tables`).

    Parameters
    ----------
    kind : {"pure_sway", "pure_yaw", "yaw_drift"}
    harmonics : mapping of str to CoefficientEstimate
        Per channel X, Y, N: ``mean, cos1, sin1, ..., cosK, sinK`` (K >= 3) of
        F(t) = mean + sum a_k cos(k w (t - t0)) + b_k sin(k w (t - t0)) with the motion of
        docs/conventions.md; N (N m for N) or, with ``q = 1``, prime.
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


def _time_domain_design(kind: str, channel: str, s: dict, speed: np.ndarray | None = None):
    """(names, columns) of the force model on the measured prime states.

    ``speed`` (V/U on the same samples): the columns of the total-speed normalisation, each
    times (V/U)^:func:`~pmmkit.derivatives.total_speed.speed_exponent` of its term.
    """
    names, cols = _carriage_design(kind, channel, s)
    return names, scale_columns(names, cols, speed)


def _carriage_design(kind: str, channel: str, s: dict, cache: dict | None = None):
    """(names, columns) of the run model of a channel on the prime states ``s``; the products
    (1, v'^2, r'^3 ...) are kept in ``cache`` (a dict for the states of one run) when given."""
    c = {} if cache is None else cache

    def get(key, make):
        if key not in c:
            c[key] = make()
        return c[key]

    # (a read-only view of one number: the constant column costs no pass over memory)
    one = get("one", lambda: np.broadcast_to(np.ones(1, dtype=float), np.shape(s["v"])))
    F = channel
    if kind == "pure_sway":
        v = s["v"]
        v2 = get("v2", lambda: v * v)
        if F == "X":
            return ["X0", "Xvv", "Xvvvv"], [one, v2, get("v4", lambda: v2 * v2)]
        return ([f"{F}0", f"{F}v", f"{F}vdot", f"{F}vvv"],
                [one, v, s["vdot"], get("v3", lambda: v2 * v)])
    r = s["r"]
    r2 = get("r2", lambda: r * r)
    if kind == "pure_yaw":
        if F == "X":
            return ["X0", "Xrr"], [one, r2]
        return ([f"{F}0", f"{F}r", f"{F}rdot", f"{F}rrr"],
                [one, r, s["rdot"], get("r3", lambda: r2 * r)])
    if F == "X":
        return ["X_0", "X_r", "X_rr"], [one, r, r2]
    return ([f"{F}_0", f"{F}_r", f"{F}_rdot", f"{F}_rr", f"{F}_rrr"],
            [one, r, s["rdot"], r2, get("r3", lambda: r2 * r)])


# -- harmonic-domain least squares ---------------------------------------------------------
# The prime harmonics h = (mean, cos1, sin1, ..., cosK, sinK) of a force that follows the run
# model F' = sum_j theta_j x_j(t) are h = Phi theta, Phi[:, j] the harmonics of the regressor
# x_j(t) (1, r', rdot', r'^3 ...) of the actual motion. For the ideal sinusoid Phi is sparse and
# its solution is the Fourier relations above; for a real yaw drive r'(t) has odd harmonics and
# the same least squares stays exact.

def _linear_terms(kind: str, F: str) -> tuple[str, str, str]:
    """(linear, rate, cubic) run-coefficient names of channel F = Y or N of a PMM kind."""
    if kind == "pure_sway":
        return f"{F}v", f"{F}vdot", f"{F}vvv"
    if kind == "pure_yaw":
        return f"{F}r", f"{F}rdot", f"{F}rrr"
    return f"{F}_r", f"{F}_rdot", f"{F}_rrr"


def amplitude_power(name: str) -> int:
    """Power p of the PMM amplitude in a run coefficient's share of the force harmonics.

    A per-run coefficient is c = h / a^p with h a harmonic (combination) of the force and a the
    prime amplitude: Yvvv = -4 a3 / va^3 (p = 3), Xrr = -2 a2 / ra^2 and Y_rr (p = 2), Yv, Yvdot,
    Y_r (p = 1), X0, Y_0 (p = 0).
    """
    rest = name[1:].lstrip("_")
    if rest in ("", "0"):
        return 0
    return len(re.findall(r"vdot|rdot|udot|v|r", rest))


def _period_projector(n_harm: int, n: int = HARMONIC_LS_SAMPLES):
    """Harmonics (mean, cos1, sin1, ..., cosK, sinK) of a series sampled at theta = 2 pi j / n
    over one period (the periodic trapezoid rule: exact for harmonics below n/2)."""
    theta = 2.0 * math.pi * np.arange(n) / n
    k = np.arange(1, n_harm + 1)[:, None]
    C, S = np.cos(k * theta), np.sin(k * theta)

    def project(x):
        x = np.broadcast_to(np.asarray(x, dtype=float), theta.shape)
        out = np.empty(1 + 2 * n_harm)
        out[0] = x.mean()
        out[1::2] = (2.0 / n) * (C @ x)
        out[2::2] = (2.0 / n) * (S @ x)
        return out

    return theta, project


def _design_from_states(kind: str, states: dict, project, with_x: bool = True,
                        speed: np.ndarray | None = None, cache: dict | None = None) -> dict:
    """Channel -> (run-coefficient names, Phi) from the prime states of the motion (with
    ``speed`` = V/U: in the total-speed normalisation)."""
    out = {}
    chans = ("X", "Y") if with_x else ("Y",)
    many = getattr(project, "many", None)
    if many is None:
        for ch in chans:
            names, cols = _time_domain_design(kind, ch, states, speed)
            out[ch] = (names, np.column_stack([project(c) for c in cols]))
    else:  # every regressor of every channel in one product (a column shared once)
        terms, index, where = [], {}, {}
        for ch in chans:
            names, cols = _carriage_design(kind, ch, states, cache)
            for n, c in zip(names, cols):
                key = (id(c), speed_exponent(n) if speed is not None else 0)
                if key not in index:
                    index[key] = len(terms)
                    terms.append((c, key[1]))
                where.setdefault(ch, (names, []))[1].append(index[key])
        Phi_all = many(terms, speed)
        for ch in chans:
            names, idx = where[ch]
            out[ch] = (names, Phi_all[:, idx])
    names, Phi = out["Y"]
    out["N"] = ([_rename(n, "Y", "N") for n in names], Phi)
    return out


def nominal_design(kind: str, *, U: float, omega: float, amplitude: float, drift: float,
                   L: float, n_harmonics: int, yaw_mechanism: str = "ideal",
                   total_speed: bool = False) -> dict:
    """Harmonics of the run model's regressors over one period of the nominal motion.

    Parameters
    ----------
    kind : {"pure_sway", "pure_yaw", "yaw_drift"}
    U : float
        Carriage speed, m/s.
    omega : float
        PMM frequency, rad/s.
    amplitude : float
        y0a (m, pure sway) or psia (deg, yaw kinds).
    drift : float
        deg (yaw with drift).
    L : float
        Reference length, m.
    n_harmonics : int
        Harmonics K of the design rows.
    yaw_mechanism : {"ideal", "tangent"}
        Ideal sinusoidal yaw or a real drive psi = atan(dy0/dt / U)
        (:func:`pmmkit.captive.kinematics.nominal_motion`).
    total_speed : bool
        Regressors of the total-speed normalisation (each times (V/U)^k,
        :mod:`pmmkit.derivatives.total_speed`); the dict then also holds ``"speed_ratio"``:
        (min, max) of V/U over the period and ``"v_over_V"``: the mean of v/V.

    Returns
    -------
    dict
        Channel X, Y, N -> (run-coefficient names, Phi of shape (1 + 2K, p)): Phi[k, j] is
        harmonic k (mean, cos1, sin1, ...) of regressor j (prime states, theta = w t).
    """
    theta, project = _period_projector(n_harmonics)
    motion = nominal_motion(kind, theta / omega, U=U, drift=drift, amplitude=amplitude,
                            omega=omega, yaw_mechanism=yaw_mechanism)
    if not total_speed:
        return _design_from_states(kind, motion.prime(L, U), project)
    speed = speed_ratio(motion, U)
    out = _design_from_states(kind, motion.prime(L, U), project, speed=speed)
    out["speed_ratio"] = (float(speed.min()), float(speed.max()))
    out["v_over_V"] = float(np.mean(motion.v / (U * speed)))
    return out


def _design_map(Phi: np.ndarray, rows, cols, width: int, what: str) -> np.ndarray:
    """Least-squares map (len(cols), width) from harmonic vectors to the coefficients ``cols``
    fitted to the harmonic ``rows`` of Phi (weight 2 on the mean, 1 on each cos/sin: their
    inverse variances for white residuals)."""
    rows = list(rows)
    A = Phi[np.ix_(rows, list(cols))]
    sw = np.where(np.asarray(rows) == 0, math.sqrt(2.0), 1.0)
    As = A * sw[:, None]
    d = np.linalg.norm(As, axis=0)
    sv = np.linalg.svd(As / np.where(d > 0, d, 1.0), compute_uv=False) if As.size else [0.0]
    if np.any(d == 0) or not sv[-1] > sv[0] / HARMONIC_LS_COND_LIMIT:
        raise InputError(f"{what}: the harmonics of the motion do not separate the terms of "
                         "the run model")
    P = np.linalg.pinv(As / d) / d[:, None]
    M = np.zeros((len(cols), width))
    M[:, rows] = P * sw[None, :]
    return M


def _n_harm(est) -> int:
    return sum(1 for n in est.names if n.startswith("cos") and n[3:].isdigit())


def harmonic_ls_run_coefficients(kind: str, harmonics, design: dict, q: float, L: float,
                                 what: str = "") -> dict:
    """Run coefficients (prime) solving h = Phi theta by least squares, covariance propagated.

    Parameters
    ----------
    kind : {"pure_sway", "pure_yaw", "yaw_drift"}
    harmonics : mapping of str to CoefficientEstimate
        Per channel X, Y, N: ``mean, cos1, sin1, ...`` (SI with q, L; prime with q = L = 1).
    design : dict
        From :func:`nominal_design` (K at least that of every channel).
    q, L : float
        Force denominator (N) and moment arm (m) as in :func:`fourier_run_coefficients`.
    what : str
        Prefix for error messages.

    Returns
    -------
    dict of str to CoefficientEstimate
        Per channel, the run coefficients of :func:`fourier_run_coefficients`.
    """
    out = {}
    maps: dict = {}  # (N shares the Phi of Y: its map is computed once)
    for ch in ("X", "Y", "N"):
        h = harmonics[ch]
        names, Phi = design[ch]
        key = (id(Phi), len(names), _n_harm(h), len(h.names))
        if kind == "pure_sway" and ch == "X" and _n_harm(h) < 4:
            names, Phi = names[:2], Phi[:, :2]  # Xvvvv needs the 4th harmonic
            key = None
        m = 1 + 2 * _n_harm(h)
        M = maps.get(key) if key is not None else None
        if M is None:
            M = _design_map(Phi[:m], range(m), range(len(names)), len(h.names), f"{what}{ch}")
            if key is not None:
                maps[key] = M
        out[ch] = h.derive(M / (q * (L if ch == "N" else 1.0)), names)
    return out


def first_harmonic_estimates(kind: str, harmonics, design: dict, q: float, L: float,
                             what: str = "") -> tuple[dict, dict]:
    """The linear run coefficients of Y and N from the first harmonic alone.

    Least squares of the linear regressors (v', vdot' or r', rdot') on the cos1, sin1 of the
    force, without the cubic: for sinusoidal motion Fv = -a1/va, Fvdot = b1/(va w') (sway),
    Fr = b1/ra, Frdot = a1/(ra w') (yaw). The cubic then enters as
    ``first-harmonic linear = linear + share * cubic`` with share = 3/4 va'^2 (3/4 ra'^2) for a
    sinusoid (cos^3 = (3 cos + cos 3x)/4, sin^3 = (3 sin - sin 3x)/4), the share computed
    from the motion otherwise.

    Returns
    -------
    estimates : dict of str to CoefficientEstimate
        Channel -> (linear, rate) estimates, prime, covariance propagated.
    share : dict of str to dict
        Channel -> {linear name: share, rate name: share}.
    """
    est, share = {}, {}
    maps: dict = {}  # (N shares the Phi of Y: its map is computed once)
    for ch in ("Y", "N"):
        h = harmonics[ch]
        names, Phi = design[ch]
        lin, rate, cub = _linear_terms(kind, ch)
        cols = [names.index(lin), names.index(rate)]
        key = (id(Phi), tuple(cols), len(h.names))
        if key not in maps:
            maps[key] = _design_map(Phi, [1, 2], cols, len(h.names), f"{what}{ch}")
        M = maps[key]
        B = M[:, :Phi.shape[0]] @ Phi[:, names.index(cub)]
        est[ch] = h.derive(M / (q * (L if ch == "N" else 1.0)), [lin, rate])
        share[ch] = {lin: float(B[0]), rate: float(B[1])}
    return est, share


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
    amp, states = _pmm_states(prep, win, G_h, H, w)
    # measured or non-sinusoidal nominal motion: fit the model to the actual kinematics
    use_td = method == "time_domain" or (method == "auto" and not prep.sinusoidal)
    coefs, fits = {}, {}
    fourier, fourier_notes = fourier_run_coefficients(kind, harm, amp, states["omega_prime"],
                                                      prep.q, prep.L)
    for ch in ("X", "Y", "N"):
        coefs[ch], fits[ch] = fourier[ch], harm[ch]
    td_fit = None
    products: dict = {}  # the run model's columns on this run's states, computed once
    if use_td:
        td_fit = _TimeDomainFit(prep, win, H, w, pre, products)
        td_coefs, td_fits = td_fit()
        coefs.update(td_coefs)
        fits.update(td_fits)
    else:
        notes += fourier_notes
    # the linear terms from the first harmonic alone and the cubic's share in them, from the
    # harmonics of the actual regressors (measured or nominal motion) over the window
    project = _projector(prep, win, G_h, H, w, _n_harm(harm["Y"]))
    speed = speed_ratio(prep.motion, prep.U)
    # V/U constant over the run (nominal yaw: 1): the total-speed design of a Fourier run is
    # this one with each column times (V/U)^k, so X is projected here too
    steady = float(np.min(speed)) == float(np.max(speed))
    design = _design_from_states(kind, prep.motion.prime(prep.L, prep.U), project,
                                 with_x=steady and not use_td, cache=products)
    first, share = first_harmonic_estimates(kind, harm, design, prep.q, prep.L, f"{pre}: ")
    result = RunResult(label=prep.label, kind=kind, U=prep.U, omega=prep.omega,
                       method="time_domain" if use_td else "fourier", window=prep.window,
                       n_periods=prep.n_cycles, states=states, coefficients=coefs, fits=fits,
                       harmonics=harm, motion_source=prep.motion.source, L=prep.L,
                       notes=notes, first_harmonic=first, cubic_share=share)
    try:
        result.total_speed = _total_speed_run(prep, result, td_fit, project, products, speed,
                                              design if steady else None)
    except InputError as exc:  # (the carriage estimates stand; the kind says why it has none)
        result.notes.append(f"total-speed normalisation not estimated: {exc.reason}")
    return result


def _pmm_states(prep: PreparedRun, win: Window, G_h, H, w) -> tuple[float, dict]:
    """The prime amplitude (va' or ra') of the run, nominal or of the measured motion, and
    the run's states: mean v', r', the amplitude and the prime frequency omega'."""
    kind, mo = prep.kind, prep.motion
    wp = prep.omega * prep.L / prep.U
    amp = nominal_amplitude_prime(kind, prep.amplitude, prep.omega, prep.U, prep.L)
    sig = "v" if kind == "pure_sway" else "r"
    if mo.source == "measured":
        # first harmonic of the measured v' (or r'): least squares on mean + harmonics 1..3 of
        # the harmonic fit's own regressors, Gram and weights (= harmonic_coefficients)
        c = _harmonic_projection(G_h, H, w, mo.prime(prep.L, prep.U)[sig][win.slice(prep.t)], 3)
        amp = math.hypot(c[1], c[2])
    # mean v' is v0' = -sin(beta) for nominal yaw with drift, the measured mean otherwise
    pr = mo.prime(prep.L, prep.U)  # (v/U and r L/U, computed once per run)
    states = {"v": float(np.mean(pr["v"])), "r": float(np.mean(pr["r"])),
              ("va" if sig == "v" else "ra"): amp, "omega_prime": wp}
    return amp, states


class _TimeDomainFit:
    """The force model fitted to the run's actual motion, with the wave sinusoids: called
    with a speed ratio V/U (total-speed columns) or None (carriage), gives per channel the
    run coefficients and the fit."""

    def __init__(self, prep: PreparedRun, win: Window, H, w, pre: str,
                 cache: dict | None = None):
        self.prep, self.pre = prep, pre
        self.cache = {} if cache is None else cache  # (the run model's products)
        # the wave sinusoids are the last rows of the harmonic regressors
        self.n_wave = 2 * len(prep.extra)
        if H.shape[1] == prep.t.size:
            self.wave_rows = H[H.shape[0] - self.n_wave:]
        else:  # (the window holds every prepared sample, but be safe)
            self.wave_rows = [f(W * prep.t) for W in prep.extra.values()
                              for f in (np.cos, np.sin)]
        self.wave_names = [n for lab in prep.extra for n in (f"{lab}_cos", f"{lab}_sin")]
        # the harmonic fit's trapezoid weights, when it had the same samples and window
        same = H.shape[1] == prep.t.size and (win.t_a, win.t_b) == tuple(prep.window)
        self.weights = w if same else None
        self.Fprime = prep.prime_forces()

    def __call__(self, speed=None, what=""):
        """Per channel (run coefficients, fit) of the force model on the motion."""
        prep, n_wave = self.prep, self.n_wave
        coefs, fits = {}, {}
        # Y and N share the force model's regressors: one fit of both channels
        for chs in (("X",), ("Y", "N")):
            names, cols = _carriage_design(prep.kind, chs[0], prep.motion.prime(prep.L, prep.U),
                                           self.cache)
            p = len(cols) + n_wave
            rows = np.empty((p + len(chs), prep.t.size))
            powers: dict = {0: None}
            for i, (n, col) in enumerate(zip(names, cols)):
                # the total-speed columns (scale_columns) written in place
                k = speed_exponent(n) if speed is not None else 0
                if k == 0:
                    rows[i] = col
                    continue
                if k not in powers:
                    powers[k] = speed ** k
                np.multiply(col, powers[k], out=rows[i])
            rows[len(cols):p] = self.wave_rows
            for i, ch in enumerate(chs):
                rows[p + i] = self.Fprime[ch]
            tds = fit_rows(prep.t, rows, p, names + self.wave_names, window=prep.window,
                           cycle_edges=prep.edges, channels=chs, weights=self.weights,
                           what=f"{self.pre}: time-domain fit of {' and '.join(chs)}{what}",
                           overwrite_channels=True)
            for ch, fit in zip(chs, tds):
                if ch != chs[0]:
                    fit = _renamed(fit, chs[0], ch)
                    names_ch = [_rename(n, chs[0], ch) for n in names]
                else:
                    names_ch = names
                coefs[ch], fits[ch] = fit.select(names_ch), fit
        return coefs, fits


#: Samples per block of the projections of regressors on the harmonics.
_PROJECTION_BLOCK = 4096


def _projector(prep: PreparedRun, win: Window, G_h, H, w, K: int):
    """y (on the prepared samples) -> its least-squares mean and harmonics 1..K over the
    window, on the harmonic fit's own regressors when it had the window's samples."""
    sl = win.slice(prep.t)
    if H.shape[1] == prep.t[sl].size:
        def project(y):
            return _harmonic_projection(G_h, H, w, np.broadcast_to(y, prep.t.shape)[sl], K)

        def many(terms, speed=None):
            # columns c (V/U)^k of (c, k) in ``terms``: the weights times (V/U)^k once per k
            p = 1 + 2 * K
            n = H.shape[1]
            cols = [np.broadcast_to(c, prep.t.shape)[sl] for c, _ in terms]
            ks = sorted({k for _, k in terms} - {0})
            sp = speed[sl] if ks else None
            # by blocks of samples in small buffers that stay in cache (a full-length array
            # per column costs more in fresh pages than in arithmetic)
            b = _PROJECTION_BLOCK
            W = np.empty((len(terms), b))
            wk = {k: np.empty(b) for k in ks}
            rhs = np.zeros((p, len(terms)))
            for a in range(0, n, b):
                e = min(a + b, n)
                m = e - a
                wk[0] = w[a:e]
                for k in ks:
                    np.multiply(sp[a:e] ** k, w[a:e], out=wk[k][:m])
                for i, (c, (_, k)) in enumerate(zip(cols, terms)):
                    np.multiply(c[a:e], wk[k][:m], out=W[i, :m])
                rhs += H[:p, a:e] @ W[:, :m].T

            def design():
                sw = np.sqrt(w)
                cols = [np.broadcast_to(c, prep.t.shape)[sl] * (1.0 if k == 0 else
                                                                 speed[sl] ** k)
                        for c, k in terms]
                return (H[:p] * sw).T, np.column_stack(cols) * sw[:, None]

            coef = _solve_gram(G_h[:p, :p], rhs, design)[0]
            if coef is None:
                raise InputError("the motion cannot be represented by harmonics over the "
                                 "window")
            return coef

        project.many = many
        return project
    # (the window holds every prepared sample, but be safe)
    def project(y):
        c = harmonic_coefficients(prep.t, np.broadcast_to(y, prep.t.shape), prep.omega, K,
                                  prep.t0, win)
        return np.array([c[n] for n in harmonic_names(K)])
    return project


def _total_speed_run(prep: PreparedRun, res: RunResult, td_fit, project,
                     products: dict | None = None, speed: np.ndarray | None = None,
                     design: dict | None = None) -> RunResult:
    """The run's coefficients in the total-speed normalisation (:mod:`.total_speed`).

    The same fits as the carriage ones with every regressor times (V/U)^k, V/U from the u, v
    of the run's motion (measured or nominal): the time-domain fit (``td_fit``), or for a
    Fourier run the harmonic-domain least squares h = Phi theta with Phi the harmonics of
    those regressors over the window (``project``); the first-harmonic linear terms and the
    cubic's share in them likewise. ``speed``: V/U of the samples when known; ``design``:
    the carriage design (:func:`_design_from_states`) when V/U is the same on every sample,
    whose columns times (V/U)^k are then the total-speed design.
    """
    kind, mo = prep.kind, prep.motion
    if speed is None:
        speed = speed_ratio(mo, prep.U)
    states = mo.prime(prep.L, prep.U)
    what = f"run {prep.label!r} ({kind}), total-speed normalisation: "
    scaled = None
    if design is not None and (td_fit is not None or "X" in design):
        c = float(speed[0])  # (the projection is linear: each column's harmonics times c^k)
        scaled = {ch: (names, Phi * np.array([c ** speed_exponent(n) for n in names]))
                  for ch, (names, Phi) in design.items() if ch != "N"}
        scaled["N"] = (design["N"][0], scaled["Y"][1])
    if td_fit is not None:
        coefs, fits = td_fit(speed, " (total-speed normalisation)")
        design = scaled or _design_from_states(kind, states, project, with_x=False,
                                               speed=speed, cache=products)
    else:  # (its Y and N design serves the first-harmonic estimates too)
        design = scaled or _design_from_states(kind, states, project, speed=speed,
                                               cache=products)
        coefs = harmonic_ls_run_coefficients(kind, res.harmonics, design, prep.q, prep.L, what)
        fits = dict(res.harmonics)
    first, share = first_harmonic_estimates(kind, res.harmonics, design, prep.q, prep.L, what)
    st = dict(res.states)
    # v0 of yaw with drift as the model's v/V (on a tangent drive v/U is not constant)
    vV = prep.U * speed
    st["v"] = float(np.mean(np.divide(mo.v, vV, out=vV)))
    lo, hi = float(np.min(speed)), float(np.max(speed))
    return RunResult(label=res.label, kind=kind, U=res.U, omega=res.omega,
                     method=("time_domain" if td_fit is not None else "harmonic_ls"),
                     window=res.window, n_periods=res.n_periods, states=st, coefficients=coefs,
                     fits=fits, harmonics=res.harmonics, motion_source=res.motion_source,
                     L=res.L, notes=[f"{TOTAL_SPEED_METHOD}: V/U = {lo:.6g} .. {hi:.6g} "
                                     "over the window"],
                     first_harmonic=first, cubic_share=share, speed_ratio=(lo, hi))


def _harmonic_projection(G: np.ndarray, H: np.ndarray, w: np.ndarray, y: np.ndarray,
                         n_harm: int) -> np.ndarray:
    """Least-squares mean, cos1, sin1, ..., cos_n, sin_n of y on the first 1 + 2 n rows of the
    harmonic regressors H, with their weighted Gram G and weights w (as
    :func:`pmmkit.fitting.harmonics.harmonic_coefficients`)."""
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


def _collect(results, channel, name, first: bool = False):
    vals = [(r.first_harmonic if first else r.coefficients)[channel] for r in results]
    y = [v[name] for v in vals]
    se = [v.error(name) for v in vals]
    dof = [float(v.dof[v.names.index(name)]) for v in vals]
    return y, se, dof


def run_key(result: RunResult, channel: str, name: str, first: bool = False) -> tuple:
    """The run-level coordinate of a run coefficient, for the joint covariance
    (:mod:`pmmkit.derivatives.covariance`): (run label, normalisation, channel, name), the
    normalisation ``carriage`` or ``total`` (a total-speed result), ``/first`` appended for the
    first-harmonic estimates."""
    ns = "total" if result.speed_ratio is not None else "carriage"
    return (result.label, ns + ("/first" if first else ""), channel, name)


def _keys(results, channel, name, first: bool = False) -> list[tuple]:
    return [run_key(r, channel, name, first) for r in results]


def _amplitudes(results) -> np.ndarray:
    """Prime amplitude va' (pure sway) or ra' (yaw kinds) of each run."""
    return np.array([r.states.get("va", r.states.get("ra", math.nan)) for r in results],
                    dtype=float)


def combine_on_amplitude(y, se, dof, labels, amplitude, power: int, name: str, *,
                         source: str, method: str, columns=None, hints=None, notes=(),
                         keys=None):
    """Combine per-run estimates c_i = h_i / a_i^p across runs by regressing the harmonic.

    The regression of h_i = c_i a_i^p on a_i^p (times each column, e.g. v0' for Fvrr over
    yaw-with-drift runs) by weighted least squares: weights 1/se(h_i)^2 = 1/(se(c_i) a_i^p)^2
    when the runs have standard errors (then the same as the inverse-variance mean of c_i),
    equal weights on the harmonic scale when they do not. A mean of the ratios c_i instead
    would weight the smallest amplitude, whose c_i carries the largest error, as much as the
    others. SE: the larger of the propagated one and the scatter of the runs
    (:func:`pmmkit.derivatives.regression.regress_runs`).

    Parameters
    ----------
    y, se, dof : sequence of float
        Per-run c_i (prime), standard errors (nan: unknown) and degrees of freedom.
    labels : sequence of str
    amplitude : sequence of float
        Prime amplitudes a_i (va' or ra').
    power : int
        p of c_i = h_i / a_i^p (:func:`amplitude_power`).
    name : str
        Derivative name (the single term when ``columns`` is None).
    source, method : str
    columns : sequence of (name, ndarray), optional
        Cross-run regressors of c_i (default: a constant).
    hints : dict, optional
    notes : sequence of str
    keys : sequence, optional
        Run-level coordinates of the c_i (:func:`run_key`), for the joint covariance.

    Returns
    -------
    derivatives : list of Derivative
    refused : list of Refusal
    """
    s = np.asarray(amplitude, dtype=float) ** power
    required = ()
    if columns is None:
        columns, required = [(name, np.ones(s.size))], (name,)
    cols = [(n, np.asarray(c, dtype=float) * s) for n, c in columns]
    return regress_runs(np.asarray(y, dtype=float) * s, np.asarray(se, dtype=float) * s, dof,
                        labels, cols, source=source, method=method, weighted=True,
                        hints=hints, required=required, notes=notes, keys=keys,
                        key_scale=s)


def _combine_term(results, channel: str, name: str, *, source: str, out_name: str | None = None,
                  first: bool = False, notes=()) -> Derivative:
    """One run coefficient combined across runs: on the amplitude (p >= 2) or as the
    inverse-variance weighted mean (p <= 1)."""
    y, se, dof = _collect(results, channel, name, first)
    keys = _keys(results, channel, name, first)
    labels = [r.label for r in results]
    out_name = out_name or name
    p = amplitude_power(name)
    what = f"{_method_text(results)} per run{' (first harmonic alone)' if first else ''}"
    if p >= 2:
        method = (f"{what}, weighted least squares of the harmonic c a^{p} on a^{p} over runs "
                  "(a the prime amplitude)")
        return combine_on_amplitude(y, se, dof, labels, _amplitudes(results), p, out_name,
                                    source=source, method=method, notes=notes,
                                    keys=keys)[0][0]
    return weighted_mean(y, se, dof, labels, out_name, source=source,
                         method=f"{what}, inverse-variance weighted mean over runs", notes=notes,
                         keys=keys)


def _significance(ders) -> list[Derivative]:
    """Add the note :data:`SPANS_ZERO` to every derivative whose 95 % CI contains zero."""
    out = []
    for d in ders:
        lo, hi = d.conf_int()
        if math.isfinite(lo) and math.isfinite(hi) and lo <= 0.0 <= hi \
                and SPANS_ZERO not in d.notes:
            d = dataclasses.replace(d, notes=tuple(d.notes) + (SPANS_ZERO,))
        out.append(d)
    return out


def _with_notes(ders, names, notes) -> list[Derivative]:
    return [dataclasses.replace(d, notes=tuple(d.notes) + tuple(notes)) if d.name in names
            else d for d in ders]


# -- the 3rd-harmonic decision -------------------------------------------------------------

def _distinct(a: np.ndarray) -> np.ndarray:
    a = a[np.isfinite(a)]
    if not a.size:
        return a
    return np.unique(np.round(a / np.max(np.abs(a)), 6)) * np.max(np.abs(a))


def _wls(y, se, dof, X: np.ndarray, amplitude: np.ndarray):
    """Weighted least squares of run values y on X: (params, SE, dof, how) or None.

    Weights 1/se^2 when every run has a standard error, else equal weights on the harmonic
    scale (y a: weights a^2); each SE the larger of the propagated one and the scatter about
    the fit (scatter only without standard errors). None when the fit is not identified (or,
    without standard errors, has no residual degree of freedom). Also returns the map G
    (params = G y) and the fit's covariance (propagated, or the scatter's).
    """
    y = np.asarray(y, dtype=float)
    s = np.asarray(se, dtype=float)
    n, p = X.shape
    known = bool(np.all(np.isfinite(s) & (s > 0)))
    if n < p or (not known and n <= p):
        return None
    wts = 1.0 / s ** 2 if known else amplitude ** 2
    sw = np.sqrt(wts / wts.max())
    Xs = X * sw[:, None]
    norms = np.linalg.norm(Xs, axis=0)
    if np.any(norms == 0):
        return None
    sv = np.linalg.svd(Xs / norms, compute_uv=False)
    if not sv[-1] > sv[0] / CROSS_RUN_COND_LIMIT:
        return None
    XtW = X.T * wts
    A = XtW @ X
    G = np.linalg.solve(A, XtW)
    params = G @ y
    se_sc = np.full(p, math.nan)
    if n > p:
        e = y - X @ params
        scale = float(np.sum(wts * e * e)) / (n - p)
        se_sc = np.sqrt(np.clip(scale * np.diag(np.linalg.inv(A)), 0.0, None))
    if not known:
        cov = (scale * np.linalg.inv(A)) if n > p else np.full((p, p), math.nan)
        return (params, se_sc, np.full(p, float(n - p)), ["scatter of the runs about the fit"] * p,
                G, cov)
    g2s2 = G ** 2 * s ** 2
    se_prop = np.sqrt(g2s2.sum(axis=1))
    nu = np.asarray(dof, dtype=float)
    use_sc = np.isfinite(se_sc) & (se_sc > se_prop)
    out_se = np.where(use_sc, se_sc, se_prop)
    out_dof = np.array([float(n - p) if u else _welch(g2s2[k], nu) for k, u in enumerate(use_sc)])
    how = ["scatter of the runs about the fit" if u else "run standard errors propagated"
           for u in use_sc]
    return params, out_se, out_dof, how, G, (G * s ** 2) @ G.T


def _first_harmonic_fit(results, kind: str, ch: str) -> dict | None:
    """The first-harmonic linear estimates L1 across runs: L1 = F1 (+ Fvvr v0'^2 over
    yaw-with-drift runs at >= 2 |drift|) + share F3, by :func:`_wls`; None when not identified
    (one amplitude, or no standard errors and no more runs than terms)."""
    lin, _, cub = _linear_terms(kind, ch)
    if not all(ch in r.first_harmonic for r in results):
        return None
    y, se, dof = _collect(results, ch, lin, first=True)
    share = np.array([r.cubic_share[ch][lin] for r in results])
    names, cols = [lin.replace("_", "")], [np.ones(len(results))]
    if kind == "yaw_drift":
        v0 = np.array([r.states["v"] for r in results])
        if _distinct(np.abs(v0)).size >= 2:
            names.append(f"{ch}vvr")
            cols.append(v0 ** 2)
    names.append(cub.replace("_", ""))
    cols.append(share)
    fit = _wls(y, se, dof, np.column_stack(cols), _amplitudes(results))
    if fit is None:
        return None
    params, e, d, how, G, cov = fit
    return {"names": names, "value": params, "std_error": e, "dof": d, "how": how,
            "L1": np.asarray(y, dtype=float), "share": share,
            "links": fit_links(cov, e, G, _keys(results, ch, lin, first=True), source=kind)}


def _consistency(results, kind: str, ch: str, a: np.ndarray) -> dict:
    """The cubic implied by the first harmonic's change with amplitude against the cubic from
    the 3rd harmonic, for one channel (a t test of the difference with both SEs)."""
    lin, _, cub = _linear_terms(kind, ch)
    name = cub.replace("_", "")
    out: dict = {"term": name, "linear": lin.replace("_", "")}
    fit = _first_harmonic_fit(results, kind, ch)
    k1 = None if fit is None else (fit["value"][-1], fit["std_error"][-1], fit["dof"][-1])
    try:
        d3 = _combine_term(results, ch, cub, source=kind, out_name=name)
    except InputError:
        d3 = None
    if d3 is not None:
        out["from_3rd_harmonic"] = {"value": d3.value, "std_error": d3.std_error}
    if k1 is not None:
        out["from_first_harmonic"] = {"value": k1[0], "std_error": k1[1]}
    if k1 is None or d3 is None or not (math.isfinite(k1[1]) and math.isfinite(d3.std_error)):
        out["untestable"] = ("no standard errors and too few runs for a scatter"
                             if k1 is None or not math.isfinite(k1[1]) else
                             "the cubic from the 3rd harmonic has no standard error")
        return out
    diff = k1[0] - d3.value
    sd = math.hypot(k1[1], d3.std_error)
    dofs = [x if math.isfinite(x) and x > 0 else math.inf for x in (k1[2], d3.dof)]
    den = sum(v ** 4 / f for v, f in zip((k1[1], d3.std_error), dofs) if math.isfinite(f))
    dof_t = sd ** 4 / den if den > 0 else math.inf
    tval = diff / sd if sd > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
    pval = float(2.0 * (stats.t.sf(abs(tval), dof_t) if math.isfinite(dof_t)
                        else stats.norm.sf(abs(tval))))
    # noise-free data: agreement to rounding of the first-harmonic share counts as consistent
    rounding = (abs(diff) * float(np.max(np.abs(fit["share"])))
                <= 1e-9 * float(np.max(np.abs(fit["L1"]))))
    out.update(difference=diff, t=tval, dof=dof_t if math.isfinite(dof_t) else None,
               p_value=pval, consistent=bool(rounding or pval >= THIRD_HARMONIC_ALPHA / 2))
    return out


def _fmt(est: dict | None) -> str:
    """``value +- standard error`` of an estimate dict, ``-`` for none."""
    if not est:
        return "-"
    return f"{fmt(est['value'], 4)} +- {fmt(est['std_error'], 2)}"


def third_harmonic_decision(results, kind: str, mode: str = "auto", *,
                            follow: dict | None = None) -> dict:
    """Whether the 3rd harmonic of Y and N is a cubic force, for the runs of one PMM kind.

    With the cubic F3 (Fvvv or Frrr) the first harmonic gives the linear term L1 = F1 +
    share F3, share = 3/4 a'^2 for sinusoidal motion (pure sway: -a1/va = Fv + 3/4 Fvvv va^2;
    yaw: b1/ra = Fr + 3/4 Frrr ra^2, the same sign in both), and the 3rd harmonic gives
    F3 = -4 a3/va^3 (-4 b3/ra^3). So across amplitudes the slope of L1 on the share must be
    the cubic of the 3rd harmonic. ``auto`` compares the two (weighted regressions across runs,
    SE the larger of propagated and scatter; t test of the difference with both SEs at 5 %,
    Bonferroni over Y and N); consistent -> the textbook correction (``on``), inconsistent ->
    the first-harmonic linear terms, cubic refused (``off``).

    Parameters
    ----------
    results : list of RunResult
        Runs of one kind (with ``first_harmonic`` and ``cubic_share``).
    kind : {"pure_sway", "pure_yaw", "yaw_drift"}
    mode : {"auto", "on", "off"}
    follow : dict, optional
        The pure-yaw decision of the same campaign, followed by yaw with drift at a single
        amplitude.

    Returns
    -------
    dict
        ``mode``, ``decision`` ("on" | "off"), ``tested``, ``reason`` (text), ``amplitudes``
        (distinct prime amplitudes), ``channels`` (per channel the two cubic estimates, t,
        dof, p value, consistent), ``followed`` (the kind whose decision was used, if any).
    """
    if mode not in THIRD_HARMONIC_MODES:
        raise InputError(f"third_harmonic must be one of {', '.join(THIRD_HARMONIC_MODES)}, "
                         f"got {mode!r}")
    a = _amplitudes(results)
    amp = "va'" if kind == "pure_sway" else "ra'"
    distinct = _distinct(a)
    amps = ", ".join(f"{x:.3g}" for x in distinct)
    info = {"mode": mode, "decision": "on", "tested": False, "amplitudes": distinct.tolist(),
            "channels": {}, "followed": None}
    lin = {"pure_sway": "Fv = -(a1 - 3 a3)/va", "pure_yaw": "Fr = (b1 + 3 b3)/ra",
           "yaw_drift": "F_r = (b1 + 3 b3)/ra"}[kind]
    if mode == "on":
        info["reason"] = (f"third_harmonic = 'on': linear terms corrected by the 3rd harmonic "
                          f"({lin}), cubic terms from the 3rd harmonic")
        return info
    if mode == "off":
        info["decision"] = "off"
        info["reason"] = ("third_harmonic = 'off': linear terms from the first harmonic alone "
                          "(its zero-amplitude value when the runs have several amplitudes); "
                          "the cubic term is not estimated (third_harmonic = 'auto' or 'on' "
                          "estimates it from the 3rd harmonic)")
        return info
    if distinct.size < 2:
        if follow is not None and follow.get("tested"):
            info.update(decision=follow["decision"], followed="pure_yaw", tested=False,
                        reason=f"one amplitude ({amp} = {amps}) cannot test the 3rd harmonic: "
                               "the decision of the pure yaw runs (same drive) is followed: "
                               + follow["reason"])
            return info
        info["reason"] = (f"3rd-harmonic correction applied without a test: fewer than 2 "
                          f"distinct amplitudes ({amp} = {amps})"
                          + ("; the pure yaw runs could not test it either"
                             if follow is not None else ""))
        return info
    for ch in ("Y", "N"):
        info["channels"][ch] = _consistency(results, kind, ch, a)
    chans = info["channels"]
    tested = {ch: c for ch, c in chans.items() if "untestable" not in c}
    if not tested:
        why = "; ".join(f"{ch}: {c['untestable']}" for ch, c in chans.items())
        info["reason"] = f"3rd-harmonic correction applied without a test ({why})"
        return info
    info["tested"] = True

    def numbers(ch, c):
        return (f"{ch}: from the 3rd harmonic {c['term']} = {_fmt(c.get('from_3rd_harmonic'))}, "
                f"from the change of the first-harmonic {c['linear']} with amplitude "
                f"{c['term']} = {_fmt(c.get('from_first_harmonic'))} (t = {c['t']:.3g}, "
                f"p = {c['p_value']:.2g})")

    text = "; ".join(numbers(ch, c) for ch, c in tested.items())
    bad = [ch for ch, c in tested.items() if not c["consistent"]]
    if not bad:
        info["reason"] = (f"the 3rd harmonic is consistent with the amplitude dependence of the "
                          f"first harmonic over {amp} = {amps} ({text}): 3rd-harmonic "
                          "correction applied")
        return info
    motion = "v'(t)" if kind == "pure_sway" else "r'(t)"
    settle = ("measured motion channels (y, psi or u, v, r)"
              + (", yaw_mechanism = \"tangent\" for a drive that keeps the velocity along its "
                 "path" if kind != "pure_sway" else "")
              + " or more amplitudes would settle it")
    info["decision"] = "off"
    info["reason"] = (f"the 3rd harmonic of {' and '.join(bad)} is not that of a cubic force "
                      f"({text}): it looks kinematic (the drive's {motion} has a 3rd harmonic) "
                      "or non-cubic, so the linear terms are taken from the first harmonic "
                      "alone (its zero-amplitude value) and the cubic is not estimated; "
                      f"{settle}")
    return info


def _decision_note(info: dict) -> str:
    if info["decision"] == "off":
        return f"from the first harmonic alone: {info['reason']}"
    return info["reason"]


ONE_AMPLITUDE = ("first harmonic at one amplitude: includes the cubic's share of it (3/4 F3 a'^2 "
                 "for a sinusoid), which runs at a second amplitude would remove")


def _fit_derivative(fit: dict, k: int, results, source: str, notes=()) -> Derivative:
    """Coefficient k of a :func:`_first_harmonic_fit` as a derivative."""
    terms = ", ".join(["1"] + (["v0'^2"] if len(fit["names"]) == 3 else []) + ["share"])
    return Derivative(name=fit["names"][k], value=float(fit["value"][k]),
                      std_error=float(fit["std_error"][k]), dof=float(fit["dof"][k]),
                      source=source, runs=tuple(r.label for r in results),
                      method=f"{_method_text(results)} per run, first harmonic alone; weighted "
                             f"least squares across runs on [{terms}] (share: the cubic's part "
                             "of the first harmonic, 3/4 a'^2 for a sinusoid), i.e. its "
                             f"zero-amplitude value; SE from {fit['how'][k]}",
                      notes=tuple(notes), **fit["links"][k])


# -- combination across runs ---------------------------------------------------------------

_PURE_TERMS = {
    "pure_sway": {"Y": ["Yv", "Yvdot", "Yvvv"], "N": ["Nv", "Nvdot", "Nvvv"],
                  "X": ["X0", "Xvv", "Xvvvv"]},
    "pure_yaw": {"Y": ["Yr", "Yrdot", "Yrrr"], "N": ["Nr", "Nrdot", "Nrrr"], "X": ["X0", "Xrr"]},
}


def _combine_pure(results, kind: str, third_harmonic: str):
    info = third_harmonic_decision(results, kind, third_harmonic)
    off = info["decision"] == "off"
    labels = tuple(r.label for r in results)
    ders, refused = [], []
    for ch, names in _PURE_TERMS[kind].items():
        lin, rate, cub = _linear_terms(kind, ch) if ch != "X" else ("", "", "")
        for name in names:
            have = [r for r in results if name in r.coefficients[ch].names]
            if not have:
                continue
            if name == cub and off:
                refused.append(Refusal(name, kind, info["reason"], labels))
                continue
            notes = (_decision_note(info),) if name in (lin, cub) else ()
            fit = _first_harmonic_fit(have, kind, ch) if off and name == lin else None
            if fit is not None:
                ders.append(_fit_derivative(fit, 0, have, kind, notes))
                continue
            if off and name == lin:
                notes += (ONE_AMPLITUDE,)
            ders.append(_combine_term(have, ch, name, source=kind,
                                      first=off and name in (lin, rate), notes=notes))
    return _significance(ders), refused, info


def combine_pure_sway(results: list[RunResult], *, third_harmonic: str = "auto"
                      ) -> DerivativeTable:
    """Yv, Yvdot, Yvvv, Nv, Nvdot, Nvvv, X0, Xvv (and Xvvvv) from pure sway runs.

    Linear terms: inverse-variance mean of the run values; Yvvv, Nvvv, Xvv, Xvvvv: regression
    of the harmonic on the power of the amplitude (:func:`combine_on_amplitude`).
    ``third_harmonic`` ("auto", "on", "off"): see :func:`third_harmonic_decision`.
    """
    ders, refused, info = _combine_pure(results, "pure_sway", third_harmonic)
    if not any("Xvvvv" in r.coefficients["X"].names for r in results):
        refused.append(Refusal("Xvvvv", "pure_sway", "needs the 4th harmonic of X "
                               "(n_harmonics >= 4; X_cos4, X_sin4 in a harmonics table) or "
                               "the time-domain method",
                               tuple(r.label for r in results)))
    return DerivativeTable(ders, refused, results, info={"third_harmonic": info})


def combine_pure_yaw(results: list[RunResult], *, third_harmonic: str = "auto"
                     ) -> DerivativeTable:
    """Yr, Yrdot, Yrrr, Nr, Nrdot, Nrrr, X0, Xrr from pure yaw runs (as
    :func:`combine_pure_sway`)."""
    ders, refused, info = _combine_pure(results, "pure_yaw", third_harmonic)
    return DerivativeTable(ders, refused, results, info={"third_harmonic": info})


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


@dataclasses.dataclass(frozen=True)
class _YawDriftRuns:
    """Yaw-with-drift runs and what every fit across them shares."""

    results: list
    labels: list
    v0: np.ndarray  # prime drift velocity v0' of each run
    mags: str  # the |drift| angles, for the hints
    both: bool  # runs at positive and negative drift
    symmetric: bool
    info: dict  # the 3rd-harmonic decision (:func:`third_harmonic_decision`)
    off: bool  # the cubic is not estimated


def combine_yaw_drift(results: list[RunResult], *, symmetric: bool = False,
                      preps: list[PreparedRun] | None = None, third_harmonic: str = "auto",
                      pure_yaw: dict | None = None, total_speed: bool = False
                      ) -> DerivativeTable:
    """Cross terms and yaw derivatives from yaw-with-drift runs at several drift angles.

    Fourier runs: Yr, Yvvr (F_r on [1, v0'^2]), Yvrr (F_rr on v0'), Yrrr, Yrdot (weighted
    means), Yv, Y0, Yvvv (F_0 on v0', like static drift; needs drift on both sides unless
    ``symmetric``), the same for N; Xvr (X_r on v0'), Xrr, X0, Xvv, Xvvvv.
    Time-domain runs (measured motion; ``preps`` given): the same derivatives from one joint
    least-squares fit of the force model to the actual v(t), r(t) of all runs
    (:mod:`pmmkit.derivatives.timedomain`), which stays exact when v(t) is not constant.
    Yvrr, Yrrr, Xrr: regressions of the harmonic on the amplitude's power
    (:func:`combine_on_amplitude`). ``third_harmonic``: :func:`third_harmonic_decision`; at a
    single amplitude the ``pure_yaw`` decision of the same campaign (its ``info``) is followed.
    ``total_speed``: the runs are total-speed results (``RunResult.total_speed``) and the joint
    fit takes the total-speed columns (:mod:`pmmkit.derivatives.total_speed`).
    """
    src = "yaw_drift"
    v0 = np.array([r.states["v"] for r in results])
    tol = 1e-9
    info = third_harmonic_decision(results, src, third_harmonic, follow=pure_yaw)
    runs = _YawDriftRuns(results, [r.label for r in results], v0, _magnitudes(v0),
                         bool(np.any(v0 > tol) and np.any(v0 < -tol)), symmetric, info,
                         info["decision"] == "off")
    if preps is not None and any(r.method == "time_domain" for r in results):
        ders, refused = _yaw_drift_time_domain(runs, preps, total_speed)
    else:
        ders, refused = _yaw_drift_fourier(runs, pure_yaw)
    ders = _with_notes(ders, ("Yr", "Nr", "Yrrr", "Nrrr"), (_decision_note(info),))
    return DerivativeTable(_significance(ders), refused, results,
                           info={"third_harmonic": info})


def _yaw_drift_time_domain(runs: _YawDriftRuns, preps, total_speed: bool):
    """Derivatives and refusals of the joint time-domain fit of the yaw-drift runs."""
    src, labels, v0, off = "yaw_drift", runs.labels, runs.v0, runs.off
    both, symmetric = runs.both, runs.symmetric
    tol = 1e-9
    ders, refused = [], []
    method = "time_domain: joint least squares of the force model over the runs"
    for F in ("Y", "N", "X"):
        cubic = off and F != "X"
        d, rf = joint_fit(preps, F, source=src, method=method, odd_static=both or symmetric,
                          symmetric=symmetric, hints=_yaw_drift_hints(F, runs.mags),
                          exclude=(f"{F}rrr",) if cubic else (),
                          total_speed=total_speed)
        if cubic:  # (a zero-amplitude value needs the per-run first harmonics)
            d = _with_notes(d, (f"{F}r",), (f"fitted without {F}rrr: includes the cubic's "
                                            "share of the first harmonic",))
        ders += d
        refused += rf
        if cubic:
            refused.append(Refusal(f"{F}rrr", src, runs.info["reason"], tuple(labels)))
        if F != "X" and not (both or symmetric):
            why = ("needs yaw-drift runs at non-zero drift" if not np.any(np.abs(v0) > tol)
                   else "drift angles all on one side: the static part needs runs at "
                        "positive and negative drift (or symmetric=True)")
            refused.append(Refusal(f"{F}v", src, why, tuple(labels)))
    return ders, refused


def _yaw_drift_fourier(runs: _YawDriftRuns, pure_yaw: dict | None):
    """Derivatives and refusals of the per-run harmonics regressed across the drift angles
    (the hints of every fit: :func:`_yaw_drift_hints`, the same as the joint fit's)."""
    src, results, labels, v0, off = "yaw_drift", runs.results, runs.labels, runs.v0, runs.off
    ders, refused = [], []
    method = f"{_method_text(results)} per run, weighted regression across drift angles"
    a = _amplitudes(results)
    for F in ("Y", "N"):
        hints = _yaw_drift_hints(F, runs.mags)
        d, rf = _yaw_drift_rate(runs, F, method, hints, pure_yaw)
        ders += d
        refused += rf
        y, se, dof = _collect(results, F, f"{F}_rr")
        d, rf = combine_on_amplitude(y, se, dof, labels, a, 2, f"{F}vrr", columns=[
            (f"{F}vrr", v0)], source=src, method=method + " (harmonic scale: F_rr ra'^2)",
            hints=hints, keys=_keys(results, F, f"{F}_rr"))
        ders += d
        refused += rf
        if off:
            refused.append(Refusal(f"{F}rrr", src, runs.info["reason"], tuple(labels)))
        else:
            ders.append(_combine_term(results, F, f"{F}_rrr", source=src, out_name=f"{F}rrr"))
        ders.append(_combine_term(results, F, f"{F}_rdot", source=src, out_name=f"{F}rdot",
                                  first=off))
        d, rf = _yaw_drift_static(runs, F, method, hints)
        ders += d
        refused += rf
    hints = _yaw_drift_hints("X", runs.mags)
    y, se, dof = _collect(results, "X", "X_r")
    d, rf = regress_runs(y, se, dof, labels, [("Xvr", v0)], source=src, method=method,
                         weighted=True, hints=hints, keys=_keys(results, "X", "X_r"))
    ders += d
    refused += rf
    ders.append(_combine_term(results, "X", "X_rr", source=src, out_name="Xrr"))
    y, se, dof = _collect(results, "X", "X_0")
    d, rf = regress_runs(y, se, dof, labels, [("X0", np.ones_like(v0)), ("Xvv", v0 ** 2),
                                              ("Xvvvv", v0 ** 4)],
                         source=src, method=method, weighted=True,
                         keys=_keys(results, "X", "X_0"), hints=hints)
    ders += d
    refused += rf
    return ders, refused


def _yaw_drift_rate(runs: _YawDriftRuns, F: str, method: str, hints: dict,
                    pure_yaw: dict | None):
    """Fr and Fvvr: the first harmonic F_r regressed on [1, v0'^2] (at several amplitudes
    with the cubic off, its zero-amplitude value)."""
    src, results, labels, v0, off, info = ("yaw_drift", runs.results, runs.labels, runs.v0,
                                           runs.off, runs.info)
    fit = _first_harmonic_fit(results, src, F) if off else None
    if fit is not None:  # several amplitudes: the zero-amplitude first harmonic
        ders = [_fit_derivative(fit, k, results, src) for k in range(len(fit["names"]) - 1)]
        refused = []
        if f"{F}vvr" not in fit["names"]:
            refused.append(Refusal(f"{F}vvr", src, hints[f"{F}vvr"], tuple(labels)))
        return ders, refused
    y, se, dof = _collect(results, F, f"{F}_r", first=off)
    extra = ()
    k1 = ((pure_yaw or {}).get("channels", {}).get(F, {}).get("from_first_harmonic")
          if off and info.get("followed") else None)
    if k1 is not None:
        # one amplitude: the cubic's share of the first harmonic removed with the cubic
        # that the pure yaw runs' first harmonic gives (the same Frrr)
        share = np.array([r.cubic_share[F][f"{F}_r"] for r in results])
        y = np.asarray(y) - share * k1["value"]
        se = np.hypot(np.asarray(se, dtype=float), share * k1["std_error"])
        extra = (f"the cubic's share of the first harmonic removed with {F}rrr = "
                 f"{_fmt(k1)} from the first harmonic of the pure yaw runs",)
    elif off:
        extra = (ONE_AMPLITUDE,)
    return regress_runs(y, se, dof, labels, [(f"{F}r", np.ones_like(v0)), (f"{F}vvr", v0 ** 2)],
                        source=src, method=method, weighted=True, notes=extra, hints=hints,
                        keys=_keys(results, F, f"{F}_r", first=off))


def _yaw_drift_static(runs: _YawDriftRuns, F: str, method: str, hints: dict):
    """Fv, F0, Fvvv: the mean F_0 regressed on v0' like static drift (drift on both sides,
    or a symmetric hull)."""
    src, results, labels, v0 = "yaw_drift", runs.results, runs.labels, runs.v0
    both, symmetric = runs.both, runs.symmetric
    y, se, dof = _collect(results, F, f"{F}_0")
    if both or symmetric:
        cols = [(f"{F}v", v0)] + ([(f"{F}0", np.ones_like(v0))] if both and not symmetric
                                  else []) + [(f"{F}vvv", v0 ** 3)]
        return regress_runs(y, se, dof, labels, cols, source=src, method=method,
                            weighted=True, keys=_keys(results, F, f"{F}_0"), hints=hints)
    if not np.any(np.abs(v0) > 1e-9):
        return [], [Refusal(f"{F}v", src, "needs yaw-drift runs at non-zero drift",
                            tuple(labels))]
    return [], [Refusal(f"{F}v", src, "drift angles all on one side: the mean of "
                        f"{F} at drift needs runs at positive and negative drift "
                        "(or symmetric=True)", tuple(labels))]
