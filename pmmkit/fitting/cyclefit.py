"""Weighted least squares over whole cycles, with standard errors that survive correlated residuals.

Every time-series fit in pmmkit (harmonic analysis of a PMM record, run means of a static test,
time-domain fit of a force model to measured kinematics) is a linear least-squares problem

    y(t_i) = sum_j beta_j x_j(t_i) + e_i,       i in the analysis window [t_a, t_b],

solved with **trapezoid weights** w_i (the share of [t_a, t_b] that sample i represents), so that
non-uniform time steps are handled and, for uniform sampling over whole periods, the estimate of a
harmonic coefficient is exactly the trapezoid Fourier integral (see
:mod:`pmmkit.fitting.harmonics`).

Residuals of CFD and towing-tank records are correlated in time (turbulence, vortex shedding,
carriage vibration, unresolved wave content), so the textbook OLS standard error is far too small.
Two honest estimates are computed:

* per-cycle scatter: the same model is fitted to every cycle (PMM period, or block of a static
  run) on its own; SE = std(cycle estimates) / sqrt(n_cycles), t-distribution with n_cycles - 1
  degrees of freedom. Robust to any correlation shorter than a cycle.
* HAC (Newey-West, Bartlett kernel) sandwich covariance of the whole-window estimate, with the
  lag window from Andrews' (1991) AR(1) plug-in rule. Degrees of freedom ``1.5 n / L - p`` (the
  equivalent degrees of freedom of a Bartlett-window spectral estimate, 3 n / (2 L), less the
  parameters).

Which one is used (:attr:`CoefficientEstimate.se_source`) depends on what the residuals show:

* correlated residuals (the default, and every real tank or CFD record): the **larger** one.
  With correlation that is long against the lag window the HAC estimate is biased low (by
  about 2 rho / ((1 - rho^2) (L + 1)) of the variance for AR(1) residuals, Andrews 1991), and
  only the per-cycle scatter sees it;
* white residuals (the lag-1 autocorrelation of the weighted residuals is not significantly
  positive, one-sided test at :data:`WHITE_ALPHA` = 5 %: rho <= z(0.95) / sqrt(n)): HAC, the
  estimate with far more degrees of freedom, unless the per-cycle one is significantly larger
  (one-sided F-test at :data:`WHITE_ALPHA`, F(n_cycles - 1, dof_HAC): a change between cycles,
  such as a transient or a drift, that the HAC estimate does not see). Taking the larger of the
  two here would inflate the standard error by the noise of a 2-5 degree-of-freedom estimate
  (with 3 cycles and a precise HAC estimate, E max(1, chi2_2 / 2) = 1 + 1/e: the RMS SE by
  17 %; the Monte Carlo intervals were too wide by it, benchmarks/results_coverage.md), for
  nothing: with white residuals the HAC estimate is the better one. The lag-1 autocorrelation of n
  samples is known to about 1/sqrt(n), far better than the per-cycle scatter of a few cycles knows
  its SE, so this test tells the two cases apart reliably.

For speed on long records (1e5 samples) with long lag windows the scores are summed over blocks
of ``L // 8`` consecutive samples before the Bartlett sum; for ``L <= 16`` the computation is
exactly statsmodels ``WLS(...).fit(cov_type="HAC", cov_kwds={"maxlags": L})``. The Bartlett sum
itself is :func:`bartlett_sum` (statsmodels' ``S_hac_simple`` as one Gram product of moving
sums, equal to it to rounding; tested against it).

How the work is organised (docs/performance.md): a fit is stored as contiguous rows (regressors
then channels, :func:`fit_rows`); one pass over the samples gives the weighted Gram matrix of
every cycle, whose sum is the whole-window Gram, so the per-cycle fits cost no further pass; the
products are fed to BLAS in blocks small enough to run on the calling thread (pmmkit.fitting._rows).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from pmmkit.fitting._quantiles import f_ppf, norm_ppf
from pmmkit.fitting._rows import (add_matmul_cols, cross_rows, dot, gram_rows, matmul_cols,
                                 slice_grams_t)
from pmmkit.errors import InputError

__all__ = ["CoefficientEstimate", "LinearFit", "trapezoid_weights", "cycle_slices",
           "fit_linear", "fit_rows", "hac_maxlags", "hac_covariance", "hac_meat",
           "hac_meat_rows", "bartlett_sum", "scale_covariance",
           "COND_LIMIT", "WHITE_ALPHA", "residuals_white"]

# Largest condition number (of the column-equilibrated weighted design) accepted: beyond it the
# columns are numerically collinear and the coefficients are not identified by the data.
COND_LIMIT = 1e9

# Level of the tests that decide between the HAC and the per-cycle standard errors (module
# docstring): residuals are white unless their lag-1 autocorrelation is significantly positive,
# and with white residuals the per-cycle SE replaces HAC only when significantly larger.
WHITE_ALPHA = 0.05


def residuals_white(lag1: float, den: float, n: int) -> bool:
    """Whether residuals are white by the one-sided test of their lag-1 autocorrelation.

    Parameters
    ----------
    lag1, den : float
        sum e_i e_(i-1) and sum e_i^2 of the (weighted) residuals (units of e squared).
    n : int
        Number of residuals.

    Returns
    -------
    bool
        True when rho = lag1 / den <= z(1 - WHITE_ALPHA) / sqrt(n) (rho of white noise has
        standard deviation 1 / sqrt(n); a fit's own residuals have rho slightly below zero).
    """
    if not (n >= 2 and den > 0):
        return False
    return bool(lag1 / den <= norm_ppf(1.0 - WHITE_ALPHA) / math.sqrt(n))


class CoefficientEstimate:
    """Estimates of linear-model coefficients with two honest standard errors.

    Parameters
    ----------
    names : sequence of str
        Coefficient names.
    params : ndarray, shape (p,)
        Estimates (units of the fitted quantity per unit of the regressor).
    cov_hac : ndarray, shape (p, p)
        HAC (Newey-West) covariance of ``params``.
    dof_hac : float
        Degrees of freedom attached to the HAC standard errors.
    cycle_params : ndarray, shape (n_cycles, p), optional
        Estimates from each cycle fitted on its own (None when unavailable).
    notes : sequence of str
        Remarks worth showing to the user.
    white : bool
        The residuals of the fit are white (:func:`residuals_white`); False (the default) when
        unknown.

    Notes
    -----
    ``std_error`` is, coefficient by coefficient, the HAC or the per-cycle standard error
    (:attr:`se_source`: the larger one, or with white residuals HAC unless the per-cycle one is
    significantly larger; module docstring); ``dof`` is the degrees of freedom of the one chosen
    and ``conf_int`` uses the t-distribution with those degrees of freedom.
    """

    def __init__(self, names: Sequence[str], params, cov_hac, dof_hac: float,
                 cycle_params=None, notes: Sequence[str] = (), white: bool = False):
        self.names = tuple(names)
        self.params = np.asarray(params, dtype=float).reshape(-1)
        self.cov_hac = np.asarray(cov_hac, dtype=float).reshape(self.params.size, self.params.size)
        self.dof_hac = float(dof_hac)
        self.cycle_params = None if cycle_params is None else np.atleast_2d(
            np.asarray(cycle_params, dtype=float))
        if self.cycle_params is not None and self.cycle_params.shape[0] < 2:
            self.cycle_params = None
        self.notes = tuple(notes)
        self.white = bool(white)

    # -- standard errors ---------------------------------------------------------------
    @property
    def n_cycles(self) -> int:
        """Number of cycles fitted separately (0 when the per-cycle fits are unavailable)."""
        return 0 if self.cycle_params is None else int(self.cycle_params.shape[0])

    def _errors(self) -> dict:
        """The standard errors and their choice, computed once for the current ``cov_hac``,
        ``cycle_params``, ``white`` and ``dof_hac`` (the combination of many runs reads them
        again and again; a new array or value there computes them anew)."""
        # (the arrays themselves are held and compared by identity: an id could be reused)
        key = (self.cov_hac, self.cycle_params, self.white, self.dof_hac, self.params.size)
        cache = self.__dict__.get("_errors_cache")
        if cache is not None and all(a is b or (i >= 2 and a == b)
                                     for i, (a, b) in enumerate(zip(cache[0], key))):
            return cache[1]
        hac = np.sqrt(np.clip(np.diag(self.cov_hac), 0.0, None))
        if self.cycle_params is None:
            cyc = np.full(self.params.size, np.nan)
        else:
            cyc = self.cycle_params.std(axis=0, ddof=1) / math.sqrt(self.cycle_params.shape[0])
        if self.white and self.n_cycles >= 2:
            crit = f_ppf(1.0 - WHITE_ALPHA, self.dof_cycle, max(self.dof_hac, 1.0))
            use_cycle = np.isfinite(cyc) & ~(cyc ** 2 <= crit * hac ** 2)
        else:  # (a HAC SE that is not finite gives way to a finite per-cycle one)
            use_cycle = np.isfinite(cyc) & ~(cyc <= hac)
        out = {"hac": hac, "cycle": cyc, "source": np.where(use_cycle, "cycle", "hac"),
               "std_error": np.where(use_cycle, cyc, hac),
               "dof": np.where(use_cycle, self.dof_cycle, self.dof_hac)}
        for v in out.values():
            v.flags.writeable = False  # (shared by every read)
        self.__dict__["_errors_cache"] = (key, out)
        return out

    @property
    def se_hac(self) -> np.ndarray:
        """HAC (Newey-West) standard errors."""
        return self._errors()["hac"].copy()

    @property
    def se_cycle(self) -> np.ndarray:
        """Per-cycle standard errors std(cycle estimates)/sqrt(n_cycles) (nan if unavailable)."""
        return self._errors()["cycle"].copy()

    @property
    def dof_cycle(self) -> float:
        """Degrees of freedom of the per-cycle standard errors (n_cycles - 1)."""
        return float(self.n_cycles - 1) if self.n_cycles else math.nan

    @property
    def se_source(self) -> np.ndarray:
        """``"cycle"`` or ``"hac"``: which standard error is used for each coefficient.

        Correlated (or unknown) residuals: the larger one. White residuals (``white``): HAC
        unless se_cycle^2 / se_hac^2 exceeds the (1 - WHITE_ALPHA) quantile of
        F(n_cycles - 1, dof_hac).
        """
        return self._errors()["source"].copy()

    @property
    def std_error(self) -> np.ndarray:
        """The standard error used: HAC or per-cycle as :attr:`se_source` says."""
        return self._errors()["std_error"].copy()

    bse = std_error  # statsmodels spelling

    @property
    def dof(self) -> np.ndarray:
        """Degrees of freedom of :attr:`std_error`, coefficient by coefficient."""
        return self._errors()["dof"].copy()

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of ``params`` as honest as :attr:`std_error`: the HAC correlation scaled
        so that the diagonal is ``std_error**2`` (:func:`scale_covariance`)."""
        return scale_covariance(self.cov_hac, self.std_error)

    def cross_covariance(self, other: "CoefficientEstimate") -> np.ndarray | None:
        """Covariance between these estimates and ``other``'s (another channel of the same
        record, e.g. Y and N), from the per-cycle estimates of both.

        The sample cross-covariance of the cycle estimates divided by the number of cycles,
        as a correlation (by the per-cycle SEs) scaled by both :attr:`std_error`. None when
        either has no per-cycle estimates or their cycle counts differ (then nothing is known
        of the cross-covariance).

        Returns
        -------
        ndarray, shape (p, q) or None
        """
        a, b = self.cycle_params, other.cycle_params
        if a is None or b is None or a.shape[0] != b.shape[0] or a.shape[0] < 3:
            return None
        da, db = a - a.mean(axis=0), b - b.mean(axis=0)
        c = da.T @ db / (a.shape[0] - 1)
        sa, sb = da.std(axis=0, ddof=1), db.std(axis=0, ddof=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            corr = np.where(np.outer(sa, sb) > 0, c / np.outer(sa, sb), 0.0)
        return np.clip(corr, -1.0, 1.0) * np.outer(self.std_error, other.std_error)

    def __getitem__(self, name: str) -> float:
        return float(self.params[self._index(name)])

    def _index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no coefficient {name!r}; have {', '.join(self.names)}") from None

    def value(self, name: str) -> float:
        """Estimate of one coefficient."""
        return self[name]

    def error(self, name: str) -> float:
        """Conservative standard error of one coefficient."""
        return float(self._errors()["std_error"][self._index(name)])

    # -- statsmodels-style views ---------------------------------------------------------
    def conf_int(self, alpha: float = 0.05) -> pd.DataFrame:
        """Confidence intervals (t-distribution with the degrees of freedom of each SE).

        Parameters
        ----------
        alpha : float
            1 - confidence level (0.05 for 95 %).

        Returns
        -------
        DataFrame
            Columns ``lower``, ``upper``, indexed by coefficient name.
        """
        q = stats.t.ppf(1.0 - alpha / 2.0, np.maximum(self.dof, 1.0))
        half = q * self.std_error
        return pd.DataFrame({"lower": self.params - half, "upper": self.params + half},
                            index=pd.Index(self.names, name="coefficient"))

    def to_frame(self, alpha: float = 0.05) -> pd.DataFrame:
        """One row per coefficient: value, std_error, se_hac, se_cycle, se_source, dof, CI."""
        ci = self.conf_int(alpha)
        return pd.DataFrame({"value": self.params, "std_error": self.std_error,
                             "se_hac": self.se_hac, "se_cycle": self.se_cycle,
                             "se_source": self.se_source, "dof": self.dof,
                             "ci_low": ci["lower"].to_numpy(), "ci_high": ci["upper"].to_numpy()},
                            index=pd.Index(self.names, name="coefficient"))

    def cycle_frame(self) -> pd.DataFrame | None:
        """The per-cycle estimates, one row per cycle (None when unavailable)."""
        if self.cycle_params is None:
            return None
        return pd.DataFrame(self.cycle_params, columns=list(self.names),
                            index=pd.RangeIndex(1, self.n_cycles + 1, name="cycle"))

    def summary(self, title: str = "coefficients") -> str:
        """A plain-text table of the estimates and both standard errors."""
        f = self.to_frame()
        lines = [title, "-" * len(title),
                 f"{'':>14s} {'value':>13s} {'std_error':>11s} {'se_hac':>11s} {'se_cycle':>11s}"
                 f" {'used':>5s} {'dof':>6s}"]
        for name, row in f.iterrows():
            lines.append(f"{name:>14s} {row.value:13.6g} {row.std_error:11.3g} {row.se_hac:11.3g}"
                         f" {row.se_cycle:11.3g} {row.se_source:>5s} {row.dof:6.0f}")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    # -- linear maps -----------------------------------------------------------------------
    def derive(self, matrix, names: Sequence[str], offset=None,
               notes: Sequence[str] = ()) -> "CoefficientEstimate":
        """Estimates of linear combinations ``offset + matrix @ params``.

        The HAC covariance is propagated (``M C M^T``) and the per-cycle estimates are mapped
        cycle by cycle, so both standard errors of the derived quantities stay honest.

        Parameters
        ----------
        matrix : array_like, shape (q, p)
        names : sequence of str, length q
        offset : array_like, shape (q,), optional
        """
        M = np.atleast_2d(np.asarray(matrix, dtype=float))
        if M.shape != (len(names), self.params.size):
            raise ValueError(f"matrix shape {M.shape} does not match {len(names)} names x "
                             f"{self.params.size} parameters")
        c = np.zeros(M.shape[0]) if offset is None else np.asarray(offset, dtype=float)
        cyc = None if self.cycle_params is None else self.cycle_params @ M.T + c
        return CoefficientEstimate(names, M @ self.params + c, M @ self.cov_hac @ M.T,
                                   self.dof_hac, cyc, tuple(self.notes) + tuple(notes),
                                   white=self.white)

    def select(self, names: Sequence[str]) -> "CoefficientEstimate":
        """The sub-estimate of some coefficients."""
        idx = [self._index(n) for n in names]
        cyc = None if self.cycle_params is None else self.cycle_params[:, idx]
        return CoefficientEstimate([self.names[i] for i in idx], self.params[idx],
                                   self.cov_hac[np.ix_(idx, idx)], self.dof_hac, cyc, self.notes,
                                   white=self.white)

    def to_dict(self) -> dict:
        """Plain-Python view for JSON output."""
        out = {"names": list(self.names), "value": self.params.tolist(),
               "std_error": self.std_error.tolist(), "se_hac": self.se_hac.tolist(),
               "se_cycle": [None if not math.isfinite(x) else x for x in self.se_cycle],
               "se_source": self.se_source.tolist(), "dof": self.dof.tolist(),
               "residuals_white": self.white}
        if self.cycle_params is not None:
            out["cycle_values"] = self.cycle_params.tolist()
        if self.notes:
            out["notes"] = list(self.notes)
        return out


class LinearFit(CoefficientEstimate):
    """A weighted least-squares fit of one channel over an analysis window.

    Adds to :class:`CoefficientEstimate` the fit diagnostics: ``channel``, ``n_obs``,
    ``window`` (t_a, t_b) in s, ``cycle_edges`` (s), ``resid_rms`` and ``signal_rms`` (units of
    the channel, trapezoid-weighted), ``rel_resid_rms`` = resid_rms / signal_rms, ``maxlags``
    (HAC lag window, samples), ``condition_number`` of the equilibrated design and ``white``
    (the residuals passed the whiteness test of :func:`residuals_white`).
    """

    def __init__(self, *, channel: str, names, params, cov_hac, dof_hac, cycle_params,
                 n_obs: int, window: tuple[float, float], cycle_edges, resid_rms: float,
                 signal_rms: float, maxlags: int, condition_number: float, notes=(),
                 white: bool = False):
        super().__init__(names, params, cov_hac, dof_hac, cycle_params, notes, white)
        self.channel = channel
        self.n_obs = int(n_obs)
        self.window = (float(window[0]), float(window[1]))
        self.cycle_edges = np.asarray(cycle_edges, dtype=float)
        self.resid_rms = float(resid_rms)
        self.signal_rms = float(signal_rms)
        self.maxlags = int(maxlags)
        self.condition_number = float(condition_number)

    @property
    def rel_resid_rms(self) -> float:
        """Residual RMS relative to the RMS of the signal in the window."""
        return self.resid_rms / self.signal_rms if self.signal_rms > 0 else math.nan

    def summary(self, title: str | None = None) -> str:
        head = title or f"{self.channel}: weighted least squares"
        lines = [CoefficientEstimate.summary(self, head),
                 f"window {self.window[0]:.6g} .. {self.window[1]:.6g} s, {self.n_obs} samples, "
                 f"{len(self.cycle_edges) - 1} cycles; residual RMS {self.resid_rms:.4g} "
                 f"({100 * self.rel_resid_rms:.3g} % of signal RMS); HAC lags {self.maxlags}"]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        out = super().to_dict()
        out.update(channel=self.channel, n_obs=self.n_obs, window=list(self.window),
                   n_cycles_window=len(self.cycle_edges) - 1, resid_rms=self.resid_rms,
                   signal_rms=self.signal_rms, rel_resid_rms=self.rel_resid_rms,
                   hac_maxlags=self.maxlags, condition_number=self.condition_number)
        return out


# ---------------------------------------------------------------------------------------
def scale_covariance(cov, se) -> np.ndarray:
    """The covariance with the correlation of ``cov`` and the standard errors ``se``.

    ``D R D`` with R the correlation matrix of ``cov`` and D = diag(se): the diagonal becomes
    se^2 (the standard errors actually reported, e.g. the larger of HAC and per-cycle) and the
    correlation is kept. A coefficient whose variance in ``cov`` is zero (or not finite) is
    taken as uncorrelated with the others.

    Parameters
    ----------
    cov : ndarray, shape (p, p)
    se : ndarray, shape (p,)

    Returns
    -------
    ndarray, shape (p, p)
    """
    cov = np.asarray(cov, dtype=float)
    se = np.asarray(se, dtype=float).reshape(-1)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    ok = np.isfinite(sd) & (sd > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = np.where(np.outer(ok, ok), cov / np.outer(np.where(ok, sd, 1.0),
                                                          np.where(ok, sd, 1.0)), 0.0)
    corr = np.clip(corr, -1.0, 1.0)
    np.fill_diagonal(corr, 1.0)
    return corr * np.outer(se, se)


def trapezoid_weights(t: np.ndarray, t_a: float | None = None,
                      t_b: float | None = None) -> np.ndarray:
    """Trapezoid-rule weights of the samples ``t`` over the window [t_a, t_b].

    Interior weights are (t[i+1] - t[i-1]) / 2; the end samples also take the gaps to the window
    ends, so the weights sum to t_b - t_a exactly (nearest-sample rule at the ends).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Strictly increasing sample times inside [t_a, t_b], s.
    t_a, t_b : float, optional
        Window ends, s (default: the first and last sample).

    Returns
    -------
    ndarray, shape (n,)
        Weights, s.
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise InputError("at least two samples are needed in the analysis window")
    w = np.empty_like(t)
    d = np.diff(t)
    w[1:-1] = 0.5 * (d[1:] + d[:-1])
    w[0] = 0.5 * d[0] + (0.0 if t_a is None else max(t[0] - t_a, 0.0))
    w[-1] = 0.5 * d[-1] + (0.0 if t_b is None else max(t_b - t[-1], 0.0))
    return w


def cycle_slices(t: np.ndarray, edges: np.ndarray) -> list[slice]:
    """Contiguous sample slices of the cycles [edges[k], edges[k+1]) (last one closed)."""
    idx = np.searchsorted(t, edges[1:-1], side="left")
    bounds = np.concatenate([[0], idx, [t.size]])
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def hac_maxlags(resid: np.ndarray) -> int:
    """Newey-West lag window (samples) by Andrews' (1991) AR(1) plug-in rule, Bartlett kernel.

    ``L = 1.1447 (alpha n)^(1/3)``, ``alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2)`` with rho the
    lag-1 autocorrelation of the residuals; never below statsmodels' default
    ``floor(4 (n/100)^(2/9))`` and never above n/4.
    """
    e = np.asarray(resid, dtype=float)
    return _andrews_lags(e.size, float(dot(e, e)), float(dot(e[1:], e[:-1])))


def _andrews_lags(n: int, den: float, lag1: float) -> int:
    """:func:`hac_maxlags` from n, sum e_i^2 and sum e_i e_{i-1}."""
    base = int(math.floor(4.0 * (n / 100.0) ** (2.0 / 9.0)))
    rho = lag1 / den if den > 0 else 0.0
    rho = min(max(rho, -0.999), 0.999)
    alpha = 4.0 * rho ** 2 / ((1.0 - rho) ** 2 * (1.0 + rho) ** 2)
    L = int(math.ceil(1.1447 * (alpha * n) ** (1.0 / 3.0)))
    return int(max(1, min(max(L, base), n // 4)))


def hac_covariance(X: np.ndarray, we: np.ndarray, bread: np.ndarray, maxlags: int) -> np.ndarray:
    """Newey-West sandwich ``bread @ S @ bread`` with observation scores ``we_i x_i``.

    Parameters
    ----------
    X : ndarray, shape (n, p)
        Design matrix.
    we : ndarray, shape (n,)
        Weight times residual of each observation, w_i e_i (the score is w_i e_i x_i).
    bread : ndarray, shape (p, p)
        (X^T W X)^-1.
    maxlags : int
        Bartlett lag window, samples.

    Notes
    -----
    For ``maxlags > 16`` the scores are summed over blocks of ``maxlags // 8`` samples and the
    Bartlett window is shortened accordingly, which keeps the cost O(n p) while changing the
    long-run covariance estimate only at the scale of one block. Otherwise this is exactly
    statsmodels' ``S_hac_simple`` on the scores (computed here by :func:`bartlett_sum`).
    """
    return bread @ hac_meat(X, we, maxlags) @ bread


def hac_meat(X: np.ndarray, we: np.ndarray, maxlags: int) -> np.ndarray:
    """The middle ``S`` of :func:`hac_covariance` (long-run covariance of the scores)."""
    return hac_meat_rows(np.ascontiguousarray(np.asarray(X, dtype=float).T), we, maxlags)


def bartlett_sum(g: np.ndarray, nlags: int) -> np.ndarray:
    """Bartlett-weighted sum of autocovariances of scores: statsmodels' ``S_hac_simple``.

    ``S = G_0 + sum_{l=1..L} (1 - l/(L+1)) (G_l + G_l^T)`` with ``G_l = sum_t g_t g_{t-l}^T``
    (no centring, no division by n), for scores g of shape (n, p).

    Notes
    -----
    The Bartlett weight is the autocorrelation of a box of L + 1 samples,
    ``1 - |d|/(L+1) = (1/(L+1)) sum_u 1[t, s in u..u+L]``, so
    ``S = C^T C / (L+1)`` with ``c_u`` the sum of g over the samples u..u+L (u = -L .. n-1,
    clipped to the record): one prefix sum and one Gram product, O(n p^2) whatever L, instead
    of L products. The prefix sums cost a relative error ~ eps sqrt(n / L) when the scores
    sum to about zero (as least-squares scores do), eps n / L at worst.
    """
    g = np.asarray(g, dtype=float)
    n, p = g.shape
    L = int(nlags)
    if L <= 0 or n < 2:
        return gram_rows(g)
    L = min(L, n - 1)
    P = np.zeros((n + 1, p))
    np.cumsum(g, axis=0, out=P[1:])
    C = np.empty((n + L, p))  # c_u for u = -L .. n-1
    C[:L] = P[1:L + 1]
    np.subtract(P[L + 1:], P[:n - L], out=C[L:n])
    np.subtract(P[n], P[n - L:n], out=C[n:])
    return gram_rows(C) / (L + 1.0)


# Below this condition number of the equilibrated design the normal equations are solved
# directly (error ~ eps cond^2 <= 1e-8 relative); above it, by SVD.
_NORMAL_EQ_COND = 1e4


def _solve(A: np.ndarray, R: np.ndarray):
    """Least squares A b = R with column equilibration.

    Returns (b, (A^T A)^-1, condition number of the equilibrated A, null direction).
    """
    return _solve_gram(gram_rows(A), cross_rows(A, R), lambda: (A, R))


def _solve_gram(G: np.ndarray, AR: np.ndarray, design):
    """:func:`_solve` from the normal equations G = A^T A, AR = A^T R.

    ``design()`` returns (A, R), needed only when the equilibrated condition number is above
    ``_NORMAL_EQ_COND`` (then the solution is by SVD of A, as in :func:`_solve`).
    """
    d = np.sqrt(np.diag(G))
    d[d == 0] = 1.0
    Ge = G / np.outer(d, d)
    lam, vec = np.linalg.eigh(Ge)
    cond = math.sqrt(lam[-1] / lam[0]) if lam[0] > 0 else math.inf
    null = vec[:, 0]
    if cond < _NORMAL_EQ_COND:
        inv_e = (vec / lam) @ vec.T
        b = (inv_e @ (AR / d[:, None])) / d[:, None]
        return b, inv_e / np.outer(d, d), cond, null
    A, R = design()
    As = A / d
    U_, sv, Vt = np.linalg.svd(As, full_matrices=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if not cond < COND_LIMIT:
        return None, None, cond, Vt[-1]
    b = (Vt.T @ ((U_.T @ R) / sv[:, None])) / d[:, None]
    Vs = Vt.T / sv
    return b, (Vs @ Vs.T) / np.outer(d, d), cond, Vt[-1]


def _cycle_solutions(Gs: np.ndarray, p: int) -> np.ndarray | None:
    """The coefficients of every cycle's fit from its Gram ``Gs[j]`` (regressors first, p of
    them, then the channels), all cycles at once: :func:`_solve_gram` on each, stacked (the same
    operations on a stack of small matrices instead of one Python call per cycle).

    Returns
    -------
    ndarray, shape (n_cycles, p, m), or None
        None when a cycle's equilibrated condition number is not below ``_NORMAL_EQ_COND``
        (that cycle needs the SVD of its samples: :func:`_solve_gram` one by one).
    """
    G, AR = Gs[:, :p, :p], Gs[:, :p, p:]
    d = np.sqrt(np.diagonal(G, axis1=1, axis2=2))
    d[d == 0] = 1.0
    Ge = G / (d[:, :, None] * d[:, None, :])
    lam, vec = np.linalg.eigh(Ge)
    lo, hi = lam[:, 0], lam[:, -1]
    if not (np.all(lo > 0) and np.all(np.sqrt(hi / lo) < _NORMAL_EQ_COND)):
        return None
    inv_e = (vec / lam[:, None, :]) @ vec.transpose(0, 2, 1)
    return (inv_e @ (AR / d[:, :, None])) / d[:, :, None]


def _collinear_message(names, vt_last) -> str:
    order = np.argsort(-np.abs(vt_last))
    involved = [names[i] for i in order[:3] if abs(vt_last[i]) > 0.1]
    return ", ".join(involved)


def fit_linear(t: np.ndarray, Y: np.ndarray, X: np.ndarray, names: Sequence[str], *,
               window: tuple[float, float], cycle_edges: np.ndarray,
               channels: Sequence[str] = ("y",), weights: np.ndarray | None = None,
               maxlags: int | None = None, what: str = "the fit") -> list[LinearFit]:
    """Weighted least squares of one or more channels on a shared design, with honest errors.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times inside ``window``, s.
    Y : ndarray, shape (n,) or (n, m)
        The channel(s) to fit (any units).
    X : ndarray, shape (n, p)
        Design matrix (regressors evaluated at ``t``).
    names : sequence of str, length p
        Coefficient names.
    window : (float, float)
        Analysis window [t_a, t_b], s (for the trapezoid weights).
    cycle_edges : ndarray, shape (n_cycles + 1,)
        Cycle boundaries, s, from t_a to t_b; each cycle is also fitted on its own.
    channels : sequence of str, length m
        Channel names.
    weights : ndarray, shape (n,), optional
        Observation weights, s (default: trapezoid weights over ``window``).
    maxlags : int, optional
        HAC lag window in samples (default: Andrews' rule per channel, :func:`hac_maxlags`).
    what : str
        Used in error messages.

    Returns
    -------
    list of LinearFit
        One per channel.

    Raises
    ------
    InputError
        Too few samples, or regressors that are collinear (the data do not identify them).
    """
    Y2 = np.asarray(Y, dtype=float)
    Y2 = Y2[:, None] if Y2.ndim == 1 else Y2
    X = np.asarray(X, dtype=float)
    n, p = X.shape
    if len(channels) != Y2.shape[1]:
        raise ValueError("one channel name per column of Y is needed")
    rows = np.empty((p + Y2.shape[1], n))
    rows[:p] = X.T
    rows[p:] = Y2.T
    return fit_rows(t, rows, p, names, window=window, cycle_edges=cycle_edges,
                    channels=channels, weights=weights, maxlags=maxlags, what=what,
                    overwrite_channels=True)


def fit_rows(t: np.ndarray, rows: np.ndarray, p: int, names: Sequence[str], *,
             window: tuple[float, float], cycle_edges: np.ndarray,
             channels: Sequence[str] = ("y",), weights: np.ndarray | None = None,
             maxlags: int | None = None, what: str = "the fit", _gram: list | None = None,
             overwrite_channels: bool = False, grams=None) -> list[LinearFit]:
    """:func:`fit_linear` on a row-stacked problem (the layout the analysis builds directly).

    Parameters
    ----------
    rows : ndarray, shape (p + m, n)
        The p regressors (rows 0..p-1) then the m channels, one row per variable, each
        contiguous (C order).
    p : int
        Number of regressors.
    overwrite_channels : bool
        The channel rows ``rows[p:]`` may be overwritten (by the residuals times the weights):
        for a caller that built them for this fit only, it saves a full-length temporary.
    grams : callable, optional
        ``grams(rows, w, bounds)``: the weighted Grams of the rows per cycle, as
        :func:`~pmmkit.fitting._rows.slice_grams_t` (the default) computes them, for a caller
        that knows a cheaper way (harmonic rows:
        :func:`pmmkit.fitting.harmonics.harmonic_slice_grams`).

    Other parameters and the result are those of :func:`fit_linear`.

    Notes
    -----
    One pass over the samples gives the weighted Gram matrix of all rows in every cycle; their
    sum is the whole-window Gram, so the whole-window and the per-cycle fits share it (the
    per-cycle fits cost nothing more). Residuals, lag sums and HAC block scores are computed
    channel by channel on contiguous rows.
    """
    t = np.asarray(t, dtype=float)
    k, n = rows.shape
    m = k - p
    if len(channels) != m:
        raise ValueError("one channel name per channel row is needed")
    if n < p + 2:
        raise InputError(f"{what}: {n} samples in the analysis window for {p} coefficients; "
                         "the record is too short or too coarsely sampled")
    w = trapezoid_weights(t, *window) if weights is None else np.asarray(weights, dtype=float)
    edges = np.asarray(cycle_edges, dtype=float)
    slices = cycle_slices(t, edges)
    bounds = [sl.start for sl in slices] + [n]
    Gs = (slice_grams_t if grams is None else grams)(rows, w, bounds)
    G = Gs.sum(axis=0)
    if _gram is not None:  # the caller reuses the whole-window Gram and the weights
        _gram += [G, w]
    sw_cache: list = []

    def scaled():  # X sqrt(w), Y sqrt(w) (n, .): only for the (rare) SVD path
        if not sw_cache:
            sw = np.sqrt(w)
            sw_cache.append(((rows[:p] * sw).T, (rows[p:] * sw).T))
        return sw_cache[0]

    B, bread, cond, null = _solve_gram(G[:p, :p], G[:p, p:], scaled)
    if not cond < COND_LIMIT:
        raise InputError(f"{what}: the regressors {_collinear_message(names, null)} are "
                         f"collinear over the analysis window (condition number {cond:.3g}); "
                         "the data cannot separate them")
    XT = rows[:p]
    wsum = float(w.sum())

    # per-cycle fits from the per-cycle Grams (a loop over cycles, not samples); before the
    # residuals, which may be written over the channel rows (the SVD path reads them)
    cycle_B = None
    notes: list[str] = []
    if len(slices) >= 2 and all(sl.stop - sl.start >= p + 1 for sl in slices):
        cycle_B = _cycle_solutions(Gs, p)  # (None when one needs the SVD path below)
    if len(slices) >= 2 and cycle_B is None:
        cyc = []
        for j, sl in enumerate(slices):
            if sl.stop - sl.start < p + 1:
                cyc = None
                notes.append("per-cycle fits unavailable: too few samples per cycle")
                break
            Gk = Gs[j]
            bc, _, cc, _ = _solve_gram(Gk[:p, :p], Gk[:p, p:],
                                       lambda sl=sl: tuple(a[sl] for a in scaled()))
            if not cc < COND_LIMIT:
                cyc = None
                notes.append("per-cycle fits unavailable: the regressors are collinear within "
                             "one cycle (standard errors from HAC only)")
                break
            cyc.append(bc)
        if cyc is not None:
            cycle_B = np.stack(cyc)  # (n_cycles, p, m)

    if overwrite_channels:  # residual rows (m, n) over the channels
        E = add_matmul_cols(-B.T, XT, rows[p:])
    else:  # (the same numbers, in a new array)
        E = matmul_cols(-B.T, XT)
        E += rows[p:]
    sw = np.sqrt(w)
    es = np.empty_like(sw)
    sums = []
    for j in range(m):
        np.multiply(E[j], sw, out=es)
        den, lag1 = dot(es, es), dot(es[1:], es[:-1])
        L = _andrews_lags(n, den, lag1) if maxlags is None else int(maxlags)
        sums.append((den, lag1, L))
    E *= w  # (the residuals are not needed any more: the scores' weights w e, in place)
    meats = _hac_meats_rows(XT, E, [L for _, _, L in sums])
    fits = []
    for j, ch in enumerate(channels):
        den, lag1, L = sums[j]  # den = sum w e^2: the residual RMS
        cov = bread @ meats[j] @ bread
        dof_hac = max(1.0, math.floor(1.5 * n / L) - p)
        ch_notes = list(notes)
        tau = _tau_from_sums(den, lag1)
        if tau > n / (4.0 * max(len(slices), 1)):
            ch_notes.append(f"{ch}: residuals correlated over ~{tau:.0f} samples (a large part of "
                            "a cycle): standard errors of slowly varying terms (the mean) may "
                            "be optimistic; analyse a longer record")
        fits.append(LinearFit(
            channel=ch, names=names, params=B[:, j], cov_hac=cov, dof_hac=dof_hac,
            cycle_params=None if cycle_B is None else cycle_B[:, :, j], n_obs=n, window=window,
            cycle_edges=edges, resid_rms=math.sqrt(den / wsum),
            signal_rms=math.sqrt(float(G[p + j, p + j]) / wsum), maxlags=L,
            condition_number=cond, notes=ch_notes, white=residuals_white(lag1, den, n)))
    return fits


def _hac_meats_rows(XT: np.ndarray, WE: np.ndarray, lags: list[int]) -> list[np.ndarray]:
    """:func:`hac_meat_rows` of several channels (scores WE[j] x_i) on one design; channels
    with the same block length share one pass over the design rows."""
    p, n = XT.shape
    out: list = [None] * len(lags)
    groups: dict[int, list[int]] = {}
    for j, L in enumerate(lags):
        if L > 16:
            groups.setdefault(L // 8, []).append(j)
        else:
            out[j] = hac_meat_rows(XT, WE[j], L)
    for b, js in groups.items():
        nb = n // b
        g = np.einsum("pkb,mkb->mkp", XT[:, : nb * b].reshape(p, nb, b),
                      WE[js, : nb * b].reshape(len(js), nb, b), optimize=True)
        for i, j in enumerate(js):
            gj = g[i]
            if n > nb * b:
                gj = np.vstack([gj, (XT[:, nb * b:] @ WE[j, nb * b:])[None, :]])
            Lb = int(math.ceil(lags[j] / b))
            out[j] = bartlett_sum(gj, min(Lb, max(gj.shape[0] - 1, 0)))
    return out


def hac_meat_rows(XT: np.ndarray, we: np.ndarray, maxlags: int) -> np.ndarray:
    """:func:`hac_meat` with the design given as rows, XT of shape (p, n)."""
    L = int(maxlags)
    p, n = XT.shape
    if L > 16:
        b = L // 8
        nb = n // b
        # block sums of the scores: a view (p, nb, b) of the design rows, no copy
        g = np.einsum("pkb,kb->kp", XT[:, : nb * b].reshape(p, nb, b),
                      we[: nb * b].reshape(nb, b), optimize=True)
        if n > nb * b:
            g = np.vstack([g, (XT[:, nb * b:] @ we[nb * b:])[None, :]])
        L = int(math.ceil(L / b))
    else:
        g = (XT * we).T
    L = min(L, max(g.shape[0] - 1, 0))
    return bartlett_sum(g, L)


def _tau_from_sums(den: float, lag1: float) -> float:
    """Integrated correlation time (1 + rho) / (1 - rho) of an AR(1) fit, samples."""
    if den <= 0:
        return 0.0
    rho = min(max(lag1 / den, 0.0), 0.999999)
    return (1.0 + rho) / (1.0 - rho)
