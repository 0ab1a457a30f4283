"""``pmmkit analyze CAMPAIGN.toml --out DIR``: derivative tables from a campaign's records."""

from __future__ import annotations

import contextlib
import sys

from pmmkit.cli import _help
from pmmkit.cli._progress import Progress, add_output_flags, add_plot_flags, preload_plots
from pmmkit.kinds import YAW_MECHANISMS

# The stages are imported inside the command's functions: 'pmmkit --help' loads none of them.

_EXAMPLES = (
    ('pmmkit analyze campaign.toml --out deep',
     'derivatives, covariance and fit plots of one condition'),
    ('pmmkit analyze campaign.toml --out deep --no-plots --drift-max 10',
     'static fits up to 10 deg drift, no plots'),
    ('pmmkit analyze campaign.toml --out deep --steady-order 3',
     'one polynomial of the whole ship over the static runs'),
)

__all__ = ["register", "compact_summary"]

# a note the table marks in a column instead of repeating it
_NOT_SIGNIFICANT = "95 % CI spans zero: not significant"


def _harmonics(text: str) -> int:
    """--harmonics: an integer from 3 to 50."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 3 <= n <= 50:
        raise argparse.ArgumentTypeError(f"must be from 3 to 50, got {n}")
    return n


def _workers(text: str) -> int:
    """--workers: an integer >= 1."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {n}")
    return n


def register(subparsers) -> None:
    """Add the ``analyze`` sub-command."""
    p = subparsers.add_parser(
        "analyze", aliases=["analyse"],
        help="derivatives with uncertainty from a campaign's force records",
        description="Read every run of a campaign (static drift, pure sway, pure yaw, yaw with "
                    "drift, static rudder, circular motion) and summary tables ([[tables]]: "
                    "run means of static tests, harmonic coefficients of PMM runs), fit "
                    "harmonics over whole PMM periods or the steady means of static runs, and "
                    "estimate the hydrodynamic derivatives in the SNAME L^2 prime system "
                    "(carriage speed U for PMM) with 95 % confidence intervals. Writes "
                    "DIR/derivatives.csv (columns name, value, std_error, ci_low, ci_high, "
                    "source, runs, condition; one row per name and "
                    "test kind), derivatives.json (the same with ship, condition, per-run fits "
                    "and provenance), derivatives.md, derivatives.tex, covariance.csv (the "
                    "joint covariance of the estimates; with an [uncertainty] table also "
                    "covariance_combined.csv, statistical and bias) and DIR/plots/ (fits); "
                    "with --xlsx also DIR/derivatives.xlsx. Records and summary tables may be "
                    "sheets of .xlsx, .xls or .ods workbooks (the 'sheet' key of a run or "
                    "table). Nothing is written if anything fails. Options override the "
                    "campaign's [analysis] table. 'pmmkit analyse' is the same command.",
        epilog=_help.epilog(_EXAMPLES),
        formatter_class=_help.Formatter)
    p.add_argument("campaign", help="campaign TOML file")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (created; replaced only if pmmkit wrote it)")
    p.add_argument("--harmonics", type=_harmonics, metavar="N",
                   help="PMM harmonics fitted (3 to 50; default 4, which separates Xvvvv)")
    p.add_argument("--method", choices=("auto", "fourier", "time_domain"),
                   help="PMM method: auto (default) fits the force model to measured motion "
                        "when the records have motion channels, else Fourier relations")
    p.add_argument("--nominal-motion", action="store_true",
                   help="ignore motion channels; use the nominal drive motion")
    p.add_argument("--yaw-mechanism", choices=YAW_MECHANISMS,
                   help="nominal yaw kinematics of records without motion channels and of "
                        "harmonics tables: ideal sinusoid (default) or the real mechanism "
                        "psi = atan(dy0/dt / U)")
    p.add_argument("--third-harmonic", choices=("auto", "on", "off"),
                   help="PMM 3rd harmonic of Y and N: on = textbook correction (linear terms "
                        "corrected by it, cubic terms from it), off = linear terms from the "
                        "first harmonic alone and no cubic terms, auto (default) = on where "
                        "the first harmonic changes with amplitude as the 3rd harmonic "
                        "implies, else off with the reason")
    p.add_argument("--symmetric", action="store_true",
                   help="accept one-sided drift/rudder data by assuming a port-starboard "
                        "symmetric hull")
    p.add_argument("--drift-max", type=_positive, metavar="DEG",
                   help="static fits only over the runs with |drift| <= DEG (default: all; "
                        "the slope over |drift| <= 10 deg is reported beside a wider fit)")
    p.add_argument("--rudder-max", type=_positive, metavar="DEG",
                   help="static fits only over the runs with |rudder| <= DEG (default: all)")
    p.add_argument("--yaw-rate-max", type=_positive, metavar="R",
                   help="static fits only over the circular-motion runs with |r'| = L/|R| <= R "
                        "(default: all)")
    p.add_argument("--steady-order", type=int, choices=range(0, 6), metavar="K",
                   help="also fit every static and circular-motion run (all speeds) jointly: "
                        "one polynomial of the whole ship of total order K (1-5; 0 = none, "
                        "default) in du', v', r', delta, the whole-ship model's input "
                        "(docs/model_building.md)")
    p.add_argument("--steady-speed-order", type=int, choices=range(0, 4), metavar="J",
                   help="highest power of du' in it (0-3, default 2)")
    p.add_argument("--workers", type=_workers, metavar="N",
                   help="processes that analyse the runs (1: this one only); default: "
                        "PMMKIT_WORKERS, else one per idle core when the campaign has enough "
                        "PMM runs with measured motion (the same numbers either way)")
    p.add_argument("--xlsx", action="store_true",
                   help="also write DIR/derivatives.xlsx: one sheet per table (derivatives, "
                        "covariance, covariance_combined when there is a bias budget), a "
                        "header row, numbers as numbers, the same numbers as the csv files")
    add_plot_flags(p)
    add_output_flags(p)
    p.set_defaults(func=_run)


def write_xlsx(directory) -> None:
    """DIR/derivatives.xlsx from the csv files of a results directory (--xlsx)."""
    from pmmkit.io.workbook import write_csv_workbook

    d = directory
    write_csv_workbook(d / "derivatives.xlsx", {
        "derivatives": d / "derivatives.csv", "covariance": d / "covariance.csv",
        "covariance_combined": d / "covariance_combined.csv"})


def _positive(text: str) -> float:
    import argparse
    import math

    try:
        val = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(val) and val > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return val


def _run(args) -> int:
    # deferred (as in every command): 'pmmkit --help' must not pay for the analysis' imports
    import threading

    from pmmkit._progress import STEP_COSTS
    from pmmkit._provenance import run_info
    from pmmkit.campaign import load_campaign
    from pmmkit.derivatives.driver import analyse_campaign, campaign_inputs
    from pmmkit.outputs import atomic_directory

    campaign = load_campaign(args.campaign)
    # the inputs' digests for derivatives.json (SHA-256, ~1.5 GB/s) on a thread while the
    # records are read and analysed (hashlib lets go of the GIL), not after them: 0.4-0.5 s
    # of a 600 MB campaign off the wait. A daemon thread: an input error exits at once.
    digests: dict = {}

    def digest_inputs():
        try:
            digests["run_info"] = run_info(campaign_inputs(campaign), base=campaign.base_dir)
        except Exception:  # (made again when written, where an error is reported)  # noqa: BLE001
            pass

    hashing = threading.Thread(target=digest_inputs, name="pmmkit-digests", daemon=True)
    hashing.start()
    overrides = {"harmonics": args.harmonics, "method": args.method,
                 "prefer_measured": False if args.nominal_motion else None,
                 "yaw_mechanism": args.yaw_mechanism, "third_harmonic": args.third_harmonic,
                 "symmetric": True if args.symmetric else None,
                 "drift_max": args.drift_max, "rudder_max": args.rudder_max,
                 "yaw_rate_max": args.yaw_rate_max, "steady_order": args.steady_order,
                 "steady_speed_order": args.steady_speed_order}

    pmm = sum(r.is_periodic for r in campaign.runs)
    kinds = len({r.kind for r in campaign.runs if not r.is_periodic})
    cost = (STEP_COSTS["run"] * (len(campaign.runs) + len(campaign.tables))
            + (0 if args.no_plots else STEP_COSTS["plot"] * (pmm + kinds)))
    preload = None if args.no_plots else preload_plots()
    with Progress(cost, "analyse", quiet=args.quiet, verbose=args.verbose) as progress:
        analysis = analyse_campaign(campaign, overrides=overrides, workers=args.workers,
                                    progress=lambda lab: progress(f"loaded {lab}",
                                                                  STEP_COSTS["run"]))
        hashing.join()
        # (empty if the thread failed: then made when written, as a library call makes it)
        analysis.run_info = digests.get("run_info", {})
        with atomic_directory(args.out) as tmp:
            if args.verbose:
                print("pmmkit: writing derivative tables and plots", file=sys.stderr, flush=True)
            jobs = None
            if not args.no_plots:
                preload.join()
                from pmmkit.reporting.fit_plots import add_analysis_plots
                from pmmkit.reporting.render import PlotJobs

                # the plots drawn on every core (fit_plots.plot_analysis), started before the
                # tables are written so that those are written meanwhile
                jobs = PlotJobs(dpi=args.dpi, svg=args.svg, progress=progress)
                add_analysis_plots(jobs, analysis, tmp / "plots")
            with contextlib.nullcontext() if jobs is None else jobs.drawing():
                analysis.write(tmp)
                if args.xlsx:
                    write_xlsx(tmp)
    if not args.quiet:
        print(compact_summary(analysis.results))
    print(f"derivatives written to {args.out}")
    return 0


def compact_summary(results) -> str:
    """The derivative table for a terminal: one line per estimate, each run set named once.

    Columns: name, source, value, standard error, 95 % CI, the run set (a key such as ``[1]``
    listed below the table with its runs); a ``*`` marks an estimate whose 95 % CI contains
    zero. Notes shared by several estimates are printed once with the names they concern;
    then the terms the data could not identify.
    """
    sets: dict[tuple, int] = {}
    rows = []
    for d in results.derivatives:
        key = sets.setdefault(tuple(d.runs), len(sets) + 1)
        lo, hi = d.conf_int()
        flag = "*" if _NOT_SIGNIFICANT in d.notes or lo <= 0.0 <= hi else ""
        rows.append((d.name, d.source, f"{d.value:.5g}{flag}", f"{d.std_error:.2g}",
                     f"{lo:.5g} .. {hi:.5g}", f"[{key}]"))
    title = "Hydrodynamic derivatives (SNAME L^2 prime)" + (
        f", condition: {results.condition}" if results.condition else "")
    head = ("name", "source", "value", "std err", "95 % CI", "runs")
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(head)]
    right = (False, False, True, True, False, False)

    def line(cells):
        return "  ".join(c.rjust(w) if r else c.ljust(w)
                         for c, w, r in zip(cells, widths, right)).rstrip()

    lines = [title, "=" * len(title), line(head)] + [line(r) for r in rows]
    lines.append("* 95 % confidence interval contains zero (not significant)")
    lines += ["", "Run sets:"]
    for runs, key in sets.items():
        lines.append(f"  [{key}] " + (", ".join(runs) if runs else "-")
                     + (f" ({len(runs)} runs)" if len(runs) > 2 else ""))
    notes: dict[str, dict[str, list[str]]] = {}
    for d in results.derivatives:
        for n in dict.fromkeys(d.notes):
            if n != _NOT_SIGNIFICANT:
                notes.setdefault(n, {}).setdefault(d.source, []).append(d.name)
    if notes:
        lines += ["", "Notes:"]
        lines += ["  " + "; ".join(f"{', '.join(names)} ({src})" for src, names in by.items())
                  + f": {n}" for n, by in notes.items()]
    from pmmkit.derivatives.results import refusal_lines

    lines += refusal_lines(results.refused)
    lines += budget_lines(results)
    return "\n".join(lines)


def budget_lines(results) -> list[str]:
    """The uncertainty budget for a terminal: per derivative the statistical (u_A), bias (u_B)
    and combined (u_c) standard uncertainty, the combined 95 % interval and the largest bias
    source; without an [uncertainty] table the sentence that the intervals are statistical
    only."""
    from pmmkit.campaign.uncertainty_table import STATISTICAL_ONLY

    doc = results.budget_dict()
    if doc is None:
        return ["", f"Uncertainty: {STATISTICAL_ONLY}."]
    rows = [(r["name"], r["source"], _g(r.get("u_A")), _g(r.get("u_B_total")),
             _g(r.get("u_c")), f"{_g(r.get('ci_low'), 5)} .. {_g(r.get('ci_high'), 5)}",
             r.get("largest_b_source") or "-")
            for r in doc["derivatives"] if not r["source"].endswith(" (total speed)")]
    head = ("name", "source", "u_A", "u_B", "u_c", "95 % (combined)", "largest bias")
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(head)]
    lines = ["", "Uncertainty budget: statistical (u_A), bias (u_B, the [uncertainty] table) and "
             "combined (u_c); derivatives.md and derivatives.json have it by source"]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()
              for r in [head] + rows]
    return lines


def _g(x, digits: int = 2) -> str:
    return "-" if x is None else f"{x:.{digits}g}"
