"""The analysis kernels against plain reference computations, and the HAC sum against statsmodels.

- fit_linear / fit_rows (per-cycle Grams in one pass, blocked products) equal the plain
  reference fit (tests/_reference_fit.py: normal equations on X sqrt(w), every cycle refitted on
  its own slice, statsmodels' S_hac_simple) to 1e-12 relative, on harmonic designs with
  non-uniform steps, white noise (exact HAC path, <= 16 lags) and AR(1) noise (blocked HAC).
- bartlett_sum (C^T C of moving sums) equals statsmodels' S_hac_simple to 1e-10.
- the blocked products of pmmkit.fitting._rows equal numpy's; the residuals written in place
  (add_matmul_cols, fit_rows(overwrite_channels=True)) and the stacked per-cycle solutions
  equal, bit for bit, the new-array products and the per-cycle _solve_gram they replace.
- harmonic rows by real rotation equal the complex recurrence they replaced.
- the thread count does not change any result; whitespace tables read by splitting at the
  single blank equal the exact blank conversion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter
from statsmodels.stats.sandwich_covariance import S_hac_simple

from pmmkit.fitting._rows import (add_matmul_cols, cols_dot, cross_rows, gram_rows, matmul_cols,
                                  matmul_rows, slice_grams_t)
from pmmkit.fitting.cyclefit import (_cycle_solutions, _solve_gram, bartlett_sum, fit_linear,
                                     fit_rows, hac_covariance, hac_meat_rows)
from pmmkit.fitting.harmonics import harmonic_design, harmonic_rows
from tests import _reference_fit as ref


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _problem(n, rho, seed, n_periods=6, extra=True):
    rng = np.random.default_rng(seed)
    omega = 0.47
    T = 2 * math.pi / omega
    t = np.sort(rng.uniform(0.0, n_periods * T, n))
    t[0], t[-1] = 0.0, n_periods * T
    ex = {"wave1": 1.93} if extra else None
    X, names = harmonic_design(t, omega, 4, 0.3, ex)
    beta = rng.normal(size=(X.shape[1], 3))
    noise = lfilter([1.0], [1.0, -rho], rng.normal(0, 0.3, (3, n)), axis=1).T
    Y = X @ beta + noise
    edges = T * np.arange(n_periods + 1)
    return t, X, Y, names, edges


@pytest.mark.parametrize("n, rho, seed", [(3000, 0.0, 1), (9000, 0.3, 2), (20000, 0.95, 3),
                                          (20000, 0.0, 4)])
def test_fit_linear_equals_the_old_implementation(n, rho, seed):
    t, X, Y, names, edges = _problem(n, rho, seed)
    window = (float(t[0]), float(t[-1]))
    fits = fit_linear(t, Y, X, names, window=window, cycle_edges=edges,
                      channels=("X", "Y", "N"))
    old, cond = ref.fit_linear(t, Y, X, window=window, cycle_edges=edges)
    assert fits[0].condition_number == pytest.approx(cond, rel=1e-10)
    for f, (params, cov, dof, cyc, rrms, srms, L) in zip(fits, old):
        assert f.maxlags == L
        assert f.dof_hac == dof
        assert _rel(f.params, params) < 1e-12
        assert _rel(f.cycle_params, cyc) < 1e-12
        assert _rel(f.cov_hac, cov) < 1e-12
        assert f.resid_rms == pytest.approx(rrms, rel=1e-12)
        assert f.signal_rms == pytest.approx(srms, rel=1e-12)


def test_both_hac_paths_are_exercised():
    t, X, Y, names, edges = _problem(20000, 0.95, 3)
    f = fit_linear(t, Y[:, 0], X, names, window=(t[0], t[-1]), cycle_edges=edges)[0]
    assert f.maxlags > 16  # blocked scores
    t, X, Y, names, edges = _problem(3000, 0.0, 1)
    f = fit_linear(t, Y[:, 0], X, names, window=(t[0], t[-1]), cycle_edges=edges)[0]
    assert f.maxlags <= 16  # every score, exact statsmodels sum


@pytest.mark.parametrize("n, p, L, offset", [(50, 3, 4, 0.0), (1000, 9, 16, 0.3),
                                             (3000, 12, 9, -2.0), (20, 2, 30, 0.0),
                                             (5000, 5, 1, 0.0), (400, 4, 0, 0.0)])
def test_bartlett_sum_equals_statsmodels(n, p, L, offset):
    g = np.random.default_rng(n + p).normal(size=(n, p)) + offset
    nl = min(L, n - 1)
    assert _rel(bartlett_sum(g, nl), S_hac_simple(g, nlags=nl)) < 1e-10


@pytest.mark.parametrize("L", [5, 16, 17, 40, 240])
def test_hac_covariance_equals_the_old_one(L):
    rng = np.random.default_rng(L)
    X = rng.normal(size=(12345, 7))
    we = rng.normal(size=12345)
    bread = np.linalg.inv(X.T @ X)
    assert _rel(hac_covariance(X, we, bread, L), ref.hac_covariance(X, we, bread, L)) < 1e-12
    assert _rel(hac_meat_rows(np.ascontiguousarray(X.T), we, L),
                ref.hac_covariance(X, we, np.eye(7), L)) < 1e-12


def test_blocked_products_equal_numpy():
    rng = np.random.default_rng(5)
    Z = rng.normal(size=(30001, 13))
    w = rng.uniform(size=30001)
    R = np.ascontiguousarray(Z.T)
    A = rng.normal(size=(4, 13))
    assert _rel(gram_rows(Z, w), Z.T @ (Z * w[:, None])) < 1e-13
    assert _rel(cross_rows(Z, Z[:, :3]), Z.T @ Z[:, :3]) < 1e-13
    assert _rel(cross_rows(Z, w), Z.T @ w) < 1e-13
    assert _rel(matmul_rows(Z, A.T), Z @ A.T) < 1e-14
    assert _rel(matmul_rows(Z, A[0]), Z @ A[0]) < 1e-14
    assert _rel(matmul_cols(A, R), A @ R) < 1e-14
    assert _rel(matmul_cols(A[:1], R), A[:1] @ R) < 1e-14
    assert _rel(cols_dot(R, w), R @ w) < 1e-13
    b = [0, 7000, 7001, 30001]
    G = slice_grams_t(R, w, b)
    for k in range(3):
        s = slice(b[k], b[k + 1])
        assert _rel(G[k], R[:, s] @ (R[:, s] * w[s]).T) < 1e-13


def test_scaled_slice_grams_are_those_of_the_scaled_copy():
    from pmmkit.fitting._rows import slice_grams_t_scaled

    rng = np.random.default_rng(8)
    for k, n in ((25, 30001), (13, 9000), (4, 1000)):
        R = rng.normal(size=(k, n))
        w = rng.uniform(size=n)
        speed = rng.uniform(0.9, 1.1, size=n)
        scale = {i: speed ** (1 + i % 3) for i in range(0, k, 2)}
        X = R.copy()
        for i, f in scale.items():
            X[i] *= f
        b = [0, n // 3, n // 3 + 1, n]
        for ww in (w, None):
            np.testing.assert_array_equal(slice_grams_t_scaled(R, scale, ww, b),
                                          slice_grams_t(X, ww, b))


def test_in_place_residuals_are_the_same_numbers():
    rng = np.random.default_rng(6)
    R = rng.normal(size=(6, 30001))
    for A in (rng.normal(size=(2, 6)), rng.normal(size=(1, 6))):
        Y = rng.normal(size=(A.shape[0], 30001))
        expect = matmul_cols(A, R)
        expect += Y
        got = add_matmul_cols(A, R, Y.copy())
        assert np.array_equal(got, expect)


@pytest.mark.parametrize("rho", [0.0, 0.9])
def test_fit_rows_overwriting_its_channels_changes_no_number(rho):
    t, X, Y, names, edges = _problem(6000, rho, 3)
    rows = np.empty((X.shape[1] + Y.shape[1], t.size))
    rows[:X.shape[1]], rows[X.shape[1]:] = X.T, Y.T
    kw = dict(window=(t[0], t[-1]), cycle_edges=edges, channels=["a", "b", "c"])
    keep = fit_rows(t, rows.copy(), X.shape[1], names, **kw)
    over = fit_rows(t, rows, X.shape[1], names, overwrite_channels=True, **kw)
    for a, b in zip(keep, over):
        assert np.array_equal(a.params, b.params)
        assert np.array_equal(a.cov_hac, b.cov_hac)
        assert np.array_equal(a.cycle_params, b.cycle_params)
        assert (a.resid_rms, a.maxlags, a.white) == (b.resid_rms, b.maxlags, b.white)


def test_stacked_cycle_solutions_equal_the_solve_of_each_cycle():
    rng = np.random.default_rng(7)
    for p, m, n_cyc in ((3, 1, 7), (5, 2, 7), (11, 3, 8)):
        Z = rng.normal(size=(p + m, 8000))
        b = np.linspace(0, 8000, n_cyc + 1).astype(int)
        Gs = slice_grams_t(Z, rng.uniform(size=8000), b)
        got = _cycle_solutions(Gs, p)
        expect = np.stack([_solve_gram(G[:p, :p], G[:p, p:], None)[0] for G in Gs])
        assert np.array_equal(got, expect)
    # a cycle that needs the SVD path: no stacked answer (fit_rows solves cycle by cycle)
    Z = rng.normal(size=(4, 3000))
    Z[2] = Z[1] + 1e-7 * Z[3]
    assert _cycle_solutions(slice_grams_t(Z, None, [0, 1500, 3000]), 3) is None


def test_harmonic_rows_equal_the_complex_recurrence():
    t = np.sort(np.random.default_rng(6).uniform(0, 200, 5000))
    omega, t0, K = 0.47, 1.3, 7
    R, names = harmonic_rows(t, omega, K, t0, {"wave1": 2.1})
    z1 = np.exp(1j * omega * (t - t0))
    z = z1
    for k in range(K):
        assert np.max(np.abs(R[1 + 2 * k] - z.real)) < 1e-14 * (k + 1)
        assert np.max(np.abs(R[2 + 2 * k] - z.imag)) < 1e-14 * (k + 1)
        z = z * z1
    np.testing.assert_array_equal(R[-2], np.cos(2.1 * t))
    assert names[-1] == "wave1_sin"


@pytest.mark.parametrize("shift", [0.0, 0.37, -2.9, 40.0])
def test_harmonic_rows_from_a_shifted_drive_equal_cos_and_sin(shift):
    # the measured motion's phase reference is the stated one shifted by the drive's offset:
    # its first harmonic is the nominal drive's cos/sin rotated, not computed again
    t = np.sort(np.random.default_rng(7).uniform(0, 200, 5000))
    omega, t_ref, K = 0.47, 1.3, 7
    trig = ((omega, t_ref), np.cos(omega * (t - t_ref)), np.sin(omega * (t - t_ref)))
    t0 = t_ref + shift
    R, _ = harmonic_rows(t, omega, K, t0, _trig=trig)
    direct, _ = harmonic_rows(t, omega, K, t0)
    if shift == 0.0:
        np.testing.assert_array_equal(R, direct)
    # against cos/sin of the phase in extended precision: as near as the direct rows (both
    # carry the ~1e-14 rounding of a phase of up to ~100 rad, times k)
    ph = np.longdouble(omega) * (t.astype(np.longdouble) - np.longdouble(t0))
    for k in range(1, K + 1):
        for row, f in ((2 * k - 1, np.cos), (2 * k, np.sin)):
            exact = f(k * ph).astype(float)
            err, err_direct = (np.max(np.abs(a[row] - exact)) for a in (R, direct))
            assert err <= 1.5 * err_direct + 1e-15 and err < 2e-14 * k
    other = ((omega * 1.01, t_ref), trig[1], trig[2])  # another frequency: not used
    np.testing.assert_array_equal(harmonic_rows(t, omega, K, t0, _trig=other)[0], direct)


@pytest.mark.parametrize("K", [1, 2, 4, 7])
def test_motion_basis_gram_from_harmonic_sums_equals_the_plain_gram(K):
    # the motion basis 1, t, cos(k w tau), sin(k w tau): its Gram from sums of cos(m w tau),
    # sin(m w tau) (product-to-sum identities) against the plain weighted Gram of its rows
    from pmmkit.captive.kinematics import _Basis

    rng = np.random.default_rng(K)
    t = np.sort(rng.uniform(3.0, 110.0, 40000))  # jittered steps, not whole periods
    w = rng.uniform(0.5, 1.5, t.size) * np.gradient(t)
    b = _Basis(t, w, 0.47, 2.3, K)
    plain = (b.R * w) @ b.R.T
    Ginv = np.linalg.inv(plain)
    assert np.max(np.abs(b.Ginv @ plain - np.eye(2 + 2 * K))) < 1e-9
    np.testing.assert_allclose(b.Ginv, Ginv, rtol=0, atol=1e-9 * np.max(np.abs(Ginv)))


@pytest.mark.parametrize("K, extra, m, cycles", [(1, 0, 1, 1), (3, 0, 3, 7), (4, 2, 3, 6),
                                                 (7, 0, 0, 3), (5, 4, 2, 1)])
def test_harmonic_slice_grams_equal_the_plain_grams(K, extra, m, cycles):
    # rows 1, cos/sin of harmonics 1..K (interleaved, as harmonic_rows), other sinusoids and
    # channels, per cycle; and another row order (harmonics apart, the constant not first)
    from pmmkit.fitting.harmonics import harmonic_slice_grams

    rng = np.random.default_rng(10 * K + m)
    t = np.sort(rng.uniform(0.0, 90.0, 30000))
    w = rng.uniform(0.5, 1.5, t.size) * np.gradient(t)
    R, _ = harmonic_rows(t, 0.47, K, 1.7, {f"e{i}": 1.3 + 0.4 * i for i in range(extra // 2)})
    R = np.vstack([R, rng.standard_normal((m, t.size)) * 40.0 + 3.0])
    bounds = np.linspace(0, t.size, cycles + 1).astype(int)
    G = harmonic_slice_grams(R, w, bounds, 0, range(1, 2 * K, 2), range(2, 2 * K + 1, 2))
    plain = slice_grams_t(R, w, bounds)
    np.testing.assert_array_equal(G, G.transpose(0, 2, 1))
    for s_ in range(cycles):
        sl = slice(bounds[s_], bounds[s_ + 1])
        scale = np.abs(R[:, sl] * w[sl]) @ np.abs(R[:, sl]).T
        assert np.max(np.abs(G[s_] - plain[s_]) / scale) < 1e-13 * K
    order = rng.permutation(R.shape[0])  # the same rows in another order
    inv = np.argsort(order)
    G2 = harmonic_slice_grams(R[order], w, bounds, inv[0], inv[1:2 * K:2], inv[2:2 * K + 1:2])
    np.testing.assert_allclose(G2[:, inv[:, None], inv[None, :]], G, rtol=1e-13, atol=1e-13)


@pytest.mark.slow
def test_thread_count_changes_nothing(monkeypatch):
    from pmmkit.derivatives import analyse_runs
    from tests._snapshot import numbers, synthetic_campaign

    pairs, ship, cond = synthetic_campaign()
    out = {}
    for n in ("1", "3"):  # (and a lazy iterator below)
        monkeypatch.setenv("PMMKIT_THREADS", n)
        out[n] = numbers(analyse_runs(pairs, ship, cond, warn=False))
    monkeypatch.delenv("PMMKIT_THREADS")
    out["lazy"] = numbers(analyse_runs(iter(pairs), ship, cond, warn=False))
    assert out["1"] == out["3"] == out["lazy"]


def test_bad_thread_count_is_an_input_error(monkeypatch):
    from pmmkit.derivatives.analysis import analysis_threads
    from pmmkit.errors import InputError

    monkeypatch.setenv("PMMKIT_THREADS", "two")
    with pytest.raises(InputError, match="PMMKIT_THREADS"):
        analysis_threads()


def _openfoam(tmp_path, sep_time, sep, rows):
    d = tmp_path / "forces" / "0"
    d.mkdir(parents=True, exist_ok=True)
    hdr = "# Force\n# CofR : (0 0 0)\n#\n# Time\ttotal_x\ttotal_y\ttotal_z\tpressure_x\n"
    with open(d / "force.dat", "w") as f:
        f.write(hdr)
        for r in rows:
            f.write(f"{r[0]:<{sep_time}g}" + sep + sep.join(f"{v:.7e}" for v in r[1:]) + "\n")
    return d.parent


def test_split_at_single_blanks_equals_the_exact_conversion(tmp_path):
    from pmmkit.io import load_record

    rows = np.random.default_rng(7).normal(size=(500, 5))
    rows[:, 0] = np.arange(500) * 0.01 + 0.01
    recs = [load_record(_openfoam(tmp_path / k, pad, sep, rows))
            for k, pad, sep in (("tab", 0, "\t"), ("padded", 16, "\t"), ("space", 0, " "),
                                ("double", 0, "  "), ("mixed", 16, " \t"))]
    for r in recs[1:]:
        np.testing.assert_array_equal(r.time, recs[0].time)
        for q in ("X", "Y", "Z"):
            np.testing.assert_array_equal(r[q], recs[0][q])


def test_a_doubled_blank_is_not_a_missing_value(tmp_path):
    from pmmkit.errors import InputError
    from pmmkit.io import load_record

    rows = np.arange(20.0).reshape(5, 4) + 1
    p = _openfoam(tmp_path, 0, "\t", [list(r) + [1.0] for r in rows])
    f = p / "0" / "force.dat"
    lines = f.read_text().splitlines()
    lines[6] = lines[6].replace("\t", "\t\t", 1)  # one row with an empty cell
    f.write_text("\n".join(lines) + "\n")
    rec = load_record(p)  # read by the exact conversion: runs of blanks are one separator
    np.testing.assert_array_equal(rec.time, rows[:, 0])
    lines[6] = lines[6] + "\t7"  # and one value too many is an error with its line
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as e:
        load_record(p)
    assert e.value.line == 7


def test_single_blank_rows_with_a_decimal_comma(tmp_path):
    from pmmkit.io import load_record

    p = tmp_path / "run.dat"
    p.write_text("t X Y N\n0,0 1,5 2,5 3,5\n0,1 1,6 2,6 3,6\n0,2 1,7 2,7 3,7\n")
    rec = load_record(p, decimal=",")
    np.testing.assert_array_equal(rec.time, [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(rec["N"], [3.5, 3.6, 3.7])


@pytest.mark.parametrize("sep", [",", " "])
def test_missing_value_words_are_read_after_the_fast_parse(tmp_path, sep):
    # the fast parse matches only empty cells (and reads nan/NaN/-nan itself); a word such as
    # NA or null makes it fail and the table is read again with every missing-value word
    from pmmkit.io import load_record

    rows = ["time Fx Fy Mz".replace(" ", sep)]
    bad = {5: (1, "NA"), 7: (2, "null"), 9: (3, "-nan"), 11: (1, "N/A"), 13: (2, "NaN")}
    for i in range(20):
        v = [f"{0.1 * i:.2f}", str(i), str(2 * i), str(3 * i)]
        if i in bad:
            v[bad[i][0]] = bad[i][1]
        rows.append(sep.join(v))
    p = tmp_path / "run.csv"
    p.write_text("\n".join(rows) + "\n")
    rec = load_record(p, channels={"time": "time", "X": "Fx", "Y": "Fy", "N": "Mz"})
    keep = [i for i in range(20) if i not in bad]
    np.testing.assert_allclose(rec.time, 0.1 * np.array(keep))
    np.testing.assert_array_equal(rec["Y"], 2.0 * np.array(keep))
    assert any("5 row(s) with a missing" in n for n in rec.provenance.notes)


def _mser_start_by_bincount(t, channels, n_bins=100):
    """The MSER start as first written (every sample's bin by searchsorted, bincount sums)."""
    nb = int(min(n_bins, max(t.size // 5, 10)))
    edges = np.linspace(t[0], t[-1], nb + 1)
    idx = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, nb - 1)
    w = np.gradient(t)
    cnt = np.bincount(idx, weights=w, minlength=nb)
    best = 0
    for y in channels:
        b = np.bincount(idx, weights=w * y, minlength=nb) / np.where(cnt > 0, cnt, 1.0)
        s1 = np.cumsum(b[::-1])[::-1]
        s2 = np.cumsum((b * b)[::-1])[::-1]
        m = nb - np.arange(nb)
        stat = (s2 - s1 * s1 / m) / m ** 2
        best = max(best, int(np.argmin(stat[: nb // 2 + 1])))
    return float(edges[best])


def test_mser_start_by_segments_equals_the_bincount_version():
    from pmmkit.derivatives.runs import _mser_start

    rng = np.random.default_rng(1)
    for k in range(150):
        n = int(rng.integers(20, 5000))
        t = np.cumsum(rng.exponential(1.0, n)) if k % 3 else np.arange(n) * 0.1
        if k % 5 == 0:  # a burst of samples: empty bins
            t[n // 3:n // 3 + n // 4] = np.linspace(t[n // 3], t[n // 3] + 1e-3, n // 4)
        t = np.unique(t)
        y = [np.exp(-t / t[-1] * rng.uniform(1, 20)) * rng.normal()
             + 0.1 * rng.normal(size=t.size) for _ in range(3)]
        assert _mser_start(t, y) == _mser_start_by_bincount(t, y)


# -- the screening's proven bounds (pmmkit.fitting._order) and the fits of statsmodels' WLS ----

def _samples(kind: str, n: int, rng) -> np.ndarray:
    t = np.linspace(0.0, 50.0, n)
    return {"sine": np.sin(0.47 * t) + 0.01 * rng.normal(size=n),
            "normal": rng.normal(size=n),
            "steps": np.round(rng.uniform(0, 5, n)),  # many ties
            "skewed": rng.exponential(size=n) ** 3,
            "few": np.where(rng.uniform(size=n) < 0.995, 1.0, 2.0),
            "dt": np.diff(np.sort(rng.uniform(0, 100, n + 1)))}[kind]


@pytest.mark.parametrize("kind", ["sine", "normal", "steps", "skewed", "few", "dt"])
@pytest.mark.parametrize("n", [8192, 100_003])
def test_percentile_bounds_hold(kind, n):
    from pmmkit.fitting._order import percentile_lower_bound, percentile_upper_bound

    rng = np.random.default_rng(n)
    x = _samples(kind, n, rng)
    for q, margin in ((1.0, 0.5), (50.0, 10.0), (99.0, 0.5), (0.0, 1.0), (100.0, 1.0)):
        exact = float(np.percentile(x, q))
        lo, hi = percentile_lower_bound(x, q, margin), percentile_upper_bound(x, q, margin)
        assert lo <= exact <= hi
    # on smooth data the bounds are proven (finite) and close
    if kind in ("sine", "normal", "dt"):
        assert math.isfinite(percentile_lower_bound(x, 99.0, 0.5))
        assert math.isfinite(percentile_upper_bound(x, 1.0, 0.5))


def _exact_screen(monkeypatch):
    from pmmkit.fitting import screening

    monkeypatch.setattr(screening, "_clean", lambda x: None)
    monkeypatch.setattr(screening, "percentile_lower_bound", lambda *a: -math.inf)


@pytest.mark.parametrize("case", ["clean", "spike", "nan", "dead", "constant_spike", "huge",
                                  "many_spikes", "holes", "short"])
def test_screening_fast_path_equals_the_exact_rules(case, monkeypatch):
    from pmmkit.errors import InputError
    from pmmkit.fitting import screening

    rng = np.random.default_rng(7)
    n = 3000 if case == "short" else 60_000
    t = np.cumsum(rng.uniform(0.8, 1.2, n)) * 1e-3
    ch = {"X": -5 + 0.1 * rng.normal(size=n), "Y": 10 * np.sin(0.47 * t) + rng.normal(size=n),
          "N": 20 * np.cos(0.47 * t), "psi": np.zeros(n)}
    if case == "spike":
        ch["Y"][1234] = 1e30
    elif case == "nan":
        ch["N"][[5, 77]] = np.nan
    elif case == "dead":
        ch["X"] = np.zeros(n)
    elif case == "constant_spike":
        ch["X"] = np.full(n, 3.0)
        ch["X"][10] = 300.0
    elif case == "huge":
        ch["N"] = ch["N"] * 1e200
    elif case == "many_spikes":
        ch["Y"][::50] = 1e9
    elif case == "holes":
        t[n // 2:] += 0.5
    t = np.sort(t)

    def run():
        try:
            s = screening.screen_window(t, ch, where="run 'r'", oscillating=("Y", "N"))
            out = (None if s.keep is None else s.keep.tolist(), s.dead, s.warnings)
        except InputError as exc:
            out = ("error", str(exc))
        return out, screening.find_holes(t, where="run 'r'")

    fast = run()
    _exact_screen(monkeypatch)
    assert fast == run()


def test_wls_fit_is_statsmodels_bit_for_bit():
    import warnings

    import statsmodels.api as sm

    from pmmkit.derivatives.regression import _WLSFit

    rng = np.random.default_rng(3)
    for trial in range(300):
        n = int(rng.integers(2, 12))
        p = int(rng.integers(1, min(n, 5) + 1))
        X = rng.normal(size=(n, p)) * 10.0 ** rng.integers(-3, 3, size=p)
        if trial % 7 == 0 and p > 1:
            X[:, -1] = 2 * X[:, 0]  # rank deficient
        y, w = rng.normal(size=n), rng.uniform(0.1, 10, n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a, b = sm.WLS(y, X, weights=w).fit(), _WLSFit(y, X, w)
            for u, v in ((a.params, b.params), (a.resid, b.resid), (a.bse, b.bse),
                         (a.cov_params(), b.cov_params())):
                assert np.array_equal(np.asarray(u), np.asarray(v), equal_nan=True)
    # a non-finite input is statsmodels' own business (its error)
    X = np.ones((4, 2))
    X[0, 1] = np.nan
    with pytest.raises(Exception) as ref:
        sm.WLS(np.ones(4), X, weights=np.ones(4)).fit()
    with pytest.raises(type(ref.value)):
        _WLSFit(np.ones(4), X, np.ones(4)).params  # noqa: B018
