"""The answer first: the few numbers each command exists for, as ``(label, value with unit)`` lines.

A headline shapes what a report already holds (it computes nothing the report does not, except
Eq. 41's breakaway angle from the torque, through :func:`bearingtrade.mechanics.friction.breakaway_angle`).
Every value carries its unit; a regime limit that changes the model (the spin parameter
``eps >= 0.5``, where the whole contact slips and the conformity term is exactly 0) is a note of
the headline, never only a warning that scrolls away.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..mechanics import friction
from ..mechanics.strip import EPSILON_SATURATION
from ..units import NM_PER_OZIN

__all__ = ["torque_headline", "saturation_note", "fmt_torque", "optimum_words", "EPSILON_SATURATION"]


def _g(x, n: int = 4) -> str:
    if x is None or not math.isfinite(float(x)):
        return "-"
    return f"{float(x):.{n}g}"


def _nm(x) -> str:
    return "0" if x == 0 else f"{float(x):.3e}"


def fmt_torque(t_Nm) -> str:
    """``3.8250e-03 N*m = 0.5417 oz-in`` (5 significant figures in N*m, 4 in oz-in)."""
    if t_Nm is None or not math.isfinite(float(t_Nm)):
        return "-"
    return f"{float(t_Nm):.4e} N*m = {f'{float(t_Nm) / NM_PER_OZIN:#.4g}'.rstrip('.')} oz-in"


def saturation_note(eps_max: float, where: str = "") -> str | None:
    """The headline note for a saturated spin parameter, or None when ``eps_max < 0.5``.

    ``where`` says where it happens ("at 34 of 161 angles, beta >= 38.1 deg"); empty for one joint.
    """
    if eps_max is None or not math.isfinite(eps_max) or eps_max < EPSILON_SATURATION:
        return None
    lead = f"spin parameter eps = {eps_max:.3g} >= {EPSILON_SATURATION:g}" if not where else \
        f"spin parameter eps >= {EPSILON_SATURATION:g} {where}"
    return (f"{lead}: the whole contact slips (M_z = 0.375 mu P b) and the conformity term is exactly 0 there "
            f"(a regime limit of the strip theory, not a small conformity loss)")


def optimum_words(free: bool = False) -> str:
    """What the paper's angle optimum is the optimum of, in those words."""
    return ("beta minimising T/(n_b P r_b) (nondimensional)" if not free
            else "free beta minimising T/(n_b P r_b) (nondimensional)")


def torque_headline(r: dict[str, Any], joint) -> dict[str, Any]:
    """Headline items and notes of the ``torque`` command from its report ``r``."""
    items: list[tuple[str, str]] = [("total friction torque", fmt_torque(r["torque_Nm"]) + "  (Eq. 35)")]
    comps = r["components_Nm"]
    share = r["components_share"]
    items.append(("split", ", ".join(f"{k} {_nm(v)} N*m ({100 * share[k]:.1f} %)" for k, v in comps.items())))
    angle = float(np.rad2deg(friction.breakaway_angle(r["torque_Nm"], joint.inputs["cg_radius_m"],
                                                      joint.inputs["moving_mass_kg"])))
    cap = float(friction.gravity_torque_capacity(joint.inputs["cg_radius_m"], joint.inputs["moving_mass_kg"]))
    items.append(("breakaway angle", f"{angle:.4g} deg (gravity test, Eq. 41)" if math.isfinite(angle) else
                  f"never: T exceeds r_cg m_j g = {cap:.4g} N*m"))
    d = r["design"]
    inner, outer = d.get("inner") or {}, d.get("outer") or {}
    race = "inner" if (inner.get("peak_pressure_Pa") or 0) >= (outer.get("peak_pressure_Pa") or 0) else "outer"
    stress = (f"p0 {_g((d.get('peak_pressure_Pa') or math.nan) / 1e9)} GPa, mean "
              f"{_g((d.get('mean_pressure_Pa') or math.nan) / 1e9)} GPa ({race} race, exact Hertz)")
    check = next((c for c in d.get("checks") or [] if c["name"] == "contact_stress"), None)
    if check is not None and check.get("limit") is not None:
        kind = "mean" if check["basis"].startswith("mean") else "p0"
        allow = f"allowable {_g(check['limit'] / 1e9)} GPa {kind}"
        if d.get("grade"):
            allow += f" ({d['grade']})"
        margin = f"margin {100 * check['margin']:+.1f} %" if check.get("margin") is not None else ""
        stress += f"; {allow}: {margin}, {'pass' if check['passes'] else 'FAIL'}"
    elif d.get("grade_allowables"):
        allow = " / ".join(f"{_g(a['stress_Pa'] / 1e9)} ({a['condition']})" for a in d["grade_allowables"])
        kind = d["grade_allowables"][0]["kind"]
        stress += f"; {d['grade']} allowable {allow} GPa {kind}"
    else:
        stress += "; no allowable (give [material] grade)"
    items.append(("peak contact stress", stress))
    st = d.get("stiffness") or {}
    if int(joint.inputs.get("bearings", 2)) != 2 and st.get("bearing_axial_N_per_um") is not None:
        items.append(("bearing stiffness", f"axial {_g(st['bearing_axial_N_per_um'])} N/um (one bearing; the pair "
                                           f"figures need bearings = 2)"))
    elif st.get("pair_axial_N_per_um") is not None:
        stiff = f"axial {_g(st['pair_axial_N_per_um'])} N/um, radial {_g(st.get('pair_radial_N_per_um'))} N/um"
        if st.get("pair_moment_Nm_per_mrad") is not None:
            stiff += f", moment {_g(st['pair_moment_Nm_per_mrad'])} N*m/mrad"
        items.append(("pair stiffness", stiff))
    elif st.get("bearing_axial_N_per_um") is not None:
        items.append(("bearing stiffness", f"axial {_g(st['bearing_axial_N_per_um'])} N/um (one bearing)"))
    checks = d.get("checks") or []
    if checks:
        failed = [c["name"] for c in checks if not c["passes"]]
        items.append(("[limits]", f"all {len(checks)} checks pass" if not failed else
                      f"{len(failed)} of {len(checks)} checks FAIL: {', '.join(failed)}"))
    sources: dict[str, int] = {}
    for row in r.get("inputs") or []:
        sources[row["source"]] = sources.get(row["source"], 0) + 1
    if sources:
        items.append(("inputs by source", ", ".join(f"{src}: {n}" for src, n in sources.items())))
    notes = []
    eps = max(float(r["epsilon"]), float(r.get("epsilon_outer") or r["epsilon"]))
    note = saturation_note(eps)
    if note:
        notes.append(note)
    return {"items": items, "notes": notes}


def _saturated_where(betas, flags_per_point, what: str = "beta") -> str | None:
    """``at 34 of 161 angles (beta 38.2-45 deg)`` for the points flagged saturated_spin, or None."""
    hit = [float(b) for b, f in zip(betas, flags_per_point) if "saturated_spin" in (f or [])]
    if not hit:
        return None
    span = f"{min(hit):.4g}" if min(hit) == max(hit) else f"{min(hit):.4g}-{max(hit):.4g}"
    return f"at {len(hit)} of {len(flags_per_point)} points ({what} {span} deg)"


def sweep_angle_headline(r: dict[str, Any]) -> dict[str, Any]:
    """Headline items of ``sweep-angle``: per preload, the paper's nondimensional optimum, labelled as such, and
    the dimensional torque and stiffness beside it (at the nominal angle, at that optimum, along the range)."""
    betas = np.asarray(r["contact_angle_deg"], dtype=float)
    nominal = float(r["nominal_contact_angle_deg"])
    free = r["contact_angle"] == "free"
    items: list[tuple[str, str]] = []
    notes: list[str] = []
    on_range = betas[0] <= nominal <= betas[-1]
    for c in r["curves"]:
        m = c["minimum"]
        t = np.asarray(c["torque_Nm"], dtype=float)
        k = np.asarray(c["axial_stiffness_N_per_m"], dtype=float) * 1e-6
        at = f"at {c['axial_preload_N']:.4g} N" + (f" ({c['preload_scale']:g}x)" if len(r["curves"]) > 1 else "")
        edge = "" if m["interior"] else " (range edge)"
        items.append((f"axial preload", f"{c['axial_preload_N']:.4g} N ({c['preload_scale']:g} x the joint's)"))
        items.append(("nondimensional optimum",
                      f"{'free ' if free else ''}beta {m['contact_angle_deg']:.2f} deg{edge} minimises T/(n_b P r_b) "
                      f"= {m['nondimensional_torque']:.4e}; there T = {m['torque_Nm']:.4e} N*m, pair K_a "
                      f"{_g(m['pair_axial_stiffness_N_per_um'])} N/um"))
        finite = np.isfinite(t)
        if on_range:
            tn = float(np.interp(nominal, betas[finite], t[finite]))
            kn = float(np.interp(nominal, betas[np.isfinite(k)], k[np.isfinite(k)]))
            ratio = m["torque_Nm"] / tn if tn > 0 else math.nan
            items.append((f"nominal beta {nominal:g} deg",
                          f"T = {tn:.4e} N*m, pair K_a {_g(kn)} N/um; the nondimensional optimum has "
                          f"{ratio:.3g} x this torque and {_g(m['pair_axial_stiffness_N_per_um'] / kn, 3)} x "
                          f"this stiffness"))
        if finite.sum() >= 2:
            tf = t[finite]
            trend = ("falls monotonically with beta" if np.all(np.diff(tf) < 0) else
                     "rises monotonically with beta" if np.all(np.diff(tf) > 0) else
                     f"is least at beta {betas[finite][int(np.argmin(tf))]:.4g} deg")
            items.append(("dimensional torque", f"{trend} at fixed preload: {tf[0]:.4e} N*m at "
                          f"{betas[finite][0]:.4g} deg, {tf[-1]:.4e} N*m at {betas[finite][-1]:.4g} deg"))
        where = _saturated_where(betas, c.get("flags") or [])
        if where:
            notes.append(saturation_note(1.0, where + (f" {at}" if len(r["curves"]) > 1 else "")))
    return {"items": items, "notes": notes}


def sweep_preload_headline(r: dict[str, Any]) -> dict[str, Any]:
    """Headline items of ``sweep-preload``: the torque at the ends and at the joint's preload, its log-slope,
    the contact stress and stiffness ranges, the saturated-spin regime."""
    f = np.asarray(r["axial_preload_N"], dtype=float)
    t = np.asarray(r["torque_Nm"], dtype=float)
    ok = np.isfinite(t)
    items: list[tuple[str, str]] = []
    if ok.any():
        items.append(("torque", f"{t[ok][0]:.4e} N*m at {f[ok][0]:.4g} N to {t[ok][-1]:.4e} N*m at "
                                f"{f[ok][-1]:.4g} N"))
    nom = float(r["nominal_axial_preload_N"])
    exact = np.isclose(f, nom, rtol=1e-12, atol=0.0) & ok
    if exact.any():          # only a computed point: an interpolated torque would look exact and is not
        items.append((f"at the joint's {nom:.4g} N", fmt_torque(float(t[exact][0]))))
    slope = np.asarray(r["log_slope"], dtype=float)
    if np.isfinite(slope).any():
        lo, hi = np.nanmin(slope), np.nanmax(slope)
        items.append(("d ln T / d ln F", f"{lo:.3g}" + (f" to {hi:.3g}" if hi - lo >= 0.005 else "")
                      + " (T grows about as F^slope)"))
    p0 = np.maximum(np.asarray(r["peak_pressure_inner_Pa"], dtype=float),
                    np.asarray(r["peak_pressure_outer_Pa"], dtype=float)) / 1e9
    k = np.asarray(r["axial_stiffness_N_per_m"], dtype=float) * 1e-6
    if np.isfinite(p0).any():
        items.append(("peak contact stress", f"p0 {np.nanmin(p0):.4g} to {np.nanmax(p0):.4g} GPa (exact Hertz)"))
    if np.isfinite(k).any():
        items.append(("pair stiffness", f"axial {np.nanmin(k):.4g} to {np.nanmax(k):.4g} N/um"))
    if "violates" in r:
        bad = [float(x) for x, v in zip(f, r["violates"]) if v]
        items.append(("[limits]", "every preload passes" if not bad else
                      f"{len(bad)} of {f.size} preloads fail a check ({min(bad):.4g}-{max(bad):.4g} N)"))
    notes = []
    where = _saturated_where(f, r.get("flags") or [], "preload")
    if where:
        notes.append(saturation_note(1.0, where.replace(" deg)", " N)")))
    return {"items": items, "notes": notes}


def optimize_headline(r: dict[str, Any]) -> dict[str, Any]:
    """Headline items of ``optimize-beta``: each optimum named by its objective, with the dimensional torque there
    and at the nominal angle."""
    name = r["objective_name"]
    objective = ("T/(n_b P r_b) at fixed preload (the paper's nondimensional objective)" if name == "nondimensional"
                 else r["objective"])
    items: list[tuple[str, str]] = [("minimised", objective)]
    several = len(r["optima"]) > 1
    for o in r["optima"]:
        lab = f"at {o['nominal_axial_preload_N']:.4g} N" + (f" ({o['preload_scale']:g}x)" if several else "")
        if o["contact_angle_deg"] is None:
            items.append((lab, f"{name} optimum: none, no angle meets every [limits] check"))
            continue
        d = o.get("design") or {}
        p0 = max(d.get("peak_pressure_inner_Pa") or 0.0, d.get("peak_pressure_outer_Pa") or 0.0)
        where = o.get("where", "interior")
        active = ", ".join(o.get("active_constraints") or [])
        text = (f"{name} optimum beta {o['contact_angle_deg']:.2f} deg" + ("" if where == "interior" else f" ({where})")
                + (f", bounded by {active}" if active else "")
                + f": T = {o['torque_Nm']:.4e} N*m"
                + (f" at {o['axial_preload_N']:.4g} N" if name != "nondimensional" else "")
                + (f", p0 {p0 / 1e9:.4g} GPa" if p0 else "")
                + (f", pair K_a {_g(d.get('pair_axial_stiffness_N_per_um'))} N/um" if d else ""))
        if o.get("nominal_torque_Nm") is not None:
            text += (f"; nominal beta {o['nominal_contact_angle_deg']:g} deg: T = {o['nominal_torque_Nm']:.4e} N*m"
                     + (f" at {o['nominal_axial_preload_N']:.4g} N" if name != "nondimensional" else ""))
        items.append((lab, text))
    return {"items": items, "notes": []}


def map_headline(r: dict[str, Any]) -> dict[str, Any]:
    """Headline items of ``map``: the paper's nondimensional optimum at the joint's preload, labelled as such, the
    dimensional torque beside it, the ridge's course, the saturated-spin region."""
    betas = np.asarray(r["contact_angle_deg"], dtype=float)
    loads = np.asarray(r["axial_preload_N"], dtype=float)
    t = np.asarray(r["torque_Nm"], dtype=float)
    ridge = np.asarray(r["optimum_angle_deg"], dtype=float)
    nb, nf = float(r["nominal_contact_angle_deg"]), float(r["nominal_axial_preload_N"])
    items: list[tuple[str, str]] = [("grid", f"beta {betas[0]:.4g}-{betas[-1]:.4g} deg ({betas.size}) x preload "
                                             f"{loads[0]:.4g}-{loads[-1]:.4g} N ({loads.size})")]
    i = int(np.argmin(np.abs(loads - nf)))
    at = f"at {loads[i]:.4g} N" + ("" if np.isclose(loads[i], nf) else f" (nearest the joint's {nf:.4g} N)")
    row = t[i]
    ok = np.isfinite(row)
    if np.isfinite(ridge[i]) and ok.sum() >= 2:
        t_opt = float(np.interp(ridge[i], betas[ok], row[ok]))
        text = f"beta {ridge[i]:.2f} deg minimises T/(n_b P r_b) {at}; T there {t_opt:.4e} N*m"
        if betas[0] <= nb <= betas[-1]:
            text += f", at the nominal {nb:g} deg {float(np.interp(nb, betas[ok], row[ok])):.4e} N*m"
        items.append(("nondimensional optimum", text))
    elif not np.isfinite(ridge[i]):
        items.append(("nondimensional optimum", f"on the range edge {at}: widen --beta"))
    falls = [bool(np.all(np.diff(tr[np.isfinite(tr)]) < 0)) for tr in t]
    items.append(("dimensional torque", "at fixed preload falls monotonically with beta at every preload"
                  if all(falls) else f"at fixed preload falls monotonically with beta at {sum(falls)} of "
                                     f"{len(falls)} preloads"))
    fin = np.isfinite(ridge)
    if fin.sum() >= 2:
        items.append(("ridge (nondim. optimum)", f"{ridge[fin][0]:.2f} deg at {loads[fin][0]:.4g} N to "
                                                 f"{ridge[fin][-1]:.2f} deg at {loads[fin][-1]:.4g} N"))
    best = r.get("least_torque_optimum")
    if best and best.get("contact_angle_deg") is not None:
        items.append(("least torque meeting [limits]",
                      f"{best['torque_Nm']:.4e} N*m at {best['contact_angle_deg']:.2f} deg and "
                      f"{best['axial_preload_N']:.4g} N (active: {', '.join(best['active_constraints']) or 'none'})"))
    elif best:
        items.append(("least torque meeting [limits]", "none: no point of this map meets every check"))
    notes = []
    bit = (r.get("flag_bits") or {}).get("saturated_spin")
    flags = np.asarray(r.get("flags", np.zeros_like(t)), dtype=int)
    if bit:
        sat = (flags & bit) > 0
        if sat.any():
            notes.append(saturation_note(1.0, f"at {int(sat.sum())} of {sat.size} points (hatched on the plot)"))
    return {"items": items, "notes": notes}


def default_preload_range(preload_N: float, points: int = 81) -> str:
    """The ``map`` default preload range, FROM:TO:N, centred (geometrically) on the joint's own preload.

    The paper's 20-440 N spans a factor of 22 around the Table 1 hinge's 110 N; a range centred on a
    linear axis with such a span would reach below zero, so the centre is geometric: F/4 to 4 F. With 81
    points (80 steps) the joint's own preload is a grid point (the 17th).
    """
    return f"{preload_N / 4:.6g}:{preload_N * 4:.6g}:{points}"


def margin_is_flat(tm) -> bool:
    """Is the torque margin the same over the whole travel (to 1e-9 of its size)? Then no angle is 'where it is
    smallest', and none is named."""
    tm = np.asarray(tm, dtype=float)
    return bool(tm.size) and float(np.ptp(tm)) <= 1e-9 * max(1.0, float(np.max(np.abs(tm))))


def margin_where(report: dict[str, Any]) -> str:
    """``at 120 deg (minimum over the travel)``, or ``over the whole travel (flat)``."""
    if margin_is_flat(report["margin"]["margin"]):
        return "over the whole travel (flat: the same at every angle)"
    return f"at {report['angle_at_min_deg']:g} deg (minimum over the travel)"
