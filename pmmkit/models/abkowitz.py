"""Abkowitz (Taylor-expansion) 3-DOF model in the SNAME L^2 prime system.

Forces are polynomials in the non-dimensional perturbation speed, sway velocity, yaw rate and
rudder angle, made non-dimensional with the *instantaneous* total speed U = sqrt(u^2 + v^2)::

    du' = (u - U0)/U,  v' = v/U,  r' = r L/U,  delta (rad, > 0 turns to starboard)
    X = 0.5 rho L^2 U^2 X'(du', v', r', delta),  Y likewise,  N = 0.5 rho L^3 U^2 N'(...)

Prime speed. ``prime_speed="carriage"`` states that the table is in the normalisation of
captive tests instead, the one ``pmmkit analyze`` reports (``docs/conventions.md``, "Which
speed U"): every state and force is made non-dimensional with a fixed speed U_c, the carriage
speed of a captive run, which :meth:`AbkowitzModel.prepare` takes as ``carriage_speed``
(default: the approach speed U0, which is Abkowitz's own expansion about U0 in a simulation)::

    du' = (u - U0)/U_c,  v' = v/U_c,  r' = r L/U_c,  X = 0.5 rho L^2 U_c^2 X'(du', v', r', delta)

The two differ where the total speed of O differs from the carriage speed: in pure sway
(U = U_c sqrt(1 + v'^2)) and in the real yaw mechanism (U = U_c / cos(psi - beta)).
:mod:`pmmkit.virtual.synthetic` evaluates a derivative set as such a model.

Derivative names follow ``docs/conventions.md`` (``Xu``, ``Xuu``, ``Xvv``, ``Xvr``, ``Xdd``, ``Yv``,
``Yuv``, ``Ydd d`` ...), "u" standing for du'. Acceleration derivatives go to the mass matrix::

    m11 = m - Xudot, m22 = m - Yvdot, m23 = m xG - Yrdot, m32 = m xG - Nvdot, m33 = Iz - Nrdot

Rigid-body Coriolis terms. pmmkit derivatives are hydrodynamic only (``docs/conventions.md``), so
the equations add them: FX = X + m (v r + xG r^2), FY = Y - m u r, FN = N - m xG u r. Some published
tables (the Mariner as tabulated by Fossen) fold them into Xvr (= m'), Yr, Nr (as a PMM measures
Yr - m'): the model-file flag ``rigid_body_in_derivatives: true`` then adds nothing, so they are
never counted twice.

Surge balance. With ``surge_balance: true`` (default) the constant surge term X'(0, 0, 0, 0)
(e.g. a resistance ``X0``) is balanced by a constant thrust T0 = -X0' 0.5 rho L^2 U0^2 (a
propeller at fixed revolutions, its thrust taken independent of speed), so the ship holds U0 on
a straight course at zero rudder and slows to a finite speed in a turn; speed-dependent terms
(Xu, Xuu ...) act on the perturbation.

Rudder sign. A table whose positive rudder turns the ship to port is converted on load
(``rudder_sign: "port_positive"``): every term odd in delta changes sign.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from pmmkit import _validate
from pmmkit.conventions import denominator, parse_name
from pmmkit.errors import InputError
from pmmkit.models.base import (ManoeuvringModel, Operation, Prepared, check_keys, check_speed,
                                forces_of_stacked, number)
from pmmkit.models.terms import MAX_COEFFICIENT, Polynomial
from pmmkit.ship import Ship

__all__ = ["AbkowitzModel", "MASS_TERMS", "PRIME_SPEEDS", "COMPOSITIONS", "RUDDER_INFLOW_KEYS",
           "check_rudder_inflow", "flip_rudder_sign", "rigid_body_terms"]

MASS_TERMS = ("Xudot", "Yvdot", "Yrdot", "Nvdot", "Nrdot")
_VARIABLES = ("u", "v", "r", "d")
ABKOWITZ_KEYS = ("derivatives", "scale_factor", "rudder_sign", "rigid_body_in_derivatives",
                 "surge_balance", "prime_speed", "composition", "rudder_inflow")
#: Speeds that make the states and forces prime (module docstring).
PRIME_SPEEDS = ("total", "carriage")
#: What the velocity derivatives (Yv, Nv, Yr, Nr ...) of a model hold: ``whole_ship`` the
#: hull's, the rudder's and the propeller's shares together (captive tests with the rudder and
#: propeller fitted); ``hull_and_rudder`` the hull's alone, the rudder acting through the delta
#: terms only (its inflow in drift and yaw not modelled).
COMPOSITIONS = ("whole_ship", "hull_and_rudder")
#: Keys of ``rudder_inflow``: the flow straightening gamma_R, the effective rudder position
#: l'_R = l_R / L (negative aft) and the rudder's inflow speed u_R / U at the design point.
RUDDER_INFLOW_KEYS = ("gamma_R", "l_R", "uR_over_U")


def flip_rudder_sign(derivatives: Mapping[str, object]) -> dict[str, object]:
    """Change the sign convention of delta: terms odd in delta change sign.

    Parameters
    ----------
    derivatives : mapping
        Derivative name -> value.

    Returns
    -------
    dict
        Canonical names -> values for ``delta_new = -delta_old``.
    """
    out = {}
    for k, v in derivatives.items():
        t = parse_name(k)
        odd = t.states.count("d") % 2 == 1
        out[t.name] = -np.asarray(v) if odd else v
    return out


def rigid_body_terms(m_prime: float, xG_prime: float) -> dict[str, float]:
    """The rigid-body terms that a table with ``rigid_body_in_derivatives`` has folded in.

    Folded-in value = hydrodynamic value + this, for FX = X + m (v r + xG r^2), FY = Y - m u r,
    FN = N - m xG u r written with u' = 1 + du': Xvr + m', Xrr + m' xG', Yr - m', Yur - m',
    Nr - m' xG', Nur - m' xG'. (Exactly, u = U0 + du, while the prime form gives U + du: the
    two differ by m (U - U0) r, second order in the perturbation.)
    """
    return {"Xvr": m_prime, "Xrr": m_prime * xG_prime, "Yr": -m_prime, "Yur": -m_prime,
            "Nr": -m_prime * xG_prime, "Nur": -m_prime * xG_prime}


def check_rudder_inflow(value: Mapping | None) -> dict | None:
    """A rudder-inflow table (:data:`RUDDER_INFLOW_KEYS`) checked: gamma_R >= 0, l'_R finite,
    u_R / U > 0 (default 1); None stays None.

    Raises
    ------
    InputError
        Not a table, an unknown key, a missing gamma_R or l_R, a value out of range.
    """
    if value is None:
        return None
    table = _validate.as_table(value, "abkowitz.rudder_inflow")
    _validate.check_keys(table, RUDDER_INFLOW_KEYS, prefix="abkowitz.rudder_inflow.")
    out = {}
    for key in ("gamma_R", "l_R"):
        if key not in table:
            raise InputError(f"missing key {key!r} (a number)",
                             key=f"abkowitz.rudder_inflow.{key}")
    out["gamma_R"] = _validate.number(table["gamma_R"], "abkowitz.rudder_inflow.gamma_R",
                                      nonnegative=True)
    out["l_R"] = _validate.number(table["l_R"], "abkowitz.rudder_inflow.l_R")
    out["uR_over_U"] = _validate.number(table.get("uR_over_U", 1.0),
                                        "abkowitz.rudder_inflow.uR_over_U", positive=True)
    return out


def _abkowitz_forces(u, v, r, U, prime, thrust, const):
    """(FX, FY, FN) from the prime expansions: scaled by the instantaneous speed, plus the
    balancing thrust (N), and the rigid-body terms added unless the table holds them."""
    qX, L, m, xG, rigid = const
    U2 = U * U
    X = qX * U2 * prime[0] + thrust
    Y = qX * U2 * prime[1]
    N = qX * L * U2 * prime[2]
    if rigid:
        return X + m * (v * r + xG * r * r), Y - m * u * r, N - m * xG * u * r
    return X, Y, N


class AbkowitzModel(ManoeuvringModel):
    """Abkowitz model; see the module docstring.

    Parameters
    ----------
    name, ship, operation, source, notes
        See :class:`~pmmkit.models.base.ManoeuvringModel`.
    derivatives : mapping
        SNAME L^2-prime derivatives, delta > 0 to starboard, including the acceleration
        derivatives of :data:`MASS_TERMS` (missing ones are 0).
    rigid_body_in_derivatives : bool
        True when Xvr, Yr, Nr (...) already contain the rigid-body terms.
    surge_balance : bool
        Balance the constant surge term so that U0 holds on a straight course.
    prime_speed : {"total", "carriage"}
        The speed that makes states and forces prime: the instantaneous total speed (default)
        or the fixed carriage speed of a captive-test table (module docstring).
    composition : {"whole_ship", "hull_and_rudder"}
        What the velocity derivatives hold (:data:`COMPOSITIONS`); a model file that does not
        say is ``whole_ship``.
    rudder_inflow : mapping, optional
        The rudder's inflow in drift and yaw, ``gamma_R``, ``l_R`` (l'_R) and ``uR_over_U``
        (default 1): what gives the rudder's share of Yv, Nv, Yr, Nr from Yd, Nd
        (:func:`pmmkit.model_building.build.rudder_share`).
    """

    kind = "abkowitz"
    required = ("Yv", "Nv", "Yr", "Nr", "Yd", "Nd")

    def __init__(self, name: str, ship: Ship, operation: Operation, derivatives: Mapping,
                 rigid_body_in_derivatives: bool = False, surge_balance: bool = True,
                 source: str = "", notes: str = "", prime_speed: str = "total",
                 composition: str = "whole_ship", rudder_inflow: Mapping | None = None):
        super().__init__(name, ship, operation, source, notes)
        if composition not in COMPOSITIONS:
            raise InputError(f"composition must be one of {', '.join(COMPOSITIONS)}, got "
                             f"{composition!r}", key="abkowitz.composition")
        self.composition = composition
        self.rudder_inflow = check_rudder_inflow(rudder_inflow)
        if prime_speed not in PRIME_SPEEDS:
            raise InputError(f"prime_speed must be one of {', '.join(PRIME_SPEEDS)}, got "
                             f"{prime_speed!r}", key="abkowitz.prime_speed")
        self.prime_speed = prime_speed
        ders = {}
        for k, v in derivatives.items():
            try:
                ders[parse_name(str(k)).name] = v
            except InputError as exc:
                raise InputError(exc.reason, key=f"abkowitz.derivatives.{k}") from None
        self.mass_terms = {k: np.asarray(ders.pop(k, 0.0), dtype=float) for k in MASS_TERMS}
        for k, v in self.mass_terms.items():
            if not np.all(np.isfinite(v)) or np.any(np.abs(v) > MAX_COEFFICIENT):
                raise InputError(f"{k} = {v.tolist()} is not an added-mass derivative: a finite "
                                 f"number of magnitude at most {MAX_COEFFICIENT:g} is expected "
                                 "(prime system; a unit or scale error?)",
                                 key=f"abkowitz.derivatives.{k}")
        bad = [k for k in ders if k.endswith("dot") or "dot" in k]
        if bad:
            raise InputError(f"acceleration derivative {bad[0]!r} is not part of the 3-DOF "
                             f"model (supported: {', '.join(MASS_TERMS)})",
                             key=f"abkowitz.derivatives.{bad[0]}")
        self.poly = Polynomial(ders, _VARIABLES, where="abkowitz.derivatives")
        self.rigid_body_in_derivatives = bool(rigid_body_in_derivatives)
        self.surge_balance = bool(surge_balance)
        # Rows of the constant X terms (balanced by thrust).
        self._x_const = [n for n in self.poly.names if parse_name(n).force == "X"
                         and not parse_name(n).states]

    @property
    def derivatives(self) -> dict[str, object]:
        """All derivatives (polynomial and acceleration terms), canonical names."""
        out = self.poly.as_dict()
        out.update({k: (float(v) if np.ndim(v) == 0 else v) for k, v in self.mass_terms.items()})
        return out

    def missing(self, names) -> list[str]:
        """Which of ``names`` the model does not have."""
        have = set(self.poly.names) | {k for k, v in self.mass_terms.items() if np.any(v != 0)}
        return [n for n in names if n not in have]

    @property
    def batch_size(self):
        sizes = {np.size(v) for v in self.mass_terms.values() if np.ndim(v)}
        if self.poly.batch_size:
            sizes.add(self.poly.batch_size)
        if len(sizes) > 1:
            raise InputError(f"batched derivatives have different lengths {sorted(sizes)}")
        return sizes.pop() if sizes else None

    def with_values(self, **values) -> "AbkowitzModel":
        ders = self.derivatives
        for k, v in values.items():
            ders[parse_name(k).name] = v
        return AbkowitzModel(self.name, self.ship, self.operation, ders,
                             self.rigid_body_in_derivatives, self.surge_balance, self.source,
                             self.notes, self.prime_speed, self.composition, self.rudder_inflow)

    def hydrodynamic_derivatives(self) -> dict[str, object]:
        """Derivatives in the pmmkit convention (rigid-body terms taken out if folded in)."""
        ders = self.derivatives
        if self.rigid_body_in_derivatives:
            p = self.ship.prime()
            for k, extra in rigid_body_terms(p["m"], p["xG"]).items():
                ders[k] = ders.get(k, 0.0) - extra
        return ders

    def prepare(self, U0, carriage_speed=None) -> Prepared:
        """Bind to approach speeds ``U0`` (m/s, scalar or ``(n_members,)``).

        ``carriage_speed`` (m/s, scalar or ``(n_members,)``; default U0) is the speed that makes the
        states prime when ``prime_speed="carriage"``: the carriage speed of a captive run
        whose model is prepared at its design speed U0. A total-speed model takes none.
        """
        n_members = self.batch_of(U0)
        U0 = np.broadcast_to(np.asarray(U0, dtype=float), (n_members,)).copy()
        carriage = self.prime_speed == "carriage"
        if carriage_speed is not None and not carriage:
            raise InputError("a carriage speed makes the states prime only in a model with "
                             "prime_speed = 'carriage'; this one normalises with the total speed")
        Uc = U0 if carriage else None
        if carriage and carriage_speed is not None:
            check_speed(carriage_speed, "carriage speed")
            Uc = np.broadcast_to(np.asarray(carriage_speed, dtype=float), (n_members,)).copy()
        s = self.ship
        L, rho, m, xG = s.L, s.rho, s.mass, s.xG
        mt = {k: v * denominator(k, rho, L) for k, v in self.mass_terms.items()}
        poly = self.poly
        # Constant surge term balanced by thrust (prime value, per batch member).
        x0 = sum((poly.value(n) for n in self._x_const), 0.0) if self.surge_balance else 0.0
        const = (0.5 * rho * L ** 2, L, m, xG, not self.rigid_body_in_derivatives)
        thrust = -const[0] * U0 ** 2 * x0 * np.ones(n_members)  # N, per member

        def take(a, idx):
            return a if idx is None or np.ndim(a) == 0 else a[idx]

        rigid = const[4]
        # the constants as 0-d arrays: a Python number as operand costs a small array's
        # operation ~60 % more (pmmkit.models.mmg._batch_forces)
        qX, qXL, L0, xG0, m0 = (np.array(x) for x in (const[0], const[0] * L, L, xG, m))
        m_neg, mxG_neg = np.array(-m), np.array(-(m * xG))

        def stacked(u, v, r, delta, idx=None):
            # _abkowitz_forces on arrays as one (3, k) array, operation for operation (a - b
            # as a + (-b), products commuted): a small batch pays per numpy call
            if carriage:
                U = take(Uc, idx)
            else:
                U = u * u
                U += v * v
                U = np.sqrt(U)
            du = u - take(U0, idx)
            du /= U
            rp = r * L0
            rp /= U
            F = poly.evaluate_rows((du, v / U, rp, delta), idx)
            X, Y, N = F
            U2 = U * U
            N *= qXL * U2  # (qX L) U^2 N'
            U2 *= qX
            X *= U2
            X += take(thrust, idx)
            Y *= U2
            if rigid:
                a = v * r
                b = xG0 * r
                b *= r
                a += b
                a *= m0
                X += a
                a = m_neg * u
                a *= r
                Y += a
                a = mxG_neg * u
                a *= r
                N += a
            return F

        # what the compiled path of pmmkit.simulation reads (its forces, the same numbers)
        stacked.kernel = ("abkowitz", {
            "U0": U0, "thrust": thrust, "Uc": Uc if carriage else U0, "qX": qX, "qXL": qXL,
            "L": L0, "xG": xG0, "m": m0, "m_neg": m_neg, "mxG_neg": mxG_neg,
            "carriage": carriage, "rigid": rigid}, poly)
        forces = forces_of_stacked(stacked)

        def scalar_forces(i):
            f = poly.scalar(i)
            u0 = float(U0[i])
            ti = float(thrust[i])
            uc = float(Uc[i]) if carriage else None

            def one(u, v, r, delta):
                U = uc if carriage else math.sqrt(u * u + v * v)
                return _abkowitz_forces(u, v, r, U, f((u - u0) / U, v / U, r * L / U, delta),
                                        ti, const)
            return one

        return Prepared(batch_size=n_members, L=L, U0=U0, m11=m - mt["Xudot"], m22=m - mt["Yvdot"],
                        m23=m * xG - mt["Yrdot"], m32=m * xG - mt["Nvdot"],
                        m33=s.Iz - mt["Nrdot"], forces=forces, scalar_forces=scalar_forces)

    # -- files --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        out = self.common_dict()
        out["normalisation"] = "SNAME-L2"
        out["abkowitz"] = {
            "rudder_sign": "starboard_positive",
            "rigid_body_in_derivatives": self.rigid_body_in_derivatives,
            "surge_balance": self.surge_balance,
            **({"prime_speed": self.prime_speed} if self.prime_speed != "total" else {}),
            "composition": self.composition,
            **({"rudder_inflow": dict(self.rudder_inflow)} if self.rudder_inflow else {}),
            "derivatives": {k: (float(v) if np.ndim(v) == 0 else np.asarray(v).tolist())
                            for k, v in self.derivatives.items()}}
        return out

    @classmethod
    def from_dict(cls, data: Mapping, ship: Ship, operation: Operation, file=None):
        """Build from the ``abkowitz`` block of a model file (``docs/models.md``)."""
        blk = data.get("abkowitz")
        if blk is None:
            raise InputError("missing the 'abkowitz' block", file=file, key="abkowitz")
        check_keys(blk, ABKOWITZ_KEYS, "abkowitz", file)
        scale = number(blk, "scale_factor", "abkowitz", default=1.0, positive=True, file=file)
        raw = blk.get("derivatives")
        if not isinstance(raw, Mapping) or not raw:
            raise InputError("expected a table of derivative name -> value", file=file,
                             key="abkowitz.derivatives")
        ders = {k: number(raw, k, "abkowitz.derivatives", file=file) * scale for k in raw}
        sign = blk.get("rudder_sign", "starboard_positive")
        notes = str(data.get("notes", ""))
        if sign == "port_positive":
            try:
                ders = flip_rudder_sign(ders)
            except InputError as exc:
                raise InputError(exc.reason, file=file, key="abkowitz.derivatives") from None
        elif sign != "starboard_positive":
            raise InputError(f"expected 'starboard_positive' or 'port_positive', got {sign!r}",
                             file=file, key="abkowitz.rudder_sign")
        flags = {}
        for k in ("rigid_body_in_derivatives", "surge_balance"):
            if k in blk and not isinstance(blk[k], bool):
                raise InputError(f"expected true or false, got {blk[k]!r}", file=file,
                                 key=f"abkowitz.{k}")
            flags[k] = blk.get(k, k == "surge_balance")
        prime_speed = blk.get("prime_speed", "total")
        if prime_speed not in PRIME_SPEEDS:
            raise InputError(f"expected one of {', '.join(map(repr, PRIME_SPEEDS))}, got "
                             f"{prime_speed!r}", file=file, key="abkowitz.prime_speed")
        composition = blk.get("composition", "whole_ship")
        if composition not in COMPOSITIONS:
            raise InputError(f"expected one of {', '.join(map(repr, COMPOSITIONS))}, got "
                             f"{composition!r}", file=file, key="abkowitz.composition")
        try:
            inflow = check_rudder_inflow(blk.get("rudder_inflow"))
        except InputError as exc:
            raise InputError(exc.reason, file=file, key=exc.key) from None
        try:
            return cls(str(data.get("name", "Abkowitz model")), ship, operation, ders,
                       source=str(data.get("source", "")), notes=notes,
                       prime_speed=prime_speed, composition=composition,
                       rudder_inflow=inflow, **flags)
        except InputError as exc:
            raise InputError(exc.reason, file=file, key=exc.key) from None
