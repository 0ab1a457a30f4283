"""Manoeuvring in regular waves by direct superposition of mean wave loads (seed 000's approach).

The calm-water manoeuvring model is kept and the mean (second-order) wave loads are added to its
force function::

    M [udot, vdot, rdot] = F_calm(u, v, r, delta) + (X_w, Y_w, N_w)(chi)

in body axes (N, N, N m). The loads either stay fixed in the ship frame (:meth:`MeanWaveLoads.
ship_frame`: the same loads whatever the heading) or follow the encounter angle

    chi = psi - mu        (mu: direction the waves travel toward, earth axes, from x to y)

so that chi = 180 deg is head seas and 0 following seas (``docs/conventions.md``), chi = 270 deg
waves from port, 90 deg from starboard. A turning ship then meets the waves from every side in
turn and its circle drifts. :meth:`MeanWaveLoads.along_waves` is the simplest such model: a
mean force of constant magnitude along the wave propagation direction (body components
X_w = F cos chi, Y_w = -F sin chi); :class:`MeanWaveLoads` takes any table of (chi, X_w, Y_w,
N_w), e.g. from a seakeeping code.

Two kinds of loads go in:

* :class:`MeanWaveLoads`: loads typed in by hand, constant or a table over chi, held at their
  values whatever the speed;
* :class:`SeaLoads`: the coefficients of :class:`pmmkit.seakeeping.WaveLoadCoefficients` (from
  the hull, from captive tests in waves, from a seakeeping code's table) in a sea state of
  :mod:`pmmkit.seakeeping.sea` (regular waves or a long-crested irregular sea): evaluated at
  every step at the instantaneous encounter angle and speed (Fn), so the loads change as the
  ship turns and slows.

Propulsion in waves (``propulsion``): ``"rps"`` (default) keeps the model's own propulsion as
in calm water, i.e. the propeller at fixed revolutions for an MMG model (its self-propulsion
point at the approach speed, or ``operation.propeller_rps``) and the whole-ship surge
derivatives of an Abkowitz or linear model as measured, so the ship slows in head waves;
``"speed"`` holds the speed: the mean added resistance is taken to be met by extra thrust (the
surge component of the wave loads is left out; the sway force and yaw moment stay);
``"approach"`` is a ship steady at its approach speed in the sea, as a free-running trial in
waves is before its execute: the mean surge load at the approach (straight ahead at U0, the
encounter angle of the start) is met by an extra thrust held through the manoeuvre, so the
model starts in balance at U0 and slows as the encounter angle and speed change the load.

What direct superposition leaves out: the first-order wave motions and their effect on the
manoeuvring derivatives.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.models.base import ManoeuvringModel, Prepared
from pmmkit.seakeeping.coefficients import WaveLoadCoefficients
from pmmkit.seakeeping.sea import IrregularSea, RegularSea

__all__ = ["MeanWaveLoads", "SeaLoads", "WaveLoadedModel", "with_mean_wave_loads",
           "with_wave_loads", "PROPULSION"]

#: How the ship is propelled in waves (module docstring).
PROPULSION = ("rps", "speed", "approach")


@dataclasses.dataclass(frozen=True)
class MeanWaveLoads:
    """Mean wave loads in body axes as a function of the encounter angle.

    Parameters
    ----------
    chi_deg : array_like
        Encounter angles of the table, deg (any order; periodic in 360 deg). One entry (any
        angle) with ``wave_direction_deg=None`` means loads fixed in the ship frame.
    X, Y, N : array_like
        Mean surge force, sway force (N) and yaw moment (N m) at those angles, body axes.
    wave_direction_deg : float or None
        Direction the waves travel toward, earth axes, deg from x (the original course) toward
        y; 180 = head seas for the initial heading 0. None: loads fixed in the ship frame.
    """

    chi_deg: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    N: np.ndarray
    wave_direction_deg: float | None = None

    def __post_init__(self):
        arrays = [np.atleast_1d(np.asarray(getattr(self, k), dtype=float))
                  for k in ("chi_deg", "X", "Y", "N")]
        n = arrays[0].size
        if any(a.ndim != 1 or a.size != n for a in arrays) or n == 0:
            raise InputError("mean wave loads need equal-length 1-D tables chi_deg, X, Y, N")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise InputError("mean wave loads must be finite numbers")
        if self.wave_direction_deg is None and n != 1:
            raise InputError("a table over chi needs wave_direction_deg (the direction the "
                             "waves travel toward, deg); loads fixed in the ship frame have "
                             "one entry")
        order = np.argsort(np.mod(arrays[0], 360.0))
        for k, a in zip(("chi_deg", "X", "Y", "N"), arrays):
            object.__setattr__(self, k, np.mod(a, 360.0)[order] if k == "chi_deg" else a[order])

    @classmethod
    def ship_frame(cls, X: float = 0.0, Y: float = 0.0, N: float = 0.0) -> "MeanWaveLoads":
        """Constant loads in the ship frame (N, N, N m), whatever the heading."""
        return cls([0.0], [X], [Y], [N], None)

    @classmethod
    def along_waves(cls, force: float, wave_direction_deg: float = 180.0,
                    moment: float = 0.0, step_deg: float = 1.0) -> "MeanWaveLoads":
        """A mean force of magnitude ``force`` (N) along the wave propagation direction.

        Body components X_w = F cos(chi), Y_w = -F sin(chi): in head seas (chi = 180 deg) the
        added resistance F, with waves from port (chi = 270 deg) a push F to starboard.
        ``moment`` (N m) scales a yaw moment N_w = moment sin(2 chi) (zero in head, following
        and beam seas), an assumption of the shape, not data. Tabulated every ``step_deg``.
        """
        chi = np.arange(0.0, 360.0, step_deg)
        c = np.radians(chi)
        return cls(chi, force * np.cos(c), -force * np.sin(c), moment * np.sin(2 * c),
                   float(wave_direction_deg))

    @property
    def fixed_in_ship(self) -> bool:
        """True for loads that do not depend on the heading."""
        return self.wave_direction_deg is None

    def at(self, chi_rad):
        """(X_w, Y_w, N_w) at encounter angles ``chi_rad`` (rad), periodic linear interpolation."""
        if self.fixed_in_ship:
            z = np.zeros_like(np.asarray(chi_rad, dtype=float))
            return z + self.X[0], z + self.Y[0], z + self.N[0]
        chi = np.mod(np.degrees(chi_rad), 360.0)
        return tuple(np.interp(chi, self.chi_deg, a, period=360.0) for a in (self.X, self.Y,
                                                                           self.N))

    def body_loads(self, psi):
        """(X_w, Y_w, N_w) in N, N, N m at headings ``psi`` (rad)."""
        mu = 0.0 if self.fixed_in_ship else math.radians(self.wave_direction_deg)
        return self.at(np.asarray(psi, dtype=float) - mu)


#: Largest relative difference of B/L between the ship of the coefficients and the model's
#: ship: the coefficients are dimensionless, a similar ship of any size may use them.
SIMILARITY_TOLERANCE = 0.02


@dataclasses.dataclass(frozen=True)
class SeaLoads:
    """Mean wave loads from coefficients in a sea state.

    Parameters
    ----------
    coefficients : WaveLoadCoefficients
        C_XW, C_YW, C_NW over heading, lambda/L and Fn (:mod:`pmmkit.seakeeping`).
    sea : RegularSea or IrregularSea
        The waves (height or Hs, period or Tp, direction).
    propulsion : {"rps", "speed", "approach"}
        How the ship meets the added resistance (module docstring).
    """

    coefficients: WaveLoadCoefficients
    sea: RegularSea | IrregularSea
    propulsion: str = "rps"

    def __post_init__(self):
        if not isinstance(self.coefficients, WaveLoadCoefficients):
            raise InputError("coefficients must be a pmmkit.seakeeping.WaveLoadCoefficients")
        if not isinstance(self.sea, (RegularSea, IrregularSea)):
            raise InputError("sea must be a pmmkit.seakeeping.RegularSea or IrregularSea")
        if self.propulsion not in PROPULSION:
            raise InputError(f"propulsion must be one of {', '.join(PROPULSION)}, got "
                             f"{self.propulsion!r}", key="propulsion")

    @property
    def wave_direction_deg(self) -> float:
        """Direction the waves travel toward, earth axes, deg."""
        return self.sea.mu_deg

    def describe(self, L: float | None = None) -> str:
        """The sea, the coefficients' source and the propulsion, in words."""
        prop = {"rps": "propulsion as in calm water (fixed rps): the ship slows in waves",
                "speed": "speed held (the added resistance met by extra thrust)",
                "approach": "steady at the approach speed in the waves (the added resistance "
                            "there met by an extra thrust, held)"}
        return (f"{self.sea.describe(L)}; wave loads: {self.coefficients.source}; "
                f"{prop[self.propulsion]}")

    def slice_for(self, ship):
        """The loads of the sea on ``ship`` (:class:`pmmkit.seakeeping.coefficients.LoadSlice`)
        after checking that it is similar to the ship of the coefficients."""
        c = self.coefficients
        ratio = (ship.B / ship.L) / (c.B / c.L)
        if abs(ratio - 1.0) > SIMILARITY_TOLERANCE:
            raise InputError(f"the wave loads are for a ship with B/L = {c.B / c.L:.4g} "
                             f"({c.source}); the model's ship {ship.name!r} has B/L = "
                             f"{ship.B / ship.L:.4g}: not the same hull")
        weights, lam = self.sea.weights(ship.L)
        return c.slice(weights, lam, rho=ship.rho, g=ship.g, label=self.sea.describe(ship.L),
                       L=ship.L, B=ship.B)


class WaveLoadedModel(ManoeuvringModel):
    """A calm-water model plus mean wave loads (:func:`with_mean_wave_loads`)."""

    def __init__(self, model: ManoeuvringModel, loads: MeanWaveLoads | SeaLoads):
        if not isinstance(loads, (MeanWaveLoads, SeaLoads)):
            raise InputError("loads must be a MeanWaveLoads or a SeaLoads")
        super().__init__(f"{model.name} + mean wave loads", model.ship, model.operation,
                         model.source, model.notes + " Mean wave loads added by direct "
                         "superposition (pmmkit.models.wave_loads).")
        self.base = model
        self.loads = loads
        self._slices = {}
        self.kind = model.kind
        self.required = model.required

    def missing(self, names):
        return self.base.missing(names) if hasattr(self.base, "missing") else []

    @property
    def batch_size(self):
        return self.base.batch_size

    @property
    def derivatives(self):
        return self.base.derivatives

    def with_values(self, **values):
        return WaveLoadedModel(self.base.with_values(**values), self.loads)

    def to_dict(self) -> dict:
        raise InputError("mean wave loads are not part of the model-file format: save the "
                         "calm-water model (model.base) and the loads separately")

    def prepare(self, U0) -> Prepared:
        p = self.base.prepare(U0)
        loads = self.loads
        if isinstance(loads, SeaLoads):
            return self._prepare_sea(p, loads)
        if loads.fixed_in_ship:
            X, Y, N = float(loads.X[0]), float(loads.Y[0]), float(loads.N[0])
            calm, calm_scalar = p.forces, p.scalar_forces

            def forces(u, v, r, delta, idx=None):
                FX, FY, FN = calm(u, v, r, delta, idx)
                return FX + X, FY + Y, FN + N

            def scalar(i):
                f = calm_scalar(i)
                return lambda u, v, r, d: tuple(a + b for a, b in zip(f(u, v, r, d), (X, Y, N)))
            return dataclasses.replace(p, forces=forces,
                                       scalar_forces=None if calm_scalar is None else scalar)

        def psi_forces(psi, idx=None, u=None, v=None):
            return loads.body_loads(psi)
        return dataclasses.replace(p, psi_forces=psi_forces, scalar_forces=None)


    def _prepare_sea(self, p: Prepared, loads: SeaLoads) -> Prepared:
        ship = self.ship
        key = (ship.L, ship.B, ship.rho, ship.g)
        table = self._slices.get(key)
        if table is None:  # the same loads for every run of this model: built once
            table = self._slices[key] = loads.slice_for(ship)
        mu = math.radians(loads.wave_direction_deg)
        surge = loads.propulsion != "speed"
        met = {"lo": math.inf, "hi": 0.0}
        U0 = p.U0
        # "approach": the extra thrust that holds U0 straight ahead at the start (psi = 0)
        X0 = (np.asarray(table.at(np.zeros(np.shape(U0)) - mu, U0, ship.g)[0], dtype=float)
              if loads.propulsion == "approach" else None)

        def psi_forces(psi, idx=None, u=None, v=None):
            U = (U0 if idx is None else U0[idx]) if u is None else np.hypot(u, v)
            lo, hi = float(np.min(U)), float(np.max(U))
            if lo < met["lo"]:
                met["lo"] = lo
            if hi > met["hi"]:
                met["hi"] = hi
            X, Y, N = table.at(psi - mu, U, ship.g)
            if X0 is not None:
                X = X - (X0 if idx is None or X0.ndim == 0 else X0[idx])
            return (X if surge else 0.0 * X), Y, N

        def after_run():
            msg = table.speed_outside([met["lo"], met["hi"]], ship.g)
            if msg is not None:
                warnings.warn(f"{self.name}: {msg}", PmmkitWarning, stacklevel=3)
            met["lo"], met["hi"] = math.inf, 0.0

        def scalar_psi_forces(i):
            f = table.scalar(ship.g)
            x0 = 0.0 if X0 is None else float(X0 if X0.ndim == 0 else X0[i])

            def g(psi, u, v):
                U = math.hypot(u, v)
                if U < met["lo"]:
                    met["lo"] = U
                if U > met["hi"]:
                    met["hi"] = U
                X, Y, N = f(psi - mu, U)
                return (X - x0 if surge else 0.0), Y, N
            return g

        info = dict(p.info, waves=loads.describe(ship.L))
        return dataclasses.replace(p, psi_forces=psi_forces, after_run=after_run, info=info,
                                   scalar_psi_forces=None if p.scalar_forces is None
                                   else scalar_psi_forces)


def with_wave_loads(model: ManoeuvringModel, coefficients: WaveLoadCoefficients, sea,
                    propulsion: str = "rps") -> WaveLoadedModel:
    """The model in a sea state: the mean wave loads of ``coefficients`` in ``sea``, evaluated
    at every step at the encounter angle and speed of the moment.

    Parameters
    ----------
    model : ManoeuvringModel
        The calm-water model.
    coefficients : WaveLoadCoefficients
        C_XW, C_YW, C_NW of the ship (or a geometrically similar one).
    sea : RegularSea or IrregularSea
        The waves.
    propulsion : {"rps", "speed", "approach"}
        Fixed revolutions (the ship slows) or speed held (module docstring).
    """
    return WaveLoadedModel(model, SeaLoads(coefficients, sea, propulsion))


def with_mean_wave_loads(model: ManoeuvringModel, loads: MeanWaveLoads) -> WaveLoadedModel:
    """The model with the mean wave loads ``loads`` added to its force function.

    The result runs in every manoeuvre (:mod:`pmmkit.simulation.manoeuvres`) like the calm-water
    model.
    """
    return WaveLoadedModel(model, loads)
