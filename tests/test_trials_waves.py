"""The model against trials in waves: ``pmmkit trials TRIALS.toml --model MODEL --wave-loads
SOURCE`` (docs/trials.md, "Trials in waves").

Strongest first. Closed loop: a bundled model's turning circle and zig-zag in waves, simulated
by ``pmmkit simulate``'s own code path (:func:`pmmkit.cli.simulate._in_waves`, the wave loads
of the bundled KVLCC2 hull), written as tank records (tests/test_trials.py: noise, a
wave-frequency oscillation, a drifting approach, the tank's axes turned 200 and 330 deg) with
the sea stated in the record's own axes, and run through the command on the same model: the
indices come back within the calm-water closed loop's tolerances (tests/test_trials_model.py)
when the model runs in the trial's sea, and are clearly off (the circle drifts) when it runs in
calm water or in the sea not turned by the record's approach heading. A heading channel
declared port-positive gives the same, and so does a port turn in an irregular sea with the
speed held (--propulsion speed). The calm trial of the same file runs as without waves,
number for number. Model-scale records in waves against the full-scale KVLCC2: the sea
Froude-scaled. The sea of the model run itself (scale and direction), and the error cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import warnings

import numpy as np
import pytest
from test_trials import _zigzag_past_fifth, tank_entry, tank_file, trial_record, trials_toml
from test_trials_model import (TURN_ABS, TURN_REL, ZIGZAG_ABS, ZIGZAG_REL, _one_line_exit_2,
                               zz_entry)

from pmmkit.cli.simulate import _in_waves, _wave_coefficients
from pmmkit.errors import InputError
from pmmkit.simulation.manoeuvres import turning_circle
from pmmkit.trials import analyse_trial, load_trials
from pmmkit.trials.model import Scaling, conditions, deviation_rows, model_sea, run_on_model

#: The seas as 'pmmkit simulate --waves' takes them (relative to the approach course): a
#: regular wave of lambda/L ~ 1 from 30 deg off the starboard bow; a shorter one met at
#: chi = 200 deg (bow quartering from port) by the zig-zag.
TURN_SEA = "H=0.12,T=2.1,from=30"
ZZ_SEA = "H=0.08,T=1.6,heading=200"
#: The tank's axes of the records (trial_record turns them by this, deg).
TURN_AXES, ZZ_AXES = 200.0, 330.0


def _in_sea(model, waves):
    """The model in a sea, as 'pmmkit simulate --waves ... --wave-loads kvlcc2' makes it."""
    args = argparse.Namespace(waves=waves, wave_loads="kvlcc2", wave_method="hull",
                              propulsion="rps")
    return _in_waves(args, model)


@pytest.fixture(scope="module")
def wave_runs(kvlcc2_model):
    """The KVLCC2 model's 35 deg starboard turn in TURN_SEA, its 10/10 port zig-zag (to a
    sixth execute) in ZZ_SEA and its calm-water turn, at 20 Hz."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the turn in waves is not steady, by nature
        turn, _ = turning_circle(_in_sea(kvlcc2_model, TURN_SEA)[0], 35.0, "starboard",
                                 dt=0.05, psi_end_deg=600.0)
        zz = _zigzag_past_fifth(_in_sea(kvlcc2_model, ZZ_SEA)[0], 10.0, 10.0, "port", 0.05)
    calm, _ = turning_circle(kvlcc2_model, 35.0, "starboard", dt=0.05, psi_end_deg=600.0)
    return turn, zz, calm


def _port_positive(rec: dict) -> dict:
    """The record with its heading channel (heading and yaw rate) positive to port."""
    return dict(rec, heading=np.mod(-rec["heading"], 2 * math.pi), r=-rec["r"])


@pytest.fixture(scope="module")
def waves_dir(tmp_path_factory, wave_runs):
    """The turn in waves (its sea from 30 + 200 = 230 deg in the record's axes), the same
    record with a port-positive heading channel (from = -230 = 130 deg as that channel reads
    headings), the same sea not turned by the record's axes (from = 30), the zig-zag (its sea
    by the encounter angle at the approach), and the calm turn."""
    d = tmp_path_factory.mktemp("waves")
    turn, zz, calm = wave_runs
    rec = trial_record(turn, dt=0.05, seed=1, heading_deg=TURN_AXES)
    tank_file(d / "wavy.dat", rec)
    tank_file(d / "port.dat", _port_positive(rec))
    tank_file(d / "zz.dat", trial_record(zz, dt=0.05, heading_deg=ZZ_AXES, seed=3))
    tank_file(d / "calm.dat", trial_record(calm, dt=0.05, seed=2))
    frm = 30.0 + TURN_AXES
    trials_toml(d / "TRIALS.toml", [
        tank_entry("wavy.dat", label="wavy", extra=f'waves = "H=0.12,T=2.1,from={frm:g}"'),
        tank_entry("port.dat", label="port", extra='heading_sign = "port_positive"\n'
                                                   f'waves = "H=0.12,T=2.1,from={-frm:g}"'),
        tank_entry("wavy.dat", label="unturned", extra='waves = "H=0.12,T=2.1,from=30"'),
        zz_entry("zz.dat", label="zz", extra=f'waves = "{ZZ_SEA}"'),
        tank_entry("calm.dat", label="calm")])
    return d


def _run(cli, d, out, *more):
    status, stdout, err = cli(["trials", d / "TRIALS.toml", "--model", "kvlcc2-model",
                               "--no-plots", *more, "--out", out])
    assert status == 0, err
    return json.loads((out / "model_vs_trials.json").read_text()), stdout


@pytest.fixture(scope="module")
def in_waves(cli_module, waves_dir, tmp_path_factory):
    """The command with --wave-loads kvlcc2, and without."""
    out = tmp_path_factory.mktemp("runs")
    return (_run(cli_module, waves_dir, out / "waves", "--wave-loads", "kvlcc2"),
            _run(cli_module, waves_dir, out / "calm"))


@pytest.fixture(scope="module")
def cli_module():
    """The command line in-process, for module-scoped fixtures (the conftest's ``cli`` is
    per test): (status, stdout, stderr)."""
    import contextlib
    import io

    from pmmkit.cli import main

    def run(argv):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            warnings.simplefilter("ignore")
            status = main([str(a) for a in argv])
        return status, out.getvalue(), err.getvalue()
    return run


def _rows(doc, label) -> dict:
    trial = next(t for t in doc["trials"] if t["label"] == label)
    return {r["index"]: r for r in trial["rows"]}


def _within_closed_loop(rows, kind):
    rel = TURN_REL if kind == "turning" else ZIGZAG_REL
    ab = TURN_ABS if kind == "turning" else ZIGZAG_ABS
    for k, tol in rel.items():
        assert abs(rows[k]["E_percent"]) < 100 * tol, (k, rows[k])
    for k, tol in ab.items():
        assert abs(rows[k]["difference"]) < tol, (k, rows[k])


# -- the closed loop -----------------------------------------------------------------------
@pytest.mark.slow
def test_trials_in_waves_read_back_on_the_model_in_their_sea(in_waves):
    """The turn and the zig-zag in waves, run on the model in their own seas: the calm-water
    closed loop's tolerances; the port-positive heading channel with its own 'from' the
    same."""
    (doc, stdout), _ = in_waves
    for label in ("wavy", "port"):
        _within_closed_loop(_rows(doc, label), "turning")
    _within_closed_loop(_rows(doc, "zz"), "zigzag")
    assert "waves: 4 trial(s) run in their own sea with the mean wave loads of kvlcc2" in stdout
    # the model's sea is the simulation's: 30 deg off the starboard bow at the approach
    for label in ("wavy", "port"):
        c = next(t for t in doc["trials"] if t["label"] == label)["condition"]
        assert c["encounter_at_approach_deg"] == pytest.approx(150.0, abs=0.01)
        assert c["wave_direction_model_deg"] == pytest.approx(210.0, abs=0.01)
        assert not c["flags"]
        assert any(n.startswith("waves: the model ran in the trial's sea") and "kvlcc2" in n
                   and "wave-frequency motion is not modelled" in n for n in c["notes"])
    zz = next(t for t in doc["trials"] if t["label"] == "zz")["condition"]
    assert zz["encounter_at_approach_deg"] == pytest.approx(200.0, abs=1e-9)


@pytest.mark.slow
def test_a_sea_not_turned_by_the_records_axes_or_calm_water_is_clearly_off(in_waves):
    """The same record with its sea read as relative to the approach (from = 30 in the
    record's axes), or run in calm water: the circle the waves pushed is not the model's."""
    (doc, _), (calm, _) = in_waves
    for rows in (_rows(doc, "unturned"), _rows(calm, "wavy")):
        assert abs(rows["tactical_diameter_L"]["E_percent"]) > 10, rows["tactical_diameter_L"]
        assert abs(rows["transfer_L"]["E_percent"]) > 10
    unturned = next(t for t in doc["trials"] if t["label"] == "unturned")["condition"]
    assert unturned["encounter_at_approach_deg"] == pytest.approx(350.0, abs=0.01)
    # without --wave-loads the trial in waves stays flagged, and no sea is said
    wavy = next(t for t in calm["trials"] if t["label"] == "wavy")["condition"]
    assert any(f.startswith("waves: the trial ran in regular waves H = 0.12 m") and
               "coming from 230 deg in the record's axes" in f and "calm-water model" in f
               for f in wavy["flags"])
    assert "sea_model" not in wavy and "waves" not in calm


@pytest.mark.slow
def test_the_calm_trial_runs_as_without_the_waves_of_the_others(in_waves):
    """A calm trial beside trials in waves: the same batch step, the same numbers (to the
    rounding of a batch of another size, 1e-15)."""
    (doc, _), (calm, _) = in_waves
    a, b = _rows(doc, "calm"), _rows(calm, "calm")
    assert a.keys() == b.keys()
    for k in a:
        assert a[k]["trial"] == b[k]["trial"]
        assert a[k]["model"] == pytest.approx(b[k]["model"], rel=1e-12, abs=1e-12), k
    _within_closed_loop(_rows(doc, "calm"), "turning")


@pytest.mark.slow
def test_the_files_say_the_sea_and_the_loads(in_waves):
    (doc, _), _ = in_waves
    w = doc["waves"]
    assert w["wave_loads"] == "kvlcc2" and w["method"] == "hull" and w["propulsion"] == "rps"
    assert "Liu & Papanikolaou" in w["source"] and "Froude-scaled" in w["rule"]
    assert "wave-frequency motion is not modelled" in w["rule"]


@pytest.mark.slow
def test_the_approach_speed_the_models_revolutions_give_in_the_sea_is_said(in_waves,
                                                                             kvlcc2_model):
    """At fixed rps the model does not hold the trial's approach speed in the sea: the note
    gives the steady speed it tends to on the approach heading, checked on simulate's own
    model in that sea: at U0 it decelerates, at the noted speed its surge acceleration is
    nil (a free straight run is no check: the mean yaw moment of the waves turns it)."""
    import re

    (doc, _), (calm, _) = in_waves
    trial = next(t for t in doc["trials"] if t["label"] == "wavy")
    note = next(n for n in trial["notes"] if "settles at" in n)
    U0, Us, pct = (float(x) for x in re.search(
        r"U0 = ([\d.]+) m/s the model settles at ([\d.]+) m/s \(([-+\d.]+) %\)", note).groups())
    assert Us < U0 and pct == pytest.approx(100 * (Us / U0 - 1), abs=0.06)
    p = _in_sea(kvlcc2_model, TURN_SEA)[0].prepare(trial["condition"]["U0_m_s"])
    zero = np.zeros(1)

    def udot(u):  # m/s^2, straight ahead on the approach heading (psi = 0)
        return float(p.accelerations(np.array([u]), zero, zero, zero, psi=zero)[0][0])

    scale = abs(udot(U0))  # the deceleration at U0, m/s^2
    assert udot(U0) < 0 and abs(udot(Us)) < 2e-3 * scale + 1e-12
    assert udot(Us * 0.99) > 0 > udot(Us * 1.01)  # the noted speed is the balance (4 digits)
    assert not any("settles at" in n for t in calm["trials"] for n in t["notes"])
    calm_trial = next(t for t in doc["trials"] if t["label"] == "calm")
    assert not any("settles at" in n for n in calm_trial["notes"])


@pytest.mark.slow
def test_the_markdown_notes_the_sea(cli, waves_dir, tmp_path):
    """One trial in waves and one calm, through the command: the Markdown says the rule and
    notes the trial's sea; the calm trial says nothing of waves."""
    text = (waves_dir / "TRIALS.toml").read_text()
    keep = [b for b in text.split("[[trials]]")[1:] if 'label = "wavy"' in b]
    head = text.split("[[trials]]")[0]
    (waves_dir / "ONE.toml").write_text(head + "".join(f"[[trials]]{b}" for b in keep))
    out = tmp_path / "out"
    status, stdout, err = cli(["trials", waves_dir / "ONE.toml", "--model", "kvlcc2-model",
                               "--wave-loads", "kvlcc2", "--propulsion", "speed", "--no-plots",
                               "-q", "--out", out])
    assert status == 0, err
    md = (out / "model_vs_trials.md").read_text()
    assert "Waves: a trial in waves is run in its own sea" in md
    assert "propulsion speed: the speed held" in md
    assert "- waves: the model ran in the trial's sea" in md and "- flagged: waves" not in md
    doc = json.loads((out / "model_vs_trials.json").read_text())
    assert doc["waves"]["propulsion"] == "speed"


# -- the scale -----------------------------------------------------------------------------
@pytest.mark.slow
def test_model_scale_trials_in_waves_against_a_full_scale_model(waves_dir, kvlcc2):
    """The KVLCC2 model's records in waves (L = 7 m, scale 45.714) against the full-scale
    KVLCC2 with the same hull's loads: the sea Froude-scaled (H x lambda, T x sqrt(lambda)),
    the indices those of the closed loop."""
    tf = load_trials(waves_dir / "TRIALS.toml")
    spec = next(s for s in tf.trials if s.label == "wavy")
    results = [analyse_trial(spec, tf.ship)]
    W = _wave_coefficients(argparse.Namespace(wave_loads="kvlcc2", wave_method="hull"),
                           kvlcc2)
    sc = Scaling(kvlcc2.ship.L / tf.ship.L)
    sea = model_sea(spec, results[0].record, sc)
    lam = kvlcc2.ship.L / 7.0
    assert sea.height == pytest.approx(0.12 * lam, rel=1e-12)
    assert sea.period == pytest.approx(2.1 * math.sqrt(lam), rel=1e-12)
    assert sea.wavelength / kvlcc2.ship.L == pytest.approx(6.883 / 7.0, rel=1e-3)
    conds, _ = conditions(results, kvlcc2, sc, wave_source="kvlcc2")
    assert "H = 5.48571 m, T = 14.1986 s (lambda = 314.7 m, lambda/L 0.983), chi = 150 deg" \
        in conds[0]["sea_model"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        runs, sc2 = run_on_model(kvlcc2, results, tf.ship, wave_loads=W)
    assert sc2.factor == pytest.approx(lam, rel=1e-12)
    rows = {r["index"]: r for r in deviation_rows(runs[0])}
    for k in ("advance_m", "tactical_diameter_m", "transfer_m", "time_90_s", "time_180_s",
              "advance_L", "tactical_diameter_L"):
        assert abs(rows[k]["E_percent"]) < 0.05, (k, rows[k])
    # and in calm water the full-scale model is as far off as the model-scale one
    runs_calm, _ = run_on_model(kvlcc2, results, tf.ship)
    calm = {r["index"]: r for r in deviation_rows(runs_calm[0])}
    assert abs(calm["tactical_diameter_L"]["E_percent"]) > 10


# -- the sea of the model's run ------------------------------------------------------------
@pytest.fixture(scope="module")
def one_trial(waves_dir):
    tf = load_trials(waves_dir / "TRIALS.toml")
    spec = next(s for s in tf.trials if s.label == "wavy")
    return spec, analyse_trial(spec, tf.ship).record


@pytest.mark.parametrize("keys, sign, expect_heading", [
    # from in the record's axes, less the approach heading psi0
    ({"H": 0.1, "T": 1.5, "from": 200.0}, "starboard_positive", 180.0),
    ({"H": 0.1, "T": 1.5, "from": 290.0}, "starboard_positive", 90.0),
    ({"H": 0.1, "T": 1.5, "from": 20.0}, "starboard_positive", 0.0),
    # a port-positive heading channel reads -psi: from = -200 is dead ahead
    ({"H": 0.1, "T": 1.5, "from": -200.0}, "port_positive", 180.0),
    ({"H": 0.1, "T": 1.5, "from": 70.0}, "port_positive", 90.0),
    # heading is the encounter angle at the approach, whatever the axes
    ({"Hs": 0.1, "Tp": 1.5, "heading": 135.0}, "port_positive", 135.0),
])
def test_the_models_sea_is_turned_by_the_approach_heading(one_trial, keys, sign,
                                                          expect_heading):
    spec, rec = one_trial
    psi0 = math.degrees(rec.psi0)
    assert psi0 == pytest.approx(200.0, abs=0.01)
    # the exact approach heading of the record, so that the expected angles are exact
    keys = {k: (v + psi0 - 200.0 if sign == "starboard_positive" else v - psi0 + 200.0)
            if k == "from" else v for k, v in keys.items()}
    spec = dataclasses.replace(spec, heading_sign=sign, wave_keys=keys)
    sea = model_sea(spec, rec, Scaling(1.0))
    assert sea.approach_heading_deg == pytest.approx(expect_heading % 360.0, abs=1e-9)


def test_the_models_sea_is_froude_scaled(one_trial):
    spec, rec = one_trial
    for keys, depth in (({"H": 0.1, "T": 1.5, "heading": 180.0, "depth": 1.0}, None),
                        ({"Hs": 0.1, "Tp": 1.5, "gamma": 2.0, "heading": 180.0}, 1.2)):
        s = dataclasses.replace(spec, wave_keys=keys, depth=depth)
        trial, model = model_sea(s, rec, Scaling(1.0)), model_sea(s, rec, Scaling(4.0))
        if "H" in keys:
            assert (model.height, model.period, model.depth) == pytest.approx(
                (0.4, 3.0, 4.0), rel=1e-12)
            assert model.wavelength == pytest.approx(4 * trial.wavelength, rel=1e-9)
        else:
            assert (model.Hs, model.Tp, model.gamma, model.depth) == pytest.approx(
                (0.4, 3.0, 2.0, 4.8), rel=1e-12)
            w1, l1 = trial.weights(7.0)
            w4, l4 = model.weights(28.0)
            assert l4 == pytest.approx(l1, rel=1e-9) and w4 == pytest.approx(16 * w1, rel=1e-9)
    assert model_sea(dataclasses.replace(spec, wave_keys=None), rec, Scaling(1.0)) is None


def test_the_trials_file_says_from_in_the_records_axes(waves_dir):
    tf = load_trials(waves_dir / "TRIALS.toml")
    by = {s.label: s for s in tf.trials}
    assert by["wavy"].waves.startswith("regular waves H = 0.12 m, T = 2.1 s (lambda = 6.883 m")
    assert "coming from 230 deg in the record's axes" in by["wavy"].waves
    assert by["wavy"].wave_keys == {"H": 0.12, "T": 2.1, "from": 230.0}
    assert "chi = 200 deg" in by["zz"].waves and "at the approach" in by["zz"].waves
    assert by["calm"].waves is None and by["calm"].wave_keys is None


# -- bad input -----------------------------------------------------------------------------
def test_wave_loads_without_a_trial_in_waves(cli, waves_dir, tmp_path):
    text = (waves_dir / "TRIALS.toml").read_text()
    calm = "[[trials]]" + text.split("[[trials]]")[-1]
    (waves_dir / "CALM.toml").write_text(text.split("[[trials]]")[0] + calm)
    line = _one_line_exit_2(cli, ["trials", waves_dir / "CALM.toml", "--model", "kvlcc2-model",
                                  "--wave-loads", "kvlcc2"], tmp_path / "out")
    assert "--wave-loads kvlcc2: no trial of CALM.toml is in waves" in line


@pytest.mark.parametrize("argv, message", [
    (["--wave-loads", "kvlcc2"], "--wave-loads go with --model"),
    (["--model", "kvlcc2-model", "--propulsion", "speed"],
     "--propulsion go with --wave-loads SOURCE"),
    (["--model", "kvlcc2-model", "--wave-method", "faltinsen"],
     "--wave-method go with --wave-loads SOURCE"),
    (["--model", "kvlcc2-model", "--wave-loads", "nothing.csv"], "nothing.csv"),
    (["--model", "kvlcc2-model", "--wave-loads", "kvlcc2", "--wave-method", "guess"], "guess"),
    pytest.param(["--model", "kvlcc2-model", "--wave-loads", "s175"], "not the same hull",
                 marks=pytest.mark.slow),
])
def test_bad_wave_flags_are_one_clear_error(cli, waves_dir, tmp_path, argv, message):
    line = _one_line_exit_2(cli, ["trials", waves_dir / "TRIALS.toml", "--no-checks"] + argv,
                            tmp_path / "out")
    assert message in line


@pytest.mark.parametrize("waves, message", [
    ("H=0.1,T=1.2,from=0,heading=180", "give the waves' direction once"),
    ("H=0.1,T=0.2,from=0", "steeper than breaking"),
    ("H=0.1,Tp=1.2,from=0", "not H and Tp"),
])
def test_bad_seas_of_a_trial_are_refused_on_reading(waves_dir, waves, message):
    text = (waves_dir / "TRIALS.toml").read_text().replace(
        "[[trials]]", f'[condition]\nwaves = "{waves}"\n[[trials]]', 1)
    (waves_dir / "BAD.toml").write_text(text)
    with pytest.raises(InputError, match=message):
        load_trials(waves_dir / "BAD.toml")


@pytest.mark.slow
def test_a_monte_carlo_in_waves_has_the_nominal_run_as_set_zero(waves_dir, kvlcc2_model):
    """Draws of the model in a trial's sea: set 0 is the nominal run in that sea, the draws
    spread about it."""
    tf = load_trials(waves_dir / "TRIALS.toml")
    results = [analyse_trial(next(s for s in tf.trials if s.label == "wavy"), tf.ship)]
    W = _wave_coefficients(argparse.Namespace(wave_loads="kvlcc2", wave_method="hull"),
                           kvlcc2_model)
    Nv = float(kvlcc2_model.hull.as_dict()["Nv"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        nominal, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=W)
        mc, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=W,
                             coefficients={"Nv": np.array([Nv, 0.9 * Nv, 1.1 * Nv])})
    for k, v in nominal[0].values.items():
        assert mc[0].values[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    td = mc[0].samples["tactical_diameter_L"]
    assert td.size == 2 and td.min() < nominal[0].values["tactical_diameter_L"] < td.max()


@pytest.mark.slow
def test_an_irregular_sea_with_the_speed_held_reads_back(kvlcc2_model, tmp_path):
    """A port turn in a JONSWAP sea from 45 deg off the port bow, simulated with the speed
    held (--propulsion speed): run with the same propulsion it reads back within the closed
    loop's tolerances; with the propeller at fixed rps instead, it is clearly off."""
    wm, loads = _in_waves(argparse.Namespace(
        waves="Hs=0.12,Tp=2.1,gamma=3.3,from=-45", wave_loads="kvlcc2", wave_method="hull",
        propulsion="speed"), kvlcc2_model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        turn, _ = turning_circle(wm, 35.0, "port", dt=0.05, psi_end_deg=600.0)
    tank_file(tmp_path / "w.dat", trial_record(turn, dt=0.05, seed=4, heading_deg=TURN_AXES))
    trials_toml(tmp_path / "T.toml", [tank_entry(
        "w.dat", label="w", extra=f'waves = "Hs=0.12,Tp=2.1,gamma=3.3,from={TURN_AXES - 45:g}"')])
    tf = load_trials(tmp_path / "T.toml")
    results = [analyse_trial(s, tf.ship) for s in tf.trials]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        held, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=loads.coefficients,
                               propulsion="speed")
        rps, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=loads.coefficients)
    _within_closed_loop({r["index"]: r for r in deviation_rows(held[0])}, "turning")
    off = {r["index"]: r for r in deviation_rows(rps[0])}
    assert abs(off["tactical_diameter_L"]["E_percent"]) > 3


def test_the_approach_propulsion_holds_the_approach_speed_in_the_sea(kvlcc2_model):
    """--propulsion approach: straight ahead at the start the model is in balance at U0 in
    the sea (steady speed U0; at rps it settles 36 % lower in this steep sea), and a batch
    member runs as the single-member path does."""
    from pmmkit.simulation.in_waves import steady_speed

    U0 = kvlcc2_model.operation.U0
    held = _in_sea_with(kvlcc2_model, TURN_SEA, "approach")
    assert float(steady_speed(held, U0)[0]) == pytest.approx(U0, rel=1e-8)
    assert float(steady_speed(_in_sea(kvlcc2_model, TURN_SEA)[0], U0)[0]) < 0.7 * U0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, i1 = turning_circle(held, 35.0, "starboard", psi_end_deg=400.0)
        Nv = np.full(2, kvlcc2_model.hull.as_dict()["Nv"])
        _, i2 = turning_circle(held.with_values(Nv=Nv), 35.0, "starboard", psi_end_deg=400.0)
    assert float(i2["tactical_diameter_L"][1]) == pytest.approx(
        float(i1["tactical_diameter_L"][0]), rel=1e-10)
    # the start is a balance: no surge acceleration straight ahead at U0, rudder amidships
    p, zero = held.prepare(U0), np.zeros(1)
    udot = float(p.accelerations(np.array([U0]), zero, zero, zero, psi=zero)[0][0])
    rps = _in_sea(kvlcc2_model, TURN_SEA)[0].prepare(U0)
    udot_rps = float(rps.accelerations(np.array([U0]), zero, zero, zero, psi=zero)[0][0])
    assert udot_rps < 0 and abs(udot) < 1e-9 * abs(udot_rps)


def _in_sea_with(model, waves, propulsion):
    return _in_waves(argparse.Namespace(waves=waves, wave_loads="kvlcc2", wave_method="hull",
                                        propulsion=propulsion), model)[0]


@pytest.mark.slow
def test_a_trial_steady_in_the_sea_reads_back_with_the_approach_propulsion(kvlcc2_model,
                                                                           tmp_path):
    """A turn simulated from a steady approach in the sea (--propulsion approach) as a tank
    record: run with the same propulsion it reads back within the closed loop's tolerances
    and carries no 'settles at' note; at fixed rps it is clearly off."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        turn, _ = turning_circle(_in_sea_with(kvlcc2_model, TURN_SEA, "approach"), 35.0,
                                 "starboard", dt=0.05, psi_end_deg=600.0)
    tank_file(tmp_path / "w.dat", trial_record(turn, dt=0.05, seed=5, heading_deg=TURN_AXES))
    trials_toml(tmp_path / "T.toml", [tank_entry(
        "w.dat", label="w", extra=f'waves = "H=0.12,T=2.1,from={30.0 + TURN_AXES:g}"')])
    tf = load_trials(tmp_path / "T.toml")
    results = [analyse_trial(s, tf.ship) for s in tf.trials]
    W = _wave_coefficients(argparse.Namespace(wave_loads="kvlcc2", wave_method="hull"),
                           kvlcc2_model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        held, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=W,
                               propulsion="approach")
        rps, _ = run_on_model(kvlcc2_model, results, tf.ship, wave_loads=W)
    _within_closed_loop({r["index"]: r for r in deviation_rows(held[0])}, "turning")
    assert not any("settles at" in n for n in held[0].notes)
    assert any("settles at" in n for n in rps[0].notes)
    off = {r["index"]: r for r in deviation_rows(rps[0])}
    assert abs(off["tactical_diameter_L"]["E_percent"]) > 3
