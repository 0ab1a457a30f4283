"""Figures a reader can trust: axis labels with units, the convention used, the condition.

Matplotlib with the non-interactive Agg backend unless a backend was chosen before pmmkit was
imported (``MPLBACKEND``, as Jupyter kernels set it for inline figures, or pyplot already in
use); every function returns a Figure and never shows it. :func:`save` writes PNG at ``dpi``
(and optionally SVG) and closes the figure.

Long records are drawn through :func:`decimate_minmax`: per pixel column of the axes only the
first, last, smallest and largest sample are kept, so the drawn line is the one the full record
would give (every peak survives) at a fraction of the drawing time.

The axes are placed by measured margins (:func:`_fit_margins`: what sticks out of each axes,
tick labels, labels, legends and texts beside it, measured once, then the grid's margins and
gaps set to it) rather than matplotlib's constrained layout, which measures twice and solves
(a quarter of such a figure's cost); the record plot has margins fixed in inches, and inside
:func:`figure_templates` (as the plot jobs of a command draw) its figure is made once per layout
and filled again for every run.

Figures: the record of a PMM run with its harmonic fit, the discarded ramp-up, the motion and
the residual (:func:`plot_harmonic_fit`); the phase-averaged cycle (:func:`plot_pmm_cycle`);
the first-harmonic components against amplitude (:func:`plot_amplitude_dependence`); Y', N'
against r' per drift angle of yaw with drift (:func:`plot_yaw_drift`); static series
(:func:`plot_static_fit`); derivatives across conditions (:func:`plot_derivatives`); turning
circles with ship outlines and the IMO distances (:func:`plot_turning`); zig-zags with switching
headings, overshoots and yaw rate (:func:`plot_zigzag`); any manoeuvre's time history
(:func:`plot_time_history`).
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import matplotlib

# No display needed: Agg, unless the user already chose a backend. Switching a Jupyter kernel
# (MPLBACKEND=module://matplotlib_inline...) to Agg would silently hide every inline figure.
if "MPLBACKEND" not in os.environ and "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
import textwrap
from PIL import Image

from pmmkit.conventions import parse_name
from pmmkit.errors import InputError

__all__ = ["save", "decimate_minmax", "plot_harmonic_fit", "plot_pmm_cycle",
           "plot_amplitude_dependence", "plot_yaw_drift", "plot_static_fit", "plot_derivatives",
           "plot_turning", "plot_zigzag", "plot_time_history", "plot_turn_history", "ship_outline",
           "manoeuvre_subtitle", "figure_templates",
           "derivative_tex", "CONVENTION_NOTE", "DEFAULT_DPI"]

CONVENTION_NOTE = "SNAME axes (x fwd, y stbd, z down), L^2 prime system"
#: Resolution of the PNG files, dots per inch (``--dpi``).
DEFAULT_DPI = 120
_FORCE_UNITS = {"X": "N", "Y": "N", "N": "N m"}
_RECORD = "0.45"  # grey of the measured record
_RECORD_BAND = "0.72"  # the record drawn wide under a fit
_FIT = "C0"
_RESID = "C3"
_WAVE = "C2"
_DISCARDED = "0.88"
# Pixel columns assumed per inch of figure width for the decimation: the largest DPI the files
# are written at is covered by the factor 2 (two samples kept per column and direction).
_COLUMNS_PER_INCH = 2 * DEFAULT_DPI


def _figure(width: float, height: float, **kw):
    return plt.figure(figsize=(width, height), layout="constrained", **kw)


def _plain_figure(width: float, height: float, **kw):
    """A figure without a layout engine, its axes placed by :func:`_fit_margins`, at the
    resolution of the files (text is measured at the resolution it is drawn at)."""
    return plt.figure(figsize=(width, height), dpi=DEFAULT_DPI, **kw)


def _fit_margins(fig, *, pad: float = 0.08, gap: float = 0.2) -> None:
    """Place the axes of ``fig``'s grid so that what sticks out of them (tick labels, axis
    labels, titles, legends and texts beside them) lies inside the figure and clear of the
    neighbouring axes, and the suptitle and the footer (supxlabel) clear of the axes.

    What each axes' decorations need is measured once (``get_tightbbox``), then the grid's
    margins and gaps are set to it (``pad``, in, to the figure's edges and the
    figure texts; ``gap`` between neighbouring decorations, in), at the figure's resolution
    (:func:`save` measures again when it draws at another): the constrained layout does
    this measuring twice and solves for the margins, a quarter of the cost of such a figure.
    """
    axes = [a for a in fig.axes if a.get_visible() and a.get_subplotspec() is not None]
    if not axes:
        return
    gs = axes[0].get_subplotspec().get_gridspec()
    # (a canvas without a renderer of its own, e.g. of the svg backend: matplotlib's)
    renderer = (fig.canvas.get_renderer() if hasattr(fig.canvas, "get_renderer")
                else fig._get_renderer())
    dpi = fig.dpi
    W, H = fig.get_size_inches()
    nrows, ncols = gs.get_geometry()
    out_l, out_r = [0.0] * ncols, [0.0] * ncols  # in, beyond the axes' box
    out_t, out_b = [0.0] * nrows, [0.0] * nrows
    for a in axes:
        ss = a.get_subplotspec()
        box, bb = a.get_window_extent(renderer), a.get_tightbbox(renderer)
        if bb is None:
            continue
        c0, c1 = ss.colspan.start, ss.colspan.stop - 1
        r0, r1 = ss.rowspan.start, ss.rowspan.stop - 1
        out_l[c0] = max(out_l[c0], (box.x0 - bb.x0) / dpi)
        out_r[c1] = max(out_r[c1], (bb.x1 - box.x1) / dpi)
        out_t[r0] = max(out_t[r0], (bb.y1 - box.y1) / dpi)
        out_b[r1] = max(out_b[r1], (box.y0 - bb.y0) / dpi)
    head = foot = 0.0
    if fig._suptitle is not None and fig._suptitle.get_text():
        head = H - fig._suptitle.get_window_extent(renderer).y0 / dpi
    if fig._supxlabel is not None and fig._supxlabel.get_text():
        foot = fig._supxlabel.get_window_extent(renderer).y1 / dpi
    left, right = out_l[0] + pad, out_r[-1] + pad
    top, bottom = head + out_t[0] + pad, foot + out_b[-1] + pad
    wspace = max([out_r[c] + out_l[c + 1] + gap for c in range(ncols - 1)], default=0.0)
    hspace = max([out_b[r] + out_t[r + 1] + gap for r in range(nrows - 1)], default=0.0)
    # the grid's gaps are fractions of the mean axes width and height
    aw = max((W - left - right - (ncols - 1) * wspace) / ncols, 0.1 * W)
    ah = max((H - top - bottom - (nrows - 1) * hspace) / nrows, 0.1 * H)
    gs.update(left=left / W, right=1 - right / W, top=1 - top / H, bottom=bottom / H,
              wspace=wspace / aw, hspace=hspace / ah)
    fig._pmmkit_margins_dpi = dpi  # (save() measures again at another resolution)


#: Figures kept for reuse while :func:`figure_templates` is active in a thread: its
#: ``templates`` attribute, layout key -> the object that made the figure (absent or None:
#: every figure is new). Per thread, so a figure made on another thread is never a kept one.
_KEPT = threading.local()


def _kept() -> dict | None:
    return getattr(_KEPT, "templates", None)


@contextmanager
def figure_templates():
    """Within the ``with``, a plot function whose figures share a layout (so far
    :func:`plot_harmonic_fit`) makes the figure of a layout once and returns that same Figure
    again for the next call with the same layout, its data, limits and title set again:
    creating the axes, their ticks and the lines is half the cost of such a figure.

    Only for code that saves each figure (:func:`save`) before making the next, as
    :class:`pmmkit.reporting.render.PlotJobs` does: a figure returned in here is changed by
    the next call of the same layout. :func:`save` leaves these figures open; they are closed
    when the outermost ``with`` ends. Nested use shares the outer one's figures; the figures
    are kept for the calling thread only.
    """
    if _kept() is not None:
        yield
        return
    _KEPT.templates = {}
    try:
        yield
    finally:
        kept, _KEPT.templates = _KEPT.templates, None
        for tpl in kept.values():
            plt.close(tpl.fig)


def _template(layout, build):
    """The figure maker of ``layout``: the kept one inside :func:`figure_templates`, else (or
    the first time) ``build()``."""
    kept = _kept()
    if kept is None:
        return build()
    tpl = kept.get(layout)
    if tpl is None:
        tpl = kept[layout] = build()
    return tpl


def _is_template(fig) -> bool:
    kept = _kept()
    return kept is not None and any(t.fig is fig for t in kept.values())


def save(fig, path: str | Path, svg: bool = False, dpi: int = DEFAULT_DPI) -> Path:
    """Write ``fig`` as PNG at ``dpi`` (and SVG next to it when ``svg``); close it; return the
    PNG path.

    The PNG is drawn once (no second "tight" pass; a figure laid out by measured margins is
    measured again first when ``dpi`` is not the resolution it was made at) and stored with
    a 256-colour palette: line plots look the same and the files, which a report embeds, are
    about a quarter of the size (and quicker to compress). A figure kept by
    :func:`figure_templates` is left open for the next figure of its layout.
    """
    path = Path(path).with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    canvas = fig.canvas
    if hasattr(canvas, "buffer_rgba"):
        fig.set_dpi(dpi)
        if getattr(fig, "_pmmkit_margins_dpi", dpi) != dpi:
            _fit_margins(fig)
        canvas.draw()
        w, h = canvas.get_width_height(physical=True)
        img = Image.frombuffer("RGBA", (w, h), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        img.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(
            path, format="PNG", dpi=(dpi, dpi))
    else:  # a backend without a pixel buffer
        fig.savefig(path, dpi=dpi)
    if svg:
        fig.savefig(path.with_suffix(".svg"))
    if not _is_template(fig):  # (kept for the next figure of its layout)
        plt.close(fig)
    return path


def _footer(fig, text: str) -> None:
    # a figure-level x label, so that the layout keeps room for it below the axes
    fig.supxlabel(text, x=0.995, ha="right", fontsize=7, color="0.4")


def decimate_minmax(x: np.ndarray, y: np.ndarray, n_columns: int,
                    x_range: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Samples of a line that draw the same picture at ``n_columns`` pixel columns.

    The x range is cut into ``n_columns`` equal columns; in each, the first and last sample and
    the samples with the smallest and largest y are kept (in their original order), so the
    drawn line reaches every extreme of the full line and joins the columns as it does. Lines
    with at most ``4 n_columns`` samples are returned unchanged.

    Parameters
    ----------
    x : ndarray
        Abscissa, non-decreasing (time), shape (n,).
    y : ndarray
        Ordinate, shape (n,); NaN samples are kept where they fall as first or last.
    n_columns : int
        Pixel columns of the axes (>= 1).
    x_range : (float, float), optional
        Range divided into columns (default: x[0] .. x[-1]).

    Returns
    -------
    x, y : ndarray
        The kept samples (views are never returned; the inputs are not modified).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    if n_columns < 1:
        raise ValueError("n_columns must be >= 1")
    if n <= 4 * n_columns:
        return x.copy(), y.copy()
    lo, hi = (x[0], x[-1]) if x_range is None else x_range
    width = (hi - lo) or 1.0
    col = np.clip(((x - lo) / width * n_columns).astype(np.int64), 0, n_columns - 1)
    # x is sorted, so each column is one contiguous block of samples
    starts = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    ends = np.r_[starts[1:], n] - 1
    seg = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, n]))
    key = np.where(np.isnan(y), np.inf, y)  # a NaN counts as the largest value
    lo_v = np.minimum.reduceat(key, starts)
    hi_v = np.maximum.reduceat(key, starts)
    # first sample at its column's minimum, last sample at its column's maximum
    at_lo = np.flatnonzero(key == lo_v[seg])
    first_lo = at_lo[np.unique(seg[at_lo], return_index=True)[1]]
    at_hi = np.flatnonzero(key == hi_v[seg])[::-1]
    last_hi = at_hi[np.unique(seg[at_hi], return_index=True)[1]]
    keep = np.unique(np.concatenate([starts, ends, first_lo, last_hi]))
    return x[keep], y[keep]


def _line(ax, x, y, n_columns, **kw):
    xd, yd = decimate_minmax(x, y, n_columns)
    return ax.plot(xd, yd, **kw)


def _col(table, name: str) -> np.ndarray:
    """A column of a DataFrame or of a mapping of arrays, as a float array."""
    return np.asarray(table[name], dtype=float)


def _columns(fig) -> int:
    return max(int(fig.get_figwidth() * _COLUMNS_PER_INCH), 50)


# -- PMM runs ----------------------------------------------------------------------------
def plot_harmonic_fit(t: np.ndarray, signals: Mapping[str, tuple[np.ndarray, np.ndarray]], *,
                      title: str, window: tuple[float, float] | None = None,
                      motion: Mapping[str, tuple[np.ndarray, np.ndarray | None]] | None = None,
                      wave_parts: Mapping[str, np.ndarray] | None = None,
                      note: str | None = None):
    """Record, harmonic fit and residual of one PMM run, with the drive motion.

    The whole record is drawn; the parts outside the analysis window (ramp-up, tail) are
    shaded as discarded. The fit is drawn on top of the record; the residual (record - fit)
    has its own axis below each channel, inside the window. In waves the fitted wave part (the
    sinusoids at the encounter frequency) is drawn on the residual axis and the manoeuvring
    part (mean and PMM harmonics) on the signal axis, so the two are told apart.

    Inside :func:`figure_templates` (as :class:`pmmkit.reporting.render.PlotJobs` draws) the
    figure of an earlier run with the same layout is reused: only its lines' data, limits and
    title are set again (the same calls that fill a new figure, so the pixels are the same).

    Parameters
    ----------
    t : ndarray
        Time, s (the whole record).
    signals : mapping
        Channel (X, Y, N) -> (measured, fitted) arrays in N or N m, on ``t``.
    title : str
        Run label and condition.
    window : (float, float), optional
        Analysed time window, s (outside it is shaded as discarded).
    motion : mapping, optional
        Panel label with unit (e.g. ``"y0 (m)"``) -> (measured or used, nominal or None) on
        ``t``: the drive motion, to check its phase.
    wave_parts : mapping, optional
        Channel -> the wave part of the fit on ``t`` (waves only).
    note : str, optional
        Text below the title (e.g. why the ramp-up is not shown).
    """
    t = np.asarray(t, dtype=float)
    chans = list(signals)
    motion = dict(motion or {})
    waves = {ch: w for ch, w in (wave_parts or {}).items() if w is not None}
    spans = [] if window is None else [(t[0], window[0]), (window[1], t[-1])]
    n_title = 1 + title.count("\n") + (1 + len(note) // 140 if note else 0)
    # the motion panel has two y axes (the right one hidden when unused), so that the runs of
    # every PMM kind share one layout
    n_motion = max(len(motion), 2) if motion else 0
    layout = ("harmonic_fit", tuple(chans), n_motion, tuple(ch in waves for ch in chans),
              tuple(b > a for a, b in spans), n_title)
    tpl = _template(layout, lambda: _HarmonicFitFigure(layout))
    if note:
        title += "\n" + "\n".join(textwrap.wrap(note, 140))
    inside = np.ones(t.shape, bool) if window is None else (t >= window[0]) & (t <= window[1])
    data = {}
    for j, (used, nominal) in enumerate(motion.values()):
        data["used", j] = used
        data["nominal", j] = nominal
    for ch in chans:
        meas, fit = signals[ch]
        meas, fit = np.asarray(meas, dtype=float), np.asarray(fit, dtype=float)
        data["res", ch] = np.where(inside, meas - fit, np.nan)
        data["record", ch] = meas
        data["fit", ch] = fit
        if ch in waves:
            data["manoeuvring", ch] = fit - np.asarray(waves[ch], dtype=float)
    tpl.fill(t, data, [(a, b) for a, b in spans if b > a], title, list(motion))
    return tpl.fig


class _HarmonicFitFigure:
    """The figure of :func:`plot_harmonic_fit` for one layout: axes, empty lines, spans,
    legends and labels, made once; :meth:`fill` sets the data of one run."""

    def __init__(self, layout):
        _, chans, n_motion, has_wave, has_span, n_title = layout
        rows = ([("motion", 1.1)] if n_motion else []) + [
            x for ch in chans for x in ((ch, 2.0), (ch + "res", 0.9))]
        top, bottom = 0.25 + 0.22 * n_title, 0.75  # in: title lines; x label and footer
        width, height = 10.0, 1.25 * sum(h for _, h in rows) + top + bottom
        # fixed margins in inches (a constrained layout of 7 axes costs 40 % of the figure)
        self.fig = fig = plt.figure(figsize=(width, height))
        gs = fig.add_gridspec(len(rows), 1, height_ratios=[h for _, h in rows],
                              left=0.85 / width, right=1 - 2.75 / width, top=1 - top / height,
                              bottom=bottom / height, hspace=0.28)
        self.lines = []  # (Line2D, key of its y data)
        self.spans = []  # per axes with spans: (left, right) Rectangles
        self.axes = []  # the axes whose y limits follow the data
        self.motion = []  # per motion entry: (its axes, its lines (used, nominal))
        has_wave = dict(zip(chans, has_wave))
        first = None

        def line(ax, key, **kw):
            self.lines.append((ax.plot([], [], **kw)[0], key))
            return self.lines[-1][0]

        for i, (name, _) in enumerate(rows):
            ax = fig.add_subplot(gs[i], sharex=first)
            first = first or ax
            # as axvspan draws them, but outside the data limits (the x limits are the
            # record's; relim() would take a span's y of 0..1 in axes units as data)
            spans = [ax.add_artist(Rectangle((0.0, 0.0), 1.0, 1.0, color=_DISCARDED, lw=0,
                                             zorder=0, transform=ax.get_xaxis_transform()))
                     for s in has_span if s]
            self.spans.append(spans)
            ax.grid(alpha=0.3)
            if i < len(rows) - 1:
                ax.tick_params(labelbottom=False)
                # no x label: a fixed place spares matplotlib measuring the tick labels
                # again for it at every draw
                ax.xaxis.set_label_coords(0.5, 0.0)
            if name == "motion":
                self.motion_ax = ax  # (its right axes are made last: fig.axes are the rows)
                continue
            self.axes.append(ax)
            ch = name[:-3] if name.endswith("res") else name
            unit = _FORCE_UNITS.get(ch, "")
            if name.endswith("res"):
                line(ax, ("res", ch), color=_RESID, lw=0.7,
                     label="residual (record - fit), in the window")
                ax.axhline(0, color="k", lw=0.5)
                ax.set_ylabel(f"{ch} resid.\n({unit})", fontsize=8)
            else:
                # the record as a wide light band under a thin fit: both stay visible
                line(ax, ("record", ch), color=_RECORD_BAND, lw=2.6, label="record", zorder=2,
                     solid_capstyle="butt")
                if has_wave[ch]:
                    line(ax, ("fit", ch), color="k", lw=0.7, zorder=4,
                         label="fit: manoeuvring + wave parts")
                    line(ax, ("manoeuvring", ch), color=_FIT, lw=1.4, zorder=3,
                         label="fit: manoeuvring part\n(mean + PMM harmonics)")
                else:
                    line(ax, ("fit", ch), color=_FIT, lw=1.0, zorder=3, label="harmonic fit")
                ax.set_ylabel(f"{ch} ({unit})")
            if name in (chans[0], chans[0] + "res"):  # the other channels' lines are the same
                ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8,
                          frameon=False)
        self.first = first
        ax.set_xlabel("time t (s)")
        for j in range(n_motion):
            axm = self.motion_ax if j == 0 else self.motion_ax.twinx()
            color = f"C{4 + j}"
            lines = (line(axm, ("used", j), color=color, lw=1.2),
                     line(axm, ("nominal", j), color=color, lw=0.9, ls="--"))
            # the right axis's label clear of its tick labels
            axm.set_ylabel("", color=color, labelpad=2 if j == 0 else 8)
            axm.tick_params(axis="y", colors=color)
            self.motion.append((axm, lines))
        self.title = fig.suptitle("", fontsize=11, y=1 - 0.12 / height, va="top")
        fig.text(0.995, 0.08 / height, "body axes, moments about midship; shaded grey: "
                 "discarded (ramp-up, incomplete period), outside the analysed whole periods",
                 ha="right", va="bottom", fontsize=7, color="0.4")
        self.columns = _columns(fig)

    def fill(self, t, data, spans, title: str, motion: list[str]) -> None:
        """Draw one run: ``data`` (key -> y on ``t``; None: the line not drawn), the
        discarded ``spans`` (s), the title, the motion entries' labels with unit."""
        for ln, key in self.lines:
            y = data.get(key)
            ln.set_visible(y is not None)
            ln.set_data(*decimate_minmax(t, y, self.columns) if y is not None else ([], []))
        for ax_spans in self.spans:
            for rect, (a, b) in zip(ax_spans, spans):
                rect.set_x(a)
                rect.set_width(b - a)
        handles = []
        for j, (axm, (used, nominal)) in enumerate(self.motion):
            axm.set_visible(j < len(motion))
            if j < len(motion):
                lab = motion[j]
                axm.set_ylabel(lab)
                used.set_label(f"{lab}, as analysed")
                nominal.set_label(f"{lab}, nominal drive")
                handles += [ln for ln in (used, nominal) if ln.get_visible()]
                axm.relim(visible_only=True)
                axm.autoscale_view(scalex=False)
        if self.motion:
            # beyond the right axis's label when there is one
            self.motion_ax.legend(handles, [h.get_label() for h in handles], loc="upper left",
                                  bbox_to_anchor=(1.08 if len(motion) < 2 else 1.13, 1.0),
                                  fontsize=7.5, frameon=False)
        for ax in self.axes:
            ax.relim()
            ax.autoscale_view(scalex=False)
        self.first.set_xlim(t[0], t[-1])
        self.title.set_text(title)


def plot_pmm_cycle(phase_deg: np.ndarray, runs: Mapping[str, Mapping[str, tuple]], *,
                   title: str, units: Mapping[str, str] | None = None,
                   motion: Mapping[str, tuple[str, np.ndarray]] | None = None):
    """PMM cycles averaged over the analysed periods, with their scatter and the fit.

    Several runs of one test kind share the axes (one colour each), so that the change of
    the force cycle with amplitude or drift shows.

    Parameters
    ----------
    phase_deg : ndarray
        Phase bins, deg (0 .. 360), w (t - t0).
    runs : mapping
        Run label -> {channel: (mean, standard deviation across cycles, fit)} on
        ``phase_deg`` (N or N m).
    units : mapping, optional
        Channel -> unit (default N, N m).
    motion : mapping, optional
        Run label -> (label with unit, the motion over the cycle), drawn dotted on a right
        axis of the first channel.
    """
    chans = list(next(iter(runs.values())))
    units = {**_FORCE_UNITS, **(units or {})}
    fig = _plain_figure(4.0 * len(chans), 3.8)
    axes = fig.subplots(1, len(chans), squeeze=False)[0]
    axm = None
    for i, (lab, by) in enumerate(runs.items()):
        color = f"C{i}"
        for ax, ch in zip(axes, chans):
            mean, sd, fit = by[ch]
            ax.fill_between(phase_deg, mean - 1.96 * sd, mean + 1.96 * sd, color=color,
                            alpha=0.18, lw=0)
            ax.plot(phase_deg, mean, color=color, lw=2.2, alpha=0.55,
                    label=f"{lab}: record, cycle average (+-1.96 sd)")
            ax.plot(phase_deg, fit, color=color, lw=0.9, ls="--", label=f"{lab}: harmonic fit")
        if motion and lab in motion:
            if axm is None:
                axm = axes[0].twinx()
                axm.set_ylabel(motion[lab][0], fontsize=8, color="0.35", labelpad=1)
                axm.tick_params(axis="y", labelsize=7, colors="0.35", pad=1)
            axm.plot(phase_deg, motion[lab][1], color=color, lw=0.8, ls=":")
    for ax, ch in zip(axes, chans):
        ax.set_xlabel("phase w (t - t0) (deg)")
        ax.set_ylabel(f"{ch} ({units.get(ch, '')})")
        ax.set_xticks(np.arange(0, 361, 90))
        ax.set_xlim(0, 360)
        ax.grid(alpha=0.3)
    axes[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.suptitle(title, fontsize=11)
    _footer(fig, "body axes, moments about midship; dotted (left panel, right axis): the "
                 "motion over the cycle")
    _fit_margins(fig)
    return fig


def plot_amplitude_dependence(panels: Mapping[str, Mapping], *, title: str, xlabel: str):
    """First-harmonic components of each run against its amplitude, with the fitted curve.

    Parameters
    ----------
    panels : mapping
        Panel title (e.g. ``"Y: velocity component, Yv'"``) -> dict with ``amplitude``,
        ``value``, ``se`` (per run, prime), ``label`` (y label) and optionally ``curve``
        (a_fine, value, low, high: the fitted curve and its 95 % band) and ``curve_label``.
    xlabel : str
        Amplitude axis label (e.g. ``"va' = y0a w / U"``).
    """
    n = len(panels)
    ncol = min(n, 2)
    nrow = math.ceil(n / ncol)
    fig = _plain_figure(5.0 * ncol, 3.3 * nrow)
    axes = fig.subplots(nrow, ncol, squeeze=False).ravel()
    for ax, (head, p) in zip(axes, panels.items()):
        if p.get("curve") is not None:
            af, f, lo, hi = p["curve"]
            ax.fill_between(af, lo, hi, color=_FIT, alpha=0.18, lw=0, label="95 % band")
            ax.plot(af, f, color=_FIT, lw=1.3, label=p.get("curve_label", "fit"))
        ax.errorbar(p["amplitude"], p["value"], yerr=1.96 * np.asarray(p["se"]), fmt="o",
                    color="k", ms=4, capsize=3, label="runs (95 % CI)")
        ax.set_title(head, fontsize=9)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(p["label"])
        ax.grid(alpha=0.3)
        # below the axes: inside, the fit's label with its numbers covers runs or the band
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22), frameon=False)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=11)
    _footer(fig, CONVENTION_NOTE + "; each run's coefficients from its first harmonic alone")
    _fit_margins(fig)
    return fig


def plot_yaw_drift(series: Sequence[dict], *, title: str):
    """Y' and N' against r' for each drift angle of the yaw-with-drift runs.

    Parameters
    ----------
    series : sequence of dict
        One per run: ``label``, ``drift_deg``, ``r`` (r' over the averaged cycle), ``Y``,
        ``N`` (prime, the yaw-acceleration terms Yrdot r'dot, Nrdot r'dot taken out) and
        optionally ``Y_model``, ``N_model`` (the fitted polynomial at the run's v' on ``r``).
    """
    fig = _plain_figure(10.0, 4.0)
    axes = fig.subplots(1, 2)
    drifts = sorted({s["drift_deg"] for s in series})
    cmap = plt.get_cmap("coolwarm")
    for s in series:
        k = drifts.index(s["drift_deg"])
        color = cmap(k / max(len(drifts) - 1, 1))
        order = np.argsort(s["r"])
        for ax, ch in zip(axes, ("Y", "N")):
            ax.plot(s["r"], s[ch], ".", ms=2.5, color=color,
                    label=f"beta = {s['drift_deg']:g} deg ({s['label']})")
            if s.get(f"{ch}_model") is not None:
                ax.plot(np.asarray(s["r"])[order], np.asarray(s[f"{ch}_model"])[order], "-",
                        color=color, lw=1.2)
    for ax, ch in zip(axes, ("Y", "N")):
        ax.set_xlabel("r' = r L / U (-)")
        ax.set_ylabel(f"{ch}' - {ch}'rdot r'dot (-)")
        ax.grid(alpha=0.3)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.suptitle(title, fontsize=11)
    _footer(fig, CONVENTION_NOTE + "; dots: cycle-averaged record, lines: fitted polynomial at "
                                   "the run's v'")
    _fit_margins(fig)
    return fig


# -- static series -----------------------------------------------------------------------
def plot_static_fit(x: np.ndarray, means: Mapping[str, np.ndarray],
                    curves: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
                    *, xlabel: str, title: str, errors: Mapping[str, np.ndarray] | None = None,
                    secondary: tuple[str, callable, callable] | None = None):
    """Run means of a static series with error bars, the polynomial fit and its 95 % band.

    Parameters
    ----------
    x : ndarray
        Abscissa of the runs (e.g. the drift angle beta in deg, or delta in deg).
    means : mapping
        Channel -> prime run means on ``x``.
    curves : mapping
        Channel -> (x_fine, fit, band_low, band_high) on the same abscissa.
    errors : mapping, optional
        Channel -> standard errors of the run means (error bars are 1.96 of them).
    secondary : (label, forward, inverse), optional
        A second x axis on top (e.g. v' = -sin beta), as for ``Axes.secondary_xaxis``.
    """
    n = len(means)
    fig = _plain_figure(4.2 * n, 3.8)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (ch, y) in zip(axes, means.items()):
        if ch in curves:
            xf, f, lo, hi = curves[ch]
            ax.fill_between(xf, lo, hi, color=_FIT, alpha=0.2, lw=0, label="95 % band")
            ax.plot(xf, f, color=_FIT, lw=1.3, label="fit")
        se = None if errors is None else errors.get(ch)
        if se is not None and np.all(np.isfinite(se)):
            ax.errorbar(x, y, yerr=1.96 * np.asarray(se), fmt="o", color="k", ms=4, capsize=2,
                        label="run means (95 % CI)")
        else:
            ax.plot(x, y, "o", color="k", ms=4, label="run means")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"{ch}' (-)")
        ax.grid(alpha=0.3)
        if np.nanmin(y) < 0 < np.nanmax(y):
            ax.axhline(0, color="k", lw=0.5)
        if secondary is not None:
            sec = ax.secondary_xaxis("top", functions=(secondary[1], secondary[2]))
            sec.set_xlabel(secondary[0], fontsize=8)
            sec.tick_params(labelsize=7)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    _footer(fig, CONVENTION_NOTE)
    _fit_margins(fig)
    return fig


_STATE_TEX = {"v": "v", "r": "r", "u": "u", "d": r"\delta", "vdot": r"\dot{v}",
              "rdot": r"\dot{r}", "udot": r"\dot{u}"}


def derivative_tex(name: str) -> str:
    """A derivative name as the literature prints it, in matplotlib's mathtext: Yvdot ->
    $Y'_{\\dot{v}}$, Yd -> $Y'_{\\delta}$, X0 -> $X'_0$ (the name itself when it is not one)."""
    try:
        term = parse_name(name)
    except (InputError, ValueError):
        return name
    sub = "0" if term.constant else "".join(_STATE_TEX.get(x, x) for x in term.states)
    return f"${term.force}'_{{{sub}}}$"


def plot_derivatives(comparison, conditions: Sequence[str], *, title: str,
                     names: Sequence[str] | None = None):
    """Derivatives across conditions with 95 % error bars (1.96 standard errors): one panel
    per derivative, each on its own scale (Yv and Nvdot differ by a factor 100: on one axis
    half the bars would not show), the test kinds that give it side by side.

    Parameters
    ----------
    comparison : DataFrame
        From :func:`pmmkit.reporting.compare.compare_derivatives` (columns ``name``, ``source``,
        ``<condition>``, ``<condition> se``).
    conditions : sequence of str
        Conditions to show, in order.
    names : sequence of str, optional
        The derivatives to show (default: all in the comparison), in order.
    """
    f = comparison if names is None else comparison[comparison["name"].isin(names)]
    order = list(dict.fromkeys(f["name"])) if names is None else [
        n for n in names if n in set(f["name"])]
    n = max(len(order), 1)
    ncol = min(4, n)
    nrow = int(math.ceil(n / ncol))
    fig = _figure(3.0 * ncol + 2.6, 2.5 * nrow + 0.8)
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    width = 0.8 / max(len(conditions), 1)
    for ax, name in zip(axes, order):
        sub = f[f["name"] == name]
        xs = np.arange(len(sub))
        for i, c in enumerate(conditions):
            vals = sub[c].to_numpy(dtype=float)
            se = (sub[f"{c} se"].to_numpy(dtype=float) if f"{c} se" in sub
                  else np.full(len(sub), np.nan))
            ax.bar(xs + (i - (len(conditions) - 1) / 2) * width, vals, width,
                   label=c, color=f"C{i}",
                   yerr=np.where(np.isfinite(se), 1.96 * se, 0.0), capsize=2)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(xs, [str(x).replace("_", " ") for x in sub["source"]], fontsize=7.5)
        ax.set_title(derivative_tex(name), fontsize=11)
        ax.grid(axis="y", alpha=0.3)
        ax.tick_params(axis="y", labelsize=7.5)
    for ax in axes[len(order):]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside upper center", frameon=False,
               ncols=min(len(conditions), 3))
    fig.suptitle(title + " (prime values)", fontsize=11)
    _footer(fig, CONVENTION_NOTE + "; error bars: 95 % CI")
    return fig


# -- manoeuvres --------------------------------------------------------------------------
def manoeuvre_subtitle(kind: str, rudder: float, heading: float | None, side: str, U0: float,
                       L: float, ship=None) -> str:
    """One line for a manoeuvre plot: rudder (and switching heading), side, approach speed in
    m/s and kn, ship length and model scale (``ship.scale``)."""
    scale = getattr(ship, "scale", None)
    what = (f"{rudder:g} deg rudder to {side}" if kind == "turning" else
            f"{rudder:g}/{(heading or rudder):g} deg, first execute to {side}")
    return (f"{what}; U0 = {U0:.3g} m/s ({U0 / 0.514444:.3g} kn); L = {L:.4g} m"
            + (f", model scale 1:{scale:g}" if scale and scale != 1 else ""))


def ship_outline(L: float, B: float) -> np.ndarray:
    """A waterline outline in body axes (x forward, y starboard, origin at midship), m.

    Returns
    -------
    ndarray, shape (k, 2)
        Closed polygon (x, y): parallel middle body, a pointed bow over the fore 15 % and a
        transom stern.
    """
    h = B / 2
    s = np.linspace(0.0, 1.0, 7)
    bow = np.column_stack([0.35 * L + 0.15 * L * s, h * (1 - s ** 2)])
    pts = np.vstack([[-0.5 * L, -0.85 * h], [-0.45 * L, -h], bow[::-1] * [1, -1],
                     bow[1:], [-0.45 * L, h], [-0.5 * L, 0.85 * h]])
    return np.vstack([pts, pts[:1]])


def _outlines(ax, tr, L, B, color, every_deg=45.0, scale: float = 1.0):
    """Ship outlines along a track at the start and at every ``every_deg`` of heading change,
    ``scale`` times the ship's size (to scale at 1)."""
    t, x, y = _col(tr, "t"), _col(tr, "x"), _col(tr, "y")
    psi = np.radians(_col(tr, "psi"))
    change = np.abs(psi - psi[0])
    # up to 540 deg (a standard turn): the outlines of later turns (in waves) would pile up
    marks = np.arange(0.0, min(change.max(), 3 * math.pi) + 1e-9, math.radians(every_deg))
    times = np.interp(marks, np.maximum.accumulate(change), t) if change.max() > 0 else t[:1]
    times = np.r_[max(t[0], times[0] - 0.08 * (t[-1] - t[0])), times]  # one on the approach
    shape = ship_outline(L, B) * scale
    for tm in times:
        xo, yo, p = np.interp(tm, t, x), np.interp(tm, t, y), np.interp(tm, t, psi)
        c, s = math.cos(p), math.sin(p)
        X = xo + shape[:, 0] * c - shape[:, 1] * s
        Y = yo + shape[:, 0] * s + shape[:, 1] * c
        ax.fill(Y / L, X / L, facecolor="none", edgecolor=color, lw=0.8, alpha=0.9)


def _dimension(ax, p0, p1, text, color, offset=(0, 0), fontsize=7.5):
    ax.annotate("", xy=p1, xytext=p0, arrowprops=dict(arrowstyle="<->", color=color, lw=0.9,
                                                      shrinkA=0, shrinkB=0))
    mid = ((p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2)
    ax.annotate(text, mid, xytext=offset, textcoords="offset points", fontsize=fontsize,
                color=color, ha="center", va="center",
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85))


def plot_turning(trajectories: Mapping, L: float, *, title: str,
                 indices: Mapping[str, Mapping[str, float]] | None = None,
                 beam: float | None = None, subtitle: str | None = None,
                 waves: Mapping | None = None):
    """Turning trajectories x/L, y/L with ship outlines and the labelled IMO distances.

    Advance, transfer and tactical diameter are dimension lines from the approach course and
    the rudder execute; the steady diameter is drawn across the steady circle (several
    trajectories: the points at 90 and 180 deg of heading change are marked and the values
    listed beside the plot). Ship outlines mark the start and every 45 deg of heading change.
    The legend and the index values sit beside the plot, not over the circles.

    Parameters
    ----------
    trajectories : mapping
        Label (condition) -> DataFrame (or mapping of arrays) with ``t`` (s), ``x``, ``y``
        (m, earth axes,
        origin at the rudder execute, x along the approach course, y to starboard) and ``psi``
        (deg).
    L : float
        Ship length, m.
    indices : mapping, optional
        Label -> flat indices (``advance_m``, ``transfer_m``, ``tactical_diameter_m``,
        ``steady_diameter_m``).
    beam : float, optional
        Ship beam for the outlines, m (default L / 7).
    subtitle : str, optional
        Second title line: speed, rudder angle, scale.
    waves : mapping, optional
        A turn in waves: ``mu_deg`` (the direction the waves travel toward, earth axes, deg),
        ``label`` (the sea in words) and, per trajectory label, ``drift`` -> (vx, vy) m/s and
        ``period_s``: the wave direction is drawn as an arrow in a corner, each drift vector
        from the end of its track (drift over one turn period, times 10 when short).
    """
    B = beam if beam else L / 7.0
    span = _turn_span(trajectories, L)
    # outlines to scale are invisible on a plot tens of lengths wide: enlarged, and said
    scale = 1.0 if span <= _OUTLINE_SPAN else span / _OUTLINE_SPAN
    small = _zoom_set(trajectories, L)
    fig = _plain_figure(13.5 if small else 9.5, 7.0)
    axes = fig.subplots(1, 2 if small else 1, squeeze=False)[0]
    ax = axes[0]
    lines = _draw_turns(ax, trajectories, L, B, indices, scale)
    if waves:
        _wave_arrows(ax, trajectories, L, waves)
    if small:  # the smaller circles again on their own scale beside the whole picture
        zs = _turn_span({k: trajectories[k] for k in small}, L)
        zscale = 1.0 if zs <= _OUTLINE_SPAN else zs / _OUTLINE_SPAN
        _draw_turns(axes[1], {k: trajectories[k] for k in small}, L, B, indices, zscale,
                    colors={k: f"C{list(trajectories).index(k)}" for k in small})
        axes[1].set_title("the smaller turns, enlarged", fontsize=9)
    for a in axes:
        a.axhline(0, color="k", lw=0.5)
        a.axvline(0, color="k", lw=0.5)
        a.set_xlabel("y / L (to starboard)")
        a.set_aspect("equal", adjustable="datalim")
        a.grid(alpha=0.3)
    ax.set_ylabel("x / L (along the approach course)")
    last = axes[-1]
    handles, labels = ax.get_legend_handles_labels()
    last.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                frameon=False)
    if lines:
        last.text(1.02, 0.0, "\n".join(lines) + ("\n\no: 90 deg heading change (advance, "
                                                 "transfer)\n\u25a0: 180 deg (tactical "
                                                 "diameter)" if len(trajectories) > 1 else ""),
                  transform=last.transAxes, fontsize=7.5, va="bottom", ha="left")
    ax.set_title(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    _footer(fig, "midship position from the rudder execute; outlines at the start and every "
                 "45 deg of heading change " + ("(to scale)" if scale == 1.0 and not small else
                                                f"(enlarged where the plot spans tens of "
                                                f"ship lengths: x{scale:.2g} on the left)"))
    _fit_margins(fig)
    return fig


#: Plot span (ship lengths) up to which the outlines are drawn to scale; beyond, enlarged to
#: this fraction of the span (a 1 L outline on an 80 L plot is a dot).
_OUTLINE_SPAN = 12.0


def _turn_span(trajectories: Mapping, L: float) -> float:
    """The largest extent (x or y) of the tracks, in ship lengths."""
    ext = 0.0
    for tr in trajectories.values():
        x, y = _col(tr, "x"), _col(tr, "y")
        if x.size:
            ext = max(ext, float(np.nanmax(x) - np.nanmin(x)), float(np.nanmax(y) -
                                                                   np.nanmin(y)))
    return ext / L


def _zoom_set(trajectories: Mapping, L: float) -> list:
    """The tracks to show again on their own scale: all but the largest when the largest is
    more than 2.5 times the next (the others then sit in a corner of the whole picture)."""
    if len(trajectories) < 2:
        return []
    spans = {k: _turn_span({k: tr}, L) for k, tr in trajectories.items()}
    big = max(spans, key=spans.get)
    rest = [k for k in trajectories if k != big]
    if spans[big] <= 2.5 * max(spans[k] for k in rest):
        return []
    return rest


def _draw_turns(ax, trajectories: Mapping, L: float, B: float, indices, scale: float,
                colors: Mapping | None = None) -> list[str]:
    """The tracks, outlines and index marks (dimension lines for a single turn) on ``ax``;
    returns the lines of index values to print beside the plot."""
    lines = []
    single = len(trajectories) == 1  # several: markers only, the values beside the plot
    for i, (lab, tr) in enumerate(trajectories.items()):
        color = (colors or {}).get(lab, f"C{i}")
        ty, tx = _col(tr, "y"), _col(tr, "x")
        ax.plot(ty / L, tx / L, color=color, lw=1.5, label=lab)
        if "t" in tr and "psi" in tr and ty.size > 1:
            _outlines(ax, tr, L, B, color, scale=scale)
        ind = (indices or {}).get(lab, {})
        side = np.sign(ty[-1]) if ty.size and ty[-1] != 0 else 1.0
        adv, trn, tac, std = (ind.get(k) for k in ("advance_m", "transfer_m",
                                                    "tactical_diameter_m", "steady_diameter_m"))
        ok = [v is not None and math.isfinite(v) for v in (adv, trn, tac, std)]
        if ok[0] and ok[1]:
            ax.plot([side * trn / L], [adv / L], "o", color=color, ms=5)
            if single:
                _dimension(ax, (side * trn / L, 0.0), (side * trn / L, adv / L),
                           f"advance\n{adv / L:.2f} L", color, offset=(-24 * side, 0))
                _dimension(ax, (0.0, adv / L), (side * trn / L, adv / L),
                           f"transfer {trn / L:.2f} L", color, offset=(0, 8))
        t180 = ind.get("time_180_s")
        if ok[2] and t180 is not None and math.isfinite(t180) and "t" in tr:
            x180 = float(np.interp(t180, _col(tr, "t"), tx))
            ax.plot([side * tac / L], [x180 / L], "s", color=color, ms=5)
            if single:
                _dimension(ax, (0.0, x180 / L), (side * tac / L, x180 / L),
                           f"tactical diameter {tac / L:.2f} L", color, offset=(0, -9))
        if ok[3] and ty.size > 1 and single:
            # the steady circle's centre: half the steady diameter inside the end of the track
            x1, y1 = tx[-1], ty[-1]
            course = math.atan2(ty[-1] - ty[-2], tx[-1] - tx[-2])
            R = std / 2
            cx, cy = x1 - side * R * math.sin(course), y1 + side * R * math.cos(course)
            _dimension(ax, ((cy - R) / L, cx / L), ((cy + R) / L, cx / L),
                       f"steady diameter {std / L:.2f} L", color, offset=(0, -8))
        if ind:
            lines.append(f"{lab}:\n" + "\n".join(
                f"  {n} {v / L:.2f} L" for n, v in (("advance", adv), ("transfer", trn),
                                                   ("tactical diameter", tac),
                                                   ("steady diameter", std))
                if v is not None and math.isfinite(v)))
    return lines


def _wave_arrows(ax, trajectories: Mapping, L: float, waves: Mapping) -> None:
    """The wave direction (an arrow in the upper left corner, in axes coordinates) and the
    drift vector of each turn (from the end of its track)."""
    mu = math.radians(float(waves["mu_deg"]))
    dx, dy = math.cos(mu), math.sin(mu)  # earth x (up in the plot), y (right)
    x0, y0 = 0.10, 0.88
    ax.annotate("", xy=(x0 + 0.07 * dy, y0 + 0.07 * dx), xytext=(x0 - 0.07 * dy, y0 - 0.07 * dx),
                xycoords="axes fraction",
                arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 2.0})
    ax.text(x0, y0 - 0.11, "waves\n" + str(waves.get("label", ""))[:60], transform=ax.transAxes,
            fontsize=7, ha="center", va="top", color="tab:blue")
    for i, (lab, tr) in enumerate(trajectories.items()):
        d = waves.get(lab, {})
        v, period = d.get("drift"), d.get("period_s")
        if v is None or period is None or not all(map(math.isfinite, (*v, period))):
            continue
        ex, ey = _col(tr, "x")[-1] / L, _col(tr, "y")[-1] / L
        sx, sy = v[0] * period / L, v[1] * period / L
        k = 10.0 if math.hypot(sx, sy) < 0.5 else 1.0
        ax.annotate("", xy=(ey + k * sy, ex + k * sx), xytext=(ey, ex),
                    arrowprops={"arrowstyle": "-|>", "color": f"C{i}", "lw": 1.6})
        ax.text(ey + k * sy, ex + k * sx, f" drift {math.hypot(*v):.3g} m/s"
                + (" (x10)" if k > 1 else ""), fontsize=7, color=f"C{i}")


def plot_zigzag(histories: Mapping, *, title: str,
                overshoots: Mapping[str, Sequence[tuple[float, float]]] | None = None,
                heading: float | None = None, subtitle: str | None = None):
    """Zig-zag heading and rudder angle against time, with the yaw rate below.

    The switching headings +-psi_s are drawn, each overshoot peak is marked and its value
    written next to it, the legend sits beside the axes.

    Parameters
    ----------
    histories : mapping
        Label -> DataFrame (or mapping of arrays) with ``t`` (s), ``psi`` and ``delta`` (deg),
        and ``r`` (deg/s) for the yaw-rate panel.
    overshoots : mapping, optional
        Label -> [(t_peak s, psi_peak deg), ...].
    heading : float, optional
        Switching heading psi_s, deg (lines at +-psi_s).
    subtitle : str, optional
        Second title line: speed, rudder and heading.
    """
    has_r = all("r" in h for h in histories.values())
    fig = _plain_figure(10.0, 6.2 if has_r else 4.4)
    if has_r:
        ax, axr = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1.0])
    else:
        ax, axr = fig.subplots(), None
    cols = _columns(fig)
    for i, (lab, h) in enumerate(histories.items()):
        color = f"C{i}"
        t = _col(h, "t")
        _line(ax, t, _col(h, "psi"), cols, color=color, lw=1.5, label=f"heading psi, {lab}")
        _line(ax, t, _col(h, "delta"), cols, color=color, lw=0.9, ls="--",
              label=f"rudder delta, {lab}")
        for k, (tp, pp) in enumerate((overshoots or {}).get(lab, ()), start=1):
            ax.plot([tp], [pp], "v" if pp > 0 else "^", color=color, ms=6)
            if heading is not None:
                os_k = abs(pp) - heading
                ax.annotate(f"{k}: {os_k:.1f} deg", (tp, pp), xytext=(4, 6 if pp > 0 else -12),
                            textcoords="offset points", fontsize=7, color=color)
        if axr is not None:
            _line(axr, t, _col(h, "r"), cols, color=color, lw=1.2, label=lab)
    if heading is not None:
        for s in (1, -1):
            ax.axhline(s * heading, color="0.3", lw=0.8, ls=":")
        ax.text(1.0, heading, f" +{heading:g} deg", transform=ax.get_yaxis_transform(),
                fontsize=7, va="center", color="0.3")
        ax.text(1.0, -heading, f" -{heading:g} deg", transform=ax.get_yaxis_transform(),
                fontsize=7, va="center", color="0.3")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("heading psi, rudder delta (deg)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.06, 1.0), frameon=False)
    if axr is not None:
        axr.axhline(0, color="k", lw=0.5)
        axr.set_ylabel("yaw rate r (deg/s)")
        axr.set_xlabel("time t (s)")
        axr.grid(alpha=0.3)
    else:
        ax.set_xlabel("time t (s)")
    ax.margins(y=0.14)  # room for the overshoot labels
    ax.set_title(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    _footer(fig, ("" if heading is None else "dotted: switching headings +-psi_s; markers: "
                  "overshoot peaks, k: overshoot k; ")
            + "psi > 0 bow to starboard; delta > 0 turns to starboard")
    _fit_margins(fig)
    return fig


def plot_time_history(history, *, title: str, L: float | None = None):
    """Heading, rudder angle, yaw rate and speed of one manoeuvre against time, and its track.

    Parameters
    ----------
    history : DataFrame or mapping of arrays
        ``t`` (s), ``x``, ``y`` (m), ``psi``, ``delta`` (deg), ``r`` (deg/s), ``U`` (m/s).
    L : float, optional
        Ship length for the track axes in L (default: metres).
    """
    fig = _plain_figure(11.0, 6.0)
    gs = fig.add_gridspec(3, 2, width_ratios=[1.6, 1.0])
    t = _col(history, "t")
    cols = _columns(fig)
    a1 = fig.add_subplot(gs[0, 0])
    a2 = fig.add_subplot(gs[1, 0], sharex=a1)
    a3 = fig.add_subplot(gs[2, 0], sharex=a1)
    _line(a1, t, _col(history, "psi"), cols, color="C0", lw=1.4, label="heading psi")
    _line(a1, t, _col(history, "delta"), cols, color="C1", lw=1.0, ls="--",
          label="rudder delta")
    a1.set_ylabel("angle (deg)")
    a1.legend(fontsize=7)
    _line(a2, t, _col(history, "r"), cols, color="C2", lw=1.2)
    a2.set_ylabel("r (deg/s)")
    _line(a3, t, _col(history, "U"), cols, color="C3", lw=1.2)
    a3.set_ylabel("U (m/s)")
    a3.set_xlabel("time t (s)")
    for a in (a1, a2, a3):
        a.grid(alpha=0.3)
    for a in (a1, a2):
        a.tick_params(labelbottom=False)
    at = fig.add_subplot(gs[:, 1])
    scale, unit = (L, "L") if L else (1.0, "m")
    at.plot(_col(history, "y") / scale, _col(history, "x") / scale, color="C0", lw=1.4)
    at.set_xlabel(f"y / {unit} (to starboard)" if L else "y (m, to starboard)")
    at.set_ylabel(f"x / {unit}" if L else "x (m)")
    at.set_aspect("equal", adjustable="datalim")
    at.grid(alpha=0.3)
    fig.suptitle(title, fontsize=11)
    _footer(fig, "psi > 0 bow to starboard; delta > 0 turns to starboard; earth axes from "
                 "the start")
    _fit_margins(fig)
    return fig


def add_band(ax, band: Mapping, *, L: float | None = None, color: str = "C0",
             label: str = "95 % of the Monte Carlo samples"):
    """Draw the Monte Carlo spread of a manoeuvre on an axis of :func:`plot_turning` or
    :func:`plot_zigzag` (a separate step: the plot functions stay as they are).

    Parameters
    ----------
    ax : matplotlib Axes
    band : mapping
        :func:`pmmkit.uncertainty.turning_band` (``x_lo, y_lo, x_hi, y_hi`` in m: drawn as a
        filled polygon in y/L, x/L) or :func:`pmmkit.uncertainty.zigzag_band` (``t`` in s,
        ``psi_lo, psi_hi`` in deg: filled between).
    L : float
        Ship length, m (turning bands).
    """
    if band.get("kind") == "turning":
        if not L:
            raise ValueError("a turning band needs the ship length L")
        xs = np.concatenate([np.asarray(band["y_lo"]), np.asarray(band["y_hi"])[::-1]]) / L
        ys = np.concatenate([np.asarray(band["x_lo"]), np.asarray(band["x_hi"])[::-1]]) / L
        ok = np.isfinite(xs) & np.isfinite(ys)
        ax.fill(xs[ok], ys[ok], color=color, alpha=0.25, lw=0, label=label)
    else:
        ax.fill_between(band["t"], band["psi_lo"], band["psi_hi"], color=color, alpha=0.25,
                        lw=0, label=label)
    ax.legend(fontsize=7)
    return ax


def plot_turn_history(history, *, title: str, U0: float, L: float,
                      subtitle: str | None = None):
    """A turning circle against time: rudder and drift angle (deg), the non-dimensional yaw
    rate r' = r L / U and the speeds u/U0, U/U0 (the speed drop of the turn).

    Parameters
    ----------
    history : DataFrame or mapping of arrays
        ``t`` (s), ``delta``, ``psi`` (deg), ``r`` (deg/s), ``u``, ``v``, ``U`` (m/s).
    U0 : float
        Approach speed, m/s.
    L : float
        Ship length, m.
    """
    t = _col(history, "t")
    u, v, U = _col(history, "u"), _col(history, "v"), _col(history, "U")
    r = np.radians(_col(history, "r"))
    fig = _plain_figure(8.5, 6.5)
    axes = fig.subplots(3, 1, sharex=True)
    cols = _columns(fig)
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = np.degrees(np.arctan2(-v, u))
        r_prime = r * L / U
    _line(axes[0], t, _col(history, "delta"), cols, color="C1", lw=1.2, label="rudder delta")
    _line(axes[0], t, beta, cols, color="C0", lw=1.2, label="drift angle beta")
    axes[0].set_ylabel("angle (deg)")
    _line(axes[1], t, r_prime, cols, color="C2", lw=1.2, label="r' = r L / U")
    axes[1].set_ylabel("r' (-)")
    _line(axes[2], t, u / U0, cols, color="C3", lw=1.2, label="u / U0")
    _line(axes[2], t, U / U0, cols, color="C4", lw=1.0, ls="--", label="U / U0")
    axes[2].set_ylabel("speed / U0 (-)")
    axes[2].set_xlabel("time from the rudder execute t (s)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    _footer(fig, "beta = atan2(-v, u) at midship; delta > 0 turns to starboard")
    _fit_margins(fig)
    return fig
