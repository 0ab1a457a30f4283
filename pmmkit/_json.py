"""JSON in and out: strict-JSON copies of results (numpy values, paths, non-finite floats) and
the one reader of a JSON file pmmkit wrote (a model file, derivatives.json, indices.json ...).

Kept apart from :mod:`pmmkit.derivatives.files` (which needs pandas and the analysis) so that a
command such as ``pmmkit simulate`` or ``pmmkit report`` reads and writes its JSON without
importing them.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path

from pmmkit.errors import InputError
from pmmkit.limits import read_input_text

__all__ = ["json_ready", "read_json_object"]


def json_ready(obj):
    """A copy of ``obj`` that strict JSON accepts (``json.dumps(..., allow_nan=False)``).

    Mappings become dicts with str keys, tuples and lists lists, numpy arrays and scalars
    (``np.bool_`` included) Python values, Paths str, non-finite floats None. The one JSON
    helper of pmmkit: results, model files, indices and reports all go through it.
    """
    # the exact builtin types first, by identity: a results file holds ~1e5-1e6 of them (a
    # campaign's derivatives.json: 0.6 s in the isinstance chain below, 0.2 s this way)
    t = type(obj)
    if t is float:
        return obj if math.isfinite(obj) else None
    if t is str or t is int or t is bool or obj is None:
        return obj
    if t is dict or isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return _sequence(obj)
    if isinstance(obj, float):  # np.float64 too (a float subclass)
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    # numpy values exist only once numpy is imported: a command that never imports it (pmmkit
    # report) does not pay for it here
    np = sys.modules.get("numpy")
    if np is not None:
        if isinstance(obj, np.ndarray):
            return json_ready(obj.tolist())  # (Python values, nested lists)
        if isinstance(obj, np.floating):
            return float(obj) if math.isfinite(obj) else None
        if isinstance(obj, np.integer):
            return int(obj)
        if isinstance(obj, np.generic):  # np.bool_, np.str_ ...
            return json_ready(obj.item())
    return obj


def _sequence(seq) -> list:
    """:func:`json_ready` of the items of a list or tuple: floats and the other plain values
    in the loop itself (one call per nested container, not per number)."""
    out = []
    append, isfinite = out.append, math.isfinite
    for v in seq:
        t = type(v)
        if t is float:
            append(v if isfinite(v) else None)
        elif t is str or t is int or t is bool or v is None:
            append(v)
        else:
            append(json_ready(v))
    return out


def read_json_object(path: str | Path, what: str) -> dict:
    """The JSON object a file holds: a bounded regular UTF-8 file
    (:func:`pmmkit.limits.read_input_text`) with one JSON object.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is, for the messages ("model file", "derivatives JSON file" ...).

    Raises
    ------
    InputError
        Not readable, not valid JSON (naming the line and column), nested too deeply, or not
        one object.
    """
    path = Path(path)
    text = read_input_text(path, what)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", file=path, line=exc.lineno,
                         column=exc.colno) from None
    except RecursionError:
        raise InputError(f"not a {what}: JSON nested too deeply", file=path) from None
    if not isinstance(data, dict):
        raise InputError(f"a {what} holds one JSON object", file=path)
    return data
