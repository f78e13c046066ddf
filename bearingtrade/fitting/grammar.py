"""The grammar of proposed terms: small, physically motivated forms a missing effect may take.

Each rule turns one column (or two, or a label column) of the data into a *term*: a complete effect
description -- name, kind, formula, physics, parameters with units, bounds and typical scales, and the
body of its Python function -- from which both the in-memory :class:`~bearingtrade.effects.Effect`
(fitted by :mod:`bearingtrade.fitting.proposals`) and the plug-in file
(:mod:`bearingtrade.io.plugin_file`) are made, so the written file is exactly what was fitted.

The rules (x a numeric column, x0 its median, the reference; T_steady the model's torque):

``power``       T += c (|x|/x0)^p                    power law in one input or condition (additive);
                at speed this is grease churning: Palmgren's viscous moment grows as (nu n)^(2/3)
``power_mu``    mu -> mu (x/x0)^p                     power law as a factor on the friction coefficient
``linear_mu``   mu -> mu (1 + k (x - x0))             linear in a condition, a factor on mu
``exp_mu``      mu -> mu exp(k (x - x0))              exponential in a condition, a factor on mu
``linear_hys``  alpha -> alpha (1 + k (x - x0))       linear in a condition, a factor on the hysteresis loss
``harmonic``    T += A sin(n (phi - phi0))            n per turn of an angle column, only when its span
                                                      holds at least MIN_CYCLES cycles
``label_scale`` T *= 1 + s_g on rows labelled g       a scale by a label column (one fraction per label
                                                      but the most common one, the reference)
``label_step``  T += d_g on rows labelled g           a step by a label column
``product``     T += c z_a z_b                        the product of two columns (an interaction),
                                                      z the column standardized over the data
``stribeck``    mu -> mu (1 + a exp(-|v|/v_s))        a Stribeck-like rise of friction at low speed
``approach``    T += A (1 - exp(-x/x_c))              an exponential approach in rotation or time

Limits: one term at a time, added to the model as configured (with its existing effects refitted),
not on top of a library candidate; the forms above and nothing else (no search over free formulas).
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..effects import CONDITIONS, INF
from ..spec import INPUTS, unit_of
from .screen import screen_columns

#: A harmonic is proposed only when the angle's span holds at least this many of its cycles.
MIN_CYCLES = 2.0
#: Highest harmonic (cycles per turn) tried.
MAX_HARMONIC = 36
#: Columns read as time or rotation for an exponential approach.
APPROACH_COLUMNS = ("rotation_deg", "time_s", "cycles", "revolutions")
SPEED_COLUMN = "speed_deg_s"
ANGLE_COLUMNS = ("angle_deg", "rotation_deg")


def _stem(col: str) -> str:
    parts = col.split("_")
    n_unit = 2 if col.endswith("_deg_s") else 1
    return "_".join(parts[:-n_unit]) if len(parts) > n_unit else col


def _unit(col: str) -> str:
    if col in CONDITIONS:
        return CONDITIONS[col].unit
    if col in INPUTS:
        return INPUTS[col].unit
    return unit_of(col)


def _unit_suffix(col: str) -> str:
    """The unit part of a column's name (``speed_deg_s`` -> ``deg_s``), for parameter names."""
    stem = _stem(col)
    return col[len(stem) + 1:] if col.startswith(stem + "_") and len(col) > len(stem) + 1 else "unit"


def _slug(text: str) -> str:
    s = re.sub(r"[^0-9a-zA-Z]+", "_", str(text)).strip("_")
    return ("l_" + s if not s or s[0].isdigit() else s)[:40]


def _access(col: str, problem) -> str:
    """The expression that reads column ``col`` in an effect function."""
    return f'ctx.inputs["{col}"]' if col in problem.inputs else f'ctx.conditions["{col}"]'


def _needs(col: str, problem) -> tuple[str, ...]:
    return () if col in problem.inputs else (col,)


def _param(value: float, unit: str, bounds=(-INF, INF), scale: float = 1.0, doc: str = "", fit: bool = True
           ) -> dict[str, Any]:
    lo, hi = bounds
    return {"default": float(min(max(value, lo), hi)), "unit": unit, "bounds": [float(lo), float(hi)],
            "scale": float(scale) if scale > 0 and math.isfinite(scale) else 1.0, "doc": doc, "fit": fit}


def _term(rule: str, name: str, title: str, columns: list[str], kind: str, formula: str, physics: str,
          params: dict, body: list[str], needs=(), after_steady: bool = False, changes=(), citation: str = ""
          ) -> dict[str, Any]:
    return {"rule": rule, "name": name, "title": title, "columns": list(columns), "kind": kind, "formula": formula,
            "physics": physics, "citation": citation, "params": params, "body": body, "needs": list(needs),
            "after_steady": after_steady, "changes": list(changes)}


def _level(problem, key: str, name: str) -> dict[str, dict[str, Any]] | None:
    """The fitted level of a model input a factor multiplies (``mu0`` for sliding_mu), or None when the data set it."""
    from ..spec import FREE_INPUTS
    if key in problem.data.overrides or key not in FREE_INPUTS:
        return None
    bounds, scale = FREE_INPUTS[key]
    return {name: _param(float(problem.joint.inputs[key]), "-", bounds, scale, f"{key} at the reference")}


def _reference(col: str, x: np.ndarray) -> float:
    """The reference of a linear or exponential factor: 20 degC for a temperature spanning it, else the median."""
    if col == "temperature_C" and x.min() <= 20.0 <= x.max():
        return 20.0
    return float(np.median(x))


def search_columns(problem, residual_Nm: np.ndarray) -> tuple[dict[str, np.ndarray], list[str]]:
    """The numeric columns the grammar builds terms on, and the ones screened out (best-ranked first).

    Every column the model or an effect reads, plus at most ``problem.max_other_columns`` others, those
    most rank-correlated with the residual: the same screen as the residual-structure tests (:mod:`bearingtrade.fitting.screen`). A
    file with 3000 logged channels would otherwise ask for ~15 000 one-column terms and 4.5 million
    products, each a fit.
    """
    numeric = {c: np.asarray(v, dtype=float) for c, v in problem.columns.items()
               if np.unique(v).size >= 2 and np.all(np.isfinite(v))}
    return screen_columns(numeric, residual_Nm, problem.inputs, problem.max_other_columns)


def terms_for(problem, residual_Nm: np.ndarray, numeric: dict[str, np.ndarray] | None = None
              ) -> list[dict[str, Any]]:
    """Every term of the grammar these data can determine, with starting values from the residual [N*m].

    ``residual_Nm`` is measured - predicted of the model the search starts from; it only sets
    starting values and the harmonic order, never the fit (each term is fitted in the model).
    ``numeric``: the columns to build terms on (default :func:`search_columns`' kept columns).
    """
    n = problem.n
    scale_T = float(np.sqrt(np.mean(residual_Nm**2))) or float(np.mean(np.abs(problem.y))) * 1e-2 or 1e-6
    if numeric is None:
        numeric = search_columns(problem, residual_Nm)[0]
    out: list[dict[str, Any]] = []
    mu0 = _level(problem, "sliding_mu", "mu0")
    alpha0 = _level(problem, "hysteresis_loss_factor", "alpha0")
    for col, x in numeric.items():
        levels = np.unique(x).size
        unit, suf, stem, acc = _unit(col), _unit_suffix(col), _stem(col), _access(col, problem)
        needs = _needs(col, problem)
        ax = np.abs(x)
        pos = ax[ax > 0]
        x0 = float(np.median(pos)) if pos.size else 1.0
        span = float(np.ptp(x))
        ref = f"reference_{suf}"
        if levels >= 3 and pos.size >= 2 and col not in ANGLE_COLUMNS:
            zero = bool(np.any(ax == 0))
            pb = (0.05, 4.0) if zero else (-4.0, 4.0)
            speed = col == SPEED_COLUMN
            out.append(_term(
                "power", "grease_churning" if speed else f"{stem}_power_torque",
                (f"grease churning ~ omega^p" if speed else f"power law in {col}"), [col], "torque",
                f"T = c (|{col}| / x0)^p", (
                    "Churning and shear of the grease or oil add a drag that grows as a power of the speed "
                    "(Palmgren's viscous moment M0 ~ (nu n)^(2/3))." if speed else
                    f"A torque that grows as a power of {col}."),
                {"coefficient_Nm": _param(scale_T, "N*m", (-1.0, 1.0), scale_T, f"torque at {col} = x0"),
                 "exponent": _param(1.0 if zero else 0.5, "-", pb, 0.1, "power-law exponent p"),
                 ref: _param(x0, unit, (0.0, INF), x0, "reference x0 (not fitted)", fit=False)},
                [f"x = np.abs({acc}) / {ref}", "return coefficient_Nm * x ** exponent"], needs,
                citation="Palmgren, Ball and Roller Bearing Engineering (1959), M0 = f0 (nu n)^(2/3) dm^3"
                if speed else ""))
        if mu0 and levels >= 3 and np.all(x > 0) and col not in ANGLE_COLUMNS:
            out.append(_term(
                "power_mu", f"friction_{stem}_power", f"mu ~ ({col}/x0)^p", [col], "input",
                f"mu = mu0 ({col} / x0)^p", f"The sliding friction coefficient follows a power of {col}.",
                {**mu0, "exponent": _param(0.0, "-", (-3.0, 3.0), 0.1, "power-law exponent p"),
                 ref: _param(x0, unit, (0.0, INF), x0, "reference x0 (not fitted)", fit=False)},
                [f"return {{\"sliding_mu\": mu0 * ({acc} / {ref}) ** exponent}}"],
                needs, changes=("sliding_mu",)))
        if col in INPUTS:
            continue  # a factor linear in an input is a power-law or library form already (preload_error ...)
        xm = _reference(col, x)
        kscale = 1.0 / span
        per = f"per_{suf}"
        tname = "temperature" if col == "temperature_C" else stem
        if mu0:
            out.append(_term(
                "linear_mu", f"{tname}_dependent_friction", f"mu linear in {col}", [col], "input",
                f"mu = mu0 (1 + k ({col} - x0))",
                f"The sliding friction coefficient changes linearly with {col} (lubricant film and boundary "
                f"friction vary with {tname}).",
                {**mu0, f"slope_{per}": _param(0.0, f"1/{unit}", (-5 * kscale, 5 * kscale), 0.1 * kscale,
                                               "relative change of mu per unit"),
                 ref: _param(xm, unit, (-INF, INF), max(abs(xm), 1.0), "reference x0 (not fitted)", fit=False)},
                [f"factor = np.maximum(1.0 + slope_{per} * ({acc} - {ref}), 1e-3)",
                 "return {\"sliding_mu\": mu0 * factor}"], needs, changes=("sliding_mu",)))
            out.append(_term(
                "exp_mu", f"{tname}_exponential_friction", f"mu exponential in {col}", [col], "input",
                f"mu = mu0 exp(k ({col} - x0))", f"The sliding friction coefficient changes exponentially with {col}.",
                {**mu0, f"rate_{per}": _param(0.0, f"1/{unit}", (-20 * kscale, 20 * kscale), 0.1 * kscale, "rate k"),
                 ref: _param(xm, unit, (-INF, INF), max(abs(xm), 1.0), "reference x0 (not fitted)", fit=False)},
                [f"return {{\"sliding_mu\": mu0 * np.exp(rate_{per} * ({acc} - {ref}))}}"],
                needs, changes=("sliding_mu",)))
        if alpha0:
            out.append(_term(
                "linear_hys", f"{tname}_dependent_hysteresis", f"hysteresis loss linear in {col}", [col], "input",
                f"alpha = alpha0 (1 + k ({col} - x0))",
                f"The material hysteresis loss factor changes linearly with {col}.",
                {**alpha0, f"slope_{per}": _param(0.0, f"1/{unit}", (-5 * kscale, 5 * kscale), 0.1 * kscale,
                                                  "relative change of alpha per unit"),
                 ref: _param(xm, unit, (-INF, INF), max(abs(xm), 1.0), "reference x0 (not fitted)", fit=False)},
                [f"factor = np.maximum(1.0 + slope_{per} * ({acc} - {ref}), 1e-3)",
                 "return {\"hysteresis_loss_factor\": alpha0 * factor}"], needs,
                changes=("hysteresis_loss_factor",)))
        if mu0 and col == SPEED_COLUMN and levels >= 4 and pos.size >= 2:
            vs = float(np.min(pos))
            out.append(_term(
                "stribeck", "stribeck_rise", "Stribeck-like rise at low speed", [col], "input",
                f"mu = mu0 (1 + a exp(-|{col}| / v_s))",
                "At low speed the lubricant film thins and friction rises towards its boundary value "
                "(the Stribeck curve).",
                {**mu0, "rise": _param(0.1, "-", (0.0, 10.0), 0.1, "relative rise a at rest"),
                 "speed_scale_deg_s": _param(vs, "deg/s", (1e-3 * vs, 10.0 * float(np.max(pos))), vs,
                                             "Stribeck speed v_s")},
                [f"decay = np.exp(-np.abs({acc}) / speed_scale_deg_s)",
                 "return {\"sliding_mu\": mu0 * (1.0 + rise * decay)}"], needs,
                changes=("sliding_mu",), citation="Stribeck (1902); e.g. Armstrong-Helouvry, Automatica 30 (1994)"))
        if col in APPROACH_COLUMNS and levels >= 4 and np.all(x >= 0):
            out.append(_term(
                "approach", f"{stem}_approach", f"exponential approach in {col}", [col], "torque",
                f"T = A (1 - exp(-{col} / x_c))",
                f"The torque approaches a new level exponentially with {col} (run-in, film build-up, warm-up).",
                {"amplitude_Nm": _param(scale_T, "N*m", (-1.0, 1.0), scale_T, "final change A"),
                 f"scale_{suf}": _param(span / 3, unit, (span / 200, 10 * span), span / 3, "approach scale x_c")},
                [f"return amplitude_Nm * (1.0 - np.exp(-{acc} / scale_{suf}))"], needs))
        if col in ANGLE_COLUMNS:
            h = _harmonic(x, residual_Nm, span)
            if h is not None:
                order, amp, phase = h
                out.append(_term(
                    "harmonic", f"ripple_{order}_per_turn", f"{order} per turn of {col}", [col], "torque",
                    f"T = A sin({order} ({col} - phi0))",
                    f"A ripple {order} times per turn of {col} (race waviness, a ball-pass or an eccentricity).",
                    {"amplitude_Nm": _param(amp, "N*m", (-1.0, 1.0), max(abs(amp), scale_T * 0.1), "amplitude A"),
                     "phase_deg": _param(phase, "deg", (phase - 180.0 / order, phase + 180.0 / order),
                                         10.0 / order, "phase phi0")},
                    [f"phi = np.deg2rad({acc} - phase_deg)", f"return amplitude_Nm * np.sin({order}.0 * phi)"],
                    needs))
    names = list(numeric)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            za = (numeric[a] - numeric[a].mean()) / numeric[a].std()
            zb = (numeric[b] - numeric[b].mean()) / numeric[b].std()
            if np.ptp(za * zb) <= 1e-9:
                continue
            sa, sb = _unit_suffix(a), _unit_suffix(b)
            pa = {f"mean_{_stem(a)}_{sa}": _param(float(numeric[a].mean()), _unit(a), fit=False,
                                                  doc="mean (not fitted)"),
                  f"sd_{_stem(a)}_{sa}": _param(float(numeric[a].std()), _unit(a), (0.0, INF), fit=False,
                                               doc="standard deviation (not fitted)"),
                  f"mean_{_stem(b)}_{sb}": _param(float(numeric[b].mean()), _unit(b), fit=False,
                                                  doc="mean (not fitted)"),
                  f"sd_{_stem(b)}_{sb}": _param(float(numeric[b].std()), _unit(b), (0.0, INF), fit=False,
                                               doc="standard deviation (not fitted)")}
            keys = list(pa)
            out.append(_term(
                "product", f"{_stem(a)}_{_stem(b)}_interaction", f"{a} x {b}", [a, b], "torque",
                f"T = c z_a z_b,  z = (x - mean) / sd", f"A torque that grows with {a} and {b} jointly "
                f"(the product of the two, standardized), beyond what the model gives either alone.",
                {"coefficient_Nm": _param(0.0, "N*m", (-1.0, 1.0), scale_T, "torque per sd of each"), **pa},
                [f"za = ({_access(a, problem)} - {keys[0]}) / {keys[1]}",
                 f"zb = ({_access(b, problem)} - {keys[2]}) / {keys[3]}",
                 "return coefficient_Nm * za * zb"],
                _needs(a, problem) + _needs(b, problem)))
    from .structure.labels import label_codes, usable_label
    for lab, values in getattr(problem, "labels", {}).items():
        codes, levels = label_codes(values)
        if usable_label(codes, n):
            continue
        counts = np.bincount(codes)
        ref = int(np.argmax(counts))
        others = [(levels[g], f"{lab}={levels[g]}") for g in range(len(levels)) if g != ref]
        slugs: list[str] = []
        for lv, _ in others:
            s = _slug(lv)
            while s in slugs:
                s += "_"
            slugs.append(s)
        y_rel = residual_Nm / np.where(problem.y != 0, problem.y, 1.0)
        sc = {f"scale_{s}": _param(float(np.mean(y_rel[codes == levels.index(lv)])), "-", (-0.9, 10.0), 0.01,
                                   f"fraction by which rows labelled {lv!r} differ from {levels[ref]!r}")
              for s, (lv, _) in zip(slugs, others)}
        st = {f"offset_{s}_Nm": _param(float(np.mean(residual_Nm[codes == levels.index(lv)])), "N*m", (-1.0, 1.0),
                                       scale_T, f"torque step of rows labelled {lv!r} against {levels[ref]!r}")
              for s, (lv, _) in zip(slugs, others)}
        keys = [k for _, k in others]
        out.append(_term(
            "label_scale", f"{_slug(lab)}_scale", f"scale by {lab}", [lab], "torque",
            f"T = T_steady (1 + s_g) on rows with {lab} = g (s = 0 for {levels[ref]!r})",
            f"The friction of some {lab} values differs by a fixed fraction (a {lab} of other grease, "
            f"finish or fit).",
            sc, ["factor = " + " + ".join(f'{p} * ctx.conditions["{k}"]' for p, k in zip(sc, keys)),
                 "return factor * ctx.steady_torque_Nm"], keys, after_steady=True))
        out.append(_term(
            "label_step", f"{_slug(lab)}_offset", f"step by {lab}", [lab], "torque",
            f"T = T_model + d_g on rows with {lab} = g (d = 0 for {levels[ref]!r})",
            f"Some {lab} values add a constant torque (a seal, a rig or an assembly difference).",
            st, ["return " + " + ".join(f'{p} * ctx.conditions["{k}"]' for p, k in zip(st, keys))], keys))
    return out


def _harmonic(angle: np.ndarray, resid: np.ndarray, span: float) -> tuple[int, float, float] | None:
    """The harmonic order (1 .. MAX_HARMONIC, at least MIN_CYCLES cycles in the span) that best fits the residual."""
    best = None
    for order in range(1, MAX_HARMONIC + 1):
        if span * order / 360.0 < MIN_CYCLES:
            continue
        ph = np.deg2rad(order * angle)
        a = np.column_stack([np.ones_like(ph), np.sin(ph), np.cos(ph)])
        coef, *_ = np.linalg.lstsq(a, resid, rcond=None)
        ss = float(np.sum((resid - a @ coef) ** 2))
        if best is None or ss < best[0]:
            amp = math.hypot(coef[1], coef[2])
            # A sin(n (phi - phi0)) = A sin(n phi) cos(n phi0) - A cos(n phi) sin(n phi0)
            phase = math.degrees(math.atan2(-coef[2], coef[1])) / order
            best = (ss, order, amp, phase)
    return None if best is None else best[1:]


def function_source(term: dict[str, Any]) -> str:
    """The effect function of a term as Python source (what is fitted, and what the plug-in file holds)."""
    fitted = [k for k, p in term["params"].items() if p["fit"]]
    fixed = [f"{k}={_literal(p['default'])}" for k, p in term["params"].items() if not p["fit"]]
    args = ", ".join(["ctx", *fitted, *fixed])
    return f"def {term['name']}({args}):\n" + "".join(f"    {line}\n" for line in term["body"])


def _literal(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ("INF" if v > 0 else "-INF")


def build_effect(term: dict[str, Any], source: str = "proposal"):
    """The :class:`~bearingtrade.effects.Effect` of a term, its function made from :func:`function_source`."""
    from ..effects import Effect, Param
    namespace: dict[str, Any] = {"np": np, "INF": INF}
    exec(compile(function_source(term), f"<proposal {term['name']}>", "exec"), namespace)  # noqa: S102 - our own text
    params = {k: Param(p["default"], p["unit"], (p["bounds"][0], p["bounds"][1]), p["scale"], p["doc"], p["fit"])
              for k, p in term["params"].items()}
    return Effect(name=term["name"], kind=term["kind"], func=namespace[term["name"]], physics=term["physics"],
                  formula=term["formula"], params=params, needs=tuple(term["needs"]), citation=term["citation"],
                  changes=tuple(term["changes"]), after_steady=term["after_steady"], source=source)
