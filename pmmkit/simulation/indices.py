"""Manoeuvre indices (IMO MSC.137(76), ITTC 7.5-04-02-01), interpolated to the exact heading.

All indices are computed from a :class:`~pmmkit.simulation.Trajectory` for the whole batch at once.
Between two output times the heading is a cubic Hermite polynomial with the yaw rate as its
slope, and the positions are cubics with the earth-fixed velocities as slopes: the same order of
accuracy as the RK4 solution, so a crossing such as "heading change of 90 deg" is solved on that
cubic (Newton iteration), never rounded to an output time. Maxima (zig-zag overshoots) are the
stationary points of the heading cubic.

Distances are positive magnitudes for both sides (``docs/conventions.md``); angles are in degrees.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from pmmkit.errors import PmmkitWarning
from pmmkit.simulation._renamed import renamed_keyword

__all__ = ["turning_drift", "turning_indices", "zigzag_indices", "course_keeping_indices",
           "pull_out_indices", "spiral_indices", "heading_crossing", "hermite", "flat_indices",
           "zigzag_peaks", "drift_angle"]


def hermite(p0, p1, m0, m1, h, tau):
    """Cubic Hermite value at ``tau`` in [0, 1] on an interval of length ``h``."""
    t2 = tau * tau
    t3 = t2 * tau
    return ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + tau) * h * m0
            + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * h * m1)


def _hermite_slope(p0, p1, m0, m1, h, tau):
    """d/dtau of :func:`hermite`."""
    t2 = tau * tau
    return ((6 * t2 - 6 * tau) * p0 + (3 * t2 - 4 * tau + 1) * h * m0
            + (-6 * t2 + 6 * tau) * p1 + (3 * t2 - 2 * tau) * h * m1)


# Samples of a member as rows of a (6, k) array: the layout of the interval cores below,
# shared by the indices of a stored trajectory and those recorded while integrating.
_X, _Y, _PSI, _U, _V, _R = range(6)
_FIELDS = ("x", "y", "psi", "u", "v", "r")


def _samples(traj, rows, k):
    """(6, len(rows)) array of x, y, psi, u, v, r of members ``rows`` at samples ``k``."""
    return np.stack([getattr(traj, name)[rows, k] for name in _FIELDS])


def _interpolate(t0, h, a, b, tau):
    """(t, x, y, psi, u, v, r) at ``tau`` in [0, 1] of the intervals from samples ``a`` to
    ``b`` ((6, k) arrays) starting at ``t0`` and ``h`` long: heading and positions on their
    Hermite cubics (slopes r and the earth-fixed velocities), u, v, r linear."""
    ca, sa = np.cos(a[_PSI]), np.sin(a[_PSI])
    cb, sb = np.cos(b[_PSI]), np.sin(b[_PSI])
    x = hermite(a[_X], b[_X], a[_U] * ca - a[_V] * sa, b[_U] * cb - b[_V] * sb, h, tau)
    y = hermite(a[_Y], b[_Y], a[_U] * sa + a[_V] * ca, b[_U] * sb + b[_V] * cb, h, tau)
    psi = hermite(a[_PSI], b[_PSI], a[_R], b[_R], h, tau)
    u, v, r = ((1 - tau) * a[j] + tau * b[j] for j in (_U, _V, _R))
    return t0 + tau * h, x, y, psi, u, v, r


def crossing_on_interval(t0, h, a, b, target, side) -> dict:
    """Where the heading change ``side * psi`` reaches ``target`` (rad) inside intervals known
    to bracket it: samples ``a`` (before) and ``b`` (at or after), (6, k) arrays of x, y, psi,
    u, v, r, starting at ``t0`` (s) and ``h`` (s) long; ``target`` and ``side`` per interval.

    Newton iteration on the Hermite cubic of the heading, safeguarded to [0, 1]. Returns
    ``t, x, y, psi, u, v, r`` at the crossing (arrays of k).
    """
    p0, p1 = side * a[_PSI], side * b[_PSI]
    m0, m1 = side * a[_R], side * b[_R]
    tau = np.clip((target - p0) / np.where(p1 > p0, p1 - p0, 1.0), 0.0, 1.0)
    # converged: the step below 1e-14, or the residual at the rounding of the target (where
    # the step only flips between neighbouring values)
    tiny = 4 * np.finfo(float).eps * np.abs(target)
    for _ in range(20):  # Newton on the monotone cubic, safeguarded to [0, 1]
        f = hermite(p0, p1, m0, m1, h, tau) - target
        df = _hermite_slope(p0, p1, m0, m1, h, tau)
        step = np.where(np.abs(df) > 0, f / np.where(np.abs(df) > 0, df, 1.0), 0.0)
        tau = np.clip(tau - step, 0.0, 1.0)
        if np.all((np.abs(step) < 1e-14) | (np.abs(f) <= tiny)):
            break
    return dict(zip(("t",) + _FIELDS, _interpolate(t0, h, a, b, tau)))


def heading_crossing(traj, target, side, start=None):
    """First time each member's heading change ``side * psi`` reaches ``target`` (rad).

    Parameters
    ----------
    traj : Trajectory
    target : float or ndarray (n_members,)
        Heading change, rad (> 0).
    side : ndarray (n_members,)
        +1 starboard, -1 port.
    start : ndarray (n_members,) of int, optional
        Search from this sample on.

    Returns
    -------
    dict
        ``t, x, y, psi, u, v, r`` at the crossing (NaN where never reached).
    """
    n_members = traj.batch_size
    target = np.broadcast_to(np.asarray(target, dtype=float), (n_members,))
    out = first_crossings(traj, target[None], side, start)
    return {key: val[0] for key, val in out.items()}


def first_crossings(traj, targets, side, start=None) -> dict:
    """:func:`heading_crossing` for several targets at once: ``targets`` (T, n_members) rad; returns
    ``t, x, y, psi, u, v, r`` as (T, n_members) arrays (one Newton iteration for all of them)."""
    n_members, n = traj.psi.shape
    targets = np.asarray(targets, dtype=float)
    s = side[:, None] * traj.psi
    reach = s[None] >= targets[:, :, None]  # (T, n_members, n)
    if start is not None:
        reach &= (np.arange(n)[None, :] >= np.asarray(start)[:, None])[None]
    found = reach.any(axis=2)
    k1 = np.argmax(reach, axis=2)
    first = {key: (np.full(targets.shape, traj.t[0]) if key == "t"
                   else np.broadcast_to(getattr(traj, key)[:, 0], targets.shape))
             for key in ("t",) + _FIELDS}
    pairs = None
    ok = found & (k1 > 0)
    if ok.any():
        flat = np.flatnonzero(ok)
        rows = flat % n_members
        k = k1.reshape(-1)[flat] - 1
        pairs = (flat, traj.t[k], traj.t[k + 1] - traj.t[k], _samples(traj, rows, k),
                 _samples(traj, rows, k + 1))
    return _crossings_from(targets, side, found & (k1 == 0), first, pairs)


def _crossings_from(targets, side, exact0, first, pairs) -> dict:
    """The crossings of :func:`first_crossings` from what they need: ``exact0`` (T, n_members) where
    the first sample already reaches the target (values ``first``), and ``pairs`` = (flat
    indices into (T, n_members), interval start, length, samples before, samples after) of the
    others (None: none), in flat order."""
    T, n_members = targets.shape
    out = {key: np.full((T, n_members), np.nan) for key in ("t",) + _FIELDS}
    if exact0.any():
        for key in out:
            out[key][exact0] = first[key][exact0]
    if pairs is not None:
        flat, t0, h, a, b = pairs
        vals = crossing_on_interval(t0, h, a, b, targets.reshape(-1)[flat], side[flat % n_members])
        for key, val in vals.items():
            out[key].reshape(-1)[flat] = val
    return out


def _track_on_interval(cum0, U0, U1, t0, t1, t_end):
    """Track length (m) at ``t_end`` in [t0, t1]: the length ``cum0`` up to t0 plus the
    trapezoid of the speed, linear from U0 to U1 over the interval."""
    Uk = U0 + (t_end - t0) / (t1 - t0) * (U1 - U0)
    return cum0 + 0.5 * (U0 + Uk) * (t_end - t0)


def _track_length(traj, t_end):
    """Distance travelled along the track from t = 0 to ``t_end`` (per member), m."""
    U = np.hypot(traj.u, traj.v)
    t = traj.t
    seg = 0.5 * (U[:, 1:] + U[:, :-1]) * np.diff(t)[None, :]
    cum = np.concatenate([np.zeros((U.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)
    out = np.full(U.shape[0], np.nan)
    ok = np.isfinite(t_end)
    if ok.any():
        rows = np.flatnonzero(ok)
        k = np.clip(np.searchsorted(t, t_end[rows], side="right") - 1, 0, t.size - 2)
        out[rows] = _track_on_interval(cum[rows, k], U[rows, k], U[rows, k + 1], t[k], t[k + 1],
                                       t_end[rows])
    return out


def turning_indices(traj, psi_end_deg: float = 540.0, side=None, steady_tol: float = 0.01):
    """Turning-circle indices for every member.

    Parameters
    ----------
    traj : Trajectory
        From :func:`pmmkit.simulation.manoeuvres.turning_circle`.
    psi_end_deg : float or ndarray (n_members,)
        Heading change where the steady values are read, deg.
    side : ndarray (n_members,), optional
        +1/-1 (default ``traj.events["side"]``).
    steady_tol : float
        Relative change of the yaw rate over the last 90 deg above which a
        :class:`~pmmkit.errors.PmmkitWarning` says the turn is not yet steady.

    Returns
    -------
    dict of ndarray (n_members,)
        ``advance_m, transfer_m, tactical_diameter_m, steady_diameter_m`` and the same in L
        (``_L``), ``time_90_s, time_180_s, speed_ratio, steady_r_prime, steady_drift_deg,
        steady_speed_m_s, time_10_s, distance_10_L`` (track length at a 10 deg heading change),
        ``time_360_s``, ``time_90_prime, time_180_prime, time_360_prime`` (the times in L/U0)
        and ``max_drift_deg`` (the largest drift angle, positive into the turn, over the
        samples before the end heading ``psi_end_deg``).
    """
    side = traj.events.get("side") if side is None else side
    side = np.broadcast_to(np.asarray(side, dtype=float), (traj.batch_size,))
    targets = turning_targets(psi_end_deg, traj.batch_size)
    cross = first_crossings(traj, targets, side)
    distance_10 = _track_length(traj, cross["t"][0])
    out = _turning_from(cross, distance_10, traj.U0, traj.L, side, psi_end_deg, steady_tol)
    # the 360 deg crossing is solved on its own (not with the targets above), so that the
    # Newton iteration of those, and so every earlier index, is exactly what it was
    c360 = first_crossings(traj, np.full((1, traj.batch_size), 2 * math.pi), side)
    reach = side[:, None] * traj.psi >= targets[-1][:, None]
    before_end = ~np.logical_or.accumulate(reach, axis=1)
    beta = np.where(before_end, side[:, None] * drift_angle(traj.u, traj.v), -np.inf)
    _turning_extras(out, c360["t"][0], np.fmax.reduce(beta, axis=1), traj.U0, traj.L)
    return out


def drift_angle(u, v):
    """Drift angle beta = atan2(-v, u), rad (``docs/conventions.md``: v = -U sin beta)."""
    return np.arctan2(-np.asarray(v, dtype=float), np.asarray(u, dtype=float))


def _turning_extras(out: dict, t360, max_beta, U0, L) -> None:
    """Indices of a turn added to :func:`turning_indices` (and its recorder): the time to 360
    deg, the times to 90, 180 and 360 deg in L/U0, the largest drift angle up to the end
    heading (``max_beta`` rad, -inf where no sample: NaN)."""
    out["time_360_s"] = t360
    for k in ("90", "180", "360"):
        out[f"time_{k}_prime"] = out[f"time_{k}_s"] * U0 / L
    out["max_drift_deg"] = np.degrees(np.where(np.isfinite(max_beta), max_beta, np.nan))


@renamed_keyword("B", "n_members")
def turning_targets(psi_end_deg, n_members: int) -> np.ndarray:
    """Heading changes (rad) the turning indices are read at, (5, n_members): 10, 90 and 180 deg,
    ``psi_end_deg`` - 90 and ``psi_end_deg`` (scalar or per member)."""
    end = np.broadcast_to(np.radians(np.asarray(psi_end_deg, dtype=float)), (n_members,))
    return np.stack([np.full(n_members, math.radians(10)), np.full(n_members, math.pi / 2),
                     np.full(n_members, math.pi), end - math.pi / 2, end])


def _turning_from(cross, distance_10, U0, L, side, psi_end_deg, steady_tol):
    """Turning indices from the crossings at :func:`turning_targets` (dict of (5, n_members))."""
    c10, c90, c180, before, end = ({k: v[j] for k, v in cross.items()} for j in range(5))
    U_end = np.hypot(end["u"], end["v"])
    r_end = np.abs(end["r"])
    with np.errstate(invalid="ignore", divide="ignore"):
        change = np.abs(r_end - np.abs(before["r"])) / r_end
        out = {
            "advance_m": c90["x"], "transfer_m": np.abs(c90["y"]),
            "tactical_diameter_m": np.abs(c180["y"]), "steady_diameter_m": 2 * U_end / r_end,
            "time_90_s": c90["t"], "time_180_s": c180["t"],
            "speed_ratio": U_end / U0, "steady_speed_m_s": U_end,
            "steady_r_prime": r_end * L / U_end,
            "steady_drift_deg": np.degrees(side * np.arctan2(-end["v"], end["u"])),
            "time_10_s": c10["t"],
        }
    out["distance_10_m"] = distance_10
    for k in ("advance", "transfer", "tactical_diameter", "steady_diameter", "distance_10"):
        out[f"{k}_L"] = out[f"{k}_m"] / L
    if np.any(change > steady_tol):
        worst = int(np.nanargmax(change))
        end_deg = float(np.broadcast_to(psi_end_deg, change.shape)[worst])
        # No advice naming an argument: the CLI user has none (psi_end_deg is API-only).
        warnings.warn(f"the turn is not steady at {end_deg:g} deg: the yaw rate still "
                      f"changed by {100 * change[worst]:.2g} % over the last 90 deg, so the "
                      f"steady diameter, speed ratio and drift are those at {end_deg:g} deg "
                      "of heading change, not of the settled turn", PmmkitWarning, stacklevel=4)
    return out


def _peak(traj, rows, lo, hi, sgn):
    """Maximum of sgn * psi between samples lo and hi (per member, inclusive), refined on the
    Hermite cubics of the two intervals next to the largest sample. Returns (value, time)."""
    n_members, n = traj.psi.shape
    s = sgn[:, None] * traj.psi[rows]
    j = np.arange(n)[None, :]
    window = (j >= lo[:, None]) & (j <= hi[:, None])
    masked = np.where(window, s, -np.inf)
    k = np.argmax(masked, axis=1)
    best = masked[np.arange(rows.size), k]
    tbest = traj.t[k].astype(float)
    intervals = []
    for off in (-1, 0):
        a = np.clip(k + off, 0, n - 2)
        valid = (a >= lo) & (a + 1 <= hi)
        p0, p1 = s[np.arange(rows.size), a], s[np.arange(rows.size), a + 1]
        intervals.append((valid, traj.t[a], traj.t[a + 1] - traj.t[a], p0, p1,
                          sgn * traj.r[rows, a], sgn * traj.r[rows, a + 1]))
    return _refine_peak(best, tbest, intervals)


def _refine_peak(best, tbest, intervals):
    """The largest sample ``best`` (at ``tbest``) raised to the maxima of the Hermite cubics
    of the heading on ``intervals``, in order: (valid, t0, h, p0, p1, m0, m1) with the
    values p and slopes m of sgn * psi at both ends. Returns (value, time)."""
    for valid, t0, h, p0, p1, m0, m1 in intervals:
        # Slope of the Hermite cubic: quadratic A tau^2 + Bq tau + C.
        A = 6 * p0 + 3 * h * m0 - 6 * p1 + 3 * h * m1
        Bq = -6 * p0 - 4 * h * m0 + 6 * p1 - 2 * h * m1
        C = h * m0
        for root in _quadratic_roots(A, Bq, C):
            inside = valid & np.isfinite(root) & (root >= 0) & (root <= 1)
            val = np.where(inside, hermite(p0, p1, m0, m1, h, np.where(inside, root, 0.0)),
                           -np.inf)
            better = val > best
            best = np.where(better, val, best)
            tbest = np.where(better, t0 + np.where(inside, root, 0) * h, tbest)
    return best, tbest


def _quadratic_roots(A, B, C):
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = B * B - 4 * A * C
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        lin = np.abs(A) < 1e-14 * (np.abs(B) + np.abs(C) + 1e-300)
        q = -0.5 * (B + np.copysign(sq, B))
        r1 = np.where(lin, -C / B, q / A)
        r2 = np.where(lin, np.nan, C / q)
    return r1, r2


def zigzag_indices(traj, heading_deg, side=None):
    """Zig-zag indices for every member.

    The k-th overshoot is the largest heading beyond the switching heading after execute k+1
    (before execute k+2), in the direction of that swing (``docs/conventions.md``).

    Returns
    -------
    dict of ndarray (n_members,)
        ``overshoot_1_deg, overshoot_2_deg, overshoot_3_deg``, ``time_overshoot_k_s`` (time of
        the k-th peak from the first execute), ``time_check_yaw_k_s`` (from execute k+1 to the
        peak), ``initial_turning_time_s`` (first execute to reaching the switching heading),
        ``initial_turning_distance_m``/``_L`` (track length by then), ``period_s`` (second to
        fourth execute: one full cycle), ``execute_k_s``; ``time_overshoot_k_prime`` (the
        peak's time in L/U0), ``max_drift_k_deg`` and ``max_r_prime_k`` (the largest |beta|
        and |r| L/U, U the speed of the sample, over the samples from execute k+1 to execute
        k+2: the swing of overshoot k).
    """
    side = traj.events.get("side") if side is None else side
    n_members, n = traj.psi.shape
    side = np.broadcast_to(np.asarray(side, dtype=float), (n_members,))
    p = np.radians(np.broadcast_to(np.asarray(heading_deg, dtype=float), (n_members,)))
    ex = traj.events["execute_t"]
    rows = np.arange(n_members)
    peaks = {}
    for k in (1, 2, 3):
        sgn = side * (1 if k % 2 == 1 else -1)
        t_a, t_b = ex[:, k], ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
        ok = np.isfinite(t_a) & np.isfinite(t_b)
        best = np.full(n_members, np.nan)
        tpk = np.full(n_members, np.nan)
        if ok.any():
            r_ = rows[ok]
            lo = np.searchsorted(traj.t, t_a[ok], side="left")
            hi = np.minimum(np.searchsorted(traj.t, t_b[ok], side="right"), n - 1)
            best[ok], tpk[ok] = _peak(traj, r_, np.maximum(lo - 1, 0), hi, sgn[ok])
        peaks[k] = (best, tpk)
    out = _zigzag_from(ex, peaks, _track_length(traj, ex[:, 1]), p, traj.L)
    beta = np.abs(drift_angle(traj.u, traj.v))
    with np.errstate(invalid="ignore", divide="ignore"):
        rp = np.abs(traj.r) * traj.L / np.hypot(traj.u, traj.v)
    maxima = {}
    for k in (1, 2, 3):
        t_a = ex[:, k]
        t_b = ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
        # the samples of swing k: from execute k+1 to execute k+2, both included
        inside = ((traj.t[None, :] >= t_a[:, None]) & (traj.t[None, :] <= t_b[:, None]))
        maxima[k] = (np.fmax.reduce(np.where(inside, beta, -np.inf), axis=1),
                     np.fmax.reduce(np.where(inside, rp, -np.inf), axis=1),
                     np.isfinite(t_a) & np.isfinite(t_b))
    _zigzag_extras(out, maxima, traj.U0, traj.L)
    return out


def _zigzag_extras(out: dict, maxima: dict, U0, L) -> None:
    """Indices of a zig-zag added to :func:`zigzag_indices` (and its recorder): the times of
    the overshoots in L/U0, the largest |drift angle| (deg) and |r| L/U of each swing
    (``maxima``: k -> (max |beta| rad, max r', whether the swing is complete))."""
    for k in (1, 2, 3):
        out[f"time_overshoot_{k}_prime"] = out[f"time_overshoot_{k}_s"] * U0 / L
        beta, rp, ok = maxima[k]
        good = ok & np.isfinite(beta) & np.isfinite(rp)
        out[f"max_drift_{k}_deg"] = np.where(good, np.degrees(beta), np.nan)
        out[f"max_r_prime_{k}"] = np.where(good, rp, np.nan)


def _zigzag_from(ex, peaks, distance_1, p, L):
    """Zig-zag indices from the execute times ``ex`` (n_members, k), the peaks of sgn * psi
    (k -> (value rad, time s), NaN where not reached), the track length at the second execute
    and the switching headings ``p`` (rad)."""
    n_members = ex.shape[0]
    out: dict[str, np.ndarray] = {}
    for kk in range(ex.shape[1]):
        out[f"execute_{kk + 1}_s"] = ex[:, kk]
    for k in (1, 2, 3):
        best, tpk = peaks[k]
        out[f"overshoot_{k}_deg"] = np.degrees(best - p)
        out[f"time_overshoot_{k}_s"] = tpk
        out[f"time_check_yaw_{k}_s"] = tpk - ex[:, k]
    out["initial_turning_time_s"] = ex[:, 1]
    out["initial_turning_distance_m"] = distance_1
    out["initial_turning_distance_L"] = distance_1 / L
    out["period_s"] = ex[:, 3] - ex[:, 1] if ex.shape[1] > 3 else np.full(n_members, np.nan)
    return out


def course_keeping_indices(traj, psi_c, band_deg: float = 1.0):
    """Course change with an autopilot: overshoot beyond the ordered heading (deg), time to
    first reach it, time after which the heading stays within ``band_deg`` of it (settling),
    final heading error (deg) and the RMS rudder angle (deg)."""
    n_members = traj.batch_size
    psi_c = np.broadcast_to(np.asarray(psi_c, dtype=float), (n_members,))
    sgn = np.where(psi_c >= 0, 1.0, -1.0)
    err = np.degrees(traj.psi - psi_c[:, None])
    reach = heading_crossing(traj, np.abs(psi_c), sgn)
    inside = np.abs(err) <= band_deg
    # Settling: the last sample outside the band, plus one step.
    outside_last = np.where((~inside).any(axis=1),
                            traj.t.size - 1 - np.argmax((~inside)[:, ::-1], axis=1), 0)
    settle = np.where(inside[:, -1], traj.t[np.minimum(outside_last + 1, traj.t.size - 1)],
                      np.nan)
    over = np.max(sgn[:, None] * err, axis=1)
    return {"heading_order_deg": np.degrees(psi_c),
            "overshoot_deg": np.where(np.isfinite(reach["t"]), np.maximum(over, 0.0), np.nan),
            "time_to_heading_s": reach["t"], "settling_time_s": settle,
            "final_heading_error_deg": err[:, -1],
            "rms_rudder_deg": np.degrees(np.sqrt(np.mean(traj.delta ** 2, axis=1)))}


def pull_out_indices(traj) -> dict:
    """Pull-out indices: |r| L/U at the rudder release and at the end of the run.

    Parameters
    ----------
    traj : Trajectory
        With ``traj.events["release_t"]`` (n_members,): the time the rudder was ordered back to
        zero, s.

    Returns
    -------
    dict of ndarray (n_members,)
        ``release_t_s``, ``r_prime_release`` (at the first sample at or after the release)
        and ``residual_r_prime`` (at the last sample): a directionally stable ship returns to
        zero, an unstable one keeps a residual turn.
    """
    t_rel = traj.events["release_t"]
    k = np.clip(np.searchsorted(traj.t, t_rel), 0, traj.t.size - 1)
    rows = np.arange(traj.batch_size)
    U = np.hypot(traj.u, traj.v)
    rp = np.abs(traj.r) * traj.L / U
    return {"release_t_s": t_rel, "r_prime_release": rp[rows, k],
            "residual_r_prime": rp[:, -1]}


def spiral_indices(traj, steps, settle: float = 2.0 / 3.0) -> dict:
    """Direct spiral (Dieudonne): the steady r' = r L/U at each held rudder angle.

    Parameters
    ----------
    traj : Trajectory
        A batch of one.
    steps : sequence of (t_start, t_end)
        The intervals the rudder is held at one angle, s.
    settle : float
        Fraction of each interval left for the yaw rate to settle: r' and delta are the means
        over the last ``1 - settle`` of it.

    Returns
    -------
    dict
        ``step_k_rudder_deg`` and ``step_k_r_prime`` (k = 1 ...), ``n_steps`` and
        ``loop_width_deg``: the range of rudder angles over which steady turns to both sides
        were measured (the largest rudder angle with r' < 0 minus the smallest with r' > 0; 0
        when the two sides do not overlap: no loop at the angles tested, a stable ship).
    """
    out: dict[str, np.ndarray] = {}
    U = np.hypot(traj.u[0], traj.v[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        rp = traj.r[0] * traj.L / U
    deltas, rps = [], []
    for k, (a, b) in enumerate(steps, start=1):
        lo = a + settle * (b - a)
        inside = (traj.t >= lo) & (traj.t <= b)
        d = float(np.mean(traj.delta[0, inside])) if inside.any() else math.nan
        r = float(np.mean(rp[inside])) if inside.any() else math.nan
        deltas.append(d)
        rps.append(r)
        out[f"step_{k}_rudder_deg"] = np.array([math.degrees(d)])
        out[f"step_{k}_r_prime"] = np.array([r])
    d, r = np.array(deltas), np.array(rps)
    ok = np.isfinite(d) & np.isfinite(r)
    width = math.nan
    if ok.any():
        neg, pos = d[ok & (r < 0)], d[ok & (r > 0)]
        width = (max(0.0, math.degrees(float(neg.max()) - float(pos.min())))
                 if neg.size and pos.size else 0.0)
    out["n_steps"] = np.array([float(len(deltas))])
    out["loop_width_deg"] = np.array([width])
    return out


# Entries of an index dict that describe the run rather than the manoeuvre.
_NOT_INDICES = ("diverged", "t_diverged_s")


def flat_indices(ind: dict, member: int = 0, *, events: bool = True) -> dict[str, float]:
    """The indices of one batch member as plain floats (nan where not defined).

    Parameters
    ----------
    ind : dict
        Index arrays of a manoeuvre (:func:`turning_indices`, :func:`zigzag_indices` ...).
    member : int
        Batch member.
    events : bool
        Keep the rudder execute times ``execute_k_s`` (False drops them, e.g. for comparison
        tables of indices).

    Returns
    -------
    dict of str to float
        Without ``diverged`` / ``t_diverged_s`` (a diverged member has nan indices).
    """
    out = {}
    for k, v in ind.items():
        if k in _NOT_INDICES or (not events and k.startswith("execute_")):
            continue
        a = np.asarray(v)
        if a.dtype.kind in "fiu" and a.ndim <= 1 and a.size > member:
            out[k] = float(a.reshape(-1)[member])
    return out


def zigzag_peaks(ind: dict, heading_deg: float, side: str = "starboard",
                 member: int = 0) -> list[tuple[float, float]]:
    """(time s, heading deg) of the zig-zag overshoot peaks 1-3 of one batch member.

    Overshoot k lies beyond +p, -p, +p ... of the switching heading p for a first execute to
    starboard (mirrored for port).
    """
    flat = flat_indices(ind, member)
    sgn = 1.0 if side == "starboard" else -1.0
    peaks = []
    for k in (1, 2, 3):
        os_k, t_k = flat.get(f"overshoot_{k}_deg"), flat.get(f"time_overshoot_{k}_s")
        if os_k is not None and t_k is not None and math.isfinite(os_k) and math.isfinite(t_k):
            peaks.append((t_k, sgn * (-1) ** (k - 1) * (heading_deg + os_k)))
    return peaks


# -- indices recorded while integrating ----------------------------------------------------
# A batch that keeps no trajectory (pmmkit.simulation.manoeuvres ... trajectory=False) gives these
# to pmmkit.simulation.integrate as its recorder. They keep only the samples the indices need (the
# two around each heading crossing, the three around each zig-zag peak, the track length so far) and
# hand them to the same interval cores as the indices of a stored trajectory, so both give the same
# numbers (tests/test_simulation_batches.py).
# integrator row (u, v, r, x, y, psi, delta) -> _FIELDS (an array: a list index is converted
# at every sample)
_ROW_TO_SAMPLE = np.array([3, 4, 5, 0, 1, 2])


class TurningRecorder:
    """:func:`turning_indices` of a batch while it is integrated (no trajectory kept).

    Parameters
    ----------
    side : ndarray (n_members,)
        +1 starboard, -1 port.
    psi_end_deg : float or ndarray (n_members,)
        See :func:`turning_indices`.
    U0 : ndarray (n_members,)
        Approach speeds, m/s.
    L : float
        Reference length, m.
    steady_tol : float
        See :func:`turning_indices`.
    """

    #: It reads nothing but the samples it is told: the compiled kernel may tell it a block
    #: of them after running it (:func:`pmmkit.simulation.integration.compiled_path`).
    replayable = True

    def __init__(self, side, psi_end_deg, U0, L, steady_tol: float = 0.01):
        self.side = np.asarray(side, dtype=float)
        n_members = self.side.size
        self.psi_end_deg, self.U0, self.L, self.steady_tol = psi_end_deg, U0, L, steady_tol
        self.targets = turning_targets(psi_end_deg, n_members)
        # tracked: those targets and 360 deg (its crossing is solved apart, as in
        # turning_indices)
        self.tracked = np.vstack([self.targets, np.full((1, n_members), 2 * math.pi)])
        T = self.tracked.shape[0]
        self.a = np.full((T, 6, n_members), np.nan)  # samples before and after each crossing
        self.b = np.full((T, 6, n_members), np.nan)
        self.t0 = np.full((T, n_members), np.nan)
        self.t1 = np.full((T, n_members), np.nan)
        # at the 10 deg crossing: length so far, U0, U1
        self.track = np.full((3, n_members), np.nan)

    def start(self, row):
        s = row[_ROW_TO_SAMPLE]
        self.first = {key: np.broadcast_to(s[j], self.tracked.shape)
                      for j, key in enumerate(_FIELDS)}
        self.first["t"] = np.zeros(self.tracked.shape)
        self.exact0 = self.side * s[_PSI] >= self.tracked
        self.found = self.exact0.copy()
        self.prev = s
        self.U = np.hypot(row[0], row[1])
        self.cum = np.zeros(s.shape[1])
        # the largest drift angle over the samples before the end heading (turning_indices)
        self.max_beta = np.full(s.shape[1], -np.inf)
        self._offer_drift(s, self.exact0[4])

    def _offer_drift(self, s, reached):
        take = ~self.found[4] & ~reached
        beta = self.side * drift_angle(s[_U], s[_V])
        self.max_beta = np.fmax(self.max_beta, np.where(take, beta, -np.inf))

    def step(self, j, t0, t1, row):
        s = row[_ROW_TO_SAMPLE]
        U = np.hypot(row[0], row[1])
        reach = self.side * s[_PSI] >= self.tracked
        self._offer_drift(s, reach[4])
        new = ~self.found & reach
        if new.any():
            ti, bi = np.nonzero(new)
            self.a[ti, :, bi] = self.prev[:, bi].T
            self.b[ti, :, bi] = s[:, bi].T
            self.t0[ti, bi], self.t1[ti, bi] = t0, t1
            self.found |= new
            at10 = new[0]
            if at10.any():
                self.track[:, at10] = self.cum[at10], self.U[at10], U[at10]
        # the track length as _track_length sums it: trapezoids, one after the other
        self.cum = self.cum + 0.5 * (U + self.U) * (t1 - t0)
        self.prev, self.U = s, U

    def _crossings(self, rows: slice) -> dict:
        """The crossings of the tracked targets ``rows``, as :func:`first_crossings` gives
        them."""
        targets, found, exact0 = self.tracked[rows], self.found[rows], self.exact0[rows]
        flat = np.flatnonzero(found & ~exact0)
        pairs = None
        if flat.size:
            t0, t1 = self.t0[rows].reshape(-1)[flat], self.t1[rows].reshape(-1)[flat]
            pairs = (flat, t0, t1 - t0,
                     self.a[rows].transpose(1, 0, 2).reshape(6, -1)[:, flat],
                     self.b[rows].transpose(1, 0, 2).reshape(6, -1)[:, flat])
        first = {key: val[rows] for key, val in self.first.items()}
        return _crossings_from(targets, self.side, exact0, first, pairs)

    def result(self) -> dict:
        """The indices of :func:`turning_indices` (dict of (n_members,) arrays)."""
        cross = self._crossings(slice(0, 5))
        t10 = cross["t"][0]
        distance = np.where(self.exact0[0], 0.0, np.nan)
        ok = self.found[0] & ~self.exact0[0]
        if ok.any():
            distance[ok] = _track_on_interval(*self.track[:, ok], self.t0[0, ok],
                                              self.t1[0, ok], t10[ok])
        out = _turning_from(cross, distance, self.U0, self.L, self.side, self.psi_end_deg,
                            self.steady_tol)
        _turning_extras(out, self._crossings(slice(5, 6))["t"][0], self.max_beta, self.U0,
                        self.L)
        return out


class ZigZagRecorder:
    """:func:`zigzag_indices` of a batch while it is integrated (no trajectory kept).

    Parameters
    ----------
    side : ndarray (n_members,)
        +1 / -1: side of the first execute.
    heading_deg : float or ndarray (n_members,)
        Switching heading, deg.
    L : float
        Reference length, m.
    records : dict
        The controller's records; ``records["execute_t"]`` (n_members, 5) is read as it fills.

    Notes
    -----
    Overshoot k is the largest sgn * psi over the samples from the one before execute k+1 to
    the one after execute k+2 (:func:`zigzag_indices`); the recorder keeps, per overshoot, the
    largest sample so far and its neighbours (heading, yaw rate, time), and whether each
    neighbouring interval lies in that window.
    """

    #: It reads the controller's records as they fill: the compiled kernel, telling it a
    #: block of samples after running it, fills them sample by sample as it tells them.
    replayable = True

    def __init__(self, side, heading_deg, L, records, U0=None):
        self.side = np.asarray(side, dtype=float)
        n_members = self.side.size
        self.U0 = U0
        self.p = np.radians(np.broadcast_to(np.asarray(heading_deg, dtype=float), (n_members,)))
        self.L = L
        self.records = records
        self.track = np.full((5, n_members), np.nan)  # at execute 2: length so far, U0, U1, t0, t1
        nan = np.full(n_members, np.nan)
        self.slots = {k: {"open": np.zeros(n_members, bool), "lo": np.zeros(n_members, int),
                          "best": np.full(n_members, -np.inf), "j": np.full(n_members, -1),
                          "left": np.full((3, n_members), np.nan),
                          "mid": np.full((3, n_members), np.nan),
                          "right": np.full((3, n_members), np.nan),
                          "has_right": np.zeros(n_members, bool),
                          "right_in": np.zeros(n_members, bool), "t_best": nan.copy()}
                      for k in (1, 2, 3)}

    def start(self, row):
        n_members = self.side.size
        self.prev2 = np.full((3, n_members), np.nan)  # psi, r, t of the sample before the previous
        self.prev = np.stack([row[5], row[2], np.zeros(n_members)])
        self.U = np.hypot(row[0], row[1])
        if self.U0 is None:  # the approach speed: the first sample's (u = U0, v = 0)
            self.U0 = self.U.copy()
        self.cum = np.zeros(n_members)
        # per swing: the largest |beta| and |r| L/U so far (zigzag_indices)
        self.maxima = {k: (np.full(n_members, -np.inf), np.full(n_members, -np.inf))
                       for k in (1, 2, 3)}

    def step(self, j, t0, t1, row):
        n_members = self.side.size
        cur = np.stack([row[5], row[2], np.full(n_members, t1)])
        U = np.hypot(row[0], row[1])
        ex = self.records["execute_t"]
        beta = np.abs(drift_angle(row[0], row[1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            rp = np.abs(row[2]) * self.L / U
        for k in (1, 2, 3):
            t_a = ex[:, k]
            t_b = ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
            # a sample of swing k: at or after execute k+1 and not after execute k+2 (which,
            # when it falls in this step, is known by now and lies before t1)
            take = (t1 >= t_a) & ~(t1 > t_b)
            if not take.any():  # fmax with -inf everywhere: the maxima as they are
                continue
            mb, mr = self.maxima[k]
            self.maxima[k] = (np.fmax(mb, np.where(take, beta, -np.inf)),
                              np.fmax(mr, np.where(take, rp, -np.inf)))
        got = np.isnan(self.track[0]) & np.isfinite(ex[:, 1])
        if got.any():
            self.track[:, got] = (self.cum[got], self.U[got], U[got], np.full(got.sum(), t0),
                                  np.full(got.sum(), t1))
        for k, slot in self.slots.items():
            t_a = ex[:, k]
            t_b = ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
            sgn = self.side * (1 if k % 2 == 1 else -1)
            opening = ~slot["open"] & np.isfinite(t_a)
            if opening.any():
                # window start: the sample before the first one at or after execute k+1
                first = np.where(t_a > t0, j, j - 1)
                slot["lo"][opening] = np.maximum(first - 1, 0)[opening]
                slot["open"] |= opening
                # the samples already passed that lie in the window (execute k+2 is later)
                for i, sample, before in ((j - 2, self.prev2, None),
                                          (j - 1, self.prev, self.prev2)):
                    take = opening & (slot["lo"] <= i)
                    self._offer(slot, take, i, sample, before, sgn, t_b, -np.inf)
            self._offer(slot, slot["open"], j, cur, self.prev, sgn, t_b, t0)
        self.cum = self.cum + 0.5 * (U + self.U) * (t1 - t0)
        self.prev2, self.prev, self.U = self.prev, cur, U

    def _offer(self, slot, take, i, sample, before, sgn, t_b, t_prev):
        """Sample i (psi, r, t rows; ``before``: sample i-1) for the members ``take`` of one
        overshoot window; ``t_prev`` is the time of sample i-1."""
        if not take.any():
            return
        # in the window up to the first sample after execute k+2: i <= hi <=> t_{i-1} <= t_b
        inside = take & (np.isnan(t_b) | (t_prev <= t_b))
        is_right = take & (slot["j"] == i - 1) & ~slot["has_right"]
        if is_right.any():
            slot["right"][:, is_right] = sample[:, is_right]
            slot["has_right"] |= is_right
            slot["right_in"] |= is_right & inside
        s = sgn * sample[0]
        better = inside & (s > slot["best"])
        if better.any():
            slot["best"][better] = s[better]
            slot["j"][better] = i
            slot["mid"][:, better] = sample[:, better]
            slot["left"][:, better] = (before[:, better] if before is not None
                                       else np.nan)
            slot["has_right"][better] = False
            slot["right_in"][better] = False

    def result(self) -> dict:
        """The indices of :func:`zigzag_indices` (dict of (n_members,) arrays)."""
        ex = self.records["execute_t"]
        n_members = ex.shape[0]
        peaks = {}
        for k, slot in self.slots.items():
            sgn = self.side * (1 if k % 2 == 1 else -1)
            t_b = ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
            ok = np.isfinite(ex[:, k]) & np.isfinite(t_b)
            best, tpk = np.full(n_members, np.nan), np.full(n_members, np.nan)
            if ok.any():
                g = sgn[ok]
                left, mid, right = (slot[n][:, ok] for n in ("left", "mid", "right"))
                intervals = []
                for valid, a, b in ((slot["j"][ok] - 1 >= slot["lo"][ok], left, mid),
                                    (slot["has_right"][ok] & slot["right_in"][ok], mid, right)):
                    intervals.append((valid, a[2], b[2] - a[2], g * a[0], g * b[0], g * a[1],
                                      g * b[1]))
                best[ok], tpk[ok] = _refine_peak(slot["best"][ok], mid[2], intervals)
            peaks[k] = (best, tpk)
        distance = np.full(n_members, np.nan)
        ok = np.isfinite(self.track[0])
        if ok.any():
            distance[ok] = _track_on_interval(*self.track[:3, ok], self.track[3, ok],
                                              self.track[4, ok], ex[ok, 1])
        out = _zigzag_from(ex, peaks, distance, self.p, self.L)
        maxima = {}
        for k in (1, 2, 3):
            t_b = ex[:, k + 1] if k + 1 < ex.shape[1] else np.full(n_members, np.nan)
            maxima[k] = self.maxima[k] + (np.isfinite(ex[:, k]) & np.isfinite(t_b),)
        _zigzag_extras(out, maxima, self.U0, self.L)
        return out


def turning_drift(traj):
    """Drift of a turning circle over its last complete turn.

    With periodic loads (period: one turn relative to the waves) the steady turn repeats itself
    shifted by a drift D each turn, p(psi + 360 deg) = p(psi) + D; D is read between the last
    two multiples of 360 deg of heading change, positions interpolated to the exact heading
    (:func:`heading_crossing`). A turn in the mean wave loads of
    :mod:`pmmkit.models.wave_loads` drifts so.

    Returns
    -------
    dict of ndarray (n_members,)
        ``drift_per_turn_m`` (m), ``drift_direction_deg`` (earth axes, from x toward y: 180 =
        against the original course), ``drift_speed_m_s`` (drift per turn / turn period, m/s)
        and ``turn_period_s``. NaN for runs with fewer than two complete turns.
    """
    side = np.asarray(traj.events.get("side", np.ones(traj.batch_size)), dtype=float)
    turns = np.floor(np.nanmax(side[:, None] * traj.psi, axis=1) / (2 * math.pi) + 1e-12)
    ok = turns >= 2
    last = np.where(ok, turns, 2.0) * 2 * math.pi
    a = heading_crossing(traj, last - 2 * math.pi, side)
    b = heading_crossing(traj, last, side)
    dx, dy, dt = b["x"] - a["x"], b["y"] - a["y"], b["t"] - a["t"]
    nan = np.where(ok, 1.0, np.nan)
    return {"drift_per_turn_m": np.hypot(dx, dy) * nan,
            "drift_direction_deg": np.mod(np.degrees(np.arctan2(dy, dx)), 360.0) * nan,
            "drift_speed_m_s": np.hypot(dx, dy) / dt * nan, "turn_period_s": dt * nan}
