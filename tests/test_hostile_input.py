"""Hostile input, OS faults, kills and unbounded work: nothing lost, nothing escapes.

Each test is one case of the fault-injection run against the CLI: it fails on the pmmkit
before the fix (a file outside --out, an overwritten campaign, a hang, a traceback, NaN in JSON,
a silently wrong derivative) and passes after it.
"""

from __future__ import annotations

import errno
import json
import math
import os
import signal
import stat
import subprocess
import sys
import textwrap
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

import _synth as S
from pmmkit.campaign import load_campaign
from pmmkit.cli import EXIT_BUG
from pmmkit.derivatives import analyse_runs
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.io import load_record
from pmmkit.outputs import MARKER, atomic_directory, safe_filename, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
DEEP = ROOT / "datasets" / "campaigns" / "s175_deep_calm"
SHIP_TOML = """[ship]
name = "S175"
L = 4.86
B = 0.705
T = 0.236
volume = 0.4548
xG = 0.0
kzz = 0.25

[condition]
name = "deep"
U = 1.0

[channels]
time = "time"
X = "Fx"
Y = "Fy"
N = "Mz"
y = "y"
psi = "psi"
"""


def sway_campaign(tmp: Path, labels=("sway_15cm", "sway_30cm"), extra: str = "",
                  transform=None) -> Path:
    """Two bundled pure-sway runs in a campaign of their own (``transform(lines)`` may edit
    the data rows of the files)."""
    d = tmp / "camp"
    d.mkdir(parents=True, exist_ok=True)
    text = SHIP_TOML + extra
    for (stem, amp), lab in zip((("sway_15cm", 0.15), ("sway_30cm", 0.3)), labels):
        src = (DEEP / f"{stem}.csv").read_text()
        if transform is not None:
            lines = src.splitlines()
            src = "\n".join(lines[:2] + transform(lines[2:])) + "\n"
        (d / f"{stem}.csv").write_text(src)
        text += (f'\n[[runs]]\nkind = "pure_sway"\nfile = "{stem}.csv"\nlabel = {json.dumps(lab)}\n'
                 f"amplitude = {amp}\nomega = 0.47\n")
    (d / "campaign.toml").write_text(text)
    return d / "campaign.toml"


def one_error_line(err: str) -> str:
    lines = [s for s in err.splitlines() if s.startswith("pmmkit: error:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@contextmanager
def time_limit(seconds: int):
    """Fail instead of hanging (SIGALRM)."""
    def boom(signum, frame):
        raise TimeoutError(f"took longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


# -- 1. labels never become paths -------------------------------------------------------------
@pytest.mark.slow
def test_label_with_separators_writes_nothing_outside_out(tmp_path, cli):
    camp = sway_campaign(tmp_path, labels=("x/../../../../escaped", "sway_30cm"))
    out = tmp_path / "a" / "b" / "out"
    rc, _, err = cli(["analyze", camp, "--out", out])
    assert rc == 0, err
    escaped = [p for p in tmp_path.rglob("*escaped*") if out not in p.parents]
    assert escaped == []
    plots = sorted(p.name for p in (out / "plots").iterdir())
    assert "fit_sway_30cm.png" in plots
    mine = [p for p in plots if "escaped" in p]
    assert len(mine) == 1 and "/" not in mine[0] and not mine[0].startswith(".")


@pytest.mark.parametrize("label", ["a/b", "../x", "..", ".", ".hidden", "a\\b", "x" * 300,
                                   "é ü", "a b", ""])
def test_safe_filename_stays_in_its_directory(label, tmp_path):
    name = safe_filename(label, ".png")
    assert "/" not in name and "\\" not in name and not name.startswith(".")
    assert len(name.encode()) <= 130 and name.endswith(".png")
    (tmp_path / name).write_text("x")  # a real file name on this file system
    assert (tmp_path / name).parent == tmp_path


def test_safe_filenames_of_different_labels_differ():
    labels = ["a/b", "a_b", "a:b", "a b", "A/B", "x" * 300, "x" * 301]
    assert len({safe_filename(s) for s in labels}) == len(labels)
    assert safe_filename("sway_15cm") == "sway_15cm"  # plain labels keep their names


@pytest.mark.parametrize("label, match", [("a\\u0000b", "contains '\\\\x00'"),
                                          ("a;b", "contains ';'"), ("a\\nb", "contains"),
                                          ("   ", "is empty")])
def test_labels_with_control_characters_or_semicolons_are_refused(tmp_path, cli, label,
                                                                  match):
    camp = sway_campaign(tmp_path)
    text = camp.read_text().replace('label = "sway_15cm"', f'label = "{label}"')
    camp.write_text(text)
    with pytest.raises(InputError, match=match) as e:
        load_campaign(camp)
    assert e.value.key == "runs[1].label"
    rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 2 and "runs[1].label" in one_error_line(err)


@pytest.mark.slow
def test_a_300_character_label_is_analysed(tmp_path, cli, recwarn):
    camp = sway_campaign(tmp_path, labels=("L" * 300, "sway_30cm"))
    rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 0, err
    assert len(list((tmp_path / "o" / "plots").glob("fit_LLL*.png"))) == 1
    # the figures show it shortened: a whole one squeezed the axes out of the cycle figure
    # (matplotlib: "constrained_layout not applied because axes sizes collapsed to zero")
    assert not [w for w in recwarn if "constrained_layout" in str(w.message)]


def test_a_long_label_is_shown_shortened_in_figures():
    from pmmkit.reporting.fit_plots import LABEL_CHARS, _shown
    assert _shown("sway_30cm") == "sway_30cm"
    assert _shown("x" * LABEL_CHARS) == "x" * LABEL_CHARS
    long = "run " + "a" * 100 + " 30 cm end"
    short = _shown(long)
    assert len(short) == LABEL_CHARS and short.startswith("run aaa") and short.endswith("30 cm end")
    assert "\u2026" in short


# -- 2. report --out never overwrites what pmmkit did not write --------------------------------
def test_report_refuses_to_overwrite_a_campaign(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    out = tmp_path / "o"
    assert cli(["analyze", camp, "--out", out, "--no-plots"])[0] == 0
    before = camp.read_text()
    rc, _, err = cli(["report", out, "--out", camp])
    assert rc == 2 and "must end in .html" in one_error_line(err)
    other = tmp_path / "notes.html"
    other.write_text("<html>my notes</html>")
    rc, _, err = cli(["report", out, "--out", other])
    assert rc == 2 and "not a pmmkit report" in one_error_line(err)
    assert camp.read_text() == before and other.read_text() == "<html>my notes</html>"
    # its own report is replaced, as often as asked
    mine = tmp_path / "r.html"
    assert cli(["report", out, "--out", mine])[0] == 0
    assert cli(["report", out, "--out", mine])[0] == 0
    assert "<meta name='generator' content='pmmkit" in mine.read_text()


# -- 3. hangs and runaway work ------------------------------------------------------------------
def test_fifo_as_run_file_is_refused_without_blocking(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    fifo = camp.parent / "sway_15cm.csv"
    fifo.unlink()
    os.mkfifo(fifo)
    with time_limit(20):
        rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
        assert rc == 2 and "pipe (FIFO)" in one_error_line(err)
        with pytest.raises(InputError, match="pipe"):
            load_record(fifo)


def test_fifo_as_campaign_or_model_or_schedule_is_refused(tmp_path, cli):
    fifo = tmp_path / "x.json"
    os.mkfifo(fifo)
    with time_limit(20):
        rc, _, err = cli(["inspect", fifo])
        assert rc == 2 and "pipe" in one_error_line(err)
        rc, _, err = cli(["simulate", fifo, "--out", tmp_path / "o"])
        assert rc == 2 and "pipe" in one_error_line(err)
        rc, _, err = cli(["simulate", "s175", "--maneuver", "schedule", "--schedule", fifo,
                          "--out", tmp_path / "o"])
        assert rc == 2 and "pipe" in one_error_line(err)


def test_run_file_linked_to_dev_zero_is_refused(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    f = camp.parent / "sway_15cm.csv"
    f.unlink()
    f.symlink_to("/dev/zero")
    with time_limit(20):
        rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 2 and "a device" in one_error_line(err)


def test_sparse_2gib_file_is_refused_at_once(tmp_path, monkeypatch):
    f = tmp_path / "big.csv"
    with open(f, "wb") as fh:
        fh.truncate(2 * 1024 ** 3)  # sparse: no disk space used
    with time_limit(10):
        with pytest.raises(InputError, match="PMMKIT_MAX_FILE_MB=2049"):
            load_record(f)
    # the bound is the environment's; a NUL byte (binary data) is refused all the same
    small = tmp_path / "zeros.csv"
    small.write_bytes(b"time,Fx\n0,1\n" + b"\0" * 100)
    with pytest.raises(InputError, match="binary data"):
        load_record(small)
    monkeypatch.setenv("PMMKIT_MAX_FILE_MB", "lots")
    with pytest.raises(InputError, match="PMMKIT_MAX_FILE_MB must be a positive integer"):
        load_record(small)


@pytest.mark.parametrize("extra, match", [
    (["--maneuver", "course-keeping", "--heading-order", "10", "--duration", "1e9"],
     "PMMKIT_MAX_STEPS"),
    (["--maneuver", "zigzag", "--step", "1e-6"], "PMMKIT_MAX_STEPS"),
])
def test_simulation_work_is_bounded(tmp_path, cli, extra, match):
    with time_limit(30):
        rc, _, err = cli(["simulate", "kvlcc2", *extra, "--no-imo", "--out",
                          tmp_path / "o"])
    assert rc == 2 and match in one_error_line(err)
    assert not (tmp_path / "o").exists()


def test_simulation_bound_is_raisable(tmp_path, cli, monkeypatch):
    argv = ["simulate", "s175", "--maneuver", "zigzag", "--step", "0.5", "--no-imo", "--no-checks",
            "--out", tmp_path / "o"]
    monkeypatch.setenv("PMMKIT_MAX_STEPS", "100")
    rc, _, err = cli(argv)
    assert rc == 2 and "PMMKIT_MAX_STEPS=" in err
    monkeypatch.setenv("PMMKIT_MAX_STEPS", "100000")
    assert cli(argv)[0] == 0


def test_period_far_below_the_time_step_is_refused_fast(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    camp.write_text(camp.read_text().replace("omega = 0.47", "period = 1e-9", 1))
    with time_limit(30):
        rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 2 and "samples per PMM period" in one_error_line(err)


# -- 4. realistic faults in the data ------------------------------------------------------------
def _zero_column(col):
    def edit(lines):
        out = []
        for s in lines:
            c = s.split(",")
            c[col] = "0"
            out.append(",".join(c))
        return out
    return edit


def test_dead_moment_channel_refuses_the_n_derivatives_only(tmp_path, cli):
    good = load_campaign(sway_campaign(tmp_path / "good"))
    dead_camp = sway_campaign(tmp_path / "dead", transform=_zero_column(3))
    from pmmkit.study import analyse_campaign

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        dead = analyse_campaign(dead_camp)
        ref = analyse_campaign(good)
    msgs = [str(x.message) for x in w if issubclass(x.category, PmmkitWarning)]
    assert any("channel N is constant (0 N m)" in m for m in msgs)
    names = {d.name for d in dead.results.derivatives}
    assert not any(n.startswith("N") for n in names)
    refused = {r.name for r in dead.results.refused if "channel N is constant" in r.reason}
    assert {"Nv", "Nvdot"} <= refused
    # the other channels are analysed as with the channel intact, to rounding: without N the
    # channels share their HAC passes in other groups (its sums in another order: standard
    # errors, and through them the combination's weights, move by ~1e-16 relative)
    for d in dead.results.derivatives:
        r = ref.results.get(d.name, d.source)
        assert d.value == pytest.approx(r.value, rel=1e-12, abs=0)
        assert d.std_error == pytest.approx(r.std_error, rel=1e-12, abs=0)
    assert any("channel N is constant" in m for m in dead.warnings)  # -> derivatives.json
    with pytest.warns(PmmkitWarning, match="channel N is constant"):
        rc, _, err = cli(["analyze", dead_camp, "--out", tmp_path / "o", "--no-plots"])
    assert rc == 0, err
    doc = json.loads((tmp_path / "o" / "derivatives.json").read_text())
    assert any(r["name"] == "Nv" and "constant" in r["reason"] for r in doc["refused"])


@pytest.mark.parametrize("spike", [1e30, 1e300, math.inf])
def test_gross_outlier_is_reported_and_left_out(spike):
    pairs, cut = [], []
    for amp, lab in ((0.2, "s1"), (0.1, "s2")):
        run, rec = S.make_run("pure_sway", amplitude=amp, label=lab, noise=1.0)
        i = len(rec) // 2
        y = rec["Y"].copy()
        y[i] = spike
        pairs.append((run, rec.with_channels(Y=y)))
        keep = np.arange(len(rec)) != i  # the same record without that row
        from dataclasses import replace
        cut.append((run, replace(rec, time=rec.time[keep],
                                 channels={k: v[keep] for k, v in rec.channels.items()})))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = analyse_runs(pairs, S.ship(), None, warn=False)
    msgs = [str(x.message) for x in w]
    assert sum("1 gross outlier(s) in channel Y left out" in m for m in msgs) == 2
    ref = analyse_runs(cut, S.ship(), None, warn=False)
    for d in ref.derivatives:
        assert res.get(d.name, d.source).value == pytest.approx(d.value, rel=1e-12, abs=1e-15)
    assert abs(res["Yv"].value / S.TRUTH["Yv"] - 1) < 0.05


def test_clean_records_are_not_flagged():
    pairs = [S.make_run("pure_sway", amplitude=a, label=f"s{i}", noise=1.0, jitter=0.3,
                        transient=1.0) for i, a in enumerate((0.1, 0.2))]
    pairs += [S.make_run("static_drift", drift=d, label=f"d{i}", noise=1.0, transient=1.0)
              for i, d in enumerate((-6, -3, 0, 3, 6))]
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        analyse_runs(pairs, S.ship(), None, warn=False)
    found = [str(x.message) for x in w if "outlier" in str(x.message)
             or "constant" in str(x.message) or "hole" in str(x.message)]
    assert found == []


def test_large_drift_angle_is_warned(tmp_path):
    camp = sway_campaign(tmp_path)
    (camp.parent / "d.csv").write_text((DEEP / "drift_p050.csv").read_text())
    camp.write_text(camp.read_text() + '\n[[runs]]\nkind = "static_drift"\nfile = "d.csv"\n'
                    "drift = 90.0\n")
    with pytest.warns(PmmkitWarning, match=r"runs\[3\].drift = 90 deg"):
        load_campaign(camp)


def test_moment_point_must_be_finite(tmp_path):
    camp = sway_campaign(tmp_path)
    camp.write_text(camp.read_text().replace('omega = 0.47\n', 'omega = 0.47\n'
                                             'moment_point = [nan, 0, 0]\n', 1))
    with pytest.raises(InputError, match="finite numbers") as e:
        load_campaign(camp)
    assert e.value.key == "runs[1].moment_point"


# -- 5. the header parser -----------------------------------------------------------------------
@pytest.mark.parametrize("content, match", [
    (b"time,F\rx,Fy\n0,1,2\n1,1,2\n", "mapped to X is not in the file"),
    (b"time,Fx,Fy\n0,1,2,3\n1,1,2,3\n2,1,2,3\n", "header row names 3 column.s. but the data rows"),
    (b"time,Fx,Fy,Mz,e\n0,1,2,3\n1,1,2,3\n", "header row names 5 column.s. but the data rows"),
    (b"time,Fx,Fy,Fy\n0,1,2,3\n1,1,2,3\n", "names column 'Fy' 2 times .columns 3, 4."),
    ("time,Fx,Fy\n0,1,2\n1,1,2\n".encode("utf-16"), "UTF-16"),
    ("time,Fx,Fy\n0,1,2\n1,1,2\n".encode("utf-16-le"), "UTF-16"),
    (b"time,Fx,Fy\n0,1,2\n1,\x00\x01,2\n", "binary data.*NUL byte"),
    (bytes(range(256)) * 20, "binary data"),
])
def test_header_faults_are_named(tmp_path, content, match):
    f = tmp_path / "r.csv"
    f.write_bytes(content)
    with pytest.raises(InputError, match=match):
        load_record(f, channels={"time": "time", "X": "Fx", "Y": "Fy"})


def test_classic_mac_line_ends_are_read(tmp_path):
    f = tmp_path / "r.csv"
    f.write_bytes(b"time,Fx,Fy\r0,1,2\r1,3,4\r")
    rec = load_record(f, channels={"time": "time", "X": "Fx", "Y": "Fy"})
    np.testing.assert_array_equal(rec["X"], [1, 3])


# -- 6. OS errors are one line with the path ----------------------------------------------------
def test_disk_full_is_one_line_with_the_path(tmp_path, cli, monkeypatch):
    out = tmp_path / "o"

    def full(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, "write_text", full)
    rc, _, err = cli(["simulate", "s175", "--rudder", "10", "--no-imo", "--out", out])
    line = one_error_line(err)
    assert rc == 2 and "No space left on device" in line and str(out) in line
    assert list(tmp_path.iterdir()) == []  # nothing half-written, no temporary directory


def test_read_only_file_system_is_one_line_with_the_path(tmp_path, cli, monkeypatch):
    real = os.mkdir

    def ro(path, *a, **k):
        if ".tmp-" in str(path):
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(os, "mkdir", ro)
    rc, _, err = cli(["simulate", "s175", "--rudder", "10", "--no-imo", "--out",
                      tmp_path / "o"])
    line = one_error_line(err)
    assert rc == 2 and "Read-only file system" in line and str(tmp_path) in line


def test_out_below_a_regular_file(tmp_path, cli):
    f = tmp_path / "file.txt"
    f.write_text("mine")
    rc, _, err = cli(["simulate", "s175", "--rudder", "10", "--no-imo", "--out",
                      f / "sub" / "o"])
    assert rc == 2 and "is a file" in one_error_line(err) and str(f) in err
    assert f.read_text() == "mine"


def test_symlink_loops(tmp_path, cli):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    rc, _, err = cli(["inspect", loop])
    assert rc == 2 and str(loop) in one_error_line(err)
    rc, _, err = cli(["simulate", "s175", "--rudder", "10", "--no-imo", "--out", loop / "x"])
    assert rc == 2 and "loop" in one_error_line(err).lower()
    camp = sway_campaign(tmp_path)
    (camp.parent / "l.csv").symlink_to(camp.parent / "l.csv")
    camp.write_text(camp.read_text().replace('file = "sway_15cm.csv"', 'file = "l.csv"'))
    rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 2 and "runs[1].file" in one_error_line(err)


def test_names_too_long(tmp_path, cli):
    rc, _, err = cli(["simulate", "s175", "--rudder", "10", "--no-imo", "--out",
                      tmp_path / ("o" * 300)])
    assert rc == 2 and "File name too long" in one_error_line(err)
    rc, _, err = cli(["inspect", tmp_path / ("c" * 300 + ".toml")])
    assert rc == 2 and "File name too long" in one_error_line(err)


def test_nul_in_a_path_or_label(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    camp.write_text(camp.read_text().replace('file = "sway_15cm.csv"',
                                             'file = "sway\\u0000.csv"'))
    rc, _, err = cli(["analyze", camp, "--out", tmp_path / "o"])
    assert rc == 2 and "runs[1].file" in one_error_line(err)
    rc, _, err = cli(["simulate", "s175", "--out", "a\0b"])
    assert rc == 2 and "NUL" in one_error_line(err)


def test_unexpected_exception_is_reported_as_a_bug(tmp_path, cli, monkeypatch):
    import pmmkit.cli.waves as waves

    def broken(args):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(waves, "run", broken)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    rc, _, err = cli(["waves", "--length", "4"])
    assert rc == EXIT_BUG != 2
    assert err.count("\n") == 1 and "a bug in pmmkit" in err and "ZeroDivisionError: boom" in err
    saved = list(tmp_path.glob("pmmkit-traceback-*.txt"))
    assert len(saved) == 1 and "Traceback" in saved[0].read_text() and str(saved[0]) in err

    def oom(args):
        raise MemoryError

    monkeypatch.setattr(waves, "run", oom)
    rc, _, err = cli(["waves", "--length", "4"])
    assert rc == 2 and "out of memory" in one_error_line(err)


# -- 7. every option validated where it is parsed -----------------------------------------------
@pytest.mark.parametrize("option", [["--heading", "nan"], ["--rudder", "nan"], ["--kp", "nan"],
                                    ["--rudder-rate", "inf"], ["--speed", "inf"],
                                    ["--duration", "-1"], ["--step", "0"],
                                    ["--heading-order", "inf"]])
def test_simulate_options_must_be_finite(tmp_path, cli, option):
    rc, _, err = cli(["simulate", "kvlcc2", "--maneuver", "zigzag", *option, "--out",
                      tmp_path / "o"])
    assert rc == 2 and f"argument {option[0]}" in one_error_line(err)
    assert not (tmp_path / "o").exists()


def test_indices_json_is_strict_json(tmp_path, cli):
    rc, _, err = cli(["simulate", "kvlcc2", "--maneuver", "zigzag", "--no-imo", "--out",
                      tmp_path / "o"])
    assert rc == 0, err

    def refuse(name):
        raise ValueError(name)

    json.loads((tmp_path / "o" / "indices.json").read_text(), parse_constant=refuse)


HDR = ("# {0}\n# CofR : (0 0 0)\n#\n# Time\ttotal_x total_y total_z\tpressure_x pressure_y "
       "pressure_z\tviscous_x viscous_y viscous_z\n")


def test_hole_from_a_short_moment_file_is_a_warning_and_in_the_report(tmp_path, cli):
    # an OpenFOAM restart whose first moment.dat lost its last 300 rows: 3 s without data
    t = np.arange(0, 60, 0.01)
    w = 0.47

    def rows(ts, kind):
        f = (np.column_stack([-5 + 0 * ts, 30 * np.sin(w * ts), 0 * ts]) if kind == "Force"
             else np.column_stack([0 * ts, 0 * ts, 40 * np.cos(w * ts)]))
        body = np.column_stack([ts, f, f, 0 * f])
        return "".join("\t".join(f"{v:.9g}" for v in r) + "\n" for r in body)

    fo = tmp_path / "camp" / "postProcessing" / "forces"
    first, second = t[t < 30], t[t >= 30]
    for start, ts, cut in (("0", first, 300), ("30", second, 0)):
        d = fo / start
        d.mkdir(parents=True)
        (d / "force.dat").write_text(HDR.format("Force") + rows(ts, "Force"))
        (d / "moment.dat").write_text(HDR.format("Moment") + rows(ts[:ts.size - cut], "Moment"))
    camp = tmp_path / "camp" / "campaign.toml"
    camp.write_text(SHIP_TOML.split("[channels]")[0] + '[[runs]]\nkind = "pure_sway"\n'
                    'file = "postProcessing/forces"\nlabel = "sway"\namplitude = 0.2\n'
                    f"omega = {w}\n")
    out = tmp_path / "o"
    with pytest.warns(PmmkitWarning, match=r"run 'sway' \(pure_sway\): a hole of 3.01 s"):
        rc, _, err = cli(["analyze", camp, "--out", out, "--no-plots"])
    assert rc == 0, err
    assert cli(["report", out])[0] == 0
    html = (out / "report.html").read_text()
    assert "Warnings of the analysis" in html and "a hole of 3.01 s" in html


# -- 8. model files and schedules of the wrong type ----------------------------------------------
@pytest.mark.parametrize("edit, key", [
    (lambda d: d.__setitem__("ship", True), "'ship'"),
    (lambda d: d["mmg"].__setitem__("hull", True), "'mmg.hull'"),
    (lambda d: d["mmg"]["propeller"].__setitem__("DP", 9.86e6), "'mmg.propeller.DP'"),
    (lambda d: d["mmg"]["propeller"].__setitem__("DP", 98.6), "'mmg.propeller.DP'"),
    (lambda d: d["mmg"]["hull"].__setitem__("Yv", -1e308), "'mmg.hull.Yv'"),
    (lambda d: d["mmg"]["hull"].__setitem__("Yv", "big"), "'mmg.hull.Yv'"),
    (lambda d: d.__setitem__("operation", [1]), "'operation'"),
])
def test_model_files_of_the_wrong_type(tmp_path, cli, edit, key):
    doc = json.loads((ROOT / "datasets" / "ships" / "kvlcc2.json").read_text())
    edit(doc)
    f = tmp_path / "m.json"
    f.write_text(json.dumps(doc))
    rc, _, err = cli(["simulate", f, "--no-imo", "--out", tmp_path / "o"])
    assert rc == 2 and key in one_error_line(err)


def test_abkowitz_coefficient_out_of_range(tmp_path, cli):
    f = tmp_path / "m.json"
    for name in ("Yv", "Xudot"):  # a force term and an added-mass term
        doc = json.loads((ROOT / "datasets" / "ships" / "mariner.json").read_text())
        doc["abkowitz"]["derivatives"][name] = 1e308
        f.write_text(json.dumps(doc))
        rc, _, err = cli(["simulate", f, "--no-imo", "--out", tmp_path / "o"])
        assert rc == 2 and f"derivatives.{name}" in one_error_line(err)


@pytest.mark.parametrize("content", [b"t,delta\n0,\xff\xfe\x80\n", bytes(range(256)) * 4,
                                     b"t,delta\n0,1\n\0\0\0\n"])
def test_binary_schedule_file(tmp_path, cli, content):
    f = tmp_path / "s.csv"
    f.write_bytes(content)
    rc, _, err = cli(["simulate", "s175", "--maneuver", "schedule", "--schedule", f,
                      "--out", tmp_path / "o"])
    assert rc == 2 and "rudder schedule" in one_error_line(err)


# -- 9. kills and races ---------------------------------------------------------------------------
def test_temporary_directory_of_a_killed_run_is_removed(tmp_path):
    out = tmp_path / "out"
    stale = tmp_path / f".out.tmp-{dead_pid()}-abcd1234"
    stale.mkdir()
    (stale / "half.csv").write_text("half")
    alive = tmp_path / f".out.tmp-{os.getppid()}-abcd1234"  # a live process: left alone
    alive.mkdir()
    with pytest.warns(PmmkitWarning, match="removed 1 incomplete output"):
        with atomic_directory(out) as d:
            (d / "a.txt").write_text("a")
    assert not stale.exists() and alive.exists()


def test_sigkill_while_writing_then_a_new_run(tmp_path):
    out = tmp_path / "out"
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from pmmkit.outputs import atomic_directory
        with atomic_directory({str(out)!r}) as d:
            (d / "half.csv").write_text("half")
            print("writing", flush=True)
            time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "writing"
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert [q.name for q in tmp_path.iterdir() if ".tmp-" in q.name]  # what the kill left
    with pytest.warns(PmmkitWarning, match="incomplete output"):
        with atomic_directory(out) as d:
            (d / "full.csv").write_text("full")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["out"]
    assert sorted(q.name for q in out.iterdir()) == [MARKER, "full.csv"]


def test_crash_between_the_two_renames_restores_the_old_output(tmp_path):
    out = tmp_path / "out"
    with atomic_directory(out) as d:
        (d / "result.csv").write_text("old results")
    hidden = tmp_path / f".out.old-{dead_pid()}"
    os.replace(out, hidden)  # the state a kill between the renames leaves
    with pytest.warns(PmmkitWarning, match="restored the previous output"):
        with pytest.raises(RuntimeError):
            with atomic_directory(out):
                raise RuntimeError("this run fails")
    assert (out / "result.csv").read_text() == "old results" and not hidden.exists()


@pytest.mark.slow
def test_two_runs_racing_on_one_out(tmp_path):
    out = tmp_path / "out"
    script = textwrap.dedent(f"""
        import sys, warnings
        sys.path.insert(0, {str(ROOT)!r})
        warnings.simplefilter("error")
        from pmmkit.outputs import atomic_directory
        for i in range(300):
            with atomic_directory({str(out)!r}) as d:
                for k in range(5):
                    (d / f"f{{k}}.csv").write_text(sys.argv[1] * 1000)
        print("ok")
    """)
    procs = [subprocess.Popen([sys.executable, "-c", script, tag], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for tag in "abc"]
    results = [p.communicate(timeout=120) for p in procs]
    for p, (so, se) in zip(procs, results):
        assert p.returncode == 0 and so.strip() == "ok", se
    assert sorted(q.name for q in tmp_path.iterdir()) == ["out"]
    texts = {(out / f"f{k}.csv").read_text() for k in range(5)}
    assert len(texts) == 1  # all five files of one run, never a mix


# -- 10. permissions and the user's files -------------------------------------------------------
def test_outputs_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        with atomic_directory(tmp_path / "o") as d:
            (d / "a.txt").write_text("a")
        write_text_atomic(tmp_path / "r.html", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "o").stat().st_mode) == 0o755
    assert stat.S_IMODE((tmp_path / "r.html").stat().st_mode) == 0o644


def test_a_file_the_user_added_is_kept(tmp_path):
    out = tmp_path / "o"
    with atomic_directory(out) as d:
        (d / "derivatives.csv").write_text("v1")
        (d / "plots").mkdir()
        (d / "plots" / "fit_a.png").write_text("p")
    (out / "my_notes.txt").write_text("mine")
    with pytest.warns(PmmkitWarning, match="kept 1 file.*my_notes.txt"):
        with atomic_directory(out) as d:
            (d / "derivatives.csv").write_text("v2")
    assert (out / "my_notes.txt").read_text() == "mine"
    assert (out / "derivatives.csv").read_text() == "v2"
    assert not (out / "plots").exists()  # pmmkit's own old files go


def test_a_report_written_into_an_output_is_replaced_with_it(tmp_path, cli):
    camp = sway_campaign(tmp_path)
    out = tmp_path / "o"
    assert cli(["analyze", camp, "--out", out, "--no-plots"])[0] == 0
    assert cli(["report", out])[0] == 0
    with warnings.catch_warnings():
        # no "kept report.html" (the analysis' own warnings, e.g. its one PMM frequency, apart)
        warnings.filterwarnings("error", message=".*kept .* file", category=PmmkitWarning)
        assert cli(["analyze", camp, "--out", out, "--no-plots"])[0] == 0
    assert not (out / "report.html").exists()


def test_monte_carlo_samples_are_bounded(monkeypatch):
    from pmmkit.uncertainty import check_samples

    assert check_samples(100_000) == (100_000, None)
    with pytest.raises(InputError, match="PMMKIT_MAX_SAMPLES=1000000000"):
        check_samples(10 ** 9)
    monkeypatch.setenv("PMMKIT_MAX_SAMPLES", "2000000000")
    assert check_samples(10 ** 9)[0] == 10 ** 9
