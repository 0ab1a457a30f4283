"""Quantiles of the normal, t and F distributions, each computed once per argument.

The analysis asks for the same few quantiles thousands of times (a whiteness test per fitted
channel, an F quantile per coefficient estimate, a t quantile per derivative row), and one
``scipy.stats`` quantile costs ~0.1 ms in its argument checks. The cached value is the one
``scipy.stats`` returns for the same arguments, so every number stays the same.
"""

from __future__ import annotations

from functools import lru_cache

__all__ = ["norm_ppf", "t_ppf", "f_ppf"]


@lru_cache(maxsize=None)
def norm_ppf(q: float) -> float:
    """``scipy.stats.norm.ppf(q)`` (cached).

    Parameters
    ----------
    q : float
        Lower-tail probability.

    Returns
    -------
    float
    """
    from scipy import stats  # deferred: ~0.3 s to import, unused by a table read

    return float(stats.norm.ppf(q))


@lru_cache(maxsize=4096)
def t_ppf(q: float, dof: float) -> float:
    """``scipy.stats.t.ppf(q, dof)`` (cached).

    Parameters
    ----------
    q : float
        Lower-tail probability.
    dof : float
        Degrees of freedom.

    Returns
    -------
    float
    """
    from scipy import stats

    return float(stats.t.ppf(q, dof))


@lru_cache(maxsize=4096)
def f_ppf(q: float, dfn: float, dfd: float) -> float:
    """``scipy.stats.f.ppf(q, dfn, dfd)`` (cached).

    Parameters
    ----------
    q : float
        Lower-tail probability.
    dfn, dfd : float
        Degrees of freedom of the numerator and of the denominator.

    Returns
    -------
    float
    """
    from scipy import stats

    return float(stats.f.ppf(q, dfn, dfd))
