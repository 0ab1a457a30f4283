"""The MMG standard method (Yasukawa & Yoshimura 2015, J. Mar. Sci. Technol. 20:37-52).

Equations of motion about midship O (the paper's eqs. 4; ``v`` is the sway velocity at O)::

    (m + m_x) udot - (m + m_y) v r - xG m r^2   = X_H + X_R + X_P
    (m + m_y) vdot + (m + m_x) u r + xG m rdot  = Y_H + Y_R
    (Iz_G + xG^2 m + J_z) rdot + xG m (vdot + u r) = N_H + N_R

Normalisation (MMG): forces by 0.5 rho L d U^2, moment by 0.5 rho L^2 d U^2, masses by
0.5 rho L^2 d, inertia by 0.5 rho L^4 d; U = sqrt(u^2 + v^2) at O, v' = v/U, r' = r L/U,
beta = atan(-v/u).

Hull: X'_H = -R'_0 + X'vv v'^2 + X'vr v' r' + X'rr r'^2 + X'vvvv v'^4, Y'_H, N'_H the usual
cubic polynomials (any extra (v', r') terms are accepted).

Propeller: X_P = (1 - t_P) rho n^2 D^4 K_T(J), K_T = k0 + k1 J + k2 J^2, J = u (1 - w_P)/(n D),
and the wake in manoeuvring motion (the paper's eq. 16)::

    (1 - w_P) = (1 - w_P0) [1 + (1 - exp(-C1 |beta_P|)) (C2 - 1)],  beta_P = beta - x'_P r'

with C2 for beta_P > 0 and for beta_P < 0.

Rudder: u_R = eps u (1 - w_P) sqrt(eta {1 + kappa (sqrt(1 + 8 K_T/(pi J^2)) - 1)}^2 + 1 - eta),
eta = D/H_R; v_R = U gamma_R beta_R, beta_R = beta - l'_R r', gamma_R for beta_R < 0 and > 0;
alpha_R = delta - atan(v_R/u_R); F_N = 0.5 rho A_R U_R^2 f_alpha sin(alpha_R);
X_R = -(1 - t_R) F_N sin(delta), Y_R = -(1 + a_H) F_N cos(delta),
N_R = -(x_R + a_H x_H) F_N cos(delta).

The propeller runs at constant revolutions: by default the self-propulsion point of the model at
the approach speed (X = 0 on a straight course at U0), found in closed form by
:func:`self_propulsion_rps`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pmmkit.errors import InputError
from pmmkit.models.base import (ARRAY_MATH, SCALAR_MATH, ManoeuvringModel, Operation, Prepared,
                                check_keys, forces_of_stacked, number)
from pmmkit.models.terms import MAX_COEFFICIENT, Polynomial
from pmmkit.ship import Ship

__all__ = ["MMGModel", "self_propulsion_rps", "MMG_PARAMETERS"]

# Non-hull parameters: name -> (block in the model file, unit/description).
MMG_PARAMETERS: dict[str, tuple[str, str]] = {
    "mx": ("masses", "added mass m'_x, MMG prime (0.5 rho L^2 d)"),
    "my": ("masses", "added mass m'_y, MMG prime"),
    "Jz": ("masses", "added yaw inertia J'_z, MMG prime (0.5 rho L^4 d)"),
    "tP": ("propeller", "thrust deduction t_P"),
    "wP0": ("propeller", "wake fraction straight ahead w_P0"),
    "k0": ("propeller", "K_T = k0 + k1 J + k2 J^2"),
    "k1": ("propeller", "K_T coefficient"),
    "k2": ("propeller", "K_T coefficient"),
    "xP": ("propeller", "x'_P, propeller position / L (in beta_P)"),
    "DP": ("propeller", "propeller diameter, m"),
    "C1": ("propeller", "wake coefficient C1"),
    "C2_plus": ("propeller", "wake coefficient C2 for beta_P > 0"),
    "C2_minus": ("propeller", "wake coefficient C2 for beta_P < 0"),
    "tR": ("rudder", "steering resistance deduction t_R"),
    "aH": ("rudder", "rudder force increase factor a_H"),
    "xH": ("rudder", "x'_H, position of the hull force induced by steering / L"),
    "xR": ("rudder", "x'_R, rudder position / L"),
    "gammaR_minus": ("rudder", "flow straightening gamma_R for beta_R < 0"),
    "gammaR_plus": ("rudder", "flow straightening gamma_R for beta_R > 0"),
    "lR": ("rudder", "l'_R, effective rudder position in beta_R / L"),
    "epsilon": ("rudder", "wake ratio (1 - w_R)/(1 - w_P)"),
    "kappa": ("rudder", "propeller-race constant kappa"),
    "f_alpha": ("rudder", "rudder normal-force lift-gradient coefficient"),
    "AR": ("rudder", "rudder area, m^2"),
    "HR": ("rudder", "rudder height (span), m"),
}
_HULL_ONLY_VARIABLES = ("v", "r")


def self_propulsion_rps(U0, L, d, R0, tP, wP0, k0, k1, k2, DP):
    """Propeller revolutions at which thrust balances resistance on a straight course.

    Solves (1 - t_P) rho n^2 D^4 K_T(J) = R'_0 0.5 rho L d U0^2 with J = U0 (1 - w_P0)/(n D) in
    closed form: K_T(J)/J^2 = c with c = 0.5 L d R'_0 / ((1 - t_P) D^2 (1 - w_P0)^2), i.e. the
    positive root of (k2 - c) J^2 + k1 J + k0 = 0.

    Parameters
    ----------
    U0 : float or ndarray
        Approach speed, m/s.
    L, d, DP : float
        Length, draught and propeller diameter, m.
    R0, tP, wP0, k0, k1, k2 : float or ndarray
        MMG resistance coefficient, thrust deduction, wake fraction, K_T polynomial.

    Returns
    -------
    ndarray
        Revolutions per second, 1/s.

    Raises
    ------
    InputError
        If no positive advance ratio balances the resistance (K_T curve and resistance
        inconsistent).
    """
    c = 0.5 * L * d * np.asarray(R0, float) / ((1 - np.asarray(tP)) * DP ** 2
                                               * (1 - np.asarray(wP0)) ** 2)
    a = np.asarray(k2, float) - c
    disc = np.asarray(k1, float) ** 2 - 4 * a * k0
    with np.errstate(invalid="ignore", divide="ignore"):
        J = (-np.asarray(k1) - np.sqrt(disc)) / (2 * a)
    if np.any(~np.isfinite(J)) or np.any(J <= 0) or np.any(a >= 0):
        raise InputError("no self-propulsion point: the K_T curve (k0, k1, k2) cannot balance "
                         "the resistance R'0 at a positive advance ratio", key="mmg.propeller")
    return np.asarray(U0, float) * (1 - np.asarray(wP0)) / (J * DP)


class MMGModel(ManoeuvringModel):
    """MMG standard-method model (see the module docstring for the equations).

    Parameters
    ----------
    name, ship, operation, source, notes
        See :class:`~pmmkit.models.base.ManoeuvringModel`.
    hull : mapping
        MMG hull coefficients in (v', r'): ``R0`` (resistance, positive) and derivative names
        ``Xvv, Xvr, Xrr, Xvvvv, Yv, Yr, Yvvv, Yvvr, Yvrr, Yrrr, Nv, Nr, Nvvv, Nvvr, Nvrr, Nrrr``
        (MMG prime, hull Y'r and X'vr without added-mass terms).
    params : mapping
        The names of :data:`MMG_PARAMETERS`.
    """

    kind = "mmg"
    required = ("Yv", "Nv", "Yr", "Nr")

    def __init__(self, name: str, ship: Ship, operation: Operation, hull: Mapping,
                 params: Mapping, source: str = "", notes: str = ""):
        super().__init__(name, ship, operation, source, notes)
        hull = dict(hull)
        if "R0" not in hull:
            raise InputError("missing the resistance coefficient R0 (MMG R'_0)", key="mmg.hull.R0")
        self.R0 = np.asarray(hull.pop("R0"), dtype=float)
        self.hull = Polynomial(hull, _HULL_ONLY_VARIABLES, where="mmg.hull")
        missing = [k for k in MMG_PARAMETERS if k not in params]
        if missing:
            k = missing[0]
            raise InputError(f"missing MMG parameter {k!r} ({MMG_PARAMETERS[k][1]})",
                             key=f"mmg.{MMG_PARAMETERS[k][0]}.{k}")
        unknown = sorted(set(params) - set(MMG_PARAMETERS))
        if unknown:
            raise InputError(f"unknown MMG parameter {unknown[0]!r}; valid: "
                             + ", ".join(MMG_PARAMETERS), key=f"mmg.{unknown[0]}")
        self.params = {k: np.asarray(v, dtype=float) for k, v in params.items()}
        for k in ("DP", "AR", "HR", "f_alpha", "epsilon"):
            if np.any(self.params[k] <= 0):
                raise InputError(f"MMG parameter {k} must be positive", key=f"mmg.{k}")
        for k, v in self.params.items():
            if not np.all(np.isfinite(v)) or np.any(np.abs(v) > MAX_COEFFICIENT):
                raise InputError(f"MMG parameter {k} = {_show(v)} is out of range (finite, "
                                 f"magnitude at most {MAX_COEFFICIENT:g})",
                                 key=f"mmg.{MMG_PARAMETERS[k][0]}.{k}")
        for k, size, what in (("DP", ship.T, "the draught d"), ("HR", ship.T, "the draught d"),
                              ("AR", ship.L * ship.T, "L d")):
            if np.any(self.params[k] > 2 * size):
                raise InputError(f"MMG parameter {k} = {_show(self.params[k])} is more than twice "
                                 f"{what} ({size:g}): not this ship's propeller or rudder (a "
                                 "unit error?)", key=f"mmg.{MMG_PARAMETERS[k][0]}.{k}")
        missing_hull = [n for n in self.required if n not in self.hull]
        if missing_hull:
            raise InputError(f"the MMG hull model lacks {missing_hull[0]!r}, which every "
                             "manoeuvre needs", key=f"mmg.hull.{missing_hull[0]}")

    # -- batch --------------------------------------------------------------------------
    @property
    def batch_size(self):
        sizes = {np.size(v) for v in self.params.values() if np.ndim(v)}
        if np.ndim(self.R0):
            sizes.add(np.size(self.R0))
        if self.hull.batch_size:
            sizes.add(self.hull.batch_size)
        if len(sizes) > 1:
            raise InputError(f"batched MMG parameters have different lengths {sorted(sizes)}")
        return sizes.pop() if sizes else None

    def with_values(self, **values) -> "MMGModel":
        hull = self.hull.as_dict()
        hull["R0"] = self.R0
        params = dict(self.params)
        for k, v in values.items():
            if k in MMG_PARAMETERS:
                params[k] = v
            elif k == "R0" or k in hull:
                hull[k] = v
            else:
                try:
                    Polynomial({k: v}, _HULL_ONLY_VARIABLES, where="mmg.hull")
                except InputError as exc:
                    raise InputError(f"cannot set {k!r}: not an MMG parameter or hull "
                                     f"coefficient ({exc.reason})") from None
                hull[k] = v
        return MMGModel(self.name, self.ship, self.operation, hull, params, self.source,
                        self.notes)

    # -- physics ------------------------------------------------------------------------
    def dimensional_masses(self):
        """(m, m_x, m_y, J_z) in kg, kg, kg, kg m^2."""
        s = self.ship
        q = 0.5 * s.rho * s.L ** 2 * s.T
        return (s.mass, self.params["mx"] * q, self.params["my"] * q,
                self.params["Jz"] * q * s.L ** 2)

    def self_propulsion_rps(self, U0):
        """Self-propulsion revolutions (1/s) at approach speeds ``U0`` (m/s)."""
        p = self.params
        return self_propulsion_rps(U0, self.ship.L, self.ship.T, self.R0, p["tP"], p["wP0"],
                                   p["k0"], p["k1"], p["k2"], p["DP"])

    def prepare(self, U0) -> Prepared:
        n_members = self.batch_of(U0)
        U0 = np.broadcast_to(np.asarray(U0, dtype=float), (n_members,)).copy()
        s = self.ship
        m, mx, my, Jz = self.dimensional_masses()
        if self.operation.propeller_rps is not None:
            n = np.full(n_members, self.operation.propeller_rps)
        else:
            n = np.broadcast_to(self.self_propulsion_rps(U0), (n_members,)).copy()
        P = dict(self.params)
        P["eta"] = P["DP"] / P["HR"]
        P["R0"] = self.R0
        # one revolution rate for the whole batch is a float: its products are then scalars
        P["n"] = float(n[0]) if np.all(n == n[0]) else n
        P["mx_dim"], P["my_dim"] = mx, my
        const = (s.L, s.T, s.rho, s.xG, m)
        hull = self.hull

        forces = _batch_forces(P, hull, const)

        def scalar_forces(i):
            g = {k: float(a if np.ndim(a) == 0 else a[i]) for k, a in P.items()}
            hs = hull.scalar(i)
            return lambda u, v, r, delta: _mmg_forces(SCALAR_MATH, u, v, r, delta, g, hs, const)

        def components(u, v, r, delta, idx=None):
            g = P if idx is None else {k: (a if np.ndim(a) == 0 else a[idx]) for k, a in P.items()}
            parts = _mmg_components(ARRAY_MATH, u, v, r, delta, g,
                                    lambda vp, rp: hull.evaluate((vp, rp), idx), const)
            shape = np.broadcast_shapes(*(np.shape(a) for part in parts for a in part))
            return {name: tuple(np.broadcast_to(np.asarray(a, dtype=float), shape) for a in part)
                    for name, part in zip(("hull", "propeller", "rudder"), parts)}

        return Prepared(batch_size=n_members, L=s.L, U0=U0, m11=m + mx, m22=m + my, m23=s.xG * m,
                        m32=s.xG * m, m33=s.Iz + Jz, forces=forces,
                        info={"propeller_rps": n}, scalar_forces=scalar_forces,
                        components=components)

    # -- files --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        out = self.common_dict()
        out["normalisation"] = "MMG"
        blocks: dict[str, dict] = {"hull": {"R0": _plain(self.R0)}, "masses": {},
                                   "propeller": {}, "rudder": {}}
        blocks["hull"].update({k: _plain(v) for k, v in self.hull.as_dict().items()})
        for k, (blk, _) in MMG_PARAMETERS.items():
            blocks[blk][k] = _plain(self.params[k])
        out["mmg"] = blocks
        return out

    @classmethod
    def from_dict(cls, data: Mapping, ship: Ship, operation: Operation, file=None) -> "MMGModel":
        """Build from the ``mmg`` block of a model file (``docs/models.md``)."""
        blocks = data.get("mmg")
        if blocks is None:
            raise InputError("missing the 'mmg' block", file=file, key="mmg")
        check_keys(blocks, ("hull", "masses", "propeller", "rudder"), "mmg", file)
        params = {}
        for blk in ("masses", "propeller", "rudder"):
            table = blocks.get(blk, {})
            allowed = [k for k, (b, _) in MMG_PARAMETERS.items() if b == blk]
            check_keys(table, allowed, f"mmg.{blk}", file)
            for k in table:
                params[k] = number(table, k, f"mmg.{blk}", file=file)
        hull = {}
        hull_table = blocks.get("hull", {})
        if not isinstance(hull_table, Mapping):
            raise InputError(f"expected a table (JSON object) of hull coefficients, got "
                             f"{type(hull_table).__name__}", file=file, key="mmg.hull")
        for k in hull_table:
            hull[k] = number(hull_table, k, "mmg.hull", file=file)
        try:
            return cls(str(data.get("name", "MMG model")), ship, operation, hull, params,
                       source=str(data.get("source", "")), notes=str(data.get("notes", "")))
        except InputError as exc:
            raise InputError(exc.reason, file=file, key=exc.key) from None


def _show(v) -> str:
    """A parameter value (number or batch) for a message."""
    a = np.asarray(v, dtype=float)
    return f"{float(a):g}" if a.ndim == 0 else f"[{', '.join(f'{x:g}' for x in a.ravel()[:4])}" \
        + (" ...]" if a.size > 4 else "]")


def _mmg_components(xp, u, v, r, delta, g, hull, const):
    """Hydrodynamic forces of each part, ``((X_H, Y_H, N_H), (X_P, 0, 0), (X_R, Y_R, N_R))``
    in N and N m: the hull q (X'_H - R'_0), q Y'_H, q L N'_H, the propeller (1 - t_P) T and the
    rudder with its hull interaction (a_H, x_H). No rigid-body or added-mass Coriolis terms.
    ``xp`` supplies the elementwise functions (arrays or floats), ``g`` the parameters,
    ``hull(v', r') -> (X'_H + R'_0, Y'_H, N'_H)``."""
    L, d, rho, xG, m = const
    U2 = u * u + v * v
    U = xp.sqrt(U2)
    vp = v / U
    rp = r * L / U
    beta = xp.atan2(-v, u)
    Xh, Yh, Nh = hull(vp, rp)
    # Propeller: the wake depends on the drift angle at the propeller (eq. 16 of the paper).
    betaP = beta - g["xP"] * rp
    C2 = xp.where(betaP > 0, g["C2_plus"], g["C2_minus"])
    one_wP = (1 - g["wP0"]) * (1 + (1 - xp.exp(-g["C1"] * xp.abs(betaP))) * (C2 - 1))
    n, D = g["n"], g["DP"]
    J = u * one_wP / (n * D)
    KT = g["k0"] + (g["k1"] + g["k2"] * J) * J
    T = rho * n * n * D ** 4 * KT
    # Rudder inflow: propeller race (momentum theory) on the share eta of the rudder span.
    eta = g["eta"]
    race = 1 + g["kappa"] * (xp.sqrt(1 + 8 * KT / (np.pi * J * J)) - 1)
    uR = g["epsilon"] * u * one_wP * xp.sqrt(eta * race * race + 1 - eta)
    betaR = beta - g["lR"] * rp
    vR = U * xp.where(betaR < 0, g["gammaR_minus"], g["gammaR_plus"]) * betaR
    alphaR = delta - xp.atan2(vR, uR)
    FN = 0.5 * rho * g["AR"] * (uR * uR + vR * vR) * g["f_alpha"] * xp.sin(alphaR)
    cd = xp.cos(delta)
    q = 0.5 * rho * L * d * U2
    hull_f = (q * (Xh - g["R0"]), q * Yh, q * L * Nh)
    propeller = ((1 - g["tP"]) * T, 0.0, 0.0)
    rudder = (-(1 - g["tR"]) * FN * xp.sin(delta), -(1 + g["aH"]) * FN * cd,
              -(g["xR"] + g["aH"] * g["xH"]) * L * FN * cd)
    return hull_f, propeller, rudder


def _mmg_forces(xp, u, v, r, delta, g, hull, const):
    """Right-hand side (FX, FY, FN) of the MMG equations, N and N m: the parts of
    :func:`_mmg_components` summed, with the rigid-body and added-mass Coriolis terms moved to
    the right."""
    L, d, rho, xG, m = const
    (Xh, Yh, Nh), (Xp, _, _), (Xr, Yr, Nr) = _mmg_components(xp, u, v, r, delta, g, hull, const)
    # the propeller of the standard method gives thrust only (its Y and N are zero)
    return (Xh + Xp + Xr + (m + g["my_dim"]) * v * r + xG * m * r * r,
            Yh + Yr - (m + g["mx_dim"]) * u * r,
            Nh + Nr - xG * m * u * r)


#: Numbers of the MMG expressions as 0-d arrays: an operation between a small array and a
#: Python number costs numpy a conversion (~60 % more than between arrays).
_ONE, _EIGHT, _PI = np.array(1.0), np.array(8.0), np.array(np.pi)


def _batch_forces(P, hull, const):
    """``forces(u, v, r, delta, idx)`` of a batch: :func:`_mmg_forces` on arrays, with every
    product of parameters alone computed once here; ``forces.stacked`` gives the same as
    one (3, k) array (:meth:`pmmkit.models.base.Prepared.accelerations_into` uses it).

    A batch of ten ships costs nearly as many microseconds as one of a thousand: each numpy
    call costs ~0.2 us before it touches an element, more with a Python number as operand
    or a shape to broadcast. :func:`_mmg_forces` spends most of a small batch's time on
    operations between parameters (0-d arrays), dictionary look-ups and temporaries. Here
    the parameter products that lead each expression are computed once (0-d arrays when
    shared, arrays when they differ per member), every operation is between arrays of one
    shape or with a 0-d array, and the temporaries are reused. Every element sees the
    operations of :func:`_mmg_components` in the same order (a - b as a + (-b), products
    commuted), so the numbers are the same to the bit (tests/test_simulation_batches.py)."""
    L, d, rho, xG, m = const
    g = P
    # the leading parameter products of each expression, as _mmg_components writes them
    K = {"xP": g["xP"], "lR": g["lR"], "C1n": -g["C1"], "C2p": g["C2_plus"] - 1,
         "C2m": g["C2_minus"] - 1, "wP": 1 - g["wP0"], "nD": g["n"] * g["DP"],
         "k0": g["k0"], "k1": g["k1"], "k2": g["k2"], "kappa": g["kappa"], "eta": g["eta"],
         "eps": g["epsilon"], "cT": rho * g["n"] * g["n"] * g["DP"] ** 4,
         "gm": g["gammaR_minus"], "gp": g["gammaR_plus"], "cF": 0.5 * rho * g["AR"],
         "fa": g["f_alpha"], "R0": g["R0"], "tP": 1 - g["tP"], "tR": -(1 - g["tR"]),
         "aH": -(1 + g["aH"]), "xR": -(g["xR"] + g["aH"] * g["xH"]) * L,
         "my": m + g["my_dim"], "mx": -(m + g["mx_dim"]), "xGm": xG * m,
         "xGmn": -(xG * m), "q0": 0.5 * rho * L * d, "L": L}
    K = {k: np.array(a, dtype=float) for k, a in K.items()}
    per_member = [k for k, a in K.items() if a.ndim]
    sqrt, where, one = np.sqrt, np.where, _ONE

    def stacked(u, v, r, delta, idx=None):
        c = K
        if idx is not None and per_member:
            c = dict(K)
            for k in per_member:
                c[k] = K[k][idx]
        U2 = u * u
        U2 += v * v
        U = sqrt(U2)
        vp = v / U
        rp = r * c["L"]
        rp /= U
        beta = np.arctan2(-v, u)
        F = hull.evaluate_rows((vp, rp), idx)
        # propeller: wake in manoeuvring motion, K_T, thrust
        betaP = c["xP"] * rp
        betaP = beta - betaP
        w = np.abs(betaP)
        w *= c["C1n"]
        w = np.exp(w)
        w = one - w
        w *= where(betaP > 0, c["C2p"], c["C2m"])
        w += one
        w *= c["wP"]  # 1 - w_P
        J = u * w
        J /= c["nD"]
        KT = c["k2"] * J
        KT += c["k1"]
        KT *= J
        KT += c["k0"]
        # rudder inflow
        race = _EIGHT * KT
        piJ = _PI * J
        piJ *= J
        race /= piJ
        race += one
        race = sqrt(race)
        race -= one
        race *= c["kappa"]
        race += one
        s = c["eta"] * race
        s *= race
        s += one
        s -= c["eta"]
        s = sqrt(s)
        uR = c["eps"] * u
        uR *= w
        uR *= s
        betaR = c["lR"] * rp
        betaR = beta - betaR
        vR = U * where(betaR < 0, c["gm"], c["gp"])
        vR *= betaR
        alpha = np.arctan2(vR, uR)
        alpha = delta - alpha
        FN = uR * uR
        vR *= vR
        FN += vR
        FN *= c["cF"]
        FN *= c["fa"]
        FN *= np.sin(alpha)
        # the parts summed as _mmg_forces sums them
        X, Y, N = F
        q = c["q0"] * U2
        X -= c["R0"]
        X *= q  # hull
        Y *= q
        q *= c["L"]
        N *= q
        KT *= c["cT"]
        KT *= c["tP"]  # (1 - t_P) T
        X += KT
        cd = np.cos(delta)
        a = c["tR"] * FN  # rudder
        a *= np.sin(delta)
        X += a
        a = c["aH"] * FN
        a *= cd
        Y += a
        a = c["xR"] * FN
        a *= cd
        N += a
        a = c["my"] * v  # rigid-body and added-mass Coriolis terms
        a *= r
        X += a
        a = c["xGm"] * r
        a *= r
        X += a
        a = c["mx"] * u
        a *= r
        Y += a
        a = c["xGmn"] * u
        a *= r
        N += a
        return F

    # what the compiled path of pmmkit.simulation reads: these products, not a copy of them
    stacked.kernel = ("mmg", K, hull)
    return forces_of_stacked(stacked)


def _plain(v):
    a = np.asarray(v)
    return float(a) if a.ndim == 0 else a.tolist()


