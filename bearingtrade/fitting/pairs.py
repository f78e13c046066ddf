"""Two library effects at once: the pairs of leading candidates, and a second effect on top of the best one.

Scored on the BIC scale of the single candidates (:mod:`bearingtrade.fitting.diagnose`). On a large
table (more than :data:`PAIR_SCREEN_ROWS` rows) each pair is first fitted on the seeded warm-start
subsample that starts every fit, and only the pairs that can still win are fitted on all rows
(:func:`_screened`); a table of up to that many rows fits every pair on all its rows.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..effects import Effect
from ..errors import FitError
from . import noise as noise_mod
from .compare import structure
from .fit import EVIDENCE_STRONG, FitResult, fit, on_evidence_scale
from .model_form import SOURCE as MODEL_FORM_SOURCE
from .problem import WARM_START_SUBSAMPLE, Problem

#: Pairs are fitted among this many leading single candidates (with parameters, not model forms).
PAIR_CANDIDATES = 4
#: Above this many rows the pairs (and the second effects on top of the best one) are first fitted on the
#: seeded subsample of WARM_START_SUBSAMPLE rows that warm-starts every fit; a pair is then fitted on all
#: rows only when its BIC, projected from the subsample to all rows, can still come within EVIDENCE_STRONG
#: of the best (at SCREEN_Z standard errors), and at most PAIR_FULL_FITS of them (a 10^6-row table would
#: otherwise cost a dozen full two-effect fits: ~100 s where the singles take ~10 s).
PAIR_SCREEN_ROWS = 2 ** 15
PAIR_FULL_FITS = 2
SCREEN_Z = 3.0


def beyond_noise(r: FitResult) -> bool:
    """A fit that leaves more than DETECT_RATIO times the noise, whether or not its lack-of-fit test rejects it."""
    ratio = r.fitness.ratio_to_noise
    return ratio is not None and math.isfinite(ratio) and ratio > noise_mod.DETECT_RATIO


def fit_pairs(problem: Problem, refit_existing, results) -> list[tuple[Effect, Effect, FitResult]]:
    """Every pair of the leading :data:`PAIR_CANDIDATES` single candidates that have parameters, fitted together.

    Scored exactly as the singles are (the same BIC, later divided by the same overdispersion), so a
    pair and a single effect are ranked on one scale. Pairs the data cannot determine are left out.
    """
    lead = [e for e, r in results if r.k > 0 and e.source != MODEL_FORM_SOURCE][:PAIR_CANDIDATES]
    todo = [(a, b) for i, a in enumerate(lead) for b in lead[i + 1:]]
    todo = _screened(problem, refit_existing, todo)
    fitted = [(a, b, _slim(_fit_pair(problem, refit_existing, a, b))) for a, b in todo]
    return [(a, b, r) for a, b, r in fitted if r is not None and problem.n > r.k]


def _slim(r: FitResult | None) -> FitResult | None:
    """A pair's fit without its Jacobian and residual (no cross-validation of pairs): ~3 arrays of n rows less."""
    if r is not None:
        r.jacobian = r.residual = None
    return r


def _fit_pair(problem: Problem, refit_existing, a: Effect, b: Effect) -> FitResult | None:
    """Two effects fitted together on ``problem``; None when the fit fails or the data cannot determine it."""
    try:
        r = fit(problem, refit_existing + [a, b])
    except FitError:
        return None
    return None if r.unidentifiable else r


def _screened(problem: Problem, refit_existing, todo: list[tuple[Effect, Effect]],
              known: list[tuple[Effect, Effect]] = ()) -> list[tuple[Effect, Effect]]:
    """The pairs of ``todo`` worth a fit on all rows.

    All of them on a table of up to PAIR_SCREEN_ROWS rows. On a larger one every pair of ``todo``, and
    of ``known`` (pairs fitted on all rows already), is fitted on the seeded warm-start subsample (the
    same rows for every pair; the fit on all rows then starts from it), and a pair of ``todo`` is kept
    when it can win: its BIC gap to the best of them there, projected to all rows
    (:func:`projected_gap`), is below EVIDENCE_STRONG at SCREEN_Z standard errors. At most
    PAIR_FULL_FITS are kept, the best first.
    """
    if problem.n <= PAIR_SCREEN_ROWS or not todo:
        return list(todo)
    sub = problem.warm_start_problem(PAIR_SCREEN_ROWS, WARM_START_SUBSAMPLE)
    if sub is None:
        return list(todo)
    fits = sorted(((a, b, r) for a, b in todo if (r := _fit_pair(sub, refit_existing, a, b)) is not None),
                  key=lambda t: t[2].bic)
    ref = [r for a, b in known if (r := _fit_pair(sub, refit_existing, a, b)) is not None]
    if not fits:
        return []
    best = min([r for _, _, r in fits] + ref, key=lambda r: r.bic)
    keep = []
    for a, b, r in fits:
        gap, se = projected_gap(problem, sub, r, best)
        if gap - SCREEN_Z * se < EVIDENCE_STRONG:
            keep.append((a, b))
    return keep[:PAIR_FULL_FITS]


def projected_gap(problem: Problem, sub: Problem, r: FitResult, best: FitResult) -> tuple[float, float]:
    """BIC of model ``r`` less that of ``best`` on all rows of ``problem``, estimated from their fits on its
    subsample ``sub`` (the same rows for both), and the standard error of that estimate.

    With the noise scale estimated, ``BIC = n ln(RSS/n) + k ln n`` and the gap is
    ``n ln(s_r/s_b) + (k_r - k_b) ln n``, with ``s`` the mean squared weighted residual on the subsample,
    corrected for the optimism of fitting ``k`` parameters to its ``m`` rows (``E s = s_true (1 - k/m)``).
    Its standard error is the delta method's, ``n sd(w_r^2/s_r - w_b^2/s_b) / sqrt(m)``. With a known
    sigma the gap is ``(n/m) (sum w_r^2 - sum w_b^2) / c + (n/m)(k_r - k_b) + (k_r - k_b) ln n``, ``c`` the
    best's overdispersion on the subsample (at least 1). An exact fit cannot be projected: gap 0.
    """
    n, m = problem.n, sub.n
    wr, wb = np.asarray(r.residual, dtype=float) ** 2, np.asarray(best.residual, dtype=float) ** 2
    dk = r.k - best.k
    if sub.known_scale:
        c = max(1.0, float(np.sum(wb)) / max(m - best.k, 1))
        d = (wr - wb) / c
        gap = n * float(np.mean(d)) + (n / m) * dk + dk * math.log(n)
    else:
        sr, sb = float(np.mean(wr)), float(np.mean(wb))
        if not (sr > 0 and sb > 0) or m <= max(r.k, best.k):
            return 0.0, 0.0
        d = wr / sr - wb / sb
        gap = n * (math.log(sr / sb) - math.log1p(-r.k / m) + math.log1p(-best.k / m)) + dk * math.log(n)
    se = n * float(np.std(d, ddof=1)) / math.sqrt(m) if m > 1 else math.inf
    return gap, se


def pair_row(problem: Problem, a: Effect, b: Effect, r: FitResult, null: FitResult, results) -> dict[str, Any]:
    best = results[0][1].bic if results else null.bic
    return {"effects": [a.name, b.name], "params": {n: r.params().get(n, {}) for n in (a.name, b.name)},
            "stderr": {n: r.errors().get(n, {}) for n in (a.name, b.name)}, "rmse_Nm": r.rmse_Nm,
            "bic_vs_none": r.bic - null.bic, "bic_vs_best_single": r.bic - best,
            "fitness": r.fitness.to_dict(), "at_bound": list(r.at_bound)}


def best_pair(problem: Problem, pairs, results, null: FitResult) -> dict[str, Any] | None:
    """The best pair, when it beats the best single effect by a clear margin (BIC better by :data:`EVIDENCE_STRONG`).

    Returns its description, ``fit`` and ``follow`` (the form :func:`second_effect` returns, so the
    verdict treats it the same way), or None.
    """
    if not pairs or not results:
        return None
    a, b, r = min(pairs, key=lambda t: t[2].bic)
    margin = results[0][1].bic - r.bic
    if margin < EVIDENCE_STRONG or null.bic - r.bic < EVIDENCE_STRONG:
        return None
    # the pair's first member: the better single of the two (the verdict names it first)
    singles = {e.name: rr for e, rr in results}
    if singles[b.name].bic < singles[a.name].bic:
        a, b = b, a
    s = structure(problem, r.predicted, r.k)
    rivals = [(x, y) for x, y, rr in pairs if (x, y) != (a, b) and (y, x) != (a, b) and rr.bic - r.bic < EVIDENCE_STRONG]
    tied = [y.name if x.name == a.name else x.name for x, y in rivals if a.name in (x.name, y.name)]
    follow = {"effect": b.name, "fit": r, "gain": singles[a.name].bic - r.bic,
              "reaches": bool(r.fitness.passes is not False and not s.any_significant), "structure": s,
              "params": r.params(), "tied": tied}
    return {"effects": [a.name, b.name], "margin_over_best_single": margin, "best_single": results[0][0].name,
            "bic_vs_none": r.bic - null.bic, "reaches_noise": bool(problem.floor.exists and r.fitness.passes),
            "rivals": [[x.name, y.name] for x, y in rivals], "fit": r, "follow": follow, "first": a}


def second_effect(problem: Problem, refit_existing, best_eff: Effect, best: FitResult, others,
                   c_hat: float = 1.0, scored=()) -> dict | None:
    """When the best candidate explains only part: does one more library effect on top of it reach the noise?

    ``scored``: pairs already fitted (and scaled) by :func:`fit_pairs`, reused rather than fitted again.
    """
    known = {frozenset((a.name, b.name)): r for a, b, r in scored}
    fresh = [(best_eff, e) for e in others if frozenset((best_eff.name, e.name)) not in known]
    rivals = [(a, b) for a, b, _ in scored if best_eff.name in (a.name, b.name)]
    keep = {e.name for _, e in _screened(problem, refit_existing, fresh, rivals)}
    others = [e for e in others if frozenset((best_eff.name, e.name)) in known or e.name in keep]
    pairs = []
    for eff in others:
        r = known.get(frozenset((best_eff.name, eff.name)))
        if r is not None:
            pairs.append((eff, r))
            continue
        try:
            r = _slim(fit(problem, refit_existing + [best_eff, eff]))
        except FitError:
            continue
        on_evidence_scale(r, problem.n, c_hat)
        if r.unidentifiable:
            continue
        pairs.append((eff, r))
    if not pairs:
        return None
    eff, r = min(pairs, key=lambda er: er[1].bic)
    s = structure(problem, r.predicted, r.k)
    reaches = (r.fitness.passes is not False) and not s.any_significant and not beyond_noise(r)
    # second effects the data cannot tell from the chosen one (a single preload cannot separate level effects)
    tied = [e.name for e, rr in pairs if e is not eff and rr.bic - r.bic < EVIDENCE_STRONG]
    return {"effect": eff.name, "fit": r, "gain": best.bic - r.bic, "reaches": bool(reaches), "structure": s,
            "params": r.params(), "tied": tied}
