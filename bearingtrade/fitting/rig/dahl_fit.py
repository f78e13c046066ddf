"""The free Dahl fit of a rig trace: the rest slope (and steady torque, offset, ripple) with standard errors.

References
----------
Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12) (1976) 1675-1682.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ...errors import FitError
from ...mechanics.dahl import dahl_strokes, dahl_torque, stroke_geometry
from .kinematics import Kinematics, _steady_medians, _stroke_travel
from .loops import loop_statistics


@dataclass
class DahlFit:
    """The fitted rest slope (and steady torque, offset, ripple), with standard errors.

    ``params`` and ``stderr`` map names to values (SI units in the names);
    ``predicted_Nm`` covers every sample, ``used`` marks the samples in the fit (from the
    first reversal on).
    """

    params: dict[str, float]
    stderr: dict[str, float | None]
    predicted_Nm: np.ndarray
    used: np.ndarray
    rmse_Nm: float
    success: bool
    message: str
    ripple_order: int | None = None
    evaluations: int = 0
    resolution: dict[str, Any] | None = None
    weighting: str = ""

    @property
    def rest_slope_Nm_per_rad(self) -> float:
        return self.params["rest_slope_Nm_per_rad"]


#: A rest slope counts as resolved only when fixing it at "infinite" (a Coulomb jump at each reversal) worsens
#: the weighted fit by at least this chi-square (2 standard errors of one parameter).
RESOLVED_DELTA_CHI2 = 4.0


def angle_resolution_deg(kin: Kinematics) -> tuple[float, str]:
    """The smallest angle these data resolve near a reversal [deg], and what sets it.

    The largest of the angle noise, the encoder step and the reversal dead band (the threshold below which
    a turn of the angle is not taken as a reversal): a pre-rolling angle below it is not seen.
    """
    parts = {"the angle noise": kin.noise_deg, "the encoder step": kin.encoder_step_deg,
             "the reversal dead band": kin.threshold_deg}
    name = max(parts, key=lambda k: parts[k] or 0.0)
    return float(parts[name] or 0.0), name


def rest_slope_resolution(kin: Kinematics, steady_Nm: float, sigma: float,
                          delta_chi2: float | None = None) -> dict[str, Any]:
    """Is the rest slope resolved by these data? Effect size against resolution, and a profile of the fit.

    The rest slope shows only through the pre-rolling angle ``T_ss / sigma``: when that is below the angle
    resolution (:func:`angle_resolution_deg`), or when fixing ``sigma`` at infinity worsens the weighted fit
    by less than :data:`RESOLVED_DELTA_CHI2` (``delta_chi2``), the data say only ``sigma >= T_ss / resolution``.

    Parameters
    ----------
    kin : Kinematics
    steady_Nm : float
        Running torque ``T_ss`` [N*m].
    sigma : float
        Fitted rest slope [N*m/rad].
    delta_chi2 : float, optional
        Weighted chi-square increase when sigma is fixed at infinity [-].

    Returns
    -------
    dict
        ``resolved``, ``prerolling_angle_deg``, ``resolution_deg``, ``resolution_source``,
        ``lower_bound_Nm_per_rad`` (when not resolved), ``delta_chi2``, ``text``.
    """
    res_deg, source = angle_resolution_deg(kin)
    phi0 = math.degrees(abs(steady_Nm) / sigma) if sigma > 0 else math.inf
    small = phi0 < res_deg
    flat = delta_chi2 is not None and delta_chi2 < RESOLVED_DELTA_CHI2
    out: dict[str, Any] = {"resolved": not (small or flat), "prerolling_angle_deg": phi0, "resolution_deg": res_deg,
                           "resolution_source": source, "delta_chi2": delta_chi2, "lower_bound_Nm_per_rad": None}
    if out["resolved"]:
        out["text"] = (f"resolved: pre-rolling angle T_ss/sigma = {phi0:.3g} deg, above {source} ({res_deg:.3g} deg)"
                       + (f"; an infinite rest slope fits worse by chi^2 {delta_chi2:.3g}" if delta_chi2 is not None
                          else ""))
        return out
    bound = abs(steady_Nm) / math.radians(res_deg) if res_deg > 0 else sigma
    bound = min(bound, sigma) if small else bound
    out["lower_bound_Nm_per_rad"] = float(bound)
    why = (f"the pre-rolling angle T_ss/sigma = {phi0:.3g} deg is below {source} ({res_deg:.3g} deg)" if small else
           f"an infinite rest slope (a Coulomb jump at each reversal) fits as well (chi^2 worse by only "
           f"{delta_chi2:.3g})")
    out["text"] = f"sigma >= {bound:.3g} N*m/rad: not resolved by these data ({why})"
    return out


def _initial_guess(kin: Kinematics, y: np.ndarray, use: np.ndarray) -> tuple[float, float, float]:
    travel = _stroke_travel(kin)
    steady = _steady_medians(kin, y, travel, 0.5)
    d = kin.stroke_direction
    pos, neg = steady[(d > 0) & np.isfinite(steady)], steady[(d < 0) & np.isfinite(steady)]
    if pos.size and neg.size:
        t0 = 0.5 * (np.median(pos) - np.median(neg))
        off = 0.5 * (np.median(pos) + np.median(neg))
    else:
        t0, off = float(np.nanmedian(np.abs(steady))), 0.0
    t0 = t0 if t0 > 0 else float(np.median(np.abs(y))) or 1e-6
    # rest slope from the rotation at which the torque crosses its mid level after a reversal:
    # from -T_ss the Dahl curve crosses zero at phi = (T_ss / sigma) ln 2
    crossed = use & (kin.direction * (y - off) > 0) & (kin.stroke > 0)
    g, first = np.unique(kin.stroke[crossed], return_index=True)
    phi = kin.rotation_deg[np.flatnonzero(crossed)[first]] if g.size else np.zeros(0)
    phi = phi[phi > 0]
    phi0 = np.deg2rad(np.median(phi)) if phi.size else np.deg2rad(max(kin.threshold_deg, 1e-6))
    return t0, t0 * math.log(2) / phi0, off


def fit_dahl(kin: Kinematics, torque_Nm: np.ndarray, *,
             steady_torque_Nm: float | np.ndarray | Callable[[Kinematics], np.ndarray] | None = None,
             offset: bool = True, ripple_order: int | None = None, ripple_follows_direction: bool = True) -> DahlFit:
    """Fit Dahl's rest slope to a trace, with the steady torque given (model) or free.

    The model torque is the stateful Dahl model driven along the trace's clean angle
    (state carried across reversals), plus an optional constant offset (a bias torque)
    and an optional ripple of order n in the joint angle, ``a sin(n theta) + b cos(n theta)``
    (added to the steady torque, so following the direction, by default; or added to the
    torque). Samples before the first reversal are not fitted: the state at the start of
    the record is unknown. ``scipy.optimize.least_squares`` (trust region), on
    ``log sigma`` so the slope stays positive; standard errors from the Jacobian.

    Parameters
    ----------
    kin : Kinematics
    torque_Nm : ndarray
        Signed measured torque [N*m].
    steady_torque_Nm : float, ndarray, callable or None
        ``T_ss`` [N*m]: a value, one per sample, or ``f(kin) -> array`` (e.g. the model's
        running torque at each sample's conditions); None fits one constant.
    offset : bool
        Fit a constant bias torque [N*m].
    ripple_order : int, optional
        Fit a ripple of this order (periods per revolution of the joint angle).
    ripple_follows_direction : bool
        The ripple modulates the friction (True) or adds a torque of fixed sign (False).

    Returns
    -------
    DahlFit

    Raises
    ------
    FitError
        no reversal, or a given steady torque that is not positive.

    References
    ----------
    Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12)
    (1976) 1675-1682.
    """
    from scipy.optimize import least_squares

    y = np.asarray(torque_Nm, dtype=float)
    if not kin.reversals.size:
        raise FitError("the trace has no reversal: the rest slope needs at least one (the Dahl state at the start "
                       "of the record is unknown)")
    use = np.arange(kin.n) >= kin.reversals[0]
    given = None
    if steady_torque_Nm is not None:
        given = steady_torque_Nm(kin) if callable(steady_torque_Nm) else steady_torque_Nm
        given = np.broadcast_to(np.asarray(given, dtype=float), (kin.n,))
        if not np.all(np.isfinite(given)) or np.any(given <= 0):
            raise FitError("the given steady torque must be finite and > 0 at every sample")
    t0, s0, off0 = _initial_guess(kin, y, use)
    theta = np.deg2rad(kin.path_deg if kin.path_deg is not None else kin.clean_angle_deg)
    names, x0, scale = ["log_rest_slope"], [math.log(s0)], [1.0]
    if given is None:
        names += ["steady_torque_Nm"]
        x0 += [t0]
        scale += [t0]
    if offset:
        names += ["offset_Nm"]
        x0 += [off0]
        scale += [t0]
    if ripple_order:
        names += ["ripple_sin_Nm", "ripple_cos_Nm"]
        x0 += [0.0, 0.0]
        scale += [0.05 * t0, 0.05 * t0]
        ang = np.deg2rad(kin.smooth_angle_deg) * ripple_order
        rs, rc = np.sin(ang), np.cos(ang)
    level = float(np.mean(given)) if given is not None else t0
    geometry = stroke_geometry(theta, kin.stroke_start)

    def model(x):
        p = dict(zip(names, x))
        sigma = math.exp(p["log_rest_slope"])
        steady = given if given is not None else p["steady_torque_Nm"]
        extra = 0.0
        if ripple_order:
            wave = p["ripple_sin_Nm"] * rs + p["ripple_cos_Nm"] * rc
            if ripple_follows_direction:
                steady = np.maximum(steady + wave, 1e-6 * level)
            else:
                extra = wave
        if np.ndim(steady) == 0:
            out = dahl_strokes(theta, kin.stroke_start, float(steady), sigma, geometry=geometry)
        else:
            out = dahl_torque(theta, steady, sigma)
        return out + extra + p.get("offset_Nm", 0.0)

    lower = [-np.inf] + [1e-12 if nm == "steady_torque_Nm" else -np.inf for nm in names[1:]]
    bounds = (np.array(lower), np.full(len(names), np.inf))
    with np.errstate(all="ignore"):
        sol = least_squares(lambda x: (y - model(x))[use], np.array(x0), x_scale=np.array(scale),
                            bounds=bounds, method="trf")
    # Effective variance (Orear, Am. J. Phys. 50 (1982) 912), as the binned error model does: a sample's
    # angle error e moves the torque by dT/dtheta e, and near a reversal dT/dtheta = sigma (1 - d T/T_ss)
    # is large, so each sample is weighted by sqrt(s_T^2 + (dT/dtheta s_theta)^2) and the fit is repeated.
    s_theta = math.radians(math.hypot(kin.noise_deg, kin.encoder_step_deg / math.sqrt(12.0)))
    weighting = "unweighted (no angle noise or encoder step measured)"
    w = np.ones(kin.n)
    if s_theta > 0:
        p1 = dict(zip(names, sol.x))
        sigma1 = math.exp(p1["log_rest_slope"])
        t_ss = given if given is not None else p1["steady_torque_Nm"]
        friction = model(sol.x) - p1.get("offset_Nm", 0.0)
        slope = sigma1 * np.abs(1.0 - kin.direction * friction / np.maximum(t_ss, 1e-300))
        stroke_noise = loop_statistics(kin, y).strokes["noise_Nm"]
        finite = stroke_noise[np.isfinite(stroke_noise) & (stroke_noise > 0)]
        s_t = float(np.median(finite)) if finite.size else float(np.std((y - model(sol.x))[use]))
        if s_t > 0:
            sd = np.sqrt(s_t ** 2 + (slope * s_theta) ** 2)
            w = s_t / sd
            with np.errstate(all="ignore"):
                sol = least_squares(lambda x: ((y - model(x)) * w)[use], sol.x, x_scale=np.array(scale),
                                    bounds=bounds, method="trf")
            weighting = (f"each sample weighted by its torque noise ({s_t:.3g} N*m) and the torque error its angle "
                         f"uncertainty ({math.degrees(s_theta):.3g} deg) causes through the model's slope")
    pred = model(sol.x)
    resid = ((y - pred) * w)[use]
    dof = max(int(use.sum()) - len(names), 1)
    s2 = float(resid @ resid) / dof
    se = np.full(len(names), np.nan)
    try:
        J = np.asarray(sol.jac, dtype=float)
        cov = np.linalg.pinv(J.T @ J) * s2
        var = np.diag(cov)
        se = np.sqrt(np.where(var > 0, var, np.nan))  # a zero variance is an undetermined parameter, not SE 0
    except np.linalg.LinAlgError:
        pass
    # the profile in sigma: the fit with sigma fixed at "infinity" (pre-rolling over 1e-3 of the resolution)
    p_fit = dict(zip(names, sol.x))
    t_level = float(np.mean(given)) if given is not None else p_fit.get("steady_torque_Nm", t0)
    res_deg = angle_resolution_deg(kin)[0]
    delta = None
    if res_deg > 0 and s2 > 0:
        big = math.log(abs(t_level) / math.radians(1e-3 * res_deg))
        rest = np.array(sol.x[1:])
        if rest.size:
            with np.errstate(all="ignore"):
                sub = least_squares(lambda x: ((y - model(np.concatenate([[big], x]))) * w)[use], rest,
                                    x_scale=np.array(scale[1:]), bounds=(bounds[0][1:], bounds[1][1:]), method="trf")
            rss_big = float(np.sum(sub.fun ** 2))
        else:
            rss_big = float(np.sum((((y - model(np.array([big]))) * w)[use]) ** 2))
        delta = (rss_big - float(resid @ resid)) / s2
    resolution = rest_slope_resolution(kin, t_level, math.exp(p_fit["log_rest_slope"]), delta)
    if not resolution["resolved"]:
        se[0] = np.nan  # a bound, not a value +/- SE
    params: dict[str, float] = {}
    errs: dict[str, float | None] = {}
    for nm, v, e in zip(names, sol.x, se):
        if nm == "log_rest_slope":
            params["rest_slope_Nm_per_rad"] = math.exp(v)
            errs["rest_slope_Nm_per_rad"] = math.exp(v) * float(e) if np.isfinite(e) else None
        else:
            params[nm] = float(v)
            errs[nm] = float(e) if np.isfinite(e) else None
    if ripple_order:
        a, b = params["ripple_sin_Nm"], params["ripple_cos_Nm"]
        params["ripple_amplitude_Nm"] = math.hypot(a, b)
        params["ripple_phase_deg"] = math.degrees(math.atan2(b, a))
    rmse = float(np.sqrt(np.mean(((y - pred)[use]) ** 2)))
    return DahlFit(params=params, stderr=errs, predicted_Nm=pred, used=use, rmse_Nm=rmse,
                   success=bool(sol.success), message=str(sol.message), ripple_order=ripple_order,
                   evaluations=int(sol.nfev), resolution=resolution, weighting=weighting)
