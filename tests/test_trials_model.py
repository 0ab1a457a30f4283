"""The model against the trials: ``pmmkit trials TRIALS.toml --model MODEL`` (docs/trials.md).

Strongest first. Closed loop: a bundled model's turning circle and zig-zag written as tank
records (the round trip of tests/test_trials.py: noise, waves, a drifting approach, the tank's
axes) and run again on the SAME model from their approach speed with their measured rudder:
the deviations are those of reading the records back. A model with Nr changed by a known
amount: the deviation has the sign and size of a direct simulation of the changed model.
Repeats: the trial's mean, standard deviation and n against the mean of the model's runs. The
Monte Carlo: intervals that hold the trial for the right model and exclude it for a clearly
wrong one. Froude scaling of model-scale records against the full-scale ship. The flags of
speed, depth and waves. Bad input: one line, exit 2, nothing written.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_trials import _zigzag_past_fifth, tank_entry, tank_file, trial_record, trials_toml

from pmmkit.errors import InputError
from pmmkit.simulation.indices import flat_indices, turning_indices, zigzag_indices
from pmmkit.simulation.manoeuvres import rudder_moves_run, turning_circle
from pmmkit.trials import analyse_trial, load_trials
from pmmkit.trials.model import deviation_rows, group_rows, run_on_model

ROOT = Path(__file__).resolve().parents[1]


def zz_entry(file, label=None, extra=""):
    """A 10/10 zig-zag of the tank layout (tests/test_trials.py)."""
    return tank_entry(file, kind="zigzag", label=label, rudder=10.0,
                      extra="heading = 10.0\n" + extra)


# Closed-loop tolerances: the largest deviations over twelve noise seeds (benchmark of this
# file's records, docs/trials.md "How well the model reads back"), with a margin of about a
# third. A turn's distances and times are those of the read-back (0.04 %); its steady values
# are read at one instant from the speed differentiated from 1.5 mm-noisy positions (0.63 %,
# 0.09 deg of drift). A zig-zag run again open-loop on the model carries the error of the
# rudder as read (its held angles to ~0.003 deg, its executes to ~5 ms) into the later swings
# of a course-unstable ship: 0.005 deg more on the first hold gives 0.03 deg more third
# overshoot; the swings' largest r' and drift lie at a reversal, rounded by the low-pass.
TURN_REL = {"advance_L": 3e-4, "transfer_L": 5e-4, "tactical_diameter_L": 3e-4,
            "time_90_s": 5e-4, "time_180_s": 5e-4, "time_360_s": 5e-4,
            "time_90_prime": 5e-4, "time_180_prime": 5e-4, "time_360_prime": 5e-4,
            "time_10_s": 1.5e-3, "distance_10_L": 1.5e-3, "steady_diameter_L": 8e-3,
            "speed_ratio": 2.5e-3, "steady_r_prime": 8e-3}
TURN_ABS = {"steady_drift_deg": 0.12, "max_drift_deg": 0.25}
ZIGZAG_ABS = {"overshoot_1_deg": 0.05, "overshoot_2_deg": 0.12, "overshoot_3_deg": 0.2,
              "max_drift_1_deg": 0.1, "max_drift_2_deg": 0.1, "max_drift_3_deg": 0.12,
              "time_check_yaw_1_s": 0.13, "time_check_yaw_2_s": 0.13,
              "time_check_yaw_3_s": 0.13}
ZIGZAG_REL = {"time_overshoot_1_s": 6e-3, "time_overshoot_2_s": 3e-3,
              "time_overshoot_3_s": 2e-3, "initial_turning_distance_L": 5e-4,
              "max_r_prime_1": 1.2e-2, "max_r_prime_2": 1.2e-2, "max_r_prime_3": 2e-2}


def _bench():
    spec = importlib.util.spec_from_file_location(
        "coverage_monte_carlo", ROOT / "benchmarks" / "coverage_monte_carlo.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def truth_runs(kvlcc2_model):
    """The KVLCC2 model's 35 deg starboard turn and 10/10 port zig-zag (to a sixth execute,
    so that the record shows the fifth), sampled at 20 Hz."""
    turn, _ = turning_circle(kvlcc2_model, 35.0, "starboard", dt=0.05, psi_end_deg=600.0)
    zz = _zigzag_past_fifth(kvlcc2_model, 10.0, 10.0, "port", 0.05)
    return turn, zz


@pytest.fixture(scope="module")
def trials_dir(tmp_path_factory, truth_runs):
    """Two repeats of the turn (noise seeds 1 and 2) and the zig-zag, as tank records."""
    d = tmp_path_factory.mktemp("vs")
    turn, zz = truth_runs
    tank_file(d / "s1.dat", trial_record(turn, dt=0.05, seed=1))
    tank_file(d / "s2.dat", trial_record(turn, dt=0.05, seed=2))
    tank_file(d / "zz.dat", trial_record(zz, dt=0.05, heading_deg=330.0, seed=3))
    trials_toml(d / "TRIALS.toml", [tank_entry("s1.dat", label="stbd 1"),
                                    tank_entry("s2.dat", label="stbd 2"),
                                    zz_entry("zz.dat", label="zz")])
    return d


@pytest.fixture(scope="module")
def trials(trials_dir):
    tf = load_trials(trials_dir / "TRIALS.toml")
    return tf, [analyse_trial(s, tf.ship) for s in tf.trials]


@pytest.fixture(scope="module")
def same_runs(trials, kvlcc2_model):
    """The trials run on the model they were made with."""
    tf, results = trials
    return run_on_model(kvlcc2_model, results, tf.ship)


def _rows(mt) -> dict:
    return {r["index"]: r for r in deviation_rows(mt)}


# -- the closed loop -----------------------------------------------------------------------
def test_the_same_model_reproduces_its_own_trials(same_runs, kvlcc2_model):
    runs, sc = same_runs
    assert sc.factor == 1.0 and sc.note is None
    for mt in runs[:2]:
        rows = _rows(mt)
        for k, tol in TURN_REL.items():
            assert abs(rows[k]["E_percent"]) < 100 * tol, (mt.result.spec.label, k, rows[k])
        for k, tol in TURN_ABS.items():
            assert abs(rows[k]["difference"]) < tol, (k, rows[k])
        # the model ran from the trial's own approach speed with its rudder movement
        assert mt.record.U0 == mt.result.record.U0
        assert mt.orders["times"].tolist() == [0.0]
        assert mt.orders["rates_deg_s"][0] == pytest.approx(
            math.degrees(kvlcc2_model.operation.rudder_rate), rel=0.03)
    rows = _rows(runs[2])
    for k, tol in ZIGZAG_ABS.items():
        assert abs(rows[k]["difference"]) < tol, (k, rows[k])
    for k, tol in ZIGZAG_REL.items():
        assert abs(rows[k]["E_percent"]) < 100 * tol, (k, rows[k])
    # the trial's inputs are not compared (the same by construction)
    assert not {"approach_speed_m_s", "execute_2_s", "period_s",
                "initial_turning_time_s"} & set(rows)
    assert len(runs[2].orders["times"]) == 5  # the five executes the record shows


def test_the_model_run_is_the_model_with_the_trials_rudder(same_runs, truth_runs):
    """The model's run of the turn is the truth's turn (the measured rudder movement, at its
    measured rate, is the truth's execute): the deviations are the trial's reading."""
    runs, _ = same_runs
    want = flat_indices(turning_indices(truth_runs[0], psi_end_deg=540.0))
    for k in ("advance_L", "tactical_diameter_L", "steady_diameter_L", "time_90_s"):
        assert runs[0].values[k] == pytest.approx(want[k], rel=2e-4), k


@pytest.mark.slow
def test_a_changed_model_deviates_as_a_direct_simulation_of_it(trials, kvlcc2_model,
                                                                truth_runs):
    """Nr 20 % larger (more yaw damping): the turn widens and the first overshoot of the
    zig-zag is smaller, by what the changed model itself does with the same rudder (the later
    swings of an open-loop replay differ either way: the reversals come at the trial's
    times, the changed ship's heading elsewhere)."""
    tf, results = trials
    changed = kvlcc2_model.with_values(Nr=1.2 * kvlcc2_model.hull.as_dict()["Nr"])
    runs, _ = run_on_model(changed, results, tf.ship)
    turn, zz = truth_runs
    base = flat_indices(turning_indices(turn, psi_end_deg=540.0))
    direct = flat_indices(turning_circle(changed, 35.0, "starboard", dt=0.05)[1])
    rows = _rows(runs[0])
    for k in ("advance_L", "tactical_diameter_L", "transfer_L", "time_90_s"):
        want = 100 * (direct[k] / base[k] - 1)
        assert want > 1.0, k  # a clear change
        assert rows[k]["E_percent"] == pytest.approx(want, abs=0.06), k
    # the zig-zag: the changed model under the truth's own rudder (its executes, +-10 deg at
    # the model's rate) against the truth
    ex = zz.events["execute_t"][0, :5]
    rate = math.degrees(changed.operation.rudder_rate)
    replay = rudder_moves_run(changed, ex[None], [[-10.0, 10.0, -10.0, 10.0, -10.0]],
                              np.full((1, 5), rate), U0=float(zz.U0[0]), t_max=200.0, dt=0.05)
    replay.events.update({"execute_t": ex[None], "side": np.array([-1.0])})
    got = flat_indices(zigzag_indices(replay, 10.0))
    cut = zz.members(slice(0, 1))
    cut.events = {"execute_t": zz.events["execute_t"][:, :5], "side": np.array([-1.0])}
    truth = flat_indices(zigzag_indices(cut, 10.0))
    rows = _rows(runs[2])
    assert got["overshoot_1_deg"] - truth["overshoot_1_deg"] < -0.5  # more damping
    for k, tol in (("overshoot_1_deg", 0.05), ("overshoot_2_deg", 0.12),
                   ("overshoot_3_deg", 0.2)):
        want = got[k] - truth[k]
        assert abs(want) > 0.5, k  # a clear change
        assert rows[k]["difference"] == pytest.approx(want, abs=tol), k


def test_repeats_give_mean_std_and_n_against_the_mean_of_the_model(same_runs):
    runs, _ = same_runs
    (group, rows), = group_rows(runs)
    assert group.labels == ["stbd 1", "stbd 2"]
    by = {r["index"]: r for r in rows}
    a, b = (mt.result.values["tactical_diameter_L"] for mt in runs[:2])
    r = by["tactical_diameter_L"]
    assert r["trial"] == pytest.approx((a + b) / 2, rel=1e-12)
    assert r["trial_std"] == pytest.approx(abs(a - b) / math.sqrt(2), rel=1e-9)
    assert r["trial_n"] == 2
    m = [mt.values["tactical_diameter_L"] for mt in runs[:2]]
    assert r["model"] == pytest.approx(np.mean(m), rel=1e-12)
    assert r["E_percent"] == pytest.approx(100 * (r["model"] / r["trial"] - 1), rel=1e-9)


# -- the Monte Carlo -----------------------------------------------------------------------
MC_INDICES = ("advance_L", "tactical_diameter_L", "transfer_L", "steady_diameter_L",
              "time_90_s", "time_180_s", "overshoot_1_deg", "overshoot_2_deg",
              "time_overshoot_1_s", "time_overshoot_2_s")


@pytest.fixture(scope="module")
def bench_trials(tmp_path_factory):
    """Tank records of the bench's two truths: the kvlcc2-model ("deep") and the same with Yv
    and Nr 20 % larger ("shallow", a clearly different ship)."""
    bench = _bench()
    deep, shallow = bench.models()
    d = tmp_path_factory.mktemp("bench")
    entries = []
    for name, truth in (("deep", deep), ("shallow", shallow)):
        turn, _ = turning_circle(truth, 35.0, "starboard", dt=0.05, psi_end_deg=600.0)
        tank_file(d / f"turn_{name}.dat", trial_record(turn, dt=0.05, seed=4))
        zz = _zigzag_past_fifth(truth, 10.0, 10.0, "port", 0.05)
        tank_file(d / f"zz_{name}.dat", trial_record(zz, dt=0.05, heading_deg=330.0, seed=5))
        entries += [tank_entry(f"turn_{name}.dat"), zz_entry(f"zz_{name}.dat")]
    tf = load_trials(trials_toml(d / "TRIALS.toml", entries))
    return bench, deep, d, tf, [analyse_trial(s, tf.ship) for s in tf.trials]


def _build(bench, deep, seed, d):
    from pmmkit.model_building import build_model
    from pmmkit.model_building.inputs import derivative_set_of

    a = bench.analysed(deep, "deep", seed, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return a, build_model(derivative_set_of(a), deep, warn=False, check=False)


@pytest.mark.slow
def test_monte_carlo_intervals_hold_the_right_ship_and_exclude_a_wrong_one(bench_trials):
    """Models built from noisy virtual campaigns of the deep truth (three campaign seeds):
    the deep trials lie inside the 95 % interval of the main indices (all but a few of 30),
    the shallow ones (Yv, Nr 20 % larger) outside every one of them."""
    from pmmkit.uncertainty import draw_coefficients

    bench, deep, d, tf, results = bench_trials
    inside, total = 0, 0
    for seed in (1, 2, 3):
        _, build = _build(bench, deep, seed, d)
        coef, _, _ = draw_coefficients(build, 60, seed=seed)
        runs, _ = run_on_model(build.model, results, tf.ship, coefficients=coef)
        for mt in runs:
            rows = _rows(mt)
            for k in MC_INDICES:
                if k not in rows:
                    continue
                if "shallow" in mt.result.spec.label:
                    assert rows[k]["trial_inside"] is False, (seed, mt.result.spec.label, k)
                else:
                    inside += rows[k]["trial_inside"]
                    total += 1
            # member 0 of the batch is the nominal model: the same numbers as its own run
            assert mt.samples["diverged"].size == 60 and not mt.samples["diverged"].any()
    assert total == 30 and inside >= 26, (inside, total)


@pytest.mark.slow
def test_monte_carlo_nominal_equals_the_run_of_the_model(bench_trials):
    """The draws' batch holds the nominal model as member 0: its indices, by the batch path,
    are those of the model's own run (trial_indices); a draw differs."""
    from pmmkit.uncertainty import draw_coefficients
    from pmmkit.trials import model as tm

    bench, deep, d, tf, results = bench_trials
    _, build = _build(bench, deep, 1, d)
    coef, _, _ = draw_coefficients(build, 4, seed=1)
    nominal, _ = run_on_model(build.model, results[:2], tf.ship)
    # set 0 only, through the batch path of the Monte Carlo
    single = {k: np.repeat(v[:1], 2) for k, v in coef.items()}
    runs, _ = run_on_model(build.model, results[:2], tf.ship, coefficients=single)
    for a, b in zip(nominal, runs):
        for k in ("tactical_diameter_L", "overshoot_1_deg", "advance_L"):
            if k in a.values:
                assert b.samples[k][0] == pytest.approx(a.values[k], rel=1e-9), k
                assert b.values[k] == pytest.approx(a.values[k], rel=1e-12), k
    assert tm.KINDS == ("turning", "zigzag", "pullout", "spiral")


@pytest.mark.slow
def test_the_command_with_a_table_on_a_base_and_samples(cli, bench_trials, tmp_path):
    bench, deep, d, tf, _ = bench_trials
    a, _ = _build(bench, deep, 2, d)
    table = tmp_path / "deep"
    table.mkdir()
    a.write(table)
    out = tmp_path / "out"
    status, stdout, err = cli(["trials", d / "TRIALS.toml", "--model", table, "--base",
                               "kvlcc2-model", "--samples", "20", "--seed", "3",
                               "--no-plots", "--no-checks", "--out", out])
    assert status == 0, err
    assert "inside the model's 95 % interval" in stdout
    doc = json.loads((out / "model_vs_trials.json").read_text())
    assert doc["monte_carlo"]["samples"] == 20 and doc["monte_carlo"]["seed"] == 3
    assert doc["monte_carlo"]["draws"]["covariance"] in ("statistical", "combined")
    rows = list(csv.DictReader(open(out / "model_vs_trials.csv")))
    td = {r["label"]: r for r in rows if r["index"] == "tactical_diameter_L"}
    assert td["turn_deep"]["trial_inside"] == "yes" and td["turn_shallow"]["trial_inside"] == "no"
    r = td["turn_deep"]
    assert float(r["mc_q2.5"]) < float(r["model"]) < float(r["mc_q97.5"])
    md = (out / "model_vs_trials.md").read_text()
    assert "| index | trial | model | E % | model 95 % interval | trial inside |" in md
    # the trials ran at the tests' Froude number: no speed flag
    assert not any(t["condition"]["flags"] for t in doc["trials"])


@pytest.mark.slow
def test_a_bundled_ship_with_samples_says_it_has_no_uncertainty(cli, trials_dir, tmp_path):
    out = tmp_path / "out"
    status, stdout, err = cli(["trials", trials_dir / "TRIALS.toml", "--model",
                               "kvlcc2-model", "--samples", "10", "--no-plots", "--out", out])
    assert status == 0, err
    doc = json.loads((out / "model_vs_trials.json").read_text())
    assert doc["monte_carlo"] is None
    assert any("no Monte Carlo" in n and "carry no uncertainty" in n for n in doc["notes"])
    assert "no Monte Carlo" in stdout


# -- scale, speed, depth, waves ------------------------------------------------------------
@pytest.mark.slow
def test_model_scale_trials_are_froude_scaled_to_a_full_scale_model(trials, kvlcc2):
    """The KVLCC2 model's records (L = 7 m, [ship] scale 45.714) against the full-scale
    KVLCC2 (320 m, the same prime coefficients): the deviations are the closed loop's, the
    model ran at U0 sqrt(lambda), and the table is at the trials' scale."""
    tf, results = trials
    runs, sc = run_on_model(kvlcc2, results, tf.ship)
    assert sc.factor == pytest.approx(320.0 / 7.0, rel=1e-12)
    assert "Froude-scaled" in sc.note and "sqrt(lambda)" in sc.note
    rows = _rows(runs[0])
    for k in ("advance_m", "tactical_diameter_m", "time_90_s", "advance_L", "time_90_prime"):
        assert abs(rows[k]["E_percent"]) < 0.05, (k, rows[k])
    assert rows["advance_m"]["trial"] == pytest.approx(21.56, rel=1e-3)  # model scale, m
    assert runs[0].orders["rates_deg_s"][0] == pytest.approx(2.32, rel=0.03)  # full scale
    rows = _rows(runs[2])
    assert abs(rows["overshoot_1_deg"]["difference"]) < 0.05


def test_lengths_no_scale_explains_are_refused(trials, kvlcc2, tmp_path):
    from pmmkit.trials.file import TrialShip

    tf, results = trials
    with pytest.raises(InputError, match="which no declared scale explains"):
        run_on_model(kvlcc2, results, TrialShip(name="x", L=7.0))
    with pytest.raises(InputError, match=r"scale = 30.*a length ratio of 30"):
        run_on_model(kvlcc2, results, TrialShip(name="x", L=7.0, scale=30.0))


@pytest.fixture(scope="module")
def flagged_dir(tmp_path_factory, truth_runs, kvlcc2_model):
    """A turn at 1.25 times the tested speed, in 0.8 m of water; the zig-zag in waves."""
    d = tmp_path_factory.mktemp("flags")
    fast, _ = turning_circle(kvlcc2_model, 35.0, "starboard", dt=0.05, psi_end_deg=600.0,
                             U0=1.25 * kvlcc2_model.operation.U0)
    tank_file(d / "fast.dat", trial_record(fast, dt=0.05, seed=6))
    tank_file(d / "zz.dat", trial_record(truth_runs[1], dt=0.05, heading_deg=330.0, seed=3))
    trials_toml(d / "TRIALS.toml", [
        tank_entry("fast.dat", label="fast"),
        zz_entry("zz.dat", label="zz", extra='waves = "H=0.05,T=1.5,from=0"')],
        extra="[condition]\ndepth = 0.8")
    return d


@pytest.mark.slow
def test_speed_depth_and_waves_are_flagged(cli, flagged_dir, bench_trials, tmp_path):
    """A model built from tests at Fn 0.142 against a trial at Fn 0.178: warned; 0.8 m of
    water (h/T 1.76) against a deep-water model and waves against a calm-water one: flagged,
    in the files and on stderr."""
    bench, deep, d, _, _ = bench_trials
    a, _ = _build(bench, deep, 1, d)
    table = tmp_path / "deep"
    table.mkdir()
    a.write(table)
    out = tmp_path / "out"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        status, stdout, err = cli(["trials", flagged_dir / "TRIALS.toml", "--model", table,
                                   "--base", "kvlcc2-model", "--no-plots", "--no-checks",
                                   "--out", out])
    assert status == 0, err
    said = " ".join(str(w.message) for w in caught)
    doc = json.loads((out / "model_vs_trials.json").read_text())
    fast, zz = doc["trials"]
    assert any("outside what the tests covered" in f and "Fn 0.178" in f and "Fn 0.142" in f
               for f in fast["condition"]["flags"])
    assert fast["condition"]["h_over_T"] == pytest.approx(0.8 / 0.455, rel=1e-3)
    assert any(f.startswith("shallow water") for f in fast["condition"]["flags"])
    assert any(f.startswith("waves") and "regular waves H = 0.05 m" in f
               for f in zz["condition"]["flags"])
    assert not any("outside what the tests covered" in f for f in zz["condition"]["flags"])
    assert "fast: the speed" in said and "zz: waves" in said
    md = (out / "model_vs_trials.md").read_text()
    assert "- flagged: shallow water" in md


@pytest.mark.parametrize("extra, message", [
    ('[condition]\ndepth = -1.0', "condition.depth"),
    ('[condition]\nwaves = "H=abc"', "condition.waves.H"),
    ('[condition]\nwave = "H=1,T=2,from=0"', "unknown key 'wave'"),
    ('[condition]\nwaves = 3', "expected the sea state"),
])
def test_bad_condition_keys_are_one_clear_error(trials_dir, tmp_path, extra, message):
    text = (trials_dir / "TRIALS.toml").read_text().replace("[[trials]]", extra + "\n[[trials]]",
                                                            1)
    (trials_dir / "C.toml").write_text(text)
    with pytest.raises(InputError, match=message):
        load_trials(trials_dir / "C.toml")


# -- bad input -----------------------------------------------------------------------------
def _one_line_exit_2(cli, argv, out):
    status, stdout, err = cli(argv + ["--out", out])
    assert status == 2, (stdout, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pmmkit: error: "), err
    assert not out.exists()
    return lines[0]


def test_a_model_file_that_does_not_exist(cli, trials_dir, tmp_path):
    line = _one_line_exit_2(cli, ["trials", trials_dir / "TRIALS.toml", "--model",
                                  tmp_path / "nothing.json"], tmp_path / "out")
    assert "nothing.json" in line


def test_a_trial_kind_the_model_does_not_run(cli, trials_dir, tmp_path):
    text = (trials_dir / "TRIALS.toml").read_text()
    text += ('\n[[trials]]\nfile = "s1.dat"\nlabel = "autopilot"\nkind = "course_keeping"\n'
             'heading = 20.0\nrudder_sign = "port_positive"\n'
             + "channels = " + tank_entry("x").split("channels = ")[1])
    (trials_dir / "CK.toml").write_text(text)
    line = _one_line_exit_2(cli, ["trials", trials_dir / "CK.toml", "--model", "kvlcc2-model"],
                            tmp_path / "out")
    assert "course-keeping trial is not run on a model" in line and "autopilot" in line


def test_a_rudder_beyond_the_models_limit(cli, trials_dir, kvlcc2_model, tmp_path):
    doc = kvlcc2_model.to_dict()
    doc["operation"]["rudder_limit_deg"] = 30.0
    (tmp_path / "m30.json").write_text(json.dumps(doc))
    line = _one_line_exit_2(cli, ["trials", trials_dir / "TRIALS.toml", "--model",
                                  tmp_path / "m30.json", "--no-checks"], tmp_path / "out")
    assert "beyond the rudder limit 30 deg" in line and "cannot run this trial" in line


@pytest.mark.parametrize("argv, message", [
    (["--samples", "10"], "go with --model"),
    (["--base", "kvlcc2"], "go with --model"),
    (["--model", "kvlcc2-model", "--seed", "2"], "--seed goes with --samples"),
    (["--model", "kvlcc2-model", "--samples", "1"], "--samples must be an integer >= 2"),
])
def test_model_flags_without_what_they_go_with(cli, trials_dir, tmp_path, argv, message):
    line = _one_line_exit_2(cli, ["trials", trials_dir / "TRIALS.toml"] + argv,
                            tmp_path / "out")
    assert message in line


# -- the files, the plots, the report ------------------------------------------------------
def test_the_files_of_the_comparison(cli, trials_dir, tmp_path):
    out = tmp_path / "out"
    status, stdout, err = cli(["trials", trials_dir / "TRIALS.toml", "--model", "kvlcc2-model",
                               "--no-plots", "--out", out])
    assert status == 0, err
    assert "the model kvlcc2-model against the trials" in stdout
    rows = list(csv.DictReader(open(out / "model_vs_trials.csv")))
    assert {r["row"] for r in rows} == {"trial", "group"}
    adv = next(r for r in rows if r["label"] == "stbd 1" and r["index"] == "advance_m")
    assert adv["unit"] == "m" and float(adv["trial_n"]) == 1
    e = 100 * (float(adv["model"]) - float(adv["trial"])) / float(adv["trial"])
    assert float(adv["E_percent"]) == pytest.approx(e, rel=1e-9)
    grp = next(r for r in rows if r["row"] == "group" and r["index"] == "advance_L")
    assert grp["trial_n"] == "2" and float(grp["trial_std"]) > 0
    doc = json.loads((out / "model_vs_trials.json").read_text())
    assert "measured rudder reduced to its movements" in doc["rudder_rule"]
    assert doc["deviation"] == "E% = (model - trial) / trial x 100"
    t0 = doc["trials"][0]
    assert t0["rudder_orders"][0]["to_deg"] == pytest.approx(35.0, abs=0.1)
    assert t0["condition"]["U0_m_s"] == pytest.approx(1.179, rel=1e-3)
    run = np.loadtxt(out / t0["run"], delimiter=",")
    assert run.shape[1] == 10 and run[0, 0] == 0.0 and run[-1, 3] > 2 * math.pi
    md = (out / "model_vs_trials.md").read_text()
    assert "| Advance, AD/L, - |" in md and "+- " in md and "(n = 2)" in md
    assert (out / "trial_indices.csv").exists()  # part 1's files beside


@pytest.mark.slow
def test_the_overlays_and_the_report(cli, trials_dir, tmp_path):
    out = tmp_path / "out"
    assert cli(["trials", trials_dir / "TRIALS.toml", "--model", "kvlcc2-model", "-q",
                "--dpi", "60", "--out", out]).status == 0
    names = {p.name for p in (out / "plots").iterdir()}
    assert {n for n in names if "_vs_model_" in n} >= {
        f"{s}_vs_model_{w}.png" for s in ("zz",) for w in ("track", "history")}
    assert len([n for n in names if n.endswith("_vs_model_track.png")]) == 3
    status, stdout, err = cli(["report", out])
    assert status == 0, err
    html = (out / "report.html").read_text()
    assert "The model against the trials" in html and "Tactical diameter, TD/L" in html
    assert "the trial's and the model's tracks" in html
