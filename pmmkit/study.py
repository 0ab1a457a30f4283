"""One ship in several conditions: analyse, compare, build models, simulate, report.

:class:`Study` takes one campaign (or the results directory of an earlier ``pmmkit analyze``)
per condition, analyses the campaigns (:func:`pmmkit.derivatives.driver.analyse_campaign`),
compares the derivative tables against a reference condition
(:mod:`pmmkit.reporting.compare`), turns each table into a manoeuvring model on a base model
(:func:`pmmkit.model_building.build_model`), runs the standard manoeuvres and the IMO runs of
every condition in one batch (:mod:`pmmkit.simulation`), optionally a Monte Carlo over the
tests' uncertainty (:mod:`pmmkit.uncertainty`), and writes everything a report needs. It is the
top of the pipeline: it imports every stage, none imports it.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import re
import shutil
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pmmkit._compat import REMOVAL
from pmmkit._json import json_ready
from pmmkit._progress import STEP_COSTS, step
from pmmkit._provenance import run_info
from pmmkit.campaign import Campaign, load_campaign
from pmmkit.derivatives.driver import CampaignAnalysis, analyse_campaign
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.io.workbook import write_csv_workbook
from pmmkit.kinds import PERIODIC_KINDS, STATIC_KINDS
from pmmkit.model_building import build_model
from pmmkit.model_building.batch import model_file
from pmmkit.models.coverage import speed_record
from pmmkit.models.files import load_model
from pmmkit.outputs import atomic_directory
from pmmkit.reporting.compare import (compare_derivatives, compare_indices, comparison_latex,
                                      comparison_markdown, derivative_changes, index_changes)
from pmmkit.reporting.report import build_report
from pmmkit.simulation.chunks import stack_models
from pmmkit.simulation.imo import (RUDDER_DATA_WARNING, criterion_verdict, imo_result,
                                   imo_runs)
from pmmkit.simulation.indices import flat_indices, zigzag_peaks
from pmmkit.simulation.integration import SimulationDiverged, Trajectory, divergence_message
from pmmkit.simulation.manoeuvres import standard_batch
from pmmkit.uncertainty.propagation import SUMMARY_INDICES, check_samples, monte_carlo

__all__ = ["Study", "ManoeuvreSpec", "DEFAULT_MANOEUVRES", "describe_manoeuvre"]

#: Names that lived here in pmmkit 0.1 -> the module that has them now.
_MOVED = {"CampaignAnalysis": "pmmkit.derivatives.driver",
          "analyse_campaign": "pmmkit.derivatives.driver",
          "analysis_options": "pmmkit.derivatives.driver",
          "_OPTION_NAMES": "pmmkit.derivatives.driver",
          "LoadedResults": "pmmkit.derivatives.table", "STEP_COSTS": "pmmkit._progress"}


def __getattr__(name):
    # the 0.1 names, for one release (the old import path pmmkit.study.analyse_campaign ...)
    if name not in _MOVED:
        raise AttributeError(f"module 'pmmkit.study' has no attribute {name!r}")
    new = {"LoadedResults": "DerivativeTable", "_OPTION_NAMES": "ANALYSIS_OPTIONS"}.get(name,
                                                                                        name)
    warnings.warn(f"pmmkit.study.{name} moved to {_MOVED[name]}.{new}; the old path goes in "
                  f"pmmkit {REMOVAL}", DeprecationWarning, stacklevel=2)
    return getattr(importlib.import_module(_MOVED[name]), new)


def _directory(table: DerivativeTable) -> Path:
    """The results directory a table was read from."""
    return table.path if table.path.is_dir() else table.path.parent


def _read_results(path: Path) -> DerivativeTable:
    """The table of an earlier ``pmmkit analyze`` (its directory, csv or json)."""
    d = path.parent if path.is_file() else path
    if not (d / "derivatives.csv").exists() or not (d / "derivatives.json").exists():
        raise InputError("not a pmmkit results directory: expected derivatives.csv and "
                         "derivatives.json (written by 'pmmkit analyze') or a campaign "
                         ".toml file", file=path)
    return DerivativeTable.read(d)


def _source(item):
    """A campaign (parsed, or a .toml path) or the table of an earlier analysis."""
    if isinstance(item, (Campaign, DerivativeTable)):
        return item
    p = Path(item)
    if p.suffix.lower() == ".toml":
        return load_campaign(p)
    return _read_results(p)


def _name(item) -> str:
    """The condition name of a campaign or of a table read back."""
    if isinstance(item, Campaign):
        return item.condition.name
    return (item.doc.get("condition") or {}).get("name") or _directory(item).name


def _path(item) -> Path:
    """The file (campaign) or directory (results) a condition came from."""
    return item.path if isinstance(item, Campaign) else _directory(item)


def _table(analysis) -> DerivativeTable:
    """The derivative table of an analysis (a campaign's) or of results read back."""
    return analysis.results if isinstance(analysis, CampaignAnalysis) else analysis


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ManoeuvreSpec:
    """A standard manoeuvre of a study.

    Attributes
    ----------
    kind : {"turning", "zigzag"}
    rudder : float
        Rudder angle, deg.
    heading : float or None
        Zig-zag heading change that reverses the rudder, deg (default: ``rudder``).
    side : {"starboard", "port"}
        Side of the turn / first rudder execute.
    """

    kind: str
    rudder: float
    heading: float | None = None
    side: str = "starboard"

    @property
    def key(self) -> str:
        """Directory name, e.g. ``turning_35_starboard`` or ``zigzag_10_10_starboard``."""
        if self.kind == "turning":
            return f"turning_{self.rudder:g}_{self.side}"
        return f"zigzag_{self.rudder:g}_{(self.heading or self.rudder):g}_{self.side}"


DEFAULT_MANOEUVRES = (ManoeuvreSpec("turning", 35.0), ManoeuvreSpec("zigzag", 10.0, 10.0),
                      ManoeuvreSpec("zigzag", 20.0, 20.0))


def describe_manoeuvre(key: str) -> str:
    """Words for a manoeuvre key: ``turning_35_starboard`` -> "35 deg turning circle to
    starboard", ``zigzag_10_10_port`` -> "10/10 zig-zag (first execute to port)"."""
    parts = key.split("_")
    try:
        if parts[0] == "turning" and len(parts) == 3:
            return f"{parts[1]} deg turning circle to {parts[2]}"
        if parts[0] == "zigzag" and len(parts) == 4:
            return f"{parts[1]}/{parts[2]} zig-zag (first execute to {parts[3]})"
    except IndexError:
        pass
    return key.replace("_", " ")


def _deep_water_criteria(imo: dict, condition: dict) -> dict:
    """Mark the IMO criteria of a shallow-water or wave condition: MSC.137(76) states them for
    deep, unrestricted, calm water, so there they are ``not assessed``
    (:func:`pmmkit.simulation.imo.verdict` with ``not_applicable``: the values stay, ``pass``
    becomes None, ``not_applicable`` says why; ``deep_water_verdict`` and ``deep_water_pass``
    keep the comparison with the deep-water limit)."""
    depth, waves, T = condition.get("depth"), condition.get("waves"), condition.get("T")
    if depth is None and not waves:
        return imo
    why = []
    if depth is not None:
        why.append(f"shallow water (h = {depth:g} m" + (f", h/T = {depth / T:.3g})" if T
                                                         else ")"))
    if waves:
        why.append("regular waves")
    note = ("not applicable as a deep-water criterion: MSC.137(76) applies to deep, "
            "unrestricted water in calm conditions; this condition is " + " in ".join(why))
    out = {}
    for k, c in imo.items():
        c = dict(c)
        if c.get("limit") is not None:
            deep = criterion_verdict(c)
            c["deep_water_verdict"] = deep.word
            c["deep_water_pass"] = deep.passes
            c["not_applicable"] = note
            v = criterion_verdict(c)
            c["pass"], c["verdict"] = v.passes, v.word
        out[k] = c
    return out


def _slug(text: str) -> str:
    keep = "".join(ch if ch.isalnum() else "_" for ch in text.lower())
    return "_".join(p for p in keep.split("_") if p) or "condition"


#: Output samples per integration step in the plots of the manoeuvres
#: (:meth:`pmmkit.simulation.integration.Trajectory.refined`).
PLOT_REFINE = 4

class Study:
    """One ship in several conditions: analyse, compare, simulate, report.

    Parameters
    ----------
    sources : sequence of Campaign, campaign .toml paths or results directories
        One per condition (same ship): campaigns are analysed; results directories of an
        earlier ``pmmkit analyze`` are read back.
    reference : str, optional
        Condition name (or its key) the others are compared with (default: the first).
    base : str or ManoeuvringModel, optional
        Base model of the model-building step (:func:`pmmkit.model_building.build_model`:
        rudder, propeller and resistance for a bare hull's derivatives; a bundled name such as
        ``"s175"``, a model file or a model); without it no manoeuvres are simulated.
    manoeuvres : sequence of ManoeuvreSpec
    title : str, optional
        Report title.
    checks : bool
        Check each condition's model before simulating it
        (:func:`pmmkit.models.checks.check_model`); an unfit model stops the study with every
        finding named.
    samples : int, optional
        Monte Carlo samples per condition and manoeuvre (:func:`pmmkit.uncertainty.monte_carlo`):
        the indices with their 95 % intervals, the changes between conditions with theirs
        (:meth:`index_changes`), bands on the trajectory plots.
    seed : int, optional
        Seed of the Monte Carlo (condition k uses seed + k).

    Notes
    -----
    Manoeuvres run at the base model's scale: the derivatives are prime, so a model-scale
    campaign carries over to a full-scale base (Reynolds effects aside); the IMO check is made
    at full scale.
    """

    def __init__(self, sources: Sequence, *, reference: str | None = None, base=None,
                 manoeuvres: Sequence[ManoeuvreSpec] = DEFAULT_MANOEUVRES, title: str | None = None,
                 checks: bool = True, samples: int | None = None, seed: int | None = None):
        if not sources:
            raise InputError("a study needs at least one campaign or results directory")
        items = [_source(x) for x in sources]
        self.campaigns = [x for x in items if isinstance(x, Campaign)]
        names = [_name(x) for x in items]
        for i, n in enumerate(names):
            if names.index(n) != i:
                where = _path(items[i])
                raise InputError(f"two inputs have the condition name {n!r}; each condition "
                                 "of a study needs its own name", file=where,
                                 key="condition.name")
        # output directory of a condition: its campaign's file (or folder) name
        keys = []
        for x in items:
            p = _path(x)
            keys.append(_slug(p.parent.name if p.suffix and p.stem == "campaign" else
                              (p.stem if p.suffix else p.name)))
        if len(set(keys)) < len(keys):
            keys = [_slug(n) for n in names]
        self.items = dict(zip(names, items))
        self.keys = keys
        self.names = names
        self.reference = names[0]
        self.reference = self._reference(reference)
        self.base = base
        self.manoeuvres = tuple(manoeuvres)
        self.title = title
        self.checks = bool(checks)
        # condition -> CampaignAnalysis (a campaign) or DerivativeTable (results read back)
        self.analyses: dict = {n: x for n, x in self.items.items()
                               if isinstance(x, DerivativeTable)}
        self.models: dict = {}
        self.builds: dict = {}  # condition -> pmmkit.model_building.ModelBuild
        self.results: dict[str, dict] = {}
        self.messages: list[str] = []  # warnings of model building and simulation (study.json)
        if samples is not None:
            samples, seed = check_samples(samples, seed, "samples")
        elif seed is not None:
            raise InputError("seed goes with samples (the Monte Carlo)")
        self.samples, self.seed = samples, seed
        self.monte_carlo: dict[str, dict] = {}  # condition -> {manoeuvre key: MonteCarloResult}
        #: Paragraphs a reader should see beside the results (study.json "notes", the report's
        #: summary), e.g. how a published study's numbers relate to these.
        self.notes: list[str] = []
        #: Tables a reader should see beside the results (study.json "tables", the report's
        #: summary): dicts with "title", "columns" and "rows" (lists of values per column).
        self.tables: list[dict] = []

    @property
    def ship_info(self) -> dict:
        """Particulars of the ship (from the first campaign, else the first results file)."""
        if self.campaigns:
            return self.campaigns[0].ship.as_dict()
        first = next(iter(self.items.values()))
        return first.doc.get("ship") or {"name": "ship"}

    # -- steps --------------------------------------------------------------------------
    def analyse(self, progress: Callable[[str], None] | None = None) -> dict:
        """Analyse every campaign not analysed yet (condition name -> CampaignAnalysis, or the
        DerivativeTable of results read back), in the order given."""
        for name, item in self.items.items():
            if name in self.analyses:
                continue
            self.analyses[name] = analyse_campaign(
                item, progress=None if progress is None else
                (lambda lab, n=name: step(progress, f"{n}: {lab}", "run")))
        self.analyses = {n: self.analyses[n] for n in self.names}
        return self.analyses

    def _reference(self, reference: str | None) -> str:
        if reference is None:
            return self.reference
        if reference in self.names:
            return reference
        if reference in self.keys:
            return self.names[self.keys.index(reference)]
        raise InputError(f"reference condition {reference!r} is not among the conditions: "
                         + ", ".join(self.names) + " (or their keys " + ", ".join(self.keys)
                         + ")")

    def compare(self, reference: str | None = None) -> pd.DataFrame:
        """Derivatives per condition with the % change against the reference (default: the
        study's; a condition name or key)."""
        if len(self.analyses) < len(self.items):
            self.analyse()
        return compare_derivatives({n: _table(a).to_frame() for n, a in self.analyses.items()},
                                   reference=self._reference(reference))

    def build_models(self) -> dict:
        """Condition name -> manoeuvring model (the derivative set on the base model)."""
        if self.base is None:
            raise InputError("no base model: give base= (e.g. 's175') to simulate manoeuvres")
        base = load_model(self.base) if isinstance(self.base, (str, Path)) else self.base
        if len(self.analyses) < len(self.items):
            self.analyse()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PmmkitWarning)
            for name, a in self.analyses.items():
                build = build_model(_table(a), base, name=f"{name} on {base.name}",
                                    check=self.checks)
                self.builds[name] = build
                self.models[name] = build.model
        self.base_name = base.name
        self.base_model = base
        for w in caught:
            self._remember(str(w.message))
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return self.models

    def _remember(self, text: str) -> None:
        if text not in self.messages:
            self.messages.append(text)

    def simulate(self, progress: Callable[[str], None] | None = None) -> dict[str, dict]:
        """Run the manoeuvres of every condition: name -> {key: (trajectory, indices)}.

        Every manoeuvre of every condition and the IMO check runs (full scale) are one
        vectorised batch (:func:`pmmkit.simulation.manoeuvres.standard_batch`): the condition models
        are stacked into one model holding their parameter sets (two batches when the IMO
        check needs the Froude-scaled ship, one per model when the models cannot share a
        batch). A run that diverges stops the study, as a single run would.
        """
        if not self.models:
            self.build_models()
        # (condition, what, model, run) per member; what: a manoeuvre key or an IMO title
        members = []
        imo = {}
        for name, model in self.models.items():
            for m in self.manoeuvres:
                members.append((name, m.key, model, dict(kind=m.kind, rudder=m.rudder,
                                                          heading=m.heading, side=m.side)))
            ship_model, U, specs = imo_runs(model)
            imo[name] = (ship_model, U, [t for t, _, _ in specs])
            for title, kind, rudder in specs:
                for side in ("starboard", "port"):
                    members.append((name, ("imo", title), ship_model,
                                    dict(kind=kind, rudder=rudder, heading=rudder, side=side,
                                         psi_end=360.0, U0=U)))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PmmkitWarning)
            done = _run_members(members, stack_models, standard_batch)
            for name in self.models:  # (one batch: the steps are done together)
                for m in self.manoeuvres:
                    step(progress, f"{name}: {m.key}", "manoeuvre")
                step(progress, f"{name}: IMO MSC.137(76) runs", "imo")
            for (name, what, model, run), (traj, ind) in zip(members, done):
                if what[0] != "imo" and ind["diverged"][0]:
                    raise SimulationDiverged(divergence_message(model, traj, 0))
            for name in self.models:
                # each run's trajectory up to its own end, as if it had run alone
                out = {what: (traj.member(0, cut=True), ind)
                       for (n, what, _, _), (traj, ind) in zip(members, done)
                       if n == name and what[0] != "imo"}
                ship_model, U, titles = imo[name]
                runs = {}
                for title in titles:  # starboard and port as one batch of two
                    pair = [res for (n, what, _, _), res in zip(members, done)
                            if n == name and what == ("imo", title)]
                    runs[title] = (_join_members([p[0] for p in pair]),
                                   {k: np.concatenate([p[1][k] for p in pair])
                                    for k in pair[0][1]})
                out["imo"] = _deep_water_criteria(imo_result(ship_model, U, runs),
                                                  self._condition(name))
                self.results[name] = out
                if self.samples:
                    self._monte_carlo(name)
                    step(progress, f"{name}: Monte Carlo, {self.samples} samples", "sample",
                          self.samples * len(self.manoeuvres))
        # the IMO turns end at 360 deg, where a turn need not be steady (imo_check)
        caught = [w for w in caught if "the turn is not steady at 360 deg" not in str(w.message)]
        # angles outside the rudder data: the IMO criteria say it for their runs
        # ("extrapolated"); the study's own manoeuvres are warned about here, by name

        caught = [w for w in caught if not re.match(RUDDER_DATA_WARNING, str(w.message))]
        for model in self.models.values():
            data = model.operation.rudder_data_limit
            outside = [m.key for m in self.manoeuvres
                       if data is not None and m.rudder > math.degrees(data) + 1e-9]
            if outside:
                warnings.warn(f"{self.base_name} (base model): the rudder angles of "
                              f"{', '.join(describe_manoeuvre(k) for k in outside)} are outside "
                              f"the {math.degrees(data):g} deg the model's rudder data cover; "
                              "the results extrapolate", PmmkitWarning, stacklevel=2)
                self._remember(f"{self.base_name} (base model): the rudder angles of "
                               f"{', '.join(describe_manoeuvre(k) for k in outside)} are "
                               f"outside the {math.degrees(data):g} deg the model's rudder data "
                               "cover; the results extrapolate")
                break
        # the same warning of every condition's model (e.g. the base's rudder range) once
        seen = set()
        for w in caught:
            text = str(w.message)
            for name, model in self.models.items():
                # rudder, propeller and their data ranges are the base model's
                text = text.replace(f"{model.name}: ", f"{self.base_name} (base model): ")
            if text not in seen:
                seen.add(text)
                self._remember(text)
                warnings.warn(text, w.category, stacklevel=2)
        return self.results

    def _condition(self, name: str) -> dict:
        """Depth, draught, waves and speed of a condition (campaign or results file)."""
        item = self.items[name]
        if isinstance(item, Campaign):
            c = item.condition
            return {"name": name, "depth": c.depth, "T": item.ship.T, "U": c.U,
                    "waves": c.waves is not None}
        doc = item.doc
        cond = doc.get("condition") or {}
        return {"name": name, "depth": cond.get("depth"), "U": cond.get("U"),
                "T": (doc.get("ship") or {}).get("T"), "waves": bool(cond.get("waves"))}

    def observations(self) -> list[dict]:
        """Plain-words notes on conditions whose manoeuvres are far from the reference's (an
        index more than 50 % off), with the numbers that explain them: the condition's model
        terms against the reference's, the steady turn, and what the model leaves out.

        Returns
        -------
        list of dict
            One per condition: ``condition``, ``manoeuvres`` (keys), ``changes``
            (manoeuvre, index, value, reference value, ratio) and ``text``.
        """
        if not self.results or self.reference not in self.results:
            return []

        notes = []
        ref = self.reference
        watch = {"turning": ("tactical_diameter_L", "advance_L", "steady_diameter_L"),
                 "zigzag": ("overshoot_1_deg",)}
        label = {"tactical_diameter_L": "tactical diameter", "advance_L": "advance",
                 "steady_diameter_L": "steady turning diameter",
                 "overshoot_1_deg": "first overshoot"}
        for name in self.names:
            if name == ref or name not in self.results:
                continue
            changes, said = [], []
            turn = None
            for m in self.manoeuvres:
                a = flat_indices(self.results[name][m.key][1])
                b = flat_indices(self.results[ref][m.key][1])
                for key in watch[m.kind]:
                    va, vb = a.get(key), b.get(key)
                    if not (va is not None and vb and math.isfinite(va) and math.isfinite(vb)):
                        continue
                    ratio = va / vb
                    if 1 / 1.5 <= ratio <= 1.5:
                        continue
                    u = "deg" if key.endswith("deg") else "L"
                    changes.append({"manoeuvre": m.key, "index": key, "value": va,
                                    "reference": vb, "ratio": ratio})
                    said.append(f"the {label[key]} of the {describe_manoeuvre(m.key)} is "
                                f"{va:.3g} {u}, {ratio:.2g} times that of {ref} ({vb:.3g} {u})")
                    if m.kind == "turning" and turn is None:
                        turn = (m, a, b)
                    break
            if not changes:
                continue
            text = f"{name}: " + "; ".join(said) + "."
            text += self._why(name, ref, *(turn if turn else (None, {}, {})))
            if self._condition(name)["waves"]:
                text += (" The model holds this condition's derivatives only: the mean wave "
                         "loads (added resistance, drift force and moment) are not in it "
                         "(docs/wave_loads.md adds them).")
            notes.append({"condition": name, "manoeuvres": sorted({c["manoeuvre"]
                                                                   for c in changes}),
                          "changes": changes, "text": text})
        return notes

    def _why(self, name, ref, spec, a, b) -> str:
        """The model terms and steady turn behind an index far from the reference's."""
        terms_a = self.builds.get(name).terms if name in self.builds else {}
        terms_b = self.builds.get(ref).terms if ref in self.builds else {}
        parts = []
        for t in ("Yv", "Nv", "Yr", "Nr"):
            ta, tb = terms_a.get(t), terms_b.get(t)
            if ta is not None and tb is not None and tb.value:
                parts.append(f"{t}' {ta.value / tb.value:.2g}x")
        text = ""
        if parts:
            origin = {terms_a[t].origin for t in ("Yv", "Nv", "Yr", "Nr") if t in terms_a}
            text += (" Its hull terms against those of the reference: " + ", ".join(parts)
                     + (" (from the captive tests)" if origin == {"captive"} else "")
                     + f"; the rudder and propeller forces are the base model's "
                       f"({self.base_name}) in every condition, so the same rudder angle "
                       f"meets a hull with that much more (or less) sway and yaw damping.")
        if spec is not None and spec.kind == "turning":
            ra, rb = a.get("steady_r_prime"), b.get("steady_r_prime")
            da, db = a.get("steady_drift_deg"), b.get("steady_drift_deg")
            if ra is not None and rb is not None and math.isfinite(ra) and math.isfinite(rb):
                text += (f" In the {describe_manoeuvre(spec.key)} the steady turn settles at "
                         f"r' = {ra:.3g}, drift {da:.2g} deg (reference: r' = {rb:.3g}, drift "
                         f"{db:.2g} deg).")
        return text

    def _monte_carlo(self, name: str) -> None:
        k = self.names.index(name)
        seed = None if self.seed is None else self.seed + k
        out = {}
        for m in self.manoeuvres:
            kw = {"rudder_deg": m.rudder, "side": m.side}
            if m.kind == "zigzag":
                kw["heading_deg"] = m.heading or m.rudder
            out[m.key] = monte_carlo(self.builds[name], m.kind, self.samples, seed, **kw)
        self.monte_carlo[name] = out

    def derivative_changes(self, reference: str | None = None) -> pd.DataFrame:
        """Each derivative's change against the reference with the 95 % interval of the
        difference and whether it exceeds the combined uncertainty
        (:func:`pmmkit.reporting.compare.derivative_changes`)."""
        if len(self.analyses) < len(self.items):
            self.analyse()
        return derivative_changes({n: _table(a).to_frame() for n, a in self.analyses.items()},
                                  reference=self._reference(reference))

    def index_changes(self, reference: str | None = None) -> pd.DataFrame:
        """Each manoeuvre index's change against the reference with its Monte Carlo 95 %
        interval (:func:`pmmkit.reporting.compare.index_changes`; needs ``samples``)."""
        if not self.monte_carlo:
            raise InputError("index changes with intervals need the Monte Carlo: Study(..., "
                             "samples=N) and simulate()")
        data = {}
        for name, mcs in self.monte_carlo.items():
            row = {}
            for key, mc in mcs.items():
                for k in SUMMARY_INDICES[mc.maneuver]:
                    if k in mc.samples.columns:
                        row[f"{key}: {k}"] = (mc.nominal.get(k, float("nan")),
                                              mc.samples[k].to_numpy(float))
            data[name] = row
        return index_changes(data, reference=self._reference(reference))

    def compare_indices(self, reference: str | None = None) -> pd.DataFrame:
        """Manoeuvre indices per condition with the % change against the reference (rudder
        execute times and divergence flags left out)."""
        flat = {}
        for name, res in self.results.items():
            row = {}
            for key, val in res.items():
                if key == "imo":
                    continue
                for k, v in flat_indices(val[1], events=False).items():
                    row[f"{key}: {k}"] = v
            flat[name] = row
        return compare_indices(flat, reference=self._reference(reference))

    # -- files --------------------------------------------------------------------------
    def progress_total(self, *, plots: bool = True, report: bool = True) -> float:
        """The cost (:data:`STEP_COSTS`) of what :meth:`write` will do, for a progress bar."""
        c = STEP_COSTS
        total = sum(len(x.runs) + len(x.tables) for x in self.campaigns) * c["run"]
        if plots:
            for x in self.campaigns:
                pmm = [r for r in x.runs if r.is_periodic]
                kinds = {r.kind for r in x.runs}
                total += c["plot"] * (len(pmm) + 2 * len(kinds & set(PERIODIC_KINDS))
                                      + len(kinds & set(STATIC_KINDS)))
            total += c["plot"] * (1 + (len(self.manoeuvres) if self.base is not None else 0))
        if self.base is not None:
            total += len(self.items) * (len(self.manoeuvres) * c["manoeuvre"] + c["imo"])
            if self.samples:
                total += len(self.items) * len(self.manoeuvres) * self.samples * c["sample"]
        return total + (c["report"] if report else 0.0)

    def write(self, out: str | Path, *, plots: bool = True, report: bool = True,
              progress: Callable[[str], None] | None = None, dpi: int | None = None,
              svg: bool = False, xlsx: bool = False) -> Path:
        """Run what has not run yet and write the whole study into ``out`` atomically.

        Layout: ``<condition>/derivatives.*``, ``<condition>/plots/``,
        ``<condition>/<manoeuvre>/{trajectory.csv, indices.json}``,
        ``comparison/{derivatives,indices}.{csv,md,tex}``, ``plots/``, ``study.json``,
        ``report.html``; with ``xlsx`` also ``comparison.xlsx`` (the comparison tables, a
        sheet each, the numbers of their csv files). Plots are PNG at ``dpi`` (default
        :data:`pmmkit.reporting.plots.DEFAULT_DPI`), and SVG too with ``svg``; ``progress`` is
        called with each step (and its cost when it takes one, see :data:`STEP_COSTS`).
        """
        if len(self.analyses) < len(self.items):
            self.analyse(progress)
        if self.base is not None and not self.results:
            self.simulate(progress)
        out = Path(out)
        comparison = self.compare()
        with atomic_directory(out) as tmp:
            for key in self.keys:
                (tmp / key).mkdir()
            jobs = None
            if plots:
                # every figure of the study queued first, then drawn on every core while
                # the tables are written (here and in forked helpers: render.PlotJobs)
                from pmmkit.reporting.fit_plots import add_analysis_plots  # matplotlib: ~0.3 s

                jobs = _plot_jobs(dpi=dpi, svg=svg, progress=progress)
                # the study's own figures first: the costliest, so that the cores end together
                self._plots(tmp / "plots", comparison, jobs)
                for key, a in zip(self.keys, self.analyses.values()):
                    if isinstance(a, CampaignAnalysis):  # (results read back: plots copied)
                        add_analysis_plots(jobs, a, tmp / key / "plots")
            with contextlib.nullcontext() if jobs is None else jobs.drawing():
                for key, (name, a) in zip(self.keys, self.analyses.items()):
                    d = tmp / key
                    self._write_condition(a, d, plots=plots)
                    if name in self.builds:
                        (d / "model.json").write_text(json.dumps(json_ready(
                            model_file(self.builds[name])), indent=2) + "\n", encoding="utf-8")
                    if "imo" in self.results.get(name, {}):
                        (d / "imo.json").write_text(json.dumps(json_ready(
                            {"model": self.models[name].name, "condition": self._condition(name),
                             "imo": self.results[name]["imo"]}), indent=2) + "\n",
                            encoding="utf-8")
                    for mkey, val in self.results.get(name, {}).items():
                        if mkey == "imo":
                            continue
                        traj, ind = val
                        md = d / mkey
                        md.mkdir()
                        traj.to_frame(0).to_csv(md / "trajectory.csv", index=False,
                                                float_format="%.10g")
                        doc = {"model": self.models[name].name, "maneuver": mkey,
                               "condition": self._condition(name),
                               "speed": speed_record(self.models[name], float(traj.U0[0])),
                               **flat_indices(ind)}
                        if mkey.startswith("turning"):
                            doc["imo"] = self.results[name]["imo"]
                        (md / "indices.json").write_text(json.dumps(json_ready(doc), indent=2)
                                                         + "\n", encoding="utf-8")
                        mc = self.monte_carlo.get(name, {}).get(mkey)
                        if mc is not None:
                            (md / "uncertainty.json").write_text(
                                json.dumps(json_ready(mc.to_dict()), indent=2) + "\n",
                                encoding="utf-8")
                            mc.samples.to_csv(md / "samples.csv", index_label="sample",
                                              float_format="%.10g")
                cmp_dir = tmp / "comparison"
                cmp_dir.mkdir()
                tables = {"derivatives": comparison}
                if len(self.analyses) > 1:
                    tables["derivative_changes"] = self.derivative_changes()
                if self.results:
                    tables["indices"] = self.compare_indices()
                if self.monte_carlo and len(self.monte_carlo) > 1:
                    tables["index_changes"] = self.index_changes()
                for stem, frame in tables.items():
                    frame.to_csv(cmp_dir / f"{stem}.csv", index=frame.index.name is not None,
                                 float_format="%.6g")
                    (cmp_dir / f"{stem}.md").write_text(comparison_markdown(frame, stem),
                                                        encoding="utf-8")
                    (cmp_dir / f"{stem}.tex").write_text(comparison_latex(frame, stem),
                                                         encoding="utf-8")
                if xlsx:
                    write_csv_workbook(tmp / "comparison.xlsx",
                                       {stem: cmp_dir / f"{stem}.csv" for stem in tables})
            (tmp / "study.json").write_text(json.dumps(json_ready(self._study_doc()), indent=2)
                                            + "\n", encoding="utf-8")
            if report:
                (tmp / "report.html").write_text(build_report(tmp, self.title,
                                                              source=str(out)),
                                                 encoding="utf-8")
                step(progress, "report.html", "report")
        return out

    @staticmethod
    def _write_condition(analysis, directory: Path, *, plots: bool) -> None:
        """A condition's derivative files: written from a campaign's analysis (its fit plots
        are queued by :meth:`write`), carried over unchanged with their plots from results
        read back."""
        analysis.write(directory)
        if isinstance(analysis, CampaignAnalysis):
            return
        src = _directory(analysis) / "plots"
        if plots and src.is_dir():
            shutil.copytree(src, directory / "plots")

    def _study_doc(self) -> dict:
        ship = self.ship_info
        base = getattr(self, "base_model", None)
        doc = {"title": self.title or f"pmmkit study: {ship.get('name')}",
               "ship": ship, "reference": self.reference,
               "base_model": None if base is None else base.source,
               "conditions": [{"name": n, "dir": k, "source": str(_path(self.items[n])),
                               **({"speed": speed_record(self.models[n])}
                                  if n in self.models else {})}
                              for n, k in zip(self.names, self.keys)],
               "manoeuvres": [m.key for m in self.manoeuvres] if self.results else [],
               "run_info": run_info([_path(self.items[n]) for n in self.names])}
        if base is not None:
            op = base.operation
            doc["base"] = {"name": base.name, "kind": base.kind, "source": base.source,
                           "notes": base.notes, "L_m": base.ship.L, "U0_m_s": op.U0,
                           "rudder_limit_deg": math.degrees(op.rudder_limit),
                           "rudder_data_limit_deg": (None if op.rudder_data_limit is None else
                                                     math.degrees(op.rudder_data_limit)),
                           "rudder_rate_deg_s": math.degrees(op.rudder_rate)}
            doc["manoeuvre_specs"] = [{"key": m.key, "kind": m.kind, "rudder_deg": m.rudder,
                                       "heading_deg": m.heading or (m.rudder if m.kind ==
                                                                    "zigzag" else None),
                                       "side": m.side} for m in self.manoeuvres]
        if self.results:
            doc["observations"] = self.observations()
        if self.notes:
            doc["notes"] = list(self.notes)
        if self.tables:
            doc["tables"] = [dict(t) for t in self.tables]
        doc["warnings"] = list(self.messages)
        return doc

    def _plots(self, directory: Path, comparison: pd.DataFrame, jobs) -> None:
        """Queue the study's figures on ``jobs``: the linear derivatives of the conditions,
        each manoeuvre of every condition on one plot."""
        from pmmkit.reporting import plots  # deferred: matplotlib costs ~0.3 s to import

        ship_name = self.ship_info.get("name", "ship")
        linear = comparison[comparison["name"].isin(
            ["Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot", "Nrdot"])]
        if len(linear):
            jobs.add(directory / "derivatives_linear", plots.plot_derivatives, linear,
                     self.names, title=f"{ship_name}: linear derivatives")
        for m in self.manoeuvres:
            if self.results:
                jobs.add(directory / m.key, self._manoeuvre_figure, m)

    def _manoeuvre_figure(self, m: ManoeuvreSpec):
        """The figure of one manoeuvre of every condition (turning circles or zig-zags), with
        the Monte Carlo spread where there is one."""
        from pmmkit.reporting import plots  # deferred: matplotlib costs ~0.3 s to import

        # four points per integration step: smooth curves (the step is 0.2 L/U0)
        trajs = {n: r[m.key][0].refined(PLOT_REFINE).to_frame(0)
                 for n, r in self.results.items()}
        model = next(iter(self.models.values()))
        model_name = model.ship.name
        inds = {n: flat_indices(r[m.key][1]) for n, r in self.results.items()}
        first = next(iter(self.results.values()))[m.key][0]
        L = first.L
        sub = plots.manoeuvre_subtitle(m.kind, m.rudder, m.heading, m.side,
                                       float(first.U0[0]), L, model.ship)
        what = describe_manoeuvre(m.key)
        if m.kind == "turning":
            fig = plots.plot_turning(trajs, L, title=f"{model_name}: {what}", indices=inds,
                                     beam=getattr(model.ship, "B", None), subtitle=sub)
        else:
            peaks = {n: zigzag_peaks(r[m.key][1], m.heading or m.rudder, m.side)
                     for n, r in self.results.items()}
            fig = plots.plot_zigzag(trajs, title=f"{model_name}: {what}", overshoots=peaks,
                                    heading=m.heading or m.rudder, subtitle=sub)
        for i, n in enumerate(self.results):  # the Monte Carlo spread, when there is one
            mc = self.monte_carlo.get(n, {}).get(m.key)
            if mc is not None and mc.band is not None:
                plots.add_band(fig.axes[0], mc.band, L=L, color=f"C{i}",
                               label=f"{n}: 95 % of {mc.n} samples")
        return fig


def _plot_jobs(**kw):
    """A :class:`pmmkit.reporting.render.PlotJobs` (imported only when plots are written)."""
    # deferred: matplotlib costs ~0.3 s to import, not paid with --no-plots
    from pmmkit.reporting.render import PlotJobs

    return PlotJobs(**kw)


def _run_members(members, stack_models, standard_batch):
    """Run (condition, what, model, run) members as few batches as the models allow: one per
    group of models that stack (same kind, ship, operation). Returns (trajectory of one,
    indices) per member, in order."""
    groups: list[list[int]] = []
    for i, (_, _, model, _) in enumerate(members):
        for g in groups:
            other = members[g[0]][2]
            if other is model or stack_models([other, model]) is not None:
                g.append(i)
                break
        else:
            groups.append([i])
    out = [None] * len(members)
    for g in groups:
        models = [members[i][2] for i in g]
        same = all(m is models[0] for m in models)
        stacked = models[0] if same else stack_models(models)
        runs = [dict(members[i][3]) for i in g]
        U0 = np.array([r.pop("U0", models[0].operation.U0) for r in runs], dtype=float)
        traj, inds = standard_batch(stacked, runs, U0=U0)
        for j, i in enumerate(g):
            out[i] = (traj.member(j), inds[j])
    return out


def _join_members(trajs):
    """Trajectories of one member each (same times) as one batch."""
    first = trajs[0]
    cat = {n: np.concatenate([getattr(t, n) for t in trajs])
           for n in ("x", "y", "psi", "u", "v", "r", "delta", "U0", "diverged", "t_diverged",
                     "before_divergence", "at_divergence", "finished")}
    return Trajectory(t=first.t, L=first.L, events=dict(first.events), info=dict(first.info),
                      **cat)
