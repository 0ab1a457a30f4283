"""Batched simulation gives the numbers of the plain code and of one run at a time.

The fast simulator kernels (polynomial expansion, scalar path, RK4 batch engine) against the
plain implementations kept in tests/_reference_sim.py (a gathered monomial table and a matrix
product, a loop over terms, RK4 on a (6, B) array storing every sample); recorded indices
against indices of stored trajectories; chunked batches on every executor; and the Study's
single batch against one run at a time."""

import math
import tracemalloc
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import _reference_sim as ref
from pmmkit.simulation.chunks import chunk_bounds, stack_models
from pmmkit.errors import PmmkitWarning
from pmmkit.simulation.indices import hermite, heading_crossing
from pmmkit.simulation.manoeuvres import (TurningController, ZigZagController, simulate_batch,
                               standard_batch, turning_circle, zigzag)
from pmmkit.models import load_model
from pmmkit.simulation import integrate

SHIPS = ("kvlcc2", "mariner", "s175")


def polynomial(model):
    return model.hull if model.kind == "mmg" else model.poly


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(b)
    if not ok.any():
        return 0.0
    return float(np.max(np.abs(a[ok] - b[ok]) / np.maximum(np.abs(b[ok]), 1e-300)))


def same_indices(a, b, tol=0.0):
    assert set(a) == set(b)
    for k in b:
        if tol == 0.0:
            assert np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=True), k
        else:
            assert rel(a[k], b[k]) <= tol, k


# -- polynomial kernels ------------------------------------------------------------------
@pytest.mark.parametrize("name", SHIPS)
def test_polynomial_kernels_equal_the_reference(name):
    model = load_model(name)
    rng = np.random.default_rng(7)
    poly = polynomial(model)
    states = [0.4 * rng.standard_normal(200) for _ in poly.variables]
    for got, want in zip(poly.evaluate(states), ref.evaluate(poly, states)):
        # the same sums in another order: rounding of the largest term
        scale = np.max(np.abs(want))
        assert np.max(np.abs(got - want)) <= 1e-13 * scale
    one = [float(s[5]) for s in states]
    assert np.allclose(poly.scalar(0)(*one), ref.scalar(poly, 0)(*one), rtol=1e-13, atol=0)
    # a Monte Carlo batch: two coefficients per member, the others shared; members idx
    first, second = poly.names[0], poly.names[-1]
    batch = model.with_values(**{first: rng.standard_normal(200),
                                 second: rng.standard_normal(200)})
    bp = polynomial(batch)
    idx = rng.permutation(200)[:60]
    sub = [s[idx] for s in states]
    for got, want in zip(bp.evaluate(sub, idx), ref.evaluate(bp, sub, idx)):
        assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))
    at = [float(s[17]) for s in states]
    assert np.allclose(bp.scalar(17)(*at), ref.scalar(bp, 17)(*at), rtol=1e-13, atol=1e-300)


def test_generated_scalar_source_is_the_term_table(kvlcc2):
    poly = kvlcc2.hull
    src = poly.scalar(0).source
    assert src.startswith("def f(s0, s1, c=c):")
    y_line = next(line for line in src.splitlines() if line.strip().startswith("Y ="))
    # one product per Y term: c[i] times the states of its name (v: s0, r: s1)
    assert y_line.count("c[") == sum(1 for f in poly.forces if f == "Y")
    i = poly.names.index("Yvvr")
    assert f"c[{i}]*s0*s0*s1" in y_line


# -- integrator ----------------------------------------------------------------------------
def _controllers(kind, side):
    if kind == "turning":
        return TurningController(np.array([math.radians(35.0)]), np.array([side]),
                                 math.radians(540.0))
    return ZigZagController(np.array([math.radians(20.0)]), np.array([math.radians(10.0)]),
                            np.array([side]))


@pytest.mark.parametrize("name", SHIPS)
@pytest.mark.parametrize("kind", ["turning", "zigzag"])
def test_single_run_on_floats_is_the_array_path(name, kind):
    model = load_model(name)
    t_max = 400 * model.ship.L / model.operation.U0
    side = 1.0 if kind == "turning" else -1.0
    a = ref.integrate_reference(model, _controllers(kind, side), t_max=t_max)
    b = integrate(model, _controllers(kind, side), t_max=t_max)
    assert a.t.size == b.t.size
    for k in ("x", "y", "psi", "u", "v", "r", "delta"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    for k, v in a.events.items():
        assert np.array_equal(v, b.events[k], equal_nan=True)


def test_batch_engine_is_the_reference_engine(kvlcc2):
    rng = np.random.default_rng(3)
    B = 12
    mc = kvlcc2.with_values(Yv=-0.315 * (1 + 0.05 * rng.standard_normal(B)),
                            Nr=-0.049 * (1 + 0.05 * rng.standard_normal(B)))
    t_max = 400 * kvlcc2.ship.L / kvlcc2.operation.U0
    for make in (lambda: TurningController(np.radians(rng.uniform(10, 35, B)),
                                           np.where(rng.random(B) < 0.5, 1.0, -1.0),
                                           math.radians(540.0)),
                 lambda: ZigZagController(np.full(B, math.radians(10.0)),
                                          np.full(B, math.radians(10.0)), np.ones(B))):
        state = rng.bit_generator.state
        a = ref.integrate_reference(mc, make(), t_max=t_max)
        rng.bit_generator.state = state
        b = integrate(mc, make(), t_max=t_max)
        for k in ("x", "y", "psi", "u", "v", "r", "delta"):
            assert rel(getattr(b, k), getattr(a, k)) <= 1e-12, k


def test_a_diverging_single_run_is_flagged_as_before(kvlcc2):
    bad = kvlcc2.with_values(Nr=0.3, Yv=0.4)
    t_max = 400 * bad.ship.L / bad.operation.U0
    a = ref.integrate_reference(bad, _controllers("turning", 1.0), t_max=t_max)
    b = integrate(bad, _controllers("turning", 1.0), t_max=t_max, on_divergence="flag")
    assert a.diverged[0] and b.diverged[0]
    assert a.t_diverged[0] == b.t_diverged[0]
    assert np.array_equal(a.psi, b.psi, equal_nan=True)


# -- indices -------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPS)
def test_recorded_indices_equal_those_of_the_stored_trajectory(name):
    model = load_model(name)
    rng = np.random.default_rng(11)
    B = 30
    rud = rng.uniform(5.0, 35.0, B)
    side = rng.choice(["starboard", "port"], B)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmmkitWarning)
        for run in (lambda **kw: turning_circle(model, rud, side, **kw),
                    lambda **kw: turning_circle(model, 35.0, psi_end_deg=400.0, **kw),
                    lambda **kw: zigzag(model, 0.6 * rud, rng_heading, side, **kw),
                    lambda **kw: zigzag(model, 10.0, 10.0, "port", **kw)):
            rng_heading = np.linspace(5.0, 20.0, B)
            stored_traj, stored = run()
            kept, recorded = run(trajectory=False)
            same_indices(recorded, stored)
            assert kept.t.size == 1 and kept.t[0] == stored_traj.t[-1]
            assert np.array_equal(kept.psi[:, 0], stored_traj.psi[:, -1], equal_nan=True)


def test_heading_crossing_solves_the_hermite_cubic(kvlcc2):
    """The crossing (Newton, stopped at the rounding of the target) against bisection on the
    same cubic, at a large heading change where the old stopping rule never held."""
    tr, _ = turning_circle(kvlcc2, 35.0)
    target = math.radians(537.3)
    c = heading_crossing(tr, target, np.array([1.0]))
    k = int(np.argmax(tr.psi[0] >= target)) - 1
    h = tr.t[k + 1] - tr.t[k]
    lo, hi = 0.0, 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        val = hermite(tr.psi[0, k], tr.psi[0, k + 1], tr.r[0, k], tr.r[0, k + 1], h, mid)
        lo, hi = (mid, hi) if val < target else (lo, mid)
    assert c["t"][0] == pytest.approx(tr.t[k] + lo * h, rel=1e-13)
    assert c["psi"][0] == pytest.approx(target, rel=1e-14)


@pytest.mark.slow
def test_indices_only_batches_keep_a_few_hundred_bytes_per_run(kvlcc2):
    B = 1000
    rud = np.full(B, 35.0)
    simulate_batch(kvlcc2, "turning", rudder_deg=rud[:10])
    tracemalloc.start()
    simulate_batch(kvlcc2, "turning", rudder_deg=rud, chunk_size=250)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    tracemalloc.start()
    turning_circle(kvlcc2, rud[:250])
    stored = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak / B < 5000  # bytes per member of the batch
    assert stored / 250 > 10000  # a stored trajectory: ~140 samples x 7 states x 8 bytes


# -- batches, chunks and executors ----------------------------------------------------------
def _mc_batch(B=24):
    model = load_model("kvlcc2")
    rng = np.random.default_rng(5)
    mc = model.with_values(Yv=-0.315 * (1 + 0.05 * rng.standard_normal(B)),
                           Nr=-0.049 * (1 + 0.05 * rng.standard_normal(B)))
    U0 = model.operation.U0 * (1 + 0.1 * rng.random(B))  # the batch's step: smallest U0
    return mc, U0


@pytest.mark.slow
def test_chunking_changes_no_number():
    mc, U0 = _mc_batch()
    whole = simulate_batch(mc, "turning", rudder_deg=35.0, U0=U0, chunk_size=100)
    parts = simulate_batch(mc, "turning", rudder_deg=35.0, U0=U0, chunk_size=5)
    assert len(chunk_bounds(24, 5)) == 5
    same_indices(parts, whole, tol=1e-12)
    # and one run alone (the float path) is its member of the batch
    _, one = turning_circle(mc.with_values(Yv=float(mc.hull.value("Yv")[3]),
                                           Nr=float(mc.hull.value("Nr")[3])),
                            35.0, U0=float(U0[3]), dt=0.2 * mc.ship.L / float(np.min(U0)),
                            t_max=400 * mc.ship.L / float(np.min(U0)))
    for k in ("advance_m", "tactical_diameter_m", "steady_diameter_m", "time_90_s"):
        assert whole[k][3] == pytest.approx(one[k][0], rel=1e-12), k


@pytest.mark.slow
def test_every_executor_gives_the_same_indices():
    mc, U0 = _mc_batch()
    kw = dict(rudder_deg=20.0, heading_deg=10.0, U0=U0, chunk_size=6)
    base = simulate_batch(mc, "zigzag", **kw)
    with ThreadPoolExecutor(2) as pool:
        threads = simulate_batch(mc, "zigzag", executor=pool, **kw)
    with ProcessPoolExecutor(2) as pool:
        processes = simulate_batch(mc, "zigzag", executor=pool, **kw)
    same_indices(threads, base)
    same_indices(processes, base)
    assert np.all(np.isfinite(base["overshoot_1_deg"]))


@pytest.mark.slow
@pytest.mark.parametrize("where", ["here", "threads", "processes"])
def test_warnings_of_chunks_reach_the_caller_once(where, s175):
    # the S175's rudder data cover 10 deg: every chunk warns
    pool = {"here": None, "threads": ThreadPoolExecutor(2),
            "processes": ProcessPoolExecutor(2)}[where]
    try:
        with pytest.warns(PmmkitWarning, match="rudder data") as rec:
            simulate_batch(s175, "turning", rudder_deg=np.full(6, 35.0), chunk_size=2,
                           executor=pool)
        with pytest.warns(PmmkitWarning, match="rudder data"):  # and again, not swallowed
            simulate_batch(s175, "turning", rudder_deg=np.full(4, 35.0), chunk_size=2,
                           executor=pool)
    finally:
        if pool is not None:
            pool.shutdown()
    n = sum("rudder data" in str(w.message) for w in rec)
    # recorded in a chunk and raised once by the caller; on threads each chunk warns itself
    # (shown once under the default filters, every time under pytest's "always")
    assert n == 1 if where != "threads" else n == 3


# -- mixed batches, the Study ---------------------------------------------------------------
def test_standard_batch_runs_turns_and_zigzags_of_several_models_together(s175):
    m2 = s175.with_values(Yv=s175.derivatives["Yv"] * 1.1)
    runs = [dict(kind="turning", rudder=35.0), dict(kind="zigzag", rudder=10.0),
            dict(kind="zigzag", rudder=20.0, heading=20.0, side="port"),
            dict(kind="turning", rudder=10.0, psi_end=360.0, side="port")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmmkitWarning)
        traj, inds = standard_batch(stack_models([s175, s175, m2, m2]), runs)
        want = [turning_circle(s175, 35.0), zigzag(s175, 10.0, 10.0),
                zigzag(m2, 20.0, 20.0, "port"), turning_circle(m2, 10.0, "port", psi_end_deg=360)]
    for i, (tr, ind) in enumerate(want):
        same_indices(inds[i], ind, tol=1e-12)
        alone = traj.member(i, cut=True)
        assert alone.t.size == tr.t.size
        assert np.allclose(alone.psi[0], tr.psi[0], rtol=1e-12, atol=1e-12)


def test_stacked_models_fill_missing_terms_with_zero(kvlcc2, s175):
    hull = kvlcc2.hull.as_dict()
    hull.pop("Yvrr")
    hull["R0"] = float(kvlcc2.R0)
    from pmmkit.models.mmg import MMGModel
    lacking = MMGModel("no Yvrr", kvlcc2.ship, kvlcc2.operation, hull, kvlcc2.params)
    s = stack_models([kvlcc2, lacking])
    assert s.batch_size == 2
    assert list(s.hull.value("Yvrr")) == [kvlcc2.hull.value("Yvrr"), 0.0]
    assert stack_models([kvlcc2, s175]) is None
    _, a = turning_circle(lacking, 35.0)
    _, b = turning_circle(s, 35.0)
    assert b["tactical_diameter_m"][1] == pytest.approx(a["tactical_diameter_m"][0], rel=1e-12)


@pytest.mark.slow
def test_study_batch_equals_one_run_at_a_time():
    from pmmkit.cli.demo import DEMO_CONDITIONS
    from pmmkit.datasets import dataset_path
    from pmmkit.simulation.imo import imo_check
    from pmmkit.study import Study

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = Study([dataset_path("campaigns", c, "campaign.toml")
                       for c in DEMO_CONDITIONS[:2]], base="s175")
        results = study.simulate()
        for name, model in study.models.items():
            for spec in study.manoeuvres:
                if spec.kind == "turning":
                    tr, ind = turning_circle(model, spec.rudder, spec.side)
                else:
                    tr, ind = zigzag(model, spec.rudder, spec.heading or spec.rudder, spec.side)
                got_traj, got = results[name][spec.key]
                same_indices(got, ind, tol=1e-9)
                # the run's own trajectory, ending where the run alone ends
                assert got_traj.batch_size == 1 and got_traj.t.size == tr.t.size
                assert np.allclose(got_traj.psi[0], tr.psi[0], rtol=1e-9, atol=1e-9)
            imo = imo_check(model)
            for k, v in imo.items():
                c = results[name]["imo"][k]
                # shallow water: not a deep-water verdict, the comparison kept beside it
                assert c.get("deep_water_pass", c["pass"]) == v["pass"], k
                if v["value"] is not None:
                    assert results[name]["imo"][k]["value"] == pytest.approx(v["value"],
                                                                             rel=1e-9), k


def test_a_run_that_does_not_finish_is_still_warned_about(kvlcc2):
    with pytest.warns(UserWarning, match="1 of 1 runs did not complete"):
        tr, ind = turning_circle(kvlcc2, 35.0, t_max=200.0)
    assert tr.finished[0] == -1 and np.isnan(ind["time_180_s"][0])
    with pytest.warns(UserWarning, match="1 of 2 runs did not complete"):
        tr, _ = turning_circle(kvlcc2, np.array([35.0, 5.0]), t_max=1300.0)
    assert tr.finished[0] > 0 and tr.finished[1] == -1
    assert tr.member(0, cut=True).t.size == tr.finished[0] + 1


# -- small batches: the fast batch forces and each member against its run alone ---------------
def _states(rng, n, U0):
    """States around a turn: u near U0, drift and yaw rate of either sign, rudder +-35 deg."""
    u = U0 * rng.uniform(0.3, 1.1, n)
    v = U0 * rng.uniform(-0.3, 0.3, n)
    r = U0 / 300.0 * rng.uniform(-2.0, 2.0, n)
    d = np.radians(rng.uniform(-35.0, 35.0, n))
    v[:2], r[:2] = 0.0, 0.0  # straight ahead: the drift angles exactly zero
    return u, v, r, d


@pytest.mark.parametrize("name", SHIPS)
def test_batch_forces_are_the_plain_expressions_to_the_bit(name):
    """The batch forces (parameter products precomputed, rows in place, 0-d constants) are
    the plain expressions of the model, bit for bit: the MMG's _mmg_forces on arrays, the
    Abkowitz model's _abkowitz_forces; for shared and per-member parameters, all members
    and a subset idx."""
    from pmmkit.models.abkowitz import _abkowitz_forces
    from pmmkit.models.base import ARRAY_MATH
    from pmmkit.models.mmg import _mmg_forces

    model = load_model(name)
    rng = np.random.default_rng(5)
    n = 9
    U0 = model.operation.U0
    if model.kind == "mmg":
        per = {k: float(model.params[k]) * (1 + 0.05 * rng.standard_normal(n))
               for k in ("tP", "wP0", "C2_plus", "gammaR_minus", "mx", "xR", "lR")}
    else:
        per = {k: float(model.derivatives[k]) * (1 + 0.05 * rng.standard_normal(n))
               for k in ("Yv", "Nr", "Yvdot")}
    for m in (model, model.with_values(**per)):
        prep = m.prepare(np.full(n, U0) * rng.uniform(0.8, 1.2, n))
        u, v, r, d = _states(rng, n, U0)
        for idx in (None, np.array([6, 1, 4])):
            sel = slice(None) if idx is None else idx
            got = prep.forces(u[sel], v[sel], r[sel], d[sel], idx)
            if m.kind == "mmg":
                s = m.ship
                P = dict(m.params, eta=m.params["DP"] / m.params["HR"], R0=m.R0,
                         n=prep.info["propeller_rps"])
                P["mx_dim"], P["my_dim"] = m.dimensional_masses()[1:3]
                g = P if idx is None else {k: (a if np.ndim(a) == 0 else a[idx])
                                           for k, a in P.items()}
                want = _mmg_forces(ARRAY_MATH, u[sel], v[sel], r[sel], d[sel], g,
                                   lambda vp, rp: m.hull.evaluate((vp, rp), idx),
                                   (s.L, s.T, s.rho, s.xG, s.mass))
            else:
                s = m.ship
                U = np.sqrt(u[sel] ** 2 + v[sel] ** 2)
                U0s = prep.U0[sel]
                x0 = sum((m.poly.value(k) for k in m._x_const), 0.0)
                thrust = -(0.5 * s.rho * s.L ** 2) * prep.U0 ** 2 * x0 * np.ones(n)
                prime = m.poly.evaluate(((u[sel] - U0s) / U, v[sel] / U, r[sel] * s.L / U,
                                         d[sel]), idx)
                want = _abkowitz_forces(u[sel], v[sel], r[sel], U, prime, thrust[sel],
                                        (0.5 * s.rho * s.L ** 2, s.L, s.mass, s.xG,
                                         not m.rigid_body_in_derivatives))
            for a, b in zip(got, want):
                assert np.array_equal(a, b)


@pytest.mark.parametrize("name", SHIPS)
def test_a_small_batch_is_its_members_run_alone(name):
    """Each member of a small batch (turns of several rudder angles, sides and speeds; zig-zags)
    follows the trajectory of its run alone on the float path to 1e-12, and the batch's
    indices are those of the runs alone to 1e-12."""
    model = load_model(name)
    U0 = model.operation.U0
    rud = np.array([35.0, 20.0, 10.0, 25.0, 15.0])
    side = np.array(["starboard", "port", "starboard", "port", "starboard"])
    speed = U0 * np.array([1.0, 0.9, 1.1, 1.0, 0.8])
    dt = 0.2 * model.ship.L / float(np.min(speed))
    t_max = 400 * model.ship.L / float(np.min(speed))
    for run in (turning_circle, zigzag):
        batch, ind = run(model, rud, side=side, U0=speed, dt=dt, t_max=t_max)
        for i in range(rud.size):
            alone, one = run(model, float(rud[i]), side=str(side[i]), U0=float(speed[i]),
                             dt=dt, t_max=t_max)
            member = batch.member(i, cut=True)
            assert member.t.size == alone.t.size
            for k in ("x", "y", "psi", "u", "v", "r", "delta"):
                a, b = getattr(member, k), getattr(alone, k)
                scale = np.max(np.abs(b)) or 1.0
                assert np.max(np.abs(a - b)) <= 1e-12 * scale, (run.__name__, i, k)
            for k, v in one.items():
                assert rel([ind[k][i]], v) <= 1e-12, (run.__name__, i, k)
