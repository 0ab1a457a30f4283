"""One self-contained HTML report of a results directory, laid out as a captive-test report.

The report reads what pmmkit commands wrote, anywhere below the results directory, ordered by
``study.json`` when present: ``derivatives.json`` (``pmmkit analyze``, one per condition),
``model.json`` and ``imo.json`` (``pmmkit compare --base``), ``comparison/*.csv``,
``indices.json`` (``pmmkit simulate`` and the manoeuvres of a study) and the PNG plots.

Its sections follow the content list of ITTC 7.5-02-06-02 (captive model test procedure) and
the SIMMAN data delivery: ship and model particulars with units; facility, water depth, Froude
and Reynolds numbers, the propeller and rudder set-up; the test matrix (drift angle, yaw rate,
amplitudes, reduced frequency, v'max, r'max, periods used, sampling); the per-run Fourier
coefficients; the mathematical model and the origin of every term; the derivatives with their
uncertainty and how they were obtained; manoeuvres and the IMO criteria; the warnings raised;
the provenance of every run; the figures; and how the document was made (date, command line,
pmmkit version, SHA-256 of every input file).

Layout: a table of contents, tables that fit the page (long tables transposed or wrapped, the
derivatives as x10^3 columns rounded to the digit their standard error supports), figures at
full width with click-to-enlarge, and a print stylesheet (A4, nothing clipped), so that printing
to PDF from a browser gives a clean document. No network access is needed to read it.
"""

from __future__ import annotations

import base64
import contextlib
import csv
import html
import io
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from pmmkit import __version__
from pmmkit._format import fmt
from pmmkit._json import read_json_object
from pmmkit.campaign.uncertainty_table import STATISTICAL_ONLY as _STATISTICAL_ONLY
from pmmkit.errors import InputError, PmmkitError
from pmmkit.kinds import PERIODIC_KINDS
from pmmkit.limits import read_input_text
from pmmkit.models.coverage import Coverage
from pmmkit.reporting import facts
from pmmkit.outputs import check_replaceable, register_written, write_text_atomic

__all__ = ["build_report", "write_report", "SECTIONS"]

#: Section ids of every report, in order (each is an ``<h2 id=...>``).
SECTIONS = ("summary", "ship", "conditions", "matrix", "model", "derivatives", "fourier",
            "comparison", "manoeuvres", "imo", "uncertainty", "trials", "warnings",
            "provenance", "figures", "document")

_CSS = """
:root{--ink:#1d232b;--muted:#5a6572;--rule:#cfd6de;--head:#eef2f7;--accent:#1f4e79}
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;
max-width:1100px;color:var(--ink);line-height:1.42;padding:1.2em 1.4em;font-size:15px}
h1{font-size:1.65em;border-bottom:2px solid var(--accent);padding-bottom:.25em;margin:.2em 0 .3em}
h2{color:var(--accent);margin-top:1.8em;border-bottom:1px solid var(--rule);padding-bottom:.15em}
h3{margin:1.3em 0 .4em;font-size:1.08em}h4{margin:1em 0 .3em;font-size:.98em;color:var(--muted)}
p,li{max-width:72em}.note{color:var(--muted);font-size:.86em}
.meta{color:var(--muted);font-size:.9em;margin:.2em 0 1em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.84em;max-width:100%}
th,td{border:1px solid var(--rule);padding:.22em .45em;vertical-align:top;
overflow-wrap:break-word}
th{background:var(--head);text-align:left;font-weight:600}
th.num{text-align:right}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.text{min-width:14em}
caption{caption-side:top;text-align:left;font-size:.92em;color:var(--muted);padding:.2em 0}
.small{font-size:.8em;color:var(--muted)}
.pass{color:#0a6b2b;font-weight:600}.fail{color:#a4161a;font-weight:600}
.na{color:#6b5a00;font-weight:600}.nv{color:var(--muted);font-weight:600}
nav.toc{background:#f7f9fb;border:1px solid var(--rule);padding:.6em 1.2em;margin:1em 0}
nav.toc ol{margin:.2em 0;padding-left:1.4em}nav.toc li{margin:.1em 0}
nav.toc ol ol{font-size:.9em;list-style:none;padding-left:.4em;margin:0 0 .2em}
nav.toc ol ol li{display:inline}nav.toc ol ol li+li::before{content:" \\00b7 ";color:var(--muted)}
a{color:var(--accent)}
figure{margin:1em 0;page-break-inside:avoid;break-inside:avoid}
figure img{max-width:100%;height:auto;border:1px solid #e2e6ea;cursor:zoom-in;display:block}
figcaption{font-size:.85em;color:var(--muted);margin-top:.25em}
.obs{border-left:3px solid #c8a400;background:#fffbea;padding:.4em .8em;margin:.6em 0}
ul.warn li{margin:.25em 0}
code{font-size:.92em}
.eq{font-family:"Cambria Math","STIX Two Math",serif;font-size:1.02em;margin:.3em 0 .3em 1em}
#lightbox{position:fixed;inset:0;background:rgba(15,20,25,.88);display:flex;
align-items:center;justify-content:center;z-index:10;cursor:zoom-out;padding:1vh 1vw}
#lightbox img{max-width:98vw;max-height:98vh;background:#fff}
table.titleblock th{width:13em}table.facts th{width:19em}
.ng{color:#8a5a00;font-style:italic}
@media print{
body{max-width:none;padding:0;font-size:9.5pt}
nav.toc{page-break-after:always;break-after:page;background:none}
h2{page-break-before:always;break-before:page;page-break-after:avoid;break-after:avoid}
h2.empty{page-break-before:auto;break-before:auto}
h2#summary{page-break-before:avoid;break-before:avoid}
h3,h4{page-break-after:avoid;break-after:avoid}
table{font-size:7.5pt;page-break-inside:auto}
th,td{padding:.12em .25em}td.num{white-space:normal}table.checks td.num{white-space:nowrap}
tr{page-break-inside:avoid;break-inside:avoid}
thead{display:table-header-group}
a{color:inherit;text-decoration:none}
figure img{border:none;cursor:auto}
#lightbox{display:none}
}
"""

# click a figure to see it at full size; a second click (or Escape) closes it
_SCRIPT = """
document.addEventListener('click', function (e) {
  var box = document.getElementById('lightbox');
  if (box) { box.remove(); return; }
  var img = e.target.closest ? e.target.closest('figure img') : null;
  if (!img) return;
  box = document.createElement('div');
  box.id = 'lightbox';
  var big = document.createElement('img');
  big.src = img.src; big.alt = img.alt;
  box.appendChild(big);
  document.body.appendChild(box);
});
document.addEventListener('keydown', function (e) {
  var box = document.getElementById('lightbox');
  if (box && e.key === 'Escape') box.remove();
});
"""

_KIND_NAMES = {"static_drift": "static drift", "static_rudder": "static rudder",
               "circular_motion": "circular motion", "pure_sway": "pure sway",
               "pure_yaw": "pure yaw", "yaw_drift": "yaw with drift",
               "steady_regression": "steady-state regression"}
_PMM = PERIODIC_KINDS

# manoeuvre indices: key -> label with unit (the order of the tables)
_INDEX_LABELS = {
    "advance_L": "advance (L)", "advance_m": "advance (m)",
    "transfer_L": "transfer (L)", "transfer_m": "transfer (m)",
    "tactical_diameter_L": "tactical diameter (L)", "tactical_diameter_m": "tactical diameter (m)",
    "steady_diameter_L": "steady turning diameter (L)",
    "steady_diameter_m": "steady turning diameter (m)",
    "time_90_s": "time to 90 deg heading change (s)",
    "time_180_s": "time to 180 deg heading change (s)",
    "speed_ratio": "speed in the steady turn / approach speed (-)",
    "steady_speed_m_s": "speed in the steady turn (m/s)",
    "steady_r_prime": "steady yaw rate r' = rL/U (-)",
    "steady_drift_deg": "drift angle in the steady turn (deg)",
    "time_10_s": "time to 10 deg heading change (s)",
    "distance_10_L": "track to 10 deg heading change (L)",
    "distance_10_m": "track to 10 deg heading change (m)",
    "overshoot_1_deg": "first overshoot (deg)", "overshoot_2_deg": "second overshoot (deg)",
    "overshoot_3_deg": "third overshoot (deg)",
    "time_overshoot_1_s": "time of the first overshoot peak (s)",
    "time_overshoot_2_s": "time of the second overshoot peak (s)",
    "time_overshoot_3_s": "time of the third overshoot peak (s)",
    "time_check_yaw_1_s": "first time to check yaw (s)",
    "time_check_yaw_2_s": "second time to check yaw (s)",
    "time_check_yaw_3_s": "third time to check yaw (s)",
    "initial_turning_time_s": "initial turning time (s)",
    "initial_turning_distance_L": "initial turning distance (L)",
    "initial_turning_distance_m": "initial turning distance (m)",
    "period_s": "period of the zig-zag (s)",
    "overshoot_deg": "overshoot beyond the ordered heading (deg)",
    "time_to_heading_s": "time to reach the ordered heading (s)",
    "settling_time_s": "settling time (s)", "final_heading_error_deg": "final heading error (deg)",
    "rms_rudder_deg": "RMS rudder angle (deg)", "heading_order_deg": "ordered heading (deg)",
    "r_prime_release": "r' at rudder release (-)", "residual_r_prime": "residual r' (-)",
    "approach_speed_m_s": "approach speed U0 (m/s)", "L_m": "ship length L (m)",
    "rudder_deg": "rudder angle (deg)", "heading_deg": "switching heading (deg)",
    "propeller_rps": "propeller revolutions (1/s)",
}
_IMO_LABELS = {
    "advance_L": ("turning ability: advance", "L"),
    "tactical_diameter_L": ("turning ability: tactical diameter", "L"),
    "initial_turning_L": ("initial turning ability: track at 10 deg heading change", "L"),
    "zigzag10_overshoot_1_deg": ("yaw checking: first overshoot, 10/10 zig-zag", "deg"),
    "zigzag10_overshoot_2_deg": ("yaw checking: second overshoot, 10/10 zig-zag", "deg"),
    "zigzag20_overshoot_1_deg": ("course keeping and yaw checking: first overshoot, 20/20 "
                                 "zig-zag", "deg"),
    "stopping_track_reach_L": ("stopping ability: track reach, full astern", "L"),
}


# -- formatting ----------------------------------------------------------------------------
def _esc(x) -> str:
    return html.escape(str(x), quote=True)


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _fmt(x, sig: int = 4) -> str:
    """A value for the page: a float to ``sig`` significant digits (:func:`pmmkit._format.fmt`,
    HTML: fixed-point from 1e-3 to 1e5, else m x 10^e), an int as it is, a bool as yes/no,
    anything else as escaped text; '&ndash;' for missing values."""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if x is None or isinstance(x, float):
        return fmt(x, sig, none="&ndash;", nan="&ndash;", inf="&ndash;", html=True)
    return _esc(x)


def _fmt_column(values, sig: int = 4) -> list[str]:
    """The values of one table column in one notation: fixed-point when every value is (the
    rule of :func:`_fmt`), else every value as m x 10^e, so that -0.003409 and -4.230 x 10^-4
    never stand in one column."""
    nums = [v for v in values if isinstance(v, float) and _finite(v) and v != 0]
    fixed = all(-3 <= math.floor(math.log10(abs(v))) < 5 for v in nums)
    if fixed:
        return [_fmt(v, sig) for v in values]
    out = []
    for v in values:
        if isinstance(v, float) and _finite(v) and v != 0:
            e = math.floor(math.log10(abs(v)))
            m = v / 10 ** e
            if round(abs(m), sig - 1) >= 10:
                m, e = m / 10, e + 1
            out.append(f"{m:.{sig - 1}f}".replace("-", "&minus;")
                       + f"&thinsp;&times;&thinsp;10<sup>{e}</sup>")
        else:
            out.append(_fmt(v, sig))
    return out


def _g(x, sig: int = 4) -> str:
    """A number in running text: ``sig`` significant digits, no trailing zeros."""
    if not _finite(x):
        return "&ndash;"
    return f"{x:.{sig}g}".replace("-", "&minus;")


def _dname(name: str) -> str:
    """A derivative name as the literature prints it: Yvdot -> Y'<sub>v&#775;</sub>, with the
    canonical name as its title (Yd -> Y'<sub>&delta;</sub>, X0 -> X'<sub>0</sub>)."""
    if not name or name[0] not in "XYN":
        return _esc(name)
    rest = name[1:]
    out, i = [], 0
    while i < len(rest):
        if rest.startswith("dot", i + 1):
            out.append({"u": "u&#775;", "v": "v&#775;", "r": "r&#775;"}.get(rest[i], rest[i]))
            i += 4
            continue
        out.append("&delta;" if rest[i] == "d" else _esc(rest[i]))
        i += 1
    return (f"<span class='dn' title='{_esc(name)}'>{name[0]}&prime;<sub>{''.join(out)}"
            "</sub></span>")


def _path(p) -> str:
    """A path that may wrap after its separators."""
    return _esc(p).replace("/", "/<wbr>").replace("_", "_<wbr>")


def _fixed(x, decimals: int) -> str:
    """Fixed decimals; a value that rounds to zero is 0 (never -0.000 or 3e-18)."""
    if not _finite(x):
        return "&ndash;"
    text = f"{x:.{decimals}f}"
    if float(text) == 0:
        return "0"
    return text.replace("-", "&minus;")


def _decimals_for(se_scaled) -> int:
    """Decimals that show a standard error to two significant digits (0..6)."""
    if not _finite(se_scaled) or se_scaled <= 0:
        return 3
    return int(min(max(1 - math.floor(math.log10(se_scaled)), 0), 6))


def _x1000(value, se):
    """(value, se) x 10^3, both rounded to the digit the standard error supports."""
    d = _decimals_for(se * 1e3 if _finite(se) else None)
    return _fixed(value * 1e3 if _finite(value) else None, d), \
        _fixed(se * 1e3 if _finite(se) else None, d), d


def _label(key: str) -> str:
    """Words for a snake_case key (``steady_r_prime`` -> "steady r'")."""
    if key in _INDEX_LABELS:
        return _INDEX_LABELS[key]
    return key.replace("_prime", "'").replace("_", " ")


def _manoeuvre_title(key: str) -> str:
    parts = key.split("_")
    if parts[0] == "turning" and len(parts) == 3:
        return f"{parts[1]} deg turning circle to {parts[2]}"
    if parts[0] == "zigzag" and len(parts) == 4:
        return f"{parts[1]}/{parts[2]} zig-zag, first execute to {parts[3]}"
    return key.replace("_", " ")


def _slug(text: str) -> str:
    keep = "".join(ch if ch.isalnum() else "-" for ch in str(text).lower())
    return "-".join(p for p in keep.split("-") if p) or "x"


class _Table:
    """An HTML table: header cells, rows of (html, css class) cells, optional caption."""

    def __init__(self, head: Sequence[str], numeric: Sequence[int] = (), caption: str = "",
                 cls: str = ""):
        self.head = list(head)
        self.numeric = set(numeric)
        self.caption = caption
        self.cls = cls
        self.rows: list[list[str]] = []

    def add(self, *cells) -> None:
        self.rows.append([c if isinstance(c, str) else _fmt(c) for c in cells])

    def html(self) -> str:
        if not self.rows:
            return "<p class='note'>(none)</p>"
        head = "".join(f"<th{' class=num' if i in self.numeric else ''}>{h}</th>"
                       for i, h in enumerate(self.head))
        body = "".join("<tr>" + "".join(
            f"<td{' class=num' if i in self.numeric else ''}>{c}</td>"
            for i, c in enumerate(r)) + "</tr>" for r in self.rows)
        cap = f"<caption>{self.caption}</caption>" if self.caption else ""
        cls = f" class='{self.cls}'" if self.cls else ""
        return f"<table{cls}>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _ul(items, cls: str = "") -> str:
    items = list(items)
    if not items:
        return "<p class='note'>(none)</p>"
    c = f" class='{cls}'" if cls else ""
    return f"<ul{c}>" + "".join(f"<li>{i}</li>" for i in items) + "</ul>"


# -- reading the results -------------------------------------------------------------------
def _json(path: Path) -> dict:
    """A JSON object written by pmmkit (derivatives.json, indices.json, study.json)."""
    return read_json_object(path, "pmmkit results file")


def _order(paths: list[Path], root: Path, order: list[str]) -> list[Path]:
    def key(p: Path):
        rel = p.relative_to(root).parts
        first = rel[0] if len(rel) > 1 else ""
        return (order.index(first) if first in order else len(order), p.as_posix())

    return sorted(paths, key=key)


class _Results:
    """Everything below a results directory, grouped by condition."""

    def __init__(self, root: Path):
        self.root = root
        self.study = _json(root / "study.json") if (root / "study.json").exists() else {}
        order = [c.get("dir", "") for c in self.study.get("conditions", [])]

        def key(p: Path):
            rel = p.relative_to(root).parts
            first = rel[0] if len(rel) > 1 else ""
            return (order.index(first) if first in order else len(order), p.as_posix())

        self.deriv_files = sorted(root.rglob("derivatives.json"), key=key)
        self.docs = [_json(p) for p in self.deriv_files]
        self.index_files = sorted(root.rglob("indices.json"), key=key)
        self.indices = {p: _json(p) for p in self.index_files}
        self.model_files = {p.parent: _json(p) for p in sorted(root.rglob("model.json"))}
        self.imo_files = {p.parent: _json(p) for p in sorted(root.rglob("imo.json"))}
        cmp = root / "comparison"
        self.comparison = {p.stem: p for p in sorted(cmp.glob("*.csv"))} if cmp.is_dir() else {}
        self.pngs = sorted(root.rglob("*.png"), key=key)
        if not (self.deriv_files or self.index_files or self.comparison
                or any(root.rglob("model_vs_trials.json"))):
            raise InputError("no pmmkit results here (no derivatives.json, indices.json or "
                             "comparison/*.csv below it)", file=root)

    def condition_name(self, i: int) -> str:
        d = self.docs[i]
        return (d.get("condition") or {}).get("name") or self.deriv_files[i].parent.name

    def ship(self) -> dict | None:
        return self.study.get("ship") or next((d.get("ship") for d in self.docs
                                               if d.get("ship")), None)


# -- sections ------------------------------------------------------------------------------
class _Report:
    def __init__(self, res: _Results, title: str):
        self.res = res
        self.title = title
        self.parts: list[str] = []
        self.toc: list[tuple[str, str, list[tuple[str, str]]]] = []
        self.placed: set[Path] = set()
        self.fig_no = 0

    # structure
    def h2(self, sid: str, text: str) -> None:
        self.toc.append((sid, text, []))
        self.parts.append(f"<h2 id='{sid}'>{_esc(text)}</h2>")

    def empty(self, note: str) -> None:
        """Say that the section just opened has nothing, in one line: in print it then stays
        on the page of the section before (no page of its own to say "none")."""
        for i in range(len(self.parts) - 1, -1, -1):
            if self.parts[i].startswith("<h2 "):
                self.parts[i] = self.parts[i].replace("<h2 ", "<h2 class='empty' ", 1)
                break
        self.add(f"<p class='note'>({note})</p>")

    def h3(self, text: str, sid: str | None = None) -> None:
        sid = sid or f"{self.toc[-1][0]}-{_slug(text)}"
        self.toc[-1][2].append((sid, text))
        self.parts.append(f"<h3 id='{sid}'>{_esc(text)}</h3>")

    def add(self, text: str) -> None:
        self.parts.append(text)

    def figure(self, path: Path, caption: str) -> None:
        self.placed.add(path)
        self.fig_no += 1
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        alt = _esc(path.relative_to(self.res.root).as_posix())
        self.add(f"<figure id='fig-{self.fig_no}'><img alt='{alt}' loading='eager' "
                 f"src='data:image/png;base64,{data}'><figcaption><b>Figure {self.fig_no}.</b> "
                 f"{caption} <span class='small'>({alt}; click to enlarge)</span>"
                 "</figcaption></figure>")

    # -- summary ---------------------------------------------------------------------------
    def summary(self) -> None:
        self.h2("summary", "Summary")
        res = self.res
        names = [res.condition_name(i) for i in range(len(res.docs))]
        items = []
        if names:
            n_runs = [len(d.get("runs", [])) for d in res.docs]
            n_der = [len(d.get("derivatives", [])) for d in res.docs]
            items.append("Conditions analysed: " + "; ".join(
                f"<b>{_esc(n)}</b> ({r} runs, {k} derivative estimates)"
                for n, r, k in zip(names, n_runs, n_der)) + ".")
        if res.study.get("reference"):
            items.append(f"Reference condition of the comparisons: "
                         f"<b>{_esc(res.study['reference'])}</b>.")
        base = res.study.get("base")
        if base:
            lim = base.get("rudder_data_limit_deg")
            speeds = sorted({round(c["speed"]["U0_m_s"], 6) for c in
                             res.study.get("conditions", []) if c.get("speed")})
            at = (f"at {' / '.join(_g(u, 4) for u in speeds)} m/s, each condition at its tests' "
                  "Froude number (section <a href='#manoeuvres'>Manoeuvres</a>)" if speeds
                  else f"at U0 = {_g(base['U0_m_s'])} m/s")
            items.append(
                f"Manoeuvres are simulated with each condition's derivatives on the base model "
                f"<b>{_esc(base['name'])}</b> ({_esc(base['kind'])}, L = {_g(base['L_m'])} m) "
                f"{at}; its rudder data cover "
                + (f"{_g(lim)} deg, and the manoeuvres stay inside that range." if lim
                   and all(s.get("rudder_deg", 0) <= lim + 1e-9
                           for s in res.study.get("manoeuvre_specs", []))
                   else f"{_g(lim)} deg." if lim else "the whole rudder range."))
        verdicts = self._imo_verdicts()
        if verdicts:
            items.append("IMO MSC.137(76): " + "; ".join(
                f"{_esc(n)}: {v}" for n, v in verdicts.items()) + " (section "
                "<a href='#imo'>IMO</a>).")
        n_warn = sum(len(d.get("warnings", [])) for d in res.docs) + len(
            res.study.get("warnings", [])) + len(self._simulation_warnings())
        items.append(f"{n_warn} warning(s) were raised (section <a href='#warnings'>"
                     "Warnings</a>)." if n_warn else "No warnings were raised.")
        self.add(_ul(items))
        for o in res.study.get("observations", []):
            self.add(f"<p class='obs'>{_esc(o['text'])}</p>")
        notes = res.study.get("notes") or []
        if notes:
            self.add("<p>" + "</p><p>".join(_esc(n).replace("\n", "<br>") for n in notes)
                     + "</p>")
        for tab in res.study.get("tables") or []:
            cols = [str(c) for c in tab.get("columns", [])]
            rows = tab.get("rows", [])
            numeric = [j for j in range(len(cols))
                       if rows and all(isinstance(r[j], (int, float)) for r in rows)]
            t = _Table([_esc(c) for c in cols], numeric=numeric,
                       caption=_esc(tab.get("title", "")))
            for r in rows:
                t.add(*(_fmt(v) if isinstance(v, (int, float)) and not isinstance(v, bool)
                        else _esc(v) for v in r))
            self.add(t.html())
        self.add("<p class='note'>Derivatives are hydrodynamic (rigid-body terms excluded: Yr "
                 "is Yr, not Yr &minus; m) in the SNAME L<sup>2</sup> prime system: forces / "
                 "&frac12;&rho;L<sup>2</sup>U<sup>2</sup>, moments / "
                 "&frac12;&rho;L<sup>3</sup>U<sup>2</sup>, with the carriage speed U for PMM "
                 "tests; intervals are 95 % confidence intervals. Axes and signs: SNAME body "
                 "axes (x forward, y to starboard, z down, origin at midship), docs/"
                 "conventions.md of pmmkit.</p>")

    def _imo_verdicts(self) -> dict:
        """Per condition the criteria counted by verdict word (the words of
        :func:`pmmkit.simulation.imo.verdict`, as every output prints them)."""
        out = {}
        for cond, imo in self._imo_sets():
            counts = _imo().tally(imo)
            if counts:
                n = sum(map(len, counts.values()))
                out[cond] = ", ".join(f"<span class='{_VERDICT_CLASS[w]}'>{len(ks)} "
                                      f"{_esc(w)}</span>" for w, ks in counts.items()) \
                    + f" (of {n} criteria)"
                if any(c.get("not_applicable") for c in imo.values()):
                    out[cond] += (" &ndash; not applicable as deep-water criteria in this "
                                  "condition")
        return out

    # -- ship ------------------------------------------------------------------------------
    def ship(self) -> None:
        self.h2("ship", "Ship and model particulars")
        ship = self.res.ship()
        if not ship:
            self.empty("no ship particulars in these results")
            return
        lam = ship.get("scale")
        t = _Table(["quantity", "symbol", "unit", "model", "full scale" if lam else ""],
                   numeric=(3, 4), caption=_esc(ship.get("name", "")))
        rows = [("length between perpendiculars", "L", "m", "L", 1), ("beam", "B", "m", "B", 1),
                ("draught", "T", "m", "T", 1), ("displaced volume", "&nabla;", "m<sup>3</sup>",
                                                "volume", 3),
                ("mass", "m", "kg", "mass", 3),
                ("block coefficient", "C<sub>B</sub>", "-", "Cb", 0),
                ("centre of gravity forward of midship", "x<sub>G</sub>", "m", "xG", 1),
                ("yaw radius of gyration / L", "k<sub>zz</sub>/L", "-", "kzz", 0),
                ("yaw moment of inertia about midship", "I<sub>z</sub>", "kg m<sup>2</sup>",
                 "Iz", 5),
                ("water density", "&rho;", "kg/m<sup>3</sup>", "rho", None),
                ("gravitational acceleration", "g", "m/s<sup>2</sup>", "g", None)]
        for label, sym, unit, key, power in rows:
            v = ship.get(key)
            if v is None:
                continue
            full = ""
            if lam and power is not None and _finite(v):
                full = _fmt(v * lam ** power) if power else _fmt(v)
            t.add(label, sym, unit, _fmt(v), full)
        if lam:
            t.add("scale", "&lambda;", "-", _fmt(lam), "1")
        self.add(t.html())
        if lam:
            self.add("<p class='note'>Full-scale values by Froude similarity (lengths &times; "
                     "&lambda;, volume and mass &times; &lambda;<sup>3</sup> at the model's "
                     "density, inertia &times; &lambda;<sup>5</sup>).</p>")

    # -- conditions ------------------------------------------------------------------------
    def conditions(self) -> None:
        self.h2("conditions", "Test conditions and set-up")
        res = self.res
        ship = res.ship() or {}
        L, T = ship.get("L"), ship.get("T")
        g = ship.get("g") or 9.80665
        t = _Table(["condition", "carriage speed U (m/s)", "Fn = U/&radic;(gL)",
                    "Re = UL/&nu;", "water depth", "waves", "facility / solver", "file format",
                    "set-up (propeller, rudder)"], numeric=(1, 2, 3))
        waters = []
        for i, d in enumerate(res.docs):
            c = d.get("condition") or {}
            U = c.get("U")
            depth = c.get("depth")
            water = facts.water_facts(d, ship)  # nu at the stated (or ITTC's) temperature
            waters.append(water)
            fn = U / math.sqrt(g * L) if _finite(U) and _finite(L) else None
            re = U * L / water["nu"] if _finite(U) and _finite(L) else None
            dtext = "deep" if depth is None else (
                f"h = {_fmt(depth)} m" + (f", h/T = {_fmt(depth / T, 3)}" if _finite(T) else ""))
            who, formats = facts.source_columns(d)
            t.add(_esc(res.condition_name(i)), _fmt(U), _fmt(fn, 3), _fmt(re, 3), dtext,
                  _waves_text(c.get("waves"), L), who, formats,
                  _esc(_setup_text(d.get("setup"))))
        self.add(t.html())
        self.add("<p class='note'>Re = UL/&nu; with the water's kinematic viscosity at its "
                 "temperature: " + "; ".join(
                     (f"{_esc(res.condition_name(i))}: " if len(waters) > 1 else "") + w["text"]
                     for i, w in enumerate(waters)) + ". Water depth "
                 "h (deep: the condition states none) and draught T; waves with height H, "
                 "length &lambda;, period T<sub>w</sub>, heading &chi; (180 deg: head seas) and "
                 "encounter frequency &omega;<sub>e</sub>.</p>")
        self._facility()
        loads = [(res.condition_name(i), d["wave_loads"]) for i, d in enumerate(res.docs)
                 if d.get("wave_loads")]
        for name, rows in loads:
            self.h3(f"First-order wave loads, {name}")
            by: dict[str, dict] = {}
            for r in rows:
                e = by.setdefault(r["run"], {"kind": r["kind"], "omega_e": r.get("omega_e")})
                e[r["channel"]] = (r.get("amplitude"), r.get("amplitude_prime"))
            t = _Table(["run", "kind", "&omega;<sub>e</sub> (rad/s)", "X (N)", "Y (N)",
                        "N (N m)", "X'", "Y'", "N'"], numeric=range(2, 9),
                       caption="amplitudes of the fitted encounter-frequency sinusoid")
            for run, e in by.items():
                dims = [_fmt((e.get(ch) or (None, None))[0]) for ch in "XYN"]
                primes = [_fmt((e.get(ch) or (None, None))[1], 3) for ch in "XYN"]
                t.add(_esc(run), _esc(_KIND_NAMES.get(e["kind"], e["kind"])),
                      _fmt(e.get("omega_e")), *dims, *primes)
            self.add(t.html())

    def _facility(self) -> None:
        """Facility, instrumentation and the tank checks of each condition (one facility
        printed once when the conditions share it)."""
        res = self.res
        facs = [d.get("facility") for d in res.docs]
        same = all(f == facs[0] for f in facs)
        for i, d in enumerate(res.docs):
            if i == 0 or not same:
                self.h3("Facility and instrumentation" + ("" if same or len(facs) < 2 else
                                                          f", {res.condition_name(i)}"))
                self.add(facts.facility_html(facs[i]))
        for i, d in enumerate(res.docs):
            self.h3(f"Tank size and wall effects, {res.condition_name(i)}")
            self.add(facts.checks_html(d))

    # -- test matrix -----------------------------------------------------------------------
    def matrix(self) -> None:
        self.h2("matrix", "Test matrix")
        self.add("<p class='note'>States as the analysis takes them: v' = v/U = &minus;sin "
                 "&beta;, r' = rL/U, &delta; the rudder angle; PMM runs: &omega;' = &omega;L/U, "
                 "v'<sub>max</sub> = y<sub>0a</sub>&omega;/U (pure sway), r'<sub>max</sub> = "
                 "&psi;<sub>a</sub>&omega;L/U (yaw tests), the whole periods analysed after the "
                 "ramp-up, and the sampling of each record.</p>")
        for i, d in enumerate(self.res.docs):
            self.h3(self.res.condition_name(i))
            fits = {r["label"]: r for r in d.get("run_fits", [])}
            prov = {r["label"]: r for r in d.get("runs", [])}
            static = [r for r in d.get("runs", []) if r.get("kind") not in _PMM]
            pmm = [r for r in d.get("runs", []) if r.get("kind") in _PMM]
            if static:
                t = _Table(["run", "kind", "U (m/s)", "&beta; (deg)", "&delta; (deg)",
                            "R (m)", "v'", "r'", "samples", "&Delta;t (s)", "window (s)"],
                           numeric=range(2, 11), caption="steady runs")
                for r in static:
                    f = fits.get(r["label"], {})
                    st, stated = f.get("states", {}), r.get("stated", {})
                    t.add(_esc(r["label"]), _esc(_KIND_NAMES.get(r["kind"], r["kind"])),
                          _fmt(stated.get("U", f.get("U"))),
                          _fixed(stated.get("drift_deg"), 2) if stated else _beta(st.get("v")),
                          _fixed(stated.get("rudder_deg"), 2) if stated else
                          _fixed(_deg(st.get("d")), 2),
                          _fmt(stated.get("radius_m")) if stated.get("radius_m") else "&ndash;",
                          _fixed(st.get("v"), 4), _fixed(st.get("r"), 4),
                          _fmt(r.get("samples")), _dt_text(r), _window_text(r, f))
                self.add(t.html())
            checked = {r["label"]: r for r in (d.get("test_checks") or {}).get("runs", [])}
            crit = any(r.get("omega_over_critical") for r in checked.values())
            if pmm:
                t = _Table(["run", "kind", "U (m/s)", "&beta; (deg)", "amplitude", "&omega; "
                            "(rad/s)", "T (s)", "&omega;'", "v'<sub>max</sub>",
                            "r'<sub>max</sub>", "periods used", "samples", "&Delta;t (s)"]
                           + (["&omega; / &omega;<sub>c</sub>"] if crit else []),
                           numeric=range(2, 14), caption="PMM runs")
                for r in pmm:
                    f = fits.get(r["label"], {})
                    st, stated = f.get("states", {}), r.get("stated", {})
                    amp = stated.get("amplitude")
                    unit = stated.get("amplitude_unit") or ""
                    omega = stated.get("omega", f.get("omega"))
                    t.add(_esc(r["label"]), _esc(_KIND_NAMES.get(r["kind"], r["kind"])),
                          _fmt(stated.get("U", f.get("U"))),
                          _fixed(stated.get("drift_deg", 0.0), 2),
                          f"{_fmt(amp)} {unit}" if amp is not None else "&ndash;",
                          _fmt(omega), _fmt(2 * math.pi / omega if _finite(omega) else None),
                          _fmt(f.get("omega_prime", r.get("omega_prime")), 3),
                          _fixed(st.get("va"), 4) if "va" in st else (
                              _fixed(st.get("v"), 4) if r["kind"] == "yaw_drift" else "&ndash;"),
                          _fixed(st.get("ra"), 4) if "ra" in st else "&ndash;",
                          _fmt(r.get("periods_used", f.get("n_periods"))),
                          _fmt(r.get("samples")), _dt_text(r),
                          *([_fmt((checked.get(r["label"]) or {}).get("omega_over_critical"),
                                  2)] if crit else []))
                self.add(t.html())
            for f in (d.get("test_checks") or {}).get("findings", []):
                if f.get("check") in ("frequency_range", "tank_waves"):
                    cls = {True: "pass", False: "fail"}.get(f.get("ok"), "na")
                    self.add(f"<p class='note'><span class='{cls}'>"
                             f"{'&check;' if f.get('ok') else '!' if f.get('ok') is False else '?'}"
                             f"</span> {_esc(f.get('text', ''))}</p>")
            missing = [lab for lab in fits if lab not in prov]
            if missing:
                self.add("<p class='note'>Also from summary tables: " + _esc(", ".join(missing))
                         + ".</p>")

    # -- model -----------------------------------------------------------------------------
    def model(self) -> None:
        self.h2("model", "Mathematical model")
        models = self.res.model_files
        if not models:
            self.add("<p class='note'>No manoeuvring model was built in these results (a study "
                     "with a base model, <code>pmmkit compare --base</code>, builds one per "
                     "condition; <code>pmmkit model</code> writes one file).</p>")
            return
        kinds = {m.get("kind") for m in models.values()}
        for kind in sorted(k for k in kinds if k):
            self.add(_equations(kind))
        for directory, doc in models.items():
            prov = doc.get("provenance") or {}
            self.h3(f"{doc.get('name', directory.name)}")
            op = doc.get("operation") or {}
            facts = [f"kind <b>{_esc(doc.get('kind'))}</b>, normalisation "
                     f"{_esc(doc.get('normalisation', ''))}",
                     f"route <b>{_esc(prov.get('route', '-'))}</b> (docs/model_building.md)",
                     f"test set-up: {_esc(_setup_text(prov.get('setup')))}"]
            if op:
                facts.append("operation: " + _operation_text(op))
            held = _COMPOSITION_TEXT.get((doc.get("abkowitz") or {}).get("composition"))
            if held:
                facts.append(f"velocity derivatives (Yv, Nv, Yr, Nr ...): {held}")
            facts += [_esc(n) for n in prov.get("notes") or () if "rudder share" in n]
            self.add(_ul(facts))
            terms = prov.get("terms") or {}
            t = _Table(["term", "value", "origin", "from (test, runs)", "how"], numeric=(1,))
            shown = dict(zip(terms, _fmt_column([_num(o.get("value")) for o in
                                                 terms.values()])))
            for name, o in terms.items():
                src = ""
                if o.get("table_name"):
                    runs = _run_list(o.get("runs"))
                    src = (f"{_dname(o['table_name'])} of "
                           f"{_esc(_KIND_NAMES.get(o.get('source'), o.get('source', '')))}"
                           + (f" <span class='small'>({_esc(_short_runs(runs))})</span>"
                              if runs else ""))
                t.add(_dname(name) if doc.get("kind") != "mmg" else _esc(name),
                      shown[name], _esc(o.get("origin", "")), src,
                      _esc(o.get("how", "")))
            self.add(t.html())
            if prov.get("dropped"):
                self.add("<p>Left out of the model:</p>" + _ul(
                    f"{_esc(k)}: {_esc(v)}" for k, v in prov["dropped"].items()))
            if prov.get("left_out"):
                self.add("<p class='note'>Other tests' estimates not used: "
                         + _esc(", ".join(prov["left_out"])) + ".</p>")
        base = self.res.study.get("base")
        if base:
            self.h3("Base model")
            self.add(_ul([f"<b>{_esc(base['name'])}</b> ({_esc(base['kind'])}): "
                          f"{_esc(base.get('source') or '')}",
                          _esc(base.get("notes") or ""),
                          f"rudder limit {_g(base.get('rudder_limit_deg'))} deg, rudder data "
                          f"cover {_g(base.get('rudder_data_limit_deg'))} deg, rudder rate "
                          f"{_g(base.get('rudder_rate_deg_s'))} deg/s"]))

    # -- derivatives -----------------------------------------------------------------------
    def derivatives(self) -> None:
        self.h2("derivatives", "Derivatives with uncertainty")
        self.add("<p class='note'>Values, standard errors and 95 % confidence intervals "
                 "&times; 10<sup>3</sup>, rounded to the digit the standard error supports; "
                 "<i>source</i> is the test kind; the runs of each set are listed below each "
                 "table; &lowast; marks an interval that contains zero.</p>")
        for i, d in enumerate(self.res.docs):
            name = self.res.condition_name(i)
            self.h3(name)
            self.add(_methods(d))
            sets: dict[tuple, int] = {}
            t = _Table(["name", "value &times; 10<sup>3</sup>", "std. error &times; 10<sup>3</sup>",
                        "95 % CI &times; 10<sup>3</sup>", "source", "runs"], numeric=(1, 2, 3),
                       cls="derivatives")
            for r in d.get("derivatives", []):
                runs = tuple(_run_list(r.get("runs")))
                k = sets.setdefault(runs, len(sets) + 1)
                v, se, dec = _x1000(r.get("value"), r.get("std_error"))
                lo, hi = r.get("ci_low"), r.get("ci_high")
                star = "&lowast;" if _finite(lo) and _finite(hi) and lo <= 0 <= hi else ""
                t.add(_dname(r["name"]), v + star, se,
                      f"{_fixed(lo * 1e3 if _finite(lo) else None, dec)} &hellip; "
                      f"{_fixed(hi * 1e3 if _finite(hi) else None, dec)}",
                      _esc(_KIND_NAMES.get(r.get("source"), r.get("source", ""))), f"[{k}]")
            self.add(t.html())
            self.add("<p class='small'>Run sets: " + "; ".join(
                f"[{k}] {_esc(', '.join(runs))}" for runs, k in sets.items()) + "</p>")
            self._budget(d)
            refused = d.get("refused", [])
            if refused:
                self.add("<h4>Not identified by these data</h4>")
                t = _Table(["name", "source", "why, and what data would identify it"])
                for r in refused:
                    t.add(_esc(r.get("name")),
                          _esc(_KIND_NAMES.get(r.get("source"), r.get("source", ""))),
                          _esc(r.get("reason")))
                self.add(t.html())
            fits = d.get("static_fits", [])
            if fits:
                self.add("<h4>Static fits</h4>")
                t = _Table(["test", "force", "range", "terms", "cond. number",
                            "lack of fit p", "runs test p", "small-angle slope"],
                           numeric=(4, 5, 6))
                for f in fits:
                    lof, rt = f.get("lack_of_fit") or {}, f.get("runs_test") or {}
                    small = f.get("small_angle") or {}
                    t.add(_esc(_KIND_NAMES.get(f.get("source"), f.get("source", ""))),
                          _esc(f.get("channel", "")), _esc(f.get("range") or "all runs"),
                          _esc(", ".join(f.get("terms", []))), _fmt(f.get("condition_number"), 3),
                          _fmt(lof.get("p"), 2), _fmt(rt.get("p"), 2),
                          _esc(_small_angle_text(small)))
                self.add(t.html())

    def _budget(self, d: Mapping) -> None:
        """The uncertainty budget of one condition: statistical (type A), bias (type B) and
        combined, per derivative (``uncertainty_budget`` of derivatives.json)."""
        b = d.get("uncertainty_budget")
        self.add("<h4>Uncertainty budget: statistical, bias and combined</h4>")
        if not isinstance(b, Mapping):
            self.add(f"<p class='note'>{_esc(_STATISTICAL_ONLY[0].upper())}"
                     f"{_esc(_STATISTICAL_ONLY[1:])}: the standard errors above are the "
                     "statistical (type A) uncertainty of the fits and of the runs' scatter "
                     "(docs/uncertainty.md).</p>")
            return
        self.add("<p class='note'>u<sub>A</sub>: statistical (type A, the standard error "
                 "above); u<sub>B</sub>: bias (type B) from the campaign's [uncertainty] table "
                 "(load cells, carriage speed, settings, model particulars), propagated by "
                 "re-analysing the campaign with each source perturbed, shared errors "
                 "correlated across runs and test kinds; u<sub>c</sub> = "
                 "&radic;(u<sub>A</sub><sup>2</sup> + u<sub>B</sub><sup>2</sup>); 95 % interval "
                 "value &plusmn; k u<sub>c</sub> (Welch-Satterthwaite).</p>")
        t = _Table(["name", "source", "value", "u<sub>A</sub> (statistical)",
                    "u<sub>B</sub> (bias)", "u<sub>c</sub> (combined)",
                    "u<sub>B</sub> / u<sub>A</sub>", "95 % interval (combined)",
                    "largest bias source"], numeric=(2, 3, 4, 5, 6), cls="budget")
        twins = 0
        for r in b.get("derivatives", []):
            if str(r.get("source", "")).endswith(" (total speed)"):
                twins += 1  # the total-speed twins: in derivatives.json
                continue
            t.add(_dname(str(r.get("name", ""))),
                  _esc(_KIND_NAMES.get(r.get("source"), r.get("source", ""))),
                  _fmt(r.get("value")), _fmt(r.get("u_A"), 2), _fmt(r.get("u_B_total"), 2),
                  _fmt(r.get("u_c"), 2), _fmt(r.get("b_over_a"), 2),
                  f"{_fmt(r.get('ci_low'))} &hellip; {_fmt(r.get('ci_high'))}",
                  _esc(r.get("largest_b_source") or "-"))
        self.add(t.html())
        if twins:
            self.add(f"<p class='small'>The budget of the {twins} total-speed twins of the PMM "
                     "derivatives is in derivatives.json (<code>uncertainty_budget</code>).</p>")
        srcs = b.get("sources") or []
        if srcs:
            self.add(_ul([f"{_esc(x.get('name'))}: {_esc(x.get('what'))}, "
                          f"{_esc(x.get('stated'))}, "
                          + ("independent per run" if x.get("correlation") == "per_run"
                             else "shared by every run")
                          + (f" ({_esc(x.get('runs_text'))})" if x.get("runs_text") else "")
                          for x in srcs], "small"))
        for r in b.get("repeatability") or []:
            self.add(f"<p class='note'>Repeatability: {_esc(r.get('text'))}</p>")
        for n in b.get("notes") or []:
            self.add(f"<p class='note'>{_esc(n)}</p>")

    # -- Fourier coefficients --------------------------------------------------------------
    def fourier(self) -> None:
        self.h2("fourier", "Fourier coefficients of the PMM runs")
        self.add("<p class='note'>Per run and channel: mean c<sub>0</sub> and the harmonics "
                 "a<sub>k</sub> cos k&omega;(t &minus; t<sub>0</sub>) + b<sub>k</sub> sin "
                 "k&omega;(t &minus; t<sub>0</sub>), k = 1..3, of the hydrodynamic force (N) or "
                 "moment (N m) in body axes about midship, over the whole periods analysed; "
                 "below each value its standard error (the larger of the per-cycle and HAC "
                 "estimates; HAC when the residuals are white and the per-cycle one is not "
                 "significantly larger).</p>")
        found = False
        for i, d in enumerate(self.res.docs):
            runs = [r for r in d.get("run_fits", []) if r.get("harmonics")]
            if not runs:
                continue
            found = True
            self.h3(self.res.condition_name(i))
            names = ["mean", "cos1", "sin1", "cos2", "sin2", "cos3", "sin3"]
            t = _Table(["run", "", "t<sub>0</sub> (s)", "c<sub>0</sub>", "a<sub>1</sub>",
                        "b<sub>1</sub>", "a<sub>2</sub>", "b<sub>2</sub>", "a<sub>3</sub>",
                        "b<sub>3</sub>"], numeric=range(2, 10))
            for r in runs:
                for ch in ("X", "Y", "N"):
                    h = r["harmonics"].get(ch)
                    if not h:
                        continue
                    vals = dict(zip(h["names"], h["value"]))
                    ses = dict(zip(h["names"], h["std_error"]))
                    cells = []
                    for n in names:
                        if n not in vals:
                            cells.append("&ndash;")
                            continue
                        dec = _decimals_for(ses.get(n))
                        cells.append(f"{_fixed(vals[n], dec)}<br><span class='small'>&plusmn;"
                                     f"{_fixed(ses.get(n), dec)}</span>")
                    t.add(_esc(r["label"]) if ch == "X" else "",
                          f"{ch} ({'N m' if ch == 'N' else 'N'})", _fixed(h.get("t0"), 3),
                          *cells)
            self.add(t.html())
        if not found:
            self.empty("no PMM runs in these results")

    # -- comparison ------------------------------------------------------------------------
    def comparison(self) -> None:
        self.h2("comparison", "Comparison across conditions")
        cmp = self.res.comparison
        if not cmp:
            self.empty("one condition: nothing to compare")
            return
        ref = self.res.study.get("reference")
        if "derivatives" in cmp:
            rows = _csv_rows(cmp["derivatives"])
            conds = [c for c in rows[0] if c not in ("name", "source") and not c.endswith(" se")
                     and not c.endswith(" change %")] if rows else []
            rows = rows or []
            self.h3("Derivatives")
            # the changes with their intervals follow in a table of their own: not twice
            changes = "derivative_changes" in cmp
            head = ["name", "source"]
            for c in conds:
                head.append(f"{_esc(c)}<br><span class='small'>&times; 10<sup>3</sup></span>")
                if f"{c} change %" in rows[0] and not changes:
                    head.append(f"change against {_esc(ref or conds[0])} (%)")
            t = _Table(head, numeric=range(2, len(head)))
            for r in rows:
                src = r.get("source", "")
                cells = [_dname(r["name"]), _esc(_KIND_NAMES.get(src, src))]
                for c in conds:
                    v, se = _num(r.get(c)), _num(r.get(f"{c} se"))
                    cells.append(_x1000(v, se)[0])
                    if f"{c} change %" in r and not changes:
                        cells.append(_fixed(_num(r.get(f"{c} change %")), 1))
                t.add(*cells)
            self.add(t.html())
            if changes:
                self._changes(_csv_rows(cmp["derivative_changes"]), "name")
            lin = self.res.root / "plots" / "derivatives_linear.png"
            if lin.exists():
                self.figure(lin, "Linear derivatives per condition with 95 % error bars.")
        if "indices" in cmp:
            rows = _csv_rows(cmp["indices"])
            if rows:
                key = next(iter(rows[0]))
                conds = [c for c in rows[0] if c != key and not c.endswith(" change %")]
                self.h3("Manoeuvre indices")
                groups: dict[str, list] = {}
                for r in rows:
                    m, _, idx = r[key].partition(": ")
                    groups.setdefault(m, []).append((idx, r))
                for m, items in groups.items():
                    head = [_esc(_manoeuvre_title(m))]
                    for c in conds:
                        head.append(_esc(c))
                        if f"{c} change %" in rows[0]:
                            head.append("change (%)")
                    t = _Table(head, numeric=range(1, len(head)))
                    for idx, r in items:
                        cells = [_esc(_label(idx))]
                        for c in conds:
                            cells.append(_fmt(_num(r.get(c))))
                            if f"{c} change %" in r:
                                cells.append(_fixed(_num(r.get(f"{c} change %")), 1))
                        t.add(*cells)
                    self.add(t.html())
                if "index_changes" in cmp:
                    self._changes(_csv_rows(cmp["index_changes"]), "index")

    def _changes(self, rows: list[dict], key: str) -> None:
        """Changes against the reference with the 95 % interval of the difference."""
        if not rows:
            return
        deriv = key == "name"
        head = (["name", "source"] if deriv else ["manoeuvre: index"]) + [
            "condition", "reference" + (" &times; 10<sup>3</sup>" if deriv else ""),
            "value" + (" &times; 10<sup>3</sup>" if deriv else ""),
            "change (%)", "95 % interval of the change (%)", "larger than the uncertainty"]
        zeros = 0
        t = _Table(head, numeric=range(3 if deriv else 2, len(head) - 1),
                   caption="the change against the reference with the 95 % interval of the "
                           "difference (" + ("the joint covariance of the estimates"
                                             if deriv else "Monte Carlo") + ")")
        scale = 1e3 if deriv else 1.0
        refs = _fmt_column([_num(r.get("reference")) * scale if _num(r.get("reference"))
                            is not None else None for r in rows])
        vals = _fmt_column([_num(r.get("value")) * scale if _num(r.get("value")) is not None
                            else None for r in rows])
        for r, ref_s, val_s in zip(rows, refs, vals):
            if deriv:
                lead = [_dname(r.get("name", "")),
                        _esc(_KIND_NAMES.get(r.get("source"), r.get("source", "")))]
            else:
                m, _, idx = str(r.get("index", "")).partition(": ")
                lead = [f"{_esc(_manoeuvre_title(m))}: {_esc(_label(idx))}"]
            sig = str(r.get("significant", "")).lower()
            zero = str(r.get("reference_nonzero", "")).lower() == "false"
            zeros += zero
            pct = ("&ndash;<sup>0</sup>" if zero else _fixed(_num(r.get("change %")), 1))
            ci = ("&ndash;" if zero else f"{_fixed(_num(r.get('change % ci_low')), 1)} &hellip; "
                  f"{_fixed(_num(r.get('change % ci_high')), 1)}")
            t.add(*lead, _esc(r.get("condition", "")), ref_s, val_s, pct, ci,
                  "yes" if sig == "true" else "no" if sig == "false" else "&ndash;")
        self.add(t.html())
        if zeros:
            self.add("<p class='note'><sup>0</sup> the reference does not differ from zero "
                     "(its 95 % interval holds zero): a change in percent of it means nothing; "
                     "whether the change is larger than the uncertainty is said by the interval "
                     "of the difference (last column).</p>")

    # -- manoeuvres ------------------------------------------------------------------------
    def manoeuvres(self) -> None:
        self.h2("manoeuvres", "Manoeuvres")
        res = self.res
        if not res.index_files:
            self.empty("no manoeuvres simulated in these results")
            return
        base = res.study.get("base")
        if base:
            self.add(f"<p class='note'>Simulated at the base model's scale (L = "
                     f"{_g(base['L_m'])} m), 3-DOF, with each condition's derivatives (section "
                     f"<a href='#model'>Mathematical model</a>). Distances in ship lengths L "
                     f"unless stated.</p>")
        speeds = _speed_lines(res)
        if speeds:
            self.add("<p>Speed of the manoeuvres beside the tests':</p>" + _ul(speeds))
        by_key: dict[str, list[tuple[str, dict]]] = {}
        for p, ind in res.indices.items():
            rel = p.parent.relative_to(res.root).parts
            key = ind.get("maneuver") or p.parent.name
            if len(rel) >= 2 and key == rel[-1]:
                cond = ((ind.get("condition") or {}).get("name")
                        or self._condition_of(p.parent.parent))
            else:
                cond = p.parent.relative_to(res.root).as_posix() or p.parent.name
                if cond in ("", "."):  # the results directory itself: name the model
                    cond = str(ind.get("model") or res.root.name)
                else:
                    key = f"{key} ({cond})"
            by_key.setdefault(key, []).append((cond, ind))
        obs = {}
        for o in res.study.get("observations", []):
            for key in o.get("manoeuvres", []):
                obs.setdefault(key, []).append(o)
        for key, items in by_key.items():
            self.h3(_manoeuvre_title(key.split(" (")[0]) + (
                f" ({key.split(' (', 1)[1]}" if " (" in key else ""))
            keys = []
            for _, ind in items:
                for k, v in ind.items():
                    if k not in keys and (_finite(v)) and not k.startswith("execute_"):
                        keys.append(k)
            order = [k for k in _INDEX_LABELS if k in keys] + [k for k in keys
                                                               if k not in _INDEX_LABELS]
            t = _Table(["index"] + [_esc(c) for c, _ in items], numeric=range(1, len(items) + 1))
            for k in order:
                t.add(_esc(_label(k)), *[_fmt(ind.get(k)) for _, ind in items])
            self.add(t.html())
            for o in obs.get(key, []):
                mine = [c for c in o.get("changes", []) if c["manoeuvre"] == key]
                if mine:
                    self.add("<p class='obs'>" + _esc(o["condition"]) + ": " + "; ".join(
                        f"{_esc(_label(c['index']))} {_g(c['value'], 3)}, {_g(c['ratio'], 2)} "
                        "times the reference" for c in mine)
                        + " (explained in the <a href='#summary'>Summary</a>).</p>")
            for png in self._manoeuvre_pngs(key, items):
                self.figure(png, _esc(_manoeuvre_title(key.split(" (")[0]))
                            + (" of every condition" if len(items) > 1 else "") + ".")

    def _condition_of(self, directory: Path) -> str:
        for p, d in zip(self.res.deriv_files, self.res.docs):
            if p.parent == directory:
                return (d.get("condition") or {}).get("name") or directory.name
        return directory.name

    def _manoeuvre_pngs(self, key: str, items) -> list[Path]:
        root = self.res.root
        out = []
        study_plot = root / "plots" / f"{key}.png"
        if study_plot.exists():
            out.append(study_plot)
        for p in self.res.index_files:
            if (self.res.indices[p].get("maneuver") or p.parent.name) == key.split(" (")[0]:
                out += [q for q in sorted(p.parent.glob("*.png")) if q not in out]
        return [p for p in out if p not in self.placed]

    # -- IMO -------------------------------------------------------------------------------
    def _imo_sets(self) -> list[tuple[str, dict]]:
        res = self.res
        out = []
        seen = set()
        for directory, doc in res.imo_files.items():
            name = (doc.get("condition") or {}).get("name") or self._condition_of(directory)
            out.append((name, doc.get("imo") or {}))
            seen.add(directory)
        for p, ind in res.indices.items():
            if "imo" in ind and p.parent.parent not in seen and p.parent not in seen:
                rel = p.parent.relative_to(res.root).as_posix()
                out.append((rel if rel != "." else ind.get("model", "model"), ind["imo"]))
        return out

    def imo(self) -> None:
        self.h2("imo", "IMO MSC.137(76) manoeuvring criteria")
        sets = self._imo_sets()
        if not sets:
            self.empty("no IMO evaluation in these results")
            return
        self.add("<p class='note'>The IMO values come from the IMO batch's own runs, made for "
                 "the standard: at full scale (a model-scale ship is Froude-scaled), at the "
                 "model's approach speed, with 35 deg turns, a 10 deg turn and 10/10 and 20/20 "
                 "zig-zags to both sides; each value is that of the worse side (the side is "
                 "named). They therefore differ from the manoeuvre indices above, which are "
                 "the study's own manoeuvres (one side, its rudder angles). The criteria are "
                 "stated for deep, unrestricted water in calm conditions: in shallow water or "
                 "waves the values are shown, \"not assessed\", with the verdict they would "
                 "have in deep water. A value at its limit passes (MSC.137(76): \"should not "
                 "exceed\"); a test whose rudder angle is outside the model's rudder data "
                 "reads \"pass (extrapolated rudder)\" or \"exceeds the limit (extrapolated "
                 "rudder)\"; the stopping ability is listed, not assessed.</p>")
        lv = [(n, s.get("L_over_V_s", {}).get("value")) for n, s in sets]
        for name, imo in sets:
            self.h3(name)
            L_V = imo.get("L_over_V_s", {}).get("value")
            t = _Table(["criterion", "test, side", "value", "limit", "verdict"],
                       numeric=(2, 3), caption=f"L/V = {_fmt(L_V, 3)} s" if L_V else "")
            for k, c in imo.items():
                if c.get("limit") is None:
                    continue
                label, unit = _IMO_LABELS.get(k, (_label(k), c.get("unit", "")))
                vals = [v for v in (c.get("values") or {}).values() if _finite(v)]
                same = len(vals) > 1 and max(vals) - min(vals) <= 1e-9 * max(map(abs, vals))
                side = "both sides equal" if same else c.get("side")
                src = ", ".join(_esc(x) for x in (c.get("test"), side) if x) or "&ndash;"
                if c.get("values") and len(c["values"]) > 1 and not same:
                    src += "<br><span class='small'>" + ", ".join(
                        f"{_esc(s)} {_fmt(v, 3)}" for s, v in c["values"].items()) + "</span>"
                value = (f"{_fmt(c['value'], 3)} {unit}" if c.get("value") is not None
                         else "&ndash;")
                t.add(_esc(label), src, value, f"{_fmt(c.get('limit'), 3)} {unit}", _verdict(c))
            self.add(t.html())
        if len({round(v, 6) for _, v in lv if _finite(v)}) > 1:
            self.add("<p class='note'>The conditions' L/V differ: their limits do too.</p>")

    # -- uncertainty -----------------------------------------------------------------------
    def uncertainty(self) -> None:
        """The Monte Carlo results (uncertainty.json of ``simulate --samples`` or ``compare
        --samples``): index intervals, IMO verdicts (the fraction of samples per verdict word),
        the test ranking."""
        self.h2("uncertainty", "Uncertainty of the manoeuvres (Monte Carlo)")
        res = self.res
        order = [c.get("dir", "") for c in res.study.get("conditions", [])]
        files = _order(list(res.root.rglob("uncertainty.json")), res.root, order)
        if not files:
            self.empty("no Monte Carlo in these results: <code>--samples N</code> of "
                       "<code>pmmkit simulate</code> or <code>pmmkit compare</code> draws the "
                       "derivatives from their joint covariance, docs/uncertainty.md")
            return
        for p in files:
            doc = _json(p)
            rel = p.parent.relative_to(res.root)
            label = (f"{self._condition_of(p.parent.parent)}, "
                     f"{_manoeuvre_title(p.parent.name)}" if len(rel.parts) >= 2
                     else rel.as_posix() or ".")
            self.h3(f"{label}: {doc.get('samples')} samples, seed {doc.get('seed')}, "
                    f"{100 * (doc.get('diverged_fraction') or 0):.1f} % diverged")
            cov = (doc.get("draws") or {}).get("covariance")
            self.add("<p class='note'>Drawn from the "
                     + ("combined covariance: statistical (type A) and bias (type B, the "
                        "campaign's [uncertainty] table)" if cov == "combined" else
                        "statistical covariance only (" + _esc(_STATISTICAL_ONLY) + ")")
                     + ". The interval covers the test uncertainty of the model's terms, not "
                     "the model's form: a trial may fall outside it where the model lacks a "
                     "term or holds one standing for something else (e.g. a constant N0 "
                     "standing for the propeller's asymmetry).</p>")
            t = _Table(["index", "value", "median", "2.5 %", "97.5 %", "valid samples"],
                       numeric=range(1, 6))
            for r in doc.get("indices", []):
                t.add(_esc(_label(str(r.get("index", "")))), _fmt(r.get("value")),
                      _fmt(r.get("median")), _fmt(r.get("q2.5")), _fmt(r.get("q97.5")),
                      _fmt(r.get("n_valid")))
            self.add(t.html())
            if doc.get("imo"):
                t = _Table(["criterion", "limit", "value", "verdict", "fraction of samples per "
                            "verdict", "diverged fraction"], numeric=(1, 2, 5))
                for k, c in doc["imo"].items():
                    label_k, unit = _IMO_LABELS.get(k, (_label(k), ""))
                    value = (f"{_fmt(c['value'], 3)} {unit}" if c.get("value") is not None
                             else "&ndash;")
                    t.add(_esc(label_k), f"{_fmt(c.get('limit'), 3)} {unit}", value,
                          _mc_verdict(c),
                          _mc_fractions(c), _fmt(c.get("diverged_fraction"), 3))
                self.add(t.html())
            sens = doc.get("sensitivity")
            if sens:
                self.add(f"<p>Tests ranked by how much they would shrink the "
                         f"{_esc(sens['ranking']['output'])} interval (first-order Sobol "
                         "index S):</p>")
                keys = [k for k in ("rank", "group", "S", "S_se", "ST", "ST_se", "width",
                                    "width_if_repeated")
                        if any(k in r for r in sens["ranking"]["tests"])]
                t = _Table(keys, numeric=[i for i, k in enumerate(keys) if k != "group"])
                for r in sens["ranking"]["tests"]:
                    t.add(*[_esc(r.get(k)) if k == "group" else _fmt(r.get(k)) for k in keys])
                self.add(t.html())
            for n in doc.get("notes", []):
                self.add(f"<p class='note'>{_esc(n)}</p>")

    # -- the model against the trials ------------------------------------------------------
    def trials(self) -> None:
        """The model against free-running trials (model_vs_trials.json of ``pmmkit trials
        --model``): per trial and group of repeats the deviation table (index, trial with its
        scatter, model, E%, the model's 95 % interval), the flags and notes, the overlays."""
        self.h2("trials", "The model against the trials")
        res = self.res
        files = sorted(res.root.rglob("model_vs_trials.json"))
        if not files:
            self.empty("no trials compared with a model: <code>pmmkit trials TRIALS.toml "
                       "--model MODEL</code>, docs/trials.md")
            return
        for p in files:
            doc = _json(p)
            m = doc.get("model") or {}
            rel = p.parent.relative_to(res.root).as_posix()
            self.h3(f"{m.get('name', '?')} against {Path(str(doc.get('trials_file', '?'))).name}"
                    + (f" ({rel})" if rel != "." else ""))
            mc = doc.get("monte_carlo")
            items = [f"The rudder: {_esc(doc.get('rudder_rule', ''))}.",
                     f"The speed: {_esc(doc.get('speed_rule', ''))}.",
                     f"{_esc(doc.get('deviation', ''))}; not compared: "
                     f"{_esc(doc.get('not_compared', ''))}."]
            items += [_esc(n) for n in doc.get("notes", [])]
            if mc:
                cov = (mc.get("draws") or {}).get("covariance")
                items.append(f"Monte Carlo: {_esc(mc.get('samples'))} draws (seed "
                             f"{_esc(mc.get('seed'))}, {_esc(cov)} covariance). "
                             + " ".join(_esc(n) for n in mc.get("notes", [])))
            self.add(_ul(items))
            labels = doc.get("labels") or {}
            wanted = doc.get("table_indices") or {}
            head = ["index", "trial", "model", "E %"] + (["model 95 % interval",
                                                          "trial inside"] if mc else [])

            def table(rows, kind, caption):
                t = _Table(head, numeric=(1, 2, 3), caption=caption)
                by = {r.get("index"): r for r in rows}
                names = list(wanted.get(kind, []))
                if kind == "spiral":
                    names = [k for k in by if str(k).startswith("step_")
                             and str(k).endswith("_r_prime")] + names
                for k in names:
                    r = by.get(k)
                    if r is None:
                        continue
                    trial = _fmt(r.get("trial"))
                    if r.get("trial_std") is not None:
                        trial += f" &plusmn; {_fmt(r.get('trial_std'), 2)} (n = {r.get('trial_n')})"
                    e = r.get("E_percent")
                    cells = [_esc(labels.get(k, k)), trial, _fmt(r.get("model")),
                             "&ndash;" if e is None else f"{e:+.2f}"]
                    if mc:
                        inside = r.get("trial_inside")
                        cells += [f"{_fmt(r.get('mc_q2.5'))} .. {_fmt(r.get('mc_q97.5'))}",
                                  "&ndash;" if inside is None else ("yes" if inside else "no")]
                    t.add(*cells)
                self.add(t.html())

            for tr in doc.get("trials", []):
                c = tr.get("condition") or {}
                table(tr.get("rows", []), tr.get("kind"),
                      f"{_esc(tr.get('label'))}: {_esc(tr.get('kind'))} to {_esc(tr.get('side'))};"
                      f" trial U0 = {_fmt(c.get('U0_m_s'))} m/s (Fn {_fmt(c.get('Fn'), 3)} at "
                      f"the model's scale)")
                notes = [f"<b>flagged:</b> {_esc(f)}" for f in c.get("flags", [])]
                notes += [_esc(n) for n in tr.get("notes", []) + c.get("notes", [])]
                if notes:
                    self.add(_ul(notes, "small"))
                for q in tr.get("plots", []):
                    path = p.parent / q
                    if path.is_file():
                        what = "tracks" if q.endswith("_track.png") else "time histories"
                        self.figure(path, f"{_esc(tr.get('label'))}: the trial's and the "
                                          f"model's {what}.")
            for g in doc.get("groups", []):
                table(g.get("rows", []), g.get("kind"),
                      f"{_esc(g.get('name'))}: the trial as mean &plusmn; sample standard "
                      "deviation (n), the model as the mean of its runs of those trials")

    # -- warnings --------------------------------------------------------------------------
    def warnings(self) -> None:
        self.h2("warnings", "Warnings raised")
        res = self.res
        any_ = False
        for i, d in enumerate(res.docs):
            if d.get("warnings"):
                any_ = True
                self.h3(f"Warnings of the analysis: {res.condition_name(i)}")
                self.add(_ul((_esc(w) for w in d["warnings"]), "warn"))
        study_w = list(res.study.get("warnings", []))
        for doc in res.model_files.values():
            for w in (doc.get("provenance") or {}).get("warnings", []):
                if not any(w in s or s.endswith(w) for s in study_w):
                    study_w.append(w)
        if study_w:
            any_ = True
            self.h3("Model building and simulation")
            self.add(_ul((_esc(w) for w in study_w), "warn"))
        checks = []
        for p, ind in res.indices.items():
            for f in (ind.get("model_checks") or {}).get("findings", []):
                if f.get("severity") == "warning":
                    checks.append(f"{_esc(p.parent.name)}: {_esc(f.get('message'))}")
        if checks:
            any_ = True
            self.h3("Checks of the model before simulating")
            self.add(_ul(dict.fromkeys(checks), "warn"))
        sim = self._simulation_warnings()
        if sim:
            any_ = True
            self.h3("Warnings of the simulations")
            self.add(_ul(dict.fromkeys(_esc(w) for w in sim), "warn"))
        if not any_:
            self.empty("no warnings")

    def _simulation_warnings(self) -> list[str]:
        """The warnings ``pmmkit simulate`` recorded in its indices.json (model checks apart,
        which have their own list), each once."""
        out = []
        for ind in self.res.indices.values():
            for w in ind.get("warnings", []):
                if not str(w).startswith("model check: ") and w not in out:
                    out.append(str(w))
        return out

    # -- provenance ------------------------------------------------------------------------
    def provenance(self) -> None:
        self.h2("provenance", "Provenance of every run")
        for i, d in enumerate(self.res.docs):
            self.h3(self.res.condition_name(i))
            runs = d.get("runs", [])
            notes = {r.get("label"): list(r.get("load_notes", [])) + list(r.get("notes", []))
                     for r in runs}
            has_notes = any(notes.values())
            head = ["run", "file", "layout", "samples", "duration (s)", "&Delta;t (s)",
                    "restart segments", "duplicates / NaN rows dropped", "motion"]
            t = _Table(head + (["notes"] if has_notes else []), numeric=(3, 4, 6))
            for r in runs:
                seg = r.get("segments")
                file = r.get("file", "") + (f":{r['line']}" if r.get("line") else "")
                cells = [_esc(r.get("label")), f"<code>{_path(file)}</code>",
                         _esc(_layout_text(r.get("layout", ""))), _fmt(r.get("samples")),
                         _fmt(r.get("duration_s")) + _iterations(r), _dt_text(r),
                         _fmt(len(seg)) if isinstance(seg, list) else "&ndash;",
                         f"{_fmt(r.get('duplicates_dropped'))} / {_fmt(r.get('nan_rows'))}"
                         if "duplicates_dropped" in r else "&ndash;",
                         _esc(r.get("motion_source") or "-")]
                if has_notes:
                    cells.append("<span class='small'>" + "<br>".join(
                        _esc(n) for n in notes[r.get("label")]) + "</span>")
                t.add(*cells)
            self.add(t.html())

    # -- figures ---------------------------------------------------------------------------
    def figures(self) -> None:
        self.h2("figures", "Figures of the analysis")
        res = self.res
        for p, d in zip(res.deriv_files, res.docs):
            pngs = [q for q in sorted((p.parent / "plots").glob("*.png")) if q not in self.placed]
            if not pngs:
                continue
            cond = (d.get("condition") or {}).get("name") or p.parent.name
            self.h3(cond)
            order = ("fit_static", "fit_", "cycles_", "amplitude_", "yaw_drift")
            pngs.sort(key=lambda q: (next((i for i, o in enumerate(order)
                                           if q.stem.startswith(o)), len(order)), q.name))
            for q in pngs:
                self.figure(q, _caption(q.stem, cond))
        rest = [q for q in res.pngs if q not in self.placed]
        if rest:
            self.h3("Other figures")
            for q in rest:
                self.figure(q, _esc(q.stem.replace("_", " ")) + ".")
        if self.fig_no == 0:
            self.add("<p class='note'>(no plots in these results)</p>")

    # -- document --------------------------------------------------------------------------
    def document(self) -> None:
        self.h2("document", "How this document was made")
        infos = []
        if self.res.study.get("run_info"):
            infos.append(("study", self.res.study["run_info"]))
        for i, d in enumerate(self.res.docs):
            if d.get("run_info"):
                infos.append((f"analysis of {self.res.condition_name(i)}", d["run_info"]))
        items = [f"report written by pmmkit {__version__} from "
                 f"<code>{_esc(getattr(self, 'source', self.res.root.name))}</code>"]
        for what, info in infos:
            items.append(f"{_esc(what)}: {_esc(info.get('created', '?'))}, "
                         f"<code>{_esc(info.get('command', ''))}</code>, pmmkit "
                         f"{_esc(info.get('pmmkit_version', '?'))}, Python "
                         f"{_esc(info.get('python', '?'))} on {_esc(info.get('platform', '?'))}")
        self.add(_ul(items))
        for what, info in infos:
            files = info.get("inputs") or []
            if not files:
                continue
            self.h3(f"Inputs, {what}")
            t = _Table(["file", "bytes", "SHA-256"], numeric=(1,))
            for f in files:
                t.add(f"<code>{_path(f.get('path'))}</code>", _fmt(f.get("bytes")),
                      f"<code class='small'>{_esc(f.get('sha256') or 'unreadable')}</code>")
            self.add(t.html())

    # -- assembly --------------------------------------------------------------------------
    def _page_css(self) -> str:
        """Running header and page numbers of the printed report (ship, report number)."""
        numbers = list(dict.fromkeys((d.get("report") or {}).get("number")
                                     for d in self.res.docs))
        numbers = [n for n in numbers if n]
        ship = self.res.ship() or {}
        return facts.page_css(ship.get("name"), "; ".join(numbers) or None, self.title)

    def html(self) -> str:
        toc = ["<nav class='toc' id='contents'><b>Contents</b><ol>"]
        for sid, text, subs in self.toc:
            toc.append(f"<li><a href='#{sid}'>{_esc(text)}</a>")
            if subs:
                toc.append("<ol>" + "".join(f"<li><a href='#{s}'>{_esc(t)}</a></li>"
                                            for s, t in subs) + "</ol>")
            toc.append("</li>")
        toc.append("</ol></nav>")
        info = self.res.study.get("run_info") or next(
            (d.get("run_info") for d in self.res.docs if d.get("run_info")), {})
        meta = (f"pmmkit {__version__}"
                + (f"; results of {_esc(info.get('created'))}" if info.get("created") else "")
                + (f"; <code>{_esc(info.get('command'))}</code>" if info.get("command") else ""))
        return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
                f"<meta name='generator' content='pmmkit {__version__}'>"
                "<meta name='viewport' content='width=device-width, initial-scale=1'>"
                f"<title>{_esc(self.title)}</title><style>{_CSS}{self._page_css()}</style>"
                f"</head><body><h1>{_esc(self.title)}</h1><p class='meta'>{meta}</p>"
                + facts.title_block(self.res.docs, [self.res.condition_name(i) for i in
                                                    range(len(self.res.docs))])
                + "".join(toc) + "\n".join(self.parts)
                + f"<script>{_SCRIPT}</script></body></html>")


def _csv_rows(path: Path) -> list[dict]:
    """A comparison table as rows of text (read as a bounded results file)."""

    try:
        return list(csv.DictReader(io.StringIO(read_input_text(path, "comparison table"))))
    except csv.Error as exc:
        raise InputError(f"not a pmmkit comparison table: {exc}", file=path) from None


# -- helpers for the sections --------------------------------------------------------------
def _num(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _deg(rad):
    return math.degrees(rad) if _finite(rad) else None


def _beta(v_prime):
    return _fixed(-math.degrees(math.asin(max(-1.0, min(1.0, v_prime)))), 2) \
        if _finite(v_prime) else "&ndash;"


def _iterations(r: Mapping) -> str:
    """' iterations' after the times of a run whose record counts a steady solver's
    iterations (the columns say s)."""
    return " iterations" if r.get("time_unit") == "iteration" else ""


def _dt_text(r: Mapping) -> str:
    a, b = r.get("dt_min_s"), r.get("dt_max_s")
    if not _finite(a):
        return "&ndash;"
    if _finite(b) and abs(b - a) > 1e-9 * max(abs(a), 1e-30):
        return f"{_fmt(a, 3)}&ndash;<wbr>{_fmt(b, 3)}" + _iterations(r)
    return _fmt(a, 3) + _iterations(r)


def _window_text(r: Mapping, f: Mapping) -> str:
    w = r.get("window_s") or f.get("window")
    if isinstance(w, (list, tuple)) and len(w) == 2 and all(_finite(x) for x in w):
        return f"{_fmt(w[0], 3)}&ndash;<wbr>{_fmt(w[1], 3)}" + _iterations(r)
    return "&ndash;"


def _operation_text(op: Mapping) -> str:
    names = {"approach_speed": ("approach speed", "m/s"), "approach_speed_kn":
             ("approach speed", "kn"), "rudder_limit_deg": ("rudder limit", "deg"),
             "rudder_rate_deg_s": ("rudder rate", "deg/s"),
             "rudder_data_limit_deg": ("rudder data up to", "deg"),
             "propeller_rps": ("propeller", "1/s")}
    parts = []
    for k, v in op.items():
        if k == "tested" and isinstance(v, Mapping):
            parts.append(_tested_text(v))
            continue
        label, unit = names.get(k, (k.replace("_", " "), ""))
        parts.append(f"{label} {_g(v) if _finite(v) else _esc(v)} {unit}".strip())
    return ", ".join(parts)


def _tested_text(tested: Mapping) -> str:
    """The operation's ``tested`` table in words (never a raw dict)."""
    try:
        cov = Coverage.from_mapping(tested)
    except PmmkitError:
        return "tested " + _esc(tested)
    return "tested " + _esc(cov.describe()) + (f" ({_esc(cov.source)})" if cov.source else "")


def _layout_text(layout: str) -> str:
    return {"delimited": "delimited text",
            "openfoam": "OpenFOAM forces", "starccm": "STAR-CCM+ export",
            "dualsphysics": "DualSPHysics"}.get(layout, layout)


def _waves_text(w, L) -> str:
    """A wave condition in words with units (never a raw dict)."""
    if not w:
        return "calm"
    if not isinstance(w, Mapping):
        return _esc(w)
    parts = []
    if _finite(w.get("height")):
        parts.append(f"H = {_fmt(w['height'])} m")
    if _finite(w.get("length")):
        parts.append(f"&lambda; = {_fmt(w['length'])} m" + (
            f" (&lambda;/L = {_fmt(w['length'] / L, 3)})" if _finite(L) else ""))
    if _finite(w.get("period")):
        parts.append(f"T<sub>w</sub> = {_fmt(w['period'], 3)} s")
    if _finite(w.get("heading_deg")):
        h = w["heading_deg"]
        parts.append(f"&chi; = {_fmt(h)} deg" + (" (head seas)" if abs(h - 180) < 1e-9 else
                                                 " (following seas)" if abs(h) < 1e-9 else ""))
    if _finite(w.get("omega_e")):
        parts.append(f"&omega;<sub>e</sub> = {_fmt(w['omega_e'], 3)} rad/s")
    return "regular waves: " + ", ".join(parts)


def _speed_lines(res) -> list[str]:
    """One line per condition (study.json) or run (indices.json): the simulated approach speed
    and Froude numbers beside what the tests covered."""
    items = [(c.get("name", ""), c["speed"]) for c in res.study.get("conditions", [])
             if c.get("speed")]
    if not items:
        items = [((ind.get("condition") or {}).get("name") or p.parent.name, ind["speed"])
                 for p, ind in res.indices.items() if isinstance(ind.get("speed"), Mapping)]
    out = []
    for name, s in items:
        fh = s.get("depth_froude")
        run = (f"U0 = {_g(s.get('U0_m_s'), 4)} m/s, Fn {_fixed(s.get('Fn'), 3)}"
               + (f", depth Froude number {_fixed(fh, 3)}" if fh is not None else ""))
        tested = s.get("tested")
        text = (f"<b>{_esc(name)}</b>: {run}; tested: {_esc(tested)}" if tested else
                f"<b>{_esc(name)}</b>: {run}; the tests' speed is not known")
        if s.get("covered") is False:
            text += " <span class='fail'>(outside what the tests covered)</span>"
        out.append(text)
    return out


#: What an Abkowitz model's velocity derivatives hold (abkowitz.composition), in words.
_COMPOSITION_TEXT = {"whole_ship": "the whole ship's: hull, rudder and propeller together",
                     "hull_and_rudder": "the hull's alone; the rudder acts through the delta "
                                        "terms only (its inflow in drift and yaw is not "
                                        "modelled)"}


def _setup_text(setup) -> str:
    """The declared test set-up of derivatives.json in one line ("not stated" when null)."""
    if not setup:
        return "not stated"
    # deferred: the campaign package pulls the record readers (numpy), which a report does not need
    from pmmkit.campaign.setup_table import Setup

    try:
        return Setup(**setup).describe()
    except (TypeError, PmmkitError):
        return "unreadable set-up: " + ", ".join(f"{k} = {v}" for k, v in setup.items())


def _run_list(runs) -> list[str]:
    if runs is None:
        return []
    if isinstance(runs, str):
        return [r for r in runs.split(";") if r]
    return [str(r) for r in runs]


def _short_runs(runs: Sequence[str]) -> str:
    return ", ".join(runs) if len(runs) <= 3 else f"{runs[0]} \u2026 {runs[-1]} ({len(runs)} runs)"


def _small_angle_text(small: Mapping) -> str:
    if not small:
        return "-"
    name, value = small.get("name") or small.get("term"), small.get("value")
    if name and _finite(value):
        return f"{name} = {value:.4g}" + (f" ({small['range']})" if small.get("range") else "")
    return ", ".join(f"{k} = {v}" for k, v in small.items() if not isinstance(v, (dict, list)))


def _methods(d: Mapping) -> str:
    """How each test kind's derivatives were obtained, in a few lines."""
    fits = d.get("run_fits", [])
    kinds = d.get("kinds") or {}
    by: dict[str, list] = {}
    for r in fits:
        by.setdefault(r.get("kind"), []).append(r)
    items = []
    for kind, runs in by.items():
        methods = sorted({r.get("method") for r in runs})
        motion = sorted({r.get("motion") for r in runs if r.get("motion")})
        what = {"mean": "mean forces over the steady window, then a polynomial fit across the "
                        "runs (weighted least squares)",
                "fourier": "Fourier coefficients over whole periods, then the Fourier relations",
                "time_domain": "the force model fitted in the time domain to the motion",
                "table": "summary-table values"}
        text = (f"<b>{_esc(_KIND_NAMES.get(kind, kind))}</b> ({len(runs)} "
                f"run{'s' if len(runs) != 1 else ''}): "
                + "; ".join(_esc(what.get(m, m)) for m in methods)
                + (f" ({_esc(', '.join(motion))} motion)" if motion else ""))
        third = (kinds.get(kind) or {}).get("third_harmonic")
        if third:
            text += (f"; 3rd harmonic: <b>{_esc(third.get('decision', third.get('mode', '')))}"
                     "</b>")
        items.append(text)
    opts = d.get("analysis_options") or {}
    if opts:
        items.append("options: " + _esc(", ".join(f"{k} = {v}" for k, v in opts.items())))
    items.append("standard errors: the larger of the per-cycle (or per-block) scatter and the "
                 "HAC (Newey-West) estimate, or HAC when the residuals are white and the "
                 "per-cycle one is not significantly larger (5 % tests); across runs the larger "
                 "of the propagated one and the scatter of the runs; 95 % intervals from the t "
                 "distribution")
    return "<p><b>Method.</b></p>" + _ul(items)


def _equations(kind: str) -> str:
    """The equations of motion of a model kind (SNAME body axes at midship)."""
    head = f"<h3 id='model-equations-{_slug(kind)}'>Equations of motion ({_esc(kind)})</h3>"
    rigid = ("<div class='eq'>m (u&#775; &minus; v r &minus; x<sub>G</sub> r<sup>2</sup>) = X"
             "</div><div class='eq'>m (v&#775; + u r + x<sub>G</sub> r&#775;) = Y</div>"
             "<div class='eq'>I<sub>z</sub> r&#775; + m x<sub>G</sub> (v&#775; + u r) = N</div>")
    if kind == "abkowitz":
        return (head + "<p>Rigid body at midship (3 DOF):</p>" + rigid
                + "<p>X, Y, N: the hydrodynamic forces as a Taylor expansion in u' = (u &minus; "
                  "U<sub>0</sub>)/U, v' = v/U, r' = rL/U and &delta;, each term a derivative "
                  "times its states (Y = &frac12;&rho;L<sup>2</sup>U<sup>2</sup> &Sigma; "
                  "Y<sub>i</sub> &middot; states<sub>i</sub>, N with L<sup>3</sup>), U the "
                  "instantaneous speed; the acceleration derivatives X<sub>u&#775;</sub>, "
                  "Y<sub>v&#775;</sub>, Y<sub>r&#775;</sub>, N<sub>v&#775;</sub>, "
                  "N<sub>r&#775;</sub> join the mass matrix; the constant X'(0) is balanced "
                  "by a constant thrust (docs/models.md).</p>")
    if kind == "mmg":
        return (head + "<p>MMG standard method (Yasukawa &amp; Yoshimura 2015), rigid body "
                "as above with added masses m<sub>x</sub>, m<sub>y</sub>, J<sub>z</sub>; X = "
                "X<sub>H</sub> + X<sub>P</sub> + X<sub>R</sub>, Y = Y<sub>H</sub> + "
                "Y<sub>R</sub>, N = N<sub>H</sub> + N<sub>R</sub>: hull polynomial in v', r' "
                "(MMG prime, &frac12;&rho;LdU<sup>2</sup>), propeller thrust from "
                "K<sub>T</sub>(J) with the wake in manoeuvring, rudder normal force from the "
                "effective inflow angle (docs/models.md).</p>" + rigid)
    if kind == "linear":
        return (head + "<p>Linear model (Son &amp; Nomoto; seed study equations 1&ndash;3): "
                "the rigid body above linearised about U<sub>0</sub>, forces linear in u', v', "
                "r', &delta; and the accelerations.</p>")
    return head


#: The look of each verdict word of pmmkit.simulation.imo.verdict.
_VERDICT_CLASS = {"pass": "pass", "fail": "fail", "pass (extrapolated rudder)": "nv",
                  "exceeds the limit (extrapolated rudder)": "fail", "not assessed": "na"}


def _imo():
    """pmmkit.simulation.imo, imported when a report has IMO results (it loads numpy and the
    models, which a report without them does not need)."""
    from pmmkit.simulation import imo

    return imo


def _verdict(c: Mapping) -> str:
    """The verdict cell of a criterion: the word of pmmkit.simulation.imo.verdict, its reason
    and note; in shallow water or waves the deep-water verdict beside it."""
    m = _imo()
    v = m.criterion_verdict(c)
    out = f"<span class='{_VERDICT_CLASS[v.word]}'>{_esc(v.word)}</span>"
    if v.detail or v.reason:  # the note says the reason with its particulars
        out += f"<br><span class='small'>{_esc(v.detail or v.reason)}</span>"
    if c.get("not_applicable"):
        deep = m.criterion_verdict({k: x for k, x in c.items() if k != "not_applicable"})
        if deep.word != m.NOT_ASSESSED:
            out += (f"<br><span class='small'>(in deep calm water the value would read: "
                    f"{_esc(deep.word)})</span>")
    return out


def _mc_verdict(c: Mapping) -> str:
    """The nominal model's verdict in the Monte Carlo's IMO table (uncertainty.json): the word
    of pmmkit.simulation.imo.verdict the file holds (none in a file written before it)."""
    word = c.get("verdict")
    if word is None:
        return "&ndash;"
    out = f"<span class='{_VERDICT_CLASS.get(word, 'nv')}'>{_esc(word)}</span>"
    if c.get("not_assessed"):
        out += f"<br><span class='small'>{_esc(c['not_assessed'])}</span>"
    return out


def _mc_fractions(c: Mapping) -> str:
    """The fraction of the Monte Carlo samples per verdict word (the words no sample has left
    out); pass and fail fractions of a file written before the ``fractions`` key."""
    fr = c.get("fractions") or {"pass": c.get("pass_fraction"), "fail": c.get("fail_fraction")}
    items = [f"{_esc(w)} {_fmt(f, 3)}" for w, f in fr.items() if f]
    return "<br>".join(items) or "&ndash;"


def _caption(stem: str, cond: str) -> str:
    c = _esc(cond)
    if stem.startswith("fit_") and stem[4:] in _KIND_NAMES:
        k = _KIND_NAMES[stem[4:]]
        return (f"{k.capitalize()}, {c}: run means with 95 % error bars, the polynomial fit of "
                "the design-speed runs and its 95 % band.")
    if stem.startswith("fit_"):
        return (f"Run {_esc(stem[4:])}, {c}: the whole record (grey: discarded ramp-up and "
                "tail) with the harmonic fit on top, the residual on its own axis and the "
                "drive motion above (as analysed, and nominal at the stated phase).")
    if stem.startswith("cycles_"):
        return (f"{_esc(_KIND_NAMES.get(stem[7:], stem[7:])).capitalize()}, {c}: each run's "
                "cycle averaged over its analysed periods (band: &plusmn;1.96 standard "
                "deviations across cycles) with its harmonic fit.")
    if stem.startswith("amplitude_"):
        return (f"{_esc(_KIND_NAMES.get(stem[10:], stem[10:])).capitalize()}, {c}: each run's "
                "first-harmonic coefficients against its amplitude with 95 % intervals, the "
                "weighted fit linear + &frac34; cubic a'<sup>2</sup> through them and its 95 % "
                "band; acceleration terms against the analysis's value.")
    if stem.startswith("yaw_drift"):
        return (f"Yaw with drift, {c}: Y' and N' (yaw-acceleration terms taken out) against r' "
                "over the averaged cycle, per drift angle, with the fitted polynomial at each "
                "run's v'.")
    return _esc(stem.replace("_", " ")) + "."


def build_report(results_dir: str | Path, title: str | None = None,
                 source: str | None = None) -> str:
    """The HTML text of the report of ``results_dir``.

    ``source`` is how the report names the results it was made from (default: the directory
    as given, never a resolved absolute path: a study writes its report in a temporary
    directory that is renamed to the output when everything is written).

    Raises
    ------
    InputError
        If the directory does not exist or holds no pmmkit results.
    """
    root = Path(results_dir).resolve()
    if not root.is_dir():
        raise InputError("results directory not found", file=root)
    res = _Results(root)
    ship = res.ship()
    title = title or res.study.get("title") or (f"pmmkit report: {ship.get('name')}" if ship
                                                 else "pmmkit report")
    rep = _Report(res, title)
    given = str(results_dir) if source is None else str(source)
    rep.source = root.name if given in ("", ".", "./") else given
    for section in SECTIONS:
        try:
            getattr(rep, section)()
        except (TypeError, KeyError, AttributeError, ValueError, IndexError) as exc:
            # a results file edited by hand or written by something else: one error line
            raise InputError(f"cannot write the report section {section!r}: a results file "
                             f"below this directory has unexpected content "
                             f"({type(exc).__name__}: {exc})", file=root) from None
    return rep.html()


def write_report(results_dir: str | Path, out: str | Path | None = None,
                 title: str | None = None, pdf: bool | str | Path = False) -> Path:
    """Write ``report.html`` (default: inside ``results_dir``) atomically; return its path.

    Parameters
    ----------
    results_dir : path
        A directory written by pmmkit.
    out : path, optional
        The HTML file (default ``results_dir/report.html``).
    title : str, optional
        The report's title (default from the ship's name).
    pdf : bool or path
        Also print the report to PDF with a headless Chromium (:mod:`pmmkit.reporting.pdf`):
        True for ``out`` with the suffix .pdf, or the PDF's path. The browser is found before
        anything is written; both files appear, or neither.

    Raises
    ------
    InputError
        ``out`` does not end in .html/.htm, is a directory, or exists and is not a pmmkit
        report (nothing is overwritten that pmmkit did not write); with ``pdf``: no browser,
        or one that fails to print (nothing written either way).
    """
    out = Path(out) if out is not None else Path(results_dir) / "report.html"
    check_report_path(out)
    browser = pdf_path = None
    if pdf:
        # deferred: a report without --pdf needs no subprocess machinery
        from pmmkit.reporting.pdf import check_pdf_path, find_browser

        pdf_path = out.with_suffix(".pdf") if pdf is True else Path(pdf)
        check_pdf_path(pdf_path)
        browser = find_browser()  # before anything is written: no browser, no files
    text = build_report(results_dir, title)
    if pdf_path is None:
        path = write_text_atomic(out, text)
        register_written(path)  # inside a pmmkit output: replaced with it, not kept as the user's
        return path
    from pmmkit.reporting.pdf import print_pdf

    # the HTML is printed from a hidden sibling and renamed only when the PDF is there
    hidden = out.parent / f".{out.stem}.print-{os.getpid()}.html"
    try:
        write_text_atomic(hidden, text)
        print_pdf(hidden, pdf_path, browser)
        os.replace(hidden, out)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(hidden)
    register_written(out)
    register_written(pdf_path)
    return out


def check_report_path(path: Path) -> None:
    """Refuse to write a report over anything but an earlier pmmkit report (the policy of
    ``pmmkit model --out``)."""
    check_replaceable(path, (".html", ".htm"), "the report file",
                      lambda head: (b"<meta name='generator' content='pmmkit" in head
                                    or (head.startswith(b"<!DOCTYPE html>")
                                        and b"<p class='note'>pmmkit " in head)),
                      4096, "exists and is not a pmmkit report; choose another --out "
                      "(nothing was written)")
