"""Time integration of the 3-DOF equations for a batch of ships at once.

State per ship: body velocities ``u, v, r`` at midship O and the earth-fixed pose ``x, y, psi``
(x north along the original course, y to starboard, psi bow-to-starboard), with::

    M [udot, vdot, rdot] = F(u, v, r, delta)        (pmmkit.models.base)
    xdot = u cos psi - v sin psi,  ydot = u sin psi + v cos psi,  psidot = r

Two integrators share the same models and controllers:

* ``"rk4"`` (default): fixed-step classical Runge-Kutta, the whole batch advanced together with
  array operations (batch axis vectorised, no Python loop over ships);
* ``"dop853"``: :func:`scipy.integrate.solve_ivp` with the 8th-order Dormand-Prince method and
  tight tolerances, one ship at a time: the independent reference the tests compare RK4 with.

The rudder is not integrated. Between orders it moves at the rudder rate from the angle it had
when the order was given, and stops at the order, so its angle is an exact function of time::

    delta(t) = delta_start
               + sign(order - delta_start) min(rate (t - t_order), |order - delta_start|)

Each RK4 stage evaluates this function, so the rudder never passes its order; a step that holds
the instant the rudder reaches its order (a kink of delta(t)) is split there. A controller
(:mod:`pmmkit.simulation.manoeuvres`) gives orders at known times, at state events (heading reaching
a value: located by root finding on the integrator's own solution to ~1e-12 rad, and the step split
there) and at sample instants (autopilot).
"""

from __future__ import annotations

import importlib.util
import math
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from pmmkit.errors import InputError
from pmmkit.limits import check_steps
from pmmkit.models.base import ManoeuvringModel, Prepared, check_speed
from pmmkit.models.checks import explain_divergence
from pmmkit.simulation._renamed import renamed_attribute, renamed_keyword

__all__ = ["Rudder", "Controller", "Trajectory", "integrate", "DEFAULT_STEP_PRIME",
           "SimulationDiverged", "divergence_message", "KERNELS", "kernel_choice",
           "compiled_path"]

#: Default RK4 step in units of L/U0: halving it changes turning indices by < 1e-5 and zig-zag
#: overshoots by < 0.05 % (tests/test_simulation.py).
DEFAULT_STEP_PRIME = 0.2
_EVENT_ITER = 30
_MAX_EVENTS_PER_STEP = 8
_ONE = np.array([0])
_TWO, _ZERO = np.array(2.0), np.array(0.0)


class SimulationDiverged(InputError):
    """The motion blew up (unstable or inconsistent model). The message says which state blew
    up, when (time and heading change), the state just before and which terms drive it
    (:func:`pmmkit.models.checks.explain_divergence`)."""


class Rudder:
    """Rate-limited rudder of each batch member, an exact function of time.

    Parameters
    ----------
    n_members : int
        Batch size.
    rate : float or ndarray (n_members,)
        Rudder rate, rad/s.
    limit : float or ndarray (n_members,)
        Steering-gear limit, rad (orders beyond it are an error, not clipped silently).
    """

    B = renamed_attribute("B", "n_members")  # the batch size's old name (not a beam)

    @renamed_keyword("B", "n_members")
    def __init__(self, n_members: int, rate, limit):
        self.n_members = n_members
        self.rate = np.broadcast_to(np.asarray(rate, dtype=float), (n_members,)).copy()
        self.limit = np.broadcast_to(np.asarray(limit, dtype=float), (n_members,)).copy()
        self.start = np.zeros(n_members)
        self.t_order = np.zeros(n_members)
        self.order = np.zeros(n_members)

    def angle(self, t, idx=None):
        """Rudder angle (rad) at time ``t`` (scalar or per member) for members ``idx``."""
        if idx is None:
            s, t0, o, rate = self.start, self.t_order, self.order, self.rate
        else:
            s, t0, o, rate = self.start[idx], self.t_order[idx], self.order[idx], self.rate[idx]
        span = o - s
        moved = np.minimum(rate * np.maximum(t - t0, _ZERO), np.abs(span))
        return s + np.copysign(moved, span)

    def kink(self, idx=None):
        """Time at which the rudder reaches its order, s."""
        if idx is None:
            return self.t_order + np.abs(self.order - self.start) / self.rate
        return self.t_order[idx] + np.abs(self.order[idx] - self.start[idx]) / self.rate[idx]

    def command(self, t, order, idx=None):
        """Give new orders (rad) at time(s) ``t`` to members ``idx`` (None: all)."""
        order = np.asarray(order, dtype=float)
        lim = self.limit if idx is None else self.limit[idx]
        if np.any(np.abs(order) > lim * (1 + 1e-12)):
            raise InputError(f"rudder order {math.degrees(float(np.max(np.abs(order)))):.4g} deg "
                             f"is beyond the rudder limit {math.degrees(float(np.min(lim))):.4g} "
                             "deg")
        sel = slice(None) if idx is None else idx
        now = self.angle(t, idx)
        self.start[sel] = now
        self.t_order[sel] = t
        self.order[sel] = order


class Controller:
    """How the rudder is ordered during a manoeuvre (subclassed in
    :mod:`pmmkit.simulation.manoeuvres`).

    Hooks (all optional, vectorised over batch members):

    * :meth:`initial` - orders at t = 0;
    * :meth:`times` - orders at known times: next order time after ``t`` for each member;
    * :meth:`event` - state-event function g(state) per member, an event where g goes from
      < 0 to >= 0; :meth:`on_event` then gives the orders;
    * :meth:`finished` - per member, whether the manoeuvre is over.
    """

    has_times = False
    has_events = False
    #: True when the run simply lasts t_max (autopilot, schedule) instead of ending itself.
    open_ended = False
    #: The law the compiled kernel runs for this class ("turning", "zigzag", "pull-out";
    #: :mod:`pmmkit.simulation._compiled`), read only where the class itself sets it: a
    #: subclass that changes a hook runs on numpy.
    kernel_law: str | None = None

    def initial(self, rudder: Rudder, y0: np.ndarray) -> None:
        """Orders at t = 0; ``y0`` is the state (6, n_members)."""

    def next_time(self, t, idx) -> np.ndarray | None:
        """Next known order time strictly after ``t`` for members ``idx`` (inf: none)."""
        return None

    def on_time(self, idx, t, y, rudder: Rudder) -> None:
        """Orders at a known time ``t`` (array per member) for members ``idx``."""

    def event(self, y, idx) -> np.ndarray | None:
        """State-event function of the state ``y`` (6, k) of members ``idx`` (None: none)."""
        return None

    def on_event(self, idx, t, y, rudder: Rudder) -> None:
        """Orders when the state event of members ``idx`` occurred at times ``t``."""

    def finished(self, t: float, y, idx=None) -> np.ndarray:
        """Whether members ``idx`` (None: all) have completed the manoeuvre at ``t``."""
        return np.zeros(y.shape[1], dtype=bool)

    # Hooks of a batch of one on a state tuple (u, v, r, x, y, psi) of floats: the single-run
    # loop calls them every step, so a controller may override them without arrays.
    def finished_one(self, t: float, state: tuple) -> bool:
        """:meth:`finished` of a batch of one."""
        return bool(self.finished(t, np.array(state).reshape(6, 1))[0])

    def event_one(self, state: tuple) -> float:
        """:meth:`event` of a batch of one."""
        return float(self.event(np.array(state).reshape(6, 1), _ONE)[0])


@dataclass
class Trajectory:
    """Time histories of a batch of ships (batch axis first).

    Attributes
    ----------
    t : ndarray (n,)
        Time from the first rudder order, s.
    x, y : ndarray (n_members, n)
        Midship position, m (x along the original course, y to starboard).
    psi : ndarray (n_members, n)
        Heading, rad (unwrapped: 360 deg after a full turn).
    u, v, r : ndarray (n_members, n)
        Body velocities at midship, m/s, m/s, rad/s.
    delta : ndarray (n_members, n)
        Rudder angle, rad.
    L : float
        Reference length, m.
    U0 : ndarray (n_members,)
        Approach speeds, m/s.
    events : dict
        Controller records, e.g. ``execute_t`` (n_members, k) zig-zag execute times (NaN when
        absent).
    diverged : ndarray (n_members,) bool
        True where the motion blew up; ``t_diverged`` gives when.
    info : dict
        Model values (e.g. ``propeller_rps``).
    before_divergence : ndarray (n_members, 8), optional
        For members that blew up: time (s) and state (u, v, r, x, y, psi, delta) of the last
        good step (NaN for the others); :func:`divergence_message` explains it.
    at_divergence : ndarray (n_members, 6), optional
        The state (u, v, r, x, y, psi) that blew up.
    finished : ndarray (n_members,) of int, optional
        The sample at which each member completed its manoeuvre or blew up (-1: neither by
        the end); a batch runs on until every member has, so :meth:`member` cuts there.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    delta: np.ndarray
    L: float
    U0: np.ndarray
    events: dict = field(default_factory=dict)
    diverged: np.ndarray | None = None
    t_diverged: np.ndarray | None = None
    info: dict = field(default_factory=dict)
    before_divergence: np.ndarray | None = None
    at_divergence: np.ndarray | None = None
    finished: np.ndarray | None = None

    @property
    def batch_size(self) -> int:
        return self.x.shape[0]

    @property
    def U(self) -> np.ndarray:
        """Total speed at midship, m/s."""
        return np.hypot(self.u, self.v)

    def refined(self, k: int) -> "Trajectory":
        """The trajectory with ``k`` output samples per integration step (the samples
        themselves kept): for smooth curves and dense files where the step of the integrator
        (0.2 L/U0 by default) draws a polygon. Positions and heading lie on the cubic Hermite
        of their exact rates (xdot = u cos psi - v sin psi, ydot = u sin psi + v cos psi,
        psidot = r), the velocities on a cubic spline through the samples (fourth-order
        accurate, as the integrator), the rudder linear between samples (it moves at a
        constant rate). A batch with a member that blew up (NaN samples) is returned as it
        is."""
        k = int(k)
        if k <= 1 or self.t.size < 4:
            return self
        stack = np.stack([self.x, self.y, self.psi, self.u, self.v, self.r, self.delta])
        if not np.all(np.isfinite(stack)):
            return self
        frac = np.arange(k) / k
        h = np.diff(self.t)
        t = np.concatenate([(self.t[:-1, None] + frac[None, :] * h[:, None]).ravel(),
                            self.t[-1:]])
        c, s = np.cos(self.psi), np.sin(self.psi)
        rates = {"x": self.u * c - self.v * s, "y": self.u * s + self.v * c, "psi": self.r}
        out = {n: _hermite(self.t, getattr(self, n), rates[n], k) for n in ("x", "y", "psi")}
        for n in ("u", "v", "r"):
            y = getattr(self, n)
            slopes = _spline_slopes(self.t, y)
            if not np.all(np.isfinite(slopes)):  # (an odd step sequence: the library's solve)
                # deferred: scipy.interpolate only where the elimination cannot serve
                from scipy.interpolate import CubicSpline
                slopes = CubicSpline(self.t, y, axis=1)(self.t, 1)
            out[n] = _hermite(self.t, y, slopes, k)
        out["delta"] = np.stack([np.interp(t, self.t, d) for d in self.delta])
        fin = None if self.finished is None else np.where(self.finished >= 0,
                                                          self.finished * k, self.finished)
        return Trajectory(t, out["x"], out["y"], out["psi"], out["u"], out["v"], out["r"],
                          out["delta"], self.L, self.U0, self.events, self.diverged,
                          self.t_diverged, self.info, self.before_divergence,
                          self.at_divergence, fin)

    def member(self, i: int, cut: bool = False) -> "Trajectory":
        """The trajectory of batch member ``i`` as a batch of one; ``cut``: up to the sample
        at which it completed its manoeuvre (``finished``), as if it had run alone."""
        one = self.members(slice(i, i + 1))
        end = -1 if self.finished is None else int(self.finished[i])
        if not cut or end < 0 or end == self.t.size - 1:
            return one
        keep = slice(0, end + 1)
        return Trajectory(one.t[keep], *(getattr(one, n)[:, keep] for n in
                                         ("x", "y", "psi", "u", "v", "r", "delta")),
                          one.L, one.U0, one.events, one.diverged, one.t_diverged, one.info,
                          one.before_divergence, one.at_divergence, one.finished)

    def members(self, sl) -> "Trajectory":
        """The trajectory of the batch members ``sl`` (a slice or an index array)."""
        ev = {k: (v[sl] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == self.batch_size
                  else v) for k, v in self.events.items()}
        info = {k: (v[sl] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == self.batch_size
                    else v) for k, v in self.info.items()}
        def cut(a):
            return None if a is None else a[sl]
        return Trajectory(self.t, self.x[sl], self.y[sl], self.psi[sl], self.u[sl], self.v[sl],
                          self.r[sl], self.delta[sl], self.L, self.U0[sl], ev,
                          cut(self.diverged), cut(self.t_diverged), info,
                          cut(self.before_divergence), cut(self.at_divergence),
                          cut(self.finished))

    def to_frame(self, i: int = 0):
        """pandas DataFrame of member ``i``: t, x, y, psi, u, v, r, U, delta (SI, angles deg)."""
        # deferred: pandas (~0.3 s) only when a trajectory becomes a frame
        import pandas as pd
        return pd.DataFrame({"t": self.t, "x": self.x[i], "y": self.y[i],
                             "psi": np.degrees(self.psi[i]), "u": self.u[i], "v": self.v[i],
                             "r": np.degrees(self.r[i]), "U": np.hypot(self.u[i], self.v[i]),
                             "delta": np.degrees(self.delta[i])})


# -- RK4 engine ------------------------------------------------------------------------------
class _Engine:
    """Fixed-step RK4 over a batch with an exact rate-limited rudder and split steps.

    Small batches pay per numpy call (~0.2 us each before an element is touched, more with a
    Python number as operand), not per member, so each step makes as few calls as it can:
    the rudder angle of the three stage times in one evaluation, each stage's rates written
    into one (6, k) array (:meth:`Prepared.accelerations_into`), the stage sums in place with
    0-d arrays for the step's numbers, a step without a rudder kink tested on floats. The
    arithmetic is the plain RK4 of the reference engine (tests/_reference_sim.py), operation
    for operation, so the numbers are the same to the bit.
    """

    def __init__(self, prep: Prepared, rudder: Rudder):
        self.prep = prep
        self.rudder = rudder
        self._scalar: dict[int, object] = {}
        self._one = prep.scalar_forces is not None

    def _rhs1(self, y, t, i):
        """Right-hand side of one member on Python floats (no array overheads)."""
        acc = self._scalar.get(i)
        if acc is None:
            acc = self._scalar[i] = self.prep.scalar_accelerations(i)
        u, v, r, _, _, psi = y[:, 0].tolist()
        rd = self.rudder
        t = float(t if np.ndim(t) == 0 else t[0])
        span = float(rd.order[i] - rd.start[i])
        moved = min(float(rd.rate[i]) * max(t - float(rd.t_order[i]), 0.0), abs(span))
        d = float(rd.start[i]) + math.copysign(moved, span)
        ud, vd, rdd = acc(u, v, r, d, psi)
        c, s = math.cos(psi), math.sin(psi)
        return np.array([[ud], [vd], [rdd], [u * c - v * s], [u * s + v * c], [r]])

    def rhs(self, y, t, idx, delta=None):
        """The rates (6, k) of the states ``y`` (6, k) of members ``idx`` at time(s) ``t``;
        ``delta``: their rudder angle at ``t`` when the caller has it."""
        if y.shape[1] == 1 and self._one:
            return self._rhs1(y, t, 0 if idx is None else int(np.asarray(idx).reshape(-1)[0]))
        u, v, r, psi = y[0], y[1], y[2], y[5]
        d = self.rudder.angle(t, idx) if delta is None else delta
        out = np.empty_like(y)
        self.prep.accelerations_into(out, u, v, r, d, idx, psi=psi)
        c, s = np.cos(psi), np.sin(psi)
        # u c - v s, u s + v c as the reference writes them
        np.multiply(u, c, out=out[3])
        out[3] -= v * s
        np.multiply(u, s, out=out[4])
        out[4] += v * c
        out[5] = r
        return out

    def rk4(self, y, t0, h, idx):
        hh = 0.5 * h
        if y.shape[1] == 1 and self._one:
            d1 = d2 = d4 = None
        else:
            # the rudder at t0, t0 + h/2 (stages 2 and 3) and t0 + h in one evaluation
            times = (np.array([[t0], [t0 + hh], [t0 + h]]) if np.ndim(t0) == 0
                     and np.ndim(h) == 0 else np.stack(np.broadcast_arrays(t0, t0 + hh, t0 + h)))
            d1, d2, d4 = self.rudder.angle(times, idx)
        # the step's numbers as 0-d arrays: cheaper operands than Python floats
        a_hh, a_h, a_h6 = np.array(hh), np.array(h), np.array(h / 6.0)
        k1 = self.rhs(y, t0, idx, d1)
        k2 = self.rhs(y + a_hh * k1, t0 + hh, idx, d2)
        k3 = self.rhs(y + a_hh * k2, t0 + hh, idx, d2)
        k4 = self.rhs(y + a_h * k3, t0 + h, idx, d4)
        k2 += k3
        k2 *= _TWO
        k2 += k1
        k2 += k4
        k2 *= a_h6
        k2 += y
        return k2

    def advance(self, y, t0, t1, idx=None):
        """Advance members ``idx`` from ``t0`` to ``t1`` (arrays or scalars); split at kinks."""
        k = y.shape[1]
        tk = self.rudder.kink(idx)
        if np.ndim(t0) == 0 and np.ndim(t1) == 0:
            # one step for every member: the kink test on floats, and scalar times, so the
            # stage products are an array times a number (the same numbers, fewer and
            # cheaper operations)
            t0, t1 = float(t0), float(t1)
            tol = 1e-9 * max(abs(t1 - t0), 1e-12)
            split = (tk > t0 + tol) & (tk < t1 - tol)
            if not split.any():
                return self.rk4(y, t0, t1 - t0, idx)
        t0a = np.broadcast_to(np.asarray(t0, dtype=float), (k,))
        t1a = np.broadcast_to(np.asarray(t1, dtype=float), (k,))
        h = t1a - t0a
        tol = 1e-9 * np.maximum(np.abs(h), 1e-12)
        split = (tk > t0a + tol) & (tk < t1a - tol)
        if not split.any():
            return self.rk4(y, t0a, h, idx)
        t0, t1 = t0a, t1a
        out = np.empty_like(y)
        keep = ~split
        if keep.any():
            sub = None if idx is None else idx[keep]
            w = np.flatnonzero(keep) if idx is None else keep
            out[:, keep] = self.rk4(y[:, keep], t0[keep], h[keep],
                                    w if idx is None else sub)
        w = np.flatnonzero(split)
        sub = w if idx is None else idx[split]
        ym = self.rk4(y[:, split], t0[split], tk[split] - t0[split], sub)
        out[:, split] = self.rk4(ym, tk[split], t1[split] - tk[split], sub)
        return out


def _locate(engine: _Engine, ctrl: Controller, ys, ts, y1, t1, g0, g1, idx):
    """Time in (ts, t1] where the event function crosses zero, found by bracketing secant
    (Illinois) iteration on the RK4 solution from ``ys`` at ``ts``, so the event is where the
    integrated motion reaches it (|g| < 1e-13). Returns (t_event, y_event)."""
    ta, tb = ts.copy(), np.asarray(t1, dtype=float).copy()
    ga, gb = g0.copy(), g1.copy()
    yb = y1.copy()
    tc, yc, gc = tb.copy(), yb.copy(), gb.copy()
    last = np.zeros(ta.size)
    for _ in range(_EVENT_ITER):
        tc = np.clip(ta - ga * (tb - ta) / (gb - ga), ta, tb)
        yc = engine.advance(ys, ts, tc, idx)
        gc = ctrl.event(yc, idx)
        right = gc >= 0
        ga_new = np.where(right, np.where(last > 0, 0.5 * ga, ga), gc)
        gb_new = np.where(right, gc, np.where(last < 0, 0.5 * gb, gb))
        ta, tb = np.where(right, ta, tc), np.where(right, tc, tb)
        yb = np.where(right, yc, yb)
        ga, gb = ga_new, gb_new
        last = np.where(right, 1.0, -1.0)
        if np.all((np.abs(gc) < 1e-13) | (tb - ta <= 1e-13 * np.maximum(1.0, tb))):
            break
    close = np.abs(gc) < 1e-13
    return np.where(close, tc, tb), np.where(close, yc, yb)


def _step(engine: _Engine, ctrl: Controller, y0, t0: float, t1: float):
    """One output step for the whole batch, with known-time and state events inside it.

    Members with an order inside the step are advanced to it exactly (known time) or to the
    located state event, given their new orders, and continued to ``t1``; repeated while
    further events fall inside the same step.
    """
    n_members = y0.shape[1]
    rudder = engine.rudder
    y1 = engine.advance(y0, t0, t1, None)
    if not (ctrl.has_times or ctrl.has_events):
        return y1
    tol = 1e-9 * (t1 - t0)
    ts = np.full(n_members, t0)
    ys, yout = y0, y1
    copied = False
    active = np.arange(n_members)
    for it in range(_MAX_EVENTS_PER_STEP):
        if active.size == 0:
            break
        if it == 0:  # every member, in order: no gathered copies
            ya, y1a, tsa = ys, yout, ts.copy()
        else:
            ya, y1a, tsa = ys[:, active], yout[:, active], ts[active]
        if ctrl.has_times:
            tn = np.asarray(ctrl.next_time(tsa, active), dtype=float)
            timed = tn <= t1 + tol
        else:
            tn = np.full(active.size, np.inf)
            timed = np.zeros(active.size, dtype=bool)
        if ctrl.has_events:
            ga = ctrl.event(ya, active)
            crossed = (ga < 0) & (ctrl.event(y1a, active) >= 0)
        else:
            crossed = np.zeros(active.size, dtype=bool)
        hit = timed | crossed
        if not hit.any():
            break
        w = np.flatnonzero(hit)
        idx = active[w]
        # Segment end: the known order time if there is one in the step, else t1.
        t_end = np.where(timed[w], np.minimum(tn[w], t1), t1)
        y_end = y1a[:, w].copy()
        early = np.flatnonzero(timed[w] & (tn[w] < t1 - tol))
        if early.size:
            y_end[:, early] = engine.advance(ya[:, w[early]], tsa[w[early]], t_end[early],
                                             idx[early])
        t_ev, y_ev = t_end.copy(), y_end
        cross = np.zeros(w.size, dtype=bool)
        if ctrl.has_events:
            g_end = ctrl.event(y_end, idx)
            cross = (ga[w] < 0) & (g_end >= 0)
            if cross.any():
                c = np.flatnonzero(cross)
                tl, yl = _locate(engine, ctrl, ya[:, w[c]], tsa[w[c]], y_end[:, c], t_end[c],
                                 ga[w[c]], g_end[c], idx[c])
                t_ev[c] = tl
                y_ev[:, c] = yl
        if cross.any():
            ctrl.on_event(idx[cross], t_ev[cross], y_ev[:, cross], rudder)
        if (~cross).any():
            ctrl.on_time(idx[~cross], t_ev[~cross], y_ev[:, ~cross], rudder)
        y_new = engine.advance(y_ev, t_ev, np.full(w.size, t1), idx)
        if not copied:
            ys, yout, copied = ys.copy(), yout.copy(), True
        ys[:, idx] = y_ev
        ts[idx] = t_ev
        yout[:, idx] = y_new
        active = idx
    return yout


#: Where an RK4 batch runs (the ``kernel`` keyword, or the environment's ``PMMKIT_KERNEL``):
#: ``auto`` the compiled kernel where it applies and numba is installed, else numpy;
#: ``numpy`` always numpy; ``numba`` the compiled kernel or an error saying why not. Unset,
#: :func:`~pmmkit.simulation.manoeuvres.simulate_batch` takes ``auto`` and the run functions
#: (:func:`integrate`, ``turning_circle``, ``zigzag`` ...) ``numpy``: their batches are the
#: few runs of a command or a report (IMO sides, a study's conditions), whose numbers stay
#: those of numpy to the bit and which would not pay for loading numba (0.3 s, or compiling
#: the kernel once, ~13 s).
KERNELS = ("auto", "numpy", "numba")
#: The largest batch "auto" gives the compiled kernel: its cost per member is ~1.3x numpy's
#: at a thousand members (numpy's elementwise atan2, exp, sin run on SIMD lanes, the kernel's
#: on libm one member at a time), while a small batch costs it a tenth of numpy's fixed cost
#: per call (benchmarks/results_simulate.md: the two paths cross near 500 members).
AUTO_MAX_MEMBERS = 500


def kernel_choice(kernel: str | None = None, default: str = "auto") -> str:
    """The kernel setting: ``kernel``, else the environment's ``PMMKIT_KERNEL``, else
    ``default``.

    Raises
    ------
    InputError
        A value not in :data:`KERNELS`.
    """
    text = os.environ.get("PMMKIT_KERNEL", "") if kernel is None else kernel
    k = str(text).strip().lower() or default
    if k not in KERNELS:
        where = "PMMKIT_KERNEL" if kernel is None else "kernel"
        raise InputError(f"{where} must be one of {', '.join(KERNELS)}, got {text!r}")
    return k


_NUMBA: list[bool] = []  # whether numba is installed, found once (without importing it)


def _why_not_compiled(prep: Prepared, controller: Controller, method: str,
                      recorder) -> str | None:
    """Why the compiled kernel cannot run this batch (None: it can)."""
    if method != "rk4":
        return f"it integrates with RK4 only (method={method!r})"
    if not _NUMBA:
        _NUMBA.append(importlib.util.find_spec("numba") is not None)
    if not _NUMBA[0]:
        return "numba is not installed (pip install \"pmmkit[fast]\")"
    stacked = getattr(prep.forces, "stacked", None)
    if getattr(stacked, "kernel", None) is None:
        return "it covers MMG and Abkowitz models only"
    if prep.psi_forces is not None:
        return "it covers no heading-dependent forces (wave loads)"
    if type(controller).__dict__.get("kernel_law") is None:
        return (f"it covers turning circles, zig-zags and pull-outs only, not a "
                f"{type(controller).__name__}")
    if recorder is not None and not getattr(recorder, "replayable", False):
        return f"its samples cannot be told to a {type(recorder).__name__}"
    return None


def compiled_path(kernel: str | None, prep: Prepared, controller: Controller,
                  method: str = "rk4", recorder=None) -> bool:
    """Whether :func:`integrate` runs the batch on the compiled kernel.

    Parameters
    ----------
    kernel : {"auto", "numpy", "numba"} or None
        The setting (None: ``PMMKIT_KERNEL``, else "numpy"; :func:`kernel_choice`).
    prep : Prepared
        The prepared model.
    controller : Controller
    method : str
        The integrator.
    recorder : object, optional
        The batch's recorder (it must declare ``replayable``: told the samples of a block
        of steps after the kernel has run them).

    Returns
    -------
    bool
        "auto": True for a batch of 2 to :data:`AUTO_MAX_MEMBERS` members that the kernel
        covers, with numba installed; "numpy": False; "numba": True.

    Raises
    ------
    InputError
        "numba" asked for where the kernel cannot run (numba absent, a model or controller
        it does not cover), saying why.
    """
    k = kernel_choice(kernel, default="numpy")
    if k == "numpy":
        return False
    why = _why_not_compiled(prep, controller, method, recorder)
    if k == "auto":
        return why is None and 2 <= prep.batch_size <= AUTO_MAX_MEMBERS
    if why is not None:
        raise InputError(f"kernel 'numba' cannot run this simulation: {why}; use "
                         "kernel='numpy' (or PMMKIT_KERNEL=numpy)")
    return True


def integrate(model: ManoeuvringModel, controller: Controller, U0=None, t_max: float = None,
              dt: float | None = None, method: str = "rk4", rudder_rate=None,
              on_divergence: str = "raise", initial=None, recorder=None,
              keep: bool = True, kernel: str | None = None) -> Trajectory:
    """Simulate a batch of ships under a controller from a steady straight approach.

    Parameters
    ----------
    model : ManoeuvringModel
        The model (possibly holding a batch of parameter sets).
    controller : Controller
        Rudder orders (:mod:`pmmkit.simulation.manoeuvres`).
    U0 : float or ndarray (n_members,), optional
        Approach speeds, m/s (default: the model's).
    t_max : float
        Longest simulated time, s (the run ends earlier when the controller says it is finished).
    dt : float, optional
        Output (and RK4) step, s. Default ``DEFAULT_STEP_PRIME * L / U0`` (smallest U0).
    method : {"rk4", "dop853"}
        Integrator (see the module docstring).
    rudder_rate : float or ndarray, optional
        Rudder rate, rad/s (default: the model's).
    on_divergence : {"raise", "flag"}
        Raise :class:`SimulationDiverged` (naming the time) or mark the member and go on.
    initial : ndarray (6, n_members), optional
        Initial state (u, v, r, x, y, psi); default u = U0, all else 0.
    recorder : object, optional
        Told every output sample while the run goes on (RK4): ``recorder.start(row)`` with the
        first and ``recorder.step(j, t0, t1, row)`` with sample ``j`` at ``t1`` (the previous
        at ``t0``); ``row`` is (7, n_members): u, v, r, x, y, psi, delta, NaN for members that
        blew up. Manoeuvre indices are recorded this way without keeping the trajectory
        (:mod:`pmmkit.simulation.indices`).
    keep : bool
        Keep every sample (default). False keeps the last sample only (``Trajectory.t`` of
        length 1), for batches whose indices a ``recorder`` takes.
    kernel : {"auto", "numpy", "numba"}, optional
        Where an RK4 batch runs (default ``PMMKIT_KERNEL``, else "numpy"; ``simulate_batch``
        defaults to "auto"): :func:`compiled_path`. The compiled kernel (``pip install
        "pmmkit[fast]"``) gives the numpy path's numbers to rounding (1e-12); it tells a
        ``recorder`` the samples once per block of steps.

    Returns
    -------
    Trajectory

    Notes
    -----
    A batch of one with a model that has ``scalar_forces`` and a controller without known
    order times runs on Python floats (:func:`_integrate_one`), the same arithmetic as the
    array path of one member without the array overheads.
    """
    op = model.operation
    U0 = op.U0 if U0 is None else U0
    check_speed(U0)
    prep = model.prepare(U0)
    n_members = prep.batch_size
    L = prep.L
    if t_max is None or not (t_max > 0 and math.isfinite(t_max)):
        raise InputError(f"t_max must be a positive, finite time in s, got {t_max!r}")
    if dt is None:
        dt = DEFAULT_STEP_PRIME * L / float(np.min(prep.U0))
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"time step must be positive, got {dt!r}")
    ratio = t_max / dt
    n_steps = int(math.ceil(ratio - 1e-9)) if ratio < 1e300 else 10 ** 300
    check_steps(n_steps, n_members, t_max, dt)  # bounded work: PMMKIT_MAX_STEPS (pmmkit.limits)
    rudder = Rudder(n_members, op.rudder_rate if rudder_rate is None else rudder_rate,
                    op.rudder_limit)
    y = np.zeros((6, n_members))
    y[0] = prep.U0
    if initial is not None:
        y = np.array(initial, dtype=float).reshape(6, n_members)
    controller.initial(rudder, y)
    if method == "dop853":
        return _after(prep, _integrate_dop853(prep, controller, rudder, y, dt, n_steps,
                                              on_divergence, model))
    if method != "rk4":
        raise InputError(f"unknown integration method {method!r}: expected 'rk4' or 'dop853'")
    if n_members == 1 and prep.scalar_forces is not None and not controller.has_times:
        traj = _integrate_one(prep, controller, rudder, y, dt, n_steps, on_divergence, model,
                              recorder)
        if traj.finished[0] < 0 and not controller.open_ended:
            warnings.warn(f"1 of 1 runs did not complete the manoeuvre within t_max = "
                          f"{t_max:g} s", stacklevel=2)
        return _after(prep, traj if keep else _last_sample(traj))
    if compiled_path(kernel, prep, controller, method, recorder):
        return _after(prep, _compiled_loop(model, prep, controller, rudder, y, dt, n_steps,
                                           t_max, on_divergence, recorder, keep))
    engine = _Engine(prep, rudder)
    # one floating-point state for the whole loop (entering one costs a small batch's step
    # a few per cent): a member that blows up is flagged below, not warned about
    with np.errstate(all="ignore"):
        traj = _rk4_loop(model, prep, controller, engine, rudder, y, dt, n_steps, t_max,
                         on_divergence, recorder, keep)
    return _after(prep, traj)


def _rk4_loop(model, prep, controller, engine, rudder, y, dt, n_steps, t_max, on_divergence,
              recorder, keep):
    """The output steps of :func:`integrate` on the batch engine."""
    n_members = prep.batch_size
    first = np.vstack((y, rudder.angle(0.0)[None]))
    store = [first]
    if recorder is not None:
        recorder.start(first)
    diverged = np.zeros(n_members, dtype=bool)
    t_div = np.full(n_members, np.nan)
    before, after = np.full((n_members, 8), np.nan), np.full((n_members, 6), np.nan)
    t = 0.0
    done = controller.finished(0.0, y)
    finished = np.where(done, 0, -1)
    lo, hi = 1e-3 * prep.U0, 5 * prep.U0
    any_diverged = False
    for n in range(n_steps):
        t1 = (n + 1) * dt
        y1 = _step(engine, controller, y, t, t1)
        bad = _blown_up(y1, prep.U0, lo, hi) & ~diverged
        if bad.any():
            last = store[-1]  # u, v, r, x, y, psi, delta at the last good time t
            if on_divergence == "raise":
                i = int(np.flatnonzero(bad)[0])
                raise SimulationDiverged(_diverged_message(
                    model, i, t1, np.concatenate(([t], last[:, i])), y1[:, i], prep.U0[i],
                    n_members))
            diverged |= bad
            any_diverged = True
            t_div[bad] = t1
            before[bad, 0] = t
            before[bad, 1:] = last[:, bad].T
            after[bad] = y1[:, bad].T
            y1[:, bad] = y[:, bad]  # freeze; output NaN from here on
        y = y1
        t = t1
        row = np.empty((7, n_members))
        row[:6] = y
        row[6] = rudder.angle(t)
        if any_diverged:
            row[:, diverged] = np.nan
        if recorder is not None:
            recorder.step(n + 1, n * dt, t, row)
        if keep:
            store.append(row)
        else:
            store[0] = row
        done = controller.finished(t, y)
        if any_diverged:
            done = done | diverged
        if done.any():
            finished[done & (finished < 0)] = n + 1
            if done.all():
                break
    times = np.arange(len(store)) * dt if keep else np.array([t])
    return _loop_end(prep, controller, np.stack(store), times, diverged, t_div, before, after,
                     finished, done, t_max, keep)


def _compiled_loop(model, prep, controller, rudder, y, dt, n_steps, t_max, on_divergence,
                   recorder, keep):
    """:func:`_rk4_loop` on the compiled kernel (:mod:`pmmkit.simulation._compiled`): the same
    samples, divergence records, message and warning."""
    from pmmkit.simulation import _compiled  # deferred: numba only where the kernel runs

    (samples, diverged, t_div, before, after, finished, done, raised,
     n_run) = _compiled.integrate_rk4(prep, controller, rudder, y, dt, n_steps, on_divergence,
                                      recorder, keep)
    n_members = prep.batch_size
    if raised is not None:
        i = raised
        raise SimulationDiverged(_diverged_message(model, i, float(t_div[i]), before[i],
                                                   after[i], prep.U0[i], n_members))
    times = np.arange(samples.shape[0]) * dt if keep else np.array([n_run * dt])
    return _loop_end(prep, controller, samples, times, diverged, t_div, before, after,
                     finished, done, t_max, keep)


def _loop_end(prep, controller, samples, times, diverged, t_div, before, after, finished, done,
              t_max, keep):
    """The trajectory of a finished RK4 loop (:func:`_rk4_loop`, :func:`_compiled_loop`), with
    the warning for members that did not complete the manoeuvre."""
    if not done.all() and not controller.open_ended:
        warnings.warn(f"{int((~done).sum())} of {prep.batch_size} runs did not complete the "
                      f"manoeuvre within t_max = {t_max:g} s",
                      stacklevel=4)  # integrate's caller (through the loop)
    traj = _trajectory(samples, times, prep.L, prep, controller, diverged, t_div, before,
                       after)
    traj.finished = finished if keep else np.where(finished >= 0, 0, -1)
    return traj


def _after(prep: Prepared, traj: Trajectory) -> Trajectory:
    """The model's word on the finished run (:attr:`Prepared.after_run`), then the run."""
    if prep.after_run is not None:
        prep.after_run()
    return traj


def _integrate_one(prep: Prepared, ctrl: Controller, rudder: Rudder, y0, dt, n_steps,
                   on_divergence, model, recorder=None):
    """RK4 of a batch of one on Python floats.

    The same steps as the array path (:class:`_Engine`, :func:`_step`, :func:`_locate`): each
    stage's rudder angle from the exact rate-limited law, a step holding the rudder's kink
    split there, the stages combined in the same order, a state event located by the same
    Illinois iteration on the RK4 solution, so the result is the array path's to the last bit
    (tests/test_simulation_batches.py).
    """
    acc = prep.scalar_accelerations(0)
    U0 = float(prep.U0[0])
    rd = rudder

    def rhs(u, v, r, psi, t, start, t_order, span, rate):
        moved = min(rate * max(t - t_order, 0.0), abs(span))
        ud, vd, rdd = acc(u, v, r, start + math.copysign(moved, span), psi)
        c, sn = math.cos(psi), math.sin(psi)
        return ud, vd, rdd, u * c - v * sn, u * sn + v * c, r

    def rk4(s, t0, h, law):
        # written out per state: tuple comprehensions cost a third of the step
        u, v, r, x, y, p = s
        hh = 0.5 * h
        a1, b1, c1, d1, e1, f1 = rhs(u, v, r, p, t0, *law)
        a2, b2, c2, d2, e2, f2 = rhs(u + hh * a1, v + hh * b1, r + hh * c1, p + hh * f1,
                                     t0 + hh, *law)
        a3, b3, c3, d3, e3, f3 = rhs(u + hh * a2, v + hh * b2, r + hh * c2, p + hh * f2,
                                     t0 + hh, *law)
        a4, b4, c4, d4, e4, f4 = rhs(u + h * a3, v + h * b3, r + h * c3, p + h * f3,
                                     t0 + h, *law)
        h6 = h / 6.0
        return (u + h6 * (a1 + 2.0 * (a2 + a3) + a4), v + h6 * (b1 + 2.0 * (b2 + b3) + b4),
                r + h6 * (c1 + 2.0 * (c2 + c3) + c4), x + h6 * (d1 + 2.0 * (d2 + d3) + d4),
                y + h6 * (e1 + 2.0 * (e2 + e3) + e4), p + h6 * (f1 + 2.0 * (f2 + f3) + f4))

    def advance(s, t0, t1, lw):
        """:meth:`_Engine.advance` of one member."""
        h = t1 - t0
        tk = lw[1] + abs(lw[2]) / lw[3]
        tol = 1e-9 * max(abs(h), 1e-12)
        if t0 + tol < tk < t1 - tol:
            return rk4(rk4(s, t0, tk - t0, lw), tk, t1 - tk, lw)
        return rk4(s, t0, h, lw)

    def locate(ys, ts, y1, t1, ga, gb, lw):
        """:func:`_locate` of one member: (t_event, state)."""
        event = ctrl.event_one
        ta, tb, yb = ts, t1, y1
        tc, yc, gc = tb, yb, gb
        last = 0.0
        for _ in range(_EVENT_ITER):
            tc = min(max(ta - ga * (tb - ta) / (gb - ga), ta), tb)
            yc = advance(ys, ts, tc, lw)
            gc = event(yc)
            if gc >= 0:
                ga, gb = (0.5 * ga if last > 0 else ga), gc
                tb, yb, last = tc, yc, 1.0
            else:
                ga, gb = gc, (0.5 * gb if last < 0 else gb)
                ta, last = tc, -1.0
            if abs(gc) < 1e-13 or tb - ta <= 1e-13 * max(1.0, tb):
                break
        return (tc, yc) if abs(gc) < 1e-13 else (tb, yb)

    def events_in_step(ys, ts, t1, yout, lw):
        """:func:`_step` of one member whose event falls in the step: (state at t1, law)."""
        for _ in range(_MAX_EVENTS_PER_STEP):
            ga, g_end = ctrl.event_one(ys), ctrl.event_one(yout)
            if not (ga < 0 <= g_end):
                break
            t_ev, y_ev = locate(ys, ts, yout, t1, ga, g_end, lw)
            ctrl.on_event(_ONE, np.array([t_ev]), np.array(y_ev).reshape(6, 1), rd)
            lw = law()
            ys, ts, yout = y_ev, t_ev, advance(y_ev, t_ev, t1, lw)
        return yout, lw

    def law():
        start, order = float(rd.start[0]), float(rd.order[0])
        return start, float(rd.t_order[0]), order - start, float(rd.rate[0])

    def angle(t, lw):
        start, t_order, span, rate = lw
        return start + math.copysign(min(rate * max(t - t_order, 0.0), abs(span)), span)

    lw = law()
    s = tuple(float(a) for a in y0[:, 0])
    rows = [s + (angle(0.0, lw),)]
    if recorder is not None:
        recorder.start(np.array(rows[0]).reshape(7, 1))
    has_events = ctrl.has_events
    g0 = ctrl.event_one(s) if has_events else None
    diverged = False
    t_div = math.nan
    before, after = np.full((1, 8), np.nan), np.full((1, 6), np.nan)
    t = 0.0
    for n in range(n_steps):
        t1 = (n + 1) * dt
        s1 = advance(s, t, t1, lw)
        if has_events:
            g1 = ctrl.event_one(s1)
            if g0 < 0 <= g1:
                s1, lw = events_in_step(s, t, t1, s1, lw)
                g1 = ctrl.event_one(s1)
            g0 = g1
        u, v, r, x, y, psi = s1
        U = math.hypot(u, v)
        if not (math.isfinite(U) and math.isfinite(r) and math.isfinite(x) and math.isfinite(y)
                and math.isfinite(psi) and 1e-3 * U0 <= U <= 5 * U0 and u > 0):
            last = rows[-1]
            if on_divergence == "raise":
                raise SimulationDiverged(_diverged_message(
                    model, 0, t1, np.array((t,) + last), np.array(s1), U0, 1))
            diverged, t_div = True, t1
            before[0] = (t,) + last
            after[0] = s1
            rows.append((math.nan,) * 7)
            if recorder is not None:
                recorder.step(n + 1, t, t1, np.array(rows[-1]).reshape(7, 1))
            t = t1
            break
        s = s1
        rows.append(s1 + (angle(t1, lw),))
        if recorder is not None:
            recorder.step(n + 1, t, t1, np.array(rows[-1]).reshape(7, 1))
        t = t1
        if ctrl.finished_one(t, s):
            break
    arr = np.array(rows)[:, :, None]
    traj = _trajectory(arr, np.arange(len(rows)) * dt, prep.L, prep, ctrl,
                       np.array([diverged]), np.array([t_div]), before, after)
    end = diverged or ctrl.finished_one(t, rows[-1][:6])
    traj.finished = np.array([len(rows) - 1 if end else -1])
    return traj


def _last_sample(traj: Trajectory) -> Trajectory:
    """The trajectory cut to its last sample (``keep=False``)."""
    cut = {n: getattr(traj, n)[:, -1:].copy() for n in ("x", "y", "psi", "u", "v", "r", "delta")}
    return Trajectory(t=traj.t[-1:].copy(), L=traj.L, U0=traj.U0, events=traj.events,
                      diverged=traj.diverged, t_diverged=traj.t_diverged, info=traj.info,
                      before_divergence=traj.before_divergence,
                      at_divergence=traj.at_divergence,
                      finished=None if traj.finished is None else
                      np.where(traj.finished >= 0, 0, -1), **cut)


def _blown_up(y, U0, lo=None, hi=None):
    """Members whose state ``y`` (6, k) is not finite, whose speed left 1e-3 U0 .. 5 U0
    (``lo``, ``hi`` when the caller has them) or that go astern."""
    U = np.hypot(y[0], y[1])
    lo = 1e-3 * U0 if lo is None else lo
    hi = 5 * U0 if hi is None else hi
    with np.errstate(invalid="ignore"):
        return ~np.isfinite(y).all(axis=0) | (U > hi) | (U < lo) | (y[0] <= 0)


_STATE_NAMES = ("the surge velocity u", "the sway velocity v", "the yaw rate r")


def _blow_up_cause(before, after, U0: float, L: float) -> str:
    """Which state blew up between the last good step and the bad one, in words."""
    b = np.asarray(before[:3], dtype=float)
    a = np.asarray(after[:3], dtype=float)
    finite = np.isfinite(a)
    with np.errstate(all="ignore"):
        # changes in units of U0 and U0/L, so that u, v and r compare
        jump = np.where(finite, np.abs(a - b) / np.array([U0, U0, U0 / L]), np.inf)
    k = int(np.argmax(jump))

    def show(j, x):
        return f"{math.degrees(x):.4g} deg/s" if j == 2 else f"{x:.4g} m/s"
    if not finite[k]:
        return f"{_STATE_NAMES[k]} became {'NaN' if np.isnan(a[k]) else 'infinite'} in one step"
    U = float(np.hypot(a[0], a[1]))
    if U > 5 * U0:
        speed = f"the speed reached {U / U0:.3g} U0"
    elif U < 1e-3 * U0:
        speed = "the speed fell to zero"
    elif a[0] <= 0:
        speed = f"u reversed to {a[0]:.3g} m/s (the ship went astern)"
    else:
        speed = ""
    if jump[k] < 0.5 and speed:  # no state jumped: the speed ran away or died
        return speed
    text = f"{_STATE_NAMES[k]} blew up from {show(k, b[k])} to {show(k, a[k])} in one step"
    return text + (f" ({speed})" if speed else "")


def _diverged_message(model, i, t_bad, before, after, U0, n_members) -> str:
    """The divergence message: which state, when, the state just before, and why
    (``before`` = t, u, v, r, x, y, psi, delta of the last good step)."""
    who = f" (batch member {i})" if n_members > 1 else ""
    t_good, u, v, r, _, _, psi, delta = (float(x) for x in before)
    L = model.ship.L
    U = math.hypot(u, v)
    text = (f"the simulation of {model.name!r}{who} diverged at t = {t_bad:.4g} s, after a "
            f"heading change of {math.degrees(psi):.4g} deg: "
            f"{_blow_up_cause(before[1:4], after, U0, L)}; just before (t = {t_good:.4g} s): "
            f"u = {u:.4g} m/s, v = {v:.4g} m/s, r = {math.degrees(r):.4g} deg/s, "
            f"U/U0 = {U / U0:.3g}, rudder {math.degrees(delta):.3g} deg")
    member = i if model.batch_size else None
    try:
        with np.errstate(all="ignore"):
            why = explain_divergence(model, before[1:], U0=U0, member=member).text
    except (InputError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        why = f"(the state could not be analysed: {exc})"
    return f"{text}; {why}"


def divergence_message(model: ManoeuvringModel, traj: Trajectory, i: int = 0, *,
                       name_member: bool = True) -> str | None:
    """Why member ``i`` of a trajectory run with ``on_divergence="flag"`` blew up.

    Parameters
    ----------
    model : ManoeuvringModel
        The model the trajectory was run with.
    traj : Trajectory
    i : int
        Batch member.
    name_member : bool
        Say "(batch member i)" in a batch (False where the caller names the run itself).

    Returns
    -------
    str or None
        The message :class:`SimulationDiverged` would have carried (None: no divergence).
    """
    if traj.diverged is None or not traj.diverged[i] or traj.before_divergence is None:
        return None
    return _diverged_message(model, i, float(traj.t_diverged[i]), traj.before_divergence[i],
                             traj.at_divergence[i], float(traj.U0[i]),
                             traj.batch_size if name_member else 1)


def _trajectory(arr, t, L, prep, controller, diverged, t_div, before=None, after=None):
    """Trajectory of the samples ``arr`` (n, 7, n_members) at the times ``t`` (n,)."""
    a = np.ascontiguousarray(arr.transpose(1, 2, 0))  # (7, n_members, n)
    events = dict(getattr(controller, "records", {}))
    return Trajectory(t=t, x=a[3], y=a[4], psi=a[5], u=a[0], v=a[1], r=a[2], delta=a[6], L=L,
                      U0=prep.U0, events=events, diverged=diverged, t_diverged=t_div,
                      info=dict(prep.info), before_divergence=before, at_divergence=after)


# -- DOP853 reference ------------------------------------------------------------------------
def _integrate_dop853(prep: Prepared, ctrl: Controller, rudder: Rudder, y0, dt, n_steps,
                      on_divergence, model=None):
    """One ship at a time with solve_ivp(DOP853), segments split at every rudder kink, known
    order time and sample instant; state events as terminal solve_ivp events."""
    # deferred: scipy.integrate only for the DOP853 reference integrator
    from scipy.integrate import solve_ivp
    n_members = prep.batch_size
    t_end = n_steps * dt
    grid = np.arange(n_steps + 1) * dt
    out = np.full((n_steps + 1, 7, n_members), np.nan)
    diverged = np.zeros(n_members, dtype=bool)
    t_div = np.full(n_members, np.nan)
    before, after = np.full((n_members, 8), np.nan), np.full((n_members, 6), np.nan)
    for i in range(n_members):
        idx = np.array([i])

        def f(t, yy):
            d = rudder.angle(t, idx)
            ud, vd, rd = prep.accelerations(yy[0:1], yy[1:2], yy[2:3], d, idx, psi=yy[5:6])
            c, s = math.cos(yy[5]), math.sin(yy[5])
            return [ud[0], vd[0], rd[0], yy[0] * c - yy[1] * s, yy[0] * s + yy[1] * c, yy[2]]

        def g(t, yy):
            val = ctrl.event(yy.reshape(6, 1), idx)
            return float(val[0]) if val is not None else 1.0
        g.terminal = True
        g.direction = 1

        t = 0.0
        y = y0[:, i].copy()
        k = 0  # next grid index to fill
        out[0, :6, i] = y
        out[0, 6, i] = rudder.angle(0.0, idx)[0]
        k = 1
        while t < t_end - 1e-12:
            stops = [t_end, float(rudder.kink(idx)[0])]
            nt = ctrl.next_time(np.array([t]), idx) if ctrl.has_times else None
            if nt is not None:
                stops.append(float(nt[0]))
            t_stop = min(s for s in stops if s > t + 1e-12)
            has_event = ctrl.has_events
            sol = solve_ivp(f, (t, t_stop), y, method="DOP853", rtol=1e-11, atol=1e-11,
                            dense_output=True, events=g if has_event else None)
            good = np.isfinite(sol.y).all(axis=0) & ~_blown_up(sol.y, np.full(1, prep.U0[i]))
            if sol.status < 0 or not good.all():
                # the first bad solver step and the good one before it
                bad_cols = np.flatnonzero(~good)
                k_bad = int(bad_cols[0]) if bad_cols.size else sol.t.size - 1
                k_good = max(k_bad - 1, 0)
                tg = float(sol.t[k_good])
                before[i] = np.concatenate(([tg], sol.y[:, k_good],
                                            rudder.angle(tg, idx)))
                after[i] = sol.y[:, k_bad]
                if on_divergence == "raise":
                    raise SimulationDiverged(_dop853_message(model, prep, i, float(sol.t[k_bad]),
                                                             before[i], after[i], sol.message))
                diverged[i] = True
                t_div[i] = float(sol.t[k_bad])
                m = int((grid[k:] <= tg + 1e-12).sum())
                if m:
                    pts = grid[k:k + m]
                    out[k:k + m, :6, i] = sol.sol(pts).T
                    out[k:k + m, 6, i] = rudder.angle(pts, np.full(m, i))
                    k += m
                break
            t_new = float(sol.t[-1])
            sel = (grid[k:] <= t_new + 1e-12)
            m = int(sel.sum())
            if m:
                pts = grid[k:k + m]
                out[k:k + m, :6, i] = sol.sol(pts).T
                out[k:k + m, 6, i] = rudder.angle(pts, np.full(m, i))
                k += m
            y = sol.y[:, -1].copy()
            t = t_new
            if has_event and sol.status == 1:
                ctrl.on_event(idx, np.array([t]), y.reshape(6, 1), rudder)
            elif nt is not None and abs(t - float(nt[0])) < 1e-9 * max(1.0, t):
                ctrl.on_time(idx, np.array([t]), y.reshape(6, 1), rudder)
            if ctrl.finished(t, y.reshape(6, 1), idx)[0]:
                break
    # Trim to the longest run.
    filled = ~np.isnan(out[:, 0, :]).all(axis=1)
    n = int(np.flatnonzero(filled)[-1]) + 1
    return _trajectory(out[:n], grid[:n], prep.L, prep, ctrl, diverged, t_div, before,
                       after)


def _dop853_message(model, prep, i, t_bad, before, after, solver_message) -> str:
    if model is None:
        return f"the DOP853 integration failed at t = {t_bad:.4g} s: {solver_message}"
    return _diverged_message(model, i, t_bad, before, after, float(prep.U0[i]),
                             prep.batch_size)


def _hermite(t: np.ndarray, y: np.ndarray, dydt: np.ndarray, k: int) -> np.ndarray:
    """The cubic Hermite of values ``y`` and slopes ``dydt`` (members x samples) at times
    ``t``, evaluated at ``k`` equal fractions of every interval and at the last sample: shape
    (members, (n - 1) k + 1). (scipy's CubicHermiteSpline gives the same to rounding; its
    import alone costs a simulation about 0.2 s.)"""
    h = np.diff(t)[None, :, None]
    f = (np.arange(k) / k)[None, None, :]
    y0, y1 = y[:, :-1, None], y[:, 1:, None]
    m0, m1 = dydt[:, :-1, None] * h, dydt[:, 1:, None] * h
    f2 = f * f
    f3 = f2 * f
    inner = ((2 * f3 - 3 * f2 + 1) * y0 + (f3 - 2 * f2 + f) * m0 + (3 * f2 - 2 * f3) * y1
             + (f3 - f2) * m1)
    return np.concatenate([inner.reshape(y.shape[0], -1), y[:, -1:]], axis=1)


def _spline_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Slopes at the samples of the not-a-knot cubic spline through ``y`` (members x samples,
    at least 4 samples), as scipy's CubicSpline(bc_type="not-a-knot") sets them up: the
    tridiagonal system of the continuous second derivative with the not-a-knot end rows,
    solved by elimination along the samples (the matrix depends on t alone, one for every
    member)."""
    n = t.size
    dx = np.diff(t)
    slope = np.diff(y, axis=1) / dx
    lower, diag, upper = np.zeros(n), np.zeros(n), np.zeros(n)
    rhs = np.empty_like(y)
    lower[1:-1], diag[1:-1], upper[1:-1] = dx[1:], 2.0 * (dx[:-1] + dx[1:]), dx[:-1]
    rhs[:, 1:-1] = 3.0 * (dx[1:] * slope[:, :-1] + dx[:-1] * slope[:, 1:])
    d01 = dx[0] + dx[1]
    diag[0], upper[0] = dx[1], d01
    rhs[:, 0] = ((dx[0] + 2.0 * d01) * dx[1] * slope[:, 0] + dx[0] ** 2 * slope[:, 1]) / d01
    d12 = dx[-1] + dx[-2]
    lower[-1], diag[-1] = d12, dx[-2]
    rhs[:, -1] = (dx[-1] ** 2 * slope[:, -2]
                  + (2.0 * d12 + dx[-1]) * dx[-2] * slope[:, -1]) / d12
    # Thomas elimination without pivoting: the interior rows are diagonally dominant; the
    # not-a-knot first row is not, and is checked by the caller (non-finite: scipy instead)
    c = np.empty(n)
    r = np.empty_like(y)
    c[0] = upper[0] / diag[0]
    r[:, 0] = rhs[:, 0] / diag[0]
    for i in range(1, n):
        den = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / den if i < n - 1 else 0.0
        r[:, i] = (rhs[:, i] - lower[i] * r[:, i - 1]) / den
    for i in range(n - 2, -1, -1):
        r[:, i] -= c[i] * r[:, i + 1]
    return r
