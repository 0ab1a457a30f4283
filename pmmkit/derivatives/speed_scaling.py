"""The total-speed scaling of a fit's columns: each term times (V/U)^k.

A manoeuvring model (MMG, Abkowitz) normalises by the instantaneous total speed
V = sqrt(u^2 + v^2) of the reference point O, pmmkit's PMM derivatives by the carriage speed U.
In carriage-prime quantities the model's term c v^a r^b vdot^c rdot^d is c (V/U)^(2 - a - b -
2c - 2d) times the usual monomial v'^a r'^b vdot'^c rdot'^d (:func:`speed_exponent`;
acceleration terms are V-independent, as the models' added masses), so every fit of the analysis
estimates the total-speed terms by scaling its columns (:func:`scale_columns`). The combination
of those estimates across runs is :mod:`pmmkit.derivatives.total_speed`.
"""

from __future__ import annotations

import math
import re

import numpy as np

__all__ = ["speed_exponent", "speed_ratio", "scale_columns", "speed_text", "SPEED_TOLERANCE",
           "TOTAL_SPEED_METHOD"]

# V/U within this of 1 everywhere: V = U to rounding, the total-speed estimates are the
# carriage ones (an ideal yaw drive: u = U cos(beta), v = -U sin(beta)).
SPEED_TOLERANCE = 1e-9
TOTAL_SPEED_METHOD = "total-speed normalisation (V = sqrt(u^2 + v^2) of O)"

_SYMBOL = re.compile(r"vdot|rdot|udot|v|r")


def speed_exponent(name: str) -> int:
    """Power of V/U that turns a carriage-prime regressor into the model's (total-speed) term.

    2 - a - b - 2c - 2d for the term v^a r^b vdot^c rdot^d, from its (run-coefficient or
    derivative) name: ``Y0``, ``X0``, ``Y_0`` 2; ``Yv``, ``Y_r`` 1; ``Xvv``, ``Yvdot``,
    ``Y_rr`` 0; ``Yvvv``, ``Yvrr`` -1; ``Xvvvv`` -2. A yaw-with-drift run coefficient (``Y_r``,
    ``Y_rr``) multiplies powers of r' only: its drift part is the run's constant v/V.

    Parameters
    ----------
    name : str

    Returns
    -------
    int
    """
    rest = name[1:].lstrip("_")
    if rest in ("", "0"):
        return 2
    syms = _SYMBOL.findall(rest)
    return 2 - len(syms) - sum(1 for s in syms if s.endswith("dot"))


def speed_ratio(motion, U: float) -> np.ndarray:
    """V/U = sqrt(u^2 + v^2)/U of a motion's samples (u, v in m/s, U the carriage speed)."""
    u, v = np.asarray(motion.u, dtype=float), np.asarray(motion.v, dtype=float)
    # sqrt(u^2 + v^2), not hypot: glibc's hypot is ~5x dearer, and speeds neither overflow
    # nor underflow when squared (the same to ~1 ulp)
    out = np.multiply(u, u)
    out += v * v
    np.sqrt(out, out=out)
    out /= U  # (in place: one full-length array, not two)
    return out


def scale_columns(names, cols, speed: np.ndarray | None) -> list[np.ndarray]:
    """The columns of the terms ``names`` times (V/U)^:func:`speed_exponent`.

    ``speed`` None returns ``cols`` (the carriage normalisation).
    """
    if speed is None:
        return list(cols)
    powers: dict[int, np.ndarray] = {0: None}
    out = []
    for n, c in zip(names, cols):
        k = speed_exponent(n)
        if k == 0:
            out.append(c)
            continue
        if k not in powers:
            powers[k] = speed ** k
        out.append(c * powers[k])
    return out


def speed_text(info: dict) -> str:
    """One line on V/U during a kind's runs (for the Markdown and the JSON)."""
    lo, hi = info.get("speed_ratio") or (math.nan, math.nan)
    if info.get("differs") is None:
        return info.get("reason", "")
    if not info["differs"]:
        return (f"V = U during the runs (V/U = 1 to {SPEED_TOLERANCE:g}): the total-speed "
                "derivatives are the carriage ones")
    return f"V/U = {lo:.6g} .. {hi:.6g} during the runs"
