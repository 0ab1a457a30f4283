"""The command line a user meets: lazy imports, "did you mean", spellings, -q/-v on every
command, warnings above the progress bar, progress by cost, campaign errors in one message,
the campaign template and the compact derivative table."""

import io
import json
import os
import subprocess
import sys
import warnings

import pytest

from pmmkit.cli import _format_warning, _progress, build_parser, main
from pmmkit.datasets import dataset_path
from pmmkit.errors import InputError, PmmkitWarning

DEEP = dataset_path("campaigns", "s175_deep_calm", "campaign.toml")


def test_importing_the_cli_imports_nothing_heavy():
    code = ("import sys, pmmkit.cli; pmmkit.cli.build_parser(); "
            "print(sorted(m for m in ('numpy', 'pandas', 'pyarrow', 'matplotlib', 'scipy', "
            "'statsmodels') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "[]"


def test_stated_routes_and_limits_are_those_of_the_packages():
    from pmmkit import constants, ship, waves
    from pmmkit.cli.model import ROUTES
    from pmmkit.model_building import ROUTES as BUILD_ROUTES

    assert ROUTES == BUILD_ROUTES
    assert waves.BREAKING_INDEX == constants.BREAKING_INDEX == 0.78
    assert ship.G_STANDARD == constants.G_STANDARD == 9.80665


def _commands(parser):
    import argparse

    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_every_command_has_quiet_and_verbose():
    commands = _commands(build_parser())
    for name, sub in commands.items():
        options = {o for a in sub._actions for o in a.option_strings}
        assert {"-q", "--quiet", "-v", "--verbose"} <= options, name


def test_british_spellings_are_accepted():
    parser = build_parser()
    a = parser.parse_args(["analyse", "c.toml", "--out", "d"])
    b = parser.parse_args(["analyze", "c.toml", "--out", "d"])
    assert a.func is b.func
    s = parser.parse_args(["simulate", "s175", "--manoeuvre", "zigzag", "--out", "d"])
    assert s.maneuver == "zigzag"
    c = parser.parse_args(["compare", "a", "--manoeuvres", "turning:35", "--out", "d"])
    assert c.maneuvers == "turning:35"


@pytest.mark.parametrize("argv, hint", [
    (["anlyze", "c.toml"], "did you mean 'analyze'"),
    (["simulat", "s175"], "did you mean 'simulate'"),
    (["simulate", "s175", "--maneuver", "zig-zag", "--out", "d"], "did you mean 'zigzag'"),
    (["simulate", "s175", "--maneouvre", "turning", "--out", "d"],
     "did you mean --maneouvre -> --manoeuvre"),
    (["analyze", "c.toml", "--out", "d", "--drfit-max", "10"], "--drift-max"),
])
def test_typos_get_a_suggestion(argv, hint, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmmkit: error: ") and err.count("\n") == 1
    assert hint in err


def test_a_typo_without_a_near_name_gets_no_suggestion(capsys):
    assert main(["xyzzy"]) == 2
    assert "did you mean" not in capsys.readouterr().err


def test_quiet_prints_no_warnings(tmp_path, capsys):
    # 35 deg is outside the S175 rudder data: a warning, unless -q
    assert main(["simulate", "s175", "--rudder", "35", "--no-imo", "--no-plots", "--out",
                 str(tmp_path / "a")]) == 0
    loud = capsys.readouterr()
    assert "outside the 10 deg" in loud.out + loud.err
    assert main(["simulate", "s175", "--rudder", "35", "--no-imo", "--no-plots", "-q", "--out",
                 str(tmp_path / "b")]) == 0
    quiet = capsys.readouterr()
    assert quiet.err == "" and quiet.out.strip() == f"written to {tmp_path / 'b'}"


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_warnings_go_above_the_progress_bar(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    with _progress.Progress(10.0, "test") as bar:
        assert _progress.active_bar() is bar
        text = _format_warning(PmmkitWarning("a problem"), PmmkitWarning, "f.py", 1)
        assert text == ""  # written by the bar instead of through it
        bar("one", 4.0)
        bar("two", 4.0)
        assert bar.bar.n == pytest.approx(8.0)
        bar("three", 5.0)  # estimates may be off: the bar stops at its end
        assert bar.bar.n == pytest.approx(10.0)
    assert _progress.active_bar() is None
    assert "pmmkit: warning: a problem" in tty.getvalue()
    # without a bar the warning is returned for the warnings module to print
    assert _format_warning(PmmkitWarning("another"), PmmkitWarning, "f.py", 1) == \
        "pmmkit: warning: another\n"


@pytest.mark.slow
def test_study_passes_costs_to_a_weighted_progress():
    from pmmkit.study import STEP_COSTS, Study

    got = []

    class Weighted:
        accepts_weight = True

        def __call__(self, step, weight):
            got.append((step, weight))

    study = Study([DEEP])
    study.analyse(progress=Weighted())
    assert len(got) == len(study.campaigns[0].runs)
    assert {w for _, w in got} == {STEP_COSTS["run"]}
    plain = []
    Study([DEEP]).analyse(progress=plain.append)  # a plain callable gets the text only
    assert plain == [s for s, _ in got]
    total = study.progress_total(plots=True, report=True)
    pmm = sum(r.is_periodic for r in study.campaigns[0].runs)
    # per PMM run its record; per PMM kind its cycles; 2 amplitude plots, yaw with drift,
    # static drift, the comparison
    assert total == pytest.approx(STEP_COSTS["run"] * 17 + STEP_COSTS["plot"] * (pmm + 3 + 5)
                                  + STEP_COSTS["report"])


def test_all_campaign_errors_in_one_message(tmp_path):
    from pmmkit.campaign import load_campaign

    text = DEEP.read_text().replace("omega = 0.47", "omega = -0.47", 2)
    text = text.replace('kind = "static_drift"', 'kind = "static_drift"\ncolour = 1', 1)
    bad = tmp_path / "campaign.toml"
    bad.write_text(text)
    for f in DEEP.parent.glob("*.csv"):
        (tmp_path / f.name).write_bytes(f.read_bytes())
    with pytest.raises(InputError) as exc:
        load_campaign(bad)
    msg = str(exc.value)
    assert msg.startswith(f"{bad.resolve()}: 3 problems: (1) ")
    assert "unknown key 'colour'" in msg and msg.count("must be positive") == 2
    assert len(exc.value.problems) == 3


def test_init_writes_a_template_that_loads(tmp_path, capsys):
    from pmmkit.campaign import load_campaign
    from pmmkit.cli.init import RUN_FILES

    out = tmp_path / "mine.toml"
    assert main(["init", str(out)]) == 0
    assert main(["init", str(out)]) == 2  # never overwritten
    assert "exists" in capsys.readouterr().err
    text = out.read_text()
    assert "[setup]" in text and "pmmkit inspect mine.toml" in text
    with pytest.raises(InputError, match="8 problems"):  # its record files are not there yet
        load_campaign(out)
    for name in RUN_FILES:
        (tmp_path / name).write_text("time,Fx,Fy,Mz\n0,0,0,0\n")
    c = load_campaign(out)
    assert [r.kind for r in c.runs] == ["static_drift"] * 3 + [
        "static_rudder", "circular_motion", "pure_sway", "pure_yaw", "yaw_drift"]
    assert c.setup.hull == "bare" and c.ship.L == 4.86 and c.condition.U == 1.0


@pytest.mark.slow
def test_analyse_prints_each_run_set_once(tmp_path, capsys):
    assert main(["analyse", str(DEEP), "--out", str(tmp_path / "d"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert out.count("drift_m100") == 1 and out.count("sway_15cm") == 1
    doc = json.loads((tmp_path / "d" / "derivatives.json").read_text())
    table = [line for line in out.splitlines() if line[:6].strip() in
             {d["name"] for d in doc["derivatives"]} and "[" in line]
    assert len(table) == len(doc["derivatives"])
    assert max(len(line) for line in table) < 100  # fits a terminal


def test_warning_formatter_leaves_recorders_alone():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.warn("x", PmmkitWarning)
    assert len(caught) == 1


_BLAS = """
import os, sys
{before}
import pmmkit.cli
pmmkit.cli._idle_blas_threads_sleep()
print(os.environ.get("OPENBLAS_THREAD_TIMEOUT"))
"""


@pytest.mark.parametrize("before, env, expected", [
    ("", {}, "4"),  # set before numpy loads: its idle workers sleep at once
    ("", {"OPENBLAS_THREAD_TIMEOUT": "9"}, "9"),  # the user's setting wins
    ("import numpy", {}, "None"),  # too late for OpenBLAS: left alone
])
def test_the_cli_lets_idle_blas_threads_sleep(before, env, expected):
    full = {k: v for k, v in os.environ.items() if k != "OPENBLAS_THREAD_TIMEOUT"}
    out = subprocess.run([sys.executable, "-c", _BLAS.format(before=before)],
                         capture_output=True, text=True, check=True, env={**full, **env})
    assert out.stdout.strip() == expected
