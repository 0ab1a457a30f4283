"""What each plot of pmmkit.reporting costs on the demo's data (run by hand; issue 24, plots).

    python benchmarks/bench_plots.py [--repeat 3] [--only fit_] [--profile NAME] [--out DIR]
                                     [--fresh]

The demo's study (the three bundled S175 campaigns on the S175 base model, its three
manoeuvres) is analysed and simulated once; then every figure the demo, ``analyze`` and
``simulate`` write is made and saved ``--repeat`` times in this process, through the public
plot functions only (so the same script times an older tree: ``PYTHONPATH=/work/main python
benchmarks/bench_plots.py``). Per figure: the median time to build it (the plot function)
and to save it (draw + PNG, :func:`pmmkit.reporting.plots.save`), in ms of CPU time of the
process (serial; a shared machine's load does not enter it); per kind of figure
the sum over the demo's figures of that kind. ``--profile NAME`` prints a cProfile of the
figures whose name starts with NAME. ``--out DIR`` keeps the PNG files (to compare two trees
pixel by pixel: ``--compare DIR_A DIR_B``). The figures are made as PlotJobs makes them, inside
``plots.figure_templates()`` where the tree has it (a figure of a layout made before is filled
again); ``--fresh``: every figure made anew.

``--whole TREE_A TREE_B [--runs 5] [--commands NAME,...]`` times the whole processes of the
issue (``pmmkit demo``, ``analyze`` of the bundled s175_deep_calm, ``simulate kvlcc2`` (its
turn and the IMO runs), ``simulate s175 --rudder 10`` and ``simulate`` of the seed's
derivative table on ``--base s175``, each with and without plots; ``--commands`` picks some
by the names of :data:`COMMANDS`) with each tree on the path in turn; results in
benchmarks/results_plots.md.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import os
import platform
import pstats
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path


def demo_study():
    """The demo's study, analysed and simulated (what ``pmmkit demo`` plots)."""
    from pmmkit.cli.demo import DEMO_CONDITIONS, demo_manoeuvres
    from pmmkit.datasets import dataset_path
    from pmmkit.study import Study

    campaigns = [dataset_path("campaigns", c, "campaign.toml") for c in DEMO_CONDITIONS]
    study = Study(campaigns, base="s175", manoeuvres=demo_manoeuvres())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study.analyse()
        study.simulate()
    return study


def jobs(study) -> list[tuple[str, str, object]]:
    """(kind, file name, a function making the figure) of every figure of the demo, with
    ``simulate``'s turning plots of the first condition's 10 deg turn."""
    from pmmkit.kinds import PERIODIC_KINDS
    from pmmkit.reporting import fit_plots, plots
    from pmmkit.simulation.indices import flat_indices, zigzag_peaks
    from pmmkit.study import PLOT_REFINE

    out = []
    for key, a in zip(study.keys, study.analyses.values()):
        pmm = {r.label for r in a.results.runs if r.omega is not None and r.harmonics}
        for run in a.campaign.runs:
            if run.label in pmm and run.label in a.records:
                out.append(("fit_<run>", f"{key}/fit_{run.label}",
                            lambda a=a, lab=run.label: fit_plots.plot_run(a, lab)))
        for kind in PERIODIC_KINDS:
            out.append(("cycles_<kind>", f"{key}/cycles_{kind}",
                        lambda a=a, k=kind: fit_plots.plot_cycles(a, k)))
        for kind in ("pure_sway", "pure_yaw"):
            out.append(("amplitude_<kind>", f"{key}/amplitude_{kind}",
                        lambda a=a, k=kind: fit_plots.plot_amplitudes(a, k)))
        out.append(("yaw_drift_vs_r", f"{key}/yaw_drift_vs_r",
                    lambda a=a: fit_plots.plot_yaw_drift(a)))
        for i, (name, _) in enumerate(fit_plots.plot_static(a)):
            out.append(("fit_<static kind>", f"{key}/{name}",
                        lambda a=a, i=i: fit_plots.plot_static(a)[i][1]))
    cmp = study.compare()
    linear = cmp[cmp["name"].isin(["Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot",
                                   "Nrdot"])]
    out.append(("derivatives_linear", "derivatives_linear",
                lambda: plots.plot_derivatives(linear, study.names, title="S175: linear")))
    model = next(iter(study.models.values()))
    for m in study.manoeuvres:
        trajs = {n: r[m.key][0].refined(PLOT_REFINE).to_frame(0)
                 for n, r in study.results.items()}
        inds = {n: flat_indices(r[m.key][1]) for n, r in study.results.items()}
        first = next(iter(study.results.values()))[m.key][0]
        sub = plots.manoeuvre_subtitle(m.kind, m.rudder, m.heading, m.side,
                                       float(first.U0[0]), first.L, model.ship)
        if m.kind == "turning":
            out.append(("turning (study)", m.key, lambda t=trajs, i=inds, L=first.L, s=sub:
                        plots.plot_turning(t, L, title="S175: turn", indices=i,
                                           beam=model.ship.B, subtitle=s)))
            one = next(iter(trajs))
            out.append(("turning (simulate)", "simulate/turning",
                        lambda t=trajs, i=inds, L=first.L, s=sub, o=one:
                        plots.plot_turning({o: t[o]}, L, title="S175: turn",
                                           indices={o: i[o]}, beam=model.ship.B,
                                           subtitle=s)))
            out.append(("turning_history (simulate)", "simulate/turning_history",
                        lambda t=trajs[one], L=first.L, s=sub, U0=float(first.U0[0]):
                        plots.plot_turn_history(t, title="S175: turn", U0=U0, L=L,
                                                subtitle=s)))
            out.append(("time_history", "simulate/time_history",
                        lambda t=trajs[one], L=first.L:
                        plots.plot_time_history(t, title="S175: turn", L=L)))
        else:
            peaks = {n: zigzag_peaks(r[m.key][1], m.heading or m.rudder, m.side)
                     for n, r in study.results.items()}
            out.append(("zigzag", m.key, lambda t=trajs, p=peaks, h=m.heading or m.rudder,
                        s=sub: plots.plot_zigzag(t, title="S175: zig-zag", overshoots=p,
                                                 heading=h, subtitle=s)))
    return out


def time_jobs(todo, repeat: int, directory: Path, clock=time.process_time,
              templates: bool = True) -> list[tuple[str, str, float, float]]:
    """(kind, name, mean build ms, mean save ms) of each job, CPU time of this process
    (``clock``: a shared machine's load does not enter it). With ``templates`` the figures
    are made inside ``plots.figure_templates()`` as PlotJobs makes them (where the tree has
    it): a figure of a layout made before in the run is filled again, not made."""
    from pmmkit.reporting import plots

    try:  # the garbage collector as PlotJobs has it while a figure is made (this tree)
        from pmmkit.reporting.render import _young_garbage
    except ImportError:  # an older tree
        _young_garbage = contextlib.nullcontext
    kept = getattr(plots, "figure_templates", None) if templates else None
    with contextlib.nullcontext() if kept is None else kept():
        return _time_jobs(todo, repeat, directory, clock, _young_garbage)


def _time_jobs(todo, repeat, directory, clock, _young_garbage):
    from pmmkit.reporting import plots

    rows = []
    for kind, name, make in todo:
        build, save = [], []
        for _ in range(repeat):
            t0 = clock()
            with _young_garbage():
                fig = make()
                t1 = clock()
                if fig is None:
                    break
                plots.save(fig, directory / name)
                del fig
            t2 = clock()  # (the collection after the figure counted in its save)
            build.append(t1 - t0)
            save.append(t2 - t1)
        if build:
            # the mean, not the median: a full collection of the garbage collector is part
            # of the cost of the figures that set it off
            rows.append((kind, name, 1e3 * statistics.fmean(build),
                         1e3 * statistics.fmean(save)))
    return rows


def table(rows) -> str:
    kinds = {}
    for kind, _, b, s in rows:
        k = kinds.setdefault(kind, [0, 0.0, 0.0])
        k[0] += 1
        k[1] += b
        k[2] += s
    total = sum(b + s for _, _, b, s in rows)
    lines = ["| figure kind | figures | build (ms) | draw + PNG (ms) | total (ms) | share |",
             "|---|---:|---:|---:|---:|---:|"]
    for kind, (n, b, s) in sorted(kinds.items(), key=lambda kv: -(kv[1][1] + kv[1][2])):
        lines.append(f"| {kind} | {n} | {b:.0f} | {s:.0f} | {b + s:.0f} | "
                     f"{100 * (b + s) / total:.0f} % |")
    lines.append(f"| **all** | {len(rows)} | {sum(r[2] for r in rows):.0f} | "
                 f"{sum(r[3] for r in rows):.0f} | {total:.0f} | 100 % |")
    return "\n".join(lines)


def compare(dir_a: Path, dir_b: Path) -> int:
    """Pixel comparison of the PNG files of two runs: the share of pixels that differ."""
    import numpy as np
    from PIL import Image

    worst = 0.0
    for pa in sorted(dir_a.rglob("*.png")):
        pb = dir_b / pa.relative_to(dir_a)
        if not pb.exists():
            print(f"{pa.relative_to(dir_a)}: missing in {dir_b}")
            worst = 1.0
            continue
        a = np.asarray(Image.open(pa).convert("RGB"), dtype=int)
        b = np.asarray(Image.open(pb).convert("RGB"), dtype=int)
        if a.shape != b.shape:
            print(f"{pa.relative_to(dir_a)}: size {a.shape} != {b.shape}")
            worst = 1.0
            continue
        diff = np.abs(a - b).max(axis=2)
        share = float(np.mean(diff > 0))
        worst = max(worst, share)
        print(f"{pa.relative_to(dir_a)}: {100 * share:.3f} % of pixels differ, "
              f"largest difference {diff.max()}")
    print(f"largest share of differing pixels: {100 * worst:.3f} %")
    return 0


def _tree() -> Path:
    import pmmkit

    return Path(pmmkit.__file__).resolve().parent.parent


#: the whole processes of issue 24 (arguments after ``pmmkit``; OUT is replaced each run)
COMMANDS = {
    "demo": ["demo", "--out", "OUT", "-q"],
    "demo --no-plots": ["demo", "--out", "OUT", "-q", "--no-plots"],
    "analyze": ["analyze", "CAMPAIGN", "--out", "OUT", "-q"],
    "analyze --no-plots": ["analyze", "CAMPAIGN", "--out", "OUT", "-q", "--no-plots"],
    "simulate": ["simulate", "s175", "--rudder", "10", "--out", "OUT", "-q"],
    "simulate --no-plots": ["simulate", "s175", "--rudder", "10", "--out", "OUT", "-q",
                            "--no-plots"],
    "simulate kvlcc2": ["simulate", "kvlcc2", "--out", "OUT", "-q"],
    "simulate kvlcc2 --no-plots": ["simulate", "kvlcc2", "--out", "OUT", "-q", "--no-plots"],
    "simulate TABLE": ["simulate", "TABLE", "--base", "s175", "--out", "OUT", "-q"],
    "simulate TABLE --no-plots": ["simulate", "TABLE", "--base", "s175", "--out", "OUT", "-q",
                                  "--no-plots"],
}


def whole(trees: list[Path], runs: int, names: list[str] | None = None) -> int:
    """Each command of :data:`COMMANDS` in a fresh process per tree, the trees in turn (A B A
    B ...); median wall and CPU seconds (user + system of the process and its children,
    ``os.wait4``) per tree and the ratio to the first tree."""
    import shutil
    import subprocess

    root = Path(__file__).resolve().parent.parent
    campaign = root / "datasets" / "campaigns" / "s175_deep_calm" / "campaign.toml"
    table = root / "datasets" / "s175_seed" / "deep_calm"
    unknown = sorted(set(names or ()) - set(COMMANDS))
    if unknown:
        print(f"no such command: {', '.join(unknown)}; commands: {', '.join(COMMANDS)}",
              file=sys.stderr)
        return 2
    print(f"| command | {' | '.join(f'{t} wall (s) | cpu (s)' for t in trees)} | "
          f"wall {trees[-1].name} / {trees[0].name} |")
    print("|---|" + "---:|---:|" * len(trees) + "---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in COMMANDS.items():
            if names and name not in names:
                continue
            wall = {t: [] for t in trees}
            cpu = {t: [] for t in trees}
            for _ in range(runs):
                for t in trees:
                    out = Path(tmp) / "out"
                    shutil.rmtree(out, ignore_errors=True)
                    argv = [a.replace("OUT", str(out)).replace("CAMPAIGN", str(campaign))
                            .replace("TABLE", str(table)) for a in args]
                    env = {**os.environ, "PYTHONPATH": str(t)}
                    t0 = time.perf_counter()
                    # cwd: not a tree (``-m`` puts the working directory first on the path,
                    # before PYTHONPATH: run from a worktree, every tree would be that one)
                    proc = subprocess.Popen([sys.executable, "-m", "pmmkit", *argv], env=env,
                                            cwd=tmp, stdout=subprocess.DEVNULL,
                                            stderr=subprocess.DEVNULL)
                    _, status, usage = os.wait4(proc.pid, 0)
                    wall[t].append(time.perf_counter() - t0)
                    # the process's own CPU and that of the children it waited for
                    cpu[t].append(usage.ru_utime + usage.ru_stime)
            med = {t: (statistics.median(wall[t]), statistics.median(cpu[t])) for t in trees}
            ratio = med[trees[-1]][0] / med[trees[0]][0]
            print(f"| `pmmkit {name}` | "
                  + " | ".join(f"{med[t][0]:.2f} | {med[t][1]:.2f}" for t in trees)
                  + f" | {ratio:.2f} |", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="", help="figures whose file name starts with this")
    ap.add_argument("--profile", default=None, metavar="NAME")
    ap.add_argument("--sort", default="cumulative", help="order of the profile")
    ap.add_argument("--lines", type=int, default=45, help="lines of the profile")
    ap.add_argument("--out", type=Path, default=None, help="keep the PNG files here")
    ap.add_argument("--fresh", action="store_true", help="every figure made anew (not "
                    "filled into a kept figure of its layout, as PlotJobs does)")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("DIR_A", "DIR_B"))
    ap.add_argument("--whole", nargs="+", type=Path, metavar="TREE",
                    help="time the whole processes of the issue with each tree on the path")
    ap.add_argument("--runs", type=int, default=5, help="runs per tree (--whole)")
    ap.add_argument("--commands", default="", help="--whole: these commands only (names of "
                    "COMMANDS, comma-separated)")
    args = ap.parse_args(argv)
    if args.compare:
        return compare(*args.compare)
    if args.whole:
        return whole(args.whole, args.runs,
                     [c.strip() for c in args.commands.split(",") if c.strip()] or None)
    t0 = time.perf_counter()
    study = demo_study()
    todo = [j for j in jobs(study) if j[1].split("/")[-1].startswith(args.only)
            or j[1].startswith(args.only)]
    print(f"demo study analysed and simulated in {time.perf_counter() - t0:.1f} s; "
          f"{len(todo)} figures", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.out or Path(tmp)
        if args.profile is not None:
            sel = [j for j in todo if j[1].split("/")[-1].startswith(args.profile)]
            time_jobs(sel[:1], 1, directory)  # warm (fonts, caches)
            prof = cProfile.Profile()
            prof.enable()
            time_jobs(sel, 1, directory)
            prof.disable()
            pstats.Stats(prof).sort_stats(args.sort).print_stats(args.lines)
            return 0
        time_jobs(todo[:1], 1, directory)  # the first figure loads the fonts: not counted
        rows = time_jobs(todo, args.repeat, directory, templates=not args.fresh)
    print(f"Per-plot CPU time on the demo's data (mean of {args.repeat}; Python "
          f"{platform.python_version()}, {platform.platform()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}; tree {_tree()})")
    print()
    print(table(rows))
    print()
    print("| figure | build (ms) | draw + PNG (ms) |")
    print("|---|---:|---:|")
    for _, name, b, s in rows:
        print(f"| {name} | {b:.0f} | {s:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
