"""Workbooks: force records and summary tables in the sheets of .xlsx, .xls or .ods files, and
result tables written as one .xlsx.

Towing tanks deliver results as workbooks: a SIMMAN captive campaign arrives as one .xls with a
sheet per test kind, each laid out as ::

    A1:H1   KVLCC2 captive tests, pure sway        <- title rows (a merged cell or two)
    A2      values = prime                         <- a title cell may state a table setting
    A3..    kind | U   | omega | amplitude | X ... <- header row
    A4..         | m/s | rad/s | m         | N   <- optional unit row
    A5..    numbers (and the text of kind and label columns)

A sheet is read the way :class:`pmmkit.io.text.TextTable` reads a text file. Blank rows, and
rows whose first filled cell starts with ``#``, are skipped anywhere. Above the header, a row
with one filled cell (a merged cell counts once) or with merged cells only is a title row (the
text readers' comment lines). The header is the first other row; the next row is the unit row
when none of its cells is a number; the rows after it are data. The table spans the header's
filled cells; cells outside it are not read (noted). A merged range reads as its value in every
cell it covers (xlsx, xls; calamine reports no merges of .ods sheets, whose merged cells read in
their first cell only). Numbers are the cells' numbers; a text cell that holds a number
(``"1.5"``, or ``"1,5"`` with ``decimal=","``) is read as one; an empty cell or a missing-value
word (``NA``, ``nan`` ...) is NaN. Any other cell in a numeric column is an error naming the file,
the sheet and the cell: ``runs.xlsx, sheet 'Static drift', cell C14: 'abc' is not a number``.

Reading uses python-calamine (the Rust calamine library: .xlsx/.xlsm, .xlsb, .xls, .ods; the
reader of ``pandas.read_excel(engine="calamine")``), called directly: measured in
benchmarks/bench_excel.py, it is about 1.5 times faster than pandas over it and 5 times faster
than openpyxl. An open workbook is kept (a few, by path, size and modification time) so that a
campaign reading many sheets of one file opens it once.

Writing (:func:`write_workbook`, :func:`csv_sheet`) uses XlsxWriter: one sheet per table, a bold
header row, a unit row where the table has units, numbers as numbers. The sheets are made from
the csv files a command writes, so a workbook holds exactly the numbers of its csv files.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
import re
import stat
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pmmkit.errors import InputError
from pmmkit.io.text import unique_names
from pmmkit.limits import read_input_bytes

__all__ = ["WORKBOOK_SUFFIXES", "is_workbook", "sheet_names", "SheetTable", "sheet_meta",
           "Sheet", "csv_sheet", "write_workbook", "write_csv_workbook", "column_letter"]

#: file suffix -> what the file is (for messages)
WORKBOOK_SUFFIXES = {".xlsx": "Excel workbook (.xlsx)", ".xlsm": "Excel workbook (.xlsm)",
                     ".xlsb": "Excel binary workbook (.xlsb)",
                     ".xls": "Excel 97-2003 workbook (.xls)",
                     ".ods": "OpenDocument spreadsheet (.ods)"}
_ZIP = b"PK\x03\x04"
_OLE2 = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"  # .xls (and other Office 97-2003 files)
# the missing-value words of the text readers (pmmkit.io.text.NULL_VALUES)
_NULLS = {"", "nan", "NaN", "NAN", "-nan", "-NaN", "NA", "N/A", "n/a", "null", "NULL", "None"}
_DECIMAL_COMMA = re.compile(r"^[-+]?\d*,\d+(?:[eE][-+]?\d+)?$")
# a formula's error value as calamine returns it (a string)
_EXCEL_ERROR = re.compile(r"^#(?:DIV/0!|N/A|NAME\?|NULL!|NUM!|REF!|VALUE!|GETTING_DATA|SPILL!|"
                          r"CALC!)$")
_DATES = (_dt.date, _dt.time, _dt.timedelta)  # datetime is a date
# a setting in a title cell: "values = prime", "# values = prime" or "# values: prime"
_META_CELL = re.compile(r"^\s*(?:#\s*([A-Za-z_]+)\s*[=:]|([A-Za-z_]+)\s*=)\s*(.*?)\s*$")


def column_letter(index: int) -> str:
    """Spreadsheet column name of a 0-based column index: 0 -> A, 25 -> Z, 26 -> AA."""
    out = ""
    index += 1
    while index:
        index, rem = divmod(index - 1, 26)
        out = chr(65 + rem) + out
    return out


def _head(path: Path) -> bytes:
    """The first bytes of a regular file (b"" for anything else: a pipe must not block)."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return b""
        with open(path, "rb") as fh:
            return fh.read(8)
    except OSError:
        return b""


def is_workbook(path) -> bool:
    """True for a workbook: a name ending in .xlsx, .xlsm, .xlsb, .xls or .ods, or a file whose
    first bytes are those of an Office 97-2003 file or of a zip that holds a spreadsheet (a
    workbook saved under another name)."""
    p = Path(path)
    if p.suffix.lower() in WORKBOOK_SUFFIXES:
        return True
    head = _head(p)
    if head.startswith(_OLE2):
        return True
    if head.startswith(_ZIP):
        import zipfile

        try:
            with zipfile.ZipFile(p) as z:
                names = set(z.namelist())
                return "xl/workbook.xml" in names or "xl/workbook.bin" in names or (
                    "mimetype" in names and b"spreadsheet" in z.read("mimetype"))
        except (OSError, zipfile.BadZipFile, KeyError):
            return False
    return False


# -- opening ---------------------------------------------------------------------------------
_OPEN: OrderedDict = OrderedDict()  # (path, size, mtime) -> CalamineWorkbook
_KEEP = 4  # workbooks kept open: a campaign reads its sheets from one or two files


def _calamine():
    try:
        import python_calamine
    except ImportError:  # a core dependency: only a broken environment lacks it
        raise InputError("reading workbooks needs the package python-calamine, a dependency of "
                         "pmmkit: pip install python-calamine") from None
    return python_calamine


def _workbook(path: Path):
    """The workbook at ``path``, opened once while its size and modification time stay."""
    pc = _calamine()
    try:
        st = os.stat(path)
    except OSError as exc:
        raise InputError(f"cannot read the workbook: {exc.strerror or exc}", file=path) from None
    key = (str(Path(path).resolve()), st.st_size, st.st_mtime_ns)
    wb = _OPEN.get(key)
    if wb is not None:
        _OPEN.move_to_end(key)
        return wb
    data = read_input_bytes(path, "workbook")  # a regular file within PMMKIT_MAX_FILE_MB
    try:
        wb = pc.CalamineWorkbook.from_filelike(io.BytesIO(data))
    except Exception as exc:  # calamine's errors (CalamineError, PasswordError, ZipError ...)
        what = WORKBOOK_SUFFIXES.get(Path(path).suffix.lower(), "workbook")
        hint = (" (protected by a password? save it without one)"
                if type(exc).__name__ == "PasswordError" or data.startswith(_OLE2)
                and b"E\x00n\x00c\x00r\x00y\x00p\x00t" in data[:65536] else "")
        raise InputError(f"cannot read the file as an {what}: {exc}{hint}", file=path) from None
    _OPEN[key] = wb
    while len(_OPEN) > _KEEP:
        _OPEN.popitem(last=False)
    return wb


def sheet_names(path) -> list[str]:
    """The names of the worksheets of a workbook, in their order (chart sheets left out)."""
    wb = _workbook(Path(path))
    meta = getattr(wb, "sheets_metadata", None)
    if meta:
        return [m.name for m in meta if "Chart" not in str(getattr(m, "typ", ""))]
    return list(wb.sheet_names)


def _choose(path: Path, sheet, names: list[str]) -> str:
    """The sheet named by ``sheet`` (a name or a 0-based index; None: the first)."""
    listed = ", ".join(repr(n) for n in names)
    if not names:
        raise InputError("the workbook has no worksheet", file=path)
    if sheet is None:
        return names[0]
    if isinstance(sheet, bool) or not isinstance(sheet, (int, str)):
        raise InputError(f"sheet must be a sheet name or a 0-based index, got {sheet!r}; the "
                         f"sheets: {listed}", file=path)
    if isinstance(sheet, int):
        if not 0 <= sheet < len(names):
            raise InputError(f"no sheet {sheet} (0-based): the workbook has {len(names)} "
                             f"sheet(s): {listed}", file=path)
        return names[sheet]
    if sheet in names:
        return sheet
    # a name typed with other capitals or blanks, when that finds one sheet
    near = [n for n in names if n.strip().casefold() == sheet.strip().casefold()]
    if len(near) == 1:
        return near[0]
    raise InputError(f"no sheet {sheet!r}; the sheets: {listed}", file=path)


# -- reading a sheet -------------------------------------------------------------------------
def _filled(v) -> bool:
    return not (v is None or (isinstance(v, str) and not v.strip()))


def _is_number(v) -> bool:
    """A cell that reads as a number: a numeric cell, or text that is a number."""
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, str):
        s = v.strip().replace(",", ".", 1)
        try:
            float(s)
        except ValueError:
            return False
        return bool(s)
    return False


def _text(v) -> str:
    """The text of a header, unit or text cell."""
    if isinstance(v, str):
        return v.strip()
    if isinstance(v, bool):
        return "TRUE" if v else "FALSE"
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    if isinstance(v, _DATES):
        return v.isoformat()
    return str(v)


@dataclass
class SheetTable:
    """One sheet of a workbook as a header, an optional unit row and data rows.

    It offers what the record and summary-table readers use of a
    :class:`pmmkit.io.text.TextTable` (``names``, ``units``, ``parse``, ``parse_text``,
    ``row_lines``, ``header_line``, ``notes``, ``duplicates``, ``segment_rows``), with the
    sheet's 1-based row numbers as the "lines", so that an error those readers raise with a
    line and a column becomes one with the sheet and the cell (:meth:`located`).

    Attributes
    ----------
    file : str
    sheet : str
        Name of the sheet read.
    names : list of str
        Column names of the header row (empty cells ``(column N)``, repeats ``name.1`` ...).
    units : list of str or None
        The unit row's cell of each column, or None without a unit row.
    header_line : int
        1-based row of the header in the sheet.
    preamble : list of (str, int)
        The text of each title cell above the header and its row (settings such as
        ``values = prime``: :func:`sheet_meta`).
    """

    file: str
    sheet: str
    names: list[str]
    units: list[str | None] | None
    header_line: int
    decimal: str = "."
    delimiter: str | None = None
    notes: list[str] = field(default_factory=list)
    duplicates: dict = field(default_factory=dict)
    segment_rows: list[int] = field(default_factory=list)
    preamble: list = field(default_factory=list)
    _columns: list = field(default_factory=list)   # cell values of each column, data rows
    _lines: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    _first_col: int = 0  # 0-based sheet column of the table's first column

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_file(cls, path, *, sheet: str | int | None = None,
                  decimal: str = ".") -> "SheetTable":
        """Find the header, unit row and data rows of one sheet of a workbook.

        Parameters
        ----------
        path : str or Path
            .xlsx, .xlsm, .xlsb, .xls or .ods file.
        sheet : str or int, optional
            Sheet name, or 0-based index among the worksheets; default the first.
        decimal : {".", ","}
            Decimal mark of numbers written as text (numeric cells need none).

        Raises
        ------
        InputError
            Unreadable workbook, no such sheet (naming the sheets), empty sheet, no header or
            no data rows (naming the file and sheet).
        """
        p = Path(path)
        file = str(p)
        if decimal not in (".", ","):
            raise InputError(f"decimal must be '.' or ',', got {decimal!r}", file=file)
        wb = _workbook(p)
        name = _choose(p, sheet, sheet_names(p))
        try:
            ws = wb.get_sheet_by_name(name)
            grid = ws.to_python(skip_empty_area=False)  # rows from A1: cells keep their place
            merges = getattr(ws, "merged_cell_ranges", None) or []
        except Exception as exc:  # calamine's errors: a damaged sheet
            raise InputError(f"cannot read the sheet: {exc}", file=file, sheet=name) from None
        return cls._from_grid(file, name, grid, merges, decimal)

    @classmethod
    def _from_grid(cls, file: str, name: str, grid: list, merges, decimal: str) -> "SheetTable":
        where = dict(file=file, sheet=name)
        anchors = {}   # (row, col) of a merged range's first cell -> (last row, last col)
        covered = {}   # every other cell of a range -> its first cell
        for (r0, c0), (r1, c1) in merges:
            anchors[(r0, c0)] = (r1, c1)
            for r in range(r0, r1 + 1):
                for c in range(c0, c1 + 1):
                    if (r, c) != (r0, c0):
                        covered[(r, c)] = (r0, c0)

        def cells(i):
            """(column, value) of the filled cells of row i that are not covered by a merge."""
            return [(j, v) for j, v in enumerate(grid[i]) if _filled(v) and (i, j) not in covered]

        def comment(filled):
            return isinstance(filled[0][1], str) and filled[0][1].lstrip().startswith("#")

        # title rows, blank rows and comment rows up to the header
        preamble = []
        header = None
        for i in range(len(grid)):
            filled = cells(i)
            if not filled:
                continue
            if comment(filled):
                preamble.append((_text(filled[0][1]), i + 1))
                continue
            merged_only = all((i, j) in anchors and anchors[(i, j)][1] > j for j, _ in filled)
            if len(filled) == 1 or merged_only:
                preamble += [(_text(v), i + 1) for _, v in filled]
                continue
            header = i
            break
        if header is None:
            raise InputError("the sheet holds no table: no row with column names (a header "
                             "row of two or more cells)" if any(cells(i) for i in range(len(grid)))
                             else "the sheet is empty", **where)
        # merged cells below the title rows read as their value in every cell they cover
        for (r, c), (r0, c0) in covered.items():
            if r >= header and r < len(grid) and c < len(grid[r]):
                grid[r][c] = grid[r0][c0]
        hrow = grid[header]
        filled = [j for j, v in enumerate(hrow) if _filled(v)]
        first, last = filled[0], filled[-1]
        names_raw = [_text(hrow[j]) if _filled(hrow[j]) else "" for j in range(first, last + 1)]
        hline = header + 1
        if all(_is_number(hrow[j]) for j in filled):
            raise InputError("no header row: the first row of the table holds numbers, expected "
                             "column names", **where, line=hline)
        notes = [f"sheet {name!r}"]
        empty = [i for i, c in enumerate(names_raw) if not c]
        if empty:
            names_raw = [c or f"(column {column_letter(first + i)})"
                         for i, c in enumerate(names_raw)]
            at = ", ".join(f"{column_letter(first + i)}{hline}" for i in empty)
            notes.append(f"header cell(s) {at} are empty; their columns are called "
                         "'(column X)'")
        names = unique_names(names_raw)
        dup = {n: [first + i for i, m in enumerate(names_raw) if m == n] for n in names_raw}
        duplicates = {n: [c + 1 for c in cols] for n, cols in dup.items() if len(cols) > 1}
        if duplicates:
            notes.append("the header names " + "; ".join(
                f"{n!r} {len(c)} times (columns {', '.join(column_letter(x - 1) for x in c)})"
                for n, c in duplicates.items()))
        width = last - first + 1
        # the rows below the header at once, as an array of cells (numpy's loops, not a Python
        # loop per cell: a record sheet has 10^5 cells and more); calamine gives "" for an
        # empty cell
        body = grid[header + 1:]
        ncol = max(map(len, body), default=0)
        if any(len(r) != ncol for r in body):
            body = [list(r) + [""] * (ncol - len(r)) for r in body]
        A = np.empty((len(body), ncol), dtype=object)
        if body:
            A[:] = body
        filled = A != ""
        n_filled = filled.sum(axis=1)
        n_inside = filled[:, first:last + 1].sum(axis=1)
        keep = n_inside > 0
        # rows to look at cell by cell: a text cell first (a '#' comment? blanks only?) or
        # cells left of the table
        look = np.fromiter((type(v) is str for v in A[:, first]), bool, len(body))
        if first > 0:
            look |= filled[:, :first].any(axis=1)
        for i in np.flatnonzero(look & (n_filled > 0)):
            cells = [(j, v) for j, v in enumerate(body[i]) if _filled(v)]
            if not cells or comment(cells):
                keep[i] = False
        side = np.ones(ncol, bool)
        side[first:last + 1] = False
        live = keep | ((n_filled > n_inside) & ~look)
        outside = set(np.flatnonzero(side & filled[live].any(axis=0)).tolist()) \
            if ncol > width else set()
        idx = np.flatnonzero(keep)
        units = None
        if idx.size and not any(_is_number(v) for v in A[idx[0], first:last + 1]):
            units = [(_text(v) or None) if _filled(v) else None
                     for v in A[idx[0], first:last + 1]]
            units += [None] * (width - len(units))
            idx = idx[1:]
        data = A[idx, first:last + 1]
        if data.shape[1] < width:  # a header wider than every row below it
            data = np.concatenate([data, np.full((data.shape[0], width - data.shape[1]), "",
                                                 dtype=object)], axis=1)
        lines = (idx + header + 2).astype(np.int64)  # 1-based sheet rows
        rows = data
        if outside:
            notes.append("cells outside the table's columns (header "
                         f"{column_letter(first)}{hline}:{column_letter(last)}{hline}) not read: "
                         f"column(s) {', '.join(column_letter(j) for j in sorted(outside))}")
        if not len(rows):
            raise InputError("no data rows after the header", **where, line=hline)
        t = cls(file=file, sheet=name, names=names, units=units, header_line=hline,
                decimal=decimal, notes=notes, duplicates=duplicates, preamble=preamble)
        t._columns = [rows[:, j] for j in range(width)]  # object arrays, one per column
        t._lines = lines
        t._first_col = first
        return t

    # -- places ---------------------------------------------------------------------------
    def cell(self, line: int, column: str) -> str | None:
        """The cell (``C14``) of a row of the sheet and a column name; None when unknown."""
        if column not in self.names:
            return None
        return f"{column_letter(self._first_col + self.names.index(column))}{line}"

    def relocate(self, exc: InputError) -> InputError:
        """``exc`` raised about this sheet's file with a line (a row) and a column, restated
        with the sheet and the cell; other errors unchanged."""
        if exc.sheet is not None or exc.file is None or exc.file != self.file:
            return exc
        cell = None
        if exc.line is not None and isinstance(exc.column, str):
            cell = self.cell(exc.line, exc.column)
        new = InputError(exc.reason, file=exc.file, line=exc.line,
                         column=None if cell else exc.column, key=exc.key, sheet=self.sheet,
                         cell=cell)
        for k, v in vars(exc).items():  # e.g. the problems of a combined error
            if k not in vars(new):
                setattr(new, k, v)
        return new

    @contextmanager
    def located(self):
        """Restate the errors raised inside the block with this sheet and the cell."""
        try:
            yield self
        except InputError as exc:
            new = self.relocate(exc)
            if new is exc:
                raise
            raise new from None

    def _error(self, message: str, row: int, column: str):
        raise InputError(message, file=self.file, sheet=self.sheet,
                         cell=self.cell(int(self._lines[row]), column))

    # -- values ---------------------------------------------------------------------------
    def row_lines(self) -> np.ndarray:
        """1-based sheet row of every data row."""
        return self._lines

    def _column(self, name: str) -> list:
        if name not in self.names:
            raise InputError(f"no column {name!r} in the sheet; columns: "
                             + ", ".join(repr(n) for n in self.names), file=self.file,
                             sheet=self.sheet)
        return self._columns[self.names.index(name)]

    def parse(self, columns: Sequence[str]) -> dict[str, np.ndarray]:
        """The named columns as float64 (empty cells and missing-value words are NaN).

        Raises
        ------
        InputError
            A cell that is not a number (text, a date, a boolean, a formula's error value),
            naming the sheet and the cell.
        """
        out = {}
        for c in dict.fromkeys(columns):
            vals = self._column(c)
            # numeric cells only (the usual case): one conversion, no loop in Python
            if set(map(type, vals)) <= {float, int}:
                out[c] = np.asarray(vals, dtype=np.float64)
                continue
            a = np.empty(len(vals))
            for i, v in enumerate(vals):
                a[i] = self._number(v, i, c)
            out[c] = a
        return out

    def _number(self, v, row: int, column: str) -> float:
        if isinstance(v, bool):
            self._error(f"{_text(v)} is a boolean cell, not a number", row, column)
        if isinstance(v, (int, float)):
            return float(v)
        if isinstance(v, str):
            s = v.strip()
            if s in _NULLS:
                return math.nan
            t = s.replace(",", ".") if self.decimal == "," and s.count(",") == 1 else s
            try:
                return float(t)
            except ValueError:
                pass
            hint = ""
            if _EXCEL_ERROR.match(s):
                hint = " (the error value of a formula)"
            elif self.decimal == "." and _DECIMAL_COMMA.match(s):
                hint = " (a decimal comma? give decimal = ',')"
            self._error(f"{v!r} is not a number{hint}", row, column)
        if isinstance(v, _DATES):
            self._error(f"a date or time ({_text(v)}), not a number: format the cell as a "
                        "number", row, column)
        self._error(f"{v!r} is not a number", row, column)

    def parse_text(self, columns: Sequence[str]) -> dict[str, list]:
        """The named columns as text (stripped; empty cells and missing-value words None)."""
        out = {}
        for c in dict.fromkeys(columns):
            cells = [_text(v) if _filled(v) else None for v in self._column(c)]
            out[c] = [None if s is None or s in _NULLS else s for s in cells]
        return out


def sheet_meta(table: SheetTable, keys: Sequence[str]) -> dict[str, tuple[str, int]]:
    """Table settings stated in the title cells above the header: ``values = prime`` (or
    ``# values = prime``, ``# values: prime``, as the text readers' comment lines) for each of
    ``keys`` -> (value, row).

    Raises
    ------
    InputError
        A setting stated twice (naming both rows).
    """
    out: dict[str, tuple[str, int]] = {}
    for text, row in table.preamble:
        m = _META_CELL.match(text)
        if not m:
            continue
        key = m.group(1) or m.group(2)
        if key not in keys:
            continue
        val = m.group(3).strip().strip("'\"")
        if key in out:
            raise InputError(f"{key} is stated twice (rows {out[key][1]} and {row})",
                             file=table.file, sheet=table.sheet, line=row)
        out[key] = (val, row)
    return out


# -- writing ---------------------------------------------------------------------------------
@dataclass
class Sheet:
    """A table to write as a sheet.

    Attributes
    ----------
    columns : list of str
        Header row.
    rows : list of list
        Cells: float or int (numbers), str (text), None (empty).
    units : list of str or None
        Unit row (one cell per column, "" for a column without a unit), or None for none.
    """

    columns: list
    rows: list
    units: list | None = None


def csv_sheet(path, units: Mapping[str, str] | Sequence[str] | None = None) -> Sheet:
    """A csv file pmmkit wrote, as a :class:`Sheet` holding exactly its numbers.

    A column whose filled cells are all numbers becomes numeric cells (``float`` of the csv
    text: the workbook holds every digit the csv has); other columns stay text; empty cells
    stay empty, ``inf`` and ``nan`` text stay text (no workbook number is infinite).

    Parameters
    ----------
    path : str or Path
    units : mapping or sequence, optional
        Unit of each column (by name, or in column order) for the unit row.
    """
    text = Path(path).read_text(encoding="utf-8")
    table = list(csv.reader(io.StringIO(text)))
    if not table:
        return Sheet([], [], None)
    head, body = table[0], table[1:]
    numeric = []
    for j in range(len(head)):
        col = [r[j] for r in body if j < len(r) and r[j] != ""]
        ok = True
        for s in col:
            try:
                if not math.isfinite(float(s)):
                    ok = False
            except ValueError:
                ok = False
            if not ok:
                break
        numeric.append(ok)
    rows = []
    for r in body:
        cells = []
        for j in range(len(head)):
            s = r[j] if j < len(r) else ""
            cells.append(None if s == "" else float(s) if numeric[j] else s)
        rows.append(cells)
    unit_row = None
    if units is not None:
        unit_row = ([units.get(c, "") for c in head] if isinstance(units, Mapping)
                    else list(units) + [""] * (len(head) - len(units)))
    return Sheet(list(head), rows, unit_row)


def write_workbook(path, sheets: Mapping[str, Sheet]) -> Path:
    """Write tables as one .xlsx, a sheet per table (in the order given).

    Each sheet has a bold header row, the unit row when the table has units, then the rows:
    numbers as numeric cells, text as text, None as an empty cell. The panes are frozen below
    the header (and unit) row.

    Parameters
    ----------
    path : str or Path
        The .xlsx to write (inside :func:`pmmkit.outputs.atomic_directory`: a failure leaves
        nothing half-written).
    sheets : mapping of str to Sheet
        Sheet name (at most 31 characters, none of ``[]:*?/\\``) -> table.

    Returns
    -------
    Path
    """
    import xlsxwriter  # deferred: only a command asked for --xlsx pays for it

    p = Path(path)
    wb = xlsxwriter.Workbook(str(p), {"constant_memory": True, "strings_to_numbers": False,
                                      "strings_to_formulas": False, "strings_to_urls": False})
    try:
        bold = wb.add_format({"bold": True})
        italic = wb.add_format({"italic": True})
        for name, sh in sheets.items():
            ws = wb.add_worksheet(name)
            # column widths before the rows: constant_memory writes each row as it comes
            for j, c in enumerate(sh.columns):
                w = max([len(str(c))] + [len(f"{v:.10g}" if isinstance(v, float) else str(v))
                                         for v in (row[j] for row in sh.rows[:200])
                                         if v is not None])
                ws.set_column(j, j, min(max(w + 2, 8), 60))
            ws.write_row(0, 0, [str(c) for c in sh.columns], bold)
            r = 1
            if sh.units is not None:
                for j, u in enumerate(sh.units):
                    if u:  # a column without a unit: an empty cell, not an empty string
                        ws.write_string(r, j, str(u), italic)
                r += 1
            ws.freeze_panes(r, 0)
            for row in sh.rows:
                for j, v in enumerate(row):
                    if v is None or (isinstance(v, str) and not v):
                        continue
                    if isinstance(v, (int, float)) and not isinstance(v, bool) \
                            and math.isfinite(v):
                        ws.write_number(r, j, float(v))
                    else:
                        ws.write_string(r, j, str(v))
                r += 1
    finally:
        wb.close()
    return p


def write_csv_workbook(path, tables: Mapping[str, Path],
                       units: Mapping[str, Mapping[str, str]] | None = None,
                       extra: Mapping[str, Sheet] | None = None) -> Path:
    """The csv files a command wrote, as one .xlsx: a sheet per file (files that do not exist
    are left out), the numbers exactly those of the csv (:func:`csv_sheet`).

    Parameters
    ----------
    path : str or Path
        The .xlsx to write.
    tables : mapping of str to Path
        Sheet name -> csv file, in sheet order.
    units : mapping, optional
        Sheet name -> {column: unit} for the unit row of that sheet.
    extra : mapping of str to Sheet, optional
        Sheets that are not csv files (written first).
    """
    sheets = dict(extra or {})
    for name, csv_path in tables.items():
        if Path(csv_path).is_file():
            sheets[name] = csv_sheet(csv_path, (units or {}).get(name))
    return write_workbook(path, sheets)
