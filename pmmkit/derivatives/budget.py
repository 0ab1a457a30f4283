"""The uncertainty budget of a derivative table: statistical (type A), bias (type B), combined.

A derivative's statistical standard uncertainty u_A is its standard error (the fits and the
scatter of the runs, docs/analysis.md). The campaign's ``[uncertainty]`` table
(:mod:`pmmkit.campaign.uncertainty_table`) states the type B uncertainties of what no scatter
shows; :mod:`pmmkit.derivatives.type_b` propagates each to every derivative by re-running the
analysis with that source perturbed. This module holds the result and says what it means:

* per source s and derivative: the component u_s = |c_s| u(x_s) (GUM JCGM 100:2008 5.1.3,
  the sensitivity coefficient c_s found numerically), for a source independent per run the
  root sum of squares of its runs' components;
* the type B covariance C_B = sum_s g_s g_s^T (g_s the vector of signed changes of all the
  derivatives for a +u error of source s, or of one run's setting), so that a source shared by
  every run correlates every derivative it moves (GUM 5.2.2, eq. (13), and F.1.2.3: one
  instrument, one calibration) and different sources are independent;
* the combined covariance C = C_A + C_B (type A and type B components combine alike, GUM
  E.3), u_c = sqrt(u_A^2 + u_B^2), and the expanded 95 % interval value +- k u_c with k the
  t quantile at the Welch-Satterthwaite degrees of freedom nu_eff = u_c^4 / (u_A^4 / nu_A)
  (GUM G.4.1, eq. (G.2b); the type B components taken as known exactly, nu = inf, G.4.2).

derivatives.csv and ``covariance.csv`` stay statistical; the budget is ``uncertainty_budget``
in derivatives.json and a section of derivatives.md, the combined covariance
``covariance_combined.csv``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from pmmkit.campaign.uncertainty_table import STATISTICAL_ONLY
from pmmkit.derivatives.covariance import JointCovariance
from pmmkit.errors import InputError

__all__ = ["UncertaintyBudget", "budget_from_doc", "STATISTICAL_ONLY", "budget_markdown",
           "statistical_only_markdown"]



def _f(x) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


@dataclass
class UncertaintyBudget:
    """Type B components of every derivative of a table, and their covariance.

    Attributes
    ----------
    keys : list of (str, str)
        The estimates, keyed as the joint covariance is (:func:`covariance_key`: the
        total-speed twins with the source tagged ``" (total speed)"``).
    values : ndarray (n,)
        Their values.
    sources : list of dict
        Each source as stated (:meth:`pmmkit.campaign.uncertainty_table.Source.to_dict`) with
        ``runs``: the runs (and table rows) its error was applied to.
    components : dict of str to ndarray (n,)
        Source -> the derivatives' type B standard uncertainty from it (>= 0).
    cov_b : ndarray (n, n)
        The type B covariance.
    notes : list of str
        How it was found, what it leaves out.
    repeatability : list of dict
        Per test kind with repeat runs: the repeat groups and the scatter between them
        against the runs' own standard errors.
    stated : dict
        The ``[uncertainty]`` table as stated.
    """

    keys: list
    values: np.ndarray
    sources: list
    components: dict
    cov_b: np.ndarray
    notes: list = field(default_factory=list)
    repeatability: list = field(default_factory=list)
    stated: dict = field(default_factory=dict)

    def __post_init__(self):
        self.keys = [tuple(k) for k in self.keys]
        n = len(self.keys)
        self.values = np.asarray(self.values, dtype=float).reshape(n)
        self.cov_b = np.asarray(self.cov_b, dtype=float).reshape(n, n)
        self.components = {k: np.asarray(v, dtype=float).reshape(n)
                           for k, v in self.components.items()}
        self._index = {k: i for i, k in enumerate(self.keys)}

    def __contains__(self, key) -> bool:
        return tuple(key) in self._index

    @property
    def u_b(self) -> np.ndarray:
        """Type B standard uncertainty of every estimate (sqrt of the diagonal of C_B)."""
        return np.sqrt(np.clip(np.diag(self.cov_b), 0.0, None))

    def sub(self, keys: Sequence) -> np.ndarray:
        """C_B of some keys; zero rows and columns for keys it does not hold."""
        keys = [tuple(k) for k in keys]
        idx = [self._index.get(k) for k in keys]
        out = np.zeros((len(keys), len(keys)))
        held = [i for i, j in enumerate(idx) if j is not None]
        if held:
            j = [idx[i] for i in held]
            out[np.ix_(held, held)] = self.cov_b[np.ix_(j, j)]
        return out

    def combined(self, statistical: JointCovariance) -> JointCovariance:
        """C_A + C_B on the keys of the statistical covariance (NaN rows stay NaN)."""
        B = self.sub(statistical.keys)
        notes = list(statistical.notes) + [
            "combined: statistical (type A) + bias (type B, the campaign's [uncertainty]) "
            "covariance"]
        return JointCovariance(list(statistical.keys), statistical.matrix + B, notes)

    # -- per derivative --------------------------------------------------------------------
    def rows(self, estimates: Mapping) -> list[dict]:
        """Per estimate: u_A, u_B by source, u_B, u_c, nu_eff, k and the combined 95 %
        interval.

        Parameters
        ----------
        estimates : mapping of key to Derivative
            The table's estimates by covariance key (u_A = its standard error, nu_A its
            degrees of freedom).
        """
        # deferred: scipy.stats costs ~0.3 s to import; a table read back for a model or a
        # simulation states no budget (tests/test_import_cost.py)
        from scipy import stats

        ub = self.u_b
        out = []
        for i, key in enumerate(self.keys):
            d = estimates.get(key)
            uA = d.std_error if d is not None else math.nan
            nuA = d.dof if d is not None else math.inf
            uc = math.hypot(uA, ub[i]) if math.isfinite(uA) else math.nan
            if math.isfinite(uc) and uc > 0 and math.isfinite(nuA) and uA > 0:
                nu = uc ** 4 / (uA ** 4 / max(nuA, 1.0))
            else:
                nu = math.inf
            k = float(stats.t.ppf(0.975, nu)) if math.isfinite(nu) else float(stats.norm.ppf(
                0.975))
            v = self.values[i]
            by = {s: float(c[i]) for s, c in self.components.items()}
            main = max(by, key=by.get) if by and max(by.values()) > 0 else None
            out.append({"name": key[0], "source": key[1], "value": _f(v), "u_A": _f(uA),
                        "u_B": {s: _f(x) for s, x in by.items()}, "u_B_total": _f(ub[i]),
                        "u_c": _f(uc), "dof_eff": _f(nu), "k": k,
                        "ci_low": _f(v - k * uc), "ci_high": _f(v + k * uc),
                        "largest_b_source": main,
                        "b_over_a": _f(ub[i] / uA) if math.isfinite(uA) and uA > 0 else None})
        return out

    # -- files -----------------------------------------------------------------------------
    def to_dict(self, estimates: Mapping | None = None) -> dict:
        """``uncertainty_budget`` of derivatives.json: the sources, one row per estimate (with
        ``estimates``), the type B covariance, notes and the repeatability."""
        return {"stated": dict(self.stated), "sources": list(self.sources),
                "derivatives": self.rows(estimates or {}),
                "covariance_b": {"keys": [list(k) for k in self.keys],
                                 "matrix": [[float(x) for x in r] for r in self.cov_b]},
                "components": {s: [float(x) for x in c] for s, c in self.components.items()},
                "values": [_f(x) for x in self.values],
                "repeatability": list(self.repeatability), "notes": list(self.notes)}


def budget_from_doc(doc: Mapping, path=None) -> UncertaintyBudget | None:
    """The ``uncertainty_budget`` of a derivatives.json (None when absent or null).

    Raises
    ------
    InputError
        A budget whose ``covariance_b`` is not n keys and an n x n matrix of numbers, or whose
        ``components`` do not have n entries (naming the file and key).
    """
    b = doc.get("uncertainty_budget") if isinstance(doc, Mapping) else None
    if not isinstance(b, Mapping):
        return None
    where = "uncertainty_budget"
    cov = b.get("covariance_b")
    if not isinstance(cov, Mapping):
        raise InputError("missing the type B covariance ('keys' and 'matrix')", file=path,
                         key=f"{where}.covariance_b")
    keys, mat = cov.get("keys"), cov.get("matrix")
    if not isinstance(keys, list) or not all(isinstance(k, list) and len(k) == 2
                                             for k in keys):
        raise InputError("expected n pairs [name, source]", file=path,
                         key=f"{where}.covariance_b.keys")
    n = len(keys)
    try:
        M = np.array(mat, dtype=float)
    except (TypeError, ValueError):
        M = None
    if M is None or M.shape != (n, n) or not np.all(np.isfinite(M)):
        raise InputError(f"expected a {n} x {n} matrix of finite numbers (one row per key)",
                         file=path, key=f"{where}.covariance_b.matrix")
    comps = {}
    for s, c in (b.get("components") or {}).items():
        try:
            arr = np.array(c, dtype=float)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.shape != (n,):
            raise InputError(f"expected {n} numbers (one per key)", file=path,
                             key=f"{where}.components.{s}")
        comps[str(s)] = arr
    vals = b.get("values")
    values = np.array([math.nan if x is None else float(x) for x in vals], dtype=float) \
        if isinstance(vals, list) and len(vals) == n else np.full(n, math.nan)
    return UncertaintyBudget(keys=[tuple(map(str, k)) for k in keys], values=values,
                             sources=list(b.get("sources") or []), components=comps, cov_b=M,
                             notes=[str(x) for x in b.get("notes") or ()],
                             repeatability=list(b.get("repeatability") or []),
                             stated=dict(b.get("stated") or {}))


def _sig(x, digits: int = 3) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.{digits}g}"


def statistical_only_markdown() -> str:
    """The section of derivatives.md without an ``[uncertainty]`` table."""
    return ("## Uncertainty budget\n\n" + STATISTICAL_ONLY[0].upper() + STATISTICAL_ONLY[1:]
            + ". The standard errors and 95 % intervals above are type A (the records' and "
            "runs' scatter, docs/analysis.md); docs/uncertainty.md says how to add the type B "
            "part.\n")


def budget_markdown(doc: Mapping) -> str:
    """The "Uncertainty budget" section of derivatives.md from ``uncertainty_budget``
    (:meth:`UncertaintyBudget.to_dict`)."""
    rows = doc.get("derivatives") or []
    sources = [s["name"] for s in doc.get("sources") or []]
    lines = ["## Uncertainty budget", "",
             "Statistical (type A: u_A, the standard error of derivatives.csv), bias (type B: "
             "u_B, from the campaign's [uncertainty] table, propagated by re-analysing the "
             "campaign with each source perturbed) and combined (u_c = sqrt(u_A^2 + u_B^2)); "
             "the 95 % interval is value +- k u_c, k at the Welch-Satterthwaite degrees of "
             "freedom (docs/uncertainty.md).", "",
             "| name | source | value | u_A | u_B | u_c | u_B / u_A | 95 % (combined) | largest "
             "bias source |", "|---|---|---:|---:|---:|---:|---:|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['source']} | {_sig(r.get('value'), 4)} | "
                     f"{_sig(r.get('u_A'), 2)} | {_sig(r.get('u_B_total'), 2)} | "
                     f"{_sig(r.get('u_c'), 2)} | {_sig(r.get('b_over_a'), 2)} | "
                     f"[{_sig(r.get('ci_low'), 4)}, {_sig(r.get('ci_high'), 4)}] | "
                     f"{r.get('largest_b_source') or '-'} |")
    if sources:
        lines += ["", "Bias (type B) standard uncertainty by source:", "",
                  "| name | source | " + " | ".join(sources) + " |",
                  "|---|---|" + "---:|" * len(sources)]
        for r in rows:
            by = r.get("u_B") or {}
            lines.append(f"| {r['name']} | {r['source']} | "
                         + " | ".join(_sig(by.get(s), 2) for s in sources) + " |")
        lines += ["", "Sources (standard uncertainties as stated, k = 1):", ""]
        for s in doc.get("sources") or []:
            corr = ("independent per run" if s.get("correlation") == "per_run"
                    else "shared by every run")
            where = f" ({s['runs_text']})" if s.get("runs_text") else ""
            lines.append(f"- {s['name']}: {s['what']}, {s['stated']}, {corr}{where}")
    rep = doc.get("repeatability") or []
    if rep:
        lines += ["", "Repeatability:", ""]
        lines += [f"- {r['text']}" for r in rep]
    notes = doc.get("notes") or []
    if notes:
        lines += ["", "Notes:", ""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"
