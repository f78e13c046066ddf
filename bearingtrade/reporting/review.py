"""The design-review report: ONE document (numbers and sentences) built from the studies and fits.

:func:`build_review` runs the same library calls as the single commands (``torque``, ``breakaway``,
``margin``, ``sweep-angle``, ``sweep-preload``, ``map``, ``uncertainty``, ``sensitivity``,
``compare``, ``diagnose``, ``fit``, ``loop``) and shapes their reports into one JSON-ready document:
a ``headline`` of key figures, and ``sections``, each with its sentences, tables and the figures to
draw. Every number a renderer shows is a cell ``{"v": value, "t": text}`` whose text is
:func:`fmt` of its value, so HTML, Markdown and ``report.json`` cannot disagree; the figures are
drawn by the existing plot functions from the very sub-reports the tables come from.

A section whose input is missing (no ``[uncertainty]``, no ``[drive]``, no ``[limits]``, no data)
keeps its place and says what to add. Nothing here imports typer or rich, or writes a file: the
plots are returned as callables for :func:`bearingtrade.reporting.review_render.write_review`.
"""

from __future__ import annotations

import datetime
import hashlib
import math
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import BearingtradeError
from ..model import Joint
from ..units import NM_PER_OZIN
from . import reports as R
from . import trade_studies as S

#: Study sizes of the report (the single commands' defaults are larger; these keep a report under ~15 s).
UNCERTAINTY_DRAWS = 2 ** 14
SOBOL_BASE = 2 ** 11
SOBOL_BOOTSTRAP = 300
#: Sweep grids, relative to the joint's own preload and angle (the class of joints, not Table 1 only).
PRELOAD_RANGE = (0.2, 4.0)
SWEEP_SCALES = (0.5, 1.0, 2.0)
MAP_SHAPE = (81, 43)  # angles x preloads

Progress = Callable[[str], None]


# ----------------------------------------------------------------------------- cells: one number, one text

def fmt(x: Any, n: int = 4) -> str:
    """The one way the report writes a number: ``n`` significant figures ('-' when there is none)."""
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        return "-" if x is None else str(x)
    v = float(x)
    if not math.isfinite(v):
        return "-"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return f"{v:.{n}g}"


def cell(v: Any, key: str | None = None, n: int = 4, unit: str = "", text: str | None = None) -> dict[str, Any]:
    """A number with its text (and the key of the headline figure it is, for the browser check)."""
    c: dict[str, Any] = {"v": _num(v), "t": text if text is not None else fmt(v, n) + (f" {unit}" if unit else "")}
    if key:
        c["key"] = key
    return c


def _num(v):
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:+.1f} %"


def table(title: str, columns: Sequence[str], rows: list[list], note: str | None = None) -> dict[str, Any]:
    return {"title": title, "columns": list(columns), "rows": rows, **({"note": note} if note else {})}


def section(sid: str, title: str) -> dict[str, Any]:
    return {"id": sid, "title": title, "available": True, "missing": [], "paragraphs": [], "tables": [],
            "figures": [], "verdict": None}


def _messages(ws) -> list[str]:
    return [w["message"] if isinstance(w, dict) else str(w) for w in ws or []]


def _sha256(path: Path | None) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest() if path else None
    except OSError:
        return None


# ----------------------------------------------------------------------------- the document

class Review:
    """What :func:`build_review` returns: the document, the plots to draw, and the sub-reports behind them."""

    def __init__(self, doc: dict[str, Any], plots: dict[str, Callable[[Path], Any]]):
        self.doc = doc
        self.plots = plots


def build_review(joint: Joint, *, data: Path | None = None, trace: Path | None = None, sigma: str | None = None,
                 command: str = "", progress: Progress | None = None, now: datetime.datetime | None = None) -> Review:
    """The whole report of ``joint`` (and of ``data`` / ``trace`` when given): see the module docstring.

    ``sigma``: a declared measurement uncertainty for ``data`` (as ``compare --sigma``). ``command``:
    the command line, for the provenance. ``progress(message)`` is called before each long step.
    """
    say = progress or (lambda _m: None)
    plots: dict[str, Callable[[Path], Any]] = {}
    warnings: list[dict[str, str]] = []

    def warn(where: str, msgs) -> None:
        for m in _messages(msgs):
            if not any(w["message"] == m for w in warnings):
                warnings.append({"section": where, "message": m})

    # the measurements are read first: a bad file fails before any long study runs
    problem = _problem(joint, data, sigma) if data is not None else None
    trace_obj = None
    if trace is not None:
        from ..io.traces import read_trace
        trace_obj = read_trace(trace)

    say("torque, breakaway and design checks")
    head, head_data = _headline(joint, plots, warn, say)
    say("trade studies: contact angle, preload, angle x preload map")
    trades = _trades(joint, plots, warn)
    say("uncertainty and sensitivity")
    sure = _how_sure(joint, plots, warn)
    meas = _measurements(joint, problem, data, trace_obj, trace, plots, warn, say)
    prov = _provenance(joint, data, trace, command, now)
    mn = meas["numbers"]
    if "rmse_Nm" in mn:  # the measurements' key figure: the model's error as configured, and the diagnosis
        head_data["numbers"]["measured_rmse_Nm"] = mn["rmse_Nm"]
        v = meas["details"]["diagnose"]["verdict"]
        head.append({"label": "Model vs measurements (diagnose)", "status": f"{v['confidence']} confidence" if v["confidence"] != "none"
                     else None, "cells": [cell(mn["rmse_Nm"], "measured_rmse_Nm", unit="N·m rms"),
                                          cell(None, text=v["headline"])]})
    hs = head_data["section"]
    hs["tables"].append(table("Every warning", ["section", "warning"],
                              [[w["section"], w["message"]] for w in warnings] or [["-", "none"]]))
    doc = {
        "title": f"Design review: {joint.name}", "joint": joint.name, "config": joint.label,
        "generated_utc": prov["numbers"]["date_utc"], "version": prov["numbers"]["version"],
        "headline": head, "warnings": warnings,
        "sections": [hs, trades["section"], sure["section"], meas["section"], prov["section"]],
        "numbers": {"headline": head_data["numbers"], "trades": trades["numbers"], "how_sure": sure["numbers"],
                    "measurements": meas["numbers"], "provenance": prov["numbers"]},
        "details": R.jsonable({"headline": head_data["details"], "trades": trades["details"],
                               "how_sure": sure["details"], "measurements": meas["details"]}),
    }
    return Review(R.jsonable(doc), plots)


def _problem(joint: Joint, data: Path, sigma: str | None):
    from ..fitting.noise import declared_from_text
    from ..fitting.factory import problem_for
    from ..io.measurements import read_measurements
    declared = declared_from_text(sigma) if sigma is not None else None
    d = read_measurements(data, joint)
    return problem_for(joint, d, "auto", declared)


# ----------------------------------------------------------------------------- 1. headline

def _headline(joint: Joint, plots, warn, say) -> tuple[list[dict], dict]:
    from . import plots_review
    s = section("headline", "Headline")
    t = R.torque_report(joint)
    b = R.breakaway_report(joint)
    d = t["design"]
    st = d["stiffness"]
    warn("headline", t["warnings"])
    warn("headline", b["warnings"])
    p0 = d["peak_pressure_Pa"]
    stress = next((c for c in d["checks"] if c["unit"] == "Pa"), None)
    numbers: dict[str, Any] = {
        "torque_Nm": t["torque_Nm"], "torque_ozin": t["torque_ozin"], "components_Nm": t["components_Nm"],
        "components_share": t["components_share"], "breakaway_deg": b["predicted_angle_deg"],
        "breaks_away": b["breaks_away"], "gravity_torque_capacity_Nm": b["gravity_torque_capacity_Nm"],
        "peak_pressure_Pa": p0, "mean_pressure_Pa": d["mean_pressure_Pa"],
        "stress_allowable_Pa": stress["limit"] if stress else None, "stress_basis": stress["basis"] if stress else None,
        "stress_margin": stress["margin"] if stress else None, "stress_passes": stress["passes"] if stress else None,
        "pair_axial_stiffness_N_per_um": st["pair_axial_N_per_um"],
        "pair_radial_stiffness_N_per_um": st["pair_radial_N_per_um"],
        "pair_moment_stiffness_Nm_per_mrad": st["pair_moment_Nm_per_mrad"],
        "gapping_load_N": d["gapping_load_N"], "gapping_ratio": d["gapping_ratio"],
        "operating_contact_angle_deg": d["operating_contact_angle_deg"], "checks": d["checks"],
        "margin_min": None, "margin_angle_deg": None, "margin_passed": None,
    }
    cards = [
        {"label": "Friction torque", "cells": [cell(t["torque_Nm"], "torque_Nm", unit="N·m"),
                                                cell(t["torque_ozin"], "torque_ozin", unit="oz-in")]},
        {"label": "Breakaway angle (gravity test, Eq. 41)",
         "cells": [cell(b["predicted_angle_deg"], "breakaway_deg", unit="deg") if b["breaks_away"]
                   else cell(None, "breakaway_deg", text="never (friction exceeds gravity)")]},
    ]
    # the NASA-STD-5017B margin over the travel
    margin, failed = None, None
    if joint.drive:
        say("torque margin over the travel (NASA-STD-5017B)")
        from .studies import margin_report
        try:
            margin = margin_report(joint)
        except BearingtradeError as exc:
            failed = str(exc)
    if margin is not None:
        warn("headline", margin["warnings"])
        numbers.update({"margin_min": margin["min_margin"], "margin_angle_deg": margin["angle_at_min_deg"],
                        "margin_passed": margin["passed"], "margin_verdict": margin["verdict"],
                        "margin_bearing_torque_Nm": margin["bearing"]["torque_Nm"]})
        word = {True: "pass", False: "FAIL", None: "not settled"}[margin["passed"]]
        cards.append({"label": "Torque margin, minimum over the travel", "status": word,
                      "cells": [cell(margin["min_margin"], "margin_min", n=3,
                                     text=f"{margin['min_margin']:+.3f}"),
                                cell(margin["angle_at_min_deg"], "margin_angle_deg", unit="deg",
                                     text=f"at {fmt(margin['angle_at_min_deg'])} deg")]})
        s["verdict"] = {"label": f"Torque margin ({word})", "text": margin["verdict"] + ".", "kind": word}
        from .plots_studies import plot_margin
        plots["margin.png"] = lambda path, r=margin: plot_margin(r, path)
        s["figures"].append({"file": "margin.png", "caption": f"Torque margin over the travel: minimum "
                             f"{margin['min_margin']:+.3f} at {fmt(margin['angle_at_min_deg'])} deg ({word})."})
        m = margin["margin"]
        rows = [["available", m["available"]["source"], "", cell(m["available"]["torque_Nm"], unit="N·m"), ""]]
        rows += [[r["name"], r["source"], f"{r['factor_symbol']} {r['factor']:.2f}", cell(r["torque_Nm"], unit="N·m"),
                  cell(r["factored_Nm"], unit="N·m")] for r in m["rows"]]
        rows.append(["sum, factored", "", "", "", cell(m["factored_total_Nm"], unit="N·m")])
        s["tables"].append(table(f"Torques at {fmt(m['angle_at_min_deg'])} deg, where the margin is smallest "
                                 f"({m['standard']})", ["torque", "source", "factor", "torque", "factored"], rows))
    elif failed:
        cards.append({"label": "Torque margin (NASA-STD-5017B)", "status": "not computed",
                      "cells": [cell(None, "margin_min", text="see below")]})
        s["missing"].append(f"The torque margin could not be computed: {failed}")
    else:
        cards.append({"label": "Torque margin (NASA-STD-5017B)", "status": "not computed",
                      "cells": [cell(None, "margin_min", text="needs [drive]")]})
        s["missing"].append("No torque margin: the joint has no [drive] table. Add the available torque and the "
                            "travel, e.g. [drive] available = {preload_Nm = 0.045, rate_Nm_per_deg = 1.25e-4}, "
                            "travel_deg = [0, 120] and the other torques (configs/hinge_deploy.toml shows one).")
    # contact stress against its allowable
    basis = "mean" if stress and stress["basis"].startswith("mean") else "peak"
    shown = (d["mean_pressure_Pa"] if basis == "mean" else p0)
    if stress:
        cards.append({"label": f"Contact stress ({basis}) vs allowable", "status": "pass" if stress["passes"] else "FAIL",
                      "cells": [cell(shown / 1e6, "stress_MPa", unit="MPa"),
                                cell(stress["limit"] / 1e6, "stress_allowable_MPa", text=f"≤ {fmt(stress['limit'] / 1e6)} MPa")]})
    else:
        cards.append({"label": "Peak contact stress p0", "status": "no allowable",
                      "cells": [cell(p0 / 1e6, "stress_MPa", unit="MPa")]})
        s["missing"].append("No contact-stress allowable: add [material] grade (e.g. \"440C\") and [limits] "
                            "allowable = \"quiet\" (NASA-STD-5017B Table 3), or a stress limit in [limits] "
                            "(examples/hinge_design.toml shows one).")
    numbers["stress_MPa"] = shown / 1e6
    numbers["stress_allowable_MPa"] = stress["limit"] / 1e6 if stress else None
    cards.append({"label": "Pair axial stiffness", "cells": [cell(st["pair_axial_N_per_um"], "pair_axial_stiffness_N_per_um",
                                                                  unit="N/µm")]})
    cards.append({"label": "Gapping load (external axial)", "cells": [cell(d["gapping_load_N"], "gapping_load_N", unit="N"),
                                                                      cell(d["gapping_ratio"], text=f"{fmt(d['gapping_ratio'])} × preload")]})
    comp = [[k, cell(v, unit="N·m"), cell(v / NM_PER_OZIN, unit="oz-in"),
             cell(100 * t["components_share"][k], text=f"{100 * t['components_share'][k]:.1f} %")]
            for k, v in t["components_Nm"].items()]
    comp.append(["total", cell(t["torque_Nm"], unit="N·m"), cell(t["torque_ozin"], unit="oz-in"), "100 %"])
    s["tables"].insert(0, table("Friction torque and its breakdown (Eq. 35" + (" + effects)" if t["effects"] else ")"),
                                ["component", "torque [N·m]", "torque [oz-in]", "share"], comp))
    plots["breakdown.png"] = lambda path, r=t: plots_review.plot_breakdown(r, path)
    s["figures"].insert(0, {"file": "breakdown.png", "caption": f"Friction torque {fmt(t['torque_Nm'])} N·m "
                            f"({fmt(t['torque_ozin'])} oz-in) and its components."})
    rows = [["operating contact angle", cell(d["operating_contact_angle_deg"], unit="deg")],
            ["ball load Q", cell(d["ball_load_N"], unit="N")],
            ["peak contact pressure p0 (larger race)", cell(p0 / 1e6, unit="MPa")],
            ["mean contact pressure", cell(d["mean_pressure_Pa"] / 1e6, unit="MPa")],
            ["pair axial stiffness", cell(st["pair_axial_N_per_um"], unit="N/µm")],
            ["pair radial stiffness", cell(st["pair_radial_N_per_um"], unit="N/µm")],
            ["pair moment stiffness", cell(st["pair_moment_Nm_per_mrad"], unit="N·m/mrad")
             if st["pair_moment_Nm_per_mrad"] is not None else "needs bearing_spacing_m"],
            ["gapping load (one bearing unloads)", cell(d["gapping_load_N"], unit="N")],
            ["gravity torque capacity r_cg m_j g", cell(b["gravity_torque_capacity_Nm"], unit="N·m")],
            ["predicted breakaway angle", cell(b["predicted_angle_deg"], unit="deg") if b["breaks_away"] else "never"]]
    s["tables"].insert(1, table("Contact, stiffness and gapping (exact Hertz, rigid rings)", ["quantity", "value"], rows,
                                note=d["basis"]))
    if d["checks"]:
        s["tables"].insert(2, table("Design limits ([limits]; margin = allowable/actual − 1, or actual/required − 1)",
                                    ["check", "limit", "actual", "unit", "margin", "result"],
                                    [_check_row(c) for c in d["checks"]]))
    else:
        s["missing"].append("No design limits: add a [limits] table (allowable stress, least axial or radial "
                            "stiffness, launch load) to get pass/fail checks and the constraint boundaries of the map.")
    s["paragraphs"].insert(0, f"The joint's friction torque is {fmt(t['torque_Nm'])} N·m ({fmt(t['torque_ozin'])} oz-in); "
                              + (f"it breaks away under gravity at {fmt(b['predicted_angle_deg'])} deg. " if b["breaks_away"]
                                 else "it never breaks away under gravity alone. ")
                              + f"Peak contact pressure {fmt(p0 / 1e6)} MPa, pair axial stiffness "
                              f"{fmt(st['pair_axial_N_per_um'])} N/µm, gapping at {fmt(d['gapping_load_N'])} N of "
                              f"external axial load.")
    s["paragraphs"] += [n for n in d["notes"]]
    return cards, {"section": s, "numbers": numbers,
                   "details": {"torque": t, "breakaway": b, "margin": margin}}




# ----------------------------------------------------------------------------- 2. trades

#: SI unit of a check -> (scale, the unit the report shows)
CHECK_UNITS = {"Pa": (1e-6, "MPa"), "N/m": (1e-6, "N/µm"), "N*m/rad": (1e-3, "N·m/mrad")}


def _check_row(c: dict) -> list:
    k, unit = CHECK_UNITS.get(c["unit"], (1.0, c["unit"]))
    scaled = lambda x: None if x is None else x * k  # noqa: E731
    return [c["name"], cell(scaled(c["limit"]), text=("≤ " if c["sense"] == "max" else "≥ ") + fmt(scaled(c["limit"]))),
            cell(scaled(c["actual"])), unit, pct(c["margin"]), "pass" if c["passes"] else "FAIL"]


def _trades(joint: Joint, plots, warn) -> dict:
    from . import plots as P
    from . import plots_design as PD
    s = section("trades", "Trades")
    beta0 = float(joint.inputs["contact_angle_deg"])
    f0 = float(joint.inputs["axial_preload_N"])
    lo, hi = max(1.0, min(5.0, beta0 - 5.0)), min(85.0, max(45.0, beta0 + 10.0))
    betas = np.linspace(lo, hi, 161)
    sa = S.sweep_angle_report(joint, betas, list(SWEEP_SCALES))
    warn("trades", sa["warnings"])
    sp = S.sweep_preload_report(joint, f0 * np.linspace(*PRELOAD_RANGE, 39))
    warn("trades", sp["warnings"])
    mp = S.map_report(joint, np.linspace(lo, hi, MAP_SHAPE[0]), f0 * np.linspace(*PRELOAD_RANGE, MAP_SHAPE[1]))
    warn("trades", mp["warnings"])
    plots["sweep_angle.png"] = lambda path, r=sa: P.plot_sweep_angle(r, path)
    plots["sweep_preload.png"] = lambda path, r=sp: P.plot_sweep_preload(r, path)
    plots["map.png"] = lambda path, r=mp: PD.plot_design_map(r, path)
    one = next(c for c in sa["curves"] if c["preload_scale"] == 1.0)
    m = one["minimum"]
    nom_nd, nom_t = float(np.interp(beta0, betas, one["nondimensional_torque"])), float(np.interp(beta0, betas, one["torque_Nm"]))
    above = 100.0 * (nom_nd / m["nondimensional_torque"] - 1.0)
    s["paragraphs"].append(
        f"The optimum contact angle minimises the paper's nondimensional torque T/(n_b P r_b) at a fixed axial preload "
        f"(Fig. 10), not the dimensional torque: at fixed preload the torque in N·m falls steadily as the angle grows "
        f"(the ball load P = F_a/(Z sin β) falls), so it has no interior optimum. At the joint's preload "
        f"{fmt(f0)} N the optimum is {fmt(m['contact_angle_deg'])} deg"
        + ("" if m["interior"] else " (at the edge of the range searched)")
        + f", where T/(n_b P r_b) = {fmt(m['nondimensional_torque'])} and T = {fmt(m['torque_Nm'])} N·m; the joint's "
        f"{fmt(beta0)} deg gives T/(n_b P r_b) = {fmt(nom_nd)} ({above:+.1f} % above the optimum) and T = "
        f"{fmt(nom_t)} N·m.")
    s["tables"].append(table("Optimum contact angle of each preload (minimum of T/(n_b P r_b))",
                             ["preload", "optimum β", "T/(n_b P r_b)", "T at optimum [N·m]", "T at optimum [oz-in]"],
                             [[cell(c["axial_preload_N"], unit="N"),
                               cell(c["minimum"]["contact_angle_deg"], unit="deg")
                               if c["minimum"]["interior"] else cell(c["minimum"]["contact_angle_deg"],
                                                                    text=f"{fmt(c['minimum']['contact_angle_deg'])} deg (range edge)"),
                               cell(c["minimum"]["nondimensional_torque"]), cell(c["minimum"]["torque_Nm"], unit="N·m"),
                               cell(c["minimum"]["torque_Nm"] / NM_PER_OZIN, unit="oz-in")] for c in sa["curves"]]))
    s["figures"].append({"file": "sweep_angle.png", "caption": f"Torque against contact angle (paper Fig. 10) at "
                         f"{', '.join(f'{k:g}' for k in SWEEP_SCALES)} × the preload; the minimum of each curve is "
                         f"marked ({fmt(m['contact_angle_deg'])} deg at {fmt(f0)} N)."})
    t = np.asarray(sp["torque_Nm"])
    f = np.asarray(sp["axial_preload_N"])
    idx = np.unique(np.linspace(0, f.size - 1, 7).round().astype(int))
    slope = np.asarray(sp["log_slope"])
    s["tables"].append(table("Torque against preload (Fig. 11), at the joint's contact angle",
                             ["preload", "torque [N·m]", "torque [oz-in]", "d ln T / d ln F", "p0 (larger race)", "pair K_a"],
                             [[cell(f[i], unit="N"), cell(t[i], unit="N·m"), cell(t[i] / NM_PER_OZIN, unit="oz-in"),
                               cell(slope[i], n=3),
                               cell(max(sp["peak_pressure_inner_Pa"][i], sp["peak_pressure_outer_Pa"][i]) / 1e6, unit="MPa"),
                               cell(sp["axial_stiffness_N_per_m"][i] * 1e-6, unit="N/µm")] for i in idx]))
    s["figures"].append({"file": "sweep_preload.png", "caption": f"Torque against axial preload (paper Fig. 11), "
                         f"{fmt(f[0])} to {fmt(f[-1])} N, with its components."})
    ridge = S.map_summary(mp, rows=7)
    limited = "feasible" in mp
    s["tables"].append(table("The β × preload map: the minimum-friction ridge" + (" and the feasible optimum" if limited else ""),
                             ["preload", "ridge β", "T/(n_b P r_b) on the ridge", "torque at the joint's β"]
                             + (["feasible optimum β", "bounded by"] if limited else []),
                             [[cell(r["axial_preload_N"], unit="N"),
                               cell(r["optimum_angle_deg"], unit="deg") if r["optimum_angle_deg"] is not None else "range edge",
                               cell(r["nondimensional_at_optimum"]), cell(r["torque_at_nominal_Nm"], unit="N·m")]
                              + ([cell(r["constrained_optimum_angle_deg"], unit="deg")
                                  if r["constrained_optimum_angle_deg"] is not None else "none feasible",
                                  r["active_constraint"] or "-"] if limited else []) for r in ridge]))
    s["figures"].append({"file": "map.png", "caption": "Torque over contact angle × preload with the minimum-friction "
                         "ridge, contours of the peak pressure p0 and of the pair's axial stiffness"
                         + (", and the [limits] boundaries (stress, stiffness, gapping)." if limited
                            else "; no constraint boundaries: the joint has no [limits].")})
    if not limited:
        s["missing"].append("The map shows no constraint boundaries (stress, stiffness, gapping): add a [limits] table "
                            "(examples/hinge_design.toml shows one) to draw them and the feasible optimum.")
    return {"section": s,
            "numbers": {"optimum_angle_deg": m["contact_angle_deg"], "optimum_interior": m["interior"],
                        "optimum_nondimensional_torque": m["nondimensional_torque"],
                        "optimum_torque_Nm": m["torque_Nm"], "nominal_nondimensional_torque": nom_nd,
                        "nominal_torque_Nm": nom_t, "nominal_above_optimum_pct": above,
                        "objective": sa["objective"], "ridge": ridge},
            "details": {"sweep_angle": sa, "sweep_preload": sp,
                        "map": mp}}


# ----------------------------------------------------------------------------- 3. how sure

def _how_sure(joint: Joint, plots, warn) -> dict:
    s = section("how_sure", "How sure")
    if not joint.uncertainty:
        s["available"] = False
        s["missing"].append("No Monte Carlo or Sobol' indices: the joint has no [uncertainty] table. Add the "
                            "tolerance of each input you doubt, e.g. [uncertainty] axial_preload_N = \"10%\", "
                            "sliding_mu = \"10%\", contact_angle_deg = 1.0 (configs/hinge_deploy.toml shows more).")
        return {"section": s, "numbers": {}, "details": {}}
    from . import plots_studies
    from .studies import sensitivity_report, uncertainty_report
    try:
        u, draws = uncertainty_report(joint, UNCERTAINTY_DRAWS)
        sens = sensitivity_report(joint, SOBOL_BASE, n_boot=SOBOL_BOOTSTRAP)
    except BearingtradeError as exc:
        s["available"] = False
        s["missing"].append(f"The Monte Carlo and Sobol' indices could not be computed: {exc}")
        return {"section": s, "numbers": {}, "details": {}}
    warn("how sure", u["warnings"])
    warn("how sure", sens["warnings"])
    plots["uncertainty.png"] = lambda path, r=u, d=draws: plots_studies.plot_uncertainty(r, d, path)
    plots["sensitivity.png"] = lambda path, r=sens: plots_studies.plot_sensitivity(r, path)
    tq = u["torque"]
    smp = u["sample"]
    rows = [["nominal (no uncertainty)", cell(u["nominal"]["torque_Nm"], unit="N·m"), ""],
            ["mean", cell(tq["mean"], unit="N·m"), f"[{fmt(tq['mean_ci'][0])}, {fmt(tq['mean_ci'][1])}]"],
            ["sd", cell(tq["sd"], unit="N·m"), f"[{fmt(tq['sd_ci'][0])}, {fmt(tq['sd_ci'][1])}]"]]
    rows += [[f"P{p['percent']:.10g}" + (f" ({p['flag']})" if p["flag"] else ""), cell(p["value"], unit="N·m"),
              f"[{fmt(p['ci_low'])}, {fmt(p['ci_high'])}]"] for p in tq["percentiles"]]
    s["tables"].append(table(f"Friction torque over {smp['n']} draws ({smp['method']}, seed {smp['seed']})",
                             ["statistic", "torque", "95 % interval [N·m]"], rows))
    inputs = []
    for d in u["inputs"]:
        if d.get("kind") == "multivariate_normal":
            inputs += [[n, f"{d['label']}: normal, sd = its standard error"] for n in d["names"]]
        else:
            inputs.append([d["name"], d["text"]])
    s["tables"].append(table("Uncertain inputs ([uncertainty], units of each key)", ["input", "distribution"], inputs))
    sob = sens["sobol"]
    ind = sorted(sob["indices"], key=lambda x: -x["total"])
    s["tables"].append(table(f"Sobol' indices of the torque variance (N = {sob['n_base']}, {sob['evaluations']} model runs)",
                             ["input", "first order", "total"],
                             [[r["name"], cell(r["first_order"], n=3), cell(r["total"], n=3)] for r in ind]))
    tor = sens["tornado"]
    s["tables"].append(table(f"Tornado: each input alone at the ends of its band (nominal {fmt(tor['base'])} N·m)",
                             ["input", "torque at low", "torque at high", "swing"],
                             [[r["name"], cell(r["output_low"], unit="N·m"), cell(r["output_high"], unit="N·m"),
                               cell(r["swing"], unit="N·m")] for r in tor["rows"]]))
    p = {x["percent"]: x for x in tq["percentiles"]}
    p5, p50, p95 = (p.get(k, {}).get("value") for k in (5.0, 50.0, 95.0))
    s["paragraphs"].append(f"Over {smp['n']} draws of the [uncertainty] distributions the friction torque has median "
                           f"{fmt(p50)} N·m and a 90 % range of {fmt(p5)} to {fmt(p95)} N·m (nominal "
                           f"{fmt(u['nominal']['torque_Nm'])} N·m). {sens['sentence']}")
    s["paragraphs"] += [f"note: {n}" for n in u["notes"] + sens["notes"]]
    s["figures"] += [{"file": "uncertainty.png", "caption": f"Monte Carlo of the torque: histogram and CDF over "
                      f"{smp['n']} draws, P5 {fmt(p5)}, P50 {fmt(p50)}, P95 {fmt(p95)} N·m."},
                     {"file": "sensitivity.png", "caption": "Sobol' indices and the tornado of the torque."}]
    return {"section": s, "numbers": {"draws": smp["n"], "torque_mean_Nm": tq["mean"], "torque_sd_Nm": tq["sd"],
                                      "torque_percentiles_Nm": {f"P{x['percent']:.10g}": x["value"]
                                                                for x in tq["percentiles"]},
                                      "sobol": {r["name"]: {"first_order": r["first_order"], "total": r["total"]}
                                                for r in ind}, "sentence": sens["sentence"]},
            "details": {"uncertainty": u, "sensitivity": sens}}


# ----------------------------------------------------------------------------- 4. measurements

def _measurements(joint: Joint, problem, data, trace_obj, trace_path, plots, warn, say) -> dict:
    s = section("measurements", "Against measurements")
    numbers: dict[str, Any] = {}
    details: dict[str, Any] = {}
    if problem is None and trace_obj is None:
        s["available"] = False
        s["missing"].append("No measurements: give --data CSV (torque_Nm or torque_ozin or breakaway_deg, with the "
                            "inputs and conditions that vary) to compare, diagnose and fit, and --trace CSV (time_s, "
                            "angle_deg, signed torque_Nm) for the hysteresis loop of a rig trace.")
        return {"section": s, "numbers": numbers, "details": details}
    if problem is not None:
        from ..fitting.compare import compare
        from ..fitting.diagnose import diagnose
        from . import plots as P
        say("compare and diagnose against the data")
        warn("measurements", problem.data.notes + problem.notes)
        c = compare(problem)
        dg = diagnose(problem)
        details.update(compare=c, diagnose=dg)
        plots["compare.png"] = lambda path, r=c: P.plot_compare(r, path)
        plots["diagnose.png"] = lambda path, r=dg: P.plot_diagnose(r, path)
        m = c["metrics"]
        v = dg["verdict"]
        numbers.update({"rows": c["n"], "rmse_Nm": m["rmse_Nm"], "rms_pct": m["rms_pct"], "bias_pct": m["bias_pct"],
                        "agreement": c["agreement"]["kind"], "verdict_kind": v["kind"],
                        "verdict_confidence": v["confidence"], "verdict_effect": v.get("effect"),
                        "verdict": v["message"]})
        s["paragraphs"].append(f"{c['n']} rows of {Path(data).name} (error model {c['error_model']}; noise floor: "
                               f"{c['noise']['text']}). Agreement of the model as configured: {c['agreement']['message']}")
        s["verdict"] = {"label": "Diagnosis" + ("" if v["confidence"] == "none" else f" ({v['confidence']} confidence)"),
                        "text": v["message"], "kind": v["kind"]}
        rows = [["rows n", cell(m["n"])], ["RMSE", cell(m["rmse_Nm"], unit="N·m")],
                ["rms error", cell(m["rms_pct"], text=f"{m['rms_pct']:.2f} %") if m["rms_pct"] is not None else "-"],
                ["bias", cell(m["bias_pct"], text=f"{m['bias_pct']:+.2f} %") if m["bias_pct"] is not None else "-"],
                ["goodness of fit", c["fitness"]["text"]]]
        s["tables"].append(table("Model as configured vs the measurements (error = predicted − measured)",
                                 ["metric", "value"], rows))
        s["figures"].append({"file": "compare.png", "caption": f"Measured against predicted torque: RMSE "
                             f"{fmt(m['rmse_Nm'])} N·m" + (f" ({m['rms_pct']:.2f} % rms)" if m["rms_pct"] is not None else "")
                             + "."})
        cand = [[x["effect"], "; ".join(f"{k} = {fmt(val)}" for k, val in x["params"].items()),
                 cell(x["rmse_Nm"], unit="N·m"), cell(x["delta_bic"], text=f"{x['delta_bic']:.1f}"),
                 cell(x["bic_vs_none"], text=f"{x['bic_vs_none']:+.1f}")] for x in dg["candidates"]]
        s["tables"].append(table("Diagnose: candidate effects, best first (evidence: BIC)",
                                 ["effect", "fitted parameters", "RMSE", "Δ BIC", "BIC vs none"],
                                 cand or [["none", "no candidate the data can test", "", "", ""]]))
        s["figures"].append({"file": "diagnose.png", "caption": f"Diagnose: {v['headline']}."})
        effects = [v["effect"]] + list(v.get("also") or []) if v.get("effect") else []
        effects = [e for e in effects if e in joint.registry]
        out = None
        if effects and v["kind"] != "scale_mismatch":
            from ..fitting.workflow import fit_workflow, summary_line
            say(f"fit {', '.join(effects)}")
            try:
                out = fit_workflow(problem, effects).report
            except BearingtradeError as exc:
                out = None
                s["paragraphs"].append(f"The fit of {', '.join(effects)} failed: {exc}")
        if out is not None:
            details["fit"] = out
            plots["fit.png"] = lambda path, r=out: P.plot_fit(r, path)
            mb, ma = out["metrics_before"], out["metrics_after"]
            numbers.update({"fit_with": out["with"], "rmse_before_Nm": mb["rmse_Nm"], "rmse_after_Nm": ma["rmse_Nm"],
                            "fit_params": out["params"], "bic_before": out["bic_before"], "bic_after": out["bic_after"]})
            prm = [[f"{e}.{k}" if e != k else k, cell(val), cell(out["stderr"][e][k], n=3)
                    if out["stderr"][e][k] is not None else "undetermined", out["units"].get(f"{e}.{k}", "")]
                   for e, vals in out["params"].items() for k, val in vals.items()]
            s["tables"].append(table(f"Fit of {', '.join(out['with'])}: parameters", ["parameter", "value",
                                                                                    "± standard error", "unit"], prm))
            s["tables"].append(table("Error before and after the fit", ["metric", "before", "after"],
                                     [["RMSE", cell(mb["rmse_Nm"], unit="N·m"), cell(ma["rmse_Nm"], unit="N·m")],
                                      ["BIC", cell(out["bic_before"], text=f"{out['bic_before']:.1f}"),
                                       cell(out["bic_after"], text=f"{out['bic_after']:.1f}")]]))
            s["paragraphs"].append(f"Fitting {', '.join(out['with'])} takes the RMSE from {fmt(mb['rmse_Nm'])} to "
                                   f"{fmt(ma['rmse_Nm'])} N·m. {summary_line(out)}")
            s["figures"].append({"file": "fit.png", "caption": f"Before and after the fit of {', '.join(out['with'])}: "
                                 f"RMSE {fmt(mb['rmse_Nm'])} → {fmt(ma['rmse_Nm'])} N·m."})
        elif not effects or v["kind"] == "scale_mismatch":
            s["paragraphs"].append("No fit is shown: the diagnosis names no effect to add or refit.")
    else:
        s["missing"].append("No compare, diagnose or fit: give --data CSV of measured torques.")
    if trace_obj is not None:
        from .plots_traces import plot_loop
        from .traces import loop_report
        say("hysteresis loop of the trace")
        lr, model = loop_report(joint, trace_obj)
        details["loop"] = lr
        warn("measurements", [f"{Path(trace_path).name}: {w}" for w in lr["warnings"]])
        kin, tq = trace_obj.kinematics, trace_obj.torque_Nm
        plots["loop.png"] = lambda path, r=lr, k=kin, y=tq, mm=model.torque_Nm: plot_loop(r, path, k, y, mm)
        ms, mm = lr["measured"], lr["model_loop"]
        numbers["loop"] = {"measured": ms, "model": mm, "cycles": lr["cycles_n"], "strokes": lr["strokes_n"]}
        s["tables"].append(table(f"Rig trace {Path(trace_path).name}: the loop (medians over {lr['strokes_n']} strokes, "
                                 f"{lr['cycles_n']} cycles)", ["quantity", "measured", "model"],
                                 [["steady torque, angle increasing", cell(ms["steady_positive_Nm"], unit="N·m"),
                                   cell(mm["steady_positive_Nm"], unit="N·m")],
                                  ["steady torque, angle decreasing", cell(ms["steady_negative_Nm"], unit="N·m"),
                                   cell(mm["steady_negative_Nm"], unit="N·m")],
                                  ["loop width", cell(ms["loop_width_Nm"], unit="N·m"), cell(mm["loop_width_Nm"], unit="N·m")],
                                  ["hysteresis energy per cycle", cell(ms["energy_J"], unit="J"), cell(mm["energy_J"], unit="J")]]))
        ag = lr.get("agreement") or {}
        if ag.get("message"):
            s["paragraphs"].append(f"Loop: {ag['message']}")
        s["paragraphs"].append(f"Model of the loop: {lr['model']['text']}")
        s["figures"].append({"file": "loop.png", "caption": f"Measured and model hysteresis loop: width "
                             f"{fmt(ms['loop_width_Nm'])} N·m measured, {fmt(mm['loop_width_Nm'])} N·m model."})
    else:
        s["missing"].append("No hysteresis loop: give --trace CSV (time_s, angle_deg, signed torque_Nm) of a rig run.")
    return {"section": s, "numbers": numbers, "details": details}


# ----------------------------------------------------------------------------- 5. provenance

def _provenance(joint: Joint, data, trace, command: str, now) -> dict:
    s = section("provenance", "Provenance")
    ident = joint.identity()
    when = (now or datetime.datetime.now(datetime.timezone.utc)).strftime("%Y-%m-%d %H:%M:%S UTC")
    files = [["joint", ident["file"] or "built-in Table 1", ident["sha256"] or "-"]]
    for what, p in (("data", data), ("trace", trace)):
        if p is not None:
            files.append([what, str(p), _sha256(p) or "-"])
    s["tables"].append(table("Input files (SHA-256 of the bytes read)", ["role", "file", "SHA-256"], files))
    s["tables"].append(table("Every input of the model, with its source", ["input", "value", "unit", "source"],
                             [[r["key"], cell(r["value"], n=6), r["unit"], r["source"]] for r in R.inputs_table(joint)]))
    extra = []
    for st in joint.effects:
        extra += [[f"effect {st.name}.{k}", cell(v, n=6), "", "config"] for k, v in st.params.items()]
    if extra:
        s["tables"][-1]["rows"] += extra
    s["tables"].append(table("Run", ["item", "value"],
                             [["bearingtrade version", ident["version"]], ["command line", command or "-"],
                              ["date", when], ["overrides (--set)", "; ".join(ident["overrides"]) or "none"],
                              ["model", f"kinematics = {joint.kinematics}, hertz = {joint.hertz}, contact angle read "
                                        f"as {joint.contact_angle}"]]))
    s["paragraphs"].append("Every figure in this report is computed by the bearingtrade version above from the files "
                           "above; rerun the command line to reproduce it. Numbers are SI inside; oz-in and MPa are "
                           "shown at the edges only.")
    return {"section": s, "numbers": {"joint_file": ident["file"], "joint_sha256": ident["sha256"],
                                      "data_file": str(data) if data else None, "data_sha256": _sha256(data),
                                      "trace_file": str(trace) if trace else None, "trace_sha256": _sha256(trace),
                                      "version": ident["version"], "command": command, "date_utc": when,
                                      "overrides": ident["overrides"]}}
