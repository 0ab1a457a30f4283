"""Figures of a free-running trial against a model's run of it (``pmmkit trials --model``).

:func:`plot_tracks_vs_model`: the trial's and the model's tracks on one plot with ship
outlines to scale (a turn through :func:`pmmkit.reporting.plots.plot_turning`, its index marks
for both); :func:`plot_histories_vs_model`: heading, rudder angle, yaw rate, surge velocity
and drift angle against time, trial and model on the same axes (and the Monte Carlo's 95 %
band of the heading when there is one).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from pmmkit.reporting.plots import _figure, _footer, plot_turning, ship_outline

__all__ = ["plot_tracks_vs_model", "plot_histories_vs_model"]

_TRIAL = "0.15"  # the measured record: near black, solid
_MODEL = "C0"  # the model: coloured, dashed
_OUTLINES = 8  # outlines along a track that is not a turn


def _outlines_in_time(ax, h: Mapping, L: float, B: float, color: str, n: int) -> None:
    """Ship outlines, to scale, at ``n`` equal intervals of the track's time (a zig-zag or a
    pull-out turns too little for outlines every 45 deg of heading)."""
    t = np.asarray(h["t"], dtype=float)
    shape = ship_outline(L, B)
    for tm in np.linspace(max(t[0], 0.0), t[-1], n):
        xo, yo = np.interp(tm, t, h["x"]), np.interp(tm, t, h["y"])
        p = math.radians(float(np.interp(tm, t, h["psi"])))
        c, s = math.cos(p), math.sin(p)
        X = xo + shape[:, 0] * c - shape[:, 1] * s
        Y = yo + shape[:, 0] * s + shape[:, 1] * c
        ax.fill(Y / L, X / L, facecolor="none", edgecolor=color, lw=0.7, alpha=0.9)


def plot_tracks_vs_model(trial: Mapping, model: Mapping, L: float, *, kind: str, title: str,
                         beam: float | None = None, subtitle: str | None = None,
                         indices: Mapping | None = None, labels=("trial", "model")):
    """The trial's and the model's tracks with ship outlines.

    Parameters
    ----------
    trial, model : mapping
        ``t`` (s, from the execute), ``x``, ``y`` (m: x along the approach heading, y to
        starboard, origin at the execute) and ``psi`` (deg).
    L : float
        Ship length, m (the axes are in L).
    kind : str
        The trial kind: a ``"turning"`` trial is drawn by
        :func:`pmmkit.reporting.plots.plot_turning` (outlines every 45 deg of heading, the
        points at 90 and 180 deg and the distances of both beside the plot); the others with
        outlines at equal intervals of time.
    title : str
    beam : float, optional
        Beam for the outlines, m (default L / 7).
    subtitle : str, optional
    indices : mapping, optional
        Label -> flat indices (a turn's advance, transfer, tactical and steady diameter).
    labels : (str, str)
        The legend's names of the trial and the model.
    """
    frames = {labels[0]: trial, labels[1]: model}
    if kind == "turning":
        return plot_turning(frames, L, title=title, beam=beam, subtitle=subtitle,
                            indices=indices)
    B = beam if beam else L / 7.0
    fig = _figure(9.0, 6.5)
    ax = fig.subplots()
    for (lab, h), color, ls in zip(frames.items(), (_TRIAL, _MODEL), ("-", "--")):
        y, x = np.asarray(h["y"], dtype=float), np.asarray(h["x"], dtype=float)
        ax.plot(y / L, x / L, color=color, lw=1.4, ls=ls, label=lab)
        _outlines_in_time(ax, h, L, B, color, _OUTLINES)
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("y / L (to starboard)")
    ax.set_ylabel("x / L (along the approach heading)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    _footer(fig, f"ship outlines to scale at {_OUTLINES} equal intervals of time; origin at "
                 "the execute")
    return fig


def plot_histories_vs_model(trial: Mapping, model: Mapping, *, title: str,
                            band: Mapping | None = None, labels=("trial", "model")):
    """Heading, rudder angle, yaw rate, surge velocity and drift angle against time, the trial
    and the model on the same axes.

    Parameters
    ----------
    trial, model : mapping
        ``t`` (s, from the execute), ``psi``, ``delta``, ``drift`` (deg), ``r`` (deg/s),
        ``u`` (m/s).
    title : str
    band : mapping, optional
        The Monte Carlo's spread of the model's heading: ``t`` (s), ``psi_lo``, ``psi_hi``
        (deg), drawn as a shaded band.
    labels : (str, str)
    """
    rows = (("psi", "heading psi (deg)"), ("delta", "rudder delta (deg)"),
            ("r", "yaw rate r (deg/s)"), ("u", "surge u (m/s)"), ("drift", "drift beta (deg)"))
    fig = _figure(10.0, 10.5)
    axes = fig.subplots(len(rows), 1, sharex=True)
    for ax, (key, label) in zip(axes, rows):
        if key == "psi" and band is not None:
            ax.fill_between(band["t"], band["psi_lo"], band["psi_hi"], color=_MODEL,
                            alpha=0.18, lw=0, label="model, 95 % of the Monte Carlo")
        for h, color, ls, lab in ((trial, _TRIAL, "-", labels[0]),
                                  (model, _MODEL, "--", labels[1])):
            ax.plot(h["t"], h[key], color=color, ls=ls, lw=1.2, label=lab)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.axvline(0.0, color="0.5", lw=0.6)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time from the execute t (s)")
    fig.suptitle(title, fontsize=10)
    _footer(fig, "psi > 0 bow to starboard, delta > 0 turns to starboard, beta = atan2(-v, u); "
                 "the trial filtered, the model's rudder the trial's movements")
    return fig
