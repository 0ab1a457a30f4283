"""Virtual captive tests: a manoeuvring model's forces along prescribed captive motions.

A plan (TOML, ``docs/virtual_tests.md``) lists captive tests (static drift, static rudder, drift
x rudder grids, circular motion, pure sway, pure yaw, yaw with drift, at any carriage speeds);
:func:`virtual_campaign` evaluates the force equations of any model of :mod:`pmmkit.models`
along the nominal motion of each run (:func:`pmmkit.kinematics.nominal_motion`) and
:func:`write_campaign` writes a campaign that ``pmmkit analyze`` reads: ``campaign.toml`` with
``[ship]``, ``[condition]``, ``[setup]`` (what was generated), ``[analysis]`` and one CSV record
per run, or a static and a harmonics summary table (``docs/summary_tables.md``).

The force a captive test measures
---------------------------------
Newton's law for the model in body axes at midship O (centre of gravity at (xG, 0), Iz about
O) is ``M_rb nudot - C_rb(nu) = F_H`` with nu = (u, v, r),

    M_rb = [[m, 0, 0], [0, m, m xG], [0, m xG, Iz]],
    C_rb = (m (v r + xG r^2), -m u r, -m xG u r),

and F_H the hydrodynamic force (hull, propeller, rudder and the fluid's reaction to
acceleration), i.e. the rigid-body terms of :mod:`pmmkit.inertia`. Every model of the simulator
is written as ``M nudot = F(nu, delta)`` (:mod:`pmmkit.models.base`) with the rigid-body terms
C_rb moved to the right-hand side F and the acceleration-proportional part of F_H moved to the
left as added mass, ``M = M_rb + M_A``; the force that depends on the motion through nu alone
stays in F. So ``F_H = F - C_rb - M_A nudot`` holds for any model, and

    F_H = F(nu, delta) - C_rb(nu) - (M - M_rb) nudot

gives, along any prescribed motion nu(t), nudot(t), delta(t), exactly the hydrodynamic force the
model's own equations imply: a free-running simulation of the same model has
``nudot = M^-1 F``, and then ``F_H = M_rb nudot - C_rb`` is Newton's law again
(tests/test_virtual_tests.py checks this on simulated turning circles). Per model:

* MMG (:mod:`pmmkit.models.mmg`): F - C_rb = (X_H + X_P + X_R + m_y v r, Y_H + Y_R - m_x u r,
  N_H + N_R) and M - M_rb = diag(m_x, m_y, J_z), so F_H is hull, propeller and rudder plus the
  ideal-fluid (Munk) forces -m_x udot + m_y v r, -m_y vdot - m_x u r, -J_z rdot.
* Abkowitz (:mod:`pmmkit.models.abkowitz`): F - C_rb is the polynomial (scaled with the
  instantaneous total speed, or with ``prime_speed="carriage"`` with the run's carriage speed:
  a captive-test table, as :mod:`pmmkit.synthetic` evaluates a derivative set) plus the
  balancing thrust; with ``rigid_body_in_derivatives`` the table's F has the rigid terms folded
  into Xvr, Yr, Nr ..., and subtracting C_rb takes them out again (so the test measures the
  table's derivatives minus the rigid-body terms).
  M - M_rb holds -Xudot, -Yvdot, -Yrdot, -Nvdot, -Nrdot.
* linear (:mod:`pmmkit.models.linear`): F holds (Yr - m u0) r with the linearised rigid-body
  term m u0 r, so F_H = Yv v + Yr r + Yd delta + m (u - u0) r: the captive force of that model
  carries m (u - u0) r, zero at u = u0 and not zero in yaw with drift (u = U cos beta).

Dynamometer records (``forces = "total"``) are F_T = F_H - (M_rb nudot - C_rb)
(:func:`pmmkit.inertia.total_from_hydrodynamic`).

Set-up
------
``appended`` with rudder and propeller is the model as it is. A model whose prepared form splits
its forces into parts (MMG: ``Prepared.components`` gives hull, propeller and rudder) can leave
parts out: the forces of the parts not fitted are subtracted from F_H, so a bare hull is the hull
force plus the Munk terms. A whole-ship model (Abkowitz, linear) holds hull, rudder and
propeller in one set of derivatives and is refused any other set-up. Propeller states: the
model's self-propulsion point at the design speed (MMG: its own self-propulsion revolutions;
Abkowitz: the thrust that balances X0 at the design speed), fixed revolutions (MMG), or the
ship's self-propulsion point (MMG: the revolutions at which the straight-run X at the design
speed equals -tow_force, by :func:`scipy.optimize.brentq`). The model is prepared once at the
design speed, so runs at other carriage speeds keep the design revolutions (fixed rps) and an
Abkowitz model's du' terms act (a carriage-speed table's states are prime with the run's
carriage speed U_c, du' = (u - U0)/U_c, U0 the design speed).
"""

from __future__ import annotations

import itertools
import json
import math
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pmmkit.errors import InputError
from pmmkit.inertia import total_from_hydrodynamic
from pmmkit.kinematics import PERIODIC_KINDS, Motion, nominal_motion
from pmmkit.setup import Setup, parse_setup
from pmmkit.ship import Ship

__all__ = ["Plan", "RunSpec", "VirtualRun", "VirtualCampaign", "PARTS", "PLAN_KEYS",
           "TEST_KEYS", "load_plan", "parse_plan", "captive_forces", "resolve_setup",
           "virtual_campaign", "write_campaign"]

#: The parts of a model whose forces a set-up can include (the hull always).
PARTS = ("hull", "propeller", "rudder")

# plan tables and their keys
PLAN_KEYS = ("plan", "setup", "output", "noise", "analysis", "tests")
_PLAN_TABLE_KEYS = ("speed", "condition", "yaw_mechanism")
_OUTPUT_KEYS = ("form", "forces", "frame", "motion_channels", "periods", "samples_per_period",
                "static_duration", "static_samples", "harmonics", "digits")
_NOISE_KEYS = ("X", "Y", "N", "seed")
_FORMS = ("records", "tables")
_FORCES = ("hydrodynamic", "total")
_FRAMES = ("body", "earth")
_YAW = ("ideal", "tangent")
_OUTPUT_DEFAULTS = {"form": "records", "forces": "hydrodynamic", "frame": "body",
                    "motion_channels": True, "periods": 3, "samples_per_period": 128,
                    "static_duration": 10.0, "static_samples": 101, "harmonics": 4,
                    "digits": 12}

#: Keys of each test kind besides ``kind``, ``label`` and ``U``: (required, optional);
#: "a|b" means exactly one of a and b. Every value may be a number or a list of numbers.
TEST_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "static_drift": (("drift",), ("rudder",)),
    "static_rudder": (("rudder",), ("drift",)),
    "circular_motion": (("radius|r_prime",), ("drift", "rudder")),
    "pure_sway": (("amplitude", "omega|period|omega_prime"), ()),
    "pure_yaw": (("amplitude", "omega|period|omega_prime"), ()),
    "yaw_drift": (("amplitude", "omega|period|omega_prime", "drift"), ()),
}
_COMMON_TEST_KEYS = ("kind", "label", "U")
# label tags of the list-valued keys
_TAGS = {"drift": "b", "rudder": "d", "U": "U", "amplitude": "a", "omega": "w", "period": "T",
         "omega_prime": "wp", "radius": "R", "r_prime": "rp"}
_SIGNED = ("drift", "rudder", "radius", "r_prime")
_LABEL_RE = re.compile(r"^[A-Za-z0-9_.+-]+$")


# -- the plan -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One virtual run, expanded from a plan's test.

    Attributes
    ----------
    label : str
        Unique run label (also the record's file name without ``.csv``).
    kind : str
        Test kind (:data:`TEST_KEYS`).
    U : float
        Carriage speed, m/s.
    drift : float
        Drift angle beta, deg.
    rudder : float or None
        Rudder angle, deg; None for a hull run (the set-up's ``rudder_angle``, not written as
        a run key).
    amplitude : float or None
        y0a (m, pure sway) or psia (deg, yaw tests).
    omega : float or None
        PMM frequency, rad/s.
    omega_prime : float or None
        PMM frequency given as w' = w L / U (resolved by :meth:`resolved`).
    radius : float or None
        Circular-motion radius, m (> 0 to starboard).
    r_prime : float or None
        Circular-motion yaw rate given as r' = L / R (resolved by :meth:`resolved`).
    test : int
        0-based index of the plan's ``[[tests]]`` entry it came from.
    """

    label: str
    kind: str
    U: float
    drift: float = 0.0
    rudder: float | None = None
    amplitude: float | None = None
    omega: float | None = None
    omega_prime: float | None = None
    radius: float | None = None
    r_prime: float | None = None
    test: int = 0

    @property
    def key(self) -> str:
        """Plan key of the test this run came from, e.g. ``tests[2]``."""
        return f"tests[{self.test + 1}]"

    def resolved(self, L: float) -> "RunSpec":
        """The run with omega (rad/s) and radius (m) from omega' and r' for a length L (m)."""
        out = self
        if self.omega_prime is not None:
            out = replace(out, omega=self.omega_prime * self.U / L)
        if self.r_prime is not None:
            out = replace(out, radius=L / self.r_prime)
        return out


@dataclass(frozen=True)
class Plan:
    """A parsed virtual-test plan (see ``docs/virtual_tests.md``).

    Attributes
    ----------
    path : Path or None
        The plan file (None for a plan built in code).
    speed : float
        Design speed U_design, m/s: the model is prepared at it; default carriage speed.
    condition : str or None
        Condition name written to the campaign (None: from the model name).
    yaw_mechanism : {"ideal", "tangent"}
        Kinematics of the yaw tests (:func:`pmmkit.kinematics.nominal_motion`).
    setup : Setup or None
        Requested set-up (None: the model as it is).
    form : {"records", "tables"}
    forces : {"hydrodynamic", "total"}
    frame : {"body", "earth"}
    motion_channels : bool
        Write the x, y, psi channels (records).
    periods : int
        Whole PMM periods per record (and the Fourier integrals of tables).
    samples_per_period : int
    static_duration : float
        Length of a static record, s.
    static_samples : int
    harmonics : int
        Harmonics written to a harmonics table.
    digits : int
        Significant digits of the numbers written.
    noise : dict
        Prime standard deviation of the white noise added to X, Y, N.
    seed : int
        Seed of the noise.
    analysis : dict
        ``[analysis]`` options written to the campaign for ``pmmkit analyze`` (the campaign's
        keys, checked as there), e.g. ``steady_order``.
    runs : tuple of RunSpec
    """

    path: Path | None
    speed: float
    runs: tuple[RunSpec, ...]
    condition: str | None = None
    yaw_mechanism: str = "ideal"
    setup: Setup | None = None
    form: str = "records"
    forces: str = "hydrodynamic"
    frame: str = "body"
    motion_channels: bool = True
    periods: int = 3
    samples_per_period: int = 128
    static_duration: float = 10.0
    static_samples: int = 101
    harmonics: int = 4
    digits: int = 12
    noise: Mapping = field(default_factory=lambda: {"X": 0.0, "Y": 0.0, "N": 0.0})
    seed: int = 0
    analysis: Mapping = field(default_factory=dict)


def load_plan(path: str | Path) -> Plan:
    """Read and check a plan file (TOML).

    Raises
    ------
    InputError
        Unreadable file, TOML syntax, unknown or missing keys, bad values: naming the file and
        the key (``tests[3].drift``).
    """
    path = Path(path)
    from pmmkit.limits import read_input_toml

    data = read_input_toml(path, "plan file")
    return parse_plan(data, path)


def _table(data, key, path) -> Mapping:
    val = data.get(key, {})
    if not isinstance(val, Mapping):
        raise InputError(f"expected a table [{key}], got {type(val).__name__}", file=path, key=key)
    return val


def _unknown(table, valid, where, path):
    for k in table:
        if k not in valid:
            raise InputError(f"unknown key {k!r} in [{where}]; valid keys: {', '.join(valid)}",
                             file=path, key=f"{where}.{k}")


def _num(value, key, path, *, positive=False, nonnegative=False, nonzero=False, limit=None,
         unit=""):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"expected a finite number{' in ' + unit if unit else ''}, got "
                         f"{value!r}", file=path, key=key)
    if positive and value <= 0:
        raise InputError(f"must be positive{' (' + unit + ')' if unit else ''}, got {value!r}",
                         file=path, key=key)
    if nonnegative and value < 0:
        raise InputError(f"must be >= 0, got {value!r}", file=path, key=key)
    if nonzero and value == 0:
        raise InputError("must not be zero", file=path, key=key)
    if limit is not None and abs(value) >= limit:
        raise InputError(f"must be below {limit:g} {unit} in magnitude, got {value!r}", file=path,
                         key=key)
    return float(value)


def _int(value, key, path, minimum, maximum=None):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum or (
            maximum is not None and value > maximum):
        rng = f"{minimum}..{maximum}" if maximum is not None else f">= {minimum}"
        raise InputError(f"expected an integer {rng}, got {value!r}", file=path, key=key)
    return int(value)


def _str(value, key, path, choices):
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{value!r} is not valid; expected one of {', '.join(choices)}",
                         file=path, key=key)
    return value


def parse_plan(data: Mapping, path: str | Path | None = None) -> Plan:
    """Check a plan already parsed from TOML, key by key, and expand its tests into runs.

    Parameters
    ----------
    data : mapping
        The TOML document.
    path : path, optional
        The plan file (for error messages).

    Returns
    -------
    Plan

    Raises
    ------
    InputError
        Naming the file and the key.
    """
    path = None if path is None else Path(path)
    _unknown(data, PLAN_KEYS, "the plan's top level", path)
    if "plan" not in data:
        raise InputError("missing [plan] table (speed = the design speed in m/s)", file=path,
                         key="plan")
    head = _table(data, "plan", path)
    _unknown(head, _PLAN_TABLE_KEYS, "plan", path)
    if "speed" not in head:
        raise InputError("missing key 'speed' (the design speed, m/s)", file=path,
                         key="plan.speed")
    speed = _num(head["speed"], "plan.speed", path, positive=True, unit="m/s")
    condition = head.get("condition")
    if condition is not None and not isinstance(condition, str):
        raise InputError(f"expected a string, got {condition!r}", file=path, key="plan.condition")
    yaw = _str(head.get("yaw_mechanism", "ideal"), "plan.yaw_mechanism", path, _YAW)
    setup = parse_setup(data["setup"], file=path) if "setup" in data else None

    out = _table(data, "output", path)
    _unknown(out, _OUTPUT_KEYS, "output", path)
    o = dict(_OUTPUT_DEFAULTS)
    for k, v in out.items():
        key = f"output.{k}"
        if k == "form":
            o[k] = _str(v, key, path, _FORMS)
        elif k == "forces":
            o[k] = _str(v, key, path, _FORCES)
        elif k == "frame":
            o[k] = _str(v, key, path, _FRAMES)
        elif k == "motion_channels":
            if not isinstance(v, bool):
                raise InputError(f"expected true or false, got {v!r}", file=path, key=key)
            o[k] = v
        elif k == "periods":
            o[k] = _int(v, key, path, 2)
        elif k == "samples_per_period":
            o[k] = _int(v, key, path, 16)
        elif k == "static_duration":
            o[k] = _num(v, key, path, positive=True, unit="s")
        elif k == "static_samples":
            o[k] = _int(v, key, path, 20)
        elif k == "harmonics":
            o[k] = _int(v, key, path, 3)
        elif k == "digits":
            o[k] = _int(v, key, path, 6, 17)
    if o["harmonics"] > o["samples_per_period"] // 2 - 1:
        raise InputError(f"{o['harmonics']} harmonics need more than {2 * o['harmonics'] + 1} "
                         f"samples per period (have {o['samples_per_period']})", file=path,
                         key="output.harmonics")
    if o["form"] == "tables":
        # summary tables hold hydrodynamic body-axis forces about O (docs/summary_tables.md)
        for k, good in (("forces", "hydrodynamic"), ("frame", "body")):
            if o[k] != good:
                raise InputError(f"summary tables hold {good} forces (docs/summary_tables.md); "
                                 f"{k} = {o[k]!r} needs form = \"records\"", file=path,
                                 key=f"output.{k}")

    noise = _table(data, "noise", path)
    _unknown(noise, _NOISE_KEYS, "noise", path)
    sd = {ch: _num(noise.get(ch, 0.0), f"noise.{ch}", path, nonnegative=True)
          for ch in ("X", "Y", "N")}
    seed = _int(noise.get("seed", 0), "noise.seed", path, 0)

    from pmmkit.campaign import _parse_analysis

    analysis = _parse_analysis(data["analysis"], path) if "analysis" in data else {}
    if "yaw_mechanism" in analysis:
        raise InputError("the yaw drive of the virtual tests is [plan] yaw_mechanism (the "
                         "campaign's [analysis] gets it from there)", file=path,
                         key="analysis.yaw_mechanism")
    tests = data.get("tests")
    if not isinstance(tests, list) or not tests:
        raise InputError("missing [[tests]]: a plan needs at least one test", file=path,
                         key="tests")
    runs: list[RunSpec] = []
    for i, test in enumerate(tests):
        runs += _expand_test(i, test, speed, path)
    labels = {}
    for r in runs:
        if r.label in labels:
            raise InputError(f"run label {r.label!r} is made by {labels[r.label]} and {r.key}: "
                             "give the tests different labels or values", file=path,
                             key=f"{r.key}.label")
        labels[r.label] = r.key
    return Plan(path=path, speed=speed, runs=tuple(runs), condition=condition,
                yaw_mechanism=yaw, setup=setup, noise=sd, seed=seed, analysis=analysis, **o)


def _values(test, key, where, path):
    """The list of values of a test key (a number or a non-empty list of numbers)."""
    val = test[key]
    vals = val if isinstance(val, list) else [val]
    if not vals:
        raise InputError("expected a number or a non-empty list of numbers", file=path,
                         key=f"{where}.{key}")
    full = f"{where}.{key}"
    out = []
    for v in vals:
        if key in ("drift",):
            out.append(_num(v, full, path, limit=90.0, unit="deg"))
        elif key == "rudder":
            out.append(_num(v, full, path, limit=90.0, unit="deg"))
        elif key in ("radius", "r_prime"):
            out.append(_num(v, full, path, nonzero=True, unit="m" if key == "radius" else ""))
        elif key == "amplitude":
            kind = test["kind"]
            out.append(_num(v, full, path, positive=True,
                            limit=None if kind == "pure_sway" else 90.0,
                            unit="m" if kind == "pure_sway" else "deg"))
        else:  # U, omega, period, omega_prime
            unit = {"U": "m/s", "omega": "rad/s", "period": "s", "omega_prime": ""}[key]
            out.append(_num(v, full, path, positive=True, unit=unit))
    if len(set(out)) != len(out):
        raise InputError(f"values repeated in {out}", file=path, key=full)
    return out


def _tag(key, value) -> str:
    text = f"{value:+g}" if key in _SIGNED else f"{value:g}"
    return _TAGS[key] + text


def _expand_test(i: int, test, speed: float, path) -> list[RunSpec]:
    where = f"tests[{i + 1}]"
    if not isinstance(test, Mapping):
        raise InputError(f"expected a table, got {type(test).__name__}", file=path, key=where)
    if "kind" not in test:
        raise InputError(f"missing key 'kind'; expected one of {', '.join(TEST_KEYS)}",
                         file=path, key=f"{where}.kind")
    kind = _str(test["kind"], f"{where}.kind", path, tuple(TEST_KEYS))
    required, optional = TEST_KEYS[kind]
    from pmmkit.campaign import check_kind_keys

    keys = check_kind_keys(test, kind, _COMMON_TEST_KEYS, required, optional, where, path)
    if "U" in test:
        keys.append("U")
    prefix = test.get("label", kind)
    if not isinstance(prefix, str) or not _LABEL_RE.match(prefix):
        raise InputError(f"expected a label of letters, digits and _ . + -, got {prefix!r}",
                         file=path, key=f"{where}.label")
    grids = [_values(test, k, where, path) for k in keys]
    runs = []
    for combo in itertools.product(*grids):
        p = dict(zip(keys, combo))
        omega = p.get("omega")
        if "period" in p:
            omega = 2.0 * math.pi / p["period"]
        label = "_".join([prefix] + [_tag(k, p[k]) for k in keys])
        runs.append(RunSpec(label=label, kind=kind, U=p.get("U", speed),
                            drift=p.get("drift", 0.0), rudder=p.get("rudder"),
                            amplitude=p.get("amplitude"), omega=omega,
                            omega_prime=p.get("omega_prime"), radius=p.get("radius"),
                            r_prime=p.get("r_prime"), test=i))
    return runs


# -- the physics ------------------------------------------------------------------------------
def _one(a) -> float:
    """A mass-matrix entry of a batch of one as a float."""
    return float(np.asarray(a, dtype=float).reshape(-1)[0])


def captive_forces(prepared, ship: Ship, motion: Motion, parts=PARTS):
    """Hydrodynamic forces along a prescribed motion, F_H = F - C_rb - (M - M_rb) nudot.

    Parameters
    ----------
    prepared : Prepared
        A model bound to its design speed (``model.prepare(U_design)``, a batch of one).
    ship : Ship
        The model's particulars: m (kg), xG (m), Iz (kg m^2, about O) of ``M_rb`` and ``C_rb``.
    motion : Motion
        Body velocities u, v (m/s), r (rad/s), their time derivatives, heading psi (rad) and
        rudder angle delta (rad) at O.
    parts : sequence of str
        The parts of :data:`PARTS` the set-up has ("hull" always); the forces of the parts
        left out are subtracted with ``prepared.components``.

    Returns
    -------
    X, Y : ndarray
        N, body axes.
    N : ndarray
        N m, about O.

    Raises
    ------
    InputError
        A batch of several ships, a part that is not one of :data:`PARTS`, or parts left out of
        a model that does not split its forces (``prepared.components`` is None).
    """
    if prepared.batch_size != 1:
        raise InputError(f"virtual captive tests take a model with one parameter set, not a "
                         f"batch of {prepared.batch_size}")
    parts = tuple(parts)
    bad = [p for p in parts if p not in PARTS]
    if bad or "hull" not in parts:
        raise InputError(f"parts must include 'hull' and be among {', '.join(PARTS)}, got "
                         f"{', '.join(parts) or 'none'}")
    left_out = [p for p in PARTS if p not in parts]
    if left_out and prepared.components is None:
        raise InputError("this model's forces are not split into hull, propeller and rudder "
                         f"(whole-ship derivatives): the {' and '.join(left_out)} cannot be "
                         "left out")
    u, v, r, d = motion.u, motion.v, motion.r, motion.delta
    shape = np.shape(motion.t)
    FX, FY, FN = (np.broadcast_to(np.asarray(f, dtype=float), shape)
                  for f in prepared.forces(u, v, r, d))
    if prepared.psi_forces is not None:
        EX, EY, EN = prepared.psi_forces(motion.psi, None)
        FX, FY, FN = FX + EX, FY + EY, FN + EN
    m, xG, Iz = ship.mass, ship.xG, ship.Iz
    # added mass M - M_rb (what the model moved to the left of its equations)
    a11 = _one(prepared.m11) - m
    a22, a23 = _one(prepared.m22) - m, _one(prepared.m23) - m * xG
    a32, a33 = _one(prepared.m32) - m * xG, _one(prepared.m33) - Iz
    ud, vd, rd = motion.udot, motion.vdot, motion.rdot
    X = FX - m * (v * r + xG * r * r) - a11 * ud
    Y = FY + m * u * r - (a22 * vd + a23 * rd)
    N = FN + m * xG * u * r - (a32 * vd + a33 * rd)
    if left_out:
        comp = prepared.components(u, v, r, d)
        for p in left_out:
            X, Y, N = X - comp[p][0], Y - comp[p][1], N - comp[p][2]
    return (np.broadcast_to(X, shape).copy(), np.broadcast_to(Y, shape).copy(),
            np.broadcast_to(N, shape).copy())


def _with_rps(model, n: float):
    """A copy of the model with its propeller at fixed revolutions n (1/s)."""
    out = model.copy()
    out.operation = replace(model.operation, propeller_rps=float(n))
    if hasattr(out, "base"):  # a wrapper (mean wave loads) prepares its base model
        out.base.operation = out.operation
    return out


def _straight_X(model, ship, speed: float, delta_deg: float, parts) -> float:
    """Net hydrodynamic X (N) on a straight course at ``speed`` with rudder ``delta_deg``."""
    motion = nominal_motion("static_drift", np.zeros(1), U=speed, rudder=delta_deg)
    return float(captive_forces(model.prepare(speed), ship, motion, parts)[0][0])


def _ship_self_propulsion_rps(model, ship, speed, delta_deg, tow, parts, file=None) -> float:
    """Revolutions (1/s) at which the straight-run X at ``speed`` equals -tow (N)."""
    from scipy.optimize import brentq

    n0 = float(np.asarray(model.self_propulsion_rps(speed)).reshape(-1)[0])

    def excess(n):
        return _straight_X(_with_rps(model, n), ship, speed, delta_deg, parts) + tow

    f0 = excess(n0)
    if f0 == 0.0:
        return n0
    # X grows with n (thrust) near the self-propulsion point: bracket by steps of 1.25
    step = 1.0 / 1.25 if f0 > 0 else 1.25
    a = n0
    for _ in range(40):
        b = a * step
        fb = excess(b)
        if np.isfinite(fb) and np.sign(fb) != np.sign(f0):
            lo, hi = sorted((a, b))
            return float(brentq(excess, lo, hi, xtol=1e-13 * n0, rtol=1e-14, maxiter=200))
        if not np.isfinite(fb) or b < n0 / 20 or b > 20 * n0:
            break
        a = b
    raise InputError(f"no propeller revolutions between {n0 / 20:.4g} and {20 * n0:.4g} 1/s "
                     f"give a straight-run X = -tow_force = {-tow:.4g} N at {speed:g} m/s (the "
                     f"model self-propulsion point is {n0:.4g} 1/s): check tow_force",
                     file=file, key="setup.tow_force")


def resolve_setup(model, speed: float, requested: Setup | None = None, *, file=None):
    """The set-up a model can give at the design speed, and how to generate it.

    Parameters
    ----------
    model : ManoeuvringModel
    speed : float
        Design speed, m/s.
    requested : Setup, optional
        The plan's ``[setup]``; None: the model as it is (appended, rudder fitted, propeller at
        the model's fixed revolutions if it has them, else at its self-propulsion point).
    file : path, optional
        The plan file, for error messages.

    Returns
    -------
    setup : Setup
        What is generated (with the revolutions used, for a model that has a propeller).
    model : ManoeuvringModel
        The model to prepare (propeller revolutions fixed where the set-up says so).
    parts : tuple of str
        The parts whose forces are included.

    Raises
    ------
    InputError
        A set-up the model cannot give, with the reason.
    """
    if getattr(model, "kind", "") == "nomoto":
        raise InputError("a Nomoto model has no force model (only K and T of the yaw response): "
                         "it gives no captive forces; use an MMG, Abkowitz or linear model",
                         file=file)
    ship = model.ship
    split = model.prepare(speed).components is not None
    has_rps = hasattr(model, "self_propulsion_rps")
    op_rps = model.operation.propeller_rps
    if requested is None:
        if split and has_rps and op_rps is not None:
            requested = Setup("appended", "fitted", "fixed_rps", rps=op_rps)
        else:
            requested = Setup("appended", "fitted", "model_self_propulsion")
    if not split:
        what = {"bare": "bare hull"}.get(requested.hull)
        if what is None and not requested.has_rudder:
            what, key = "hull without its rudder", "setup.rudder"
        elif what is None and not requested.has_propeller:
            what, key = "hull without its propeller", "setup.propeller"
        else:
            key = "setup.hull"
        if what is not None:
            raise InputError(f"a whole-ship {model.kind} model holds hull, rudder and propeller "
                             f"in one set of derivatives: it cannot give a {what} (a model with "
                             "separate parts, such as MMG, can); use hull = \"appended\", "
                             "rudder = \"fitted\", propeller = \"model_self_propulsion\"",
                             file=file, key=key)
        if requested.propeller != "model_self_propulsion" or requested.rps is not None:
            raise InputError(f"a whole-ship {model.kind} model has no propeller revolutions: its "
                             "thrust balances the resistance at the design speed (the model "
                             "self-propulsion point) and stays so at other speeds; use "
                             "propeller = \"model_self_propulsion\" without rps", file=file,
                             key="setup.propeller"
                             if requested.propeller != "model_self_propulsion" else "setup.rps")
        X = _straight_X(model, ship, speed, requested.rudder_angle or 0.0, PARTS)
        Xp = X / (0.5 * ship.rho * ship.L ** 2 * speed ** 2)
        if abs(Xp) > 1e-9:
            raise InputError(f"the model's straight-run X' at {speed:g} m/s and rudder "
                             f"{requested.rudder_angle or 0.0:g} deg is {Xp:.3g}, not 0: it is at "
                             "no self-propulsion point (e.g. an Abkowitz model with surge_balance "
                             "false and a resistance X0, or a rudder angle with drag); use "
                             "surge_balance true or rudder_angle = 0", file=file,
                             key="setup.propeller")
        return requested, model, PARTS

    if requested.has_rudder and not requested.has_propeller:
        raise InputError("the MMG rudder's inflow is the propeller race (u_R from the propeller "
                         "load): the model has no data for a rudder without a running "
                         "propeller; fit the propeller or leave the rudder out", file=file,
                         key="setup.propeller")
    parts = ("hull",) + (("propeller",) if requested.has_propeller else ()) + (
        ("rudder",) if requested.has_rudder else ())
    if not requested.has_propeller:
        return requested, model, parts
    if not has_rps:
        raise InputError(f"a {model.kind} model with separate parts but no propeller "
                         "revolutions: its propeller state cannot be set", file=file,
                         key="setup.propeller")
    prop = requested.propeller
    if prop != "fixed_rps" and requested.rps is not None:
        raise InputError(f"the revolutions of propeller = {prop!r} are computed from the model "
                         f"(and written to the campaign's [setup]); give propeller = "
                         "\"fixed_rps\" to set them", file=file, key="setup.rps")
    if prop == "fixed_rps":
        n = requested.rps
    elif prop == "model_self_propulsion":
        n = float(np.asarray(model.self_propulsion_rps(speed)).reshape(-1)[0])
    else:
        n = _ship_self_propulsion_rps(model, ship, speed, requested.rudder_angle or 0.0,
                                      requested.tow_force, parts, file)
    return replace(requested, rps=float(n)), _with_rps(model, n), parts


# -- generation --------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class VirtualRun:
    """One generated run.

    Attributes
    ----------
    spec : RunSpec
        The run (omega and radius resolved).
    motion : Motion
        Its nominal motion (SI).
    hydrodynamic : tuple of ndarray
        F_H = (X, Y, N) without noise, body axes, moment about O (N, N, N m).
    channels : dict of str to ndarray
        What is written: ``time`` (s), ``X``, ``Y`` (N), ``N`` (N m) as the plan asks
        (hydrodynamic or total, body or earth axes, with noise) and the motion channels
        ``x``, ``y`` (m), ``psi`` (rad) written for this run.
    """

    spec: RunSpec
    motion: Motion
    hydrodynamic: tuple
    channels: dict


@dataclass(frozen=True, eq=False)
class VirtualCampaign:
    """Virtual captive tests of one model: the runs, the set-up and what to write.

    Attributes
    ----------
    plan : Plan
    model : ManoeuvringModel
        The model the tests were generated from (as given).
    setup : Setup
        The set-up generated (written as the campaign's ``[setup]``).
    parts : tuple of str
        Parts whose forces are included.
    runs : tuple of VirtualRun
    condition : str
        Condition name.
    seed : int
        Noise seed used.
    """

    plan: Plan
    model: object
    setup: Setup
    parts: tuple
    runs: tuple
    condition: str
    seed: int

    @property
    def ship(self) -> Ship:
        return self.model.ship

    def run(self, label: str) -> VirtualRun:
        """The run with this label."""
        for r in self.runs:
            if r.spec.label == label:
                return r
        raise KeyError(label)


def _motion_columns(kind: str, yaw_mechanism: str) -> tuple[str, ...]:
    """Motion channels that the analysis turns back into exactly the generated motion.

    Ideal yaw (psi = -psia cos w t with v = 0) is not the path of any carriage and mechanism,
    so its x, y would imply a small v; a circle is not fitted by the straight line of the
    steady-run motion fit: both carry psi only (the analysis then takes the stated u, v)."""
    if kind == "circular_motion" or (kind in ("pure_yaw", "yaw_drift")
                                     and yaw_mechanism == "ideal"):
        return ("psi",)
    return ("x", "y", "psi")


def _time_grid(spec: RunSpec, plan: Plan) -> np.ndarray:
    if spec.kind in PERIODIC_KINDS:
        T = 2.0 * math.pi / spec.omega
        n = plan.periods * plan.samples_per_period
        return np.arange(n + 1) * (T / plan.samples_per_period)
    return np.linspace(0.0, plan.static_duration, plan.static_samples)


def virtual_campaign(model, plan: Plan | str | Path, *, seed: int | None = None
                     ) -> VirtualCampaign:
    """Evaluate a model's force equations along the runs of a plan.

    Parameters
    ----------
    model : ManoeuvringModel or str or path
        The model, a bundled ship name or a model file (:func:`pmmkit.models.load_model`).
    plan : Plan or path
        The plan (:func:`load_plan`).
    seed : int, optional
        Noise seed (default: the plan's).

    Returns
    -------
    VirtualCampaign

    Raises
    ------
    InputError
        A set-up the model cannot give, rudder angles beyond its limit or for a set-up without
        rudder; errors name the plan file and key.
    """
    from pmmkit.models import load_model

    model = load_model(model)
    if not isinstance(plan, Plan):
        plan = load_plan(plan)
    file = plan.path
    ship = model.ship
    setup, used, parts = resolve_setup(model, plan.speed, plan.setup, file=file)
    prepared = used.prepare(plan.speed)
    # a captive-test table (prime with the carriage speed) is prime with each run's own speed
    carriage = getattr(used, "prime_speed", "total") == "carriage"
    seed = plan.seed if seed is None else int(seed)
    streams = np.random.SeedSequence(seed).spawn(len(plan.runs))
    hull_angle = setup.rudder_angle or 0.0
    runs = []
    for spec, stream in zip(plan.runs, streams):
        spec = spec.resolved(ship.L)
        if spec.rudder is not None and not setup.has_rudder:
            raise InputError(f"{spec.kind} run {spec.label!r} has a rudder angle but the set-up "
                             "has no rudder", file=file, key=f"{spec.key}.rudder")
        delta = hull_angle if spec.rudder is None else spec.rudder
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # data-limit warnings: the test is asked for
                model.check_rudder(delta)
        except InputError as exc:
            raise InputError(exc.reason, file=file, key=f"{spec.key}.rudder") from None
        t = _time_grid(spec, plan)
        motion = nominal_motion(spec.kind, t, U=spec.U, drift=spec.drift,
                                amplitude=spec.amplitude, omega=spec.omega, rudder=delta,
                                radius=spec.radius, yaw_mechanism=plan.yaw_mechanism,
                                where=spec.label)
        FH = captive_forces(used.prepare(plan.speed, carriage_speed=spec.U)
                            if carriage and spec.U != plan.speed else prepared,
                            ship, motion, parts)
        X, Y, N = FH
        if plan.forces == "total":
            X, Y, N = total_from_hydrodynamic(X, Y, N, motion, ship)
        q = 0.5 * ship.rho * ship.L ** 2 * spec.U ** 2
        if any(plan.noise.values()):
            rng = np.random.default_rng(stream)
            e = rng.standard_normal((3, t.size))
            X = X + plan.noise["X"] * q * e[0]
            Y = Y + plan.noise["Y"] * q * e[1]
            N = N + plan.noise["N"] * q * ship.L * e[2]
        if plan.frame == "earth":
            # tank axes, moment about the tank origin: N_P = N_O + (x_O Fy - y_O Fx)
            c, s = np.cos(motion.psi), np.sin(motion.psi)
            X, Y = X * c - Y * s, X * s + Y * c
            N = N + motion.x * Y - motion.y * X
        channels = {"time": t, "X": X, "Y": Y, "N": N}
        if plan.motion_channels:
            for name in _motion_columns(spec.kind, plan.yaw_mechanism):
                channels[name] = np.broadcast_to(getattr(motion, name), t.shape).copy()
        runs.append(VirtualRun(spec=spec, motion=motion, hydrodynamic=FH, channels=channels))
    condition = plan.condition or f"virtual captive tests of {model.name}"
    return VirtualCampaign(plan=plan, model=model, setup=setup, parts=parts, runs=tuple(runs),
                           condition=condition, seed=seed)


# -- summary tables ----------------------------------------------------------------------------
_STATIC_BLOCKS = 10


def _static_row(run: VirtualRun, with_se: bool) -> dict:
    """Trapezoid means of a static record (the record analysis' run mean) and, with noise,
    the standard errors of block means."""
    from scipy.integrate import trapezoid

    s, ch = run.spec, run.channels
    t = ch["time"]
    row = {"kind": s.kind, "label": s.label, "drift": s.drift,
           "rudder": s.rudder, "radius": s.radius, "U": s.U}
    span = t[-1] - t[0]
    for F in ("X", "Y", "N"):
        row[F] = float(trapezoid(ch[F], t) / span)
    if with_se:
        blocks = np.array_split(np.arange(t.size - 1), _STATIC_BLOCKS)
        for F in ("X", "Y", "N"):
            means = np.array([ch[F][b].mean() for b in blocks])
            row[f"{F}_se"] = float(means.std(ddof=1) / math.sqrt(means.size))
        row["dof"] = _STATIC_BLOCKS - 1
    return row


def _harmonics_row(run: VirtualRun, plan: Plan, with_se: bool) -> dict:
    """Mean and harmonics 1..H of X, Y, N by Fourier integrals over the record's whole periods
    (uniform samples: the periodic trapezoid rule), in pmmkit's phase (cos/sin of k w t); with
    noise, standard errors from the scatter of the per-period integrals."""
    s, ch = run.spec, run.channels
    P, n = plan.periods, plan.samples_per_period
    t = ch["time"][:-1]  # the periodic rule drops the repeated end point
    k = np.arange(1, plan.harmonics + 1)
    arg = s.omega * np.outer(k, t[:n])  # the same phases in every period
    C, S = np.cos(arg), np.sin(arg)
    row = {"kind": s.kind, "label": s.label, "U": s.U, "omega": s.omega,
           "amplitude": s.amplitude, "drift": s.drift if s.kind == "yaw_drift" else None}
    for F in ("X", "Y", "N"):
        f = ch[F][:-1].reshape(P, n)  # one row per period
        per = np.column_stack([f.mean(axis=1), 2.0 * f @ C.T / n, 2.0 * f @ S.T / n])
        coef = per.mean(axis=0)
        se = per.std(axis=0, ddof=1) / math.sqrt(P) if with_se else None
        names = ["mean"] + [f"cos{j}" for j in k] + [f"sin{j}" for j in k]
        order = ["mean"] + [f"{c}{j}" for j in k for c in ("cos", "sin")]
        for name in order:
            col = F if name == "mean" else f"{F}_{name}"
            row[col] = float(coef[names.index(name)])
            if se is not None:
                row[f"{col}_se"] = float(se[names.index(name)])
    if with_se:
        row["dof"] = P - 1
    return row


def _harmonics_unit(column: str) -> str:
    """Unit of a harmonics-table column (amplitude: the kind's default, m or deg)."""
    fixed = {"U": "m/s", "omega": "rad/s", "drift": "deg"}
    if column in fixed:
        return fixed[column]
    head = column.split("_")[0]
    return {"X": "N", "Y": "N", "N": "N m"}.get(head, "")


def _write_csv(path: Path, columns: list[str], units: list[str], rows: list[dict], digits: int,
               header: str) -> None:
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, str):
            return v
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            return str(int(v))
        return f"{float(v):.{digits}g}"

    lines = [f"# {h}" for h in header.splitlines()]
    lines += [",".join(columns), ",".join(units)]
    lines += [",".join(cell(r.get(c)) for c in columns) for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


# -- writing -----------------------------------------------------------------------------------
def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


_UNITS = {"time": "s", "X": "N", "Y": "N", "N": "N m", "x": "m", "y": "m", "psi": "rad"}


def _campaign_text(vc: VirtualCampaign, tables: list[tuple[str, str]]) -> str:
    from pmmkit import __version__

    plan, ship = vc.plan, vc.ship
    noise = ", ".join(f"{k} {v:g}" for k, v in plan.noise.items()) if any(
        plan.noise.values()) else "none"
    lines = [f"# Virtual captive tests generated by pmmkit {__version__} (pmmkit virtual-tests)",
             f"# from the {vc.model.kind} model {vc.model.name!r}"
             + (f" with the plan {plan.path.name}" if plan.path else "") + ".",
             f"# Set-up: {vc.setup.describe()}.",
             f"# Forces: {plan.forces}, {plan.frame} axes; yaw mechanism: {plan.yaw_mechanism}; "
             f"noise (prime std): {noise}" + (f", seed {vc.seed}" if noise != "none" else "")
             + ".", "", "[ship]"]
    items = {"name": ship.name, "L": ship.L, "B": ship.B, "T": ship.T, "mass": ship.mass,
             "xG": ship.xG, "Iz": ship.Iz, "rho": ship.rho}
    if ship.g != 9.80665:
        items["g"] = ship.g
    if ship.scale:
        items["scale"] = ship.scale
    lines += [f"{k} = {_toml(v)}" for k, v in items.items()]
    lines += ["", "[condition]", f"name = {_toml(vc.condition)}", f"U = {_toml(plan.speed)}"]
    lines += ["", "[setup]"] + [f"{k} = {_toml(v)}" for k, v in vc.setup.as_dict().items()
                                if v is not None]
    analysis = dict(plan.analysis)
    if plan.yaw_mechanism != "ideal":
        analysis["yaw_mechanism"] = plan.yaw_mechanism
    if analysis:
        lines += ["", "[analysis]"] + [f"{k} = {_toml(v)}" for k, v in analysis.items()]
    for typ, fname in tables:
        lines += ["", "[[tables]]", f"type = {_toml(typ)}", f"file = {_toml(fname)}",
                  'values = "dimensional"']
        if typ == "harmonics":
            lines.append('phase_convention = "pmmkit"')
    if tables:
        return "\n".join(lines) + "\n"
    for run in vc.runs:
        s = run.spec
        lines += ["", "[[runs]]", f"kind = {_toml(s.kind)}", f"file = {_toml(s.label + '.csv')}",
                  f"label = {_toml(s.label)}"]
        if s.U != plan.speed:
            lines.append(f"U = {_toml(s.U)}")
        if s.kind in ("static_drift", "yaw_drift") or s.drift != 0.0:
            lines.append(f"drift = {_toml(s.drift)}")
        if s.rudder is not None:
            lines.append(f"rudder = {_toml(s.rudder)}")
        if s.radius is not None:
            lines.append(f"radius = {_toml(s.radius)}")
        if s.kind in PERIODIC_KINDS:
            lines += [f"amplitude = {_toml(s.amplitude)}", f"omega = {_toml(s.omega)}",
                      "skip_periods = 0.0"]
        else:
            lines.append("t_start = 0.0")  # no start-up transient in a virtual record
        if plan.forces == "total":
            lines.append('forces = "total"')
        if plan.frame == "earth":
            lines += ['frame = "earth"', "moment_point = [0.0, 0.0]"]
    return "\n".join(lines) + "\n"


def _provenance(vc: VirtualCampaign) -> dict:
    from pmmkit import __version__

    try:
        model_doc = vc.model.to_dict()
    except InputError:
        model_doc = None
    plan = vc.plan
    return {"pmmkit_version": __version__, "plan": None if plan.path is None else str(plan.path),
            "model": {"name": vc.model.name, "kind": vc.model.kind, "source": vc.model.source},
            "design_speed": plan.speed, "setup": vc.setup.as_dict(), "parts": list(vc.parts),
            "form": plan.form, "forces": plan.forces, "frame": plan.frame,
            "yaw_mechanism": plan.yaw_mechanism, "noise_prime_std": dict(plan.noise),
            "seed": vc.seed, "runs": [r.spec.label for r in vc.runs],
            "model_file": model_doc}


def write_campaign(vc: VirtualCampaign, out: str | Path) -> Path:
    """Write the campaign of virtual tests into the directory ``out`` (atomically).

    Writes ``campaign.toml``, one CSV record per run (``<label>.csv``: time, X, Y, N and the
    motion channels) or the summary tables ``static.csv`` and ``harmonics.csv``, and
    ``virtual_tests.json`` (what was generated, from which model, and the model file). The
    campaign is read back with :func:`pmmkit.campaign.load_campaign` before the directory is
    put in place.

    Returns
    -------
    Path
        ``out/campaign.toml``.
    """
    from pmmkit.campaign import load_campaign
    from pmmkit.outputs import atomic_directory

    plan = vc.plan
    digits = plan.digits
    header = (f"Virtual captive tests of {vc.model.name} ({vc.setup.describe()}), "
              "hydrodynamic forces in body axes about midship")
    with atomic_directory(out) as tmp:
        tables = []
        if plan.form == "tables":
            with_se = any(plan.noise.values())
            static = [r for r in vc.runs if r.spec.kind not in PERIODIC_KINDS]
            pmm = [r for r in vc.runs if r.spec.kind in PERIODIC_KINDS]
            if static:
                rows = [_static_row(r, with_se) for r in static]
                cols = ["kind", "label", "drift", "rudder", "radius", "U", "X", "Y", "N"]
                if with_se:
                    cols += ["X_se", "Y_se", "N_se", "dof"]
                units = {"drift": "deg", "rudder": "deg", "radius": "m", "U": "m/s", "X": "N",
                         "Y": "N", "N": "N m", "X_se": "N", "Y_se": "N", "N_se": "N m"}
                _write_csv(tmp / "static.csv", cols, [units.get(c, "") for c in cols], rows,
                           digits, header)
                tables.append(("static", "static.csv"))
            if pmm:
                rows = [_harmonics_row(r, plan, with_se) for r in pmm]
                cols = list(dict.fromkeys(k for r in rows for k in r if k != "dof"))
                if with_se:
                    cols.append("dof")
                unit_row = [_harmonics_unit(c) for c in cols]
                _write_csv(tmp / "harmonics.csv", cols, unit_row, rows, digits,
                           header + "\nharmonics: cos/sin of k w t, pmmkit's phase "
                           "(y0 = -y0a sin w t, psi = -psia cos w t)")
                tables.append(("harmonics", "harmonics.csv"))
        else:
            fmt = f"%.{digits}g"
            for run in vc.runs:
                names = list(run.channels)
                data = np.column_stack([run.channels[n] for n in names])
                with open(tmp / f"{run.spec.label}.csv", "w", encoding="utf-8") as fh:
                    fh.write(",".join(names) + "\n" + ",".join(_UNITS[n] for n in names) + "\n")
                    np.savetxt(fh, data, fmt=fmt, delimiter=",")
        (tmp / "campaign.toml").write_text(_campaign_text(vc, tables), encoding="utf-8")
        (tmp / "virtual_tests.json").write_text(json.dumps(_provenance(vc), indent=2) + "\n",
                                                encoding="utf-8")
        load_campaign(tmp / "campaign.toml")  # what is written must read back
    return Path(out) / "campaign.toml"
