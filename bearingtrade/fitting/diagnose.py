"""Which effect is missing? Fit every testable candidate, rank by BIC, and say only what the evidence supports.

Evidence is Schwarz's BIC throughout (``chi^2 + k ln n`` with known sigma, ``n ln(RSS/n) + k ln n``
otherwise; Kass & Raftery 1995: a difference of 6 is strong, 10 very strong). A candidate is
named only when it beats "add nothing" by 6; two within 6 of each other cannot be told apart.

A name is not a verdict. The verdict also asks, of the named candidate's fit:

* does it reach the noise? (lack of fit against the noise floor, when there is one);
* is any residual structure left? (serial correlation, periodogram, interactions, Kruskal-Wallis,
  family-wise controlled);
* does it predict held-out condition groups? (leave-one-group-out cross-validation);
* is a fitted parameter on its bound? are rows outliers? is the whole data set off by a unit factor?

and only a candidate that passes all of them gets high confidence. "Agrees within noise" is said
only when a noise floor exists and the model passes its lack-of-fit test with no structure left,
and that test is strong enough to have caught a model leaving 1.5 times the noise (4 times in 5;
``noise.DETECT_RATIO``). A pass from a weaker test reads "no misfit detected, but the test is
weak" (kind ``not_detected``), and a found effect whose test is weak is never high confidence.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..effects import CONDITIONS, Effect
from ..errors import FitError
from ..model import evaluate
from ..model.plausible import plausibility_notes
from ..spec import unit_of
from .compare import SETTLE_NOISE, row_table, structure, structure_clause
from .fit import (EVIDENCE_STRONG, FitResult, cross_validated_rmse, cv_groups, fit, free_input_candidates,
                  on_evidence_scale)
from .model_form import model_form_candidates
from .outliers import listed_outliers, robust_inliers
from .pairs import best_pair, beyond_noise, fit_pairs, pair_row, second_effect
from .problem import Problem
from .proposals import needs_search, not_searched, propose, sentence as proposal_sentence

EVIDENCE_VERY_STRONG = 10.0
#: Leading candidates that get a cross-validated RMSE.
CV_CANDIDATES = 3
EVIDENCE_TEXT = ("BIC (Schwarz); delta_bic = BIC - BIC of the best candidate; bic_vs_none < 0 means better than "
                 "adding nothing; a difference of 6 is strong evidence, 10 very strong")


def column_unit(name: str) -> str:
    """The unit of a data column: an input's, a known condition's, or the suffix of its name."""
    if name in CONDITIONS:
        return CONDITIONS[name].unit
    return unit_of(name)


def column_label(name: str) -> str:
    """Axis label for a column: ``axial_preload_N`` -> ``axial preload [N]``."""
    parts = name.split("_")
    n_unit = 2 if name.endswith("_deg_s") else 1
    stem = "_".join(parts[:-n_unit]) if len(parts) > n_unit else name
    return f"{stem.replace('_', ' ')} [{column_unit(name)}]"


def candidates_for(problem: Problem, registry: dict[str, Effect] | None = None) -> tuple[list[Effect], list[dict]]:
    """Effects these data can test (their conditions present AND varying), not yet switched on; plus free inputs.

    An effect whose needed condition is missing, or constant in the data, is listed as not testable
    with the reason: at one speed a viscous drag is indistinguishable from a constant drag.
    """
    registry = registry or problem.joint.registry
    on = {s.name for s in problem.joint.effects}
    usable, skipped = [], []
    for eff in registry.values():
        if eff.name in on:
            continue
        if eff.fixed_sign and eff.source == "built-in" and not problem.signed_torque and "seal_drag" in registry:
            skipped.append({"effect": eff.name, "reason": "a fixed-sign torque on a table of magnitudes (no "
                            "direction of motion) is a constant drag: tested as seal_drag"})
            continue
        missing = [c for c in eff.needs if c not in problem.available_conditions]
        if missing:
            skipped.append({"effect": eff.name, "reason": f"needs column {', '.join(missing)}"})
            continue
        constant = [c for c in eff.needs if np.unique(problem.conditions[c]).size < 2]
        if constant:
            c = constant[0]
            skipped.append({"effect": eff.name, "reason": f"not testable with these data: {c} is constant "
                            f"({float(problem.conditions[c][0]):g} {column_unit(c)}), and {eff.name} needs it to vary"})
            continue
        usable.append(eff)
    for key in ("sliding_mu", "hysteresis_loss_factor"):
        if key in problem.data.overrides:
            skipped.append({"effect": key, "reason": "set row by row by the data"})
        else:
            usable += free_input_candidates(problem, [key])
    return usable, skipped


def _separating_measurement(problem: Problem, a: FitResult, b: FitResult) -> dict[str, Any]:
    """Where would the two fitted models disagree most? Probe one variable at a time."""
    med_inputs = {k: float(np.median(v)) for k, v in problem.inputs.items()}
    med_conds = {k: float(np.median(v)) for k, v in problem.conditions.items()}
    f0 = med_inputs["axial_preload_N"]
    probes = {"axial_preload_N": np.geomspace(f0 / 4, f0 * 4, 25), "contact_angle_deg": np.linspace(5, 45, 25),
              "speed_deg_s": np.linspace(0, 20, 25), "temperature_C": np.linspace(-40, 80, 25),
              "rotation_deg": np.geomspace(1e-3, 2.0, 25)}
    best = {"column": None, "difference_pct": 0.0}
    for col, values in probes.items():
        inputs = {k: np.full(values.shape, v) for k, v in med_inputs.items()}
        conds = {k: np.full(values.shape, v) for k, v in med_conds.items()}
        (inputs if col in inputs else conds)[col] = values
        try:
            with np.errstate(all="ignore"):
                ta = evaluate(inputs, effects=a.settings, **problem.joint.model_options, conditions=conds).torque_Nm
                tb = evaluate(inputs, effects=b.settings, **problem.joint.model_options, conditions=conds).torque_Nm
        except Exception:  # noqa: BLE001 - a probe outside a plug-in's domain is just skipped
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.abs(ta - tb) / np.maximum(np.abs(ta), 1e-300)
        if not np.any(np.isfinite(rel)):
            continue
        d = float(np.nanmax(rel))
        if d > best["difference_pct"] / 100:
            i = int(np.nanargmax(rel))
            best = {"column": col, "difference_pct": float(100 * d), "at": float(values[i]),
                    "unit": column_unit(col)}
    return best


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _structure_text(struct) -> str:
    sig = struct.significant
    if not sig:
        return ""
    return sig[0]["sentence"] + (f" ({len(sig) - 1} more finding(s) in the structure table)" if len(sig) > 1 else "")


def _structure_columns(struct) -> list[str]:
    cols: list[str] = []
    for f in struct.significant:
        for c in f["columns"]:
            if c not in cols:
                cols.append(c)
    return cols


def _param_text(values: dict, errors: dict, at_bound=()) -> str:
    parts = []
    for k, v in values.items():
        se = errors.get(k)
        txt = f"{k} = {v:.4g} +/- {se:.2g}" if se is not None else f"{k} = {v:.4g} (+/- undetermined)"
        parts.append(txt)
    return ", ".join(parts)


def diagnose(problem: Problem, registry: dict[str, Effect] | None = None, robust: bool = False) -> dict[str, Any]:
    """Fit every testable candidate, rank by BIC, test what remains, and give a verdict the evidence supports.

    ``robust``: first find outliers with a robust (soft-L1) fit, then rank, test and fit on the inliers.
    """
    existing = list(problem.joint.effects)
    refit_existing = [s for s in existing if s.effect.fitted_params]
    usable, skipped = candidates_for(problem, registry)
    forms, forms_skipped = model_form_candidates(problem)  # the contact model itself, as zero-parameter candidates
    usable, skipped = usable + forms, skipped + forms_skipped
    robust_info = None
    if robust:
        idx, robust_info = robust_inliers(problem, usable, refit_existing, existing)
        if idx.size:
            problem = problem.without(idx)
    null = fit(problem, refit_existing) if refit_existing else fit(problem, [], existing)
    configured = fit(problem, [], existing) if refit_existing else None  # the joint's own values, nothing refitted
    baseline_pred = np.asarray(problem.predict(existing).torque_Nm, dtype=float)
    results: list[tuple[Effect, FitResult]] = []
    for eff in usable:
        try:
            r = fit(problem, refit_existing + [eff])
        except FitError as exc:
            skipped.append({"effect": eff.name, "reason": str(exc)})
            continue
        own = [n for n in r.unidentifiable if n.split(".")[0] == eff.name]
        if own and problem.n > r.k:
            skipped.append({"effect": eff.name, "reason": f"not testable with these data: they cannot determine "
                            f"{', '.join(own)}"})
            continue
        results.append((eff, r))
    results.sort(key=lambda er: er[1].bic)
    if not problem.known_scale:  # the ranking stands (no overdispersion rescaling): only the leaders are
        for _, r in results[CV_CANDIDATES:]:  # cross-validated, the others' Jacobians and residuals go now
            r.jacobian = r.residual = None
    pairs = [] if problem.n < 4 else fit_pairs(problem, refit_existing, results)
    c_hat = _overdispersion(problem, null, results, pairs)
    if configured is not None:  # on the same (quasi-likelihood) scale as the others
        on_evidence_scale(configured, problem.n, c_hat)
    retune = _retune(problem, configured, null, refit_existing, c_hat)
    results.sort(key=lambda er: er[1].bic)
    best_bic = results[0][1].bic if results else null.bic
    groups, groups_text = cv_groups(problem)
    cv_null = cross_validated_rmse(problem, null, groups)
    cands = []
    for i, (eff, r) in enumerate(results):
        own = r.params().get(eff.name, {})
        cv = cross_validated_rmse(problem, r, groups) if i < CV_CANDIDATES else None
        m = problem.metrics(r.predicted)
        cands.append({
            "effect": eff.name, "kind": eff.kind, "source": eff.source, "physics": eff.physics,
            "params": own, "stderr": r.errors().get(eff.name, {}),
            "at_bound": [n for n in r.at_bound if n.split(".")[0] == eff.name],
            "stderr_note": r.stderr_note, "rmse_Nm": r.rmse_Nm, "rms_pct": m["rms_pct"],
            "delta_bic": r.bic - best_bic, "bic_vs_none": r.bic - null.bic,
            "explained_share": 1.0 - r.rss / null.rss if null.rss > 0 else 0.0,
            "fitness": r.fitness.to_dict(), "unidentifiable": r.unidentifiable,
            "cv_rmse_Nm": cv, "predicts_held_out": None if cv is None or cv_null is None else bool(cv < cv_null),
            "refitted": {s.name: r.params().get(s.name, {}) for s in refit_existing},
            "plausibility": plausibility_notes({eff.name: own}, problem.joint.inputs, problem.joint.lubrication),
        })

    for _, r in results:  # their Jacobians and residuals served the cross-validation (~2 arrays of n rows each)
        r.jacobian = r.residual = None
    s_null = structure(problem, null.predicted, null.k)
    s_best = structure(problem, results[0][1].predicted, results[0][1].k) if results else s_null
    hint = problem.unit_hint(null.predicted)
    # a pair that beats every single effect is the verdict (its second member the follow-up): a second
    # effect on top of the best single one is searched only without such a pair
    pair = best_pair(problem, pairs, results, null) if not hint else None
    follow = pair["follow"] if pair is not None else None
    if pair is None and results and not hint and null.bic - results[0][1].bic >= EVIDENCE_STRONG:
        best_eff, best = results[0]
        tied = any(r.bic - best.bic < EVIDENCE_STRONG for _, r in results[1:])
        if not tied and ((problem.floor.exists and (best.fitness.passes is False or beyond_noise(best)))
                         or s_best.any_significant):
            follow = second_effect(problem, refit_existing, best_eff, best, [e for e, _ in results[1:]], c_hat,
                                   pairs)
    verdict = _verdict(problem, null, results, cands, s_null, s_best, hint, robust_info, cv_null, follow, c_hat,
                       retune, pair)
    final = verdict.pop("_final")
    # a large factor between the data and the model the verdict rests on that is no unit slip: said first,
    # and the verdict stands (a joint that is not the one modelled is not a unit alarm)
    mismatch = None if hint else problem.mismatch(final.predicted)
    if mismatch:
        verdict["message"] = mismatch["message"][0].upper() + mismatch["message"][1:] + ". " + verdict["message"]
        verdict["model_mismatch"] = mismatch["factor"]
    label = " + ".join([verdict["effect"], *verdict.get("also", [])]) if verdict.get("effect") else \
        "the model as configured"
    proposals = not_searched("a unit slip is suspected" if hint else "not for rig traces" if not problem.searches_terms
                             else "the library answer leaves no significant structure and no misfit beyond the noise",
                             label)
    if not hint and problem.searches_terms and needs_search(problem, final, structure(problem, final.predicted, final.k)):
        proposals = propose(problem, refit_existing, final, label, null, c_hat, registry)
        verdict["message"] += proposal_sentence(proposals)
    if retune is not None:  # the values of the model the verdict rests on (with the named effect, if any)
        retune["values"] = _retune_parts(retune, final)
        retune["text"] = _retune_sentence(retune, final) if retune["significant"] else ""
    problem.forget_predictions()  # the robust refits solve their own contacts (each state ~20 arrays of n rows)
    outl = listed_outliers(problem, final)
    if outl["rows"] and not robust:
        verdict["message"] += (f" {len(outl['rows'])} row(s) are outliers of that model ({outl['rule']}): lines "
                               f"{', '.join(str(r['line']) for r in outl['rows'][:8])}; --robust ranks without them.")
    return {
        **problem.summary(), "evidence": EVIDENCE_TEXT,
        "baseline_rmse_Nm": float(np.sqrt(np.mean((baseline_pred - problem.y) ** 2))),
        "baseline_fitness": null.fitness.to_dict(), "baseline_bic": null.bic, "evidence_scale": c_hat,
        "existing_effects": [s.name for s in existing], "existing_refit": retune, "candidates": cands,
        "pairs": [pair_row(problem, a, b, r, null, results) for a, b, r in sorted(pairs, key=lambda t: t[2].bic)],
        "best_pair": None if pair is None else {k: v for k, v in pair.items() if k not in ("follow", "fit", "first")},
        "skipped": skipped,
        "cross_validation": {"groups": groups_text, "n_groups": int(np.unique(groups).size),
                             "baseline_rmse_Nm": cv_null, "method": "leave-one-group-out, one linearised refit "
                             "per group"},
        "structure": s_null.to_dict(), "structure_after_best": s_best.to_dict() if results else None,
        "trends": [f for f in s_null.findings if f["test"] == "kruskal"],
        "outliers": {k: v for k, v in outl.items() if k != "index"}, "robust": robust_info, "unit_hint": hint,
        "model_mismatch": mismatch, "scale_check": problem.scale_check(final.predicted),
        "verdict": verdict, "proposals": proposals, "rows": row_table(problem, final.predicted, final.k, outl["index"]),
        "sigma_label": problem.sigma_label, "notes": problem.data.notes + problem.notes,
    }


def _overdispersion(problem: Problem, null: FitResult, results, pairs=()) -> float:
    """With a known sigma, scale the evidence by ``c = chi^2/dof`` of the best model when that exceeds 1.

    A stated sigma that is too small inflates every chi^2 difference by the same factor and would
    make random improvements look like strong evidence. Dividing chi^2 by the overdispersion
    ``c`` of the best-fitting model (a quasi-likelihood BIC, as QAIC does; Burnham & Anderson,
    *Model Selection and Multimodel Inference*, 2002, sec. 6.2) keeps the ranking honest; with an
    honest sigma ``c`` is 1 and nothing changes. The best model is the best of every model scored,
    single effects and pairs alike, and every score (adding nothing, singles, pairs) is divided by the
    same ``c``: one evidence scale. Returns ``c`` (1 without a known sigma).
    """
    scored = [r for _, r in results] + [r for _, _, r in pairs]
    if not problem.known_scale or not scored:
        return 1.0
    best = min(scored, key=lambda r: r.bic)
    dof = problem.n - best.k
    c = max(1.0, best.rss / dof) if dof > 0 else 1.0
    for r in [null] + scored:
        on_evidence_scale(r, problem.n, c)
    return c


def _retune(problem: Problem, configured: FitResult | None, null: FitResult, refit_existing, c_hat: float
            ) -> dict[str, Any] | None:
    """Do these data want other values for the effects already in the joint? (Every candidate refits them.)

    Returns None without fitted existing effects; else the configured values, the BIC gain of
    refitting them (``significant`` at :data:`EVIDENCE_STRONG`) and the configured model's lack of
    fit. ``values`` and ``text`` are those of the model the verdict rests on, set by :func:`diagnose`.
    """
    if configured is None:
        return None
    gain = configured.bic - null.bic
    f = configured.fitness
    as_is = (f" As configured, the model leaves {f.ratio_to_noise:.2g} times the noise ({f.text})."
             if problem.floor.exists and f.passes is False else "")
    return {"significant": bool(gain >= EVIDENCE_STRONG), "bic_gain": gain, "values": [],
            "configured_fitness": f.to_dict(), "text": "",
            "configured": {f"{st.name}.{k}": float(v) for st in refit_existing for k, v in st.params.items()
                           if k in st.effect.fitted_params},
            "effects": [st.name for st in refit_existing], "as_is": as_is}


def _retune_parts(retune: dict, final: FitResult) -> list[str]:
    """``name = value +/- se (configured ...)`` of the joint's own effects, as ``final`` refitted them."""
    params, errs = final.params(), final.errors()
    parts = []
    for name, was in retune["configured"].items():
        eff, _, pname = name.partition(".")
        value = params.get(eff, {}).get(pname)
        if value is None:
            continue
        se = errs.get(eff, {}).get(pname)
        parts.append(f"{name} = {value:.4g}" + (f" +/- {se:.2g}" if se is not None else "") + f" (configured {was:.4g})")
    return parts


def _retune_sentence(retune: dict, final: FitResult) -> str:
    """The refit of the joint's own effects, with the values of ``final`` (the model the verdict rests on)."""
    parts = _retune_parts(retune, final)
    return (f"The effects already in the joint ({', '.join(retune['effects'])}) are refitted with every candidate, and "
            f"these data want other values: {'; '.join(parts)}; refitting them improves the BIC by "
            f"{retune['bic_gain']:.1f} over the configured values.{retune['as_is']}")


def _verdict(problem: Problem, null: FitResult, results, cands, s_null, s_best, hint, robust_info,
             cv_null: float | None, follow: dict | None = None, c_hat: float = 1.0,
             retune: dict | None = None, pair: dict | None = None) -> dict[str, Any]:
    floor = problem.floor
    few = problem.n < 3
    prefix = ""
    retuned = bool(retune and retune["significant"])
    if c_hat > 1.0:
        prefix += (f"The best model's chi^2/dof is {c_hat:.3g}, above 1, so every BIC difference here is divided by "
                  f"that factor (a stated noise that is too small cannot inflate the evidence). ")
    if robust_info is not None:
        if robust_info["lines"]:
            prefix += (f"{len(robust_info['lines'])} row(s) (lines {', '.join(map(str, robust_info['lines'][:8]))}) "
                      f"were flagged as outliers by a robust (soft-L1) fit of {robust_info['model']} and left out; "
                      f"the ranking, lack-of-fit tests and structure tests below use the {problem.n} inliers. ")
        else:
            prefix += "A robust (soft-L1) fit flags no row as an outlier. "
    def out(kind, confidence, headline, message, effect=None, final=null, **extra):
        # the values the data want for the joint's own effects: those of the model the verdict rests on
        # (refitted together with the named effect, when there is one), not of "add nothing"
        lead = _retune_sentence(retune, final) + " " if retuned else ""
        return {"kind": kind, "confidence": confidence, "effect": effect, "headline": headline,
                "message": prefix + lead + message, "noise_source": floor.source, "_final": final, **extra}

    misfit = problem.metrics(null.predicted)
    rms = (f"{misfit['rms_pct']:.3g} % rms ({misfit['rmse_Nm']:.3g} N*m)" if misfit["rms_pct"] is not None
           else f"{misfit['rmse_Nm']:.3g} N*m rms")
    if hint:
        return out("scale_mismatch", "none", f"check units: measured/predicted = {hint['ratio']:.4g}",
                   hint["message"] + ". The candidates below were fitted to data that are probably in another "
                   "unit; no verdict about missing effects is drawn from them.")
    names = ", ".join(st.name for st in problem.joint.effects if st.effect.fitted_params)

    def refit_verdict(lead: str):
        """No new effect is needed, but the existing ones need other values: say so, never 'within noise'."""
        f = null.fitness
        if floor.exists and f.passes:
            conf = "high" if f.agrees else "moderate"
            reach = (f"With them refitted the model reaches the noise ({f.text}) and "
                     f"{structure_clause(s_null)}." if f.agrees else
                     f"With them refitted no misfit is detected ({f.text}), but {f.weakness}.")
        else:
            conf = "low"
            reach = (f"With them refitted {structure_clause(s_null)}; the noise level is unknown, so "
                     f"whether they reach it cannot be said (to settle it, {SETTLE_NOISE}).")
        return out("refit_existing", conf, f"refit {names}: its configured values are off",
                   lead + reach + f" Write the new values with `fit --with {names.replace(', ', ' --with ')}`, then "
                   f"compare again.", effect=names.split(", ")[0])

    if not results:
        if retuned and not s_null.any_significant and not (floor.exists and null.fitness.passes is False):
            return refit_verdict("No new candidate effect can be tested with these data. ")
        return out("no_candidates", "none", "no testable candidate",
                   "No candidate effect can be tested with these data (see the reasons listed). "
                   + _baseline_clause(problem, null, s_null, rms))
    best_eff, best = results[0]
    gain = null.bic - best.bic
    share = cands[0]["explained_share"]
    if pair is not None:
        return _pair_verdict(problem, null, best_eff, pair, out)
    if gain < EVIDENCE_STRONG:
        stext = _structure_text(s_null)
        lead = (f"No candidate in the library improves the fit enough: the best, {best_eff.name}, changes the BIC "
                f"by {-gain:+.1f} (an improvement of at least {EVIDENCE_STRONG:g} is needed). ")
        if retuned and not s_null.any_significant and not (floor.exists and null.fitness.passes is False):
            return refit_verdict(lead)
        if s_null.any_significant:
            cols = _structure_columns(s_null)
            return out("unexplained", "none", "nothing in the library explains it",
                       lead + f"Yet {stext}. The missing effect depends on {', '.join(repr(c) for c in cols)} in a way "
                       f"no built-in effect does: write a plug-in effect that uses it (see `bearingtrade effects`)."
                       + (f" The misfit is {null.fitness.ratio_to_noise:.2g} times the noise ({null.fitness.text})."
                          if null.fitness.passes is False else ""), column=cols[0], columns=cols)
        if floor.exists and null.fitness.passes is False:
            return out("unexplained", "none", "nothing in the library explains it",
                       lead + _unexplained_misfit(problem, null))
        if floor.exists and null.fitness.passes:
            if problem.outliers(null.predicted)["rows"]:
                return out("outliers", "none", "outliers",
                           lead + (f"Apart from outlier rows no misfit is detected ({null.fitness.text}), but "
                                   f"{null.fitness.weakness}." if null.fitness.weak else
                                   f"Apart from outlier rows the model's misfit is at the noise ({null.fitness.text})."))
            if null.fitness.weak:
                return out("not_detected", "none", "no misfit detected, but the test is weak",
                           lead + f"No misfit is detected ({null.fitness.text}; noise floor: {floor.text}) and "
                           f"{structure_clause(s_null)}, but {null.fitness.weakness}. So it cannot be said that the "
                           f"model agrees within the noise: it leaves an unexplained {rms}.")
            if not s_null.findings:
                return out("not_detected", "none", "no misfit detected; structure untested",
                           lead + f"The model's misfit is at the noise ({null.fitness.text}; noise floor: "
                           f"{floor.text}), but {structure_clause(s_null)}, so it cannot be said that the model "
                           f"agrees within the noise.")
            return out("within_noise", "none", "agrees within noise",
                       lead + f"The model's misfit is at the noise ({null.fitness.text}; noise floor: {floor.text}) "
                       f"and {structure_clause(s_null)}. The model agrees with these data within their noise.")
        if floor.exists:
            return out("untested", "none", "no missing effect evident; fit untested",
                       lead + f"{_cap(structure_clause(s_null))}, but the noise floor allows no goodness-of-fit "
                       f"test here ({null.fitness.text}). The model leaves {rms}.")
        return out("noise_unknown", "none", "noise unknown: no missing effect evident",
                   lead + f"{_cap(structure_clause(s_null))}. But the noise level of these data is "
                   f"unknown, so whether the model agrees within it cannot be said: it leaves an unexplained {rms}. "
                   f"To settle it, {SETTLE_NOISE}."
                   + (f" Only {problem.n} measurement(s): very weak evidence either way." if few else ""))

    tied = [c for c in cands[1:] if c["delta_bic"] < EVIDENCE_STRONG]
    fit_fails = floor.exists and (best.fitness.passes is False or beyond_noise(best))
    remaining = s_best.any_significant
    if tied:
        names = [best_eff.name] + [c["effect"] for c in tied]
        other = next(r for e, r in results if e.name == tied[0]["effect"])
        sep = _separating_measurement(problem, best, other)
        hints = [e.fit_hint for e, _ in results if e.name in names and e.fit_hint]
        where = (f" Their fitted models differ most when {sep['column']} varies (by {sep['difference_pct']:.1f}% at "
                 f"{sep['column']} = {sep['at']:.3g} {sep['unit']}): a measurement there would separate them."
                 if sep["column"] and sep["difference_pct"] > 0.5 else
                 " No single test variable separates them by more than 0.5 %.")
        tail = ""
        if fit_fails:
            tail += f" Even the best leaves {best.fitness.ratio_to_noise:.2g} times the noise ({best.fitness.text})."
        if remaining:
            tail += f" Afterwards {_structure_text(s_best)}."
        return out("confounded", "low", f"cannot be told apart: {', '.join(names)}",
                   f"The leading candidates cannot be told apart with these data: {', '.join(names)} "
                   f"(delta BIC < {EVIDENCE_STRONG:g}). Each explains the residual about equally well."
                   + where + (" Also: " + "; ".join(hints) + "." if hints else "") + tail
                   + (f" Only {problem.n} measurement(s): every candidate with as many parameters fits "
                      f"exactly, so this is weak evidence." if few else ""),
                   effect=best_eff.name, final=best, confounded_with=names[1:], separating_measurement=sep)
    c0 = cands[0]
    params = _param_text(c0["params"], c0["stderr"])
    second = cands[1]["delta_bic"] if len(cands) > 1 else math.inf
    evidence = (f"It improves the BIC by {gain:.1f} over adding nothing, leads the next candidate by "
                + (f"{second:.1f}" if math.isfinite(second) else "- (the only candidate)")
                + f", and explains {100 * share:.0f}% of the weighted residual (RMSE {null.rmse_Nm:.3g} -> "
                f"{best.rmse_Nm:.3g} N*m).")
    if (fit_fails or remaining) and follow and follow["reaches"] and follow["gain"] >= EVIDENCE_STRONG \
            and floor.exists:
        r2 = follow["fit"]
        p2 = "; ".join(_param_text(v, r2.errors().get(e, {})) for e, v in follow["params"].items())
        return out("found", "moderate", f"found: {best_eff.name} + {follow['effect']}",
                   f"Two library effects are missing: {best_eff.name} explains {100 * share:.0f}% of the weighted "
                   f"residual (BIC better by {gain:.1f}) but alone "
                   + (f"leaves {best.fitness.ratio_to_noise:.2g} times the noise" if fit_fails else
                      "leaves residual structure")
                   + f"; with {follow['effect']} as well (BIC better by another {follow['gain']:.1f}; {p2}) the fit "
                   + (f"shows no misfit ({r2.fitness.text}; a weak test: {r2.fitness.weakness})"
                      if r2.fitness.passes and r2.fitness.weak else
                      f"reaches the noise ({r2.fitness.text})" if r2.fitness.passes else
                      "leaves no significant residual structure")
                   + (f". These data cannot tell {follow['effect']} from {', '.join(follow['tied'])} (delta BIC < "
                      f"{EVIDENCE_STRONG:g}): any of them fits as well; a measurement that varies what they depend on "
                      f"would separate them" if follow.get("tied") else "")
                   + f". Fit both (fit --with {best_eff.name} --with {follow['effect']}), then diagnose again.",
                   effect=best_eff.name, final=r2, also=[follow["effect"]], also_bic_gain=follow["gain"],
                   **({"also_confounded_with": follow["tied"]} if follow.get("tied") else {}))
    if fit_fails or remaining:
        why = []
        if follow is not None and not follow["reaches"]:
            r2 = follow["fit"]
            why_pair = (f"no second library effect fixes it (the best pair, with {follow['effect']}, still "
                        + (f"leaves {r2.fitness.ratio_to_noise:.2g} times the noise" if r2.fitness.passes is False
                           else "leaves residual structure") + ")")
        else:
            why_pair = None
        if fit_fails:
            why.append(f"its fit leaves {best.fitness.ratio_to_noise:.2g} times the noise ({best.fitness.text})")
        if remaining:
            why.append(_structure_text(s_best))
        cols = _structure_columns(s_best)
        plug = (f" write a plug-in effect that depends on {', '.join(repr(c) for c in cols)}" if cols else
                " write a plug-in effect for it")
        if why_pair:
            advice = (f" {why_pair[0].upper() + why_pair[1:]}: the cause most likely lies outside the library, and "
                      f"{best_eff.name} only stands in for part of it. To model it,{plug}.")
        else:
            advice = (f" Either a second effect is missing too (add {best_eff.name}, then run diagnose again), or "
                      f"the cause lies outside the library and {best_eff.name} only stands in for part of it: "
                      f"then{plug}.")
        return out("explains_part", "low", f"{best_eff.name} explains part; the rest is unexplained",
                   f"{best_eff.name} ({params}) explains {100 * share:.0f}% of the weighted residual (BIC better by "
                   f"{gain:.1f}), but not all of it: {'; and '.join(why)}." + advice,
                   effect=best_eff.name, final=best, explained_share=share, remaining_columns=cols)
    reasons_not_high = []
    if gain < EVIDENCE_VERY_STRONG or second < EVIDENCE_VERY_STRONG:
        reasons_not_high.append(f"the evidence is strong but not very strong (delta BIC {min(gain, second):.1f} < "
                                f"{EVIDENCE_VERY_STRONG:g})")
    if few or problem.n - best.k < 3:
        reasons_not_high.append(f"only {problem.n} rows")
    if c0["at_bound"]:
        reasons_not_high.append(f"{', '.join(c0['at_bound'])} sits on its bound")
    if c0["predicts_held_out"] is False:
        reasons_not_high.append(f"it does not predict held-out groups ({c0['cv_rmse_Nm']:.3g} N*m cross-validated "
                                f"vs {(cv_null if cv_null is not None else null.rmse_Nm):.3g} without it)")
    if problem.outliers(best.predicted)["rows"]:
        reasons_not_high.append("some rows are outliers of its fit")
    if floor.exists and best.fitness.passes and best.fitness.weak:
        reasons_not_high.append("its lack-of-fit test is weak")
    if not floor.exists:
        reasons_not_high.append("there is no noise floor, so whether it reaches the noise is unknown")
    conf = "moderate" if reasons_not_high else "high"
    if floor.exists:
        reach = (f" No misfit of its fit is detected ({best.fitness.text}; noise floor: {floor.source}), but "
                 f"{best.fitness.weakness}; for its residual, {structure_clause(s_best)}." if best.fitness.passes
                 and best.fitness.weak else
                 f" Its fit reaches the noise ({best.fitness.text}; noise floor: {floor.source}); for its residual, "
                 f"{structure_clause(s_best)}." if best.fitness.passes else
                 f" For its residual, {structure_clause(s_best)}; the noise floor allows no goodness-of-fit test "
                 f"({best.fitness.text}).")
    else:
        reach = (f" For its residual, {structure_clause(s_best)}; but the noise level is unknown, so whether anything "
                 f"else is missing cannot be said; to settle it, {SETTLE_NOISE}.")
    cv = (f" It predicts held-out groups ({c0['cv_rmse_Nm']:.3g} vs {(cv_null if cv_null is not None else null.rmse_Nm):.3g} N*m "
          f"cross-validated without it)." if c0["predicts_held_out"] else "")
    if not floor.exists:  # "found" needs a fit that reaches the noise; without a floor: the best, and by how much
        return out("best", conf, f"best: {best_eff.name} (noise level unknown)",
                   f"The best candidate is {best_eff.name} ({params}). {best_eff.physics} " + evidence + reach + cv
                   + " Not high confidence: " + "; ".join(reasons_not_high) + ".", effect=best_eff.name, final=best)
    return out("found", conf, f"found: {best_eff.name}",
               f"Most likely missing: {best_eff.name} ({params}). {best_eff.physics} " + evidence + reach + cv
               + (" Not high confidence: " + "; ".join(reasons_not_high) + "." if reasons_not_high else ""),
               effect=best_eff.name, final=best)


def _pair_verdict(problem: Problem, null: FitResult, best_eff: Effect, pair: dict, out) -> dict[str, Any]:
    """The verdict when a pair of library effects beats every single one by a clear BIC margin."""
    floor = problem.floor
    r2 = pair["fit"]
    a, b = pair["effects"]
    follow = pair["follow"]
    s2 = follow["structure"]
    p2 = "; ".join(_param_text(v, r2.errors().get(e, {})) for e, v in follow["params"].items() if e in (a, b))
    share = 1.0 - r2.rss / null.rss if null.rss > 0 else 0.0
    lead = (f"Together, {a} and {b} ({p2}) describe these data better than any single effect: the BIC is better by "
            f"{pair['margin_over_best_single']:.1f} than with the best single one ({best_eff.name}) and by "
            f"{-pair['bic_vs_none']:.1f} than adding nothing; they explain {100 * share:.0f}% of the weighted "
            f"residual (RMSE {null.rmse_Nm:.3g} -> {r2.rmse_Nm:.3g} N*m).")
    rivals = pair["rivals"]
    tie = (f" Other pairs fit about as well (delta BIC < {EVIDENCE_STRONG:g}): "
           f"{'; '.join(' + '.join(x) for x in rivals)}; a measurement that varies what they depend on would "
           f"separate them." if rivals else "")
    fix = f" Fit both (fit --with {a} --with {b}), then diagnose again."
    extra = {"effect": a, "final": r2, "also": [b], "also_bic_gain": follow["gain"], "pair": [a, b],
             "pair_margin": pair["margin_over_best_single"]}
    if rivals:
        extra["confounded_pairs"] = rivals
    if not floor.exists:
        conf = "moderate" if (pair["margin_over_best_single"] >= EVIDENCE_VERY_STRONG and not rivals) else "low"
        left = (f" Afterwards {_structure_text(s2)}." if s2.any_significant else
                f" For their residual, {structure_clause(s2)}.")
        return out("best", conf, f"best: {a} + {b} (noise level unknown)",
                   lead + left + f" The noise level of these data is unknown, so whether this pair reaches it (and "
                   f"nothing else is missing) cannot be said; to settle it, {SETTLE_NOISE}." + tie + fix, **extra)
    if follow["reaches"]:
        f = r2.fitness
        reach = (f" Their fit shows no misfit ({f.text}), but the test is weak: {f.weakness}." if f.weak else
                 f" Their fit reaches the noise ({f.text}; noise floor: {floor.source}); for their residual, "
                 f"{structure_clause(s2)}.")
        return out("found", "low" if rivals else "moderate", f"found: {a} + {b}",
                   "Two library effects are missing. " + lead + reach + tie + fix, **extra)
    why = (f"their fit leaves {r2.fitness.ratio_to_noise:.2g} times the noise ({r2.fitness.text})"
           if r2.fitness.passes is False else _structure_text(s2))
    cols = _structure_columns(s2)
    plug = (f"write a plug-in effect that depends on {', '.join(repr(c) for c in cols)}" if cols else
            "write a plug-in effect for the rest")
    return out("explains_part", "low", f"{a} + {b} explain part; the rest is unexplained",
               lead + f" But not all of it: {why}. The rest most likely lies outside the library: to model it, "
               f"{plug}." + tie, explained_share=share, remaining_columns=cols,
               **{k: v for k, v in extra.items()})


def _baseline_clause(problem: Problem, null: FitResult, s_null, rms: str) -> str:
    if s_null.any_significant:
        return f"The model leaves {rms} and {_structure_text(s_null)}."
    if problem.floor.exists and null.fitness.passes is False:
        return _unexplained_misfit(problem, null)
    if problem.floor.exists and null.fitness.passes and null.fitness.weak:
        return f"No misfit is detected ({null.fitness.text}), but {null.fitness.weakness}; it leaves {rms}."
    if problem.floor.exists and null.fitness.passes:
        return f"The model's misfit is at the noise ({null.fitness.text})."
    return f"The model leaves {rms}; the noise level is unknown ({SETTLE_NOISE})."


def _unexplained_misfit(problem: Problem, null: FitResult) -> str:
    f = null.fitness
    floor = problem.floor
    base = f"The model's misfit is {f.ratio_to_noise:.2g} times the noise ({f.text}) and no column shows structure. "
    if floor.known and floor.pure is not None:
        if floor.findings:
            return base + (f"The replicates say why: {floor.findings[0]}. With a realistic uncertainty the model may "
                           f"well agree.")
        return base + ("The replicates confirm the stated uncertainty, so the misfit is significant (a correct model "
                       "fails this test in 1 data set in 100): something outside the library is probably missing, and "
                       "it does not follow any single column. A plug-in effect would be needed.")
    if floor.known:
        return base + ("Either the stated uncertainty is too small, or something outside the library is missing; these "
                       "data cannot tell which. Replicates (repeat some settings) would: their scatter measures the "
                       "noise directly.")
    return base + ("The replicates measure the noise directly, so the misfit is significant (a correct model fails "
                   "this test in 1 data set in 100): something outside the library is probably missing, and it does "
                   "not follow any single column. A plug-in effect would be needed.")
