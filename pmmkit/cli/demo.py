"""``pmmkit demo``: the whole pipeline on the bundled synthetic S175 campaigns."""

from __future__ import annotations

import json
import math

from pmmkit.cli import _help
from pmmkit.cli._progress import Progress, add_output_flags, add_plot_flags, preload_plots

# The stages are imported inside the command's functions: 'pmmkit --help' loads none of them.

_EXAMPLES = (
    ('pmmkit demo',
     'the whole pipeline on the bundled S175 campaigns, into pmmkit-demo/'),
    ('pmmkit demo --no-plots --out d',
     'without plots (a few seconds)'),
)

__all__ = ["register", "DEMO_CONDITIONS", "DEMO_RUDDER", "demo_manoeuvres", "recovery_table"]

DEMO_CONDITIONS = ("s175_deep_calm", "s175_shallow_calm", "s175_shallow_waves")
#: The demo's manoeuvres stay inside the 10 deg the S175 base model's rudder data cover (Son &
#: Nomoto's rudder model, linearised at the self-propulsion inflow): a 10 deg turning circle,
#: the 10/10 and 5/5 zig-zags. The IMO batch still runs its 35 deg turns and 20/20 zig-zags;
#: their criteria read "pass (extrapolated rudder)" or "exceeds the limit (extrapolated rudder)"
#: (pmmkit.simulation.imo.verdict).
DEMO_RUDDER = 10.0


def register(subparsers) -> None:
    """Add the ``demo`` sub-command."""
    p = subparsers.add_parser(
        "demo", help="run the whole pipeline on the bundled S175 campaigns",
        description="Analyse the three bundled synthetic S175 campaigns (model 1:36; deep calm "
                    "water, shallow calm water h/T = 1.5, shallow water in head waves "
                    "lambda = L), compare their derivatives, put each derivative set on the "
                    "Son & Nomoto S175 base model (rudder, propeller), simulate the 10 deg "
                    "turning circle and the 10/10 and 5/5 zig-zags per condition (inside the "
                    "10 deg its rudder data cover), check the IMO criteria, and write tables, "
                    "plots and one HTML report. The campaigns "
                    "were generated from known derivatives (datasets/campaigns/"
                    "generate_s175.py), so the demo also prints how well they are recovered.",
        epilog=_help.epilog(_EXAMPLES),
        formatter_class=_help.Formatter)
    p.add_argument("--out", default="pmmkit-demo", metavar="DIR",
                   help="output directory (default %(default)s; replaced only if pmmkit wrote it)")
    add_plot_flags(p)
    add_output_flags(p)
    p.set_defaults(func=_run)


def demo_manoeuvres():
    """The demo's manoeuvres (:data:`DEMO_RUDDER`): ManoeuvreSpec of pmmkit.study."""
    from pmmkit.study import ManoeuvreSpec

    return (ManoeuvreSpec("turning", DEMO_RUDDER), ManoeuvreSpec("zigzag", 10.0, 10.0),
            ManoeuvreSpec("zigzag", 5.0, 5.0))


def recovery_table(study) -> list[dict]:
    """Per condition: derivatives recovered vs the truth the demo records were made from."""
    from pmmkit.datasets import dataset_path

    rows = []
    for name, key in zip(study.names, study.keys):
        c = study.items[name]
        truth_file = c.path.parent / "truth.json"
        if not truth_file.exists():
            truth_file = dataset_path("campaigns", key, "truth.json")
        doc = json.loads(truth_file.read_text(encoding="utf-8"))
        truth = dict(doc["derivatives"])
        # in waves the measured X0 holds the mean added resistance as well
        truth["X0"] = truth.get("X0", 0.0) + doc.get("mean_wave_loads_prime", {}).get("X", 0.0)
        f = study.analyses[name].results.to_frame()
        f = f[f["name"].isin(list(truth))]
        err = (f["value"] / f["name"].map(truth) - 1.0).abs() * 100.0
        inside = (f["ci_low"] <= f["name"].map(truth)) & (f["name"].map(truth) <= f["ci_high"])
        lin = f["name"].isin(["Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot", "Nrdot"])
        rows.append({"condition": name, "estimates": int(len(f)),
                     "linear max error %": float(err[lin].max()) if lin.any() else math.nan,
                     "median error %": float(err.median()),
                     "truth inside 95 % CI": f"{int(inside.sum())}/{len(f)}"})
    return rows


#: What the waves condition of the demo is and is not (said in the output and the report).
WAVES_NOTE = (
    "In waves the demo follows the S175 study: the derivatives were measured in regular head "
    "waves (lambda = L) and the turn is simulated with them, so the wave effect is that of "
    "head seas, held while the ship turns through every heading. Manoeuvring with the mean "
    "wave loads by heading, wavelength and speed on a calm-water model is 'pmmkit simulate "
    "MODEL --waves H=..,T=..,from=..' (docs/wave_loads.md); the hull methods there are for "
    "deep water, not for h/T = 1.5.")


def seed_note(study) -> str:
    """The paragraph on the S175 paper's Table 5: where its numbers and the demo's differ and
    why, with the arithmetic from its own Table 4 (:func:`pmmkit.cases.s175.table5_explanation`)
    and the demo's own ratio of the tactical diameters (shallow waves / shallow calm)."""
    from pmmkit.cases.s175 import table5_explanation

    ind = study.compare_indices()
    key = f"turning_{DEMO_RUDDER:g}_starboard: tactical_diameter_L"
    calm, waves = study.names[1], study.names[2]
    ratio = float(ind.loc[key, waves] / ind.loc[key, calm]) if key in ind.index else None
    return "\n".join(table5_explanation(
        ratio, f"the tactical diameter of the demo's {DEMO_RUDDER:g} deg turn"))


def _run(args) -> int:
    import warnings

    from pmmkit.cli.inspect import format_table
    from pmmkit.datasets import dataset_path
    from pmmkit.errors import PmmkitWarning
    from pmmkit.study import Study

    campaigns = [dataset_path("campaigns", c, "campaign.toml") for c in DEMO_CONDITIONS]
    study = Study(campaigns, base="s175", manoeuvres=demo_manoeuvres(),
                  title="pmmkit demo: S175 in deep, shallow and shallow-wave conditions")
    cost = study.progress_total(plots=not args.no_plots)
    preload = None if args.no_plots else preload_plots()
    with Progress(cost, "demo", quiet=args.quiet, verbose=args.verbose) as progress:
        study.analyse(progress)
        study.simulate(progress)
        if preload is not None:
            preload.join()
        with warnings.catch_warnings():  # (the seed model's own rudder-range warnings)
            warnings.simplefilter("ignore", PmmkitWarning)
            study.notes = [seed_note(study), WAVES_NOTE]
            rec = recovery_table(study)
            if rec:
                cols = list(rec[0])
                study.tables = [{"title": "Recovery of the known derivatives the demo records "
                                          "were generated from", "columns": cols,
                                 "rows": [[r[c] for c in cols] for r in rec]}]
        out = study.write(args.out, plots=not args.no_plots, progress=progress, dpi=args.dpi,
                          svg=args.svg)
    if not args.quiet:
        cmp = study.compare()
        lin = cmp[cmp["name"].isin(["Yv", "Nv", "Yr", "Nr"]) & cmp["source"].isin(
            ["static_drift", "pure_yaw"])]
        cols = ["name", "source"] + study.names
        print("Linear derivatives (SNAME L^2 prime) per condition:")
        print(format_table(lin[cols].to_dict(orient="records"), cols))
        print()
        print("Recovery of the known derivatives the demo records were generated from:")
        rows = recovery_table(study)  # (the report has it too: study.tables)
        print(format_table(rows, list(rows[0])))
        print()
        ind = study.compare_indices()
        keys = [k for k in ind.index if k.endswith(("advance_L", "tactical_diameter_L",
                                                     "overshoot_1_deg", "overshoot_2_deg"))]
        sp = next(iter(study.models.values())).operation
        print(f"Manoeuvres (S175 base model, full scale, U0 = {sp.U0:.3g} m/s: the tests' "
              f"Froude number {sp.tested.Fn:.3f}, 1 m/s at 1:36):")
        shown = ind.loc[keys, study.names].reset_index()
        print(format_table(shown.to_dict(orient="records"), list(shown.columns)))
        print()
        print("The S175 paper (seed) against pmmkit:")
        print(study.notes[0])
        print()
        print(WAVES_NOTE)
        print()
    print(f"report: {(out / 'report.html').resolve()}")
    return 0
