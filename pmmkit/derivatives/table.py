"""One condition's derivative table: every estimate with its uncertainty, and what was tested.

:class:`DerivativeTable` is the one container of derivatives in pmmkit, from the analysis to the
model: the rows (:class:`~pmmkit.derivatives.results.Derivative`, one per name and test kind),
the terms the data could not identify (:class:`~pmmkit.derivatives.results.Refusal`), the
per-run results, the joint covariance, the PMM estimates in the total-speed normalisation of the
models, and what the tests saw: the ship (:class:`~pmmkit.ship.Ship`), the set-up
(:class:`~pmmkit.campaign.setup_table.Setup`) and the condition (speed, depth, waves:
:class:`~pmmkit.campaign.file.Condition`). The analysis returns one
(:func:`pmmkit.derivatives.analyse_runs`), model building takes one as it is
(:func:`pmmkit.model_building.build_model`: no round trip through a frame), and a results
directory is written by :meth:`DerivativeTable.write` and read back by
:meth:`DerivativeTable.read` (also a ``derivatives.csv`` alone, a frame or a plain mapping
name -> value).

The per-kind tables inside an analysed table (:attr:`DerivativeTable.by_kind`,
:attr:`DerivativeTable.total_speed`) are tables of the same class holding one test kind.
"""

from __future__ import annotations

import math
import shutil
import sys
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pandas is imported where a frame is made or read by it: a table-based
    import pandas as pd  # command reads pmmkit's plain tables without it (files.plain_csv)

from pmmkit._json import json_ready
from pmmkit.campaign.file import Condition, Waves
from pmmkit.campaign.setup_table import Setup, parse_setup
from pmmkit.conventions import parse_name
from pmmkit.derivatives import files
from pmmkit.derivatives.budget import UncertaintyBudget, budget_from_doc
from pmmkit.derivatives.files import total_speed_info, total_speed_rows
from pmmkit.derivatives.covariance import (COVARIANCE_COLUMNS, JointCovariance,
                                           campaign_covariance, covariance_from_doc,
                                           covariance_key)
from pmmkit.derivatives.results import (DERIVATIVE_COLUMNS, STEADY_SOURCE, Derivative, Refusal,
                                        RunResult, refusal_lines)
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.kinds import PERIODIC_KINDS, STATIC_KINDS
from pmmkit.ship import Ship

__all__ = ["DerivativeTable", "SOURCE_PREFERENCE", "read_covariance_csv"]

# Which test's estimate feeds a model when a name comes from several: steady tests first (they
# measure the zero-frequency value a manoeuvring model wants), then the PMM tests.
SOURCE_PREFERENCE = STATIC_KINDS + PERIODIC_KINDS

# [ship] keys a derivatives.json holds that make the typed Ship (the rest are derived values)
_SHIP_KEYS = ("name", "L", "B", "T", "mass", "xG", "Iz", "rho", "g", "scale")


class DerivativeTable:
    """Derivatives of one condition (or of one test kind), with what is known of their tests.

    Parameters
    ----------
    derivatives : iterable of Derivative
        The rows: a name may come from several test kinds (Yv from static drift and from pure
        sway), once per kind.
    refused : iterable of Refusal
        Terms the data cannot identify (or left out as insignificant), with what would.
    runs : iterable of RunResult
        The per-run results (empty for a table read from files).
    condition : str
        Condition name, written to every row of :meth:`to_frame`.
    info : dict, optional
        What the analysis of one test kind decided and why (e.g. ``third_harmonic``), for the
        JSON and Markdown outputs.
    fit_checks : iterable of dict
        Diagnostics of the static fits (``static_fits`` in JSON).
    ship : Ship, optional
        The tested ship or model (read back: None, with the reason in ``ship_problem``, when
        the file's [ship] is incomplete).
    setup : Setup, optional
        What was on the model (the campaign's ``[setup]``); None when the table does not say.
    test_condition : Condition, optional
        Speed U (m/s), depth (m) and waves of the tests.
    covariance : JointCovariance, optional
        The joint covariance of the rows and the total-speed twins, as read from a results
        directory. An analysed table computes its own (:meth:`covariance`).
    total_speed : dict of str to DerivativeTable, optional
        PMM kind -> its derivatives in the total-speed normalisation of the models
        (:mod:`pmmkit.derivatives.total_speed`).
    by_kind : dict of str to DerivativeTable, optional
        Test kind -> its table (an analysed campaign).
    options : dict, optional
        Every option the analysis ran with (defaults included).
    analysis_options : dict, optional
        The options the campaign and the command line asked for (``analysis_options`` of
        derivatives.json: what a re-analysis repeats).
    campaign : Path, optional
        The campaign file the derivatives came from.
    path : Path, optional
        The results directory or file the table was read from.
    label : str
        Short name of the table (model names, provenance).
    doc : dict, optional
        The whole derivatives.json as read (run provenance, fits, warnings ...).
    budget : UncertaintyBudget, optional
        The type B budget of the campaign's ``[uncertainty]`` table
        (:mod:`pmmkit.derivatives.budget`); None: the intervals are statistical only.
    """

    def __init__(self, derivatives: Iterable[Derivative] = (), refused: Iterable[Refusal] = (),
                 runs: Iterable[RunResult] = (), condition: str = "", info: dict | None = None,
                 fit_checks: Iterable[dict] = (), *, ship: Ship | None = None,
                 setup: Setup | None = None, test_condition: Condition | None = None,
                 covariance: JointCovariance | None = None, total_speed: dict | None = None,
                 by_kind: dict | None = None, options: dict | None = None,
                 analysis_options: dict | None = None, campaign: Path | None = None,
                 path: Path | None = None, label: str = "derivatives", doc: dict | None = None,
                 budget: UncertaintyBudget | None = None):
        self.derivatives = list(derivatives)
        self.refused = list(refused)
        self.runs = list(runs)
        self.condition = condition
        self.info = dict(info or {})
        self.fit_checks = list(fit_checks)
        self.ship = ship
        self.setup = setup
        self.test_condition = test_condition
        self._covariance = covariance
        self.total_speed: dict[str, DerivativeTable] = dict(total_speed or {})
        self.by_kind: dict[str, DerivativeTable] = dict(by_kind or {})
        self.options = dict(options or {})
        self.analysis_options = dict(analysis_options or {})
        self.campaign = campaign
        self.path = path
        self.label = label
        self.doc = doc
        self.budget = budget
        # the combined covariance as a results directory states it (covariance_combined.csv)
        self._combined: JointCovariance | None = None
        # why a table read from files has no typed ship although its JSON has a [ship]
        self.ship_problem: InputError | None = None

    @classmethod
    def from_kinds(cls, tables: Mapping[str, "DerivativeTable"], ship: Ship, condition: str,
                   options: Mapping, **context) -> "DerivativeTable":
        """The table of a campaign from the tables of its test kinds (in their order).

        ``context`` takes the keyword arguments of the constructor (``setup``,
        ``test_condition``, ``analysis_options``, ``campaign``, ``label``).
        """
        out = cls(condition=condition, ship=ship, by_kind=dict(tables), options=dict(options),
                  **context)
        for tab in tables.values():
            out.extend(tab)
        return out

    # -- rows ---------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.derivatives)

    def __iter__(self):
        return iter(self.derivatives)

    @property
    def estimates(self) -> list[Derivative]:
        """The rows (the name model building uses)."""
        return self.derivatives

    @estimates.setter
    def estimates(self, rows) -> None:
        self.derivatives = list(rows)

    def get(self, name: str, source: str | None = None) -> Derivative:
        """The derivative ``name`` (from ``source`` when several kinds gave it)."""
        hits = [d for d in self.derivatives if d.name == name
                and (source is None or d.source == source)]
        if not hits:
            refused = [r for r in self.refused if r.name == name
                       and (source is None or r.source == source)]
            why = f"; refused: {refused[0].reason}" if refused else ""
            raise KeyError(f"no derivative {name!r}" + (f" from {source}" if source else "")
                           + why)
        if len(hits) > 1:
            raise KeyError(f"{name!r} comes from several sources "
                           f"({', '.join(d.source for d in hits)}); give source=")
        return hits[0]

    def __getitem__(self, key) -> Derivative:
        if isinstance(key, tuple):
            return self.get(*key)
        return self.get(key)

    def extend(self, other: "DerivativeTable") -> None:
        """Append another table's derivatives, refusals, runs and fit checks."""
        self.derivatives += other.derivatives
        self.refused += other.refused
        self.runs += other.runs
        self.fit_checks += other.fit_checks

    def names(self) -> list[str]:
        """Distinct names, in table order."""
        return list(dict.fromkeys(d.name for d in self.derivatives))

    def by_source(self, source: str) -> dict[str, Derivative]:
        """Name -> derivative of one test kind."""
        return {d.name: d for d in self.derivatives if d.source == source}

    @property
    def design_speed(self) -> float | None:
        """The tests' carriage speed U, m/s (None when unknown)."""
        c = self.test_condition
        return None if c is None else c.U

    # -- the total-speed twins and the covariance -------------------------------------------
    @property
    def twins(self) -> dict[tuple[str, str], Derivative]:
        """(name, test kind) -> the estimate in the total-speed normalisation of the models,
        for every PMM derivative that has one (:attr:`total_speed` flattened)."""
        return {(d.name, d.source): d for tab in self.total_speed.values()
                for d in tab.derivatives}

    def estimate(self, key) -> Derivative:
        """The estimate a model takes for (name, source): the total-speed twin where there is
        one."""
        key = tuple(key)
        twins = self.twins
        if key in twins:
            return twins[key]
        for d in self.derivatives:
            if (d.name, d.source) == key:
                return d
        raise KeyError(f"{key[0]} ({key[1]}) is not in the derivative set")

    def with_estimate(self, key, value: float) -> "DerivativeTable":
        """A copy whose estimate a model takes for ``key`` (the twin where there is one) has
        ``value``; everything else is shared."""
        key = tuple(key)
        out = self._copy()
        kind = next((k for k, tab in self.total_speed.items()
                     if any((d.name, d.source) == key for d in tab.derivatives)), None)
        if kind is not None:
            tab = self.total_speed[kind]._copy()
            tab.derivatives = [replace(d, value=value) if (d.name, d.source) == key else d
                               for d in tab.derivatives]
            out.total_speed = {**self.total_speed, kind: tab}
            return out
        out.derivatives = [replace(d, value=value) if (d.name, d.source) == key else d
                           for d in self.derivatives]
        return out

    def without(self, names) -> "DerivativeTable":
        """A copy without the rows of ``names``, keeping the covariance of the whole table
        (as the fits gave it: a joint covariance is not recomputed on fewer rows)."""
        out = self._copy()
        out._covariance = self.covariance()
        drop = set(names)
        out.derivatives = [d for d in self.derivatives if d.name not in drop]
        return out

    def _copy(self) -> "DerivativeTable":
        out = DerivativeTable.__new__(DerivativeTable)
        out.__dict__.update(self.__dict__)
        out.__dict__.pop("_computed_covariance", None)
        return out

    def covariance(self) -> JointCovariance | None:
        """The joint covariance of the rows and their total-speed twins, keys (name, source)
        and (name, source + " (total speed)") (:mod:`pmmkit.derivatives.covariance`).

        An analysed campaign computes it from its runs
        (:func:`~pmmkit.derivatives.covariance.campaign_covariance`); a table read from files
        has the one it was written with (``covariance.csv``, else ``covariance`` of
        derivatives.json); None when neither (then :meth:`covariance_of` takes the estimates
        as uncorrelated).
        """
        if self._covariance is not None or not self.by_kind:
            return self._covariance
        size = (len(self.derivatives), len(self.total_speed))
        cached = self.__dict__.get("_computed_covariance")
        if cached is None or cached[0] != size:
            cached = (size, campaign_covariance(self))
            self.__dict__["_computed_covariance"] = cached
        return cached[1]

    def combined_covariance(self) -> JointCovariance | None:
        """The combined covariance, statistical (type A, :meth:`covariance`) plus bias (type B,
        :attr:`budget`), with the keys of :meth:`covariance`; None without a budget (the
        intervals are statistical only). A table read from a results directory takes
        ``covariance_combined.csv`` when it is there."""
        if self.budget is None:
            return None
        if self._combined is not None:
            return self._combined
        jc = self.covariance()
        return None if jc is None else self.budget.combined(jc)

    def covariance_key(self, key) -> tuple[str, str]:
        """The key of the estimate a model takes for (name, source) in :meth:`covariance`."""
        key = tuple(key)
        return covariance_key(key[0], key[1], key in self.twins)

    def covariance_of(self, keys, combined: bool = True) -> tuple[np.ndarray, list[str]]:
        """The covariance of the estimates a model takes for ``keys`` ((name, source) pairs).

        From :meth:`covariance` where it holds the pair; else the standard errors of the
        table with zero covariance (stated in the notes returned). NaN on the diagonal of an
        estimate without a standard error. With ``combined`` and a type B budget, the bias
        covariance of the budget is added (:meth:`combined_covariance`; the notes say so).

        Returns
        -------
        cov : ndarray, shape (n, n)
        notes : list of str
        """
        keys = [tuple(k) for k in keys]
        ckeys = [self.covariance_key(k) for k in keys]
        se = np.array([self.estimate(k).std_error for k in keys], dtype=float)
        C = np.diag(se ** 2)
        notes = []
        jc = self.covariance()
        held = [jc is not None and ck in jc for ck in ckeys]
        idx = [i for i, h in enumerate(held) if h]
        if idx:
            C[np.ix_(idx, idx)] = jc.sub([ckeys[i] for i in idx])
        missing = [keys[i] for i, h in enumerate(held) if not h]
        if missing:
            why = ("the table has no covariance" if jc is None else
                   "not in the table's covariance")
            notes.append(f"{why}: " + ", ".join(f"{n} ({s})" for n, s in missing)
                         + " taken as uncorrelated (standard errors only)")
        if not combined or self.budget is None:
            return C, notes
        cc = self._combined
        if cc is not None and all(ck in cc for ck in ckeys):
            # covariance_combined.csv as the results directory states it
            C = np.where(np.isnan(C), np.nan, cc.sub(ckeys))
        else:
            C = C + self.budget.sub(ckeys)
        notes.append("drawn from the combined covariance: statistical (type A) + bias (type "
                     "B: the instrument, setting and model-geometry uncertainties of the "
                     "campaign's [uncertainty] table, shared errors correlated across runs "
                     "and test kinds; docs/uncertainty.md)")
        return C, notes

    # -- selection for a model ----------------------------------------------------------
    def select(self, preference=SOURCE_PREFERENCE
               ) -> tuple[dict[str, Derivative], list[Derivative]]:
        """One estimate per name: the most preferred source wins.

        Returns
        -------
        chosen : dict of str to Derivative
        left_out : list of Derivative
            Estimates of the same names from less preferred sources.

        Raises
        ------
        InputError
            A name repeated within one source.
        """
        rank = {s: i for i, s in enumerate(preference)}
        chosen: dict[str, Derivative] = {}
        left: list[Derivative] = []
        have = {(d.name, d.source) for d in self.derivatives}
        # the steady-state regression is one polynomial of the whole ship, taken whole by the
        # whole-ship route (pmmkit.model_building.build), never name by name
        rows = [d for d in self.derivatives
                if d.source != STEADY_SOURCE or STEADY_SOURCE in preference]
        # terms identified only in the total-speed fits (e.g. Yrrr of a real yaw drive, whose
        # carriage-normalised 3rd harmonic is not that of a cubic) are candidates as well
        extra = [d for k, d in self.twins.items() if k not in have]
        for d in rows + extra:
            old = chosen.get(d.name)
            if old is None:
                chosen[d.name] = d
                continue
            if old.source == d.source:
                raise InputError(f"{d.name} appears twice for source {d.source or '(none)'!r}",
                                 file=self.path)
            if rank.get(d.source, len(rank)) < rank.get(old.source, len(rank)):
                chosen[d.name] = d
                left.append(old)
            else:
                left.append(d)
        return chosen, left

    # -- views --------------------------------------------------------------------------
    def to_frame(self, alpha: float = 0.05) -> pd.DataFrame:
        """Exactly the columns name, value, std_error, ci_low, ci_high, source, runs, condition.

        One row per (name, source); ``runs`` is the tuple of run labels used.
        """
        rows = []
        for d in self.derivatives:
            lo, hi = d.conf_int(alpha)
            rows.append((d.name, d.value, d.std_error, lo, hi, d.source, tuple(d.runs),
                         self.condition))
        import pandas as pd

        return pd.DataFrame(rows, columns=list(DERIVATIVE_COLUMNS))

    def conf_int(self, alpha: float = 0.05) -> pd.DataFrame:
        """Confidence intervals indexed by (name, source): columns ``lower``, ``upper``."""
        f = self.to_frame(alpha)
        import pandas as pd

        return pd.DataFrame({"lower": f["ci_low"].to_numpy(), "upper": f["ci_high"].to_numpy()},
                            index=pd.MultiIndex.from_frame(f[["name", "source"]]))

    def per_run_frame(self, alpha: float = 0.05) -> pd.DataFrame:
        """Run-level coefficients of every run (with the reduced frequency w')."""
        frames = []
        for r in self.runs:
            f = r.to_frame(alpha)
            f.insert(1, "kind", r.kind)
            f.insert(2, "omega_prime", r.omega_prime)
            frames.append(f)
        import pandas as pd

        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def summary(self) -> str:
        """Text summary of the derivatives with their 95 % CIs and the refused terms."""
        title = "Hydrodynamic derivatives (SNAME L^2 prime)" + (
            f", condition: {self.condition}" if self.condition else "")
        lines = [title, "=" * len(title),
                 f"{'name':<8s} {'source':<16s} {'value':>12s} {'std_error':>10s} "
                 f"{'95 % CI':>27s}  runs"]
        for d in self.derivatives:
            lo, hi = d.conf_int()
            lines.append(f"{d.name:<8s} {d.source:<16s} {d.value:12.5g} {d.std_error:10.2g} "
                         f"[{lo:12.5g}, {hi:12.5g}]  {', '.join(d.runs)}")
        noted = [d for d in self.derivatives if d.notes]
        if noted:
            lines += ["", "Notes:"]
            lines += [f"  {d.name} ({d.source}): {n}" for d in noted
                      for n in dict.fromkeys(d.notes)]
        lines += refusal_lines(self.refused)
        return "\n".join(lines)

    def kind_info(self) -> dict:
        """Per test kind: what its analysis decided (``third_harmonic`` of the PMM kinds, with
        the test numbers) and the notes of its derivatives (e.g. a CI that spans zero)."""
        out = {}
        for kind, tab in self.by_kind.items():
            notes = {d.name: list(dict.fromkeys(d.notes)) for d in tab.derivatives if d.notes}
            if tab.info or notes:
                out[kind] = json_ready({**tab.info, "notes": notes})
        return out

    def to_dict(self) -> dict:
        """Derivatives, refusals and per-run fit details; for an analysed campaign also the
        ship, options, per-kind decisions, total-speed derivatives and the covariance."""
        out = json_ready({"condition": self.condition,
                          "units_system": "SNAME L^2 prime (carriage speed U for PMM)",
                          "derivatives": [d.to_dict() for d in self.derivatives],
                          "refused": [r.to_dict() for r in self.refused],
                          "static_fits": list(self.fit_checks),
                          "runs": [r.to_dict() for r in self.runs]})
        if self.by_kind:
            out["ship"] = json_ready(self.ship.as_dict())
            out["options"] = json_ready(self.options)
            out["kinds"] = self.kind_info()
            out["total_speed_derivatives"] = total_speed_rows(self.total_speed, self.condition)
            out["total_speed"] = total_speed_info(self.total_speed)
            out["covariance"] = json_ready(self.covariance().to_dict())
            out["uncertainty_budget"] = self.budget_dict()
        return out

    def estimates_by_key(self) -> dict:
        """Every row and total-speed twin by its key in :meth:`covariance`."""
        out = {covariance_key(d.name, d.source): d for d in self.derivatives}
        out.update({covariance_key(n, s, True): d for (n, s), d in self.twins.items()})
        return out

    def budget_dict(self) -> dict | None:
        """``uncertainty_budget`` of derivatives.json (None without a budget)."""
        if self.budget is None:
            return None
        return json_ready(self.budget.to_dict(self.estimates_by_key()))

    def warn_refusals(self) -> None:
        """Emit one PmmkitWarning per refused term (not for terms left out as insignificant)."""
        for r in self.refused:
            if r.insignificant:
                continue
            warnings.warn(str(r), PmmkitWarning, stacklevel=3)

    # -- files --------------------------------------------------------------------------
    def write(self, directory: str | Path, meta: Mapping | None = None,
              title: str | None = None) -> list[Path]:
        """Write the table as a results directory: derivatives.csv/.json/.md/.tex and
        covariance.csv, into ``directory`` (which must exist; use it inside
        :func:`pmmkit.outputs.atomic_directory`).

        ``meta`` is everything derivatives.json holds besides the rows (the analysis'
        provenance: :meth:`pmmkit.derivatives.driver.CampaignAnalysis.meta`). Without it, a
        table read from a results directory copies that directory's files unchanged (byte for
        byte: a study that reuses an earlier analysis carries its files as they were).
        """
        d = Path(directory)
        if meta is None and self.path is not None and self.doc is not None:
            src = self.path if self.path.is_dir() else self.path.parent
            return [Path(shutil.copy2(f, d / f.name)) for f in
                    sorted(src.glob("derivatives.*")) + sorted(src.glob("covariance.csv"))
                    + sorted(src.glob("covariance_combined.csv"))]
        return files.write_derivative_tables(
            d, self.to_frame(), meta, title=title, runs=self.runs, kinds=self.kind_info(),
            total_speed=self.total_speed, covariance=self.covariance(),
            budget=self.budget_dict(), combined=self.combined_covariance())

    @classmethod
    def read(cls, source, condition: str | None = None) -> "DerivativeTable":
        """Read the derivatives of one condition and what is known of their tests.

        Parameters
        ----------
        source : path-like, DataFrame, mapping or DerivativeTable
            A ``pmmkit analyze`` output directory, its ``derivatives.csv`` or
            ``derivatives.json``, a frame with the derivatives.csv columns, or a mapping
            name -> SNAME L^2-prime value. A csv next to a ``derivatives.json`` takes the
            set-up, ship, condition and campaign from it; ``covariance.csv`` next to it is the
            joint covariance (else ``covariance`` of the JSON); ``uncertainty_budget`` of the
            JSON the type B budget, ``covariance_combined.csv`` (when there) the combined
            covariance.
        condition : str, optional
            Row selection for a table that holds several conditions.

        Returns
        -------
        DerivativeTable

        Raises
        ------
        InputError
            Unreadable files, unknown names, several conditions without a choice, a set-up or
            ship in derivatives.json that is not valid (naming the file and key).
        """
        if isinstance(source, DerivativeTable):
            return source
        pd = sys.modules.get("pandas")  # (a frame is given only where pandas is imported)
        if pd is not None and isinstance(source, pd.DataFrame):
            rows, cond = _rows_from_frame(source, condition, None)
            return cls(rows, condition=cond)
        if isinstance(source, Mapping):
            return cls([Derivative(parse_name(str(k)).name, float(np.asarray(v)))
                        for k, v in source.items()])
        p = Path(source)
        if p.is_dir():
            directory, csv, js = p, p / "derivatives.csv", p / "derivatives.json"
            if not csv.exists():
                raise InputError("not a pmmkit results directory: no derivatives.csv (written "
                                 "by 'pmmkit analyze')", file=p)
        elif p.suffix.lower() == ".json":
            directory, csv, js = p.parent, p.parent / "derivatives.csv", p
        else:
            directory, csv, js = p.parent, p, p.parent / "derivatives.json"
        doc = files.read_derivatives_json(js) if js.exists() else None
        if csv.exists():
            rows, cond = _rows_from_records(files.read_derivative_records(csv), condition, csv)
        elif doc is not None and isinstance(doc.get("derivatives"), list):
            import pandas as pd

            frame = pd.DataFrame(doc["derivatives"])
            if "runs" in frame.columns:
                frame["runs"] = [";".join(r) if isinstance(r, list) else r
                                 for r in frame["runs"]]
            rows, cond = _rows_from_frame(frame, condition, js)
        else:
            raise InputError("derivative table not found", file=csv)
        out = cls(rows, condition=cond, path=p,
                  label=(directory.name if p.is_dir() else p.stem) or "derivatives")
        if doc is not None:
            _take_doc(out, doc, directory, js)
            if not cond:
                c = doc.get("condition") or {}
                out.condition = str(c.get("name", "")) if isinstance(c, Mapping) else ""
        cov_csv = directory / "covariance.csv"
        if cov_csv.exists() and (p.is_dir() or csv.exists()):
            out._covariance = read_covariance_csv(cov_csv)
        comb_csv = directory / "covariance_combined.csv"
        if out.budget is not None and comb_csv.exists() and (p.is_dir() or csv.exists()):
            out._combined = read_covariance_csv(comb_csv)
        return out


# -- reading ------------------------------------------------------------------------------
def _float(x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v


def _runs(value) -> tuple[str, ...]:
    """Run labels of a row: a list (JSON, an analysed frame's tuple) or ';'-joined text."""
    if isinstance(value, (list, tuple)):
        return tuple(value)
    return tuple(r for r in str(value or "").split(";") if r)


def _rows_from_frame(frame: pd.DataFrame, condition: str | None, path) -> tuple[list, str]:
    """The rows of a frame in the derivatives.csv columns (only name and value required), of
    one condition."""
    return _rows_from_records(frame.to_dict("records"), condition, path, list(frame.columns))


def _rows_from_records(records: list[dict], condition: str | None, path,
                       columns=None) -> tuple[list, str]:
    """The rows of :func:`_rows_from_frame` from the frame's records (column -> value) and
    its columns (default: the first record's keys)."""
    f = records
    cond = ""
    if "condition" in (columns if columns is not None else (f[0] if f else ())):
        conds = [str(r["condition"]).strip() for r in f]
        if condition is not None:
            f = [r for r, c in zip(f, conds) if c == condition]
            if not f:
                raise InputError(f"no row has condition {condition!r}; the table has "
                                 + ", ".join(sorted(set(conds))), file=path)
            cond = condition
        elif len(set(conds)) > 1:
            raise InputError("the table holds several conditions (" + ", ".join(sorted(
                set(conds))) + "); select one (--condition)", file=path)
        else:
            cond = conds[0]
    out = []
    for row in f:
        out.append(Derivative(
            name=parse_name(str(row["name"]).strip()).name, value=float(row["value"]),
            std_error=_float(row.get("std_error", math.nan)),
            stated_ci=(_float(row.get("ci_low", math.nan)),
                       _float(row.get("ci_high", math.nan))),
            source=str(row.get("source", "") or "").strip(), runs=_runs(row.get("runs", ""))))
    return out, cond


def _twins_from_doc(doc: Mapping) -> dict[str, DerivativeTable]:
    """PMM kind -> its total-speed table, from the ``total_speed_derivatives`` rows (the kinds
    whose V differs from U) and the ``total_speed`` notes of derivatives.json."""
    info = doc.get("total_speed") if isinstance(doc.get("total_speed"), Mapping) else {}
    rows: dict[str, list[Derivative]] = {}
    for d in doc.get("total_speed_derivatives") or []:
        if not isinstance(d, Mapping) or "name" not in d or "value" not in d:
            continue
        row = Derivative(name=parse_name(str(d["name"])).name, value=float(d["value"]),
                         std_error=_float(d.get("std_error")),
                         stated_ci=(_float(d.get("ci_low")), _float(d.get("ci_high"))),
                         source=str(d.get("source", "")), runs=_runs(d.get("runs")),
                         notes=tuple(str(n) for n in (d.get("notes") or ())))
        rows.setdefault(row.source, []).append(row)
    return {kind: DerivativeTable(r, info=dict(info.get(kind) or {})) for kind, r in rows.items()}


def _setup_from_doc(value, path) -> Setup | None:
    if not isinstance(value, Mapping):
        return None
    return parse_setup({k: v for k, v in value.items() if v is not None}, file=path)


def _ship_from_doc(value, path) -> tuple[Ship | None, InputError | None]:
    """The typed ship of derivatives.json, or None with the reason when its [ship] is not a
    complete, valid ship (a hand-written table may give L alone): the table still reads, and
    what needs the ship (the whole-ship route) gives that reason."""
    if not isinstance(value, Mapping):
        return None, None
    try:
        return Ship.from_mapping({k: value[k] for k in _SHIP_KEYS if value.get(k) is not None},
                                 where="ship", file=path), None
    except InputError as exc:
        return None, exc


def _condition_from_doc(value) -> Condition | None:
    """The tests' condition as written (values kept as they are: no unit or type change)."""
    if not isinstance(value, Mapping):
        return None
    w = value.get("waves")
    waves = None
    if isinstance(w, Mapping):
        waves = Waves(height=w.get("height"), length=w.get("length"), period=w.get("period"),
                      omega=w.get("omega"), heading=w.get("heading_deg", 180.0))
    U = value.get("U")
    return Condition(name=str(value.get("name", "") or ""),
                     U=U if isinstance(U, (int, float)) and not isinstance(U, bool) else None,
                     depth=value.get("depth"), waves=waves)


def _take_doc(table: DerivativeTable, doc: Mapping, directory: Path, js: Path) -> None:
    """What derivatives.json says of the tests, onto a table read from its csv."""
    notes = {}
    for d in doc.get("derivatives", []) or []:
        if isinstance(d, Mapping) and "name" in d:
            notes[(str(d["name"]), str(d.get("source", "")))] = tuple(
                str(n) for n in (d.get("notes") or ()))
    table.derivatives = [replace(d, notes=notes.get((d.name, d.source), ()))
                         for d in table.derivatives]
    camp = doc.get("campaign")
    campaign = Path(camp) if isinstance(camp, str) and camp else None
    if campaign is not None and not campaign.is_absolute():
        campaign = (directory / campaign).resolve()
    table.campaign = campaign
    table.setup = _setup_from_doc(doc.get("setup"), js)
    table.ship, table.ship_problem = _ship_from_doc(doc.get("ship"), js)
    table.test_condition = _condition_from_doc(doc.get("condition"))
    table._covariance = covariance_from_doc(doc)
    table.total_speed = _twins_from_doc(doc)
    table.analysis_options = dict(doc.get("analysis_options") or {})
    table.budget = budget_from_doc(doc, js)
    table.doc = dict(doc)


def read_covariance_csv(path) -> JointCovariance:
    """Read a ``covariance.csv`` (long format name_i, source_i, name_j, source_j, cov) as a
    :class:`~pmmkit.derivatives.covariance.JointCovariance`.

    Raises
    ------
    InputError
        Unreadable file, missing columns, values that are not numbers.
    """
    records = _plain_covariance(path)
    if records is not None:
        return JointCovariance.from_records(records, path)
    import pandas as pd

    try:
        frame = pd.read_csv(path, dtype={"name_i": str, "source_i": str, "name_j": str,
                                         "source_j": str}, keep_default_na=False,
                            na_values={"cov": ["", "nan", "NaN"]})
    except (OSError, UnicodeDecodeError, pd.errors.ParserError,
            pd.errors.EmptyDataError) as exc:
        raise InputError(f"cannot read the covariance table: {exc}", file=path) from None
    return JointCovariance.from_frame(frame, path)


def _plain_covariance(path) -> list[dict] | None:
    """The rows of a plain covariance.csv (:func:`pmmkit.derivatives.files.plain_csv`, every
    ``cov`` a plain decimal or NaN) as pandas reads them, without pandas; None for any other
    file (read by pandas, with its messages)."""
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError):
        return None
    table = files.plain_csv(text)
    if table is None or not set(COVARIANCE_COLUMNS) <= set(table[0]):
        return None
    header, rows = table
    j = header.index("cov")
    out = []
    for cells in rows:
        cell = cells[j]
        if cell in ("", "nan", "NaN"):
            c = math.nan
        elif files._DECIMAL.fullmatch(cell):
            c = float(cell)
        else:
            return None
        rec = dict(zip(header, cells))
        rec["cov"] = c
        out.append(rec)
    return out
