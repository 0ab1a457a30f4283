"""``pmmkit simulate MODEL --maneuver turning|zigzag|course-keeping|schedule ... --out DIR``.

Writes ``DIR/trajectory.csv`` (t, x, y, psi, u, v, r, U, delta: SI, angles in deg, r in deg/s),
``DIR/indices.json`` (flat index keys plus ``"imo"`` and ``"model_checks"``) and the plot of the
manoeuvre (``DIR/<maneuver>.png``; ``--no-plots`` leaves it out), all or none: the files are
written into a temporary directory next to DIR, which then replaces DIR.

Before anything runs the model is checked (:func:`pmmkit.models.checks.check_model`): errors stop
with one message listing every finding (exit 2), warnings are printed; ``--no-checks`` skips
the checks. A divergence of an IMO run never costs the manoeuvre asked for: it is reported in
``"imo"`` and as a warning, and the exit status stays 0.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import warnings
from pathlib import Path

from pmmkit.cli import _help
from pmmkit.cli._progress import add_output_flags, add_plot_flags
from pmmkit.cli._types import bounded_float, finite_float, positive_float
from pmmkit.errors import InputError, PmmkitWarning

# The stages are imported inside the command's functions: 'pmmkit --help' loads none of them.

_EXAMPLES = (
    ('pmmkit simulate kvlcc2 --maneuver turning --rudder 35 --out turn',
     'a 35 deg turning circle of a bundled ship'),
    ('pmmkit simulate model.json --maneuver zigzag --rudder 10 --heading 10 --out zz',
     'a 10/10 zig-zag of a model file'),
    ('pmmkit simulate deep --base s175 --samples 200 --out mc',
     "a Monte Carlo over the tests' uncertainty"),
    ('pmmkit simulate kvlcc2 --waves H=6,T=14.3,from=0 --out wavy',
     'a turn in regular head waves (docs/wave_loads.md)'),
)

MANEUVERS = ("turning", "zigzag", "course-keeping", "schedule", "pull-out", "straight",
             "speed-loss")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="simulate a manoeuvre (turning circle, zig-zag, course keeping)",
        description="Simulate a standard manoeuvre with a bundled ship (kvlcc2, kvlcc2-model, "
                    "mariner, s175) or a model file, or with a derivative table from "
                    "'pmmkit analyze' on top of a base model (--base). Writes DIR/trajectory.csv, "
                    "DIR/indices.json (with the IMO MSC.137(76) check) and the plot of the "
                    "manoeuvre, DIR/<maneuver>.png.",
        epilog=_help.epilog(_EXAMPLES),
        formatter_class=_help.Formatter)
    p.add_argument("model", metavar="MODEL",
                   help="bundled ship name, model file (.json) or, with --base, a derivative "
                        "table (.csv)")
    p.add_argument("--maneuver", "--manoeuvre", choices=MANEUVERS, default="turning",
                   help="manoeuvre (default turning)")
    p.add_argument("--rudder", type=bounded_float(90.0, "deg"), metavar="DEG",
                   help="rudder angle, deg (turning default 35; zig-zag 10; pull-out 20)")
    p.add_argument("--heading", type=bounded_float(180.0, "deg"), metavar="DEG",
                   help="zig-zag switching heading, deg (default: the rudder angle)")
    p.add_argument("--side", choices=("starboard", "port"), default="starboard",
                   help="turning side / first execute of a zig-zag (default starboard)")
    p.add_argument("--heading-order", type=bounded_float(360.0, "deg"), metavar="DEG", default=None,
                   help="course-keeping: ordered heading psi_c, deg (start on psi = 0)")
    p.add_argument("--kp", type=finite_float, default=1.0,
                   help="autopilot gain Kp, deg/deg (default 1)")
    p.add_argument("--ki", type=finite_float, default=0.0,
                   help="autopilot gain Ki, 1/s (default 0)")
    p.add_argument("--kd", type=finite_float, default=0.0, help="autopilot gain Kd, s (default 0)")
    p.add_argument("--schedule", metavar="CSV",
                   help="schedule: CSV with columns t (s) and delta (deg), orders held until the "
                        "next")
    p.add_argument("--duration", type=positive_float, metavar="S",
                   help="simulated time for course-keeping/schedule, s (a run may take at most "
                        "1e6 steps; the environment variable PMMKIT_MAX_STEPS raises that)")
    p.add_argument("--speed", type=bounded_float(1000.0, "m/s", positive=True), metavar="U",
                   help="approach speed, m/s (default: the model's)")
    p.add_argument("--rudder-rate", type=positive_float, metavar="DEG_S",
                   help="rudder rate, deg/s (default: the model's)")
    p.add_argument("--base", metavar="NAME|FILE",
                   help="with a derivative table MODEL: the base model of the model-building "
                        "step ('pmmkit model'), e.g. rudder, propeller and resistance for a bare "
                        "hull's derivatives")
    from pmmkit.cli.model import add_build_flags
    add_build_flags(p)
    p.add_argument("--step", type=positive_float, metavar="S",
                   help="integration step, s (default 0.2 L/U0; at most PMMKIT_MAX_STEPS = 1e6 "
                        "steps per run)")
    p.add_argument("--output-step", type=positive_float, metavar="S", default=None,
                   help="interval of trajectory.csv and the plot, s (default: a quarter of "
                        "the integration step, for smooth curves; the indices are those of "
                        "the integration itself)")
    p.add_argument("--no-imo", action="store_true", help="skip the IMO MSC.137(76) check")
    p.add_argument("--no-checks", action="store_true",
                   help="skip the checks of the model before simulating (straight-line "
                        "stability; sway and yaw damping monotone over |v'| <= 0.5, |r'| <= 1; "
                        "rudder moment up to the rudder limit); by default an unfit model "
                        "stops with every finding listed")
    p.add_argument("--samples", type=int, metavar="N",
                   help="Monte Carlo over the uncertainty of the derivative table (turning or "
                        "zigzag, with a table on --base or a model file written by 'pmmkit "
                        "model', which carries the table's estimates and their covariance): N "
                        "draws of the estimates the model uses from their joint normal "
                        "distribution (covariance.csv of 'pmmkit analyze'; with the campaign's "
                        "[uncertainty] table the combined statistical + bias covariance); "
                        "writes uncertainty.json, samples.csv, band.csv and trajectory.png "
                        "(docs/uncertainty.md)")
    p.add_argument("--seed", type=int, metavar="S",
                   help="seed of the Monte Carlo draws (default: fresh; stated in the output)")
    p.add_argument("--sensitivity", action="store_true",
                   help="with --samples: Sobol indices of the indices to each test kind and "
                        "each estimate (N (k + 2) more runs per set of k inputs), and the test "
                        "that would shrink the tactical-diameter (turning) or first-overshoot "
                        "(zig-zag) interval most")
    w = p.add_argument_group(
        "waves", "the manoeuvre in a sea state: the mean wave loads evaluated at every step at "
                 "the encounter angle and speed of the moment (docs/wave_loads.md)")
    w.add_argument("--waves", metavar="SPEC",
                   help="regular waves H=4,T=11,from=0 (height m, period s) or a long-crested "
                        "irregular sea Hs=4,Tp=11,gamma=3.3 (JONSWAP); the direction as "
                        "from=DEG (where the waves come from, relative to the approach course: "
                        "0 = ahead, head seas; 90 = from starboard) or heading=DEG (the "
                        "encounter angle at the approach: 180 = head seas); depth=M optional")
    add_wave_load_flags(w)
    w.add_argument("--lambda-over-L", dest="lambda_over_L", default=None,
                   metavar="A:B:STEP|X[,X..]",
                   help="the wavelengths of --maneuver speed-loss (default 0.3:2.0:0.1; "
                        "--waves then gives H and the direction, no period)")
    w.add_argument("--turns", type=int, metavar="N", default=None,
                   help="whole turns of a turning circle in waves (default 5; the drift is "
                        "fitted over the turns after the first two)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--xlsx", action="store_true",
                   help="also write DIR/<maneuver>.xlsx: the indices (name, value, unit), the "
                        "trajectory with a unit row and, with --samples, the samples and the "
                        "band, one sheet each, numbers as numbers")
    add_plot_flags(p)
    add_output_flags(p)
    p.set_defaults(func=run)


def add_wave_load_flags(group, *, default_hull: bool = True) -> None:
    """``--wave-loads SOURCE``, ``--wave-method NAME``, ``--propulsion rps|speed|approach``:
    the mean wave loads of a model in a sea state, read by :func:`_wave_coefficients` (the
    same flags in ``pmmkit simulate`` and ``pmmkit trials``).

    ``default_hull``: without --wave-loads the bundled hull of the model's name is taken
    (simulate); False: --wave-loads is what asks for the waves, and --wave-method and
    --propulsion default to None (so that the caller can tell them given without it; None
    means hull and rps).
    """
    group.add_argument(
        "--wave-loads", metavar="SOURCE",
        help="the wave-load coefficients: a table (CSV, for the model's ship: heading_deg, "
             "lambda_over_L, Fn, C_XW ...), a ship TOML with the hull particulars, or a "
             "bundled hull" + (" (default: the bundled hull of the model's name)"
                               if default_hull else ""))
    group.add_argument("--wave-method", default="hull" if default_hull else None,
                       metavar="NAME",
                       help="the method for a hull source: hull (default), liu-papanikolaou, "
                            "faltinsen")
    group.add_argument("--propulsion", choices=("rps", "speed", "approach"),
                       default="rps" if default_hull else None,
                       help="rps: the calm-water propulsion at fixed revolutions, the ship "
                            "slows (default); speed: the speed held, the added resistance met "
                            "by thrust; approach: steady at the approach speed in the waves "
                            "(the added resistance there met by an extra thrust, held), as a "
                            "free-running trial in waves before its execute")


def _is_table(spec) -> bool:
    p = Path(spec)
    return p.suffix.lower() == ".csv" or (p.is_dir() and (p / "derivatives.csv").exists()) or \
        p.name == "derivatives.json"


def _load(args):
    """The model to simulate and its build: a bundled ship or a model file (build None; with
    --samples the build read back from the file, which carries its estimates when 'pmmkit
    model' wrote it), or a derivative table built into a model (pmmkit.model_building, as
    'pmmkit model' does)."""
    from pmmkit.models import load_model
    if _is_table(args.model):
        if not args.base and args.route != "whole_ship":
            raise InputError(f"{args.model} is a derivative table: give --base NAME|FILE (the "
                             "base model of the model-building step, see 'pmmkit model --help')")
        from pmmkit.cli.model import build_from_args
        build = build_from_args(args, check=False)  # checked below, at --speed
        return build.model, build
    if args.base:
        raise InputError(f"--base is for a derivative table; {args.model} is a model")
    if args.samples is not None:
        from pmmkit.model_building.result import ModelBuild
        build = ModelBuild.from_model_file(args.model)
        if build.estimates is None:
            raise InputError(f"--samples needs a derivative table with standard errors (from "
                             f"'pmmkit analyze') on a --base model, or a model file built from "
                             f"one by 'pmmkit model'; {args.model} is a model whose coefficients "
                             "carry no uncertainty (no provenance.estimates)")
        return build.model, build
    return load_model(args.model), None


def _check_mc_flags(args) -> None:
    """--samples, --seed, --sensitivity: valid values and a manoeuvre and model that take them."""
    if args.samples is None:
        if args.seed is not None or args.sensitivity:
            raise InputError("--seed and --sensitivity go with --samples N (the Monte Carlo)")
        return
    from pmmkit.uncertainty import check_samples
    check_samples(args.samples, args.seed)
    if args.maneuver not in ("turning", "zigzag"):
        raise InputError(f"--samples: the Monte Carlo runs turning circles and zig-zags, not "
                         f"{args.maneuver}")


def _schedule(path):
    import io

    import numpy as np
    import pandas as pd

    from pmmkit.limits import read_input_text

    text = read_input_text(path, "rudder schedule")
    if "\0" in text:
        raise InputError("binary data, not a rudder schedule (a CSV table of t in s and delta in "
                         "deg)", file=path)
    try:
        df = pd.read_csv(io.StringIO(text))
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        msg = " ".join(str(exc).split())
        raise InputError(f"cannot read the rudder schedule: {msg}", file=path) from None
    for col in ("t", "delta"):
        if col not in df.columns:
            raise InputError(f"missing column {col!r} (t in s, delta in deg)", file=path, line=1)
    for col in ("t", "delta"):
        vals = pd.to_numeric(df[col], errors="coerce")
        bad = np.flatnonzero(~np.isfinite(vals.to_numpy(dtype=float)))
        if bad.size:
            cell = df[col].iloc[bad[0]]
            text = str(cell.item() if hasattr(cell, "item") else cell)
            raise InputError(f"expected a finite number (t in s, delta in deg), got {text!r}",
                             file=path, line=int(bad[0]) + 2, column=col)
    t = df["t"].to_numpy(float)
    if t[0] < 0:
        raise InputError(f"times start at {t[0]:g} s: the schedule starts at t >= 0 (the first "
                         "order)", file=path, line=2, column="t")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(f"t = {t[i]:g} s does not come after {t[i - 1]:g} s: the times must "
                         "increase", file=path, line=i + 2, column="t")
    return t, df["delta"].to_numpy(float)


def _flat(ind: dict) -> dict:
    """Flat indices of the single run, None where not defined (JSON)."""
    from pmmkit.simulation.indices import flat_indices

    return {k: (v if math.isfinite(v) else None) for k, v in flat_indices(ind).items()}


def run(args) -> int:
    # The plot process first, so that matplotlib's import overlaps the work (a single
    # manoeuvre's figures; the Monte Carlo and the speed-loss draw in this process).
    helper = None
    if not getattr(args, "no_plots", False) and args.samples is None \
            and args.maneuver != "speed-loss":
        import numpy  # noqa: F401 - before the fork: imported once for both processes

        from pmmkit.reporting import plot_process

        helper = plot_process.start()
    try:
        return _run(args, helper)
    finally:
        if helper is not None:
            helper.close()


def _run(args, helper) -> int:
    import numpy as np

    from pmmkit._json import json_ready
    from pmmkit.simulation.imo import imo_check
    from pmmkit.simulation.manoeuvres import (course_keeping, pull_out, rudder_schedule,
                                              turning_circle, zigzag)
    if args.step is not None and not args.step > 0:
        raise InputError(f"--step must be positive, got {args.step:g}")
    if args.speed is not None and not args.speed > 0:
        raise InputError(f"--speed must be positive (m/s), got {args.speed:g}")
    if args.rudder_rate is not None and not args.rudder_rate > 0:
        raise InputError(f"--rudder-rate must be positive (deg/s), got {args.rudder_rate:g}")
    verbose = getattr(args, "verbose", False)
    if verbose:
        print(f"pmmkit: loading {args.model}", file=sys.stderr)
    _check_mc_flags(args)
    model, build = _load(args)
    if args.force_speed and model.operation.tested is not None:
        model.operation = dataclasses.replace(model.operation,
                                              tested=model.operation.tested.with_forced())
    common = dict(U0=args.speed, rudder_rate_deg_s=args.rudder_rate, dt=args.step)
    mv = args.maneuver
    calm_model, sea_loads = model, None
    if mv == "speed-loss":
        return _speed_loss(args, model)
    if args.lambda_over_L is not None:
        raise InputError("--lambda-over-L goes with --maneuver speed-loss")
    if args.waves is not None:
        model, sea_loads = _in_waves(args, model)
    elif args.wave_loads is not None or args.turns is not None:
        raise InputError("--wave-loads and --turns go with --waves SPEC")
    checks = None
    if not args.no_checks:
        from pmmkit.models.checks import check_model
        if verbose:
            print("pmmkit: checking the model (stability, damping, rudder moment)",
                  file=sys.stderr)
        checks = check_model(calm_model, U0=args.speed)
        checks.raise_for_errors("--no-checks simulates it anyway")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if checks is not None:
            for f in checks.warnings:
                warnings.warn(f"model check: {f.message}", PmmkitWarning, stacklevel=1)
        if mv == "turning" and sea_loads is not None:
            from pmmkit.simulation.in_waves import turning_in_waves
            rud = 35.0 if args.rudder is None else args.rudder
            turns = 5 if args.turns is None else args.turns
            traj, ind = turning_in_waves(model, rud, args.side, turns=turns, **common)
            inputs = {"rudder_deg": rud, "side": args.side, "turns": turns}
        elif mv == "turning":
            rud = 35.0 if args.rudder is None else args.rudder
            traj, ind = turning_circle(model, rud, args.side, **common)
            inputs = {"rudder_deg": rud, "side": args.side}
        elif mv == "straight":
            traj, ind, inputs = _straight(model, args, common, sea_loads)
        elif mv == "zigzag":
            rud = 10.0 if args.rudder is None else args.rudder
            head = rud if args.heading is None else args.heading
            traj, ind = zigzag(model, rud, head, args.side, **common)
            inputs = {"rudder_deg": rud, "heading_deg": head, "side": args.side}
        elif mv == "course-keeping":
            if args.heading_order is None:
                raise InputError("course-keeping needs --heading-order DEG")
            traj, ind = course_keeping(model, args.heading_order, args.kp, args.ki, args.kd,
                                       duration=args.duration, **common)
            inputs = {"heading_order_deg": args.heading_order, "kp": args.kp, "ki": args.ki,
                      "kd": args.kd}
        elif mv == "pull-out":
            rud = 20.0 if args.rudder is None else args.rudder
            traj, ind = pull_out(model, rud, args.side, U0=args.speed, dt=args.step)
            inputs = {"rudder_deg": rud, "side": args.side}
        else:
            if not args.schedule:
                raise InputError("the schedule manoeuvre needs --schedule CSV (t, delta)")
            times, orders = _schedule(args.schedule)
            traj = rudder_schedule(model, times, orders, duration=args.duration, **common)
            ind = {}
            inputs = {"schedule": str(args.schedule)}
        # The IMO runs use the default step (0.2 L/U0) at full scale.
        if verbose and not args.no_imo and sea_loads is None:
            print("pmmkit: IMO MSC.137(76) runs at full scale", file=sys.stderr)
        imo = None if args.no_imo or sea_loads is not None else imo_check(model)
    indices = {"model": model.name, "maneuver": mv, **inputs,
               "approach_speed_m_s": float(traj.U0[0]), "L_m": traj.L, **_flat(ind)}
    if model.operation.tested is not None:  # the run's speed beside the tests'
        from pmmkit.models.coverage import speed_record

        indices["speed"] = speed_record(model, float(traj.U0[0]))
    if "propeller_rps" in traj.info:
        indices["propeller_rps"] = float(np.asarray(traj.info["propeller_rps"])[0])
    if imo is not None:
        indices["imo"] = imo
    if sea_loads is not None:
        indices["waves"] = _waves_record(sea_loads, model)
    said = list(dict.fromkeys(str(w.message) for w in caught))
    if said:  # what the command printed, kept for the report
        indices["warnings"] = said
    if checks is not None:
        indices["model_checks"] = checks.to_dict()
    mc = None
    if args.samples is not None:
        from pmmkit.cli.uncertainty import run_monte_carlo
        mc_inputs = {k: v for k, v in inputs.items() if k != "turns"}
        mc = run_monte_carlo(build, mv, mc_inputs, common, args.samples, args.seed,
                             imo=not args.no_imo and sea_loads is None,
                             sensitivity=args.sensitivity, sea_loads=sea_loads)
    if verbose:
        print(f"pmmkit: writing {args.out}", file=sys.stderr)
    dense = traj.refined(_refine_factor(traj, args.output_step))
    figure = None if getattr(args, "no_plots", False) else (
        lambda: _figure(model, mv, dense, ind, inputs, sea_loads))
    _write(Path(args.out), dense, json_ready(indices), mc, figure, mv,
           dpi=getattr(args, "dpi", None), svg=getattr(args, "svg", False),
           xlsx=getattr(args, "xlsx", False), ship=model.ship, helper=helper)
    if getattr(args, "quiet", False):
        print(f"written to {args.out}")
    else:
        _report(model, mv, indices, caught)
        if mc is not None:
            print(mc.text)
    return 0


def _mc_subtitle(indices: dict) -> str:
    """The manoeuvre of a Monte Carlo plot in words: rudder, side (or heading), speed."""
    parts = []
    if indices.get("rudder_deg") is not None:
        parts.append(f"{indices['rudder_deg']:g} deg rudder to {indices.get('side', '')}"
                     .rstrip(" to"))
    if indices.get("heading_deg") is not None:
        parts.append(f"switching at {indices['heading_deg']:g} deg")
    parts.append(f"U0 = {indices['approach_speed_m_s']:.3g} m/s, L = {indices['L_m']:g} m")
    return "; ".join(parts)


def _refine_factor(traj, output_step) -> int:
    """Output samples per integration step: a quarter of the step by default, or as many as
    --output-step asks (never coarser than the integration)."""
    if traj.t.size < 2:
        return 1
    step = float(traj.t[1] - traj.t[0])
    if output_step is None:
        return 4
    return max(1, int(math.ceil(step / output_step - 1e-9)))


def _in_waves(args, model):
    """The model in the sea of --waves with the coefficients of --wave-loads (a table for the
    model's ship, a hull file or a bundled hull by a method): (model in waves, SeaLoads)."""
    from pmmkit.models.wave_loads import SeaLoads, WaveLoadedModel
    from pmmkit.seakeeping.sea import parse_waves

    sea = parse_waves(args.waves, key="--waves")
    coefficients = _wave_coefficients(args, model)
    loads = SeaLoads(coefficients, sea, args.propulsion)
    return WaveLoadedModel(model, loads), loads


def _wave_coefficients(args, model):
    from pmmkit.seakeeping.coefficients import read_table
    from pmmkit.seakeeping.hull import bundled_hulls, load_hull

    src = args.wave_loads
    ship = model.ship
    if src is None:
        name = str(getattr(model, "name", "")).split(" ")[0]
        base = name.removesuffix("-model")
        if base not in bundled_hulls():
            raise InputError(f"--waves needs --wave-loads SOURCE for {model.name!r}: a "
                             "coefficient table (CSV), a ship TOML with the hull's particulars, "
                             f"or a bundled hull ({', '.join(bundled_hulls())})")
        src = base
    if str(src).lower().endswith(".csv"):
        return read_table(src, L=ship.L, B=ship.B, g=ship.g)
    from pmmkit.seakeeping.methods import from_hull
    return from_hull(load_hull(src), args.wave_method)


def _speed_loss(args, model) -> int:
    """--maneuver speed-loss: the steady speed at the calm-water propulsion in regular waves of
    one height against the wavelength (speed_in_waves.csv, indices.json, the plot)."""
    import numpy as np

    from pmmkit.cli.wave_loads import parse_values
    from pmmkit.outputs import atomic_directory
    from pmmkit.seakeeping.sea import _mu, wave_table
    from pmmkit.simulation.in_waves import speed_in_waves

    if args.waves is None:
        raise InputError("--maneuver speed-loss needs --waves H=...,from=... (the height and "
                         "direction; the wavelengths come from --lambda-over-L)")
    if args.propulsion != "rps":
        raise InputError(f"--maneuver speed-loss with --propulsion {args.propulsion}: the "
                         "speed is held at the approach by construction, so the loss would "
                         "read 0 at every wavelength; the speed loss is that of fixed "
                         "revolutions (--propulsion rps)", key="--propulsion")
    table = wave_table(args.waves, key="--waves")
    bad = [k for k in table if k not in ("H", "heading", "from", "depth")]
    if bad or "H" not in table:
        raise InputError(f"--maneuver speed-loss takes --waves H=..., heading= or from=, "
                         f"depth= (the periods follow --lambda-over-L); got {args.waves!r}",
                         key="--waves")
    chi0 = float(np.mod(-_mu(table.get("heading"), table.get("from")), 360.0))
    lam = np.array(parse_values(args.lambda_over_L or "0.3:2.0:0.1", "--lambda-over-L"))
    if np.any(lam <= 0):
        raise InputError("--lambda-over-L: wavelengths must be positive")
    W = _wave_coefficients(args, model)
    U0 = model.operation.U0 if args.speed is None else args.speed
    periods, U = speed_in_waves(model, W, table["H"], lam, heading_deg=chi0,
                                depth=table.get("depth"), propulsion=args.propulsion, U0=U0)
    knot = 1852.0 / 3600.0
    rows = ["lambda_over_L,period_s,speed_m_s,speed_kn,speed_loss_percent"] + [
        f"{a:.6g},{T:.6g},{u:.8g},{u / knot:.6g},{100 * (1 - u / U0):.6g}"
        for a, T, u in zip(lam, periods, U)]
    i = int(np.argmin(U))
    indices = {"model": model.name, "maneuver": "speed-loss", "approach_speed_m_s": U0,
               "wave_height_m": table["H"], "heading_deg": chi0,
               "lowest_speed_m_s": float(U[i]), "lowest_speed_lambda_over_L": float(lam[i]),
               "propulsion": args.propulsion, "source": W.source, "notes": list(W.notes)}
    out = Path(args.out)
    with atomic_directory(out) as tmp:
        (tmp / "speed_in_waves.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
        (tmp / "indices.json").write_text(json.dumps(indices, indent=2, allow_nan=False)
                                          + "\n", encoding="utf-8")
        if getattr(args, "xlsx", False):
            _xlsx(tmp / "speed-loss.xlsx", indices, {"speed_in_waves": (
                tmp / "speed_in_waves.csv", {"lambda_over_L": "-", "period_s": "s",
                                             "speed_m_s": "m/s", "speed_kn": "kn",
                                             "speed_loss_percent": "%"})})
        if not getattr(args, "no_plots", False):
            from pmmkit.reporting import plots, wave_plots
            fig = wave_plots.plot_speed_in_waves(
                {f"H = {table['H']:g} m, chi = {chi0:g} deg": (lam, U / knot)},
                title=f"{model.name}: steady speed in regular waves ({args.propulsion})",
                calm=U0 / knot)
            plots.save(fig, tmp / "speed_in_waves", svg=getattr(args, "svg", False),
                       dpi=plots.DEFAULT_DPI if args.dpi is None else args.dpi)
    if getattr(args, "quiet", False):
        print(f"written to {out}")
    else:
        print(f"{model.name}: steady speed in regular waves H = {table['H']:g} m, chi = "
              f"{chi0:g} deg, {args.propulsion}; from {U0:.4g} m/s in calm water, lowest "
              f"{U[i]:.4g} m/s ({100 * (1 - U[i] / U0):.3g} % less) at lambda/L "
              f"{lam[i]:.3g}\n  written to {out}")
    return 0


def _waves_record(loads, model) -> dict:
    """What indices.json says of the sea and the loads."""
    c = loads.coefficients
    return {"sea": loads.sea.describe(model.ship.L),
            "approach_heading_deg": loads.sea.approach_heading_deg,
            "wave_direction_deg": loads.wave_direction_deg, "propulsion": loads.propulsion,
            "source": c.source, "coefficients": c.describe(), "notes": list(c.notes),
            "imo": "not assessed: the IMO MSC.137(76) criteria are for calm water"}


def _straight(model, args, common, sea_loads):
    """A straight run with the rudder amidships for --duration (default 60 L/U0), and the
    steady speed of the surge balance in waves."""
    import numpy as np

    from pmmkit.simulation.manoeuvres import rudder_schedule
    U0 = model.operation.U0 if args.speed is None else args.speed
    duration = args.duration or 60.0 * model.ship.L / U0
    traj = rudder_schedule(model, [0.0], [0.0], duration=duration, U0=args.speed,
                           dt=args.step)
    ind = {"final_speed_m_s": np.array([float(np.hypot(traj.u[0, -1], traj.v[0, -1]))]),
           "duration_s": np.array([duration])}
    if sea_loads is not None:
        from pmmkit.simulation.in_waves import steady_speed
        ind["steady_speed_m_s"] = steady_speed(model, U0)
        ind["speed_loss_percent"] = 100 * (1 - ind["steady_speed_m_s"] / U0)
    return traj, ind, {"duration_s": duration}


def _figure(model, mv: str, traj, ind: dict, inputs: dict, sea_loads=None) -> list:
    """The plots of the manoeuvre as (file stem, function, args, kwargs), the function
    making the figure: the track with outlines and distances of a turn and its time history,
    heading, rudder and yaw rate of a zig-zag, the time history and track of the others.

    The function is :func:`_plot` and the arguments plain data, so that the plot process
    forked before the run (:mod:`pmmkit.reporting.plot_process`) can be handed them, and
    this process need not import matplotlib."""
    from pmmkit.simulation.indices import flat_indices, zigzag_peaks

    import numpy as np

    # the columns of Trajectory.to_frame, without pandas
    frame = {"t": traj.t, "x": traj.x[0], "y": traj.y[0], "psi": np.degrees(traj.psi[0]),
             "u": traj.u[0], "v": traj.v[0], "r": np.degrees(traj.r[0]),
             "U": np.hypot(traj.u[0], traj.v[0]), "delta": np.degrees(traj.delta[0])}
    name = model.ship.name
    scale = getattr(model.ship, "scale", None)
    U0 = float(traj.U0[0])
    if mv == "turning":
        sub = ("turning", inputs["rudder_deg"], None, inputs["side"], U0, traj.L, scale)
        waves = None
        if sea_loads is not None and "drift_vx_m_s" in ind:
            waves = {"mu_deg": sea_loads.wave_direction_deg,
                     "label": sea_loads.sea.describe().split(",")[0],
                     name: {"drift": (float(ind["drift_vx_m_s"][0]),
                                      float(ind["drift_vy_m_s"][0])),
                            "period_s": float(ind["turn_period_s"][0])}}
        return [("turning", _plot, ("plot_turning", sub, {name: frame}, traj.L),
                 dict(title=f"{model.name}: turning circle",
                      indices={name: flat_indices(ind)}, beam=getattr(model.ship, "B", None),
                      waves=waves)),
                ("turning_history", _plot, ("plot_turn_history", sub, frame),
                 dict(title=f"{model.name}: turning circle", U0=U0, L=traj.L))]
    if mv == "zigzag":
        sub = ("zigzag", inputs["rudder_deg"], inputs["heading_deg"], inputs["side"], U0,
               traj.L, scale)
        return [(mv, _plot, ("plot_zigzag", sub, {name: frame}),
                 dict(title=f"{model.name}: zig-zag",
                      overshoots={name: zigzag_peaks(ind, inputs["heading_deg"],
                                                     inputs["side"])},
                      heading=inputs["heading_deg"]))]
    return [(mv, _plot, ("plot_time_history", None, frame),
             dict(title=f"{model.name}: {mv}, U0 = {U0:.3g} m/s", L=traj.L))]


def _plot(function: str, subtitle: tuple | None, *args, **kwargs):
    """The figure ``pmmkit.reporting.plots.<function>(*args, **kwargs)``, with the subtitle
    ``plots.manoeuvre_subtitle(kind, rudder, heading, side, U0, L, ship)`` of ``subtitle``
    (the ship's scale last) when given: a module-level function, picklable with its data."""
    from types import SimpleNamespace

    from pmmkit.reporting import plots

    if subtitle is not None:  # (the ship as far as the subtitle reads it)
        *words, scale = subtitle
        kwargs["subtitle"] = plots.manoeuvre_subtitle(*words, SimpleNamespace(scale=scale))
    return getattr(plots, function)(*args, **kwargs)


def _write(out: Path, traj, indices: dict, mc=None, figure=None, mv: str = "manoeuvre", *,
           dpi=None, svg: bool = False, xlsx: bool = False, ship=None, helper=None) -> None:
    """Write the files together (pmmkit.outputs.atomic_directory: all or nothing); the
    figures in ``helper`` (a :class:`pmmkit.reporting.plot_process.PlotProcess`) when given
    and able, else here."""
    from pmmkit.outputs import atomic_directory

    with atomic_directory(out) as tmp:
        _trajectory_csv(traj, tmp / "trajectory.csv")
        (tmp / "indices.json").write_text(json.dumps(indices, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        if mc is not None:
            mc.write(tmp, traj, subtitle=_mc_subtitle(indices), ship=ship)
        if xlsx:
            _xlsx(tmp / f"{mv}.xlsx", indices, {"trajectory": (tmp / "trajectory.csv",
                                                               TRAJECTORY_UNITS),
                                                "samples": (tmp / "samples.csv", None),
                                                "band": (tmp / "band.csv", None)})
        if figure is not None:
            todo = [(tmp / stem, make, a, kw) for stem, make, a, kw in figure()]
            if helper is None or helper.draw(todo, dpi=dpi, svg=svg) is None:
                # deferred: matplotlib costs ~0.3 s to import, not paid with --no-plots
                from pmmkit.reporting.render import PlotJobs

                jobs = PlotJobs(dpi=dpi, svg=svg)  # (a turn's two figures on two cores)
                for path, make, a, kw in todo:
                    jobs.add(path, make, *a, **kw)
                jobs.run()


# units of the columns of trajectory.csv (the unit row of its sheet)
TRAJECTORY_UNITS = {"t": "s", "x": "m", "y": "m", "psi": "deg", "u": "m/s", "v": "m/s",
                    "r": "deg/s", "U": "m/s", "delta": "deg"}
# unit of an index from the end of its name (the names say their units: time_90_s, advance_L)
_INDEX_UNITS = (("_m_s", "m/s"), ("_deg_s", "deg/s"), ("_kn", "kn"), ("_deg", "deg"),
                ("_rad", "rad"), ("_percent", "%"), ("_rps", "1/s"), ("_s", "s"), ("_m", "m"),
                ("_L", "L (ship lengths)"), ("_prime", "-"))


def _index_rows(doc, prefix: str = "") -> list:
    """indices.json as rows (index, value, unit): nested tables flattened with dotted names,
    lists of words joined; numbers to the 10 significant digits of pmmkit's csv files."""
    rows = []
    for k, v in doc.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            rows += _index_rows(v, name + ".")
            continue
        if isinstance(v, (list, tuple)):
            v = "; ".join(str(x) for x in v)
        if isinstance(v, bool) or v is None:
            v = None if v is None else str(v).lower()
        elif isinstance(v, (int, float)):
            v = float(f"{v:.10g}") if math.isfinite(v) else str(v)
        leaf = name.rsplit(".", 1)[-1]
        unit = next((u for end, u in _INDEX_UNITS if leaf.endswith(end)), "")
        rows.append([name, v, unit])
    return rows


def _xlsx(path: Path, indices: dict, tables: dict) -> None:
    """--xlsx: the indices and the csv tables of the run as one workbook."""
    from pmmkit.io.workbook import Sheet, write_csv_workbook

    write_csv_workbook(path, {k: p for k, (p, _) in tables.items()},
                       units={k: u for k, (_, u) in tables.items() if u},
                       extra={"indices": Sheet(["index", "value", "unit"],
                                               _index_rows(indices))})


def _trajectory_csv(traj, path: Path) -> None:
    """trajectory.csv of batch member 0 (the columns of ``Trajectory.to_frame``), with numpy:
    a simulate process does not need pandas."""
    import numpy as np

    cols = ("t", "x", "y", "psi", "u", "v", "r", "U", "delta")
    data = np.column_stack([traj.t, traj.x[0], traj.y[0], np.degrees(traj.psi[0]), traj.u[0],
                            traj.v[0], np.degrees(traj.r[0]), np.hypot(traj.u[0], traj.v[0]),
                            np.degrees(traj.delta[0])])
    # the text pandas writes with float_format="%.10g": NaN (after a divergence) as empty
    text = np.char.mod("%.10g", data)
    text[np.isnan(data)] = ""
    lines = [",".join(cols)] + [",".join(row) for row in text.tolist()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _report(model, mv, ind, caught) -> None:
    lines = [f"{model.name}: {mv}, U0 = {ind['approach_speed_m_s']:.4g} m/s"]
    if "propeller_rps" in ind:
        lines.append(f"  propeller at the self-propulsion point: {ind['propeller_rps']:.4g} rps "
                     f"({60 * ind['propeller_rps']:.4g} rpm)")
    keys = {"turning": ("advance_L", "transfer_L", "tactical_diameter_L", "steady_diameter_L",
                        "time_90_s", "time_180_s", "speed_ratio"),
            "zigzag": ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg",
                       "time_overshoot_1_s", "initial_turning_time_s", "period_s"),
            "course-keeping": ("overshoot_deg", "time_to_heading_s", "settling_time_s",
                               "final_heading_error_deg"),
            "pull-out": ("r_prime_release", "residual_r_prime"),
            "straight": ("final_speed_m_s", "steady_speed_m_s", "speed_loss_percent")}.get(mv, ())
    if "drift_speed_m_s" in ind:
        keys = keys + ("drift_speed_m_s", "drift_direction_deg", "turn_period_s")
    for k in keys:
        v = ind.get(k)
        lines.append(f"  {k} = {v:.4g}" if v is not None else f"  {k} = n/a")
    if "imo" in ind:
        lines += _imo_lines(ind["imo"])
    if "waves" in ind:
        w = ind["waves"]
        lines.append(f"  in {w['sea']}; {w['source']}; propulsion: {w['propulsion']}")
        lines.append(f"  IMO MSC.137(76): {w['imo']}")
    for msg in dict.fromkeys(str(w.message) for w in caught):
        lines.append(f"  warning: {msg}")
    print("\n".join(lines))


def _imo_lines(imo: dict) -> list[str]:
    """The IMO criteria of a run in words: one line of the verdicts (the words of
    :func:`pmmkit.simulation.imo.verdict`, counted), then each criterion with its verdict."""
    # deferred like the command's other stages (pmmkit --help loads none)
    from pmmkit.simulation.imo import NOT_ASSESSED, criterion_verdict, tally_text

    lines = [f"  IMO MSC.137(76) (full scale, worse of both sides; L/V = "
             f"{imo['L_over_V_s']['value']:.3g} s): {tally_text(imo)}"]
    for k, c in imo.items():
        if c.get("limit") is None:
            continue
        v = criterion_verdict(c)
        src = f" [{c['test']}, {c['side']}]" if c.get("test") and c.get("side") else ""
        value = f"{c['value']:.3g}" if c.get("value") is not None else "n/a"
        why = f": {v.reason}" if v.word == NOT_ASSESSED else ""
        lines.append(f"    {k}: {value} (limit {c['limit']:.3g}) {v.word}{src}{why}")
    return lines
