"""``pmmkit simulate --waves`` and ``pmmkit wave-loads``: the commands of manoeuvring in waves.

The numbers come from the API, a separate path (tests/test_seakeeping_core.py checks the API
against closed forms); here: that the command runs what it says, writes what it says and
refuses bad input with one line, exit 2 and nothing written.
"""

import json
import math

import numpy as np
import pytest

from pmmkit.models import load_model
from pmmkit.models.wave_loads import with_wave_loads
from pmmkit.seakeeping import RegularSea, WaveLoadCoefficients
from pmmkit.simulation.in_waves import steady_speed

G = 9.80665


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """A coefficient table of the s175 (L 175 m, B 25.4 m): an added resistance peaking at
    lambda/L = 1, a drift force pushing the ship with the waves."""
    h = np.arange(0.0, 181.0, 15.0)
    lam = np.array([0.3, 0.6, 1.0, 1.5, 2.5])
    fn = np.array([0.05, 0.15, 0.3])
    H, Lm, F = np.meshgrid(h, lam, fn, indexing="ij")
    c = np.radians(H)
    peak = np.exp(-(Lm - 1.0) ** 2 / 0.3)
    W = WaveLoadCoefficients(h, lam, fn, 6.0 * np.cos(c) * peak - 0.5, -4.0 * np.sin(c) * peak,
                             0.3 * np.sin(2 * c) * peak, L=175.0, B=25.4, source="test table")
    p = tmp_path_factory.mktemp("wl") / "s175_loads.csv"
    W.to_frame().to_csv(p, index=False)
    return p, W


def test_simulate_a_turn_in_waves(table, tmp_path, cli):
    p, W = table
    r = cli(["simulate", "s175", "--rudder", "10", "--waves", "H=3,T=10.6,from=0",
             "--wave-loads", p, "--turns", "4", "--no-plots", "--out", tmp_path / "t"])
    assert r.status == 0, r.err
    ind = json.loads((tmp_path / "t" / "indices.json").read_text())
    assert ind["turns"] == 4 and "imo" not in ind
    w = ind["waves"]
    assert w["approach_heading_deg"] == pytest.approx(180.0) and w["propulsion"] == "rps"
    assert "head seas at the approach" in w["sea"] and "not assessed" in w["imo"]
    assert ind["drift_speed_m_s"] > 0.01
    # waves travel toward 180 deg: the ship drifts with them
    assert 90.0 < ind["drift_direction_deg"] < 270.0
    assert "head seas at the approach" in r.out and "not assessed" in r.out


def test_straight_run_speed_loss(table, tmp_path, cli):
    p, W = table
    r = cli(["simulate", "s175", "--maneuver", "straight", "--waves", "H=2,heading=180,T=10.6",
             "--wave-loads", p, "--no-plots", "--out", tmp_path / "s"])
    assert r.status == 0, r.err
    ind = json.loads((tmp_path / "s" / "indices.json").read_text())
    m = load_model("s175")
    T = 10.6
    want = steady_speed(with_wave_loads(m, W, RegularSea.heading(2.0, T, 180.0)))[0]
    assert ind["steady_speed_m_s"] == pytest.approx(want, rel=1e-9)
    assert ind["speed_loss_percent"] == pytest.approx(100 * (1 - want / m.operation.U0))
    # after 60 L/U0 of straight run the speed is within a few tenths of a percent of it
    assert ind["final_speed_m_s"] == pytest.approx(want, rel=5e-3)
    r = cli(["simulate", "s175", "--maneuver", "straight", "--waves", "H=2,heading=180,T=10.6",
             "--wave-loads", p, "--propulsion", "speed", "--no-plots", "--out", tmp_path / "v"])
    ind = json.loads((tmp_path / "v" / "indices.json").read_text())
    assert ind["speed_loss_percent"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("spec, match", [
    ("H=30,T=6,from=0", "steeper than breaking"),
    ("H=3,T=10.6", "give the waves' direction once"),
    ("H=3,T=10.6,from=0,to=3", "unknown key 'to'"),
    ("H=3,Tp=10,from=0", "not T and Tp|give H and T"),
    ("H=3,T=abc,from=0", "is not a number"),
])
def test_bad_waves_are_one_line_exit_2_and_nothing_written(table, tmp_path, cli, spec, match):
    p, _ = table
    r = cli(["simulate", "s175", "--waves", spec, "--wave-loads", p, "--out", tmp_path / "x"])
    assert r.status == 2 and not (tmp_path / "x").exists()
    import re
    assert re.search(match, r.err), r.err
    assert len(r.err.strip().splitlines()) == 1


def test_wave_loads_without_waves_are_refused(table, tmp_path, cli):
    p, _ = table
    r = cli(["simulate", "s175", "--wave-loads", p, "--out", tmp_path / "x"])
    assert r.status == 2 and "go with --waves" in r.err and not (tmp_path / "x").exists()


@pytest.mark.slow
def test_monte_carlo_in_waves_through_the_cli(table, tmp_path, cli):
    from pmmkit.datasets import dataset_path
    p, _ = table
    r = cli(["analyze", dataset_path("campaigns", "s175_deep_calm", "campaign.toml"), "--quiet",
             "--no-plots", "--out", tmp_path / "d"])
    assert r.status == 0, r.err
    r = cli(["simulate", tmp_path / "d", "--base", "s175", "--rudder", "10", "--samples", "8",
             "--seed", "1", "--waves", "H=2,T=10.6,from=0", "--wave-loads", p, "--no-plots",
             "--out", tmp_path / "mc"])
    assert r.status == 0, r.err
    ind = json.loads((tmp_path / "mc" / "indices.json").read_text())
    assert math.isfinite(ind["drift_speed_m_s"]) and "waves" in ind
    unc = json.loads((tmp_path / "mc" / "uncertainty.json").read_text())
    assert unc["samples"] == 8 and unc["imo"] is None  # the calm-water criteria: not in waves


def test_speed_loss_against_the_wavelength(tmp_path, cli):
    from pmmkit.seakeeping import from_hull, load_hull
    from pmmkit.simulation.in_waves import speed_in_waves

    r = cli(["simulate", "kvlcc2", "--maneuver", "speed-loss", "--waves", "H=6,from=0",
             "--lambda-over-L", "0.4:1.6:0.2", "--out", tmp_path / "sl"])
    assert r.status == 0, r.err
    import pandas as pd
    f = pd.read_csv(tmp_path / "sl" / "speed_in_waves.csv")
    m = load_model("kvlcc2")
    periods, U = speed_in_waves(m, from_hull(load_hull("kvlcc2")), 6.0, f["lambda_over_L"])
    np.testing.assert_allclose(f["speed_m_s"], U, rtol=1e-7)
    np.testing.assert_allclose(f["period_s"], np.sqrt(2 * np.pi * f["lambda_over_L"] * 320 / G),
                               rtol=1e-5)
    ind = json.loads((tmp_path / "sl" / "indices.json").read_text())
    assert ind["lowest_speed_lambda_over_L"] == pytest.approx(1.0)
    assert (tmp_path / "sl" / "speed_in_waves.png").exists()
    r = cli(["simulate", "kvlcc2", "--maneuver", "speed-loss", "--waves", "H=6,T=10,from=0",
             "--out", tmp_path / "x"])
    assert r.status == 2 and "the periods follow --lambda-over-L" in r.err
    assert not (tmp_path / "x").exists()
    for prop in ("speed", "approach"):  # the speed held by construction: no loss to show
        r = cli(["simulate", "kvlcc2", "--maneuver", "speed-loss", "--waves", "H=6,from=0",
                 "--propulsion", prop, "--out", tmp_path / "y"])
        assert r.status == 2 and "would read 0 at every wavelength" in r.err
        assert not (tmp_path / "y").exists()


def test_wave_loads_from_tests_command_and_its_table_read_back(tmp_path, cli):
    from pmmkit.datasets import dataset_path
    from pmmkit.seakeeping import read_table

    waves = dataset_path("campaigns", "s175_shallow_waves", "campaign.toml")
    calm = dataset_path("campaigns", "s175_shallow_calm", "campaign.toml")
    r = cli(["wave-loads", "--from-tests", waves, "--calm", calm, "--out", tmp_path / "t"])
    assert r.status == 0, r.err
    import pandas as pd
    f = pd.read_csv(tmp_path / "t" / "wave_loads.csv")
    head = f[f.heading_deg == 180].iloc[0]
    assert head["C_XW"] == pytest.approx(-12.86, abs=0.3)  # tests/test_wave_means.py: -12.72
    assert head["se_C_XW"] > 0 and np.allclose(f["C_AW"], -f["C_XW"])
    assert (tmp_path / "t" / "wave_load_points.csv").exists()
    meta = json.loads((tmp_path / "t" / "wave_loads.json").read_text())
    assert any("never both" in n or "twice" in n for n in meta["notes"])
    # the file is a coefficient table: read back, a head-sea table that refuses a turn
    W = read_table(tmp_path / "t" / "wave_loads.csv", L=4.86, B=0.705)
    assert W(180.0, 1.0, 0.145)[0] == pytest.approx(head["C_XW"], rel=1e-6)
    assert W.heading_gaps()
    r = cli(["wave-loads", "--from-tests", waves, "--out", tmp_path / "x"])
    assert r.status == 2 and "go together" in r.err and not (tmp_path / "x").exists()
