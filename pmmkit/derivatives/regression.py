"""Regression across runs: run-level values -> derivatives, with identifiability checks.

Each run gives a value with a standard error and degrees of freedom (a run mean of a static
test, or a coefficient of a PMM run). A derivative is the coefficient of a regressor in a
linear model across the runs (e.g. Y' = Y0 + Yv v' + Yvvv v'^3 over static drift runs, or
c_r = Yr + Yvvr v0'^2 over yaw-with-drift runs). The fit is statsmodels OLS (static tests, as
in the seed paper) or WLS with weights 1/SE^2 (combining PMM runs of different quality).

Two standard errors are computed, the larger one is used:

* from the scatter of the runs about the fit (OLS/WLS ``bse``; n - p degrees of freedom), which
  sees model error and run-to-run repeatability;
* from the runs' own standard errors propagated through the fit (sandwich G diag(se^2) G^T),
  with Welch-Satterthwaite degrees of freedom.

The larger is used even when the runs look consistent (unlike HAC against per-cycle within a
record, :mod:`pmmkit.fitting.cyclefit`): only the scatter sees an error of each run beyond its own
noise (repeatability of set-up, speed, water), which no diagnostic of a single record shows, and
with the few runs of a captive test a test of the scatter against the propagated SE has little power
(tests/test_se_choice.py).

A run without a standard error (nan: a summary table that gives none) makes the fit unweighted
and leaves only the scatter of the runs about the fit; with no residual degree of freedom
either, the standard error is unknown (nan) and says so.

Identifiability. Terms are admitted in the given order (lower order first) only if, for two
or more terms, one residual degree of freedom remains (a cubic through as many points as terms
fits exactly and says nothing) and the design separates them: the condition number of the
column-equilibrated (weighted) design must stay at or below :data:`IDENTIFIABILITY_COND_LIMIT`
= 100. That is the Belsley-Kuh-Welsch bound of a strong dependency, and it matters for the run
counts of captive tests (5-30 runs) for a reason the standard errors do not show: a model error
of a fraction e of the forces (a term the polynomial lacks, a speed effect, 1-4 % on real tank
data) can move the coefficients of a design with condition number k by up to about k e of
their size, so at k = 100 the terms are no longer told apart. The standard designs stay far
below it (condition numbers 5-21: drift or yaw-drift runs at 0, +-4, +-8 deg for X0, Xvv,
Xvvvv, 5 x 5 drift x rudder grids, 6 x 5 radius x drift grids); drift-with-rudder runs on one
line delta = k beta give 400-4000 for Yvdd after Yvvv. Variance inflation factors (uncentred:
diagonal of the inverse of the equilibrated Gram matrix) are reported with every fit and in
every refusal; they are not the admission rule because even powers of one state are strongly
collinear by nature (VIF 83 for Xvv, Xvvvv over 0, 4, 8 deg, a design that does identify them).
A term that fails is refused with a message saying which runs would identify it; a term found
collinear with a refused one is refused as confounded with it (the test's primary derivative is
kept with a note instead), also when it comes later in the order. The column of a term refused
as confounded stays in the fit, unreported: it carries the one combination of the confounded
terms that the runs do identify, so that the other terms do not absorb it.

Order selection (``orders`` given, the static tests): the terms of the lowest order (and the
constants) are fitted whenever identified; each higher order is then added as a block, and
left out (with every order above it) only if it is not significant by the extra-sum-of-squares
F-test of the added terms (denominator: the residual mean square of the larger fit) at level
:data:`ORDER_ALPHA` = 0.05 *and* leaving it out moves none of the lower-order terms by more than
their standard error (change in estimate). The kept terms then keep the standard errors of the
larger fit where those are larger. Both guards keep the intervals honest: selecting on the
F-test alone, a higher order the runs cannot pin down is dropped with a bias of the lower
orders their intervals do not show, and kept only when noise makes it look large (noisy tank
scenario of tests/test_coverage.py, +-10 deg: coverage of Xvv 0.86, Nv 0.84 and of the kept
Xvvvv 0.60; with the guards all >= 0.93 as without selection). A term left out is listed as
a :class:`Refusal` with ``insignificant=True`` (its value and standard error in the larger fit
are given), without a warning. These tests weigh the runs by their standard errors when every run
has one (only the relative weights matter to an F-test), also in an unweighted fit. The chosen
model is then checked for lack of fit: against the pure
error of replicated runs (runs at the same state) when there are any, otherwise by the F-test
of the next term (``next_term``); and by a runs test on the signs of the residuals ordered by a
state (``order_by``; exact Wald-Wolfowitz distribution, one-sided: too few runs of signs).
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import statsmodels.api as sm
from statsmodels.tools.sm_exceptions import SingularMatrixWarning
from statsmodels.tools.tools import pinv_extended
from scipy import stats

from pmmkit.derivatives.results import Derivative, Refusal
from pmmkit.errors import InputError
from pmmkit.fitting.cyclefit import scale_covariance

__all__ = ["regress_runs", "fit_runs", "FitSpec", "CrossRunFit", "weighted_mean", "runs_test",
           "design_diagnostics", "new_fit_id", "fit_links", "IDENTIFIABILITY_COND_LIMIT",
           "ORDER_ALPHA", "CROSS_RUN_COND_LIMIT"]

# Admission limit of a term: condition number of the column-equilibrated cross-run design
# (see the module docstring for the number).
IDENTIFIABILITY_COND_LIMIT = 100.0
# Level of the F-tests of the order selection and of the lack-of-fit checks.
ORDER_ALPHA = 0.05
# Numerical singularity guard of the joint time-domain fit (pmmkit.derivatives.timedomain),
# whose design rows are the samples of all runs, not the runs.
CROSS_RUN_COND_LIMIT = 1e6
# Residuals below this fraction of the largest |value| are rounding (an exact, noise-free
# fit): no test on them means anything.
_EXACT = 1e-9
# Runs whose candidate regressors agree within this fraction of each regressor's range are
# replicates (same state) for the pure-error lack-of-fit test.
_REPLICATE = 1e-4


_FIT_IDS = itertools.count(1)


def new_fit_id(source: str) -> str:
    """A fresh identifier of one fit (matched within a derivative table only)."""
    return f"{source}#{next(_FIT_IDS)}"


def fit_links(cov: np.ndarray, err: np.ndarray, G: np.ndarray | None = None,
              keys: Sequence | None = None, key_scale: Sequence[float] | None = None,
              source: str = "") -> list[dict]:
    """What each coefficient of one fit needs for the joint covariance of derivatives.

    Parameters
    ----------
    cov : ndarray, shape (p, p)
        The fit's covariance of its coefficients (its correlation is kept).
    err : ndarray, shape (p,)
        The standard errors reported (the diagonal becomes err^2).
    G : ndarray, shape (p, n), optional
        The linear map from the n run values to the coefficients (params = G y).
    keys : sequence of hashable, length n, optional
        The run-level coordinate of each run value (run label, normalisation, channel,
        coefficient).
    key_scale : sequence of float, length n, optional
        y_i = key_scale[i] * coordinate_i (e.g. the harmonic scale a^p of
        :func:`pmmkit.derivatives.pmm.combine_on_amplitude`); default 1.
    source : str
        For the fit identifier.

    Returns
    -------
    list of dict
        Per coefficient the :class:`~pmmkit.derivatives.results.Derivative` fields
        ``fit_id``, ``fit_index``, ``fit_cov`` and ``influence``.
    """
    err = np.asarray(err, dtype=float)
    p = err.size
    C = np.asarray(cov, dtype=float) if cov is not None else np.full((p, p), math.nan)
    if not np.all(np.isfinite(C)):
        C = np.diag(np.where(np.isfinite(np.diag(C)), np.diag(C), 1.0))  # unknown: no links
    C = scale_covariance(C, err)
    fid = new_fit_id(source)
    out = []
    for k in range(p):
        infl = ()
        if G is not None and keys is not None:
            sc = np.ones(len(keys)) if key_scale is None else np.asarray(key_scale, dtype=float)
            infl = tuple((keys[i], float(G[k, i] * sc[i])) for i in range(len(keys)))
        out.append({"fit_id": fid, "fit_index": k, "fit_cov": tuple(float(x) for x in C[k]),
                    "influence": infl})
    return out


def _cond(X: np.ndarray) -> float:
    s = np.linalg.norm(X, axis=0)
    if np.any(s == 0) or X.shape[0] < X.shape[1]:
        return math.inf
    sv = np.linalg.svd(X / s, compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf


def design_diagnostics(X: np.ndarray, names: Sequence[str]) -> tuple[float, dict[str, float]]:
    """Condition number of the column-equilibrated design and the uncentred VIFs.

    Parameters
    ----------
    X : ndarray, shape (n, p)
        Design (weighted when the fit is), one column per term.
    names : sequence of str
        Term names of the columns.

    Returns
    -------
    cond : float
        Ratio of the extreme singular values of X with unit-norm columns (inf if singular).
    vif : dict of str to float
        Variance inflation factor of each term: diagonal of the inverse Gram matrix of the
        unit-norm columns (1 for a column orthogonal to the others; inf if singular).
    """
    cond = _cond(X)
    if not cond < 1e12:
        return cond, {nm: math.inf for nm in names}
    Xs = X / np.linalg.norm(X, axis=0)
    inv = np.linalg.inv(Xs.T @ Xs)
    return cond, {nm: float(abs(v)) for nm, v in zip(names, np.diag(inv))}


def _confounded(Xs: np.ndarray, names: list[str]) -> list[str]:
    """Admitted terms that take part in the near-collinearity with the last column."""
    norms = np.linalg.norm(Xs, axis=0)
    if norms[-1] == 0:
        return []  # a zero column (no variation of that state) confounds nothing
    keep = norms > 0
    _, _, vt = np.linalg.svd(Xs[:, keep] / norms[keep], full_matrices=True)
    vec = np.zeros(len(names))
    vec[keep] = vt[-1]  # (a) null vector of the equilibrated design
    vec /= np.max(np.abs(vec))
    return [nm for nm, c in zip(names[:-1], vec[:-1]) if abs(c) > 0.05]


def runs_test(residuals, order_by) -> dict | None:
    """Runs test on the signs of residuals ordered by a state (systematic residuals).

    Parameters
    ----------
    residuals : array, length n
        Residuals of a fit across runs.
    order_by : array or sequence of arrays
        The state(s) to order the runs by (several: the first is the primary key).

    Returns
    -------
    dict or None
        ``runs`` (number of runs of equal sign), ``expected`` (1 + 2 n+ n- / n), ``n_pos``,
        ``n_neg`` and ``p``: the exact one-sided probability (Wald-Wolfowitz distribution) of
        as few runs or fewer when the signs are in random order. None when every residual has
        the same sign or is zero (rounding-level residuals are taken as zero).
    """
    r = np.asarray(residuals, dtype=float)
    keys = [np.asarray(k, dtype=float) for k in (order_by if isinstance(order_by, (list, tuple))
                                                  else [order_by])]
    order = np.lexsort(keys[::-1])
    r = r[order]
    tiny = _EXACT * float(np.max(np.abs(r))) if r.size else 0.0
    signs = r[np.abs(r) > tiny] > 0
    n1 = int(np.count_nonzero(signs))
    n2 = int(signs.size - n1)
    if n1 == 0 or n2 == 0:
        return None
    runs = 1 + int(np.count_nonzero(signs[1:] != signs[:-1]))
    total = math.comb(n1 + n2, n1)
    c = math.comb
    prob = 0.0
    for R in range(2, runs + 1):  # exact distribution of the number of runs
        k = R // 2
        if R % 2 == 0:
            ways = 2 * c(n1 - 1, k - 1) * c(n2 - 1, k - 1)
        else:
            ways = c(n1 - 1, k - 1) * c(n2 - 1, k) + c(n1 - 1, k) * c(n2 - 1, k - 1)
        prob += ways / total
    return {"test": "runs test on the residual signs", "runs": runs,
            "expected": 1.0 + 2.0 * n1 * n2 / (n1 + n2), "n_pos": n1, "n_neg": n2,
            "p": min(prob, 1.0)}


class _WLSFit:
    """``statsmodels.WLS(y, X, weights=w).fit()`` (the pseudo-inverse, the non-robust
    covariance) by the same numpy operations in the same order, so the same bits: ``params``,
    ``resid``, ``bse``, ``cov_params()``.

    A campaign's combination makes hundreds of these fits of a few runs each, and most of
    statsmodels' time there went to its model and data handling (~0.3 ms a fit). Inputs
    with a non-finite value, which statsmodels refuses in its own words, go to statsmodels.
    """

    def __init__(self, y, X, w):
        self.model = None
        y, X = np.asarray(y, dtype=float), np.asarray(X, dtype=float)
        w = np.asarray(w, dtype=float)
        if (X.ndim != 2 or y.ndim != 1 or w.shape != y.shape
                or not (np.isfinite(X).all() and np.isfinite(y).all()
                        and np.isfinite(w).all())):
            self.model = sm.WLS(y, X, weights=w).fit()
            return
        sw = np.sqrt(w)
        wexog, wendog = sw[:, None] * X, y * sw
        pinv_wexog, singular = pinv_extended(wexog)
        self._normalized_cov = np.dot(pinv_wexog, np.transpose(pinv_wexog))
        rank = np.linalg.matrix_rank(np.diag(singular))
        if rank < wexog.shape[1]:
            warnings.warn("The design matrix is rank-deficient. The model parameters are not "
                          "uniquely determined.", SingularMatrixWarning, stacklevel=3)
        self.params = np.dot(pinv_wexog, wendog)
        wresid = wendog - np.dot(wexog, self.params)
        with np.errstate(divide="ignore", invalid="ignore"):
            # no residual degree of freedom: inf or nan, as statsmodels' scale, said by the
            # callers that read a standard error from it (not a numpy warning here)
            self._scale = np.dot(wresid, wresid) / (float(wexog.shape[0]) - rank)
        self.resid = y - np.dot(X, self.params)

    def cov_params(self) -> np.ndarray:
        if self.model is not None:
            return np.asarray(self.model.cov_params())
        return self._normalized_cov * self._scale

    @property
    def bse(self) -> np.ndarray:
        if self.model is not None:
            return np.asarray(self.model.bse)
        return np.sqrt(np.diag(self.cov_params()))

    def __getattr__(self, name):  # params, resid of the statsmodels fallback
        model = self.__dict__.get("model")
        if model is None:
            raise AttributeError(name)
        return getattr(model, name)


def _wls(y, w, X):
    """Weighted least squares: params, weighted RSS, standard errors (statsmodels')."""
    if X.shape[1] == 0:
        return np.zeros(0), float(np.sum(w * y * y)), np.zeros(0)
    res = _WLSFit(y, X, w)
    rss = float(np.sum(w * np.asarray(res.resid) ** 2))
    bse = np.asarray(res.bse) if y.size > X.shape[1] else np.full(X.shape[1], math.nan)
    return np.asarray(res.params), rss, bse


def _f_test(rss_small, rss_big, q, df, tiny) -> tuple[float, float]:
    """(F, p) of q added terms; an exact larger fit: p = 0 if the smaller misses, else 1."""
    if rss_big <= tiny:
        return (math.inf, 0.0) if rss_small > 100.0 * tiny else (math.nan, 1.0)
    F = max(rss_small - rss_big, 0.0) / q / (rss_big / df)
    return float(F), float(stats.f.sf(F, q, df))


@dataclass
class CrossRunFit:
    """A cross-run regression with its identifiability and model checks.

    Attributes
    ----------
    derivatives : list of Derivative
    refused : list of Refusal
        Unidentified terms, and terms left out by the order selection (``insignificant``).
    names : list of str
        Terms of the final fit, in order.
    labels : tuple of str
        Runs used.
    params : ndarray
        Coefficients of the final fit.
    residuals : ndarray
        y - X params (unweighted), per run.
    fitted : ndarray
        X params, per run.
    cond : float
        Condition number of the equilibrated (weighted) final design.
    vif : dict of str to float
        Uncentred variance inflation factors of the final design.
    selection : list of dict
        Order selection: per tested order the terms, F, p, degrees of freedom and the verdict.
    lack_of_fit : dict or None
        Lack-of-fit test of the final model (pure error or an added next term): test, F, p,
        dof.
    runs_test : dict or None
        :func:`runs_test` of the residuals.
    exact : bool
        The residuals are at rounding level (noise-free data): no test was made.
    confounded : list of str
        Terms of ``names`` refused as confounded: their columns stay in the fit for the one
        combination the runs identify, and they are not reported.
    """

    derivatives: list
    refused: list
    names: list
    labels: tuple = ()
    params: np.ndarray = field(default_factory=lambda: np.zeros(0))
    residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fitted: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cond: float = math.nan
    vif: dict = field(default_factory=dict)
    selection: list = field(default_factory=list)
    lack_of_fit: dict | None = None
    runs_test: dict | None = None
    exact: bool = False
    confounded: list = field(default_factory=list)

    def systematic(self, alpha: float = ORDER_ALPHA) -> str | None:
        """Why the residuals look systematic (statistically), or None.

        The lack-of-fit test decides when there is one (p < alpha); without it, the runs
        test (p < alpha). Whether they matter is :attr:`relative_residual`.
        """
        lof, rt = self.lack_of_fit, self.runs_test
        parts = []
        if lof is not None and lof["p"] < alpha:
            parts.append(f"{lof['test']} p = {lof['p']:.2g}")
        if rt is not None and rt["p"] < alpha and (lof is None or parts):
            parts.append(f"{rt['test']} p = {rt['p']:.2g} ({rt['runs']} runs of signs, "
                         f"{rt['expected']:.3g} expected)")
        return "; ".join(parts) or None

    @property
    def relative_residual(self) -> float:
        """Largest |residual| as a fraction of the largest |value| fitted."""
        top = float(np.max(np.abs(self.residuals + self.fitted))) if self.residuals.size else 0.0
        return float(np.max(np.abs(self.residuals))) / top if top > 0 else 0.0

    def to_dict(self) -> dict:
        """Diagnostics for JSON: terms, condition number, VIFs, order tests, model checks."""
        return {"terms": list(self.names), "confounded_in_fit": list(self.confounded),
                "runs": list(self.labels),
                "condition_number": self.cond, "vif": dict(self.vif),
                "order_selection": list(self.selection), "lack_of_fit": self.lack_of_fit,
                "runs_test": self.runs_test, "exact_fit": self.exact,
                "max_abs_residual": (float(np.max(np.abs(self.residuals)))
                                     if self.residuals.size else None),
                "relative_residual": self.relative_residual}


def _welch(g2s2: np.ndarray, dof: np.ndarray) -> float:
    """Welch-Satterthwaite degrees of freedom of sum_i g_i^2 s_i^2."""
    num = float(g2s2.sum()) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        den = float(np.sum(np.where(np.isfinite(dof) & (dof > 0), g2s2 ** 2 / dof, 0.0)))
    return num / den if den > 0 else math.inf


@dataclass(frozen=True)
class FitSpec:
    """One cross-run regression (:func:`fit_runs`): the run values, the candidate terms and
    how to fit and check them.

    Attributes
    ----------
    y : sequence of float, length n
        Run values, dimensionless (prime force or moment coefficients: a run mean of a static
        test, or a coefficient of a PMM run).
    se : sequence of float, length n
        Their standard errors, same units as ``y`` (nan: the run gives none).
    dof : sequence of float, length n
        Their degrees of freedom (inf: known exactly).
    labels : sequence of str, length n
        Run labels.
    columns : sequence of (str, ndarray of length n)
        Candidate terms in order of priority (lower order first): the derivative's name and
        its regressor, dimensionless (a product of prime states, e.g. v'^3).
    source : str
        Test kind (for the result rows and messages).
    method : str
        Method description for the result rows.
    weighted : bool
        WLS with weights 1/se^2 (True) or OLS (False).
    hints : dict of str to str, optional
        Term name -> what data would identify the term (used when it is refused).
    required : sequence of str
        Terms whose refusal is an input error (the test's primary derivatives).
    notes : sequence of str
        Added to every derivative.
    protected : sequence of str
        Terms kept (with a note) when a later term is found confounded with them, like the
        ``required`` ones but without the error when they themselves are not identified.
    orders : dict of str to int, optional
        Polynomial order of each term (number of states it multiplies; 0 for a constant).
        Given: the order selection of the module docstring, the lack-of-fit checks and the
        runs test of the final model.
    next_term : (str, ndarray) or callable, optional
        Description and regressor (dimensionless, length n) of the next-order term, for the
        lack-of-fit F-test when no run is replicated; a callable gets the final term names
        and returns them (or None).
    order_by : ndarray or sequence of ndarray, optional
        State(s) that order the runs for the runs test (prime states or angles, any unit).
    states : ndarray, shape (n, k), optional
        The test state of each run (e.g. v', delta in rad, r', U in m/s): runs at the same
        state are replicates, whose scatter is the pure error of the lack-of-fit test.
    alpha : float
        Level of the order-selection F-tests (a probability).
    keys : sequence of hashable, length n, optional
        The run-level coordinate of each value (:func:`fit_links`), for the joint covariance
        of the derivatives.
    key_scale : sequence of float, length n, optional
        y_i = key_scale[i] * coordinate_i (:func:`fit_links`); default 1.
    """

    y: Sequence[float]
    se: Sequence[float]
    dof: Sequence[float]
    labels: Sequence[str]
    columns: Sequence[tuple[str, np.ndarray]]
    source: str
    method: str
    weighted: bool
    hints: dict | None = None
    required: Sequence[str] = ()
    notes: Sequence[str] = ()
    protected: Sequence[str] = ()
    orders: dict | None = None
    next_term: tuple[str, np.ndarray] | Callable | None = None
    order_by: np.ndarray | Sequence[np.ndarray] | None = None
    states: np.ndarray | None = None
    alpha: float = ORDER_ALPHA
    keys: Sequence | None = None
    key_scale: Sequence[float] | None = None


def regress_runs(y: Sequence[float], se: Sequence[float], dof: Sequence[float],
                 labels: Sequence[str], columns: Sequence[tuple[str, np.ndarray]], *,
                 source: str, method: str, weighted: bool, hints: dict | None = None,
                 required: Sequence[str] = (), notes: Sequence[str] = (),
                 keys: Sequence | None = None, key_scale: Sequence[float] | None = None
                 ) -> tuple[list[Derivative], list[Refusal]]:
    """Fit run-level values on regressors and report the coefficients as derivatives.

    :func:`fit_runs` without order selection; returns only its derivatives and refusals.

    Parameters
    ----------
    y, se, dof, labels, columns, source, method, weighted, hints, required, notes, keys,
    key_scale
        As the fields of :class:`FitSpec`.

    Returns
    -------
    derivatives : list of Derivative
    refused : list of Refusal

    Raises
    ------
    InputError
        A required term is not identified by the runs.
    """
    fit = fit_runs(FitSpec(y, se, dof, labels, columns, source=source, method=method,
                           weighted=weighted, hints=hints, required=required, notes=notes,
                           keys=keys, key_scale=key_scale))
    return fit.derivatives, fit.refused


def fit_runs(spec: FitSpec) -> CrossRunFit:
    """Cross-run regression with identifiability checks, optional order selection and
    lack-of-fit checks.

    Every derivative carries the fit's covariance row (``fit_cov``: the correlation of the
    propagated covariance G diag(se^2) G^T, or of the scatter covariance when a run has no
    standard error, scaled to the reported SEs) and, with ``spec.keys``, its ``influence`` on
    the run-level coordinates (:func:`fit_links`).

    Parameters
    ----------
    spec : FitSpec
        The run values, the candidate terms and the options of the fit.

    Returns
    -------
    CrossRunFit

    Raises
    ------
    InputError
        A required term is not identified by the runs.
    """
    rv = _run_values(spec)
    adm = _admit_terms(spec, rv)
    chosen, selection, full_design = _order_tests(spec, rv, adm)
    if not chosen:
        return CrossRunFit([], adm.refused, [], rv.labels, selection=selection)
    X = np.column_stack([c for _, c in chosen])
    est = _estimates(rv.y, X, rv.wts, rv.s, rv.nu, rv.unknown)
    if full_design is not None:
        _keep_full_errors(rv, full_design, chosen, est)
    out = _fit_derivatives(spec, rv, adm, chosen, est)
    return _packaged(spec, rv, adm, chosen, X, est[0], out, selection)


@dataclass
class _RunValues:
    """The run values of one fit with the weights of the fit and of its tests."""

    y: np.ndarray
    s: np.ndarray  # standard errors, floored (finite weights)
    nu: np.ndarray
    unknown: bool  # a run has no standard error
    labels: tuple
    wts: np.ndarray  # weights of the fit
    sw: np.ndarray  # square roots of the normalised fit weights (the design's metric)
    w: np.ndarray  # normalised weights of the tests
    tiny: float  # weighted RSS at rounding level


def _run_values(spec: FitSpec) -> _RunValues:
    """The run values of ``spec`` as arrays, with floored standard errors and the weights."""
    y = np.asarray(spec.y, dtype=float)
    n = y.size
    s = np.asarray(spec.se, dtype=float)
    # a run without a standard error (nan): no weights, no propagated error, scatter only
    unknown = bool(n) and not bool(np.all(np.isfinite(s)))
    floor = 1e-12 * max(float(np.max(np.abs(y))) if n else 0.0, 1e-140)  # 1/s^2 stays finite
    s = np.where(np.isfinite(s) & (s > floor), s, floor)
    nu = np.asarray(spec.dof, dtype=float)
    wts = 1.0 / s ** 2 if spec.weighted and not unknown else np.ones(n)
    sw = np.sqrt(wts / wts.max()) if n else wts
    # the tests weigh each run by its own standard error when every run has one, also for an
    # OLS fit: run means of records are often heteroscedastic (noise grows with the force),
    # and an unweighted F-test would then find a higher order in the noisiest runs
    w = 1.0 / s ** 2 if not unknown else np.ones(n)
    w = w / w.max() if n else w
    tiny = n * (_EXACT * (float(np.max(np.abs(y * np.sqrt(w)))) if n else 0.0)) ** 2
    return _RunValues(y, s, nu, unknown, tuple(spec.labels), wts, sw, w, tiny)


@dataclass
class _Admission:
    """The terms admitted by the identifiability checks, and what was refused and why."""

    chosen: list
    refused: list
    term_notes: dict
    nuisance: set  # in the fit for a combination, not reported


def _collinear_partner(Xw, names, name, sw, collinear, limit):
    """(name, why) of an earlier refused term that the admitted design with ``name`` cannot
    tell apart from it, or None."""
    for other, ocol, owhy in collinear:
        X2 = np.column_stack([Xw, ocol * sw])
        if not _cond(X2) <= limit and name in _confounded(X2, names + [other]):
            return (other, owhy)
    return None


def _admit_terms(spec: FitSpec, rv: _RunValues) -> _Admission:
    """Admit the candidate terms in order by the condition number of the equilibrated design
    (module docstring); refuse the others with the VIF and what would identify them."""
    source, required, labels, sw, n = spec.source, spec.required, rv.labels, rv.sw, rv.y.size
    hints = spec.hints or {}
    keep = set(required) | set(spec.protected)
    adm = _Admission([], [], {}, set())
    collinear: list[tuple[str, np.ndarray, str]] = []  # refused for collinearity
    limit = IDENTIFIABILITY_COND_LIMIT
    for name, col in spec.columns:
        col = np.asarray(col, dtype=float)
        trial = adm.chosen + [(name, col)]
        names = [nm for nm, _ in trial]
        p = len(trial)
        X = np.column_stack([c for _, c in trial])
        need = p + (1 if p >= 2 else 0)
        Xw = X * sw[:, None]
        cond = _cond(Xw)
        partner = None
        if n >= need and cond <= limit:
            # a term collinear with one refused earlier stands in for it: refused too
            partner = _collinear_partner(Xw, names, name, sw, collinear, limit)
            if partner is None:
                adm.chosen = trial
                continue
            if name in keep:
                adm.term_notes.setdefault(name, []).append(
                    f"includes the effect of {partner[0]}, which these runs do not identify "
                    f"({partner[1]})")
                adm.chosen = trial
                continue
        why = hints.get(name, "the runs do not separate it from the other terms")
        if n < need and n >= p and name not in hints:
            why = f"needs at least {need} runs (have {n}) to leave a residual check"
        if partner is not None:
            adm.refused.append(Refusal(name, source, f"confounded with {partner[0]}: {why}",
                                       labels))
            continue
        detail = ""
        if math.isfinite(cond) and cond > limit:
            vif = design_diagnostics(Xw, names)[1][name]
            detail = (f" (condition number of the equilibrated design with it {cond:.3g} > "
                      f"{limit:g}, VIF {vif:.3g})")
        if name in required:
            raise InputError(f"{source}: {name} cannot be estimated from runs "
                             f"{', '.join(labels)}: {why}{detail}")
        adm.refused.append(Refusal(name, source, why + detail, labels))
        if not cond <= limit:
            collinear.append((name, col, why))
            _absorb(adm, Xw, names, name, why, keep, source, labels)
    return adm


def _absorb(adm: _Admission, Xw, names, name, why, keep, source, labels) -> None:
    """The admitted terms confounded with the refused ``name`` absorb its effect: a kept one
    gets a note, any other is refused as confounded (its column stays in the fit)."""
    # the refused column is (nearly) a combination of admitted ones; a confounded column
    # stays in the fit (not reported), carrying the one combination the runs do identify, so
    # that the other terms do not absorb it
    for other in _confounded(Xw, names):
        if other in keep:
            adm.term_notes.setdefault(other, []).append(
                f"includes the effect of {name}, which these runs do not identify ({why})")
        elif other not in adm.nuisance:
            adm.nuisance.add(other)
            adm.refused.append(Refusal(other, source, f"confounded with {name}: {why}",
                                       labels))


def _order_tests(spec: FitSpec, rv: _RunValues, adm: _Admission):
    """(chosen terms, order tests, the admitted design when orders were left out, else None)
    of the order selection; the terms left out are added to ``adm.refused``."""
    chosen = adm.chosen
    selection: list[dict] = []
    full_design = None
    if spec.orders is not None and chosen:
        admitted = chosen
        chosen, selection, dropped = _select_orders(rv.y, rv.w, chosen, spec.orders,
                                                    spec.alpha, rv.tiny, spec.source,
                                                    rv.labels)
        adm.refused += dropped
        if len(chosen) < len(admitted):
            full_design = admitted
    return chosen, selection, full_design


def _keep_full_errors(rv: _RunValues, full_design, chosen, est) -> None:
    """Give the kept terms the larger standard errors of the fit with the left-out orders
    (in place, in ``est``)."""
    _, err, dfs, hows, _, _ = est
    # a higher order was left out: the kept terms keep the uncertainty of the fit with
    # it, so leaving out a term the runs cannot pin down does not narrow their intervals
    Xf = np.column_stack([c for _, c in full_design])
    _, err_f, dfs_f, hows_f, _, _ = _estimates(rv.y, Xf, rv.wts, rv.s, rv.nu, rv.unknown)
    pos = {nm: i for i, (nm, _) in enumerate(full_design)}
    for k, (name, _) in enumerate(chosen):
        j = pos[name]
        if err_f[j] > err[k]:
            err[k], dfs[k] = err_f[j], dfs_f[j]
            hows[k] = hows_f[j] + (" in the fit with the order(s) left out (their "
                                   "uncertainty kept)")


def _fit_derivatives(spec: FitSpec, rv: _RunValues, adm: _Admission, chosen, est
                     ) -> list[Derivative]:
    """The reported terms of the final fit as derivatives (the nuisance terms left out)."""
    params, err, dfs, hows, Gmap, cov_fit = est
    n, p = rv.y.size, len(chosen)
    unknown, labels = rv.unknown, rv.labels
    links = fit_links(cov_fit, err, Gmap, spec.keys, spec.key_scale, spec.source)
    out = []
    for k, (name, _) in enumerate(chosen):
        if name in adm.nuisance:
            continue
        gap = ""
        if unknown:
            without = [lab for lab, x in zip(labels, np.asarray(spec.se, dtype=float))
                       if not math.isfinite(x)]
            gap = (f"runs without a standard error ({', '.join(without[:4])}"
                   f"{' ...' if len(without) > 4 else ''})")
            hows[k] = hows[k].replace("{gap}", gap)
        extra = ((f"standard error unknown: {gap} and no more runs than terms; give the "
                  "runs' standard errors or more runs",) if unknown and n <= p else ())
        out.append(Derivative(name=name, value=float(params[k]), std_error=float(err[k]),
                              dof=float(dfs[k]), source=spec.source, runs=labels,
                              method=f"{spec.method}; SE from {hows[k]}",
                              notes=tuple(spec.notes) + tuple(adm.term_notes.get(name, ()))
                              + extra, **links[k]))
    return out


def _packaged(spec: FitSpec, rv: _RunValues, adm: _Admission, chosen, X, params, out,
              selection) -> CrossRunFit:
    """The final fit with its design diagnostics and model checks."""
    y, w, tiny = rv.y, rv.w, rv.tiny
    resid = y - X @ params
    names = [nm for nm, _ in chosen]
    cond, vif = design_diagnostics(X * rv.sw[:, None], names)
    _, rss, _ = _wls(y, w, X)  # in the metric of the tests
    exact = rss <= tiny
    fit = CrossRunFit(out, adm.refused, names, rv.labels, params=params, residuals=resid,
                      fitted=X @ params, cond=cond, vif=vif, selection=selection, exact=exact,
                      confounded=[nm for nm in names if nm in adm.nuisance])
    if spec.orders is not None and not exact:
        fit.lack_of_fit = _lack_of_fit(y, w, X, names, rss, spec.states, spec.next_term, tiny)
    if spec.order_by is not None and not exact:
        fit.runs_test = runs_test(resid, spec.order_by)
    return fit


def _estimates(y, X, wts, s, nu, unknown):
    """Coefficients, standard errors, their dof and where each SE came from (the larger of
    the scatter about the fit and the propagated run SEs; the scatter only when a run has
    none, ``unknown``, marked '{gap}'), the map G (params = G y) and the fit's covariance
    (propagated G diag(s^2) G^T; the scatter's when ``unknown``)."""
    n, p = X.shape
    # propagated: G = (X^T W X)^-1 X^T W, params = G y
    XtW = X.T * wts
    G = np.linalg.solve(XtW @ X, XtW)
    params = G @ y
    g2s2 = (G ** 2) * s ** 2
    se_prop = np.sqrt(g2s2.sum(axis=1))
    dof_prop = np.array([_welch(g2s2[k], nu) for k in range(p)])
    cov_fit = (G * s ** 2) @ G.T
    if n > p:
        res = _WLSFit(y, X, wts)
        params = np.asarray(res.params)
        se_res = np.asarray(res.bse)
        dof_res = float(n - p)
        if unknown:
            cov_fit = np.asarray(res.cov_params())
    else:
        se_res = np.zeros(p)
        dof_res = math.nan
        if unknown:
            cov_fit = np.full((p, p), math.nan)
    err, dfs, hows = np.zeros(p), np.zeros(p), []
    for k in range(p):
        if unknown and n > p:
            err[k], dfs[k] = se_res[k], dof_res
            hows.append("scatter of the runs about the fit ({gap})")
        elif unknown:
            err[k], dfs[k] = math.nan, math.nan
            hows.append("nowhere: unknown, {gap} and no more runs than terms")
        elif se_res[k] > se_prop[k]:
            err[k], dfs[k] = se_res[k], dof_res
            hows.append("scatter of the runs about the fit")
        else:
            err[k], dfs[k] = se_prop[k], dof_prop[k]
            hows.append("run standard errors propagated")
    return params, err, dfs, hows, G, cov_fit


def _select_orders(y, w, chosen, orders, alpha, tiny, source, labels):
    """Order selection (module docstring): the kept terms, the tests, the terms left out."""
    order = {nm: int(orders.get(nm, 0)) for nm, _ in chosen}
    positive = [o for o in order.values() if o > 0]
    if not positive:
        return chosen, [], []
    base = min(positive)
    kept = [t for t in chosen if order[t[0]] <= base]
    levels = sorted({o for o in order.values() if o > base})
    selection, dropped = [], []
    for i, lev in enumerate(levels):
        block = [t for t in chosen if order[t[0]] == lev]
        Xs = (np.column_stack([c for _, c in kept]) if kept else np.zeros((y.size, 0)))
        Xb = np.column_stack([Xs] + [c for _, c in block])
        ps, rss_s, bse_s = _wls(y, w, Xs)
        pb, rss_b, bse = _wls(y, w, Xb)
        q, df = len(block), y.size - Xb.shape[1]
        F, pval = _f_test(rss_s, rss_b, q, df, tiny)
        significant = pval < alpha
        # change in estimate: how far leaving the block out moves each lower-order term, in
        # its standard error (an insignificant block the lower terms still lean on is kept)
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.abs(pb[:Xs.shape[1]] - ps) / bse_s
        shift = float(np.nanmax(shift)) if shift.size and not np.all(np.isnan(shift)) else 0.0
        if rss_b <= tiny:
            shift = 0.0  # exact fits: the F-test alone decides
        leaned_on = shift > 1.0
        values = {nm: (float(pb[Xs.shape[1] + j]), float(bse[Xs.shape[1] + j]))
                  for j, (nm, _) in enumerate(block)}
        selection.append({"order": lev, "terms": [nm for nm, _ in block], "F": F, "p": pval,
                          "dof": [q, df], "shift_in_se": shift,
                          "kept": bool(significant or leaned_on),
                          "why": ("significant" if significant else
                                  "not significant, but leaving it out moves the lower orders "
                                  "by more than their SE" if leaned_on else
                                  "not significant and negligible for the lower orders"),
                          "values": {k: list(v) for k, v in values.items()}})
        if significant or leaned_on:
            kept += block
            continue
        test = (f"F-test of the order-{lev} term{'s' if q > 1 else ''} "
                f"{', '.join(values)} added to the lower orders p = {pval:.2g} >= {alpha:g}, "
                f"and leaving {'them' if q > 1 else 'it'} out moves the lower-order terms by "
                f"{shift:.2g} of their SE at most")
        for nm, (val, err) in values.items():
            dropped.append(Refusal(nm, source, f"not significant, left out by the order "
                                   f"selection: {test} ({nm} = {val:.3g} +- {err:.2g} in that "
                                   "fit); runs further out or repeated runs would resolve it",
                                   labels, insignificant=True))
        for nm, _ in chosen:
            if order[nm] > lev:
                dropped.append(Refusal(nm, source, f"not tested: the order-{lev} terms below "
                                       f"it are not significant ({test})", labels,
                                       insignificant=True))
        break
    names = {nm for nm, _ in kept}
    return [t for t in chosen if t[0] in names], selection, dropped


def _lack_of_fit(y, w, X, names, rss, states, next_term, tiny) -> dict | None:
    """Lack-of-fit test of the final model: pure error of replicated runs, else the F-test of
    an added next-order term."""
    n, p = X.shape
    g = n
    if states is not None:
        states = np.asarray(states, dtype=float).reshape(n, -1)
        scale = np.max(np.abs(states), axis=0)
        scale[scale == 0] = 1.0
        _, group = np.unique(np.round(states / scale / _REPLICATE), axis=0,
                             return_inverse=True)
        group = group.ravel()
        g = int(group.max()) + 1
    if n - g >= 1 and g - p >= 1:
        wsum = np.bincount(group, w)
        mean = np.bincount(group, w * y) / wsum
        ss_pe = float(np.sum(w * (y - mean[group]) ** 2))
        df_lof, df_pe = g - p, n - g
        if ss_pe <= tiny:
            F, pval = (math.inf, 0.0) if rss - ss_pe > 100.0 * tiny else (math.nan, 1.0)
        else:
            F = max(rss - ss_pe, 0.0) / df_lof / (ss_pe / df_pe)
            pval = float(stats.f.sf(F, df_lof, df_pe))
        return {"test": f"lack-of-fit F-test against the pure error of {n - g} replicated "
                        "run(s)", "F": float(F), "p": pval, "dof": [df_lof, df_pe]}
    if callable(next_term):
        next_term = next_term(names)
    if next_term is None or n < p + 2:
        return None
    desc, col = next_term
    Xb = np.column_stack([X, np.asarray(col, dtype=float)])
    if not _cond(Xb * np.sqrt(w)[:, None]) < CROSS_RUN_COND_LIMIT:
        return None  # (collinearity only costs the test power; a singular design has none)
    _, rss_b, _ = _wls(y, w, Xb)
    F, pval = _f_test(rss, rss_b, 1, n - p - 1, tiny)
    return {"test": f"lack-of-fit F-test of an added {desc} term", "F": F, "p": pval,
            "dof": [1, n - p - 1]}


def weighted_mean(y, se, dof, labels, name: str, *, source: str, method: str,
                  notes: Sequence[str] = (), keys: Sequence | None = None) -> Derivative:
    """Inverse-variance weighted mean of run values (a regression on a constant); ``keys``:
    the run-level coordinates of the values (:func:`fit_links`)."""
    ders, _ = regress_runs(y, se, dof, labels, [(name, np.ones(len(y)))], source=source,
                           method=method, weighted=True, required=(name,), notes=notes,
                           keys=keys)
    return ders[0]
