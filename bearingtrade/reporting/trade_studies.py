"""JSON-ready reports of the trade studies: the sweeps, the optimum contact angle and the design map.

The CLI renders these as tables or prints them as JSON (``sweep-angle``, ``sweep-preload``,
``optimize-beta``, ``map``). They live apart from :mod:`.reports` (the single-point ``torque`` and
``breakaway`` reports and what every report shares) because they need :mod:`bearingtrade.studies`,
which the single-point commands do not: ``bearingtrade torque`` starts without importing it.

Nothing here imports typer or rich; every figure is SI with oz-in added at this edge.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..model import FLAG_BITS, Joint, flags_at
from ..model.design import DESIGN_COLUMNS
from ..model.checks import lost_preload_warning, preload_lost
from ..spec import implausible_warnings
from ..studies import constrained, sweeps
from ..units import NM_PER_OZIN, ozin
from . import design as design_rep
from .reports import flag_counts_warnings, identity

ANGLE_OBJECTIVE = ("nondimensional torque T/(n_b P r_b) with P = F_a/(Z sin beta), at fixed axial preload "
                   "(paper Fig. 10). Dimensional torque at fixed preload falls monotonically with beta "
                   "(the ball load falls as 1/sin beta), so it has no interior optimum.")


def _design_curves(joint: Joint, inputs: dict[str, Any], shape) -> dict[str, Any]:
    return design_rep.point_columns(joint, inputs, shape)


def _minimum_on_range(joint: Joint, betas: np.ndarray, nd_row: np.ndarray, preload: float) -> dict[str, Any]:
    i = int(np.nanargmin(nd_row))
    if 0 < i < betas.size - 1:
        o = sweeps.optimum_angle(joint, preload, lo=betas[i - 1], hi=betas[i + 1], samples=3)
        return {"contact_angle_deg": o.contact_angle_deg, "nondimensional_torque": o.nondimensional_torque,
                "torque_Nm": o.torque_Nm, "interior": True}
    _, t = sweeps.nondimensional_total(joint, betas[i], preload)
    return {"contact_angle_deg": float(betas[i]), "nondimensional_torque": float(nd_row[i]),
            "torque_Nm": float(t), "interior": False}


def sweep_angle_report(joint: Joint, betas: np.ndarray, scales: Sequence[float]) -> dict[str, Any]:
    """The ``sweep-angle`` command (paper Fig. 10): one curve per preload scale, its minimum refined."""
    s = sweeps.sweep_angle(joint, betas, scales)
    cols = _design_curves(joint, dict(joint.inputs, contact_angle_deg=betas[None, :],
                                      axial_preload_N=np.asarray(s["axial_preload_N"])[:, None]),
                          np.shape(s["torque_Nm"]))
    curves = []
    for k, scale in enumerate(s["preload_scale"]):
        preload = float(s["axial_preload_N"][k])
        minimum = _minimum_on_range(joint, betas, s["nondimensional_torque"][k], preload)
        curves.append({"preload_scale": float(scale), "axial_preload_N": preload,
                       "nondimensional_torque": s["nondimensional_torque"][k],
                       "torque_Nm": s["torque_Nm"][k], "torque_ozin": ozin(s["torque_Nm"][k]),
                       "minimum": minimum,
                       "flags": [flags_at(s["flags"], (k, i)) for i in range(betas.size)],
                       **{key: cols[key][k] for key in DESIGN_KEYS},
                       **({"violates": [list(v) for v in cols["violates"][k]],
                           "margins": {n: m[k] for n, m in cols["margins"].items()}} if cols["margins"] else {})})
        at = _design_at(joint, minimum["contact_angle_deg"], preload)
        minimum.update({k: at[k] for k in ("operating_contact_angle_deg", "free_contact_angle_deg",
                                           "peak_pressure_inner_Pa", "peak_pressure_outer_Pa",
                                           "pair_axial_stiffness_N_per_um")})
        if cols["margins"]:
            minimum["violates"] = [c["name"] for c in at["checks"] if not c["passes"]]
    return {"joint": joint.name, "config": joint.label, "identity": identity(joint), "objective": ANGLE_OBJECTIVE,
            "nominal_contact_angle_deg": joint.inputs["contact_angle_deg"], "contact_angle": joint.contact_angle,
            "design_contact_model": "exact", "limits": design_rep.limits_summary(joint),
            "contact_angle_deg": betas, "curves": curves,
            "warnings": implausible_warnings(joint.inputs) + flag_counts_warnings(s["flags"]) + _violation_warnings(cols)}


#: Per-point design keys of the sweeps and the map (exact Hertz).
DESIGN_KEYS = tuple(DESIGN_COLUMNS)


def _violation_warnings(cols: dict[str, Any], where: str = "rows flagged in 'violates'") -> list[str]:
    out = []
    total = int(np.size(cols["feasible"]))
    for name, m in cols["margins"].items():
        bad = int(np.count_nonzero(~(m >= 0)))
        if bad:
            out.append(f"limit {name} fails at {bad} of {total} points ({where})")
    return out


def sweep_preload_report(joint: Joint, preloads: np.ndarray) -> dict[str, Any]:
    """The ``sweep-preload`` command (paper Fig. 11): torque, components and log-slope over preload."""
    s = sweeps.sweep_preload(joint, preloads)
    cols = _design_curves(joint, dict(joint.inputs, axial_preload_N=np.asarray(preloads, dtype=float)),
                          np.shape(preloads))
    t = s["torque_Nm"]
    slope = (np.gradient(np.log(t), np.log(preloads)) if preloads.size > 1 and np.all(preloads > 0)
             and np.all(np.diff(preloads) > 0) else np.full(preloads.shape, np.nan))
    return {"joint": joint.name, "config": joint.label, "identity": identity(joint), "axial_preload_N": preloads,
            "torque_Nm": t, "torque_ozin": ozin(t), "nondimensional_torque": s["nondimensional_torque"],
            "components_Nm": s["components_Nm"], "log_slope": slope,
            "nominal_axial_preload_N": joint.inputs["axial_preload_N"],
            "flags": [flags_at(s["flags"], i) for i in range(preloads.size)],
            "contact_angle": joint.contact_angle, "design_contact_model": "exact",
            "limits": design_rep.limits_summary(joint), **{key: cols[key] for key in DESIGN_KEYS},
            **({"violates": [list(v) for v in cols["violates"]], "margins": cols["margins"]}
               if cols["margins"] else {}),
            "warnings": implausible_warnings(joint.inputs) + flag_counts_warnings(s["flags"]) + _violation_warnings(cols)}


def _design_at(joint: Joint, beta: float, preload: float) -> dict[str, Any]:
    """Both angles, p0 and the pair's stiffness at one (angle, preload) of an optimum (exact Hertz)."""
    d = design_rep.design_block(joint, dict(joint.inputs, contact_angle_deg=beta, axial_preload_N=preload))
    return {"operating_contact_angle_deg": d["operating_contact_angle_deg"],
            "free_contact_angle_deg": d["free_contact_angle_deg"],
            "peak_pressure_inner_Pa": d["inner"]["peak_pressure_Pa"],
            "peak_pressure_outer_Pa": d["outer"]["peak_pressure_Pa"],
            "pair_axial_stiffness_N_per_um": d["stiffness"]["pair_axial_N_per_um"],
            "pair_radial_stiffness_N_per_um": d["stiffness"]["pair_radial_N_per_um"],
            "pair_moment_stiffness_Nm_per_mrad": d["stiffness"]["pair_moment_Nm_per_mrad"],
            "checks": d["checks"]}


def optimize_report(joint: Joint, scales: Sequence[float], objective: str = "nondimensional",
                    target: float | None = None, search: tuple[float, float] = (0.5, 89.5)) -> dict[str, Any]:
    """The ``optimize-beta`` command: the angle minimising the objective, subject to ``[limits]``.

    The paper's objective (``nondimensional``, T/(n_b P r_b) at fixed preload) is minimised at each
    preload scale; the other objectives of :data:`bearingtrade.studies.constrained.OBJECTIVES` set the
    preload themselves, so they give one optimum (the scales do not apply). With ``[limits]`` every
    optimum is subject to them and says which constraint is active.
    """
    nominal_beta = joint.inputs["contact_angle_deg"]
    limited = joint.limits is not None and not joint.limits.empty
    paper = objective == "nondimensional" and not limited and tuple(search) == (0.5, 89.5)
    optima = []
    for scale in (scales if objective == "nondimensional" else [1.0]):
        preload = joint.inputs["axial_preload_N"] * scale
        nd_nom, t_nom = sweeps.nondimensional_total(joint, nominal_beta, preload)
        if paper:
            o = sweeps.optimum_angle(joint, preload)
            row = {"preload_scale": float(scale), "axial_preload_N": preload,
                   "contact_angle_deg": o.contact_angle_deg, "nondimensional_torque": o.nondimensional_torque,
                   "torque_Nm": o.torque_Nm, "interior": o.interior,
                   "where": "interior" if o.interior else "search bound", "active_constraints": []}
        else:
            c = constrained.constrained_optimum(joint, objective, preload if objective == "nondimensional" else None,
                                                target, search[0], search[1])
            row = {"preload_scale": float(scale), **design_rep.optimum_dict(c),
                   "axial_preload_N": c.axial_preload_N}
        row.update({"nominal_contact_angle_deg": nominal_beta, "nominal_nondimensional_torque": float(nd_nom),
                    "nominal_torque_Nm": float(t_nom), "nominal_axial_preload_N": float(preload)})
        if row["contact_angle_deg"] is not None:
            row["angle_from_optimum_deg"] = nominal_beta - row["contact_angle_deg"]
            if objective == "nondimensional":
                row["nominal_above_optimum_pct"] = 100.0 * (float(nd_nom) / row["nondimensional_torque"] - 1.0)
            else:
                row["nominal_above_optimum_pct"] = 100.0 * (float(t_nom) / row["torque_Nm"] - 1.0)
            row["design"] = _design_at(joint, row["contact_angle_deg"], row["axial_preload_N"])
        optima.append(row)
    first = optima[0]
    return {"joint": joint.name, "config": joint.label, "identity": identity(joint),
            "objective": ANGLE_OBJECTIVE if objective == "nondimensional" else constrained.OBJECTIVES[objective],
            "objective_name": objective, "contact_angle": joint.contact_angle,
            "limits": design_rep.limits_summary(joint), "warnings": implausible_warnings(joint.inputs)
            + _lost_preload_warning(joint),
            "contact_angle_deg": first["contact_angle_deg"], "nondimensional_torque": first["nondimensional_torque"],
            "torque_Nm": first["torque_Nm"], "optima": optima}


def _lost_preload_warning(joint: Joint) -> list[str]:
    """A warning when the joint's input effects take its whole preload away at its conditions."""
    if not any(st.effect.kind == "input" for st in joint.effects):
        return []
    return [lost_preload_warning(1, 1, effects=joint.effects)] if preload_lost(joint.evaluate().inputs).any() else []


def sweep_angle_csv(report: dict[str, Any]) -> tuple[list[str], list[tuple]]:
    """Header and rows of the ``sweep-angle`` CSV (the ``flags`` column names any assumption stretched)."""
    names = sorted({n for c in report["curves"] for n in c.get("margins", {})})
    rows = [(c["preload_scale"], c["axial_preload_N"], float(b), float(n), float(t), float(t) / NM_PER_OZIN,
             *[float(c[k][i]) for k in DESIGN_KEYS], *[float(c["margins"][m][i]) for m in names],
             *([";".join(c["violates"][i])] if names else []), ";".join(fl))
            for c in report["curves"]
            for i, (b, n, t, fl) in enumerate(zip(report["contact_angle_deg"], c["nondimensional_torque"], c["torque_Nm"],
                                                  c["flags"]))]
    return ["preload_scale", "axial_preload_N", "contact_angle_deg", "nondimensional_torque", "torque_Nm",
            "torque_ozin", *DESIGN_KEYS, *[f"margin_{m}" for m in names], *(["violates"] if names else []),
            "flags"], rows


def sweep_preload_csv(report: dict[str, Any]) -> tuple[list[str], list[tuple]]:
    """Header and rows of the ``sweep-preload`` CSV."""
    comps = list(report["components_Nm"])
    names = list(report.get("margins", {}))
    rows = [(float(f), float(t), float(t) / NM_PER_OZIN, float(n), *[float(report["components_Nm"][c][i]) for c in comps],
             *[float(report[k][i]) for k in DESIGN_KEYS], *[float(report["margins"][m][i]) for m in names],
             *([";".join(report["violates"][i])] if names else []), ";".join(report["flags"][i]))
            for i, (f, t, n) in enumerate(zip(report["axial_preload_N"], report["torque_Nm"],
                                              report["nondimensional_torque"]))]
    return ["axial_preload_N", "torque_Nm", "torque_ozin", "nondimensional_torque", *[f"{c}_Nm" for c in comps],
            *DESIGN_KEYS, *[f"margin_{m}" for m in names], *(["violates"] if names else []), "flags"], rows


MAP_OBJECTIVE = "ridge = argmin over beta of T/(n_b P r_b) at each preload"


def map_report(joint: Joint, betas: np.ndarray, loads: np.ndarray) -> dict[str, Any]:
    """The ``map`` command: torque over contact angle x preload, the minimum-friction ridge, and the design.

    The numbers are computed once, by :func:`bearingtrade.studies.constrained.design_map`; this shapes them.

    Per point (arrays shaped preloads x angles): both contact angles, p0 at each race and the pair's
    axial stiffness (exact Hertz); with ``[limits]`` also ``margin_<check>``, ``feasible`` (0/1) and the
    feasible ridge (``constrained_optimum_angle_deg``) with the constraint that bounds it.
    """
    dm = constrained.design_map(joint, betas, loads)
    m, con = dm.torque, dm.constraints
    limited = bool(con["margins"])
    out = {"joint": joint.name, "config": joint.label, "identity": identity(joint),
           "nominal_contact_angle_deg": joint.inputs["contact_angle_deg"],
           "nominal_axial_preload_N": joint.inputs["axial_preload_N"],
           **{**m, "warnings": implausible_warnings(joint.inputs) + m["warnings"]}, "flag_bits": dict(FLAG_BITS),
           "objective": MAP_OBJECTIVE, "contact_angle": joint.contact_angle, "design_contact_model": "exact",
           "limits": design_rep.limits_summary(joint), **{k: con[k] for k in DESIGN_KEYS}}
    if limited:
        out.update({f"margin_{k}": v for k, v in con["margins"].items()})
        out.update({"feasible": con["feasible"].astype(np.int8),
                    "constrained_optimum_angle_deg": con["constrained_optimum_angle_deg"],
                    "active_constraint": con["active_constraint"],
                    "constrained_objective": MAP_OBJECTIVE + ", among the points that meet every [limits] check"})
        out["warnings"] = list(out["warnings"]) + _violation_warnings(con, "see margin_* and feasible")
        if dm.least_torque is not None:
            out["least_torque_optimum"] = design_rep.optimum_dict(dm.least_torque)
    return out


def map_stream_keys(report: dict[str, Any]) -> tuple[str, ...]:
    """The 2-D arrays of a map report, written row by row in its JSON."""
    return tuple(k for k, v in report.items() if isinstance(v, np.ndarray) and v.ndim == 2)


def map_summary(report: dict[str, Any], rows: int = 9) -> list[dict[str, Any]]:
    """Up to ``rows`` preloads of the map, spread over its range: the optimum angle and the torque there
    and at the nominal angle (None where the optimum is on the range edge or the nominal is outside),
    p0 and the pair's axial stiffness at the nominal angle, and with ``[limits]`` the feasible optimum."""
    betas, loads = np.asarray(report["contact_angle_deg"]), np.asarray(report["axial_preload_N"])
    nom = report["nominal_contact_angle_deg"]
    inside = betas[0] <= nom <= betas[-1]
    out = []
    for i in np.unique(np.linspace(0, loads.size - 1, min(loads.size, rows)).round().astype(int)):
        rb = float(report["optimum_angle_deg"][i])
        nd = report["nondimensional_torque"][i]
        row = {"axial_preload_N": float(loads[i]), "optimum_angle_deg": rb if np.isfinite(rb) else None,
               "nondimensional_at_optimum": float(np.interp(rb, betas, nd)) if np.isfinite(rb) else None,
               "nondimensional_at_nominal": float(np.interp(nom, betas, nd)) if inside else None,
               "torque_at_nominal_Nm": float(np.interp(nom, betas, report["torque_Nm"][i])) if inside else None}
        if "peak_pressure_inner_Pa" in report and inside:
            p0 = np.maximum(report["peak_pressure_inner_Pa"][i], report["peak_pressure_outer_Pa"][i])
            row["peak_pressure_at_nominal_Pa"] = float(np.interp(nom, betas, p0))
            row["axial_stiffness_at_nominal_N_per_m"] = float(np.interp(nom, betas, report["axial_stiffness_N_per_m"][i]))
        if "constrained_optimum_angle_deg" in report:
            cb = float(report["constrained_optimum_angle_deg"][i])
            row["constrained_optimum_angle_deg"] = cb if np.isfinite(cb) else None
            row["active_constraint"] = report["active_constraint"][i]
        out.append(row)
    return out


def map_csv_blocks(report: dict[str, Any]):
    """Header and an iterator of row blocks for the ``map`` CSV (one block per preload: bounded memory).

    The ``flags`` column is the bit mask of :data:`bearingtrade.model.FLAG_BITS` (0: no flag).
    """
    betas = np.asarray(report["contact_angle_deg"])
    extra = [k for k in DESIGN_KEYS if k in report] + [k for k in report if k.startswith("margin_")]
    extra += ["feasible"] if "feasible" in report else []
    blocks = (np.column_stack([np.full(betas.size, f), betas, report["torque_Nm"][i],
                               report["nondimensional_torque"][i], report["flags"][i],
                               *[report[k][i] for k in extra]])
              for i, f in enumerate(report["axial_preload_N"]))
    return ["axial_preload_N", "contact_angle_deg", "torque_Nm", "nondimensional_torque", "flags", *extra], blocks

