"""``pmmkit trials TRIALS.toml --out DIR``: manoeuvre indices of free-running records."""

from __future__ import annotations

from pmmkit.cli import _help
from pmmkit.cli._progress import add_output_flags, add_plot_flags

# The stages are imported inside the command's functions: 'pmmkit --help' loads none of them.

__all__ = ["register"]

# the indices printed per kind (all of them are in the files)
_SHOWN = {"turning": ("advance_L", "transfer_L", "tactical_diameter_L", "steady_diameter_L",
                      "speed_ratio", "time_90_s"),
          "zigzag": ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg",
                     "initial_turning_time_s", "period_s"),
          "pullout": ("r_prime_release", "residual_r_prime"),
          "spiral": ("n_steps", "loop_width_deg"),
          "course_keeping": ("overshoot_deg", "time_to_heading_s", "settling_time_s")}


_EXAMPLES = (
    ("pmmkit trials trials.toml --out trials",
     "the indices of every trial, the cleaned records and plots"),
    ("pmmkit trials trials.toml --out trials --no-plots",
     "the same without plots"),
    ("pmmkit trials trials.toml --model kvlcc2-model --out vs",
     "every trial run on a model from its approach speed with its measured rudder, and the "
     "deviation of every index"),
    ("pmmkit trials trials.toml --model deep --base kvlcc2-model --samples 200 --out vs",
     "a derivative table on a base, with the model's 95 % intervals"),
    ("pmmkit trials trials.toml --model kvlcc2-model --wave-loads kvlcc2 --out vs",
     "the trials in waves each run in its own sea, with the mean wave loads of the bundled "
     "KVLCC2 hull (docs/trials.md, 'Trials in waves')"),
)

def register(subparsers) -> None:
    """Add the ``trials`` sub-command."""
    p = subparsers.add_parser(
        "trials", help="manoeuvre indices of free-running (or CFD free-running) records",
        description="Read the records of free-running manoeuvres (model tests, full-scale "
                    "trials, CFD free-running runs) listed in a trials file, check that the "
                    "declared signs of the rudder, heading and y agree with what the ship "
                    "did, filter out noise and wave-frequency motion, and give each its "
                    "indices by the same code as a simulation's: turning circles (advance, "
                    "transfer, tactical and steady diameter, speed ratio, times to 90/180/360 "
                    "deg, drift), zig-zags (overshoots and their times, per-swing drift and "
                    "yaw rate, period), pull-outs, spirals and course keeping. Repeated runs "
                    "of one manoeuvre give the mean, the standard deviation and the number of "
                    "runs. Writes DIR/trial_indices.csv and .json (one row per trial and per "
                    "group of repeats; an index the record cannot give is listed as missing, "
                    "with the reason), the cleaned record of every trial as DIR/<label>.csv "
                    "(SI, pmmkit's axes, time from the execute) and plots in DIR/plots. With "
                    "--model MODEL every trial is also run on a manoeuvring model from its own "
                    "approach speed with its measured rudder movements, and "
                    "DIR/model_vs_trials.csv, .json and .md tabulate trial, model and E% = "
                    "(model - trial) / trial of every index (with --samples N the model's 95 "
                    "% interval and whether the trial lies inside it), with the model's runs "
                    "in DIR/model and overlays in DIR/plots. With --wave-loads SOURCE a "
                    "trial in waves (waves = ... in the trials file, 'from' in the record's "
                    "own axes) runs on the model in its own sea, Froude-scaled and turned by "
                    "the trial's approach heading, with the mean wave loads of SOURCE (as "
                    "'pmmkit simulate --waves'); without it, in calm water, flagged. The file "
                    "format is in docs/trials.md. Nothing is written if anything fails.",
        epilog=_help.epilog(_EXAMPLES), formatter_class=_help.Formatter)
    p.add_argument("trials", metavar="TRIALS.toml", help="the trials file")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (created; replaced only if pmmkit wrote it)")
    from pmmkit.cli._trials_model import add_model_flags
    add_model_flags(p)
    add_plot_flags(p)
    add_output_flags(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    import json
    import sys

    from pmmkit._json import json_ready
    from pmmkit.outputs import atomic_directory
    from pmmkit.cli import _trials_model
    from pmmkit.trials import analyse_trial, load_trials, repeat_groups

    _trials_model.check_flags(args)
    tf = load_trials(args.trials)
    results = []
    for spec in tf.trials:
        if args.verbose:
            print(f"pmmkit: reading {spec.key} {spec.label!r} ({spec.file})", file=sys.stderr)
        results.append(analyse_trial(spec, tf.ship))
    groups = repeat_groups(results)
    comparison = None
    if args.model is not None:  # everything that can fail runs before anything is written
        comparison = _trials_model.compare(args, tf, results)
    with atomic_directory(args.out) as tmp:
        _write_tables(tmp, tf, results, groups)
        (tmp / "trial_indices.json").write_text(
            json.dumps(json_ready(_json(tf, results, groups)), indent=2, allow_nan=False)
            + "\n", encoding="utf-8")
        for res in results:
            _write_record(tmp, res)
        if not args.no_plots:
            _plots(tmp / "plots", tf, results, args)
        if comparison is not None:
            _trials_model.write(tmp, comparison, tf, args)
    if not args.quiet:
        _summary(results, groups)
        if comparison is not None:
            _trials_model.summary(comparison)
    print(f"trial indices written to {args.out}")
    return 0


def _names(results, groups) -> list[str]:
    seen: dict[str, None] = {}
    for res in results:
        for k in list(res.values) + list(res.missing):
            seen.setdefault(k, None)
    return list(seen)


def _write_tables(tmp, tf, results, groups) -> None:
    import csv

    names = _names(results, groups)
    head = ["row", "label", "kind", "side", "rudder_deg", "heading_deg", "n_runs", "file"]
    with open(tmp / "trial_indices.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(head + names + [f"{k}_std" for k in names] + ["missing"])
        for res in results:
            kind, rudder, heading, side = res.group_key
            w.writerow(["trial", res.spec.label, kind, side, _cell(rudder), _cell(heading), 1,
                        res.spec.file.name]
                       + [_cell(res.values.get(k)) for k in names] + [""] * len(names)
                       + ["; ".join(f"{k}: {why}" for k, why in res.missing.items())])
        for g in groups:
            kind, rudder, heading, side = g.key
            w.writerow(["group", g.name, kind, side, _cell(rudder), _cell(heading),
                        len(g.labels), " ".join(g.labels)]
                       + [_cell(g.mean.get(k)) for k in names]
                       + [_cell(g.std.get(k)) for k in names]
                       + ["; ".join(f"{k}: n = {g.n[k]} of {len(g.labels)}" for k in g.n
                                    if g.n[k] < len(g.labels))])


def _cell(x) -> str:
    import math

    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    return repr(float(x)) if isinstance(x, float) else str(x)


def _json(tf, results, groups) -> dict:
    from pmmkit.trials.analysis import full_scale, index_unit

    names = _names(results, groups)
    ship = tf.ship
    trials = []
    for res in results:
        rec, spec = res.record, res.spec
        entry = {"label": spec.label, "kind": spec.kind, "file": str(spec.file),
                 "side": res.group_key[3], "rudder_deg": spec.rudder,
                 "heading_deg": spec.heading, "indices": res.values, "missing": res.missing,
                 "execute_s": rec.t_execute, "approach": rec.approach, "filter": rec.filter,
                 "sources": rec.sources,
                 "rudder_moves": [{"t_s": m.t, "from_deg": _deg(m.start), "to_deg": _deg(m.end)}
                                  for m in rec.moves],
                 "notes": res.notes, "record": f"{_stem(spec.label)}.csv"}
        if ship.scale:
            entry["full_scale"] = full_scale(res.values, ship.scale)
        trials.append(entry)
    return {"ship": {"name": ship.name, "L_m": ship.L, "B_m": ship.B, "scale": ship.scale},
            "trials_file": str(tf.path), "units": {k: index_unit(k) for k in names},
            "axes": "pmmkit (docs/conventions.md): x along the approach heading from the "
                    "midship position at the execute, y to starboard, psi, r and delta "
                    "positive to starboard; times from the execute",
            "trials": trials,
            "groups": [{"name": g.name, "kind": g.key[0], "rudder_deg": g.key[1],
                        "heading_deg": g.key[2], "side": g.key[3], "labels": g.labels,
                        "mean": g.mean, "std": g.std, "n": g.n} for g in groups]}


def _deg(x: float) -> float:
    import math

    return math.degrees(x)


def _stem(label: str) -> str:
    from pmmkit.outputs import safe_filename

    return safe_filename(label)


def _write_record(tmp, res) -> None:
    import math

    import numpy as np

    rec = res.record
    data = np.column_stack([rec.t, rec.x, rec.y, rec.psi, rec.u, rec.v, rec.r, rec.delta,
                            rec.U, rec.drift])
    head = (f"trial {res.spec.label!r} ({res.spec.kind}) from {res.spec.file}\n"
            f"cleaned: SI, pmmkit axes (docs/conventions.md); t from the execute at "
            f"{rec.t_execute:.6g} s of the file; x along the approach heading "
            f"{math.degrees(rec.psi0):.6g} deg of the file, origin at midship at the execute\n"
            f"U0 = {rec.U0:.6g} m/s, L = {rec.L:g} m\n"
            "t_s,x_m,y_m,psi_rad,u_m_s,v_m_s,r_rad_s,delta_rad,U_m_s,drift_rad")
    np.savetxt(tmp / f"{_stem(res.spec.label)}.csv", data, delimiter=",", fmt="%.9g",
               header=head, comments="# ")


def _history(rec) -> dict:
    import numpy as np

    return {"t": rec.t, "x": rec.x, "y": rec.y, "psi": np.degrees(rec.psi),
            "delta": np.degrees(rec.delta), "r": np.degrees(rec.r), "U": rec.U, "u": rec.u,
            "drift": np.degrees(rec.drift)}


def _plots(directory, tf, results, args) -> None:
    # deferred: matplotlib only when plots are written
    from pmmkit.reporting.plots import (DEFAULT_DPI, manoeuvre_subtitle, plot_time_history,
                                        plot_turning, plot_zigzag, save)
    from pmmkit.simulation.indices import zigzag_peaks

    dpi = args.dpi or DEFAULT_DPI
    L, B = tf.ship.L, tf.ship.B
    for res in results:
        rec, spec = res.record, res.spec
        h = _history(rec)
        stem = _stem(spec.label)
        side = res.group_key[3]
        sub = manoeuvre_subtitle("zigzag" if spec.kind == "zigzag" else "turning",
                                 spec.rudder or abs(_deg(rec.moves[0].size)), spec.heading,
                                 side, rec.U0, L, tf.ship)
        title = f"{spec.label}: {spec.kind.replace('_', ' ')} (record {spec.file.name})"
        if rec.has_positions and spec.kind != "zigzag":
            fig = plot_turning({spec.label: h}, L, title=title, beam=B, subtitle=sub,
                               indices={spec.label: res.values} if spec.kind == "turning"
                               else None)
            save(fig, directory / f"{stem}_track.png", svg=args.svg, dpi=dpi)
        if spec.kind == "zigzag":
            peaks = zigzag_peaks(res.values, spec.heading, side)
            fig = plot_zigzag({spec.label: h}, title=title, overshoots={spec.label: peaks},
                              heading=spec.heading, subtitle=sub)
            save(fig, directory / f"{stem}_zigzag.png", svg=args.svg, dpi=dpi)
        fig = plot_time_history(h, title=title + "\n" + sub, L=L if rec.has_positions else None)
        _add_u_and_drift(fig, h)
        save(fig, directory / f"{stem}_history.png", svg=args.svg, dpi=dpi)


def _add_u_and_drift(fig, h) -> None:
    """The surge velocity on the speed panel and the drift angle on the angle panel of
    :func:`pmmkit.reporting.plots.plot_time_history` (same units, so the same axes)."""
    for ax in fig.axes:
        label = ax.get_ylabel()
        if label == "U (m/s)":
            ax.plot(h["t"], h["u"], color="C4", lw=0.9, ls="--", label="u")
            ax.plot([], [], color="C3", lw=1.2, label="U")
            ax.set_ylabel("U, u (m/s)")
            ax.legend(fontsize=7)
        elif label == "angle (deg)":
            ax.plot(h["t"], h["drift"], color="C5", lw=0.9, ls=":", label="drift beta")
            ax.legend(fontsize=7)


def _summary(results, groups) -> None:
    from pmmkit._format import fmt

    for res in results:
        shown = ", ".join(f"{k} {fmt(res.values[k])}" for k in _SHOWN[res.spec.kind]
                          if k in res.values)
        miss = f"; {len(res.missing)} missing" if res.missing else ""
        print(f"{res.spec.label} ({res.spec.kind}, {res.group_key[3]}): {shown}{miss}")
    for g in groups:
        shown = ", ".join(f"{k} {fmt(g.mean[k])} +- {fmt(g.std[k])} (n = {g.n[k]})"
                          for k in _SHOWN[g.key[0]] if k in g.mean)
        print(f"{g.name}: {shown}")
