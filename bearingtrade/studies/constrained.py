"""Constrained trades: the contact angle (and preload) that minimise an objective subject to ``[limits]``.

A designer never picks the angle on friction alone: the answer must keep the contact stress under the
allowable, the joint stiff enough, and the pair from gapping at launch. Every result here says which
objective it minimises, whether the optimum is interior, on the search bound, or on a limit (the
*active* constraint), and gives the margins of every check there.

Objectives (:data:`OBJECTIVES`)
-------------------------------
``nondimensional`` (the paper's, Fig. 10)
    ``T/(n_b P r_b)`` at the joint's fixed axial preload.
``least-torque``
    the friction torque T [N*m] at the *least preload that meets every minimum of* ``[limits]``
    (stiffness minima, and no gapping under the launch load), over the angle; the stress limit
    bounds it from above. With rigid rings the axial stiffness per unit preload grows steeply with
    the angle (``K_a ~ Z^(2/3) sin^(5/3)(beta) F^(1/3)`` at a fixed angle), so with only an
    axial-stiffness minimum the answer runs to the search bound; a radial or moment minimum
    (which fall with the angle) gives an interior answer.
``torque-at-axial-stiffness``, ``-radial-stiffness``, ``-moment-stiffness``, ``torque-at-peak-pressure``
    T at the preload that holds that quantity equal to a target (default: the joint's own value at
    its angle and preload): "the least friction for the stiffness I have now". At equal moment
    stiffness of a spaced pair the answer is interior (the load lines' spread grows with the angle,
    the normal stiffness's cos^2 falls); at equal axial stiffness it runs to the upper bound, at equal
    radial stiffness or peak pressure to the lower one -- the result says so.

The angle varied is the TOML angle: the operating angle with ``[model] contact_angle = "nominal"``,
the free angle with ``"free"`` (each result gives both). The design checks are exact Hertz
(:mod:`bearingtrade.model.design`) at the configured inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..model import Joint
from ..model import design as design_mod
from . import sweeps

#: objective -> what it minimises, in words (every output quotes it).
OBJECTIVES = {
    "nondimensional": ("nondimensional torque T/(n_b P r_b) with P = F_a/(Z sin beta), at fixed axial preload "
                       "(paper Fig. 10)"),
    "least-torque": ("friction torque T [N*m] at the least axial preload that meets every minimum of [limits] "
                     "(stiffness minima; no gapping under the launch load), subject to the stress limit"),
    "torque-at-axial-stiffness": ("friction torque T [N*m] at the preload that holds the pair's axial stiffness "
                                  "at the target"),
    "torque-at-radial-stiffness": ("friction torque T [N*m] at the preload that holds the pair's radial stiffness "
                                   "at the target"),
    "torque-at-moment-stiffness": ("friction torque T [N*m] at the preload that holds the pair's moment stiffness "
                                   "at the target"),
    "torque-at-peak-pressure": ("friction torque T [N*m] at the preload that holds the peak contact pressure p0 "
                                "at the target"),
}
#: held objective -> (DesignState field, unit, initial log-slope d ln(field)/d ln(F) at a fixed angle).
HELD = {
    "torque-at-axial-stiffness": ("axial_stiffness_N_per_m", "N/m", 1.0 / 3.0),
    "torque-at-radial-stiffness": ("radial_stiffness_N_per_m", "N/m", 1.0 / 3.0),
    "torque-at-moment-stiffness": ("moment_stiffness_Nm_per_rad", "N*m/rad", 1.0 / 3.0),
    "torque-at-peak-pressure": ("peak_pressure_Pa", "Pa", 1.0 / 3.0),
}
#: ``[limits]`` minima as preload requirements: (limits key, check name, DesignState field, unit, log-slope).
REQUIREMENTS = tuple((key, name, what, design_mod.LIMIT_KEYS[key][1], 1.0 / 3.0)
                     for key, name, what in design_mod.STIFFNESS_LIMITS)
#: A margin within this of 0 marks its constraint active at the optimum.
ACTIVE_MARGIN = 1e-6


def _inputs(joint: Joint, beta, preload) -> dict[str, Any]:
    return dict(joint.inputs, contact_angle_deg=beta, axial_preload_N=preload)


def _design(joint: Joint, beta, preload) -> design_mod.DesignState:
    return design_mod.design_state(_inputs(joint, beta, preload), joint.contact_angle, joint.arrangement)


def preload_for(joint: Joint, beta_deg, field_name: str, target: float, slope: float = 1.0 / 3.0,
                max_iterations: int = 60) -> np.ndarray:
    """The axial preload [N] at which a design quantity equals ``target``, at each angle (vectorised).

    A secant iteration in ``ln F``: every quantity here (stiffness, p0, the gapping load) rises with the
    preload, nearly as a power of it (``F^(1/3)`` at a fixed angle), so it converges in a few steps.
    NaN where it does not (the caller marks those angles infeasible). The answer is taken 4e-12
    (relative) above the root so that the requirement it meets shows a margin >= 0, not -1e-16.
    """
    beta = np.atleast_1d(np.asarray(beta_deg, dtype=float))
    f = np.full(beta.shape, float(joint.inputs["axial_preload_N"]))
    prev_f = prev_v = None
    done = np.zeros(beta.shape, dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(max_iterations):
            v = np.asarray(getattr(_design(joint, beta, f), field_name), dtype=float)
            if prev_f is None:
                gamma = np.full(beta.shape, slope)
            else:
                gamma = np.log(v / prev_v) / np.log(f / prev_f)
                gamma = np.where(np.isfinite(gamma) & (gamma > 0.02), gamma, slope)
            step = np.clip(np.log(target / v) / gamma, -20.0, 20.0)
            step = np.where(done, 0.0, step)
            prev_f, prev_v = f, v
            f = f * np.exp(step)
            done = np.abs(step) < 1e-12
            if np.all(done | ~np.isfinite(step)):
                break
    # 4e-12 above the root, so the requirement holds with a margin >= 0 despite round-off (~1e-16)
    return np.where(done, f * (1.0 + 4e-12), np.nan)


def requirements(joint: Joint) -> list[tuple[str, str, float, str, float]]:
    """The ``[limits]`` minima as preload requirements: (check name, DesignState field, target, unit, slope)."""
    lim = joint.limits
    out = []
    if lim is None:
        return out
    for key, name, what, unit, slope in REQUIREMENTS:
        if getattr(lim, key) is not None:
            out.append((name, what, float(getattr(lim, key)), unit, slope))
    if lim.launch_axial_load_N:
        out.append(("launch_gapping", "gapping_load_N", float(lim.launch_axial_load_N), "N", 1.0))
    return out


def held_target(joint: Joint, objective: str) -> tuple[float, str, str]:
    """The default target of a ``torque-at-*`` objective: the joint's own value, moved onto its limit if it breaks one.

    Returns the target, its unit and where it comes from (in words).
    """
    what, unit, _ = HELD[objective]
    d = _design(joint, joint.inputs["contact_angle_deg"], joint.inputs["axial_preload_N"])
    v = getattr(d, what)
    if v is None:
        raise InputError(f"objective {objective} needs [bearing] bearing_spacing_m (the moment stiffness of the pair "
                         f"depends on the distance between the bearings)")
    value, source = float(np.asarray(v)), "the joint's own value at its angle and preload"
    lim = joint.limits
    if lim is not None:
        for key, _, field_name in design_mod.STIFFNESS_LIMITS:
            need = getattr(lim, key)
            if field_name == what and need is not None and value < need:
                value, source = float(need), f"[limits] {key} (the joint's own value is below it)"
        sl = design_mod.stress_limit(lim, joint.grade)
        if what == "peak_pressure_Pa" and sl is not None and value > sl.peak_pressure_Pa:
            value, source = sl.peak_pressure_Pa, f"the stress limit as a peak pressure ({sl.text()})"
    return value, unit, source


@dataclass(frozen=True)
class Curve:
    """An objective over the angle, with the preload it implies and the checks there (arrays over beta)."""

    objective: str
    contact_angle_deg: np.ndarray   #: the varied (TOML) angle: operating if nominal, free if free  [deg]
    axial_preload_N: np.ndarray     #: [N]
    value: np.ndarray               #: the objective (nondimensional [-] or torque [N*m])
    torque_Nm: np.ndarray
    nondimensional_torque: np.ndarray
    operating_contact_angle_deg: np.ndarray
    margins: dict[str, np.ndarray]
    feasible: np.ndarray
    preload_set_by: list[str | None]  #: which requirement sets the preload at each angle
    target: float | None = None
    target_unit: str | None = None
    target_source: str | None = None


def objective_curve(joint: Joint, betas_deg, objective: str = "nondimensional", preload_N: float | None = None,
                    target: float | None = None) -> Curve:
    """The objective, its preload, the torque and every ``[limits]`` margin at each angle.

    ``preload_N`` is the fixed preload of ``nondimensional`` (default the joint's); ``target`` the held
    value of a ``torque-at-*`` objective (default the joint's own). ``least-torque`` needs at least one
    minimum in ``[limits]``.
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective {objective!r}: choose one of {', '.join(OBJECTIVES)}")
    betas = np.atleast_1d(np.asarray(betas_deg, dtype=float))
    set_by: list[str | None] = [None] * betas.size
    unit = source = None
    if objective == "nondimensional":
        f = np.full(betas.shape, float(joint.inputs["axial_preload_N"] if preload_N is None else preload_N))
    elif objective == "least-torque":
        reqs = requirements(joint)
        if not reqs:
            raise InputError("objective least-torque needs a minimum in [limits] (min_axial_stiffness_N_per_m, "
                             "min_radial_stiffness_N_per_m, min_moment_stiffness_Nm_per_rad or launch_axial_load_N): "
                             "without one the least torque is at zero preload")
        loads = np.vstack([preload_for(joint, betas, what, tgt, slope) for _, what, tgt, _, slope in reqs])
        with np.errstate(invalid="ignore"):
            f = np.max(loads, axis=0)  # NaN where any requirement failed to solve
        k = np.argmax(np.where(np.isfinite(loads), loads, -np.inf), axis=0)
        set_by = [reqs[int(i)][0] for i in k]
    else:
        what, unit, slope = HELD[objective]
        if target is None:
            target, unit, source = held_target(joint, objective)
        else:
            source = "given"
        f = preload_for(joint, betas, what, float(target), slope)
        set_by = [objective.removeprefix("torque-at-")] * betas.size
    ok_f = np.isfinite(f)
    fe = np.where(ok_f, f, float(joint.inputs["axial_preload_N"]))
    e = joint.evaluate({"contact_angle_deg": betas, "axial_preload_N": fe})
    cols = design_mod.design_columns(joint, _inputs(joint, betas, fe), betas.shape)
    torque = np.where(ok_f, np.asarray(e.torque_Nm, dtype=float), np.nan)
    nd = np.where(ok_f, np.asarray(e.nondimensional_torque, dtype=float), np.nan)
    value = nd if objective == "nondimensional" else torque
    feasible = cols["feasible"] & ok_f & np.isfinite(value)
    return Curve(objective=objective, contact_angle_deg=betas, axial_preload_N=f, value=value, torque_Nm=torque,
                 nondimensional_torque=nd, operating_contact_angle_deg=cols["operating_contact_angle_deg"],
                 margins=cols["margins"], feasible=feasible, preload_set_by=set_by,
                 target=None if objective in ("nondimensional", "least-torque") else float(target), target_unit=unit,
                 target_source=source)


@dataclass(frozen=True)
class ConstrainedOptimum:
    """The answer of a constrained trade (scalars). ``contact_angle_deg`` is None when nothing is feasible."""

    objective: str
    minimises: str
    contact_angle_deg: float | None        #: the varied (TOML) angle  [deg]
    operating_contact_angle_deg: float | None
    axial_preload_N: float | None
    value: float | None
    torque_Nm: float | None
    nondimensional_torque: float | None
    where: str                             #: "interior", "search bound", "on a limit" or "infeasible"
    active: list[str]                      #: constraints with zero margin at the optimum
    margins: dict[str, float]              #: every check's margin at the optimum  [-]
    preload_set_by: str | None             #: the requirement that sets the preload (least-torque, torque-at-*)
    target: float | None = None
    target_unit: str | None = None
    target_source: str | None = None
    search_deg: tuple[float, float] = (0.5, 89.5)
    unconstrained: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def interior(self) -> bool:
        return self.where == "interior"


def _scalar(joint, objective, preload_N, target, beta) -> tuple[float, bool, Curve]:
    c = objective_curve(joint, [beta], objective, preload_N, target)
    v = float(c.value[0])
    return (v if math.isfinite(v) else math.inf), bool(c.feasible[0]), c


def _boundary(joint, objective, preload_N, target, good: float, bad: float, tol: float = 1e-9) -> float:
    """The feasible end of the boundary between a feasible and an infeasible angle, by bisection [deg]."""
    for _ in range(60):
        if abs(bad - good) <= tol:
            break
        mid = 0.5 * (good + bad)
        if _scalar(joint, objective, preload_N, target, mid)[1]:
            good = mid
        else:
            bad = mid
    return good


def constrained_optimum(joint: Joint, objective: str = "nondimensional", preload_N: float | None = None,
                        target: float | None = None, lo: float = 0.5, hi: float = 89.5, samples: int = 179
                        ) -> ConstrainedOptimum:
    """Minimise ``objective`` over the angle in ``[lo, hi]`` deg subject to every ``[limits]`` check.

    Grid scan, then a golden-section refinement inside the feasible bracket of the grid minimum; where
    that bracket meets an infeasible angle, its edge is found by bisection and the minimum may sit on
    it: the constraint(s) with zero margin there are *active*. Without any feasible angle the result
    says so and names the checks that fail at the angle with the best worst margin.
    """
    c = objective_curve(joint, np.linspace(lo, hi, samples), objective, preload_N, target)
    betas = c.contact_angle_deg
    text = OBJECTIVES[objective]
    notes: list[str] = []
    if not np.any(c.feasible):
        worst = np.full(betas.shape, -np.inf)
        for m in c.margins.values():
            worst = np.where(np.isfinite(worst), np.minimum(worst, m), m)
        j = int(np.nanargmax(np.where(np.isfinite(worst), worst, -np.inf))) if np.any(np.isfinite(worst)) else 0
        failing = [k for k, m in c.margins.items() if not m[j] >= 0]
        if not np.any(np.isfinite(c.axial_preload_N)):
            notes.append("no preload meets the requirement at any angle of the search range")
        return ConstrainedOptimum(
            objective=objective, minimises=text, contact_angle_deg=None, operating_contact_angle_deg=None,
            axial_preload_N=None, value=None, torque_Nm=None, nondimensional_torque=None, where="infeasible",
            active=failing, margins={k: float(m[j]) for k, m in c.margins.items()}, preload_set_by=None,
            target=c.target, target_unit=c.target_unit, target_source=c.target_source, search_deg=(lo, hi),
            notes=notes + [f"no angle in [{lo:g}, {hi:g}] deg meets every limit; closest at {betas[j]:.2f} deg, where "
                           f"{', '.join(failing) or 'the preload solve'} fail(s)"])
    vals = np.where(c.feasible, c.value, np.inf)
    i = int(np.argmin(vals))
    n = betas.size
    left_ok = i > 0 and c.feasible[i - 1]
    right_ok = i < n - 1 and c.feasible[i + 1]
    a = betas[i - 1] if left_ok else (betas[i] if i == 0 else _boundary(joint, objective, preload_N, target,
                                                                         betas[i], betas[i - 1]))
    b = betas[i + 1] if right_ok else (betas[i] if i == n - 1 else _boundary(joint, objective, preload_N, target,
                                                                              betas[i], betas[i + 1]))

    def f(x):
        v, ok, _ = _scalar(joint, objective, preload_N, target, x)
        return v if ok else math.inf
    beta = sweeps._golden_min(f, a, b) if b > a else float(a)
    # the golden section stops 1e-7 deg inside a bracket end that is the true minimum
    ends = [x for x in (a, b) if x != beta]
    for x in ends:
        if f(x) <= f(beta):
            beta = x
    _, _, at = _scalar(joint, objective, preload_N, target, beta)
    margins = {k: float(m[0]) for k, m in at.margins.items()}
    active = [k for k, m in margins.items() if abs(m) <= ACTIVE_MARGIN]
    set_by = at.preload_set_by[0]
    on_limit = (beta == a and not left_ok and i > 0) or (beta == b and not right_ok and i < n - 1)
    if on_limit:
        where = "on a limit"
    elif beta <= lo + 1e-6 or beta >= hi - 1e-6:
        where = "search bound"
        notes.append(f"the minimum is on the search bound ({beta:.2f} deg): no interior optimum in "
                     f"[{lo:g}, {hi:g}] deg")
    else:
        where = "interior"
    unconstrained = None
    if joint.limits is not None and not joint.limits.empty and objective != "least-torque":
        free = joint.replace(limits=None)
        u = constrained_optimum(free, objective, preload_N, c.target if c.target is not None else target, lo, hi,
                                samples)
        unconstrained = {"contact_angle_deg": u.contact_angle_deg, "value": u.value, "torque_Nm": u.torque_Nm,
                         "axial_preload_N": u.axial_preload_N, "where": u.where}
    return ConstrainedOptimum(
        objective=objective, minimises=text, contact_angle_deg=float(beta),
        operating_contact_angle_deg=float(at.operating_contact_angle_deg[0]),
        axial_preload_N=float(at.axial_preload_N[0]), value=float(at.value[0]), torque_Nm=float(at.torque_Nm[0]),
        nondimensional_torque=float(at.nondimensional_torque[0]), where=where, active=active, margins=margins,
        preload_set_by=set_by, target=c.target, target_unit=c.target_unit, target_source=c.target_source,
        search_deg=(lo, hi), unconstrained=unconstrained, notes=notes)


# ----------------------------------------------------------------------------- the map

def _design_columns_chunked(joint: Joint, betas: np.ndarray, loads: np.ndarray, chunk: int) -> dict[str, Any]:
    """:func:`~bearingtrade.model.design.design_columns` on the map, a block of preloads at a time.

    The exact-Hertz design state of a block holds some twenty arrays of its size, so a 4e6-point
    map is done in blocks of about ``chunk`` points (the same numbers: every point is independent).
    """
    shape = (loads.size, betas.size)
    rows = max(1, int(chunk) // max(betas.size, 1))
    out: dict[str, Any] | None = None
    for start in range(0, loads.size, rows):
        part = loads[start:start + rows]
        cols = design_mod.design_columns(joint, _inputs(joint, betas[None, :], part[:, None]), (part.size, betas.size))
        if out is None:
            out = {k: np.empty(shape, dtype=np.asarray(cols[k]).dtype) for k in design_mod.DESIGN_COLUMNS}
            out["margins"] = {name: np.empty(shape) for name in cols["margins"]}
            out["feasible"] = np.empty(shape, dtype=bool)
        sl = slice(start, start + part.size)
        for k in design_mod.DESIGN_COLUMNS:
            out[k][sl] = cols[k]
        for name, m in cols["margins"].items():
            out["margins"][name][sl] = m
        out["feasible"][sl] = cols["feasible"]
    return out


def map_constraints(joint: Joint, betas_deg, preloads_N, nondimensional: np.ndarray,
                    chunk: int = 200_000) -> dict[str, Any]:
    """Design columns, margins and feasibility on the (preload x angle) map, and the constrained ridge.

    Returns arrays shaped (preloads, betas): the :data:`~bearingtrade.model.design.DESIGN_COLUMNS`,
    ``margins`` per check, ``feasible``; and per preload the feasible minimum of ``nondimensional``
    (``constrained_optimum_angle_deg``, NaN where no angle is feasible) with the check that bounds
    it (``active_constraint``: None where the feasible minimum is the free one or on the range edge).
    The design state is computed ``chunk`` points at a time (memory), with the same numbers.
    """
    betas = np.asarray(betas_deg, dtype=float)
    loads = np.asarray(preloads_N, dtype=float)
    cols = _design_columns_chunked(joint, betas, loads, chunk)
    nd = np.where(cols["feasible"], nondimensional, np.inf)
    ridge = np.full(loads.size, np.nan)
    active: list[str | None] = [None] * loads.size
    for r in range(loads.size):
        if not np.any(np.isfinite(nd[r])):
            continue
        i = int(np.argmin(nd[r]))
        ridge[r] = betas[i]
        if 0 < i < betas.size - 1 and np.all(np.isfinite(nd[r, [i - 1, i + 1]])):
            y0, y1, y2 = nd[r, i - 1], nd[r, i], nd[r, i + 1]
            den = y0 - 2 * y1 + y2
            if den > 0:
                ridge[r] = betas[i] + 0.5 * (betas[1] - betas[0]) * (y0 - y2) / den
        else:
            nb = [k for k in (i - 1, i + 1) if 0 <= k < betas.size and not np.isfinite(nd[r, k])]
            if nb and cols["margins"]:
                k = nb[0]
                failing = [name for name, m in cols["margins"].items() if not m[r, k] >= 0]
                active[r] = failing[0] if failing else None
    return {**{k: cols[k] for k in design_mod.DESIGN_COLUMNS}, "margins": cols["margins"],
            "feasible": cols["feasible"], "constrained_optimum_angle_deg": ridge, "active_constraint": active}


@dataclass
class DesignMap:
    """Everything the ``map`` command computes, computed once: the torque map, its design state and the optimum.

    Attributes
    ----------
    torque : dict
        :func:`bearingtrade.studies.sweeps.torque_map` on the grid (torque, nondimensional torque, free
        ridge, flags and warnings), arrays shaped (preloads, angles).
    constraints : dict
        :func:`map_constraints` on the same grid: the exact-Hertz design columns, ``margins`` per
        ``[limits]`` check, ``feasible`` and the feasible ridge.
    least_torque : ConstrainedOptimum or None
        The least-torque optimum over the map's angle range subject to ``[limits]``; None when the joint
        sets no preload requirement (the optimum then is the free ridge, already in ``torque``).
    """

    torque: dict[str, Any]
    constraints: dict[str, Any]
    least_torque: ConstrainedOptimum | None = None


def design_map(joint: Joint, betas_deg, preloads_N) -> DesignMap:
    """The torque over contact angle x preload, its design state and, with ``[limits]``, the constrained optima.

    Parameters
    ----------
    joint : the joint (its preload and angle are replaced by the grid's)
    betas_deg : contact angles [deg], increasing
    preloads_N : axial preloads [N]

    Returns
    -------
    DesignMap
    """
    betas = np.asarray(betas_deg, dtype=float)
    loads = np.asarray(preloads_N, dtype=float)
    m = sweeps.torque_map(joint, betas, loads)
    con = map_constraints(joint, betas, loads, m["nondimensional_torque"])
    best = None
    if con["margins"] and requirements(joint):
        best = constrained_optimum(joint, "least-torque", lo=float(betas[0]), hi=float(betas[-1]))
    return DesignMap(m, con, best)
