"""The compiled RK4 path of :func:`pmmkit.simulation.integrate` (optional: ``pmmkit[fast]``).

A batch on the numpy path pays ~0.2 us per numpy call whatever its size: a KVLCC2 turning
circle is ~140 RK4 steps of ~40 array operations of bookkeeping and 4 right-hand sides of
~120 operations each, so a batch of ten costs nearly what a batch of a thousand does. Here the
whole output step (RK4 with the exact rate-limited rudder, the step split at its kink, the
zig-zag and pull-out state events located by the same Illinois iteration, the divergence test,
the end test) is one numba function over members, called once per block of steps.

It is a transcription of the numpy engine (:class:`~pmmkit.simulation.integration._Engine`,
:func:`~pmmkit.simulation.integration._step`, :func:`~pmmkit.simulation.integration._locate`,
:func:`~pmmkit.simulation.integration._rk4_loop`), operation for operation, with the same
physics as :func:`pmmkit.models.mmg._batch_forces` and the Abkowitz ``stacked`` forces, their
parameters read from the model's prepared forces (``forces.stacked.kernel``), never copied.
The results agree with the numpy path to rounding (libm against numpy's elementwise functions,
the order of the polynomial's sums): 1e-12 relative (tests/test_compiled_kernel.py). Members
advance in lockstep as on the numpy path, so a batch ends at the same sample, and an event
iteration runs as many rounds as the numpy one of the same members.

Covered: MMG and Abkowitz models without heading-dependent forces, under the turning-circle,
zig-zag (and :func:`~pmmkit.simulation.manoeuvres.standard_batch`) and pull-out controllers
(a class that declares ``kernel_law`` itself). Anything else runs on numpy
(:func:`pmmkit.simulation.integration.compiled_path`).

This module imports numba: import it only where the compiled path runs. ``cache=True`` keeps
the machine code in numba's cache: ``__pycache__`` beside this file, numba's per-user cache
where that is read-only, or ``NUMBA_CACHE_DIR`` (docs/simulation_speed.md).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["integrate_rk4", "MMG_KEYS"]

#: The parameter products of the MMG forces (:func:`pmmkit.models.mmg._batch_forces`), the
#: rows of the kernel's parameter table in this order.
MMG_KEYS = ("xP", "lR", "C1n", "C2p", "C2m", "wP", "nD", "k0", "k1", "k2", "kappa", "eta", "eps",
            "cT", "gm", "gp", "cF", "fa", "R0", "tP", "tR", "aH", "xR", "my", "mx", "xGm",
            "xGmn", "q0", "L")
#: The rows of the Abkowitz parameter table.
ABK_KEYS = ("U0", "thrust", "Uc", "qX", "qXL", "L", "xG", "m", "m_neg", "mxG_neg")

_MODEL = {"mmg": 0, "abkowitz": 1}
_LAW = {"turning": 0, "zigzag": 1, "pull-out": 2}
_EVENT_ITER = 30  # pmmkit.simulation.integration
_MAX_EVENTS_PER_STEP = 8

_jit = numba.njit(cache=True, error_model="numpy", nogil=True)
_inline = numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")


# -- forces ---------------------------------------------------------------------------------
# A model is three arrays, so that no call in the hot loop unpacks a tuple of arrays (each
# unpacked array costs an atomic reference count, which made the right-hand side 2x dearer):
# W (n_members, k) floats of member i in row i: the force parameters (MMG_KEYS or ABK_KEYS),
# then the inverse mass matrix (i11, i22, i23, i32, i33) from column ix[3], then the
# polynomial's coefficients from column ix[4]; ix ints: kind, carriage, rigid, the two column
# offsets, the polynomial's monomial count, term count and force bounds (_HEAD values), then
# its left, right and slot indices (_poly); mono: the polynomial's scratch row.
_HEAD = 9


@_inline
def _poly(s0, s1, s2, s3, W, ix, mono, i):
    """X', Y', N' of member ``i`` in the states ``s0`` .. ``s3``.

    ``mono`` holds the four states, 1.0, then each higher monomial as the product of a
    lower one and a state (``left * right``), as :meth:`Polynomial.evaluate_rows` builds
    them; the terms, sorted by force (X ``[0, nx)``, Y ``[nx, nxy)``, N the rest), are
    coefficient times monomial ``slot``."""
    nl, nt, nx, nxy, c0 = ix[5], ix[6], ix[7], ix[8], ix[4]
    mono[0] = s0
    mono[1] = s1
    mono[2] = s2
    mono[3] = s3
    for k in range(nl):
        mono[k + 5] = mono[ix[_HEAD + k]] * mono[ix[_HEAD + nl + k]]
    sl = _HEAD + 2 * nl
    X = 0.0
    for t in range(nx):
        X += W[i, c0 + t] * mono[ix[sl + t]]
    Y = 0.0
    for t in range(nx, nxy):
        Y += W[i, c0 + t] * mono[ix[sl + t]]
    N = 0.0
    for t in range(nxy, nt):
        N += W[i, c0 + t] * mono[ix[sl + t]]
    return X, Y, N


@_inline
def _mmg(u, v, r, d, sd, cd, W, ix, mono, i):
    """(FX, FY, FN) of the MMG model, as :func:`pmmkit.models.mmg._batch_forces` orders them."""
    U2 = u * u + v * v
    U = math.sqrt(U2)
    vp = v / U
    rp = r * W[i, 28] / U
    beta = math.atan2(-v, u)
    X, Y, N = _poly(vp, rp, 0.0, 0.0, W, ix, mono, i)
    betaP = beta - W[i, 0] * rp
    w = 1.0 - math.exp(abs(betaP) * W[i, 2])
    w = w * (W[i, 3] if betaP > 0 else W[i, 4]) + 1.0
    w = w * W[i, 5]
    J = u * w / W[i, 6]
    KT = (W[i, 9] * J + W[i, 8]) * J + W[i, 7]
    race = 8.0 * KT / (math.pi * J * J) + 1.0
    race = (math.sqrt(race) - 1.0) * W[i, 10] + 1.0
    s = math.sqrt(W[i, 11] * race * race + 1.0 - W[i, 11])
    uR = W[i, 12] * u * w * s
    betaR = beta - W[i, 1] * rp
    vR = U * (W[i, 14] if betaR < 0 else W[i, 15]) * betaR
    alpha = d - math.atan2(vR, uR)
    FN = (uR * uR + vR * vR) * W[i, 16] * W[i, 17] * math.sin(alpha)
    q = W[i, 27] * U2
    X = (X - W[i, 18]) * q
    Y = Y * q
    N = N * (q * W[i, 28])
    X += KT * W[i, 13] * W[i, 19]
    X += W[i, 20] * FN * sd
    Y += W[i, 21] * FN * cd
    N += W[i, 22] * FN * cd
    X += W[i, 23] * v * r
    X += W[i, 25] * r * r
    Y += W[i, 24] * u * r
    N += W[i, 26] * u * r
    return X, Y, N


@_inline
def _abkowitz(u, v, r, d, W, ix, mono, i):
    """(FX, FY, FN) of the Abkowitz model, as its ``stacked`` forces order them."""
    if ix[1]:  # carriage speed
        U = W[i, 2]
    else:
        U = math.sqrt(u * u + v * v)
    du = (u - W[i, 0]) / U
    rp = r * W[i, 5] / U
    X, Y, N = _poly(du, v / U, rp, d, W, ix, mono, i)
    U2 = U * U
    N = N * (W[i, 4] * U2)
    U2 = U2 * W[i, 3]
    X = X * U2 + W[i, 1]
    Y = Y * U2
    if ix[2]:  # rigid-body terms
        X += (v * r + W[i, 6] * r * r) * W[i, 7]
        Y += W[i, 8] * u * r
        N += W[i, 9] * u * r
    return X, Y, N


@_inline
def _rates(y, d, sd, cd, W, ix, mono, i):
    """The six state rates of member ``i`` at the state tuple ``y`` and rudder angle ``d``
    (``sd``, ``cd``: its sine and cosine)."""
    u, v, r, psi = y[0], y[1], y[2], y[5]
    if ix[0] == 0:
        FX, FY, FN = _mmg(u, v, r, d, sd, cd, W, ix, mono, i)
    else:
        FX, FY, FN = _abkowitz(u, v, r, d, W, ix, mono, i)
    c, s = math.cos(psi), math.sin(psi)
    m = ix[3]
    return (FX * W[i, m], W[i, m + 1] * FY + W[i, m + 2] * FN,
            W[i, m + 3] * FY + W[i, m + 4] * FN, u * c - v * s, u * s + v * c, r)


# -- the rudder law and RK4 -----------------------------------------------------------------
@_inline
def _angle(law, i, t):
    """Rudder angle of member ``i`` at ``t`` (:meth:`Rudder.angle`); ``law`` rows: start,
    t_order, order, rate."""
    span = law[2, i] - law[0, i]
    moved = min(law[3, i] * max(t - law[1, i], 0.0), abs(span))
    return law[0, i] + math.copysign(moved, span)


@_jit
def _rk4(y, t0, h, law, W, ix, mono, i):
    hh = 0.5 * h
    d1, d2, d4 = _angle(law, i, t0), _angle(law, i, t0 + hh), _angle(law, i, t0 + h)
    # the rudder's sine and cosine once per angle (it holds its order most of the time)
    s1, c1 = math.sin(d1), math.cos(d1)
    if d2 == d1:
        s2, c2 = s1, c1
    else:
        s2, c2 = math.sin(d2), math.cos(d2)
    if d4 == d2:
        s4, c4 = s2, c2
    else:
        s4, c4 = math.sin(d4), math.cos(d4)
    k1 = _rates(y, d1, s1, c1, W, ix, mono, i)
    y2 = (y[0] + hh * k1[0], y[1] + hh * k1[1], y[2] + hh * k1[2], y[3] + hh * k1[3],
          y[4] + hh * k1[4], y[5] + hh * k1[5])
    k2 = _rates(y2, d2, s2, c2, W, ix, mono, i)
    y3 = (y[0] + hh * k2[0], y[1] + hh * k2[1], y[2] + hh * k2[2], y[3] + hh * k2[3],
          y[4] + hh * k2[4], y[5] + hh * k2[5])
    k3 = _rates(y3, d2, s2, c2, W, ix, mono, i)
    y4 = (y[0] + h * k3[0], y[1] + h * k3[1], y[2] + h * k3[2], y[3] + h * k3[3],
          y[4] + h * k3[4], y[5] + h * k3[5])
    k4 = _rates(y4, d4, s4, c4, W, ix, mono, i)
    h6 = h / 6.0
    return (y[0] + h6 * ((k2[0] + k3[0]) * 2.0 + k1[0] + k4[0]),
            y[1] + h6 * ((k2[1] + k3[1]) * 2.0 + k1[1] + k4[1]),
            y[2] + h6 * ((k2[2] + k3[2]) * 2.0 + k1[2] + k4[2]),
            y[3] + h6 * ((k2[3] + k3[3]) * 2.0 + k1[3] + k4[3]),
            y[4] + h6 * ((k2[4] + k3[4]) * 2.0 + k1[4] + k4[4]),
            y[5] + h6 * ((k2[5] + k3[5]) * 2.0 + k1[5] + k4[5]))


@_inline
def _advance(y, t0, t1, law, W, ix, mono, i):
    """:meth:`_Engine.advance` of member ``i``: one RK4 step, split at the rudder's kink."""
    h = t1 - t0
    tk = law[1, i] + abs(law[2, i] - law[0, i]) / law[3, i]
    tol = 1e-9 * max(abs(h), 1e-12)
    if tk > t0 + tol and tk < t1 - tol:
        return _rk4(_rk4(y, t0, tk - t0, law, W, ix, mono, i), tk, t1 - tk, law, W, ix, mono, i)
    return _rk4(y, t0, h, law, W, ix, mono, i)


@_inline
def _col(a, i):
    return (a[0, i], a[1, i], a[2, i], a[3, i], a[4, i], a[5, i])


@_inline
def _put(a, i, y):
    for j in range(6):
        a[j, i] = y[j]


# -- the controllers ------------------------------------------------------------------------
# C rows: 0 side, 1 delta, 2 switching / release heading, 3 end heading, 4 sense (state),
# 5 release time (state), 6 executes of the manoeuvre, 7 time after the release;
# count (int state); records (3, n_members, width): execute (or release) times, headings and
# the sample whose step they fell in (for a recorder told the samples after the kernel ran)
@_inline
def _event(law_kind, C, count, y, i):
    if law_kind == 1:
        if count[i] < C[6, i]:
            return C[4, i] * y[5] - C[2, i]
        return -1.0
    if np.isfinite(C[5, i]):  # pull-out: released
        return -1.0
    return C[0, i] * y[5] - C[2, i]


@_inline
def _command(law, i, t, order):
    now = _angle(law, i, t)
    law[0, i] = now
    law[1, i] = t
    law[2, i] = order


@_jit
def _on_event(law_kind, C, count, rec, law, i, t, y, j1):
    if law_kind == 1:
        C[4, i] = -C[4, i]
        _command(law, i, t, C[4, i] * C[1, i])
        k = count[i]
        rec[0, i, k] = t
        rec[1, i, k] = y[5]
        rec[2, i, k] = j1
        count[i] = k + 1
    else:
        _command(law, i, t, 0.0)
        C[5, i] = t
        rec[0, i, 0] = t
        rec[2, i, 0] = j1


@_inline
def _finished(law_kind, has_end, C, count, t, y5, i):
    if law_kind == 0:
        return C[0, i] * y5 >= C[3, i]
    if law_kind == 1:
        done = count[i] >= C[6, i]
        if has_end:
            done = done and C[0, i] * y5 >= C[3, i]
        return done
    return np.isfinite(C[5, i]) and t >= C[5, i] + C[7, i]


@_jit
def _locate(hits, nh, ys, ts, yend, tend, ga0, gb0, law_kind, C, count, law, W, ix, mono,
            tev, yev):
    """:func:`_locate` of the members ``hits[:nh]`` together (the numpy iteration of one
    step's events runs until all of them have converged)."""
    ta = np.empty(nh)
    tb = np.empty(nh)
    ga = np.empty(nh)
    gb = np.empty(nh)
    tc = np.empty(nh)
    gc = np.empty(nh)
    last = np.zeros(nh)
    yb = np.empty((6, nh))
    yc = np.empty((6, nh))
    for q in range(nh):
        i = hits[q]
        ta[q], tb[q], ga[q], gb[q] = ts[i], tend[q], ga0[q], gb0[q]
        tc[q], gc[q] = tend[q], gb0[q]
        for j in range(6):
            yb[j, q] = yend[j, q]
            yc[j, q] = yend[j, q]
    for _ in range(_EVENT_ITER):
        conv = True
        for q in range(nh):
            i = hits[q]
            x = ta[q] - ga[q] * (tb[q] - ta[q]) / (gb[q] - ga[q])
            tc[q] = min(max(x, ta[q]), tb[q])
            y = _advance(_col(ys, i), ts[i], tc[q], law, W, ix, mono, i)
            _put(yc, q, y)
            gc[q] = _event(law_kind, C, count, y, i)
            if gc[q] >= 0:
                if last[q] > 0:
                    ga[q] = 0.5 * ga[q]
                gb[q] = gc[q]
                tb[q] = tc[q]
                _put(yb, q, y)
                last[q] = 1.0
            else:
                ga[q] = gc[q]
                if last[q] < 0:
                    gb[q] = 0.5 * gb[q]
                ta[q] = tc[q]
                last[q] = -1.0
            if not (abs(gc[q]) < 1e-13 or tb[q] - ta[q] <= 1e-13 * max(1.0, tb[q])):
                conv = False
        if conv:
            break
    for q in range(nh):
        close = abs(gc[q]) < 1e-13
        tev[q] = tc[q] if close else tb[q]
        for j in range(6):
            yev[j, q] = yc[j, q] if close else yb[j, q]


@_jit
def _step(y, t0, t1, y1, law, W, ix, mono, law_kind, C, count, rec, ys, ts, hits, ga, gb,
          yend, tend, tev, yev, j1):
    """:func:`_step` of the batch: the RK4 step of every member into ``y1``, then the state
    events inside it, member groups as the numpy step forms them."""
    n = y.shape[1]
    for i in range(n):
        _put(y1, i, _advance(_col(y, i), t0, t1, law, W, ix, mono, i))
    if law_kind == 0:
        return
    for i in range(n):
        ts[i] = t0
        for j in range(6):
            ys[j, i] = y[j, i]
    nact = n
    act = np.arange(n)
    for _ in range(_MAX_EVENTS_PER_STEP):
        if nact == 0:
            break
        nh = 0
        for q in range(nact):
            i = act[q]
            g0 = _event(law_kind, C, count, _col(ys, i), i)
            g1 = _event(law_kind, C, count, _col(y1, i), i)
            if g0 < 0 and g1 >= 0:
                hits[nh] = i
                ga[nh] = g0
                gb[nh] = g1
                tend[nh] = t1
                for j in range(6):
                    yend[j, nh] = y1[j, i]
                nh += 1
        if nh == 0:
            break
        _locate(hits, nh, ys, ts, yend, tend, ga, gb, law_kind, C, count, law, W, ix, mono,
                tev, yev)
        for q in range(nh):
            i = hits[q]
            _on_event(law_kind, C, count, rec, law, i, tev[q], _col(yev, q), j1)
        for q in range(nh):
            i = hits[q]
            ynew = _advance(_col(yev, q), tev[q], t1, law, W, ix, mono, i)
            for j in range(6):
                ys[j, i] = yev[j, q]
            ts[i] = tev[q]
            _put(y1, i, ynew)
            act[q] = i
        nact = nh


@_jit
def _run(n0, n1, dt, y, law, W, ix, mono, law_kind, has_end, C, count, rec, lo, hi, raise_first,
         diverged, t_div, before, after, finished, done, last, out):
    """Output steps ``n0`` .. ``n1 - 1`` of :func:`_rk4_loop`, sample j + 1 of step j into
    ``out[j - n0]`` (u, v, r, x, y, psi, delta; NaN for members that blew up); ``last``: the
    previous sample. Returns (steps done, status): status 1 when every member is done,
    -(i + 10) when member i blew up with ``raise_first`` (``before[i]``, ``after[i]`` and
    ``t_div[i]`` then say where), else 0."""
    n = y.shape[1]
    y1 = np.empty((6, n))
    ys = np.empty((6, n))
    ts = np.empty(n)
    hits = np.empty(n, dtype=np.int64)
    ga = np.empty(n)
    gb = np.empty(n)
    tend = np.empty(n)
    tev = np.empty(n)
    yend = np.empty((6, n))
    yev = np.empty((6, n))
    t = n0 * dt
    for step in range(n0, n1):
        t1 = (step + 1) * dt
        _step(y, t, t1, y1, law, W, ix, mono, law_kind, C, count, rec, ys, ts, hits, ga, gb, yend,
              tend, tev, yev, step + 1)
        for i in range(n):
            if diverged[i]:
                continue
            u, v = y1[0, i], y1[1, i]
            U = math.hypot(u, v)
            fin = True
            for j in range(6):
                if not np.isfinite(y1[j, i]):
                    fin = False
            if fin and U <= hi[i] and U >= lo[i] and u > 0:
                continue
            before[i, 0] = t
            for j in range(7):
                before[i, j + 1] = last[j, i]
            for j in range(6):
                after[i, j] = y1[j, i]
            t_div[i] = t1
            if raise_first:  # the first member that blew up, as the numpy loop raises
                return step - n0, -(i + 10)
            diverged[i] = True
            for j in range(6):
                y1[j, i] = y[j, i]  # freeze; output NaN from here on
        row = out[step - n0]
        all_done = True
        for i in range(n):
            for j in range(6):
                y[j, i] = y1[j, i]
            if diverged[i]:
                for j in range(7):
                    row[j, i] = np.nan
            else:
                for j in range(6):
                    row[j, i] = y[j, i]
                row[6, i] = _angle(law, i, t1)
            for j in range(7):
                last[j, i] = row[j, i]
            d = _finished(law_kind, has_end, C, count, t1, y[5, i], i) or diverged[i]
            done[i] = d
            if d and finished[i] < 0:
                finished[i] = step + 1
            all_done = all_done and d
        t = t1
        if all_done:
            return step - n0 + 1, 1
    return n1 - n0, 0


# -- the driver -----------------------------------------------------------------------------
def _rows(a, n) -> np.ndarray:
    """``a`` (0-d or (n,)) as a contiguous float (n,) array."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (n,)))


def _poly_tables(poly):
    """The polynomial's indices as :func:`_poly` reads them: ``left``, ``right``, ``slot``
    (terms sorted by force), the force bounds, the term order and the monomial count."""
    slots: dict[tuple, int] = {}
    left, right = [], []
    nv = len(poly.variables)

    def build(ex):
        if sum(ex) == 0:
            return 4  # the constant 1.0
        if sum(ex) == 1:
            return ex.index(1)  # a state itself
        if ex not in slots:
            j = next(j for j, e in enumerate(ex) if e)
            low = tuple(e - (k == j) for k, e in enumerate(ex))
            a = build(low)  # the lower monomial first
            left.append(a)
            right.append(j)
            slots[ex] = 4 + len(left)
        return slots[ex]
    order = [t for f in "XYN" for t, g in enumerate(poly.forces) if g == f]
    slot = [build(tuple(int(e) for e in poly.exponents[t]) + (0,) * (4 - nv)) for t in order]
    nx = sum(1 for f in poly.forces if f == "X")
    nxy = nx + sum(1 for f in poly.forces if f == "Y")
    return left, right, slot, nx, nxy, order


def _model_tables(prep, n):
    """``W``, ``ix``, ``mono`` of the prepared model (the layout above :func:`_poly`): its
    forces' ``stacked.kernel`` (kind, parameter products, polynomial) and the inverse mass
    matrix."""
    kind, params, poly = prep.forces.stacked.kernel
    keys = MMG_KEYS if kind == "mmg" else ABK_KEYS
    left, right, slot, nx, nxy, order = _poly_tables(poly)
    cols = ([_rows(params[k], n) for k in keys] + [_rows(a, n) for a in prep._inverse()]
            + [_rows(poly.value(poly.names[t]), n) for t in order])
    W = np.ascontiguousarray(np.stack(cols, axis=1))
    head = [_MODEL[kind], bool(params.get("carriage", False)), bool(params.get("rigid", False)),
            len(keys), len(keys) + 5, len(left), len(slot), nx, nxy]
    assert len(head) == _HEAD
    ix = np.array(head + left + right + slot, dtype=np.int64)
    mono = np.zeros(5 + len(left))
    mono[4] = 1.0
    return W, ix, mono


def _law_tables(ctrl, n):
    """The controller's parameters and state as the kernel's arrays (``C``, ``count``,
    records, whether an end heading applies)."""
    law = ctrl.kernel_law
    C = np.full((8, n), np.nan)
    count = np.zeros(n, dtype=np.int64)
    rec = np.full((3, n, 1), np.nan)
    has_end = False
    if law == "turning":
        C[0], C[3] = _rows(ctrl.side, n), _rows(ctrl.psi_end, n)
    elif law == "zigzag":
        C[0], C[1], C[2] = _rows(ctrl.side, n), _rows(ctrl.delta, n), _rows(ctrl.p, n)
        C[4], C[6] = _rows(ctrl.sense, n), _rows(ctrl.n_execute, n)
        if ctrl.psi_end is not None:
            has_end = True
            C[3] = _rows(ctrl.psi_end, n)
        count[:] = ctrl.count
        ex = ctrl.records["execute_t"]
        rec = np.stack([ex, ctrl.records["execute_psi"], np.where(np.isnan(ex), -1.0, 0.0)])
    else:  # pull-out
        C[0], C[1], C[2] = _rows(ctrl.side, n), _rows(ctrl.delta, n), _rows(ctrl.psi_release, n)
        C[5], C[7] = _rows(ctrl.records["release_t"], n), _rows(ctrl.t_after, n)
    return _LAW[law], has_end, C, count, np.ascontiguousarray(rec)


def _write_back(ctrl, C, count, rec):
    """The controller's state and records as the run left them (as on the numpy path)."""
    if ctrl.kernel_law == "zigzag":
        ctrl.sense[:] = C[4]
        ctrl.count[:] = count
        ctrl.records["execute_t"][:] = rec[0]
        ctrl.records["execute_psi"][:] = rec[1]
    elif ctrl.kernel_law == "pull-out":
        ctrl.records["release_t"][:] = C[5]
        ctrl.released[:] = np.isfinite(C[5])


def _reveal(ctrl, rec, j) -> None:
    """The controller's records of the events in the step to sample ``j`` (a recorder told
    the samples after a block reads them as they fill, as on the numpy path)."""
    now = rec[2] == j
    if not now.any():
        return
    if ctrl.kernel_law == "zigzag":
        ctrl.records["execute_t"][now] = rec[0][now]
        ctrl.records["execute_psi"][now] = rec[1][now]
    else:
        ctrl.records["release_t"][now[:, 0]] = rec[0, now[:, 0], 0]


def integrate_rk4(prep, ctrl, rudder, y, dt, n_steps, on_divergence, recorder, keep,
                  block=None):
    """:func:`pmmkit.simulation.integration._rk4_loop` on the compiled kernel.

    Parameters
    ----------
    prep : Prepared
        The prepared model (its forces carry ``stacked.kernel``; no heading-dependent forces).
    ctrl : Controller
        A controller with a ``kernel_law`` ("turning", "zigzag", "pull-out"), its orders at
        t = 0 given.
    rudder : Rudder
        The rudder after the initial orders (updated in place, as on the numpy path).
    y : ndarray (6, n_members)
        Initial state (u, v, r, x, y, psi).
    dt : float
        Output and RK4 step, s.
    n_steps : int
        Most steps.
    on_divergence : {"raise", "flag"}
    recorder : object or None
        Told every sample (``start``, ``step``) once per block, in order, as on the numpy path.
    keep : bool
        Keep every sample (else the last one only).
    block : int, optional
        Steps per kernel call (default: 32 without ``keep``, else up to 256).

    Returns
    -------
    tuple
        ``(samples (n, 7, n_members), diverged, t_div, before, after, finished, done,
        raised, steps)`` as :func:`_rk4_loop` has them; ``raised`` is None or the member that
        blew up first with ``on_divergence="raise"`` (its ``t_div``, ``before`` and
        ``after`` set); ``steps`` the steps run.
    """
    n = prep.batch_size
    W, ix, mono = _model_tables(prep, n)
    law_kind, has_end, C, count, rec = _law_tables(ctrl, n)
    law = np.stack([rudder.start, rudder.t_order, rudder.order, rudder.rate]).astype(float)
    y = np.array(y, dtype=float, order="C")
    U0 = prep.U0
    lo, hi = _rows(1e-3 * U0, n), _rows(5 * U0, n)
    diverged = np.zeros(n, dtype=np.bool_)
    t_div = np.full(n, np.nan)
    before, after = np.full((n, 8), np.nan), np.full((n, 6), np.nan)
    first = np.empty((7, n))
    first[:6] = y
    first[6] = rudder.angle(0.0)
    done = np.asarray(ctrl.finished(0.0, y), dtype=np.bool_).copy()
    finished = np.where(done, 0, -1).astype(np.int64)
    if recorder is not None:
        recorder.start(first)
    if block is None:
        # samples of a block: ~2 kB a member when only the last is kept (a kernel call costs
        # ~10 us), up to 256 steps (~16 MB at most) when all are
        block = 32 if not keep else int(max(32, min(256, 16e6 // (56 * n))))
    store = [first[None]]
    last = first.copy()
    raised = None
    k = 0
    while k < n_steps:
        n1 = min(k + block, n_steps)
        out = np.empty((n1 - k, 7, n))
        got, status = _run(k, n1, dt, y, law, W, ix, mono, law_kind, has_end, C, count, rec, lo, hi,
                           on_divergence == "raise", diverged, t_div, before, after, finished,
                           done, last, out)
        out = out[:got]
        if recorder is not None:
            for j in range(got):
                if law_kind:
                    _reveal(ctrl, rec, k + j + 1)
                recorder.step(k + j + 1, (k + j) * dt, (k + j + 1) * dt, out[j])
        if keep:
            store.append(out)
        elif got:
            store = [out[-1:]]
        if status < 0:
            raised = -status - 10
            break
        k += got
        if status == 1:
            break
    rudder.start[:], rudder.t_order[:], rudder.order[:] = law[0], law[1], law[2]
    _write_back(ctrl, C, count, rec)
    samples = np.concatenate(store) if len(store) > 1 else store[0]
    return samples, diverged, t_div, before, after, finished, done, raised, k
