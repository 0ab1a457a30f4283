"""The analysis driver: a campaign file -> its records -> one derivative table, and its files.

:func:`analyse_campaign` loads every run of a campaign (records one by one as the analysis asks
for them, each analysed while the next file is parsed), reads its summary tables, analyses
everything (:func:`pmmkit.derivatives.analyse_runs`) and returns a :class:`CampaignAnalysis`:
the campaign, the records read, the :class:`~pmmkit.derivatives.table.DerivativeTable` with
what the campaign says of its tests (ship, ``[setup]``, condition) and the provenance of every
run, which :meth:`CampaignAnalysis.write` puts in a results directory
(``derivatives.csv/.json/.md/.tex``, ``covariance.csv``). The plots of the fits are
:mod:`pmmkit.reporting.fit_plots`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from pmmkit._json import json_ready
from pmmkit._provenance import run_info
from pmmkit.campaign.file import Campaign, load_campaign
from pmmkit.derivatives.analysis import analyse_runs, analysis_workers, workers_from_env
from pmmkit.derivatives.files import to_json
from pmmkit.derivatives.matrix_checks import MatrixChecks, check_matrix
from pmmkit.derivatives.plausibility import Plausibility, check_table, column_sources
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.derivatives.summary_tables import table_results
from pmmkit.derivatives.type_b import type_b_budget
from pmmkit.errors import PmmkitWarning
from pmmkit.outputs import atomic_directory
from pmmkit.record import ForceRecord

__all__ = ["CampaignAnalysis", "analyse_campaign", "analysis_options", "ANALYSIS_OPTIONS"]

#: [analysis] keys of a campaign -> keyword arguments of analyse_runs.
ANALYSIS_OPTIONS = {"harmonics": "n_harmonics", "method": "method",
                    "prefer_measured": "prefer_measured", "yaw_mechanism": "yaw_mechanism",
                    "symmetric": "symmetric", "wave_harmonics": "n_wave_harmonics",
                    "third_harmonic": "third_harmonic",
                    "drift_max": "drift_max", "rudder_max": "rudder_max",
                    "yaw_rate_max": "yaw_rate_max", "steady_order": "steady_order",
                    "steady_speed_order": "steady_speed_order"}


def analysis_options(campaign: Campaign, overrides: Mapping | None = None) -> dict:
    """Keyword arguments for ``analyse_runs``: the campaign's [analysis] table, then overrides.

    ``overrides`` uses the campaign key names (``harmonics``, ``method`` ...); None values are
    ignored.
    """
    opts = {ANALYSIS_OPTIONS[k]: v for k, v in campaign.analysis.items()}
    for k, v in (overrides or {}).items():
        if v is not None:
            opts[ANALYSIS_OPTIONS[k]] = v
    return opts


@dataclass
class CampaignAnalysis:
    """The analysis of one campaign: its derivative table, the records read and what was done.

    Attributes
    ----------
    campaign : Campaign
    results : DerivativeTable
        The derivatives, with the campaign's ship, ``[setup]``, condition and file, and the
        options asked for (``analysis_options``): what model building needs, as it is.
    records : dict of str to ForceRecord
        Run label -> record (kept for plots; drop with :meth:`release`).
    options : dict
        Keyword arguments given to ``analyse_runs``.
    warnings : list of str
        Warnings raised during the analysis (also re-emitted).
    tables : list of pmmkit.io.tables.SummaryTable
        The campaign's summary tables as read.
    run_info : dict
        Date, command line, versions and the SHA-256 of every input file
        (:func:`pmmkit._provenance.run_info`), ``run_info`` in derivatives.json; made when the
        analysis is first written (:meth:`meta`).
    plausibility : Plausibility or None
        Every linear derivative and R'0 against its empirical estimate
        (:mod:`pmmkit.derivatives.plausibility`): ``plausibility`` in derivatives.json, its
        findings among the warnings.
    checks : MatrixChecks or None
        The test matrix against its tank: frequency range of the PMM runs, blockage, depth
        Froude number, walls, tank waves (:mod:`pmmkit.derivatives.matrix_checks`):
        ``test_checks`` in derivatives.json, its findings outside their limits among the
        warnings.
    """

    campaign: Campaign
    results: DerivativeTable
    records: dict[str, ForceRecord]
    options: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    tables: list = field(default_factory=list)
    run_info: dict = field(default_factory=dict)
    plausibility: Plausibility | None = None
    checks: MatrixChecks | None = None

    # -- tables -------------------------------------------------------------------------
    def to_frame(self) -> pd.DataFrame:
        """derivatives.csv as a frame (name, value, std_error, ci_low, ci_high, source, runs,
        condition)."""
        return self.results.to_frame()

    def summary(self) -> str:
        """Text summary of the derivatives with their 95 % CIs and refused terms."""
        return self.results.summary()

    def conf_int(self) -> pd.DataFrame:
        """95 % confidence intervals indexed by (name, source)."""
        return self.results.conf_int()

    def provenance(self) -> list[dict]:
        """One dict per run: file, layout, samples, steps, segments, duplicates, fit details."""
        rows = []
        fits = {r.label: r for r in self.results.runs}
        base = self.campaign.base_dir
        for run in self.campaign.runs:
            rec = self.records.get(run.label)
            res = fits.get(run.label)
            try:
                file = run.file.relative_to(base).as_posix()
            except ValueError:
                file = str(run.file)
            row = {"label": run.label, "kind": run.kind, "file": file,
                   "stated": {"U": run.U, "drift_deg": run.drift, "rudder_deg": run.rudder,
                              "radius_m": run.radius, "amplitude": run.amplitude,
                              "amplitude_unit": (None if run.amplitude is None else
                                                 "m" if run.kind == "pure_sway" else "deg"),
                              "omega": run.omega, "period_s": run.period}}
            if rec is not None:
                p = rec.provenance
                row.update(layout=p.layout, samples=rec.n_samples, duration_s=rec.duration,
                           dt_min_s=rec.dt_min, dt_max_s=rec.dt_max,
                           segments=list(p.segments), duplicates_dropped=p.duplicates_dropped,
                           nan_rows=p.nan_rows, columns=dict(p.columns),
                           source_units=dict(p.source_units), load_notes=list(p.notes))
                if p.time_unit != "s":
                    row["time_unit"] = p.time_unit
                if p.parts:
                    row["parts"] = list(p.parts)
            if res is not None:
                row.update(method=res.method, motion_source=res.motion_source,
                           window_s=list(res.window), periods_used=res.n_periods,
                           omega_prime=res.omega_prime, notes=list(res.notes))
            rows.append(row)
        for spec, tab in zip(self.campaign.tables, self.tables):
            try:
                file = spec.file.relative_to(base).as_posix()
            except ValueError:
                file = str(spec.file)
            for r in tab.rows:
                res = fits.get(r.label)
                row = {"label": r.label, "kind": r.kind, "file": file, "line": r.line,
                       "layout": f"{tab.type} table", "values": tab.values,
                       "forces": tab.forces, "columns": dict(tab.columns),
                       "source_units": dict(tab.units), "load_notes": list(tab.notes)}
                if tab.type == "harmonics":
                    row["phase"] = tab.phase
                if res is not None:
                    row.update(method=res.method, motion_source=res.motion_source,
                               omega_prime=res.omega_prime, notes=list(res.notes))
                rows.append(row)
        return rows

    def wave_loads(self) -> pd.DataFrame:
        """First-order wave loads at the encounter frequency, per run and channel.

        Columns: ``run``, ``kind``, ``channel``, ``omega_e`` (rad/s), ``amplitude`` (N or N m)
        and ``amplitude_prime``. Empty in calm water. The mean wave loads (added resistance,
        mean drift force and moment) are inseparable from the calm-water means in a captive
        test in waves: they appear as the difference of X0, Y0, N0 against a calm-water
        condition (:meth:`Study.compare`).
        """
        rows = []
        ship = self.campaign.ship
        for res in self.results.runs:
            for ch, fit in res.fits.items():
                if "wave1_cos" not in fit.names:
                    continue
                amp = math.hypot(fit["wave1_cos"], fit["wave1_sin"])
                q = 0.5 * ship.rho * ship.L ** 2 * res.U ** 2 * (ship.L if ch == "N" else 1.0)
                # PMM harmonic fits are dimensional, static-run fits are prime
                dimensional = res.omega is not None and res.method == "fourier"
                dim, prime = (amp, amp / q) if dimensional else (amp * q, amp)
                extra = getattr(fit, "extra", None) or {}
                we = extra.get("wave1")
                if we is None:
                    we = self._encounter(res.U)
                rows.append({"run": res.label, "kind": res.kind, "channel": ch, "omega_e": we,
                             "amplitude": dim, "amplitude_prime": prime})
        return pd.DataFrame(rows, columns=["run", "kind", "channel", "omega_e", "amplitude",
                                           "amplitude_prime"])

    def _run_info(self) -> dict:
        """run_info, made once when first written: the inputs are hashed then, not during the
        analysis (1 GB/s: it would add a third to the load time of a large CFD campaign),
        unless the caller made it meanwhile (``pmmkit analyze`` hashes on a thread while the
        analysis runs: :func:`campaign_inputs`)."""
        if not self.run_info:
            c = self.campaign
            self.run_info = run_info(campaign_inputs(c), base=c.base_dir)
        return dict(self.run_info)

    def _encounter(self, U: float) -> float:
        wave = self.campaign.wave
        return math.nan if wave is None else wave.encounter(U)

    def meta(self) -> dict:
        """Everything derivatives.json holds besides the derivative rows."""
        c = self.campaign
        cond = c.condition
        waves = None
        if cond.waves is not None:
            wave = c.wave
            waves = {"height": cond.waves.height, "length": wave.length, "period": wave.period,
                     "omega": wave.omega, "heading_deg": cond.waves.heading,
                     "omega_e": wave.encounter(cond.U) if cond.U else None}
        res = self.results.to_dict()
        meta = {"campaign": str(c.path), "ship": c.ship.as_dict(),
                "condition": {"name": cond.name, "U": cond.U, "depth": cond.depth,
                              "waves": waves},
                "setup": None if c.setup is None else c.setup.as_dict(),
                "analysis_options": json_ready(self.options), "runs": self.provenance(),
                "refused": res.get("refused", []), "kinds": res.get("kinds", {}),
                "run_fits": res.get("runs", []), "static_fits": res.get("static_fits", []),
                "total_speed_derivatives": res.get("total_speed_derivatives", []),
                "total_speed": res.get("total_speed", {}),
                "covariance": res.get("covariance"),
                "uncertainty_budget": res.get("uncertainty_budget"),
                "uncertainty": None if c.uncertainty is None else c.uncertainty.as_dict(),
                "facility": None if c.facility is None else c.facility.as_dict(),
                "report": None if c.report is None else c.report.as_dict(),
                "warnings": list(self.warnings), "run_info": self._run_info()}
        if self.plausibility is not None:
            meta["plausibility"] = self.plausibility.to_dict()
        if self.checks is not None:
            meta["test_checks"] = self.checks.to_dict()
        loads = self.wave_loads()
        if len(loads):
            meta["wave_loads"] = loads.to_dict(orient="records")
        return meta

    # -- files --------------------------------------------------------------------------
    def write(self, directory: str | Path) -> list[Path]:
        """Write derivatives.csv/.json/.md/.tex and covariance.csv into an existing directory
        (:meth:`DerivativeTable.write` with this analysis' provenance as the JSON's meta).

        Use inside :func:`pmmkit.outputs.atomic_directory`; the plots of the fits are
        :func:`pmmkit.reporting.fit_plots.plot_analysis`.
        """
        return self.results.write(directory, self.meta(),
                                  title=f"{self.campaign.ship.name}: "
                                        f"{self.campaign.condition.name}")

    def save(self, directory: str | Path) -> list[Path]:
        """Write the tables of :meth:`write` as a results directory, all at once or none
        (:func:`pmmkit.outputs.atomic_directory`: an earlier pmmkit output is replaced, a
        directory pmmkit did not write is refused); returns the files, in ``directory``. With
        the fit plots: :func:`pmmkit.reporting.fit_plots.save_analysis`."""
        out = Path(directory)
        with atomic_directory(out) as tmp:
            names = [p.relative_to(tmp) for p in self.write(tmp)]
        return [out / n for n in names]

    def to_json(self) -> str:
        """derivatives.json text."""
        return to_json(self.to_frame(), self.meta())

    def release(self) -> None:
        """Drop the records (memory) once files and plots are written."""
        self.records = {}


def campaign_inputs(campaign: Campaign) -> list[Path]:
    """The files a campaign's analysis reads (its TOML, the run records, the summary tables),
    whose digests its ``run_info`` gives (:func:`pmmkit._provenance.run_info`)."""
    return ([campaign.path] + [r.file for r in campaign.runs]
            + [t.file for t in campaign.tables])


def analyse_campaign(campaign: Campaign | str | Path, *, overrides: Mapping | None = None,
                     progress: Callable[[str], None] | None = None,
                     force_offset=None, budget: bool = True,
                     workers: int | None = None) -> CampaignAnalysis:
    """Load and analyse every run of a campaign.

    Parameters
    ----------
    campaign : Campaign or path
        A parsed campaign or its TOML file.
    overrides : mapping, optional
        Analysis options by campaign key (``harmonics``, ``method``, ``prefer_measured``,
        ``yaw_mechanism``, ``symmetric``, ``wave_harmonics``, ``third_harmonic``,
        ``drift_max``, ``rudder_max``, ``yaw_rate_max``) over the campaign's [analysis].
    progress : callable, optional
        Called with each run label (and each summary table's key) after it is loaded.
    force_offset : AppendageForces, optional
        Forces taken out of every record and table row before the fits (a base model's rudder
        and propeller, :class:`pmmkit.model_building.appendages.AppendageForces`).
    budget : bool
        With a campaign ``[uncertainty]`` table: the type B budget of every derivative
        (:func:`pmmkit.derivatives.type_b.type_b_budget`, ``results.budget``; it analyses the
        campaign again for every source). False: statistical only.
    workers : int or None
        Processes that analyse the runs (:func:`pmmkit.derivatives.analyse_runs`); None
        (default): :func:`pmmkit.derivatives.analysis.analysis_workers` (``PMMKIT_WORKERS``;
        by default one per idle core for campaigns with enough PMM runs fitted to their
        measured motion, else 1). With more than one, every record is loaded first and the
        runs are then analysed in forked processes; with one, each run is analysed on a
        thread while the next file is parsed. The same numbers whatever the count.

    Returns
    -------
    CampaignAnalysis
    """
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    opts = analysis_options(campaign, overrides)
    records = {}
    tables, rows, raw = [], [], []
    for spec in campaign.tables:
        tab = spec.load()
        raw.append(tab)
        # the table's own yaw drive, else the [analysis] (or command-line) yaw_mechanism
        drive = spec.yaw_mechanism or opts.get("yaw_mechanism", "ideal")
        if force_offset is not None:
            tab = force_offset.subtract_table(tab, campaign.ship, drive)
        tables.append(tab)
        rows += table_results(tab, campaign.ship, yaw_mechanism=drive)
        if progress is not None:
            progress(spec.key)

    def loaded():
        # records are read one by one as the analysis asks for them, so each run is analysed
        # (on a worker thread) while the next file is parsed
        for run in campaign.runs:
            records[run.label] = rec = run.load()
            if progress is not None:
                progress(run.label)
            yield run, rec

    # worker processes see the records that exist when they are forked: all of them, loaded
    # first (the parser is on both cores anyway); in one process loads and analysis overlap.
    # None: loaded first when workers may pay (analyse_runs then decides on the records)
    n = len(campaign.runs)
    if workers is None:
        workers = workers_from_env()  # (None: the automatic choice)
    if workers is not None:
        preload = min(workers, n) > 1
    else:  # (nominal motion: workers would not pay)
        preload = (opts.get("prefer_measured", True) and opts.get("method", "auto") != "fourier"
                   and analysis_workers(n) > 1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PmmkitWarning)
        pairs = list(loaded()) if preload else loaded()
        results = analyse_runs(pairs, campaign.ship, campaign.condition, results=rows,
                               force_offset=None if force_offset is None
                               else force_offset.subtract_record, workers=workers, **opts)
    msgs = [str(w.message) for w in caught if issubclass(w.category, PmmkitWarning)]
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    # what the campaign says of its tests travels with the table, to model building
    results.setup = campaign.setup
    results.test_condition = campaign.condition
    results.campaign = Path(campaign.path)
    results.label = Path(campaign.path).parent.name or campaign.condition.name
    results.analysis_options = dict(opts)
    if campaign.uncertainty is not None and budget:
        # the type B budget: the analysis again with each stated source perturbed
        results.budget = type_b_budget(campaign, records, raw, opts, results,
                                       force_offset=force_offset)
    # every linear derivative against its empirical estimate, before anything is written
    plausible = check_table(results, sources=column_sources(campaign, records, tables),
                            removed=getattr(force_offset, "parts", ()))
    for msg in plausible.warnings:
        warnings.warn(msg, PmmkitWarning, stacklevel=2)
    msgs += plausible.warnings
    # the test matrix against its tank (frequency range, blockage, walls, tank waves)
    checks = check_matrix(results.runs, campaign.ship, campaign.condition, campaign.facility)
    for msg in checks.warnings:
        warnings.warn(msg, PmmkitWarning, stacklevel=2)
    msgs += checks.warnings
    return CampaignAnalysis(campaign=campaign, results=results, records=records, options=opts,
                            warnings=list(dict.fromkeys(msgs)), tables=tables,
                            plausibility=plausible, checks=checks)
