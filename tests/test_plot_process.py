"""The plot process forked before the work (pmmkit.reporting.plot_process): the files it
writes are those drawn in the caller, byte for byte; a job it cannot make is left to the
caller (which raises); its warnings reach the caller; its shortened import of matplotlib
leaves the artists as they are. Each case runs in a fresh interpreter, as a command does:
the plot process is only forked where matplotlib is not yet imported."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pmmkit.reporting import plot_process

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the plot process is forked on Linux only")


def _python(code: str, tmp_path, **env) -> dict:
    """Run ``code`` in a fresh interpreter with pmmkit of this tree; the JSON it prints last."""
    full = {**os.environ, "PYTHONPATH": str(ROOT), "PMMKIT_PLOT_WORKERS": "2", **env}
    full.pop("MPLBACKEND", None)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=full, cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


_JOBS = """
import json, sys, warnings
from pathlib import Path
from pmmkit.reporting import plot_process

def zigzag(k):
    import numpy as np
    from pmmkit.reporting import plots
    t = np.linspace(0, 200, 2001)
    h = {"t": t, "psi": (10 + k) * np.sin(t / 20), "delta": 10 * np.sign(np.cos(t / 20)),
         "r": 0.8 * np.cos(t / 20)}
    return plots.plot_zigzag({f"run {k}": h}, title=f"z{k}", heading=10.0)

def warns():
    warnings.warn("a plot's warning", UserWarning)
    return zigzag(3)

def fails():
    raise ValueError("no such run")

out = {}
p = plot_process.start()
out["started"] = p is not None
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    files = p.draw([(Path("proc/z0"), zigzag, (0,), {}), (Path("proc/none"), lambda: None, (), {}),
                    (Path("proc/w"), warns, (), {})], dpi=50)
    out["lambda"] = files  # a lambda cannot be pickled: left to the caller
    files = plot_process.start().draw([(Path("proc/z0"), zigzag, (0,), {}),
                                       (Path("proc/w"), warns, (), {})], dpi=50)
out["files"] = [str(f) for f in files]
out["warnings"] = [str(w.message) for w in caught]
out["failed"] = plot_process.start().draw([(Path("proc/bad"), fails, (), {})], dpi=50)
q = plot_process.start()
q.close()  # no jobs: the process ends at once
out["closed"] = q._process is None
out["matplotlib_here"] = "matplotlib" in sys.modules  # (the jobs were made there)
from pmmkit.reporting import render
serial = render.PlotJobs(dpi=50)
serial.add(Path("here/z0"), zigzag, 0)
serial.add(Path("here/w"), warns)
with warnings.catch_warnings(record=True):
    warnings.simplefilter("always")
    here = serial.run()
out["same"] = [Path(a).read_bytes() == b.read_bytes() for a, b in zip(out["files"], here)]
print(json.dumps(out))
"""


def test_jobs_in_the_plot_process(tmp_path):
    out = _python(_JOBS, tmp_path)
    assert out["started"]
    assert out["lambda"] is None
    assert out["files"] == ["proc/z0.png", "proc/w.png"]
    assert out["warnings"] == ["a plot's warning"]
    assert out["failed"] is None
    assert out["closed"]
    assert not out["matplotlib_here"]
    assert out["same"] == [True, True]


_SIMULATE = """
import json, sys
from pathlib import Path
from pmmkit.cli import main
assert main(["simulate", "kvlcc2", "--maneuver", "turning", "--rudder", "20", "-q",
             "--out", "out"]) == 0
print(json.dumps({"matplotlib_here": "matplotlib" in sys.modules,
                  "files": sorted(p.name for p in Path("out").iterdir()
                                  if not p.name.startswith("."))}))
"""


def test_simulate_draws_in_the_plot_process(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = _python(_SIMULATE, tmp_path / "a")
    b = _python(_SIMULATE, tmp_path / "b", PMMKIT_PLOT_WORKERS="1")  # in the process itself
    assert not a["matplotlib_here"] and b["matplotlib_here"]
    assert a["files"] == b["files"] == ["indices.json", "trajectory.csv", "turning.png",
                                        "turning_history.png"]
    for name in ("turning.png", "turning_history.png", "trajectory.csv"):
        assert (tmp_path / "a" / "out" / name).read_bytes() == \
            (tmp_path / "b" / "out" / name).read_bytes(), name


_IMPORT = """
import inspect, json
import matplotlib.artist as artist
kwdoc = artist.kwdoc
from pmmkit.reporting import plot_process
plot_process._import_render()
from matplotlib.lines import Line2D
from matplotlib.text import Text
import matplotlib
version = tuple(int(p) for p in matplotlib.__version__.split(".")[:2])
print(json.dumps({
    "restored": artist.kwdoc is kwdoc,
    "skipped": version in plot_process.KWDOC_SKIPPED_ON,
    "short_doc": "not listed in pmmkit's plot process" in Line2D.set.__doc__,
    "signature": sorted(inspect.signature(Line2D.set).parameters),
    "setters": sorted(artist.ArtistInspector(Text).get_setters()),
    "full": "linewidth or lw: float" in kwdoc(Line2D)}))
"""

_PLAIN = """
import inspect, json
import matplotlib.artist as artist
from matplotlib.lines import Line2D
from matplotlib.text import Text
print(json.dumps({"signature": sorted(inspect.signature(Line2D.set).parameters),
                  "setters": sorted(artist.ArtistInspector(Text).get_setters())}))
"""


def test_the_shortened_import_leaves_the_artists_as_they_are(tmp_path):
    out = _python(_IMPORT, tmp_path)
    plain = _python(_PLAIN, tmp_path)
    assert out["restored"] and out["full"]
    assert out["short_doc"] == out["skipped"]
    assert out["signature"] == plain["signature"] and "linewidth" in out["signature"]
    assert out["setters"] == plain["setters"]


def test_no_plot_process_where_the_figures_are_drawn_here(monkeypatch):
    import matplotlib  # noqa: F401 - imported here: its backend and figures are the caller's

    assert plot_process.start() is None
    monkeypatch.delitem(sys.modules, "matplotlib")  # (put back after the test)
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "1")
    assert plot_process.start() is None
    monkeypatch.setenv("PMMKIT_PLOT_WORKERS", "2")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    assert plot_process.start() is None
