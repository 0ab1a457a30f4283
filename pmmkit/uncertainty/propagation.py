"""Monte Carlo manoeuvres: the uncertainty of the captive tests carried to the turning circle.

A model built from a derivative table (:func:`pmmkit.model_building.build_model`) depends on
the estimates x it used through the exact affine map c = c0 + J (x - x0)
(:func:`pmmkit.model_building.batch.linear_map`). :func:`monte_carlo` draws N sets of those
estimates from their joint distribution (multivariate normal with the table's joint
covariance, :meth:`pmmkit.derivatives.table.DerivativeTable.covariance`; the total-speed
twin where the model took it), turns them into one batched model and simulates the manoeuvre
for all of them in one pass. When the table has an uncertainty budget (the campaign's
``[uncertainty]`` table, :mod:`pmmkit.derivatives.budget`) the covariance drawn from is the
combined one, statistical (type A) plus bias (type B: load cells, carriage speed, settings and
model particulars, shared errors correlated across runs and test kinds); without one it is the
statistical one and the notes say so. A model file written by ``pmmkit model`` carries the
same (``provenance.estimates``: estimates, covariance, linear map), so a Monte Carlo of the
file equals that of its table on the same base. What is drawn and what is not:

* drawn: every captive estimate the model's coefficients depend on that has a standard error;
* fixed at its value: an estimate without a standard error (stated in ``notes``);
* not drawn: terms refused by the analysis or dropped by the model building (they are not in
  the model), and the base model's own terms (rudder, propeller, resistance of a bare-hull
  route; the base's hull terms a table does not give): the interval is that of the tests, not
  of the base model.

Every index is reported as its value (the model built from the estimates themselves), the
median and the 2.5 / 97.5 % quantiles of the samples that did not diverge; the fraction that
diverged is reported beside it (never silently dropped: a diverged sample counts against every
IMO criterion's pass fraction, as "not assessed"). With ``imo=True`` the IMO MSC.137(76)
criteria are evaluated for every sample at full scale (the Froude-scaled base, whose prime
coefficients are the same, in the runs of :func:`pmmkit.simulation.imo.imo_check`), and each
sample gets the verdict of :func:`pmmkit.simulation.imo.verdict`, the rule every output uses:
per criterion the nominal model's verdict and the fraction of samples per verdict word (a
sample over the limit of a test outside the model's rudder data counts as "exceeds the limit
(extrapolated rudder)", neither a plain fail nor nothing), the plain pass and fail fractions
and the fraction that diverged.

What the interval is: the spread the test uncertainty of the terms gives, not the error of
the model's form. A free-running trial can fall outside it where the model lacks a term or
holds one that stands for something else (a constant N0 standing for the propeller's
asymmetry turns port and starboard turns apart): every Monte Carlo output says so
(:data:`SCOPE_NOTE`).

Sampling: x = x0 + V sqrt(Lambda) z with C = V Lambda V^T (eigen-decomposition, so a
positive semi-definite covariance of any rank is fine), z standard normal from
``numpy.random.default_rng(seed)``. The Monte Carlo error of a 2.5 % quantile from N samples is
about sqrt(0.025 * 0.975 / N) in probability (0.011 at N = 200).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from pmmkit._json import json_ready
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.limits import limit
from pmmkit.model_building.batch import linear_map, plan_covariance
from pmmkit.models.wave_loads import SeaLoads, WaveLoadedModel
from pmmkit.simulation.imo import (CRITERIA, NOT_ASSESSED, STOPPING, VERDICT_WORDS, imo_runs,
                                   limits, outside_rudder_data, stopping_criterion, verdict)
from pmmkit.simulation.indices import flat_indices
from pmmkit.simulation.manoeuvres import simulate_batch, turning_circle, zigzag

__all__ = ["DrawPlan", "draw_plan", "draw_estimates", "draw_coefficients", "MonteCarloResult",
           "monte_carlo", "evaluate_draws", "QUANTILES", "MANEUVERS", "check_samples",
           "turning_band", "zigzag_band", "SCOPE_NOTE"]

#: What a Monte Carlo interval covers, said in every Monte Carlo output.
SCOPE_NOTE = ("the interval covers the test uncertainty of the model's terms (the captive "
              "estimates drawn), not the model's form: a trial can fall outside it where the "
              "model lacks a term or holds one standing for something else (e.g. a constant N0 "
              "standing for the propeller's asymmetry, which turns port and starboard "
              "manoeuvres apart)")

QUANTILES = (0.025, 0.5, 0.975)
MANEUVERS = ("turning", "zigzag")
# Indices summarised per manoeuvre (the others are in the per-sample table).
SUMMARY_INDICES = {
    "turning": ("advance_L", "transfer_L", "tactical_diameter_L", "steady_diameter_L",
                "time_90_s", "time_180_s", "speed_ratio", "steady_r_prime"),
    "zigzag": ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg", "time_overshoot_1_s",
               "initial_turning_time_s", "period_s"),
}
# Model coefficients with dimensions (m, m^2): a full-scale copy cannot take them unscaled.
_DIMENSIONAL = ("AR", "DP", "HR")


def check_samples(samples, seed=None, what: str = "--samples") -> tuple[int, int | None]:
    """Validate a sample count (>= 2 integer) and a seed (integer >= 0 or None)."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InputError(f"{what} must be an integer >= 2 (Monte Carlo samples), got {samples!r}")

    most = limit("PMMKIT_MAX_SAMPLES")
    if samples > most:
        raise InputError(f"{what} {samples} is more than the {most} Monte Carlo samples pmmkit "
                         "takes (a typo? if it is right, raise the bound with the environment "
                         f"variable PMMKIT_MAX_SAMPLES={int(samples)})")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
                             or seed < 0):
        raise InputError(f"the seed must be an integer >= 0, got {seed!r}")
    return int(samples), None if seed is None else int(seed)


@dataclass
class DrawPlan:
    """What a Monte Carlo of one build draws.

    Attributes
    ----------
    keys : tuple of (str, str)
        (name, test kind) of the estimates the model depends on (``linear_map(build).keys``).
    x0 : ndarray (n,)
        Their values.
    cov : ndarray (n, n)
        Their joint covariance (zero rows for the fixed ones).
    drawn : ndarray (n,) bool
        Drawn (True) or fixed at x0 (no standard error).
    notes : list of str
    lmap : LinearMap
    cov_b : ndarray (n, n) or None
        The bias (type B) part of ``cov`` (the table's uncertainty budget); None: ``cov`` is
        statistical only.
    """

    keys: tuple
    x0: np.ndarray
    cov: np.ndarray
    drawn: np.ndarray
    notes: list
    lmap: object
    cov_b: np.ndarray | None = None

    @property
    def budget(self) -> str:
        """``"combined"`` (type A + type B) or ``"statistical"``."""
        return "statistical" if self.cov_b is None else "combined"

    def groups(self) -> dict[str, list[int]]:
        """Test kind -> positions of its drawn estimates (the groups of the sensitivity
        analysis: different kinds come from different runs, so the groups are independent)."""
        out: dict[str, list[int]] = {}
        for i, (_, src) in enumerate(self.keys):
            if self.drawn[i]:
                out.setdefault(src or "table", []).append(i)
        return out

    def to_dict(self) -> dict:
        se = np.sqrt(np.clip(np.diag(self.cov), 0.0, None))
        ub = (np.zeros(len(self.keys)) if self.cov_b is None
              else np.sqrt(np.clip(np.diag(self.cov_b), 0.0, None)))
        return {"covariance": self.budget,
                "estimates": [{"name": n, "source": s, "value": float(x),
                               "std_error": float(e) if d else None, "drawn": bool(d),
                               **({"u_B": float(b)} if self.cov_b is not None else {})}
                              for (n, s), x, e, d, b in zip(self.keys, self.x0, se, self.drawn,
                                                            ub)],
                "notes": list(self.notes)}


def draw_plan(build, lmap=None) -> DrawPlan:
    """The estimates a Monte Carlo of ``build`` draws, with their joint covariance.

    Parameters
    ----------
    build : ModelBuild
        From :func:`pmmkit.model_building.build_model` (it keeps its inputs), or read back
        from a model file that carries its estimates
        (:meth:`~pmmkit.model_building.result.ModelBuild.from_model_file`).
    lmap : LinearMap, optional
        :func:`pmmkit.model_building.batch.linear_map` of it (computed when not given).

    Returns
    -------
    DrawPlan

    Raises
    ------
    InputError
        A build without inputs or stored estimates, or no estimate with a standard error.
    """
    lmap = lmap or linear_map(build)
    keys = tuple(lmap.keys)
    dset = build.inputs
    if dset is None:
        est = getattr(build, "estimates", None)
        if est is None:
            raise InputError("this model carries no uncertainty: it was not built from a "
                             "derivative table, or its file has no provenance.estimates")
        C, Cb, drawn, notes = est.covariance, est.covariance_b, est.drawn, list(est.notes)
        notes.append("drawn from the estimates, covariance and linear map the model file "
                     f"carries (provenance.estimates, {est.budget} covariance)")
    else:
        C, Cb, drawn, notes = plan_covariance(dset, keys)
    if not drawn.any():
        raise InputError("no estimate the model uses has a standard error: nothing to draw "
                         "(a table with std_error, e.g. from 'pmmkit analyze', is needed)",
                         file=None if dset is None else dset.path)
    return DrawPlan(keys, np.asarray(lmap.x0, dtype=float), np.asarray(C, dtype=float),
                    np.asarray(drawn, dtype=bool), notes, lmap,
                    None if Cb is None else np.asarray(Cb, dtype=float))


def draw_estimates(plan: DrawPlan, n: int, seed=None, rng=None) -> np.ndarray:
    """n draws of the estimates, shape (len(plan.keys), n) (fixed ones at their value).

    ``rng`` (a numpy Generator) takes precedence over ``seed``.
    """
    rng = rng if rng is not None else np.random.default_rng(seed)
    idx = np.flatnonzero(plan.drawn)
    C = plan.cov[np.ix_(idx, idx)]
    lam, vec = np.linalg.eigh(0.5 * (C + C.T))
    root = vec * np.sqrt(np.clip(lam, 0.0, None))
    x = np.repeat(plan.x0[:, None], n, axis=1)
    x[idx] += root @ rng.standard_normal((idx.size, n))
    return x


def draw_coefficients(build, samples: int, seed=None) -> tuple[dict, DrawPlan, np.ndarray]:
    """The model's coefficients for the nominal estimates and ``samples`` draws of them.

    For runs that are not a standard manoeuvre (a free-running trial's measured rudder,
    :func:`pmmkit.trials.model.run_on_model`): set 0 is the model built from the estimates
    themselves, sets 1 ... N those of the draws (:func:`draw_plan`, :func:`draw_estimates`,
    the same draws as :func:`monte_carlo` with this seed).

    Returns
    -------
    (dict, DrawPlan, ndarray)
        Coefficient name -> (N + 1,) values; the plan; the draws of the estimates
        (n_estimates, N).

    Raises
    ------
    InputError
        A build without estimates (:func:`draw_plan`), a bad sample count or seed, a draw
        that gives a non-finite coefficient.
    """
    samples, seed = check_samples(samples, seed, "samples")
    lmap = linear_map(build)
    plan = draw_plan(build, lmap)
    x = draw_estimates(plan, samples, seed)
    c = lmap.coefficients(np.concatenate([plan.x0[:, None], x], axis=1))
    if not np.all(np.isfinite(c)):
        raise InputError("a draw gives a non-finite model coefficient")
    return {nm: np.asarray(c[i], dtype=float) for i, nm in enumerate(lmap.names)}, plan, x


def _batched(model, lmap, x: np.ndarray, tile: int = 1):
    c = lmap.coefficients(x)
    if not np.all(np.isfinite(c)):
        raise InputError("a draw gives a non-finite model coefficient")
    return model.with_values(**{nm: np.tile(c[i], tile) for i, nm in enumerate(lmap.names)})


def _run(model, maneuver: str, kw: dict):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="the turn is not steady",
                                category=PmmkitWarning)
        if maneuver == "turning":
            return turning_circle(model, on_divergence="flag", **kw)
        return zigzag(model, on_divergence="flag", **kw)


def _imo_batch(build, lmap, x: np.ndarray) -> dict:
    """Per sample (n_members,) the IMO criteria at full scale: criterion -> (value of the worst
    side, NaN where a run diverged; limit; the note of a test outside the model's rudder data
    or None; diverged (n_members,) bool)."""
    if any(n in _DIMENSIONAL for n in lmap.names):
        raise InputError("the drawn coefficients include dimensional ones "
                         f"({', '.join(n for n in lmap.names if n in _DIMENSIONAL)}): the IMO "
                         "check at full scale cannot take them")
    fs, U, specs = imo_runs(build.model)  # the runs of imo_check
    n_members = x.shape[1]
    m2 = _batched(fs, lmap, x, tile=2)
    lim = limits(fs.ship.L / U)
    outside = outside_rudder_data(fs, [title for title, _, _ in specs])
    sides = np.repeat([1.0, -1.0], n_members)
    kw = dict(U0=np.full(2 * n_members, U), on_divergence="flag")
    runs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _, kind, rudder in specs:
            if kind == "turning":
                runs.append(turning_circle(m2, rudder, sides, psi_end_deg=360, **kw)[1])
            else:
                runs.append(zigzag(m2, rudder, rudder, sides, **kw)[1])

    out = {}
    for k, (run, key) in CRITERIA.items():
        ind = runs[run]
        v = np.asarray(ind[key], dtype=float).reshape(2, n_members)
        bad = np.asarray(ind["diverged"]).reshape(2, n_members).any(axis=0)
        worst = np.max(v, axis=0)
        worst[bad] = np.nan
        out[k] = (worst, lim[k], outside.get(specs[run][0]), bad)
    return out


def evaluate_draws(build, x: np.ndarray, maneuver: str = "turning", lmap=None,
                   workers: int = 1, **kw) -> dict:
    """Simulate a manoeuvre for draws x (n_estimates, n_members) of the estimates of ``build``.

    Returns the index arrays of :func:`pmmkit.simulation.manoeuvres.simulate_batch` (``diverged``
    marks the samples that blew up, their indices NaN).
    """
    lmap = lmap or linear_map(build)
    model = _batched(build.model, lmap, x)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="the turn is not steady",
                                category=PmmkitWarning)
        return simulate_batch(model, maneuver, workers=workers, **kw)


@dataclass
class MonteCarloResult:
    """A Monte Carlo of one manoeuvre (:func:`monte_carlo`).

    Attributes
    ----------
    maneuver : str
    inputs : dict
        Manoeuvre arguments (rudder_deg, heading_deg, side ...).
    n : int
        Samples.
    seed : int or None
    nominal : dict of str to float
        Indices of the model built from the estimates themselves.
    samples : DataFrame
        One row per sample: the indices (NaN where diverged) and ``diverged``.
    imo : dict or None
        Per criterion: limit, nominal value and its verdict, the fraction of samples per
        verdict word (``fractions``), the plain pass and fail fractions, the diverged fraction,
        quantiles; the stopping ability last, not assessed.
    plan : DrawPlan
    band : dict or None
        The spread of the trajectories (:func:`turning_band`, :func:`zigzag_band`).
    notes : list of str
    """

    maneuver: str
    inputs: dict
    n: int
    seed: int | None
    nominal: dict
    samples: pd.DataFrame
    imo: dict | None
    plan: DrawPlan
    band: dict | None = None
    notes: list = field(default_factory=list)
    draws: np.ndarray | None = None

    @property
    def diverged_fraction(self) -> float:
        """Fraction of the samples whose simulation diverged."""
        return float(np.mean(self.samples["diverged"].to_numpy(bool)))

    def summary_frame(self, indices=None) -> pd.DataFrame:
        """Per index: value, median, q2.5, q97.5 (of the samples that did not diverge),
        n_valid and the diverged fraction."""
        keys = indices or [k for k in SUMMARY_INDICES.get(self.maneuver, ())
                           if k in self.samples.columns]
        rows = []
        for k in keys:
            v = self.samples[k].to_numpy(float)
            ok = np.isfinite(v)
            q = (np.quantile(v[ok], QUANTILES) if ok.sum() >= 2
                 else np.full(3, math.nan))
            rows.append({"index": k, "value": self.nominal.get(k, math.nan), "median": q[1],
                         "q2.5": q[0], "q97.5": q[2], "n_valid": int(ok.sum()),
                         "diverged_fraction": self.diverged_fraction})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict:
        return json_ready({"maneuver": self.maneuver, "inputs": self.inputs,
                          "samples": self.n, "seed": self.seed,
                          "quantiles": list(QUANTILES),
                          "diverged_fraction": self.diverged_fraction,
                          "indices": self.summary_frame().to_dict(orient="records"),
                          "imo": self.imo, "draws": self.plan.to_dict(),
                          "notes": list(self.notes)})

    def summary(self) -> str:
        """Plain-text table of the indices and the IMO verdicts (fractions per verdict)."""
        lines = [f"Monte Carlo: {self.n} samples (seed {self.seed}), "
                 f"{100 * self.diverged_fraction:.1f} % diverged",
                 f"  {'index':<22s} {'value':>10s} {'median':>10s} {'2.5 %':>10s} "
                 f"{'97.5 %':>10s}"]
        for r in self.summary_frame().itertuples(index=False):
            lines.append(f"  {r.index:<22s} {r.value:10.4g} {r.median:10.4g} "
                         f"{getattr(r, '_3'):10.4g} {getattr(r, '_4'):10.4g}")
        if self.imo:
            lines.append("  IMO MSC.137(76): the nominal model's verdict; the fraction of "
                         "samples per verdict")
            for k, c in self.imo.items():
                lines.append(f"    {k}: {_imo_line(c)}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _imo_line(c: dict) -> str:
    """One criterion of the Monte Carlo's IMO summary: verdict, value, limit, 95 % range and
    the fraction of samples per verdict word (those no sample has left out)."""
    if c.get("value") is None:  # the stopping ability
        return f"{c['verdict']} (limit {c['limit']:.3g}): {c.get('not_assessed', '')}"
    fractions = c.get("fractions") or {"pass": c["pass_fraction"],
                                       "fail": c["fail_fraction"]}
    return (f"{c['verdict']} (value {c['value']:.3g}, limit {c['limit']:.3g}, 95 % "
            f"{c['q2.5']:.3g} .. {c['q97.5']:.3g}); samples: "
            + ", ".join(f"{w} {f:.3f}" for w, f in fractions.items() if f > 0))


def turning_band(traj, psi_end_deg: float, n_points: int = 181) -> dict | None:
    """The spread of turning trajectories across the nominal track (member 0 is nominal).

    At each heading change on a grid from 0 to ``psi_end_deg``, every sample's midship
    position is projected on the normal of the nominal track there; the band is the nominal
    position plus the 2.5 and 97.5 % quantiles of that offset. Returns arrays ``x_lo, y_lo,
    x_hi, y_hi`` (m) or None when fewer than 2 samples reach the grid.
    """
    grid = np.radians(np.linspace(0.0, psi_end_deg, n_points))
    side = 1.0 if np.nanmean(traj.psi[0, -5:]) >= 0 else -1.0
    psi = side * traj.psi
    ok = ~(traj.diverged if traj.diverged is not None else np.zeros(traj.batch_size, bool))

    def at(arr, k):
        p = np.maximum.accumulate(np.nan_to_num(psi[k], nan=-np.inf))
        return np.interp(grid, p, arr[k], left=np.nan, right=np.nan)

    X = np.array([at(traj.x, k) for k in range(traj.batch_size)])
    Y = np.array([at(traj.y, k) for k in range(traj.batch_size)])
    x0, y0 = X[0], Y[0]
    tx, ty = np.gradient(x0), np.gradient(y0)
    norm = np.hypot(tx, ty)
    norm[norm == 0] = 1.0
    nx, ny = -ty / norm, tx / norm
    d = (X[1:][ok[1:]] - x0) * nx + (Y[1:][ok[1:]] - y0) * ny
    if d.shape[0] < 2:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanquantile(d, [QUANTILES[0], QUANTILES[2]], axis=0)
    return {"kind": "turning", "x_lo": x0 + lo * nx, "y_lo": y0 + lo * ny,
            "x_hi": x0 + hi * nx, "y_hi": y0 + hi * ny, "x": x0, "y": y0}


def zigzag_band(traj) -> dict | None:
    """The 2.5 / 97.5 % quantiles of heading (deg) against time over the samples that did
    not diverge (member 0 is nominal); None with fewer than 2 samples."""
    ok = ~(traj.diverged if traj.diverged is not None else np.zeros(traj.batch_size, bool))
    psi = np.degrees(traj.psi[1:][ok[1:]])
    if psi.shape[0] < 2:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanquantile(psi, [QUANTILES[0], QUANTILES[2]], axis=0)
    return {"kind": "zigzag", "t": traj.t.copy(), "psi_lo": lo, "psi_hi": hi}


def monte_carlo(build, maneuver: str = "turning", samples: int = 200, seed=None, *,
                imo: bool = False, band: bool = True, workers: int = 1, executor=None,
                sea_loads: SeaLoads | None = None, **kw) -> MonteCarloResult:
    """Monte Carlo of a manoeuvre over the uncertainty of the estimates a model was built from.

    Parameters
    ----------
    build : ModelBuild
        From :func:`pmmkit.model_building.build_model` (or ``pmmkit model``'s step).
    maneuver : {"turning", "zigzag"}
    samples : int
        Number of draws N (>= 2).
    seed : int, optional
        Seed of ``numpy.random.default_rng`` (None: fresh entropy, stated in the result as
        None).
    imo : bool
        Also evaluate the IMO MSC.137(76) criteria for every sample (4 more batch runs of
        2 N members).
    band : bool
        Keep the spread of the trajectories (:func:`turning_band`, :func:`zigzag_band`).
    workers, executor
        Without ``band``, the batch runs on :func:`pmmkit.simulation.manoeuvres.simulate_batch` with
        these (threads; any ``concurrent.futures.Executor``, e.g. Dask's), indices only; with
        ``band`` the trajectories are needed and the batch runs in this process.
    sea_loads : SeaLoads, optional
        Run every sample in this sea state (:func:`pmmkit.models.wave_loads.with_wave_loads`:
        the mean wave loads, the same for every sample; the IMO criteria, stated for calm
        water, are then not evaluated).
    **kw
        Manoeuvre arguments: ``rudder_deg`` (deg), ``side``, ``heading_deg`` (zig-zag, deg),
        ``U0`` (m/s), ``rudder_rate_deg_s``, ``dt`` (s).

    Returns
    -------
    MonteCarloResult
    """
    if maneuver not in MANEUVERS:
        raise InputError(f"Monte Carlo manoeuvre must be one of {', '.join(MANEUVERS)}, got "
                         f"{maneuver!r}")
    samples, seed = check_samples(samples, seed, "samples")
    lmap = linear_map(build)
    plan = draw_plan(build, lmap)
    x = draw_estimates(plan, samples, seed)
    # member 0: the estimates themselves (the nominal model), then the samples
    xa = np.concatenate([plan.x0[:, None], x], axis=1)
    model = _batched(build.model, lmap, xa)
    if sea_loads is not None:
        model = WaveLoadedModel(model, sea_loads)
        imo = False
    if band:
        traj, ind = _run(model, maneuver, kw)
    else:  # indices recorded while integrating, on any executor
        traj = None
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="the turn is not steady",
                                    category=PmmkitWarning)
            ind = simulate_batch(model, maneuver, workers=workers, executor=executor, **kw)
    nominal = {k: v for k, v in flat_indices(ind, 0, events=False).items()}
    cols = {k: np.asarray(v, dtype=float)[1:] for k, v in ind.items()
            if k not in ("diverged", "t_diverged_s") and not k.startswith("execute_")
            and np.ndim(v) == 1 and np.size(v) == samples + 1}
    frame = pd.DataFrame(cols)
    frame["diverged"] = np.asarray(ind["diverged"], bool)[1:]
    notes = list(plan.notes) + [SCOPE_NOTE]
    if bool(np.asarray(ind["diverged"])[0]):
        notes.append("the nominal model itself diverged")
    res = MonteCarloResult(maneuver, {k: v for k, v in kw.items() if k != "dt"}, samples, seed,
                           nominal, frame, None, plan, notes=notes, draws=x)
    dfrac = res.diverged_fraction
    if dfrac > 0:
        notes.append(f"{100 * dfrac:.1f} % of the samples diverged: their indices are NaN and the "
                     "quantiles are of the others" + (" (more than the 2.5 % tail: the interval "
                                                     "does not hold 95 % of the samples)"
                                                     if dfrac > QUANTILES[0] else ""))
    if band:
        psi_end = 360.0
        res.band = (turning_band(traj, psi_end) if maneuver == "turning" else zigzag_band(traj))
    if imo:
        res.imo = _imo_summary(build, lmap, xa)
    return res


def _imo_summary(build, lmap, xa: np.ndarray) -> dict:
    """Per IMO criterion: the nominal member's value and verdict, the fraction of samples per
    verdict word (:func:`pmmkit.simulation.imo.verdict`, the rule of every output; a sample
    over the limit of a test outside the rudder data is "exceeds the limit (extrapolated
    rudder)", a diverged one "not assessed"), the plain pass and fail fractions among them,
    the fraction that diverged and the quantiles; the stopping ability last, not assessed."""
    crit = _imo_batch(build, lmap, xa)
    out = {}
    for k, (v, bound, note, bad) in crit.items():
        s = v[1:]
        ok = np.isfinite(s)
        n = s.size
        q = np.quantile(s[ok], QUANTILES) if ok.sum() >= 2 else np.full(3, math.nan)
        words = [verdict(float(x), bound, extrapolated=note or False, diverged=bool(d)).word
                 for x, d in zip(s, bad[1:])]
        fractions = {w: words.count(w) / n for w in VERDICT_WORDS}
        nominal = verdict(float(v[0]), bound, extrapolated=note or False, diverged=bool(bad[0]))
        out[k] = {"limit": float(bound), "value": float(v[0]), "verdict": nominal.word,
                  "fractions": fractions,
                  "pass_fraction": fractions["pass"], "fail_fraction": fractions["fail"],
                  "diverged_fraction": float(np.sum(~ok) / n),
                  "q2.5": float(q[0]), "median": float(q[1]), "q97.5": float(q[2]),
                  "unit": "deg" if k.endswith("deg") else "L"}
        if note:
            out[k]["extrapolated"] = note
    stop = stopping_criterion()
    out[STOPPING] = {"limit": stop["limit"], "value": None, "verdict": stop["verdict"],
                     "fractions": {w: float(w == NOT_ASSESSED) for w in VERDICT_WORDS},
                     "pass_fraction": 0.0, "fail_fraction": 0.0, "diverged_fraction": None,
                     "unit": "L", "not_assessed": stop["not_assessed"]}
    return out
