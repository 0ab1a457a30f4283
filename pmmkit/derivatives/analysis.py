"""A campaign's runs -> one derivative table (the entry point the CLI wires to files).

``analyse_runs(runs_with_records, ship, condition)`` prepares and analyses every run, groups the
runs by test kind and estimates the derivatives of each kind; the result has ``to_frame()``
with exactly the columns ``name,value,std_error,ci_low,ci_high,source,runs,condition`` (one row
per (name, source)) and ``to_dict()`` with the per-run fit details.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import sys
import warnings
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np

from pmmkit._malloc import tune_allocator
from pmmkit._processes import (caught_warnings, idle_cores, put_arrays, reissue,
                               shared_directory, take_arrays, usable_cores)
from pmmkit.campaign.file import Condition
from pmmkit.captive.kinematics import KINDS, PERIODIC_KINDS, motion_channels_present
from pmmkit.conventions import parse_name
from pmmkit.derivatives.pmm import (THIRD_HARMONIC_MODES, analyse_pmm_run, combine_pure_sway,
                                    combine_pure_yaw, combine_yaw_drift)
from pmmkit.derivatives.results import Refusal, RunResult
from pmmkit.derivatives.runs import N_WAVE_HARMONICS, prepare_run
from pmmkit.derivatives.static import (STATIC_KINDS, _in_range, analyse_static_run,
                                       combine_circular_motion, combine_static_drift,
                                       combine_static_rudder, design_speed as design_speed_of,
                                       range_limits)
from pmmkit.derivatives.steady import SOURCE as STEADY_SOURCE, combine_steady
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.derivatives.timedomain import _run_rows
from pmmkit.derivatives.total_speed import total_speed_tables
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.fitting.harmonics import DEFAULT_HARMONICS
from pmmkit.ship import Ship

__all__ = ["analyse_runs", "analyse_run", "combine_results", "assemble_runs",
           "analysis_threads", "analysis_workers", "workers_from_env", "CampaignResults"]


#: The 0.1 name of an analysed campaign's table: a :class:`DerivativeTable` (its ``by_kind``,
#: ``total_speed`` and :meth:`~DerivativeTable.covariance` filled by :func:`analyse_runs`).
CampaignResults = DerivativeTable


def analyse_run(run, record, ship: Ship, condition=None, *, n_harmonics: int = DEFAULT_HARMONICS,
                method: str = "auto", prefer_measured: bool = True, yaw_mechanism: str = "ideal",
                n_wave_harmonics: int = N_WAVE_HARMONICS) -> RunResult:
    """Analyse one run: harmonic/time-domain coefficients (PMM) or means (static), prime.

    Parameters are those of :func:`analyse_runs`. Returns a RunResult with ``summary()``,
    ``to_frame()`` and ``conf_int()``.
    """
    prep = prepare_run(run, record, ship, condition, prefer_measured=prefer_measured,
                       yaw_mechanism=yaw_mechanism, n_wave_harmonics=n_wave_harmonics)
    if prep.kind in PERIODIC_KINDS:
        return analyse_pmm_run(prep, n_harmonics=n_harmonics, method=method)
    return analyse_static_run(prep)


def _analyse_one(run, record, ship: Ship, condition, opts: dict):
    """prepare_run + the run's own analysis; returns (prep or None, result, warnings, dead
    force channels)."""
    prep = prepare_run(run, record, ship, condition, prefer_measured=opts["prefer_measured"],
                       yaw_mechanism=opts["yaw_mechanism"],
                       n_wave_harmonics=opts["n_wave_harmonics"])
    if opts.get("force_offset") is not None:
        opts["force_offset"](prep)
    # dead channels, outliers, holes (pmmkit.fitting.screening)
    msgs: list[str] = list(prep.warnings)
    if prep.kind in PERIODIC_KINDS:
        res = analyse_pmm_run(prep, n_harmonics=opts["n_harmonics"], method=opts["method"],
                              _warnings=msgs)
        if prep.kind == "yaw_drift" and res.method == "time_domain":
            _run_rows(prep)  # the joint fit's per-run rows, built here in parallel
            _run_rows(prep, total_speed=True)  # (and those of the total-speed fit)
    else:
        res = analyse_static_run(prep)
    # only the yaw-drift runs need their prepared samples later (the joint fit): the others
    # are dropped here, so a campaign's working memory stays that of the runs in flight
    for ch in prep.dead_channels:
        res.notes.append(f"channel {ch} constant over the window (not logged?): its "
                         "derivatives refused")
    keep = None
    if prep.kind == "yaw_drift":
        # a Fourier run's samples are needed only if another yaw-drift run is fitted in the
        # time domain (the joint fit takes every run): prepared again then, not kept
        keep = (_RowsOnly(prep) if res.method == "time_domain"
                else _Reprepare(run, record, ship, condition, opts))
    return keep, res, msgs, prep.dead_channels


class _RowsOnly:
    """A time-domain yaw-drift run as the joint fit takes it: its label and its regressor
    rows in both normalisations (:func:`pmmkit.derivatives.timedomain._run_rows`, built), not
    the samples, forces and motion they were built from (freed with the run)."""

    #: the arrays of the rows objects handed over through shared memory (the rest pickled)
    _ARRAYS = ("R", "w", "speed")

    def __init__(self, prep):
        self.label, self.kind = prep.label, prep.kind
        self._joint_rows = prep.__dict__["_joint_rows"]
        self._shared = None

    def share(self, directory: str) -> None:
        """In a worker: move the rows' arrays to a file in ``directory`` (left to be pickled
        when it cannot be written); :meth:`unshare` in the caller maps them back."""
        arrays, where = [], []
        for key, rr in self._joint_rows.items():
            for name in self._ARRAYS:
                a = getattr(rr, name, None)
                if isinstance(a, np.ndarray):
                    i = next((j for j, b in enumerate(arrays) if b is a), None)
                    if i is None:  # (the total-speed rows share the carriage rows' R and w)
                        i = len(arrays)
                        arrays.append(a)
                    where.append((key, name, i))
        handle = put_arrays(arrays, directory) if arrays else None
        if handle is not None:
            for key, name, _ in where:
                setattr(self._joint_rows[key], name, None)
            self._shared = handle, where

    def unshare(self) -> None:
        """In the caller: the rows' arrays mapped from the worker's file (read-only)."""
        if self._shared is not None:
            handle, where = self._shared
            arrays = take_arrays(handle)
            for key, name, i in where:
                setattr(self._joint_rows[key], name, arrays[i])
            self._shared = None


class _Reprepare:
    """A yaw-drift run's :func:`prepare_run` done again when called (the same samples, forces
    and motion as the first time: the preparation is deterministic)."""

    def __init__(self, run, record, ship, condition, opts):
        self.args = (run, record, ship, condition, opts)

    def __call__(self):
        run, record, ship, condition, opts = self.args
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # (said the first time)
            prep = prepare_run(run, record, ship, condition,
                               prefer_measured=opts["prefer_measured"],
                               yaw_mechanism=opts["yaw_mechanism"],
                               n_wave_harmonics=opts["n_wave_harmonics"])
            if opts.get("force_offset") is not None:
                opts["force_offset"](prep)
        return prep


def analysis_threads() -> int:
    """Runs analysed at once: 1 unless the environment variable PMMKIT_THREADS says more.

    More threads rarely help: a run's analysis is many small numpy and BLAS calls with Python
    between them, which holds the GIL (measured on two cores, also with OpenBLAS held to one
    thread: 0.8-0.97x the wall time at 1.2-1.45x the CPU time). Worker processes
    (:func:`analysis_workers`) are the way to more cores. Results do not depend on the thread
    count.
    """
    env = os.environ.get("PMMKIT_THREADS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            raise InputError(f"PMMKIT_THREADS must be an integer, got {env!r}") from None
    return 1


#: Fewest runs per worker process in the automatic choice: below it a pool's start (a fork of
#: the caller per worker, ~10-30 ms) and the results' way back are not won back.
MIN_RUNS_PER_WORKER = 4
#: Fewest samples of PMM runs fitted to their measured motion (the time-domain fits, ~4x the
#: cost of a nominal-motion run) in the automatic choice. Measured on two cores (2026-12-24,
#: benchmarks/results_analyze.md): 100 runs x 1e5 samples, 80 of them PMM runs with measured
#: motion, analysed in 0.78x the serial wall time by two workers with the second core free
#: (loads + analysis 0.85x); with the nominal motion (~4x cheaper per run) loads + analysis
#: took 1.11x (the serial path overlaps them), 12 runs x 2e4 samples 1.5-1.9x.
MIN_SAMPLES_FOR_WORKERS = 2_000_000


def _fork_is_safe() -> bool:
    """Whether worker processes can be forked: Linux and the BSDs (macOS' system libraries
    are not fork-safe, Windows has no fork)."""
    return (sys.platform != "darwin"
            and "fork" in multiprocessing.get_all_start_methods())


_usable_cores = usable_cores  # (a module name: the tests set the count)


def workers_from_env() -> int | None:
    """The worker count the environment variable ``PMMKIT_WORKERS`` sets: None when it is
    unset or ``auto``.

    Raises
    ------
    InputError
        Neither an integer >= 1 nor ``auto``.
    """
    env = os.environ.get("PMMKIT_WORKERS", "").strip().lower()
    if not env or env == "auto":
        return None
    try:
        n = int(env)
    except ValueError:
        n = 0
    if n < 1:
        raise InputError(f"PMMKIT_WORKERS must be an integer >= 1 or 'auto', got {env!r}")
    return n


def analysis_workers(n_runs: int | None = None, n_samples: int | None = None) -> int:
    """Processes that analyse a campaign's records at once (1: in this process).

    Parameters
    ----------
    n_runs : int, optional
        Record runs to analyse; no more workers than runs.
    n_samples : int, optional
        Samples of the PMM runs among them that are fitted to their measured motion (the
        costly time-domain fits); None: not known (not a reason to stay in one process).

    Returns
    -------
    int
        The environment variable ``PMMKIT_WORKERS`` when it is an integer (``1``: no worker
        processes), else (unset or ``auto``) one worker per idle core (the usable cores less
        the other processes' tasks running now, :func:`pmmkit._processes.idle_cores`) when
        there are at least :data:`MIN_RUNS_PER_WORKER` runs per worker and
        :data:`MIN_SAMPLES_FOR_WORKERS`
        samples, else 1. Always 1 where processes cannot be forked (Windows, macOS).

    Raises
    ------
    InputError
        ``PMMKIT_WORKERS`` neither an integer >= 1 nor ``auto``.
    """
    n = workers_from_env()
    if n is None:
        cores = n = _usable_cores()
        if n_runs is not None:
            n = min(n, n_runs // MIN_RUNS_PER_WORKER)
        if n_samples is not None and n_samples < MIN_SAMPLES_FOR_WORKERS:
            n = 1
        if n > 1:
            # the second core pays only when it is free: on a busy machine two workers and
            # the other jobs share the cores (measured: 1.1-1.4x the serial wall time)
            n = min(n, idle_cores(cores))
    if n_runs is not None:
        n = min(n, n_runs)
    return max(1, n) if _fork_is_safe() else 1


def _time_domain_samples(pairs: Sequence, opts: dict) -> int:
    """Samples of the PMM runs of ``pairs`` that are fitted to their measured motion."""
    if not opts.get("prefer_measured", True) or opts.get("method") == "fourier":
        return 0
    n = 0
    for run, rec in pairs:
        chans = getattr(rec, "channels", None)
        if getattr(run, "kind", None) in PERIODIC_KINDS and chans is not None \
                and motion_channels_present(run.kind, chans):
            n += _n_samples(rec)
    return n


def _analyse_each(runs_with_records: Iterable, ship: Ship, condition, opts: dict,
                  workers: int | None = 1) -> list:
    """:func:`_analyse_one` for every (run, record), in order; the first failing run (in order)
    raises.

    A list of more than one run with ``workers`` > 1 (None: :func:`analysis_workers`) is
    analysed in that many forked worker processes (:func:`_analyse_in_processes`). With a lazy
    iterator (records loaded as they are asked for) the runs are analysed on worker threads
    while the main thread parses the next file (the parser's own threads and the analysis
    overlap); a list is otherwise analysed on :func:`analysis_threads` threads.
    """
    lazy = not isinstance(runs_with_records, (list, tuple))
    if not lazy and len(runs_with_records) > 1:
        if workers is None:
            workers = analysis_workers(len(runs_with_records),
                                       _time_domain_samples(runs_with_records, opts))
        elif not _fork_is_safe():
            workers = 1
        if min(workers, len(runs_with_records)) > 1:
            workers = min(workers, len(runs_with_records))
            return _analyse_in_processes(runs_with_records, ship, condition, opts, workers)
    nthreads = analysis_threads()
    if nthreads == 1 and not lazy:
        return [_analyse_one(run, rec, ship, condition, opts) for run, rec in runs_with_records]

    futures = []
    with ThreadPoolExecutor(max_workers=nthreads, thread_name_prefix="pmmkit") as pool:
        try:
            for run, rec in runs_with_records:
                futures.append(pool.submit(_analyse_one, run, rec, ship, condition, opts))
            return [f.result() for f in futures]
        finally:
            for f in futures:
                f.cancel()


def _n_samples(record) -> int:
    n = getattr(record, "n_samples", None)
    return int(n) if n is not None else 0


# The job of a worker process: (pairs, ship, condition, opts), set by the pool's initializer.
# The processes are forked, so the records come to them as the caller's own pages (shared
# until written, and the analysis never writes them), not pickled.
_WORKER_JOB: tuple | None = None
_REPREPARE = "reprepare"  # a _Reprepare marker: rebuilt by the caller around its own record


def _worker_start(job: tuple) -> None:
    global _WORKER_JOB
    _WORKER_JOB = job
    tune_allocator()  # (the worker is pmmkit's own process, like the program's)
    # the inherited objects out of the collector's sight: its passes then neither walk them
    # nor write their headers (which would copy their pages from the caller's)
    gc.freeze()


def _worker_analyse(i: int) -> tuple:
    """In a worker process: :func:`_analyse_one` of the job's run ``i``, with the warnings it
    raised (message, category, file, line), for the caller to raise again in run order."""
    pairs, ship, condition, opts, shared = _WORKER_JOB
    run, rec = pairs[i]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # all of them reach the caller, whose filters decide
        keep, res, msgs, dead = _analyse_one(run, rec, ship, condition, opts)
    if isinstance(keep, _Reprepare):
        keep = _REPREPARE  # (pickled it would carry the whole record back)
    elif isinstance(keep, _RowsOnly) and shared is not None:
        keep.share(shared)  # (~12 MB of rows a run: mapped by the caller, not pickled)
    out = keep, res, msgs, dead, caught_warnings(caught)
    del keep, res
    # a reference cycle left by a run holds its arrays until the collector's oldest
    # generation runs, rarely in a worker (a Motion and its cached prime states form one:
    # +2-5 MB a run piled up in each worker, measured); collected here (~1 ms: the inherited
    # objects are frozen)
    gc.collect()
    return out


def _analyse_in_processes(pairs: Sequence, ship: Ship, condition, opts: dict,
                          workers: int) -> list:
    """:func:`_analyse_one` of every (run, record) in ``workers`` forked processes; the same
    list, in order, as the serial loop (the same numbers: each run's analysis is the same code
    on the same samples).

    Each run's warnings are raised again here in run order. A run whose analysis failed in
    its worker (or whose result could not come back, or whose worker died) is analysed again
    in this process, so the first failing run in order raises as it does serially, with its
    own traceback and warnings. The pool is shut down (its processes joined) on every way out.
    """
    out = []
    with shared_directory() as shared:  # (removed on the way out with what was not mapped)
        job = (list(pairs), ship, condition, opts, shared)
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("fork"),
                                   initializer=_worker_start, initargs=(job,))
        try:
            futures = [pool.submit(_worker_analyse, i) for i in range(len(job[0]))]
            for i, fut in enumerate(futures):
                run, rec = job[0][i]
                try:
                    keep, res, msgs, dead, caught = fut.result()
                    if isinstance(keep, _RowsOnly):
                        keep.unshare()
                except Exception:  # (raises here as serially, or gives the same result)
                    out.append(_analyse_one(run, rec, ship, condition, opts))
                    continue
                reissue(caught)
                if isinstance(keep, str):  # _REPREPARE
                    keep = _Reprepare(run, rec, ship, condition, opts)
                out.append((keep, res, msgs, dead))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return out


def analyse_runs(runs_with_records: Iterable, ship: Ship, condition=None, *,
                 n_harmonics: int = DEFAULT_HARMONICS, method: str = "auto",
                 prefer_measured: bool = True, yaw_mechanism: str = "ideal",
                 symmetric: bool = False, n_wave_harmonics: int = N_WAVE_HARMONICS,
                 warn: bool = True, results: Iterable[RunResult] = (),
                 third_harmonic: str = "auto", drift_max: float | None = None,
                 rudder_max: float | None = None, yaw_rate_max: float | None = None,
                 force_offset=None, steady_order: int = 0, steady_speed_order: int = 2,
                 workers: int | None = 1) -> DerivativeTable:
    """Derivatives of a campaign from its runs and records (and summary-table rows).

    Parameters
    ----------
    runs_with_records : iterable of (run, ForceRecord)
        Runs (any object with the attributes of :class:`pmmkit.derivatives.runs.RunLike`, e.g.
        ``pmmkit.campaign.Run``) with their loaded records.
    ship : Ship
    condition : object, optional
        ``name``, ``depth`` (m or None), ``waves`` (height, length|period|omega, heading, or
        None), ``g``. None: deep calm water, condition name "".
    n_harmonics : int
        PMM harmonics fitted (>= 3).
    method : {"auto", "fourier", "time_domain"}
        PMM method; ``auto`` fits the force model to the measured motion when the record has
        motion channels, else uses the Fourier relations on the nominal motion.
    prefer_measured : bool
        Use motion channels when present.
    yaw_mechanism : {"ideal", "tangent"}
        Nominal yaw kinematics for records without motion channels.
    symmetric : bool
        Accept one-sided drift/rudder/turn data by assuming a port-starboard symmetric hull.
    n_wave_harmonics : int
        Harmonics of the wave encounter frequency fitted in waves.
    warn : bool
        Emit a PmmkitWarning for each refused (unidentifiable) term.
    results : iterable of RunResult
        Runs analysed already, e.g. the rows of summary tables
        (:func:`pmmkit.derivatives.summary_tables.table_results`); combined with the record runs of
        the same kind.
    third_harmonic : {"auto", "on", "off"}
        PMM 3rd harmonic of Y and N: ``on`` the textbook correction (linear terms corrected
        by it, cubic terms from it), ``off`` linear terms from the first harmonic alone and
        cubic terms refused, ``auto`` (default) ``on`` where the first harmonic changes with
        amplitude as the 3rd harmonic implies, else ``off`` with the reason
        (:func:`pmmkit.derivatives.pmm.third_harmonic_decision`).
    drift_max, rudder_max : float, optional
        Static fits only over the runs with |beta|, |delta| up to this, deg (default: all).
    yaw_rate_max : float, optional
        Static fits only over the runs with |r'| = L/|R| up to this (default: all).
    steady_order : int
        Highest total order of the steady-state regression of every static and
        circular-motion run (:mod:`pmmkit.derivatives.steady`, source ``steady_regression``);
        0 (default): none.
    steady_speed_order : int
        Highest power of du' in it.
    force_offset : callable, optional
        ``force_offset(prep)`` changes a prepared run's forces in place before its fits, e.g.
        to take a base model's rudder and propeller out
        (:class:`pmmkit.model_building.appendages.AppendageForces`).
    workers : int or None
        Processes that analyse the runs of a list (or tuple) of (run, record) pairs, each run
        on its own, before their combination here: 1 (default) in this process; N > 1 in N
        forked processes that see the records as this process' own memory and send back
        only the run results; None: :func:`analysis_workers` (``PMMKIT_WORKERS``, else one per
        core for campaigns large enough). The results are the same numbers whatever the
        count; where processes cannot be forked (Windows, macOS) the runs are analysed here.
        A lazy iterator of pairs is analysed here.

    Returns
    -------
    DerivativeTable
        Every kind's derivatives (``by_kind``), their total-speed twins (``total_speed``), the
        per-run results and the joint covariance (:meth:`DerivativeTable.covariance`).

    Raises
    ------
    InputError
        Bad run keys, too few whole periods, motion inconsistent with the stated amplitude or
        omega, drift angles all on one side for an odd fit, primary derivatives not identified.
    """
    if third_harmonic not in THIRD_HARMONIC_MODES:
        raise InputError(f"third_harmonic must be one of {', '.join(THIRD_HARMONIC_MODES)}, "
                         f"got {third_harmonic!r}")
    opts = dict(n_harmonics=n_harmonics, method=method, prefer_measured=prefer_measured,
                yaw_mechanism=yaw_mechanism, n_wave_harmonics=n_wave_harmonics,
                force_offset=force_offset)
    range_limits(drift_max, rudder_max, yaw_rate_max)  # checked before any run is read
    given = list(results)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise InputError(f"workers must be an integer >= 1 or None, got {workers!r}")
    each = _analyse_each(runs_with_records, ship, condition, opts, workers)
    if not each and not given:
        raise InputError("no runs to analyse")
    for _, _, msgs, _ in each:
        for msg in msgs:
            warnings.warn(msg, PmmkitWarning, stacklevel=2)
    return assemble_runs(each, given, ship, condition, opts, symmetric=symmetric, warn=warn,
                         third_harmonic=third_harmonic, drift_max=drift_max,
                         rudder_max=rudder_max, yaw_rate_max=yaw_rate_max,
                         steady_order=steady_order, steady_speed_order=steady_speed_order)


def assemble_runs(each: list, given: list, ship: Ship, condition, opts: dict, *,
                  symmetric: bool = False, warn: bool = True, third_harmonic: str = "auto",
                  drift_max: float | None = None, rudder_max: float | None = None,
                  yaw_rate_max: float | None = None, steady_order: int = 0,
                  steady_speed_order: int = 2) -> DerivativeTable:
    """The derivative table of runs analysed one by one: the cross-run combination of
    :func:`analyse_runs` (every test kind, the total-speed twins, the refusals).

    ``each`` holds what :func:`_analyse_one` returned for every record run (prepared
    yaw-with-drift run or None, run result, warnings, constant channels), ``given`` the run
    results of summary-table rows; ``opts`` the per-run options of :func:`analyse_runs`. The
    type B budget (:mod:`pmmkit.derivatives.type_b`) calls it again with one run changed.
    """
    analysed = []
    yaw_drift_preps = []
    dead: dict[str, tuple[str, ...]] = {}  # run label -> force channels found constant
    for prep, res, _, dead_channels in each:
        if prep is not None:
            yaw_drift_preps.append(prep)
        analysed.append(res)
        if dead_channels:
            dead[res.label] = dead_channels
    if any(isinstance(p, _Reprepare) for p in yaw_drift_preps):
        # the Fourier runs' samples only where a time-domain run makes a joint fit
        if any(r.kind == "yaw_drift" and r.method == "time_domain" for r in analysed):
            yaw_drift_preps = [p() if isinstance(p, _Reprepare) else p for p in yaw_drift_preps]
    labels = [r.label for r in analysed + given]
    for i, lab in enumerate(labels):
        if labels.index(lab) != i:
            raise InputError(f"run label {lab!r} is used twice (runs and table rows need unique "
                             "labels)")
    ranges = dict(drift_max=drift_max, rudder_max=rudder_max, yaw_rate_max=yaw_rate_max)
    tables = combine_results(analysed + given, symmetric=symmetric, yaw_drift_preps=yaw_drift_preps,
                             third_harmonic=third_harmonic,
                             design_speed=getattr(condition, "U", None), steady_order=steady_order,
                             steady_speed_order=steady_speed_order, **ranges)
    if dead:
        _refuse_dead_channels(tables, dead)
    name = str(getattr(condition, "name", "") or "") if condition is not None else ""
    shown = {k: v for k, v in opts.items() if k != "force_offset"}
    options = {**shown, "symmetric": symmetric, "third_harmonic": third_harmonic,
               **({"steady_order": steady_order, "steady_speed_order": steady_speed_order}
                  if steady_order else {}),
               **{k: v for k, v in ranges.items() if v is not None}}
    out = DerivativeTable.from_kinds(
        tables, ship, name, options,
        test_condition=condition if isinstance(condition, Condition) else None)
    out.total_speed = total_speed_tables(analysed + given, symmetric=symmetric,
                                         yaw_drift_preps=yaw_drift_preps,
                                         third_harmonic=third_harmonic)
    if dead:
        _refuse_dead_channels(out.total_speed, dead)
    if warn:
        for r in out.refused:
            if not r.insignificant:  # left out by the order selection: listed, not warned
                warnings.warn(str(r), PmmkitWarning, stacklevel=3)
    return out


def _refuse_dead_channels(tables: dict, dead: dict) -> None:
    """Replace every derivative of a force channel that was constant in one of its runs (a
    channel not logged: its fits are zeros with a vanishing standard error) by a Refusal."""
    for tab in tables.values():
        keep = []
        for d in tab.derivatives:
            force = parse_name(d.name).force
            culprits = [lab for lab in d.runs if force in dead.get(lab, ())]
            if not culprits:
                keep.append(d)
                continue
            tab.refused.append(Refusal(
                d.name, d.source, f"channel {force} is constant in run(s) "
                f"{', '.join(culprits)} (not logged, or a dead sensor): records with {force} "
                "measured would identify it", runs=tuple(d.runs)))
        tab.derivatives = keep


def combine_results(results: Iterable[RunResult], *, symmetric: bool = False,
                    yaw_drift_preps=None, third_harmonic: str = "auto",
                    design_speed: float | None = None, drift_max: float | None = None,
                    rudder_max: float | None = None, yaw_rate_max: float | None = None,
                    steady_order: int = 0, steady_speed_order: int = 2
                    ) -> dict[str, DerivativeTable]:
    """Group run results by test kind and estimate each kind's derivatives across its runs.

    Parameters
    ----------
    results : iterable of RunResult
        From records (:func:`analyse_run`) or summary tables, in any mix.
    symmetric : bool
        Accept one-sided drift/rudder/turn data (port-starboard symmetric hull).
    yaw_drift_preps : list of PreparedRun, optional
        The prepared yaw-with-drift records, for the joint time-domain fit; it is used only
        when every yaw-with-drift run has its record (table rows have none).
    third_harmonic : {"auto", "on", "off"}
        See :func:`analyse_runs`; yaw with drift at a single amplitude follows the pure-yaw
        decision (same drive).
    design_speed : float, optional
        The condition's speed U0, m/s, that the static fits are for; default: the most
        frequent speed of the static runs. Static runs at other speeds give speed terms only
        (:mod:`pmmkit.derivatives.static`).
    drift_max, rudder_max, yaw_rate_max : float, optional
        Ranges of the static fits (deg, deg, r').
    steady_order, steady_speed_order : int
        The steady-state regression (:func:`pmmkit.derivatives.steady.combine_steady`) of
        the static and circular-motion runs within those ranges; ``steady_order`` 0: none.

    Returns
    -------
    dict of str to DerivativeTable
        Test kind -> derivatives, in the order of :data:`pmmkit.captive.kinematics.KINDS`, then
        ``steady_regression`` when asked for.
    """
    groups: dict[str, list[RunResult]] = {k: [] for k in KINDS}
    for res in results:
        kind = res.kind
        if kind == "static_drift" and abs(res.states["d"]) > 1e-12:
            kind = "static_rudder"
            res.notes.append("static drift run with a rudder angle: analysed with the static "
                             "rudder runs")
        groups[kind].append(res)
    preps = list(yaw_drift_preps or [])
    if preps and len(preps) < len(groups["yaw_drift"]):
        if any(r.method == "time_domain" for r in groups["yaw_drift"]):
            warnings.warn("yaw_drift: summary-table rows and time-domain runs are combined by "
                          "regressing each run's coefficients across drift angles (the joint "
                          "time-domain fit needs every run's record)", PmmkitWarning,
                          stacklevel=3)
        preps = None
    out: dict[str, DerivativeTable] = {}

    def pure_yaw_info():
        tab = out.get("pure_yaw")
        return None if tab is None else tab.info.get("third_harmonic")

    th = third_harmonic
    U0, how = design_speed_of(
        [r for kind in STATIC_KINDS for r in groups[kind]], design_speed)
    st = dict(symmetric=symmetric, drift_max=drift_max, rudder_max=rudder_max,
              yaw_rate_max=yaw_rate_max, design_speed=U0, design_speed_how=how)
    combine = {"static_drift": lambda r: combine_static_drift(r, **st),
               "static_rudder": lambda r: combine_static_rudder(r, **st),
               "circular_motion": lambda r: combine_circular_motion(r, **st),
               "pure_sway": lambda r: combine_pure_sway(r, third_harmonic=th),
               "pure_yaw": lambda r: combine_pure_yaw(r, third_harmonic=th),
               "yaw_drift": lambda r: combine_yaw_drift(r, symmetric=symmetric,
                                                        preps=preps or None, third_harmonic=th,
                                                        pure_yaw=pure_yaw_info())}
    for kind in KINDS:  # pure yaw before yaw with drift, which may follow its decision
        if groups[kind]:
            out[kind] = combine[kind](groups[kind])
    steady = [r for kind in STATIC_KINDS for r in groups[kind]
              if _in_range(r, range_limits(drift_max, rudder_max, yaw_rate_max))]
    if steady_order and steady:
        out[STEADY_SOURCE] = combine_steady(steady, design_speed=U0, design_speed_how=how,
                                            order=steady_order, speed_order=steady_speed_order,
                                            symmetric=symmetric)
    return out
