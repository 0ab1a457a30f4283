"""Delimited text tables: comma, semicolon, tab or whitespace, with an optional unit row.

Layout ``delimited``::

    # any comment line, anywhere
    time, Fx, Fy, Mz, psi           <- header (quoted names may hold blanks, colons, delimiters)
    s, kN, kN, kN m, deg            <- optional unit row ("[s]", "(s)" also fine)
    0.00, 1.5, -0.2, 0.03, 0.0
    ...

Units may instead sit in the names (``Fy [kN]``, ``Fy (kN)``). With ``decimal=","`` the numbers use
a decimal comma (the delimiter is then usually ``;``). The delimiter is sniffed from the header and
the first rows unless given. Default columns when ``channels`` does not say otherwise: time from
``time``/``t``/``Time``/``Physical Time``/``Flow Time``; X from ``Fx``/``FX``/``X``/``Force X``, Y
from ``Fy``/``Y``, Z from ``Fz``/``Z``, K from ``Mx``/``K``, M from ``My``/``M``, N from
``Mz``/``N``; motion channels ``x y psi u v r delta rpm`` by exact name. One-letter names are
case-sensitive (``X`` is the surge force, ``x`` the position; ``t`` is time, ``T`` is not).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from pmmkit.errors import InputError
from pmmkit.io.assemble import (Segment, build_record, convert, map_columns, name_key,
                                resolve_unit, split_name_unit)
from pmmkit.io.spec import ChannelSpec
from pmmkit.io.text import TextTable
from pmmkit.record import ForceRecord, MOTION_CHANNELS
from pmmkit.units import parse_unit

__all__ = ["LAYOUT", "load", "default_columns", "load_table"]

LAYOUT = "delimited"

TIME_NAMES = {"time", "physical time", "flow time", "simulation time", "solution time", "times",
              "time s"}
# quantity -> name keys (see assemble.name_key) that map to it by default
FORCE_KEYS = {
    "X": {"fx", "forcex", "xforce", "ftx"},
    "Y": {"fy", "forcey", "yforce", "fty"},
    "Z": {"fz", "forcez", "zforce", "ftz"},
    "K": {"mx", "momentx", "xmoment"},
    "M": {"my", "momenty", "ymoment"},
    "N": {"mz", "momentz", "zmoment"},
}


def default_columns(q: str, names: list[str]) -> list[int]:
    """Indices of the columns that are the ``delimited`` default for quantity ``q``."""
    bases = [split_name_unit(n)[0] for n in names]
    if q == "time":
        return [i for i, b in enumerate(bases)
                if " ".join(b.lower().split()) in TIME_NAMES or b == "t"]
    if q in FORCE_KEYS:
        return [i for i, b in enumerate(bases) if b == q or name_key(b) in FORCE_KEYS[q]]
    if q in MOTION_CHANNELS:
        return [i for i, b in enumerate(bases) if b == q]
    return []


def check_force_kind(force_kind: str, layout: str, file: str) -> None:
    """Layouts without a pressure/viscous split accept only ``force_kind="total"``."""
    if force_kind != "total":
        raise InputError(f"force_kind={force_kind!r} needs a file that splits the forces into "
                         f"pressure and viscous parts; layout {layout!r} has one force per "
                         "column (use force_kind='total' or map the columns you want)",
                         file=file)


def load_table(table: TextTable, *, specs: dict[str, ChannelSpec], layout: str,
               default: Callable[[str, list[str]], list[int]],
               split: Callable[[str], tuple[str, str | None]] = split_name_unit,
               layout_units: dict[str, str] | None = None, frame: str = "body",
               moment_point=(0.0, 0.0, 0.0), notes: list[str] | None = None,
               extra_columns=(), derive=None) -> ForceRecord:
    """Map, parse, convert and assemble a :class:`TextTable` (shared by the CSV-like layouts).

    ``extra_columns`` are parsed besides the mapped ones (when in the file) and
    ``derive(si, raw, columns, notes)`` may then change the SI channels in place, before the
    rows are cleaned (e.g. a moment moved to another point with columns of the same rows)."""
    file = table.file
    notes = list(table.notes) + list(notes or [])
    idx = map_columns(table.names, specs, default, file=file, notes=notes)
    if "time" not in idx:
        raise InputError("no time column found; columns in the file: "
                         + ", ".join(repr(n) for n in table.names)
                         + "; map one with channels={'time': '<column>'}", file=file)
    if len(idx) == 1:
        raise InputError("no force, moment or motion column found; columns in the file: "
                         + ", ".join(repr(n) for n in table.names)
                         + "; map them with channels={'X': '<column>', ...}", file=file)
    for q, i in idx.items():
        cols = table.duplicates.get(table.names[i])
        if cols:
            raise InputError(f"the header names column {table.names[i]!r} {len(cols)} times "
                             f"(columns {', '.join(map(str, cols))}), so {q} is ambiguous: "
                             "rename the columns in the file, or map the later one by the "
                             f"name pmmkit gives it ({table.names[i] + '.1'!r})", file=file,
                             line=table.header_line, key=q)
    wanted = [table.names[i] for i in idx.values()]
    wanted += [c for c in extra_columns if c in table.names and c not in wanted]
    raw = table.parse(wanted)
    columns, units, si = {}, {}, {}
    for q, i in idx.items():
        name = table.names[i]
        _, header_unit = split(name)
        unit_row = table.units[i] if table.units is not None else None
        unit, origin = resolve_unit(q, specs.get(q), unit_row, header_unit,
                                    (layout_units or {}).get(q))
        si[q], units[q] = convert(q, raw[name], unit, origin, file=file, column=name,
                                  notes=notes)
        columns[q] = name
    if derive is not None:
        derive(si, raw, columns, notes)
    n = si["time"].size
    bounds = [0] + list(table.segment_rows) + [n]
    segments = []
    # (a text file's lines without its text; a sheet's row lines as it gives them)
    later = getattr(table, "lines_later", None)
    lines = later() if later is not None and len(bounds) == 2 else table.row_lines
    for k in range(len(bounds) - 1):
        a, b = bounds[k], bounds[k + 1]
        label = Path(file).name if len(bounds) == 2 else \
            f"{Path(file).name} (part {k + 1}, from line {int(table.row_lines()[a])})"
        segments.append(Segment(file=file, time=si["time"][a:b],
                                channels={q: v[a:b] for q, v in si.items() if q != "time"},
                                lines=lines, label=label,
                                rows=None if a == 0 else np.arange(a, b)))
    tu = parse_unit(units["time"]) if units.get("time") else None
    return build_record(segments, file=file, layout=layout, columns=columns,
                        source_units=units, notes=notes, frame=frame,
                        moment_point=moment_point,
                        time_unit="iteration" if tu is not None and tu.dimension == "dimensionless"
                        else "s")


def load(path: str | Path, *, specs: dict[str, ChannelSpec], delimiter: str | None = None,
         decimal: str = ".", frame: str = "body", moment_point=(0.0, 0.0, 0.0),
         force_kind: str = "total", buf: bytes | None = None,
         table: TextTable | None = None, layout: str = LAYOUT, default=None,
         split=None, default_delimiter: str | None = None, extra_columns=(),
         derive=None) -> ForceRecord:
    """Load a text-table layout (delimited, STAR-CCM+, DualSPHysics); values in SI.

    ``layout``, ``default`` (default column finder), ``split`` (header splitter) and
    ``default_delimiter`` come from the layout's module (see :func:`pmmkit.io.load_record`);
    without them the file is read as the ``delimited`` layout of this module's docstring.
    """
    check_force_kind(force_kind, layout, str(path))
    if table is None:
        table = TextTable.from_file(path, delimiter=delimiter or default_delimiter,
                                    decimal=decimal, buf=buf)
    kw = {} if split is None else {"split": split}
    return load_table(table, specs=specs, layout=layout, default=default or default_columns,
                      frame=frame, moment_point=moment_point, extra_columns=extra_columns,
                      derive=derive, **kw)
