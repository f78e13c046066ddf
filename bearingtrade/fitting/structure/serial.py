"""Serial correlation of the residual along one column, within the sweeps that the other columns form.

Blom, G. (1958). Statistical Estimates and Transformed Beta-Variables. Wiley (normal scores).
Durbin, J. & Watson, G. S. (1950). Testing for serial correlation in least squares regression I.
    Biometrika 37, 409-428 (moments of a ratio of quadratic forms in regression residuals).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .constants import SERIAL_MIN_DOF, SERIAL_MIN_PAIRS, SWEEP_MIN_POINTS
from .kernels import _combine, _dense, _levels, _normal_scores


def sweep_groups(x_levels, others: list[tuple[str, tuple]]) -> tuple[np.ndarray, list[str]]:
    """The sweeps of one column: groups of rows that share the values of the other columns.

    Parameters
    ----------
    x_levels : tuple
        ``(unique values, inverse codes, counts)`` of the ordering column.
    others : list of (name, levels)
        The other varying columns and their levels, as for ``x_levels``.

    Returns
    -------
    groups : ndarray of int
        Group code per row (0 .. G-1).
    names : list of str
        The columns that define the groups (empty: the whole data set is one sweep).

    Notes
    -----
    Rows are grouped by every other column. A grouping is accepted when at least half
    the rows lie in groups holding ``SWEEP_MIN_POINTS`` or more distinct values of the
    ordering column; otherwise the other column with the most distinct values (the one
    least like a set of test conditions, for example a temperature that drifts with
    the rotation) is dropped from the key and the rule applied again. With no column
    left, the whole data set is one sweep. So 3 preloads x 40 temperatures are ordered
    by temperature within each preload, and by preload within each temperature.
    """
    _, xinv, _ = x_levels
    n = xinv.size
    kx = int(xinv.max()) + 1 if n else 1
    keep = sorted(others, key=lambda o: o[1][0].size)
    while keep:
        # G groups leave at most 1.5 (n - G) rows in groups of 3 or more rows: need G <= 2n/3
        if 3 * keep[-1][1][0].size > 2 * n:
            keep.pop()
            continue
        g = _combine([lev[1] for _, lev in keep])
        pair = np.sort(g * kx + xinv)
        first = np.ones(n, dtype=bool)
        first[1:] = pair[1:] != pair[:-1]
        distinct = np.bincount(pair[first] // kx, minlength=int(g.max()) + 1)
        if np.sum(distinct[g] >= SWEEP_MIN_POINTS) * 2 >= n:
            return g, [name for name, _ in keep]
        keep.pop()
    return np.zeros(n, dtype=np.int64), []



def serial_correlation(x: ArrayLike, resid: ArrayLike, groups: ArrayLike | None = None) -> dict[str, Any] | str:
    """Pooled lag-1 autocorrelation of the residual ordered by a column, within sweeps.

    Parameters
    ----------
    x : array_like
        The column to order the rows by [its own unit], n values.
    resid : array_like
        Standardized residual [-], one per row, in the rows' own order.
    groups : array_like of int, optional
        Sweep code per row (see :func:`sweep_groups`); default one sweep.

    Returns
    -------
    dict or str
        The finding (``statistic`` = ``lag1``, the pooled lag-1 autocorrelation; ``z``,
        its standardized value; ``lag1_null_mean`` and ``lag1_null_sd``; ``pairs``,
        ``points``, ``sweeps``), or the reason the test is meaningless here.

    Notes
    -----
    1. The residual is replaced by its normal scores within each sweep (module notes).
    2. Rows with the same sweep and the same x (replicates) are collapsed to their mean
       score z_j with weight w_j (their count): ties in x then can neither fake
       correlation (replicates next to each other) nor hide it.
    3. With e_j = sqrt(w_j) (z_j - weighted sweep mean), which has equal variance at
       every point under the null, the statistic is rho = sum e_j e_j+1 / sum e_j^2
       over neighbours in x within a sweep: a Durbin-Watson-type ratio of quadratic
       forms e'Ae / e'e, with e = M v the projection that removes the sweep means.
    4. Under Gaussian white noise its exact mean and variance follow from
       E[rho^k] = E[(v'MAMv)^k] / E[(v'Mv)^k] (the ratio is independent of its
       denominator; Durbin & Watson 1950): mean = tr(MA)/nu and
       E[rho^2] = (tr(MA)^2 + 2 tr(MAMA)) / (nu (nu + 2)), nu = points - sweeps.
       The p-value is two-sided from the normal approximation with those moments
       (a smooth residual makes neighbours alike, rho > 0; a ripple near the sampling
       rate makes them alternate, rho < 0). Centering within sweeps gives the
       familiar mean of about -1/points; the moments include it.
    Sweeps with fewer than ``SWEEP_MIN_POINTS`` distinct x are left out (in a sweep of
    two the centred pair is always anti-correlated whatever the residual). Needs at
    least ``SERIAL_MIN_PAIRS`` pairs and ``SERIAL_MIN_DOF`` degrees of freedom.
    """
    x = np.asarray(x, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    g = np.zeros(r.size, dtype=np.int64) if groups is None else np.asarray(groups).astype(np.int64).ravel()
    return _serial(x, r, g, _levels(x))


def _serial(x: np.ndarray, r: np.ndarray, g: np.ndarray, x_levels: tuple,
            scores: np.ndarray | None = None) -> dict[str, Any] | str:
    """:func:`serial_correlation` on the column's levels and, when the caller has them, the within-sweep
    normal scores of r (they do not depend on the column, so the family computes them once per grouping)."""
    from scipy import special
    xu, xinv, _ = x_levels
    if xu.size < SWEEP_MIN_POINTS:
        return f"the column has only {xu.size} distinct values (the serial test needs {SWEEP_MIN_POINTS})"
    kx = xu.size
    ukey, kinv, _ = _levels(g * kx + xinv)
    pg = ukey // kx
    distinct = np.bincount(pg)
    ok_point = distinct[pg] >= SWEEP_MIN_POINTS
    if not np.any(ok_point):
        return f"no sweep holds {SWEEP_MIN_POINTS} distinct values of the column"
    ok_row = ok_point[kinv]
    rows = np.flatnonzero(ok_row)
    # renumber the sweeps and points that are used
    pinv = _dense(kinv[rows])[0]
    psel_u = np.flatnonzero(ok_point)
    # scores within a sweep do not depend on the other sweeps: those of all rows serve here
    scores = (scores if scores is not None else _normal_scores(r, g))[rows]
    w = np.bincount(pinv).astype(float)
    z = np.bincount(pinv, weights=scores) / w
    pgrp = _dense(pg[psel_u])[0]                                 # sweep of each point, sorted
    m, n_sweeps = z.size, int(pgrp.max()) + 1
    wg = np.bincount(pgrp, weights=w)
    mean_g = np.bincount(pgrp, weights=w * z) / wg
    sw = np.sqrt(w)
    e = sw * (z - mean_g[pgrp])
    q = sw / np.sqrt(wg[pgrp])
    same = pgrp[1:] == pgrp[:-1]                                 # neighbours in x within one sweep
    n_pairs = int(same.sum())
    nu = m - n_sweeps
    if n_pairs < SERIAL_MIN_PAIRS or nu < SERIAL_MIN_DOF:
        return (f"only {n_pairs} neighbour pairs and {nu} degrees of freedom after collapsing replicates "
                f"(the serial test needs {SERIAL_MIN_PAIRS} and {SERIAL_MIN_DOF})")
    den = float(e @ e)
    if den <= 0.0:
        return "the residual is constant within every sweep"
    lag = same * (e[1:] * e[:-1])
    rho = float(lag.sum()) / den
    # exact null moments of e'Ae/e'e, A = 1/2 on each neighbour pair, M = I - sum_g q_g q_g'
    qq = same * (q[1:] * q[:-1])
    qaq = np.bincount(pgrp[1:], weights=qq, minlength=n_sweeps)      # q_g' A q_g per sweep
    aq = np.zeros(m)
    aq[:-1] += 0.5 * same * q[1:]
    aq[1:] += 0.5 * same * q[:-1]
    tr_ma = -float(qaq.sum())
    tr_mama = 0.5 * n_pairs - 2.0 * float(aq @ aq) + float(qaq @ qaq)
    mean = tr_ma / nu
    var = (tr_ma**2 + 2.0 * tr_mama) / (nu * (nu + 2.0)) - mean**2
    sd = math.sqrt(max(var, 1e-300))
    zstat = (rho - mean) / sd
    p = float(2.0 * special.ndtr(-abs(zstat)))
    return {"statistic": rho, "statistic_name": "pooled lag-1 autocorrelation of normal scores",
            "p_value": p, "lag1": rho, "z": zstat, "lag1_null_mean": mean, "lag1_null_sd": sd,
            "pairs": n_pairs, "points": m, "sweeps": n_sweeps, "rows_used": int(rows.size)}

