"""Model against measurements: compare, fit effects, diagnose which effect is missing.

Error model (stated in every report):

* ``sigma``: the data give ``torque_sigma_Nm``; residuals are divided by it and
  the scale is known (chi-square).
* ``relative`` (default without sigma): the noise is proportional to the torque,
  as for torque transducers quoted in % of reading; residuals are divided by the
  measured torque and the common scale is estimated.
* ``absolute``: equal noise on every row, in N*m, scale estimated.

Evidence is the BIC (Schwarz): ``n ln(RSS_w/n) + k ln n`` with the scale
estimated, or ``chi^2 + k ln n`` with known sigma. A candidate must beat the
model without it by ``EVIDENCE_STRONG`` to be named; two candidates closer than
``EVIDENCE_STRONG`` to each other cannot be told apart (Kass & Raftery 1995:
6 = strong, 10 = very strong). AICc is reported alongside.

scipy is imported inside the functions that need it (``least_squares``, ``stats``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .config import FREE_INPUTS, INPUT_SPEC, Joint
from .effects import CONDITIONS, Effect, EffectSetting, free_input_effect
from .errors import DataError, FitError
from .measurements import Measurements
from .model import INPUT_KEYS, evaluate

ERROR_MODELS = ("auto", "sigma", "relative", "absolute")
EVIDENCE_STRONG = 6.0
EVIDENCE_VERY_STRONG = 10.0
#: p-value (after Bonferroni over the columns) below which a residual trend counts as real.
TREND_ALPHA = 1e-3
#: Relative residual floor: below it, fits are "exact" and compared as equals (1 ppm).
RESIDUAL_FLOOR = 1e-6


def column_unit(name: str) -> str:
    if name in INPUT_SPEC:
        return INPUT_SPEC[name][1]
    if name in CONDITIONS:
        return CONDITIONS[name].unit
    return name.rsplit("_", 1)[-1] if "_" in name else "-"


def column_label(name: str) -> str:
    """Axis label for a column: ``axial_preload_N`` -> ``axial preload [N]``."""
    parts = name.split("_")
    n_unit = 2 if name.endswith("_deg_s") else 1
    stem = "_".join(parts[:-n_unit]) if len(parts) > n_unit else name
    return f"{stem.replace('_', ' ')} [{column_unit(name)}]"


# ----------------------------------------------------------------------------- the problem

class Problem:
    """A joint, a data set and an error model: predicts, weighs and scores."""

    def __init__(self, joint: Joint, data: Measurements, error_model: str = "auto"):
        if error_model not in ERROR_MODELS:
            raise DataError(f"unknown error model {error_model!r}; choose one of {', '.join(ERROR_MODELS)}")
        if error_model == "sigma" and data.sigma_Nm is None:
            raise DataError(f"{data.path}: --error-model sigma needs a column torque_sigma_Nm")
        if error_model == "auto":
            error_model = "sigma" if data.sigma_Nm is not None else "relative"
        self.joint, self.data, self.error_model = joint, data, error_model
        self.n = data.n
        self.inputs = {k: np.broadcast_to(np.asarray(data.overrides.get(k, joint.inputs[k]), dtype=float), (self.n,))
                       for k in INPUT_KEYS}
        self.conditions = {k: np.broadcast_to(np.asarray(v, dtype=float), (self.n,)) for k, v in joint.conditions.items()}
        self.conditions.update(data.conditions)
        #: things the user should know about how the data meet the model (printed as warnings)
        self.notes: list[str] = []
        for setting in joint.effects:
            for need in setting.effect.needs:
                if need not in self.conditions:
                    neutral = CONDITIONS[need].neutral if need in CONDITIONS else None
                    self.notes.append(f"effect {setting.name!r} needs condition {need!r}, which the data do not give: "
                                      f"using its neutral value {neutral:g}" if neutral is not None else
                                      f"effect {setting.name!r} needs condition {need!r}, which the data do not give")
        y = data.torque_Nm
        if error_model == "sigma":
            self.scale, self.known_scale = data.sigma_Nm, True
        elif error_model == "relative":
            if np.any(y <= 0):
                raise DataError(f"{data.path}: the relative error model needs positive torques; "
                                f"use --error-model absolute")
            self.scale, self.known_scale = np.abs(y), False
        else:
            self.scale, self.known_scale = np.ones_like(y), False
        self.y = y

    @property
    def available_conditions(self) -> set[str]:
        return set(self.data.conditions)

    def predict(self, settings: Sequence[EffectSetting], inputs: dict | None = None):
        return evaluate(inputs or self.inputs, effects=settings, **self.joint.model_options,
                        conditions=self.conditions)

    def weighted(self, pred: np.ndarray) -> np.ndarray:
        return (self.y - pred) / self.scale

    def rss(self, pred: np.ndarray) -> float:
        return float(np.sum(self.weighted(pred) ** 2))

    def floor(self) -> float:
        unit = 1.0 if self.error_model == "relative" else float(np.mean(np.abs(self.y / self.scale)))
        return self.n * (RESIDUAL_FLOOR * unit) ** 2

    def bic(self, rss: float, k: int) -> float:
        if self.known_scale:
            return rss + k * math.log(self.n)
        return self.n * math.log(max(rss, self.floor()) / self.n) + k * math.log(self.n)

    def aicc(self, rss: float, k: int) -> float | None:
        base = rss if self.known_scale else self.n * math.log(max(rss, self.floor()) / self.n)
        if self.n - k - 1 <= 0:
            return None
        return base + 2 * k + 2 * k * (k + 1) / (self.n - k - 1)

    def noise_sigma(self, rss: float, k: int) -> np.ndarray:
        """Per-row noise standard deviation implied by the error model  [N*m]."""
        if self.known_scale:
            return self.scale
        dof = max(self.n - k, 1)
        return self.scale * math.sqrt(rss / dof)


def metrics(y: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    err = pred - y
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(y != 0, err / y, np.nan)
    return {"n": int(y.size), "rmse_Nm": float(np.sqrt(np.mean(err**2))), "mae_Nm": float(np.mean(np.abs(err))),
            "bias_Nm": float(np.mean(err)), "bias_pct": float(100 * np.nanmean(rel)),
            "mape_pct": float(100 * np.nanmean(np.abs(rel))), "rms_pct": float(100 * np.sqrt(np.nanmean(rel**2)))}


# ----------------------------------------------------------------------------- residual trends

def residual_trends(columns: dict[str, np.ndarray], resid: np.ndarray) -> list[dict[str, Any]]:
    """How the standardised residual depends on each column.

    Measure: Kruskal-Wallis H test of the residuals grouped by the column (its
    distinct values when few, else up to 10 quantile bins). Unlike a rank
    correlation it also catches non-monotonic dependence (a ripple over a full
    turn). The Spearman rho is given for the direction. ``p_adjusted`` is
    Bonferroni over the varying columns.
    """
    from scipy import stats
    out = []
    varying = [c for c, v in columns.items() if np.unique(v).size >= 2]
    for name, x in columns.items():
        x = np.asarray(x, dtype=float)
        uniq = np.unique(x)
        row: dict[str, Any] = {"column": name, "unit": column_unit(name), "varies": uniq.size >= 2,
                               "spearman_rho": None, "p_value": None, "p_adjusted": None, "groups": 0}
        if uniq.size >= 2 and x.size >= 6:
            if uniq.size <= 10:
                groups = [resid[x == u] for u in uniq]
            else:
                k = int(min(10, max(3, x.size // 8)))
                edges = np.quantile(x, np.linspace(0, 1, k + 1))
                idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, k - 1)
                groups = [resid[idx == g] for g in range(k)]
            groups = [g for g in groups if g.size]
            if len(groups) >= 2 and np.ptp(resid) > 0:
                h = stats.kruskal(*groups)
                row["p_value"] = float(h.pvalue)
                row["p_adjusted"] = float(min(1.0, h.pvalue * len(varying)))
                row["groups"] = len(groups)
            rho = stats.spearmanr(x, resid).statistic
            row["spearman_rho"] = float(rho) if np.isfinite(rho) else None
        out.append(row)
    out.sort(key=lambda r: (r["p_value"] is None, r["p_value"] if r["p_value"] is not None else 1.0))
    return out


def strongest_trend(trends: list[dict[str, Any]]) -> dict[str, Any] | None:
    tested = [t for t in trends if t["p_adjusted"] is not None]
    return min(tested, key=lambda t: t["p_adjusted"]) if tested else None


# ----------------------------------------------------------------------------- compare

def uncertainty_band(problem: Problem) -> dict[str, Any] | None:
    """Torque band implied by ``[uncertainty]``: each parameter alone, worst-case corners and root-sum-square.

    The worst case sets every parameter at the limit that moves the torque the same way
    (the response is monotone in each). Ratios are to the nominal prediction, per row.
    """
    unc = problem.joint.uncertainty
    if not unc:
        return None
    settings = problem.joint.effects
    base = np.asarray(problem.predict(settings).torque_Nm, dtype=float)
    per, lows, highs = {}, [], []
    corner_lo, corner_hi = dict(problem.inputs), dict(problem.inputs)
    for key, u in unc.items():
        nominal = problem.inputs[key]
        step = u.value * np.abs(nominal) if u.relative else u.value
        down = np.maximum(nominal - step, 1e-9 * np.abs(nominal)) if INPUT_SPEC[key][2] in ("pos", "posint") \
            else np.maximum(nominal - step, 0.0)
        up = nominal + step
        r_dn = problem.predict(settings, dict(problem.inputs, **{key: down})).torque_Nm / base
        r_up = problem.predict(settings, dict(problem.inputs, **{key: up})).torque_Nm / base
        lo, hi = np.minimum(r_dn, r_up), np.maximum(r_dn, r_up)
        per[key] = {"uncertainty": u.text(), "low_ratio": float(np.mean(lo)), "high_ratio": float(np.mean(hi))}
        lows.append(1 - lo)
        highs.append(hi - 1)
        rising = r_up >= r_dn
        corner_hi[key] = np.where(rising, up, down)
        corner_lo[key] = np.where(rising, down, up)
    wc_lo = problem.predict(settings, corner_lo).torque_Nm / base
    wc_hi = problem.predict(settings, corner_hi).torque_Nm / base
    rss_lo = 1 - np.sqrt(np.sum(np.square(lows), axis=0))
    rss_hi = 1 + np.sqrt(np.sum(np.square(highs), axis=0))
    ratio = problem.y / base
    inside_wc = (ratio >= wc_lo) & (ratio <= wc_hi)
    inside_rss = (ratio >= rss_lo) & (ratio <= rss_hi)
    inside_single = {k: bool(np.all((ratio >= v["low_ratio"]) & (ratio <= v["high_ratio"]))) for k, v in per.items()}
    return {"parameters": per, "low_ratio": float(np.mean(wc_lo)), "high_ratio": float(np.mean(wc_hi)),
            "rss_low_ratio": float(np.mean(rss_lo)), "rss_high_ratio": float(np.mean(rss_hi)),
            "rows_inside_worst_case": int(inside_wc.sum()), "rows_inside_rss": int(inside_rss.sum()),
            "inside_single": inside_single, "n": problem.n}


def compare(problem: Problem) -> dict[str, Any]:
    ev = problem.predict(problem.joint.effects)
    pred = np.asarray(ev.torque_Nm, dtype=float)
    m = metrics(problem.y, pred)
    resid = problem.weighted(pred)
    rss = float(np.sum(resid**2))
    sigma = problem.noise_sigma(rss, 0)
    std_resid = resid / (1.0 if problem.known_scale else math.sqrt(rss / max(problem.n, 1)) or 1.0)
    err = pred - problem.y
    order = np.argsort(-np.abs(resid), kind="stable")[: min(5, problem.n)]
    worst = [{"line": problem.data.lines[i], "measured_Nm": float(problem.y[i]), "predicted_Nm": float(pred[i]),
              "error_Nm": float(err[i]), "error_pct": float(100 * err[i] / problem.y[i]) if problem.y[i] else None}
             for i in order]
    columns = problem.data.columns()
    trends = residual_trends(columns, resid) if columns else []
    band = uncertainty_band(problem)
    verdict = None
    if band:
        ratio_mean = float(np.mean(problem.y / pred))
        inside = band["rows_inside_worst_case"] == problem.n
        singles = [k for k, ok in band["inside_single"].items() if ok]
        verdict = (f"measured/predicted = {ratio_mean:.3f}; the worst-case band of the stated uncertainties is "
                   f"[{band['low_ratio']:.3f}, {band['high_ratio']:.3f}] (root-sum-square [{band['rss_low_ratio']:.3f}, "
                   f"{band['rss_high_ratio']:.3f}]). "
                   + (f"{band['rows_inside_worst_case']} of {problem.n} rows lie inside the worst-case band"
                      + (f", {band['rows_inside_rss']} inside the RSS band" if problem.n else "") + ". ")
                   + ("The error is covered by the parameter uncertainty." if inside else
                      "The error is NOT covered by the parameter uncertainty: something is missing from the model.")
                   + (f" A single parameter covers it: {', '.join(singles)}." if singles else
                      " No single parameter alone covers it." if inside else ""))
    return {
        "joint": problem.joint.name, "config": problem.joint.label, "data": str(problem.data.path),
        "measured_column": problem.data.measured_column, "error_model": problem.error_model,
        "metrics": m, "worst_rows": worst, "band_Nm": band, "uncertainty_verdict": verdict, "trends": trends,
        "measured_Nm": problem.y, "predicted_Nm": pred, "sigma_Nm": np.broadcast_to(sigma, (problem.n,)),
        "residual_standardized": std_resid, "columns": columns, "notes": problem.data.notes,
        "effects": [s.name for s in problem.joint.effects],
    }


# ----------------------------------------------------------------------------- fitting

@dataclass
class FitResult:
    settings: list[EffectSetting]
    fitted: list[tuple[str, str]]
    values: np.ndarray
    stderr: np.ndarray | None
    correlation: np.ndarray | None
    rss: float
    k: int
    bic: float
    aicc: float | None
    predicted: np.ndarray
    rmse_Nm: float
    success: bool
    message: str
    unidentifiable: list[str] = field(default_factory=list)

    def params(self) -> dict[str, dict[str, float]]:
        out: dict[str, dict[str, float]] = {}
        for (eff, p), v in zip(self.fitted, self.values):
            out.setdefault(eff, {})[p] = float(v)
        return out

    def errors(self) -> dict[str, dict[str, float | None]]:
        out: dict[str, dict[str, float | None]] = {}
        for i, (eff, p) in enumerate(self.fitted):
            se = None if self.stderr is None or not np.isfinite(self.stderr[i]) else float(self.stderr[i])
            out.setdefault(eff, {})[p] = se
        return out


def free_input_candidates(problem: Problem, keys: Sequence[str] | None = None) -> list[Effect]:
    """Config inputs as fit candidates (``sliding_mu``, ``hysteresis_loss_factor`` by default)."""
    out = []
    for key in (("sliding_mu", "hysteresis_loss_factor") if keys is None else keys):
        if key not in FREE_INPUTS:
            raise FitError(f"cannot free {key!r}; free one of {', '.join(FREE_INPUTS)}")
        if key in problem.data.overrides:
            raise FitError(f"cannot free {key!r}: the data set it row by row (column {key!r})")
        bounds, scale = FREE_INPUTS[key]
        out.append(free_input_effect(key, bounds, scale, INPUT_SPEC[key][1], problem.joint.inputs[key]))
    return out


def fit(problem: Problem, free: Sequence[Effect | EffectSetting], fixed: Sequence[EffectSetting] = ()) -> FitResult:
    """Least-squares fit (scipy ``least_squares``, bounded, trust-region) of the free effects' parameters.

    ``free`` holds effects to fit (from their defaults) or settings to refit (from their values);
    ``fixed`` effects are applied as they are. Standard errors come from the Jacobian at the
    optimum, scaled by the residual variance unless the data give sigma. Parameters the
    data cannot determine are named instead of given NaN errors.
    """
    from scipy.optimize import least_squares

    free_settings = [f if isinstance(f, EffectSetting) else EffectSetting(f, f.defaults()) for f in free]
    slots: list[tuple[int, str]] = []
    x0, lo, hi, xs = [], [], [], []
    for i, s in enumerate(free_settings):
        for pname, prm in s.effect.fitted_params.items():
            slots.append((i, pname))
            v = float(s.params.get(pname, prm.default))
            x0.append(min(max(v, prm.bounds[0]), prm.bounds[1]))
            lo.append(prm.bounds[0])
            hi.append(prm.bounds[1])
            xs.append(prm.scale)
    labels = [(free_settings[i].name, p) for i, p in slots]
    order = [s for s in fixed] + free_settings

    def settings_for(x) -> list[EffectSetting]:
        params = [dict(s.params) for s in free_settings]
        for (i, pname), v in zip(slots, x):
            params[i][pname] = float(v)
        return list(fixed) + [EffectSetting(s.effect, p) for s, p in zip(free_settings, params)]

    def resid(x):
        return problem.weighted(np.asarray(problem.predict(settings_for(x)).torque_Nm, dtype=float))

    k = len(slots)
    if k == 0:
        pred = np.asarray(problem.predict(order).torque_Nm, dtype=float)
        rss = problem.rss(pred)
        return FitResult(order, [], np.array([]), None, None, rss, 0, problem.bic(rss, 0), problem.aicc(rss, 0), pred,
                         float(np.sqrt(np.mean((pred - problem.y) ** 2))), True, "nothing to fit")
    with np.errstate(all="ignore"):
        sol = least_squares(resid, np.array(x0), bounds=(np.array(lo), np.array(hi)), x_scale=np.array(xs),
                            method="trf", max_nfev=200 * (k + 1))
    # least_squares keeps iterates strictly inside the bounds; a value within 1e-5 scales of a bound is on it
    x = np.where(np.abs(sol.x - np.array(lo)) < 1e-5 * np.array(xs), lo, sol.x)
    x = np.where(np.abs(x - np.array(hi)) < 1e-5 * np.array(xs), hi, x)
    rss = float(np.sum(sol.fun**2))
    pred = problem.y - sol.fun * problem.scale
    stderr = corr = None
    unident: list[str] = []
    J = np.asarray(sol.jac, dtype=float)
    dof = problem.n - k
    if dof <= 0:
        unident = [f"{e}.{p}" for e, p in labels] if dof < 0 else []
        msg = (f"{problem.n} rows for {k} parameters: no degrees of freedom left, so no standard errors"
               if dof == 0 else f"{problem.n} rows cannot determine {k} parameters")
    else:
        msg = sol.message
        Js = J * np.array(xs)  # conditioned columns
        names = [f"{e}.{p}" for e, p in labels]
        # Identifiability on unit-norm columns, so the null vectors name every parameter involved,
        # whatever their scales: a column whose typical step (x_scale) moves the weighted residuals by
        # < 1e-10 per row, or a near-null combination (condition number > 1e8).
        norms = np.linalg.norm(Js, axis=0)
        zero = norms <= 1e-10 * math.sqrt(problem.n)
        unident = [names[j] for j in np.nonzero(zero)[0]]
        if np.any(~zero):
            Jn = Js[:, ~zero] / norms[~zero]
            _, sn, vtn = np.linalg.svd(Jn, full_matrices=False)
            idx = np.nonzero(~zero)[0]
            for v in vtn[sn < 1e-8 * sn[0]]:
                unident += [names[idx[j]] for j in np.nonzero(np.abs(v) > 0.1)[0] if names[idx[j]] not in unident]
        _, s, vt = np.linalg.svd(Js, full_matrices=False)
        good = s > max(Js.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
        inv = (vt[good].T / s[good] ** 2) @ vt[good]
        cov = inv * np.outer(xs, xs) * (1.0 if problem.known_scale else rss / dof)
        var = np.diag(cov).copy()
        stderr = np.sqrt(np.where(var > 0, var, np.nan))
        for j, name in enumerate(names):
            if name in unident:
                stderr[j] = np.nan
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(stderr, stderr)
    final = settings_for(x)
    return FitResult(final, labels, x, stderr, corr, rss, k, problem.bic(rss, k), problem.aicc(rss, k), pred,
                     float(np.sqrt(np.mean((pred - problem.y) ** 2))), bool(sol.success), str(msg), unident)


# ----------------------------------------------------------------------------- diagnose

def candidates_for(problem: Problem, registry: dict[str, Effect] | None = None) -> tuple[list[Effect], list[dict]]:
    """Effects whose needed conditions the data provide, not yet switched on; plus free inputs."""
    registry = registry or problem.joint.registry
    on = {s.name for s in problem.joint.effects}
    usable, skipped = [], []
    for eff in registry.values():
        if eff.name in on:
            continue
        missing = [c for c in eff.needs if c not in problem.available_conditions]
        if missing:
            skipped.append({"effect": eff.name, "reason": f"needs column {', '.join(missing)}"})
        else:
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
            ta = evaluate(inputs, effects=a.settings, **problem.joint.model_options, conditions=conds).torque_Nm
            tb = evaluate(inputs, effects=b.settings, **problem.joint.model_options, conditions=conds).torque_Nm
        except Exception:  # noqa: BLE001 - a probe outside a plug-in's domain is just skipped
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.nanmax(np.abs(ta - tb) / np.maximum(np.abs(ta), 1e-300))
        if np.isfinite(d) and d > best["difference_pct"] / 100:
            i = int(np.nanargmax(np.abs(ta - tb) / np.maximum(np.abs(ta), 1e-300)))
            best = {"column": col, "difference_pct": float(100 * d), "at": float(values[i]),
                    "unit": column_unit(col)}
    return best


def diagnose(problem: Problem, registry: dict[str, Effect] | None = None) -> dict[str, Any]:
    """Fit every usable candidate, rank by BIC, and give a plain verdict."""
    existing = list(problem.joint.effects)
    refit_existing = [s for s in existing if s.effect.fitted_params]
    null = fit(problem, refit_existing) if refit_existing else fit(problem, [], existing)
    baseline_pred = np.asarray(problem.predict(existing).torque_Nm, dtype=float)
    baseline_rss = problem.rss(baseline_pred)
    usable, skipped = candidates_for(problem, registry)
    results: list[tuple[Effect, FitResult]] = []
    for eff in usable:
        try:
            results.append((eff, fit(problem, refit_existing + [eff])))
        except FitError as exc:
            skipped.append({"effect": eff.name, "reason": str(exc)})
    results.sort(key=lambda r: r[1].bic)
    best_bic = results[0][1].bic if results else null.bic
    cands = []
    for eff, r in results:
        own = r.params().get(eff.name, {})
        cands.append({
            "effect": eff.name, "kind": eff.kind, "source": eff.source, "physics": eff.physics,
            "params": own, "stderr": r.errors().get(eff.name, {}), "rmse_Nm": r.rmse_Nm,
            "delta_bic": r.bic - best_bic, "bic_vs_none": r.bic - null.bic,
            "delta_aicc": None, "aicc": r.aicc, "explained_share": 1.0 - r.rss / null.rss if null.rss > 0 else 0.0,
            "unidentifiable": r.unidentifiable, "refitted": {s.name: r.params().get(s.name, {}) for s in refit_existing},
        })
    aiccs = [c["aicc"] for c in cands if c["aicc"] is not None]
    for c in cands:
        c["delta_aicc"] = c["aicc"] - min(aiccs) if c["aicc"] is not None else None

    columns = problem.data.columns()
    base_trends = residual_trends(columns, problem.weighted(null.predicted)) if columns else []
    verdict = _verdict(problem, null, results, cands, base_trends, columns)
    return {
        "joint": problem.joint.name, "config": problem.joint.label, "data": str(problem.data.path), "n": problem.n,
        "error_model": problem.error_model, "evidence": "BIC (Schwarz); delta_bic = BIC - BIC of the best candidate; "
        "bic_vs_none < 0 means better than adding nothing",
        "baseline_rmse_Nm": float(np.sqrt(np.mean((baseline_pred - problem.y) ** 2))),
        "baseline_rss_weighted": baseline_rss, "existing_effects": [s.name for s in existing],
        "candidates": cands, "skipped": skipped, "trends": base_trends, "verdict": verdict,
    }


def _verdict(problem, null, results, cands, base_trends, columns) -> dict[str, Any]:
    few = problem.n < 3
    top = strongest_trend(base_trends)
    if not results:
        return {"effect": None, "confidence": "none", "kind": "no_candidates",
                "message": "No candidate effect can be fitted: the data lack the conditions the effects need."}
    best_eff, best = results[0]
    gain = null.bic - best.bic
    share = cands[0]["explained_share"]
    post_top = strongest_trend(residual_trends(columns, problem.weighted(best.predicted))) if columns else None
    structured = top is not None and top["p_adjusted"] < TREND_ALPHA

    def trend_text(t):
        return (f"the residual trends with '{t['column']}' (Kruskal-Wallis p = {t['p_value']:.2g}, "
                f"Spearman rho = {t['spearman_rho']:+.2f})" if t["spearman_rho"] is not None else
                f"the residual trends with '{t['column']}' (p = {t['p_value']:.2g})")

    if gain < EVIDENCE_STRONG:
        if structured:
            return {"effect": None, "confidence": "none", "kind": "unexplained", "column": top["column"],
                    "message": f"No candidate explains the residual, yet {trend_text(top)}. The missing effect "
                               f"depends on '{top['column']}' in a way no built-in effect does: write a plug-in "
                               f"effect that uses it (see `bearingtrade effects`)."}
        return {"effect": None, "confidence": "none", "kind": "none_needed",
                "message": f"No missing effect is evident: the best candidate ({best_eff.name}) changes the BIC by "
                           f"{-gain:+.1f} (an improvement of at least {EVIDENCE_STRONG:g} is needed) and the residual "
                           f"shows no significant trend. "
                           f"The model agrees with these data to within their noise."}
    post_structured = post_top is not None and post_top["p_adjusted"] < TREND_ALPHA
    if post_structured and share < 0.5:
        return {"effect": None, "confidence": "none", "kind": "unexplained", "column": post_top["column"],
                "message": f"No candidate explains the residual: the best, {best_eff.name}, removes only "
                           f"{100 * share:.0f}% of it and afterwards {trend_text(post_top)}. Write a plug-in effect "
                           f"that depends on '{post_top['column']}'."}
    tied = [c for c in cands[1:] if c["delta_bic"] < EVIDENCE_STRONG]
    if tied:
        names = [best_eff.name] + [c["effect"] for c in tied]
        other = next(r for e, r in results if e.name == tied[0]["effect"])
        sep = _separating_measurement(problem, best, other)
        hints = [e.fit_hint for e, _ in results if e.name in names and e.fit_hint]
        where = (f" Their fitted models differ most when {sep['column']} varies (by {sep['difference_pct']:.1f}% at "
                 f"{sep['column']} = {sep['at']:.3g} {sep['unit']}): a measurement there would separate them."
                 if sep["column"] and sep["difference_pct"] > 0.5 else
                 " No single test variable separates them by more than 0.5 %.")
        return {"effect": best_eff.name, "confidence": "low", "kind": "confounded", "confounded_with": names[1:],
                "separating_measurement": sep,
                "message": f"The leading candidates cannot be told apart with these data: {', '.join(names)} "
                           f"(delta BIC < {EVIDENCE_STRONG:g}). Each explains the residual about equally well."
                           + where + (" Also: " + "; ".join(hints) + "." if hints else "")
                           + (f" Afterwards {trend_text(post_top)}." if post_structured else "")
                           + (f" Only {problem.n} measurement(s): every candidate with as many parameters fits "
                              f"exactly, so this is weak evidence." if few else "")}
    second = cands[1]["delta_bic"] if len(cands) > 1 else math.inf
    conf = "high" if gain >= EVIDENCE_VERY_STRONG and second >= EVIDENCE_VERY_STRONG and not few else "moderate"
    params = ", ".join(f"{k} = {v:.4g}" for k, v in cands[0]["params"].items())
    msg = (f"Most likely missing: {best_eff.name} ({params}). {best_eff.physics} It improves the BIC by {gain:.1f} "
           f"over adding nothing, leads the next candidate by {second:.1f}, and explains {100 * share:.0f}% of the "
           f"weighted residual (RMSE {null.rmse_Nm:.3g} -> {best.rmse_Nm:.3g} N*m).")
    if post_structured:
        msg += f" Afterwards {trend_text(post_top)}: run diagnose again after adding it."
    return {"effect": best_eff.name, "confidence": conf, "kind": "found", "message": msg}
