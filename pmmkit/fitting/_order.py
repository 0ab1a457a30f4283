"""Proven bounds on a percentile of a long array, without sorting or partitioning it.

The screening of a record asks questions such as "is any sample farther from the median than
50 times the spread between the 1st and 99th percentiles?" or "is any time step longer than 10
median steps?". On a healthy record the answer is no by a wide margin, and an exact percentile
(``np.percentile``: a copy and a partition of 1e5 samples, ~1 ms per channel) is more than the
question needs. A bound is enough: a candidate value is taken from the order statistics of a strided
subsample (~2000 samples), and counting the samples below it (one comparison pass) proves it
is on the right side of the exact percentile. When the count does not prove it (a short or
odd record), the bound is -inf or +inf and the caller computes the exact percentile, so a
decision taken on a bound is always the one the exact values give.

``np.percentile(x, q)`` (linear method) lies between the order statistics x_(i) and x_(i+1),
i = floor(q/100 (n-1)); the ranks used here are one wider on each side, so the rounding of
numpy's virtual index does not matter.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["percentile_lower_bound", "percentile_upper_bound"]

#: Samples of the strided subsample the candidate bounds are taken from.
_SUBSAMPLE = 2048


def _ranks(n: int, q: float) -> tuple[int, int]:
    """(lo, hi): 0-based ranks with x_(lo) <= np.percentile(x, q) <= x_(hi) (sorted x)."""
    i = math.floor(q / 100.0 * (n - 1))
    return max(i - 1, 0), min(i + 2, n - 1)


def _candidate(x: np.ndarray, q: float) -> float:
    """The order statistic of the strided subsample nearest its q-th percentile (a partition of
    ~2000 samples; any value serves: the count decides)."""
    sub = x[:: max(1, x.size // _SUBSAMPLE)]
    k = min(max(int(round(min(max(q, 0.0), 100.0) / 100.0 * (sub.size - 1))), 0), sub.size - 1)
    return float(np.partition(sub, k)[k])


def percentile_lower_bound(x: np.ndarray, q: float, margin: float) -> float:
    """A value proven <= ``np.percentile(x, q)``, or -inf.

    Parameters
    ----------
    x : ndarray, 1-D, finite
        The samples.
    q : float
        Percentile, 0..100.
    margin : float
        Percentage points below ``q`` at which the candidate is taken from the subsample (the
        larger, the likelier the proof and the looser the bound).

    Returns
    -------
    float
        c with c <= np.percentile(x, q) (at least ``n - lo`` samples are >= c), else -inf.
    """
    n = x.size
    if n < 4 * _SUBSAMPLE:  # short: no gain over the exact percentile
        return -math.inf
    c = _candidate(x, q - margin)
    lo, _ = _ranks(n, q)
    # x_(lo) >= c  <=>  fewer than lo + 1 samples below c
    return c if int(np.count_nonzero(x < c)) <= lo else -math.inf


def percentile_upper_bound(x: np.ndarray, q: float, margin: float) -> float:
    """A value proven >= ``np.percentile(x, q)``, or +inf (as :func:`percentile_lower_bound`,
    the candidate taken ``margin`` percentage points above ``q``)."""
    n = x.size
    if n < 4 * _SUBSAMPLE:
        return math.inf
    c = _candidate(x, q + margin)
    _, hi = _ranks(n, q)
    # x_(hi) <= c  <=>  at least hi + 1 samples at or below c
    return c if int(np.count_nonzero(x <= c)) >= hi + 1 else math.inf
