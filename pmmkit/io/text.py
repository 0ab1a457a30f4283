"""Byte-level reading of text tables: header, optional unit row, comments, fast numeric parse.

The delimited, STAR-CCM+ and DualSPHysics layouts are all "a header row, maybe a unit row, then
rows of numbers". :class:`TextTable` finds those parts without a Python loop over the rows and
parses the numeric columns with ``pyarrow.csv`` (multi-threaded C++). Line numbers of the data
rows are only worked out (vectorised, with numpy) when an error message or a restart boundary
needs them.

Comment lines (first non-blank character ``#``) and blank lines may appear anywhere. A copy of
the header row further down the file starts a new *segment* (a restart appended to the same file);
the loader merges segments like OpenFOAM restart directories (a later segment wins where the
times overlap).
"""

from __future__ import annotations

import csv
import mmap
import os
import re
import stat
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pmmkit import limits
from pmmkit.errors import InputError
from pmmkit.limits import check_file_size, read_input_bytes, refuse_workbook

__all__ = ["read_bytes", "read_mapped", "TextTable", "split_header", "sniff_delimiter",
           "NULL_VALUES", "line_classes"]

NULL_VALUES = ["", "nan", "NaN", "NAN", "-nan", "-NaN", "NA", "N/A", "n/a", "null", "NULL",
               "None"]
_NUMBER = re.compile(r"^[ \t]*[-+]?(?:\d+(?:[.,]\d*)?|[.,]\d+)(?:[eE][-+]?\d+)?[ \t]*$")
_DECIMAL_COMMA_NUMBER = re.compile(r"^[ \t]*[-+]?\d*,\d+(?:[eE][-+]?\d+)?[ \t]*$")
_WS = (32, 9, 13)  # space, tab, CR


def read_bytes(path: str | Path) -> bytes:
    """Read a whole file, raising :class:`InputError` if it is missing or unreadable, not a
    regular file, larger than ``PMMKIT_MAX_FILE_MB`` (:mod:`pmmkit.limits`) or not text (NUL
    bytes: binary data, UTF-16/32 text; the message says which)."""
    data = read_input_bytes(path, "file")
    if data.startswith(b"\xef\xbb\xbf"):  # UTF-8 byte-order mark written by spreadsheet tools
        data = b"   " + data[3:]          # keep offsets (and so line numbers) unchanged
    check_text(data, path)
    if b"\r" in data[:65536] and b"\n" not in data:
        data = data.replace(b"\r", b"\n")  # classic Mac line ends (CR only): same offsets
    return data


def read_mapped(path: str | Path) -> bytes | mmap.mmap:
    """The bytes of a file as :func:`read_bytes` gives them, memory-mapped read-only where it can.

    A record of 1e6 samples is a file of ~60 MB: reading it copies it into a new buffer (every
    page of it faulted in and written) on one core before the parse can start, a quarter of
    the load. Mapped, the parser's threads read the page cache in place. The map is released
    when the last reference to it goes (a loaded record keeps none:
    :meth:`TextTable.lines_later`).

    Files the map cannot stand for (empty, not a regular file, too large, a UTF-8 byte-order
    mark or classic Mac line ends, which :func:`read_bytes` rewrites) and every error are
    left to :func:`read_bytes`, so the bytes and the messages are the same.

    Notes
    -----
    A file truncated by another program while it is mapped makes reading the lost pages fail
    with SIGBUS (a read takes a snapshot). Records are written before they are analysed; a
    solver appending to its output is harmless (the map ends where the file ended).
    """
    try:
        # opened as read_input_bytes opens: without blocking (a pipe does not wait for a writer)
        fd = limits._open_nonblocking(os.fspath(path))
    except (OSError, TypeError, ValueError):
        return read_bytes(path)  # (its message for a missing or unreadable file)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size == 0:
            return read_bytes(path)
        check_file_size(st.st_size, os.fspath(path))
        mm = mmap.mmap(fd, st.st_size, access=mmap.ACCESS_READ)
    except OSError:
        return read_bytes(path)
    finally:
        os.close(fd)
    if mm[:3] == b"\xef\xbb\xbf" or mm.find(b"\n") < 0:
        mm.close()
        return read_bytes(path)  # rewritten bytes: a byte-order mark, CR-only line ends
    try:
        check_text(mm, path)
    except InputError:
        mm.close()
        raise
    return mm


def check_text(data: bytes, path) -> None:
    """Refuse bytes that are not 8-bit text: UTF-16/UTF-32 (named, with what to do), a workbook
    (named: records and summary tables read them, :mod:`pmmkit.io.workbook`; where text is
    needed, save the sheet as CSV) or binary data (NUL bytes, which no text table holds)."""
    # (a slice: ``data`` may be a memory map, which has no startswith)
    refuse_workbook(data if isinstance(data, bytes) else data[:1 << 20], path)
    head = data[:4096]
    enc = None
    if head.startswith((b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff")):
        enc = "UTF-32"
    elif head.startswith((b"\xff\xfe", b"\xfe\xff")):
        enc = "UTF-16"
    elif b"\0" in head:
        even, odd = head[0::2], head[1::2]
        if head.count(b"\0") >= len(head) // 3 and (even.count(b"\0") > 0.9 * len(even)
                                                    or odd.count(b"\0") > 0.9 * len(odd)):
            enc = "UTF-16 (no byte-order mark)"
    if enc is not None:
        raise InputError(f"the file is {enc} text; pmmkit reads UTF-8 (or ASCII/Latin-1): "
                         "save it as UTF-8 (e.g. 'iconv -f UTF-16 -t UTF-8')", file=path)
    at = data.find(b"\0")
    if at >= 0:
        line = int(np.count_nonzero(np.frombuffer(data, np.uint8, count=at) == 10)) + 1
        raise InputError(f"binary data, not a text table: a NUL byte at byte {at} (expected "
                         "text: a header row and rows of numbers)", file=path, line=line)


def decode(raw: bytes) -> str:
    """Text of a header line: UTF-8, else Latin-1 (a degree sign from older Windows tools)."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def line_classes(buf: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Offsets of all line starts and each line's class, vectorised.

    Returns
    -------
    starts : ndarray of int64
        Byte offset of each line (line number = index + 1).
    kind : ndarray of int8
        0 blank, 1 comment (first non-blank character ``#``), 2 other.
    """
    a = np.frombuffer(buf, dtype=np.uint8)
    nl = np.flatnonzero(a == 10)
    starts = np.concatenate(([0], nl + 1)).astype(np.int64)
    if starts[-1] == len(a):  # a final newline does not start another line
        starts = starts[:-1]
    ends = np.append(nl, len(a))[: starts.size]  # offset of each line's newline (or EOF)
    kind = np.full(starts.size, 2, dtype=np.int8)
    # First non-blank byte of each line: find it only for lines that start with a blank, the rest
    # (almost all lines) are classified by their first byte.
    first = a[np.minimum(starts, max(len(a) - 1, 0))] if len(a) else np.zeros(0, np.uint8)
    first = np.where(starts < ends, first, 10)
    lead_blank = np.isin(first, _WS)
    if lead_blank.any():
        nonblank = np.flatnonzero(~np.isin(a, (32, 9, 13, 10)))
        idx = np.flatnonzero(lead_blank)
        pos = np.searchsorted(nonblank, starts[idx])
        ok = pos < nonblank.size
        fpos = np.where(ok, nonblank[np.minimum(pos, max(nonblank.size - 1, 0))]
                        if nonblank.size else 0, len(a))
        ch = np.where(fpos < ends[idx], a[np.minimum(fpos, len(a) - 1)], 10)
        first = first.copy()
        first[idx] = ch
    kind[first == 10] = 0
    kind[first == ord("#")] = 1
    return starts, kind


def split_header(text: str, delimiter: str | None) -> list[str]:
    """Split a header (or unit) line into cells; quotes may hold delimiters and spaces."""
    # a carriage return inside a line (or a NUL) is not a line end: the csv module refuses
    # it, and a header cell never means it
    text = text.rstrip("\r\n").replace("\r", " ").replace("\0", " ")
    if delimiter is None:
        # Blank-separated: quotes group a name, brackets group a unit ("[N m]").
        cells = [a if a else b for a, b in
                 re.findall(r'"([^"]*)"|(\[[^\]]*\]|\([^)]*\)|\S+)', text)]
    else:
        cells = next(csv.reader([text], delimiter=delimiter, quotechar='"',
                                skipinitialspace=True), [])
    return [c.strip() for c in cells]


def sniff_delimiter(lines: list[str], decimal: str = ".") -> str | None:
    """Pick the delimiter from a header line and the lines after it.

    Tab, semicolon and comma are tried in that order; the first that splits the header into more
    than one field, and a following line into as many, wins (one bad row must not change the
    delimiter: it is reported as a bad row). Failing that, the first that splits every line into
    more than one field (widths that differ by a trailing delimiter, ``a, b, c, `` over
    ``1, 2``). None means "runs of blanks" (whitespace-separated).
    """
    cands = ["\t", ";", ","]
    if decimal == ",":
        cands.remove(",")
    lines = [s for s in lines if s.strip()]
    for d in cands:
        counts = [len(split_header(s, d)) for s in lines]
        if counts and counts[0] > 1 and (len(counts) == 1 or counts[0] in counts[1:]):
            return d
    # Widths that differ only by delimiters at the line ends ("a, b, c, " over "1, 2, "), as
    # some exporters write: the delimiter that splits every line is still the delimiter (a
    # row of the wrong width is then reported as such, not as garbled blank-split names).
    for d in cands:
        if lines and all(len(split_header(s, d)) > 1 for s in lines):
            return d
    return None


_TAB_TO_SPACE = bytes.maketrans(b"\t", b" ")


def blanks_to_commas(body) -> bytes:
    """Whitespace-separated rows to comma-separated, vectorised.

    Runs of blanks (space, tab) between values become one comma; blanks at the start or end of a
    line (before ``\\r\\n`` too) are removed, so a line of blanks becomes an empty line.
    """
    b = bytes(body).translate(_TAB_TO_SPACE)
    a = np.frombuffer(b, dtype=np.uint8)
    if a.size == 0:
        return b
    ws = a == 32
    if not ws.any():
        return b
    # Blanks at line ends are rare (OpenFOAM and numpy.savetxt write none): look for them at
    # the newlines only, and take the exact (slower) path when there are some.
    ends = np.flatnonzero(a == 10)
    before = a[np.maximum(ends - 1, 0)]
    before = np.where(before == 13, a[np.maximum(ends - 2, 0)], before)
    if bool(ws[-1]) or bool(np.any(before == 32)) or b"\r " in b:
        return _blanks_to_commas_exact(a, ws)
    # Keep every non-blank byte, and the first blank of each run unless the run starts a line.
    keep = ~ws
    keep[1:] |= ws[1:] & ~ws[:-1] & (a[:-1] != 10)
    out = a + ws.view(np.uint8) * np.uint8(12)  # blank (32) -> comma (44)
    return out[keep].tobytes()


def _blanks_to_commas_exact(a: np.ndarray, ws: np.ndarray) -> bytes:
    prev = np.concatenate(([False], ws[:-1]))
    nxt = np.concatenate((ws[1:], [False]))
    run_start = np.flatnonzero(ws & ~prev)
    run_end = np.flatnonzero(ws & ~nxt)          # same count, pairwise
    before = np.where(run_start > 0, a[np.maximum(run_start - 1, 0)], 10)
    after = np.where(run_end + 1 < a.size, a[np.minimum(run_end + 1, a.size - 1)], 10)
    inner = (before != 10) & (after != 10) & (after != 13)
    keep = ~ws
    keep[run_start[inner]] = True                # one byte per inner run, made a comma
    out = a.copy()
    out[run_start[inner]] = 44
    return out[keep].tobytes()


def _is_number(cell: str) -> bool:
    return bool(_NUMBER.match(cell)) or cell.strip().lower() in ("nan", "inf", "-inf", "+inf")


@dataclass
class TextTable:
    """A header + optional unit row + numeric rows, found in a file.

    Build it with :meth:`from_file`; :meth:`parse` returns float64 columns.

    Attributes
    ----------
    file : str
    names : list of str
        Column names as written in the header (duplicates made unique with ``.1``, ``.2``).
    units : list of str or None
        Cell of the unit row for each column, or None when the file has no unit row.
    delimiter : str or None
        Delimiter (None: whitespace).
    decimal : str
        Decimal mark.
    header_line : int
        1-based line of the header.
    segment_rows : list of int
        Row indices (into the parsed columns) where a repeated header starts a new segment.
    notes : list of str
    duplicates : dict of str to list of int
    """

    file: str
    names: list[str]
    units: list[str | None] | None
    delimiter: str | None
    decimal: str
    header_line: int
    segment_rows: list[int] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: header names given more than once -> their 1-based columns (the later ones are read as
    #: ``name.1``, ``name.2``; a channel mapped to ``name`` itself is ambiguous)
    duplicates: dict = field(default_factory=dict)
    _buf: bytes = b""
    _body_offset: int = 0
    _skip_offsets: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    _body: bytes | None = None
    _row_lines: np.ndarray | None = None
    _header_text: str | None = None
    _unit_text: str | None = None
    _direct: str | None = None  # blank the parser splits at (whitespace tables, fast path)
    _exact_blanks: bool = False
    _points: bool = False  # decimal commas made points by the exact blank conversion
    _all_nulls: bool = False  # match every word of NULL_VALUES (after a failed fast parse)
    _comment_at: int | None = None  # offset of the first "#" at or after the body, -1: none

    # -- construction ----------------------------------------------------------------
    @classmethod
    def from_file(cls, path: str | Path, *, delimiter: str | None = None, decimal: str = ".",
                  buf: bytes | None = None) -> "TextTable":
        """Find header, unit row and data rows of a delimited text file.

        Parameters
        ----------
        path : str or Path
        delimiter : str, optional
            Column delimiter; sniffed when None (``"whitespace"`` or ``" "`` forces blanks).
        decimal : {".", ","}
            Decimal mark of the numbers.
        buf : bytes, optional
            File contents if already read.

        Raises
        ------
        InputError
            Empty file, no header, no data rows, bad delimiter/decimal combination.
        """
        file = str(path)
        if decimal not in (".", ","):
            raise InputError(f"decimal must be '.' or ',', got {decimal!r}", file=file)
        if buf is None:
            buf = read_bytes(path)
        if delimiter in ("whitespace", " ", "\\s+"):
            delimiter_fixed: str | None = None
            forced_ws = True
        else:
            delimiter_fixed, forced_ws = delimiter, False
        if delimiter_fixed is not None and (len(delimiter_fixed) != 1
                                            or delimiter_fixed in "\"\r\n"):
            raise InputError(f"delimiter must be one character, got {delimiter!r}", file=file)
        if delimiter_fixed is not None and delimiter_fixed == decimal:
            raise InputError(f"the delimiter and the decimal mark are both {decimal!r}",
                             file=file)

        # Leading lines: skip blanks and comments up to the header (a short, bounded loop).
        lines_iter = re.finditer(rb"[^\n]*(?:\n|$)", buf)
        meaningful: list[tuple[int, int, str]] = []  # (line number, offset, text)
        lineno = 0
        for m in lines_iter:
            if m.start() == len(buf) and m.end() == len(buf):
                break
            lineno += 1
            raw = m.group(0)
            s = raw.strip()
            if not s or s.startswith(b"#"):
                continue
            meaningful.append((lineno, m.start(), decode(raw).rstrip("\r\n")))
            if len(meaningful) == 4:
                break
        if not meaningful:
            raise InputError("file is empty (no header and no data rows)"
                             if not bytes(buf).strip()
                             else "file has only comment lines, no header or data", file=file)
        header_line, header_off, header_text = meaningful[0]
        if forced_ws:
            delim = None
        elif delimiter_fixed is not None:
            delim = delimiter_fixed
        else:
            delim = sniff_delimiter([t for _, _, t in meaningful[:3]], decimal)
        names_raw = split_header(header_text, delim)
        if delim is None and len(meaningful) > 1:
            names_raw = _attach_units(names_raw, meaningful[1:], delim)
        if not names_raw or all(_is_number(c) for c in names_raw):
            raise InputError("no header row: the first line that is not a comment holds "
                             "numbers, expected column names", file=file, line=header_line)
        empty = [i for i, c in enumerate(names_raw) if not c]
        if len(empty) == len(names_raw):
            raise InputError("the header row has no column names", file=file, line=header_line)
        notes = []
        if empty:
            # e.g. a trailing delimiter written by spreadsheet or logger software
            names_raw = [c or f"(column {i + 1})" for i, c in enumerate(names_raw)]
            notes.append(f"header column(s) {', '.join(str(i + 1) for i in empty)} have no "
                         "name; called '(column N)'")
        names = unique_names(names_raw)

        # Optional unit row: the next meaningful line, if none of its cells is a number.
        units = None
        body_idx = 1
        unit_text = None
        if len(meaningful) > 1:
            cells = split_header(meaningful[1][2], delim)
            if cells and not any(_is_number(c) for c in cells if c):
                if len(cells) > len(names):
                    raise InputError(f"unit row has {len(cells)} cells but the header has "
                                     f"{len(names)} columns", file=file, line=meaningful[1][0])
                units = [c or None for c in cells] + [None] * (len(names) - len(cells))
                unit_text = meaningful[1][2]
                body_idx = 2
        if len(meaningful) <= body_idx:
            raise InputError("no data rows after the header", file=file, line=header_line)
        body_off = meaningful[body_idx][1]
        widths = {len(split_header(t, delim)) for _, _, t in meaningful[body_idx:]}
        if len(widths) == 1 and widths != {len(names)} and not empty:
            w = widths.pop()
            rows = "row has" if len(meaningful) == body_idx + 1 else "rows have"
            raise InputError(f"the header row names {len(names)} column(s) but the data {rows} "
                             f"{w} value(s) (line {meaningful[body_idx][0]} on): a column name "
                             f"{'missing' if w > len(names) else 'too many'} in the header?",
                             file=file, line=header_line)
        dup = {n: [i + 1 for i, m in enumerate(names_raw) if m == n] for n in names_raw}
        duplicates = {n: cols for n, cols in dup.items() if len(cols) > 1}
        if duplicates:
            notes.append("the header names " + "; ".join(
                f"{n!r} {len(c)} times (columns {', '.join(map(str, c))}: read as "
                + ", ".join(repr(x) for x in ([n] + [f"{n}.{k}" for k in range(1, len(c))]))
                + ")" for n, c in duplicates.items()))

        if delim == ";" and decimal == ".":
            # semicolons between the values and commas inside them: the European spreadsheet
            # export; the numbers then use a decimal comma (a point would be a plain number)
            sample = [c for _, _, line in meaningful[body_idx:body_idx + 5]
                      for c in split_header(line, ";") if c]
            if sample and any(_DECIMAL_COMMA_NUMBER.match(c) for c in sample) and not any(
                    "." in c for c in sample):
                decimal = ","
                notes.append("values separated by ';' with decimal commas: read with decimal "
                             "','")
        t = cls(file=file, names=names, units=units, delimiter=delim, decimal=decimal,
                header_line=header_line, notes=notes, duplicates=duplicates)
        t._buf = buf
        t._body_offset = body_off
        t._header_text, t._unit_text = header_text, unit_text
        return t

    def _find_repeats(self) -> bool:
        """Find copies of the header (and unit row) further down: restart segments.

        Only called after a parse failure (a header row is not numeric), so that files without
        restarts pay nothing. Returns True when copies were found (and are now skipped).
        """
        header_text, unit_text = self._header_text, self._unit_text
        if header_text is None or self._skip_offsets.size:
            return False
        buf, off = self._buf, self._body_offset
        hdr = header_text.strip().encode("utf-8", "replace")
        offsets = []
        if buf.find(hdr, off) >= 0:
            pat = rb"(?m)^[ \t]*" + re.escape(hdr) + rb"[ \t]*\r?$"
            offsets = [m.start() for m in re.finditer(pat, buf[off:])]
        skip = list(offsets)
        if unit_text is not None:
            u = unit_text.strip().encode("utf-8", "replace")
            if buf.find(u, off) >= 0:
                pat = rb"(?m)^[ \t]*" + re.escape(u) + rb"[ \t]*\r?$"
                skip += [m.start() for m in re.finditer(pat, buf[off:])]
        self._skip_offsets = np.sort(np.asarray(skip, dtype=np.int64) + off)
        if offsets:
            data_offsets = self._data_line_offsets()
            rows = np.searchsorted(data_offsets, np.asarray(offsets, np.int64) + off)
            self.segment_rows = sorted(set(int(r) for r in rows if 0 < r < data_offsets.size))
            self.notes.append(f"the header row is repeated {len(offsets)} time(s) further down: "
                              "read as restart segment(s) appended to the file")
        if skip:
            self._body = None  # rebuild without the repeated rows
        return bool(skip)

    # -- line numbers ----------------------------------------------------------------
    def _data_line_offsets(self) -> np.ndarray:
        starts, kind = line_classes(self._buf)
        keep = (starts >= self._body_offset) & (kind == 2)
        if self._skip_offsets.size:
            keep &= ~np.isin(starts, self._skip_offsets)
        self._row_lines = np.flatnonzero(keep) + 1
        return starts[keep]

    def row_lines(self) -> np.ndarray:
        """1-based file line number of every data row (vectorised; computed on first use)."""
        if self._row_lines is None:
            self._data_line_offsets()
        return self._row_lines

    def lines_later(self, reread: Callable[[], bytes] | None = None
                    ) -> Callable[[], np.ndarray]:
        """:meth:`row_lines` as a callable that holds no text of the file.

        A loaded record keeps this to name the line of a sample in a message (rare); holding
        the table itself would keep the whole file text with every record (the size of the
        file, more than its samples). The text is read again when a line is asked for:
        ``reread()`` (default: the file, by :func:`read_bytes`), which must give the same
        bytes as the table was built from (a file changed since gives no line numbers). A
        table whose lines are known already, or that was not read from a regular file,
        answers as :meth:`row_lines` does.
        """
        if self._row_lines is not None:
            known = self._row_lines
            return lambda: known
        if reread is None:
            if not Path(self.file).is_file():
                return self.row_lines
            file = self.file
            reread = lambda: read_bytes(file)  # noqa: E731
        size, off, skips = len(self._buf), self._body_offset, self._skip_offsets
        cache: list = []

        def lines() -> np.ndarray:
            if not cache:
                try:
                    buf = reread()
                except InputError:
                    buf = b""
                if len(buf) != size:  # (not the text the table was read from)
                    cache.append(np.zeros(0, dtype=np.int64))
                else:
                    starts, kind = line_classes(buf)
                    keep = (starts >= off) & (kind == 2)
                    if skips.size:
                        keep &= ~np.isin(starts, skips)
                    cache.append(np.flatnonzero(keep) + 1)
            return cache[0]

        return lines

    # -- parsing -----------------------------------------------------------------------
    def _prepared_body(self) -> bytes:
        if self._body is not None:
            return self._body
        body = memoryview(self._buf)[self._body_offset:]  # no copy on the fast path
        if self._skip_offsets.size:
            # Drop repeated header/unit rows (rare: restarts appended to one file).
            starts, _ = line_classes(self._buf)
            a = np.frombuffer(self._buf, np.uint8)
            keep = np.ones(len(a), dtype=bool)
            nl = np.flatnonzero(a == 10)
            for s in self._skip_offsets:
                e = nl[np.searchsorted(nl, s)] + 1 if np.searchsorted(nl, s) < nl.size else len(a)
                keep[s:e] = False
            body = a[self._body_offset:][keep[self._body_offset:]].tobytes()
        at = self._comment_at
        if at is None:
            at = self._buf.find(b"#", self._body_offset)
        if at >= 0:
            body = re.sub(rb"(?m)^[ \t]*#[^\n]*(?:\n|$)", b"", body)
        self._direct = None
        if self.delimiter is None:
            nl = bytes(body[:4096]).find(b"\n")
            first = bytes(body[: nl if nl >= 0 else 4096])
            first = first.strip()
            ncol = len(self.names)
            if self._exact_blanks:
                sep = None
            elif first.count(b"\t") == ncol - 1:
                sep = "\t"  # OpenFOAM: tabs between values (padding blanks are trimmed)
            elif b"\t" not in first and first.count(b" ") == ncol - 1:
                sep = " "  # numpy.savetxt: one space between values
            else:
                sep = None
            if sep is not None:
                # the parser splits at that blank and trims the numbers; a row it cannot read
                # that way is read again after the exact conversion
                self._direct = sep
            else:
                if self.decimal == ",":
                    # between blank-separated values a comma can only be a decimal mark: make
                    # it a point so that the blanks can become the commas the parser splits at
                    body = bytes(body).replace(b",", b".")
                    self._points = True
                body = blanks_to_commas(body)
        self._body = body
        return body

    def _drop_blank_lines(self) -> bool:
        """Remove lines holding only blanks (pyarrow skips only truly empty lines)."""
        body = self._prepared_body()
        if re.search(rb"(?m)^[ \t]+\r?$", body) is None:
            return False
        self._body = re.sub(rb"(?m)^[ \t]+\r?(?:\n|$)", b"", body)
        return True

    @property
    def arrow_delimiter(self) -> str:
        if self.delimiter is not None:
            return self.delimiter
        return self._direct if self._direct is not None else ","

    def parse(self, columns: list[str]) -> dict[str, np.ndarray]:
        """Parse the named columns as float64 (empty cells and ``nan`` become NaN).

        Raises
        ------
        InputError
            A row with the wrong number of fields, or a cell that is not a number (with the
            line, column and text), or no data rows.
        """
        # deferred: pyarrow (~0.3 s) is imported when a table is parsed, not with the module
        import pyarrow as pa
        import pyarrow.csv as pacsv

        cols = list(dict.fromkeys(columns))
        # Blocks of ~1 MB let pyarrow parse in parallel (as pandas' pyarrow engine does).
        ro = pacsv.ReadOptions(column_names=self.names, block_size=1 << 20)
        # decimal_point is only set for a decimal comma: giving "." explicitly makes pyarrow
        # take a parser about twice as slow (pyarrow 26).
        def options():
            body = self._prepared_body()
            # (the exact blank conversion turned decimal commas into points)
            extra = ({"decimal_point": ","} if self.decimal == "," and
                     not self._points else {})
            po = pacsv.ParseOptions(delimiter=self.arrow_delimiter, quote_char='"',
                                    ignore_empty_lines=True)
            # splitting at single blanks, an empty cell means a doubled blank: not a NaN.
            # The parser reads nan/NaN/-nan/inf itself; the missing-value words are only
            # matched (a lookup per cell, ~10 % of the parse) after a failure without them.
            nulls = NULL_VALUES if self._all_nulls else [""]
            if self._direct is not None:
                nulls = [v for v in nulls if v]
            co = pacsv.ConvertOptions(column_types={c: pa.float64() for c in cols},
                                      include_columns=cols, null_values=nulls,
                                      strings_can_be_null=True, quoted_strings_can_be_null=True,
                                      **extra)
            return body, po, co

        # A comment line cannot pass a parse that makes the first field of every line a number
        # ('#...' is no number and no missing-value word): with the first column among those
        # parsed, the file is searched for '#' (a pass over all of it) only after a failure,
        # and then parsed as before.
        unsearched = self._comment_at is None and self._body is None and self.names[0] in cols
        if unsearched:
            self._comment_at = -1
        attempt = 0
        while True:
            body, po, co = options()
            try:
                tbl = pacsv.read_csv(pa.BufferReader(pa.py_buffer(body)),
                                     read_options=ro, parse_options=po, convert_options=co)
                break
            except (pa.ArrowInvalid, pa.ArrowTypeError) as exc:
                if unsearched:  # look for comment lines, then as if none had been skipped
                    unsearched = False
                    self._comment_at, self._body = None, None
                    continue
                if not self._all_nulls:  # a missing-value word (NA, null, ...): read again
                    self._all_nulls = True
                    continue
                if self._direct is not None:  # the exact blank conversion, then as before
                    self._exact_blanks, self._body = True, None
                    continue
                # Optimistic fast path: lines of blanks are rare, so they are only looked for
                # (and removed) after a failure.
                attempt += 1
                if attempt < 3 and (self._find_repeats() | self._drop_blank_lines()):
                    continue
                self._diagnose(cols, exc)
                raise  # _diagnose always raises
        out = {}
        for c in cols:
            out[c] = np.asarray(tbl.column(c).to_numpy(), dtype=np.float64)
        if tbl.num_rows == 0:
            raise InputError("no data rows after the header", file=self.file,
                             line=self.header_line)
        return out

    def parse_text(self, columns: list[str]) -> dict[str, list]:
        """The named columns as text cells (stripped; empty cells and :data:`NULL_VALUES` are
        None), one entry per data row in the order of :meth:`row_lines` (summary tables: kind
        and label columns).

        Raises
        ------
        InputError
            A row with the wrong number of fields, or no data rows.
        """
        import pyarrow as pa  # deferred, as in parse
        import pyarrow.csv as pacsv

        cols = list(dict.fromkeys(columns))
        po = pacsv.ParseOptions(delimiter=self.arrow_delimiter, quote_char='"',
                                ignore_empty_lines=True)
        co = pacsv.ConvertOptions(column_types={c: pa.string() for c in self.names},
                                  include_columns=cols, null_values=NULL_VALUES,
                                  strings_can_be_null=True, quoted_strings_can_be_null=True)
        for attempt in (0, 1):
            try:
                tbl = pacsv.read_csv(pa.BufferReader(pa.py_buffer(self._prepared_body())),
                                     read_options=pacsv.ReadOptions(column_names=self.names),
                                     parse_options=po, convert_options=co)
                break
            except (pa.ArrowInvalid, pa.ArrowTypeError) as exc:
                if attempt == 0 and self._drop_blank_lines():
                    continue
                self._diagnose([], exc)  # rows of the wrong width; text cells need no check
                raise
        if tbl.num_rows == 0:
            raise InputError("no data rows after the header", file=self.file,
                             line=self.header_line)
        return {c: [None if v is None or not v.strip() else v.strip()
                    for v in tbl.column(c).to_pylist()] for c in cols}

    def _diagnose(self, cols: list[str], exc: Exception) -> None:
        """Turn a pyarrow parse failure into an InputError with line, column and text."""
        import pyarrow as pa  # deferred, as in parse
        import pyarrow.csv as pacsv

        body = bytes(self._prepared_body())
        n = len(self.names)
        d = self.arrow_delimiter.encode()
        # 1. Rows with the wrong number of fields (counting delimiters outside quotes is enough
        #    for numeric data; a quoted cell is only used for the error path below).
        a = np.frombuffer(body, np.uint8)
        nl = np.flatnonzero(a == 10)
        starts = np.concatenate(([0], nl + 1))
        ends = np.append(nl, len(a))
        nonempty = np.array([True] * starts.size)
        nonempty &= ends > starts
        if b'"' not in body:
            dpos = np.flatnonzero(a == d[0])
            per_line = np.bincount(np.searchsorted(starts, dpos, side="right") - 1,
                                   minlength=starts.size)
            # lines of only "\r" count as empty
            lengths = ends - starts
            only_cr = (lengths == 1) & (a[np.minimum(starts, len(a) - 1)] == 13)
            nonempty &= ~only_cr
            bad = np.flatnonzero(nonempty & (per_line != n - 1))
            if bad.size:
                k = int(bad[0])
                row = int(np.count_nonzero(nonempty[:k]))
                got = int(per_line[k]) + 1
                raise InputError(f"row has {got} value(s) but the header has {n} columns",
                                 file=self.file, line=self._line_of(row))
        # 2. Cells that are not numbers.
        try:
            tbl = pacsv.read_csv(
                pa.BufferReader(body),
                read_options=pacsv.ReadOptions(column_names=self.names),
                parse_options=pacsv.ParseOptions(delimiter=self.arrow_delimiter,
                                                 quote_char='"', ignore_empty_lines=True),
                convert_options=pacsv.ConvertOptions(
                    column_types={c: pa.string() for c in cols}, include_columns=cols,
                    null_values=NULL_VALUES, strings_can_be_null=True))
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            raise InputError(f"cannot parse the data rows: {exc}", file=self.file) from None
        # deferred: pandas only to diagnose a file that does not parse
        import pandas as pd

        first_bad = None
        for c in cols:
            s = tbl.column(c).to_pandas()
            txt = s.str.strip()
            conv = txt.str.replace(",", ".", regex=False) if self.decimal == "," else txt
            num = pd.to_numeric(conv, errors="coerce")
            badmask = num.isna() & s.notna()
            if badmask.any():
                i = int(np.flatnonzero(badmask.to_numpy())[0])
                if first_bad is None or i < first_bad[0]:
                    first_bad = (i, c, str(s.iloc[i]))
        if first_bad is not None:
            i, c, text = first_bad
            hint = ""
            if self.decimal == "." and _DECIMAL_COMMA_NUMBER.match(text):
                hint = (" (numbers with a decimal comma? say decimal = \",\" in the "
                        "campaign's [format] table or on the run)")
            raise InputError(f"not a number: {text!r}{hint}", file=self.file,
                             line=self._line_of(i), column=c)
        raise InputError(f"cannot parse the data rows: {exc}", file=self.file)

    def _line_of(self, row: int) -> int | None:
        lines = self.row_lines()
        return int(lines[row]) if 0 <= row < lines.size else None


def _attach_units(names: list[str], rest: list[tuple[int, int, str]], delim) -> list[str]:
    """Whitespace header ``t [s] Fy [kN]``: glue unit groups to their names when that makes the
    header as wide as the data rows."""
    widths = [len(split_header(t, delim)) for _, _, t in rest]
    data_w = next((w for (_, _, t), w in zip(rest, widths)
                   if all(_is_number(c) for c in split_header(t, delim))), None)
    if data_w is None or data_w == len(names):
        return names
    glued: list[str] = []
    for c in names:
        if glued and c[:1] in "[(" and c[-1:] in "])" and glued[-1][-1:] not in "])":
            glued[-1] = f"{glued[-1]} {c}"
        else:
            glued.append(c)
    return glued if len(glued) == data_w else names


def unique_names(names: list[str]) -> list[str]:
    """Column names made unique as pandas makes them: a repeated name gets ``.1``, ``.2`` ..."""
    seen: dict[str, int] = {}
    out = []
    for n in names:
        if n in seen:
            seen[n] += 1
            out.append(f"{n}.{seen[n]}")
        else:
            seen[n] = 0
            out.append(n)
    return out
