"""Dask check: a batch of turning circles on a 2-worker LocalCluster against the same batch in
one process, with Dask's default worker environment and with pmmkit's (issue 24).

Run by hand: ``python benchmarks/bench_dask.py [--rounds N] [--runs B] [--write]``. Every
variant runs in a fresh process (the first cluster of its process: Dask's nanny writes its
worker variables into the environment of the process that starts the workers), warms its
workers with a small batch, then times ``--repeat`` batches of B Monte Carlo members of KVLCC2
(35 deg turning circles, Yv and Nr drawn at 5 %) and reports the median. The variants run in
turn, one of each a round, and each is divided by the in-process time of its own round (paired
ratios: the machine is shared); the table gives the median of the rounds' ratios.

Variants:

* ``in-process``: ``simulate_batch`` with no executor (its default chunk, the fastest on one
  core) - the baseline;
* ``in-process, MALLOC_TRIM_THRESHOLD_=65536``: the same in a process started with Dask's
  worker setting;
* ``LocalCluster (Dask's default)``: ``LocalCluster(n_workers=2, threads_per_worker=1)``;
* ``LocalCluster(env=...)``: the variable raised through ``env=`` (set after the worker
  process has started: too late for glibc);
* ``pmmkit local_cluster``: :func:`pmmkit.simulation.cluster.local_cluster` (the
  configuration ``distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_: None``);
* ``ProcessPoolExecutor(2)``: the yardstick of two plain processes.

The parallel variants cut the batch into chunks of B / 2 (one a worker). Target: pmmkit's
cluster at <= 0.7x the in-process time. ``--write`` stores benchmarks/results_dask.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TRIM = "MALLOC_TRIM_THRESHOLD_"
TARGET = 0.7

VARIANTS = {
    "in-process": ("inprocess", None),
    "in-process, MALLOC_TRIM_THRESHOLD_=65536": ("inprocess", "65536"),
    "LocalCluster (Dask's default)": ("dask_default", None),
    "LocalCluster(env={MALLOC_TRIM_THRESHOLD_: 2**30})": ("dask_env", None),
    "pmmkit local_cluster": ("pmmkit", None),
    "ProcessPoolExecutor(2)": ("pool", None),
}


def child(kind: str, B: int, repeat: int) -> dict:
    """One variant in this (fresh) process: median wall time (s) of ``repeat`` batches."""
    import time
    import warnings
    from contextlib import ExitStack

    import numpy as np

    from pmmkit.models import load_model
    from pmmkit.simulation.chunks import take_members
    from pmmkit.simulation.manoeuvres import simulate_batch

    warnings.simplefilter("ignore")
    m = load_model("kvlcc2")
    rng = np.random.default_rng(0)
    mc = m.with_values(Yv=float(m.hull.value("Yv")) * (1 + 0.05 * rng.standard_normal(B)),
                       Nr=float(m.hull.value("Nr")) * (1 + 0.05 * rng.standard_normal(B)))
    with ExitStack() as stack:
        t0 = time.perf_counter()
        kw = {"chunk_size": -(-B // 2)}
        if kind == "inprocess":
            kw = {}
        elif kind == "pool":
            from concurrent.futures import ProcessPoolExecutor
            kw["executor"] = stack.enter_context(ProcessPoolExecutor(2))
        else:
            from distributed import Client, LocalCluster

            if kind == "pmmkit":
                from pmmkit.simulation.cluster import local_cluster
                cluster = local_cluster(n_workers=2, threads_per_worker=1)
            else:
                env = {TRIM: str(2 ** 30)} if kind == "dask_env" else None
                cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, env=env)
            stack.enter_context(cluster)
            client = stack.enter_context(Client(cluster))
            kw["executor"] = client.get_executor(pure=False)  # never a stored result
        start = time.perf_counter() - t0
        # warm the workers (imports, first allocations)
        simulate_batch(take_members(mc, 0, 200), "turning", rudder_deg=35.0,
                       **({**kw, "chunk_size": 100} if "executor" in kw else kw))
        # CPU seconds of the processes that run the chunks (the workers' for Dask, this
        # process' in-process; not known for the pool): less moved by the other jobs of a
        # shared machine than the wall time
        if kind in ("inprocess", "pool"):
            def cpu():
                return time.process_time()
        else:
            def cpu():
                return sum(client.run(time.process_time).values())
        walls, cpus = [], []
        for _ in range(repeat):
            c0, t0 = cpu(), time.perf_counter()
            ind = simulate_batch(mc, "turning", rudder_deg=35.0, **kw)
            walls.append(time.perf_counter() - t0)
            cpus.append(cpu() - c0)
    # a digest of the indices: every variant must give the same numbers
    digest = float(np.nansum(ind["tactical_diameter_L"]) + np.nansum(ind["advance_L"]))
    return {"wall": statistics.median(walls), "start": start, "digest": digest,
            "cpu": None if kind == "pool" else statistics.median(cpus)}


def run_variant(name: str, B: int, repeat: int) -> dict:
    kind, trim = VARIANTS[name]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop(TRIM, None)
    if trim:
        env[TRIM] = trim
    out = subprocess.run([sys.executable, __file__, "--child", kind, "--runs", str(B),
                          "--repeat", str(repeat)], env=env, capture_output=True, text=True,
                         timeout=600)
    if out.returncode:
        raise RuntimeError(f"{name}: {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=10_000, help="members of the batch (B)")
    ap.add_argument("--repeat", type=int, default=3, help="timed batches a process")
    ap.add_argument("--write", action="store_true", help="write benchmarks/results_dask.md")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.runs, args.repeat)))
        return 0
    try:
        import distributed  # noqa: F401
    except ImportError:
        print('Dask is not installed (pip install "pmmkit[dask]")', file=sys.stderr)
        return 2
    names = list(VARIANTS)
    res = {n: [] for n in names}
    for r in range(args.rounds):
        for n in names:
            res[n].append(run_variant(n, args.runs, args.repeat))
        print(f"round {r + 1}: " + ", ".join(f"{n} {res[n][-1]['wall']:.2f} s" for n in names),
              file=sys.stderr)
    base = [x["wall"] for x in res["in-process"]]
    digests = {round(x["digest"], 9) for n in names for x in res[n]}
    lines = ["# Batches on Dask: a 2-worker LocalCluster against one process", "",
             f"{args.runs:,} turning circles of KVLCC2 (35 deg, Monte Carlo of Yv and Nr), "
             f"median of {args.repeat} batches a process, {args.rounds} rounds of fresh "
             f"processes in turn; ratio: the variant's time over the in-process time of the "
             f"same round, median of the rounds (paired). Python {platform.python_version()}, "
             f"{platform.platform(terse=True)}, {os.cpu_count()} cores, shared with other "
             f"jobs (load average {os.getloadavg()[0]:.2f} at the end).", "",
             "| variant | batch (s), median | circles/s | wall: ratio to in-process | CPU of "
             "the chunks (s) | CPU: ratio to in-process | cluster start (s) |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    cbase = [x["cpu"] for x in res["in-process"]]
    for n in names:
        walls = [x["wall"] for x in res[n]]
        ratios = [w / b for w, b in zip(walls, base)]
        med = statistics.median(walls)
        start = statistics.median(x["start"] for x in res[n])
        if res[n][0]["cpu"] is None:
            cpu_cells = "- | -"
        else:
            cr = [x["cpu"] / b for x, b in zip(res[n], cbase)]
            cpu_cells = (f"{statistics.median(x['cpu'] for x in res[n]):.2f} | "
                         f"{statistics.median(cr):.2f}x")
        lines.append(f"| {n} | {med:.2f} | {args.runs / med:,.0f} | "
                     f"{statistics.median(ratios):.2f}x (range {min(ratios):.2f}-"
                     f"{max(ratios):.2f}) | {cpu_cells} | {start:.2f} |")
    ours = statistics.median(x["wall"] / b for x, b in zip(res["pmmkit local_cluster"], base))
    pool = statistics.median(x["wall"] / y["wall"] for x, y in
                             zip(res["pmmkit local_cluster"], res["ProcessPoolExecutor(2)"]))
    lines += ["", f"pmmkit's cluster: {ours:.2f}x the in-process time (target <= {TARGET}x: "
              f"{'met' if ours <= TARGET else 'MISSED'}), {pool:.2f}x the time of two plain "
              "processes (ProcessPoolExecutor(2), paired by round): a 2-core machine gains from "
              "two workers only when its second core is free. Every variant gave the same "
              f"indices: {len(digests) == 1}.", "",
              "Dask's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536 "
              "(distributed.nanny.pre-spawn-environ); pmmkit's local_cluster starts them without "
              "it (pmmkit.simulation.cluster, docs/simulation_speed.md). The cluster start is "
              "not in the batch time."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        (HERE / "results_dask.md").write_text(text, encoding="utf-8")
    return 0 if ours <= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
