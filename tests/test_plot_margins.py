"""Figures laid out by measured fixed margins (pmmkit.reporting.plots._fit_margins, in place of
the constrained layout): nothing of an axes' decorations (tick labels, axis labels, titles,
legends and texts beside it) leaves the figure or reaches into a neighbouring axes', and the
suptitle and footer stay clear of them, at the resolution the file is written at."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from pmmkit.reporting import plots

LONG = "s175_shallow_waves_repeat_run_with_a_long_label"  # (48 characters: LABEL_CHARS)


def _turning():
    L = 100.0
    th = np.linspace(0, 3 * np.pi, 600)
    trs, ind = {}, {}
    for lab, R in (("calm", 300.0), (LONG, 2400.0)):
        trs[lab] = {"t": th * 10, "x": R * np.sin(th), "y": R * (1 - np.cos(th)),
                    "psi": np.degrees(th)}
        ind[lab] = {"advance_m": R, "transfer_m": R, "tactical_diameter_m": 2 * R,
                    "steady_diameter_m": 2 * R, "time_180_s": np.pi * 10}
    return plots.plot_turning(trs, L, title="turn", indices=ind, subtitle="35 deg rudder")


def _cycles():
    ph = np.arange(72) * 5 + 2.5
    one = {ch: (s * np.sin(np.radians(ph)), 0.1 + 0 * ph, s * np.sin(np.radians(ph)))
           for ch, s in (("X", 0.00012), ("Y", 1234.5), ("N", -5.0))}
    return plots.plot_pmm_cycle(ph, {f"{LONG} (4 cycles)": one, "b (3 cycles)": one},
                                title="cycles", motion={f"{LONG} (4 cycles)": (
                                    "psi (deg)", 15 * np.cos(np.radians(ph)))})


def _amplitude():
    a = np.array([0.07, 0.14])
    af = np.linspace(0, 0.15, 20)
    panels = {f"{ch}: velocity component / amplitude ({n})": {
        "amplitude": a, "value": [-0.000351, -0.000354], "se": [1e-6, 1e-6],
        "label": f"{n}' (-)", "curve": (af, -0.00035 + 0 * af, -0.00036 + 0 * af,
                                        -0.00034 + 0 * af),
        "curve_label": f"{n} + 0.75 {n}vv a'^2 through the runs: {n} = -0.003903, "
                       f"{n}vv = 0.001462"} for ch, n in (("Y", "Yv"), ("N", "Nv"), ("N", "Nr"))}
    return plots.plot_amplitude_dependence(panels, title="amp", xlabel="va' = y0a w / U (-)")


def _yaw_drift():
    r = np.linspace(-0.4, 0.4, 30)
    return plots.plot_yaw_drift([{"label": LONG, "drift_deg": d, "r": r, "Y": 0.01 * r + d,
                                  "N": -0.0001 * r, "Y_model": 0.01 * r + d, "N_model": None}
                                 for d in (-8.0, 4.0)], title="yd")


def _static():
    x = np.linspace(-10, 10, 9)
    return plots.plot_static_fit(x, {"X": -0.0004 - 1e-6 * x ** 2, "Y": 0.0003 * x},
                                 {"Y": (x, 0.0003 * x, 0.00029 * x, 0.00031 * x)},
                                 xlabel="drift angle beta (deg)", title="static drift",
                                 secondary=("v' = -sin(beta) (-)",
                                            lambda b: -np.sin(np.radians(b)),
                                            lambda v: -np.degrees(np.arcsin(v))))


def _history():
    t = np.linspace(0, 1500, 3001)
    return {"t": t, "psi": 12 * np.sin(t / 60), "delta": 10 * np.sign(np.cos(t / 60)),
            "r": 0.3 * np.cos(t / 60), "x": 5 * t, "y": 300 * np.sin(t / 300),
            "u": 6 - t / 1000, "v": -0.2 + 0 * t, "U": 6.1 - t / 1000}


FIGURES = {
    "turning": _turning,
    "cycles": _cycles,
    "amplitude": _amplitude,
    "yaw_drift": _yaw_drift,
    "static": _static,
    "zigzag": lambda: plots.plot_zigzag({LONG: _history(), "calm": _history()},
                                        title="zig-zag\nsecond line", heading=10.0,
                                        overshoots={"calm": [(94.2, 12.0)]}),
    "time_history": lambda: plots.plot_time_history(_history(), title="ck", L=175.0),
    "turn_history": lambda: plots.plot_turn_history(_history(), title="turn", U0=6.0, L=175.0,
                                                    subtitle="35 deg rudder to starboard"),
}


def _inside(inner, outer, tol=1.0):
    return (inner.x0 >= outer.x0 - tol and inner.y0 >= outer.y0 - tol
            and inner.x1 <= outer.x1 + tol and inner.y1 <= outer.y1 + tol)


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _check(fig):
    r = fig.canvas.get_renderer()
    page = fig.bbox
    cells = {}  # grid cell of each visible axes -> its decorations' extent
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        bb = ax.get_tightbbox(r)
        assert _inside(bb, page), (ax.get_ylabel(), bb, page)
        ss = ax.get_subplotspec()
        key = (ss.rowspan.start, ss.colspan.start)
        cells[key] = bb if key not in cells else type(bb).union([cells[key], bb])
    keys = sorted(cells)
    for i, k in enumerate(keys):
        for m in keys[i + 1:]:
            assert not _overlap(cells[k], cells[m]), (k, m)
    for text in (fig._suptitle, fig._supxlabel):
        if text is not None and text.get_text():
            tb = text.get_window_extent(r)
            assert _inside(tb, page)
            for k in keys:
                assert not _overlap(tb, cells[k]), (text.get_text(), k)


@pytest.mark.parametrize("kind", sorted(FIGURES))
@pytest.mark.parametrize("dpi", [plots.DEFAULT_DPI, 72])
def test_decorations_stay_inside_the_figure_and_clear_of_each_other(kind, dpi, tmp_path):
    fig = FIGURES[kind]()
    assert fig.get_layout_engine() is None  # (measured margins, not the constrained layout)
    plots.save(fig, tmp_path / kind, dpi=dpi)  # (measured again at this resolution)
    FigureCanvasAgg(fig)  # (save closed it: a canvas to measure what it drew)
    fig.set_dpi(dpi)
    fig.canvas.draw()
    _check(fig)


def test_margins_are_measured_on_a_backend_without_a_pixel_buffer(tmp_path):
    """A user's svg backend (MPLBACKEND=svg): the canvas has no renderer of its own."""
    import os
    import subprocess
    import sys

    code = ("import numpy as np; from pmmkit.reporting import plots; t = np.linspace(0, 9, 50); "
            "h = dict(t=t, delta=t, psi=t, r=t, u=1 + t, v=t, U=1 + t); "
            "f = plots.plot_turn_history(h, title='t', U0=1.0, L=2.0); "
            "assert f.axes[0].get_position().x1 < 0.95; "
            f"print(plots.save(f, {str(tmp_path / 'th')!r}).exists())")
    env = {**os.environ, "MPLBACKEND": "svg"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"
