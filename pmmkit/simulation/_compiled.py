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
(:func:`pmmkit.simulation.integration.kernel_choice`).

This module imports numba: import it only where the compiled path runs. ``cache=True`` keeps
the machine code in numba's cache (``__pycache__`` beside this file, or ``NUMBA_CACHE_DIR``
when that is read-only; docs/simulation_speed.md).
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


# -- forces ---------------------------------------------------------------------------------
@_jit
def _poly(s0, s1, s2, s3, exps, fterm, coef, i):
    """X', Y', N' of member ``i``: the sum over the table's terms, coefficient times monomial."""
    X = 0.0
    Y = 0.0
    N = 0.0
    nv = exps.shape[1]
    for t in range(exps.shape[0]):
        m = coef[i, t]
        for j in range(nv):
            x = s0 if j == 0 else (s1 if j == 1 else (s2 if j == 2 else s3))
            for _ in range(exps[t, j]):
                m = m * x
        f = fterm[t]
        if f == 0:
            X += m
        elif f == 1:
            Y += m
        else:
            N += m
    return X, Y, N


@_jit
def _mmg(u, v, r, d, P, exps, fterm, coef, i):
    """(FX, FY, FN) of the MMG model, as :func:`pmmkit.models.mmg._batch_forces` orders them."""
    U2 = u * u + v * v
    U = math.sqrt(U2)
    vp = v / U
    rp = r * P[28, i] / U
    beta = math.atan2(-v, u)
    X, Y, N = _poly(vp, rp, 0.0, 0.0, exps, fterm, coef, i)
    betaP = beta - P[0, i] * rp
    w = 1.0 - math.exp(abs(betaP) * P[2, i])
    w = w * (P[3, i] if betaP > 0 else P[4, i]) + 1.0
    w = w * P[5, i]
    J = u * w / P[6, i]
    KT = (P[9, i] * J + P[8, i]) * J + P[7, i]
    race = 8.0 * KT / (math.pi * J * J) + 1.0
    race = (math.sqrt(race) - 1.0) * P[10, i] + 1.0
    s = math.sqrt(P[11, i] * race * race + 1.0 - P[11, i])
    uR = P[12, i] * u * w * s
    betaR = beta - P[1, i] * rp
    vR = U * (P[14, i] if betaR < 0 else P[15, i]) * betaR
    alpha = d - math.atan2(vR, uR)
    FN = (uR * uR + vR * vR) * P[16, i] * P[17, i] * math.sin(alpha)
    q = P[27, i] * U2
    X = (X - P[18, i]) * q
    Y = Y * q
    N = N * (q * P[28, i])
    X += KT * P[13, i] * P[19, i]
    cd = math.cos(d)
    X += P[20, i] * FN * math.sin(d)
    Y += P[21, i] * FN * cd
    N += P[22, i] * FN * cd
    X += P[23, i] * v * r
    X += P[25, i] * r * r
    Y += P[24, i] * u * r
    N += P[26, i] * u * r
    return X, Y, N


@_jit
def _abkowitz(u, v, r, d, P, exps, fterm, coef, i, carriage, rigid):
    """(FX, FY, FN) of the Abkowitz model, as its ``stacked`` forces order them."""
    if carriage:
        U = P[2, i]
    else:
        U = math.sqrt(u * u + v * v)
    du = (u - P[0, i]) / U
    rp = r * P[5, i] / U
    X, Y, N = _poly(du, v / U, rp, d, exps, fterm, coef, i)
    U2 = U * U
    N = N * (P[4, i] * U2)
    U2 = U2 * P[3, i]
    X = X * U2 + P[1, i]
    Y = Y * U2
    if rigid:
        X += (v * r + P[6, i] * r * r) * P[7, i]
        Y += P[8, i] * u * r
        N += P[9, i] * u * r
    return X, Y, N


@_jit
def _rates(y, d, M, i):
    """The six state rates of member ``i`` at the state tuple ``y`` and rudder angle ``d``."""
    u, v, r, psi = y[0], y[1], y[2], y[5]
    kind, P, exps, fterm, coef, inv, carriage, rigid = M
    if kind == 0:
        FX, FY, FN = _mmg(u, v, r, d, P, exps, fterm, coef, i)
    else:
        FX, FY, FN = _abkowitz(u, v, r, d, P, exps, fterm, coef, i, carriage, rigid)
    c, s = math.cos(psi), math.sin(psi)
    return (FX * inv[0, i], inv[1, i] * FY + inv[2, i] * FN, inv[3, i] * FY + inv[4, i] * FN,
            u * c - v * s, u * s + v * c, r)


# -- the rudder law and RK4 -----------------------------------------------------------------
@_jit
def _angle(law, i, t):
    """Rudder angle of member ``i`` at ``t`` (:meth:`Rudder.angle`); ``law`` rows: start,
    t_order, order, rate."""
    span = law[2, i] - law[0, i]
    moved = min(law[3, i] * max(t - law[1, i], 0.0), abs(span))
    return law[0, i] + math.copysign(moved, span)


@_jit
def _rk4(y, t0, h, law, M, i):
    hh = 0.5 * h
    d1, d2, d4 = _angle(law, i, t0), _angle(law, i, t0 + hh), _angle(law, i, t0 + h)
    k1 = _rates(y, d1, M, i)
    y2 = (y[0] + hh * k1[0], y[1] + hh * k1[1], y[2] + hh * k1[2], y[3] + hh * k1[3],
          y[4] + hh * k1[4], y[5] + hh * k1[5])
    k2 = _rates(y2, d2, M, i)
    y3 = (y[0] + hh * k2[0], y[1] + hh * k2[1], y[2] + hh * k2[2], y[3] + hh * k2[3],
          y[4] + hh * k2[4], y[5] + hh * k2[5])
    k3 = _rates(y3, d2, M, i)
    y4 = (y[0] + h * k3[0], y[1] + h * k3[1], y[2] + h * k3[2], y[3] + h * k3[3],
          y[4] + h * k3[4], y[5] + h * k3[5])
    k4 = _rates(y4, d4, M, i)
    h6 = h / 6.0
    return (y[0] + h6 * ((k2[0] + k3[0]) * 2.0 + k1[0] + k4[0]),
            y[1] + h6 * ((k2[1] + k3[1]) * 2.0 + k1[1] + k4[1]),
            y[2] + h6 * ((k2[2] + k3[2]) * 2.0 + k1[2] + k4[2]),
            y[3] + h6 * ((k2[3] + k3[3]) * 2.0 + k1[3] + k4[3]),
            y[4] + h6 * ((k2[4] + k3[4]) * 2.0 + k1[4] + k4[4]),
            y[5] + h6 * ((k2[5] + k3[5]) * 2.0 + k1[5] + k4[5]))


@_jit
def _advance(y, t0, t1, law, M, i):
    """:meth:`_Engine.advance` of member ``i``: one RK4 step, split at the rudder's kink."""
    h = t1 - t0
    tk = law[1, i] + abs(law[2, i] - law[0, i]) / law[3, i]
    tol = 1e-9 * max(abs(h), 1e-12)
    if tk > t0 + tol and tk < t1 - tol:
        return _rk4(_rk4(y, t0, tk - t0, law, M, i), tk, t1 - tk, law, M, i)
    return _rk4(y, t0, h, law, M, i)


@_jit
def _col(a, i):
    return (a[0, i], a[1, i], a[2, i], a[3, i], a[4, i], a[5, i])


@_jit
def _put(a, i, y):
    for j in range(6):
        a[j, i] = y[j]


# -- the controllers ------------------------------------------------------------------------
# C rows: 0 side, 1 delta, 2 switching / release heading, 3 end heading, 4 sense (state),
# 5 release time (state), 6 executes of the manoeuvre, 7 time after the release;
# count (int state); records (3, n_members, width): execute (or release) times, headings and
# the sample whose step they fell in (for a recorder told the samples after the kernel ran)
@_jit
def _event(law_kind, C, count, y, i):
    if law_kind == 1:
        if count[i] < C[6, i]:
            return C[4, i] * y[5] - C[2, i]
        return -1.0
    if np.isfinite(C[5, i]):  # pull-out: released
        return -1.0
    return C[0, i] * y[5] - C[2, i]


@_jit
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


@_jit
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
def _locate(hits, nh, ys, ts, yend, tend, ga0, gb0, law_kind, C, count, law, M, tev, yev):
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
            y = _advance(_col(ys, i), ts[i], tc[q], law, M, i)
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
def _step(y, t0, t1, y1, law, M, law_kind, C, count, rec, ys, ts, hits, ga, gb, yend, tend,
          tev, yev, j1):
    """:func:`_step` of the batch: the RK4 step of every member into ``y1``, then the state
    events inside it, member groups as the numpy step forms them."""
    n = y.shape[1]
    for i in range(n):
        _put(y1, i, _advance(_col(y, i), t0, t1, law, M, i))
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
        _locate(hits, nh, ys, ts, yend, tend, ga, gb, law_kind, C, count, law, M, tev, yev)
        for q in range(nh):
            i = hits[q]
            _on_event(law_kind, C, count, rec, law, i, tev[q], _col(yev, q), j1)
        for q in range(nh):
            i = hits[q]
            ynew = _advance(_col(yev, q), tev[q], t1, law, M, i)
            for j in range(6):
                ys[j, i] = yev[j, q]
            ts[i] = tev[q]
            _put(y1, i, ynew)
            act[q] = i
        nact = nh


@_jit
def _run(n0, n1, dt, y, law, M, law_kind, has_end, C, count, rec, lo, hi, raise_first,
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
        _step(y, t, t1, y1, law, M, law_kind, C, count, rec, ys, ts, hits, ga, gb, yend,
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


def _model_tables(prep, n):
    """The kernel's model tuple from the prepared model: its forces' ``stacked.kernel``
    (kind, parameter products, polynomial) and the inverse mass matrix."""
    kind, params, poly = prep.forces.stacked.kernel
    keys = MMG_KEYS if kind == "mmg" else ABK_KEYS
    P = np.stack([_rows(params[k], n) for k in keys])
    exps = np.ascontiguousarray(poly.exponents, dtype=np.int64)
    if exps.shape[1] < 4:  # the MMG hull's (v', r'): the kernel reads up to four states
        exps = np.hstack([exps, np.zeros((exps.shape[0], 4 - exps.shape[1]), np.int64)])
    fterm = np.array(["XYN".index(f) for f in poly.forces], dtype=np.int64)
    coef = (np.stack([_rows(poly.value(name), n) for name in poly.names], axis=1)
            if poly.names else np.zeros((n, 0)))
    inv = np.stack([_rows(a, n) for a in prep._inverse()])
    carriage = bool(params.get("carriage", False))
    rigid = bool(params.get("rigid", False))
    return (_MODEL[kind], P, exps, fterm, np.ascontiguousarray(coef), inv, carriage, rigid)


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
        Steps per kernel call (default: ~16 MB of samples).

    Returns
    -------
    tuple
        ``(samples (n, 7, n_members), diverged, t_div, before, after, finished, done,
        raised, steps)`` as :func:`_rk4_loop` has them; ``raised`` is None or the member that
        blew up first with ``on_divergence="raise"`` (its ``t_div``, ``before`` and
        ``after`` set); ``steps`` the steps run.
    """
    n = prep.batch_size
    M = _model_tables(prep, n)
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
        block = int(max(8, min(512, 16e6 // (56 * n))))
    store = [first[None]]
    last = first.copy()
    raised = None
    k = 0
    while k < n_steps:
        n1 = min(k + block, n_steps)
        out = np.empty((n1 - k, 7, n))
        got, status = _run(k, n1, dt, y, law, M, law_kind, has_end, C, count, rec, lo, hi,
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
