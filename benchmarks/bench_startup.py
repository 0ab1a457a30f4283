"""Start-up check: how long a pmmkit process takes before (and while) it does its work.

Run by hand: ``python benchmarks/bench_startup.py [--repeat N] [--write]``. Each case runs in a
fresh process N times (default 7); the best wall time and the peak resident memory of that
process (``os.wait4``) are reported against the targets of issue 13:

* ``pmmkit --help``: <= 0.15 s (nothing heavy imported: numpy, pandas, pyarrow, matplotlib
  are imported by the command that needs them);
* ``pmmkit simulate kvlcc2 --maneuver turning --no-plots``: <= 0.5 s for the whole process (a
  35 deg turn, the model checks and the IMO batch of eight runs at full scale);
* the same with its plot (matplotlib imported and one figure drawn), no target;
* ``pmmkit analyse --help`` and an argument error with its "did you mean", <= 0.15 s.

It also lists the heavy modules ``import pmmkit.cli`` pulls in (must be none; the unit test
tests/test_cli_usability.py asserts the same). Exit status 1 when a target is missed, so it
can be run as a check; timings on a shared machine vary from run to run: the best of N is
reported. ``--write`` stores the table in benchmarks/results_startup.md.

Import cost per command path (issue 24), the second table: in a fresh interpreter, the time
of importing the modules a command imports before its first computation (``PATHS``: the
imports at the top of the command's function and of what it calls first, read from
pmmkit/cli), and the time every import of a whole run of the command took (the outermost
``import`` statements and ``importlib.import_module`` calls timed, those of the work
included). Target: a table-based ``pmmkit simulate`` or ``pmmkit model`` (a derivative table
on ``--base``) pays <= 0.3 s of imports before its work. ``--baseline DIR`` (a checkout of
older code, e.g. the main branch) runs each path there too, in turn with this tree (A B A B
...), and gives the ratio this / baseline of each pair, median of the pairs: the machine is
shared, and pairs keep the ratio meaningful while its speed drifts.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
HEAVY = ("numpy", "pandas", "pyarrow", "matplotlib", "scipy", "statsmodels")


def run_once(argv: list[str]) -> tuple[float, float, int]:
    """Wall time (s), peak resident memory (MB) and exit status of one fresh process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "pmmkit", *argv], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    # ru_maxrss is in kB on Linux, bytes on macOS
    rss = usage.ru_maxrss / (1024 ** 2 if sys.platform == "darwin" else 1024)
    return wall, rss, p.returncode


#: Command path -> (the modules its command imports before its first computation, the argv of
#: a whole run of it, or None). The argv ``{out}`` is a fresh output path.
TABLE = str(ROOT / "datasets" / "s175_seed" / "deep_calm")
_SIMULATE = ["pmmkit.cli", "pmmkit.cli.simulate", "numpy", "pmmkit._json", "pmmkit.simulation.imo",
             "pmmkit.simulation.manoeuvres", "pmmkit.models", "pmmkit.models.checks"]
PATHS = {
    "pmmkit --help": (["pmmkit.cli"], ["--help"]),
    "pmmkit simulate MODEL (a model file)": (
        _SIMULATE, ["simulate", "kvlcc2", "--maneuver", "turning", "--no-plots", "-q",
                    "--out", "{out}"]),
    "pmmkit simulate TABLE --base s175": (
        _SIMULATE + ["pmmkit.cli.model", "pmmkit.model_building"],
        ["simulate", TABLE, "--base", "s175", "--maneuver", "turning", "--no-plots", "-q",
         "--out", "{out}"]),
    "pmmkit model TABLE --base s175": (
        ["pmmkit.cli", "pmmkit.cli.model", "pmmkit.model_building", "pmmkit.outputs",
         "pmmkit.models.checks"],
        ["model", TABLE, "--base", "s175", "--out", "{out}.json"]),
    "import pmmkit.model_building": (["pmmkit.model_building"], None),
    "import pmmkit.simulation.manoeuvres, pmmkit.models": (
        ["pmmkit.simulation.manoeuvres", "pmmkit.models"], None),
    "pmmkit analyze (the analysis, for reference)": (
        ["pmmkit.cli", "pmmkit.cli.analyze", "pmmkit.derivatives.driver"], None),
}
#: The paths the target of issue 24 is about, and the target (s of imports before the work).
TABLE_PATHS = ("pmmkit simulate TABLE --base s175", "pmmkit model TABLE --base s175")
IMPORT_TARGET = 0.3

# A child that times the imports of a module list (s). After pmmkit.cli, what pmmkit.cli.main
# does before a command imports anything (OpenBLAS's idle threads set to sleep at once, where
# the tree has it), so that the imports cost what they cost in a command.
_IMPORTS_CHILD = """
import importlib, sys, time
t0, c0 = time.perf_counter(), time.process_time()
for m in sys.argv[1:]:
    module = importlib.import_module(m)
    if m == "pmmkit.cli":
        getattr(module, "_idle_blas_threads_sleep", lambda: None)()
print(time.perf_counter() - t0, time.process_time() - c0)
"""

# A child that runs a command and times every outermost import of the run (s): the import
# statements (builtins.__import__) and importlib.import_module, nested ones inside the outer.
_RUN_CHILD = """
import builtins, importlib, sys, time
spent, cpu, depth = [0.0], [0.0], [0]
def timed(real):
    def wrapper(*a, **k):
        if depth[0]:
            return real(*a, **k)
        depth[0] += 1
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            return real(*a, **k)
        finally:
            spent[0] += time.perf_counter() - t0
            cpu[0] += time.process_time() - c0
            depth[0] -= 1
    return wrapper
builtins.__import__ = timed(builtins.__import__)
importlib.import_module = timed(importlib.import_module)
import io, contextlib
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    from pmmkit.cli import main
    try:
        status = main(sys.argv[1:])
    except SystemExit as exc:  # --help
        status = exc.code or 0
print(status, spent[0], cpu[0])
"""


def _child_env(tree: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(tree)}


def import_time(tree: Path, modules: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds a fresh interpreter (pmmkit from ``tree``) spends importing
    ``modules``."""
    out = subprocess.run([sys.executable, "-c", _IMPORTS_CHILD, *modules], capture_output=True,
                         text=True, env=_child_env(tree), check=True, cwd=tree)
    wall, cpu = out.stdout.split()[-2:]
    return float(wall), float(cpu)


def run_import_time(tree: Path, argv: list[str], out: Path) -> tuple[float, float]:
    """Wall and CPU seconds every outermost import of one whole run of ``pmmkit ARGV``
    took."""
    argv = [a.replace("{out}", str(out)) for a in argv]
    res = subprocess.run([sys.executable, "-c", _RUN_CHILD, *argv], capture_output=True,
                         text=True, env=_child_env(tree), check=True, cwd=tree)
    status, spent, cpu = res.stdout.split()[-3:]
    if status != "0":
        raise RuntimeError(f"pmmkit {' '.join(argv)}: exit status {status}")
    return float(spent), float(cpu)


def import_costs(repeat: int, baseline: Path | None, work: Path) -> dict:
    """Per path and tree: the (wall, CPU) seconds of the imports before work and of every
    import of a whole run (None for a path with no command), ``repeat`` of each, measured in
    turn with the baseline (A B A B ...)."""
    trees = [ROOT] + ([baseline] if baseline else [])
    out = {}
    for k, (name, (modules, argv)) in enumerate(PATHS.items()):
        pre = {t: [] for t in trees}
        whole = {t: [] for t in trees}
        for i in range(repeat):
            for t in trees:
                pre[t].append(import_time(t, modules))
                if argv is not None:
                    whole[t].append(run_import_time(t, argv, work / f"imp{k}-{i}-{t.name}"))
        out[name] = {t: (pre[t], whole[t] or None) for t in trees}
    return out


def import_lines(costs: dict, repeat: int, baseline: Path | None) -> tuple[list[str], bool]:
    """The Markdown of the import costs, and whether the target of issue 24 is missed (judged
    on the CPU time: on a shared machine the wall time also holds the waits for a core)."""
    med = statistics.median

    def m(xs, j):  # median of the wall (j = 0) or CPU (j = 1) seconds
        return None if xs is None else med(x[j] for x in xs)

    def paired(a, b, j):  # median of the pairs' ratios
        return None if a is None else med(x[j] / y[j] for x, y in zip(a, b))

    def s(x):
        return "-" if x is None else f"{x:.3f}"

    def r(x):
        return "-" if x is None else f"{x:.2f}x"

    lines = ["", f"Import cost per command path (median of {repeat} fresh interpreters; "
             "'before work': the modules the command imports before its first computation; "
             "'whole run': every import of one run of the command, those at work included; "
             "CPU and wall seconds of the importing process; ratios: this tree over the "
             "baseline, median of the pairs)", ""]
    head = "| path | before work, CPU (s) | before work, wall (s) | whole run, CPU (s) |"
    rule = "|---|---:|---:|---:|"
    if baseline:
        head += (" baseline: before work, CPU (s) | baseline: whole run, CPU (s) | before work:"
                 " this / baseline, CPU | (wall) | whole run: this / baseline, CPU |")
        rule += "---:|---:|---:|---:|---:|"
    lines += [head, rule]
    for name, by_tree in costs.items():
        pre, whole = by_tree[ROOT]
        cells = [s(m(pre, 1)), s(m(pre, 0)), s(m(whole, 1))]
        if baseline:
            bpre, bwhole = by_tree[baseline]
            cells += [s(m(bpre, 1)), s(m(bwhole, 1)), r(paired(pre, bpre, 1)),
                      r(paired(pre, bpre, 0)), r(paired(whole, bwhole, 1))]
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")

    def cpu(name, tree=ROOT):
        return m(costs[name][tree][0], 1)

    mb, sm = "import pmmkit.model_building", "import pmmkit.simulation.manoeuvres, pmmkit.models"
    missed = any(cpu(p) > IMPORT_TARGET for p in TABLE_PATHS)
    text = (f"`{mb}` costs {cpu(mb) / cpu(sm):.1f}x `{sm}` (CPU)")
    if baseline:
        text += f" ({cpu(mb, baseline) / cpu(sm, baseline):.1f}x in the baseline)"
    text += (". Table-based simulate and model before their work: "
             + ", ".join(f"{cpu(p):.3f} s" for p in TABLE_PATHS)
             + f" of CPU (target <= {IMPORT_TARGET} s: {'MISSED' if missed else 'met'}).")
    return lines + ["", text], missed


def heavy_imports() -> list[str]:
    code = ("import sys, pmmkit.cli; pmmkit.cli.build_parser(); "
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, check=True)
    return [m for m in out.stdout.strip().split(",") if m]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--write", action="store_true", help="write benchmarks/results_startup.md")
    ap.add_argument("--baseline", type=Path, help="a checkout of older code to compare the "
                    "import costs with (e.g. the main branch)")
    ap.add_argument("--imports-only", action="store_true", help="the import costs only")
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="pmmkit-startup-"))
    cases = [
        ("pmmkit --help", ["--help"], 0.15, 0),
        ("pmmkit analyse --help", ["analyse", "--help"], 0.15, 0),
        ("pmmkit anlyze (typo: did you mean)", ["anlyze"], 0.15, 2),
        ("pmmkit simulate kvlcc2 --maneuver turning --no-plots",
         ["simulate", "kvlcc2", "--maneuver", "turning", "--no-plots", "-q", "--out",
          str(work / "a")], 0.5, 0),
        ("pmmkit simulate kvlcc2 --maneuver turning (with its plot)",
         ["simulate", "kvlcc2", "--maneuver", "turning", "-q", "--out", str(work / "b")],
         None, 0),
        ("pmmkit simulate TABLE --base s175 --maneuver turning --no-plots",
         ["simulate", TABLE, "--base", "s175", "--maneuver", "turning", "--no-plots", "-q",
          "--out", str(work / "c")], None, 0),
    ]
    rows, failed = [], False
    run_once(["--help"])  # warm the file cache
    for name, cmd, target, status in ([] if args.imports_only else cases):
        best, rss = float("inf"), 0.0
        for _ in range(args.repeat):
            wall, mem, rc = run_once(cmd)
            if rc != status:
                print(f"{name}: exit status {rc}, expected {status}", file=sys.stderr)
                return 2
            if wall < best:
                best, rss = wall, mem
        ok = target is None or best <= target
        failed |= not ok
        rows.append((name, best, rss, target, ok))
    heavy = heavy_imports()
    failed |= bool(heavy)
    lines = [f"Start-up of pmmkit processes (best of {args.repeat}; {platform.python_version()}, "
             f"{platform.platform(terse=True)}, {os.cpu_count()} cores, shared with other jobs: "
             f"load average {os.getloadavg()[0]:.2f})", ""]
    if rows:
        lines += ["| process | wall time (s) | peak memory (MB) | target (s) | |",
                  "|---|---:|---:|---:|---|"]
    for name, best, rss, target, ok in rows:
        lines.append(f"| `{name}` | {best:.3f} | {rss:.0f} | "
                     f"{'-' if target is None else f'{target:.2f}'} | "
                     f"{'ok' if ok else 'MISSED'} |")
    lines += ["", "Heavy modules imported by `import pmmkit.cli`: "
              + (", ".join(heavy) if heavy else "none")]
    imp, missed = import_lines(import_costs(args.repeat, args.baseline, work), args.repeat,
                               args.baseline)
    lines += imp
    failed |= missed
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        (HERE / "results_startup.md").write_text(text, encoding="utf-8")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
