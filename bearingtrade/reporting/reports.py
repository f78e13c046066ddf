"""JSON-ready reports of the single-point commands (``torque``, ``breakaway``) and what every report shares
(identity, inputs, CSV headers); the trade studies are in :mod:`.trade_studies`. The CLI renders these as
tables or prints them as JSON.

Nothing here imports typer or rich; every figure is SI with oz-in added at this edge.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..errors import BearingtradeError
from ..mechanics import friction
from ..model import Joint, eq37_coefficients, flag_warnings, model_warnings
from ..spec import INPUTS, breakaway_angle_error, implausible_warnings
from ..io.json_out import json_text
from ..units import NM_PER_OZIN
from . import design as design_rep


def jsonable(obj: Any) -> Any:
    """Arrays to lists, NaN/inf to null (JSON has no NaN), text without lone surrogates (:func:`json_text`)."""
    if isinstance(obj, str):
        return json_text(obj)
    if isinstance(obj, dict):
        return {json_text(str(k)): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def inputs_table(joint: Joint) -> list[dict[str, Any]]:
    """Every model input with its value, unit and where it came from (the file or the Table 1 default).

    Optional inputs (not in Table 1) are listed only when the joint gives them."""
    def source(k):
        if k in joint.overridden:
            return "--set"
        return "default (Table 1)" if k in joint.defaulted else "config"
    return [{"key": k, "value": joint.inputs[k], "unit": s.unit, "source": source(k)} for k, s in INPUTS.items()
            if joint.inputs.get(k) is not None]


def identity(joint: Joint) -> dict[str, Any]:
    """Which joint a result belongs to (:meth:`bearingtrade.model.Joint.identity`), for CSV headers and JSON."""
    return joint.identity()


def flag_counts_warnings(flags: dict) -> list[str]:
    """The model-assumption warnings of a set of flag arrays (one per assumption), counted over the points."""
    return flag_warnings({c: int(np.count_nonzero(v)) for c, v in flags.items()}, int(next(iter(flags.values())).size))


def effective_changes(report: dict[str, Any], joint: Joint) -> list[dict[str, Any]]:
    """The inputs that the joint's input effects changed: ``[{key, effective, config}]``."""
    out = []
    for key, v in report["effective_inputs"].items():
        nominal = joint.inputs[key]
        if abs(v - nominal) > 1e-12 * max(abs(nominal), 1.0):
            out.append({"key": key, "effective": v, "config": nominal})
    return out


def torque_report(joint: Joint) -> dict[str, Any]:
    """The ``torque`` command: total, components, contact state, Eq. 37 coefficients, inputs, warnings."""
    e = joint.evaluate()
    c = e.contact
    f = lambda x: float(np.asarray(x))  # noqa: E731
    total = f(e.torque_Nm)
    a1, a2, a3 = eq37_coefficients(e.inputs, c) or (None, None, None)
    design = design_rep.design_block(joint, evaluation=e)
    return {
        "joint": joint.name, "config": joint.label, "identity": identity(joint), "kinematics": joint.kinematics,
        "hertz": joint.hertz,
        "torque_Nm": total, "torque_ozin": total / NM_PER_OZIN,
        "components_Nm": {k: f(v) for k, v in e.components_Nm.items()},
        "components_share": {k: f(v) / total if total else None for k, v in e.components_Nm.items()},
        "ball_load_N": f(c.ball_load_N), "n_balls": int(e.n_balls),
        "semi_major_axis_m": f(c.semi_major_axis_m), "semi_minor_axis_inner_m": f(c.semi_minor_axis_inner_m),
        "semi_minor_axis_outer_m": f(c.semi_minor_axis_outer_m), "outer_contact_radius_m": f(c.outer_contact_radius_m),
        "epsilon": f(c.epsilon), "delta": f(c.delta), "spin_coefficient": f(c.spin_coefficient),
        "conformity_coefficient": f(c.conformity_coefficient), "compression_parameter": f(c.compression_parameter),
        "conformity_ratio": f(c.conformity_ratio), "nondimensional_torque": f(e.nondimensional_torque),
        "A1": None if a1 is None else f(a1), "A2": None if a2 is None else f(a2), "A3": None if a3 is None else f(a3),
        "semi_major_axis_outer_m": f(c.semi_major_axis_outer_m), "epsilon_outer": f(c.epsilon_outer),
        "conformity_coefficient_outer": f(c.conformity_coefficient_outer),
        "effects": {s.name: dict(s.params) for s in joint.effects},
        "effective_inputs": {k: f(e.inputs[k]) for k in ("axial_preload_N", "sliding_mu")},
        "inputs": inputs_table(joint), "defaulted": sorted(joint.defaulted),
        "warnings": (implausible_warnings(joint.inputs) + model_warnings(e, joint.inputs["ball_radius_m"])
                     + limit_warnings(design)),
        **angles(joint, c, design), "contacts": design_rep.friction_contacts(joint, e), "design": design,
        "limits": design_rep.limits_summary(joint),
    }


def angles(joint: Joint, contact, design: dict[str, Any]) -> dict[str, Any]:
    """Both contact angles of a single-point report: how the TOML angle is read, operating and free."""
    return {"contact_angle": joint.contact_angle,
            "operating_contact_angle_deg": design["operating_contact_angle_deg"],
            "free_contact_angle_deg": design["free_contact_angle_deg"]}


def limit_warnings(design: dict[str, Any]) -> list[str]:
    """One warning per failed ``[limits]`` check (and a gapped launch case)."""
    out = []
    for ch in design["checks"]:
        if not ch["passes"]:
            out.append(f"limit {ch['name']} fails: margin {ch['margin']:+.3g} ({ch['margin_rule']}); {ch['basis']}")
    return out


def breakaway_report(joint: Joint, measured_deg: Sequence[float] | None = None) -> dict[str, Any]:
    """The ``breakaway`` command (Eq. 41): predicted angle, and the measured angles' torque and error."""
    e = joint.evaluate()
    t = float(np.asarray(e.torque_Nm))
    cap = float(friction.gravity_torque_capacity(joint.inputs["cg_radius_m"], joint.inputs["moving_mass_kg"]))
    angle = float(np.rad2deg(friction.breakaway_angle(t, joint.inputs["cg_radius_m"], joint.inputs["moving_mass_kg"])))
    out: dict[str, Any] = {
        "joint": joint.name, "config": joint.label, "identity": identity(joint), "torque_Nm": t, "torque_ozin": t / NM_PER_OZIN,
        "gravity_torque_capacity_Nm": cap, "predicted_angle_deg": angle if math.isfinite(angle) else None,
        "breaks_away": bool(t <= cap), "gravity_m_s2": friction.STANDARD_GRAVITY,
        "warnings": implausible_warnings(joint.inputs) + model_warnings(e, joint.inputs["ball_radius_m"]),
    }
    if not out["breaks_away"]:
        out["message"] = (f"the friction torque {t:.4g} N*m exceeds the largest gravity torque r_cg m_j g = "
                          f"{cap:.4g} N*m: the joint never breaks away under gravity alone")
    if measured_deg is not None and len(measured_deg):
        a = np.asarray(measured_deg, dtype=float)
        for v in a:
            why = breakaway_angle_error(float(v))
            if why:
                raise BearingtradeError(f"measured breakaway angle {why}")
        mean = float(a.mean())
        tm = float(friction.breakaway_torque(np.deg2rad(mean), joint.inputs["cg_radius_m"],
                                             joint.inputs["moving_mass_kg"]))
        per = friction.breakaway_torque(np.deg2rad(a), joint.inputs["cg_radius_m"], joint.inputs["moving_mass_kg"])
        out.update({
            "measured_angles_deg": {"n": int(a.size), "mean": mean, "std": float(a.std(ddof=1)) if a.size > 1 else None,
                                    "min": float(a.min()), "max": float(a.max())},
            "measured_torque_Nm": tm, "measured_torque_ozin": tm / NM_PER_OZIN,
            "measured_torque_per_trial_mean_Nm": float(per.mean()),
            "error_pct": 100.0 * (t - tm) / tm,
            "angle_error_deg": (angle - mean) if math.isfinite(angle) else None,
        })
    return out


# ----------------------------------------------------------------------------- CSV rows and the map

def csv_identity(report: dict[str, Any]) -> list[str]:
    """Comment lines that open a CSV: the version, the joint's name, file (with its SHA-256), overrides and
    the data file (the loaders skip ``#`` lines)."""
    ident = report.get("identity") or {}
    lines = [f"bearingtrade {ident['version']}"] if ident.get("version") else []
    lines.append(f"joint: {ident.get('name', report.get('joint'))}")
    if ident.get("file"):
        lines.append(f"file: {ident['file']}" + (f" (sha256 {ident['sha256']})" if ident.get("sha256") else ""))
    else:
        lines.append("file: built-in Table 1")
    if ident.get("overrides"):
        lines.append("overrides: " + "; ".join(ident["overrides"]))
    if report.get("data"):
        lines.append(f"data: {report['data']}")
    return lines


def rows_csv(rows: dict[str, Any]) -> tuple[list[str], list[list]]:
    """Header and rows of a per-row CSV (compare, diagnose, fit): one column per key of ``rows``.

    Booleans become 0/1, integers stay integers, text (the data's label columns) stays text,
    non-finite numbers become blank cells.
    """
    names = list(rows)
    cols = [np.asarray(rows[k]) for k in names]
    out = []
    for i in range(len(cols[0]) if cols else 0):
        row = []
        for c in cols:
            v = c[i]
            if isinstance(v, (np.bool_, bool)):
                row.append(int(v))
            elif isinstance(v, (np.integer, int)):
                row.append(int(v))
            elif isinstance(v, (str, np.str_)):
                row.append(str(v))
            else:
                row.append(float(v))
        out.append(row)
    return names, out
