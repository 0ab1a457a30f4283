"""Motion of the ship reference point O during a captive test: nominal or measured.

Nominal motion follows ``docs/conventions.md`` (tau = t - t0, beta the drift angle, w the PMM
frequency):

==================  =======================================================================
static drift        psi = beta, u = U cos(beta), v = -U sin(beta), r = 0
static rudder       as static drift (usually beta = 0), delta constant
pure sway           y0 = -y0a sin(w tau), v = -y0a w cos(w tau), vdot = y0a w^2 sin(w tau),
                    u = U, psi = r = 0
pure yaw            psi = -psia cos(w tau), r = psia w sin(w tau), rdot = psia w^2 cos(w tau),
                    u = U, v = 0
yaw with drift      pure yaw plus v0 = -U sin(beta), u = U cos(beta), psi = beta - psia cos(w tau)
circular motion     r = U / R (R > 0 to starboard), psi = beta + r tau, u = U cos(beta),
                    v = -U sin(beta); O on a circle of radius |R|
==================  =======================================================================

Earth positions of O (for moments about a point fixed in the tank): x = U t along the carriage
for the straight-line tests (O at the earth origin at t = 0); y = y0 for pure sway;
y = -(U tan(psia)/w) sin(w tau) for the yaw tests (the lateral motion of a mechanism that keeps
the velocity tangent to the path). Records with moments about a tank-fixed point should carry
the x, y channels: the nominal positions are an idealisation.
``yaw_mechanism="tangent"`` gives the real mechanism's kinematics instead of the ideal
sinusoid: y0 = -y0a sin(w tau) with y0a = U tan(psia)/w and psi = atan(dy0/dt / U), so that
v = 0 and u = U / cos(psi); its r(t) has a ~1 % 3rd harmonic at psia = 10 deg.
``ramp = T`` starts a PMM drive from rest: the drive (y0 of pure sway and of the tangent yaw
mechanism, the yaw oscillation psi - beta of the ideal one) is multiplied by the smooth step
e = 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7, s = tau/T clipped to [0, 1], whose first three
derivatives vanish at both ends (so velocity, acceleration and the yaw acceleration of the
mechanism, which needs d3y0/dt3, are continuous); the velocities and accelerations are the
exact derivatives of the product (Leibniz rule). Records with a ramp are what a tank or CFD
start-up looks like (``pmmkit.virtual.synthetic``); steady tests have no ramp.

Measured motion (preferred when the record has it): from the channels ``x, y, psi`` (earth
position of O and heading) or ``u, v, r`` (body velocities). Velocities and accelerations come
from analytic derivatives of a weighted least-squares fit of each channel: a constant, a linear
trend and harmonics 1..7 of the PMM frequency for PMM runs, a straight line for static and
circular runs. This is the right smoother here because the motion is periodic (or steady) by
construction: the fit has no end effects, works on any time steps, filters measurement noise,
and represents a mechanism's higher harmonics (3rd, 5th) exactly, which a spline with a chosen
smoothing parameter would not. A motion that does not repeat at the stated omega, or whose
amplitude differs from the stated one, is an input error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from pmmkit.errors import InputError
from pmmkit.fitting._rows import cols_dot, dot, matmul_cols, slice_grams_t
from pmmkit.fitting.cyclefit import trapezoid_weights
from pmmkit.fitting.harmonics import fill_harmonics, harmonic_slice_grams
from pmmkit.kinds import PERIODIC_KINDS, TEST_KINDS

__all__ = ["Motion", "nominal_motion", "measured_motion", "motion_channels_present",
           "KINDS", "PERIODIC_KINDS", "MOTION_HARMONICS", "AMPLITUDE_TOLERANCE"]

KINDS = TEST_KINDS  # old name, imported by the analysis
# Harmonics used to represent a measured PMM motion (mechanisms have odd harmonics of
# relative size ~ (psia/2)^k; the 7th is below 1e-7 at psia = 10 deg).
MOTION_HARMONICS = 7
# A measured amplitude more than this far (relative) from the stated one is an input error.
AMPLITUDE_TOLERANCE = 0.05
# A measured motion whose periodic fit leaves more than this share of its RMS unexplained
# does not repeat at the stated omega.
PERIODICITY_TOLERANCE = 0.02


@dataclass(frozen=True)
class Motion:
    """Kinematics of O on a set of sample times (SI).

    Attributes
    ----------
    t : ndarray
        Times, s.
    x, y : ndarray
        Earth (tank) position of O, m.
    psi : ndarray
        Heading, rad.
    u, v : ndarray
        Body velocities of O, m/s.
    r : ndarray
        Yaw rate, rad/s.
    udot, vdot : ndarray
        Time derivatives of u and v, m/s^2.
    rdot : ndarray
        Yaw acceleration, rad/s^2.
    delta : ndarray
        Rudder angle, rad.
    source : str
        ``"nominal"`` or ``"measured"``.
    channels : tuple of str
        Record channels the motion was derived from (empty for nominal).
    t0 : float
        Phase reference of the motion, s: for measured PMM motion the t0 that puts the measured
        first harmonic in the nominal phase (drive phase offset = t0 - run.t0).
    notes : tuple of str
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    udot: np.ndarray
    vdot: np.ndarray
    rdot: np.ndarray
    delta: np.ndarray
    source: str = "nominal"
    channels: tuple[str, ...] = ()
    t0: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def prime(self, L: float, U: float) -> dict[str, np.ndarray]:
        """Prime states with reference length L (m) and speed U (m/s).

        Returns
        -------
        Mapping
            ``v = v/U``, ``r = r L/U``, ``vdot = vdot L/U^2``, ``rdot = rdot L^2/U^2``,
            ``u = (u - U)/U``, ``udot = udot L/U^2``, ``d = delta`` (rad). Each computed when
            first read and shared for that (L, U) (do not modify the arrays).
        """
        cache = self.__dict__.setdefault("_prime_cache", {})
        key = (float(L), float(U))
        if key not in cache:
            cache[key] = _PrimeStates(self, float(L), float(U))
        return cache[key]


class _PrimeStates(Mapping):
    """The prime states of :meth:`Motion.prime`, each computed when first read: a PMM fit
    reads four of the seven (a full-length array each, and a temporary)."""

    _KEYS = ("u", "v", "r", "udot", "vdot", "rdot", "d")

    def __init__(self, motion: Motion, L: float, U: float):
        self._m, self._L, self._U = motion, L, U
        self._done: dict[str, np.ndarray] = {}

    def _make(self, key: str) -> np.ndarray:
        m, L, U = self._m, self._L, self._U
        if key == "u":
            return (m.u - U) / U
        if key == "v":
            return m.v / U
        if key == "r":
            return m.r * L / U
        if key == "udot":
            return m.udot * L / U ** 2
        if key == "vdot":
            return m.vdot * L / U ** 2
        if key == "rdot":
            return m.rdot * L ** 2 / U ** 2
        return m.delta

    def __getitem__(self, key: str) -> np.ndarray:
        out = self._done.get(key)
        if out is None:
            if key not in self._KEYS:
                raise KeyError(key)
            out = self._done[key] = self._make(key)
        return out

    def __iter__(self):
        return iter(self._KEYS)

    def __len__(self) -> int:
        return len(self._KEYS)


def _smooth_step(tau: np.ndarray, T: float) -> list[np.ndarray]:
    """The ramp e(tau) = 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7 (s = tau/T in [0, 1]) and its first
    three time derivatives (1/s, 1/s^2, 1/s^3); all three vanish at both ends."""
    s = np.clip(tau / T, 0.0, 1.0)
    inside = (tau > 0) & (tau < T)
    e = s ** 4 * (35 - 84 * s + 70 * s ** 2 - 20 * s ** 3)
    de = np.where(inside, 140 * s ** 3 * (1 - s) ** 3 / T, 0.0)
    dde = np.where(inside, 420 * s ** 2 * (1 - s) ** 2 * (1 - 2 * s) / T ** 2, 0.0)
    ddde = np.where(inside, 840 * s * (1 - s) * (5 * s ** 2 - 5 * s + 1) / T ** 3, 0.0)
    return [e, de, dde, ddde]


def _ramped(g: list[np.ndarray], e: list[np.ndarray] | None) -> list[np.ndarray]:
    """Time derivatives 0 .. len(g) - 1 of e(t) g(t) from those of g and e (Leibniz rule);
    ``e`` None: no ramp, g itself."""
    if e is None:
        return g
    # (summed from the j = 0 term, not from the integer 0, which would turn -0.0 into 0.0)
    return [sum((math.comb(k, j) * e[j] * g[k - j] for j in range(1, k + 1)), e[0] * g[k])
            for k in range(len(g))]


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise InputError(f"unknown test kind {kind!r}; expected one of {', '.join(KINDS)}",
                         key="kind")


def nominal_motion(kind: str, t: np.ndarray, *, U: float, drift: float = 0.0,
                   amplitude: float | None = None, omega: float | None = None, t0: float = 0.0,
                   rudder: float = 0.0, radius: float | None = None,
                   yaw_mechanism: str = "ideal", ramp: float = 0.0, where: str = "") -> Motion:
    """Nominal kinematics of a test kind per ``docs/conventions.md``.

    Parameters
    ----------
    kind : str
        Test kind.
    t : ndarray
        Times, s.
    U : float
        Carriage speed, m/s.
    drift : float
        Drift angle beta, deg.
    amplitude : float, optional
        y0a (m) for pure sway, psia (deg) for pure yaw and yaw with drift.
    omega : float, optional
        PMM frequency, rad/s.
    t0 : float
        Phase reference, s.
    rudder : float
        Rudder angle, deg.
    radius : float, optional
        Circular-motion radius R, m (> 0 turns to starboard).
    yaw_mechanism : {"ideal", "tangent"}
        Ideal sinusoidal yaw, or the real mechanism psi = atan(dy0/dt / U).
    ramp : float
        Ramp-up time of a PMM drive from rest at tau = 0, s (0: none; see the module
        docstring). Steady kinds ignore it.
    where : str
        Prefix for error messages.

    Returns
    -------
    Motion
    """
    _check_kind(kind)
    pre = f"{where}: " if where else ""
    t = np.asarray(t, dtype=float)
    tau = t - t0
    # one shared, read-only array of zeros for every state that vanishes (no copies)
    z = np.zeros(t.size)
    z.flags.writeable = False
    beta = math.radians(drift)
    delta = _const(z, math.radians(rudder))
    cb, sb = math.cos(beta), math.sin(beta)
    # O passes the earth origin at t = 0 (x = U t): the earth position only matters for
    # moments about a tank-fixed point, and a record with such moments should carry x, y.
    base = dict(t=t, x=U * t, y=z, psi=_const(z, beta), u=_const(z, U * cb),
                v=_const(z, 0.0 - U * sb), r=z, udot=z, vdot=z, rdot=z, delta=delta,
                source="nominal", t0=t0)
    if kind in PERIODIC_KINDS:
        drive = _pmm_drive(kind, tau, omega=omega, t0=t0, amplitude=amplitude, ramp=ramp,
                           pre=pre)
    if kind == "pure_sway":
        a = amplitude
        s, c, e = drive.s, drive.c, drive.e
        y, v, vdot = _ramped([-a * s, -a * omega * c, a * omega ** 2 * s], e)
        base.update(y=y, v=v, vdot=vdot, u=_const(z, U), psi=z)
    elif kind in ("pure_yaw", "yaw_drift"):
        if yaw_mechanism == "ideal":
            base.update(_ideal_yaw(drive, U=U, beta=beta, amplitude=amplitude, omega=omega))
        elif yaw_mechanism == "tangent":
            base.update(_tangent_yaw(drive, U=U, beta=beta, amplitude=amplitude, omega=omega))
        else:
            raise InputError(f"{pre}yaw_mechanism must be 'ideal' or 'tangent', got "
                             f"{yaw_mechanism!r}")
    elif kind == "circular_motion":
        if radius is None or radius == 0 or not math.isfinite(radius):
            raise InputError(f"{pre}circular_motion needs a non-zero radius (m)", key="radius")
        r = U / radius
        chi = r * t  # course angle; O on the circle through the earth origin at t = 0
        base.update(r=_const(z, r), psi=beta + chi, x=radius * np.sin(chi),
                    y=radius * (1.0 - np.cos(chi)))
    motion = Motion(**base)
    if kind in PERIODIC_KINDS:
        motion.__dict__["_trig"] = drive.trig
    return motion


def _const(z: np.ndarray, value: float) -> np.ndarray:
    """``value`` on every sample: the shared zeros ``z`` for 0, else a new array."""
    return z if value == 0.0 else np.full(z.size, value)


@dataclass(frozen=True)
class _Drive:
    """sin and cos of w tau of a PMM drive, its ramp (None: none) and the trig cache."""

    s: np.ndarray
    c: np.ndarray
    e: list | None
    trig: tuple


def _pmm_drive(kind, tau, *, omega, t0, amplitude, ramp, pre) -> _Drive:
    """The checked drive of a PMM run: sin(w tau), cos(w tau) and the ramp e(tau)."""
    if omega is None or not omega > 0:
        raise InputError(f"{pre}{kind} needs omega > 0 (rad/s)", key="omega")
    if amplitude is None or not amplitude > 0:
        raise InputError(f"{pre}{kind} needs amplitude > 0 "
                         f"({'m' if kind == 'pure_sway' else 'deg'})", key="amplitude")
    s, c = np.sin(omega * tau), np.cos(omega * tau)
    trig = ((omega, t0), c, s)  # reused by the harmonic fit of the same samples
    if not (ramp >= 0 and math.isfinite(ramp)):
        raise InputError(f"{pre}ramp must be >= 0 (s), got {ramp!r}", key="ramp")
    e = _smooth_step(tau, ramp) if ramp > 0 else None
    return _Drive(s, c, e, trig)


def _ideal_yaw(drive: _Drive, *, U, beta, amplitude, omega) -> dict:
    """psi, r, rdot (rad, rad/s, rad/s^2) and y (m) of the ideal sinusoidal yaw drive."""
    s, c, e = drive.s, drive.c, drive.e
    pa = math.radians(amplitude)
    y0a = U * math.tan(pa) / omega
    dpsi, r, rdot = _ramped([-pa * c, pa * omega * s, pa * omega ** 2 * c], e)
    y = _ramped([-y0a * s], e)[0]
    return dict(psi=beta + dpsi, r=r, rdot=rdot, y=y)


def _tangent_yaw(drive: _Drive, *, U, beta, amplitude, omega) -> dict:
    """The states of the real yaw mechanism psi = atan(dy0/dt / U) (SI, rad)."""
    s, c, e = drive.s, drive.c, drive.e
    pa = math.radians(amplitude)
    # y0 = -y0a sin(w tau); q = dy0/dt / U; psi = atan(q); r = q'/(1+q^2);
    # rdot = q''/(1+q^2) - 2 q q'^2/(1+q^2)^2; v = 0, u = U sqrt(1+q^2).
    A = math.tan(pa)
    # y0/U and its derivatives q, q', q''
    _, q, q1, q2 = _ramped([-(A / omega) * s, -A * c, A * omega * s, A * omega ** 2 * c], e)
    y = _ramped([-(A * U / omega) * s], e)[0]
    den = 1.0 + q * q
    speed = U * np.sqrt(den)  # along the path, at drift beta to the heading
    dspeed = U * q * q1 / np.sqrt(den)
    cb, sb = math.cos(beta), math.sin(beta)
    return dict(psi=beta + np.arctan(q), r=q1 / den,
                rdot=q2 / den - 2.0 * q * q1 ** 2 / den ** 2,
                y=y, u=speed * cb, v=-speed * sb, udot=dspeed * cb, vdot=-dspeed * sb)


def motion_channels_present(kind: str, channels: Mapping) -> tuple[str, ...]:
    """The record channels that define the measured motion of a test kind (may be empty)."""
    _check_kind(kind)
    if {"u", "v", "r"} <= set(channels):
        return ("u", "v", "r") + (("psi",) if "psi" in channels else ())
    key = {"pure_sway": ("y",), "pure_yaw": ("psi",), "yaw_drift": ("psi",),
           "circular_motion": ("psi",), "static_drift": ("psi",), "static_rudder": ("psi",)}[kind]
    if not any(k in channels for k in key):
        return ()
    return tuple(k for k in ("x", "y", "psi") if k in channels)


class _Basis:
    """Constant, linear trend and harmonics 1..K of w (t - t0) on fixed samples, with the
    weighted normal equations factored once (shared by all motion channels of a run).

    The regressors are stored as contiguous rows R (2 + 2K, n): 1, t - t_mid, cos(k w tau)
    (k = 1..K), sin(k w tau) (k = 1..K)."""

    def __init__(self, t, w, omega, t0, n_harm, trig=None):
        self.n = n_harm
        self.kw = omega * np.arange(1, n_harm + 1)
        n = t.size
        R = np.empty((2 + 2 * n_harm, n))
        R[0] = 1.0
        np.subtract(t, 0.5 * (t[0] + t[-1]), out=R[1])
        if n_harm:  # (as harmonic_rows: the same numbers)
            fill_harmonics(t, omega, t0, R[2:2 + n_harm], R[2 + n_harm:], trig)
        self.R = R
        self.tc = R[1]
        self.w = w
        self.wsum = float(w.sum())
        # (the harmonic block from sums of harmonics: 4 weighted rows, not 2 + 2K)
        G = (harmonic_slice_grams(R, w, (0, n), 0, range(2, 2 + n_harm),
                                  range(2 + n_harm, 2 + 2 * n_harm))[0] if n_harm
             else slice_grams_t(R, w, (0, n))[0])
        d = np.sqrt(np.diag(G))
        self.Ginv = np.linalg.pinv(G / np.outer(d, d)) / np.outer(d, d)

    def fit(self, y) -> "_SmoothFit":
        y = np.asarray(y, dtype=float)
        return _SmoothFit(self, self.Ginv @ cols_dot(self.R, self.w * y), y)


class _SmoothFit:
    """A motion channel represented on a :class:`_Basis`, with analytic time derivatives."""

    def __init__(self, basis: _Basis, coef: np.ndarray, y: np.ndarray):
        self.b = basis
        self.coef = coef
        n = basis.n
        self.a, self.bs = coef[2:2 + n], coef[2 + n:2 + 2 * n]
        self.y = y

    @property
    def resid_rms(self) -> float:
        """Weighted RMS of the channel minus its fit (same units)."""
        resid = self.y - matmul_cols(self.coef[None, :], self.b.R)[0]
        return math.sqrt(dot(self.b.w, resid * resid) / self.b.wsum)

    @property
    def signal_rms(self) -> float:
        """Weighted RMS of the channel about its mean."""
        w, wsum = self.b.w, self.b.wsum
        dev = self.y - dot(w, self.y) / wsum
        return math.sqrt(dot(w, dev * dev) / wsum)

    def _row(self, order: int) -> np.ndarray:
        """Coefficients on the basis rows of the value or a time derivative."""
        b = self.b
        v = np.zeros(self.coef.size)
        if order == 0:
            return self.coef
        if order == 1:
            v[0] = self.coef[1]
            v[2:2 + b.n] = b.kw * self.bs
            v[2 + b.n:] = -b.kw * self.a
            return v
        k2 = b.kw ** 2
        v[2:2 + b.n] = -k2 * self.a
        v[2 + b.n:] = -k2 * self.bs
        return v

    def __call__(self, t=None, order=0):
        """Value (order 0), first or second time derivative on the basis samples."""
        if order >= 2 and not self.b.n:
            return np.zeros(self.b.R.shape[1])
        return matmul_cols(self._row(order)[None, :], self.b.R)[0]

    def derivatives(self, orders=(0, 1, 2)) -> list[np.ndarray]:
        """Several of :meth:`__call__` in one pass over the basis rows."""
        out = matmul_cols(np.stack([self._row(o) for o in orders]), self.b.R)
        return list(out)

    def harmonic(self, k):
        """(cos, sin) coefficients of harmonic k of w (t - t0)."""
        return float(self.a[k - 1]), float(self.bs[k - 1])


def _dominant_frequency(t, y, omega) -> float:
    # deferred: scipy.signal is needed by measured motion only
    from scipy.signal import lombscargle

    freqs = np.linspace(0.2 * omega, 4.0 * omega, 2000)
    p = lombscargle(t, y - y.mean(), freqs)
    return float(freqs[int(np.argmax(p))])


def measured_motion(kind: str, t: np.ndarray, channels: Mapping[str, np.ndarray], *, U: float,
                    drift: float = 0.0, amplitude: float | None = None,
                    omega: float | None = None, t0: float = 0.0, rudder: float = 0.0,
                    radius: float | None = None, window: tuple[float, float] | None = None,
                    where: str = "") -> Motion:
    """Kinematics of O from the record's motion channels, checked against the stated motion.

    Parameters
    ----------
    kind : str
        Test kind.
    t : ndarray
        Sample times of the analysis window, s.
    channels : mapping
        Record channels on ``t`` (SI): any of ``x, y, psi`` (earth position, heading) or
        ``u, v, r`` (body velocities), optionally ``delta``.
    U, drift, amplitude, omega, t0, rudder, radius
        The run's stated motion (see :func:`nominal_motion`); channels missing from the
        record are taken from it.
    window : (float, float), optional
        Window ends for the trapezoid weights, s.
    where : str
        Prefix for error messages.

    Returns
    -------
    Motion
        With ``source="measured"`` and ``t0`` the phase that aligns the measured first
        harmonic with the nominal one.

    Raises
    ------
    InputError
        Motion that does not repeat at omega, or whose amplitude is not the stated one.
    """
    _check_kind(kind)
    pre = f"{where}: " if where else ""
    t = np.asarray(t, dtype=float)
    nom = nominal_motion(kind, t, U=U, drift=drift, amplitude=amplitude, omega=omega, t0=t0,
                         rudder=rudder, radius=radius, where=where)
    used = motion_channels_present(kind, channels)
    if not used:
        raise InputError(f"{pre}the record has no motion channels for {kind} "
                         "(need y or psi, or u, v and r)")
    w = trapezoid_weights(t, *(window or (None, None)))
    smooth = _ChannelSmoother(kind, t, w, channels, omega, t0, nom, pre)
    out = {"delta": (np.asarray(channels["delta"], dtype=float) if "delta" in channels
                     else nom.delta)}
    if "u" in used:
        states, (fchk, chk_name) = _from_velocities(smooth, kind, t, channels, nom)
    else:
        states, (fchk, chk_name) = _from_positions(smooth, kind, t, channels, nom, U=U,
                                                   amplitude=amplitude, omega=omega, t0=t0)
    out.update(states)
    t0_meas, notes = t0, []
    if smooth.periodic and fchk is not None:
        t0_meas, notes = _stated_amplitude_and_phase(kind, fchk, chk_name, amplitude, omega,
                                                     t0, pre)
    if smooth.periodic:
        _check_pmm(kind, out, channels, used, w, smooth.basis, U, drift, amplitude, pre)
    else:
        _check_static(kind, out, U, drift, rudder, radius, pre)
    motion = Motion(t=t, x=out["x"], y=out["y"], psi=out["psi"], u=out["u"], v=out["v"],
                    r=out["r"], udot=out["udot"], vdot=out["vdot"], rdot=out["rdot"],
                    delta=out["delta"], source="measured",
                    channels=used + (("delta",) if "delta" in channels else ()), t0=t0_meas,
                    notes=tuple(notes))
    if "_trig" in nom.__dict__:  # cos, sin of w (t - t0) on these samples, for the harmonic fit
        motion.__dict__["_trig"] = nom.__dict__["_trig"]
    return motion


class _ChannelSmoother:
    """The motion channels of one run fitted on one shared :class:`_Basis` (harmonics of
    omega for PMM runs, a straight line otherwise), the PMM channel checked for periodicity."""

    def __init__(self, kind, t, w, channels, omega, t0, nom: Motion, pre: str):
        self.periodic = kind in PERIODIC_KINDS
        n_harm = 0
        if self.periodic:
            periods = omega * (t[-1] - t[0]) / (2 * math.pi)
            spp = t.size / max(periods, 1e-300)  # samples per period
            n_harm = int(max(1, min(MOTION_HARMONICS, (spp - 4) // 2)))
        self.basis = _Basis(t, w, omega if self.periodic else 1.0, t0, n_harm,
                            trig=nom.__dict__.get("_trig"))
        self.t, self.channels, self.omega, self.pre = t, channels, omega, pre
        # the channel that carries the PMM motion is checked for periodicity at omega (the
        # others, e.g. u in pure sway or v in pure yaw, need not oscillate)
        self.key_channel = {"pure_sway": ("y", "v"), "pure_yaw": ("psi", "r"),
                            "yaw_drift": ("psi", "r")}.get(kind, ())

    def __call__(self, name: str) -> _SmoothFit:
        """The fit of channel ``name``; raise if the PMM channel does not repeat at omega."""
        y = np.asarray(self.channels[name], dtype=float)
        f = self.basis.fit(y)
        if self.periodic:
            sig = f.signal_rms if name in self.key_channel else 0.0
            if sig > 0 and f.resid_rms > PERIODICITY_TOLERANCE * sig:
                omega = self.omega
                wm = _dominant_frequency(self.t, y, omega)
                raise InputError(
                    f"{self.pre}the measured motion channel {name!r} does not repeat at omega "
                    f"= {omega:.5g} rad/s (a periodic fit leaves "
                    f"{100 * f.resid_rms / sig:.1f} % of it unexplained; its dominant "
                    f"frequency is {wm:.4g} rad/s): check "
                    "omega/period of the run", key="omega")
        return f


def _from_velocities(smooth: _ChannelSmoother, kind, t, channels, nom: Motion):
    """States from the body velocity channels u, v, r (heading from psi, else r integrated),
    and the (fit, name) of the channel whose amplitude and phase are checked."""
    fu, fv, fr = smooth("u"), smooth("v"), smooth("r")
    (u0, u1), (v0, v1), (r0, r1) = (f.derivatives((0, 1)) for f in (fu, fv, fr))
    out = dict(u=u0, v=v0, r=r0, udot=u1, vdot=v1, rdot=r1)
    if "psi" in channels:
        out["psi"] = np.asarray(channels["psi"], dtype=float)
    else:
        # integrate r (cumulative trapezoid) from the nominal heading at the first sample
        # deferred: scipy.integrate is needed by velocity channels only
        from scipy.integrate import cumulative_trapezoid
        out["psi"] = nom.psi[0] + cumulative_trapezoid(out["r"], t, initial=0.0)
    out.update(x=nom.x, y=nom.y)
    if not smooth.periodic:
        return out, (None, None)
    return out, ((fv, "v") if kind == "pure_sway" else (fr, "r"))


def _from_positions(smooth: _ChannelSmoother, kind, t, channels, nom: Motion, *, U,
                    amplitude, omega, t0):
    """States from the position channels x, y, psi (those missing as stated), and the
    (fit, name) of the channel whose amplitude and phase are checked."""
    fx = smooth("x") if "x" in channels else None
    fy = smooth("y") if "y" in channels else None
    fp = smooth("psi") if "psi" in channels else None
    psi, r, rdot = fp.derivatives() if fp is not None else (nom.psi, nom.r, nom.rdot)
    if fx is None and fy is None and kind not in ("static_drift", "static_rudder"):
        # heading only in a PMM or rotating-arm test: body velocities as stated (v = 0,
        # or v0), yaw rate from the channel. (In a straight-line static test the heading
        # is the drift angle: the carriage branch gives v = -U sin(psi).)
        u, v, udot, vdot = nom.u, nom.v, nom.udot, nom.vdot
    else:
        u, v, udot, vdot = _carriage_velocities(kind, t, fx, fy, psi, r, U=U,
                                                amplitude=amplitude, omega=omega, t0=t0)
    out = dict(u=u, v=v, r=r, udot=udot, vdot=vdot, rdot=rdot, psi=np.asarray(
        channels["psi"], dtype=float) if "psi" in channels else psi)
    out["x"] = np.asarray(channels["x"], dtype=float) if "x" in channels else nom.x
    out["y"] = np.asarray(channels["y"], dtype=float) if "y" in channels else nom.y
    if not smooth.periodic:
        return out, (None, None)
    if kind == "pure_sway":
        return out, ((fy, "y") if fy is not None else (None, None))
    return out, ((fp, "psi") if fp is not None else (None, None))


def _carriage_velocities(kind, t, fx, fy, psi, r, *, U, amplitude, omega, t0):
    """Body velocities u, v (m/s) and their rates (m/s^2) of O from the earth velocity of the
    carriage (x, y fits, or as stated) rotated by the heading psi."""
    # carriage at U along x unless x is measured; y as stated unless measured
    xd, xdd = (fx.derivatives((1, 2)) if fx is not None
               else (np.full(t.size, float(U)), np.zeros(t.size)))
    if fy is not None:
        yd, ydd = fy.derivatives((1, 2))
    else:
        yd, ydd = _nominal_y_derivatives(kind, t, U, amplitude, omega, t0)
    c, s = np.cos(psi), np.sin(psi)
    u = xd * c + yd * s
    v = -xd * s + yd * c
    # d/dt of the rotation: udot = (xdd c + ydd s) + r v, vdot = (-xdd s + ydd c) - r u
    udot = xdd * c + ydd * s + r * v
    vdot = -xdd * s + ydd * c - r * u
    return u, v, udot, vdot


def _stated_amplitude_and_phase(kind, fchk: _SmoothFit, chk_name, amplitude, omega, t0, pre
                                ) -> tuple[float, list[str]]:
    """Check the first-harmonic amplitude of the PMM channel against the stated one; return
    the t0 (s) that puts it in the nominal phase, and a note of a drive phase offset."""
    a, b = fchk.harmonic(1)
    amp = math.hypot(a, b)
    if kind == "pure_sway":
        stated = amplitude * (omega if chk_name == "v" else 1.0)
        unit = "m/s" if chk_name == "v" else "m"
    else:
        stated = math.radians(amplitude) * (omega if chk_name == "r" else 1.0)
        unit = "rad/s" if chk_name == "r" else "rad"
    if not abs(amp - stated) <= AMPLITUDE_TOLERANCE * stated:
        shown = (f"{math.degrees(amp):.4g} deg vs amplitude = {amplitude:g} deg"
                 if chk_name == "psi" else f"{amp:.4g} {unit} vs {stated:.4g} {unit} "
                 f"stated (amplitude = {amplitude:g})")
        raise InputError(f"{pre}the measured {chk_name} amplitude differs from the stated one "
                         f"by {100 * abs(amp / stated - 1):.1f} % ({shown}): check amplitude "
                         "and omega of the run", key="amplitude")
    # phase that puts the measured first harmonic in the nominal phase
    if kind == "pure_sway":
        # y = -R sin(w(tau - D)) -> a = R sin(wD), b = -R cos(wD); v = -R w cos(w(tau - D))
        wD = math.atan2(a, -b) if chk_name == "y" else math.atan2(-b, -a)
    else:
        # psi = -R cos(w(tau - D)) -> a = -R cos(wD), b = -R sin(wD); r = R w sin(w(tau - D))
        wD = math.atan2(-b, -a) if chk_name == "psi" else math.atan2(-a, b)
    notes = []
    if abs(wD) > math.radians(1.0):
        notes.append(f"drive phase offset {math.degrees(wD):.2f} deg from the nominal motion")
    return t0 + wD / omega, notes


def _check_pmm(kind, out, channels, used, w, basis: _Basis, U, drift, amplitude, pre):
    """PMM tests: the measured mean drift, mean heading and sway velocity must match the
    stated motion."""
    # the mean drift of a PMM run is the stated one (0 for pure sway and pure yaw)
    stated_drift = drift if kind == "yaw_drift" else 0.0
    _check_drift(out, stated_drift, pre)
    if "psi" in channels and "u" not in used:
        # the heading oscillates about the drift angle (carriage along x)
        mean_psi = dot(w, out["psi"]) / float(w.sum())
        mean_psi = round(math.degrees(mean_psi), 4) + 0.0
        if abs(mean_psi - stated_drift) > 0.25 + AMPLITUDE_TOLERANCE * abs(stated_drift):
            raise InputError(f"{pre}the measured heading psi oscillates about "
                             f"{mean_psi:.3g} deg, not about the drift angle "
                             f"{stated_drift:g} deg: check the run's drift and the psi "
                             "channel (heading = drift + yaw oscillation)", key="drift")
    if kind != "pure_sway" and ({"y", "v"} & set(used)):
        # in a yaw test the velocity follows the heading: no oscillating sway velocity
        a1, b1 = basis.fit(out["v"]).harmonic(1)
        scale = U * math.sin(math.radians(amplitude))
        if math.hypot(a1, b1) > AMPLITUDE_TOLERANCE * scale:
            raise InputError(
                f"{pre}the measured motion has a sway velocity v oscillating with amplitude "
                f"{math.hypot(a1, b1):.3g} m/s ({100 * math.hypot(a1, b1) / scale:.0f} % of "
                f"U sin(psia)); in a yaw test the path follows the heading (dy0/dt = U tan "
                "psi): check the y (lateral position of O) and psi channels", key="amplitude")


def _nominal_y_derivatives(kind, t, U, amplitude, omega, t0):
    """dy0/dt and d2y0/dt2 of the stated lateral motion (m/s, m/s^2)."""
    z = np.zeros(t.size)
    tau = t - t0
    if kind == "pure_sway":
        a = amplitude
        return -a * omega * np.cos(omega * tau), a * omega ** 2 * np.sin(omega * tau)
    if kind in ("pure_yaw", "yaw_drift"):
        y0a = U * math.tan(math.radians(amplitude)) / omega
        return -y0a * omega * np.cos(omega * tau), y0a * omega ** 2 * np.sin(omega * tau)
    return z, z


def _check_drift(out, drift, pre):
    """The mean drift angle atan2(-v, u) of the measured motion must be the stated one."""
    beta = math.atan2(-float(np.mean(out["v"])), float(np.mean(out["u"])))
    beta_m = round(math.degrees(beta), 4) + 0.0
    if abs(beta_m - drift) > 0.25 + AMPLITUDE_TOLERANCE * abs(drift):
        raise InputError(f"{pre}the measured drift angle is {beta_m:.3g} deg, not drift = "
                         f"{drift:g} deg: check the run's drift (beta, v = -U sin beta) and the "
                         "heading channel psi (heading = drift + yaw oscillation)", key="drift")


def _check_static(kind, out, U, drift, rudder, radius, pre):
    """Steady tests: measured drift, rate and rudder must match the stated ones."""
    _check_drift(out, drift, pre)
    if kind == "circular_motion":
        r_m = float(np.mean(out["r"]))
        r_s = U / radius
        if abs(r_m - r_s) > AMPLITUDE_TOLERANCE * abs(r_s):
            raise InputError(f"{pre}the measured yaw rate {r_m:.4g} rad/s differs from U/R = "
                             f"{r_s:.4g} rad/s (radius = {radius:g} m)", key="radius")
    d_m = math.degrees(float(np.mean(out["delta"])))
    if abs(d_m - rudder) > 0.25 + AMPLITUDE_TOLERANCE * abs(rudder):
        raise InputError(f"{pre}the measured rudder angle is {d_m:.3g} deg, not rudder = "
                         f"{rudder:g} deg", key="rudder")
