"""pmmkit's own tables read without pandas (issue 24: a table-based command's imports).

``read_derivative_records`` and ``read_covariance_csv`` take a plain table
(``pmmkit.derivatives.files.plain_csv``) without pandas and give any other table to the pandas
reader they replaced. Checked here against that reader (``_checked_frame``, the body of
``read_derivatives_csv``; ``JointCovariance.from_frame`` of pandas' ``read_csv``): the same
records, numbers to the bit and messages, on pmmkit-written tables and on hand-made variants
that must take the pandas path.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest

from pmmkit.datasets import dataset_path
from pmmkit.derivatives import files
from pmmkit.derivatives.covariance import JointCovariance
from pmmkit.derivatives.table import DerivativeTable, _plain_covariance, read_covariance_csv
from pmmkit.errors import InputError

SEEDS = [dataset_path("s175_seed", c) for c in ("deep_calm", "shallow_calm", "shallow_waves")]

HEADER = "name,value,std_error,ci_low,ci_high,source,runs,condition"
ROWS = ["Yv,-0.0123,0.0004,-0.0131,-0.0115,pure_sway,sway_1;sway_2,deep calm",
        "Nr,-0.00232,nan,,,pure_yaw,yaw_1,deep calm",
        "Yrv, 1.5e-3 ,0.0001,0.0013,0.0017,yaw_drift,yd_1,deep calm"]


def _same(a, b) -> bool:
    """Records equal, NaN equal to NaN, floats to the bit."""
    if len(a) != len(b):
        return False
    for ra, rb in zip(a, b):
        if ra.keys() != rb.keys():
            return False
        for k in ra:
            x, y = ra[k], rb[k]
            if isinstance(x, float) and isinstance(y, float):
                if not (x == y or (math.isnan(x) and math.isnan(y))):
                    return False
                if x == y and np.signbit(x) != np.signbit(y):
                    return False
            elif x != y or type(x) is not type(y):
                return False
    return True


def _by_pandas(path):
    text = path.read_text(encoding="utf-8")
    return files._checked_frame(text, path).to_dict("records")


@pytest.mark.parametrize("seed", SEEDS, ids=lambda p: p.name)
def test_pmmkit_tables_are_read_without_pandas_as_pandas_reads_them(seed):
    path = seed / "derivatives.csv"
    text = path.read_text(encoding="utf-8")
    plain = files._plain_records(text)
    assert plain is not None  # a table pmmkit wrote is plain
    assert _same(plain, _by_pandas(path))
    assert _same(files.read_derivative_records(path), plain)


def test_a_written_table_round_trips_through_the_plain_reader(tmp_path):
    rng = np.random.default_rng(3)
    names = ["Yv", "Yr", "Nv", "Nr", "Yvvv", "Nvvr", "Xvv", "Xrr", "Yd", "Nd"]
    lines = [HEADER]
    for n in names:
        v = float(rng.standard_normal() * 10.0 ** rng.integers(-6, 0))
        se = abs(v) * 0.05
        lines.append(f"{n},{v!r},{se:.17g},{v - 2 * se:.10g},{v + 2 * se:.6e},pure_sway,"
                     f"a;b,c1")
    p = tmp_path / "derivatives.csv"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert files._plain_records(p.read_text()) is not None
    assert _same(files.read_derivative_records(p), _by_pandas(p))


@pytest.mark.parametrize("text", [
    HEADER + "\n" + "\n".join(ROWS) + "\n",                       # plain
    HEADER + "\n" + "\n".join(ROWS),                              # no final newline
    HEADER.replace(",", " , ") + "\n" + "\n".join(ROWS) + "\n",   # blanks around names
    "name,value\nYv,-0.01\nNr,-.002\n",                           # two columns, '.002'
    HEADER + "\n" + ROWS[0].replace("pure_sway", "NA") + "\n",    # 'NA' is text here
    HEADER + "\n" + ROWS[0].replace("deep calm", '"deep, calm"') + "\n",  # quoted as written
    HEADER + "\n" + ROWS[0].replace("deep calm", '"say ""deep"", calm"') + "\n",
])
def test_plain_variants_agree_with_pandas(tmp_path, text):
    p = tmp_path / "derivatives.csv"
    p.write_text(text, encoding="utf-8")
    assert files._plain_records(text) is not None
    assert _same(files.read_derivative_records(p), _by_pandas(p))


@pytest.mark.parametrize("text", [
    HEADER + "\n" + ROWS[0] + "\n\n" + ROWS[1] + "\n",                 # a blank line
    HEADER + "\r\n" + ROWS[0] + "\r\n",                                # CRLF
    HEADER + "\n" + ROWS[0].replace("Yv", '"Yv"') + "\n",            # quotes not needed
    HEADER + "\n" + ROWS[0].replace("deep calm", '"deep" calm') + "\n",  # quotes inside
    HEADER + "\n" + ROWS[0] + ",extra\n",                              # a long row
    HEADER + "\n" + ",".join(ROWS[0].split(",")[:5]) + "\n",           # a short row
    "name,value,value\nYv,1,2\n",                                      # a repeated column
    "name,value,\nYv,1,\n",                                            # a column without name
    HEADER + "\n" + ROWS[0].replace("-0.0123", "inf") + "\n",          # not finite
    HEADER + "\n" + ROWS[0].replace("0.0004", "1,5") + "\n",           # decimal comma
    HEADER + "\n" + ROWS[0].replace("0.0004", "0x1p-3") + "\n",        # not a decimal
    HEADER + "\n" + ROWS[0].replace("-0.0123", "") + "\n",             # no value
    HEADER + "\n" + ROWS[0].replace("Yv", "Qz") + "\n",                # unknown name
    "name;value\nYv;-0.01\n",                                          # another delimiter
    HEADER + "\n",                                                     # no rows
])
def test_other_tables_take_the_pandas_path_with_its_rows_and_messages(tmp_path, text):
    p = tmp_path / "derivatives.csv"
    p.write_bytes(text.encode("utf-8"))
    assert files._plain_records(p.read_bytes().decode("utf-8")) is None
    try:
        want = files.read_derivatives_csv(p).to_dict("records")
    except InputError as exc:
        with pytest.raises(InputError) as got:
            files.read_derivative_records(p)
        assert str(got.value) == str(exc)
    else:
        assert _same(files.read_derivative_records(p), want)


def test_plain_numbers_parse_to_the_doubles_of_pandas():
    """float() of a plain decimal (what the plain path does) against pd.to_numeric (the pandas
    path of derivatives.csv) and read_csv's parser (covariance.csv)."""
    rng = np.random.default_rng(11)
    x = np.concatenate([rng.standard_normal(40_000) * 10.0 ** rng.integers(-14, 8, 40_000),
                        rng.uniform(-1, 1, 20_000)])
    strs = ([repr(float(v)) for v in x] + [f"{v:.10g}" for v in x] + [f"{v:.17g}" for v in x]
            + [f"{v:.6e}" for v in x] + ["0", "-0", "+1", "1.", ".5", "-0.0", "1E5", "1e-300"])
    assert all(files._DECIMAL.fullmatch(s) for s in strs)
    mine = np.array([files._number(s) for s in strs])
    by_numeric = pd.to_numeric(pd.Series(strs), errors="coerce").to_numpy()
    by_csv = pd.read_csv(io.StringIO("cov\n" + "\n".join(strs) + "\n"))["cov"].to_numpy()
    assert np.array_equal(mine, by_numeric) and np.array_equal(mine, by_csv)
    assert np.array_equal(np.signbit(mine), np.signbit(by_csv))


def _covariance_by_pandas(path) -> JointCovariance:
    frame = pd.read_csv(path, dtype={"name_i": str, "source_i": str, "name_j": str,
                                     "source_j": str}, keep_default_na=False,
                        na_values={"cov": ["", "nan", "NaN"]})
    return JointCovariance.from_frame(frame, path)


def _equal_covariances(a: JointCovariance, b: JointCovariance) -> bool:
    return a.keys == b.keys and np.array_equal(a.matrix, b.matrix, equal_nan=True)


def test_a_written_covariance_is_read_without_pandas_as_pandas_reads_it(tmp_path):
    rng = np.random.default_rng(5)
    A = rng.standard_normal((6, 6)) * 1e-4
    keys = [(n, "pure_sway") for n in ("Yv", "Nv", "Yvvv")] + [(n, "pure_yaw")
                                                               for n in ("Yr", "Nr", "Nrrr")]
    cov = JointCovariance(keys, A @ A.T)
    p = tmp_path / "covariance.csv"
    p.write_text(cov.to_frame().to_csv(index=False, float_format="%.17g"), encoding="utf-8")
    assert _plain_covariance(p) is not None
    got = read_covariance_csv(p)
    assert _equal_covariances(got, _covariance_by_pandas(p))
    assert np.array_equal(got.matrix, cov.matrix)  # 17 digits: the doubles written


@pytest.mark.parametrize("text", [
    'name_i,source_i,name_j,source_j,cov\n"Yv",pure_sway,Yv,pure_sway,1e-6\n',
    "name_i,source_i,name_j,source_j,cov\nYv,pure_sway,Yv,pure_sway, 1e-6\n",
    "name_i,source_i,name_j,source_j\nYv,pure_sway,Yv,pure_sway\n",
    "name_i,source_i,name_j,source_j,cov\nYv,pure_sway,Yv,pure_sway,abc\n",
])
def test_other_covariance_files_take_the_pandas_path(tmp_path, text):
    p = tmp_path / "covariance.csv"
    p.write_text(text, encoding="utf-8")
    assert _plain_covariance(p) is None
    try:
        want = _covariance_by_pandas(p)
    except InputError as exc:
        with pytest.raises(InputError) as got:
            read_covariance_csv(p)
        assert str(got.value) == str(exc)
    else:
        assert _equal_covariances(read_covariance_csv(p), want)


@pytest.mark.parametrize("seed", SEEDS, ids=lambda p: p.name)
def test_a_derivative_table_reads_as_from_its_frame(seed):
    table = DerivativeTable.read(seed)
    frame = DerivativeTable.read(files.read_derivatives_csv(seed / "derivatives.csv"))
    assert [(d.name, d.source, d.runs) for d in table.derivatives] == [
        (d.name, d.source, d.runs) for d in frame.derivatives]
    for a, b in zip(table.derivatives, frame.derivatives):
        assert np.array_equal([a.value, a.std_error, *a.stated_ci],
                              [b.value, b.std_error, *b.stated_ci], equal_nan=True)
    assert table.condition == frame.condition


def test_conditions_are_selected_as_in_a_frame(tmp_path):
    text = HEADER + "\n" + ROWS[0] + "\n" + ROWS[1].replace("deep calm", "shallow") + "\n"
    p = tmp_path / "derivatives.csv"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match="several conditions"):
        DerivativeTable.read(p)
    t = DerivativeTable.read(p, condition="shallow")
    assert [d.name for d in t.derivatives] == ["Nr"] and t.condition == "shallow"
    with pytest.raises(InputError, match="no row has condition 'x'; the table has deep calm, "
                                         "shallow"):
        DerivativeTable.read(p, condition="x")
