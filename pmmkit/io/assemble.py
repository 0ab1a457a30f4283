"""From parsed columns to a :class:`~pmmkit.record.ForceRecord`: mapping, units, cleaning, merging.

Every layout module ends here. The rules (the same for every layout):

Mapping
    A quantity given in ``channels`` with a column must be found (else an error lists the
    columns that exist); every other quantity is looked up with the layout's default names, but
    a default never takes a column already mapped explicitly.
Units
    ``ChannelSpec.unit`` > the file's unit row > a unit in the column name (``Fy [kN]``,
    ``Fy (kN)``) > the layout's default > SI. Angles with no unit anywhere are taken as radians;
    if such a channel exceeds 2 pi in magnitude a warning says it is probably in degrees.
Cleaning, within one segment (one file, or one part of a file between repeated headers)
    Rows with NaN/inf in time or in a used channel are dropped and counted (``nan_rows``).
    Exact duplicate time stamps keep the last row (OpenFOAM writes a time twice when a run is
    stopped and rewritten); they count in ``duplicates_dropped``. A time that goes *backwards*
    is an error naming the line and the two times: a file is never silently re-sorted.
Merging segments (OpenFOAM start-time directories, or restarts appended below a repeated header)
    Segments are taken in start-time order; a later segment wins where times overlap: samples of
    earlier segments at ``t >=`` the later segment's first time are dropped (and counted in
    ``duplicates_dropped``, with a note per segment).
"""

from __future__ import annotations

import difflib
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.io.spec import QUANTITIES, ChannelSpec
from pmmkit.record import CHANNELS, ForceRecord, Provenance
from pmmkit.units import DIMENSIONS, QUANTITY_DIMENSION, parse_unit, unit_factor

__all__ = ["split_name_unit", "name_key", "map_columns", "resolve_unit", "Segment",
           "clean_segment", "merge_segments", "build_record", "convert", "iteration_time"]

_BRACKET_UNIT = re.compile(r"^(.*?)\s*\[([^\[\]]*)\]\s*$")
_PAREN_UNIT = re.compile(r"^(.*?)\s*\(([^()]*)\)\s*$")


def split_name_unit(name: str) -> tuple[str, str | None]:
    """Split ``"Fy [kN]"`` or ``"Fy (kN)"`` into ``("Fy", "kN")``; no unit gives ``(name, None)``.

    A trailing bracket always holds a unit; a trailing parenthesis only when it is one pmmkit
    knows (so names like ``Cl(f)`` stay names).
    """
    m = _BRACKET_UNIT.match(name)
    if m and m.group(1):
        return m.group(1).strip(), m.group(2).strip()
    m = _PAREN_UNIT.match(name)
    if m and m.group(1) and any(parse_unit(m.group(2), d) is not None for d in DIMENSIONS):
        return m.group(1).strip(), m.group(2).strip()
    return name.strip(), None


def name_key(name: str) -> str:
    """Lower-case name without blanks, ``_ . - :`` (``"Force_X"`` -> ``"forcex"``)."""
    return re.sub(r"[\s_.\-:]+", "", name).lower()


def _columns_list(names: list[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:40])
    return shown + (f" ... ({len(names)} columns)" if len(names) > 40 else "")


def map_columns(names: list[str], specs: dict[str, ChannelSpec],
                default: Callable[[str, list[str]], list[int]], *, file: str,
                notes: list[str]) -> dict[str, int]:
    """Quantity -> column index in ``names``.

    Parameters
    ----------
    names : list of str
        Column names of the file.
    specs : dict
        Quantity -> ChannelSpec from the user (see :func:`pmmkit.io.spec.normalise_channels`).
    default : callable
        ``default(quantity, names)`` -> indices of the columns that are the layout's default for
        the quantity, best first.
    file : str
    notes : list of str
        Appended with remarks (ambiguous defaults).

    Raises
    ------
    InputError
        An explicitly mapped column is not in the file (the message lists the columns).
    """
    out: dict[str, int] = {}
    for q in QUANTITIES:
        spec = specs.get(q)
        if spec is None or spec.column is None:
            continue
        col = spec.column
        if col in names:
            out[q] = names.index(col)
            continue
        # Tolerate blanks/quotes/case that spreadsheets change, if the match is unique.
        loose = [i for i, n in enumerate(names)
                 if n.strip().strip('"').lower() == col.strip().strip('"').lower()]
        if len(loose) == 1:
            out[q] = loose[0]
            continue
        near = difflib.get_close_matches(col, names, n=1, cutoff=0.6) or \
            difflib.get_close_matches(col.lower(), [n.lower() for n in names], n=1, cutoff=0.6)
        hint = ""
        if near:
            match = next(n for n in names if n == near[0] or n.lower() == near[0])
            hint = f" (did you mean {match!r}?)"
        raise InputError(f"column {col!r} mapped to {q} is not in the file{hint}; columns in "
                         f"the file: {_columns_list(names)}", file=file, key=q)
    used = set(out.values())
    for q in QUANTITIES:
        if q in out or (specs.get(q) is not None and specs[q].column is not None):
            continue
        cands = [i for i in default(q, names) if i not in used]
        if not cands:
            continue
        out[q] = cands[0]
        used.add(cands[0])
        if len(cands) > 1:
            notes.append(f"{q}: several columns match ({', '.join(repr(names[i]) for i in cands)}"
                         f"); used {names[cands[0]]!r}")
    return out


def resolve_unit(q: str, spec: ChannelSpec | None, unit_row: str | None,
                 header_unit: str | None, layout_unit: str | None) -> tuple[str | None, str]:
    """Unit of a column and where it came from (``"campaign"``, ``"unit row"`` ...)."""
    if spec is not None and spec.unit is not None:
        return spec.unit, "channels"
    if unit_row is not None and unit_row.strip() not in ("",):
        return unit_row, "unit row"
    if header_unit is not None:
        return header_unit, "header"
    if layout_unit is not None:
        return layout_unit, "layout"
    return None, "SI"


_SI_SYMBOL = {"time": "s", "force": "N", "moment": "N m", "length": "m", "angle": "rad",
              "velocity": "m/s", "angular velocity": "rad/s", "rotation rate": "rpm"}


def convert(q: str, values: np.ndarray, unit: str | None, origin: str, *, file: str,
            column: str, notes: list[str]) -> tuple[np.ndarray, str]:
    """Values of quantity ``q`` in SI and the unit string to record as the source unit."""
    dim = QUANTITY_DIMENSION[q]
    if unit is None:
        shown = _SI_SYMBOL[dim]
        if dim == "angle":
            finite = values[np.isfinite(values)]
            if finite.size and np.max(np.abs(finite)) > 2 * np.pi:
                msg = (f"{q} (column {column!r}) has no unit and values up to "
                       f"{np.max(np.abs(finite)):.4g}: read as rad, but it looks like degrees; "
                       f"give the unit (e.g. channels={{'{q}': ChannelSpec(unit='deg')}})")
                notes.append(msg)
                warnings.warn(f"{file}: {msg}", PmmkitWarning, stacklevel=5)
        notes.append(f"{q}: no unit in the file for column {column!r}; assumed {shown}")
        return values, shown
    if q == "time":
        u = parse_unit(unit)
        if u is not None and u.dimension == "dimensionless":
            notes.append(f"time: column {column!r} is a counter (unit {unit!r}), used as the "
                         "time axis as it is")
            return values, unit
    factor = unit_factor(unit, dim, file=file, column=column, quantity=q)
    shown = unit.strip()
    while len(shown) >= 2 and shown[0] + shown[-1] in ("[]", "()"):
        shown = shown[1:-1].strip()
    return (values if factor == 1.0 else values * factor), shown


@dataclass
class Segment:
    """Samples of one file, or of one restart part of a file, in SI.

    Attributes
    ----------
    file : str
    time : ndarray
    channels : dict of str to ndarray
    lines : callable or None
        Returns the 1-based file line of each row (for error messages).
    start : float or None
        Declared start time (an OpenFOAM start-time directory name), if any.
    label : str
        Name used in notes (directory or file).
    """

    file: str
    time: np.ndarray
    channels: dict[str, np.ndarray]
    lines: Callable[[], np.ndarray] | None = None
    start: float | None = None
    label: str = ""
    rows: np.ndarray | None = field(default=None, repr=False)


def _line(seg: Segment, i: int) -> int | None:
    if seg.lines is None:
        return None
    lines = seg.lines()
    r = int(seg.rows[i]) if seg.rows is not None else i
    return int(lines[r]) if 0 <= r < lines.size else None


def _line_finder(seg: Segment):
    """``f(t)`` -> the file line of the sample of one segment nearest to time ``t`` (the lines
    are worked out only when a message asks)."""
    if seg.lines is None:
        return None
    times = seg.time
    # (the times, rows and line source only: not the segment's channels)
    where = Segment(file=seg.file, time=times, channels={}, lines=seg.lines, rows=seg.rows)

    def line_at(t: float) -> int | None:
        i = int(np.clip(np.searchsorted(times, t), 0, times.size - 1))
        if i > 0 and abs(times[i - 1] - t) < abs(times[i] - t):
            i -= 1
        return _line(where, i)
    return line_at


def clean_segment(seg: Segment) -> tuple[Segment, int, int]:
    """Drop NaN rows and exact duplicate times (keep last); error on time going backwards.

    Returns
    -------
    segment, nan_rows, duplicates_dropped
    """
    t = seg.time
    rows = seg.rows  # None: row i of the segment is row i of the file table
    # a sum is finite only if every term is: one reduction per channel finds the usual
    # all-finite case; the row mask is built only when some value is not finite
    total = float(np.add.reduce(t)) + sum(float(np.add.reduce(v)) for v in seg.channels.values())
    if np.isfinite(total):
        ok = None
        nan_rows = 0
    else:
        ok = np.isfinite(t)
        for v in seg.channels.values():
            ok &= np.isfinite(v)
        nan_rows = int(t.size - np.count_nonzero(ok))
    if nan_rows:
        t = t[ok]
        rows = (np.arange(ok.size) if rows is None else rows)[ok]
        chans = {k: v[ok] for k, v in seg.channels.items()}
    else:
        chans = dict(seg.channels)
    work = Segment(seg.file, t, chans, seg.lines, seg.start, seg.label, rows)
    dup = 0
    # strictly increasing times (the usual record): one comparison, no differences formed
    if t.size > 1 and not bool(np.all(t[1:] > t[:-1])):
        d = np.diff(t)
        back = np.flatnonzero(d < 0)
        if back.size:
            i = int(back[0])
            la, lb = _line(work, i), _line(work, i + 1)
            where = f" (line {la} has t = {t[i]:.9g} s)" if la is not None else \
                f" (t = {t[i]:.9g} s)"
            raise InputError(f"time goes backwards: t = {t[i + 1]:.9g} s after "
                             f"t = {t[i]:.9g} s{where}; a file must have increasing time "
                             "(a restart appended to the same file must repeat the header "
                             "row, and OpenFOAM restarts belong in their own start-time "
                             "directory)", file=seg.file, line=lb)
        keep = np.append(d != 0, True)  # last of each run of equal times
        dup = int(t.size - np.count_nonzero(keep))
        if dup:
            rows = (np.arange(keep.size) if rows is None else rows)[keep]
            work = Segment(seg.file, t[keep], {k: v[keep] for k, v in chans.items()}, seg.lines,
                           seg.start, seg.label, rows)
    return work, nan_rows, dup


def merge_segments(segments: list[Segment], notes: list[str]
                   ) -> tuple[np.ndarray, dict[str, np.ndarray], int]:
    """Merge cleaned segments in order: a later segment wins at ``t >=`` its first time.

    Returns
    -------
    time, channels, samples_dropped
    """
    common = set(segments[0].channels)
    for s in segments[1:]:
        common &= set(s.channels)
    # Dropping a motion channel that one restart lacks is a note; dropping every force (or
    # every moment) channel would leave a record that cannot be what the user meant.
    for group, what in ((("X", "Y", "Z"), "force"), (("K", "M", "N"), "moment")):
        having = [s for s in segments if set(s.channels) & set(group)]
        if having and not common & set(group):
            lacking = next(s for s in segments if not set(s.channels) & set(group))
            raise InputError(f"restart segment {lacking.label or lacking.file} has no {what} "
                             f"channels but {having[0].label or having[0].file} has "
                             f"{', '.join(c for c in group if c in having[0].channels)}: "
                             f"merging them would drop every {what} channel (is a {what} file "
                             "missing, or are these two different runs?)", file=lacking.file)
    for s in segments:
        extra = set(s.channels) - common
        if extra:
            notes.append(f"{s.label or s.file}: channel(s) {', '.join(sorted(extra))} dropped "
                         "because another restart segment does not have them")
    times: list[np.ndarray] = []
    values: dict[str, list[np.ndarray]] = {k: [] for k in common}
    dropped = 0
    for k, s in enumerate(segments):
        if s.time.size == 0:
            notes.append(f"restart segment {s.label or s.file} has no samples")
            continue
        t0 = s.time[0]
        # Drop what earlier segments have at or after this segment's first time.
        replaced = 0
        for j in range(len(times)):
            keep = times[j] < t0
            n = int(times[j].size - np.count_nonzero(keep))
            if n:
                replaced += n
                times[j] = times[j][keep]
                for c in common:
                    values[c][j] = values[c][j][keep]
        if replaced:
            dropped += replaced
            notes.append(f"restart segment {s.label or s.file} starts at t = {t0:.9g} s and "
                         f"replaces {replaced} sample(s) of earlier segment(s)")
        times.append(s.time)
        for c in common:
            values[c].append(s.channels[c])
    def cat(parts):  # no copy for the usual single segment
        return parts[0] if len(parts) == 1 else (np.concatenate(parts) if parts else np.zeros(0))

    t = cat(times)
    chans = {c: cat(values[c]) for c in common}
    return t, chans, dropped


def iteration_time(t: np.ndarray, channels: dict[str, np.ndarray]) -> tuple[bool, str]:
    """Whether a time axis looks like a steady solver's iteration count, and why.

    True when every time stamp is a whole number >= 0 with steps of at least 1 and the force
    and moment channels settle: over the last third of the samples each spans at most 20 % of
    its range over the whole record (a steady solution converging; a PMM or other transient
    record keeps oscillating). Returns (verdict, description of the time stamps); the
    description is empty when the stamps are not whole numbers.
    """
    if t.size < 10 or t[0] < 0:
        return False, ""
    whole = bool(np.all(t == np.round(t)))
    if not whole or np.min(np.diff(t)) < 1:
        return False, ""
    steps = np.unique(np.diff(t))
    step = f"step {steps[0]:g}" if steps.size == 1 else f"steps {steps.min():g} .. {steps.max():g}"
    what = f"whole numbers {t[0]:g} .. {t[-1]:g} ({step})"
    chans = [v for k, v in channels.items() if k in ("X", "Y", "N", "Z", "K", "M")]
    if not chans:
        return False, what
    tail = slice(t.size - max(t.size // 3, 3), t.size)
    block = np.column_stack(chans)
    fin = np.all(np.isfinite(block), axis=1)
    if not fin.all():
        return False, what
    span = np.ptp(block, axis=0)
    late = np.ptp(block[tail], axis=0)
    settled = bool(np.all(late <= 0.2 * span))
    return settled, what


def build_record(segments: list[Segment], *, file: str, layout: str, columns: dict[str, str],
                 source_units: dict[str, str], notes: list[str], frame: str,
                 moment_point, segment_starts: list[float] | None = None,
                 time_unit: str = "s") -> ForceRecord:
    """Clean, merge and wrap segments into a ForceRecord with its provenance.

    ``time_unit`` is ``"s"``, ``"iteration"`` (a steady solver's iteration count, stated by
    the caller) or ``"detect"``: iterations when :func:`iteration_time` says so, with a note
    either way when the time stamps are whole numbers.
    """
    nan_rows = dup = 0
    cleaned = []
    for s in segments:
        c, n, d = clean_segment(s)
        nan_rows += n
        dup += d
        cleaned.append(c)
        if d:
            notes.append(f"{s.label or s.file}: {d} row(s) with a repeated time stamp dropped "
                         "(the last row of each time kept)")
    if nan_rows:
        notes.append(f"{nan_rows} row(s) with a missing or non-finite value dropped")
    t, chans, merged_drop = merge_segments(cleaned, notes)
    if t.size == 0:
        raise InputError("no data rows with finite values", file=file)
    if time_unit == "detect":
        steady, what = iteration_time(t, chans)
        time_unit = "iteration" if steady else "s"
        if steady:
            notes.append(f"time stamps are {what} and the forces settle: read as the iteration "
                         "count of a steady solver, not seconds (t_start/t_end, the analysis "
                         "window and its blocks are in iterations; PMM runs need a transient "
                         "record); give the time unit in channels to override")
        elif what:
            notes.append(f"time stamps are {what}: read as seconds (the forces do not settle "
                         "as a steady solver's would); if they are iterations, give "
                         "channels={'time': ChannelSpec(unit='iteration')}")
    starts = segment_starts if segment_starts is not None else [
        float(s.start if s.start is not None else (s.time[0] if s.time.size else np.nan))
        for s in cleaned]
    prov = Provenance(file=file, layout=layout,
                      columns={k: v for k, v in columns.items()},
                      source_units={k: v for k, v in source_units.items()},
                      segments=tuple(float(x) for x in starts),
                      duplicates_dropped=dup + merged_drop, nan_rows=nan_rows,
                      notes=tuple(dict.fromkeys(notes)), time_unit=time_unit,
                      line_at=_line_finder(cleaned[0]) if len(cleaned) == 1 else None)
    mp = tuple(float(x) for x in moment_point)
    return ForceRecord(time=t, channels={k: chans[k] for k in CHANNELS if k in chans},
                       frame=frame, moment_point=mp, provenance=prov)
