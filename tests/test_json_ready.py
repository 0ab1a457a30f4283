"""pmmkit._json.json_ready (the one strict-JSON converter of results, model files and reports):
its fast paths for the builtin types give what the plain isinstance chain gives, on nested
structures of every kind of value it meets."""

from __future__ import annotations

import json
import math
import types
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from hypothesis import given, settings, strategies as st

from pmmkit._json import json_ready


def _reference(obj):
    # the converter as it was before the fast paths (one isinstance chain per value)
    if isinstance(obj, Mapping):
        return {str(k): _reference(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_reference(v) for v in obj]
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.ndarray):
        return _reference(obj.tolist())
    if isinstance(obj, np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.generic):
        return _reference(obj.item())
    return obj


class _Flag(int):  # an int subclass (as IntEnum values are)
    pass


_leaf = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
    st.booleans(), st.none(), st.text(max_size=5),
    st.floats(allow_nan=True, allow_infinity=True).map(np.float64),
    st.floats(width=32, allow_nan=True, allow_infinity=True).map(np.float32),
    st.integers(-2**31, 2**31 - 1).map(np.int32), st.booleans().map(np.bool_),
    st.text(max_size=5).map(lambda s: Path("/tmp") / s),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6).map(np.array),
    st.integers(0, 3).map(_Flag),
)
_tree = st.recursive(_leaf, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.lists(kids, max_size=4).map(tuple),
    st.dictionaries(st.one_of(st.text(max_size=4), st.integers(0, 9)), kids, max_size=4),
    st.dictionaries(st.text(max_size=4), kids, max_size=3).map(OrderedDict),
    st.dictionaries(st.text(max_size=4), kids, max_size=3).map(types.MappingProxyType)),
    max_leaves=30)


def _same(a, b) -> bool:
    # equal values of equal types (True is not 1, 1.0 is not 1)
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


@settings(max_examples=300, deadline=None)
@given(_tree)
def test_json_ready_equals_the_plain_converter(obj):
    got, want = json_ready(obj), _reference(obj)
    assert _same(got, want), (obj, got, want)
    json.dumps(got, allow_nan=False)  # strict JSON


def test_json_ready_on_a_results_like_structure():
    cycles = np.array([[1.0, np.nan], [np.inf, -2.5]])
    obj = {"runs": [{"label": "r1", "values": cycles, "dof": np.int64(7), "ok": np.bool_(True),
                     "se": (0.1, float("nan")), "path": Path("a/b.csv")}], 3: None}
    assert json_ready(obj) == {"runs": [{"label": "r1", "values": [[1.0, None], [None, -2.5]],
                                         "dof": 7, "ok": True, "se": [0.1, None],
                                         "path": "a/b.csv"}], "3": None}
