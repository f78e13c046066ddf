"""Interaction of two columns in the residual: the F test of their linear-by-linear product term."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .constants import DISCRETE_LEVELS, INTERACTION_MIN_DOF, STATISTIC_CAP
from .kernels import _levels, _main_basis, _reduced, _robust_sd


def interaction_test(a: ArrayLike, b: ArrayLike, resid: ArrayLike, *, sigma_known: bool = False) -> dict[str, Any] | str:
    """F test of the linear-by-linear interaction of two columns in the residual.

    Parameters
    ----------
    a, b : array_like
        The two columns [their own units], n values each.
    resid : array_like
        Standardized residual [-], n values.
    sigma_known : bool, optional
        Whether one unit of r is one noise standard deviation.

    Returns
    -------
    dict or str
        The finding (``statistic`` = F on (1, ``dof``); ``coefficient``, the change of r
        per standard deviation of a times standard deviation of b; and
        ``coefficient_noise_sd``), or the reason the test is meaningless here.

    Notes
    -----
    Ordinary least squares, r ~ 1 + f(a) + g(b) + z_a z_b, with z the column
    standardized over the rows. Each main effect f, g is one dummy per level for a
    column of at most 10 distinct values (a test-condition grid) and a cubic polynomial
    otherwise, so a curved main effect cannot leak into the product term. The F
    statistic tests the one product term (Frisch-Waugh: the product residualized on the
    main effects); under Gaussian noise it is F(1, n - p) exactly. A product that the
    main effects already span (a design that never crosses a and b) is "not estimable".

    A column with more than 50 distinct values is replaced by the mean of its quantile
    bin (50 bins) before the fit, so the work is a weighted fit on at most 2500 cells
    plus the within-cell scatter: O(n) for any n, at the price of structure finer than
    1/50 of the column's range, which a product term cannot represent anyway.

    This tests the interaction a product represents: a residual like (T - 20)(F - 110).
    It has little power against an interaction of zero linear-by-linear part (for
    example (T - 20)^2 (F - 110) on a symmetric grid). r is used as it is, not ranked,
    because a monotone transform of additive main effects is not additive.
    """
    a = np.asarray(a, dtype=float).ravel()
    b = np.asarray(b, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    return _interaction(a, b, r, (_levels(a), _levels(b)), sigma_known=sigma_known)


def _interaction(a: np.ndarray, b: np.ndarray, r: np.ndarray, levels: tuple, reduced: tuple | None = None, *,
                 sigma_known: bool) -> dict[str, Any] | str:
    """:func:`interaction_test` on both columns' levels and, when the caller has them, their reduced codes."""
    n = r.size
    la, lb = levels
    if la[0].size < 2 or lb[0].size < 2:
        return "a column does not vary"
    (ca, va), (cb, vb) = reduced if reduced is not None else (_reduced(a, la), _reduced(b, lb))
    kb = vb.size
    cell_all = ca * kb + cb
    count = np.bincount(cell_all, minlength=va.size * kb)
    cells = np.flatnonzero(count)
    index = np.full(count.size, -1, dtype=np.int64)
    index[cells] = np.arange(cells.size)
    ci = index[cell_all]
    w = count[cells].astype(float)
    rc = r - float(np.mean(r))
    sr = np.bincount(ci, weights=rc)
    ybar = sr / w
    within = float(np.sum(rc**2) - np.sum(sr * ybar))
    within = max(within, 0.0)
    xa, xb = va[cells // kb], vb[cells % kb]
    ia, ib = cells // kb, cells % kb
    ma = _main_basis(ia, xa, w, la[0].size <= DISCRETE_LEVELS)
    mb = _main_basis(ib, xb, w, lb[0].size <= DISCRETE_LEVELS)
    sw = np.sqrt(w)
    x0 = np.column_stack([np.ones(cells.size), ma, mb]) * sw[:, None]
    za = (xa - np.average(xa, weights=w)) / math.sqrt(np.average((xa - np.average(xa, weights=w)) ** 2, weights=w))
    zb = (xb - np.average(xb, weights=w)) / math.sqrt(np.average((xb - np.average(xb, weights=w)) ** 2, weights=w))
    prod = za * zb * sw
    y = ybar * sw
    coef0, _, rank0, _ = np.linalg.lstsq(x0, np.column_stack([y, prod]), rcond=None)
    resid0 = np.column_stack([y, prod]) - x0 @ coef0
    yr, pr = resid0[:, 0], resid0[:, 1]
    pp = float(pr @ pr)
    if pp <= 1e-8 * float(prod @ prod):
        return "the design does not cross the two columns: their product is a sum of main effects"
    dof = int(n - rank0 - 1)
    if dof < INTERACTION_MIN_DOF:
        return (f"only {dof} residual degrees of freedom after the main effects and the product "
                f"(the interaction test needs {INTERACTION_MIN_DOF})")
    coef = float(pr @ yr) / pp
    rss0 = within + float(yr @ yr)
    ss_int = coef * coef * pp
    rss1 = max(rss0 - ss_int, 0.0)
    from scipy import special
    if rss1 <= 1e-14 * max(rss0, 1e-300):
        f_stat, p = STATISTIC_CAP, 0.0
    else:
        f_stat = min(ss_int / (rss1 / dof), STATISTIC_CAP)
        p = float(special.fdtrc(1, dof, f_stat))              # F survival
    if sigma_known:
        noise = 1.0
    else:
        fitted = yr - coef * pr                       # cell residual of the full model, weighted
        row_resid = rc - ybar[ci] + (fitted / sw)[ci]
        noise = _robust_sd(row_resid)
    return {"statistic": f_stat, "statistic_name": "interaction F", "p_value": p, "dof": dof,
            "coefficient": coef, "coefficient_noise_sd": coef / noise if noise > 0 else None,
            "cells": int(cells.size)}

