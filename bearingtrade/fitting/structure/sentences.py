"""The structure findings in plain English, with their numbers."""

from __future__ import annotations

from typing import Any, Mapping

from ...formats import fmt_p
from .constants import PERIODOGRAM_MIN_CYCLES, PERIODOGRAM_TREND_DEGREE


def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def sentence(f: dict[str, Any], alone: set[str]) -> str:
    """Plain English with the numbers; ``alone`` holds the columns with a significant Kruskal-Wallis test."""
    test, cols, p = f["test"], f["columns"], fmt_p(f["p_value"])
    adj = f" (Holm-adjusted {fmt_p(f['p_adjusted'])})" if f["p_adjusted"] != f["p_value"] else ""
    sig = f["significant"]
    if test == "kruskal":
        rho = f.get("spearman_rho")
        direction = ""
        if rho is not None:
            direction = f"; Spearman rho = {rho:+.2f}"
        groups = f"{f['groups']} {'quantile bins' if f['binned'] else 'labels' if f.get('label') else 'values'}"
        stat = f"Kruskal-Wallis H = {_fmt(f['statistic'])} over {groups}, p = {p}{adj}{direction}"
        return (f"the residual depends on {cols[0]} ({stat})" if sig else
                f"no dependence on {cols[0]} is evident ({stat})")
    if test == "serial":
        within = f" within groups of {', '.join(f['grouped_by'])}" if f.get("grouped_by") else ""
        stat = (f"lag-1 r = {f['lag1']:.2f}, white noise {f['lag1_null_mean']:+.3f} +/- {f['lag1_null_sd']:.3f}, "
                f"p = {p}{adj}")
        if sig:
            kind = "serially correlated" if f["lag1"] > f["lag1_null_mean"] else "alternating (anti-correlated)"
            return f"the residual is {kind} along {cols[0]}{within} ({stat})"
        return f"no serial correlation along {cols[0]}{within} is evident ({stat})"
    if test == "periodogram":
        unit = f["period_unit"]
        num = f"{f['period']:.1f}" if f["period"] >= 1.0 else f"{f['period']:.3g}"
        per = f"{num} {unit}" if unit not in ("-", "") else num
        cpt = f.get("cycles_per_turn")
        turns = ""
        if cpt is not None:
            near = round(cpt)
            whole = near >= 1 and abs(cpt - near) < 0.05
            turns = f", {near:d} times per turn" if whole else f", {cpt:.2f} times per turn"
        amp = f["amplitude_noise_sd"]
        amp_text = f"amplitude {amp:.2g} noise sd, " if amp is not None else ""
        searched = (f"; periods with >= {PERIODOGRAM_MIN_CYCLES:g} cycles in the span, after a "
                    f"degree-{f.get('trend_removed_degree', PERIODOGRAM_TREND_DEGREE)} trend is removed")
        if sig:
            return (f"the residual repeats every {per} of {cols[0]}{turns} "
                    f"({amp_text}{f.get('cycles_in_span', 0):.3g} cycles in the span, false-alarm p = {p}{adj})")
        if f.get("repeats") is False:
            return (f"smooth dependence on {cols[0]}; no period resolvable (the strongest, {per}, does not repeat: "
                    f"fitted on each half of the span its sinusoid differs by "
                    f"{f['repeat_match']['difference'] / max(f['repeat_match']['amplitude'], 1e-300):.0%} of its "
                    f"amplitude)")
        if f.get("trend_p_value") is not None and f["trend_p_value"] < 0.01:
            return (f"smooth dependence on {cols[0]}; no period resolvable (strongest period {per}, false-alarm "
                    f"p = {p}{searched})")
        return (f"no periodicity along {cols[0]} is evident (strongest period {per}{turns}, "
                f"false-alarm p = {p}{searched})")
    a, b = cols
    stat = f"interaction F = {_fmt(f['statistic'])} on ({f.get('dof_num', 1)}, {f['dof']}) dof, p = {p}{adj}"
    if not sig:
        return f"no {a} x {b} interaction is evident ({stat})"
    main = [c for c in cols if c in alone]
    tail = ", not on either alone" if not main else f", beyond its dependence on {' and '.join(main)} alone"
    return f"the residual depends on {a} x {b} jointly ({stat}){tail}"


def method_text(alpha: float, counts: Mapping[str, int]) -> str:
    m = sum(counts.values())
    parts = ", ".join(f"{t} {c}" for t, c in counts.items() if c)
    return (f"Holm step-down over all {m} tests run ({parts or 'none'}): "
            f"family-wise error rate <= {alpha:g} for any dependence between the tests")

