"""Steady tests (static drift, static rudder, circular motion): run means -> derivatives.

Each run gives the means of X', Y', N' over its steady part (start-up transient excluded; in
waves the encounter-frequency sinusoids are fitted with the mean, over whole encounter periods),
with per-block and HAC standard errors. The derivatives are the coefficients of polynomial fits
of the run means across runs (statsmodels OLS, as the seed paper's "higher order curve fitting"):

static drift, v' = -sin(beta):    Y' = Yv v' [+ Y0] + Yvvv v'^3   (N alike),
                                  X' = X0 + Xvv v'^2 + Xvvvv v'^4
static rudder, delta (rad), optionally with drift v':
                                  Y' = Yd d [+ Y0] + Yddd d^3 [+ Yv v + Yvvv v^3 + Yvdd v d^2
                                  + Yvvd v^2 d],  X' = X0 + Xdd d^2 [+ Xvv v^2 + Xvd v d
                                  + Xvvvv v^4]
circular motion, r' = L/R, optionally with drift:
                                  Y' = Yr r' [+ Y0] + Yrrr r'^3 [+ Yv v + Yvvv v^3 + Yvvr v^2 r
                                  + Yvrr v r^2],  X' = X0 + Xrr r^2 [+ Xvv v^2 + Xvr v r
                                  + Xvvvv v^4]

Odd fits (Y, N in v, d or r) need runs on both sides of zero: the asymmetry constant (Y0, N0) is
then fitted and reported. Runs all on one side are refused unless ``symmetric=True`` (a hull
assumed port-starboard symmetric: Y(-v) = -Y(v), no constant). Drift terms in rudder and
circular-motion fits are only tried when the runs have several drift angles.

Model order. The polynomial order is chosen by the data (:func:`pmmkit.derivatives.regression.
fit_runs`): the linear terms (X: the quadratic ones) and the constants always, each higher order
only if the extra-sum-of-squares F-test of its terms is significant (p < 0.05). The chosen fit
is checked for lack of fit: against the pure error of repeated runs at the same state when there
are any, otherwise by the F-test of the next term (v'^5 after a cubic in v'), and by a runs test
on the signs of the residuals ordered by the test's state. Residuals found systematic (the
lack-of-fit test p < 0.05, or without one the runs test p < 0.05) and large enough to matter
(the largest residual at least 0.1 % of the largest |force| of the fit) give a
:class:`~pmmkit.errors.PmmkitWarning` and a note: the polynomial does not describe the forces
over the fitted range (a term outside it, such as a cross-flow drag |v|v, or too wide a range).
Smaller ones are recorded in ``fit_checks`` only: with 5 % tests on three channels, one campaign
in seven would otherwise warn about exact polynomials because of noise alone.

Range and small-angle slope. ``drift_max``, ``rudder_max`` (deg) and ``yaw_rate_max`` (r')
leave the runs beyond them out of every static fit (noted). Whenever a fit reaches beyond the
small range (|beta| <= 10 deg, |delta| <= 10 deg, |r'| <= 0.2), the slope of Y and N (Yv, Nv;
Yd, Nd; Yr, Nr) is also fitted over the runs within the small range, with the same order
selection, and reported beside the fitted one (a note on the derivative and an entry of
``fit_checks``); when fewer runs lie there than that fit needs, the runs nearest zero are taken,
one level at a time, until it can be made.

Speeds. The static runs are grouped by speed (1 % tolerance). The design speed U0 is the
condition's U, or else the most frequent run speed (the highest of equally frequent ones), and
the fits above use the runs at U0. Runs at other speeds are speed-variation runs: they are
fitted jointly with the design-speed runs (the design-speed terms kept as they are chosen) on
the speed terms in du' = (U - U0)/U (the Abkowitz perturbation, in each run's own prime system):
X: Xu du', Xuu du'^2, Xuvv / Xudd / Xurr; Y, N: Y0u du' (with Y0), Yuv du' v', Yud du' d
(+ Yuud du'^2 d), Yur du' r'. Each is admitted only when the runs identify it; the
speed-independent derivatives come from the design-speed runs alone, so speeds are never pooled,
and off-speed runs that identify no speed term are left out with a warning naming them.
Static drift runs at zero drift only (a speed series) give X0 (and Y0, N0) at U0 and Xu, Xuu.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence

import numpy as np

from pmmkit.conventions import parse_name
from pmmkit.fitting.cyclefit import fit_rows
from pmmkit.derivatives.regression import FitSpec, fit_runs
from pmmkit.derivatives.results import Refusal, RunResult
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.derivatives.runs import PreparedRun
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.kinds import STATIC_KINDS

__all__ = ["analyse_static_run", "combine_static_drift", "combine_static_rudder",
           "combine_circular_motion", "design_speed", "STATIC_KINDS", "SPEED_TOLERANCE",
           "SMALL_RANGE", "SYSTEMATIC_SIZE", "range_limits"]

# Runs whose speeds differ by less than this fraction are at the same speed.
SPEED_TOLERANCE = 0.01
# Systematic residuals are warned about from this size on: largest |residual| / largest
# |force| of the fit. A cubic over +-30 deg on a |v|v curve moves Yv by about ten times its
# relative residual (0.4 % -> 4 %), so 0.1 % is where a misfit starts to matter (~1 % on a
# slope); noise-level flukes of precise run means (0.05 % in the bundled campaigns) stay below.
SYSTEMATIC_SIZE = 0.001
# The small range of the small-angle slope: |beta| (deg), |delta| (deg), |r'|.
SMALL_RANGE = {"drift": 10.0, "rudder": 10.0, "yaw_rate": 0.2}

_TOL = 1e-9
_METHOD = "run means, OLS across runs"
# kind -> (primary state, its symbol in names, how it is named, the range option)
_PRIMARY = {"static_drift": ("v", "v", "drift angles", "drift"),
            "static_rudder": ("d", "d", "rudder angles", "rudder"),
            "circular_motion": ("r", "r", "yaw rates r' = L/R (turn directions)", "yaw_rate")}
_NEXT_DESC = {"v": "v'^{}", "d": "delta^{}", "r": "r'^{}"}


def analyse_static_run(prep: PreparedRun) -> RunResult:
    """Means of X', Y', N' over the steady part of a static run (prime), with honest errors."""
    pre = f"run {prep.label!r} ({prep.kind})"
    names = ["mean"]
    for lab in prep.extra:
        names += [f"{lab}_cos", f"{lab}_sin"]
    # the regressor and force rows written in place (fit_linear's layout, without its copies)
    p = len(names)
    rows = np.empty((p + 3, prep.t.size))
    rows[0] = 1.0
    for j, W in enumerate(prep.extra.values()):
        ph = W * prep.t
        np.cos(ph, out=rows[1 + 2 * j])
        np.sin(ph, out=rows[2 + 2 * j])
    np.divide(prep.X, prep.q, out=rows[p])  # the prime forces (PreparedRun.prime_forces)
    np.divide(prep.Y, prep.q, out=rows[p + 1])
    np.divide(prep.N, prep.q * prep.L, out=rows[p + 2])
    fits = fit_rows(prep.t, rows, p, names, window=prep.window, cycle_edges=prep.edges,
                    channels=("X", "Y", "N"), what=f"{pre}: run mean",
                    overwrite_channels=True)
    fits = {f.channel: f for f in fits}
    m = prep.motion
    states = {"v": float(np.mean(m.v)) / prep.U, "r": float(np.mean(m.r)) * prep.L / prep.U,
              "d": float(np.mean(m.delta))}
    return RunResult(label=prep.label, kind=prep.kind, U=prep.U, omega=None, method="mean",
                     window=prep.window, n_periods=prep.n_cycles, states=states,
                     coefficients={ch: f.select(["mean"]) for ch, f in fits.items()},
                     fits=fits, motion_source=m.source, L=prep.L, notes=list(prep.notes),
                     time_unit=prep.time_unit)


# -- speeds and ranges ---------------------------------------------------------------------

def design_speed(results: Sequence[RunResult], U: float | None = None
                 ) -> tuple[float | None, str]:
    """The design speed of static runs and how it was chosen.

    Parameters
    ----------
    results : sequence of RunResult
        Static runs (their ``U``, m/s; nan when a summary table gives none).
    U : float, optional
        The condition's speed (``[condition] U``), m/s: taken when given.

    Returns
    -------
    U0 : float or None
        m/s; None when no run has a speed.
    how : str
        ``"the condition's U"``, ``"the speed of every run"`` or ``"the most frequent run
        speed ..."``.
    """
    speeds = np.sort([r.U for r in results if math.isfinite(r.U)])
    if U is not None and math.isfinite(U) and U > 0:
        if not speeds.size or np.any(np.abs(speeds - U) <= SPEED_TOLERANCE * U):
            return float(U), "the condition's U"
        U0, how = design_speed(results)
        return U0, f"{how.split(';')[0]}: no static run is at the condition's U = {U:.4g} m/s"
    if not speeds.size:
        return None, ""
    groups: list[list[float]] = []
    for s in speeds:
        if groups and s <= groups[-1][0] * (1 + SPEED_TOLERANCE):
            groups[-1].append(float(s))
        else:
            groups.append([float(s)])
    if len(groups) == 1:
        return float(np.median(groups[0])), "the speed of every run"
    counts = [len(g) for g in groups]
    best = [i for i, c in enumerate(counts) if c == max(counts)]
    g = groups[best[-1]]
    tie = " (of equally frequent speeds the highest)" if len(best) > 1 else ""
    return (float(np.median(g)), f"the most frequent run speed{tie}; no [condition] U given")


def _at_speed(r: RunResult, U0: float | None) -> bool:
    return U0 is None or not math.isfinite(r.U) or abs(r.U - U0) <= SPEED_TOLERANCE * U0


def _du(results, U0) -> np.ndarray:
    """du' = (U - U0)/U of each run (0 at the design speed or without a speed)."""
    return np.array([0.0 if _at_speed(r, U0) else (r.U - U0) / r.U for r in results])


def _angles(r: RunResult) -> tuple[float, float, float]:
    """|beta| (deg), |delta| (deg), |r'| of a run."""
    st = r.states
    return (abs(math.degrees(math.asin(max(-1.0, min(1.0, -st["v"]))))),
            abs(math.degrees(st["d"])), abs(st["r"]))


def _in_range(r: RunResult, limits: dict) -> bool:
    b, d, yr = _angles(r)
    return all(lim is None or val <= lim * (1 + 1e-9) for val, lim in
               ((b, limits.get("drift")), (d, limits.get("rudder")), (yr, limits.get("yaw_rate"))))


def _limits_text(limits: dict) -> str:
    parts = []
    if limits.get("drift") is not None:
        parts.append(f"|beta| <= {limits['drift']:g} deg (drift_max)")
    if limits.get("rudder") is not None:
        parts.append(f"|delta| <= {limits['rudder']:g} deg (rudder_max)")
    if limits.get("yaw_rate") is not None:
        parts.append(f"|r'| <= {limits['yaw_rate']:g} (yaw_rate_max)")
    return ", ".join(parts)


def _range_text(kind, results) -> str:
    """The range the runs cover, e.g. '|beta| <= 30 deg' or '|delta| <= 35 deg, |beta| <= 8 deg'."""
    a = np.array([_angles(r) for r in results]).reshape(-1, 3)
    b, d, yr = a.max(axis=0) if a.size else (0.0, 0.0, 0.0)
    parts = {"static_drift": [f"|beta| <= {b:.3g} deg"],
             "static_rudder": [f"|delta| <= {d:.3g} deg"] + ([f"|beta| <= {b:.3g} deg"]
                                                            if b > 1e-6 else []),
             "circular_motion": [f"|r'| <= {yr:.3g}"] + ([f"|beta| <= {b:.3g} deg"]
                                                         if b > 1e-6 else [])}[kind]
    return ", ".join(parts)


def _labels_at(results) -> str:
    by: dict[str, list[str]] = {}
    for r in results:
        by.setdefault(f"{r.U:.4g}", []).append(r.label)
    return "; ".join(f"{', '.join(labs)} at U = {u} m/s" for u, labs in by.items())


# -- candidate terms -----------------------------------------------------------------------

def _means(results, ch):
    y = [r.coefficients[ch]["mean"] for r in results]
    se = [r.coefficients[ch].error("mean") for r in results]
    dof = [float(r.coefficients[ch].dof[0]) for r in results]
    return y, se, dof


def _mean_keys(results, ch) -> list[tuple]:
    """Run-level coordinates of the run means (pmmkit.derivatives.pmm.run_key)."""
    return [(r.label, "carriage", ch, "mean") for r in results]


def _states(results) -> dict:
    return {k: np.array([r.states[k] for r in results]) for k in ("v", "d", "r")}


def _sides(x, what, source, symmetric, labels, shown_values, unit):
    """True when x has both signs; raise for one-sided data unless ``symmetric``."""
    pos, neg = bool(np.any(x > _TOL)), bool(np.any(x < -_TOL))
    if pos and neg:
        return True
    if symmetric:
        return False
    shown = ", ".join(dict.fromkeys(f"{v + 0.0:.3g}{unit}" for v in sorted(shown_values)))
    raise InputError(f"{source}: the {what} are all on one side ({shown}; runs "
                     f"{', '.join(labels)}): an odd fit of Y and N needs runs at both positive "
                     f"and negative {what}, or symmetric=True to assume a port-starboard "
                     "symmetric hull (Y(-x) = -Y(x))")


def _distinct(x) -> int:
    return len({round(abs(float(v)), 9) for v in x if abs(v) > _TOL})


def _terms(kind, st, *, const: bool, with_drift: bool, zero_only: bool = False) -> dict:
    """Candidate terms per channel, lower order first: (name, column, order)."""
    v, d, r = st["v"], st["d"], st["r"]
    one = np.ones_like(v)
    if zero_only:  # a speed series at zero drift: only the constants at U0
        return {"X": [("X0", one, 0)], "Y": [("Y0", one, 0)], "N": [("N0", one, 0)]}
    key, s, _, _ = _PRIMARY[kind]
    x = st[key]
    # circular-motion runs at several rudder angles (rotating arm with rudder)
    with_rudder = kind == "circular_motion" and _distinct(d) >= 1
    out = {}
    for F in ("Y", "N"):
        c = [(F + s, x, 1)] + ([(F + "0", one, 0)] if const else []) + [(F + 3 * s, x ** 3, 3)]
        if with_drift and kind == "static_rudder":
            c += [(F + "v", v, 1), (F + "vvv", v ** 3, 3), (F + "vdd", v * d * d, 3),
                  (F + "vvd", v * v * d, 3)]
        elif with_drift and kind == "circular_motion":
            c += [(F + "v", v, 1), (F + "vvv", v ** 3, 3), (F + "vvr", v * v * r, 3),
                  (F + "vrr", v * r * r, 3)]
        if with_rudder:  # circular motion with rudder: the rudder's force in a turn
            c += [(F + "d", d, 1), (F + "ddd", d ** 3, 3), (F + "rrd", r * r * d, 3),
                  (F + "rdd", r * d * d, 3)]
            if with_drift:
                c.append((F + "vrd", v * r * d, 3))
        out[F] = c
    cx = [("X0", one, 0), ("X" + 2 * s, x * x, 2)]
    if kind == "static_drift":
        cx.append(("Xvvvv", v ** 4, 4))
    elif with_drift:
        cx += [("Xvv", v * v, 2), ("Xv" + s, v * x, 2), ("Xvvvv", v ** 4, 4)]
    if with_rudder:
        cx += [("Xdd", d * d, 2), ("Xrd", r * d, 2)]
    out["X"] = cx
    return out


def _speed_terms(kind, st, du, design_names: dict, zero_only: bool) -> dict:
    """Speed terms per channel: (name, column, order in du').

    The terms in the test's state are tried only when the runs at other speeds vary it (a
    speed series at zero drift says nothing of Yuv, and is not told so term by term).
    """
    key, s, _, _ = _PRIMARY[kind]
    x = st[key]
    varied = not zero_only and bool(np.any(np.abs(x[np.abs(du) > 0]) > _TOL))
    out = {"X": [("Xu", du, 1), ("Xuu", du * du, 2)]
           + ([("Xu" + 2 * s, du * x * x, 1)] if varied else [])}
    for F in ("Y", "N"):
        c = [(F + "0u", du, 1)] if F + "0" in design_names[F] else []
        if varied:
            c.append((F + "u" + s, du * x, 1))
            if kind == "static_rudder":
                c.append((F + "uud", du * du * x, 2))
        out[F] = c
    return out


def _order_word(names) -> str:
    top = max((len(parse_name(n).states) for n in names), default=0)
    return {0: "constant", 1: "linear fit", 2: "quadratic", 3: "cubic", 4: "quartic"}.get(
        top, f"order-{top} polynomial")


def _next_term(kind, st, names) -> tuple[str, np.ndarray] | None:
    """The next power of the test's state above those fitted (lack-of-fit check)."""
    key, s, _, _ = _PRIMARY[kind]
    powers = [len(t.states) for t in map(parse_name, names) if t.states and set(t.states) == {s}]
    if not powers:
        return None
    k = max(powers) + 2
    return _NEXT_DESC[key].format(k), st[key] ** k


def _grid_hint(kind, st) -> str:
    """What identifies the cross terms of drift with rudder (or yaw rate), from the design."""
    key = _PRIMARY[kind][0]
    beta = np.degrees(np.arcsin(np.clip(-st["v"], -1, 1)))
    x = np.degrees(st["d"]) if key == "d" else st["r"]
    sym, unit, word = (("delta", " deg", "rudder") if key == "d" else ("r'", "", "radius"))
    mixed = (np.abs(beta) > 1e-6) & (np.abs(x) > 1e-9)
    line = ""
    if np.count_nonzero(mixed) >= 1:
        k = x[mixed] / beta[mixed]
        if np.ptp(k) <= 1e-3 * np.max(np.abs(k)):
            line = (f"the runs with drift lie on {sym} = {np.mean(k):.3g} beta (a line), which "
                    "separates one combination of these terms only; ")
    b = float(np.max(np.abs(beta))) or 8.0
    xm = float(np.max(np.abs(x)))
    return (f"{line}run a drift x {word} grid, e.g. beta in {{-{b:.3g}, 0, {b:.3g}}} deg x "
            f"{sym} in {{-{xm:.3g}, 0, {xm:.3g}}}{unit}")


def _hints(kind, st, zero_only) -> dict:
    key, s, _, _ = _PRIMARY[kind]
    x = st[key]
    if key == "v":
        mags = ", ".join(sorted({f"{math.degrees(math.asin(min(abs(a), 1.0))):.3g}" for a in x
                                 if abs(a) > _TOL})) + " deg"
    elif key == "d":
        mags = ", ".join(sorted({f"{math.degrees(abs(a)):.3g}" for a in x if abs(a) > _TOL})) + \
            " deg"
    else:
        mags = ", ".join(sorted({f"{abs(a):.3g}" for a in x if abs(a) > _TOL}))
    h = {}
    what = {"v": "static drift runs at", "d": "rudder runs at", "r": "circular-motion runs at"}[key]
    level = {"v": "|drift|", "d": "|rudder|", "r": "|r'|"}[key]
    for F in ("Y", "N"):
        if zero_only:
            h[f"{F}v"] = ("needs static drift runs at non-zero drift (the runs at the design "
                          "speed are all at 0 deg)")
            continue
        h[f"{F}{3 * s}"] = (f"needs {what} >= 2 distinct non-zero {level} (have {mags}) and at "
                            "least one more run than terms")
        h[f"{F}{s}"] = {"v": "needs static drift runs at non-zero drift",
                        "d": "needs rudder runs at non-zero rudder angle",
                        "r": "needs circular-motion runs"}[key]
        h[f"{F}0"] = "needs one more run than the odd terms"
        if key != "v":
            grid = _grid_hint(kind, st)
            for t in ("v", "vvv") + (("vdd", "vvd") if key == "d" else ("vvr", "vrr")):
                h[f"{F}{t}"] = f"needs {what[:-3]} combining several drift and {level[1:-1]} " \
                               f"values: {grid}"
            if key == "r":
                for t in ("d", "ddd", "rrd", "rdd", "vrd"):
                    h[f"{F}{t}"] = ("needs circular-motion runs combining several radii and "
                                    "rudder angles (e.g. r' in {-0.6, -0.3, 0.3, 0.6} x delta "
                                    "in {-35, -20, 0, 20, 35} deg)")
    if key == "v":
        h["Xvv"] = ("needs static drift runs at non-zero drift (the runs at the design speed are "
                    "all at 0 deg)" if zero_only else
                    f"needs runs at >= 2 distinct |drift| (have {mags}, and zero if run)")
        h["Xvvvv"] = (f"needs runs at >= 3 distinct |drift| including 0 (have {mags}) and at "
                      "least 4 runs")
    else:
        h["X" + 2 * s] = f"needs {what} >= 2 distinct {level} (have {mags}, and zero if run)"
        grid = _grid_hint(kind, st)
        h["Xvv"] = h["Xv" + s] = f"needs {what[:-3]} combining several drift and " \
                                 f"{level[1:-1]} values: {grid}"
        h["Xvvvv"] = f"needs {what[:-3]} at >= 3 distinct |drift| including 0"
    return h


def _speed_hints(kind, U0, off) -> dict:
    speeds = ", ".join(sorted({f"{r.U:.4g}" for r in off})) + " m/s"
    what = {"static_drift": "non-zero drift", "static_rudder": "non-zero rudder angle",
            "circular_motion": "a turn"}[kind]
    base = f"(U0 = {U0:.4g} m/s; runs at other speeds: {speeds})"
    h = {"Xu": f"needs static runs at a speed other than the design speed {base}",
         "Xuu": f"needs runs at >= 2 speeds other than the design speed {base}"}
    _, s, _, _ = _PRIMARY[kind]
    h["Xu" + 2 * s] = f"needs runs at {what} at a speed other than the design speed {base}"
    for F in ("Y", "N"):
        h[F + "0u"] = h["Xu"]
        h[F + "u" + s] = f"needs runs at {what} at a speed other than the design speed {base}"
        h[F + "uud"] = (f"needs runs at {what} at >= 2 speeds other than the design speed "
                        f"{base}")
    return h


# -- the fits ------------------------------------------------------------------------------

def _check_primary(kind, design, symmetric, zero_only) -> tuple[bool, bool]:
    """(constant fitted, drift cross terms tried) of the design-speed fit; raise for data the
    odd fits cannot use."""
    labels = [r.label for r in design]
    st = _states(design)
    if zero_only:
        return True, False
    key, _, what, _ = _PRIMARY[kind]
    x = st[key]
    shown = {"v": (np.degrees(np.arcsin(np.clip(-x, -1, 1))), " deg"),
             "d": (np.degrees(x), " deg"), "r": (x, "")}[key]
    both = _sides(x, what, kind, symmetric, labels, *shown)
    if key == "v" and _distinct(x) < 1:
        raise InputError("static_drift: all runs are at zero drift; Yv and Nv need runs at "
                         "non-zero drift angles")
    if key == "d" and _distinct(x) < 1:
        raise InputError("static_rudder: all runs are at zero rudder; Yd and Nd need runs at "
                         "non-zero rudder angles")
    return both and not symmetric, key != "v" and _distinct(st["v"]) >= 1


def _fit_channel(kind, runs, ch, cols, hints, required, **kw):
    y, se, dof = _means(runs, ch)
    st = _states(runs)
    key = _PRIMARY[kind][0]
    second = st["v"] if key != "v" else st["d"]
    return fit_runs(FitSpec(y, se, dof, [r.label for r in runs], [(n, c) for n, c, _ in cols],
                            source=kind, method=_METHOD, weighted=False, hints=hints,
                            keys=_mean_keys(runs, ch),
                            required=required, orders={n: o for n, _, o in cols},
                            next_term=lambda names: _next_term(kind, st, names),
                            order_by=[st[key], second],
                            states=np.column_stack([st["v"], st["d"], st["r"]]), **kw))


def _small_angle(kind, runs, ch, symmetric) -> dict | None:
    """Slope of Y or N over the runs within the small range (or the runs nearest zero)."""
    key, s, _, _ = _PRIMARY[kind]
    name = ch + s
    a = np.array([_angles(r) for r in runs])
    dist = np.max(a / np.array([SMALL_RANGE["drift"], SMALL_RANGE["rudder"],
                                SMALL_RANGE["yaw_rate"]]), axis=1)
    if np.all(dist <= 1 + 1e-9):
        return None  # the fit is a small-angle fit already
    levels = np.unique(np.round(dist[dist > 1 + 1e-9], 9))
    for lim in np.concatenate([[1.0], levels]):
        sub = [r for r, dd in zip(runs, dist) if dd <= lim + 1e-9]
        st = _states(sub)
        x = st[key]
        both = bool(np.any(x > _TOL) and np.any(x < -_TOL))
        if _distinct(x) < 1 or not (both or symmetric) or len(sub) < 2:
            continue
        cols = _terms(kind, st, const=both and not symmetric,
                      with_drift=key != "v" and _distinct(st["v"]) >= 1)[ch]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = _fit_channel(kind, sub, ch, cols, {}, (), protected=(name,))
        hit = [d for d in fit.derivatives if d.name == name]
        if not hit or len(sub) <= len(fit.names):
            continue
        how = ("the runs within the small range" if lim <= 1.0 else
               "the runs nearest zero (too few within the small range)")
        return {"name": name, "value": hit[0].value, "std_error": hit[0].std_error,
                "range": _range_text(kind, sub), "runs": [r.label for r in sub],
                "terms": list(fit.names), "order": _order_word(fit.names), "how": how}
    return None


def _combine(kind: str, results: list[RunResult], *, symmetric: bool, limits: dict,
             design_speed_value: float | None, design_speed_how: str) -> DerivativeTable:
    if not results:
        return DerivativeTable()
    inside = [r for r in results if _in_range(r, limits)]
    outside = [r for r in results if not _in_range(r, limits)]
    common: list[str] = []
    if outside:
        common.append(f"runs {', '.join(r.label for r in outside)} are outside the fitted range "
                      f"({_limits_text(limits)}) and left out")
    if not inside:
        raise InputError(f"{kind}: no run within {_limits_text(limits)} (runs "
                         f"{', '.join(r.label for r in results)}); widen the range")
    U0, how = design_speed_value, design_speed_how
    if U0 is None:
        U0, how = design_speed(inside)
    if not any(_at_speed(r, U0) for r in inside):
        U1, how1 = design_speed(inside)
        warnings.warn(f"{kind}: no run at the design speed U0 = {U0:.4g} m/s ({how}): these "
                      f"runs are fitted at U = {U1:.4g} m/s ({how1.split(';')[0]} of them), and "
                      "their derivatives are for that speed", PmmkitWarning, stacklevel=3)
        U0, how = U1, f"{how1.split(';')[0]} of the {kind} runs: none at {U0:.4g} m/s"
    design = [r for r in inside if _at_speed(r, U0)]
    off = [r for r in inside if not _at_speed(r, U0)]
    st = _states(design)
    zero_only = kind == "static_drift" and bool(off) and _distinct(st["v"]) < 1
    const, with_drift = _check_primary(kind, design, symmetric, zero_only)
    if off:
        common.append(f"fitted on the runs at the design speed U0 = {U0:.4g} m/s ({how}); the "
                      f"runs at other speeds ({_labels_at(off)}) are used for the speed terms "
                      "only")
    cols = _terms(kind, st, const=const, with_drift=with_drift, zero_only=zero_only)
    hints = _hints(kind, st, zero_only)
    key, s, _, _ = _PRIMARY[kind]
    required = {} if zero_only else {"Y": (f"Y{s}",), "N": (f"N{s}",)}
    ders, refused, checks = [], [], []
    if zero_only:
        refused += [Refusal(n, kind, hints[n], tuple(r.label for r in design))
                    for n in ("Yv", "Nv", "Xvv")]
    speed_used = []
    speed_refused = []
    for ch in ("X", "Y", "N"):
        fit = _fit_channel(kind, design, ch, cols[ch], hints, required.get(ch, ()))
        chan = list(fit.derivatives)
        refused += fit.refused
        check = {"source": kind, "channel": ch, "design_speed": U0,
                 "range": _range_text(kind, design), **fit.to_dict()}
        order = _order_word(fit.names)
        primary = ch + s if ch != "X" else None
        small = (_small_angle(kind, design, ch, symmetric)
                 if primary and primary in fit.names else None)
        check["small_angle"] = small
        extra: dict[str, list[str]] = {}
        if small is not None:
            val = next(d.value for d in chan if d.name == primary)
            extra.setdefault(primary, []).append(
                f"{primary} = {val:.4g} from the {order} over {check['range']}; small-angle "
                f"slope {small['value']:.4g} (SE {small['std_error']:.2g}; {small['order']} "
                f"over {small['range']}, {len(small['runs'])} runs: {small['how']})")
        why = fit.systematic()
        check["systematic"] = why
        # a warning needs the evidence and a size that matters (a tiny systematic part of
        # very precise run means is noted in the checks only)
        check["warned"] = material = bool(why) and fit.relative_residual >= SYSTEMATIC_SIZE
        if material:
            msg = (f"{kind} {ch}': systematic residuals about the {order} "
                   f"({', '.join(fit.names)}) over {check['range']} ({len(design)} runs; "
                   f"{why}; largest residual {check['max_abs_residual']:.2g}): the polynomial "
                   "does not describe the forces over this range (a term outside it, e.g. a "
                   "cross-flow drag |v|v, or too wide a range)")
            if small is not None:
                val = next(d.value for d in chan if d.name == primary)
                msg += (f"; {primary} = {val:.4g} from the {order}, small-angle slope "
                        f"{small['value']:.4g} over {small['range']}")
            opt = {"v": "drift_max", "d": "rudder_max", "r": "yaw_rate_max"}[key]
            msg += f"; {opt} limits the fitted range"
            warnings.warn(msg, PmmkitWarning, stacklevel=4)
            for d in chan:
                extra.setdefault(d.name, []).append(
                    f"systematic residuals ({why}): the {order} does not describe "
                    f"{ch}' over {check['range']}")
        # the notes for the whole fit go on its first term (the slope; X0), once
        first = chan[0].name if chan else None
        chan = [dataclasses.replace(d, notes=d.notes + (tuple(common) if d.name == first else ())
                                    + tuple(extra.get(d.name, ())))
                if (common and d.name == first) or d.name in extra else d for d in chan]
        ders += chan
        if off:
            sp, srf, scheck = _speed_fit(kind, design, off, ch, fit.names, const, with_drift,
                                         zero_only, U0, how)
            ders += sp
            refused += srf
            speed_used += [d.name for d in sp]
            speed_refused += srf
            check["speed_fit"] = scheck
        checks.append(check)
    if off and not speed_used:
        warnings.warn(f"{kind}: the runs {_labels_at(off)} are not at the design speed U0 = "
                      f"{U0:.4g} m/s ({how}) and identify no speed term ("
                      + "; ".join(f"{r.name}: {r.reason}" for r in speed_refused[:3])
                      + "): they are left out of the fits", PmmkitWarning, stacklevel=3)
    return DerivativeTable(ders, refused, results, fit_checks=checks)


def _speed_fit(kind, design, off, ch, design_names, const, with_drift, zero_only, U0, how):
    """Speed terms of one channel: joint fit of the design-speed model and du' terms."""
    runs = design + off
    st = _states(runs)
    du = _du(runs, U0)
    cols = [c for c in _terms(kind, st, const=const, with_drift=with_drift,
                              zero_only=zero_only)[ch] if c[0] in design_names]
    speed = _speed_terms(kind, st, du, {"Y": design_names, "N": design_names, "X": []},
                         zero_only)[ch]
    names = [n for n, _, _ in speed]
    y, se, dof = _means(runs, ch)
    orders = {n: 0 for n, _, _ in cols}
    orders.update({n: o for n, _, o in speed})
    fit = fit_runs(FitSpec(
        y, se, dof, [r.label for r in runs],
        [(n, c) for n, c, _ in cols] + [(n, c) for n, c, _ in speed], source=kind,
        method=f"{_METHOD}; speed terms in du' = (U - U0)/U, U0 = {U0:.4g} m/s "
               f"({how}), fitted with the design-speed terms "
               f"({', '.join(design_names)}) over the runs at every speed",
        weighted=False, hints=_speed_hints(kind, U0, off),
        keys=_mean_keys(runs, ch),
        # the first-order speed terms are the speed derivatives of the test:
        # from one other speed they are kept with a note (a secant through the
        # two speeds includes Xuu du'), not refused as confounded
        protected=tuple(design_names) + tuple(n for n, _, o in speed if o == 1),
        orders=orders))
    ders = [d for d in fit.derivatives if d.name in names]
    refused = [r for r in fit.refused if r.name in names]
    return ders, refused, {"terms": fit.names, "runs": list(fit.labels),
                           "condition_number": fit.cond, "vif": fit.vif,
                           "order_selection": fit.selection}


def range_limits(drift_max=None, rudder_max=None, yaw_rate_max=None) -> dict:
    """The ranges of the static fits, checked: {"drift": deg, "rudder": deg, "yaw_rate": r'}.

    Raises
    ------
    InputError
        A range that is not a positive number.
    """
    out = {}
    for key, val, unit in (("drift", drift_max, "deg"), ("rudder", rudder_max, "deg"),
                           ("yaw_rate", yaw_rate_max, "(r')")):
        if val is None:
            continue
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not (
                math.isfinite(val) and val > 0):
            raise InputError(f"{key}_max must be a positive number ({unit}), got {val!r}")
        out[key] = float(val)
    return out


def combine_static_drift(results: list[RunResult], *, symmetric: bool = False,
                         drift_max: float | None = None, rudder_max: float | None = None,
                         yaw_rate_max: float | None = None, design_speed: float | None = None,
                         design_speed_how: str = "given") -> DerivativeTable:
    """Yv, Yvvv, Nv, Nvvv (+ asymmetry Y0, N0), X0, Xvv, Xvvvv from static drift runs.

    Parameters
    ----------
    results : list of RunResult
        From :func:`analyse_static_run` (rudder 0) or static summary-table rows.
    symmetric : bool
        Accept drift angles on one side only, assuming Y, N odd in v (no constant).
    drift_max, rudder_max : float, optional
        Fit only the runs with |beta|, |delta| up to this, deg.
    yaw_rate_max : float, optional
        Fit only the runs with |r'| up to this.
    design_speed : float, optional
        U0, m/s; default: the most frequent run speed. Runs at other speeds give the speed
        terms (Xu, Xuu, Yuv, Nuv ...) only.
    design_speed_how : str
        How ``design_speed`` was chosen (for the notes).
    """
    return _combine("static_drift", results, symmetric=symmetric,
                    limits=range_limits(drift_max, rudder_max, yaw_rate_max),
                    design_speed_value=design_speed, design_speed_how=design_speed_how)


def combine_static_rudder(results: list[RunResult], *, symmetric: bool = False,
                          drift_max: float | None = None, rudder_max: float | None = None,
                          yaw_rate_max: float | None = None, design_speed: float | None = None,
                          design_speed_how: str = "given") -> DerivativeTable:
    """Yd, Nd, Yddd, Nddd, Xdd (+ Y0, N0, X0) and, with several drift angles, cross terms;
    with runs at several speeds Yud, Nud, Yuud, Nuud, Xu, Xuu, Xudd. Parameters as
    :func:`combine_static_drift`."""
    return _combine("static_rudder", results, symmetric=symmetric,
                    limits=range_limits(drift_max, rudder_max, yaw_rate_max),
                    design_speed_value=design_speed, design_speed_how=design_speed_how)


def combine_circular_motion(results: list[RunResult], *, symmetric: bool = False,
                            drift_max: float | None = None, rudder_max: float | None = None,
                            yaw_rate_max: float | None = None,
                            design_speed: float | None = None,
                            design_speed_how: str = "given") -> DerivativeTable:
    """Yr, Yrrr, Nr, Nrrr, Xrr (+ Y0, N0, X0) and, with drift, Yvvr, Yvrr, ... from r' = L/R;
    with runs at several speeds Yur, Nur, Xu, Xuu, Xurr. Parameters as
    :func:`combine_static_drift`."""
    return _combine("circular_motion", results, symmetric=symmetric,
                    limits=range_limits(drift_max, rudder_max, yaw_rate_max),
                    design_speed_value=design_speed, design_speed_how=design_speed_how)
