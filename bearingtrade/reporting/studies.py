"""JSON-ready reports of the ``uncertainty``, ``sensitivity`` and ``margin`` commands.

Each report function runs the study on a joint and returns plain data (no NaN or inf: an
unavailable number is None with a sentence saying why). The draws, which are too many for a
JSON document, are returned beside the report for the plot and the CSV.

Sampling defaults: scrambled Sobol' points and seed 0, so the same command gives the same
numbers every run; another ``seed`` shows the sampling spread (which the intervals state).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError
from ..mechanics.friction import breakaway_angle
from ..model import Joint
from ..model.checks import lost_preload_warning, preload_lost
from ..studies import margin as M
from ..studies import sensitivity as S
from ..studies import uncertainty as U
from ..studies.distributions import Distribution
from ..studies.response import Check, inert_conditions, joint_response, study_items
from .headlines import margin_is_flat
from .reports import identity

#: Default draws of ``uncertainty`` and ``margin``: P99.865 then rests on 44 draws beyond it.
DEFAULT_DRAWS = 2 ** 15
#: Default base sample of ``sensitivity``: N (d + 2) model runs.
DEFAULT_SOBOL_BASE = 2 ** 13
DEFAULT_SEED = 0
#: Draws beyond the margin's percentile that the default draw count guarantees.
MARGIN_TAIL_DRAWS = 40
#: Most draws the default of ``margin`` takes (the CLI's cap on --draws): about 0.3 GB per temperature.
MAX_MARGIN_DRAWS = 2 ** 22
#: Temperatures evaluated across a range for the margin's worst case.
MARGIN_TEMPERATURES = 9


def _lost_note(lost: int, total: int, where: str = "", unit: str = "draws", effects=()) -> list[str]:
    """The warning for draws (or the one nominal point) whose whole preload was taken away."""
    return [lost_preload_warning(lost, total, unit, where, effects)] if lost else []


def _failed_note(joint: Joint, s, summary: dict[str, Any]) -> str:
    """The failed-draws warning, naming the impossible bearings (a groove not larger than its ball) among them."""
    from ..spec import cross_rule_errors
    drawn = {k: v for k, v in s.values.items() if k in joint.inputs or k.startswith("groove_radius")}
    if not any(k in drawn for k in ("ball_radius_m", "groove_radius_m", "groove_radius_inner_m",
                                    "groove_radius_outer_m")):
        return summary["failed_note"]
    values = {k: np.broadcast_to(np.asarray(drawn.get(k, v), dtype=float), (s.n,))
              for k, v in joint.inputs.items() if v is not None}
    bad = int(np.count_nonzero(cross_rule_errors(values)))
    if not bad:
        return summary["failed_note"]
    n_all, n_bad = summary["n_draws"], summary["n_failed"]
    rest = n_bad - bad
    return (f"{bad} of {n_all} draws ({100 * bad / n_all:.3g} %) make an impossible bearing (a groove radius not "
            f"larger than the ball radius) and are left out of every statistic"
            + (f", with {rest} more that the model could not evaluate" if rest > 0 else "")
            + ": the figures describe the possible bearings only; narrow the groove or ball tolerance so that "
              "every draw is a bearing")


def _items_or_fail(joint: Joint, exclude: Sequence[str] = ()) -> list:
    items = study_items(joint, exclude)
    if not items:
        raise ConfigError(f"{joint.label}: nothing is uncertain: give tolerances in [uncertainty] (e.g. "
                          f"axial_preload_N = \"10%\", sliding_mu = {{dist = \"normal\", sd = \"5%\"}}) or a range "
                          f"in [conditions]")
    return items


def _describe_items(items: list) -> list[dict[str, Any]]:
    return [it.to_dict() for it in items]


def _common_notes(joint: Joint) -> list[str]:
    notes = []
    for key in inert_conditions(joint):
        notes.append(f"{key}: a range is given, but no switched-on effect depends on {key}, so it changes nothing "
                     f"(switch on an effect that needs it, e.g. thermal_preload for temperature_C)")
    return notes


def _check_exceed(exceed: Sequence[float]) -> list[float]:
    out = []
    for t in exceed:
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise ConfigError(f"--exceed {t!r}: give a torque in N*m, finite and > 0")
        out.append(float(t))
    return out


# ----------------------------------------------------------------------------- uncertainty

def _angle(ratio: float | None) -> float | None:
    """Breakaway angle [deg] of a gravity ratio T/(r_cg m_j g); None above 1 (no breakaway)."""
    if ratio is None or ratio > 1.0:
        return None
    # Eq. 41 through mechanics: the ratio is already T / (r_cg m_j g), so a unit capacity
    return math.degrees(float(breakaway_angle(max(ratio, 0.0), 1.0, 1.0, gravity=1.0)))


def breakaway_summary(ratio: np.ndarray, confidence: float = 0.95) -> dict[str, Any]:
    """The breakaway angle's statistics from the draws' gravity ratio ``T / (r_cg m_j g)``.

    Parameters
    ----------
    ratio : the gravity ratio of every draw [-] (NaN: a draw the model could not evaluate)
    confidence : level of the intervals [-]

    Returns
    -------
    JSON-ready dict: ``no_breakaway`` (the share of draws with ratio > 1, which never break away
    under gravity, with its interval), ``percentiles`` in deg (the angle is monotone in the
    ratio, so each percentile and its order-statistic interval map through asin exactly; a
    percentile among the non-breaking draws is None and says so), and ``mean_deg``/``sd_deg``
    over the draws that break away (conditional on breaking away).

    Notes
    -----
    Eq. 41 of the paper inverted: theta = asin(T / (r_cg m_j g)).
    """
    s = U.summarize(ratio, confidence=confidence, unit="-")
    finite = np.isfinite(ratio)
    nob = U.share(ratio > 1.0, finite, confidence)
    rows = []
    for r in s["percentiles"]:
        v = _angle(r["value"])
        flags = [r["flag"]] if r["flag"] else []
        if v is None:
            flags.append("no breakaway: here T > r_cg m_j g")
        hi = _angle(r["ci_high"])
        if hi is None and r["ci_high"] is not None and v is not None:
            flags.append("the interval's upper end lies among draws that do not break away (that end is left open)")
        rows.append({"percent": r["percent"], "value_deg": v, "ci_low_deg": _angle(r["ci_low"]), "ci_high_deg": hi,
                     "ci_coverage": r["ci_coverage"], "draws_beyond": r["draws_beyond"],
                     "flag": "; ".join(flags) or None})
    breakers = ratio[finite & (ratio <= 1.0)]
    deg = np.degrees(np.arcsin(breakers)) if breakers.size else breakers
    return {"unit": "deg", "n_evaluated": s["n_evaluated"], "no_breakaway": nob,
            "no_breakaway_note": (f"{100 * nob['share']:.3g} % of the draws never break away under gravity alone "
                                  f"(T > r_cg m_j g): the joint holds even at 90 deg") if nob["count"] else None,
            "mean_deg": float(deg.mean()) if deg.size >= 2 else None,
            "sd_deg": float(deg.std(ddof=1)) if deg.size >= 2 else None,
            "mean_note": "over the draws that break away" if nob["count"] else None,
            "percentiles": rows}


def uncertainty_report(joint: Joint, n: int = DEFAULT_DRAWS, method: str = "sobol", seed: int | None = DEFAULT_SEED,
                       exceed: Sequence[float] = (), checks: Sequence[Check] | None = None,
                       confidence: float = 0.95) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The ``uncertainty`` command: Monte Carlo of the torque and breakaway angle over the joint's distributions.

    Parameters
    ----------
    joint : the joint (its ``uncertainty``: inputs, effect parameters, the fitted group, condition ranges)
    n : number of draws
    method : ``"sobol"``, ``"lhs"`` or ``"random"``
    seed : integer seed (default 0: the same draws every run); None draws fresh entropy
    exceed : torques [N*m] whose exceedance probability to report
    checks : design checks (:data:`bearingtrade.studies.response.Check`); the share of failing draws is
        reported. Default: the joint's ``[limits]``, at each draw's configured inputs
        (:func:`bearingtrade.studies.response.limits_checks`)
    confidence : level of every interval [-]

    Returns
    -------
    (report, draws): the JSON-ready report (``inputs``, ``sample``, ``nominal``, ``torque``
    (:func:`bearingtrade.studies.uncertainty.summarize` in N*m), ``breakaway``
    (:func:`breakaway_summary`), ``checks``, ``notes``), and {name: array} of every input draw
    with ``torque_Nm`` and ``breakaway_deg`` (NaN where there is none) for the plot and CSV.
    """
    exceed = _check_exceed(exceed)
    items = _items_or_fail(joint)
    f = joint_response(joint, checks or (), limits=checks is None)
    s = U.sample(items, n, method, seed)
    y = U.propagate(f, s)
    torque = U.summarize(y["torque_Nm"], confidence=confidence, exceed=exceed, unit="N*m")
    breakaway = breakaway_summary(y["gravity_ratio"], confidence)
    finite = np.isfinite(y["torque_Nm"])
    check_rows = {key[6:]: U.share(v < 0.5, finite, confidence) for key, v in y.items() if key.startswith("check:")}
    nominal = joint.evaluate()
    t0 = float(nominal.torque_Nm)
    r0 = float(f({})["gravity_ratio"])
    notes = list(s.notes)
    warnings = ([_failed_note(joint, s, torque)] if torque["failed_note"] else []) + _common_notes(joint)
    warnings += _lost_note(int(np.nansum(y["preload_lost"])), s.n, effects=joint.effects)
    report = {
        "joint": joint.name, "config": joint.label, "identity": identity(joint),
        "inputs": _describe_items(items), "sample": s.to_dict(),
        "nominal": {"torque_Nm": t0, "breakaway_deg": _angle(r0)},
        "torque": torque, "breakaway": breakaway,
        "checks": check_rows,
        "checks_note": None if check_rows else ("the joint has no [limits], so no share of draws failing a "
                                                "design check is reported"),
        "notes": notes, "warnings": warnings,
    }
    draws = dict(s.values)
    draws["torque_Nm"] = y["torque_Nm"]
    with np.errstate(invalid="ignore"):
        draws["breakaway_deg"] = np.where(y["gravity_ratio"] <= 1.0, np.degrees(np.arcsin(
            np.clip(y["gravity_ratio"], 0.0, 1.0))), np.nan)
    return report, draws


def write_draws_csv(path: str | Path, report: dict[str, Any], draws: dict[str, np.ndarray], block: int = 2 ** 15
                    ) -> Path:
    """Write the draws as CSV, one row per draw (atomically, block by block); ``-`` is stdout.

    Columns: ``draw``, every uncertain quantity [its unit], ``torque_Nm`` and ``breakaway_deg``. A
    cell without a value is blank, never NaN: ``breakaway_deg`` of a draw that never breaks away
    under gravity, every output of a draw the model could not evaluate. The joint's identity opens
    the file as ``#`` comment lines. Blocks are formatted by numpy (``%.10g``) and the non-finite
    cells blanked in the text, so 10^6 draws take about a second.
    """
    import io

    from ..io.outputs import atomic_write
    from .reports import csv_identity
    names = list(draws)
    n = len(draws[names[0]])
    s = report["sample"]
    comments = csv_identity(report) + [f"{s['n']} draws ({s['method']}, seed {s['seed']}); blank cell: no value "
                                       f"(breakaway_deg blank: that draw never breaks away under gravity)"]

    def _w(fh):
        for c in comments:
            fh.write(f"# {c}\n")
        fh.write(",".join(["draw", *names]) + "\n")
        for start in range(0, n, block):
            stop = min(n, start + block)
            cols = np.column_stack([draws[k][start:stop] for k in names])
            buf = io.StringIO()
            np.savetxt(buf, cols, fmt="%.10g", delimiter=",")
            lines = buf.getvalue().splitlines()
            text = buf.getvalue() if np.all(np.isfinite(cols)) else \
                "\n".join(_blank_nonfinite(line) for line in lines) + "\n"
            fh.write("".join(f"{i},{line}\n" for i, line in zip(range(start, stop), text.splitlines())))
    return atomic_write(path, _w)


def _blank_nonfinite(line: str) -> str:
    """A CSV line of numbers with its ``nan``/``inf`` cells made blank."""
    return ",".join("" if c in ("nan", "-nan", "inf", "-inf") else c for c in line.split(","))


# ----------------------------------------------------------------------------- sensitivity

def sensitivity_report(joint: Joint, n: int = DEFAULT_SOBOL_BASE, method: str = "sobol",
                       seed: int | None = DEFAULT_SEED, n_boot: int = 1000, confidence: float = 0.95
                       ) -> dict[str, Any]:
    """The ``sensitivity`` command: Sobol' indices of the torque with bootstrap intervals, and a tornado.

    Parameters
    ----------
    joint : the joint (its ``uncertainty``)
    n : Sobol' base sample N (a power of 2); the model runs N (G + 2) times for G inputs or groups
    method, seed : sampling of the A and B matrices (default Sobol' points, seed 0)
    n_boot : bootstrap replicates of the intervals
    confidence : level of the intervals [-]

    Returns
    -------
    JSON-ready dict: ``inputs``, ``sobol`` (:func:`bearingtrade.studies.sensitivity.sobol_indices`
    of ``torque_Nm``: first-order and total indices with percentile-bootstrap intervals, the
    fitted parameters of one fit as one group), ``tornado`` (each input alone at the ends of its
    band, the others at nominal), ``sentence`` naming the input that dominates, ``notes``.
    """
    items = _items_or_fail(joint)
    joint.evaluate()  # the nominal joint must be one (a plug-in taking its total below 0 is refused here)
    response = joint_response(joint)
    lost = [0, 0]  # runs that lost the whole preload, runs

    def torque(draws):
        out = response(draws)
        lost[0] += int(np.nansum(out["preload_lost"]))
        lost[1] += int(np.size(out["torque_Nm"]))
        return out["torque_Nm"]
    sob = S.sobol_indices(torque, items, n, method, seed, n_boot=n_boot, confidence=confidence)
    tor = S.tornado(torque, items, ends="band")
    notes = list(sob["notes"])
    warnings = _common_notes(joint) + list(tor["notes"])
    warnings += _lost_note(lost[0], max(lost[1], 1), unit="model runs", effects=joint.effects)
    units = {}
    for it in items:
        for name in it.names:
            units[name] = _unit(joint, name)
    for row in tor["rows"]:
        row["unit"] = units.get(row["name"], "")
    return {"joint": joint.name, "config": joint.label, "identity": identity(joint), "output": "torque_Nm",
            "unit": "N*m",
            "inputs": _describe_items(items), "sobol": {k: v for k, v in sob.items() if k != "notes"},
            "tornado": {k: v for k, v in tor.items() if k != "notes"}, "sentence": sob["sentence"],
            "notes": notes, "warnings": warnings}


def _unit(joint: Joint, key: str) -> str:
    from ..effects import CONDITIONS
    from ..spec import INPUTS
    if key in INPUTS:
        return INPUTS[key].unit
    if "." in key:
        name, _, p = key.partition(".")
        eff = joint.registry.get(name)
        return eff.params[p].unit if eff is not None and p in eff.params else ""
    return CONDITIONS[key].unit if key in CONDITIONS else ""


# ----------------------------------------------------------------------------- margin

def margin_draws(percentile: float) -> int:
    """Draws so that at least :data:`MARGIN_TAIL_DRAWS` lie beyond ``percentile`` [%] (a power of 2 >= 2^15)."""
    need = MARGIN_TAIL_DRAWS / (1.0 - percentile / 100.0)
    return max(DEFAULT_DRAWS, 2 ** int(math.ceil(math.log2(need))))


def _temperature_grid(joint: Joint) -> tuple[np.ndarray | None, str | None]:
    d = joint.uncertainty.get("temperature_C")
    if not isinstance(d, Distribution) or d.kind == "fixed":
        return None, None
    if "temperature_C" in inert_conditions(joint):
        return None, ("temperature_C: a range is given, but no switched-on effect depends on it, so the margin is "
                      "the same over it")
    lo, hi = d.band()  # the ends of a range, the 0.135 %..99.865 % points of an unbounded distribution
    what = "over the range" if d.kind in ("uniform", "triangular") else "over its 0.135 %..99.865 % band"
    return np.linspace(lo, hi, MARGIN_TEMPERATURES), f"{MARGIN_TEMPERATURES} temperatures {what} {lo:g}..{hi:g} degC"


def margin_report(joint: Joint, percentile: float = 99.865, n: int | None = None, method: str = "sobol",
                  seed: int | None = DEFAULT_SEED, confidence: float = 0.95) -> dict[str, Any]:
    """The ``margin`` command: NASA-STD-5017B torque margin over the travel, friction at a percentile.

    Parameters
    ----------
    joint : the joint, with a ``[drive]`` table
    percentile : the percentile of the friction's uncertainty used as its worst case [%], in [50, 100)
    n : draws per temperature (default: enough for 40 draws beyond the percentile, at least 2^15)
    method, seed : sampling (default Sobol' points, seed 0: the same margin every run)
    confidence : level of the percentile's interval [-]

    Returns
    -------
    JSON-ready dict: ``bearing`` (the friction used: its percentile over the draws at the worst
    temperature of the range, its interval, the per-temperature table, the basis in words),
    ``margin`` (:func:`bearingtrade.studies.margin.torque_margin`: each torque, factor, factored
    torque, TM over the travel and its minimum), ``min_margin``, ``angle_at_min_deg``,
    ``passed``, ``verdict``, ``min_margin_at_ci_high`` (TM with the friction at the upper end of
    its interval) and ``notes``.

    Raises
    ------
    ConfigError
        no ``[drive]``, a percentile outside [50, 100), or a table that does not cover the travel.

    Notes
    -----
    Worst case: the temperature range is a range of the environment, not a random input, so
    the friction's percentile is taken at each of :data:`MARGIN_TEMPERATURES` temperatures
    across it (the other inputs drawn; the same draws at every temperature) and the largest is
    used. Without a range the joint's conditions are used.
    """
    if not joint.drive:
        raise ConfigError(f"{joint.label}: no [drive] table: give the available torque and the travel, e.g. "
                          f"[drive] available = {{preload_Nm = 0.10, rate_Nm_per_deg = 5e-4}}, travel_deg = [0, 90]")
    if not (isinstance(percentile, (int, float)) and 50.0 <= percentile < 100.0):
        raise ConfigError(f"--percentile {percentile!r}: must lie in [50, 100) (the worst case is an upper percentile "
                          f"of the friction)")
    notes: list[str] = []
    warnings = _common_notes(joint)
    temps, temp_text = _temperature_grid(joint)
    if temp_text and temps is None:
        warnings = [t for t in warnings if not t.startswith("temperature_C")] + [temp_text]
    items = study_items(joint, exclude=("temperature_C",) if temps is not None else ())
    if n is None:
        n = margin_draws(percentile)
        if n > MAX_MARGIN_DRAWS:
            top = 100.0 * (1.0 - MARGIN_TAIL_DRAWS / MAX_MARGIN_DRAWS)
            raise ConfigError(f"--percentile {percentile:.10g}: {MARGIN_TAIL_DRAWS} draws beyond it need {n} draws, "
                              f"more than the {MAX_MARGIN_DRAWS} this tool takes by default; use a percentile up to "
                              f"{math.floor(top * 1000) / 1000:g}, or give --draws (the tail then rests on fewer draws, "
                              f"and says so)")
    rows = []
    lost = {}
    for t in (temps if temps is not None else [None]):
        j = joint if t is None else joint.replace(conditions={**joint.conditions, "temperature_C": float(t)})
        if items:
            s = U.sample(items, n, method, seed)
            out = U.propagate(joint_response(j), s)
            y = out["torque_Nm"]
            lost[t] = int(np.nansum(out["preload_lost"]))
            p = U.summarize(y, percentiles=(percentile,), confidence=confidence, unit="N*m")["percentiles"][0]
            rows.append({"temperature_C": None if t is None else float(t), "torque_Nm": p["value"],
                         "ci_low_Nm": p["ci_low"], "ci_high_Nm": p["ci_high"], "flag": p["flag"]})
        else:
            ev = j.evaluate()
            lost[t] = int(np.count_nonzero(preload_lost(ev.inputs)))
            rows.append({"temperature_C": None if t is None else float(t), "torque_Nm": float(ev.torque_Nm),
                         "ci_low_Nm": None, "ci_high_Nm": None, "flag": None})
    hit = {t: k for t, k in lost.items() if k}
    if hit:
        t_max = max(hit, key=hit.get)
        where = ("" if t_max is None else f" at {t_max:g} degC" + (
            f" (and some at {len(hit) - 1} more of the {len(lost)} temperatures: "
            f"{', '.join(f'{t:g}' for t in hit if t != t_max)} degC)" if len(hit) > 1 else ""))
        warnings += _lost_note(hit[t_max], n if items else 1, where, effects=joint.effects)
    worst = max(rows, key=lambda r: r["torque_Nm"])
    where = f"{joint.path}: " if joint.path else ""
    result = M.torque_margin(M.parse_drive(joint.drive, worst["torque_Nm"], where))
    at_hi = None
    if worst["ci_high_Nm"] is not None:
        at_hi = M.torque_margin(M.parse_drive(joint.drive, worst["ci_high_Nm"], where))["min_margin"]
    at_t = "" if worst["temperature_C"] is None else f" at {worst['temperature_C']:g} degC"
    if items:
        basis = (f"P{percentile:.10g} of the friction over {n} draws ({method}, seed {seed}){at_t}, "
                 f"the worst of {temp_text}" if temps is not None else
                 f"P{percentile:.10g} of the friction over {n} draws ({method}, seed {seed})")
    else:
        basis = "the nominal friction (nothing in [uncertainty]: this is not a worst case)" + \
            (f"{at_t}, the worst of {temp_text}" if temps is not None else "")
        warnings.append("no [uncertainty]: the bearing friction is the nominal prediction, not a percentile of its "
                        "uncertainty, so the margin is not a worst case")
    if worst["flag"]:
        warnings.append(worst["flag"])
    # a pass rests on the percentile's estimate: too few draws beyond it, an interval open at the top, or an
    # interval whose top fails, and the pass is not shown (a fail at an underestimated percentile stands)
    unsettled = bool(items) and result["passed"] and (bool(worst["flag"]) or worst["ci_high_Nm"] is None
                                                       or (at_hi is not None and at_hi < 0))
    passed = None if unsettled else result["passed"]
    word = "meets" if passed else "FAILS" if passed is False else "cannot be shown to meet"
    where = ("over the whole travel (flat: the same at every angle)" if margin_is_flat(result["margin"]) else
             f"at {result['angle_at_min_deg']:g} deg (minimum over the travel)")
    verdict = (f"torque margin {result['min_margin']:+.3f} {where}, with the bearing friction at {worst['torque_Nm']:.4g} N*m ({basis}): "
               + word + f" TM >= 0 ({M.STANDARD})")
    if unsettled:
        verdict += (". The sampling does not settle it: " + (worst["flag"] or "the percentile's interval is open") +
                    (f"; at the upper end of its {100 * confidence:g} % interval ({worst['ci_high_Nm']:.4g} N*m) TM = "
                     f"{at_hi:+.3f}" if at_hi is not None else "") + "; use more draws (--draws)")
    elif at_hi is not None and (at_hi >= 0) != result["passed"]:
        verdict += (f". At the upper end of the {100 * confidence:g} % interval of that percentile "
                    f"({worst['ci_high_Nm']:.4g} N*m) TM = {at_hi:+.3f}")
    bearing = {"torque_Nm": worst["torque_Nm"], "percentile": percentile if items else None,
               "ci_Nm": [worst["ci_low_Nm"], worst["ci_high_Nm"]], "temperature_C": worst["temperature_C"],
               "basis": basis, "per_temperature": rows if temps is not None else [],
               "nominal_torque_Nm": float(joint.evaluate().torque_Nm), "draws": n if items else 0}
    return {"joint": joint.name, "config": joint.label, "identity": identity(joint), "standard": result["standard"],
            "requirement": result["requirement"], "bearing": bearing,
            "inputs": _describe_items(items), "margin": result, "min_margin": result["min_margin"],
            "angle_at_min_deg": result["angle_at_min_deg"], "passed": passed, "verdict": verdict,
            "min_margin_at_ci_high": at_hi, "notes": notes + list(result["notes"]), "warnings": warnings}

