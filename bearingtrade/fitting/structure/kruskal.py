"""Kruskal-Wallis H test of the residual grouped by one column, with Spearman's rho for the direction.

Kruskal, W. H. & Wallis, W. A. (1952). Use of ranks in one-criterion variance analysis. JASA 47, 583-621.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .constants import DISCRETE_LEVELS, KRUSKAL_BINS
from .kernels import _average_ranks, _levels, _pearson


def kruskal_test(x: ArrayLike, resid: ArrayLike) -> dict[str, Any] | str:
    """Kruskal-Wallis H test of the residual grouped by one column, with Spearman's rho.

    Parameters
    ----------
    x : array_like
        The grouping column [its own unit], n values.
    resid : array_like
        Standardized residual [-], n values.

    Returns
    -------
    dict or str
        The finding (``statistic`` = H corrected for ties, chi-square with groups - 1
        degrees of freedom; ``groups``, ``binned``, ``spearman_rho``), or the reason the
        test is meaningless here.

    Notes
    -----
    Kruskal & Wallis (1952). Groups as in the first release: the distinct
    values of x when there are at most 10, else ``min(10, max(3, n // 8))`` quantile bins
    (empty bins dropped). Needs n >= 6 and at least one group with two rows (with one
    row per group H is fixed at n - 1 and says nothing). Spearman's rho (Pearson on
    average ranks) gives the direction; it is None when undefined.
    """
    x = np.asarray(x, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    return _kruskal(x, r, _levels(x), rank_data(r))


def rank_data(r: np.ndarray) -> tuple[np.ndarray, tuple]:
    """(average ranks, levels) of the residual: computed once per family, shared by every column's test."""
    lev = _levels(r)
    return _average_ranks(*lev), lev


def _kruskal(x: np.ndarray, r: np.ndarray, x_levels: tuple, r_rank_data: tuple) -> dict[str, Any] | str:
    """:func:`kruskal_test` on the column's levels and the residual's :func:`rank_data`, computed by the caller."""
    from scipy import special
    n = r.size
    xu, xinv, xcnt = x_levels
    if xu.size < 2:
        return "the column does not vary"
    if n < 6:
        return f"only {n} rows (Kruskal-Wallis needs at least 6)"
    r_ranks, (ru, _, rcnt) = r_rank_data
    if ru.size < 2:
        return "the residual is constant"
    binned = xu.size > DISCRETE_LEVELS
    if binned:
        k = int(min(KRUSKAL_BINS, max(3, n // 8)))
        edges = np.quantile(x, np.linspace(0.0, 1.0, k + 1))
        g = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, k - 1)
    else:
        g = xinv
    counts = np.bincount(g)
    sums = np.bincount(g, weights=r_ranks)
    used = counts > 0
    k_used = int(used.sum())
    if k_used < 2:
        return "the column falls into a single group"
    if k_used >= n:
        return "every group holds a single row"
    tie = 1.0 - float(np.sum(rcnt.astype(float) ** 3 - rcnt)) / (float(n) ** 3 - n)
    h = (12.0 / (n * (n + 1.0)) * float(np.sum(sums[used] ** 2 / counts[used])) - 3.0 * (n + 1)) / tie
    h = max(h, 0.0)
    p = float(special.chdtrc(k_used - 1, h))              # chi-square survival
    x_ranks = _average_ranks(xu, xinv, xcnt)
    rho = _pearson(x_ranks, r_ranks)
    return {"statistic": h, "statistic_name": "Kruskal-Wallis H", "p_value": p, "dof": k_used - 1,
            "groups": k_used, "binned": bool(binned), "spearman_rho": rho}

