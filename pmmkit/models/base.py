"""The model protocol of the 3-DOF simulator, and what every model file shares.

A manoeuvring model gives, for a batch of ships (batch axis first),

* a constant mass matrix (rigid body plus added mass, about the midship point O)::

      [m11   0    0 ] [udot]   [FX]
      [ 0   m22  m23] [vdot] = [FY]
      [ 0   m32  m33] [rdot]   [FN]

* and the right-hand side ``F = (FX, FY, FN)`` as a function of the body velocities ``u, v, r``
  at O and the rudder angle ``delta`` (rad, > 0 turns to starboard). ``F`` holds the hydrodynamic,
  propeller and rudder forces *and* the rigid-body Coriolis/centripetal terms moved to the right:
  ``FX = X + m (v r + xG r^2)``, ``FY = Y - m u r``, ``FN = N - m xG u r`` (unless a data set
  folds those terms into its derivatives; see :mod:`pmmkit.models.abkowitz`).

:meth:`ManoeuvringModel.prepare` binds a model to approach speeds (one per batch member) and
returns a :class:`Prepared` model that the integrator calls on whole arrays.
"""

from __future__ import annotations

import copy
import math
import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from pmmkit import _validate
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.models.coverage import Coverage
from pmmkit.ship import Ship

__all__ = ["ManoeuvringModel", "Prepared", "Operation", "KNOT", "number", "check_keys",
           "SCALAR_MATH", "ARRAY_MATH", "forces_of_stacked"]

KNOT = 1852.0 / 3600.0  # m/s


def forces_of_stacked(stacked):
    """``forces(u, v, r, delta, idx=None) -> (X, Y, N)`` of a function that gives the three
    forces as one (3, k) array; that function kept as ``forces.stacked``, which
    :meth:`Prepared.accelerations_into` uses without splitting the array."""
    def forces(u, v, r, delta, idx=None):
        F = stacked(u, v, r, delta, idx)
        return F[0], F[1], F[2]
    forces.stacked = stacked
    return forces

#: The elementwise functions the force models use, for numpy arrays and for Python floats, so
#: one implementation of the physics serves batch runs and fast single runs.
ARRAY_MATH = SimpleNamespace(sqrt=np.sqrt, exp=np.exp, atan2=np.arctan2, sin=np.sin,
                             cos=np.cos, abs=np.abs, where=np.where)
SCALAR_MATH = SimpleNamespace(sqrt=math.sqrt, exp=math.exp, atan2=math.atan2, sin=math.sin,
                              cos=math.cos, abs=abs, where=lambda c, a, b: a if c else b)

OPERATION_KEYS = ("approach_speed", "approach_speed_kn", "rudder_limit_deg",
                  "rudder_data_limit_deg", "rudder_rate_deg_s", "propeller_rps", "tested")


#: Slowest and fastest approach speeds simulated, m/s: the prime system divides by U (and
#: U^2); no ship moves at 1000 m/s.
MIN_SPEED, MAX_SPEED = 1e-3, 1e3


def check_speed(U0, what: str = "approach speed") -> None:
    """Raise :class:`InputError` unless every speed is within :data:`MIN_SPEED` ..
    :data:`MAX_SPEED`."""
    a = np.asarray(U0, dtype=float)
    if not np.all((a >= MIN_SPEED) & (a <= MAX_SPEED)):
        raise InputError(f"{what} must be a speed from {MIN_SPEED:g} to {MAX_SPEED:g} m/s, got "
                         f"{a.tolist()!r}")


def number(table: Mapping, key: str, where: str, default=None, positive: bool = False,
           file=None) -> float:
    """``table[key]``, a finite number (:func:`pmmkit._validate.number`), or ``default`` when
    the key is absent; an :class:`InputError` naming ``where.key`` when it is absent without a
    default or is not a number (> 0 when ``positive``)."""
    if key not in table:
        if default is None:
            raise InputError(f"missing key {key!r} (a number)", file=file, key=f"{where}.{key}")
        return default
    return _validate.number(table[key], f"{where}.{key}", file, positive=positive)


def check_keys(table: Mapping, allowed, where: str, file=None) -> None:
    """Raise :class:`InputError` unless ``table`` is a mapping whose keys are all in
    ``allowed`` (naming the first other key, in the table's order)."""
    _validate.as_table(table, where, file, what="a table (JSON object)")
    _validate.check_keys(table, allowed, file=file, prefix=f"{where}.")


@dataclass(frozen=True)
class Operation:
    """Operating point and steering gear.

    Parameters
    ----------
    U0 : float
        Approach speed, m/s.
    rudder_limit : float
        Largest rudder angle the steering gear allows, rad.
    rudder_rate : float
        Rudder rate, rad/s.
    propeller_rps : float or None
        Fixed propeller revolutions, 1/s (None: the model's self-propulsion point at U0).
    rudder_data_limit : float or None
        Largest rudder angle the model's data cover, rad (None: up to ``rudder_limit``);
        beyond it a simulation runs but warns that it extrapolates.
    tested : Coverage or None
        The Froude numbers and water depth the model's data cover
        (:class:`pmmkit.models.coverage.Coverage`; a model built from captive tests has
        them); a run outside them warns, near the critical speed of shallow water it is
        refused (:meth:`ManoeuvringModel.check_speed`). None: not known.
    """

    U0: float
    rudder_limit: float
    rudder_rate: float
    propeller_rps: float | None = None
    rudder_data_limit: float | None = None
    tested: Coverage | None = None

    @classmethod
    def from_mapping(cls, table: Mapping, where: str = "operation", file=None) -> "Operation":
        """Read ``approach_speed`` (m/s) or ``approach_speed_kn``, ``rudder_limit_deg``,
        ``rudder_rate_deg_s`` and optionally ``propeller_rps``."""
        check_keys(table, OPERATION_KEYS, where, file)
        if "approach_speed" in table and "approach_speed_kn" in table:
            raise InputError("give approach_speed (m/s) or approach_speed_kn, not both",
                             file=file, key=f"{where}.approach_speed_kn")
        if "approach_speed_kn" in table:
            U0 = number(table, "approach_speed_kn", where, positive=True, file=file) * KNOT
        else:
            U0 = number(table, "approach_speed", where, positive=True, file=file)
        if not MIN_SPEED <= U0 <= MAX_SPEED:
            raise InputError(f"approach speed {U0:g} m/s is outside {MIN_SPEED:g} .. "
                             f"{MAX_SPEED:g} m/s", file=file, key=where)
        lim = number(table, "rudder_limit_deg", where, positive=True, file=file)
        if lim > 90:
            raise InputError(f"rudder limit {lim:g} deg is beyond 90 deg", file=file,
                             key=f"{where}.rudder_limit_deg")
        rate = number(table, "rudder_rate_deg_s", where, positive=True, file=file)
        rps = (number(table, "propeller_rps", where, positive=True, file=file)
               if "propeller_rps" in table else None)
        data_lim = (number(table, "rudder_data_limit_deg", where, positive=True, file=file)
                    if "rudder_data_limit_deg" in table else None)
        tested = (Coverage.from_mapping(table["tested"], file=file) if "tested" in table
                  else None)
        return cls(U0=U0, rudder_limit=math.radians(lim), rudder_rate=math.radians(rate),
                   propeller_rps=rps,
                   rudder_data_limit=None if data_lim is None else math.radians(data_lim),
                   tested=tested)

    def as_dict(self) -> dict:
        out = {"approach_speed": self.U0, "rudder_limit_deg": math.degrees(self.rudder_limit),
               "rudder_rate_deg_s": math.degrees(self.rudder_rate)}
        if self.propeller_rps is not None:
            out["propeller_rps"] = self.propeller_rps
        if self.rudder_data_limit is not None:
            out["rudder_data_limit_deg"] = math.degrees(self.rudder_data_limit)
        if self.tested is not None:
            out["tested"] = self.tested.as_dict()
        return out


@dataclass
class Prepared:
    """A model bound to approach speeds, ready for the integrator.

    Attributes
    ----------
    batch_size : int
        Number of ships in the batch, n_members.
    L : float
        Reference length, m (common to the batch).
    U0 : ndarray (n_members,)
        Approach speeds, m/s.
    m11, m22, m23, m32, m33 : float or ndarray (n_members,)
        Mass-matrix entries (kg, kg m, kg m^2).
    forces : callable
        ``forces(u, v, r, delta, idx) -> (FX, FY, FN)`` in N, N, N m, for the batch members
        ``idx`` (an index array, or None for all members in order). It may carry an
        attribute ``stacked``: the same forces as one new (3, k) array, which
        :meth:`accelerations_into` scales in place (the MMG and Abkowitz batch forces); a
        function that wraps ``forces`` to change them must not copy that attribute
        (``functools.wraps`` would).
    info : dict
        Model-specific values worth printing (e.g. the self-propulsion rpm).
    scalar_forces : callable, optional
        ``scalar_forces(i) -> f(u, v, r, delta) -> (FX, FY, FN)`` on Python floats for member
        ``i``: the same physics without array overheads, used for single runs.
    psi_forces : callable, optional
        ``psi_forces(psi, idx, u, v) -> (FX, FY, FN)``: extra forces (N, N, N m, body axes)
        that depend on the heading psi (rad) and the body velocities u, v (m/s), e.g. mean
        wave loads fixed to the wave direction, at the ship's speed
        (:mod:`pmmkit.models.wave_loads`). The integrator then passes the heading to
        :meth:`accelerations`.
    scalar_psi_forces : callable, optional
        ``scalar_psi_forces(i) -> g(psi, u, v) -> (FX, FY, FN)`` on Python floats for member
        ``i``: ``psi_forces`` without array overheads, for single runs (with
        ``scalar_forces``; a model with ``psi_forces`` and without it has ``scalar_forces``
        None, the array path).
    after_run : callable, optional
        ``after_run()`` once the integrator is done (e.g. a warning of what the run met that
        the model's data do not cover).
    components : callable, optional
        ``components(u, v, r, delta, idx=None) -> {"hull": (X, Y, N), "propeller": (X, Y, N),
        "rudder": (X, Y, N)}`` in N, N, N m: the hydrodynamic forces of each part alone,
        without rigid-body or added-mass Coriolis terms (so ``forces`` = their sum plus those
        terms). Models whose forces are not split into parts (Abkowitz, linear: whole-ship
        derivatives) leave it None.
    """

    batch_size: int
    L: float
    U0: np.ndarray
    m11: object
    m22: object
    m23: object
    m32: object
    m33: object
    forces: object
    info: dict = field(default_factory=dict)
    scalar_forces: object = None
    psi_forces: object = None
    components: object = None
    after_run: object = None
    scalar_psi_forces: object = None

    def __post_init__(self):
        det = np.asarray(self.m22 * self.m33 - self.m23 * self.m32, dtype=float)
        if (np.any(np.asarray(self.m11) <= 0) or np.any(det <= 0)
                or np.any(np.asarray(self.m33) <= 0)):
            raise InputError("the mass matrix (rigid body plus added mass) is not positive "
                             "definite: check the added masses (e.g. Yvdot, Nrdot must be <= 0 "
                             "in the SNAME convention, m'x, m'y, J'z >= 0 in MMG)")
        # Inverse of the 2x2 sway-yaw block, kept as entries for cheap elementwise use.
        self.i22 = self.m33 / det
        self.i23 = -self.m23 / det
        self.i32 = -self.m32 / det
        self.i33 = self.m22 / det
        self.i11 = 1.0 / self.m11

    def _take(self, a, idx):
        return a if idx is None or np.ndim(a) == 0 else a[idx]

    def scalar_accelerations(self, i: int):
        """``f(u, v, r, delta, psi=0) -> (udot, vdot, rdot)`` on floats for member ``i`` (or
        None); the heading psi (rad) matters to a model with ``scalar_psi_forces``."""
        if self.scalar_forces is None:
            return None
        forces = self.scalar_forces(i)

        def one(a):
            return float(a if np.ndim(a) == 0 else a[i])
        i11, i22, i23, i32, i33 = (one(a) for a in (self.i11, self.i22, self.i23, self.i32,
                                                     self.i33))

        if self.scalar_psi_forces is None:
            def acc(u, v, r, d, psi=0.0):
                FX, FY, FN = forces(u, v, r, d)
                return FX * i11, i22 * FY + i23 * FN, i32 * FY + i33 * FN
            return acc
        extra = self.scalar_psi_forces(i)

        def acc_psi(u, v, r, d, psi=0.0):
            FX, FY, FN = forces(u, v, r, d)
            EX, EY, EN = extra(psi, u, v)
            FX, FY, FN = FX + EX, FY + EY, FN + EN
            return FX * i11, i22 * FY + i23 * FN, i32 * FY + i33 * FN
        return acc_psi

    def _forces(self, u, v, r, delta, idx, psi):
        """X, Y, N with the heading-dependent forces added (``psi`` required for them)."""
        FX, FY, FN = self.forces(u, v, r, delta, idx)
        if self.psi_forces is not None:
            if psi is None:
                raise InputError("this model has heading-dependent forces: give psi")
            EX, EY, EN = self.psi_forces(psi, idx, u, v)
            FX, FY, FN = FX + EX, FY + EY, FN + EN
        return FX, FY, FN

    def accelerations(self, u, v, r, delta, idx=None, psi=None):
        """(udot, vdot, rdot) in m/s^2, m/s^2, rad/s^2 for the members ``idx``; ``psi`` (rad)
        is needed when the model has heading-dependent forces (``psi_forces``)."""
        FX, FY, FN = self._forces(u, v, r, delta, idx, psi)
        t = self._take
        return (FX * t(self.i11, idx),
                t(self.i22, idx) * FY + t(self.i23, idx) * FN,
                t(self.i32, idx) * FY + t(self.i33, idx) * FN)

    def accelerations_into(self, out, u, v, r, delta, idx=None, psi=None) -> None:
        """:meth:`accelerations` written into ``out[0:3]`` (``out``: an array (>= 3, k)):
        the same products and sums, for the integrator's stage rates. A force function
        with a ``stacked`` attribute (the same forces as one new (3, k) array, e.g. the MMG
        batch forces) has its rows scaled in place; the inverse mass matrix enters as 0-d
        arrays (a Python number as operand costs a small array's operation ~60 % more)."""
        if idx is None:
            i11, i22, i23, i32, i33 = self._inverse()
        else:
            i11, i22, i23, i32, i33 = (a if a.ndim == 0 else a[idx] for a in self._inverse())
        stacked = getattr(self.forces, "stacked", None)
        if stacked is not None and self.psi_forces is None:
            FX, FY, FN = stacked(u, v, r, delta, idx)
        else:
            FX, FY, FN = self._forces(u, v, r, delta, idx, psi)
        np.multiply(FX, i11, out=out[0])
        np.multiply(i22, FY, out=out[1])
        out[1] += i23 * FN
        np.multiply(i32, FY, out=out[2])
        out[2] += i33 * FN

    def _inverse(self):
        """(i11, i22, i23, i32, i33) as 0-d or (n_members,) float arrays, made once."""
        inv = self.__dict__.get("_inverse_cache")
        if inv is None:
            inv = self.__dict__["_inverse_cache"] = tuple(
                np.array(a, dtype=float) for a in (self.i11, self.i22, self.i23, self.i32,
                                                   self.i33))
        return inv


class ManoeuvringModel(ABC):
    """Base class of the 3-DOF models (MMG, Abkowitz, linear, Nomoto).

    Parameters
    ----------
    name : str
    ship : Ship
        Particulars (L, B, T, mass, xG, Iz about O, rho).
    operation : Operation
        Approach speed, rudder limit and rate.
    source : str
        Citation of the data.
    notes : str
        Free text (what is left out, conventions converted on load ...).
    """

    kind: str = "?"
    #: Terms a turning circle or zig-zag needs (checked before a run).
    required: tuple[str, ...] = ()

    def __init__(self, name: str, ship: Ship, operation: Operation, source: str = "",
                 notes: str = ""):
        self.name = name
        self.ship = ship
        self.operation = operation
        self.source = source
        self.notes = notes

    # -- batch --------------------------------------------------------------------------
    @property
    @abstractmethod
    def batch_size(self) -> int | None:
        """Number of parameter sets held (None: one set, shared by any batch)."""

    @abstractmethod
    def prepare(self, U0) -> Prepared:
        """Bind to approach speeds ``U0`` (m/s, scalar or ``(n_members,)``) for the integrator."""

    @abstractmethod
    def with_values(self, **values) -> "ManoeuvringModel":
        """A copy with some coefficients replaced (numbers, or arrays ``(n_members,)`` for a
        batch)."""

    @abstractmethod
    def to_dict(self) -> dict:
        """The model as a plain mapping in the model-file format (``docs/models.md``)."""

    # -- common -------------------------------------------------------------------------
    def copy(self) -> "ManoeuvringModel":
        return copy.deepcopy(self)

    def batch_of(self, U0) -> int:
        """Batch size implied by the model's own batch and the approach speeds."""
        nb = self.batch_size
        nu = np.size(U0) if np.ndim(U0) else None
        if nb is not None and nu is not None and nb != nu and nu != 1:
            raise InputError(f"the model holds {nb} parameter sets but {nu} approach speeds "
                             "were given")
        return nb or nu or 1

    def check_rudder(self, delta_deg: float, what: str = "rudder angle") -> None:
        """Raise :class:`InputError` when ``|delta|`` exceeds the steering-gear limit."""
        lim = math.degrees(self.operation.rudder_limit)
        if np.any(np.abs(np.asarray(delta_deg, dtype=float)) > lim + 1e-9):
            worst = float(np.max(np.abs(delta_deg)))
            raise InputError(f"{what} {worst:g} deg is beyond the rudder limit {lim:g} deg of "
                             f"{self.name!r}")
        data = self.operation.rudder_data_limit
        if data is not None and np.any(np.abs(np.asarray(delta_deg, dtype=float))
                                       > math.degrees(data) + 1e-9):
            warnings.warn(f"{self.name}: a {what} of {float(np.max(np.abs(delta_deg))):g} deg is "
                          f"outside the {math.degrees(data):g} deg the model's rudder data cover; "
                          "the result extrapolates", PmmkitWarning, stacklevel=3)

    def check_speed(self, U0) -> None:
        """Warn when approach speeds ``U0`` (m/s) are outside the Froude numbers the model's
        data cover; raise :class:`InputError` near the critical speed of shallow water when
        the tests ran below it, unless ``operation.tested.forced`` (then it warns)
        (:class:`pmmkit.models.coverage.Coverage`)."""
        cov = self.operation.tested
        if cov is None:
            return
        warn, refuse = cov.findings(np.atleast_1d(np.asarray(U0, dtype=float)), self.ship.L,
                                    self.ship.T, self.ship.g)
        if refuse and not cov.forced:
            raise InputError(f"{self.name}: " + "; ".join(refuse) + " (pmmkit simulate "
                             "--force-speed, or operation.tested.forced, runs it anyway)")
        for text in refuse + warn:
            warnings.warn(f"{self.name}: {text}", PmmkitWarning, stacklevel=3)

    def common_dict(self) -> dict:
        ship = self.ship
        return {"format": "pmmkit-model", "version": 1, "name": self.name, "kind": self.kind,
                "source": self.source, "notes": self.notes,
                "ship": {"name": ship.name, "L": ship.L, "B": ship.B, "d": ship.T,
                         "mass": ship.mass, "xG": ship.xG, "Iz": ship.Iz, "rho": ship.rho,
                         "g": ship.g, **({"scale": ship.scale} if ship.scale else {})},
                "operation": self.operation.as_dict()}

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} L={self.ship.L:g} m>"
