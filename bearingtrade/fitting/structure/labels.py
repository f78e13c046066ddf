"""Residual structure by text label columns (build, lot, serial, operator, rig): groups, not numbers.

A label column holds names, not values, so it has no order: the residual is tested for a
difference between its groups (Kruskal-Wallis H over the labels, no binning, no direction) and for
a slope along each numeric column that differs between the groups (the label x column
interaction). :func:`bearingtrade.fitting.structure.residual_structure` runs both among its
other tests, so their p-values enter the same Holm-controlled family.

``label x column`` is the F test of the G - 1 group-by-slope terms ``[label = g] z_x`` in the
ordinary least-squares model ``r ~ 1 + [label = g] + f(x) + [label = g] z_x`` (``f`` one dummy per
level of x for at most 10 levels, else a cubic; ``z_x`` the standardized column), on
(G - 1, n - p) degrees of freedom, exact under Gaussian noise.

numpy at import; scipy inside the functions.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .constants import DISCRETE_LEVELS

#: A label column with more groups than this (or more than half the rows) is an identifier per row, not a group.
MAX_LABEL_GROUPS = 50
#: Fewest residual degrees of freedom of the interaction model.
MIN_DOF = 4


def label_codes(values: Sequence[Any]) -> tuple[np.ndarray, list[str]]:
    """Integer code per row (0 .. G-1, sorted label order) and the labels."""
    names, codes = np.unique(np.asarray([str(v) for v in values], dtype=object), return_inverse=True)
    return np.asarray(codes, dtype=np.int64).reshape(-1), [str(v) for v in names]


def usable_label(codes: np.ndarray, n: int) -> str | None:
    """None when a label column can group the rows, else the reason it cannot."""
    g = int(codes.max()) + 1 if codes.size else 0
    if g < 2:
        return "the label column has a single value"
    if g > MAX_LABEL_GROUPS or 2 * g > n:
        return f"{g} distinct labels over {n} rows: an identifier per row, not groups"
    return None


def label_kruskal(codes: np.ndarray, resid: np.ndarray) -> dict[str, Any] | str:
    """Kruskal-Wallis H of the residual over the label groups (ties corrected); no direction (labels have no order).

    H = 12/(n(n+1)) sum_g R_g^2/n_g - 3(n+1), divided by 1 - sum(t^3 - t)/(n^3 - n) for ties,
    chi-square on G - 1 dof (Kruskal & Wallis 1952; the same statistic as ``scipy.stats.kruskal``,
    written out so that the structure tests do not import scipy.stats, which costs seconds).
    """
    from scipy import special
    r = np.asarray(resid, dtype=float)
    n = r.size
    if n < 6:
        return f"only {n} rows (Kruskal-Wallis needs at least 6)"
    if np.ptp(r) <= 0:
        return "the residual is constant"
    u, inv, cnt = np.unique(r, return_inverse=True, return_counts=True)
    ranks = (np.cumsum(cnt) - (cnt - 1) / 2.0)[inv.reshape(-1)]
    counts = np.bincount(codes)
    used = counts > 0
    g = int(used.sum())
    if g < 2:
        return "the label column has a single value"
    sums = np.bincount(codes, weights=ranks)
    tie = 1.0 - float(np.sum(cnt.astype(float) ** 3 - cnt)) / (float(n) ** 3 - n)
    h = (12.0 / (n * (n + 1.0)) * float(np.sum(sums[used] ** 2 / counts[used])) - 3.0 * (n + 1)) / tie
    h = max(h, 0.0)
    return {"statistic": float(h), "statistic_name": "Kruskal-Wallis H", "p_value": float(special.chdtrc(g - 1, h)),
            "dof": g - 1, "groups": g, "binned": False, "spearman_rho": None, "label": True}


def _main(x: np.ndarray) -> np.ndarray:
    u, inv = np.unique(x, return_inverse=True)
    if u.size <= DISCRETE_LEVELS:
        return (inv.reshape(-1)[:, None] == np.arange(1, u.size)[None, :]).astype(float)
    z = (x - x.mean()) / x.std()
    return np.column_stack([z, z**2, z**3])


def label_interaction(codes: np.ndarray, x: np.ndarray, resid: np.ndarray,
                      sigma_known: bool = False) -> dict[str, Any] | str:
    """F test of a slope along ``x`` that differs between the label groups (see the module notes)."""
    from scipy import special
    r = np.asarray(resid, dtype=float)
    x = np.asarray(x, dtype=float)
    n = r.size
    g = int(codes.max()) + 1
    if np.ptp(x) <= 0:
        return "the column does not vary"
    dummies = (codes[:, None] == np.arange(1, g)[None, :]).astype(float)
    z = (x - x.mean()) / x.std()
    x0 = np.column_stack([np.ones(n), dummies, _main(x)])
    inter = dummies * z[:, None]
    q0, r0 = np.linalg.qr(x0)
    keep0 = np.abs(np.diag(r0)) > 1e-10 * max(1.0, float(np.abs(np.diag(r0)).max()))
    q0 = q0[:, keep0]
    res_i = inter - q0 @ (q0.T @ inter)          # the group slopes, residualized on the main effects
    qi, ri = np.linalg.qr(res_i)
    keep = np.abs(np.diag(ri)) > 1e-8 * max(1.0, float(np.linalg.norm(inter)))
    qi = qi[:, keep]
    q_num = int(qi.shape[1])
    if q_num == 0:
        return "the design does not cross the label and the column: no slope can differ between groups"
    dof = n - int(q0.shape[1]) - q_num
    if dof < MIN_DOF:
        return f"only {dof} residual degrees of freedom (the label x column test needs {MIN_DOF})"
    e0 = r - q0 @ (q0.T @ r)
    ss_int = float(np.sum((qi.T @ e0) ** 2))
    rss1 = max(float(e0 @ e0) - ss_int, 0.0)
    if rss1 <= 1e-14 * max(float(e0 @ e0), 1e-300):
        f_stat, p = 1e300, 0.0
    else:
        f_stat = (ss_int / q_num) / (rss1 / dof)
        p = float(special.fdtrc(q_num, dof, f_stat))
    return {"statistic": float(f_stat), "statistic_name": "interaction F", "p_value": p, "dof": dof,
            "dof_num": q_num, "label": True, "coefficient": None, "coefficient_noise_sd": None,
            "cells": int(g)}
