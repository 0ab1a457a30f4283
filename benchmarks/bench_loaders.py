"""Speed of pmmkit.io.load_record against pandas.read_csv(engine="pyarrow"), run by hand.

    python benchmarks/bench_loaders.py [--rows 100000 1000000] [--files 4] [--rounds 9]
                                       [--ab OLD_TREE] [--results FILE]

Issue 24: loading a CSV force record <= 1.0x ``pandas.read_csv(path, engine="pyarrow")`` of the
same file, at 1e5 and at 1e6 samples per file. For each size a CSV is written as
``benchmarks/bench_analyze.py`` writes its campaign (``time,Fx,Fy,Mz,y,psi``: time to 9 and the
channels to 8 significant digits, pyarrow's writer), and ``--files`` copies of it are loaded
one after the other, every result kept (as a campaign keeps its records: the memory is new,
not the pages of the record freed just before), by

* pandas: ``pandas.read_csv(path, engine="pyarrow")`` -> float64 numpy columns;
* pmmkit: ``load_record(path, channels=...)``: sniffing, mapping, units, NaN/duplicate checks,
  ForceRecord.

The two are timed alternately (pandas, pmmkit, pandas, ...) for ``--rounds`` rounds; each
round gives the wall time and the CPU time (``time.process_time``: every thread of the
process) of each, and the ratio pmmkit / pandas of that round. Reported: the median of the
per-round ratios (the machine's speed drifts; a pair of neighbouring times shares it) and the
ratio of the least times. pyarrow parses on every core, so on a shared machine the wall time
depends on what else runs; the CPU time does less.

``--ab OLD_TREE`` times the same loads by another checkout (e.g. ``git worktree add --detach
../old 919dfcb``) against this one: each round starts one fresh interpreter per tree, with
PYTHONPATH to it, the trees in turn (old, new, old, ...); each child loads the files 3 times
and reports its least wall and CPU time; the per-round ratios new / old are reported as above.

A whitespace table and an OpenFOAM force.dat/moment.dat pair of the same samples are timed too
(pmmkit only; the pyarrow engine of pandas reads neither as written).

``--campaign TOML`` times instead the issue's own files: a campaign written by
``benchmarks/bench_analyze.py`` (e.g. ``--runs 10 --samples 1000000``; its csv/campaign.toml),
every run's ``Run.load()`` against pandas on the run's file, all runs in a row, the two in turn
for ``--rounds`` rounds (ratios as above). With ``--ab`` each tree does that in ``--ab-rounds``
fresh interpreters, the trees in turn; the median over its interpreters of each one's median
ratio is reported per tree.

Results go to the terminal and, with ``--results``, are appended to that file (markdown).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import io
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# (this directory is on sys.path when a benchmark runs as a script)
from bench_analyze import _round_sig  # records rounded as bench_analyze.py writes them

ROOT = Path(__file__).resolve().parents[1]
NAMES = ["time", "Fx", "Fy", "Mz", "y", "psi"]
CHANNELS = {"time": "time", "X": "Fx", "Y": "Fy", "N": "Mz", "y": "y",
            "psi": {"column": "psi", "unit": "deg"}}


def write_files(d: Path, n_rows: int, n_files: int) -> dict[str, list[Path]]:
    """The CSV copies, a whitespace table and an OpenFOAM directory of n_rows samples."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.005, 0.015, n_rows))
    cols = [_round_sig(t, 9)] + [_round_sig(rng.normal(m, s, n_rows), 8)
                                 for m, s in ((-50, 5), (0, 20), (0, 30), (0, 0.5), (0, 10))]
    buf = io.BytesIO()
    pacsv.write_csv(pa.table({f"c{i}": c for i, c in enumerate(cols)}), buf,
                    write_options=pacsv.WriteOptions(include_header=False, delimiter=",",
                                                     quoting_style="none"))
    text = (",".join(NAMES) + "\n").encode() + buf.getvalue()
    csvs = []
    for k in range(n_files):
        p = d / f"run{k}.csv"
        p.write_bytes(text)
        csvs.append(p)
    data = np.column_stack(cols)
    ws = d / "run.dat"
    with open(ws, "w") as f:
        f.write(" ".join(NAMES) + "\n")
        np.savetxt(f, data, fmt="%.9g", delimiter="   ")
    of = d / "forces" / "0"
    of.mkdir(parents=True)
    for name in ("force", "moment"):
        with open(of / f"{name}.dat", "w") as f:
            f.write(f"# {name.title()}\n# CofR : (0 0 0)\n#\n# Time\ttotal_x total_y "
                    "total_z\tpressure_x pressure_y pressure_z\tviscous_x viscous_y "
                    "viscous_z\n")
            np.savetxt(f, np.column_stack([t] + [data[:, 1:4]] * 3), fmt="%.9g")
    return {"csv": csvs, "whitespace": [ws], "openfoam": [of.parent]}


def pandas_load(path: Path) -> list:
    """The yardstick: pandas' pyarrow engine, float64 numpy columns."""
    import pandas as pd

    df = pd.read_csv(path, engine="pyarrow")
    return [df[c].to_numpy(np.float64) for c in df.columns]


def pmmkit_load(path: Path):
    from pmmkit.io import load_record

    return load_record(path, channels=None if path.is_dir() else CHANNELS)


def timed(fn, files) -> tuple[float, float]:
    """(wall, CPU) seconds to load every file, the results kept until the end."""
    gc.collect()
    w0, c0 = time.perf_counter(), time.process_time()
    kept = [fn(p) for p in files]
    w, c = time.perf_counter() - w0, time.process_time() - c0
    del kept
    return w, c


def alternate(files, rounds: int) -> dict:
    """pandas and pmmkit timed in turn; per-round ratios and the least times."""
    for fn in (pandas_load, pmmkit_load):  # warm: imports, page cache, memory pools
        timed(fn, files[:1])
    pd_w, pd_c, pm_w, pm_c = [], [], [], []
    for _ in range(rounds):
        w, c = timed(pandas_load, files)
        pd_w.append(w)
        pd_c.append(c)
        w, c = timed(pmmkit_load, files)
        pm_w.append(w)
        pm_c.append(c)
    pd_w, pd_c, pm_w, pm_c = map(np.array, (pd_w, pd_c, pm_w, pm_c))
    return {"pandas_wall": pd_w.min(), "pandas_cpu": pd_c.min(), "pmmkit_wall": pm_w.min(),
            "pmmkit_cpu": pm_c.min(), "ratio_wall": float(np.median(pm_w / pd_w)),
            "ratio_cpu": float(np.median(pm_c / pd_c)),
            "ratio_wall_least": pm_w.min() / pd_w.min(),
            "ratio_cpu_least": pm_c.min() / pd_c.min()}


_CHILD = """
import gc, json, sys, time
from pathlib import Path
from pmmkit.io import load_record
import pmmkit
files = [Path(p) for p in json.loads(sys.argv[1])]
ch = json.loads(sys.argv[2])
load_record(files[0], channels=ch)
ws, cs = [], []
for _ in range(3):
    gc.collect()
    w0, c0 = time.perf_counter(), time.process_time()
    kept = [load_record(p, channels=ch) for p in files]
    ws.append(time.perf_counter() - w0)
    cs.append(time.process_time() - c0)
    del kept
print(json.dumps({"wall": min(ws), "cpu": min(cs), "module": pmmkit.__file__}))
"""


def ab(files, old_tree: str, rounds: int) -> dict:
    """This tree against old_tree: fresh interpreters in turn, per-round ratios new / old."""
    trees = {"old": str(Path(old_tree).resolve()), "new": str(ROOT)}
    res: dict[str, list] = {"old": [], "new": []}
    for _ in range(rounds):
        for name in ("old", "new"):
            env = dict(os.environ, PYTHONPATH=trees[name])
            out = subprocess.run([sys.executable, "-c", _CHILD,
                                  json.dumps([str(p) for p in files]), json.dumps(CHANNELS)],
                                 capture_output=True, text=True, env=env, check=True,
                                 cwd=files[0].parent)  # (not a tree: sys.path[0])
            got = json.loads(out.stdout.strip().splitlines()[-1])
            if not got["module"].startswith(trees[name]):
                raise RuntimeError(f"{name}: imported {got['module']}, not {trees[name]}")
            res[name].append(got)
    ow = np.array([r["wall"] for r in res["old"]])
    nw = np.array([r["wall"] for r in res["new"]])
    oc = np.array([r["cpu"] for r in res["old"]])
    nc = np.array([r["cpu"] for r in res["new"]])
    return {"old_wall": ow.min(), "new_wall": nw.min(), "old_cpu": oc.min(),
            "new_cpu": nc.min(), "ratio_wall": float(np.median(nw / ow)),
            "ratio_cpu": float(np.median(nc / oc))}


def campaign_rounds(toml: str, rounds: int) -> dict:
    """Every run of a campaign loaded (kept) against pandas on the runs' files, in turn."""
    from pmmkit.campaign import load_campaign

    files = [r.file for r in load_campaign(toml).runs]

    def pandas_all(_):
        return [pandas_load(p) for p in files]

    def pmmkit_all(_):
        return [r.load() for r in load_campaign(toml).runs]

    pandas_all(None), pmmkit_all(None)  # warm
    w = {"pandas": [], "pmmkit": []}
    c = {"pandas": [], "pmmkit": []}
    for _ in range(rounds):
        for name, fn in (("pandas", pandas_all), ("pmmkit", pmmkit_all)):
            tw, tc = timed(fn, [None])
            w[name].append(tw)
            c[name].append(tc)
    pw, mw, pc, mc = (np.array(x) for x in (w["pandas"], w["pmmkit"], c["pandas"], c["pmmkit"]))
    return {"runs": len(files), "mb": sum(p.stat().st_size for p in files) / 1e6,
            "pandas_wall": pw.min(), "pmmkit_wall": mw.min(), "pandas_cpu": pc.min(),
            "pmmkit_cpu": mc.min(), "ratio_wall": float(np.median(mw / pw)),
            "ratio_cpu": float(np.median(mc / pc))}


def campaign_report(args) -> list[str]:
    """The --campaign table: this tree in-process, and with --ab each tree in children."""
    rows = []
    trees = {"this tree": str(ROOT)}
    if args.ab:
        trees = {f"{_commit(args.ab)} (old)": str(Path(args.ab).resolve()),
                 f"{_commit(str(ROOT))} (this tree)": str(ROOT)}
    got: dict[str, list] = {k: [] for k in trees}
    for _ in range(args.ab_rounds if args.ab else 1):
        for name, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=tree)
            out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--_campaign",
                                  str(args.campaign), str(args.rounds), tree],
                                 capture_output=True, text=True, env=env, check=True,
                                 cwd=Path(args.campaign).parent)
            got[name].append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(name, got[name][-1], flush=True)
    for name, res in got.items():
        med = {k: float(np.median([r[k] for r in res])) for k in res[0]}
        rows.append(f"| {name} | {len(res)} | {res[0]['runs']} | {res[0]['mb']:.0f} | "
                    f"{med['pandas_wall']:.2f} | {med['pmmkit_wall']:.2f} | "
                    f"**{med['ratio_wall']:.2f}** ({min(r['ratio_wall'] for r in res):.2f}-"
                    f"{max(r['ratio_wall'] for r in res):.2f}) | {med['pandas_cpu']:.2f} | "
                    f"{med['pmmkit_cpu']:.2f} | **{med['ratio_cpu']:.2f}** "
                    f"({min(r['ratio_cpu'] for r in res):.2f}-"
                    f"{max(r['ratio_cpu'] for r in res):.2f}) |")
    return [f"Campaign `{args.campaign}`: every run's load against pandas on its file, all runs "
            f"in a row, {args.rounds} rounds in turn per interpreter; per tree the median over "
            "its interpreters (the range of their median ratios in brackets); times in s for "
            "all runs, the least of the rounds:", "",
            "| tree | interpreters | runs | files MB | pandas wall | pmmkit wall | wall ratio | "
            "pandas CPU | pmmkit CPU | CPU ratio |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"] + rows


def machine() -> str:
    import pandas as pd
    import pyarrow as pa

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, numpy "
            f"{np.__version__}, pandas {pd.__version__}, pyarrow {pa.__version__}; load "
            f"average (1/5/15 min) {load}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[100_000, 1_000_000])
    ap.add_argument("--files", type=int, default=4, help="CSV files loaded per timing")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--ab", metavar="OLD_TREE", help="checkout to time the loads against")
    ap.add_argument("--ab-rounds", type=int, default=5)
    ap.add_argument("--campaign", type=Path,
                    help="a bench_analyze.py campaign.toml (csv) to time instead of --rows")
    ap.add_argument("--results", type=Path, help="markdown file to append the results to")
    ap.add_argument("--_campaign", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._campaign:
        toml, rounds, tree = args._campaign
        import pmmkit

        if not pmmkit.__file__.startswith(tree):
            raise RuntimeError(f"imported {pmmkit.__file__}, not {tree}")
        print(json.dumps(campaign_rounds(toml, int(rounds))))
        return 0
    if args.campaign:
        text = "\n".join([f"Machine: {machine()} (at the start)", ""] + campaign_report(args)
                         + ["", "Load average at the end: "
                            + " / ".join(f"{x:.2f}" for x in os.getloadavg())]) + "\n"
        print(text)
        if args.results:
            stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            with open(args.results, "a") as f:
                f.write(f"\n### The issue's campaign files ({stamp})\n\n" + text)
        return 0

    lines = [f"Machine: {machine()} (at the start)", "",
             f"{args.files} CSV files per timing, loaded in a row and kept; {args.rounds} "
             "rounds, pandas and pmmkit in turn. Times are the least of the rounds, in ms per "
             "file; the ratios pmmkit / pandas are the median of the per-round ratios (the "
             "ratio of the least times in brackets).", "",
             "| rows per file | file MB | pandas wall | pmmkit wall | wall ratio | pandas CPU "
             "| pmmkit CPU | CPU ratio |", "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    extra, abl = [], []
    for n in args.rows:
        with tempfile.TemporaryDirectory(prefix="pmmkit-bench-loaders-") as d:
            files = write_files(Path(d), n, args.files)
            mb = files["csv"][0].stat().st_size / 1e6
            r = alternate(files["csv"], args.rounds)
            k = args.files
            lines.append(f"| {n} | {mb:.1f} | {r['pandas_wall'] / k * 1e3:.1f} | "
                         f"{r['pmmkit_wall'] / k * 1e3:.1f} | **{r['ratio_wall']:.2f}** "
                         f"({r['ratio_wall_least']:.2f}) | {r['pandas_cpu'] / k * 1e3:.1f} | "
                         f"{r['pmmkit_cpu'] / k * 1e3:.1f} | **{r['ratio_cpu']:.2f}** "
                         f"({r['ratio_cpu_least']:.2f}) |")
            print(lines[-1], flush=True)
            for label in ("whitespace", "openfoam"):
                best = min(timed(pmmkit_load, files[label]) for _ in range(3))
                extra.append(f"| {n} | {label} | {best[0] * 1e3:.1f} | {best[1] * 1e3:.1f} |")
                print(extra[-1], flush=True)
            if args.ab:
                a = ab(files["csv"], args.ab, args.ab_rounds)
                abl.append(f"| {n} | {a['old_wall'] / k * 1e3:.1f} | "
                           f"{a['new_wall'] / k * 1e3:.1f} | **{a['ratio_wall']:.2f}** | "
                           f"{a['old_cpu'] / k * 1e3:.1f} | {a['new_cpu'] / k * 1e3:.1f} | "
                           f"**{a['ratio_cpu']:.2f}** |")
                print(abl[-1], flush=True)
    lines += ["", "pmmkit alone, other layouts (least of 3, ms per file):", "",
              "| rows | layout | wall | CPU |", "|---:|---|---:|---:|"] + extra
    if abl:
        lines += ["", f"Against `{args.ab}` ({_commit(args.ab)}), {args.ab_rounds} rounds of a "
                  "fresh interpreter per tree in turn, each the least of 3 loads of the files; "
                  "ms per file, ratios new / old the median of the per-round ratios:", "",
                  "| rows per file | old wall | new wall | wall ratio | old CPU | new CPU | "
                  "CPU ratio |", "|---:|---:|---:|---:|---:|---:|---:|"] + abl
    lines += ["", f"Load average at the end: {' / '.join(f'{x:.2f}' for x in os.getloadavg())}"]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.results:
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        with open(args.results, "a") as f:
            f.write(f"\n## The record parser against pandas ({stamp}, "
                    f"benchmarks/bench_loaders.py, {_commit(str(ROOT))})\n\n" + text)
    return 0


def _commit(tree: str) -> str:
    try:
        return subprocess.run(["git", "-C", tree, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


if __name__ == "__main__":
    sys.exit(main())
