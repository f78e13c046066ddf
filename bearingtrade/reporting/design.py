"""JSON-ready design reports: contact outputs, the exact-Hertz design block, limit checks, constrained optima.

Nothing here imports typer or rich. Stiffness is given in SI and in the designer's units (N/um,
N*m/mrad); pressures in Pa (the CLI shows GPa). No NaN reaches a report: a quantity that does not
exist (a moment stiffness without a bearing spacing, a free angle no unloaded angle gives) is None
with a note saying why.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..mechanics import allowables as allow_mod
from ..model import Joint
from ..model import design as design_mod

if TYPE_CHECKING:  # only the annotation of optimum_dict: the torque command need not import the studies
    from ..studies.constrained import ConstrainedOptimum

#: What every design block says about its contact model.
DESIGN_BASIS = ("design checks (stress, approach, stiffness, gapping, contact size) use the exact Hertz contact "
                "(complete elliptic integrals) whatever [model] hertz the friction uses; rigid rings, equal "
                "bearings (Harris & Kotzalas 2007, ch. 7)")
PER_UM = 1e-6    # N/m -> N/um
PER_MRAD = 1e-3  # N*m/rad -> N*m/mrad


def _f(x) -> float | None:
    v = float(np.asarray(x, dtype=float).reshape(-1)[0]) if x is not None else math.nan
    return v if math.isfinite(v) else None


def contact_dict(c) -> dict[str, Any]:
    """One Hertz contact (:class:`bearingtrade.mechanics.contact.HertzContact`, scalar) as a dict."""
    return {"semi_axis_transverse_m": _f(c.semi_axis_transverse_m), "semi_axis_rolling_m": _f(c.semi_axis_rolling_m),
            "ellipticity": _f(c.ellipticity), "peak_pressure_Pa": _f(c.peak_pressure_Pa),
            "mean_pressure_Pa": _f(c.mean_pressure_Pa), "approach_m": _f(c.approach_m),
            "stiffness_N_per_m": _f(c.stiffness_N_per_m), "stiffness_N_per_um": _f(c.stiffness_N_per_m * PER_UM)}


def friction_contacts(joint: Joint, evaluation) -> dict[str, Any]:
    """The contacts of the friction model's own ``[model] hertz`` (p0, mean pressure, approach, stiffness)."""
    inner, outer = design_mod.contacts(evaluation.contact)
    note = {"circular": "the paper's circular-formula semi-axes (Eqs. A3-A4); approach of the equivalent circular "
                        "contact (radius sqrt(a b), R_e = sqrt(R_x R_y))",
            "elliptical": "Hamrock-Brewe curve fits of the elliptic integrals",
            "exact": "exact Hertz (complete elliptic integrals)"}[joint.hertz]
    return {"model": joint.hertz, "note": note, "inner": contact_dict(inner), "outer": contact_dict(outer)}


def check_dicts(checks) -> list[dict[str, Any]]:
    """Scalar :class:`~bearingtrade.model.design.Check` objects as dicts (margin None when unbounded)."""
    out = []
    for c in checks:
        m = _f(c.margin)
        out.append({"name": c.name, "sense": c.sense, "actual": _f(c.actual), "limit": _f(c.limit), "unit": c.unit,
                    "margin": m, "passes": bool(np.all(c.passes)),
                    "margin_rule": "allowable/actual - 1" if c.sense == "max" else "actual/required - 1",
                    "basis": c.basis})
    return out


def grade_allowables(grade: str | None) -> list[dict[str, Any]]:
    """The tabulated allowables of a grade (NASA-STD-5017B Table 3), for reference."""
    if grade is None:
        return []
    out = []
    for cond in allow_mod.CONDITIONS:
        a = allow_mod.contact_stress_allowable(grade, cond)
        out.append({"grade": a.grade, "condition": a.condition, "stress_Pa": a.stress_Pa, "kind": a.kind,
                    "as_peak_pressure_Pa": allow_mod.peak_pressure_limit(a), "source": a.source,
                    "verified": a.verified, "note": a.note})
    return out


def design_block(joint: Joint, inputs=None, evaluation=None) -> dict[str, Any]:
    """The ``design`` block of the torque report: exact contacts, angles, stiffness, gapping, limit checks.

    ``inputs``: the inputs to check (default the joint's, as configured). ``evaluation``: the joint's
    own evaluation when the caller has it (to say whether input effects changed the preload).
    """
    d, checks = design_mod.joint_design(joint, inputs)
    notes = list(d.notes)
    nb = int(np.asarray(joint.inputs["bearings"]).reshape(-1)[0])
    if nb != 2:
        notes.append(f"the pair figures (axial, radial and moment stiffness, gapping, launch loads) are those of one "
                     f"preloaded pair of two bearings, as in Table 1; this joint has {nb} bearing(s), so they do not "
                     f"apply as stated (the per-bearing contact figures do)")
    if inputs is None and any(st.effect.kind == "input" for st in joint.effects):
        f0 = float(np.asarray(joint.inputs["axial_preload_N"]).reshape(-1)[0])
        ev = evaluation if evaluation is not None else joint.evaluate()
        f1 = float(np.asarray(ev.inputs["axial_preload_N"]).reshape(-1)[0])
        if abs(f1 - f0) > 1e-9 * max(abs(f0), 1.0):
            notes.append(f"the input effects change the preload at the joint's conditions ({f0:.4g} -> {f1:.4g} N): "
                         f"the friction uses {f1:.4g} N, the design checks above the configured {f0:.4g} N")
    free_ok = bool(np.all(d.free_angle_exists))
    if joint.contact_angle == "nominal":
        notes.append("the contact angle is read as the operating angle (the paper's reading); the free angle given is "
                     "the unloaded angle that loads to it under the preload (rigid rings)"
                     if free_ok else "no unloaded angle loads to this operating angle under this preload (the preload "
                     "alone turns the contact further): free angle not given")
    else:
        notes.append("the contact angle is read as the free (unloaded) angle; the operating angle is its loaded angle "
                     "under the preload (rigid rings, exact Hertz)")
    moment = d.moment_stiffness_Nm_per_rad
    block: dict[str, Any] = {
        "contact_model": d.contact_model, "basis": DESIGN_BASIS, "contact_angle": joint.contact_angle,
        "operating_contact_angle_deg": _f(d.operating_contact_angle_deg),
        "free_contact_angle_deg": _f(d.free_contact_angle_deg) if free_ok else None,
        "axial_preload_N": _f(d.axial_preload_N), "ball_load_N": _f(d.ball_load_N),
        "inner": contact_dict(d.inner), "outer": contact_dict(d.outer),
        "peak_pressure_Pa": _f(d.peak_pressure_Pa), "mean_pressure_Pa": _f(d.mean_pressure_Pa),
        "contact_size_ratio": _f(d.contact_size_ratio), "normal_approach_m": _f(d.normal_approach_m),
        "axial_displacement_m": _f(d.axial_displacement_m),
        "stiffness": {
            "arrangement": d.arrangement, "bearing_spacing_m": _f(d.bearing_spacing_m),
            "bearing_axial_N_per_m": _f(d.bearing_axial_stiffness_N_per_m),
            "bearing_axial_N_per_um": _f(d.bearing_axial_stiffness_N_per_m * PER_UM),
            "pair_axial_N_per_m": _f(d.axial_stiffness_N_per_m),
            "pair_axial_N_per_um": _f(d.axial_stiffness_N_per_m * PER_UM),
            "pair_radial_N_per_m": _f(d.radial_stiffness_N_per_m),
            "pair_radial_N_per_um": _f(d.radial_stiffness_N_per_m * PER_UM),
            "pair_moment_Nm_per_rad": None if moment is None else _f(moment),
            "pair_moment_Nm_per_mrad": None if moment is None else _f(moment * PER_MRAD)},
        "gapping_load_N": _f(d.gapping_load_N), "gapping_ratio": _f(d.gapping_ratio),
        "grade": joint.grade, "grade_allowables": grade_allowables(joint.grade),
        "checks": check_dicts(checks), "all_pass": (all(bool(np.all(c.passes)) for c in checks) if checks else None),
        "launch": None, "notes": notes,
    }
    lim = joint.limits
    if lim is not None and lim.launch_axial_load_N is not None:
        values = dict(joint.inputs) if inputs is None else dict(inputs)
        lc = design_mod.launch_check(values, lim.launch_axial_load_N, joint.contact_angle)
        block["launch"] = {
            "external_load_N": lc.external_load_N, "axial_load_loaded_N": _f(lc.axial_load_1_N),
            "axial_load_relieved_N": _f(lc.axial_load_2_N), "ball_load_loaded_N": _f(lc.ball_load_1_N),
            "ball_load_relieved_N": _f(lc.ball_load_2_N), "contact_angle_loaded_deg": _f(lc.contact_angle_1_deg),
            "peak_pressure_Pa": _f(lc.peak_pressure_Pa), "mean_pressure_Pa": _f(lc.mean_pressure_Pa),
            "gapping_load_N": _f(lc.gapping_load_N), "gapped": bool(np.all(lc.gapped))}
        if block["launch"]["gapped"]:
            notes.append(f"the launch load {lc.external_load_N:g} N gaps the pair (gapping at "
                         f"{_f(lc.gapping_load_N):.4g} N): one bearing carries it alone")
    return block


# ----------------------------------------------------------------------------- per-point columns of sweeps and maps

def point_columns(joint: Joint, inputs, shape) -> dict[str, Any]:
    """Design columns at the points of a sweep (arrays shaped ``shape``), the margins and the violated checks."""
    cols = design_mod.design_columns(joint, inputs, shape)
    violates = np.empty(shape, dtype=object)
    for idx in np.ndindex(*shape):
        violates[idx] = [name for name, m in cols["margins"].items() if not m[idx] >= 0]
    return {**{k: cols[k] for k in design_mod.DESIGN_COLUMNS}, "margins": cols["margins"],
            "feasible": cols["feasible"], "violates": violates}


def limits_summary(joint: Joint) -> dict[str, Any] | None:
    """The ``[limits]`` of a joint as written, with the stress limit's kind and source (None without limits)."""
    lim = joint.limits
    if lim is None or lim.empty:
        return None
    sl = design_mod.stress_limit(lim, joint.grade)
    return {**lim.as_table(), "grade": joint.grade,
            "stress_limit": None if sl is None else {"stress_Pa": sl.stress_Pa, "kind": sl.kind,
                                                     "as_peak_pressure_Pa": sl.peak_pressure_Pa, "source": sl.source,
                                                     "verified": sl.verified}}


def optimum_dict(o: ConstrainedOptimum) -> dict[str, Any]:
    """A :class:`~bearingtrade.studies.constrained.ConstrainedOptimum` as a dict."""
    return {"objective": o.objective, "minimises": o.minimises, "contact_angle_deg": o.contact_angle_deg,
            "operating_contact_angle_deg": o.operating_contact_angle_deg, "axial_preload_N": o.axial_preload_N,
            "objective_value": o.value, "torque_Nm": o.torque_Nm, "nondimensional_torque": o.nondimensional_torque,
            "where": o.where, "interior": o.interior, "active_constraints": list(o.active), "margins": dict(o.margins),
            "preload_set_by": o.preload_set_by, "target": o.target, "target_unit": o.target_unit,
            "target_source": o.target_source, "search_deg": list(o.search_deg), "unconstrained": o.unconstrained,
            "notes": list(o.notes)}
