"""Outlier rows of a model, found by a robust fit and a forward search (diagnose, fit and compare list them).

A least-squares fit is pulled towards gross rows, which can hide them (masking) or make good rows
near them look bad (swamping). So the outliers of a model are those of a robust (soft-L1) fit,
refined by a forward search on the rows within the threshold (:func:`robust_fit`), and the
threshold is Bonferroni's over the rows (:func:`bearingtrade.fitting.noise.outlier_threshold`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..effects import Effect
from ..errors import FitError
from . import noise as noise_mod
from .fit import FitResult, fit
from .problem import Problem

#: Above this many rows the forward search takes out, at each step, every row beyond the threshold at
#: once instead of the worst alone. A row's pull on a least-squares fit of n rows is about its leverage
#: (~k/n) times its residual: at 2^15 rows and more, taking the rows out one at a time moves no other
#: row across the threshold, and it would cost a full refit per row (nine refits of 10^6 rows were
#: 45 s of a 66 s diagnose).
BATCH_ROWS = 2 ** 15


def robust_f_scale(problem: Problem, existing) -> float:
    """One noise sd in weighted units, for a robust loss: 1 with known sigma, the replicates' pure error,
    else the robust scale of the residual of the model as configured."""
    if problem.known_scale:
        return 1.0
    if problem.floor.pure is not None:  # robust: a gross reading in a replicate group inflates the pure error
        return problem.floor.pure.robust_sd or math.sqrt(problem.floor.pure.variance)
    w0 = problem.weighted(np.asarray(problem.predict(existing).torque_Nm, dtype=float))
    return noise_mod.robust_scale(w0) or float(np.sqrt(np.mean(w0**2))) or 1.0


def _z(problem: Problem, w: np.ndarray, inliers: np.ndarray, f_scale: float) -> np.ndarray:
    if problem.known_scale or problem.floor.pure is not None:
        return w / f_scale
    s = noise_mod.robust_scale(w[inliers]) or f_scale
    return w / s


def robust_fit(problem: Problem, free, fixed, f_scale: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Outliers of one model by a robust fit: soft-L1 for the basin, then a forward search.

    The soft-L1 fit (``least_squares(loss="soft_l1")``, scaled by one noise sd) finds the model's
    basin without being dragged far by gross rows. Its influence is bounded, not zero, so 10-sigma
    rows still pull it by about a sigma. So the outliers are then taken one at a time, worst
    first, each time refitting by ordinary least squares on the rows left (a forward search in
    the spirit of Rosner's generalized ESD, Technometrics 25 (1983) 165-172), and the search stops
    when the worst remaining row is within the threshold (above :data:`BATCH_ROWS` rows, every row
    beyond it is taken out at each step, not only the worst). A row that the final fit puts back
    within the threshold is not an outlier. Returns the outlier indices, the final predictions
    for every row, and the number of fitted parameters.
    """
    r = fit(problem, free, fixed, loss="soft_l1", f_scale=f_scale)
    r.jacobian = r.residual = None  # its predictions and values are what the search needs
    names = {e for e, _ in r.fitted}
    thr = noise_mod.outlier_threshold(problem.n, problem.scale_dof())
    none = np.array([], dtype=int)
    if problem.n < 5:
        return none, r.predicted, r.k
    cap = noise_mod.max_outliers(problem.n)
    inliers = np.ones(problem.n, dtype=bool)
    z = _z(problem, problem.weighted(r.predicted), inliers, f_scale)
    if np.count_nonzero(np.abs(z) > thr) > cap:
        return none, r.predicted, r.k  # a broad misfit, not a few gross rows
    pred = r.predicted
    settings = r.settings
    batch = problem.n > BATCH_ROWS
    for _ in range(cap + 1):
        cand = np.where(inliers, np.abs(z), -np.inf)
        if batch:
            worst = np.nonzero(cand > thr)[0]
        else:
            worst = np.array([int(np.argmax(cand))])
            worst = worst[cand[worst] > thr]
        if worst.size == 0:
            break
        if np.count_nonzero(~inliers) + worst.size > cap:
            return none, r.predicted, r.k
        inliers[worst] = False
        if names:  # refitted from the last fit's values: it fitted nearly the same rows
            if batch:  # the rows left solve their own contact state (~20 arrays of n rows): not two at once
                problem.forget_predictions()
            settings = fit(problem.without(np.nonzero(~inliers)[0]), [x for x in settings if x.name in names],
                           [x for x in settings if x.name not in names], warm_start=False).settings
            pred = np.asarray(problem.predict(settings).torque_Nm, dtype=float)
        z = _z(problem, problem.weighted(pred), inliers, f_scale)
    out = np.nonzero(~inliers & (np.abs(z) > thr))[0]
    return out, pred, r.k


def robust_outliers(problem: Problem, free, fixed, f_scale: float, label: str) -> tuple[np.ndarray, dict, float]:
    """Outliers of one model by :func:`robust_fit`, a JSON-ready description, and a robust cost.

    The cost, the soft-L1 loss of the final residual plus ``k ln n``, compares models on the
    bulk of the data.
    """
    idx, pred, k = robust_fit(problem, free, fixed, f_scale)
    w = problem.weighted(pred)
    inliers = np.ones(problem.n, dtype=bool)
    inliers[idx] = False
    z = _z(problem, w, inliers, f_scale)
    cost = float(np.sum(2.0 * (np.sqrt(1.0 + (w / f_scale) ** 2) - 1.0))) + k * math.log(problem.n)
    thr = noise_mod.outlier_threshold(problem.n, problem.scale_dof())
    return idx, {"model": label, "method": "soft-L1 fit, then least squares on the rows within the threshold, "
                 "repeated until the outlier set is stable", "f_scale": f_scale, "threshold_z": thr,
                 "lines": [problem.lines[i] for i in idx], "z": [float(-z[i]) for i in idx]}, cost


def listed_outliers(problem: Problem, result: FitResult) -> dict[str, Any]:
    """Outlier rows of a fitted model, judged on a robust refit of the same free parameters.

    A least-squares fit is pulled towards gross rows, which can hide them (masking) or make
    good rows near them look bad (swamping); :func:`robust_fit` of the same free parameters
    does not. Without free parameters the model is used as it is.
    """
    names = {e for e, _ in result.fitted}
    if not names:
        return problem.outliers(result.predicted)
    free = [s for s in result.settings if s.name in names]
    fixed = [s for s in result.settings if s.name not in names]
    try:
        idx, pred, _ = robust_fit(problem, free, fixed, robust_f_scale(problem, fixed + free))
    except FitError:
        return problem.outliers(result.predicted)
    out = problem.outliers(pred, exclude=idx)
    out["basis"] += ", residual of a robust refit"
    return out


def robust_inliers(problem: Problem, usable: list[Effect], refit_existing, existing) -> tuple[np.ndarray, dict]:
    """Outliers from the robust fit, among "add nothing" and each candidate, that best describes the bulk.

    The model with the least robust cost plus ``k ln n`` wins; rows beyond the outlier threshold
    of its residual are the outliers.
    """
    fs = robust_f_scale(problem, existing)
    best = None
    for eff in [None] + list(usable):
        free = refit_existing + ([eff] if eff is not None else [])
        try:
            idx, info, cost = robust_outliers(problem, free, [] if free else existing, fs,
                                              eff.name if eff is not None else "the model as configured")
        except FitError:
            continue
        if best is None or cost < best[0]:
            best = (cost, idx, info)
    return best[1], best[2]
