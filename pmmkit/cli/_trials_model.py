"""``pmmkit trials TRIALS.toml --model MODEL [--samples N] --out DIR``: the model against the
trials (``docs/trials.md``, "The model against the trials").

The model is read as ``pmmkit simulate`` reads it (:func:`pmmkit.cli.simulate._load`: a
bundled ship, a model file, or a derivative table on ``--base`` with the model-building
options); every trial is run on it from its own approach speed with its measured rudder
(:func:`pmmkit.trials.model.run_on_model`), and written next to the trials' own files:
``model_vs_trials.csv`` / ``.json`` / ``.md`` (the deviation tables), ``model/<label>.csv``
(the model's runs at the trials' scale) and the overlays in ``plots/``.

With ``--wave-loads SOURCE`` (``--wave-method``, ``--propulsion``: the flags of ``pmmkit
simulate``, :func:`pmmkit.cli.simulate.add_wave_load_flags`, read by the same
:func:`pmmkit.cli.simulate._wave_coefficients`) a trial in waves runs on the model in its own
sea (:func:`pmmkit.trials.model.model_sea`); without it, in calm water, flagged.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from dataclasses import dataclass, field

from pmmkit.errors import InputError, PmmkitWarning

# The stages are imported inside the functions: 'pmmkit --help' loads none of them.

__all__ = ["add_model_flags", "check_flags", "compare", "write", "summary", "Comparison"]

#: The indices of the Markdown and report tables per kind, as the seeds tabulate them (every
#: index is in model_vs_trials.csv and .json).
TABLE_INDICES = {
    "turning": ("advance_L", "tactical_diameter_L", "transfer_L", "steady_diameter_L",
                "time_90_prime", "time_180_prime", "time_360_prime", "speed_ratio",
                "steady_r_prime", "steady_drift_deg", "max_drift_deg"),
    "zigzag": tuple(f"{q}_{k}{u}" for k in (1, 2, 3) for q, u in (
        ("overshoot", "_deg"), ("time_overshoot", "_prime"), ("max_drift", "_deg"),
        ("max_r_prime", ""))),
    "pullout": ("r_prime_release", "residual_r_prime"),
    "spiral": ("loop_width_deg",),
}
#: Words, symbol and unit of an index in a table (the seeds' "Advance, AD/L, -").
LABELS = {
    "advance_L": "Advance, AD/L, -", "tactical_diameter_L": "Tactical diameter, TD/L, -",
    "transfer_L": "Transfer, TR/L, -", "steady_diameter_L": "Steady diameter, D/L, -",
    "time_90_prime": "T90 U0/L, -", "time_180_prime": "T180 U0/L, -",
    "time_360_prime": "T360 U0/L, -", "speed_ratio": "Speed ratio, U_s/U0, -",
    "steady_r_prime": "Steady yaw rate, r'_s, -", "steady_drift_deg": "Steady drift, beta_s, deg",
    "max_drift_deg": "Largest drift, beta_max, deg",
    "r_prime_release": "Yaw rate at the release, r', -",
    "residual_r_prime": "Residual yaw rate, r'_res, -",
    "loop_width_deg": "Loop width, deg",
}
_ORD = {1: "1st", 2: "2nd", 3: "3rd"}
for _k in (1, 2, 3):
    LABELS.update({f"overshoot_{_k}_deg": f"{_ORD[_k]} overshoot angle, deg",
                   f"time_overshoot_{_k}_prime": f"{_ORD[_k]} overshoot time t U0/L, -",
                   f"max_drift_{_k}_deg": f"{_ORD[_k]} swing beta_max, deg",
                   f"max_r_prime_{_k}": f"{_ORD[_k]} swing r'_max, -"})
#: What the rudder of a model run is, in words (the JSON, the Markdown, the report).
RUDDER_RULE = ("the trial's measured rudder reduced to its movements (the held angles and, for "
               "each movement, the instant it began and the instant it reached the new angle, "
               "read from the raw rudder channel as the execute is): each run as an order at "
               "its own measured rate, so the model's rudder repeats the trial's ramps and "
               "timing (the trial's steering gear, not the model's rudder rate) without the "
               "channel's noise; a zig-zag's reversals come when the trial's did, not when the "
               "model's heading reaches the switching heading")
E_RULE = "E% = (model - trial) / trial x 100"


def add_model_flags(p) -> None:
    """The options of the model comparison (``--model``, ``--base`` and the model-building
    options of ``pmmkit simulate``, ``--samples``, ``--seed``, ``--no-checks``)."""
    g = p.add_argument_group(
        "the model against the trials",
        "run every trial on a manoeuvring model from the trial's approach speed with its "
        "measured rudder, and tabulate the deviation of every index (docs/trials.md)")
    g.add_argument("--model", metavar="MODEL",
                   help="bundled ship name (kvlcc2, kvlcc2-model, mariner, s175), model file "
                        "(.json) or, with --base, a derivative table (.csv or a 'pmmkit "
                        "analyze' directory), as 'pmmkit simulate' takes it")
    g.add_argument("--base", metavar="NAME|FILE",
                   help="with a derivative table MODEL: the base model of the model-building "
                        "step ('pmmkit model')")
    from pmmkit.cli.model import add_build_flags
    add_build_flags(g)
    g.add_argument("--samples", type=int, metavar="N",
                   help="Monte Carlo: every trial also run for N draws of the model's "
                        "estimates from their joint covariance (a derivative table on --base, "
                        "or a model file written by 'pmmkit model'); the 95 %% interval of "
                        "every index and whether the trial lies inside it")
    g.add_argument("--seed", type=int, metavar="S",
                   help="seed of the Monte Carlo draws (default: fresh; stated in the output)")
    g.add_argument("--no-checks", action="store_true",
                   help="skip the checks of the model before it runs (as 'pmmkit simulate')")
    w = p.add_argument_group(
        "the model in the trials' seas",
        "with --wave-loads SOURCE a trial in waves (waves = ... in the trials file) is run in "
        "its own sea: Froude-scaled to the model, turned into the model's axes by the trial's "
        "approach heading, the mean wave loads of SOURCE evaluated at every step at the "
        "encounter angle and speed of the moment, as 'pmmkit simulate --waves' runs them "
        "(docs/trials.md); without it such a trial runs in calm water and is flagged")
    from pmmkit.cli.simulate import add_wave_load_flags
    add_wave_load_flags(w, default_hull=False)


def check_flags(args) -> None:
    """The model options go with --model; --seed with --samples; --wave-method and
    --propulsion with --wave-loads (whose defaults, hull and rps, are then set)."""
    if args.model is None:
        given = [f for f, v in (("--base", args.base), ("--samples", args.samples),
                                ("--seed", args.seed), ("--wave-loads", args.wave_loads),
                                ("--wave-method", args.wave_method),
                                ("--propulsion", args.propulsion)) if v is not None]
        if given:
            raise InputError(f"{', '.join(given)} go with --model MODEL (the model against the "
                             "trials)")
        return
    if args.wave_loads is None:
        given = [f for f, v in (("--wave-method", args.wave_method),
                                ("--propulsion", args.propulsion)) if v is not None]
        if given:
            raise InputError(f"{' and '.join(given)} go with --wave-loads SOURCE (the model in "
                             "the trials' seas)")
    else:
        args.wave_method = args.wave_method or "hull"
        args.propulsion = args.propulsion or "rps"
    if args.samples is None and args.seed is not None:
        raise InputError("--seed goes with --samples N (the Monte Carlo)")
    if args.samples is not None:
        from pmmkit.uncertainty import check_samples
        check_samples(args.samples, args.seed)


@dataclass
class Comparison:
    """Everything the model comparison writes and prints."""

    model: object
    spec: str
    scaling: object
    runs: list
    conditions: list
    groups: list
    monte_carlo: dict | None
    notes: list = field(default_factory=list)
    checks: dict | None = None
    waves: dict | None = None


def _load(args):
    """The model and, for a Monte Carlo, the build with its estimates (None when the model
    has none: said, not refused)."""
    from pmmkit.cli.simulate import _is_table, _load as load_as_simulate

    model, build = load_as_simulate(argparse.Namespace(**{**vars(args), "samples": None}))
    notes = []
    if args.samples is not None and build is None and not _is_table(args.model):
        from pmmkit.model_building.result import ModelBuild
        read = ModelBuild.from_model_file(args.model)
        if read.estimates is not None:
            build = read
    if args.samples is not None and build is None:
        notes.append(f"no Monte Carlo: {args.model} is a model whose coefficients carry no "
                     "uncertainty (a bundled ship, or a model file without "
                     "provenance.estimates); a derivative table on --base, or a model file "
                     "written from one by 'pmmkit model', has its estimates and covariance")
    return model, build, notes


def compare(args, tf, results) -> Comparison:
    """Run the trials on the model (everything that can fail, before anything is written)."""
    import dataclasses

    from pmmkit.trials.model import conditions, group_rows, run_on_model, scaling

    verbose = getattr(args, "verbose", False)
    if verbose:
        print(f"pmmkit: loading the model {args.model}", file=sys.stderr)
    model, build, notes = _load(args)
    if args.force_speed and model.operation.tested is not None:
        model.operation = dataclasses.replace(model.operation,
                                              tested=model.operation.tested.with_forced())
    checks = None
    if not args.no_checks:
        from pmmkit.models.checks import check_model
        found = check_model(model)
        found.raise_for_errors("--no-checks runs it anyway")
        checks = found.to_dict()
        for f in found.warnings:
            warnings.warn(f"model check: {f.message}", PmmkitWarning, stacklevel=1)
    sc = scaling(model, tf.ship, file=tf.path)
    coefficients_w = waves = None
    if args.wave_loads is not None:
        coefficients_w, waves = _wave_loads(args, model, tf, results)
    conds, refusals = conditions(results, model, sc, propulsion=args.propulsion, file=tf.path,
                                 wave_source=None if waves is None else args.wave_loads)
    cov = model.operation.tested
    if refusals and not (cov is not None and cov.forced):
        raise InputError("; ".join(refusals) + " (--force-speed runs it anyway)",
                         file=tf.path)
    for res, c in zip(results, conds):
        for flag in c["flags"]:
            warnings.warn(f"{res.spec.label}: {flag}", PmmkitWarning, stacklevel=1)
    coefficients = mc = None
    if build is not None and args.samples is not None:
        from pmmkit.uncertainty import SCOPE_NOTE, draw_coefficients
        coefficients, plan, _ = draw_coefficients(build, args.samples, args.seed)
        mc = {"samples": args.samples, "seed": args.seed, "draws": plan.to_dict(),
              "notes": [SCOPE_NOTE, "the 95 % interval is that of the model's runs of each "
                        "trial over the draws (2.5 and 97.5 % quantiles of the draws that did "
                        "not diverge); the trial's own reading error is not in it: an index "
                        "read less certainly from the record than the model's spread (a "
                        "swing's largest yaw rate and drift, rounded by the low-pass at a "
                        "reversal) can fall outside it for the right model"]}
    if verbose:
        n = "" if mc is None else f" x {args.samples + 1} coefficient sets"
        print(f"pmmkit: running {len(results)} trial(s){n} on {model.name}", file=sys.stderr)
    runs, _ = run_on_model(model, results, tf.ship, coefficients=coefficients,
                           wave_loads=coefficients_w, propulsion=args.propulsion, file=tf.path)
    if sc.note:
        notes.append(sc.note)
    return Comparison(model=model, spec=str(args.model), scaling=sc, runs=runs,
                      conditions=conds, groups=group_rows(runs), monte_carlo=mc, notes=notes,
                      checks=checks, waves=waves)


#: How a trial's sea becomes the model's, in words (the JSON, the Markdown).
SEA_RULE = ("a trial in waves is run in its own sea: Froude-scaled to the model (heights, "
            "depth and wavelengths x lambda, periods x sqrt(lambda)), its direction turned "
            "into the model's axes (x along the trial's approach heading: a 'from' in the "
            "record's axes less the approach heading, so a sea from dead ahead of the approach "
            "is head seas for the model; 'heading', the encounter angle at the approach, as "
            "given), the mean wave loads evaluated at every step at the encounter angle and "
            "speed of the moment (pmmkit.models.wave_loads, as 'pmmkit simulate --waves'); "
            "the wave-frequency motion is not modelled, the trial's is filtered out of its "
            "record")


def _wave_loads(args, model, tf, results):
    """The coefficients of --wave-loads (as 'pmmkit simulate' reads them) and what the JSON
    says of them; refused when no trial is in waves."""
    from pmmkit.cli.simulate import _wave_coefficients

    if not any(r.spec.waves is not None for r in results):
        raise InputError(f"--wave-loads {args.wave_loads}: no trial of {tf.path.name} is in "
                         "waves (give waves = \"H=...,T=...,from=...\" in [condition] or a "
                         "trial), so there is no sea to run the model in", file=tf.path)
    W = _wave_coefficients(args, model)
    return W, {"wave_loads": str(args.wave_loads), "method": args.wave_method,
               "propulsion": args.propulsion, "source": W.source,
               "coefficients": W.describe(), "notes": list(W.notes), "rule": SEA_RULE}


# -- writing ---------------------------------------------------------------------------------
_COLUMNS = ("row", "label", "kind", "side", "index", "unit", "trial", "trial_std", "trial_n",
            "model", "difference", "E_percent", "mc_q2.5", "mc_median", "mc_q97.5", "mc_n",
            "trial_inside", "model_missing")


def _cell(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    return repr(float(x)) if isinstance(x, float) else str(x)


def _tables(comp: Comparison):
    """(row kind, name, kind, side, rows) of every trial and group."""
    out = []
    for mt in comp.runs:
        from pmmkit.trials.model import deviation_rows
        r = mt.result
        out.append(("trial", r.spec.label, r.spec.kind, r.group_key[3], deviation_rows(mt), mt))
    for g, rows in comp.groups:
        out.append(("group", g.name, g.key[0], g.key[3], rows, g))
    return out


def write(tmp, comp: Comparison, tf, args) -> None:
    """Write the comparison into the output directory being made (``tmp``)."""
    import csv
    import json

    from pmmkit._json import json_ready

    tables = _tables(comp)
    with open(tmp / "model_vs_trials.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(_COLUMNS)
        for row, name, kind, side, rows, _ in tables:
            for r in rows:
                w.writerow([row, name, kind, side] + [_cell(r.get(c)) for c in _COLUMNS[4:]])
    doc = json_ready(_document(comp, tf, tables, args))
    (tmp / "model_vs_trials.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n",
                                              encoding="utf-8")
    (tmp / "model_vs_trials.md").write_text(_markdown(comp, tf, tables), encoding="utf-8")
    (tmp / "model").mkdir()
    for mt in comp.runs:
        if mt.record is not None:
            _write_run(tmp / "model" / f"{_stem(mt.result.spec.label)}.csv", mt, comp)
    if not args.no_plots:
        _plots(tmp / "plots", comp, tf, args)


def _stem(label: str) -> str:
    from pmmkit.outputs import safe_filename

    return safe_filename(label)


def _write_run(path, mt, comp) -> None:
    import numpy as np

    rec = mt.record
    data = np.column_stack([rec.t, rec.x, rec.y, rec.psi, rec.u, rec.v, rec.r, rec.delta,
                            rec.U, rec.drift])
    head = (f"the model {comp.model.name!r} run of trial {mt.result.spec.label!r} "
            f"({mt.result.spec.kind}): from its approach speed U0 = {rec.U0:.6g} m/s with its "
            "rudder movements\nat the trials' scale, SI, pmmkit axes (docs/conventions.md); t "
            "from the execute, origin at midship at the execute, x along the approach heading\n"
            "t_s,x_m,y_m,psi_rad,u_m_s,v_m_s,r_rad_s,delta_rad,U_m_s,drift_rad")
    np.savetxt(path, data, delimiter=",", fmt="%.9g", header=head, comments="# ")


def _document(comp: Comparison, tf, tables, args) -> dict:
    m = comp.model
    conds = iter(comp.conditions)  # one per trial, in the trials' order
    trials = []
    for row, name, kind, side, rows, mt in tables:
        if row != "trial":
            continue
        cond = next(conds)
        o = mt.orders
        trials.append({
            "label": name, "kind": kind, "side": side, "file": str(mt.result.spec.file),
            "condition": cond,
            "rudder_orders": [{"t_s": float(t), "to_deg": float(a), "rate_deg_s": float(r)}
                              for t, a, r in zip(o["times"], o["orders_deg"],
                                                 o["rates_deg_s"])],
            "rudder_start_deg": o["start_deg"],
            "run": None if mt.record is None else f"model/{_stem(name)}.csv",
            "plots": [] if args.no_plots or mt.record is None else
            [f"plots/{_stem(name)}_vs_model_{w}.png"
             for w in (("track", "history") if mt.result.record.has_positions
                       else ("history",))],
            "rows": rows, "model_missing": mt.missing, "notes": mt.notes})
    groups = [{"name": name, "kind": kind, "side": side, "labels": obj.labels, "rows": rows}
              for row, name, kind, side, rows, obj in tables if row == "group"]
    return {"model": {"spec": comp.spec, "name": m.name, "kind": m.kind, "L_m": m.ship.L,
                      "U0_m_s": m.operation.U0,
                      "rudder_rate_deg_s": math.degrees(m.operation.rudder_rate),
                      "rudder_limit_deg": math.degrees(m.operation.rudder_limit),
                      "tested": (None if m.operation.tested is None
                                 else m.operation.tested.as_dict()),
                      "checks": comp.checks},
            "trials_file": str(tf.path),
            "ship": {"name": tf.ship.name, "L_m": tf.ship.L, "scale": tf.ship.scale},
            "scaling": {"factor": comp.scaling.factor, "note": comp.scaling.note},
            "rudder_rule": RUDDER_RULE, "deviation": E_RULE,
            "speed_rule": "each trial from its own approach speed U0 (at the model's scale: "
                          "U0 sqrt(lambda)), a steady straight approach",
            "not_compared": "the trial's inputs, the same for the model by construction (the "
                            "approach speed, the executes and the rudder angles; a zig-zag's "
                            "initial turning time and period are its executes) and the "
                            "largest heading change (it depends on how long a run is)",
            "monte_carlo": comp.monte_carlo, "notes": comp.notes,
            **({} if comp.waves is None else {"waves": comp.waves}),
            "trials": trials, "groups": groups, "labels": dict(LABELS),
            "table_indices": {k: list(v) for k, v in TABLE_INDICES.items()}}


def _n(x, sig=4) -> str:
    from pmmkit._format import fmt

    return fmt(x, sig, none="-", nan="-")


def _e(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:+.2f}"


def table_lines(rows: list[dict], kind: str, mc: bool) -> list[str]:
    """A deviation table in the seeds' layout: index (words, symbol, unit), trial (mean +- std
    (n) for repeats), model, E %, and with a Monte Carlo the model's 95 % interval and whether
    the trial lies inside."""
    head = ["index", "trial", "model", "E %"] + (["model 95 % interval", "trial inside"]
                                                   if mc else [])
    lines = ["| " + " | ".join(head) + " |",
             "|" + "|".join(["---"] + ["---:"] * 3 + (["---:", ":---:"] if mc else [])) + "|"]
    by = {r["index"]: r for r in rows}
    wanted = TABLE_INDICES.get(kind, ())
    if kind == "spiral":
        wanted = tuple(k for k in by if k.startswith("step_") and k.endswith("_r_prime")) + wanted
    for k in wanted:
        r = by.get(k)
        if r is None:
            continue
        trial = _n(r["trial"])
        if r.get("trial_n", 1) and r.get("trial_std") is not None:
            trial += f" +- {_n(r['trial_std'], 2)} (n = {r['trial_n']})"
        cells = [LABELS.get(k, k), trial, _n(r["model"]), _e(r["E_percent"])]
        if mc:
            inside = r.get("trial_inside")
            cells += [f"{_n(r.get('mc_q2.5'))} .. {_n(r.get('mc_q97.5'))}",
                      "-" if inside is None else ("yes" if inside else "no")]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _markdown(comp: Comparison, tf, tables) -> str:
    from pmmkit.trials.model import PROPULSION_WORDS

    m = comp.model
    mc = comp.monte_carlo is not None
    out = [f"# The model against the trials: {m.name}", "",
           f"Model `{comp.spec}` ({m.kind}, L = {m.ship.L:g} m); trials `{tf.path.name}` "
           f"({tf.ship.name}, L = {tf.ship.L:g} m). Each trial run on the model from its own "
           f"approach speed with {RUDDER_RULE}. {E_RULE}; the trial's indices and the model's "
           "by the same functions (pmmkit.trials.analysis.trial_indices).", ""]
    for n in comp.notes:
        out += [f"*{n}*", ""]
    if comp.waves is not None:
        w = comp.waves
        out += [f"Waves: {SEA_RULE}. The loads: {w['source']} (`--wave-loads "
                f"{w['wave_loads']}`); {PROPULSION_WORDS[w['propulsion']]}.", ""]
    if mc:
        d = comp.monte_carlo
        out += [f"Monte Carlo: {d['samples']} draws of the model's estimates (seed "
                f"{d['seed']}, {d['draws']['covariance']} covariance). "
                + " ".join(d["notes"]), ""]
    k = 0
    conds = {mt.result.spec.label: c for mt, c in zip(comp.runs, comp.conditions)}
    for row, name, kind, side, rows, obj in tables:
        k += 1
        if row == "trial":
            spec, rec = obj.result.spec, obj.result.record
            c = conds[name]
            what = _what(spec, side)
            out += [f"## Table {k}. {name}: {what}", "",
                    f"Trial `{spec.file.name}`, U0 = {_n(rec.U0)} m/s (Fn {c['Fn']:.3f} at the "
                    f"model's scale); the model from U0 = {_n(c['U0_model_m_s'])} m/s with the "
                    f"trial's {len(obj.orders['times'])} rudder movement(s).", ""]
        else:
            out += [f"## Table {k}. {name}", "",
                    f"Repeats {', '.join(obj.labels)}: the trial as mean +- sample standard "
                    "deviation (n), the model as the mean of its runs of those trials.", ""]
        out += table_lines(rows, kind, mc) + [""]
        if row == "trial":
            for flag in conds[name]["flags"]:
                out.append(f"- flagged: {flag}")
            out += [f"- {n}" for n in conds[name]["notes"] if n.startswith("waves:")]
            for n in obj.notes:
                out.append(f"- {n}")
            out.append("")
    out.append("Every index, its unit and the difference model - trial: model_vs_trials.csv; "
               "the model's runs: model/<label>.csv.")
    return "\n".join(out) + "\n"


def _what(spec, side: str) -> str:
    if spec.kind == "turning":
        return f"turning circle, {spec.rudder:g} deg rudder to {side}"
    if spec.kind == "zigzag":
        return f"zig-zag {spec.rudder:g}/{spec.heading:g}, first execute to {side}"
    if spec.kind == "pullout":
        return f"pull-out from a {spec.rudder:g} deg turn to {side}"
    return "spiral"


def _frame(rec) -> dict:
    import numpy as np

    return {"t": rec.t, "x": rec.x, "y": rec.y, "psi": np.degrees(rec.psi),
            "delta": np.degrees(rec.delta), "r": np.degrees(rec.r), "u": rec.u,
            "drift": np.degrees(rec.drift), "U": rec.U}


def _plots(directory, comp: Comparison, tf, args) -> None:
    # deferred: matplotlib only when plots are written
    import numpy as np

    from pmmkit.reporting.plots import DEFAULT_DPI, save
    from pmmkit.reporting.trial_plots import plot_histories_vs_model, plot_tracks_vs_model

    dpi = args.dpi or DEFAULT_DPI
    model = f"model {comp.model.name}"
    for mt in comp.runs:
        if mt.record is None:
            continue
        res = mt.result
        rec, spec = res.record, res.spec
        stem = _stem(spec.label)
        title = f"{spec.label} against {comp.model.name}: {_what(spec, res.group_key[3])}"
        trial, run = _frame(rec), _frame(mt.record)
        # drawn as long as the trial (a turn or zig-zag of the model runs on, model/<label>.csv)
        end = run["t"] <= rec.t[-1] * (1 + 1e-9)
        run = {k: v[end] for k, v in run.items()}
        if rec.has_positions:
            fig = plot_tracks_vs_model(
                trial, run, tf.ship.L, kind=spec.kind, title=title, beam=tf.ship.B,
                subtitle=f"U0 = {rec.U0:.4g} m/s; the model from the same U0 with the trial's "
                         "rudder", indices={"trial": res.values, model: mt.values},
                labels=("trial", model))
            save(fig, directory / f"{stem}_vs_model_track.png", svg=args.svg, dpi=dpi)
        band = None
        if mt.band is not None:
            band = {"t": mt.band["t"], "psi_lo": np.degrees(mt.band["psi_lo"]),
                    "psi_hi": np.degrees(mt.band["psi_hi"])}
        fig = plot_histories_vs_model(trial, run, title=title, band=band,
                                      labels=("trial", model))
        save(fig, directory / f"{stem}_vs_model_history.png", svg=args.svg, dpi=dpi)


def summary(comp: Comparison) -> None:
    """A few lines: per trial and group the largest |E%| of its table's indices."""
    print(f"the model {comp.model.name} against the trials (E% = (model - trial) / trial):")
    for row, name, kind, side, rows, _ in _tables(comp):
        by = {r["index"]: r for r in rows if r["E_percent"] is not None}
        shown = [by[k] for k in TABLE_INDICES.get(kind, ()) if k in by]
        text = ", ".join(f"{r['index']} {_e(r['E_percent'])} %" for r in shown[:4])
        if shown:
            worst = max(shown, key=lambda r: abs(r["E_percent"]))
            text += f"; largest |E%| {abs(worst['E_percent']):.2f} ({worst['index']})"
        inside = [r["trial_inside"] for r in rows if r.get("trial_inside") is not None]
        mc = f"; inside the model's 95 % interval: {sum(inside)} of {len(inside)}" if inside \
            else ""
        print(f"  {name}: {text or 'no index compared'}{mc}")
    if comp.waves is not None:
        n = sum(c.get("sea_model") is not None for c in comp.conditions)
        print(f"  waves: {n} trial(s) run in their own sea with the mean wave loads of "
              f"{comp.waves['wave_loads']} ({comp.waves['propulsion']})")
    for n in comp.notes:
        print(f"  note: {n}")
