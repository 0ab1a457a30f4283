"""Harmonic analysis of PMM records: mean + harmonics 1..n of the PMM frequency.

The model of a force channel over the analysis window is

    F(t) = c0 + sum_{k=1..n} [a_k cos(k w (t - t0)) + b_k sin(k w (t - t0))]
              + sum_j [c_j cos(W_j t) + s_j sin(W_j t)]

where w is the PMM circular frequency (rad/s), t0 the phase reference of the nominal motion (s)
and W_j optional extra frequencies fitted at the same time (in waves: the encounter frequency
and its harmonics, so that wave loads do not leak into the PMM harmonics).

The window is whole PMM periods: ``skip_periods`` (default 1) ramp-up periods are discarded from
the start of the record (or the window starts at ``t_start``), and any tail that is not a whole
period is dropped. The coefficients are weighted least-squares estimates with trapezoid weights,
valid for any (non-uniform) time steps; for uniform sampling over whole periods they equal the
trapezoid Fourier integrals ``a_k = 2/(nT) int F cos(k w (t - t0)) dt`` used by the seed S175
study, because the trapezoid rule is exact for the products of low harmonics on such a grid,
which makes the weighted normal equations diagonal.

Standard errors: per-cycle scatter and HAC, the larger used, or HAC when the residuals are white
and the per-cycle one is not significantly larger (:mod:`pmmkit.fitting.cyclefit`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from pmmkit.errors import InputError
from pmmkit.fitting._order import percentile_upper_bound
from pmmkit.fitting._rows import _MNK, matmul_cols, slice_grams_t
from pmmkit.fitting.cyclefit import LinearFit, _solve_gram, fit_rows, trapezoid_weights

__all__ = ["Window", "HarmonicFit", "analysis_window", "harmonic_design", "harmonic_rows",
           "harmonic_names",
           "fit_harmonics", "harmonic_coefficients", "harmonic_slice_grams", "DEFAULT_HARMONICS",
           "MIN_PERIODS"]

# Four harmonics by default: the 3rd carries the cubic terms (Yvvv, Yrrr), the 4th separates
# Xvvvv from Xvv in the X channel of pure sway; more cost nothing but a few parameters.
DEFAULT_HARMONICS = 4
# Fewer than two whole periods give no per-cycle scatter and no honest uncertainty.
MIN_PERIODS = 2
# Below this no fit can resolve a period at all (the fits ask for more: 2 per harmonic + 2);
# checked on the whole record before a window of billions of cycles is laid out.
MIN_SAMPLES_PER_PERIOD = 4


@dataclass(frozen=True)
class Window:
    """Analysis window of a PMM record.

    Attributes
    ----------
    t_a, t_b : float
        Start and end, s (t_b - t_a = n_periods * period).
    period : float
        PMM period 2 pi / omega, s.
    n_periods : int
        Whole periods in the window.
    """

    t_a: float
    t_b: float
    period: float
    n_periods: int

    @property
    def edges(self) -> np.ndarray:
        """Cycle boundaries t_a, t_a + T, ..., t_b (s)."""
        return self.t_a + self.period * np.arange(self.n_periods + 1)

    def mask(self, t: np.ndarray) -> np.ndarray:
        """Samples inside the window (with a tolerance of 1e-9 period at both ends)."""
        tol = 1e-9 * self.period
        return (t >= self.t_a - tol) & (t <= self.t_b + tol)

    def slice(self, t: np.ndarray) -> slice:
        """:meth:`mask` as a slice, for increasing ``t`` (no copy of the samples)."""
        tol = 1e-9 * self.period
        return slice(int(np.searchsorted(t, self.t_a - tol, side="left")),
                     int(np.searchsorted(t, self.t_b + tol, side="right")))


def analysis_window(t: np.ndarray, omega: float, *, skip_periods: float = 1.0,
                    t_start: float | None = None, t_end: float | None = None,
                    min_periods: int = MIN_PERIODS, where: str = "") -> Window:
    """Whole-period analysis window of a PMM record.

    Parameters
    ----------
    t : ndarray
        Sample times, s (increasing).
    omega : float
        PMM circular frequency, rad/s.
    skip_periods : float
        Ramp-up periods discarded from the first sample (ignored when ``t_start`` is given).
    t_start, t_end : float, optional
        Requested window start and end, s.
    min_periods : int
        Fewest whole periods accepted.
    where : str
        Prefix for error messages (e.g. the run label).

    Returns
    -------
    Window

    Raises
    ------
    InputError
        Bad omega, window outside the record, fewer than ``min_periods`` whole periods.
    """
    pre = f"{where}: " if where else ""
    if omega is None or not (math.isfinite(omega) and omega > 0):
        raise InputError(f"{pre}the PMM frequency omega must be a positive number (rad/s), "
                         f"got {omega!r}")
    T = 2.0 * math.pi / omega
    t0r, t1r = float(t[0]), float(t[-1])
    if len(t) > 1:
        # a period the samples cannot resolve (omega or period mistyped, or in other units)
        # would also make a window of billions of cycles
        steps = np.diff(t)
        # (a proven upper bound of the median step settles it without the median's partition)
        if not T >= MIN_SAMPLES_PER_PERIOD * percentile_upper_bound(steps, 50.0, 10.0):
            dt = float(np.median(steps))
        else:
            dt = 0.0
        if T < MIN_SAMPLES_PER_PERIOD * dt:
            raise InputError(f"{pre}{T / dt:.3g} samples per PMM period: the period T = 2 pi / "
                             f"omega = {T:.4g} s is shorter than {MIN_SAMPLES_PER_PERIOD} time "
                             f"steps of the record (dt = {dt:.4g} s), which cannot resolve it; "
                             "check omega (rad/s) or period (s)")
    if t_start is not None:
        if t_start < t0r - 1e-9 * T or t_start >= t1r:
            raise InputError(f"{pre}t_start = {t_start:g} s is outside the record "
                             f"({t0r:g} .. {t1r:g} s)")
        t_a = max(float(t_start), t0r)
        skipped = f"from t_start = {t_a:g} s"
    else:
        if skip_periods < 0:
            raise InputError(f"{pre}skip_periods must be >= 0, got {skip_periods:g}")
        t_a = t0r + skip_periods * T
        skipped = f"after skipping {skip_periods:g} ramp-up period(s)"
    last = t1r
    if t_end is not None:
        if t_end <= t_a:
            raise InputError(f"{pre}t_end = {t_end:g} s is not after the window start {t_a:g} s")
        last = min(float(t_end), t1r)
    n = int(math.floor((last - t_a) / T * (1.0 + 1e-9) + 1e-9))
    if n < min_periods:
        avail = max((last - t_a) / T, 0.0)
        raise InputError(f"{pre}only {avail:.2f} whole PMM periods (T = {T:.4g} s) between "
                         f"{t_a:.4g} s and {last:.4g} s {skipped}; at least {min_periods} are "
                         "needed: give a longer record, a smaller skip_periods or an earlier "
                         "t_start")
    return Window(t_a=t_a, t_b=t_a + n * T, period=T, n_periods=n)


def harmonic_names(n_harmonics: int, extra: Sequence[str] = ()) -> list[str]:
    """Coefficient names: ``mean, cos1, sin1, ..., cosN, sinN`` then ``<label>_cos, <label>_sin``.
    """
    names = ["mean"]
    for k in range(1, n_harmonics + 1):
        names += [f"cos{k}", f"sin{k}"]
    for lab in extra:
        names += [f"{lab}_cos", f"{lab}_sin"]
    return names


def harmonic_design(t: np.ndarray, omega: float, n_harmonics: int, t0: float = 0.0,
                    extra: Mapping[str, float] | None = None) -> tuple[np.ndarray, list[str]]:
    """Design matrix of the harmonic model.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times, s.
    omega : float
        PMM frequency, rad/s.
    n_harmonics : int
        Highest PMM harmonic.
    t0 : float
        Phase reference, s: harmonics are of w (t - t0).
    extra : mapping of str to float, optional
        Label -> extra circular frequency (rad/s), e.g. ``{"wave1": w_e, "wave2": 2 w_e}``;
        referenced to t (not t - t0).

    Returns
    -------
    X : ndarray, shape (n, 1 + 2 n_harmonics + 2 len(extra))
        (column-major: the transpose of :func:`harmonic_rows`)
    names : list of str
    """
    rows, names = harmonic_rows(t, omega, n_harmonics, t0, extra)
    return rows.T, names


def harmonic_rows(t: np.ndarray, omega: float, n_harmonics: int, t0: float = 0.0,
                  extra: Mapping[str, float] | None = None, out: np.ndarray | None = None,
                  _trig=None) -> tuple[np.ndarray, list[str]]:
    """The harmonic regressors as rows: 1, cos(w tau), sin(w tau), ..., then the extra pairs.

    Parameters are those of :func:`harmonic_design`; ``out`` (shape (p, n), rows contiguous)
    receives the rows when given.

    Returns
    -------
    rows : ndarray, shape (1 + 2 n_harmonics + 2 len(extra), n)
    names : list of str
    """
    extra = dict(extra or {})
    t = np.asarray(t, dtype=float)
    n = t.size
    p = 1 + 2 * n_harmonics + 2 * len(extra)
    R = np.empty((p, n)) if out is None else out
    R[0] = 1.0
    if n_harmonics:
        fill_harmonics(t, omega, t0, R[1::2][:n_harmonics], R[2::2][:n_harmonics], _trig)
    for j, W in enumerate(extra.values()):
        ph = W * t
        np.cos(ph, out=R[1 + 2 * n_harmonics + 2 * j])
        np.sin(ph, out=R[2 + 2 * n_harmonics + 2 * j])
    return R, harmonic_names(n_harmonics, list(extra))


def fill_harmonics(t: np.ndarray, omega: float, t0: float, cos_rows, sin_rows,
                   trig=None) -> None:
    """Write cos(k w tau) into ``cos_rows[k-1]`` and sin(k w tau) into ``sin_rows[k-1]``,
    k = 1..K, tau = t - t0 (in place).

    The first harmonic is taken from ``trig = ((omega, t_ref), cos, sin)`` of w (t - t_ref)
    when given for these samples (the nominal motion computes it): as it is for t_ref = t0,
    else rotated by w (t0 - t_ref) (the measured motion's phase reference is the stated one
    shifted by the drive's phase offset; four products per sample instead of a cos and a sin,
    ~10x dearer, and the same numbers to a few eps). Without it, cos/sin of w tau. Harmonics
    2..K follow by repeated rotation (complex multiplication by e^{i w tau}), so the rounding
    error grows like k eps.
    """
    c1, s1 = cos_rows[0], sin_rows[0]
    tmp = np.empty_like(c1)
    if trig is not None and trig[0][0] == omega and trig[1].shape == t.shape:
        t_ref, c, s_ = trig[0][1], trig[1], trig[2]
        if t_ref == t0:
            c1[:], s1[:] = c, s_
        else:  # cos(a - d) = cos a cos d + sin a sin d, sin(a - d) = sin a cos d - cos a sin d
            d = omega * (t0 - t_ref)
            cd, sd = math.cos(d), math.sin(d)
            np.multiply(c, cd, out=c1)
            np.multiply(s_, sd, out=tmp)
            c1 += tmp
            np.multiply(s_, cd, out=s1)
            np.multiply(c, sd, out=tmp)
            s1 -= tmp
    else:
        ph = omega * (t - t0)
        np.cos(ph, out=c1)
        np.sin(ph, out=s1)
    for k in range(1, len(cos_rows)):
        c, s_ = cos_rows[k - 1], sin_rows[k - 1]
        co, so = cos_rows[k], sin_rows[k]
        np.multiply(c, c1, out=co)
        np.multiply(s_, s1, out=tmp)
        co -= tmp
        np.multiply(c, s1, out=so)
        np.multiply(s_, c1, out=tmp)
        so += tmp


def harmonic_slice_grams(R: np.ndarray, w: np.ndarray, bounds, const: int, cos_rows,
                         sin_rows) -> np.ndarray:
    """:func:`~pmmkit.fitting._rows.slice_grams_t` of rows of which some are a constant and the
    harmonics cos(k a), sin(k a), k = 1..K, of one phase a (any other rows: anything), with
    the harmonic block from sums of the harmonics themselves.

    The product of two harmonics is a sum of two harmonics (cos j a cos k a = (cos (j - k) a
    + cos (j + k) a) / 2, ...), so the harmonic block needs only C_m = sum w cos(m a) and
    S_m = sum w sin(m a) for m = 0..2K; those up to K are the rows times w, those above sums
    of products with harmonic K (cos (K + i) a = cos K a cos i a - sin K a sin i a). Per
    slice, one product of every row with the 3 + q weighted rows w, w cos K a, w sin K a and
    w times each of the q other rows gives them all, and the other rows' entries: (3 + q) k
    products per sample instead of k^2 (k rows). The rows are the harmonics to ~k eps
    (:func:`fill_harmonics`), so these Grams are those of the rows to ~K eps of sum w.

    Parameters
    ----------
    R : ndarray, shape (k, n)
        Variables as rows.
    w : ndarray, shape (n,)
        Weights.
    bounds : sequence of int
        Slice bounds (as :func:`~pmmkit.fitting._rows.slice_grams_t`).
    const : int
        Row of ones.
    cos_rows, sin_rows : sequence of int, length K >= 1
        Rows of cos(k a) and sin(k a), k = 1..K.

    Returns
    -------
    ndarray, shape (len(bounds) - 1, k, k)
    """
    k, n = R.shape
    cos_rows, sin_rows = np.asarray(cos_rows), np.asarray(sin_rows)
    K = cos_rows.size
    harm = np.concatenate(([const], cos_rows, sin_rows))
    other = np.setdiff1d(np.arange(k), harm)
    q = other.size
    cols = max(256, _MNK // max(k * (3 + q), 1))
    S_ = len(bounds) - 1
    P = np.zeros((S_, k, 3 + q))
    buf = np.empty((3 + q, cols))
    cK, sK = R[cos_rows[-1]], R[sin_rows[-1]]
    for j in range(S_):
        a, b = int(bounds[j]), int(bounds[j + 1])
        acc = P[j]
        for c in range(a, b, cols):
            e = min(c + cols, b)
            W = buf[:, :e - c]
            W[0] = w[c:e]
            np.multiply(cK[c:e], W[0], out=W[1])
            np.multiply(sK[c:e], W[0], out=W[2])
            for i, o in enumerate(other):
                np.multiply(R[o, c:e], W[0], out=W[3 + i])
            acc += R[:, c:e] @ W.T
    C = np.empty((S_, 2 * K + 1))
    Sm = np.empty((S_, 2 * K + 1))
    C[:, 0], Sm[:, 0] = P[:, const, 0], 0.0
    C[:, 1:K + 1], Sm[:, 1:K + 1] = P[:, cos_rows, 0], P[:, sin_rows, 0]
    C[:, K + 1:] = P[:, cos_rows, 1] - P[:, sin_rows, 2]
    Sm[:, K + 1:] = P[:, sin_rows, 1] + P[:, cos_rows, 2]
    jj = np.arange(1, K + 1)
    dif, tot = jj[:, None] - jj[None, :], jj[:, None] + jj[None, :]
    Cd, Ct = C[:, np.abs(dif)], C[:, tot]
    Sd = np.sign(dif) * Sm[:, np.abs(dif)]  # S_(j-k), odd in j - k
    G = np.empty((S_, k, k))
    G[:, :, other] = P[:, :, 3:]
    G[:, other, :] = P[:, :, 3:].transpose(0, 2, 1)
    # (an entry of two other rows is in P twice, sum w x y and sum w y x: one of them, twice)
    G[:, other[:, None], other[None, :]] = P[:, other, 3:]
    lower = np.tril_indices(q, -1)
    G[:, other[lower[0]], other[lower[1]]] = G[:, other[lower[1]], other[lower[0]]]
    G[:, const, const] = C[:, 0]
    G[:, const, cos_rows] = G[:, cos_rows, const] = C[:, 1:K + 1]
    G[:, const, sin_rows] = G[:, sin_rows, const] = Sm[:, 1:K + 1]
    G[:, cos_rows[:, None], cos_rows[None, :]] = 0.5 * (Cd + Ct)
    G[:, sin_rows[:, None], sin_rows[None, :]] = 0.5 * (Cd - Ct)
    cs = 0.5 * (Sm[:, tot] - Sd)  # cos j a sin k a = (sin (j + k) a - sin (j - k) a) / 2
    G[:, cos_rows[:, None], sin_rows[None, :]] = cs
    G[:, sin_rows[:, None], cos_rows[None, :]] = cs.transpose(0, 2, 1)
    return G


class HarmonicFit(LinearFit):
    """Harmonic coefficients of one channel, with their standard errors.

    Attributes (besides :class:`~pmmkit.fitting.cyclefit.LinearFit`'s)
    ----------------------------------------------------------
    omega : float
        PMM frequency, rad/s.
    n_harmonics : int
    t0 : float
        Phase reference, s.
    extra : dict
        Label -> extra frequency, rad/s.
    n_periods : int
        Whole PMM periods analysed.
    """

    def __init__(self, fit: LinearFit, *, omega: float, n_harmonics: int, t0: float,
                 extra: Mapping[str, float], n_periods: int):
        super().__init__(channel=fit.channel, names=fit.names, params=fit.params,
                         cov_hac=fit.cov_hac, dof_hac=fit.dof_hac, cycle_params=fit.cycle_params,
                         n_obs=fit.n_obs, window=fit.window, cycle_edges=fit.cycle_edges,
                         resid_rms=fit.resid_rms, signal_rms=fit.signal_rms, maxlags=fit.maxlags,
                         condition_number=fit.condition_number, notes=fit.notes)
        self.omega = float(omega)
        self.n_harmonics = int(n_harmonics)
        self.t0 = float(t0)
        self.extra = dict(extra)
        self.n_periods = int(n_periods)

    @property
    def period(self) -> float:
        """PMM period, s."""
        return 2.0 * math.pi / self.omega

    @property
    def mean(self) -> float:
        """Mean c0 over whole periods (units of the channel)."""
        return self["mean"]

    def cos(self, k: int) -> float:
        """In-phase coefficient a_k of cos(k w (t - t0))."""
        return self[f"cos{k}"]

    def sin(self, k: int) -> float:
        """Quadrature coefficient b_k of sin(k w (t - t0))."""
        return self[f"sin{k}"]

    def amplitude(self, k: int) -> float:
        """Amplitude sqrt(a_k^2 + b_k^2) of harmonic k."""
        return math.hypot(self.cos(k), self.sin(k))

    def phase(self, k: int) -> float:
        """Phase phi_k (rad) with a_k cos + b_k sin = A_k cos(k w (t - t0) - phi_k)."""
        return math.atan2(self.sin(k), self.cos(k))

    def predict(self, t: np.ndarray) -> np.ndarray:
        """The fitted harmonic model (with the extra sinusoids) at times ``t`` (s)."""
        R, _ = harmonic_rows(np.asarray(t, dtype=float), self.omega, self.n_harmonics, self.t0,
                             self.extra)
        return matmul_cols(self.params[None, :], R)[0]

    def summary(self, title: str | None = None) -> str:
        head = title or (f"{self.channel}: harmonics 1..{self.n_harmonics} of w = "
                         f"{self.omega:.5g} rad/s over {self.n_periods} periods")
        return LinearFit.summary(self, head)

    def to_dict(self) -> dict:
        out = super().to_dict()
        out.update(omega=self.omega, n_harmonics=self.n_harmonics, t0=self.t0,
                   extra_frequencies=self.extra, n_periods=self.n_periods)
        return out


def fit_harmonics(t: np.ndarray, y, omega: float, *, n_harmonics: int = DEFAULT_HARMONICS,
                  skip_periods: float = 1.0, t_start: float | None = None,
                  t_end: float | None = None, t0: float = 0.0,
                  extra_frequencies: Mapping[str, float] | None = None,
                  window: Window | None = None, maxlags: int | None = None,
                  min_periods: int = MIN_PERIODS, where: str = "", _keep: list | None = None,
                  _trig=None):
    """Fit mean + harmonics 1..n of the PMM frequency (plus optional extra sinusoids).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times, s; any (non-uniform) steps.
    y : ndarray, shape (N,), or mapping of str to ndarray
        One channel, or several channels fitted on the same design (any units).
    omega : float
        PMM circular frequency, rad/s.
    n_harmonics : int
        Highest harmonic fitted (>= 3).
    skip_periods, t_start, t_end
        Window selection, see :func:`analysis_window`.
    t0 : float
        Phase reference of the harmonics, s.
    extra_frequencies : mapping of str to float, optional
        Extra sinusoids fitted at the same time, label -> rad/s (e.g. wave encounter
        frequency and its harmonics).
    window : Window, optional
        Use this window instead of computing one.
    maxlags : int, optional
        HAC lag window, samples (default: Andrews' rule).
    min_periods : int
        Fewest whole periods accepted.
    where : str
        Prefix for error messages.

    Returns
    -------
    HarmonicFit or dict of str to HarmonicFit
        One fit, or one per channel when ``y`` is a mapping.

    Raises
    ------
    InputError
        Too few whole periods, too few samples per period, an extra frequency that cannot be
        separated from the PMM harmonics over the window.
    """
    pre = f"{where}: " if where else ""
    if int(n_harmonics) != n_harmonics or n_harmonics < 3:
        raise InputError(f"{pre}n_harmonics must be an integer >= 3 (the 3rd harmonic carries "
                         f"the cubic terms), got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    t = np.asarray(t, dtype=float)
    if window is None:
        window = analysis_window(t, omega, skip_periods=skip_periods, t_start=t_start,
                                 t_end=t_end, min_periods=min_periods, where=where)
    m = window.slice(t)  # sample times increase (ForceRecord guarantees it)
    tw = t[m]
    extra = dict(extra_frequencies or {})
    for lab, W in extra.items():
        if not (math.isfinite(W) and W > 0):
            raise InputError(f"{pre}extra frequency {lab!r} must be positive (rad/s), got {W!r}")
    per_period = tw.size / window.n_periods
    need = 2 * (n_harmonics + len(extra)) + 2
    if per_period < need:
        raise InputError(f"{pre}{per_period:.1f} samples per PMM period; {need} are needed to fit "
                         f"{n_harmonics} harmonics" + (" and the extra sinusoids" if extra else ""))
    single = not isinstance(y, Mapping)
    chans = {"y": y} if single else dict(y)
    p = 1 + 2 * n_harmonics + 2 * len(extra)
    rows = np.empty((p + len(chans), tw.size))
    trig = _trig if (_trig is not None and m == slice(0, t.size)) else None
    _, names = harmonic_rows(tw, omega, n_harmonics, t0, extra, out=rows[:p], _trig=trig)
    for j, v in enumerate(chans.values()):
        rows[p + j] = np.asarray(v, dtype=float)[m]
    fits = fit_rows(tw, rows, p, names, window=(window.t_a, window.t_b),
                    cycle_edges=window.edges, channels=list(chans), maxlags=maxlags,
                    what=f"{pre}harmonic fit", _gram=_keep,
                    overwrite_channels=True,
                    grams=lambda R, w, bounds: harmonic_slice_grams(
                        R, w, bounds, 0, range(1, 2 * n_harmonics, 2),
                        range(2, 2 * n_harmonics + 1, 2)))
    if _keep is not None:
        _keep.append(rows[:p])
    out = {f.channel: HarmonicFit(f, omega=omega, n_harmonics=n_harmonics, t0=t0, extra=extra,
                                  n_periods=window.n_periods) for f in fits}
    return out["y"] if single else out


def harmonic_coefficients(t: np.ndarray, y: np.ndarray, omega: float, n_harmonics: int,
                          t0: float, window: Window) -> dict[str, float]:
    """Weighted least-squares harmonic coefficients only (no standard errors), e.g. of a motion.

    Same model, window and trapezoid weights as :func:`fit_harmonics`; returns name -> value.
    """
    m = window.slice(t)
    tw = t[m]
    p = 1 + 2 * n_harmonics
    rows = np.empty((p + 1, tw.size))
    _, names = harmonic_rows(tw, omega, n_harmonics, t0, out=rows[:p])
    rows[p] = np.asarray(y)[m]
    w = trapezoid_weights(tw, window.t_a, window.t_b)
    G = slice_grams_t(rows, w, (0, tw.size))[0]

    def design():
        sw = np.sqrt(w)
        return (rows[:p] * sw).T, (rows[p:] * sw).T

    coef = _solve_gram(G[:p, :p], G[:p, p:], design)[0]
    if coef is None:
        raise InputError("the motion cannot be represented by harmonics over the window")
    return dict(zip(names, coef[:, 0].tolist()))
