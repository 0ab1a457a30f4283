"""The joint covariance of a campaign's derivatives (carriage and total-speed normalisation).

Every derivative is estimated by one fit: a cross-run regression of run-level coefficients
(:func:`pmmkit.derivatives.regression.fit_runs`, also the weighted means and the amplitude
regressions of the PMM kinds), the first-harmonic fit of a PMM kind, or the joint time-domain
fit of yaw with drift. The covariance of two derivatives is

* the same fit: the fit's covariance (``Derivative.fit_cov``: the correlation of the propagated
  covariance G diag(se^2) G^T, or of the scatter covariance for runs without standard errors),
  scaled so that the diagonal is the SE^2 reported;
* two fits of the same runs (Y and N of static drift runs; Yv and Yvvv of pure sway; the
  carriage and the total-speed fit of a PMM kind): each derivative is a linear combination of
  run-level coefficients (``Derivative.influence``), whose covariance Sigma is known run by run
  (within one channel's fit of a record: the HAC correlation scaled to the reported SEs; between
  two channels or fits of the same record: the cross-covariance of their per-cycle estimates,
  :meth:`pmmkit.fitting.cyclefit.CoefficientEstimate.cross_covariance`, and zero when the fits have
  no per-cycle estimates, e.g. the rows of a summary table). The correlation of g_a^T Sigma g_b is
  kept and scaled to the reported SEs;
* otherwise zero: different test kinds come from different runs, and a joint time-domain fit is
  no combination of run-level coefficients, so it is uncorrelated with the other fits (the
  notes say which).

The assembled correlation matrix is checked for positive semi-definiteness; eigenvalues below
zero (from mixing the two constructions) are clipped and the diagonal restored, and the notes
say by how much. A derivative without a standard error has a NaN row.

Keys: ``(name, source)`` as in derivatives.csv; the total-speed twins of the PMM derivatives
``(name, source + " (total speed)")`` (:data:`TOTAL_SPEED_TAG`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pandas is imported where a frame is made or read by it: a table-based
    import pandas as pd  # command reads pmmkit's plain tables without it (files.plain_csv)

from pmmkit.errors import InputError

__all__ = ["JointCovariance", "joint_covariance", "campaign_covariance", "TOTAL_SPEED_TAG",
           "COVARIANCE_COLUMNS", "covariance_key", "nearest_correlation"]

TOTAL_SPEED_TAG = " (total speed)"
COVARIANCE_COLUMNS = ("name_i", "source_i", "name_j", "source_j", "cov")


def covariance_key(name: str, source: str, total_speed: bool = False) -> tuple[str, str]:
    """The key of a derivative in the joint covariance: (name, source), the source tagged
    :data:`TOTAL_SPEED_TAG` for a total-speed twin."""
    return (name, source + (TOTAL_SPEED_TAG if total_speed else ""))


def nearest_correlation(R: np.ndarray) -> tuple[np.ndarray, float]:
    """A correlation matrix made positive semi-definite by clipping negative eigenvalues.

    Returns the repaired matrix (unit diagonal restored) and the smallest eigenvalue before
    the repair (>= 0 when nothing was done).
    """
    R = 0.5 * (R + R.T)
    if R.size == 0:
        return R, 0.0
    lam, vec = np.linalg.eigh(R)
    low = float(lam[0])
    if low >= -1e-10:
        return R, low
    lam = np.clip(lam, 0.0, None)
    R2 = (vec * lam) @ vec.T
    d = np.sqrt(np.clip(np.diag(R2), 1e-300, None))
    R2 = R2 / np.outer(d, d)
    np.fill_diagonal(R2, 1.0)
    return R2, low


@dataclass
class JointCovariance:
    """Covariance of derivative estimates, keyed by (name, source).

    Attributes
    ----------
    keys : list of (str, str)
        (name, source); total-speed twins have the source tagged " (total speed)".
    matrix : ndarray, shape (n, n)
        Covariance (SNAME L^2 prime squared); NaN rows for estimates without a standard error.
    notes : list of str
        What was taken as uncorrelated and why; repairs.
    """

    keys: list
    matrix: np.ndarray
    notes: list = field(default_factory=list)

    def __post_init__(self):
        self.keys = [tuple(k) for k in self.keys]
        self.matrix = np.asarray(self.matrix, dtype=float).reshape(len(self.keys),
                                                                    len(self.keys))
        self._index = {k: i for i, k in enumerate(self.keys)}

    def __contains__(self, key) -> bool:
        return tuple(key) in self._index

    def std_error(self, key) -> float:
        """sqrt of the diagonal entry of ``key``."""
        v = self.matrix[self._index[tuple(key)]][self._index[tuple(key)]]
        return math.sqrt(v) if math.isfinite(v) and v >= 0 else math.nan

    def sub(self, keys: Sequence) -> np.ndarray:
        """The covariance of some keys (KeyError for a key not held)."""
        idx = [self._index[tuple(k)] for k in keys]
        return self.matrix[np.ix_(idx, idx)]

    def correlation(self) -> np.ndarray:
        """The correlation matrix (NaN rows where there is no standard error)."""
        sd = np.sqrt(np.clip(np.diag(self.matrix), 0.0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.matrix / np.outer(sd, sd)

    def to_frame(self) -> pd.DataFrame:
        """Long format (``covariance.csv``): name_i, source_i, name_j, source_j, cov, for every
        pair i <= j (table order) whose covariance is not zero, and every diagonal entry.
        Pairs not listed are uncorrelated."""
        rows = []
        n = len(self.keys)
        for i in range(n):
            for j in range(i, n):
                c = self.matrix[i, j]
                if i == j or (math.isfinite(c) and c != 0.0):
                    rows.append((*self.keys[i], *self.keys[j], c))
        import pandas as pd

        return pd.DataFrame(rows, columns=list(COVARIANCE_COLUMNS))

    def to_dict(self) -> dict:
        """JSON view: keys, matrix (null for NaN) and notes."""
        return {"keys": [list(k) for k in self.keys],
                "matrix": [[None if not math.isfinite(x) else float(x) for x in row]
                           for row in self.matrix],
                "notes": list(self.notes)}

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, path=None) -> "JointCovariance":
        """Read the long format of :meth:`to_frame` (checked: columns, numbers, symmetry of
        repeated pairs).

        Raises
        ------
        InputError
            A missing column, a value that is not a number, a pair given twice with two
            values, an off-diagonal pair whose diagonal entries are missing.
        """
        missing = [c for c in COVARIANCE_COLUMNS if c not in frame.columns]
        if missing:
            raise InputError(f"missing column {missing[0]!r} (expected "
                             f"{', '.join(COVARIANCE_COLUMNS)})", file=path, line=1)
        return cls.from_records(frame[list(COVARIANCE_COLUMNS)].to_dict("records"), path)

    @classmethod
    def from_records(cls, records: Sequence[Mapping], path=None) -> "JointCovariance":
        """:meth:`from_frame` of the frame's rows as mappings (column -> value), every one
        with the columns of :data:`COVARIANCE_COLUMNS` (a plain covariance.csv read without
        pandas: :func:`pmmkit.derivatives.table.read_covariance_csv`).

        Raises
        ------
        InputError
            As :meth:`from_frame`.
        """
        keys: dict = {}
        entries = {}
        for n, row in enumerate(records, start=2):
            si, sj = row["source_i"], row["source_j"]
            ki = (str(row["name_i"]).strip(), str(si if isinstance(si, str) else "").strip())
            kj = (str(row["name_j"]).strip(), str(sj if isinstance(sj, str) else "").strip())
            try:
                c = float(row["cov"])
            except (TypeError, ValueError):
                raise InputError(f"not a number: {row['cov']!r}", file=path, line=n,
                                 column="cov") from None
            for k in (ki, kj):
                keys.setdefault(k, len(keys))
            pair = (keys[ki], keys[kj]) if keys[ki] <= keys[kj] else (keys[kj], keys[ki])
            old = entries.get(pair)
            if old is not None and not (old == c or (math.isnan(old) and math.isnan(c))):
                raise InputError(f"the pair {ki[0]} ({ki[1]}), {kj[0]} ({kj[1]}) is given twice "
                                 f"with different covariances ({old:g}, {c:g})", file=path,
                                 line=n)
            entries[pair] = c
        m = len(keys)
        M = np.zeros((m, m))
        have_diag = np.zeros(m, bool)
        for (i, j), c in entries.items():
            M[i, j] = M[j, i] = c
            if i == j:
                have_diag[i] = True
        order = sorted(keys, key=keys.get)
        if not have_diag.all():
            k = order[int(np.flatnonzero(~have_diag)[0])]
            raise InputError(f"{k[0]} ({k[1]}) has covariances but no variance (its row with "
                             "name_i = name_j, source_i = source_j)", file=path)
        return cls(order, M)


def _run_index(runs: Iterable) -> dict:
    out = {}
    for r in runs:
        out.setdefault(r.label, r)
    return out


def _estimate_of(run, ns: str, channel: str):
    """The CoefficientEstimate behind a run-level coordinate's namespace, or None."""
    res = run
    if ns.startswith("total"):
        res = run if run.speed_ratio is not None else run.total_speed
        if res is None:
            return None
    sets = res.first_harmonic if ns.endswith("/first") else res.coefficients
    return sets.get(channel)


def _run_sigma(run, coords: list) -> tuple[np.ndarray, bool]:
    """Covariance of the coordinates (ns, channel, name) of one run; True when a pair of
    different fits of the run had no cross-covariance (taken as zero)."""
    groups: dict = {}
    for i, (ns, ch, name) in enumerate(coords):
        groups.setdefault((ns, ch), []).append((i, name))
    S = np.zeros((len(coords), len(coords)))
    ests = {g: _estimate_of(run, *g) for g in groups}
    gaps = False
    for g, members in groups.items():
        est = ests[g]
        if est is None:
            for i, _ in members:
                S[i, i] = math.nan
            continue
        idx = [i for i, _ in members]
        pos = [est.names.index(nm) for _, nm in members]
        S[np.ix_(idx, idx)] = est.covariance[np.ix_(pos, pos)]
    keys = list(groups)
    for a in range(len(keys)):
        for b in range(a + 1, len(keys)):
            ea, eb = ests[keys[a]], ests[keys[b]]
            if ea is None or eb is None:
                continue
            cross = ea.cross_covariance(eb)
            if cross is None:
                gaps = True
                continue
            ia = [i for i, _ in groups[keys[a]]]
            ib = [i for i, _ in groups[keys[b]]]
            pa = [ea.names.index(nm) for _, nm in groups[keys[a]]]
            pb = [eb.names.index(nm) for _, nm in groups[keys[b]]]
            block = cross[np.ix_(pa, pb)]
            S[np.ix_(ia, ib)] = block
            S[np.ix_(ib, ia)] = block.T
    ok = np.isfinite(np.diag(S)) & (np.diag(S) > 0)
    if ok.sum() >= 2:
        sd = np.sqrt(np.diag(S)[ok])
        R, _ = nearest_correlation(S[np.ix_(ok, ok)] / np.outer(sd, sd))
        S[np.ix_(ok, ok)] = R * np.outer(sd, sd)
    return S, gaps


def joint_covariance(items: Sequence[tuple[tuple[str, str], object]], runs: Iterable
                     ) -> JointCovariance:
    """The joint covariance of derivatives (module docstring).

    Parameters
    ----------
    items : sequence of (key, Derivative)
        Each derivative with its key (:func:`covariance_key`).
    runs : iterable of RunResult
        The carriage run results of the campaign (their ``total_speed`` results are found
        from them).

    Returns
    -------
    JointCovariance
    """
    keys = [tuple(k) for k, _ in items]
    ders = [d for _, d in items]
    n = len(ders)
    se = np.array([d.std_error for d in ders], dtype=float)
    finite = np.isfinite(se)
    by_label = _run_index(runs)
    # run-level coordinates used by the influences
    coords: dict = {}
    for d in ders:
        for key, _ in d.influence:
            coords.setdefault(tuple(key), len(coords))
    per_run: dict = {}
    for key, i in coords.items():
        per_run.setdefault(key[0], []).append((i, key[1:]))
    m = len(coords)
    Sigma = np.zeros((m, m))
    no_cross = []
    for label, members in per_run.items():
        idx = [i for i, _ in members]
        run = by_label.get(label)
        if run is None:
            Sigma[idx, idx] = math.nan
            continue
        S, gaps = _run_sigma(run, [c for _, c in members])
        Sigma[np.ix_(idx, idx)] = S
        if gaps:
            no_cross.append(label)
    Sigma = np.where(np.isfinite(Sigma), Sigma, 0.0)
    Gm = np.zeros((n, m))
    for a, d in enumerate(ders):
        for key, w in d.influence:
            Gm[a, coords[tuple(key)]] += w
    P = Gm @ Sigma @ Gm.T
    pd_ = np.sqrt(np.clip(np.diag(P), 0.0, None))
    C = np.zeros((n, n))
    for a in range(n):
        da = ders[a]
        for b in range(a, n):
            db = ders[b]
            if a == b:
                c = se[a] ** 2
            elif da.fit_id and da.fit_id == db.fit_id and 0 <= db.fit_index < len(da.fit_cov):
                c = da.fit_cov[db.fit_index]
            elif da.influence and db.influence and pd_[a] > 0 and pd_[b] > 0:
                c = P[a, b] / (pd_[a] * pd_[b]) * se[a] * se[b]
            else:
                c = 0.0
            C[a, b] = C[b, a] = c
    notes = ["derivatives of different test kinds come from different runs: uncorrelated"]
    lonely = sorted({f"{d.source} ({', '.join(x.name for x in ders if x.fit_id == d.fit_id)})"
                     for d in ders if not d.influence and d.fit_id})
    if lonely:
        notes.append("fits that are no combination of run-level coefficients (joint time-domain "
                     "fits): correlated within the fit only, taken as uncorrelated with the "
                     "other fits of the same runs: " + "; ".join(lonely))
    if no_cross:
        shown = ", ".join(no_cross[:5]) + (" ..." if len(no_cross) > 5 else "")
        notes.append(f"runs without per-cycle estimates of two fits ({shown}, e.g. summary-table "
                     "rows): the cross-covariance of their channels (Y and N) is unknown and "
                     "taken as zero")
    # positive semi-definite, on the estimates with a standard error
    ok = finite & (se > 0)
    if ok.sum() >= 2:
        sd = se[ok]
        R, low = nearest_correlation(C[np.ix_(ok, ok)] / np.outer(sd, sd))
        if low < -1e-10:
            notes.append(f"the assembled correlation matrix had a smallest eigenvalue {low:.3g}: "
                         "negative eigenvalues clipped to zero, unit diagonal restored")
        C[np.ix_(ok, ok)] = R * np.outer(sd, sd)
    bad = ~finite
    if bad.any():
        C[bad, :] = math.nan
        C[:, bad] = math.nan
        notes.append("no standard error (nan row): " + ", ".join(
            f"{k[0]} ({k[1]})" for k, b in zip(keys, bad) if b))
    return JointCovariance(keys, C, notes)


def campaign_covariance(results) -> JointCovariance:
    """The joint covariance of a :class:`~pmmkit.derivatives.analysis.CampaignResults`: its
    derivatives and the total-speed twins (``results.total_speed``)."""
    items = [(covariance_key(d.name, d.source), d) for d in results.derivatives]
    for tab in (getattr(results, "total_speed", None) or {}).values():
        items += [(covariance_key(d.name, d.source, True), d) for d in tab.derivatives]
    return joint_covariance(items, results.runs)


def covariance_from_doc(doc: Mapping, path=None) -> JointCovariance | None:
    """The ``covariance`` entry of a derivatives.json (None when absent)."""
    cov = doc.get("covariance") if isinstance(doc, Mapping) else None
    if not isinstance(cov, Mapping):
        return None
    keys, mat = cov.get("keys"), cov.get("matrix")
    if not isinstance(keys, list) or not isinstance(mat, list) or len(mat) != len(keys) or any(
            not isinstance(r, list) or len(r) != len(keys) for r in mat):
        raise InputError("'covariance' must hold 'keys' (n pairs [name, source]) and an n x n "
                         "'matrix'", file=path)
    M = np.array([[math.nan if x is None else float(x) for x in r] for r in mat], dtype=float)
    return JointCovariance([tuple(map(str, k)) for k in keys], M,
                           [str(x) for x in cov.get("notes") or ()])
