"""Benchmark: converged 35 deg KVLCC2 turning circles (full scale, starboard, to 540 deg).

Run by hand: ``python benchmarks/bench_simulate.py [--quick] [--no-dask]``. Measures, in one
run, and writes ``benchmarks/results_simulate.md``:

* convergence: the indices at the default step and at half of it (must change < 0.1 %);
* single shot: median wall time of one run in-process after warm-up (target <= 5 ms), and
  shipmmg 0.0.11 on the same case when it is installed (its time at a converged tolerance and
  at its loose default; the ratio worded "N x faster" or "N x slower");
* small batches: the CPU time of ``simulate_batch(kvlcc2 | mariner, "turning")`` at
  B = 1, 10, 100, 300, 1,000, 10,000 runs, per circle, on the numpy path and (numba
  installed) on the compiled kernel, and the fit t = a + b B of each (a: the fixed cost of a
  call, targets a <= 5 ms, B = 10 <= 0.5 ms and B = 100 <= 0.15 ms per circle); with
  ``--baseline DIR`` the same figures of the pmmkit checkout DIR, measured in the same run by
  child processes taken in turn (old, new, old, new ...), and the ratios; the 10,000 batch
  against the C reference kernel ``c_kernel_mmg.c`` (built with gcc in the run, when gcc is
  there); the compiled kernel's compile and cache-load times in fresh processes;
* batch: turning circles per second and bytes per member for 1,000 and 10,000 runs with the
  indices only (``simulate_batch``, recorded while integrating; targets >= 10,000/s and
  <= 5 kB per member) and with every trajectory kept (``turning_circle`` on arrays);
* Monte Carlo: 10,000 KVLCC2 circles with perturbed derivatives (``with_values(Yv=array,
  Nr=array)``): wall time and peak memory in-process, on 2 threads and on a Dask
  ``LocalCluster`` of 2 worker processes, and the cost per member against the plain batch
  (target within 2x).

Run it as a script (``python benchmarks/bench_simulate.py``): the process pool needs the
``if __name__ == "__main__"`` guard. ``--only-small`` runs the small-batch section alone (and
writes nothing).

Times are wall-clock on the machine as it is (shared machines vary by +-20 % and more; the
load average is printed); CPU time is given beside the in-process numbers. Peak memory is the
tracemalloc peak of a separate run (tracing slows allocation), in the workers for Dask.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import tracemalloc
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from pmmkit.simulation.chunks import take_members
from pmmkit.simulation.manoeuvres import simulate_batch, turning_circle
from pmmkit.models import load_model
from pmmkit.simulation import DEFAULT_STEP_PRIME

KEYS = ("advance_L", "transfer_L", "tactical_diameter_L", "steady_diameter_L", "time_90_s",
        "time_180_s", "speed_ratio")
OUT = Path(__file__).with_name("results_simulate.md")


def timed(fn, repeat):
    """Median wall time (s) of ``repeat`` calls, CPU time of the median call, last result."""
    walls, cpus = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    k = walls.index(statistics.median_low(walls))
    return walls[k], cpus[k], out


def traced_peak(fn):
    """tracemalloc peak (bytes) of one call."""
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def ratio(a, b):
    """'N x faster' when a < b, else 'N x slower' (a, b: times of pmmkit and the other)."""
    return f"{b / a:.1f}x faster" if a < b else f"{a / b:.1f}x slower"


def shipmmg_case(model, rtol):
    """The same KVLCC2 turn with shipmmg (its own formulation: older wake model)."""
    from shipmmg.mmg_3dof import (Mmg3DofBasicParams, Mmg3DofManeuveringParams,
                                  simulate_mmg_3dof)
    s, c = model.ship, model.to_dict()["mmg"]
    h, p, r = c["hull"], c["propeller"], c["rudder"]
    L, d, rho = s.L, s.T, s.rho
    q = 0.5 * rho * L ** 2 * d
    bp = Mmg3DofBasicParams(
        L_pp=L, B=s.B, d=d, x_G=s.xG, D_p=p["DP"], m=s.mass, I_zG=s.Iz - s.mass * s.xG ** 2,
        A_R=r["AR"], η=p["DP"] / r["HR"], m_x=c["masses"]["mx"] * q, m_y=c["masses"]["my"] * q,
        J_z=c["masses"]["Jz"] * q * L ** 2, f_α=r["f_alpha"], ϵ=r["epsilon"], t_R=r["tR"],
        x_R=r["xR"] * L, a_H=r["aH"], x_H=r["xH"] * L, γ_R_minus=r["gammaR_minus"],
        γ_R_plus=r["gammaR_plus"], l_R=r["lR"], κ=r["kappa"], t_P=p["tP"], w_P0=p["wP0"],
        x_P=p["xP"])
    mp = Mmg3DofManeuveringParams(
        k_0=p["k0"], k_1=p["k1"], k_2=p["k2"], R_0_dash=h["R0"], X_vv_dash=h["Xvv"],
        X_vr_dash=h["Xvr"], X_rr_dash=h["Xrr"], X_vvvv_dash=h["Xvvvv"], Y_v_dash=h["Yv"],
        Y_r_dash=h["Yr"], Y_vvv_dash=h["Yvvv"], Y_vvr_dash=h["Yvvr"], Y_vrr_dash=h["Yvrr"],
        Y_rrr_dash=h["Yrrr"], N_v_dash=h["Nv"], N_r_dash=h["Nr"], N_vvv_dash=h["Nvvv"],
        N_vvr_dash=h["Nvvr"], N_vrr_dash=h["Nvrr"], N_rrr_dash=h["Nrrr"])
    U0 = model.operation.U0
    n = float(model.self_propulsion_rps(U0))
    T = 40 * L / U0
    tl = np.linspace(0, T, 4001)
    dl = np.minimum(model.operation.rudder_rate * tl, math.radians(35))

    def run():
        sol = simulate_mmg_3dof(bp, mp, tl, dl, np.full(tl.size, n), u0=U0, ρ=rho, rtol=rtol,
                                atol=rtol * 1e-2)
        u, v, rr, x, y, psi = sol.sol(tl)[:6]
        k90, k180 = np.argmax(psi >= math.pi / 2), np.argmax(psi >= math.pi)
        adv = np.interp(math.pi / 2, psi[k90 - 1:k90 + 1], x[k90 - 1:k90 + 1]) / L
        td = np.interp(math.pi, psi[k180 - 1:k180 + 1], y[k180 - 1:k180 + 1]) / L
        return adv, td
    return run


def monte_carlo_model(m, B, seed=0):
    rng = np.random.default_rng(seed)
    return m.with_values(Yv=float(m.hull.value("Yv")) * (1 + 0.05 * rng.standard_normal(B)),
                         Nr=float(m.hull.value("Nr")) * (1 + 0.05 * rng.standard_normal(B)))


def dask_run(mc, B, trim=None):
    """Wall time and the workers' tracemalloc peaks of the batch on a 2-worker LocalCluster;
    ``trim``: the workers' MALLOC_TRIM_THRESHOLD_ (None: Dask's default, 65536)."""
    from dask.distributed import Client, LocalCluster

    # the nanny's env is set before the worker process starts (glibc reads it once)
    env = {"MALLOC_TRIM_THRESHOLD_": str(trim)} if trim else {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, env=env) as cluster, Client(cluster) as client:
        ex = client.get_executor(pure=False)  # compute again, never a stored result
        simulate_batch(take_members(mc, 0, 200), "turning", rudder_deg=35.0, executor=ex,
                       chunk_size=100)  # warm the workers (imports)
        t0 = time.perf_counter()
        ind = simulate_batch(mc, "turning", rudder_deg=35.0, executor=ex)
        wall = time.perf_counter() - t0

        def start():
            tracemalloc.start()

        def stop():
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            return peak
        client.run(start)
        tracemalloc.start()
        simulate_batch(mc, "turning", rudder_deg=35.0, executor=ex)
        here = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        peaks = client.run(stop)
    return wall, here, sorted(peaks.values()), ind


_TRIM_CHILD = """
import time, warnings, numpy as np
warnings.simplefilter("ignore")
from pmmkit.simulation.manoeuvres import simulate_batch
from pmmkit.models import load_model
m = load_model("kvlcc2")
simulate_batch(m, "turning", rudder_deg=np.full(100, 35.0))
best = 1e9
for _ in range(3):
    c0 = time.process_time()
    simulate_batch(m, "turning", rudder_deg=np.full(5000, 35.0))
    best = min(best, time.process_time() - c0)
print(5000 / best)
"""


def trim_effect():
    """CPU circles/s of a 5,000-run batch in a fresh process, without and with Dask's worker
    setting MALLOC_TRIM_THRESHOLD_=65536."""
    import subprocess
    rates = []
    for trim in (None, "65536"):
        env = dict(os.environ)
        env.pop("MALLOC_TRIM_THRESHOLD_", None)
        if trim:
            env["MALLOC_TRIM_THRESHOLD_"] = trim
        out = subprocess.run([sys.executable, "-c", _TRIM_CHILD], env=env, check=True,
                             capture_output=True, text=True).stdout
        rates.append(float(out.split()[-1]))
    return rates


SMALL_B = (1, 10, 100, 300, 1000, 10000)
SMALL_SHIPS = ("kvlcc2", "mariner")


def kernels_here():
    """The kernels of the pmmkit on the path: ("numpy", "numba") where it has the compiled
    path and numba is installed, ("numpy",) where it has not, (None,) for a tree before the
    kernel setting (its one path is numpy's)."""
    import importlib.util

    import pmmkit.simulation as sim
    if not hasattr(sim, "kernel_choice"):
        return (None,)
    return ("numpy", "numba") if importlib.util.find_spec("numba") else ("numpy",)


def small_batch_times(ships=SMALL_SHIPS, sizes=SMALL_B, budget=2.0):
    """Least CPU time (s) of ``simulate_batch(ship, "turning", rudder_deg=35 x B)`` over repeats
    (about ``budget`` s of runs per size, at least 3), per ship, batch size and kernel (key
    "ship B kernel"; "numpy" for a tree without the setting). CPU time: the machine is shared,
    and a call waiting for a core is not slower code."""
    out = {}
    for kernel in kernels_here():
        extra = {} if kernel is None else {"kernel": kernel}
        for ship in ships:
            m = load_model(ship)
            for B in sizes:
                if B == 1 and kernel == "numba":
                    continue  # a single run is on Python floats on every path
                rud = np.full(B, 35.0)
                c0 = time.process_time()
                simulate_batch(m, "turning", rudder_deg=rud, **extra)  # warm-up, cost of one
                one = time.process_time() - c0
                best = one
                for _ in range(max(3, min(25, int(budget / max(one, 1e-4))))):
                    c0 = time.process_time()
                    simulate_batch(m, "turning", rudder_deg=rud, **extra)
                    best = min(best, time.process_time() - c0)
                out[f"{ship} {B} {kernel or 'numpy'}"] = best
    return out


_COMPILE_CHILD = """
import time, warnings, numpy as np
warnings.simplefilter("ignore")
from pmmkit.models import load_model
from pmmkit.simulation.manoeuvres import simulate_batch
m = load_model("kvlcc2")
rud = np.full(10, 35.0)
simulate_batch(m, "turning", rudder_deg=rud, kernel="numpy")  # imports, numpy warm
c0, t0 = time.process_time(), time.perf_counter()
simulate_batch(m, "turning", rudder_deg=rud, kernel="numba")
first = (time.perf_counter() - t0, time.process_time() - c0)
c0, t0 = time.process_time(), time.perf_counter()
simulate_batch(m, "turning", rudder_deg=rud, kernel="numba")
again = (time.perf_counter() - t0, time.process_time() - c0)
print(first[0] - again[0], first[1] - again[1])
"""


def compile_times():
    """The compiled kernel's first call in a fresh process, less a second call: with an
    empty numba cache (compiling, ``cache=True`` then writes it) and again in a new process
    with that cache (loading it). Returns ((wall, CPU) compiling, (wall, CPU) loading), s."""
    import subprocess
    import tempfile
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            text = subprocess.run([sys.executable, "-c", _COMPILE_CHILD], env=env, check=True,
                                  capture_output=True, text=True).stdout
            out.append(tuple(float(x) for x in text.split()[-2:]))
    return out[0], out[1]


C_KERNEL = Path(__file__).with_name("c_kernel_mmg.c")


def c_kernel_time(m, B=10000):
    """Least CPU time per circle (s) of the C reference kernel (``c_kernel_mmg.c``, built here
    with gcc -O3 -march=native: the same MMG right-hand side and RK4, vectorised over members),
    KVLCC2 35 deg turns to 540 deg, and its tactical diameter / L; None without gcc."""
    import shutil
    import subprocess
    import tempfile
    gcc = shutil.which("gcc")
    if gcc is None or not C_KERNEL.exists():
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = str(Path(tmp) / "c_kernel")
        subprocess.run([gcc, "-O3", "-march=native", "-ffast-math", "-fopenmp-simd", "-o", exe,
                        str(C_KERNEL), "-lm"], check=True, capture_output=True)
        args = c_kernel_args(m, B)
        best, td = math.inf, math.nan
        for _ in range(3):
            text = subprocess.run([exe] + args, check=True, capture_output=True,
                                  text=True).stdout.split()
            best, td = min(best, float(text[0]) / B), float(text[1])
    return best, td


def c_kernel_args(m, B):
    """The command line of the C kernel: batch size, L, U0, step, rudder rate, then the MMG
    parameter products and hull coefficients as the model's prepared forces hold them."""
    from pmmkit.simulation._compiled import MMG_KEYS, _model_tables
    U0 = m.operation.U0
    prep = m.prepare(np.full(2, U0))
    W, ix, _ = _model_tables(prep, 2)
    hull = m.hull
    names = ("Xvv", "Xvr", "Xrr", "Xvvvv", "Yv", "Yr", "Yvvv", "Yvvr", "Yvrr", "Yrrr", "Nv",
             "Nr", "Nvvv", "Nvvr", "Nvrr", "Nrrr")
    vals = ([B, m.ship.L, U0, DEFAULT_STEP_PRIME * m.ship.L / U0, m.operation.rudder_rate]
            + list(W[0, :len(MMG_KEYS) + 5]) + [float(hull.value(n)) for n in names])
    return [repr(float(v)) if not isinstance(v, int) else str(v) for v in vals]


def small_batch_rounds(baseline, rounds=3):
    """:func:`small_batch_times` of this tree and (``baseline``: a pmmkit checkout, or None)
    of the baseline, each in a child process, taken in turn ``rounds`` times; the least time
    of each (ship, B) over the rounds."""
    import json
    import subprocess
    here = str(Path(__file__).resolve().parents[1])
    trees = {"new": here} if baseline is None else {"old": str(Path(baseline).resolve()),
                                                    "new": here}
    best: dict[str, dict] = {k: {} for k in trees}
    for _ in range(rounds):
        for label, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=tree)
            out = subprocess.run([sys.executable, str(Path(__file__).resolve()),
                                  "--small-child"], env=env, cwd=tree, check=True,
                                 capture_output=True, text=True).stdout
            for k, v in json.loads(out.splitlines()[-1]).items():
                best[label][k] = min(best[label].get(k, math.inf), v)
    return best


def fixed_cost_fit(times, ship, kernel="numpy", sizes=(10, 100, 1000)):
    """(a, b) of t = a + b B by least squares over the batch sizes of one chunk (a: s per
    call, b: s per circle), of one kernel's times."""
    B = np.array(sizes, dtype=float)
    t = np.array([times[f"{ship} {int(b)} {kernel}"] for b in sizes])
    b, a = np.polyfit(B, t, 1)
    return a, b


def small_batch_section(say, baseline, rounds):
    """The small-batch section of the results (module docstring), both kernels of this tree
    and the baseline's one."""
    best = small_batch_rounds(baseline, rounds)
    new = best["new"]
    old = best.get("old")
    compiled = any(k.endswith(" numba") for k in new)
    if old:
        import subprocess
        try:  # the baseline named by its commit, not by where it was checked out
            rev = subprocess.run(["git", "-C", str(baseline), "rev-parse", "--short", "HEAD"],
                                 check=True, capture_output=True, text=True).stdout.strip()
            baseline = f"{rev} (a clean checkout)"
        except (OSError, subprocess.CalledProcessError):
            pass
    say("## Small batches: the fixed cost of a call, numpy and compiled")
    say()
    say("`simulate_batch(model, 'turning', rudder_deg=np.full(B, 35.0), kernel=...)`, indices "
        f"only, least CPU time over repeats in each of {rounds} rounds of child processes"
        + (f", the baseline `{baseline}` and this tree taken in turn (old, new, old, new ...)"
           if old else "") + ". `numpy` is the array path (the baseline's only one), "
        "`numba` the compiled kernel (pmmkit.simulation._compiled); `auto` takes the compiled "
        "kernel for 2 to 500 members. B = 1 runs on Python floats on every path; B = 10,000 "
        "is two chunks. The machine was shared with other benchmarks and test runs: CPU time, "
        "not wall time, and least of the repeats.")
    say()
    head = "| model | B | numpy ms per circle |"
    rule = "|---|---|---|"
    if compiled:
        head += " numba ms per circle | numpy / numba |"
        rule += "---|---|"
    if old:
        head += " baseline ms per circle | baseline / this (auto) |"
        rule += "---|---|"
    say(head)
    say(rule)
    for ship in SMALL_SHIPS:
        for B in SMALL_B:
            k = f"{ship} {B}"
            tn = new[k + " numpy"]
            row = f"| {ship} | {B:,} | {1e3 * tn / B:.4f} |"
            auto = tn
            if compiled:
                tc = new.get(k + " numba")
                if tc is None:
                    row += " (floats) | |"
                else:
                    row += f" {1e3 * tc / B:.4f} | {tn / tc:.2f}x |"
                    if 2 <= B <= 500:
                        auto = tc
            if old:
                to = old[k + " numpy"]
                row += f" {1e3 * to / B:.4f} | {to / auto:.2f}x |"
            say(row)
    say()
    say("Fit t = a + b B over B = 10, 100, 1,000 (one chunk each): a is the fixed cost of a "
        "call (the per-call overhead of ~560 right-hand sides of a KVLCC2 circle, ~800 of a "
        "Mariner one), b the cost of one more circle.")
    say()
    kernels = ("numpy", "numba") if compiled else ("numpy",)
    say("| model | kernel | a (fixed, ms) | b (us per circle) |" + (" baseline a | baseline b |"
                                                                    if old else ""))
    say("|---|---|---|---|" + ("---|---|" if old else ""))
    fits = {}
    for ship in SMALL_SHIPS:
        for kernel in kernels:
            a, b = fixed_cost_fit(new, ship, kernel)
            fits[ship, kernel] = (a, b)
            row = f"| {ship} | {kernel} | {1e3 * a:.1f} | {1e6 * b:.1f} |"
            if old:
                ao, bo = fixed_cost_fit(old, ship)
                row += f" {1e3 * ao:.1f} | {1e6 * bo:.1f} |"
            say(row)
    say()
    k = "kvlcc2"
    kern = "numba" if compiled else "numpy"
    a, _ = fits[k, kern]

    def met(ok):
        return "met" if ok else "not met"
    c10, c100 = new[f"{k} 10 {kern}"] / 10, new[f"{k} 100 {kern}"] / 100
    big = {kk: new[f"{k} 10000 {kk}"] / 10000 for kk in kernels}
    say(f"Targets (KVLCC2, the path `auto` takes there: {kern}): fixed cost <= 5 ms: "
        f"{1e3 * a:.1f} ms ({met(a <= 5e-3)}); B = 10 <= 0.5 ms per circle: {1e3 * c10:.2f} ms "
        f"({met(c10 <= 5e-4)}); B = 100 <= 0.15 ms per circle: {1e3 * c100:.3f} ms "
        f"({met(c100 <= 1.5e-4)}).")
    say()
    m = load_model(k)
    ref = c_kernel_time(m)
    text = "The big batch (10,000): " + ", ".join(
        f"{kk} {1e6 * t:.1f} us per circle" for kk, t in big.items())
    if ref is None:
        text += ("; the issue's C kernel of the same right-hand side (vectorised over members, "
                 "one core, measured there, not here) ran 7.0 us: " + ", ".join(
                     f"{kk} {t / 7.0e-6:.1f}x that" for kk, t in big.items()))
    else:
        t_c, td = ref
        text += (f"; the C reference kernel (benchmarks/c_kernel_mmg.c, gcc -O3 -march=native "
                 f"-ffast-math, glibc's vector libm; built and run here, in this run) "
                 f"{1e6 * t_c:.1f} us per circle (tactical diameter {td:.4f} L): " + ", ".join(
                     f"{kk} {t / t_c:.1f}x that" for kk, t in big.items()))
    say(text + " (stretch target 3x).")
    say()
    if compiled:
        (cw, cc), (lw, lc) = compile_times()
        say(f"The compiled kernel's first call in a fresh process, less its second: compiling "
            f"(empty numba cache) {cw:.1f} s wall, {cc:.1f} s CPU; loading the cache numba "
            f"wrote then (`cache=True`), in a new process: {1e3 * lw:.0f} ms wall, "
            f"{1e3 * lc:.0f} ms CPU.")
        say()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, 2,000-run batches")
    ap.add_argument("--no-dask", action="store_true", help="skip the LocalCluster run")
    ap.add_argument("--baseline", metavar="DIR",
                    help="a pmmkit checkout to measure the small batches of in the same run")
    ap.add_argument("--rounds", type=int, default=3, help="small-batch rounds (default 3)")
    ap.add_argument("--only-small", action="store_true",
                    help="the small-batch section alone (nothing written)")
    ap.add_argument("--small-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.small_child:  # one round of small_batch_rounds, in the tree of PYTHONPATH
        import json
        print(json.dumps(small_batch_times(budget=0.5 if args.quick else 2.0)))
        return
    lines = []

    def say(text=""):
        print(text, flush=True)
        lines.append(text)

    m = load_model("kvlcc2")
    L, U0 = m.ship.L, m.operation.U0
    dt = DEFAULT_STEP_PRIME * L / U0
    big = 2000 if args.quick else 10000
    say("# Simulation benchmark: KVLCC2 35 deg turning circles")
    say()
    say(f"`python benchmarks/bench_simulate.py{' --quick' if args.quick else ''}` on "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start "
        f"(numpy {np.__version__}, Python {sys.version.split()[0]}). Full scale, starboard, "
        f"to 540 deg, U0 = {U0:.4f} m/s, RK4 step {dt:.3f} s ({DEFAULT_STEP_PRIME} L/U0).")
    say()
    say("The machine is shared (other benchmarks and test suites run beside this one): wall "
        "times include waiting for a core and move with the load; the CPU times, and the "
        "small-batch figures against the baseline measured in the same run, are the ones to "
        "compare.")
    say()
    if args.only_small:
        small_batch_section(say, args.baseline, args.rounds)
        return
    say("## Convergence")
    say()
    _, a = turning_circle(m, 35.0, dt=dt)
    _, b = turning_circle(m, 35.0, dt=dt / 2)
    say("| index | default step | half step | change |")
    say("|---|---|---|---|")
    worst = 0.0
    for k in KEYS:
        ch = abs(a[k][0] - b[k][0]) / abs(b[k][0])
        worst = max(worst, ch)
        say(f"| {k} | {a[k][0]:.6f} | {b[k][0]:.6f} | {100 * ch:.2e} % |")
    say()
    say(f"Largest change on halving the step: {100 * worst:.2e} % (target < 0.1 %).")
    say()

    say("## Single shot")
    say()
    turning_circle(m, 35.0)
    t_single, c_single, _ = timed(lambda: turning_circle(m, 35.0), 15 if args.quick else 51)
    say(f"pmmkit `turning_circle(kvlcc2, 35)`, median of {15 if args.quick else 51} after "
        f"warm-up: **{1e3 * t_single:.2f} ms** (CPU {1e3 * c_single:.2f} ms; target <= 5 ms).")
    say()
    try:
        import shipmmg.mmg_3dof  # noqa: F401 - only to know whether it is installed
        has_shipmmg = True
    except ImportError:
        has_shipmmg = False
        say("shipmmg is not installed: no comparison (`pip install shipmmg==0.0.11`).")
    if has_shipmmg:
        import shipmmg
        say(f"| shipmmg {getattr(shipmmg, '__version__', '0.0.11')} (solve_ivp RK45) | time | "
            "advance | tactical diameter | pmmkit single shot |")
        say("|---|---|---|---|---|")
        for label, rtol in (("converged, rtol 1e-8", 1e-8), ("its default, rtol 1e-3", 1e-3)):
            run = shipmmg_case(m, rtol)
            run()
            t_s, _, (adv, td) = timed(run, 3 if args.quick else 7)
            say(f"| {label} | {1e3 * t_s:.1f} ms | {adv:.4f} L | {td:.4f} L | "
                f"{ratio(t_single, t_s)} |")
        say()
        say(f"pmmkit: advance {a['advance_L'][0]:.4f} L, tactical diameter "
            f"{a['tactical_diameter_L'][0]:.4f} L. shipmmg uses the older wake model "
            "w_P = w_P0 exp(-4 beta_P^2) and U at G, so its indices differ by ~1 %.")
        say()

    say()
    small_batch_section(say, args.baseline, 1 if args.quick else args.rounds)

    say("## Batches")
    say()
    say("Indices only: `simulate_batch(kvlcc2, 'turning', rudder_deg=array)` (indices recorded "
        "while integrating, chunks of 8,192). Trajectories: `turning_circle(kvlcc2, array)`. "
        "Bytes per member: tracemalloc peak of the whole call / runs.")
    say()
    say("| batch | runs | wall | circles/s | CPU circles/s | bytes per member |")
    say("|---|---|---|---|---|---|")
    simulate_batch(m, "turning", rudder_deg=np.full(100, 35.0))
    rates = {}
    for B in (1000, big):
        rud = np.full(B, 35.0)
        t_b, c_b, ind = timed(lambda: simulate_batch(m, "turning", rudder_deg=rud),
                              1 if B > 1000 else 3)
        assert np.allclose(ind["tactical_diameter_L"], a["tactical_diameter_L"][0], rtol=1e-9)
        peak = traced_peak(lambda: simulate_batch(m, "turning", rudder_deg=rud))
        rates[B] = t_b / B
        say(f"| indices only | {B:,} | {t_b:.2f} s | {B / t_b:,.0f} | {B / c_b:,.0f} | "
            f"{peak / B:,.0f} |")
    B = 1000
    rud = np.full(B, 35.0)
    t_t, c_t, _ = timed(lambda: turning_circle(m, rud), 3)
    peak = traced_peak(lambda: turning_circle(m, rud))
    say(f"| trajectories kept | {B:,} | {t_t:.2f} s | {B / t_t:,.0f} | {B / c_t:,.0f} | "
        f"{peak / B:,.0f} |")
    with ThreadPoolExecutor(2) as pool:
        rud = np.full(big, 35.0)
        t_w, _, _ = timed(lambda: simulate_batch(m, "turning", rudder_deg=rud, executor=pool,
                                                 chunk_size=big // 2), 1)
    say(f"| indices only, 2 threads | {big:,} | {t_w:.2f} s | {big / t_w:,.0f} | | |")
    say()

    say("## Monte Carlo: perturbed derivatives")
    say()
    say(f"`simulate_batch(kvlcc2.with_values(Yv=array, Nr=array), 'turning', rudder_deg=35)`, "
        f"{big:,} members, Yv and Nr with 5 % normal scatter.")
    say()
    mc = monte_carlo_model(m, big)
    t_mc, c_mc, ind = timed(lambda: simulate_batch(mc, "turning", rudder_deg=35.0), 1)
    peak_mc = traced_peak(lambda: simulate_batch(mc, "turning", rudder_deg=35.0))
    say("| where | wall | circles/s | cost per member vs plain batch | peak memory |")
    say("|---|---|---|---|---|")
    say(f"| in-process | {t_mc:.2f} s | {big / t_mc:,.0f} | "
        f"{t_mc / big / rates[big]:.2f}x | {peak_mc / 2**20:.1f} MiB |")
    with ThreadPoolExecutor(2) as pool:
        t_th, _, ind_th = timed(lambda: simulate_batch(mc, "turning", rudder_deg=35.0,
                                                       executor=pool, chunk_size=big // 2), 1)
    say(f"| 2 threads (chunks of {big // 2:,}) | {t_th:.2f} s | {big / t_th:,.0f} | "
        f"{t_th / big / rates[big]:.2f}x | |")
    with ProcessPoolExecutor(2) as pool:
        simulate_batch(take_members(mc, 0, 200), "turning", rudder_deg=35.0, executor=pool,
                       chunk_size=100)  # start the processes
        t_pp, _, ind_pp = timed(lambda: simulate_batch(mc, "turning", rudder_deg=35.0,
                                                       executor=pool, chunk_size=big // 2), 1)
    say(f"| 2 processes (chunks of {big // 2:,}) | {t_pp:.2f} s | {big / t_pp:,.0f} | "
        f"{t_pp / big / rates[big]:.2f}x | |")
    same = [all(np.array_equal(o[k], ind[k], equal_nan=True) for k in ind)
            for o in (ind_th, ind_pp)]
    if not args.no_dask:
        try:
            for label, trim in (("Dask default", None), ("MALLOC_TRIM_THRESHOLD_ 1 GiB", 2**30)):
                wall, here, peaks, ind_d = dask_run(mc, big, trim)
                same.append(all(np.array_equal(ind_d[k], ind[k], equal_nan=True) for k in ind))
                say(f"| Dask LocalCluster, 2 workers ({label}) | {wall:.2f} s | "
                    f"{big / wall:,.0f} | {wall / big / rates[big]:.2f}x | client "
                    f"{here / 2**20:.1f} MiB, workers "
                    + ", ".join(f"{p / 2**20:.1f}" for p in peaks) + " MiB |")
        except ImportError:
            say("| Dask LocalCluster | not installed (`pip install \"pmmkit[dask]\"`) | | | |")
    say()
    say(f"Indices of every executor identical to the in-process batch: {all(same)}.")
    plain, trimmed = trim_effect()
    say()
    say("Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (glibc then hands the "
        "memory of freed temporaries back to the system): a 5,000-run batch in a fresh "
        f"process runs at {plain:,.0f} circles/s (CPU) without it, {trimmed:,.0f} with it "
        "(docs/simulation_speed.md). Parallel rates on this shared 2-core machine depend on "
        "what else runs on the second core. The Dask executor is client.get_executor(pure=False), "
        "so that a batch it has computed before is computed again.")
    say()
    td = ind["tactical_diameter_L"]
    say(f"Tactical diameter {np.mean(td):.3f} +- {np.std(td):.3f} L over the {big:,} members.")
    if not args.quick:
        OUT.write_text("\n".join(lines) + "\n", encoding="utf-8")
        print(f"\nwritten: {OUT}")


if __name__ == "__main__":
    main()
