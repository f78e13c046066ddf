"""The ``fit`` workflow as a library call: choose the targets, fit, score before and after, build the new joint.

The CLI only parses options and renders what :func:`fit_workflow` returns, so a Python user gets
exactly the same answers::

    from bearingtrade.fitting.workflow import fit_workflow
    outcome = fit_workflow(problem, with_=["thermal_preload"])
    outcome.report["params"], outcome.joint          # the fitted joint, ready to write
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import FitError
from ..model.plausible import plausibility_notes
from .compare import row_table, structure
from .diagnose import column_unit
from .outliers import listed_outliers, robust_f_scale, robust_outliers
from .fit import FitResult, fit, free_input_candidates
from .problem import Problem


@dataclass
class FitOutcome:
    """What :func:`fit_workflow` returns: a JSON-ready report, the fitted joint and the fit itself."""

    report: dict[str, Any]
    joint: Any
    result: FitResult
    problem: Problem


def _suggest(name: str, valid) -> str:
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(sorted(valid))}"


def _targets(problem: Problem, with_: Sequence[str], free: Sequence[str], hold_existing: bool):
    joint = problem.joint
    existing = {s.name: s for s in joint.effects}
    targets = []
    for name in with_:
        if name not in joint.registry:
            raise FitError(f"--with {name}: unknown effect{_suggest(name, joint.registry)}")
        targets.append(existing.get(name) or joint.registry[name])
    targets += free_input_candidates(problem, list(free))
    if not hold_existing:
        named = {t.name for t in targets}
        targets = [s for s in joint.effects if s.effect.fitted_params and s.name not in named] + targets
    names = [t.name for t in targets]
    if len(set(names)) != len(names):
        raise FitError("an effect or input is named twice in --with/--free")
    fixed = [s for s in joint.effects if s.name not in names]
    return targets, fixed, names


def _check(res: FitResult) -> None:
    if res.unidentifiable:
        together = " (only a combination of them is determined)" if len(res.unidentifiable) > 1 else ""
        raise FitError(f"the data cannot determine {' and '.join(res.unidentifiable)}{together}; add measurements "
                       f"that vary what they depend on, or fit fewer parameters")
    if not res.success:
        raise FitError(f"the fit did not converge: {res.message}")


def fit_workflow(problem: Problem, with_: Sequence[str] = (), free: Sequence[str] = (), hold_existing: bool = False,
                 robust: bool = False) -> FitOutcome:
    """Fit effects (``with_``) and/or config inputs (``free``) to the data and score the result.

    Effects already in the joint are refitted with the new ones unless ``hold_existing``. With
    ``robust``, outliers are found by a robust (soft-L1) fit first and every figure after that
    (parameters, errors, lack of fit, BIC) comes from ordinary least squares on the inliers.
    The BIC before counts the parameters that the fit will refit, so the "after" of one fit and
    the "before" of the next fit of the same model agree.
    """
    if not with_ and not free:
        raise FitError("name at least one --with EFFECT or --free INPUT")
    joint = problem.joint
    targets, fixed, names = _targets(problem, with_, free, hold_existing)
    robust_info = None
    if robust:
        idx, robust_info, _ = robust_outliers(problem, targets, fixed, robust_f_scale(problem, joint.effects),
                                              " + ".join(names))
        if idx.size:
            problem = problem.without(idx)
    before = np.asarray(problem.predict(joint.effects).torque_Nm, dtype=float)
    k_before = sum(len(s.effect.fitted_params) for s in joint.effects if s.name in names)
    res = fit(problem, targets, fixed)
    _check(res)
    rss_before = problem.rss(before)
    mb, ma = problem.metrics(before), problem.metrics(res.predicted)
    params, errs = res.params(), res.errors()
    bounds = resolution_bounds(problem, res)
    for name in bounds:
        eff, _, pname = name.partition(".")
        errs[eff][pname] = None  # a bound, not a value +/- SE
    labels = res.names
    corr = {} if res.correlation is None else {
        f"{labels[i]} ~ {labels[j]}": float(res.correlation[i, j]) for i in range(len(labels))
        for j in range(i + 1, len(labels)) if np.isfinite(res.correlation[i, j])}
    cov = res.covariance()
    outl = listed_outliers(problem, res)
    s_after = structure(problem, res.predicted, res.k)
    units = {f"{e}.{p}": (joint.registry[e].params[p].unit if e in joint.registry else column_unit(p))
             for e, p in res.fitted}

    # the new joint: fitted inputs replace the config's, fitted effects keep the joint's order
    new_inputs = {k: v[k] for k, v in params.items() if k in joint.inputs and list(v) == [k]}
    fitted_effects = {s.name: s for s in res.settings if s.name not in new_inputs}
    existing = {s.name for s in joint.effects}
    order = [s.name for s in joint.effects] + [n for n in names if n not in existing and n not in new_inputs]
    new_joint = dataclasses.replace(joint, inputs=dict(joint.inputs, **new_inputs),
                                    effects=[fitted_effects[n] for n in order if n in fitted_effects])

    # plot against what the new effects depend on, else the column the residual structure names
    varying = [c for c, v in problem.columns.items() if np.unique(v).size > 1]
    new = [joint.registry[n] for n in with_ if n not in existing]
    needs = [c for e in new for c in e.needs if c in varying]
    s_before = structure(problem, before, k_before) if varying and not needs else None
    top = next((c for f in (s_before.significant if s_before else []) for c in f["columns"] if c in varying), None)
    xcol = needs[0] if needs else (top or (varying[0] if varying else None))

    provenance = {
        "data": str(problem.data.path), "date": _today(), "error_model": problem.error_model,
        "noise": problem.floor.text, "rows": problem.n, "parameters": labels,
        "values": [float(v) for v in res.values],
        "stderr": [None if se is None else se for se in (errs[e][p] for e, p in res.fitted)],
        "covariance": None if cov is None else [[float(x) if np.isfinite(x) else None for x in r] for r in cov],
        "bic": res.bic, "fitness": res.fitness.text,
    }
    report = {
        **problem.summary(), "with": names, "provenance": provenance, "params": params, "stderr": errs, "units": units,
        "at_bound": res.at_bound, "stderr_note": res.stderr_note, "correlations": corr,
        "resolution_bounds": bounds,
        "covariance": None if cov is None else {"parameters": labels, "matrix": cov},
        "rmse_before_Nm": mb["rmse_Nm"], "rmse_after_Nm": ma["rmse_Nm"], "metrics_before": mb, "metrics_after": ma,
        "fitness_before": problem.fitness(rss_before, k_before).to_dict(), "fitness_after": res.fitness.to_dict(),
        "bic_before": problem.bic(rss_before, k_before), "bic_after": res.bic, "evidence": "BIC (Schwarz)",
        "structure_after": s_after.to_dict(), "outliers": {k: v for k, v in outl.items() if k != "index"},
        "unit_hint": problem.unit_hint(res.predicted), "model_mismatch": problem.mismatch(res.predicted),
        "robust": robust_info, "message": res.message,
        "x_column": xcol, "x_unit": column_unit(xcol) if xcol else "",
        "rows": row_table(problem, res.predicted, res.k, outl["index"]), "predicted_before_Nm": before,
        "sigma_label": problem.sigma_label, "notes": problem.data.notes + problem.notes,
        "plausibility": plausibility_notes(params, joint.inputs, joint.lubrication),
    }
    report["rows"]["predicted_before_Nm"] = before
    return FitOutcome(report, new_joint, res, problem)


def resolution_bounds(problem: Problem, res: FitResult) -> dict[str, dict[str, Any]]:
    """Fitted parameters these data do not resolve, as bounds: today the Dahl rest slope on a trace.

    The rest slope shows only through the pre-rolling angle ``T_ss / sigma``; it is not resolved when that
    angle is below the trace's angle resolution (angle noise, encoder step, reversal dead band) or when the
    fit with ``sigma`` fixed at "infinity" (the others refitted) is worse by less than a chi-square of 4
    (:func:`bearingtrade.fitting.rig.rest_slope_resolution`). Returns ``{"dahl.rest_slope_Nm_per_rad":
    {...}}`` for an unresolved one, else ``{}``.
    """
    from ..effects import EffectSetting
    from .rig.dahl_fit import angle_resolution_deg, rest_slope_resolution
    if not problem.is_trace or not any(e == "dahl" and p == "rest_slope_Nm_per_rad" for e, p in res.fitted):
        return {}
    kin = problem.kin
    sigma = float(res.params()["dahl"]["rest_slope_Nm_per_rad"])
    t_ss = float(problem.reference_Nm)
    res_deg = angle_resolution_deg(kin)[0]
    delta = None
    if res_deg > 0 and t_ss > 0:
        big = t_ss / math.radians(1e-3 * res_deg)
        fitted = {e for e, _ in res.fitted}
        dahl = next(s for s in res.settings if s.name == "dahl")
        steep = EffectSetting(dahl.effect, dict(dahl.params, rest_slope_Nm_per_rad=max(big, sigma)))
        free = [s for s in res.settings if s.name in fitted and s.name != "dahl"]
        fixed = [s for s in res.settings if s.name not in fitted] + [steep]
        try:
            r_big = fit(problem, free, fixed)
            dof = max(problem.n - res.k, 1)
            s2 = 1.0 if problem.known_scale else res.rss / dof
            if s2 > 0:
                delta = (r_big.rss - res.rss) / s2
        except FitError:
            delta = None
    info = rest_slope_resolution(kin, t_ss, sigma, delta)
    return {} if info["resolved"] else {"dahl.rest_slope_Nm_per_rad": info}


def _today() -> str:
    import datetime
    return datetime.date.today().isoformat()


def summary_line(report: dict[str, Any]) -> str:
    """One sentence on the fit's quality against the noise, built only on the evidence."""
    fa = report["fitness_after"]
    if report["noise"]["source"] == "none":
        return ("The noise level is unknown, so whether this fit reaches it cannot be said "
                f"(RMSE after {report['rmse_after_Nm']:.3g} N*m).")
    if fa["passes"] is None:
        return f"No goodness-of-fit test is possible here: {fa['text']}."
    if fa["passes"] and fa.get("weak"):
        return (f"No misfit of the fit is detected ({fa['text']}), but the test is weak: it catches a fit that leaves "
                f"{fa['detects_rms_over_noise']:.2g} times the noise only {fa['detect_power']:.0%} of the time, so "
                f"whether the fit reaches the noise cannot be said; more rows or repeated settings would settle it.")
    if fa["passes"]:
        return f"The fit reaches the noise ({fa['text']})."
    ratio = fa["rms_over_noise"]
    return (f"The fit does not reach the noise: it leaves {ratio:.2g} times the noise ({fa['text']})."
            if ratio is not None and math.isfinite(ratio) else f"The fit does not reach the noise ({fa['text']}).")
