"""Speed and memory of ``pmmkit analyze`` on a large generated campaign (run by hand).

    python benchmarks/bench_analyze.py [--runs 100 --samples 100000] [--quick] [--waves]
                                       [--ab OLD_TREE [--ab-only] [--ab-rounds 5]]

Issue 24's targets, as ratios measured in the same run on the same files: the analysis alone
(``analyse_runs`` on loaded records) at least as fast as the old code's (``--ab OLD_TREE``: a
checkout of that commit, e.g. ``git worktree add --detach ../old cf6b7d6``; each tree analyses
the same records in its own subprocess with PYTHONPATH to it, the trees alternated round by
round, the median of the rounds and of the per-round ratios reported); analysis / pandas parse
<= 1.0 with measured motion and <= 0.3 with nominal motion; load + analysis <= 2x the load;
peak memory <= 2.5x the records; the parser <= 1.0x pandas at 1e6 samples per file
(``--runs 10 --samples 1000000 --layouts csv``).

Issue 3's targets (the first version of this benchmark), as ratios measured in the same run on
the same files:

(a) the analysis adds at most 20 % to the time it takes to parse the files:
    t(load_campaign + analyse_campaign) / t(load_campaign + every run's load_record) <= 1.2;
(b) parsing is at least as fast as pandas.read_csv(engine="pyarrow") on the same files:
    t(every run's load_record) / t(pandas) <= 1.0;
(c) peak memory at most 3x the in-memory size of the records (float64 time + channels):
    measured in a fresh subprocess, both as the growth of ru_maxrss over the process after its
    imports and as the tracemalloc peak (Python and numpy allocations; pyarrow's own pool is
    not traced), each divided by the record bytes.

The campaign is generated with :mod:`pmmkit.virtual.synthetic` (an independent generator) into
``benchmarks/_work/`` (gitignored; regenerated only when the sizes change): static drift runs
(with a start-up transient, MSER window), pure sway, pure yaw and yaw-with-drift runs with the
real yaw mechanism, 1 % AR(1) noise, +-20 % jittered time steps; optionally regular head waves.
The same records are written in two layouts:

* CSV (``time,Fx,Fy,Mz,y,psi``, psi in degrees, 8 significant digits): analysed with the
  measured motion channels (time-domain fits of the force model, the default when a record has
  y/psi) and with ``--nominal-motion`` (Fourier relations on the nominal motion);
* OpenFOAM ``postProcessing/forces/0/{force,moment}.dat`` (v2206+ layout: ``# Time total_x
  ... viscous_z``, tab-separated, 7 significant digits, 10 columns per file): no motion
  channels, so nominal motion.

Baselines for (b): CSV, ``pandas.read_csv(path, engine="pyarrow")`` and float64 numpy columns;
OpenFOAM, ``pandas.read_csv(path, engine="pyarrow", sep="\\t", skiprows=4, header=None)`` on
force.dat and moment.dat (the pyarrow engine cannot take ``comment="#"`` or a regex separator,
so the four header lines are skipped by count: the fastest way pandas has to read these files;
the usual ``sep=r"\\s+", comment="#"`` uses the slower C engine and is reported too).

Results go to the terminal and to ``benchmarks/results_analyze.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import io
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
WORK = HERE / "_work"
RESULTS = HERE / "results_analyze.md"

SHIP = {"name": "S175 container ship, model 1:36", "L": 4.86, "B": 0.705, "T": 0.236,
        "volume": 0.4548, "xG": 0.0, "kzz": 0.25, "rho": 1000.0}
U = 1.0
OMEGA = 0.47
PERIODS = 8.0          # PMM record length, periods (one is ramp-up, skipped)
STATIC_DURATION = 60.0  # s
WAVE = {"height": 0.05, "length": 4.86, "heading": 180.0}
# Son & Nomoto-like S175 derivatives (as datasets/campaigns/generate_s175.py, deep water)
TRUTH = dict(Yv=-0.0116, Nv=-0.0039, Yvdot=-0.007049, Nvdot=-0.00035, Yrdot=-0.00035,
             Nrdot=-0.000419, Nr=-0.00222, Yr=0.00242, Yvvv=-0.109, Yrrr=0.00177, Yvvr=0.0214,
             Yvrr=-0.0405, Nvvv=0.001492, Nrrr=-0.00229, Nvvr=-0.0424, Nvrr=0.00156,
             X0=-0.0004226, Xvv=-0.00386, Xrr=0.00020, Xvr=0.003939)


# ---------------------------------------------------------------------------------------
# campaign generation
def run_matrix(n_runs: int) -> list[dict]:
    """Run keys: ~20 % static drift, 25 % pure sway, 25 % pure yaw, 30 % yaw with drift."""
    n_static = max(2, round(0.2 * n_runs))
    n_sway = max(1, round(0.25 * n_runs))
    n_yaw = max(1, round(0.25 * n_runs))
    n_yd = max(0, n_runs - n_static - n_sway - n_yaw)
    runs = []
    drifts = np.linspace(-10.0, 10.0, n_static)
    for i, b in enumerate(drifts):
        runs.append({"kind": "static_drift", "label": f"drift_{i:03d}",
                     "drift": round(float(b), 3)})
    for i in range(n_sway):
        runs.append({"kind": "pure_sway", "label": f"sway_{i:03d}",
                     "amplitude": round(0.1 + 0.2 * i / max(n_sway - 1, 1), 4), "omega": OMEGA})
    for i in range(n_yaw):
        runs.append({"kind": "pure_yaw", "label": f"yaw_{i:03d}",
                     "amplitude": round(4.0 + 8.0 * i / max(n_yaw - 1, 1), 3), "omega": OMEGA})
    yd_drifts = (-8.0, -4.0, 4.0, 8.0, -6.0, 6.0, -2.0, 2.0, -10.0, 10.0)
    for i in range(n_yd):
        runs.append({"kind": "yaw_drift", "label": f"yawdrift_{i:03d}",
                     "amplitude": (6.0, 10.0, 8.0)[(i // len(yd_drifts)) % 3],
                     "drift": yd_drifts[i % len(yd_drifts)], "omega": OMEGA})
    return runs


def _round_sig(x: np.ndarray, digits: int) -> np.ndarray:
    """x rounded to ``digits`` significant digits, as the float of that decimal string (so a
    shortest-repr writer prints at most ``digits`` digits)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.floor(np.log10(np.abs(x)))
    e = np.where(np.isfinite(e), e, 0.0)
    m = (digits - 1 - e).astype(int)
    up = m >= 0
    s_up = 10.0 ** np.where(up, m, 0)
    s_dn = 10.0 ** np.where(up, 0, -m)
    return np.where(up, np.round(x * s_up) / s_up, np.round(x / s_dn) * s_dn)


def _write_table(path: Path, columns: list[np.ndarray], names: list[str] | None, delimiter: str,
                 header: str = "") -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    tbl = pa.table({f"c{i}": c for i, c in enumerate(columns)})
    buf = io.BytesIO()
    pacsv.write_csv(tbl, buf, write_options=pacsv.WriteOptions(
        include_header=False, delimiter=delimiter, quoting_style="none"))
    with open(path, "wb") as f:
        if names is not None:
            f.write((delimiter.join(names) + "\n").encode())
        f.write(header.encode())
        f.write(buf.getvalue())


def generate(work: Path, n_runs: int, n_samples: int, waves: bool, force: bool = False) -> dict:
    """Write the campaign in both layouts (skipped when the manifest matches)."""
    from pmmkit.ship import Ship
    from pmmkit.virtual.synthetic import Nuisance, RunDesign, WaveLoads, synthesize
    from pmmkit.waves import RegularWave

    manifest = {"runs": n_runs, "samples": n_samples, "waves": waves, "version": 2}
    mfile = work / "manifest.json"
    tomls = {"csv": work / "csv" / "campaign.toml", "openfoam": work / "openfoam" / "campaign.toml"}
    if (not force and mfile.exists() and json.loads(mfile.read_text()) == manifest
            and all(p.exists() for p in tomls.values())):
        return {k: str(v) for k, v in tomls.items()}
    if work.exists():
        shutil.rmtree(work)
    (work / "csv").mkdir(parents=True)
    (work / "openfoam").mkdir(parents=True)
    ship = Ship.from_mapping(SHIP)
    wave_loads = None
    cond = ["[condition]", 'name = "benchmark, deep water' + (', head waves"' if waves
                                                              else ', calm"'), f"U = {U!r}"]
    if waves:
        we = RegularWave(length=WAVE["length"], height=WAVE["height"],
                         heading=math.radians(WAVE["heading"])).encounter(U)
        wave_loads = WaveLoads(omega_e=we, amplitude={"X": 60.0, "Y": 40.0, "N": 50.0},
                               phase={"X": 0.3, "Y": 1.1, "N": -0.7}, mean={"X": -3.0})
        cond.append("waves = { " + ", ".join(f"{k} = {v!r}" for k, v in WAVE.items()) + " }")
    head = ["# generated by benchmarks/bench_analyze.py", "", "[ship]"]
    head += [f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}" for k, v in SHIP.items()]
    head += [""] + cond + [""]
    csv_lines = head + ["[channels]", 'time = "time"', 'X = "Fx"', 'Y = "Fy"', 'N = "Mz"',
                        'y = "y"', 'psi = { column = "psi", unit = "deg" }', ""]
    of_lines = list(head)
    T = 2 * math.pi / OMEGA
    for i, r in enumerate(run_matrix(n_runs)):
        periodic = r["kind"] != "static_drift"
        duration = PERIODS * T if periodic else STATIC_DURATION
        design = RunDesign(kind=r["kind"], U=U, drift=r.get("drift", 0.0),
                           amplitude=r.get("amplitude", 0.0), omega=r.get("omega", 0.0),
                           duration=duration, dt=duration / (n_samples - 1),
                           ramp=T if periodic else 0.0)
        rec = synthesize(design, TRUTH, ship, waves=wave_loads,
                         nuisance=Nuisance(noise=0.01, noise_correlation=0.9, dt_jitter=0.2,
                                           transient=0.0 if periodic else 0.05, seed=1000 + i))
        t = _round_sig(rec["time"], 9)
        ok = np.concatenate([[True], np.diff(t) > 0])
        cols = [t[ok]] + [_round_sig(rec[k][ok], 8) for k in ("X", "Y", "N", "y")]
        cols.append(_round_sig(np.degrees(rec["psi"][ok]), 8))
        _write_table(work / "csv" / f"{r['label']}.csv", cols,
                     ["time", "Fx", "Fy", "Mz", "y", "psi"], ",")
        keys = {k: v for k, v in r.items() if k not in ("label",)}
        run_toml = ["[[runs]]", f'label = "{r["label"]}"'] + [
            f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}" for k, v in keys.items()]
        csv_lines += run_toml + [f'file = "{r["label"]}.csv"', ""]
        # OpenFOAM: force.dat and moment.dat, total = pressure + viscous, z-down body axes
        d = work / "openfoam" / r["label"] / "postProcessing" / "forces" / "0"
        d.mkdir(parents=True)
        tt = cols[0]
        F = {k: rec[k][ok] for k in ("X", "Y", "N")}
        z = np.zeros_like(tt)
        force = [F["X"], F["Y"], z - 4500.0 + 0.01 * F["Y"]]
        moment = [0.02 * F["N"], z + 0.5 + 0.001 * F["X"], F["N"]]
        for name, vec in (("force", force), ("moment", moment)):
            pres = [_round_sig(0.93 * v, 7) for v in vec]
            tot = [_round_sig(v, 7) for v in vec]
            visc = [_round_sig(a - b, 7) for a, b in zip(tot, pres)]
            hdr = (f"# {name.title()}\n# CofR                : (0.000000e+00 0.000000e+00 "
                   "0.000000e+00)\n#\n# Time          \ttotal_x\ttotal_y\ttotal_z\tpressure_x"
                   "\tpressure_y\tpressure_z\tviscous_x\tviscous_y\tviscous_z\n")
            _write_table(d / f"{name}.dat", [tt] + tot + pres + visc, None, "\t", header=hdr)
        of_lines += run_toml + [f'file = "{r["label"]}/postProcessing/forces"', ""]
    tomls["csv"].write_text("\n".join(csv_lines))
    tomls["openfoam"].write_text("\n".join(of_lines))
    mfile.write_text(json.dumps(manifest))
    return {k: str(v) for k, v in tomls.items()}


# ---------------------------------------------------------------------------------------
# timings
def best_of(fn, repeat: int) -> tuple[float, object]:
    """Best wall time (s) of ``repeat`` calls, and the last result."""
    best, out = math.inf, None
    for _ in range(repeat):
        out = None
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def best_alternating(fns, repeat: int) -> tuple[list[float], list]:
    """Best wall time (s) of each function over ``repeat`` rounds that call them in turn (so
    a change in the machine's load affects all alike), and the last result of each."""
    best, last = [math.inf] * len(fns), [None] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            last[i] = None  # (free the previous result first)
            t0 = time.perf_counter()
            last[i] = fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best, last


def record_bytes(records) -> int:
    """In-memory size of the records: float64 time and channels, bytes."""
    return int(sum(r.time.nbytes + sum(v.nbytes for v in r.channels.values())
                   for r in records))


def _files(campaign, layout: str) -> list[Path]:
    if layout == "csv":
        return [r.file for r in campaign.runs]
    return [f for r in campaign.runs for f in sorted((r.file / "0").glob("*.dat"))]


def pandas_pyarrow(files: list[Path], layout: str) -> list:
    """Every file parsed into float64 columns, all kept (as the loaded records are)."""
    import pandas as pd

    out = []
    for p in files:
        if layout == "csv":
            df = pd.read_csv(p, engine="pyarrow")
        else:
            df = pd.read_csv(p, engine="pyarrow", sep="\t", skiprows=4, header=None)
        out.append([df[c].to_numpy(np.float64) for c in df.columns])
    return out


def pandas_c_whitespace(files: list[Path]) -> None:
    import pandas as pd

    for p in files:
        df = pd.read_csv(p, sep=r"\s+", comment="#", header=None)
        [df[c].to_numpy(np.float64) for c in df.columns]


def _quiet_warnings():
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("ignore")
    return ctx


def time_layout(toml: str, layout: str, variants: list[str], repeat: int,
                workers: int = 1) -> dict:
    from pmmkit.campaign import load_campaign
    from pmmkit.cli import main as cli_main
    from pmmkit.derivatives import analyse_runs
    from pmmkit.derivatives.driver import analyse_campaign, analysis_options

    out: dict = {"layout": layout}
    camp = load_campaign(toml)
    files = _files(camp, layout)
    out["runs"] = len(camp.runs)
    out["file_bytes"] = int(sum(p.stat().st_size for p in files))

    def loads():
        c = load_campaign(toml)
        return [r.load() for r in c.runs]

    (out["t_pandas"], out["t_load"]), (_, recs) = best_alternating(
        [lambda: pandas_pyarrow(files, layout), loads], repeat)
    out["samples"] = int(sum(r.n_samples for r in recs))
    out["record_bytes"] = record_bytes(recs)
    if layout == "openfoam":
        out["t_pandas_c"], _ = best_of(lambda: pandas_c_whitespace(files), 1)
    for v in variants:
        ov = {"prefer_measured": False} if v == "nominal" else {}
        ctx = _quiet_warnings()
        try:
            pairs = list(zip(camp.runs, recs))
            opts = analysis_options(camp, ov)
            # the analysis alternated with pandas' parse: their ratio from the same minutes
            (t_pd, t_an), _ = best_alternating(
                [lambda: pandas_pyarrow(files, layout),
                 lambda: analyse_runs(pairs, camp.ship, camp.condition, workers=workers,
                                      **opts)], repeat)
            # loads + analysis alternated with loads alone: the ratio (a) from the same minutes
            (t_full, t_pair), _ = best_alternating(
                [lambda: analyse_campaign(load_campaign(toml), overrides=ov, workers=workers),
                 loads], repeat)
            outdir = Path(tempfile.mkdtemp(prefix="pmmkit-bench-")) / "out"
            argv = ["analyze", toml, "--out", str(outdir), "--no-plots", "--quiet",
                    "--workers", str(workers)]
            if v == "nominal":
                argv.append("--nominal-motion")

            def cli():
                with contextlib.redirect_stdout(io.StringIO()):
                    status = cli_main(argv)
                if status != 0:
                    raise RuntimeError(f"pmmkit analyze exited with {status}")

            t_cli, _ = best_of(cli, repeat)
            shutil.rmtree(outdir.parent, ignore_errors=True)
        finally:
            ctx.__exit__(None, None, None)
        out[v] = {"t_analysis": t_an, "t_pandas_beside": t_pd, "t_full": t_full, "t_cli": t_cli,
                  "t_load": t_pair}
    return out


def _status_kb(field: str) -> int | None:
    """A ``/proc/self/status`` value (kB), None where there is no procfs."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return None


def memory_child(toml: str, variant: str, mode: str) -> None:
    """In a fresh process: peak memory of analyse_campaign (printed as JSON).

    The baseline is the resident size after the imports; the peak high-water mark is reset
    there (Linux ``/proc/self/clear_refs``) so a transient peak of the imports does not hide
    the analysis' own. Without procfs, ru_maxrss after the imports is the baseline.
    """
    import gc
    import resource
    import tracemalloc

    import pandas  # noqa: F401  (imports are part of the baseline, not of the peak)
    import pyarrow.csv  # noqa: F401
    import scipy.stats  # noqa: F401
    import statsmodels.api  # noqa: F401

    import pmmkit.derivatives  # noqa: F401
    from pmmkit.campaign import load_campaign
    from pmmkit.study import analyse_campaign

    gc.collect()
    rss0 = _status_kb("VmRSS")
    reset = False
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
        reset = True
    if rss0 is None or not reset:
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    ov = {"prefer_measured": False} if variant == "nominal" else {}
    warnings.simplefilter("ignore")
    if mode == "tracemalloc":
        tracemalloc.start()
    res = analyse_campaign(load_campaign(toml), overrides=ov, workers=1)
    peak = tracemalloc.get_traced_memory()[1] if mode == "tracemalloc" else None
    hwm = _status_kb("VmHWM") if reset else None
    rss1 = hwm if hwm is not None else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"rss_after_imports": rss0 * 1024, "rss_peak": rss1 * 1024,
                      "ru_maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
                      "tracemalloc_peak": peak,
                      "record_bytes": record_bytes(res.records.values())}))


def memory(toml: str, variant: str) -> dict:
    out = {}
    for mode in ("rss", "tracemalloc"):
        p = subprocess.run([sys.executable, __file__, "--_memory", toml, variant, mode],
                           capture_output=True, text=True, check=True)
        out[mode] = json.loads(p.stdout.strip().splitlines()[-1])
    rec = out["rss"]["record_bytes"]
    return {"record_bytes": rec,
            "rss_growth": out["rss"]["rss_peak"] - out["rss"]["rss_after_imports"],
            "rss_peak": out["rss"]["rss_peak"],
            "tracemalloc_peak": out["tracemalloc"]["tracemalloc_peak"]}


# ---------------------------------------------------------------------------------------
# A/B against another source tree (the old code): the same records, alternated subprocesses
def analysis_child(toml: str, variant: str, repeat: str, workers: str = "1") -> None:
    """In a fresh process on whichever pmmkit is on the path: the records loaded once, then
    ``analyse_runs`` on them ``repeat`` times, with ``workers`` processes (1: the call without
    the argument, which old trees do not have). Printed as JSON: every wall time and CPU time
    (this process and its workers), s."""
    from pmmkit.campaign import load_campaign
    from pmmkit.derivatives import analyse_runs

    try:  # (where the driver lived in older trees)
        from pmmkit.derivatives.driver import analysis_options
    except ImportError:
        from pmmkit.study import analysis_options

    warnings.simplefilter("ignore")
    camp = load_campaign(toml)
    pairs = [(r, r.load()) for r in camp.runs]
    opts = analysis_options(camp, {"prefer_measured": False} if variant == "nominal" else {})
    if int(workers) > 1:
        opts["workers"] = int(workers)
    times, cpu = [], []
    for _ in range(int(repeat)):
        t0, c0 = time.perf_counter(), _cpu_all()
        res = analyse_runs(pairs, camp.ship, camp.condition, **opts)
        cpu.append(_cpu_all() - c0)
        times.append(time.perf_counter() - t0)
        del res
    print(json.dumps({"times": times, "cpu": cpu}))


def ab_analysis(toml: str, variant: str, trees: dict[str, tuple], rounds: int,
                repeat: int) -> dict:
    """Analysis CPU and wall time of each tree (name -> (source directory, workers)) on the
    same records, in subprocesses with PYTHONPATH to each tree, alternated ``rounds`` times
    (A B A B ...); per round the least of ``repeat`` analyses. Returns per tree the per-round
    least CPU times (``times``) and wall times (``wall``), and the per-round ratios of both
    to the first tree (``ratios``, ``wall_ratios``)."""
    per: dict[str, list[float]] = {k: [] for k in trees}
    wall: dict[str, list[float]] = {k: [] for k in trees}
    for _ in range(rounds):
        for name, (tree, workers) in trees.items():
            env = dict(os.environ, PYTHONPATH=str(tree))
            p = subprocess.run([sys.executable, __file__, "--_analysis", toml, variant,
                                str(repeat), str(workers)], capture_output=True, text=True,
                               check=True, env=env, cwd=str(tree))
            out = json.loads(p.stdout.strip().splitlines()[-1])
            # CPU time of the process (all its threads and workers): on a shared machine the
            # wall time counts the other jobs too
            per[name].append(min(out["cpu"]))
            wall[name].append(min(out["times"]))
    first = next(iter(trees))
    return {"times": per, "wall": wall,
            "ratios": {k: [b / a for a, b in zip(per[first], v)] for k, v in per.items()},
            "wall_ratios": {k: [b / a for a, b in zip(wall[first], v)] for k, v in wall.items()}}


# ---------------------------------------------------------------------------------------
# worker processes against one process: the same records, alternated in one process
def _cpu_all() -> float:
    """CPU time of this process and of its reaped children (user + system), s."""
    import resource

    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def _pss_tree_kb() -> int:
    """Proportional set size of this process plus its children (kB, Linux): shared pages
    (the records the forked workers inherit) counted once."""
    me = os.getpid()
    total = 0
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        with contextlib.suppress(OSError, ValueError, IndexError):
            if int(d.name) != me:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) != me:
                    continue
            for line in (d / "smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total += int(line.split()[1])
                    break
    return total


class _PeakPss:
    """The peak of :func:`_pss_tree_kb` sampled every 50 ms on a thread (the analysis'
    memory with its workers)."""

    def __enter__(self):
        import threading

        self.base = _pss_tree_kb()
        self.peak = self.base
        self._stop = threading.Event()

        def poll():
            while not self._stop.wait(0.05):
                self.peak = max(self.peak, _pss_tree_kb())

        self._thread = threading.Thread(target=poll, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _pss_tree_kb())


def workers_ab(toml: str, variant: str, rounds: int, workers: int) -> dict:
    """``analyse_runs`` on loaded records and ``analyse_campaign`` (loads + analysis), each
    with 1 and with ``workers`` processes, alternated in this process (1, N, 1, N ...):
    per call the wall time, the CPU time of this process and its workers, the peak PSS
    growth of both (sampled). The numbers of both are checked equal."""
    from pmmkit.campaign import load_campaign
    from pmmkit.derivatives import analyse_runs
    from pmmkit.derivatives.driver import analyse_campaign, analysis_options

    camp = load_campaign(toml)
    ov = {"prefer_measured": False} if variant == "nominal" else {}
    opts = analysis_options(camp, ov)
    out: dict = {"runs": {1: [], workers: []}, "campaign": {1: [], workers: []},
                 "load": [], "loadavg": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pairs = [(r, r.load()) for r in camp.runs]
        out["record_bytes"] = record_bytes([rec for _, rec in pairs])
        first = {}
        for _ in range(rounds):
            for n in (1, workers):
                t0, c0 = time.perf_counter(), _cpu_all()
                res = analyse_runs(pairs, camp.ship, camp.condition, workers=n, **opts)
                out["runs"][n].append((time.perf_counter() - t0, _cpu_all() - c0))
                frame = res.to_frame().to_csv()
                assert first.setdefault("frame", frame) == frame, "workers changed a number"
                del res
        out["pss_growth"] = {}
        for n in (1, workers):  # (apart: reading /proc costs CPU)
            with _PeakPss() as mem:
                analyse_runs(pairs, camp.ship, camp.condition, workers=n, **opts)
            out["pss_growth"][n] = (mem.peak - mem.base) * 1024
        del pairs
        for _ in range(rounds):
            t0, c0 = time.perf_counter(), _cpu_all()
            c = load_campaign(toml)
            [r.load() for r in c.runs]
            out["load"].append((time.perf_counter() - t0, _cpu_all() - c0))
            del c
            for n in (1, workers):
                t0, c0 = time.perf_counter(), _cpu_all()
                analyse_campaign(load_campaign(toml), overrides=ov, workers=n, budget=False)
                out["campaign"][n].append((time.perf_counter() - t0, _cpu_all() - c0))
            out["loadavg"].append(os.getloadavg()[0])
    return out


def workers_report(wab: dict, workers: int, rounds: int) -> str:
    lines = ["", f"Worker processes (`workers={workers}`) against one process (`workers=1`), "
                 f"the same records, alternated {rounds} rounds in one process; load average "
                 "(1 min) during the rounds: "
                 + ", ".join(f"{v}: {min(r['loadavg']):.1f}-{max(r['loadavg']):.1f}"
                             for v, r in wab.items())
                 + ". CPU: this process and its workers. Medians of the rounds and of the "
                 "per-round ratios (N / 1). Memory: peak PSS growth of the process and its "
                 "workers (sampled every 50 ms, in calls of their own) over the records' size.", "",
             "| motion | what | wall 1 s | wall N s | wall N/1 | CPU 1 s | CPU N s | CPU N/1 | "
             "(load+analysis)/load 1 | (load+analysis)/load N | PSS growth / records 1 | "
             "PSS growth / records N |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for v, r in wab.items():
        for what in ("runs", "campaign"):
            a, b = r[what][1], r[what][workers]
            med = lambda xs, i: float(np.median([x[i] for x in xs]))  # noqa: E731
            ratio = lambda i: float(np.median([y[i] / x[i] for x, y in zip(a, b)]))  # noqa: E731
            if what == "campaign":
                la = [x[0] / ld[0] for x, ld in zip(a, r["load"])]
                lb = [x[0] / ld[0] for x, ld in zip(b, r["load"])]
                extra = f"{np.median(la):.2f} | {np.median(lb):.2f} | - | -"
                name = "analyse_campaign (loads + analysis)"
            else:
                rb, pss = r["record_bytes"], r["pss_growth"]
                extra = f"- | - | {pss[1] / rb:.2f} | {pss[workers] / rb:.2f}"
                name = "analyse_runs (loaded records)"
            lines.append(f"| {v} | {name} | {med(a, 0):.2f} | {med(b, 0):.2f} | {ratio(0):.2f} | "
                         f"{med(a, 1):.2f} | {med(b, 1):.2f} | {ratio(1):.2f} | {extra} |")
    return "\n".join(lines) + "\n"


def _commit(tree: str) -> str:
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        p = subprocess.run(["git", "-C", tree, "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, check=True)
        return p.stdout.strip()
    return "?"


def _malloc_env() -> str:
    env = {k: v for k, v in os.environ.items() if k.startswith("MALLOC_")}
    return ", ".join(f"{k}={v}" for k, v in sorted(env.items())) or "none (glibc's defaults)"


def ab_report(ab: dict, args) -> str:
    names = list(args.trees)
    which = ", ".join(f"`{n}` = commit {_commit(t)}" for n, (t, _) in args.trees.items()
                      if "workers" not in n)
    lines = ["", f"A/B of the analysis alone (`analyse_runs` on the loaded records, CSV layout; "
                 f"{which} with the changes of this work), each tree in its own process, "
                 f"{args.ab_rounds} alternated rounds, "
                 f"per round the least CPU time (this process and its workers) and the least "
                 f"wall time of {args.repeat}; "
                 f"glibc malloc variables: {_malloc_env()}; the median of the rounds and of the "
                 f"per-round ratios to `{names[0]}` (target <= 1.00):", ""]
    for key, rkey, what in (("times", "ratios", "CPU"), ("wall", "wall_ratios", "wall")):
        lines += ["| motion | " + " | ".join(f"{n} {what} s" for n in names) + " | "
                  + " | ".join(f"{n} / {names[0]}" for n in names[1:]) + " |",
                  "|---|" + "---:|" * (2 * len(names) - 1)]
        for v, r in ab.items():
            med = {n: float(np.median(r[key][n])) for n in names}
            rat = {n: float(np.median(r[rkey][n])) for n in names[1:]}
            lines.append(f"| {v} | " + " | ".join(f"{med[n]:.3f}" for n in names) + " | "
                         + " | ".join(f"{rat[n]:.2f}" for n in names[1:]) + " |")
        lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
def machine() -> str:
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mem = ""
    with contextlib.suppress(OSError, ValueError, IndexError):
        kb = int(Path("/proc/meminfo").read_text().split("\n")[0].split()[1])
        mem = f", {kb / 2**20:.0f} GiB RAM"
    import numpy
    import pandas
    import pyarrow
    import scipy
    import statsmodels

    return (f"{cpu}, {os.cpu_count()} cores{mem}; Python {platform.python_version()}, numpy "
            f"{numpy.__version__}, scipy {scipy.__version__}, pandas {pandas.__version__}, "
            f"pyarrow {pyarrow.__version__}, statsmodels {statsmodels.__version__}")


def report(results: list[dict], mem: dict, args) -> str:
    mb = 1e6
    lines = [f"# pmmkit analyze benchmark ({_dt.date.today().isoformat()})", "",
             f"Machine: {machine()}.", "",
             f"Campaign: {args.runs} runs x {args.samples} samples (~20 % static drift, 25 % "
             f"pure sway, 25 % pure yaw, 30 % yaw with drift; "
             f"{'head waves' if args.waves else 'calm water'}), "
             f"generated by `benchmarks/bench_analyze.py` with pmmkit.virtual.synthetic. "
             f"Times are the best of {args.repeat}, in s; pandas and pmmkit loads are timed "
             "alternately, and "
             "so are loads and loads + analysis: ratio (a) is load + analysis over the loads "
             "timed beside it (the load column shows the loads timed beside pandas). pandas "
             "keeps its parsed columns as pmmkit keeps the records; the analysis alone is timed "
             "alternately with pandas' parse, and its ratio is to the parse timed beside it.",
             "",
             "The machine was shared with other jobs (load average 2-5 on its 2 cores): the "
             "times vary by tens of percent from run to run; the ratios are of times taken in "
             "the same minutes.", "",
             "| layout | motion | files MB | records MB | pandas pyarrow | pmmkit load | "
             "analysis alone | load + analysis | CLI (no plots) | analysis / pandas (<= 1.0 "
             "measured, <= 0.3 nominal) | (load+analysis)/load <= 2 | load/pandas <= 1.0 |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        for v in ("measured", "nominal"):
            if v not in r:
                continue
            x = r[v]
            lines.append(
                f"| {r['layout']} | {v} | {r['file_bytes'] / mb:.0f} | "
                f"{r['record_bytes'] / mb:.0f} | {r['t_pandas']:.2f} | {r['t_load']:.2f} | "
                f"{x['t_analysis']:.2f} | "
                f"{x['t_full']:.2f} | {x['t_cli']:.2f} | "
                f"{x['t_analysis'] / x.get('t_pandas_beside', r['t_pandas']):.2f} | "
                f"{x['t_full'] / x['t_load']:.2f} | {r['t_load'] / r['t_pandas']:.2f} |")
    for r in results:
        if "t_pandas_c" in r:
            lines += ["", f"OpenFOAM, pandas C engine `sep=r\"\\s+\", comment=\"#\"`: "
                          f"{r['t_pandas_c']:.2f} s (pmmkit load / that = "
                          f"{r['t_load'] / r['t_pandas_c']:.2f})."]
    if mem:
        lines += ["", "Peak memory of `analyse_campaign` (fresh process; records kept, as the CLI "
                      "does for plots), target <= 2.5x the records. Peak RSS growth: the "
                      "high-water mark of the resident size during the analysis (VmHWM, reset "
                      "after the imports) minus "
                      "the resident size after the imports.", "",
                  "| layout | motion | records MB | peak RSS growth MB | ratio | tracemalloc "
                  "peak MB | ratio | peak RSS of the process MB |",
                  "|---|---|---:|---:|---:|---:|---:|---:|"]
        for (lay, v), m in mem.items():
            lines.append(f"| {lay} | {v} | {m['record_bytes'] / mb:.0f} | "
                         f"{m['rss_growth'] / mb:.0f} | {m['rss_growth'] / m['record_bytes']:.2f} "
                         f"| {m['tracemalloc_peak'] / mb:.0f} | "
                         f"{m['tracemalloc_peak'] / m['record_bytes']:.2f} | "
                         f"{m['rss_peak'] / mb:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--quick", action="store_true", help="12 runs x 20000 samples, 1 repeat")
    ap.add_argument("--waves", action="store_true", help="regular head waves")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--layouts", default="csv,openfoam")
    ap.add_argument("--no-memory", action="store_true")
    ap.add_argument("--regenerate", action="store_true")
    ap.add_argument("--results", default=str(RESULTS),
                    help="markdown file written (--quick: benchmarks/_work/results_quick.md)")
    ap.add_argument("--ab", metavar="OLD_TREE[,TREE...]",
                    help="also time the analysis alone against the pmmkit source tree OLD_TREE "
                         "(e.g. a git worktree of an older commit; more trees comma-separated, "
                         "the first the baseline), alternated subprocesses")
    ap.add_argument("--ab-only", action="store_true", help="only the A/B (with --ab)")
    ap.add_argument("--ab-rounds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=1,
                    help="worker processes of the timed analyses (default 1: in-process)")
    ap.add_argument("--workers-ab", type=int, metavar="N",
                    help="only: N worker processes against one, alternated")
    ap.add_argument("--_memory", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--ab-workers", type=int, default=2, metavar="N",
                    help="with --ab: this tree also with N worker processes (1: not)")
    ap.add_argument("--_analysis", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._memory:
        memory_child(*args._memory)
        return 0
    if args._analysis:
        analysis_child(*args._analysis)
        return 0
    if args.quick:
        args.runs, args.samples, args.repeat = 12, 20_000, 1
        if args.results == str(RESULTS):  # keep the full-size results
            args.results = str(WORK / "results_quick.md")
    work = WORK / f"{args.runs}x{args.samples}{'_waves' if args.waves else ''}"
    t0 = time.perf_counter()
    tomls = generate(work, args.runs, args.samples, args.waves, force=args.regenerate)
    print(f"campaign in {work} ({time.perf_counter() - t0:.1f} s)", flush=True)
    results, mem, ab = [], {}, {}
    if args.workers_ab:
        wab = {}
        for v in ("measured", "nominal"):
            wab[v] = workers_ab(tomls["csv"], v, args.ab_rounds, args.workers_ab)
            print("workers", v, json.dumps(wab[v], default=str), flush=True)
        print(workers_report(wab, args.workers_ab, args.ab_rounds))
        return 0
    if args.ab:
        # the first tree is the baseline; each tree named by its commit
        olds = [str(Path(a).resolve()) for a in args.ab.split(",")]
        args.trees = {f"{_commit(t)}": (t, 1) for t in olds}
        args.trees["this tree"] = (str(HERE.parent), 1)
        if args.ab_workers > 1:  # the same tree with worker processes (wall time)
            args.trees[f"this tree, {args.ab_workers} workers"] = (str(HERE.parent),
                                                                   args.ab_workers)
        for v in ("measured", "nominal"):
            ab[v] = ab_analysis(tomls["csv"], v, args.trees, args.ab_rounds, args.repeat)
            print("A/B", v, json.dumps(ab[v]), flush=True)
        if args.ab_only:
            text = ab_report(ab, args)
            print(text)
            return 0
    for layout in args.layouts.split(","):
        variants = ["measured", "nominal"] if layout == "csv" else ["nominal"]
        r = time_layout(tomls[layout], layout, variants, args.repeat, args.workers)
        results.append(r)
        print(json.dumps(r), flush=True)
        if not args.no_memory:
            for v in variants:
                mem[(layout, v)] = memory(tomls[layout], v)
                print(layout, v, json.dumps(mem[(layout, v)]), flush=True)
    text = report(results, mem, args) + (ab_report(ab, args) if ab else "")
    print(text)
    Path(args.results).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
