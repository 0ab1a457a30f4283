"""Result objects of the captive-test analysis: derivatives, refusals, per-run fits, tables.

Every derivative carries its value (SNAME L^2 prime), standard error, the degrees of freedom of
that standard error (for a t-distribution confidence interval), the test kind it came from, the
runs used and the method. Terms the data cannot identify are not reported as numbers: they are
:class:`Refusal` entries that say which data would identify them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pandas is imported where a frame is made or read by it: a table-based
    import pandas as pd  # command reads pmmkit's plain tables without it (files.plain_csv)

from pmmkit._json import json_ready
from pmmkit.record import time_word

__all__ = ["Derivative", "Refusal", "RunResult", "DERIVATIVE_COLUMNS", "STEADY_SOURCE",
           "t_interval", "refusal_lines"]

DERIVATIVE_COLUMNS = ("name", "value", "std_error", "ci_low", "ci_high", "source", "runs",
                      "condition")

#: The source of the steady-state regression's terms (:mod:`pmmkit.derivatives.steady`): one
#: polynomial of the whole ship, which model building takes whole or not at all.
STEADY_SOURCE = "steady_regression"

#: The JSON helper of pmmkit (:func:`pmmkit._json.json_ready`), under its 0.1 name.
json_safe = json_ready


def t_interval(value: float, se: float, dof: float, alpha: float = 0.05) -> tuple[float, float]:
    """Two-sided (1 - alpha) t-interval value -/+ t(1 - alpha/2, dof) se."""
    if not (math.isfinite(se) and math.isfinite(value)):
        return (math.nan, math.nan)
    # (scipy.stats, ~0.3 s to import, is loaded by the first interval: a table read for a
    # model needs none)
    from pmmkit.fitting._quantiles import norm_ppf, t_ppf

    q = t_ppf(1.0 - alpha / 2.0, max(dof, 1.0)) if math.isfinite(dof) else \
        norm_ppf(1.0 - alpha / 2.0)
    return (value - q * se, value + q * se)


@dataclass(frozen=True)
class Derivative:
    """One hydrodynamic derivative estimate.

    Attributes
    ----------
    name : str
        Canonical name (Yv, Yvdot, Nrrr, X0 ...).
    value : float
        SNAME L^2 prime value, in the normalisation of the test it came from (carriage speed
        for PMM tests).
    std_error : float
        Standard error (prime); nan when unknown.
    dof : float
        Degrees of freedom of ``std_error`` (inf for a normal interval).
    source : str
        Test kind it came from ("" when a table does not say).
    runs : tuple of str
        Labels of the runs used.
    method : str
        ``fourier``, ``time_domain``, ``regression`` or ``mean``, with a short description.
    notes : tuple of str
    influence : tuple of (key, float)
        The derivative as a linear combination of run-level coefficients,
        ``value = sum w * coefficient`` (+ a constant): pairs of a run coordinate
        ``(run label, normalisation, channel, coefficient)`` and its weight w. Empty when the
        derivative is not such a combination (a joint time-domain fit). Used for the
        covariance between derivatives of different fits of the same runs
        (:mod:`pmmkit.derivatives.covariance`).
    fit_id : str
        Identifies the fit it came from ("" when unknown).
    fit_index : int
        Its position in that fit.
    fit_cov : tuple of float
        Its row of the fit's covariance (by ``fit_index``), scaled so that the diagonal is
        the reported ``std_error**2`` and the fit's correlation is kept.
    stated_ci : (float, float) or None
        The 95 % confidence interval as a table states it (a row read from a file: its
        ``ci_low``, ``ci_high``; (nan, nan) when unknown); None: from ``std_error`` and
        ``dof`` (:attr:`ci`).
    """

    name: str
    value: float
    std_error: float = math.nan
    dof: float = math.inf
    source: str = ""
    runs: tuple[str, ...] = ()
    method: str = ""
    notes: tuple[str, ...] = ()
    influence: tuple = field(default=(), repr=False, compare=False)
    fit_id: str = field(default="", repr=False, compare=False)
    fit_index: int = field(default=-1, repr=False, compare=False)
    fit_cov: tuple = field(default=(), repr=False, compare=False)
    stated_ci: tuple[float, float] | None = field(default=None, repr=False)

    def conf_int(self, alpha: float = 0.05) -> tuple[float, float]:
        """(1 - alpha) confidence interval (t-distribution with ``dof``; the stated one for
        95 % when the row has one)."""
        if self.stated_ci is not None and alpha == 0.05:
            return (float(self.stated_ci[0]), float(self.stated_ci[1]))
        return t_interval(self.value, self.std_error, self.dof, alpha)

    @property
    def ci(self) -> tuple[float, float]:
        """The 95 % confidence interval."""
        return self.conf_int()

    @property
    def spans_zero(self) -> bool | None:
        """True when the 95 % interval contains zero, None when it is unknown."""
        lo, hi = self.conf_int()
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return None
        return lo <= 0.0 <= hi

    def describe(self) -> str:
        """``Yv = -0.0193 (static_drift, 95 % CI -0.0195 .. -0.0191)``."""
        lo, hi = self.conf_int()
        ci = (f", 95 % CI {lo:.4g} .. {hi:.4g}" if math.isfinite(lo) and math.isfinite(hi)
              else "")
        src = f"{self.source}" if self.source else "table"
        return f"{self.name} = {self.value:.4g} ({src}{ci})"

    @property
    def ci_low(self) -> float:
        """Lower end of the 95 % confidence interval."""
        return self.conf_int()[0]

    @property
    def ci_high(self) -> float:
        """Upper end of the 95 % confidence interval."""
        return self.conf_int()[1]

    def to_dict(self) -> dict:
        lo, hi = self.conf_int()
        return {"name": self.name, "value": self.value, "std_error": self.std_error,
                "dof": None if not math.isfinite(self.dof) else self.dof, "ci_low": lo,
                "ci_high": hi, "source": self.source, "runs": list(self.runs),
                "method": self.method, "notes": list(self.notes)}


@dataclass(frozen=True)
class Refusal:
    """A term the data cannot identify, and what would identify it.

    ``insignificant`` marks a term the runs identify but the order selection of a static fit
    left out (not significantly different from zero); it is listed, not warned about.
    """

    name: str
    source: str
    reason: str
    runs: tuple[str, ...] = ()
    insignificant: bool = False

    def __str__(self) -> str:
        return f"{self.name} ({self.source}): {self.reason}"

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "reason": self.reason,
                "runs": list(self.runs), "insignificant": self.insignificant}


@dataclass
class RunResult:
    """What the analysis of one run found.

    Attributes
    ----------
    label, kind : str
    U : float
        Carriage speed, m/s.
    omega : float or None
        PMM frequency, rad/s.
    method : str
        ``fourier``, ``time_domain`` or ``mean`` (static runs).
    window : (float, float)
        Analysis window, s.
    n_periods : int
        Whole PMM periods (or blocks of a static run) analysed.
    states : dict
        Prime test states of the run (``v``, ``r``, ``d``, amplitudes ``va``, ``ra``).
    coefficients : dict of str to CoefficientEstimate
        Per channel, the run-level coefficients in prime units (derivatives for pure sway and
        pure yaw; coefficients at this drift for yaw with drift; means for static runs).
    fits : dict of str to LinearFit
        Per channel, the fit of the force history (harmonic fit, or time-domain fit).
    harmonics : dict of str to HarmonicFit
        Per channel harmonic fit (PMM runs, also when the time-domain path was used).
    motion_source : str
        ``nominal`` or ``measured``.
    notes : list of str
    first_harmonic : dict of str to CoefficientEstimate
        PMM runs, channels Y and N: the linear run coefficients (Yv, Yvdot or Yr, Yrdot or
        Y_r, Y_rdot) from the first harmonic alone, without the 3rd-harmonic correction.
    cubic_share : dict of str to dict
        Per channel, how the cubic term enters those first-harmonic estimates:
        ``first_harmonic = linear + share * cubic`` (3/4 va'^2 for sinusoidal motion).
    total_speed : RunResult or None
        PMM runs: the same run analysed in the total-speed normalisation of the manoeuvring
        models (:mod:`pmmkit.derivatives.total_speed`), None when it could not be (the notes
        say why).
    speed_ratio : (float, float) or None
        On a total-speed result: min and max of V/U = sqrt(u^2 + v^2)/U over the run.
    time_unit : str
        The record's time axis: "s", or "iteration" (a steady solver's iteration count; the
        window is then in iterations).
    """

    label: str
    kind: str
    U: float
    omega: float | None
    method: str
    window: tuple[float, float]
    n_periods: int
    states: dict = field(default_factory=dict)
    coefficients: dict = field(default_factory=dict)
    fits: dict = field(default_factory=dict)
    harmonics: dict = field(default_factory=dict)
    motion_source: str = "nominal"
    L: float = math.nan
    notes: list = field(default_factory=list)
    first_harmonic: dict = field(default_factory=dict)
    cubic_share: dict = field(default_factory=dict)
    total_speed: "RunResult | None" = None
    speed_ratio: tuple[float, float] | None = None
    time_unit: str = "s"

    @property
    def omega_prime(self) -> float | None:
        """Reduced frequency w' = w L / U (None for static runs)."""
        return None if self.omega is None else self.omega * self.L / self.U

    def to_frame(self, alpha: float = 0.05) -> pd.DataFrame:
        """Run-level coefficients (prime), one row per (channel, coefficient)."""
        frames = []
        for ch, est in self.coefficients.items():
            f = est.to_frame(alpha).reset_index()
            f.insert(0, "channel", ch)
            frames.append(f)
        import pandas as pd

        out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
        out.insert(0, "run", self.label)
        return out

    def conf_int(self, alpha: float = 0.05) -> pd.DataFrame:
        """Confidence intervals of the run-level coefficients."""
        f = self.to_frame(alpha)
        return f.set_index(["channel", "coefficient"])[["ci_low", "ci_high"]]

    def summary(self) -> str:
        head = (f"run {self.label!r} ({self.kind}), U = {self.U:g} m/s"
                + (f", w = {self.omega:.4g} rad/s, w' = {self.omega_prime:.3g}"
                   if self.omega else ""))
        if self.motion_source == "table":
            # a summary-table row: no record, window or cycles; the SEs are the table's
            head += (f"; {self.method} from a summary table (standard errors as stated there, "
                     "shown as se_hac)")
        else:
            head += (f"; {self.method}, {self.motion_source} motion, window "
                     f"{self.window[0]:.4g} .. {self.window[1]:.4g} {time_word(self.time_unit)} "
                     f"({self.n_periods} "
                     f"{'periods' if self.omega else 'blocks'})")
        parts = [head, "=" * len(head)]
        for ch, est in self.coefficients.items():
            fit = self.fits.get(ch)
            extra = (f" (residual RMS {100 * fit.rel_resid_rms:.3g} % of signal)"
                     if fit is not None else "")
            parts.append(est.summary(f"{ch}{extra}"))
        parts += [f"note: {n}" for n in self.notes]
        return "\n".join(parts)

    def to_dict(self) -> dict:
        """Per-run fit details for JSON output."""
        return json_ready({"label": self.label, "kind": self.kind, "U": self.U, "omega": self.omega,
                "omega_prime": self.omega_prime, "method": self.method,
                "motion": self.motion_source, "window": list(self.window),
                "n_periods": self.n_periods, "states": dict(self.states),
                "coefficients": {ch: e.to_dict() for ch, e in self.coefficients.items()},
                "fits": {ch: f.to_dict() for ch, f in self.fits.items()},
                "harmonics": {ch: f.to_dict() for ch, f in self.harmonics.items()},
                "notes": list(self.notes),
                **({"first_harmonic": {ch: e.to_dict() for ch, e in self.first_harmonic.items()},
                    "cubic_share": dict(self.cubic_share)} if self.first_harmonic else {}),
                **({"total_speed": self.total_speed._total_speed_dict()}
                   if self.total_speed is not None else {})})

    def _total_speed_dict(self) -> dict:
        """The run coefficients of a total-speed result (for its carriage run's JSON)."""
        return {"speed_ratio": list(self.speed_ratio or ()), "method": self.method,
                "v_over_V": self.states.get("v"),
                "coefficients": {ch: e.to_dict() for ch, e in self.coefficients.items()}}


def refusal_lines(refused) -> list[str]:
    """Summary lines of refused terms: those the data do not identify, then those the order
    selection of the static fits left out (each block only when it has entries)."""
    lines = []
    for title, rows in (("Not identified by the data:",
                         [r for r in refused if not r.insignificant]),
                        ("Left out by the order selection of the static fits:",
                         [r for r in refused if r.insignificant])):
        if rows:
            lines += ["", title] + [f"  {r}" for r in rows]
    return lines
