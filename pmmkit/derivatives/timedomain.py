"""Joint time-domain least squares of the force model over several runs (yaw with drift).

In a yaw-with-drift test the sway velocity is not constant when the mechanism keeps the
velocity along its path (|V| = U sqrt(1 + q^2), v = -|V| sin(beta) varies at 2w), so run-level
coefficients at a "constant v0" mix Yv (v - v0) into the r^2 term and bias Yvrr, Nvrr. Fitting
the hydrodynamic model

    F' = F0 + Fv v' + Fr r' + Frdot rdot' + Fvrr v' r'^2 + Frrr r'^3 + Fvvr v'^2 r' + Fvvv v'^3
    X' = X0 + Xvv v'^2 + Xrr r'^2 + Xvr v' r' + Xvvvv v'^4

directly to the actual v'(t), r'(t), rdot'(t) of all runs at once removes that bias. Each run keeps
its own wave sinusoids (and, when the drift angles are all on one side and the odd static part
cannot be fitted, its own constant). The normal equations are accumulated run by run and cycle
by cycle (never stacking the records). Standard errors: HAC (Newey-West per run, summed over the
independent runs) and a delete-one-cycle-group jackknife (cycle k of every run removed
together; the pseudo-values play the role of the per-cycle estimates), chosen as for a single
record (:mod:`pmmkit.fitting.cyclefit`): the larger one, or, when the residuals are white (the lag-1
autocorrelation pooled over the runs, sum e_i e_(i-1) / sum e_i^2 over all of them, not
significantly positive), HAC unless the jackknife one is significantly larger.
"""

from __future__ import annotations

import math

import numpy as np

from pmmkit.fitting._rows import dot, matmul_cols, slice_grams_t, slice_grams_t_scaled
from pmmkit.fitting.cyclefit import (COND_LIMIT, CoefficientEstimate, cycle_slices, hac_maxlags,
                             hac_meat_rows, residuals_white, trapezoid_weights)
from pmmkit.derivatives.regression import CROSS_RUN_COND_LIMIT, fit_links
from pmmkit.derivatives.results import Derivative, Refusal
from pmmkit.derivatives.runs import PreparedRun
from pmmkit.derivatives.speed_scaling import speed_exponent, speed_ratio

__all__ = ["joint_fit", "yaw_drift_terms"]


def yaw_drift_terms(channel: str, odd_static: bool, symmetric: bool):
    """Candidate (name, column function of the prime states) of a channel, in priority order."""
    F = channel
    if F == "X":
        return [("X0", lambda s: np.ones_like(s["v"])), ("Xvv", lambda s: s["v"] ** 2),
                ("Xrr", lambda s: s["r"] ** 2), ("Xvr", lambda s: s["v"] * s["r"]),
                ("Xvvvv", lambda s: (s["v"] * s["v"]) ** 2)]
    out = []
    if odd_static and not symmetric:
        out.append((f"{F}0", lambda s: np.ones_like(s["v"])))
    if odd_static:
        out.append((f"{F}v", lambda s: s["v"]))
    out += [(f"{F}r", lambda s: s["r"]), (f"{F}rdot", lambda s: s["rdot"]),
            (f"{F}vrr", lambda s: s["v"] * s["r"] ** 2),
            (f"{F}rrr", lambda s: s["r"] ** 2 * s["r"]),
            (f"{F}vvr", lambda s: s["v"] ** 2 * s["r"])]
    if odd_static:
        out.append((f"{F}vvv", lambda s: s["v"] ** 2 * s["v"]))
    return out


def _cond_null(G: np.ndarray):
    d = np.sqrt(np.diag(G))
    if np.any(d == 0):
        i = int(np.argmin(d))
        null = np.zeros(G.shape[0])
        null[i] = 1.0
        return math.inf, null
    lam, vec = np.linalg.eigh(G / np.outer(d, d))
    cond = math.sqrt(lam[-1] / lam[0]) if lam[0] > 0 else math.inf
    return cond, vec[:, 0]


def _gram_solve(G: np.ndarray, b: np.ndarray):
    d = np.sqrt(np.diag(G))
    d[d == 0] = 1.0
    inv = np.linalg.pinv(G / np.outer(d, d), hermitian=True) / np.outer(d, d)
    return inv @ b, inv


class _RunRows:
    """One run's regressor rows for the joint fits of all three channels (built once).

    Rows: every candidate term of X, Y and N (a product of prime states), the run's wave
    sinusoids and the prime forces X', Y', N'; with their weighted Gram per cycle (one pass
    over the samples for all channels).
    """

    def __init__(self, prep: PreparedRun, total_speed: bool = False,
                 carriage: "_RunRows | None" = None):
        if total_speed:
            self._total_of(carriage if carriage is not None else _RunRows(prep),
                           speed_ratio(prep.motion, prep.U))
            return
        s = prep.motion.prime(prep.L, prep.U)
        F = prep.prime_forces()
        funcs: dict[str, object] = {}
        for ch, odd in (("X", True), ("Y", True), ("Y", False)):
            for name, f in yaw_drift_terms(ch, odd, False):
                funcs.setdefault(_term_key(name), (name, f))
        keys = list(funcs)
        waves = list(prep.extra.values())
        n = prep.t.size
        k = len(keys) + 2 * len(waves) + 3
        R = np.empty((k, n))
        for i, key in enumerate(keys):
            name, f = funcs[key]
            R[i] = f(s)
        for j, W in enumerate(waves):
            np.cos(W * prep.t, out=R[len(keys) + 2 * j])
            np.sin(W * prep.t, out=R[len(keys) + 2 * j + 1])
        for i, ch in enumerate(("X", "Y", "N")):
            R[k - 3 + i] = F[ch]
        self.names = [funcs[key][0] for key in keys]
        self.index = {key: i for i, key in enumerate(keys)}
        self.wave_rows = list(range(len(keys), len(keys) + 2 * len(waves)))
        self.force_row = {ch: k - 3 + i for i, ch in enumerate(("X", "Y", "N"))}
        self.R = R
        self.speed = None
        self.power: dict[int, int] = {}
        self.w = trapezoid_weights(prep.t, *prep.window)
        self.slices = cycle_slices(prep.t, prep.edges)
        self.Gk = slice_grams_t(R, self.w, [sl.start for sl in self.slices] + [n])

    def _total_of(self, base: "_RunRows", speed: np.ndarray) -> None:
        """The total-speed rows: each term's row of ``base`` times (V/U)^k (the models'
        normalisation), kept as ``base``'s rows and V/U (scaled when taken, :meth:`take`);
        their Grams from the scaled rows, built once here."""
        self.names, self.index = base.names, base.index
        self.wave_rows, self.force_row = base.wave_rows, base.force_row
        self.R, self.speed, self.w, self.slices = base.R, speed, base.w, base.slices
        self.power = {i: k for i, k in enumerate(speed_exponent(nm) for nm in self.names)
                      if k != 0}
        # the rows scaled block by block for their Grams (as :meth:`take` scales them), not a
        # scaled copy of every row
        powers: dict[int, np.ndarray] = {}
        for k in self.power.values():
            if k not in powers:
                powers[k] = self.speed ** k
        self.Gk = slice_grams_t_scaled(self.R, {i: powers[k] for i, k in self.power.items()},
                                       self.w, [sl.start for sl in self.slices]
                                       + [self.R.shape[1]])

    def take(self, rows) -> np.ndarray:
        """The rows ``rows`` (indices) as a new array (p, n), in this normalisation."""
        rows = list(rows)
        X = self.R[rows]
        powers: dict[int, np.ndarray] = {}
        for j, i in enumerate(rows):
            k = self.power.get(i, 0)
            if k:
                if k not in powers:
                    powers[k] = self.speed ** k
                X[j] *= powers[k]
        return X


def _term_key(name: str) -> str:
    """State product of a term name: Yvrr -> vrr, X0 -> 1."""
    key = name[1:]
    return "1" if key == "0" else key


def _run_rows(prep: PreparedRun, total_speed: bool = False) -> _RunRows:
    cache = prep.__dict__.setdefault("_joint_rows", {})
    if total_speed not in cache:
        cache[total_speed] = _RunRows(prep, total_speed,
                                      _run_rows(prep) if total_speed else None)
    return cache[total_speed]


class _Run:
    """One run's local design pieces for one channel: candidate and nuisance rows, Grams per
    cycle (views into the run's :class:`_RunRows`)."""

    def __init__(self, prep: PreparedRun, channel: str, terms, own_constant: bool,
                 total_speed: bool = False):
        self.prep = prep
        rr = _run_rows(prep, total_speed)
        cand = [rr.index[_term_key(name)] for name, _ in terms]
        nuis = ([rr.index["1"]] if own_constant else []) + rr.wave_rows
        self.p = len(cand)
        self.q = len(nuis)
        self.rows = np.array(cand + nuis, dtype=int)  # local column -> row of rr.R
        self.rr = rr
        self.y_row = rr.force_row[channel]
        self.w = rr.w
        self.slices = rr.slices
        self.Gk = rr.Gk[:, self.rows[:, None], self.rows[None, :]]
        self.bk = rr.Gk[:, self.rows, self.y_row]


def _assemble(runs, sel, G_of, b_of):
    """Global normal equations for the selected candidate columns plus every run's nuisance."""
    p = len(sel)
    offs, off = [], p
    for r in runs:
        offs.append(off)
        off += r.q
    G = np.zeros((off, off))
    b = np.zeros(off)
    for r, o in zip(runs, offs):
        Gl, bl = G_of(r), b_of(r)
        idx, gidx = _indices(sel, p, r, o)
        G[gidx[:, None], gidx] += Gl[idx[:, None], idx]
        b[gidx] += bl[idx]
    return G, b, offs


def _indices(sel, p: int, r: "_Run", o: int) -> tuple[np.ndarray, np.ndarray]:
    """A run's local columns (the selected candidates, then its nuisance) and where they go
    in the global normal equations (offset ``o`` for its nuisance)."""
    nuis = np.arange(r.q)
    return (np.concatenate((np.asarray(sel, dtype=int), r.p + nuis)),
            np.concatenate((np.arange(p), o + nuis)))


def joint_fit(preps: list[PreparedRun], channel: str, *, source: str, method: str,
              odd_static: bool, symmetric: bool, hints: dict, notes=(), exclude=(),
              total_speed: bool = False):
    """Joint time-domain fit of one channel over runs; returns (derivatives, refusals).

    Parameters
    ----------
    preps : list of PreparedRun
    channel : {"X", "Y", "N"}
    source, method : str
        For the result rows.
    odd_static : bool
        Fit the odd static part (Fv, Fvvv and, unless ``symmetric``, F0); else every run gets
        its own constant.
    symmetric : bool
    hints : dict
        name -> what data would identify the term.
    exclude : sequence of str
        Terms left out of the model (e.g. Yrrr when the 3rd harmonic is not a cubic force).
    total_speed : bool
        Fit the model in the total-speed normalisation: every term's column times (V/U)^k
        (:mod:`pmmkit.derivatives.total_speed`), V/U from the runs' u, v.
    """
    terms = [t for t in yaw_drift_terms(channel, odd_static, symmetric) if t[0] not in exclude]
    runs = [_Run(p, channel, terms, own_constant=(channel != "X" and not odd_static),
                 total_speed=total_speed) for p in preps]
    labels = tuple(p.label for p in preps)
    names = [n for n, _ in terms]
    # every run's whole-record Gram summed over its cycles once (each trial below takes it)
    sums = {id(r): (r.Gk.sum(axis=0), r.bk.sum(axis=0)) for r in runs}
    full_G = lambda r: sums[id(r)][0]  # noqa: E731
    full_b = lambda r: sums[id(r)][1]  # noqa: E731
    sel: list[int] = []
    refused: list[Refusal] = []
    term_notes: dict[str, list[str]] = {}
    for j, name in enumerate(names):
        trial = sel + [j]
        G, _, _ = _assemble(runs, trial, full_G, full_b)
        cond, null = _cond_null(G)
        if cond < CROSS_RUN_COND_LIMIT:
            sel = trial
            continue
        why = hints.get(name, "the runs do not separate it from the other terms")
        refused.append(Refusal(name, source, why, labels))
        vec = null[: len(trial)] / max(np.max(np.abs(null)), 1e-300)
        if abs(vec[-1]) > 0.05:
            for k, c in zip(sel, vec[:-1]):
                if abs(c) > 0.05:
                    other = names[k]
                    sel = [x for x in sel if x != k]
                    refused.append(Refusal(other, source, f"confounded with {name}: {why}",
                                           labels))
    if not sel:
        return [], refused
    G, b, offs = _assemble(runs, sel, full_G, full_b)
    theta, inv = _gram_solve(G, b)
    P = G.shape[0]
    p = len(sel)
    # HAC: per-run Newey-West of the scores, summed over the (independent) runs
    S = np.zeros((P, P))
    dof_hac = 0.0
    resid_ss = sig_ss = wsum = lag1_ss = 0.0
    n_resid = 0
    for r, o in zip(runs, offs):
        idx, gidx = _indices(sel, p, r, o)
        XT = r.rr.take(r.rows[idx])  # the selected regressor rows (p_l, n)
        y = r.rr.R[r.y_row]  # (a force: the same in both normalisations)
        e = y - matmul_cols(theta[gidx][None, :], XT)[0]
        es = e * np.sqrt(r.w)
        L = hac_maxlags(es)
        S[gidx[:, None], gidx] += hac_meat_rows(XT, r.w * e, L)
        dof_hac += math.floor(1.5 * e.size / L)
        resid_ss += dot(es, es)
        lag1_ss += dot(es[1:], es[:-1])
        n_resid += es.size
        sig_ss += float(r.rr.Gk[:, r.y_row, r.y_row].sum())
        wsum += float(r.w.sum())
    cov = inv @ S @ inv
    # jackknife over cycle groups (cycle k of every run)
    ng = min(len(r.slices) for r in runs)
    pseudo = None
    extra_notes = []
    if ng >= 2:
        pseudo = []
        for k in range(ng):
            Gk, bk, _ = _assemble(runs, sel, lambda r: r.Gk[k], lambda r: r.bk[k])
            Gm = G - Gk
            if not _cond_null(Gm)[0] < COND_LIMIT:
                pseudo = None
                extra_notes.append("cycle jackknife unavailable (one cycle group carries a term)")
                break
            th_k, _ = _gram_solve(Gm, b - bk)
            pseudo.append(ng * theta[:p] - (ng - 1) * th_k[:p])
        pseudo = None if pseudo is None else np.array(pseudo)
    est = CoefficientEstimate([names[j] for j in sel], theta[:p], cov[:p, :p],
                              max(1.0, dof_hac - P), pseudo, notes=extra_notes,
                              white=residuals_white(lag1_ss, resid_ss, n_resid))
    rel = math.sqrt(resid_ss / max(sig_ss, 1e-300))
    # the joint fit's covariance (HAC correlation, scaled to the reported SEs); it is no
    # combination of run-level coefficients, so it has no influence on them
    links = fit_links(est.covariance, est.std_error, source=source)
    ders = []
    for i, name in enumerate(est.names):
        src = est.se_source[i]
        how = "cycle-group jackknife" if src == "cycle" else "HAC summed over runs"
        ders.append(Derivative(name=name, value=float(est.params[i]),
                               std_error=float(est.std_error[i]), dof=float(est.dof[i]),
                               source=source, runs=labels,
                               method=f"{method}; SE from {how}; residual RMS "
                                      f"{100 * rel:.3g} % of signal",
                               notes=tuple(notes) + tuple(term_notes.get(name, ()))
                               + tuple(extra_notes), **links[i]))
    return ders, refused
