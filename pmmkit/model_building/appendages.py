"""The base model's rudder and propeller forces along a captive test, to take them out.

Tests of an appended, self-propelled model measure hull, rudder and propeller together. An MMG
model adds its own rudder and propeller to its hull, so their share must leave the measured
forces before the hull terms are fitted, or it counts twice. :class:`AppendageForces` evaluates
the base model's rudder and propeller forces (``Prepared.components`` of an MMG model) along
each run's motion, at the model's scale and with its propeller at the revolutions of the tests:

* records: along the run's (measured or nominal) u, v, r, delta, sample by sample
  (:meth:`AppendageForces.subtract_record` on a prepared run);
* summary tables: along the nominal motion of each row, the mean (static rows) or mean and
  harmonics (PMM rows, one period sampled finely, in pmmkit's phase convention)
  (:meth:`AppendageForces.subtract_table`).

The rudder is taken out at the angle it really had in each run (:func:`run_rudder`): a run's
``rudder`` key (a table row's rudder cell) is the absolute rudder angle; a hull run, which
gives none (static drift and circular motion without one, every PMM run), sat at the set-up's
``rudder_angle``; a measured ``delta`` channel, when the motion is taken from the record, is
the angle itself.

The campaign is then analysed as usual and its derivatives are those of the hull alone, ready
for the hull route; the rudder tests' residual derivatives measure how far the base's rudder
model is from the tests.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pmmkit.errors import InputError
from pmmkit.models.base import ManoeuvringModel
from pmmkit.models.files import froude_scaled

__all__ = ["AppendageForces", "at_scale", "run_rudder", "PARTS"]

PARTS = ("rudder", "propeller")
_SAMPLES = 512  # per period: the base's forces are smooth, harmonics 1..K exact to round-off


def run_rudder(run, hull_angle: float = 0.0) -> float:
    """The rudder angle a run (or a static table row) was made at, deg.

    Parameters
    ----------
    run : Run or StaticRow
        With ``kind``, ``rudder`` (deg) and ``rudder_given`` (False: no rudder key or cell).
    hull_angle : float
        ``[setup] rudder_angle``, deg: the angle of the hull runs.

    Returns
    -------
    float
        The run's rudder key when it gives one (a static rudder run always does; a non-zero
        ``rudder`` of a run built in code counts as given), else ``hull_angle``.
    """
    rudder = float(getattr(run, "rudder", 0.0) or 0.0)
    if getattr(run, "rudder_given", False) or rudder != 0.0 \
            or getattr(run, "kind", "") == "static_rudder":
        return rudder
    return float(hull_angle)


def at_scale(base: ManoeuvringModel, ship) -> ManoeuvringModel:
    """The base model Froude-scaled to the tested ship's length and water density."""
    lam = base.ship.L / ship.L
    if abs(lam - 1.0) < 1e-9 and abs(base.ship.rho - ship.rho) < 1e-9:
        return base
    return froude_scaled(base, lam, ship.rho, name=f"{base.name} at {ship.L:g} m")


class AppendageForces:
    """Rudder and propeller forces of an MMG base along captive motions.

    Parameters
    ----------
    base : MMGModel
        At the scale of the tests (see :func:`at_scale`).
    U0 : float
        Design (carriage) speed of the campaign, m/s: the base is bound to it.
    rps : float, optional
        Propeller revolutions of the tests, 1/s (default: the base's self-propulsion point at
        U0, i.e. the model self-propulsion point of the base).
    parts : tuple of str
        Components taken out (default rudder and propeller).
    rudder_angle : float
        Rudder angle of the hull runs, deg (``[setup] rudder_angle``): the rudder of a run
        without a rudder key is taken out at it (:func:`run_rudder`).
    """

    def __init__(self, base: ManoeuvringModel, U0: float, rps: float | None = None,
                 parts=PARTS, rudder_angle: float = 0.0):
        if base.kind != "mmg":
            raise InputError(f"the rudder and propeller can only be taken out with an MMG "
                             f"base (its force model is split into parts); {base.name!r} is "
                             f"a {base.kind} model")
        if rps is not None:
            base = base.copy()
            base.operation = replace(base.operation, propeller_rps=float(rps))
        self.base = base
        self.U0 = float(U0)
        self.parts = tuple(parts)
        self.rudder_angle = float(rudder_angle)
        self.prep = base.prepare(self.U0)
        self.rps = float(np.asarray(self.prep.info["propeller_rps"]).reshape(-1)[0])
        if self.prep.components is None:
            raise InputError(f"{base.name!r} does not split its forces into parts")

    def forces(self, u, v, r, delta):
        """Sum of the parts' X, Y (N) and N (N m) at states u, v (m/s), r (rad/s), delta (rad)."""
        u, v, r, delta = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                               for a in (u, v, r, delta)))
        shape = u.shape
        idx = np.zeros(u.size, dtype=int)
        comp = self.prep.components(u.ravel(), v.ravel(), r.ravel(), delta.ravel(), idx)
        out = [np.zeros(u.size) for _ in range(3)]
        for part in self.parts:
            for k in range(3):
                out[k] = out[k] + np.broadcast_to(comp[part][k], (u.size,))
        return tuple(o.reshape(shape) for o in out)

    def subtract_record(self, prep) -> None:
        """Take the parts' forces along a prepared run's motion out of its forces (in place):
        at the measured rudder angle when the motion has a ``delta`` channel, else at the
        run's rudder angle (:func:`run_rudder`)."""
        m = prep.motion
        delta = m.delta
        if "delta" not in m.channels:
            # the nominal delta is the run's rudder key (0 without one): a hull run sat at
            # the set-up's angle
            delta = np.full(np.shape(m.t), math.radians(run_rudder(prep.run, self.rudder_angle)))
        X, Y, N = self.forces(m.u, m.v, m.r, delta)
        prep.X = prep.X - X
        prep.Y = prep.Y - Y
        prep.N = prep.N - N
        prep.notes.append(f"the base's {' and '.join(self.parts)} forces ({self.base.name}, "
                          f"{self.rps:.4g} rps{self._at(delta)}) taken out sample by sample")

    def _at(self, delta) -> str:
        """', rudder at D deg' when the rudder is taken out (D its mean angle, deg)."""
        if "rudder" not in self.parts:
            return ""
        return f", rudder at {math.degrees(float(np.mean(delta))):.4g} deg"

    # -- tables -------------------------------------------------------------------------
    def _denominators(self, values, ship, U):
        if values == "prime":
            q = 0.5 * ship.rho * ship.L ** 2 * U ** 2
            return {"X": q, "Y": q, "N": q * ship.L}
        return {"X": 1.0, "Y": 1.0, "N": 1.0}

    def _static_row(self, row, values, ship):
        U = row.U if row.U is not None else self.U0
        beta = math.radians(row.drift)
        r = U / row.radius if row.radius else 0.0
        delta = math.radians(run_rudder(row, self.rudder_angle))
        F = self.forces(U * math.cos(beta), -U * math.sin(beta), r, delta)
        den = self._denominators(values, ship, U)
        mean = {ch: row.mean[ch] - float(F[i]) / den[ch] for i, ch in enumerate("XYN")}
        return replace(row, mean=mean)

    def _harmonics_row(self, row, values, ship, yaw_mechanism):
        # deferred: the fit kernels pull scipy.stats (~0.3 s of imports); only the
        # mmg_appended route's summary tables of PMM runs come here
        from pmmkit.captive.kinematics import nominal_motion
        from pmmkit.fitting.cyclefit import CoefficientEstimate

        T = 2 * math.pi / row.omega
        t = np.arange(_SAMPLES) * (T / _SAMPLES)
        # PMM runs are hull runs: the rudder at the set-up's angle
        mo = nominal_motion(row.kind, t, U=row.U, drift=row.drift, amplitude=row.amplitude,
                            omega=row.omega, rudder=self.rudder_angle,
                            yaw_mechanism=yaw_mechanism)
        F = self.forces(mo.u, mo.v, mo.r, mo.delta)
        den = self._denominators(values, ship, row.U)
        th = row.omega * t
        coefs = {}
        for i, ch in enumerate("XYN"):
            est = row.coefficients[ch]
            f = F[i] / den[ch]
            shift = np.zeros(len(est.names))
            for j, name in enumerate(est.names):
                if name == "mean":
                    shift[j] = f.mean()
                elif name[:3] in ("cos", "sin") and name[3:].isdigit():
                    k = int(name[3:])
                    basis = np.cos(k * th) if name[:3] == "cos" else np.sin(k * th)
                    shift[j] = 2.0 * float(np.mean(f * basis))
            cyc = None if est.cycle_params is None else est.cycle_params - shift
            coefs[ch] = CoefficientEstimate(est.names, est.params - shift, est.cov_hac,
                                            est.dof_hac, cyc, est.notes, est.white)
        return replace(row, coefficients=coefs)

    def subtract_table(self, table, ship, yaw_mechanism: str = "ideal"):
        """A summary table with the parts' forces taken out of every row (a new table)."""
        if table.type == "static":
            rows = tuple(self._static_row(r, table.values, ship) for r in table.rows)
        else:
            rows = tuple(self._harmonics_row(r, table.values, ship, yaw_mechanism)
                         for r in table.rows)
        notes = list(table.notes) + [f"the base's {' and '.join(self.parts)} forces "
                                     f"({self.base.name}, {self.rps:.4g} rps) taken out of "
                                     "every row along its nominal motion"
                                     + (f", the rudder of hull rows at {self.rudder_angle:g} deg"
                                        if "rudder" in self.parts and self.rudder_angle
                                        else "")]
        return replace(table, rows=rows, notes=notes)
