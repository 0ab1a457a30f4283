"""One condition's derivative table -> a complete manoeuvring model, every term's origin stated.

Routes (chosen by the declared test set-up and the terms the table holds, or by ``route=``):

``hull``
    The tests saw the hull alone (no rudder, no propeller: ``[setup]`` bare, or rudder "none"
    and propeller "none"). The table's hull terms replace the base model's; rudder, propeller
    and everything the table lacks stay the base's. On an MMG base the terms are converted to
    the MMG normalisation (:func:`pmmkit.conventions.sname_to_mmg`) after being restated at the
    total speed (:mod:`pmmkit.model_building.normalisation`); X0 of a towed bare hull is -R'0.
``mmg_appended``
    The tests saw hull, rudder and/or propeller and the base is an MMG model: the campaign is
    analysed again with the base's rudder and propeller forces taken out of every run at its
    own states (:mod:`pmmkit.model_building.appendages`), then the ``hull`` route. The rudder
    tests' residuals check the base's rudder model. Chosen by ``auto`` whenever an MMG base and
    the campaign are known (in closed loops it reproduces the model exactly).
``whole_ship``
    The tests saw hull, rudder and propeller together and the campaign has rudder tests: an
    Abkowitz model of the whole ship from the captive data (Yd, Nd ... included), mass and
    inertia from the campaign's ship, acceleration terms from the table (Xudot from the base
    or a stated estimate), the surge equation as a perturbation about the self-propulsion
    point: X0 there is the equilibrium (zero net force at U0), never a resistance. Speed
    derivatives (Xu, Xuu, Yud ...) come from the table's speed-variation runs or, said so, from
    the base's force equations at fixed revolutions (:mod:`pmmkit.model_building.speed`).

Names that cannot go into the chosen model are listed together in one error with the ways out
(``drop``, ``keep_base``, another route); asymmetry constants (Y0, N0) whose 95 % interval
contains zero are dropped with a note; every other term used whose interval contains zero is
named in a warning.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from pmmkit.campaign.file import load_campaign
from pmmkit.campaign.setup_table import Setup, parse_setup
from pmmkit.conventions import canonical_name, parse_name, sname_to_mmg
from pmmkit.derivatives.results import STEADY_SOURCE, Derivative
from pmmkit.derivatives.table import DerivativeTable
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.kinds import TEST_KINDS
from pmmkit.model_building.appendages import AppendageForces, at_scale
from pmmkit.model_building.normalisation import Restated, restate
from pmmkit.model_building.result import ModelBuild, TermOrigin
from pmmkit.model_building.speed import base_speed_terms
from pmmkit.model_building.tested import at_tested_speed
from pmmkit.models.abkowitz import (MASS_TERMS, AbkowitzModel, check_rudder_inflow,
                                    rigid_body_terms)
from pmmkit.models.base import Operation
from pmmkit.models.checks import check_model
from pmmkit.models.files import load_model
from pmmkit.models.linear import LINEAR_TERMS

__all__ = ["build_model", "ROUTES", "check_setup", "is_bare", "choose_route", "rudder_share"]

ROUTES = ("auto", "hull", "whole_ship", "mmg_appended")
_SELF_PROPULSION = ("model_self_propulsion", "ship_self_propulsion")
_ASYMMETRY = ("Y0", "N0")
# Terms with a CI containing zero listed one by one (value and CI) up to this many.
_LISTED_CIS = 8
_MMG_DROPPED = ("Yrdot", "Nvdot")
# Test kinds whose runs may be hull runs (no rudder key): at [setup] rudder_angle.
_HULL_RUN_SOURCES = tuple(k for k in TEST_KINDS if k != "static_rudder")
# Speed derivatives a whole-ship model takes from the base when the table has none; the
# rudder ones scaled by the table's Yd/Nd (the base gives their relative change with speed).
_BASE_SPEED = ("Xu", "Xuu", "Xuuu", "Yuv", "Nuv", "Yur", "Nur")
_BASE_RUDDER_SPEED = {"Yud": "Yd", "Yuud": "Yd", "Nud": "Nd", "Nuud": "Nd", "Xudd": "Xdd"}
# A rudder test residual (after the base's rudder is taken out) above this share of the
# measured derivative is worth a warning: the base's rudder is not the tested one.
_RUDDER_RESIDUAL = 0.10
# Rule of thumb for the surge added mass when neither the table nor a base gives it.
_XUDOT_RULE = 0.05


def check_setup(setup, where: str = "setup", file=None) -> dict:
    """Validate a test set-up mapping (the keys of a campaign's ``[setup]``,
    :func:`pmmkit.campaign.setup_table.parse_setup`) and return it with the keys that apply.

    Raises
    ------
    InputError
        Unknown keys, values outside the choices, inconsistent combinations.
    """
    return _setup_dict(parse_setup(setup, file=file, where=where))


def _setup_dict(setup: Setup) -> dict:
    """The set-up's keys that apply (the form model provenance and model files hold)."""
    return {k: v for k, v in setup.as_dict().items() if v is not None}


def is_bare(setup) -> bool:
    """True when the tests saw the hull alone (no rudder and no propeller fitted).

    ``setup`` is a :class:`~pmmkit.campaign.setup_table.Setup` or its keys as a mapping.
    """
    if isinstance(setup, Setup):
        return not setup.has_rudder and not setup.has_propeller
    return setup["rudder"] == "none" and setup["propeller"] == "none"


def _as_setup(setup, table: DerivativeTable) -> Setup:
    """The set-up a build uses: the one given (a Setup, its keys, or "bare"), else the table's;
    refused when neither says."""
    if setup is None:
        setup = table.setup
    if setup is None:
        raise InputError(_NO_SETUP, file=table.path)
    if isinstance(setup, Setup):
        return setup
    if setup == "bare":
        return Setup("bare")
    return parse_setup(dict(setup), file=table.campaign)


_NO_SETUP = ("the derivative table does not say what was on the model, so pmmkit cannot know "
             "whether its derivatives already hold the rudder's and the propeller's share: add "
             "a [setup] table to the campaign (hull = \"bare\" | \"appended\", rudder = "
             "\"none\" | \"fitted\", propeller = \"none\" | \"fixed_rps\" | "
             "\"model_self_propulsion\" | \"ship_self_propulsion\") and run 'pmmkit analyze' "
             "again, or give the set-up here (--setup bare, or --setup "
             "hull=appended,rudder=fitted,propeller=model_self_propulsion)")


#: The velocity terms a rudder adds through its inflow angle (:func:`rudder_share`).
SHARE_TERMS = ("Yv", "Nv", "Yr", "Nr")


def rudder_share(Yd: float, Nd: float, inflow) -> dict[str, float]:
    """The rudder's share of the linear velocity derivatives, from its delta derivatives.

    The rudder's angle of attack in drift and yaw (MMG standard method, Yasukawa & Yoshimura
    2015, J. Mar. Sci. Technol. 20:37-52, eqs. for alpha_R and v_R) is
    alpha_R = delta - atan(v_R / u_R), v_R = U gamma_R beta_R, beta_R = beta - l'_R r',
    beta = atan(-v / u); to first order, with v' = v/U and r' = r L/U,

        alpha_R = delta + gamma_R (U / u_R) (v' + l'_R r'),

    so a rudder whose force is Yd delta, Nd delta at the design point also gives

        Yv_R = gamma_R (U/u_R) Yd,   Yr_R = gamma_R (U/u_R) l'_R Yd,
        Nv_R = gamma_R (U/u_R) Nd,   Nr_R = gamma_R (U/u_R) l'_R Nd.

    The propeller's share is zero, as in the MMG standard method (its force is thrust only).

    Parameters
    ----------
    Yd, Nd : float
        The rudder derivatives (SNAME L^2 prime, delta > 0 to starboard).
    inflow : mapping
        ``gamma_R`` (flow straightening, -), ``l_R`` (l'_R = l_R / L, -, negative aft) and
        ``uR_over_U`` (the rudder's inflow speed over the ship's, -, default 1).

    Returns
    -------
    dict of str to float
        ``Yv``, ``Nv``, ``Yr``, ``Nr``: what the rudder adds to each (prime).
    """
    g = check_rudder_inflow(inflow)
    k = g["gamma_R"] / g["uR_over_U"]
    return {"Yv": k * Yd, "Nv": k * Nd, "Yr": k * g["l_R"] * Yd, "Nr": k * g["l_R"] * Nd}


def build_model(derivatives, base=None, *, route: str = "auto", setup=None,
                condition: str | None = None, drop=(), keep_base=(), name: str | None = None,
                operation: Operation | None = None, check: bool = True,
                warn: bool = True, rudder_inflow=None, speed: float | None = None,
                force_speed: bool = False) -> ModelBuild:
    """Build a manoeuvring model from one condition's derivative table.

    Parameters
    ----------
    derivatives : DerivativeTable, path-like, DataFrame or mapping
        A ``pmmkit analyze`` output directory, derivatives.csv/.json, a frame or a mapping
        name -> SNAME L^2-prime value (:func:`pmmkit.model_building.read_derivative_set`).
    base : str, path-like or ManoeuvringModel, optional
        Base model: rudder, propeller and the terms the table lacks (``hull`` route, required),
        or the ship, operating point, surge added mass and speed derivatives (``whole_ship``).
    route : {"auto", "hull", "whole_ship", "mmg_appended"}
        ``auto`` chooses from the set-up and the terms (see the module docstring).
    setup : mapping or str, optional
        The test set-up, overriding the table's: the keys of a campaign's ``[setup]``, or
        ``"bare"``. Required when the table does not say.
    condition : str, optional
        Rows of this condition (a table with several).
    drop : iterable of str
        Table names to leave out (named in the model's provenance).
    keep_base : iterable of str
        Table names for which the base's value is kept instead.
    name : str, optional
        Model name.
    operation : Operation, optional
        Approach speed, rudder limit and rate (default: the base's, else from the campaign).
    check : bool
        Check the model before returning it (:func:`pmmkit.models.checks.check_model`:
        straight-line stability, monotone sway and yaw damping, rudder moment): errors are
        raised with every finding in one message, warnings join the build's.
    warn : bool
        Emit the build's warnings as :class:`PmmkitWarning`.
    rudder_inflow : mapping, optional
        The base's rudder inflow (``gamma_R``, ``l_R``, ``uR_over_U``: :func:`rudder_share`),
        overriding the base file's ``abkowitz.rudder_inflow``: with a bare-hull table on a
        whole-ship Abkowitz base, the rudder's share of Yv, Nv, Yr, Nr is kept from it.
    speed : float, optional
        Approach speed of the model, m/s at its scale (default: the tests' design speed
        Froude-scaled to the model's ship; :mod:`pmmkit.model_building.tested`). One outside
        the Froude numbers the tests covered warns.
    force_speed : bool
        Build (and later run) at a speed near the critical speed of shallow water although the
        tests ran below it (refused otherwise).

    Returns
    -------
    ModelBuild

    Raises
    ------
    InputError
        No set-up, a route the set-up does not allow, names the model cannot take (all in one
        message), missing primary derivatives.
    """
    dset = DerivativeTable.read(derivatives, condition)
    setup = _as_setup(setup, dset)
    base_model = None if base is None else load_model(base)
    if getattr(base_model, "prime_speed", "total") != "total":
        # the restated derivatives are in the total-speed normalisation of the simulator
        raise InputError(f"the base model {base_model.name!r} is a captive-test table (prime "
                         "with the carriage speed, prime_speed = 'carriage'): a model is built "
                         "on a base in the total-speed normalisation")
    if route not in ROUTES:
        raise InputError(f"route must be one of {', '.join(ROUTES)}, got {route!r}")
    chosen, left = dset.select()
    drop, keep_base = _names(drop, "drop"), _names(keep_base, "keep_base")
    steady = {e.name for e in dset.estimates if e.source == STEADY_SOURCE}
    for n in list(drop) + list(keep_base):
        if n not in chosen and n not in steady:
            raise InputError(f"{n} is not in the derivative table (it has "
                             f"{', '.join(chosen)})", file=dset.path)
    route, auto_note = choose_route(route, dset, setup, base_model, chosen)
    if route == "mmg_appended":
        build = _mmg_appended(dset, setup, base_model, drop, keep_base, name, check, warn,
                              speed=speed, force_speed=force_speed)
        if auto_note:
            build.notes.insert(0, auto_note)
        return build
    build = _Builder(dset, chosen, setup, base_model, drop, keep_base,
                     None if rudder_inflow is None else check_rudder_inflow(rudder_inflow))
    if route == "hull":
        result = build.hull()
    else:
        result = build.whole_ship(operation)
    result.left_out = build.replaced + [f"{e.name} from {e.source}" for e in left]
    result.table = str(dset.path or dset.label)
    # what a rebuild with other values needs (pmmkit.model_building.batch)
    result.inputs = dset
    result.rebuild = dict(base=base_model, route=route, setup=setup, drop=drop,
                          keep_base=keep_base, operation=operation, rudder_inflow=rudder_inflow,
                          speed=speed, force_speed=force_speed)
    model = result.model
    model.name = name or f"{dset.label}" + (f" on {base_model.name}" if base_model is not None
                                             and route == "hull" else f" ({route})")
    notes, speed_warnings = at_tested_speed(model, dset, operation, speed, force_speed)
    result.notes += notes
    result.warnings += speed_warnings
    if check:
        result.checks = check_model(model)
        result.warnings += [f.message for f in result.checks.warnings]
        result.checks.raise_for_errors(
            f"the model built from {result.table} ({route} route) is not fit to simulate: "
            "drop or fix the terms named (drop=[...], --drop), or build it unchecked "
            "(check=False, --no-checks) to inspect it")
    if warn:
        for w in result.warnings:
            warnings.warn(f"{model.name}: {w}", PmmkitWarning, stacklevel=2)
    return result


def choose_route(route: str, table: DerivativeTable, setup: Setup, base,
                 chosen: dict[str, Derivative]) -> tuple[str, str]:
    """The route of a build, and a note when ``auto`` chose it for a reason worth saying.

    Parameters
    ----------
    route : {"auto", "hull", "whole_ship", "mmg_appended"}
        As asked for; ``auto`` chooses from the set-up, the base and the terms (module
        docstring).
    table : DerivativeTable
    setup : Setup
    base : ManoeuvringModel or None
    chosen : dict of str to Derivative
        One estimate per name (:meth:`DerivativeTable.select`).

    Returns
    -------
    route : str
    note : str
        "" unless ``auto`` chose ``mmg_appended`` for tests with rudder terms.

    Raises
    ------
    InputError
        No route fits, or the one asked for does not fit the set-up, the base or the terms.
    """
    has_rudder_terms = any("d" in parse_name(n).states for n in chosen)
    mmg_base = base is not None and base.kind == "mmg"
    note = ""
    if route == "auto":
        if is_bare(setup):
            route = "hull"
        elif mmg_base and table.campaign is not None and Path(table.campaign).is_file():
            # an MMG base whose rudder and propeller are taken out run by run reproduces a
            # model's turns and zig-zags from its virtual tests exactly; a whole-ship
            # polynomial needs a steady grid at several speeds to come close
            # (tests/test_closed_loop.py, docs/model_building.md)
            route = "mmg_appended"
            if has_rudder_terms:
                note = ("route mmg_appended chosen (an MMG base and the campaign are "
                        "known); the rudder tests check the base's rudder model (see the "
                        "residuals under 'dropped'); --route whole_ship builds an Abkowitz "
                        "model of the whole ship from them instead")
        elif has_rudder_terms:
            route = "whole_ship"
        else:
            raise InputError(
                "the tests were run with " + _setup_words(setup) + " but the table has no "
                "rudder derivatives, so no route fits: a whole-ship model needs rudder tests "
                "(static rudder, drift x rudder); an MMG hull needs the base's rudder and "
                "propeller taken out run by run (route mmg_appended: an MMG --base and the "
                "analyze output directory, whose derivatives.json names the campaign); and "
                "putting these derivatives on a base model as they are would count the "
                "rudder's and the propeller's share twice", file=table.path)
    if route == "mmg_appended":
        if not mmg_base:
            raise InputError("route mmg_appended takes an MMG base's rudder and propeller out "
                             "of the tests: give an MMG --base (e.g. kvlcc2-model)")
        if is_bare(setup):
            raise InputError("route mmg_appended is for tests with the rudder or the propeller "
                             "fitted; these saw the bare hull: use the hull route")
        return route, note
    if route == "hull" and not is_bare(setup):
        raise InputError("route 'hull' puts the table's derivatives on the base model's "
                         "rudder and propeller, but the tests were run with "
                         + _setup_words(setup) + ": their share would count twice; use the "
                         "whole_ship route", file=table.path)
    if route == "whole_ship" and not has_rudder_terms:
        raise InputError("the whole_ship route needs rudder derivatives (Yd, Nd) from static "
                         "rudder tests; the table has none", file=table.path)
    if route == "hull" and base is None:
        raise InputError("the hull route needs a base model for the rudder, the propeller and "
                         "the resistance (--base NAME|FILE)")
    return route, note


def _names(items, what) -> tuple[str, ...]:
    if isinstance(items, str):
        items = [s for s in items.replace(" ", ",").split(",") if s]
    out = []
    for s in items:
        try:
            out.append(parse_name(str(s)).name)
        except InputError as exc:
            raise InputError(f"{what}: {exc.reason}") from None
    return tuple(out)


def _setup_words(setup: Setup) -> str:
    parts = []
    if setup.has_rudder:
        parts.append(f"the rudder fitted (at {setup.rudder_angle:g} deg)")
    prop = setup.propeller
    if prop == "fixed_rps":
        parts.append(f"the propeller at {setup.rps:g} rps")
    elif prop in _SELF_PROPULSION:
        parts.append(f"the propeller at the {prop.split('_')[0]} self-propulsion point")
    return " and ".join(parts) or "the hull alone"


class _Builder:
    """The steps shared by the routes (one instance per build)."""

    def __init__(self, dset: DerivativeTable, chosen: dict[str, Derivative], setup: Setup, base,
                 drop, keep_base, rudder_inflow: dict | None = None):
        self.dset = dset
        self.chosen = chosen
        self.setup = setup
        self.base = base
        self.drop = drop
        self.keep_base = keep_base
        self.rudder_inflow = rudder_inflow
        self.by_source: dict[str, dict[str, Derivative]] = {}
        for e in dset.estimates:
            self.by_source.setdefault(e.source, {})[e.name] = e
        self.dropped: dict[str, str] = {}
        self.replaced: list[str] = []  # per-test estimates the steady regression replaces
        self.warnings: list[str] = []
        self.notes: list[str] = []

    # -- shared -------------------------------------------------------------------------
    def usable(self, estimates: dict[str, Derivative] | None = None) -> dict[str, Derivative]:
        """The chosen estimates (or ``estimates``) less those dropped on request, kept from
        the base or insignificant asymmetry constants."""
        out = {}
        for n, e in (self.chosen if estimates is None else estimates).items():
            if n in self.drop:
                self.dropped[n] = "left out on request (drop)"
            elif n in self.keep_base:
                self.dropped[n] = "the base model's value kept on request (keep_base)"
            elif n in _ASYMMETRY and e.spans_zero:
                lo, hi = e.ci
                self.dropped[n] = (f"asymmetry constant not significant (95 % CI {lo:.3g} .. "
                                   f"{hi:.3g} contains 0): the hull is taken as symmetric")
            else:
                out[n] = e
        return out

    def significance(self, used: dict[str, Derivative]) -> None:
        # the estimate the model takes: the total-speed fit where there is one
        used = {n: self.dset.twins.get((n, e.source), e) for n, e in used.items()}
        weak = [e for e in used.values() if e.spans_zero]
        if weak:
            # a whole-ship polynomial keeps whole orders: then its names only, not each CI
            listed = ("; ".join(e.describe() for e in weak) if len(weak) <= _LISTED_CIS
                      else f"{len(weak)} of {len(used)}: " + ", ".join(e.name for e in weak))
            self.warnings.append(
                "terms used whose 95 % confidence interval contains zero (the data do not "
                "show them to differ from zero; drop them or add runs that identify them): "
                + listed)
        unknown = [e.name for e in used.values() if e.spans_zero is None]
        if unknown:
            self.notes.append("no confidence interval known for " + ", ".join(unknown))

    @staticmethod
    def origin(name: str, value, r: Restated, how: str = "") -> TermOrigin:
        e = r.estimate
        text = "; ".join(t for t in (r.conversion, how) if t)
        return TermOrigin(name=name, value=float(np.asarray(value)), origin="captive",
                          sname=e.name, source=e.source, runs=e.runs, table_value=e.value,
                          std_error=e.std_error, ci=e.ci, how=text)

    def unsupported(self, bad: dict[str, str], route: str) -> None:
        if bad:
            raise InputError(
                f"{len(bad)} name(s) of the table cannot go into the {route} model: "
                + "; ".join(f"{k} ({v})" for k, v in bad.items())
                + ". Leave them out with drop=[...] (CLI --drop " + ",".join(bad) + "), keep "
                "the base's value with keep_base / --keep-base, or use another route",
                file=self.dset.path)

    # -- hull route ---------------------------------------------------------------------
    def hull(self) -> ModelBuild:
        kind = self.base.kind
        if kind == "mmg":
            return self._hull_mmg()
        if kind == "abkowitz":
            return self._hull_abkowitz()
        if kind == "linear":
            return self._hull_linear()
        raise InputError(f"a {kind} model cannot serve as a base for derivatives")

    def _hull_mmg(self) -> ModelBuild:
        base = self.base
        L, d = base.ship.L, base.ship.T
        s = d / L
        used = self.usable()
        bad = {}
        for n in list(used):
            t = parse_name(n)
            if n in _MMG_DROPPED:
                self.dropped[n] = "the MMG standard method has no sway-yaw added-mass coupling"
                self.warnings.append(f"{n} dropped: the MMG standard method has no sway-yaw "
                                     "added-mass coupling")
                del used[n]
            elif n in ("X0", "Xudot", "Yvdot", "Nrdot"):
                continue
            elif n in _ASYMMETRY:
                self.warnings.append(f"{n} = {used[n].value:.3g} is significant: kept as a hull "
                                     "asymmetry constant (not part of the MMG standard method)")
            elif any(x not in ("v", "r") for x in t.states) or not t.states:
                bad[n] = ("the MMG hull takes terms in v and r only; the base's rudder and "
                          "propeller models give the rudder and speed effects")
        self.unsupported(bad, "MMG hull")
        mx_base = float(np.asarray(base.params["mx"]))
        my_base = float(np.asarray(base.params["my"]))
        mx_sname = -used["Xudot"].value if "Xudot" in used else mx_base * s
        restated, notes = restate(used, self.by_source, "mmg", mx_prime=mx_sname,
                                  total_speed=self.dset.twins)
        self.notes += notes
        self.significance(used)
        conv = {n: r.value for n, r in restated.items()}
        conv.setdefault("Xudot", -mx_base * s)
        conv.setdefault("Yvdot", -my_base * s)
        mmg = sname_to_mmg(conv, d=d, L=L)
        values, terms = {}, {}
        for n, r in restated.items():
            if n in ("Xudot", "Yvdot", "Nrdot"):
                key = {"Xudot": "mx", "Yvdot": "my", "Nrdot": "Jz"}[n]
            elif n == "X0":
                key = "R0"
            else:
                key = parse_name(n).name
            how = "x L/d (MMG normalisation)"
            if key == "Yr":
                how += (f"; + m'x = {mmg['Yr'] - conv['Yr'] / s:.4g} (MMG hull Y'r has no added "
                        "mass)")
            elif key == "Xvr":
                how += "; - m'y (MMG hull X'vr has no added mass)"
            elif key == "R0":
                how = "R'0 = -X0 L/d: X0 of the towed bare hull is minus its resistance"
            elif key in ("mx", "my", "Jz"):
                how = f"m = -{n} L/d"
            values[key] = mmg[key]
            terms[key] = self.origin(key, mmg[key], r, how)
        model = base.with_values(**values)
        hull = model.hull.as_dict()
        for k, v in hull.items():
            terms.setdefault(k, TermOrigin(k, float(np.asarray(v)), "base",
                                           how=f"from the base model {base.name!r}"))
        terms.setdefault("R0", TermOrigin("R0", float(np.asarray(model.R0)), "base",
                                          how=f"from the base model {base.name!r}"))
        for k, v in model.params.items():
            terms.setdefault(k, TermOrigin(k, float(np.asarray(v)), "base",
                                           how=f"from the base model {base.name!r}"))
        if "R0" in values and model.operation.propeller_rps is None:
            try:
                n_old = float(np.asarray(base.self_propulsion_rps(base.operation.U0)))
                n_new = float(np.asarray(model.self_propulsion_rps(model.operation.U0)))
                self.notes.append(f"the propeller is trimmed to the new R'0: self-propulsion "
                                  f"point {n_new:.4g} rps (the base: {n_old:.4g} rps)")
            except InputError as exc:
                raise InputError(f"with R'0 = {values['R0']:.4g} from the table the base's "
                                 f"propeller has no self-propulsion point: {exc.reason}") from None
        model.source = (f"hull from the derivative table {self.dset.label}; rudder, propeller "
                        f"and the terms the table lacks from {base.name}")
        model.notes = f"built by pmmkit (hull route) on {base.name!r}. " + base.notes
        return self._result(model, "hull", terms)

    def _hull_abkowitz(self) -> ModelBuild:
        base = self.base
        used = self.usable()
        bad = {n: "a bare-hull table cannot hold rudder derivatives: declare the rudder in "
                  "[setup] (rudder = \"fitted\") and use the whole_ship route"
               for n in used if "d" in parse_name(n).states}
        bad.update({n: "not an acceleration term of the 3-DOF model" for n in used
                    if "dot" in n and n not in MASS_TERMS})
        self.unsupported(bad, "Abkowitz")
        hyd = base.hydrodynamic_derivatives()
        speed = {k: (float(np.asarray(hyd[k])), f"from the base {base.name!r}")
                 for k in ("Xu", "Xuu", "Yuv", "Nuv", "Yur", "Nur", "Yud", "Nud") if k in hyd}
        restated, notes = restate(used, self.by_source, "abkowitz", speed_terms=speed,
                                  total_speed=self.dset.twins)
        self.notes += notes
        self.significance(used)
        table = {n: r.value for n, r in restated.items()}
        share, share_how, composition = self._rudder_share(table)
        table = {k: v + share.get(k, 0.0) for k, v in table.items()}
        rigid = {}
        if base.rigid_body_in_derivatives:
            p = base.ship.prime()
            rigid = {k: v for k, v in rigid_body_terms(p["m"], p["xG"]).items() if k in table}
            table = {k: v + rigid.get(k, 0.0) for k, v in table.items()}
        merged = base.derivatives
        merged.update(table)
        model = AbkowitzModel(base.name, base.ship, base.operation, merged,
                              rigid_body_in_derivatives=base.rigid_body_in_derivatives,
                              surge_balance=base.surge_balance, composition=composition,
                              rudder_inflow=self.rudder_inflow or base.rudder_inflow)
        terms = {}
        for n, r in restated.items():
            how = "; ".join(x for x in (
                share_how.get(n, ""),
                f"+ rigid-body term {rigid[n]:+.4g} (the base folds them in)" if n in rigid
                else "") if x)
            terms[n] = self.origin(n, table[n], r, how)
        for k, v in model.derivatives.items():
            terms.setdefault(k, TermOrigin(k, float(np.asarray(v)), "base",
                                           how=f"from the base model {base.name!r}"))
        model.source = (f"hull from the derivative table {self.dset.label}; rudder, propeller "
                        f"and the terms the table lacks from {base.name}")
        model.notes = f"built by pmmkit (hull route) on {base.name!r}. " + base.notes
        return self._result(model, "hull", terms)

    def _rudder_share(self, table: dict[str, float]
                      ) -> tuple[dict[str, float], dict[str, str], str]:
        """What a bare-hull table's Yv, Nv, Yr, Nr need on this Abkowitz base to keep the
        model whole: (share per term, how per term, the built model's composition).

        A ``whole_ship`` base's velocity terms hold the rudder's share: the table's bare-hull
        values get it back from the base's Yd, Nd and the rudder's inflow
        (:func:`rudder_share`), or the build is refused with the routes that work. A
        ``hull_and_rudder`` base's terms hold the hull alone (its rudder acts through delta
        only): the table's replace them as they are, unless an inflow is given.
        """
        base = self.base
        inflow = self.rudder_inflow or base.rudder_inflow
        hyd = base.hydrodynamic_derivatives()
        given = [n for n in SHARE_TERMS if n in table]
        if not given:
            return {}, {}, base.composition
        if inflow is None:
            if base.composition == "whole_ship":
                raise InputError(
                    f"the base {base.name!r} is a whole-ship Abkowitz model (its "
                    f"{', '.join(SHARE_TERMS)} hold the rudder's and the propeller's share) and "
                    f"the table's {', '.join(given)} are the bare hull's: putting them in as they "
                    "are would drop the rudder's share. Routes that work: tests with the rudder "
                    "and propeller fitted (route whole_ship); an MMG base, whose rudder model "
                    "gives the share (route hull); or the base's rudder inflow, which gives the "
                    "share from its Yd, Nd (rudder_inflow = {gamma_R, l_R, uR_over_U}, CLI "
                    "--rudder-inflow gamma_R=0.5,l_R=-0.9)", file=self.dset.path)
            self.notes.append(
                f"{', '.join(given)}: the bare hull's, from the table; the base {base.name!r} "
                "keeps its rudder acting through its delta terms only (composition "
                "hull_and_rudder: its rudder inflow in drift and yaw is not modelled), so the "
                "model has no rudder share in them, as the base has none")
            return {}, {}, "hull_and_rudder"
        Yd, Nd = float(np.asarray(hyd.get("Yd", 0.0))), float(np.asarray(hyd.get("Nd", 0.0)))
        share = {n: v for n, v in rudder_share(Yd, Nd, inflow).items() if n in table}
        words = (f"gamma_R = {inflow['gamma_R']:g}, l'_R = {inflow['l_R']:g}, u_R/U = "
                 f"{inflow['uR_over_U']:g}")
        how = {n: f"bare hull {table[n]:.4g} + the base's rudder share {v:+.4g} "
                  f"(gamma_R (U/u_R){' l_R' if n[1] == 'r' else ''} {n[0]}d, {words})"
               for n, v in share.items()}
        self.notes.append(f"{', '.join(share)}: the bare hull's from the table plus the rudder's "
                          f"share from the base's Yd = {Yd:.4g}, Nd = {Nd:.4g} and its inflow "
                          f"({words}; MMG standard method); the propeller's share is zero")
        return share, how, "whole_ship"

    def _hull_linear(self) -> ModelBuild:
        used = self.usable()
        bad = {n: f"not a term of the linear model ({', '.join(LINEAR_TERMS)})" for n in used
               if n not in LINEAR_TERMS}
        self.unsupported(bad, "linear")
        self.significance(used)
        model = self.base.with_values(**{n: e.value for n, e in used.items()})
        terms = {n: TermOrigin(n, e.value, "captive", sname=n, source=e.source, runs=e.runs,
                               table_value=e.value, std_error=e.std_error, ci=e.ci)
                 for n, e in used.items()}
        for k in LINEAR_TERMS:
            terms.setdefault(k, TermOrigin(k, float(np.asarray(model.d[k])), "base",
                                           how=f"from the base model {self.base.name!r}"))
        return self._result(model, "hull", terms)

    # -- whole-ship route ---------------------------------------------------------------
    def _ship(self):
        base, campaign_ship = self.base, self.dset.ship
        if campaign_ship is None:
            if self.dset.ship_problem is not None:
                raise self.dset.ship_problem
            if base is None:
                raise InputError("the whole_ship route needs the ship's particulars: give the "
                                 "results directory of 'pmmkit analyze' (derivatives.json) or "
                                 "a base model", file=self.dset.path)
            return base.ship, "the base model's"
        if base is None:
            return campaign_ship, "the campaign's"
        # prime mass, xG and Iz of the tested hull on the base's length and density
        p = campaign_ship.prime()
        b = base.ship
        ship = replace(b, mass=p["m"] * 0.5 * b.rho * b.L ** 3, xG=p["xG"] * b.L,
                       Iz=p["Iz"] * 0.5 * b.rho * b.L ** 5)
        bp = b.prime()
        if abs(bp["m"] - p["m"]) > 0.02 * p["m"]:
            self.warnings.append(f"the campaign's ship has m' = {p['m']:.4g}, the base "
                                 f"{base.name!r} m' = {bp['m']:.4g}: the campaign's mass and "
                                 "inertia are used on the base's length")
        return ship, "the campaign's (prime), on the base's length"

    def _operation(self, ship, operation):
        if operation is not None:
            return operation
        if self.base is not None:
            return self.base.operation
        U0 = self.dset.design_speed
        if U0 is None:
            raise InputError("no approach speed: give a base model or the campaign's U",
                             file=self.dset.path)
        if not ship.scale:
            raise InputError("no rudder rate: give a base model (its steering gear is used) "
                             "or [ship] scale (the standard 2.32 deg/s is then Froude-scaled)",
                             file=self.dset.path)
        self.notes.append(f"steering gear: 35 deg limit, 2.32 deg/s full scale (x sqrt(scale) "
                          f"= {2.32 * math.sqrt(ship.scale):.4g} deg/s); approach speed "
                          f"{U0:g} m/s (the campaign's)")
        return Operation(U0=U0, rudder_limit=math.radians(35.0),
                         rudder_rate=math.radians(2.32 * math.sqrt(ship.scale)))

    def _base_value(self, name: str) -> tuple[float, str] | None:
        """A mass term of the base in the SNAME convention, or None."""
        base = self.base
        if base is None:
            return None
        if base.kind == "mmg":
            s = base.ship.T / base.ship.L
            key = {"Xudot": "mx", "Yvdot": "my", "Nrdot": "Jz"}.get(name)
            if key is None:
                return None
            return -float(np.asarray(base.params[key])) * s, f"-{key} d/L of the base {base.name!r}"
        ders = base.hydrodynamic_derivatives() if hasattr(base, "hydrodynamic_derivatives") \
            else None
        if ders and name in ders and np.any(np.asarray(ders[name]) != 0):
            return float(np.asarray(ders[name])), f"the base {base.name!r}"
        return None

    def _at_zero_rudder(self, restated: dict[str, Restated]) -> dict[str, Restated]:
        """The hull runs' terms moved from the rudder angle they were run at to delta = 0.

        Hull runs (no rudder key: static drift, PMM, circular motion without one) sat at
        ``rudder_angle`` = d0, so a term T_s of theirs (s the states, no d) measured
        T_s + T_sd d0 + T_sdd d0^2 + T_sddd d0^3 (Y0 holds the rudder's Yd d0, Xv the Xvd d0);
        the rudder runs' keys are absolute angles. The model's delta is the absolute rudder
        angle, so the rudder terms of the table (same normalisation) are taken back out. A
        test kind whose own fit has rudder terms (circular motion with and without rudder
        keys) cannot be moved: a warning says so.
        """
        d0_deg = float(self.setup.rudder_angle or 0.0)
        if abs(d0_deg) < 1e-9:
            return restated
        d0 = math.radians(d0_deg)
        with_rudder = {e.source for e in self.dset.estimates
                       if "d" in parse_name(e.name).states}
        out, moved, mixed = dict(restated), [], set()
        for n, r in restated.items():
            term = parse_name(n)
            src = r.estimate.source
            if (src not in _HULL_RUN_SOURCES or "d" in term.states
                    or any("dot" in x for x in term.states) or (term.constant and term.states)):
                continue
            if src in with_rudder:
                mixed.add(src)
                continue
            stem = term.force + "".join(term.states)
            shift, used = 0.0, []
            for k in (1, 2, 3):
                rn = canonical_name(stem + "d" * k)
                if rn in restated:
                    shift += restated[rn].value * d0 ** k
                    used.append(f"{rn} d0^{k}" if k > 1 else f"{rn} d0")
            if not used:
                continue
            how = (f"{src} runs at the rudder angle d0 = {d0_deg:g} deg of the hull runs -> "
                   f"delta = 0: {n} - ({' + '.join(used)}) = {r.value:.4g} - {shift:.4g}")
            out[n] = replace(r, value=r.value - shift,
                             conversion="; ".join(x for x in (r.conversion, how) if x))
            moved.append(n)
        if moved:
            self.notes.append(f"the hull runs had the rudder at {d0_deg:g} deg (the rudder "
                              "runs' keys are absolute angles): " + ", ".join(moved)
                              + " moved to delta = 0 with the table's rudder terms, so the "
                              "model's delta is the absolute rudder angle")
        mixed = {k for k in mixed if self._has_hull_runs(k) is not False}
        if mixed:
            self.warnings.append(
                "the hull runs had the rudder at " f"{d0_deg:g} deg, and the fits of "
                + ", ".join(sorted(mixed)) + " combine runs at their rudder keys with runs "
                "without one (if any), taken at delta = 0 there: give those runs rudder = "
                f"{d0_deg:g} (the angle they had), or their terms are biased by the rudder's "
                f"force at {d0_deg:g} deg")
        return out

    def _has_hull_runs(self, kind: str) -> bool | None:
        """True when the campaign has runs (or static table rows) of this kind without a
        rudder key, None when the campaign is not known."""
        path = self.dset.campaign
        if path is None or not Path(path).is_file():
            return None
        campaign = load_campaign(path)
        if any(r.kind == kind and not r.rudder_given for r in campaign.runs):
            return True
        for spec in campaign.tables:
            if spec.type == "static" and any(row.kind == kind and not row.rudder_given
                                             for row in spec.load().rows):
                return True
        return False

    def whole_ship(self, operation=None) -> ModelBuild:
        ship, ship_how = self._ship()
        op = self._operation(ship, operation)
        used = self.usable()
        steady = self.by_source.get(STEADY_SOURCE)
        if steady:
            used = self._take_steady(used, steady)
        bad = {n: "not an acceleration term of the 3-DOF model" for n in used
               if "dot" in n and n not in MASS_TERMS}
        self.unsupported(bad, "whole-ship Abkowitz")
        speed, derived = self._speed_terms(used, steady)
        restated, notes = restate(used, self.by_source, "abkowitz", speed_terms=speed,
                                  total_speed=self.dset.twins)
        self.notes += notes
        restated = self._at_zero_rudder(restated)
        self.significance(used)
        ders = {n: r.value for n, r in restated.items()}
        terms = {n: self.origin(n, ders[n], r) for n, r in restated.items()}
        self._surge_point(ders, terms)
        for k, (v, where) in derived.items():
            ders[k] = v
            terms[k] = TermOrigin(k, v, "base_derived", how=f"from {where}")
        self._mass_terms(ders, terms, ship)
        self._check_whole_ship(ders)
        terms["mass"] = TermOrigin("mass", ship.mass, "rigid_body", how=f"kg, {ship_how} ship")
        terms["Iz"] = TermOrigin("Iz", ship.Iz, "rigid_body",
                                 how=f"kg m^2 about O, {ship_how} ship")
        terms["xG"] = TermOrigin("xG", ship.xG, "rigid_body", how=f"m, {ship_how} ship")
        model = AbkowitzModel(self.dset.label, ship, op, ders, rigid_body_in_derivatives=False,
                              surge_balance=True)
        model.source = (f"whole-ship Abkowitz model from the captive tests of "
                        f"{self.dset.label} ({_setup_words(self.setup)})")
        model.notes = ("built by pmmkit (whole_ship route): hull, rudder and propeller effects "
                       "from the captive tests; see 'provenance'")
        return self._result(model, "whole_ship", terms)

    def _speed_terms(self, used: dict[str, Derivative], steady
                     ) -> tuple[dict[str, tuple[float, str]], dict[str, tuple[float, str]]]:
        """The speed derivatives of a whole-ship model: the table's speed-variation runs, else
        the base's force equations at fixed revolutions.

        Returns (name -> (value, where) of every speed term the restatement may use, the subset
        taken from the base).
        """
        speed: dict[str, tuple[float, str]] = {}
        derived: dict[str, tuple[float, str]] = {}
        for k in list(_BASE_SPEED) + list(_BASE_RUDDER_SPEED):
            if k in used:
                speed[k] = (used[k].value, f"{used[k].source} runs")
        missing = [k for k in list(_BASE_SPEED) + list(_BASE_RUDDER_SPEED) if k not in speed]
        if steady and any("u" in parse_name(n).states for n in steady):
            # the regression over runs at several speeds is the complete polynomial of its
            # order: nothing is added to it from the base
            missing = []
        if missing and self.base is not None:
            bst = base_speed_terms(self.base)
            for k in missing:
                if k in _BASE_SPEED:
                    derived[k] = (bst[k], f"the base {self.base.name!r} at fixed revolutions "
                                          "(its force equations, fitted over u/U0 0.3..1.1)")
                else:
                    ref = _BASE_RUDDER_SPEED[k]
                    if ref not in used or abs(bst[ref]) < 1e-12:
                        continue
                    ratio = used[ref].value / bst[ref]
                    derived[k] = (bst[k] * ratio,
                                  f"the base {self.base.name!r} at fixed revolutions, scaled by "
                                  f"the table's {ref} / the base's {ref} = {ratio:.4g}")
            speed.update(derived)
        elif missing:
            self.warnings.append(
                "no speed derivatives (" + ", ".join(missing) + "): neither speed-variation "
                "runs nor a base model give them; the surge equation and the rudder's inflow "
                "will not follow the speed loss in a turn (run static rudder and straight runs "
                "at 2-3 speeds at fixed revolutions, or give --base)")
        return speed, derived

    def _surge_point(self, ders: dict[str, float], terms: dict[str, TermOrigin]) -> None:
        """X0 by the propeller state: at a self-propulsion point the net force there (the
        straight run is the equilibrium, X0 = 0), at fixed revolutions or towed the surge
        balance's constant (said)."""
        prop = self.setup.propeller
        if "X0" in ders and prop in _SELF_PROPULSION:
            x0 = ders.pop("X0")
            terms["X0"] = replace(terms["X0"], value=0.0, origin="equilibrium",
                                  how=f"X0 = {x0:.4g} measured at the {prop.split('_')[0]} "
                                      "self-propulsion point is the net surge force there, "
                                      "not a resistance: the straight run at U0 is the "
                                      "equilibrium (X0 = 0)")
        elif "X0" in ders and prop == "fixed_rps":
            self.notes.append(f"X0 = {ders['X0']:.4g} at {self.setup.rps:g} rps: the surge "
                              "balance trims the thrust so that U0 holds on a straight course")
        elif "X0" in ders:
            self.warnings.append("the tests had no propeller: X0 is the towed resistance, "
                                 "balanced by a constant thrust, and the rudder sees no "
                                 "propeller race")

    def _mass_terms(self, ders: dict[str, float], terms: dict[str, TermOrigin], ship) -> None:
        """The acceleration terms the table lacks: the base's, else a stated rule of thumb
        (Xudot), else refused (Yvdot, Nrdot: the mass matrix needs them) or zero (said)."""
        for k in MASS_TERMS:
            if k in ders:
                continue
            got = self._base_value(k)
            if got is not None:
                ders[k] = got[0]
                terms[k] = TermOrigin(k, got[0], "base", how=f"from {got[1]}")
            elif k == "Xudot":
                m = ship.prime()["m"]
                ders[k] = -_XUDOT_RULE * m
                terms[k] = TermOrigin(k, ders[k], "estimate",
                                      how=f"-{_XUDOT_RULE:g} m' (rule of thumb for the surge "
                                          "added mass; no test and no base give it)")
                self.warnings.append(f"Xudot = {ders[k]:.3g} is a rule-of-thumb estimate "
                                     f"({_XUDOT_RULE:g} m'): no test and no base give it")
            elif k in ("Yvdot", "Nrdot"):
                raise InputError(f"{k} is needed for the mass matrix: the table (pure sway / "
                                 "pure yaw) and the base give none", file=self.dset.path)
            else:
                self.notes.append(f"{k} = 0 (not in the table nor the base)")

    def _check_whole_ship(self, ders: dict[str, float]) -> None:
        """Warn without rudder x yaw-rate couplings; refuse without the primary terms."""
        coupled = [n for n in ders if {"r", "d"} <= set(parse_name(n).states)]
        if not coupled:
            self.warnings.append(
                "no rudder x yaw-rate terms (Yrdd, Nrdd, Yrrd, Yvrd ...): the tests give the "
                "rudder force at drift but not in a turn, where its inflow angle beta_R = beta - "
                "l'_R r' is set by the yaw rate; a whole-ship model then misjudges turns and "
                "large zig-zags (run circular-motion tests with rudder, or take the MMG route "
                "with an MMG base: --route mmg_appended)")
        missing_req = [k for k in AbkowitzModel.required if k not in ders]
        if missing_req:
            raise InputError("the whole-ship model lacks " + ", ".join(missing_req)
                             + " (primary derivatives of the static drift, pure yaw and static "
                               "rudder tests)", file=self.dset.path)

    def _take_steady(self, used: dict[str, Derivative], steady: dict[str, Derivative]
                     ) -> dict[str, Derivative]:
        """Velocity and rudder terms from the steady-state regression, acceleration terms
        from the tests that give them (PMM): one consistent polynomial, never a mix."""
        out = {n: e for n, e in used.items() if "dot" in n}
        self.replaced = [f"{n} from {e.source}" for n, e in used.items()
                         if "dot" not in n and n in steady]
        for n, e in used.items():
            if "dot" not in n and n not in steady:
                self.dropped[n] = (f"not a term of the steady-state regression, which gives "
                                   f"the velocity and rudder forces as one polynomial (the "
                                   f"{e.source} value {e.value:.4g} is not added to it)")
        out.update(self.usable(steady))
        runs = {r for e in steady.values() for r in e.runs}
        self.notes.append(
            f"velocity and rudder terms: the steady-state regression ({len(steady)} terms over "
            f"{len(runs)} static and circular-motion runs); acceleration terms: "
            + (", ".join(f"{n} ({e.source})" for n, e in out.items() if "dot" in n)
               or "none from the tests"))
        return out

    def _result(self, model, route, terms) -> ModelBuild:
        return ModelBuild(model=model, route=route, setup=_setup_dict(self.setup), terms=terms,
                          dropped=dict(self.dropped), warnings=list(self.warnings),
                          notes=list(self.notes))


def _mmg_appended(dset: DerivativeTable, setup: Setup, base, drop, keep_base, name, check,
                  warn, speed=None, force_speed=False) -> ModelBuild:
    """Re-analyse the campaign with the base's rudder and propeller taken out of every run,
    then the hull route on the base (:mod:`pmmkit.model_building.appendages`)."""
    if dset.campaign is None or not Path(dset.campaign).is_file():
        raise InputError("route mmg_appended re-analyses the campaign with the base's rudder "
                         "and propeller taken out, but the table does not name a campaign file "
                         "that exists (give the 'pmmkit analyze' output directory, whose "
                         "derivatives.json names it)", file=dset.path)
    campaign = load_campaign(dset.campaign)
    U0 = campaign.condition.U or dset.design_speed
    if U0 is None:
        raise InputError("route mmg_appended needs the campaign's design speed ([condition] U)",
                         file=campaign.path, key="condition.U")
    parts = tuple(p for p, on in (("rudder", setup.has_rudder),
                                  ("propeller", setup.has_propeller)) if on)
    scaled = at_scale(base, campaign.ship)
    rps = setup.rps
    hull_angle = float(setup.rudder_angle or 0.0)
    # the base's rudder leaves each run at the angle it had: its rudder key, or for the hull
    # runs (no key) the set-up's rudder_angle
    offset = AppendageForces(scaled, U0, rps=rps, parts=parts, rudder_angle=hull_angle)
    # deferred: the analysis (statsmodels, scipy.stats: ~1 s of imports) runs in this route only
    from pmmkit.derivatives.driver import ANALYSIS_OPTIONS, analyse_campaign
    names = {v: k for k, v in ANALYSIS_OPTIONS.items()}
    overrides = {names[k]: v for k, v in dset.analysis_options.items() if k in names}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmmkitWarning)  # the analysis' own, shown by analyze
        analysis = analyse_campaign(campaign, overrides=overrides, force_offset=offset)
    hull = analysis.results
    hull.setup = Setup("bare")
    hull.label = dset.label
    hull.path = dset.path
    residual, far = {}, []
    measured, _ = dset.select()
    after, _ = hull.select()
    for n, e in after.items():
        if "d" in parse_name(n).states:
            m = measured.get(n)
            rel = (f" ({100 * (e.value / m.value):.3g} % of the measured {m.value:.4g})"
                   if m is not None and m.value else "")
            residual[n] = (f"rudder test residual {e.value:.4g} after the base's rudder was "
                           f"taken out{rel}: the base's rudder model accounts for the rest")
            if m is not None and m.value and abs(e.value / m.value) > _RUDDER_RESIDUAL:
                far.append(f"{n} {100 * e.value / m.value:+.3g} %")
    hull = hull.without(residual)
    build = build_model(hull, base, route="hull", drop=[n for n in drop if n not in residual],
                        keep_base=keep_base, name=name, check=check, warn=False, speed=speed,
                        force_speed=force_speed)
    build.route = "mmg_appended"
    build.setup = _setup_dict(setup)
    build.dropped.update(residual)
    if far:
        build.warnings.append(
            "the base's rudder model differs from the rudder tests (residual / measured: "
            + ", ".join(far) + "): the MMG model's rudder forces are the base's, not the "
            "tests'; --route whole_ship takes them from the tests")
    words = " and ".join(parts)
    build.notes.insert(0, f"the base's {words} forces ({scaled.name}, propeller at "
                          f"{offset.rps:.4g} rps"
                          + (f"; the rudder of the hull runs at {hull_angle:g} deg, of the "
                             "others at their rudder keys" if "rudder" in parts and hull_angle
                             else "")
                          + ") were taken out of every run before the hull fit, so they are "
                          "not counted twice")
    for k, t in build.terms.items():
        if t.origin == "captive":
            build.terms[k] = replace(t, how="; ".join(
                x for x in (f"after taking out the base's {words}", t.how) if x))
    build.table = str(dset.path or dset.label)
    build.model.name = name or f"{dset.label} (MMG hull on {base.name})"
    if warn:
        for w in build.warnings:
            warnings.warn(f"{build.model.name}: {w}", PmmkitWarning, stacklevel=3)
    return build
