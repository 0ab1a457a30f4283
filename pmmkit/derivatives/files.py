"""Derivative tables as files: CSV, JSON, Markdown and LaTeX.

The CSV has exactly the columns of :data:`DERIVATIVE_COLUMNS`, one row per (name, source):
``name`` canonical, ``value`` in the SNAME L^2 prime system, ``std_error``, 95 % confidence
interval ``ci_low``/``ci_high``, ``source`` the test kind, ``runs`` the run labels used (joined
by ``;``), ``condition`` the campaign's condition name.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pandas is imported where a frame is made or read by it: a table-based
    import pandas as pd  # command reads pmmkit's plain tables without it (files.plain_csv)

from pmmkit import __version__
from pmmkit._json import json_ready, read_json_object
from pmmkit.conventions import parse_name
from pmmkit.derivatives.budget import budget_markdown, statistical_only_markdown
from pmmkit.derivatives.results import DERIVATIVE_COLUMNS
from pmmkit.derivatives.speed_scaling import speed_text
from pmmkit.errors import InputError
from pmmkit.limits import read_input_text

__all__ = ["DERIVATIVE_COLUMNS", "UNITS_SYSTEM", "check_derivative_frame", "to_csv",
           "to_markdown", "runs_markdown", "kinds_markdown", "total_speed_markdown", "to_latex",
           "latex_name", "to_json", "json_ready", "total_speed_rows", "total_speed_info",
           "write_derivative_tables",
           "read_derivatives_csv", "read_derivative_records", "read_derivatives_json"]

UNITS_SYSTEM = "SNAME L^2 prime (forces / 0.5 rho L^2 U^2, moments / 0.5 rho L^3 U^2)"


def check_derivative_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """Columns in order, ``runs`` as text; raises if a column is missing."""
    missing = [c for c in DERIVATIVE_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"derivative table lacks column(s) {', '.join(missing)}; expected "
                         + ",".join(DERIVATIVE_COLUMNS))
    out = frame.loc[:, list(DERIVATIVE_COLUMNS)].copy()
    out["runs"] = [";".join(r) if isinstance(r, (list, tuple)) else str(r) for r in out["runs"]]
    return out.reset_index(drop=True)


def to_csv(frame: pd.DataFrame) -> str:
    """The derivative table as CSV text (full float precision)."""
    return check_derivative_frame(frame).to_csv(index=False, float_format="%.10g",
                                                lineterminator="\n")


def _sig(x: float, digits: int = 4) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.{digits}g}"


def to_markdown(frame: pd.DataFrame, title: str | None = None) -> str:
    """A Markdown table (values to 4 significant digits)."""
    f = check_derivative_frame(frame)
    lines = [f"## {title}", ""] if title else []
    lines += ["| name | value | std. error | 95 % CI | source | runs |",
              "|---|---:|---:|---|---|---|"]
    for r in f.itertuples(index=False):
        lines.append(f"| {r.name} | {_sig(r.value)} | {_sig(r.std_error, 2)} | "
                     f"[{_sig(r.ci_low)}, {_sig(r.ci_high)}] | {r.source} | {r.runs} |")
    lines += ["", f"Values in the {UNITS_SYSTEM} system."]
    return "\n".join(lines) + "\n"


_KIND_TITLES = {"static_drift": "Static drift", "static_rudder": "Static rudder",
                "circular_motion": "Circular motion", "pure_sway": "Pure sway",
                "pure_yaw": "Pure yaw", "yaw_drift": "Yaw with drift",
                "steady_regression": "Steady-state regression"}


def runs_markdown(runs) -> str:
    """Markdown tables of the run-level results, one table per test kind.

    Static runs: the prime states v' = v/U, r' = rL/U, delta (deg) and the mean X', Y', N'.
    PMM runs: the reduced frequency w' = wL/U, the prime amplitude (va' = va/U for pure sway,
    ra' = ra L/U for the yaw tests), the mean v',
    the method and every run-level coefficient with its standard error in parentheses, so a
    frequency or amplitude dependence shows run by run.

    Parameters
    ----------
    runs : iterable of RunResult
    """
    by_kind: dict[str, list] = {}
    for r in runs:
        by_kind.setdefault(r.kind, []).append(r)
    lines: list[str] = []
    for kind in _KIND_TITLES:
        group = by_kind.get(kind)
        if not group:
            continue
        periodic = group[0].omega is not None
        names: list[tuple[str, str]] = []  # (channel, coefficient), in first-seen order
        for r in group:
            for ch, est in r.coefficients.items():
                for n in est.names:
                    if (ch, n) not in names:
                        names.append((ch, n))
        shown = [ch + "'" if n == "mean" else n for ch, n in names]
        if periodic:
            head = ["run", "w'", "va'" if kind == "pure_sway" else "ra'", "v'", "method"] + shown
        else:
            head = ["run", "v'", "r'", "delta (deg)"] + shown
        lines += [f"### {_KIND_TITLES[kind]}", "", "| " + " | ".join(head) + " |",
                  "|---|" + "---:|" * (len(head) - 1)]
        for r in group:
            st = r.states
            if periodic:
                amp = st.get("va", st.get("ra"))
                cells = [r.label, _sig(r.omega_prime), _sig(amp), _sig(st.get("v")), r.method]
            else:
                d = st.get("d")
                cells = [r.label, _sig(st.get("v")), _sig(st.get("r")),
                         _sig(None if d is None else math.degrees(d))]
            for ch, n in names:
                est = r.coefficients.get(ch)
                if est is None or n not in est.names:
                    cells.append("-")
                else:
                    cells.append(f"{_sig(est.value(n))} ({_sig(est.error(n), 2)})")
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    if not lines:
        return ""
    return "\n".join(["## Runs", "", "Run-level results (prime; standard errors in "
                       "parentheses).", ""] + lines)


def kinds_markdown(kinds: Mapping) -> str:
    """Markdown of what the analysis of each test kind decided: the 3rd-harmonic decision of
    the PMM kinds with its test numbers, and the derivatives' notes (e.g. a CI that spans zero).

    Parameters
    ----------
    kinds : mapping
        Test kind -> ``{"third_harmonic": {...}, "notes": {name: [note, ...]}}``
        (:meth:`pmmkit.derivatives.analysis.CampaignResults.kind_info`).
    """
    lines: list[str] = []
    for kind, info in kinds.items():
        th = info.get("third_harmonic")
        notes = info.get("notes") or {}
        if not th and not notes:
            continue
        lines += [f"### {_KIND_TITLES.get(kind, kind)}", ""]
        if th:
            lines.append(f"3rd harmonic: third_harmonic = {th['mode']!r}, applied: "
                         f"{th['decision']!r}{' (tested)' if th.get('tested') else ''}. "
                         f"{th['reason'][:1].upper()}{th['reason'][1:]}.")
            chans = {ch: c for ch, c in (th.get("channels") or {}).items() if "t" in c}
            if chans:
                lines += ["", "| channel | cubic | from the 3rd harmonic | from the first "
                          "harmonic's change with amplitude | t | p | consistent |",
                          "|---|---|---:|---:|---:|---:|---|"]
                for ch, c in chans.items():
                    f3, f1 = c.get("from_3rd_harmonic") or {}, c.get("from_first_harmonic") or {}
                    lines.append(f"| {ch} | {c['term']} | {_sig(f3.get('value'))} "
                                 f"({_sig(f3.get('std_error'), 2)}) | {_sig(f1.get('value'))} "
                                 f"({_sig(f1.get('std_error'), 2)}) | {_sig(c['t'], 3)} | "
                                 f"{_sig(c['p_value'], 2)} | "
                                 f"{'yes' if c['consistent'] else 'no'} |")
            lines.append("")
        for name, ns in notes.items():
            for n in ns:
                if th and n in (th["reason"], f"from the first harmonic alone: {th['reason']}"):
                    continue  # said above
                lines.append(f"- {name}: {n}")
        lines.append("")
    if not lines:
        return ""
    return "\n".join(["## Decisions and notes", ""] + lines)


def total_speed_markdown(tables: Mapping) -> str:
    """Markdown of the PMM derivatives in the total-speed normalisation of the models.

    Parameters
    ----------
    tables : mapping
        PMM kind -> DerivativeTable (``CampaignResults.total_speed``,
        :func:`pmmkit.derivatives.total_speed.total_speed_tables`).
    """
    if not tables:
        return ""
    lines = ["## PMM derivatives in the total-speed normalisation", "",
             "As a manoeuvring model normalises (MMG, Abkowitz): by the instantaneous total "
             "speed V = sqrt(u^2 + v^2) of O instead of the carriage speed U "
             "(docs/analysis.md). derivatives.csv holds the carriage values; these are "
             "`total_speed_derivatives` in derivatives.json.", ""]
    listed = []
    for kind, tab in tables.items():
        title = _KIND_TITLES.get(kind, kind)
        text = speed_text(tab.info)
        th = tab.info.get("third_harmonic")
        if tab.info.get("differs") and th:
            text += f"; 3rd harmonic applied: {th['decision']!r}"
            refused = [r.name for r in tab.refused]
            if refused:
                text += f"; not identified: {', '.join(dict.fromkeys(refused))}"
        lines.append(f"- {title}: {text}.")
        if tab.info.get("differs"):
            listed.append(tab)
    if listed:
        lines += ["", "| name | value | std. error | 95 % CI | source |",
                  "|---|---:|---:|---|---|"]
        for tab in listed:
            for d in tab.derivatives:
                lo, hi = d.conf_int()
                lines.append(f"| {d.name} | {_sig(d.value)} | {_sig(d.std_error, 2)} | "
                             f"[{_sig(lo)}, {_sig(hi)}] | {d.source} |")
    return "\n".join(lines) + "\n"


def total_speed_rows(tables: dict, condition: str = "") -> list[dict]:
    """The ``total_speed_derivatives`` rows of derivatives.json: the total-speed derivatives of
    the kinds whose runs have V differing from U (the others equal the carriage ones).

    Returns
    -------
    list of dict
        ``name, value, std_error, ci_low, ci_high, source, runs, notes`` (as the
        ``derivatives`` rows; SNAME L^2 prime).
    """
    rows = []
    for kind, tab in tables.items():
        if not tab.info.get("differs"):
            continue
        for d in tab.derivatives:
            lo, hi = d.conf_int()
            rows.append({"name": d.name, "value": d.value, "std_error": d.std_error,
                         "ci_low": lo, "ci_high": hi, "source": d.source,
                         "runs": list(d.runs), "notes": list(dict.fromkeys(d.notes))})
    return json_ready(rows)


def total_speed_info(tables: dict) -> dict:
    """Per PMM kind: whether its total-speed derivatives are listed and why, V/U during the
    runs, the 3rd-harmonic decision on the total-speed estimates and the refused terms."""
    out = {}
    for kind, tab in tables.items():
        info = tab.info
        out[kind] = {"listed": bool(info.get("differs")), "speed_ratio": info.get("speed_ratio"),
                     "text": speed_text(info), "third_harmonic": info.get("third_harmonic"),
                     "refused": [r.to_dict() for r in tab.refused]}
    return json_ready(out)


def latex_name(name: str) -> str:
    """LaTeX symbol of a derivative, e.g. ``Yvdot`` -> ``$Y'_{\\dot{v}}$``, ``X0`` -> ``$X'_{0}$``.
    """
    term = parse_name(name)
    subs = "".join(r"\dot{" + s[:-3] + "}" if s.endswith("dot") else
                   (r"\delta" + " " if s == "d" else s) for s in term.states)
    if term.constant:
        subs = "0" + subs
    return f"${term.force}'_{{{subs.strip()}}}$"


def to_latex(frame: pd.DataFrame, caption: str | None = None) -> str:
    """A LaTeX ``table`` with a ``tabular`` of the derivatives (booktabs rules)."""
    f = check_derivative_frame(frame)
    rows = []
    for r in f.itertuples(index=False):
        src = r.source.replace("_", r"\_")
        rows.append(f"{latex_name(r.name)} & {_sig(r.value)} & {_sig(r.std_error, 2)} & "
                    f"[{_sig(r.ci_low)}, {_sig(r.ci_high)}] & {src} \\\\")
    cap = (caption or "Hydrodynamic derivatives").replace("_", r"\_")
    return "\n".join([
        r"\begin{table}[htbp]", r"\centering",
        rf"\caption{{{cap} ({UNITS_SYSTEM.split(' (')[0]})}}",
        r"\begin{tabular}{lrrll}", r"\toprule",
        r"Derivative & Value & Std.\ error & 95\,\% CI & Source \\", r"\midrule",
        *rows, r"\bottomrule", r"\end{tabular}", r"\end{table}", ""])


def to_json(frame: pd.DataFrame, meta: Mapping | None = None) -> str:
    """JSON document: ``pmmkit_version``, ``units_system``, ``derivatives`` and ``meta`` keys.

    ``meta`` typically holds ``ship``, ``condition`` and per-run fit details ``runs``.
    Non-finite numbers become ``null``.
    """
    f = check_derivative_frame(frame)
    records = f.to_dict(orient="records")
    for rec in records:
        rec["runs"] = [s for s in rec["runs"].split(";") if s]
    doc = {"pmmkit_version": __version__, "units_system": UNITS_SYSTEM, **(meta or {}),
           "derivatives": records}
    return json.dumps(json_ready(doc), indent=2, allow_nan=False) + "\n"


def write_derivative_tables(directory: str | Path, frame: pd.DataFrame,
                            meta: Mapping | None = None, title: str | None = None,
                            runs=(), kinds: Mapping | None = None,
                            total_speed: Mapping | None = None,
                            covariance=None, budget: Mapping | None = None,
                            combined=None) -> list[Path]:
    """Write derivatives.csv, .json, .md and .tex into ``directory`` (which must exist).

    ``covariance`` (a :class:`pmmkit.derivatives.covariance.JointCovariance`) is written as
    ``covariance.csv`` in long format (name_i, source_i, name_j, source_j, cov): the
    statistical (type A) covariance. ``budget`` (``uncertainty_budget`` of derivatives.json,
    :meth:`pmmkit.derivatives.budget.UncertaintyBudget.to_dict`) adds the section "Uncertainty
    budget" to the Markdown file (without one it says the intervals are statistical only) and
    ``combined`` (type A + type B) is written as ``covariance_combined.csv``.

    ``runs`` (RunResult objects) add the run-level tables of :func:`runs_markdown` to the
    Markdown file, ``kinds`` (per-kind decisions and notes) the section of
    :func:`kinds_markdown`, ``total_speed`` (PMM kind -> DerivativeTable) that of
    :func:`total_speed_markdown`. Use inside :func:`pmmkit.outputs.atomic_directory` so that
    a failure writes nothing.
    """
    d = Path(directory)
    md = to_markdown(frame, title)
    decided = kinds_markdown(kinds or {})
    if decided:
        md += "\n" + decided
    ts = total_speed_markdown(total_speed or {})
    if ts:
        md += "\n" + ts
    md += "\n" + (budget_markdown(budget) if budget else statistical_only_markdown())
    per_run = runs_markdown(runs)
    if per_run:
        md += "\n" + per_run
    files = {"derivatives.csv": to_csv(frame), "derivatives.json": to_json(frame, meta),
             "derivatives.md": md, "derivatives.tex": to_latex(frame, title)}
    if covariance is not None:
        files["covariance.csv"] = covariance.to_frame().to_csv(index=False,
                                                               float_format="%.10g")
    if combined is not None:
        files["covariance_combined.csv"] = combined.to_frame().to_csv(index=False,
                                                                      float_format="%.10g")
    paths = []
    for name, text in files.items():
        p = d / name
        p.write_text(text, encoding="utf-8")
        paths.append(p)
    return paths


def read_derivatives_json(path: str | Path) -> dict:
    """Read a derivatives.json written by ``pmmkit analyze`` (a bounded regular file, one JSON
    object: :func:`pmmkit._json.read_json_object`).

    Raises
    ------
    InputError
        Unreadable file, invalid JSON, not an object, naming the file.
    """
    return read_json_object(path, "derivatives JSON file")


def read_derivatives_csv(path: str | Path) -> pd.DataFrame:
    """Read a derivatives.csv written by pmmkit (or by hand in the same columns).

    Only ``name`` and ``value`` are required. Names are canonicalised (``Xrv`` -> ``Xvr``);
    values must be finite numbers.

    Raises
    ------
    InputError
        Unreadable file, missing columns, unknown names, non-numeric values, naming the file,
        line and column.
    """
    path = Path(path)
    return _checked_frame(read_input_text(path, "derivative table"), path)


def _checked_frame(text: str, path: Path) -> pd.DataFrame:
    """:func:`read_derivatives_csv` of the file's text."""
    import pandas as pd

    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError,
            ValueError) as exc:
        raise InputError(f"cannot parse the derivative table: {exc}", file=path) from None
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = [c for c in ("name", "value") if c not in frame.columns]
    if missing:
        raise InputError(f"missing column(s) {', '.join(missing)} (expected "
                         f"{','.join(DERIVATIVE_COLUMNS)}); found " + ", ".join(frame.columns),
                         file=path, line=1)
    if frame.empty:
        raise InputError("the derivative table has no rows", file=path)
    names = []
    for i, raw in enumerate(frame["name"]):
        try:
            names.append(parse_name(raw.strip()).name)
        except InputError as exc:
            raise InputError(exc.reason, file=path, line=i + 2, column="name") from None
    frame["name"] = names
    for col in _NUMERIC:
        if col not in frame.columns:
            continue
        text = frame[col].str.strip()
        num = pd.to_numeric(text.replace({"": "nan"}), errors="coerce")
        bad = np.flatnonzero(num.isna().to_numpy() & ~text.str.lower().isin(["", "nan"]).to_numpy())
        if col == "value":
            bad = np.flatnonzero(~np.isfinite(num.to_numpy()))
        if bad.size:
            i = int(bad[0])
            finite = "finite " if col == "value" else ""
            raise InputError(f"{frame[col].iloc[i]!r} is not a {finite}number "
                             f"({frame['name'].iloc[i]})", file=path, line=i + 2, column=col)
        frame[col] = num
    return frame


_NUMERIC = ("value", "std_error", "ci_low", "ci_high")
#: A plain decimal number (what pmmkit writes): parsed by float() to the same double as by
#: pandas (checked on 2.4 million numbers in tests/test_derivative_records.py)
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def plain_csv(text: str) -> tuple[list[str], list[list[str]]] | None:
    """The header (stripped) and rows of a comma-separated table in which every reading
    agrees: no carriage return, quotes only as a CSV writer puts them (the text is what
    ``csv.writer`` writes of its rows: a field quoted because it holds a comma, a quote or a
    line end), no blank line, every row as long as the header, header names present and
    distinct, at least one row. None for any other table (read it with pandas, whose rules
    and messages then apply).

    The tables pmmkit writes (derivatives.csv, covariance.csv) are such tables: read this
    way they need no pandas (its import is ~0.15 s of a table-based ``pmmkit simulate``).
    """
    if "\r" in text:
        return None
    if '"' in text:
        try:
            rows = list(csv.reader(io.StringIO(text), strict=True))
        except csv.Error:
            return None
        again = io.StringIO()
        csv.writer(again, lineterminator="\n").writerows(rows)
        if again.getvalue() != (text if text.endswith("\n") else text + "\n"):
            return None  # quoted otherwise than a writer quotes: pandas' reading decides
    else:
        lines = text.split("\n")
        if lines and lines[-1] == "":
            lines.pop()
        rows = [line.split(",") for line in lines]
    if len(rows) < 2:
        return None
    header = [h.strip() for h in rows[0]]
    if "" in header or len(set(header)) != len(header):
        return None
    n = len(header)
    if any(len(cells) != n or not "".join(cells).strip() for cells in rows[1:]):
        return None
    return header, rows[1:]


def _number(cell: str) -> float | None:
    """A cell of a numeric column as :func:`_checked_frame` reads it: NaN for '' or 'nan'
    (any case), the number for a plain decimal, None for anything else."""
    cell = cell.strip()
    if cell == "" or cell.lower() == "nan":
        return math.nan
    return float(cell) if _DECIMAL.fullmatch(cell) else None


def read_derivative_records(path: str | Path) -> list[dict]:
    """The rows of :func:`read_derivatives_csv` as dicts (column -> value), in file order.

    A plain table (:func:`plain_csv`) whose every name and number reads is taken without
    pandas; any other table, and every error, goes through :func:`read_derivatives_csv`, so
    the rows and the messages are the same either way.
    """
    path = Path(path)
    text = read_input_text(path, "derivative table")
    records = _plain_records(text)
    return records if records is not None else _checked_frame(text, path).to_dict("records")


def _plain_records(text: str) -> list[dict] | None:
    table = plain_csv(text)
    if table is None or "name" not in table[0] or "value" not in table[0]:
        return None
    header, rows = table
    numeric = [(j, c) for j, c in enumerate(header) if c in _NUMERIC]
    i_name = header.index("name")
    out = []
    for cells in rows:
        rec = dict(zip(header, cells))
        try:
            rec["name"] = parse_name(cells[i_name].strip()).name
        except InputError:
            return None
        for j, c in numeric:
            v = _number(cells[j])
            if v is None or (c == "value" and not math.isfinite(v)):
                return None
            rec[c] = v
        out.append(rec)
    return out
