"""Standard manoeuvres: turning circle, zig-zag, PID course keeping, rudder schedule.

Each manoeuvre is a :class:`~pmmkit.simulation.Controller` that orders the rudder, plus a function
that runs it for a batch of ships and returns the trajectory and its indices
(:mod:`pmmkit.simulation.indices`). Arguments named ``rudder_deg``, ``heading_deg``, ``side``,
``U0`` may be arrays of the batch length (sweeps), and the model may hold a batch of parameter sets
(Monte Carlo): every run of the batch advances together.

Conventions (``docs/conventions.md``): the manoeuvre starts at t = 0 (rudder execute) from a steady
straight approach at U0; delta > 0 and psi > 0 are to starboard; angles in the API are degrees.
"""

from __future__ import annotations

import math

import numpy as np

from pmmkit.errors import InputError
from pmmkit.models.base import ManoeuvringModel
from pmmkit.simulation._renamed import renamed_keyword
from pmmkit.simulation.indices import (TurningRecorder, ZigZagRecorder, course_keeping_indices,
                                       pull_out_indices, turning_indices, zigzag_indices)
from pmmkit.simulation.integration import (DEFAULT_STEP_PRIME, Controller, Rudder, Trajectory,
                                           integrate, kernel_choice)

__all__ = ["TurningController", "ZigZagController", "AutopilotController", "ScheduleController",
           "PullOutController", "MovesController", "turning_circle", "zigzag", "course_keeping",
           "rudder_schedule", "rudder_moves_run", "pull_out", "simulate_batch", "standard_batch",
           "side_sign"]


_FIRST = 0  # member 0 of a batch of one


@renamed_keyword("B", "n_members")
def side_sign(side, n_members: int | None = None) -> np.ndarray:
    """+1 for starboard, -1 for port (strings or +-1 numbers, scalar or per member)."""
    def one(s):
        if isinstance(s, str):
            k = s.strip().lower()
            if k in ("starboard", "stbd", "sb", "s", "+"):
                return 1.0
            if k in ("port", "p", "-"):
                return -1.0
            raise InputError(f"side must be 'starboard' or 'port', got {s!r}")
        if s in (1, -1):
            return float(s)
        raise InputError(f"side must be 'starboard' or 'port', got {s!r}")
    arr = np.atleast_1d(np.asarray(side, dtype=object))
    out = np.array([one(s) for s in arr], dtype=float)
    if n_members is not None:
        out = np.broadcast_to(out, (n_members,)).copy()
    return out


def _per_member(value, n_members: int, what: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim and a.size not in (1, n_members):
        raise InputError(f"{what} has {a.size} values for a batch of {n_members}")
    return np.broadcast_to(a.reshape(-1) if a.ndim else a, (n_members,)).copy()


class TurningController(Controller):
    """Rudder to ``side * delta`` at t = 0 and held; finished at a heading change ``psi_end``."""

    kernel_law = "turning"

    def __init__(self, delta, side, psi_end):
        self.delta = delta
        self.side = side
        self.psi_end = psi_end

    def initial(self, rudder: Rudder, y0):
        rudder.command(0.0, self.side * self.delta)

    def finished(self, t, y, idx=None):
        side = self.side if idx is None else self.side[idx]
        end = self.psi_end if np.ndim(self.psi_end) == 0 or idx is None else self.psi_end[idx]
        return side * y[5] >= end

    def finished_one(self, t, state):
        end = self.psi_end if np.ndim(self.psi_end) == 0 else self.psi_end[0]
        return float(self.side[0]) * state[5] >= float(end)


class ZigZagController(Controller):
    """Zig-zag d/p: rudder to ``side * d``; reversed each time the heading reaches ``+-p`` in the
    direction of the current order (``docs/conventions.md``). Records the execute times."""

    has_events = True
    kernel_law = "zigzag"

    def __init__(self, delta, psi_switch, side, n_execute=5, psi_end=None):
        self.delta = delta
        self.p = psi_switch
        self.side = side
        # per member: executes of the manoeuvre (1: a turning circle, never reversed) and the
        # heading change that ends it (turning circles in a batch of zig-zags)
        self.n_execute = n_execute
        self.psi_end = psi_end
        n_members = side.size
        self.sense = side.copy()  # sign of the current order
        self.count = np.zeros(n_members, dtype=int)
        width = int(np.max(n_execute))
        self.records = {"execute_t": np.full((n_members, width), np.nan),
                        "execute_psi": np.full((n_members, width), np.nan)}

    def initial(self, rudder, y0):
        rudder.command(0.0, self.side * self.delta)
        self.records["execute_t"][:, 0] = 0.0
        self.records["execute_psi"][:, 0] = y0[5]
        self.count[:] = 1

    def _of(self, a, idx):
        return a if np.ndim(a) == 0 or idx is None else a[idx]

    def event(self, y, idx):
        sense = self.sense if idx is None else self.sense[idx]
        g = sense * y[5] - self._of(self.p, idx)
        # No more reversals once the manoeuvre has all its executes.
        cnt = self.count if idx is None else self.count[idx]
        return np.where(cnt < self._of(self.n_execute, idx), g, -1.0)

    def on_event(self, idx, t, y, rudder):
        self.sense[idx] = -self.sense[idx]
        d = self.delta if np.ndim(self.delta) == 0 else self.delta[idx]
        rudder.command(t, self.sense[idx] * d, idx)
        k = self.count[idx]
        self.records["execute_t"][idx, k] = t
        self.records["execute_psi"][idx, k] = y[5]
        self.count[idx] = k + 1

    def finished(self, t, y, idx=None):
        cnt = self.count if idx is None else self.count[idx]
        done = cnt >= self._of(self.n_execute, idx)
        if self.psi_end is not None:
            side = self.side if idx is None else self.side[idx]
            done &= side * y[5] >= self._of(self.psi_end, idx)
        return done

    def event_one(self, state):
        if self.count[0] >= self._of(self.n_execute, _FIRST):
            return -1.0
        return float(self.sense[0]) * state[5] - float(self._of(self.p, _FIRST))

    def finished_one(self, t, state):
        if self.psi_end is not None:
            return bool(self.finished(t, np.array(state).reshape(6, 1))[0])
        return bool(self.count[0] >= self._of(self.n_execute, _FIRST))


class PullOutController(Controller):
    """Pull-out: rudder to ``side * delta``; at the heading change ``psi_release`` the rudder is
    ordered back to zero; the run lasts ``t_after`` s more. Records the release time."""

    has_events = True
    kernel_law = "pull-out"

    def __init__(self, delta, side, psi_release, t_after):
        self.delta, self.side = delta, side
        self.psi_release, self.t_after = psi_release, t_after
        self.released = np.zeros(side.size, dtype=bool)
        self.records = {"release_t": np.full(side.size, np.nan)}

    def initial(self, rudder, y0):
        rudder.command(0.0, self.side * self.delta)

    def event(self, y, idx):
        side = self.side if idx is None else self.side[idx]
        rel = self.released if idx is None else self.released[idx]
        return np.where(rel, -1.0, side * y[5] - self.psi_release)

    def on_event(self, idx, t, y, rudder):
        rudder.command(t, np.zeros(idx.size), idx)
        self.released[idx] = True
        self.records["release_t"][idx] = t

    def finished(self, t, y, idx=None):
        tr = self.records["release_t"] if idx is None else self.records["release_t"][idx]
        return np.isfinite(tr) & (t >= tr + self.t_after)


class AutopilotController(Controller):
    """Discrete PID heading autopilot, delta = Kp e + Ki sum(e dt) - Kd r, e = psi_c - psi.

    The order is computed from the state every ``period`` s (zero-order hold, as a digital
    autopilot), saturated at the rudder limit; the rudder follows at its rate.
    """

    has_times = True
    open_ended = True

    def __init__(self, psi_c, kp, ki, kd, period, limit):
        self.psi_c, self.kp, self.ki, self.kd = psi_c, kp, ki, kd
        self.period = period
        self.limit = limit
        self.integral = np.zeros(np.size(psi_c))
        self.t_last = np.zeros(np.size(psi_c))
        self.records = {}

    def _order(self, idx, y):
        e = self.psi_c[idx] - y[5]
        self.integral[idx] += e * self.period
        d = self.kp[idx] * e + self.ki[idx] * self.integral[idx] - self.kd[idx] * y[2]
        lim = self.limit[idx]
        return np.clip(d, -lim, lim)

    def initial(self, rudder, y0):
        e = self.psi_c - y0[5]
        d = self.kp * e - self.kd * y0[2]
        rudder.command(0.0, np.clip(d, -self.limit, self.limit))

    def next_time(self, t, idx):
        k = np.floor(np.asarray(t) / self.period + 1e-9) + 1
        return k * self.period

    def on_time(self, idx, t, y, rudder):
        rudder.command(t, self._order(idx, y), idx)


class ScheduleController(Controller):
    """User rudder orders at given times (held until the next one; the rudder follows at its
    rate). ``times`` (n,) s ascending, ``orders`` (n,) rad, the same for every member."""

    has_times = True
    open_ended = True

    def __init__(self, times, orders):
        self.times = np.asarray(times, dtype=float)
        self.orders = np.asarray(orders, dtype=float)

    def initial(self, rudder, y0):
        first = self.orders[0] if self.times[0] <= 0 else 0.0
        rudder.command(0.0, np.full(y0.shape[1], first))

    def next_time(self, t, idx):
        k = np.searchsorted(self.times, np.asarray(t) * (1 + 1e-12) + 1e-12, side="right")
        return np.where(k < self.times.size, self.times[np.minimum(k, self.times.size - 1)],
                        np.inf)

    def on_time(self, idx, t, y, rudder):
        k = np.searchsorted(self.times, t * (1 - 1e-12) - 1e-12, side="left")
        k = np.minimum(k, self.times.size - 1)
        rudder.command(t, self.orders[k], idx)


class MovesController(Controller):
    """Rudder movements of each member: from a held angle to the next, each at its own rate.

    Member i starts with the rudder at ``start[i]``; at ``times[i, k]`` it is ordered to
    ``orders[i, k]`` and moves there at ``rates[i, k]``, then holds it until the next
    movement. The rows are padded with ``inf`` times (no more movements). This is how a
    measured rudder record reduced to its movements (:func:`pmmkit.trials.record.rudder_moves`:
    held angles and the ramps between them) is run again on a model, every member with its
    own record, so that the trials of one kind advance as one batch.

    Parameters
    ----------
    times : ndarray (n_members, k)
        When each movement begins, s (ascending per row, >= 0; ``inf`` pads).
    orders : ndarray (n_members, k)
        The angle each movement goes to, rad.
    rates : ndarray (n_members, k)
        The rate of each movement, rad/s (> 0).
    start : ndarray (n_members,)
        The rudder angle before the first movement, rad.
    """

    has_times = True
    open_ended = True

    def __init__(self, times, orders, rates, start):
        self.times = np.atleast_2d(np.asarray(times, dtype=float))
        self.orders = np.atleast_2d(np.asarray(orders, dtype=float))
        self.rates = np.atleast_2d(np.asarray(rates, dtype=float))
        self.start = np.asarray(start, dtype=float).reshape(-1)
        self.records = {}

    def _order(self, rudder, t, idx, k) -> None:
        rudder.command(t, self.orders[idx, k], idx)
        # the rate of this movement (set after the order: the angle the rudder had when it
        # was given is that of the movement before, at its own rate)
        rudder.rate[idx] = self.rates[idx, k]

    def initial(self, rudder, y0):
        rudder.start[:] = self.start
        rudder.order[:] = self.start
        rudder.t_order[:] = 0.0
        now = np.flatnonzero(self.times[:, 0] <= 0.0)
        if now.size:
            self._order(rudder, 0.0, now, np.zeros(now.size, dtype=int))

    def next_time(self, t, idx):
        t = np.broadcast_to(np.asarray(t, dtype=float), np.shape(idx))
        later = self.times[idx] > (t * (1 + 1e-12) + 1e-12)[:, None]
        k = np.argmax(later, axis=1)
        rows = np.arange(k.size)
        return np.where(later[rows, k], self.times[idx, k], np.inf)

    def on_time(self, idx, t, y, rudder):
        t = np.broadcast_to(np.asarray(t, dtype=float), np.shape(idx))
        # the movement due now: the last one whose time has come
        due = self.times[idx] <= (t * (1 + 1e-12) + 1e-12)[:, None]
        k = np.maximum(due.sum(axis=1) - 1, 0)
        self._order(rudder, t, idx, k)


# -- runs -------------------------------------------------------------------------------------
def _setup(model: ManoeuvringModel, U0, *per_member):
    """Approach speeds (n_members,) and the batch size implied by the model and the per-run
    inputs."""
    U0 = model.operation.U0 if U0 is None else U0
    model.check_speed(U0)
    n_members = model.batch_of(np.asarray(U0) if np.ndim(U0) else U0)
    for a in per_member:
        n = np.size(np.asarray(a, dtype=object))
        if n > 1 and n_members > 1 and n != n_members:
            raise InputError(f"batch inputs of different lengths ({n} and {n_members})")
        n_members = max(n_members, n)
    return np.broadcast_to(np.asarray(U0, dtype=float), (n_members,)).copy(), n_members


def _check_terms(model: ManoeuvringModel, what: str):
    missing = []
    if hasattr(model, "missing"):
        missing = model.missing(model.required)
    if missing:
        raise InputError(f"model {model.name!r} lacks {', '.join(missing)}, which a {what} "
                         "needs (rudder and hull terms); combine the derivatives with a base "
                         "model (--base) that supplies them")


def _finish(traj: Trajectory, ind: dict) -> dict:
    """Indices of runs that blew up are NaN; ``diverged`` and ``t_diverged_s`` say which/when."""
    bad = traj.diverged if traj.diverged is not None else np.zeros(traj.batch_size, bool)
    if bad.any():
        for k, v in ind.items():
            v = np.asarray(v, dtype=float)
            v[bad] = np.nan
            ind[k] = v
    ind["diverged"] = bad.copy()
    ind["t_diverged_s"] = (traj.t_diverged.copy() if traj.t_diverged is not None
                           else np.full(traj.batch_size, np.nan))
    return ind


def turning_circle(model: ManoeuvringModel, rudder_deg=35.0, side="starboard", U0=None,
                   rudder_rate_deg_s=None, psi_end_deg=540.0, dt=None,
                   method: str = "rk4", t_max=None, on_divergence: str = "raise",
                   trajectory: bool = True, kernel: str | None = None):
    """Turning-circle manoeuvre for a batch.

    Parameters
    ----------
    model : ManoeuvringModel
    rudder_deg : float or array
        Rudder angle magnitude, deg (<= the ship's limit).
    side : {"starboard", "port"} or array of them
        Turning side.
    U0 : float or array, optional
        Approach speed, m/s (default: the model's).
    rudder_rate_deg_s : float or array, optional
        Rudder rate, deg/s (default: the model's).
    psi_end_deg : float or array
        Heading change at which the run ends and steady values are taken, deg (>= 360); when
        the turn has not settled there a :class:`~pmmkit.errors.PmmkitWarning` says so (a
        larger value lets it settle).
    dt : float, optional
        RK4 step, s (default ``DEFAULT_STEP_PRIME`` L/U0).
    method, t_max, on_divergence
        See :func:`pmmkit.simulation.integrate`; ``t_max`` defaults to 400 L/U0.
    trajectory : bool
        Keep the trajectory (default). False records the indices while the batch is
        integrated (:class:`pmmkit.simulation.indices.TurningRecorder`, the same numbers) and
        returns the last sample only: a few hundred bytes per run instead of ~9 kB.
    kernel : {"auto", "numpy", "numba"}, optional
        Where the batch is integrated (see :func:`pmmkit.simulation.integrate`).

    Returns
    -------
    (Trajectory, dict)
        The trajectory and the turning indices (arrays of the batch length,
        :func:`pmmkit.simulation.indices.turning_indices`).
    """
    _check_terms(model, "turning circle")
    model.check_rudder(rudder_deg)
    if np.any(np.asarray(psi_end_deg) < 360):
        raise InputError(f"psi_end_deg must be at least 360 deg, got "
                         f"{float(np.min(psi_end_deg)):g}")
    U0, n_members = _setup(model, U0, rudder_deg, side,
                           rudder_rate_deg_s if rudder_rate_deg_s is not None else 0)
    delta = np.radians(_per_member(rudder_deg, n_members, "rudder_deg"))
    if np.any(delta <= 0):
        raise InputError("turning-circle rudder angle must be positive (give the side with "
                         "side='port' / --side port)")
    sgn = side_sign(side, n_members)
    if np.ndim(psi_end_deg):
        psi_end_deg = _per_member(psi_end_deg, n_members, "psi_end_deg")
    ctrl = TurningController(delta, sgn, np.radians(psi_end_deg))
    t_max = 400 * model.ship.L / float(np.min(U0)) if t_max is None else t_max
    rate = None if rudder_rate_deg_s is None else np.radians(rudder_rate_deg_s)
    rec = None if trajectory else TurningRecorder(sgn, psi_end_deg, U0, model.ship.L)
    traj = integrate(model, ctrl, U0=U0, t_max=t_max, dt=dt, method=method, rudder_rate=rate,
                     on_divergence=on_divergence, recorder=rec, keep=trajectory, kernel=kernel)
    traj.events["side"] = sgn
    traj.events["rudder"] = delta
    ind = (turning_indices(traj, psi_end_deg=psi_end_deg, side=sgn) if rec is None
           else rec.result())
    return traj, _finish(traj, ind)


def zigzag(model: ManoeuvringModel, rudder_deg=10.0, heading_deg=None, side="starboard",
           U0=None, rudder_rate_deg_s=None, dt=None, method: str = "rk4", t_max=None,
           on_divergence: str = "raise", trajectory: bool = True, kernel: str | None = None):
    """Zig-zag d/p manoeuvre (``rudder_deg`` / ``heading_deg``, first execute to ``side``).

    Runs to the fifth execute so that three overshoots are measured. Returns
    ``(Trajectory, dict)`` with the zig-zag indices
    (:func:`pmmkit.simulation.indices.zigzag_indices`). ``trajectory=False`` records them while
    integrating and keeps the last sample only (:class:`pmmkit.simulation.indices.ZigZagRecorder`,
    see :func:`turning_circle`); ``kernel``: see :func:`pmmkit.simulation.integrate`.
    """
    _check_terms(model, "zig-zag")
    model.check_rudder(rudder_deg)
    heading_deg = rudder_deg if heading_deg is None else heading_deg
    U0, n_members = _setup(model, U0, rudder_deg, heading_deg, side,
                   rudder_rate_deg_s if rudder_rate_deg_s is not None else 0)
    delta = np.radians(_per_member(rudder_deg, n_members, "rudder_deg"))
    p = np.radians(_per_member(heading_deg, n_members, "heading_deg"))
    if np.any(delta <= 0) or np.any(p <= 0):
        raise InputError("zig-zag rudder and heading angles must be positive (the first side "
                         "is given with side='port' / --side port)")
    sgn = side_sign(side, n_members)
    ctrl = ZigZagController(delta, p, sgn)
    t_max = 400 * model.ship.L / float(np.min(U0)) if t_max is None else t_max
    rate = None if rudder_rate_deg_s is None else np.radians(rudder_rate_deg_s)
    rec = None if trajectory else ZigZagRecorder(sgn, np.degrees(p), model.ship.L, ctrl.records,
                                                 U0=U0)
    traj = integrate(model, ctrl, U0=U0, t_max=t_max, dt=dt, method=method, rudder_rate=rate,
                     on_divergence=on_divergence, recorder=rec, keep=trajectory, kernel=kernel)
    traj.events["side"] = sgn
    ind = (zigzag_indices(traj, heading_deg=np.degrees(p), side=sgn) if rec is None
           else rec.result())
    return traj, _finish(traj, ind)


def course_keeping(model: ManoeuvringModel, heading_order_deg=10.0, kp=1.0, ki=0.0, kd=0.0,
                   duration=None, period=None, U0=None, rudder_rate_deg_s=None, dt=None,
                   method: str = "rk4", on_divergence: str = "raise"):
    """Course change / keeping with the PID autopilot of seeds 003/004 from a straight approach.

    ``delta = Kp (psi_c - psi) + Ki sum((psi_c - psi) dt) - Kd r`` with the gains in rad/rad,
    1/s and s (Kp = 1: one degree of rudder per degree of heading error), saturated at the
    rudder limit and sampled every ``period`` s (default 0.05 L/U0).

    Returns ``(Trajectory, dict)`` with the course-keeping indices
    (:func:`pmmkit.simulation.indices.course_keeping_indices`).
    """
    _check_terms(model, "course-keeping run")
    U0, n_members = _setup(model, U0, heading_order_deg, kp, ki, kd)
    L = model.ship.L
    duration = 60 * L / float(np.min(U0)) if duration is None else duration
    period = 0.05 * L / float(np.min(U0)) if period is None else period
    if not period > 0 or not duration > 0:
        raise InputError("autopilot period and duration must be positive (s)")
    psi_c = np.radians(_per_member(heading_order_deg, n_members, "heading_order_deg"))
    gains = [_per_member(g, n_members, name) for g, name in ((kp, "kp"), (ki, "ki"), (kd, "kd"))]
    ctrl = AutopilotController(psi_c, *gains, period=period,
                               limit=np.full(n_members, model.operation.rudder_limit))
    rate = None if rudder_rate_deg_s is None else np.radians(rudder_rate_deg_s)
    traj = integrate(model, ctrl, U0=U0, t_max=duration, dt=dt, method=method, rudder_rate=rate,
                     on_divergence=on_divergence)
    traj.events["psi_c"] = psi_c
    return traj, _finish(traj, course_keeping_indices(traj, psi_c))


def rudder_schedule(model: ManoeuvringModel, times, orders_deg, duration=None, U0=None,
                    rudder_rate_deg_s=None, dt=None, method: str = "rk4",
                    on_divergence: str = "raise") -> Trajectory:
    """Run a user rudder schedule: orders ``orders_deg`` (deg) given at ``times`` (s), each held
    until the next; the rudder follows at its rate. Returns the Trajectory."""
    times = np.asarray(times, dtype=float)
    orders = np.asarray(orders_deg, dtype=float)
    if times.ndim != 1 or times.shape != orders.shape or times.size == 0:
        raise InputError("a rudder schedule needs equal-length lists of times (s) and orders (deg)")
    if np.any(np.diff(times) <= 0) or times[0] < 0:
        raise InputError("rudder schedule times must start at >= 0 s and increase")
    model.check_rudder(orders, "rudder order")
    U0, n_members = _setup(model, U0)
    if duration is None:
        duration = float(times[-1]) + 20 * model.ship.L / float(np.min(U0))
    ctrl = ScheduleController(times, np.radians(orders))
    rate = None if rudder_rate_deg_s is None else np.radians(rudder_rate_deg_s)
    return integrate(model, ctrl, U0=U0, t_max=duration, dt=dt, method=method,
                     rudder_rate=rate, on_divergence=on_divergence)


def rudder_moves_run(model: ManoeuvringModel, times, orders_deg, rates_deg_s, start_deg=0.0,
                     U0=None, t_max=None, dt=None, method: str = "rk4",
                     on_divergence: str = "raise") -> Trajectory:
    """Run rudder movements on a batch: each member its own movements (:class:`MovesController`).

    Parameters
    ----------
    model : ManoeuvringModel
        One parameter set, or a batch of ``n_members`` sets.
    times : array (n_members, k) or (k,)
        When each movement begins, s from t = 0 (ascending, >= 0; pad a row with ``inf`` or
        NaN).
    orders_deg : array like ``times``
        The angle each movement goes to, deg (within the rudder limit).
    rates_deg_s : array like ``times``
        The rate of each movement, deg/s (> 0; NaN: the model's rudder rate).
    start_deg : float or array (n_members,)
        The rudder angle from t = 0 until the first movement, deg.
    U0 : float or array (n_members,), optional
        Approach speeds, m/s (default: the model's); the run starts from a steady straight
        approach at U0 with the rudder at ``start_deg``.
    t_max : float, optional
        Length of the run, s (default: the last movement plus 20 L/U0).
    dt, method, on_divergence
        See :func:`pmmkit.simulation.integrate`.

    Returns
    -------
    Trajectory
    """
    times = np.atleast_2d(np.asarray(times, dtype=float))
    orders = np.atleast_2d(np.asarray(orders_deg, dtype=float))
    rates = np.atleast_2d(np.asarray(rates_deg_s, dtype=float))
    if not times.shape == orders.shape == rates.shape or times.shape[1] == 0:
        raise InputError("rudder movements need arrays of times (s), orders (deg) and rates "
                         "(deg/s) of one shape")
    pad = ~np.isfinite(times)
    times = np.where(pad, np.inf, times)
    if np.any(times < 0) or np.any(np.diff(times, axis=1) <= 0):
        raise InputError("rudder movement times must start at >= 0 s and increase")
    orders = np.where(pad, 0.0, orders)
    start = np.asarray(start_deg, dtype=float)
    model.check_rudder(np.concatenate([orders[~pad], start.reshape(-1)]), "rudder order")
    rates = np.where(np.isfinite(rates), rates, math.degrees(model.operation.rudder_rate))
    rates = np.where(pad, 1.0, rates)
    if np.any(rates <= 0):
        raise InputError("rudder rates must be positive (deg/s)")
    U0, n_members = _setup(model, U0, times[:, 0])
    times, orders, rates = (np.broadcast_to(a, (n_members, a.shape[1])) for a in
                            (times, orders, rates))
    start = np.broadcast_to(start.reshape(-1) if start.ndim else start, (n_members,))
    if t_max is None:
        last = float(np.max(np.where(np.isfinite(times), times, 0.0)))
        t_max = last + 20 * model.ship.L / float(np.min(U0))
    ctrl = MovesController(times, np.radians(orders), np.radians(rates), np.radians(start))
    traj = integrate(model, ctrl, U0=U0, t_max=t_max, dt=dt, method=method,
                     on_divergence=on_divergence)
    return traj


def pull_out(model: ManoeuvringModel, rudder_deg=20.0, side="starboard", release_deg=360.0,
             after_L=60.0, U0=None, dt=None, method: str = "rk4", on_divergence: str = "raise",
             kernel: str | None = None):
    """Pull-out manoeuvre: a turn with ``rudder_deg`` until the heading has changed by
    ``release_deg``, then rudder to zero for ``after_L`` ship lengths' time (L/U0 units).

    Returns ``(Trajectory, dict)`` with ``r_prime_release`` and ``residual_r_prime`` (|r| L/U
    at the release and at the end: a directionally stable ship returns to zero, an unstable one
    keeps a residual turn) and ``release_t_s``; ``kernel``: see
    :func:`pmmkit.simulation.integrate`.
    """
    _check_terms(model, "pull-out")
    model.check_rudder(rudder_deg)
    U0, n_members = _setup(model, U0, rudder_deg, side)
    delta = np.radians(_per_member(rudder_deg, n_members, "rudder_deg"))
    sgn = side_sign(side, n_members)
    L = model.ship.L
    t_after = after_L * L / float(np.min(U0))
    ctrl = PullOutController(delta, sgn, math.radians(release_deg), t_after)
    traj = integrate(model, ctrl, U0=U0, t_max=400 * L / float(np.min(U0)) + t_after, dt=dt,
                     method=method, on_divergence=on_divergence, kernel=kernel)
    traj.events["side"] = sgn
    return traj, _finish(traj, pull_out_indices(traj))


def standard_batch(model: ManoeuvringModel, runs, U0=None, dt=None,
                   on_divergence: str = "flag", kernel: str | None = None):
    """Turning circles and zig-zags of a batch, all integrated together.

    Parameters
    ----------
    model : ManoeuvringModel
        One parameter set for all runs, or a batch of ``len(runs)`` sets
        (:func:`pmmkit.simulation.chunks.stack_models` makes one of several models).
    runs : sequence of mapping
        One per member: ``kind`` ("turning" or "zigzag"), ``rudder`` (deg), ``heading`` (deg,
        zig-zags; default the rudder angle), ``side``, ``psi_end`` (deg, turns; default 540).
    U0 : float or array, optional
        Approach speeds, m/s (default: the model's).
    dt : float, optional
        RK4 step, s (default ``DEFAULT_STEP_PRIME`` L / smallest U0).
    on_divergence : {"flag", "raise"}
    kernel : {"auto", "numpy", "numba"}, optional
        Where the batch is integrated (see :func:`pmmkit.simulation.integrate`).

    Returns
    -------
    (Trajectory, list of dict)
        The batch's trajectory (``traj.member(i)``: run i) and per run its indices (those of
        :func:`turning_circle` or :func:`zigzag`, arrays of length 1).

    Notes
    -----
    A turning circle is a zig-zag that is never reversed (one execute) and ends at its
    heading change, so one :class:`ZigZagController` drives both kinds and every run of a study
    advances in the same vectorised steps.
    """
    runs = list(runs)
    n_members = len(runs)
    _check_terms(model, "turning circle")
    kinds = np.array([r["kind"] for r in runs])
    if not np.isin(kinds, ("turning", "zigzag")).all():
        raise InputError("standard_batch runs turning circles and zig-zags only")
    turn = kinds == "turning"
    rud = np.array([float(r["rudder"]) for r in runs])
    model.check_rudder(rud)
    if np.any(rud <= 0):
        raise InputError("rudder angles must be positive (the side is given by side=)")
    head = np.array([float(r.get("heading") or r["rudder"]) for r in runs])
    psi_end = np.array([float(r.get("psi_end", 540.0)) for r in runs])
    if np.any(psi_end[turn] < 360):
        raise InputError("psi_end of a turning circle must be at least 360 deg")
    sgn = side_sign([r.get("side", "starboard") for r in runs], n_members)
    U0, n_members = _setup(model, np.full(n_members, model.operation.U0) if U0 is None else U0, rud)
    ctrl = ZigZagController(np.radians(rud), np.where(turn, np.inf, np.radians(head)), sgn,
                            n_execute=np.where(turn, 1, 5),
                            psi_end=np.where(turn, np.radians(psi_end), -np.inf))
    t_max = 400 * model.ship.L / float(np.min(U0))
    traj = integrate(model, ctrl, U0=U0, t_max=t_max, dt=dt, on_divergence=on_divergence,
                     kernel=kernel)
    traj.events["side"] = sgn
    out = [None] * n_members
    for is_turn in (True, False):
        idx = np.flatnonzero(turn == is_turn)
        if idx.size == 0:
            continue
        # turns in groups of one end heading (each group's steadiness warned on its own)
        groups = [idx[psi_end[idx] == e] for e in np.unique(psi_end[idx])] if is_turn else [idx]
        for sel in groups:
            sub = traj.members(sel)
            if is_turn:
                ind = turning_indices(sub, psi_end_deg=float(psi_end[sel[0]]), side=sgn[sel])
            else:
                ind = zigzag_indices(sub, heading_deg=head[sel], side=sgn[sel])
            ind = _finish(sub, ind)
            for j, i in enumerate(sel):
                out[i] = {k: np.asarray(v)[j:j + 1] for k, v in ind.items()}
    return traj, out


_RUNNERS = {"turning": turning_circle, "zigzag": zigzag, "course-keeping": course_keeping}


def simulate_batch(model: ManoeuvringModel, maneuver: str = "turning", workers: int = 1, *,
                   executor=None, chunk_size: int | None = None, kernel: str | None = None,
                   **kwargs):
    """Run one manoeuvre for many parameter sets at once and return the indices.

    The trajectories are not kept: turning circles and zig-zags record their indices while
    they are integrated (``trajectory=False`` of :func:`turning_circle`, :func:`zigzag`; the
    same numbers as from a stored trajectory), a few hundred bytes per run. The batch runs in
    chunks of whole vectorised batches (:mod:`pmmkit.simulation.chunks`) on ``executor``.

    Parameters
    ----------
    model : ManoeuvringModel
        A model; hold a batch of parameter sets with ``model.with_values(Yv=array, ...)``.
    maneuver : {"turning", "zigzag", "course-keeping"}
    workers : int
        Run the chunks on a thread pool of this many threads, one chunk per thread unless
        ``chunk_size`` says otherwise; ignored when ``executor`` is given. (Threads rarely
        gain: a chunk's Python-level work holds the GIL; a process pool uses the cores.)
    executor : concurrent.futures.Executor, optional
        Where the chunks run: None (default) in this thread; a thread or process pool; Dask
        distributed via ``client.get_executor()``. Every executor gives the same numbers.
    chunk_size : int, optional
        Runs per chunk (default :data:`pmmkit.simulation.chunks.DEFAULT_CHUNK`, 8192: the fastest on
        one core; give n_members / n_workers or less to spread a batch over n workers).
    kernel : {"auto", "numpy", "numba"}, optional
        Where the chunks are integrated (default ``PMMKIT_KERNEL`` of this process, else
        "auto"; :func:`pmmkit.simulation.integration.compiled_path`): "auto" runs chunks of
        2 to 500 turning circles or zig-zags of an MMG or Abkowitz model on the compiled
        kernel when numba is installed (``pip install "pmmkit[fast]"``), the same numbers to
        rounding, and larger chunks on numpy (faster there); course keeping runs on numpy.
    **kwargs
        Passed to the manoeuvre function (``rudder_deg``, ``side``, ``U0`` may be arrays).
        The time step and the run length are those of the whole batch (from its smallest
        approach speed), so that the chunking changes no result.

    Returns
    -------
    dict
        Index name -> array of the batch length (``diverged`` marks runs that blew up; they
        are NaN, and ``on_divergence`` defaults to ``"flag"`` here).
    """
    # deferred: batches in chunks (and their thread pools) only where one is run in chunks
    from concurrent.futures import ThreadPoolExecutor

    from pmmkit.simulation.chunks import (DEFAULT_CHUNK, chunk_bounds, concatenate,
                                          per_member_slice, run_chunked)

    if maneuver not in _RUNNERS:
        raise InputError(f"unknown manoeuvre {maneuver!r}: expected one of {', '.join(_RUNNERS)}")
    kwargs.setdefault("on_divergence", "flag")
    # the setting of this process, for every chunk wherever it runs
    kernel = kernel_choice(kernel)
    if maneuver != "course-keeping":
        kwargs.setdefault("trajectory", False)
        kwargs["kernel"] = kernel
    elif kernel == "numba":
        raise InputError("kernel 'numba' cannot run course keeping (the autopilot runs on "
                         "numpy); use kernel='numpy' or 'auto'")
    n_members = model.batch_size or 1
    for v in kwargs.values():
        if isinstance(v, np.ndarray) and v.ndim == 1:
            n_members = max(n_members, v.size)
    U0 = kwargs.get("U0")
    U0 = model.operation.U0 if U0 is None else U0
    if np.ndim(U0) and np.size(U0) not in (1, n_members):
        raise InputError(f"U0 has {np.size(U0)} values for a batch of {n_members}")
    kwargs["U0"] = np.broadcast_to(np.asarray(U0, dtype=float), (n_members,)).copy()
    # the whole batch's step and length (the defaults of the manoeuvre functions)
    L_U = model.ship.L / float(np.min(kwargs["U0"]))
    if kwargs.get("dt") is None:
        kwargs["dt"] = DEFAULT_STEP_PRIME * L_U
    if maneuver == "course-keeping":
        kwargs["duration"] = 60 * L_U if kwargs.get("duration") is None else kwargs["duration"]
        kwargs["period"] = 0.05 * L_U if kwargs.get("period") is None else kwargs["period"]
    elif kwargs.get("t_max") is None:
        kwargs["t_max"] = 400 * L_U
    if chunk_size is None and executor is None and workers > 1:
        chunk_size = min(DEFAULT_CHUNK, -(-n_members // workers))  # one chunk per thread
    chunks = [(maneuver, model, lo, hi, per_member_slice(kwargs, n_members, lo, hi))
              for lo, hi in chunk_bounds(n_members, chunk_size)]
    if executor is None and workers > 1 and len(chunks) > 1:
        with ThreadPoolExecutor(workers) as pool:
            parts = run_chunked(_run_chunk, chunks, pool)
    else:
        parts = run_chunked(_run_chunk, chunks, executor)
    return concatenate(parts)


def _run_chunk(maneuver: str, model: ManoeuvringModel, lo: int, hi: int, kwargs: dict) -> dict:
    """The indices of members lo:hi (one chunk of :func:`simulate_batch`)."""
    from pmmkit.simulation.chunks import take_members  # deferred, as in simulate_batch

    return _RUNNERS[maneuver](take_members(model, lo, hi), **kwargs)[1]
