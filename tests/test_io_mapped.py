"""The memory-mapped read of a record file (:func:`pmmkit.io.text.read_mapped`) stands for the
copied read (:func:`pmmkit.io.text.read_bytes`): the same bytes, the same records from every
text variant the loader accepts, the same messages, and no mapping left once a record is loaded.
"""

from __future__ import annotations

import gc
import mmap
import os
import time
from pathlib import Path

import numpy as np
import pytest

import pmmkit.io.load as load_module
from pmmkit.errors import InputError
from pmmkit.io import load_record
from pmmkit.io.text import TextTable, read_bytes, read_mapped

IO = Path(__file__).resolve().parent / "data" / "io"

#: name -> file bytes: the variants of a text record (and of its errors)
VARIANTS = {
    "comma": b"time,Fx,Fy,Mz\n0,1,2,3\n0.1,1.5,2.5,3.5\n0.2,2,3,4\n",
    "no_final_newline": b"time,Fx\n0,1\n0.1,2",
    "crlf": b"time,Fx,Fy\r\n0,1,2\r\n0.1,1.5,2.5\r\n",
    "bom": b"\xef\xbb\xbftime,Fx\n0,1\n0.1,2\n",
    "cr_only": b"time,Fx\r0,1\r0.1,2\r0.2,3\r",
    "tabs": b"time\tFx\tFy\n0\t1\t2\n0.1\t1.5\t2.5\n",
    "title_and_comments": b"# run 12\n\n# rig A\ntime,Fx\n0,1\n# paused\n0.1,2\n\n0.2,3\n",
    "unit_row": b"time,Fx,Mz\ns,kN,kN m\n0,1,2\n0.1,1.5,2.5\n",
    "semicolon_decimal_comma": b"time;Fx;Fy\n0,0;1,5;-2,25\n0,1;1,75;-2,5\n",
    "whitespace": b"  t    X     Y\n  0    1.5   2\n  0.1  1.75  2.5\n",
    "single_blanks": b"t X Y\n0 1.5 2\n0.1 1.75 2.5\n",
    "fortran_d": b"time,Fx\n0,1.5D+00\n0.1,2.5D-01\n",
    "quoted": b'"time","Fx"\n"0","1"\n"0.1","2"\n',
    "missing_words": b"time,Fx,Fy\n0,1,NA\n0.1,2,3\n0.2,,4\n0.3,null,5\n0.4,6,7\n",
    "duplicate_times": b"time,Fx\n0,1\n0.1,2\n0.1,3\n0.2,4\n",
    "restart": b"time,Fx\ns,N\n0,1\n1,2\n2,3\ntime,Fx\ns,N\n1.5,20\n2.5,30\n",
    "blank_lines_of_blanks": b"time,Fx\n0,1\n   \n0.1,2\n",
    "latin1_unit": b"time,psi\ns,\xb0\n0,1\n0.1,2\n",
    "commented_rows": b"time,Fx,Fy\n0,1,2\n#0.05,9,9\n  # 0.06,9,9\n0.1,1.5,2.5\n",
    "commented_rows_first_column_unmapped": b"idx,time,Fx\n0,0,1\n#1,0.1,2\n2,0.2,3\n",
    "hash_in_a_quoted_cell": b'time,Fx,note\n0,1,"#1"\n0.1,2,"a # b"\n',
    "commented_rows_whitespace": b"t X Y\n0 1.5 2\n# 0.05 9 9\n0.1 1.75 2.5\n",
    # errors
    "backwards": b"# c\ntime,Fx\n0,1\n0.5,2\n# d\n0.4,3\n",
    "not_a_number": b"time,Fx,Fy\ns,N,N\n0,1,2\n0.1,1.1,oops\n",
    "wrong_width": b"time,Fx,Fy\n0,1,2\n0.1,1.1\n",
    "no_header": b"0,1\n0.1,2\n",
    "only_comments": b"# a\n# b\n",
    "blank": b"  \n\n",
    "empty": b"",
    "nul": b"time,Fx\n0,1\n0.1,\x002\n",
    "utf16": "time,Fx\n0,1\n".encode("utf-16"),
    "zip": b"PK\x03\x04" + b"\x00" * 40,
}


def _outcome(path: Path):
    """What load_record gives: the record's arrays and provenance, or the error's words."""
    try:
        rec = load_record(path)
    except InputError as exc:
        return ("error", str(exc), exc.file, exc.line, exc.column)
    p = rec.provenance
    return ("record", rec.time.tobytes(),
            {k: v.tobytes() for k, v in rec.channels.items()},
            (p.layout, p.columns, p.source_units, p.segments, p.duplicates_dropped,
             p.nan_rows, p.notes, p.time_unit))


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_a_mapped_file_loads_as_the_copied_read_does(tmp_path, monkeypatch, name):
    f = tmp_path / f"{name}.csv"
    f.write_bytes(VARIANTS[name])
    got = _outcome(f)
    # the reference: the same loader on the bytes read_bytes copies
    monkeypatch.setattr(load_module, "read_mapped", read_bytes)
    assert got == _outcome(f)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_read_mapped_gives_the_bytes_and_errors_of_read_bytes(tmp_path, name):
    f = tmp_path / f"{name}.csv"
    f.write_bytes(VARIANTS[name])
    try:
        want = read_bytes(f)
    except InputError as exc:
        with pytest.raises(InputError) as got:
            read_mapped(f)
        assert (str(got.value), got.value.line) == (str(exc), exc.line)
    else:
        assert bytes(read_mapped(f)) == want


@pytest.mark.parametrize("path", sorted(p for p in IO.iterdir() if p.is_file()),
                         ids=lambda p: p.name)
def test_the_test_records_load_the_same_mapped(monkeypatch, path):
    got = _outcome(path)
    monkeypatch.setattr(load_module, "read_mapped", read_bytes)
    assert got == _outcome(path)


def test_read_mapped_refuses_what_read_bytes_refuses(tmp_path):
    for path in (tmp_path / "missing.csv", tmp_path):
        with pytest.raises(InputError) as want:
            read_bytes(path)
        with pytest.raises(InputError) as got:
            read_mapped(path)
        assert str(got.value) == str(want.value)


def test_a_large_mapped_file_parses_in_blocks(tmp_path, monkeypatch):
    # several of the parser's 1 MB blocks, and a restart segment and a comment after them
    rng = np.random.default_rng(3)
    n = 150_000
    t = np.arange(n) * 0.01
    fx = np.round(rng.normal(0, 10, n), 6)
    rows = "\n".join(f"{a:.2f},{b!r}" for a, b in zip(t.tolist(), fx.tolist()))
    f = tmp_path / "big.csv"
    f.write_text("time,Fx\n" + rows + "\n# pause\ntime,Fx\n1490,1\n1500,2\n")
    got = _outcome(f)
    monkeypatch.setattr(load_module, "read_mapped", read_bytes)
    assert got == _outcome(f)
    assert got[0] == "record", got
    assert np.frombuffer(got[1], np.float64).size == int(np.sum(t < 1490)) + 2


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc/self/maps")
def test_a_loaded_record_keeps_no_mapping_of_its_file(tmp_path):
    f = tmp_path / "run.csv"
    f.write_text("time,Fx\n" + "\n".join(f"{i * 0.1:.1f},{i}" for i in range(5000)) + "\n")
    rec = load_record(f)
    # the record holds no reference to the map; pyarrow's reader threads may let go of their
    # view of it a moment after read_csv returns (seen once in CI, on a busy machine)
    name, deadline = os.fspath(f.resolve()), time.monotonic() + 10.0
    while name in Path("/proc/self/maps").read_text() and time.monotonic() < deadline:
        gc.collect()
        time.sleep(0.02)
    assert name not in Path("/proc/self/maps").read_text()
    # a message that names a line reads the file again
    assert rec.provenance.line_at(0.2) == 4


def test_a_plain_text_file_is_mapped_not_copied(tmp_path):
    f = tmp_path / "run.csv"
    f.write_bytes(VARIANTS["comma"])
    got = read_mapped(f)
    assert isinstance(got, mmap.mmap)
    assert got[:] == read_bytes(f)
    # what read_bytes rewrites is read by it
    for name in ("bom", "cr_only"):
        f.write_bytes(VARIANTS[name])
        assert isinstance(read_mapped(f), bytes)


def _parsed(table: TextTable, cols):
    try:
        got = table.parse(cols)
    except InputError as exc:
        return ("error", str(exc), exc.line, exc.column)
    return ("columns", {c: v.tobytes() for c, v in got.items()})


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_the_parse_without_the_comment_search_reads_what_the_search_reads(tmp_path, name):
    # TextTable.parse skips its search for '#' when the first column is parsed (a comment line
    # would fail that parse); the reference searches first, as before
    f = tmp_path / f"{name}.csv"
    f.write_bytes(VARIANTS[name])
    try:
        names = TextTable.from_file(f).names
    except InputError:
        return  # (refused before any parse)
    for cols in (names, names[1:], names[:1]):
        if cols:
            a, b = TextTable.from_file(f), TextTable.from_file(f)
            b._comment_at = b._buf.find(b"#", b._body_offset)
            assert _parsed(a, cols) == _parsed(b, cols), cols
