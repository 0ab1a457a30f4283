"""The compiled batch kernel (pmmkit.simulation._compiled, numba) against the numpy path.

Whole batches on both paths (``kernel="numba"`` and ``kernel="numpy"``): the indices, the
trajectories, the controllers' records and the divergence records agree to 1e-12 (relative,
or of the largest magnitude of the quantity where it passes through zero): the same
arithmetic, up to libm against numpy's elementwise functions and the order of the
polynomial's sums. Also which path runs (``kernel=``, ``PMMKIT_KERNEL``), the errors of an
explicit ``numba`` it cannot serve, and that numba is imported only where the kernel runs.
"""

import importlib.util
import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.models import load_model
from pmmkit.simulation import integrate, integration
from pmmkit.simulation.integration import (SimulationDiverged, compiled_path,
                                           divergence_message, kernel_choice)
from pmmkit.simulation.manoeuvres import (AutopilotController, TurningController, pull_out,
                                          simulate_batch, standard_batch, turning_circle,
                                          zigzag)

HAS_NUMBA = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(not HAS_NUMBA, reason="numba is not installed (the compiled "
                                 "path is optional: pip install 'pmmkit[fast]')")
TOL = 1e-12
SHIPS = ("kvlcc2", "mariner", "s175")  # MMG; Abkowitz with and without rigid-body terms


def close(a, b, what, tol=TOL, scaled=False):
    """``a`` is ``b`` to ``tol`` relative (``scaled``: of the largest magnitude of ``b``)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, what
    if b.dtype.kind in "biu":
        assert np.array_equal(a, b), what
        return
    a, b = a.astype(float), b.astype(float)
    assert np.array_equal(np.isnan(a), np.isnan(b)), what
    ok = np.isfinite(b)
    assert np.array_equal(a[~ok], b[~ok], equal_nan=True), what  # the same infinities
    if ok.any():
        scale = np.max(np.abs(b[ok]))
        err = np.abs(a[ok] - b[ok])
        assert np.all(err <= tol * (scale if scaled else np.abs(b[ok]))), (
            what, float(np.max(err / np.maximum(np.abs(b[ok]), 1e-300))))


def same_indices(a, b):
    assert set(a) == set(b)
    for k in b:
        close(a[k], b[k], k)


def same_trajectories(a, b):
    assert np.array_equal(a.t, b.t)
    for k in ("x", "y", "psi", "u", "v", "r", "delta"):
        close(getattr(a, k), getattr(b, k), k, scaled=True)
    assert np.array_equal(a.finished, b.finished)
    assert np.array_equal(a.diverged, b.diverged)
    close(a.t_diverged, b.t_diverged, "t_diverged")
    assert set(a.events) == set(b.events)
    for k in b.events:
        close(a.events[k], b.events[k], k)


def both(run):
    """``run(kernel=...)`` on the compiled and on the numpy path."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmmkitWarning)
        return run(kernel="numba"), run(kernel="numpy")


def random_batch(B, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(5.0, 35.0, B), rng.choice(["starboard", "port"], B),
            np.linspace(5.0, 20.0, B))


# -- the same numbers ----------------------------------------------------------------------
@needs_numba
@pytest.mark.parametrize("name", SHIPS)
def test_turning_circles_are_those_of_the_numpy_path(name):
    model = load_model(name)
    rud, side, _ = random_batch(12, 1)
    for trajectory in (True, False):
        (ta, a), (tb, b) = both(lambda **kw: turning_circle(model, rud, side,
                                                            trajectory=trajectory, **kw))
        same_indices(a, b)
        same_trajectories(ta, tb)


@needs_numba
@pytest.mark.parametrize("name", SHIPS)
def test_zigzags_are_those_of_the_numpy_path(name):
    """Executes located by the event iteration and overshoots interpolated by the recorder
    (told the samples after each block, the records revealed as they filled)."""
    model = load_model(name)
    rud, side, heading = random_batch(12, 2)
    rud = np.minimum(rud, 25.0)
    for trajectory in (True, False):
        (ta, a), (tb, b) = both(lambda **kw: zigzag(model, rud, heading, side,
                                                    trajectory=trajectory, **kw))
        same_indices(a, b)
        same_trajectories(ta, tb)
        assert np.isfinite(a["overshoot_3_deg"]).all()


@needs_numba
@pytest.mark.parametrize("name", ["kvlcc2", "mariner"])
def test_pull_outs_and_standard_batches_are_those_of_the_numpy_path(name):
    model = load_model(name)
    (ta, a), (tb, b) = both(lambda **kw: pull_out(model, np.array([10.0, 20.0, 35.0]),
                                                  ["starboard", "port", "starboard"], **kw))
    same_indices(a, b)
    same_trajectories(ta, tb)
    runs = [{"kind": "turning", "rudder": 35.0}, {"kind": "zigzag", "rudder": 10.0},
            {"kind": "zigzag", "rudder": 20.0, "heading": 10.0, "side": "port"},
            {"kind": "turning", "rudder": 20.0, "side": "port", "psi_end": 400.0}]
    (ta, a), (tb, b) = both(lambda **kw: standard_batch(model, runs, **kw))
    same_trajectories(ta, tb)
    for x, y in zip(a, b):
        same_indices(x, y)


@needs_numba
@pytest.mark.parametrize("name", ["kvlcc2", "mariner"])
def test_monte_carlo_members_are_those_of_the_numpy_path(name):
    """Per-member coefficients (``with_values``), approach speeds and rudder rates."""
    model = load_model(name)
    rng = np.random.default_rng(5)
    B = 40
    poly = model.hull if model.kind == "mmg" else model.poly
    mc = model.with_values(**{k: float(poly.value(k)) * (1 + 0.05 * rng.standard_normal(B))
                              for k in ("Yv", "Nr", "Yr")})
    U0 = model.operation.U0 * rng.uniform(0.8, 1.0, B)
    rate = rng.uniform(1.0, 5.0, B)
    for maneuver in ("turning", "zigzag"):
        a, b = both(lambda **kw: simulate_batch(mc, maneuver, rudder_deg=20.0, U0=U0,
                                                rudder_rate_deg_s=rate, **kw))
        same_indices(a, b)


@needs_numba
@pytest.mark.parametrize("variant", ["carriage", "no_surge_balance"])
def test_abkowitz_variants_are_those_of_the_numpy_path(variant):
    """The carriage-speed prime system and a model without the balancing thrust."""
    from pmmkit.models.abkowitz import AbkowitzModel
    m = load_model("mariner")
    model = AbkowitzModel(m.name, m.ship, m.operation, m.derivatives,
                          m.rigid_body_in_derivatives, variant != "no_surge_balance",
                          prime_speed="carriage" if variant == "carriage" else "total")
    rud, side, heading = random_batch(6, 4)
    a, b = both(lambda **kw: zigzag(model, np.minimum(rud, 20.0), heading, side, **kw)[1])
    same_indices(a, b)
    a, b = both(lambda **kw: turning_circle(model, rud, side, **kw)[1])
    same_indices(a, b)


@needs_numba
def test_a_member_that_blows_up_is_flagged_and_explained_alike(kvlcc2):
    bad = kvlcc2.with_values(Nr=np.array([-0.049, 0.3, -0.049]), Yv=np.array([-0.315, 0.4, -0.3]))
    (ta, a), (tb, b) = both(lambda **kw: turning_circle(bad, 35.0, on_divergence="flag", **kw))
    assert list(ta.diverged) == [False, True, False]
    same_indices(a, b)
    same_trajectories(ta, tb)
    close(ta.before_divergence, tb.before_divergence, "before")
    # the state that blew up: the step that blew it up (by ~1e6) grows the rounding alike
    close(ta.at_divergence, tb.at_divergence, "after", tol=1e-9)
    assert divergence_message(bad, ta, 1) == divergence_message(bad, tb, 1)
    messages = []
    for kernel in ("numba", "numpy"):
        with pytest.raises(SimulationDiverged, match=r"\(batch member 1\) diverged") as exc:
            turning_circle(bad, 35.0, kernel=kernel)
        messages.append(str(exc.value))
    assert messages[0] == messages[1]


@needs_numba
def test_rudder_rates_and_limits_act_alike(kvlcc2):
    rate = np.array([0.5, 2.34, 10.0])
    (ta, a), (tb, b) = both(lambda **kw: turning_circle(kvlcc2, np.array([35.0, 20.0, 5.0]),
                                                        rudder_rate_deg_s=rate, **kw))
    same_indices(a, b)
    same_trajectories(ta, tb)
    assert np.all(np.abs(ta.delta) <= math.radians(35.0) * (1 + 1e-15))
    for kernel in ("numba", "numpy"):
        with pytest.raises(InputError, match="beyond the rudder limit 35"):
            turning_circle(kvlcc2, np.array([35.0, 36.0]), kernel=kernel)


@needs_numba
def test_a_batch_of_two_runs_compiled(kvlcc2):
    a, b = both(lambda **kw: simulate_batch(kvlcc2, "turning", rudder_deg=np.array([35.0, 10.0]),
                                            **kw))
    same_indices(a, b)


@needs_numba
@pytest.mark.slow  # 10,000 circles on both paths (~4 s)
def test_a_batch_of_ten_thousand_in_chunks(kvlcc2):
    rng = np.random.default_rng(9)
    B = 10_000
    mc = kvlcc2.with_values(Yv=-0.315 * (1 + 0.05 * rng.standard_normal(B)),
                            Nr=-0.049 * (1 + 0.05 * rng.standard_normal(B)))
    a, b = both(lambda **kw: simulate_batch(mc, "turning", rudder_deg=35.0, chunk_size=4096,
                                            **kw))
    same_indices(a, b)


# -- which path ----------------------------------------------------------------------------
def test_the_kernel_setting_is_the_keyword_then_the_environment(monkeypatch):
    monkeypatch.delenv("PMMKIT_KERNEL", raising=False)
    assert kernel_choice() == "auto"  # simulate_batch's default
    assert kernel_choice(default="numpy") == "numpy"  # the run functions'
    monkeypatch.setenv("PMMKIT_KERNEL", "auto")
    assert kernel_choice(default="numpy") == "auto"
    monkeypatch.setenv("PMMKIT_KERNEL", " NumPy ")
    assert kernel_choice() == "numpy"
    assert kernel_choice("numba") == "numba"
    monkeypatch.setenv("PMMKIT_KERNEL", "fortran")
    with pytest.raises(InputError, match="PMMKIT_KERNEL must be one of auto, numpy, numba"):
        kernel_choice()
    with pytest.raises(InputError, match="kernel must be one of"):
        kernel_choice("c")


def _turning(B):
    return TurningController(np.full(B, 0.6), np.ones(B), 3 * math.pi)


@needs_numba
def test_auto_takes_the_kernel_where_it_applies(kvlcc2, s175_linear, monkeypatch):
    monkeypatch.delenv("PMMKIT_KERNEL", raising=False)
    two = kvlcc2.prepare(np.full(2, kvlcc2.operation.U0))
    assert compiled_path("auto", two, _turning(2))
    assert not compiled_path(None, two, _turning(2))  # the run functions' default: numpy
    monkeypatch.setenv("PMMKIT_KERNEL", "auto")
    assert compiled_path(None, two, _turning(2))
    monkeypatch.delenv("PMMKIT_KERNEL")
    assert not compiled_path("numpy", two, _turning(2))
    big = kvlcc2.prepare(np.full(integration.AUTO_MAX_MEMBERS + 1, kvlcc2.operation.U0))
    assert not compiled_path("auto", big, _turning(integration.AUTO_MAX_MEMBERS + 1))
    assert compiled_path("numba", big, _turning(integration.AUTO_MAX_MEMBERS + 1))
    one = kvlcc2.prepare(kvlcc2.operation.U0)
    assert not compiled_path("auto", one, _turning(1))  # a single run: the float path
    assert compiled_path("numba", one, _turning(1))
    assert not compiled_path("auto", two, _turning(2), method="dop853")
    # a controller the kernel does not cover, a subclass of one it does: numpy
    autopilot = AutopilotController(np.zeros(2), np.ones(2), np.zeros(2), np.zeros(2), 1.0,
                                    np.full(2, 0.6))
    assert not compiled_path("auto", two, autopilot)

    class Mine(TurningController):
        def finished(self, t, y, idx=None):
            return super().finished(t, y, idx) | (t > 100.0)
    assert not compiled_path("auto", two, Mine(np.full(2, 0.6), np.ones(2), 3 * math.pi))
    with pytest.raises(InputError, match="not a Mine; use kernel='numpy'"):
        compiled_path("numba", two, Mine(np.full(2, 0.6), np.ones(2), 3 * math.pi))
    # a linear model: numpy in auto, an error when numba is asked for
    lin = s175_linear.prepare(np.full(2, s175_linear.operation.U0))
    assert not compiled_path("auto", lin, _turning(2))
    with pytest.raises(InputError, match="covers MMG and Abkowitz models only"):
        compiled_path("numba", lin, _turning(2))


@needs_numba
def test_wave_loads_and_course_keeping_stay_on_numpy(kvlcc2):
    from pmmkit.models.wave_loads import WaveLoadedModel
    import inspect
    assert "psi_forces" in inspect.getsource(WaveLoadedModel.prepare)
    prep = kvlcc2.prepare(np.full(2, kvlcc2.operation.U0))
    import dataclasses
    waves = dataclasses.replace(prep, psi_forces=lambda psi, idx, u, v: (0.0, 0.0, 0.0))
    assert not compiled_path("auto", waves, _turning(2))
    with pytest.raises(InputError, match="heading-dependent forces"):
        compiled_path("numba", waves, _turning(2))
    with pytest.raises(InputError, match="cannot run course keeping"):
        simulate_batch(kvlcc2, "course-keeping", heading_order_deg=np.array([5.0, 10.0]),
                       kernel="numba")


@needs_numba
def test_simulate_batch_takes_the_kernel_and_the_run_functions_numpy(kvlcc2, monkeypatch):
    monkeypatch.delenv("PMMKIT_KERNEL", raising=False)
    used = []
    real = integration._compiled_loop

    def spy(*args, **kwargs):
        used.append(args[1].batch_size)
        return real(*args, **kwargs)
    monkeypatch.setattr(integration, "_compiled_loop", spy)
    rud = np.array([35.0, 20.0, 10.0])
    a = simulate_batch(kvlcc2, "turning", rudder_deg=rud)
    assert used == [3]
    _, b = turning_circle(kvlcc2, rud, trajectory=False)  # numpy: the numbers of before
    assert used == [3]
    _, c = turning_circle(kvlcc2, rud, trajectory=False, kernel="numpy")
    for k in c:
        assert np.array_equal(b[k], c[k], equal_nan=True), k
    same_indices(a, c)


def test_numba_asked_for_without_numba_is_a_clear_error(kvlcc2, monkeypatch):
    monkeypatch.setattr(integration, "_NUMBA", [False])
    two = kvlcc2.prepare(np.full(2, kvlcc2.operation.U0))
    assert not compiled_path("auto", two, _turning(2))
    with pytest.raises(InputError, match=r"numba is not installed \(pip install "
                                         r"\"pmmkit\[fast\]\"\)"):
        integrate(kvlcc2, _turning(2), U0=np.full(2, kvlcc2.operation.U0), t_max=100.0,
                  kernel="numba")
    # auto without numba: the numpy path's numbers, bit for bit
    a = simulate_batch(kvlcc2, "turning", rudder_deg=np.array([35.0, 20.0]))
    b = simulate_batch(kvlcc2, "turning", rudder_deg=np.array([35.0, 20.0]), kernel="numpy")
    for k in b:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


_CHILD = """
import json, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
import pmmkit
from pmmkit.models import load_model
from pmmkit.simulation.manoeuvres import simulate_batch, turning_circle, zigzag
m = load_model("kvlcc2")
turning_circle(m, 35.0)
zigzag(m, 10.0)
simulate_batch(m, "turning", rudder_deg=35.0)
simulate_batch(m, "turning", rudder_deg=np.array([35.0, 20.0]), kernel="numpy")
before = "numba" in sys.modules
{more}
print(json.dumps([before, "numba" in sys.modules]))
"""


@pytest.mark.slow  # a fresh interpreter
def test_numba_is_imported_only_where_the_kernel_runs():
    more = ('simulate_batch(m, "turning", rudder_deg=np.array([35.0, 20.0]))' if HAS_NUMBA
            else "")
    out = subprocess.run([sys.executable, "-c", _CHILD.format(more=more)], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    before, after = json.loads(out.stdout.strip().splitlines()[-1])
    assert before is False  # import pmmkit, single runs, the numpy batch
    assert after is HAS_NUMBA


_PROGRAM = """
import json, os, sys, warnings
warnings.simplefilter("ignore")
from pmmkit.cli import main
from pmmkit.datasets import dataset_path
out = sys.argv[1]
sys.argv = ["pmmkit", "analyze", str(dataset_path("campaigns", "s175_deep_calm", "campaign.toml")),
            "--quiet", "--no-plots", "--out", out + "/d"]
try:
    main()
except SystemExit:
    pass
sys.argv = ["pmmkit", "simulate", out + "/d", "--base", "s175", "--rudder", "10", "--samples", "8",
            "--seed", "1", "--no-plots", "--quiet", "--out", out + "/mc"]
status = main()
print(json.dumps([status, "numba" in sys.modules, os.environ.get("PMMKIT_KERNEL")]))
"""


@pytest.mark.slow  # a fresh interpreter, an analysis and a Monte Carlo
@pytest.mark.parametrize("setting", [None, "auto"])
def test_the_program_runs_its_monte_carlo_on_numpy_unless_told(tmp_path, setting):
    """A command's Monte Carlo (a batch of a few draws) would pay numba's load (~0.3 s) or its
    compilation (~13 s) for ~25 ms saved: the program sets PMMKIT_KERNEL=numpy where the user
    set nothing, and the user's setting wins."""
    import os
    env = {k: v for k, v in os.environ.items() if k != "PMMKIT_KERNEL"}
    if setting is not None:
        env["PMMKIT_KERNEL"] = setting
    out = subprocess.run([sys.executable, "-c", _PROGRAM, str(tmp_path)], capture_output=True,
                         text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr
    status, imported, kernel = json.loads(out.stdout.strip().splitlines()[-1])
    assert status == 0
    assert kernel == ("numpy" if setting is None else setting)
    assert imported is (setting == "auto" and HAS_NUMBA)
