"""Screening a record before its fits: dead channels, gross outliers, holes in the time base.

Real records carry faults a least-squares fit does not survive or, worse, survives silently:

- a *dead channel*: a force or moment that was not logged and reads 0 in every sample (or, in
  a PMM run, a Y or N that does not vary at all). Its fits give zero derivatives with a
  standard error of 1e-150, which look exact. The channel is reported and its derivatives are
  refused (:func:`pmmkit.derivatives.analyse_runs`).
- a *gross outlier*: a sample many times farther from the median than the whole spread of the
  rest (a logger glitch, 1e30, an overflowed 1e300). One such sample moves every harmonic. The
  samples are reported (times and values) and left out; the rest is analysed.
- a *hole*: a time step many times longer than the steps around it (rows missing from the file,
  a restart that did not overlap, rows dropped because a channel was empty). The analysis copes
  with any steps, but a hole is data the user may think is there: it is reported.

The rules are deliberately coarse: they catch what cannot be data and leave every real signal
(sinusoids, noise, start-up transients outside the window) alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pmmkit.errors import InputError
from pmmkit.fitting._order import percentile_lower_bound, percentile_upper_bound

__all__ = ["Screen", "screen_window", "find_holes", "OUTLIER_FACTOR", "HOLE_FACTOR"]

#: A sample is a gross outlier when it is farther from the median than this many times the
#: spread of the record between its 1st and 99th percentiles (a sinusoid reaches 0.5, Gaussian
#: noise about 1 in 10^5 samples).
OUTLIER_FACTOR = 50.0
#: A time step this many times longer than the steps around it is a hole.
HOLE_FACTOR = 10.0
#: Values beyond this magnitude (in SI) that are not outliers make a record unanalysable: their
#: squares overflow.
MAX_VALUE = 1e100
_UNITS = {"X": "N", "Y": "N", "N": "N m", "Z": "N", "K": "N m", "M": "N m", "x": "m", "y": "m",
          "psi": "rad", "u": "m/s", "v": "m/s", "r": "rad/s", "delta": "rad", "rpm": "1/min"}


@dataclass
class Screen:
    """What :func:`screen_window` found.

    Attributes
    ----------
    keep : ndarray of bool or None
        Samples to keep (None: all).
    dead : tuple of str
        Force channels (``X``, ``Y``, ``N``) that are constant over the window.
    warnings : list of str
        One message per finding, for the terminal and the report.
    """

    keep: np.ndarray | None = None
    dead: tuple[str, ...] = ()
    warnings: list[str] = field(default_factory=list)


def _fmt_times(t: np.ndarray, idx: np.ndarray) -> str:
    shown = ", ".join(f"{t[i]:.6g}" for i in idx[:5])
    return shown + (f" ... ({idx.size} in all)" if idx.size > 5 else "")


def screen_window(t: np.ndarray, channels: dict, *, where: str,
                  forces=("X", "Y", "N"), oscillating=(), unit: str = "s") -> Screen:
    """Dead force channels and gross outliers of every channel in an analysis window.

    Parameters
    ----------
    t : ndarray
        Window sample times, s.
    channels : mapping of str to ndarray
        The window's channels (SI), each like ``t``.
    where : str
        Prefix of the messages (e.g. ``run 'sway_1' (pure_sway)``).
    forces : sequence of str
        The channels a dead channel is looked for in: one that reads exactly 0 in every
        sample (a steady test without noise still gives a non-zero force).
    oscillating : sequence of str
        Channels that must vary (Y and N of a PMM run): constant at any value is dead.
    unit : str
        What the time axis counts, for the messages: "s", or "iterations" (a steady solver).

    Returns
    -------
    Screen
    """
    out = Screen()
    if t.size < 3:
        return out
    fast = {name: _clean(np.asarray(x, dtype=float)) for name, x in channels.items()}
    if all(v is not None for v in fast.values()):
        # (the usual record: every sample finite and none an outlier, proven without sorting)
        for name in forces:
            if name in fast:
                mn, mx = fast[name]
                if mn == mx and (mn == 0 or name in oscillating):
                    out.dead += (name,)
                    out.warnings.append(_dead_message(where, name, float(channels[name][0])))
        return out
    keep = np.ones(t.size, dtype=bool)
    for name, x in channels.items():
        x = np.asarray(x, dtype=float)
        finite = np.isfinite(x)
        if not finite.any():
            continue
        with np.errstate(all="ignore"):
            lo, med, hi = np.percentile(x[finite], [1.0, 50.0, 99.0])
            spread = hi - lo
        # a channel constant but for a spike has no spread: measure from its value instead
        scale = spread if spread > 0 else 1e-3 * abs(med)
        with np.errstate(invalid="ignore", over="ignore"):
            gross = finite & (np.abs(x - med) > OUTLIER_FACTOR * scale)
        if gross.sum() > max(1, t.size // 100):
            gross[:] = False  # that many are not outliers: the rule does not apply
        bad = gross | ~finite
        if bad.any():
            idx = np.flatnonzero(bad)
            vals = ", ".join(f"{x[i]:.3g}" for i in idx[:5])
            out.warnings.append(
                f"{where}: {idx.size} gross outlier(s) in channel {name} left out of the "
                f"analysis, at t = {_fmt_times(t, idx)} {unit} "
                f"(values {vals} {_UNITS.get(name, '')}; "
                f"the other samples lie within {lo:.4g} .. {hi:.4g}): a logger glitch or a "
                "corrupt row?")
            keep &= ~bad
    for name, x in channels.items():
        big = float(np.max(np.abs(np.asarray(x)[keep]), initial=0.0))
        if big > MAX_VALUE:
            raise InputError(f"{where}: channel {name} holds values of magnitude {big:.3g} "
                             f"{_UNITS.get(name, '')} throughout, beyond {MAX_VALUE:g}: not a "
                             "measured record (a unit or scale error?); the fits would overflow")
    for name in forces:
        if name not in channels:
            continue
        x = np.asarray(channels[name], dtype=float)[keep]
        if x.size and np.all(x == x[0]) and (x[0] == 0 or name in oscillating):
            out.dead += (name,)
            out.warnings.append(_dead_message(where, name, x[0]))
    if not keep.all():
        out.keep = keep
    return out


def _dead_message(where: str, name: str, value: float) -> str:
    return (f"{where}: channel {name} is constant ({value:.6g} {_UNITS.get(name, '')}) over "
            f"the whole analysis window: not logged, or a dead sensor? Its derivatives are "
            "refused; the other channels are analysed")


def _clean(x: np.ndarray) -> tuple[float, float] | None:
    """(min, max) of a channel proven to hold no gross outlier, no non-finite sample and no
    magnitude beyond MAX_VALUE, so that :func:`screen_window` would keep every sample of it;
    None when that is not proven (the exact percentiles then decide).

    No sample is farther from the median than max - min, and the spread P99 - P1 is at least
    (a lower bound of P99) - (an upper bound of P1) (:mod:`pmmkit.fitting._order`): when
    max - min is within OUTLIER_FACTOR times that, no sample exceeds OUTLIER_FACTOR times the
    spread (rounding is monotone, so the comparison holds in floating point too).
    """
    if x.size == 0:
        return None
    mn, mx = float(x.min()), float(x.max())
    if not (math.isfinite(mn) and math.isfinite(mx)):  # (a NaN makes both NaN)
        return None
    if max(abs(mn), abs(mx)) > MAX_VALUE:
        return None
    if mn == mx:  # constant: nothing is away from the median
        return mn, mx
    hi = percentile_lower_bound(x, 99.0, 0.5)
    lo = percentile_upper_bound(x, 1.0, 0.5)
    if not hi > lo:
        return None
    return (mn, mx) if mx - mn <= OUTLIER_FACTOR * (hi - lo) else None


def find_holes(t: np.ndarray, *, where: str, unit: str = "s") -> list[str]:
    """Messages for the holes in a time base: steps ``HOLE_FACTOR`` times longer than the
    median step and than the steps around them.

    Parameters
    ----------
    t : ndarray
        Sample times, s (increasing), or iterations.
    where : str
        Prefix of the messages.
    unit : str
        What the time axis counts, for the messages: "s", or "iterations" (a steady solver).
    """
    if t.size < 4:
        return []
    dt = np.diff(t)
    # no step longer than HOLE_FACTOR times a proven lower bound of the median step: no hole
    # (without the partition of every step that the median itself needs)
    low = percentile_lower_bound(dt, 50.0, 10.0)
    if low > 0 and float(dt.max()) <= HOLE_FACTOR * low:
        return []
    typical = float(np.median(dt))
    cand = np.flatnonzero(dt > HOLE_FACTOR * typical)
    if not cand.size:
        return []
    # the steps around each candidate (10 on each side, itself left out)
    offs = np.concatenate((np.arange(-10, 0), np.arange(1, 11)))
    near = np.clip(cand[:, None] + offs[None, :], 0, dt.size - 1)
    local = np.median(dt[near], axis=1)
    holes = cand[dt[cand] > HOLE_FACTOR * np.maximum(local, typical)]
    msgs = []
    for i in holes[:5]:
        step = max(float(np.median(dt[near[np.searchsorted(cand, i)]])), typical)
        msgs.append(f"{where}: a hole of {dt[i]:.4g} {unit} in the record between t = "
                    f"{t[i]:.6g} {unit} and {t[i + 1]:.6g} {unit} (about {dt[i] / step - 1:.0f} "
                    f"samples missing at the step of {step:.3g} {unit} around it: rows missing "
                    "from the file, or dropped "
                    "because a channel was empty there); the samples on both sides are used")
    if holes.size > 5:
        msgs.append(f"{where}: {holes.size} holes in the record in all")
    return msgs
