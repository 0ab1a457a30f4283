"""The model against the trials: every trial run again on a manoeuvring model, and the deviation.

For each trial (``docs/trials.md``, "The model against the trials"):

1. **the speed**: the model starts from a steady straight approach at the trial's own
   approach speed U0 (:attr:`pmmkit.trials.record.TrialRecord.U0`), at the model's scale: a
   record at another scale is Froude-scaled by lambda = L_model / L_trial (speeds and times
   x sqrt(lambda), lengths x lambda, rudder rates / sqrt(lambda)), and the model's run scaled
   back, so that the table compares at the trials' scale (:func:`scaling`);
2. **the rudder**: the trial's measured rudder reduced to its movements
   (:func:`pmmkit.trials.record.rudder_moves`: the held angles, the instant each movement began
   and the instant it reached the new angle), run again as orders of
   :class:`pmmkit.simulation.manoeuvres.MovesController`: from the approach's held angle, each
   movement to its held angle at its own measured rate (the trial's steering gear, not the
   model's), so that the model's rudder does what the trial's did, ramps and timing included,
   without the sensor noise of the raw channel (:func:`rudder_orders`); a zig-zag's
   reversals come at the trial's times, not when the model's heading reaches the switching
   heading: the model is given the trial's input and its response is compared;
3. **the indices**: the simulation, back at the trials' scale, becomes a
   :class:`~pmmkit.trials.record.TrialRecord` with the trial's rudder movements, and
   :func:`pmmkit.trials.analysis.trial_indices` reads it: the same function, with the same
   definitions and missing-index reasons, as the trial's own indices;
4. **the deviation** E% = (model - trial) / trial x 100 of every index both give
   (:func:`deviation_rows`), for each trial and for each group of repeats (the trial's mean,
   its sample standard deviation and n against the mean of the model's runs of those trials,
   each from its own U0 and rudder);
5. **the Monte Carlo** (when the caller gives the model's coefficients of N draws of its
   estimates, :func:`pmmkit.uncertainty.draw_coefficients`): every trial run for the nominal
   model and each draw, the trials of one kind and all their draws one batch, the 2.5 / 97.5 %
   quantiles of every index and whether the trial lies inside.

The trials of one kind are simulated as one batch (one integration of trials x draws
members, each with its own U0 and rudder movements); different kinds run apart because their
runs differ in length by up to a factor of ten (a spiral against a turn).

**Waves.** A trial in waves (``waves`` of the trial or of ``[condition]``) is run in its own
sea when the caller gives the mean wave-load coefficients of the model's ship
(``wave_loads``: :class:`pmmkit.seakeeping.WaveLoadCoefficients`, as ``pmmkit simulate
--wave-loads`` reads them): the model becomes
:class:`pmmkit.models.wave_loads.WaveLoadedModel` in that sea, the mean loads evaluated at
every step at the encounter angle and speed of the moment, as in ``pmmkit simulate --waves``.
The sea (:func:`model_sea`) is the trial's Froude-scaled to the model (heights, wavelengths and
depth x lambda, periods x sqrt(lambda)) and turned into the model's axes, x along the trial's
approach heading: a ``from`` in the record's axes (:func:`pmmkit.trials.file.sea_words`) less
the approach heading psi0. The trials of one kind in one sea are one batch (the step that of
the whole kind, so that a calm trial runs as it would without the waves of the others).
Without ``wave_loads`` every trial runs in calm water and one in waves is flagged.

Checked before anything runs (:func:`conditions`): a trial whose Froude number lies outside
the speeds the model's data cover warns (:meth:`pmmkit.models.coverage.Coverage.findings`;
near the critical speed of shallow water it is refused, as ``pmmkit simulate`` refuses it),
and a trial in shallow water, or in waves against a calm-water run, is flagged.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.models.base import ManoeuvringModel
from pmmkit.models.coverage import froude
from pmmkit.models.wave_loads import SeaLoads, WaveLoadedModel
from pmmkit.seakeeping.sea import parse_waves
from pmmkit.simulation.in_waves import steady_speed
from pmmkit.simulation.indices import (pull_out_indices, spiral_indices, turning_indices,
                                       zigzag_indices)
from pmmkit.simulation.integration import Trajectory, divergence_message
from pmmkit.simulation.manoeuvres import rudder_moves_run
from pmmkit.trials.analysis import TrialResult, index_unit, repeat_groups, trial_indices
from pmmkit.trials.file import TrialShip, TrialSpec
from pmmkit.trials.record import TrialRecord

__all__ = ["Scaling", "ModelTrial", "scaling", "rudder_orders", "model_sea", "conditions",
           "run_on_model", "deviation_rows", "group_rows", "KINDS", "NOT_COMPARED",
           "DEEP_H_OVER_T", "LONGER", "STEP_PRIME", "PROPULSION_WORDS"]

#: The trial kinds a model is run for. A course-keeping trial is the ship and its autopilot in
#: a closed loop: its rudder, run again open-loop, does not test the model's course keeping,
#: and the trials file does not give the autopilot's gains.
KINDS = ("turning", "zigzag", "pullout", "spiral")
#: Values that are the trial's inputs, the same for the model by construction (approach speed,
#: rudder executes and angles) or that depend on how long a run is: listed, not compared.
NOT_COMPARED = ("approach_speed_m_s", "approach_heading_deg", "execute_rudder_deg",
                "heading_change_max_deg", "release_t_s", "release_rudder_deg", "n_steps",
                "initial_turning_time_s", "period_s")
#: Water deeper than this many draughts is deep (PIANC: h/T > 3, where no shallow-water
#: correction is made, ``pmmkit.shallow_water``).
DEEP_H_OVER_T = 3.0
#: A turn or a zig-zag of the model runs this much longer than the record (the rudder held as
#: the record left it): a model that turns a little slower still reaches the heading the
#: record's indices are read at. Pull-outs and spirals read values at the record's end and
#: run exactly as long.
LONGER = 1.25
#: Integration (and output) step of the model's runs, in L/U0 of the slowest trial of a batch:
#: a tenth of the standard manoeuvres' (:data:`pmmkit.simulation.DEFAULT_STEP_PRIME`), about
#: the sampling of a tank record. A swing's largest yaw rate and drift angle lie at a rudder
#: reversal, a corner of r(t), and are read from the samples around it: at 0.2 L/U0 they are
#: up to 6 % off a finely sampled run, at 0.01 L/U0 within 0.1 %.
STEP_PRIME = 0.01
#: Relative difference of lengths taken as one scale.
_SAME_SCALE = 0.01
#: Largest relative difference of the length ratio from a declared scale.
_SCALE_TOLERANCE = 0.02


def _compared(name: str) -> bool:
    return not (name in NOT_COMPARED or name.startswith("execute_")
                or (name.startswith("step_") and name.endswith("_rudder_deg")))


@dataclass(frozen=True)
class Scaling:
    """How the trials are put at the model's scale.

    Attributes
    ----------
    factor : float
        lambda = L_model / L_trial (1: the same scale).
    note : str or None
        What was done, in words (None: nothing to say).
    """

    factor: float
    note: str | None = None

    @property
    def root(self) -> float:
        """sqrt(lambda): the factor of speeds and times."""
        return math.sqrt(self.factor)


def scaling(model: ManoeuvringModel, ship: TrialShip, file=None) -> Scaling:
    """Froude scaling of the trials to the model.

    The same scale when the lengths agree within 1 %; else a declared scale must say which
    ship is the model of which: the trials' ``[ship] scale`` (model-scale records against a
    full-scale model, L_model / L_trial ~ scale) or the model's ``ship.scale`` (full-scale
    records against a model-scale model, L_model / L_trial ~ 1 / scale), within 2 %. The
    factor is the ratio of the lengths, so that lengths over L agree exactly.

    Raises
    ------
    InputError
        Lengths that differ without a scale that explains them.
    """
    ratio = model.ship.L / ship.L
    if abs(ratio - 1.0) <= _SAME_SCALE:
        return Scaling(1.0)
    declared = [(s, what) for s, what in (
        (ship.scale, f"the trials' [ship] scale = {ship.scale:g}" if ship.scale else ""),
        (1.0 / model.ship.scale if getattr(model.ship, "scale", None) else None,
         f"the model's scale 1:{getattr(model.ship, 'scale', 0) or 0:g}")) if s]
    fits = [(s, what) for s, what in declared if abs(ratio / s - 1.0) <= _SCALE_TOLERANCE]
    if not fits:
        said = (" (" + "; ".join(f"{w}, a length ratio of {s:.5g}" for s, w in declared) + ")"
                if declared else "")
        raise InputError(f"the model {model.name!r} has L = {model.ship.L:g} m and the trials' "
                         f"ship L = {ship.L:g} m, a ratio of {ratio:.5g}, which no declared "
                         f"scale explains{said}: give [ship] scale (L_ship / L_model of "
                         "model-scale records) to Froude-scale them to the model, or a model "
                         "of the trials' ship at their scale", file=file, key="ship.scale")
    return Scaling(ratio, f"the trials (L = {ship.L:g} m) are Froude-scaled to the model "
                          f"(L = {model.ship.L:g} m) by lambda = L_model / L_trial = "
                          f"{ratio:.5g} ({fits[0][1]}): approach speeds and times x "
                          "sqrt(lambda), lengths x lambda, rudder rates / sqrt(lambda), "
                          "angles as they are; the model's runs are scaled back, and the "
                          "table compares at the trials' scale (indices over L, in L/U0 and "
                          "angles are the same at both)")


def rudder_orders(rec: TrialRecord, model: ManoeuvringModel, sc: Scaling, threshold_deg: float,
                  who: str) -> tuple[dict, list[str]]:
    """The trial's rudder movements as orders at the model's scale.

    Each movement (:class:`pmmkit.trials.record.Move`) begins at its execute time and goes to
    its held angle at its measured rate |end - start| / (t_end - t); a movement the record
    resolves in less than one sample gets the rate of one sample interval. An angle beyond the
    model's rudder limit by less than the rudder threshold (the record's noise) is taken at the
    limit and said; further beyond, the model cannot run the trial.

    Returns
    -------
    (dict, list of str)
        ``times`` (s), ``orders_deg``, ``rates_deg_s`` (arrays of the movements),
        ``start_deg`` (the approach's held angle), at the model's scale; and notes.

    Raises
    ------
    InputError
        A movement to an angle beyond the model's rudder limit.
    """
    notes: list[str] = []
    lim = math.degrees(model.operation.rudder_limit)
    s = sc.root
    dt = float(np.median(np.diff(rec.t))) if rec.t.size > 1 else 0.0

    def held(a: float) -> float:
        if abs(a) <= lim:
            return a
        if abs(a) - lim <= threshold_deg:
            notes.append(f"the record's rudder held {a:.4g} deg, beyond the model's limit "
                         f"{lim:g} deg by less than the rudder threshold ({threshold_deg:g} "
                         f"deg, the record's noise): taken as {math.copysign(lim, a):g} deg")
            return math.copysign(lim, a)
        raise InputError(f"{who}: the trial's rudder went to {a:.4g} deg, beyond the rudder "
                         f"limit {lim:g} deg of the model {model.name!r}: the model cannot run "
                         "this trial", file=rec.file)

    times, orders, rates = [], [], []
    for m in rec.moves:
        t0 = max(m.t, 0.0)
        if times and t0 * s <= times[-1]:
            continue  # (movements are apart in time; a duplicate instant is skipped)
        size = abs(math.degrees(m.size))
        ramp = max(m.t_end - m.t, dt)
        times.append(t0 * s)
        orders.append(held(math.degrees(m.end)))
        rates.append(size / (ramp * s) if ramp > 0 else math.nan)
    start = held(math.degrees(rec.moves[0].start))
    if abs(start) > 0.5 * threshold_deg:
        notes.append(f"the approach held the rudder at {start:.3g} deg (the trial ship's "
                     "neutral angle, which a symmetric model does not have): the orders are "
                     "the measured angles")
    return ({"times": np.array(times), "orders_deg": np.array(orders),
             "rates_deg_s": np.array(rates), "start_deg": start}, notes)


def model_sea(spec: TrialSpec, rec: TrialRecord, sc: Scaling, file=None):
    """The sea of a trial's run on the model: the trial's sea at the model's scale, in the
    model's axes.

    Froude scaling with the trials' :class:`Scaling` (lambda = L_model / L_trial): heights,
    the water depth (the sea's own ``depth`` or the trial's) and so the wavelengths x lambda,
    periods x sqrt(lambda); steepness, lambda / L and the encounter angles are kept. The
    direction: ``heading`` (the encounter angle at the approach) is kept; ``from`` (the
    direction the waves come from in the record's axes, as its heading channel with its
    declared ``heading_sign`` reads headings, :func:`pmmkit.trials.file.sea_words`) becomes
    ``from`` relative to the approach course, as ``pmmkit simulate --waves`` takes it:
    from - psi0, psi0 the approach heading of the record (both in pmmkit's sense, positive to
    starboard). A sea from dead ahead of the approach is head seas for the model.

    Parameters
    ----------
    spec : TrialSpec
        The trial (its ``wave_keys``, ``heading_sign``, ``depth``).
    rec : TrialRecord
        Its cleaned record (``psi0``, rad).
    sc : Scaling
        The trials' scaling to the model (:func:`scaling`).
    file : path, optional
        The trials file, named by an error.

    Returns
    -------
    RegularSea or IrregularSea or None
        None: the trial ran in calm water.

    Raises
    ------
    InputError
        A sea the scaled depth breaks (the rules of :func:`pmmkit.seakeeping.sea.parse_waves`).
    """
    if spec.wave_keys is None:
        return None
    keys = {k: float(v) for k, v in spec.wave_keys.items()}
    lam, s = sc.factor, sc.root
    for k in ("H", "Hs", "depth"):
        if k in keys:
            keys[k] *= lam
    for k in ("T", "Tp"):
        if k in keys:
            keys[k] *= s
    if "from" in keys:
        frm = keys["from"] if spec.heading_sign == "starboard_positive" else -keys["from"]
        keys["from"] = float(np.mod(frm - math.degrees(rec.psi0), 360.0))
    depth = None if spec.depth is None else spec.depth * lam
    return parse_waves(keys, depth=depth, key=f"{spec.key}.waves", file=file)


def conditions(results: list[TrialResult], model: ManoeuvringModel, sc: Scaling, *,
               wave_source: str | None = None, propulsion: str = "rps", file=None
               ) -> tuple[list[dict], list[str]]:
    """The speed, the water depth and the waves of every trial beside the model's.

    Returns
    -------
    (list of dict, list of str)
        Per trial: ``U0_m_s`` (the trial's), ``U0_model_m_s`` (at the model's scale), ``Fn``,
        ``depth_m``, ``h_over_T``, ``waves``, ``flags`` (sentences: a speed outside the
        model's data, shallow water, or waves against a calm-water run) and ``notes``; a trial
        in waves run in its sea (``wave_source`` given) also ``sea_model`` (the model's sea in
        words, :func:`model_sea`), ``wave_direction_model_deg`` (mu, deg, the direction the
        waves travel toward in the model's axes) and ``encounter_at_approach_deg`` (chi at
        the approach, 180 = head seas), with a note instead of the flag; and the refusals (a
        trial near the critical speed of shallow water the model's tests stayed below; raised
        by the caller unless the model is forced).

    Other parameters
    ----------------
    wave_source : str, optional
        The mean wave loads a trial in waves is run with (:func:`run_on_model`), in words
        (e.g. ``pmmkit simulate --wave-loads``'s SOURCE); None: calm-water runs.
    propulsion : {"rps", "speed", "approach"}
        How the model meets the added resistance (:mod:`pmmkit.models.wave_loads`), said.
    file : path, optional
        The trials file, named by an error of :func:`model_sea`.
    """
    s, ship = sc.root, model.ship
    cov = model.operation.tested
    out, refusals = [], []
    for res in results:
        rec, spec = res.record, res.spec
        U = rec.U0 * s
        Fn = froude(U, ship.L, ship.g)
        flags, notes = [], []
        if cov is not None:
            warn, refuse = cov.findings(U, ship.L, ship.T, ship.g)
            flags += [f"the speed: {w}" for w in warn]
            refusals += [f"{spec.key} ({spec.label!r}): {r}" for r in refuse]
            flags += [f"the speed: {r}" for r in refuse]
            model_hT = cov.h_over_T
        else:
            Fn0 = froude(model.operation.U0, ship.L, ship.g)
            notes.append(f"the model does not state the speeds its data cover (no "
                         f"operation.tested): the trial's Fn {Fn:.3f} beside the model's "
                         f"design Fn {Fn0:.3f} is not checked")
            model_hT = None
        hT = None if spec.depth is None else spec.depth * sc.factor / ship.T
        if hT is not None and model_hT is None and hT <= DEEP_H_OVER_T:
            flags.append(f"shallow water: the trial ran at a depth of {spec.depth:g} m, h/T = "
                         f"{hT:.3g} (at most {DEEP_H_OVER_T:g}), against a deep-water model: the "
                         "deviation holds the shallow-water effect the model lacks")
        elif model_hT is not None and (hT is None or abs(hT / model_hT - 1.0) > 0.1):
            flags.append(f"the water depth: the model's tests ran at h/T = {model_hT:.3g}, the "
                         "trial " + ("in water of unstated depth (deep)" if hT is None else
                                     f"at h/T = {hT:.3g}"))
        elif hT is not None:
            notes.append(f"the trial's depth {spec.depth:g} m is h/T = {hT:.3g}: "
                         + ("deep water, as the model's" if model_hT is None else
                            "the model's tests' depth"))
        sea = None
        if spec.waves is not None and wave_source is not None:
            sea = model_sea(spec, rec, sc, file=file)
            notes.append(f"waves: the model ran in the trial's sea, at the model's scale "
                         f"{sea.describe(ship.L)}, with the mean wave loads of {wave_source} "
                         f"({PROPULSION_WORDS[propulsion]}); the wave-frequency motion is not "
                         "modelled (the trial's is filtered out of its record)")
        elif spec.waves is not None:
            flags.append(f"waves: the trial ran in {spec.waves}, against a calm-water model: "
                         "the deviation holds the waves' effect (the added resistance and "
                         "drift forces) the model lacks")
        c = {"U0_m_s": rec.U0, "U0_model_m_s": U, "Fn": Fn, "depth_m": spec.depth,
             "h_over_T": hT, "waves": spec.waves, "flags": flags, "notes": notes}
        if sea is not None:
            c.update(sea_model=sea.describe(ship.L), wave_direction_model_deg=sea.mu_deg,
                     encounter_at_approach_deg=sea.approach_heading_deg)
        out.append(c)
    return out, refusals


#: The propulsion in waves in words (:mod:`pmmkit.models.wave_loads`).
PROPULSION_WORDS = {"rps": "propulsion rps: the calm-water propulsion of the approach speed at "
                            "fixed revolutions, so the model slows in the waves",
                    "speed": "propulsion speed: the speed held, the added resistance met by "
                             "thrust",
                    "approach": "propulsion approach: steady at the trial's approach speed in "
                                "its sea (the added resistance there met by an extra thrust, "
                                "held), as the trial ship was before its execute"}


@dataclass
class ModelTrial:
    """One trial run on the model.

    Attributes
    ----------
    result : TrialResult
        The trial.
    record : TrialRecord or None
        The model's run at the trials' scale, with the trial's rudder movements (None when it
        diverged).
    values, missing : dict
        The model's indices (:func:`pmmkit.trials.analysis.trial_indices`) and what it could
        not give, with the reason. A zig-zag's ``initial_turning_time_s`` and ``period_s``
        are the trial's executes (the model reverses its rudder when the trial did): not
        compared (:data:`NOT_COMPARED`).
    orders : dict
        The rudder orders at the model's scale (:func:`rudder_orders`).
    notes : list of str
    samples : dict or None
        With draws: index -> (n_draws,) array of the draws' indices (NaN where a draw
        diverged or does not give it); ``diverged`` -> (n_draws,) bool.
    band : dict or None
        With draws: ``t`` (s, the trials' scale) and the 2.5 / 97.5 % quantiles of the
        heading ``psi_lo``, ``psi_hi`` (rad) over the draws.
    """

    result: TrialResult
    record: TrialRecord | None
    values: dict
    missing: dict
    orders: dict
    notes: list = field(default_factory=list)
    samples: dict | None = None
    band: dict | None = None


def _scaled_back(traj: Trajectory, i, keep: np.ndarray, sc: Scaling) -> dict:
    """Members ``i`` of a run at the model's scale, cut to ``keep``, at the trials' scale."""
    lam, s = sc.factor, sc.root
    return {"t": traj.t[keep] / s, "x": traj.x[i][..., keep] / lam,
            "y": traj.y[i][..., keep] / lam, "psi": traj.psi[i][..., keep],
            "u": traj.u[i][..., keep] / s, "v": traj.v[i][..., keep] / s,
            "r": traj.r[i][..., keep] * s, "delta": traj.delta[i][..., keep]}


def _as_record(arrays: dict, rec: TrialRecord, model: ManoeuvringModel) -> TrialRecord:
    return TrialRecord(label=rec.label, kind=rec.kind, file=f"model {model.name}",
                       t=arrays["t"], x=arrays["x"], y=arrays["y"], psi=arrays["psi"],
                       u=arrays["u"], v=arrays["v"], r=arrays["r"], delta=arrays["delta"],
                       L=rec.L, U0=rec.U0, t_execute=0.0, psi0=0.0, side=rec.side,
                       moves=rec.moves, heading_deg=rec.heading_deg, rudder_deg=rec.rudder_deg,
                       sources={"all": f"simulated by {model.name}"})


def _batch_indices(arrays: dict, res: TrialResult) -> dict:
    """The indices of many runs of one trial (the draws of a Monte Carlo), by the functions
    :func:`pmmkit.trials.analysis.trial_indices` calls, with the trial's events (its zig-zag
    executes, its release, its spiral steps): index -> (n,) array."""
    rec, spec = res.record, res.spec
    n = arrays["x"].shape[0]
    traj = Trajectory(t=arrays["t"], L=rec.L, U0=np.full(n, rec.U0),
                      events={"side": np.full(n, rec.side)},
                      **{k: arrays[k] for k in ("x", "y", "psi", "u", "v", "r", "delta")})
    kind = spec.kind
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmmkitWarning)  # the nominal's warnings are kept
        if kind == "turning":
            ind = turning_indices(traj, psi_end_deg=spec.steady_at, side=traj.events["side"])
        elif kind == "zigzag":
            ex = np.full((n, 5), np.nan)
            for k in range(5):
                ex[:, k] = res.values.get(f"execute_{k + 1}_s", math.nan)
            traj.events["execute_t"] = ex
            ind = zigzag_indices(traj, heading_deg=spec.heading, side=traj.events["side"])
        elif kind == "pullout":
            traj.events["release_t"] = np.full(n, res.values["release_t_s"])
            ind = pull_out_indices(traj)
        else:  # spiral: a batch of one at a time (spiral_indices reads one run)
            ends = [m.t for m in rec.moves[1:]] + [float(rec.t[-1])]
            steps = [(m.t_end, e) for m, e in zip(rec.moves, ends)]
            parts = [spiral_indices(traj.members(slice(i, i + 1)), steps) for i in range(n)]
            ind = {k: np.array([float(np.asarray(p.get(k, math.nan)).reshape(-1)[0])
                                for p in parts]) for k in parts[0]}
    return {k: np.asarray(v, dtype=float).reshape(-1) for k, v in ind.items()
            if np.ndim(v) <= 1 and np.size(v) == n}


def run_on_model(model: ManoeuvringModel, results: list[TrialResult], ship: TrialShip, *,
                 coefficients: dict | None = None, dt: float | None = None,
                 wave_loads=None, propulsion: str = "rps", file=None
                 ) -> tuple[list[ModelTrial], Scaling]:
    """Run every trial on the model, from its approach speed with its measured rudder.

    Parameters
    ----------
    model : ManoeuvringModel
        One parameter set.
    results : list of TrialResult
        The trials (:func:`pmmkit.trials.analysis.analyse_trial`).
    ship : TrialShip
        The trials' ship (its length and scale, :func:`scaling`).
    coefficients : dict, optional
        A Monte Carlo: model coefficient -> (n_sets,) values, set 0 the nominal model's and
        sets 1 ... the draws' (:func:`pmmkit.uncertainty.draw_coefficients`); every trial is
        then run for every set, the trials of one kind and all their sets as one batch.
    dt : float, optional
        Integration step, s at the model's scale (default :data:`STEP_PRIME` L/U0 of the
        slowest trial of a kind).
    wave_loads : WaveLoadCoefficients, optional
        The mean wave-load coefficients of the model's ship: a trial in waves then runs in its
        own sea (:func:`model_sea`) on
        :class:`pmmkit.models.wave_loads.WaveLoadedModel`, the trials of one kind in one sea
        one batch. None: every trial in calm water.
    propulsion : {"rps", "speed", "approach"}
        How the model meets the added resistance in waves (:mod:`pmmkit.models.wave_loads`).
    file : path, optional
        The trials file, named by an error of the sea.

    Returns
    -------
    (list of ModelTrial, Scaling)

    Raises
    ------
    InputError
        A trial kind the model is not run for (course keeping), a record without a speed,
        a rudder angle beyond the model's limit, lengths that no scale explains.
    """
    sc = scaling(model, ship, file=results[0].spec.file if results else None)
    n_sets = 1
    if coefficients:
        n_sets = {np.size(v) for v in coefficients.values()}.pop()
    prepared = []
    for res in results:
        spec, rec = res.spec, res.record
        who = f"{spec.key} ({spec.label!r})"
        if spec.kind not in KINDS:
            raise InputError(f"{who}: a {spec.kind.replace('_', '-')} trial is not run on a "
                             "model: it is the ship and its autopilot in a closed loop, whose "
                             "rudder run again open-loop does not test the model's course "
                             "keeping (and the trials file gives no autopilot gains); compare "
                             "it with 'pmmkit simulate --maneuver course-keeping'. The model "
                             f"runs {', '.join(KINDS)} trials", file=spec.file)
        if not (rec.has_speed and math.isfinite(rec.U0)):
            raise InputError(f"{who}: the record has no speed (no velocities, positions or "
                             "speed), so its approach speed, from which the model runs, is "
                             "unknown", file=rec.file)
        orders, notes = rudder_orders(rec, model, sc, spec.rudder_threshold, who)
        prepared.append((res, orders, notes))
    out: list[ModelTrial | None] = [None] * len(results)
    for kind in KINDS:
        idx = [j for j, (res, _, _) in enumerate(prepared) if res.spec.kind == kind]
        if not idx:
            continue
        # the step of the whole kind: a trial runs alike whatever sea the others ran in
        step = dt if dt is not None else STEP_PRIME * model.ship.L / float(
            np.min([prepared[j][0].record.U0 * sc.root for j in idx]))
        seas: dict = {}  # sea (None: calm) -> the trials in it, in the trials' order
        for j in idx:
            res = prepared[j][0]
            sea = None if wave_loads is None else model_sea(res.spec, res.record, sc, file)
            seas.setdefault(sea, []).append(j)
        for sea, js in seas.items():
            batch = model if sea is None else WaveLoadedModel(
                model, SeaLoads(wave_loads, sea, propulsion))
            for j, mt in zip(js, _run_kind(batch, [prepared[j] for j in js], sc, n_sets,
                                           coefficients, step)):
                if sea is not None and propulsion == "rps":
                    mt.notes.append(_approach_in_sea(batch, mt.result.record.U0, sc))
                out[j] = mt
    return out, sc


def _approach_in_sea(batch, U0: float, sc: Scaling) -> str:
    """What the model's fixed revolutions do on the trial's approach in its sea: the steady
    straight speed there (:func:`pmmkit.simulation.in_waves.steady_speed`), at the trials'
    scale. The trial ship held U0 in the sea before its execute, at revolutions the trials
    file does not give; the model starts at U0 with the calm-water revolutions of U0 and
    tends to this lower speed, which the deviation of a speed or a time then holds."""
    try:
        Us = float(steady_speed(batch, U0 * sc.root)[0]) / sc.root
    except InputError as exc:
        return (f"waves: at the calm-water revolutions of U0 = {U0:.4g} m/s the model finds "
                f"no steady speed on the approach heading in this sea ({exc.reason})")
    return (f"waves: at the calm-water revolutions of U0 = {U0:.4g} m/s the model settles at "
            f"{Us:.4g} m/s ({100.0 * (Us / U0 - 1.0):+.1f} %) on the approach heading in this "
            "sea, where the trial ship held U0 before its execute (its revolutions in the sea "
            "are not in the trials file): the model's run starts at U0 and tends to the lower "
            "speed; --propulsion speed holds the speed instead")


def _run_kind(model, items, sc: Scaling, n_sets: int, coefficients, dt) -> list[ModelTrial]:
    """The trials of one kind in one sea (and every coefficient set) as one batch."""
    s = sc.root
    n_trials = len(items)
    width = max(o["times"].size for _, o, _ in items)
    shape = (n_trials * n_sets, width)
    times, orders, rates = np.full(shape, np.inf), np.zeros(shape), np.ones(shape)
    start, U0, t_end = np.zeros(shape[0]), np.zeros(shape[0]), np.zeros(n_trials)
    for j, (res, o, _) in enumerate(items):
        rows = slice(j * n_sets, (j + 1) * n_sets)
        k = o["times"].size
        times[rows, :k], orders[rows, :k], rates[rows, :k] = (o["times"], o["orders_deg"],
                                                              o["rates_deg_s"])
        start[rows] = o["start_deg"]
        U0[rows] = res.record.U0 * s
        longer = LONGER if res.spec.kind in ("turning", "zigzag") else 1.0
        t_end[j] = float(res.record.t[-1]) * s * longer
    if dt is None:
        dt = STEP_PRIME * model.ship.L / float(np.min(U0))
    batch = model
    if coefficients:
        batch = model.with_values(**{k: np.tile(np.asarray(v, dtype=float), n_trials)
                                     for k, v in coefficients.items()})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PmmkitWarning)
        # the speeds beside the model's data are said per trial (conditions), not per batch
        warnings.filterwarnings("ignore", message=".*outside what the tests covered",
                                category=PmmkitWarning)
        traj = rudder_moves_run(batch, times, orders, rates, start, U0=U0,
                                t_max=float(np.max(t_end)), dt=dt, on_divergence="flag")
    said = list(dict.fromkeys(str(w.message) for w in caught
                              if issubclass(w.category, PmmkitWarning)))
    out = []
    for j, (res, o, notes) in enumerate(items):
        i0 = j * n_sets
        keep = traj.t <= t_end[j] * (1 + 1e-12)
        notes = list(notes) + said
        mt = ModelTrial(result=res, record=None, values={}, missing={}, orders=o, notes=notes)
        if traj.diverged is not None and traj.diverged[i0]:
            why = divergence_message(batch, traj, i0, name_member=False) or "it diverged"
            mt.missing = {k: f"the model's run diverged: {why}" for k in res.values
                          if _compared(k)}
            mt.notes.append(f"the model's run diverged: {why}")
        else:
            rec = _as_record(_scaled_back(traj, i0, keep, sc), res.record, model)
            mt.record = rec
            try:
                mt.values, mt.missing, more = trial_indices(rec, res.spec)
                mt.notes += [f"model: {n}" for n in more]
            except InputError as exc:  # the model's run gives nothing of the kind
                why = exc.reason
                mt.missing = {k: f"the model's run: {why}" for k in res.values if _compared(k)}
                mt.notes.append(f"the model's run gives no {res.spec.kind} index: {why}")
        if n_sets > 1:
            rows = np.arange(i0 + 1, i0 + n_sets)
            arrays = _scaled_back(traj, rows, keep, sc)
            samples = _batch_indices(arrays, res)
            bad = (traj.diverged[rows] if traj.diverged is not None
                   else np.zeros(rows.size, bool))
            for v in samples.values():
                v[bad] = np.nan
            samples["diverged"] = bad
            mt.samples = samples
            ok = ~bad
            if ok.sum() >= 2:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    lo, hi = np.nanquantile(arrays["psi"][ok], [0.025, 0.975], axis=0)
                mt.band = {"t": arrays["t"], "psi_lo": lo, "psi_hi": hi}
        out.append(mt)
    return out


def _quantiles(a) -> tuple[float, float, float, int]:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    if a.size < 2:
        return math.nan, math.nan, math.nan, int(a.size)
    q = np.quantile(a, (0.025, 0.5, 0.975))
    return float(q[0]), float(q[1]), float(q[2]), int(a.size)


def _row(name: str, trial: float, model: float | None, *, std=None, n=1, draws=None,
         model_missing: str | None = None) -> dict:
    diff = None if model is None else model - trial
    e = (100.0 * diff / trial) if diff is not None and trial != 0 else None
    row = {"index": name, "unit": index_unit(name), "trial": trial, "trial_std": std,
           "trial_n": n, "model": model, "difference": diff, "E_percent": e}
    if model_missing:
        row["model_missing"] = model_missing
    if draws is not None:
        lo, med, hi, k = _quantiles(draws)
        row.update({"mc_q2.5": lo, "mc_median": med, "mc_q97.5": hi, "mc_n": k,
                    "trial_inside": (bool(lo <= trial <= hi) if math.isfinite(lo) else None)})
    return row


def deviation_rows(mt: ModelTrial) -> list[dict]:
    """One trial's deviation table: per index the trial has (and the model is compared on)
    the trial value, the model value, model - trial, E% = 100 (model - trial) / trial (None
    for a trial value of zero) and, with draws, the 2.5 / 50 / 97.5 % quantiles of the draws
    and whether the trial lies inside the 95 % interval."""
    rows = []
    for k, v in mt.result.values.items():
        if not _compared(k):
            continue
        draws = None if mt.samples is None else mt.samples.get(k)
        rows.append(_row(k, v, mt.values.get(k), draws=draws,
                         model_missing=None if k in mt.values else
                         mt.missing.get(k, "not given by the model's run")))
    return rows


def group_rows(model_trials: list[ModelTrial]) -> list[tuple]:
    """The repeats (:func:`pmmkit.trials.analysis.repeat_groups`) against the model: per group
    ``(RepeatGroup, rows)``, a row per index with the trial's mean, sample standard deviation
    and n, the mean of the model's runs of the same trials (each from its own U0 and rudder)
    over the trials that give the index, E% of the means and, with draws, the quantiles of the
    draws' means (draw k of the model is one model: its runs of every trial are averaged)."""
    by_label = {mt.result.spec.label: mt for mt in model_trials}
    out = []
    for g in repeat_groups([mt.result for mt in model_trials]):
        members = [by_label[lab] for lab in g.labels]
        rows = []
        for k, mean in g.mean.items():
            if not _compared(k):
                continue
            have = [m for m in members if k in m.result.values]
            mv = [m.values[k] for m in have if k in m.values]
            model = float(np.mean(mv)) if len(mv) == len(have) else None
            draws = None
            if all(m.samples is not None and k in m.samples for m in have):
                draws = np.mean([m.samples[k] for m in have], axis=0)
            rows.append(_row(k, mean, model, std=g.std.get(k), n=g.n.get(k, 0), draws=draws,
                             model_missing=None if model is not None else
                             "not given by every model run of the group"))
        out.append((g, rows))
    return out
