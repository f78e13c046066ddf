"""When no library effect reaches the noise: propose the missing term from a small grammar, fitted in the model.

:func:`propose` runs only when the best library answer of :func:`~bearingtrade.fitting.diagnose.diagnose`
(the model as configured, one effect, or a pair) leaves significant residual structure or more than
:data:`~bearingtrade.fitting.noise.DETECT_RATIO` times the noise. Each term of
:mod:`bearingtrade.fitting.grammar` is then added to the model -- the joint's own fitted effects
refitted with it, exactly as for a library candidate -- and fitted by the same bounded least
squares (:func:`~bearingtrade.fitting.fit.fit`), on the same evidence scale (BIC, divided by the
overdispersion of the library ranking when a stated sigma is too small).

A term is *proposed* only when all of these hold:

* its BIC beats the best library answer by at least 6 (strong evidence; Kass & Raftery 1995) and beats
  adding nothing by 6;
* the data determine every one of its fitted parameters, and the fit converged;
* it predicts held-out rows: fit on three quarters of the setting groups, predict the fourth, four
  times (:data:`HELD_OUT_FOLDS`, seeded); its held-out RMSE must be below that of the best library
  answer refitted the same way, so a flexible term cannot win by overfitting.

Each proposal reports its formula, fitted values +/- standard errors, RMSE and RMSE over the noise,
lack of fit, the structure left in its residual, delta BIC against the library answer and the
held-out RMSEs. ``reaches_noise`` is True only when its fit passes lack of fit with a strong test
and leaves no significant structure.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..effects import CONDITIONS
from ..errors import BearingtradeError, FitError
from .compare import structure
from .fit import EVIDENCE_STRONG, FitResult, fit, on_evidence_scale
from .grammar import build_effect, function_source, search_columns, terms_for
from .noise import DETECT_RATIO
from .problem import Problem
from .screen import listed

HELD_OUT_FOLDS = 4
HELD_OUT_SEED = 20261223
#: At most this many proposals are kept (best BIC first).
MAX_PROPOSALS = 5
#: Fewest rows for a search (each term has 1-3 parameters and must be checked on held-out rows).
MIN_ROWS = 12
#: Most rows for a search: each of ~10 terms is fitted, and refitted on 4 folds, on every row.
MAX_ROWS = 20000


def needs_search(problem: Problem, final: FitResult, s_final) -> bool:
    """Does the best library answer leave something: structure, or a misfit beyond the noise?"""
    if s_final.any_significant:
        return True
    f = final.fitness
    if not problem.floor.exists:
        return False
    return f.passes is False or (f.ratio_to_noise is not None and f.ratio_to_noise > DETECT_RATIO)


def _folds(problem: Problem) -> list[np.ndarray]:
    """Held-out row sets: the setting groups (replicates together) dealt into HELD_OUT_FOLDS folds, seeded."""
    groups = np.asarray(problem.groups)
    uniq = np.unique(groups)
    rng = np.random.default_rng(HELD_OUT_SEED)
    fold_of = np.empty(uniq.size, dtype=int)
    fold_of[rng.permutation(uniq.size)] = np.arange(uniq.size) % HELD_OUT_FOLDS
    code = np.searchsorted(uniq, groups)
    return [np.flatnonzero(fold_of[code] == k) for k in range(HELD_OUT_FOLDS) if np.any(fold_of[code] == k)]


def held_out_rmse(problem: Problem, result: FitResult, folds: list[np.ndarray]) -> float | None:
    """RMSE [N*m] of predicting each fold from a fit on the other rows (a real refit, from ``result``'s values)."""
    names = {e for e, _ in result.fitted}
    err = np.full(problem.n, np.nan)
    for idx in folds:
        free = [s for s in result.settings if s.name in names]
        fixed = [s for s in result.settings if s.name not in names]
        if free:
            train = problem.without(idx)
            for key in problem.label_indicators:
                train.add_label_indicator(key)
            if train.n <= result.k + 1:
                return None
            try:
                r = fit(train, free, fixed)
            except (FitError, BearingtradeError):
                return None
            settings = r.settings
        else:
            settings = result.settings
        with np.errstate(all="ignore"):
            pred = np.asarray(problem.predict(settings).torque_Nm, dtype=float)
        err[idx] = pred[idx] - problem.y[idx]
    if not np.all(np.isfinite(err)):
        return None
    return float(np.sqrt(np.mean(err**2)))


RULE = (f"proposed when the BIC beats the best library answer and adding nothing by {EVIDENCE_STRONG:g}, every "
        f"fitted parameter is determined, and it predicts held-out rows ({HELD_OUT_FOLDS}-fold over setting groups) "
        f"better than the library answer")


def not_searched(reason: str, library_answer: str | None = None) -> dict[str, Any]:
    """The ``proposals`` record of a diagnosis that did not search the grammar, and why."""
    return {"searched": False, "reason": reason, "library_answer": library_answer, "tried": 0, "proposals": [],
            "rule": RULE, "library_held_out_rmse_Nm": None}


def propose(problem: Problem, refit_existing, final: FitResult, final_label: str, null: FitResult,
            c_hat: float = 1.0, registry=None) -> dict[str, Any]:
    """Search the grammar for a term that the best library answer misses (see the module notes).

    Returns ``{"searched", "reason", "library_answer", "library_held_out_rmse_Nm", "tried", "proposals"}``.
    """
    out = not_searched("", final_label)
    if not problem.searches_terms:
        out["reason"] = "not for rig traces (bin means along a path)"
        return out
    if problem.n < MIN_ROWS:
        out["reason"] = f"only {problem.n} rows (a proposal needs at least {MIN_ROWS})"
        return out
    if problem.n > MAX_ROWS:
        out["reason"] = (f"{problem.n} rows: the grammar is searched on at most {MAX_ROWS} (diagnose a subsample of "
                         f"the file to search it)")
        return out
    out["searched"] = True
    residual = problem.y - final.predicted
    taken = set(registry or problem.joint.registry)
    folds = _folds(problem)
    lib_cv = held_out_rmse(problem, final, folds)
    out["library_held_out_rmse_Nm"] = lib_cv
    fitted = []
    columns, screened_out = search_columns(problem, residual)
    if screened_out:
        out["screened_out"] = screened_out
        kept = len([c for c in columns if c not in problem.inputs and c not in CONDITIONS])
        out["note"] = (f"terms were built on the columns the model and effects use plus the {kept} other column(s) "
                       f"most rank-correlated with the residual of {final_label}; {len(screened_out)} other column(s) "
                       f"were not searched ({listed(screened_out)}); --max-columns raises the cap")
    for term in terms_for(problem, residual, columns):
        while term["name"] in taken:
            term["name"] += "_2"
        for need in term["needs"]:
            problem.add_label_indicator(need)
        eff = build_effect(term)
        try:
            with np.errstate(all="ignore"):
                r = on_evidence_scale(fit(problem, list(refit_existing) + [eff]), problem.n, c_hat)
        except (FitError, BearingtradeError):
            continue
        out["tried"] += 1
        own = [nm for nm in r.unidentifiable + r.at_bound if nm.split(".")[0] == eff.name]
        if not r.success or own or not np.all(np.isfinite(r.predicted)):
            continue
        if r.bic - final.bic > -EVIDENCE_STRONG or r.bic - null.bic > -EVIDENCE_STRONG:
            continue
        fitted.append((term, eff, r))
    fitted.sort(key=lambda t: t[2].bic)
    for term, eff, r in fitted:
        if len(out["proposals"]) >= MAX_PROPOSALS:
            break
        cv = held_out_rmse(problem, r, folds)
        if cv is None or (lib_cv is not None and cv >= lib_cv):
            continue
        out["proposals"].append(_describe(problem, term, eff, r, final, null, cv, lib_cv))
    return out


def _describe(problem: Problem, term, eff, r: FitResult, final: FitResult, null: FitResult, cv, lib_cv
              ) -> dict[str, Any]:
    s = structure(problem, r.predicted, r.k)
    f = r.fitness
    values, errs = r.params().get(eff.name, {}), r.errors().get(eff.name, {})
    reaches = bool(problem.floor.exists and f.agrees and not s.any_significant)
    term = dict(term, params={k: dict(p, default=values.get(k, p["default"])) for k, p in term["params"].items()})
    ratio = f.ratio_to_noise
    title = term["title"]
    if term["rule"] == "power" and "exponent" in values:
        title = title.replace("^p", f"^{values['exponent']:.2f}")
    return {
        "effect": eff.name, "rule": term["rule"], "title": title, "formula": term["formula"],
        "columns": term["columns"], "physics": term["physics"], "params": values, "stderr": errs,
        "units": {k: p["unit"] for k, p in term["params"].items() if p["fit"]},
        "settings": {k: p["default"] for k, p in term["params"].items() if not p["fit"]},
        "refitted": {name: v for name, v in r.params().items() if name != eff.name},
        "rmse_Nm": r.rmse_Nm, "rms_over_noise": ratio, "fitness": f.to_dict(), "reaches_noise": reaches,
        "structure_left": [x["sentence"] for x in s.significant],
        "bic": r.bic, "delta_bic_vs_library": r.bic - final.bic, "delta_bic_vs_none": r.bic - null.bic,
        "held_out_rmse_Nm": cv, "library_held_out_rmse_Nm": lib_cv, "term": term,
        "source": function_source(term),
    }


def sentence(result: dict[str, Any]) -> str:
    """The sentence diagnose adds to its verdict: the top proposal, or why there is none."""
    props = result["proposals"]
    if not result["searched"]:
        return ""
    if not props:
        return (f" No term of the proposal grammar ({result['tried']} tried) does better, with held-out "
                f"rows, than {result['library_answer']}.")
    p = props[0]
    vals = ", ".join(f"{k} = {v:.4g}" + (f" +/- {p['stderr'][k]:.2g}" if p["stderr"].get(k) is not None else "")
                     for k, v in p["params"].items())
    noise = (f", {p['rms_over_noise']:.2g} times the noise" if p["rms_over_noise"] is not None else "")
    return (f" Outside the library, a proposed term fits: {p['title']} ({p['formula']}; {vals}): RMSE "
            f"{p['rmse_Nm']:.3g} N*m{noise}, BIC better by {-p['delta_bic_vs_library']:.1f} than "
            f"{result['library_answer']}, held-out RMSE {p['held_out_rmse_Nm']:.3g} N*m"
            + (f" against {result['library_held_out_rmse_Nm']:.3g}" if result.get("library_held_out_rmse_Nm")
               is not None else "")
            + ("" if p["reaches_noise"] else "; it does not reach the noise either")
            + f". `diagnose --write-plugin FILE` writes it as a plug-in effect ({p['effect']}); fit it with "
              f"`fit --plugin FILE --with {p['effect']}`.")
