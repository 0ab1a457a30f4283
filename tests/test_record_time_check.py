"""ForceRecord's strictly-increasing time check (a comparison of neighbours) finds the sample
the differences find: tested against np.diff on times with repeats, steps back, subnormal steps
and huge values."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pmmkit.errors import InputError
from pmmkit.record import ForceRecord


def _reference(t: np.ndarray) -> int | None:
    bad = np.flatnonzero(np.diff(t) <= 0)
    return int(bad[0]) if bad.size else None


@pytest.mark.parametrize("seed", range(20))
def test_the_first_bad_step_is_the_one_the_differences_find(seed):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(1e-3, 1e-2, 200))
    if seed % 4 == 1:
        t[rng.integers(1, 200)] = t[rng.integers(0, 199)]  # a repeat or a step back
    elif seed % 4 == 2:
        i = int(rng.integers(1, 199))
        t[i + 1] = np.nextafter(t[i], np.inf) if seed % 8 == 2 else t[i]
    elif seed % 4 == 3:
        t = np.array([-1e308, 0.0, 5e-324, 1e-323, 1e308, 1.7e308]) * rng.choice([1, -1])
    want = _reference(t)
    if want is None:
        assert ForceRecord(time=t, channels={"X": np.zeros(t.size)}).n_samples == t.size
    else:
        where = re.escape(f"at sample {want + 1}: t = {t[want]:.9g} s")
        with pytest.raises(InputError, match=where):
            ForceRecord(time=t, channels={"X": np.zeros(t.size)})


def test_a_repeated_time_is_refused_with_the_sample():
    with pytest.raises(InputError, match=r"not strictly increasing at sample 2: t = 1 s then 1 s"):
        ForceRecord(time=np.array([0.0, 1.0, 1.0, 2.0]), channels={})
