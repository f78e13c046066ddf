"""Hertz point contact of a ball on a race: exact, Hamrock-Brewe, and the paper's circular model.

SI units throughout: N, m, Pa. Every function broadcasts over its inputs.

Conventions (Hamrock's, used by the bearing literature):

* ``x`` is the rolling direction and ``y`` runs across the groove. The curvature sums are
  ``1/R_x = 1/r_b + 1/R_race`` (convex race; ``-`` for the concave outer race) and
  ``1/R_y = 1/r_b - 1/r_g`` (conforming groove), ``1/R = 1/R_x + 1/R_y``.
* ``b`` is the semi-axis across the groove (the paper's b, the major axis in a conforming
  groove where ``R_y > R_x``) and ``a`` the semi-axis along the rolling direction (minor).
  The ellipticity is ``k = b/a`` (Hamrock's ``k = D_y/D_x``).
* ``E' = 2 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b)`` is Hamrock's effective modulus; for one
  steel it is ``E/(1 - nu^2)``. Johnson's contact modulus is ``E* = E'/2``.

The exact solution (Hertz 1882; Johnson, *Contact Mechanics*, 1985, Sec. 3.4 and 4.2; in
Hamrock's notation Hamrock & Anderson, *Rolling-Element Bearings*, NASA RP-1105, 1983) is::

    R_y/R_x = (k^2 E(m) - K(m)) / (K(m) - E(m)),   m = 1 - 1/k^2
    b = (6 k^2 E(m) P R / (pi E'))^(1/3),   a = b / k
    delta = K(m) (9/(2 E(m) R) (P/(pi k E'))^2)^(1/3),   P = K_n delta^(3/2)

with ``K(m)``, ``E(m)`` the complete elliptic integrals of the first and second kind in the
*parameter* convention of ``scipy.special.ellipk``/``ellipe`` (``m`` is the squared
eccentricity of the contact ellipse, not the modulus).

The ellipticity depends on the geometry only, not on the load, so it is solved once per
geometry (:func:`exact_constants`) and every load on that geometry costs a cube root
(:func:`contact_from_constants`). A (preload x angle) grid therefore costs one solve per angle.
"""

from __future__ import annotations

import functools

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._checks import checked
from .elliptic import ellipk_ellipe

HERTZ_MODELS = ("exact", "hamrock-brewe", "circular")

#: Below this parameter m the elliptic-integral differences K - E are taken from their power
#: series: at m = 0 both K - E and k^2 E - K vanish like pi m / 4 and the ratio loses digits.
_SERIES_BELOW_M = 0.05
_SERIES_TERMS = 22


def _series_coefficients() -> tuple[np.ndarray, np.ndarray]:
    """Power-series coefficients of ``(K - E)/m`` and ``(E/(1-m) - K)/m`` in m, over pi/2.

    ``K = pi/2 sum c_n m^n``, ``E = pi/2 sum c_n m^n/(1 - 2n)``, ``c_n = (C(2n, n)/4^n)^2``
    (Abramowitz & Stegun 17.3.11, 17.3.12).
    """
    c = [(math.comb(2 * n, n) / 4.0**n) ** 2 for n in range(_SERIES_TERMS + 1)]
    diff = [c[n] * 2.0 * n / (2.0 * n - 1.0) for n in range(1, _SERIES_TERMS + 1)]
    e_minus_pk = [c[n] / (1.0 - 2.0 * n) - c[n] + c[n - 1] for n in range(1, _SERIES_TERMS + 1)]
    over_p = np.cumsum(e_minus_pk)  # multiply by 1/(1 - m) = sum m^j
    return np.array(diff[::-1]), np.array(over_p[::-1])  # highest power first, for np.polyval


_D_SERIES, _N_SERIES = _series_coefficients()
_D_SERIES_PRIME = np.polyder(_D_SERIES)
_N_SERIES_PRIME = np.polyder(_N_SERIES)


@dataclass(frozen=True)
class PointContactConstants:
    """Load-independent constants of one contact geometry (arrays broadcast together).

    ``b = transverse_per_cbrt_load * P^(1/3)``, ``a = rolling_per_cbrt_load * P^(1/3)``,
    ``P = load_deflection_constant * delta^(3/2)``.
    """

    ellipticity: np.ndarray              #: k = b/a  [-]
    transverse_per_cbrt_load: np.ndarray  #: b / P^(1/3)  [m/N^(1/3)]
    rolling_per_cbrt_load: np.ndarray     #: a / P^(1/3)  [m/N^(1/3)]
    load_deflection_constant: np.ndarray  #: K_n in P = K_n delta^1.5  [N/m^1.5]
    model: str = "exact"


@dataclass(frozen=True)
class HertzContact:
    """One Hertz point contact under its load (arrays broadcast over the inputs). SI units."""

    semi_axis_transverse_m: np.ndarray  #: b, across the groove (the paper's b; major when R_y > R_x)  [m]
    semi_axis_rolling_m: np.ndarray     #: a, along the rolling direction  [m]
    ellipticity: np.ndarray             #: k = b/a  [-]
    peak_pressure_Pa: np.ndarray        #: p0 = 3P/(2 pi a b)  [Pa]
    mean_pressure_Pa: np.ndarray        #: P/(pi a b) = 2 p0 / 3  [Pa]
    approach_m: np.ndarray              #: mutual approach of distant points, delta  [m]
    stiffness_N_per_m: np.ndarray       #: dP/d delta = 1.5 P/delta  [N/m]
    load_deflection_constant: np.ndarray  #: K_n in P = K_n delta^1.5  [N/m^1.5]
    model: str = "exact"


def effective_modulus(youngs_modulus: ArrayLike, poisson_ratio: ArrayLike,
                      youngs_modulus_b: ArrayLike | None = None,
                      poisson_ratio_b: ArrayLike | None = None) -> np.ndarray:
    """Hamrock's effective modulus ``E' = 2 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b)``  [Pa].

    Parameters
    ----------
    youngs_modulus : array_like
        Young's modulus of the ball, E_a  [Pa]. Must be > 0.
    poisson_ratio : array_like
        Poisson's ratio of the ball, nu_a  [-]. Must lie in (-1, 0.5].
    youngs_modulus_b, poisson_ratio_b : array_like, optional
        The same for the race  [Pa], [-]; default: the ball's (one steel, ``E' = E/(1 - nu^2)``).

    Returns
    -------
    numpy.ndarray
        E'  [Pa]; NaN where an array element is out of its domain (a scalar raises ValueError).

    Notes
    -----
    Hamrock & Anderson, NASA RP-1105 (1983). Johnson's contact modulus ``E*``
    (*Contact Mechanics*, 1985, Sec. 4.2) is ``E'/2``. The paper's elastic constant ``k = (1 - nu^2)/(pi E)`` is
    ``2/(pi E')`` for one steel.
    """
    ea = checked("youngs_modulus", youngs_modulus, "Pa")
    nua = checked("poisson_ratio", poisson_ratio, "-", minimum=-1.0, maximum=0.5, max_inclusive=True)
    eb = ea if youngs_modulus_b is None else checked("youngs_modulus_b", youngs_modulus_b, "Pa")
    nub = nua if poisson_ratio_b is None else checked("poisson_ratio_b", poisson_ratio_b, "-", minimum=-1.0,
                                                      maximum=0.5, max_inclusive=True)
    return 2.0 / ((1.0 - nua**2) / ea + (1.0 - nub**2) / eb)


def _alpha_and_slope(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Curvature ratio ``alpha(m) = (k^2 E - K)/(K - E)``, ``d alpha/dm``, K and E at ``p = 1/k^2``.

    ``m = 1 - p``. Closed-form derivatives (Abramowitz & Stegun 17.3.10 in the parameter
    convention): ``dK/dm = (E - (1-m) K)/(2 m (1-m))``, ``dE/dm = (E - K)/(2 m)``. Below
    m = 0.05 the differences come from their power series, which has no cancellation.
    """
    m = 1.0 - p
    kk, ee = ellipk_ellipe(p)  # K(m), E(m); accurate as m -> 1 (taken from p = 1 - m)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = kk - ee                     # K - E
        n = ee / p - kk                 # k^2 E - K
        dd = (n + d) / (2.0 * m)
        dn = ee / p**2 - d / (2.0 * m * p) - n / (2.0 * m)
        alpha = n / d
        slope = (dn * d - n * dd) / d**2
    small = m < _SERIES_BELOW_M
    if np.any(small):
        ms = np.where(small, m, 0.0)
        ds, ns = np.polyval(_D_SERIES, ms), np.polyval(_N_SERIES, ms)
        dds, dns = np.polyval(_D_SERIES_PRIME, ms), np.polyval(_N_SERIES_PRIME, ms)
        alpha = np.where(small, ns / ds, alpha)
        slope = np.where(small, (dns * ds - ns * dds) / ds**2, slope)
    return alpha, slope, kk, ee


def ellipticity(curvature_rolling: ArrayLike, curvature_transverse: ArrayLike,
                tolerance: float = 1e-12, max_iterations: int = 30) -> np.ndarray:
    """Exact Hertz ellipticity ``k = b/a`` of a point contact  [-], solved vectorised.

    Parameters
    ----------
    curvature_rolling : array_like
        Curvature sum in the rolling direction, ``1/R_x``  [1/m]. Must be > 0.
    curvature_transverse : array_like
        Curvature sum across the groove, ``1/R_y``  [1/m]. Must be > 0 (a groove larger than
        the ball).
    tolerance : float
        Accepted size of the last Newton step in ``ln k``  [-]; larger final steps give NaN
        (at least 1e-10 is accepted).
    max_iterations : int
        Newton steps at most (3-5 are enough from the start below) [-].

    Returns
    -------
    numpy.ndarray
        k on the broadcast shape of the two curvatures; > 1 when ``R_y > R_x``; NaN where an
        array element is out of domain (a scalar raises ValueError) or, never seen, where the
        solve has not converged (last step in ``ln k`` above ``tolerance``).

    Notes
    -----
    Solves ``alpha = R_y/R_x = (k^2 E(m) - K(m))/(K(m) - E(m))``, ``m = 1 - 1/k^2`` (Johnson,
    *Contact Mechanics*, 1985, Sec. 3.4; Hamrock & Anderson, NASA RP-1105, 1983). For
    ``alpha < 1`` the major axis lies along the rolling direction; the solve uses
    ``max(alpha, 1/alpha)`` and returns ``k < 1``. Newton in ``u = ln k`` on
    ``ln alpha(u) - ln alpha``, from Brewe & Hamrock's fit ``k0 = 1.0339 alpha^0.636``
    (J. Lubr. Technol. 99 (1977) 485-487), with the derivative from the closed forms of
    ``dK/dm`` and ``dE/dm``; ``ln alpha(ln k)`` is nearly linear, so it converges in 3-5 steps.
    """
    cx = checked("curvature_rolling", curvature_rolling, "1/m")
    cy = checked("curvature_transverse", curvature_transverse, "1/m")
    return _solve_ellipticity(cx, cy, tolerance, max_iterations)[0]


def _solve_ellipticity(cx: np.ndarray, cy: np.ndarray, tolerance: float = 1e-12, max_iterations: int = 30,
                       start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """k, and K(m), E(m) of the major-axis ellipticity max(k, 1/k) from the last Newton evaluation.

    ``start``: a nearby k (e.g. the last solve's, when the curvatures moved a little) to start the
    Newton steps from instead of Brewe & Hamrock's fit; the answer is the same to round-off. A pair of
    scalar curvatures solved before returns (copies of) the kept answer, the same numbers.
    """
    if start is None and np.ndim(cx) == 0 and np.ndim(cy) == 0:
        hit = _scalar_solve(float(cx), float(cy), float(tolerance), int(max_iterations))
        return tuple(a.copy() for a in hit)  # copies: a caller may change its arrays in place
    return _solve_ellipticity_newton(cx, cy, tolerance, max_iterations, start)


@functools.lru_cache(maxsize=256)
def _scalar_solve(cx: float, cy: float, tolerance: float, max_iterations: int):
    """One scalar solve, kept: one joint asks for the same two contacts (inner, outer) several times per
    command (the friction model, the design checks, the stiffness), each a Newton solve of ~0.5 ms."""
    return tuple(np.asarray(a) for a in _solve_ellipticity_newton(np.asarray(cx), np.asarray(cy), tolerance,
                                                                   max_iterations, None))


def _solve_ellipticity_newton(cx: np.ndarray, cy: np.ndarray, tolerance: float, max_iterations: int,
                              start: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = cx / cy
    flip = alpha < 1.0
    target = np.log(np.where(flip, 1.0 / alpha, alpha))  # >= 0
    u = np.log(1.0339) + 0.636 * target
    if start is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            guess = np.abs(np.log(np.asarray(start, dtype=float)))
        u = np.where(np.isfinite(guess), np.broadcast_to(guess, np.shape(u)) if np.ndim(u) else guess, u)
    last = False
    for _ in range(max_iterations):
        p = np.exp(-2.0 * u)
        a, slope, kk, ee = _alpha_and_slope(p)
        step = (np.log(a) - target) / (slope * 2.0 * p / a)  # d ln(alpha)/d ln(k) = 2 p alpha'/alpha
        u_new = np.maximum(u - step, 0.0)
        size = np.abs(u_new - u)
        u = u_new
        if last:
            break
        # quadratic convergence: once every step is below 1e-7 one more step reaches round-off
        last = not np.any(size > 1e-7)
    with np.errstate(invalid="ignore"):
        u = np.where(size <= max(tolerance, 1e-10), u, np.nan)
    k = np.exp(u)
    # K, E were evaluated before the last step, which is at round-off (~1e-14 in ln k)
    return np.where(flip, 1.0 / k, k), kk, ee


def exact_constants(effective_modulus: ArrayLike, curvature_rolling: ArrayLike,
                    curvature_transverse: ArrayLike, start: ArrayLike | None = None) -> PointContactConstants:
    """Load-independent constants of the exact Hertz contact (:class:`PointContactConstants`).

    Parameters
    ----------
    effective_modulus : array_like
        E' (:func:`effective_modulus`)  [Pa]. Must be > 0.
    curvature_rolling : array_like
        ``1/R_x``  [1/m]. Must be > 0.
    curvature_transverse : array_like
        ``1/R_y``  [1/m]. Must be > 0.
    start : array_like, optional
        A nearby ellipticity k [-] to start the solve from (the same answer, in fewer steps).

    Returns
    -------
    PointContactConstants
        On the broadcast shape of the inputs; the ellipticity solve runs on the shape of the
        two curvatures only.

    Notes
    -----
    ``b^3 = 6 k^2 E P R/(pi E')``, ``a = b/k``,
    ``K_n = pi k E' sqrt(2 E R / 9) / K^(3/2)`` (from ``delta = K (9/(2 E R) (P/(pi k E'))^2)^(1/3)``;
    Hamrock & Anderson, NASA RP-1105, 1983). With ``k < 1`` (``R_y < R_x``) the same
    formulas hold with the roles of the axes exchanged.
    """
    ep = checked("effective_modulus", effective_modulus, "Pa")
    cx = checked("curvature_rolling", curvature_rolling, "1/m")
    cy = checked("curvature_transverse", curvature_transverse, "1/m")
    k, kk, ee = _solve_ellipticity(cx, cy, start=start)
    kmaj = np.maximum(k, 1.0 / k)
    r = 1.0 / (cx + cy)
    major = np.cbrt(6.0 * kmaj**2 * ee * r / (np.pi * ep))
    minor = major / kmaj
    kn = np.pi * kmaj * ep * np.sqrt(2.0 * ee * r / 9.0) / kk**1.5
    b_c, a_c = np.where(k >= 1.0, major, minor), np.where(k >= 1.0, minor, major)
    return PointContactConstants(ellipticity=np.broadcast_to(k, kn.shape), transverse_per_cbrt_load=b_c,
                                 rolling_per_cbrt_load=a_c, load_deflection_constant=kn, model="exact")


def hamrock_brewe_constants(effective_modulus: ArrayLike, curvature_rolling: ArrayLike,
                            curvature_transverse: ArrayLike) -> PointContactConstants:
    """Constants of the Hamrock-Brewe approximate contact (:class:`PointContactConstants`).

    Parameters
    ----------
    effective_modulus, curvature_rolling, curvature_transverse : array_like
        E' [Pa], ``1/R_x`` and ``1/R_y`` [1/m], all > 0, as for :func:`exact_constants`.

    Returns
    -------
    PointContactConstants

    Notes
    -----
    Brewe & Hamrock's curve fits (J. Lubr. Technol. 99 (1977) 485-487, used with the exact
    formulas in Hamrock & Brewe, J. Lubr. Technol. 105 (1983) 171-177, and Hamrock &
    Anderson, NASA RP-1105, 1983), with ``alpha = R_y/R_x``:
    ``k = 1.0339 alpha^0.6360``, ``E = 1.0003 + 0.5968/alpha``,
    ``K = 1.5277 + 0.6023 ln(alpha)``, inserted in the exact formulas of
    :func:`exact_constants`. Fitted for ``1 <= alpha <= 100``; ``alpha < 1`` is mapped to
    ``1/alpha`` with the axes exchanged. Semi-axes equal ``hertz.elliptical_contact``'s.
    """
    ep = checked("effective_modulus", effective_modulus, "Pa")
    cx = checked("curvature_rolling", curvature_rolling, "1/m")
    cy = checked("curvature_transverse", curvature_transverse, "1/m")
    alpha = cx / cy
    flip = alpha < 1.0
    am = np.where(flip, 1.0 / alpha, alpha)
    kmaj = 1.0339 * am**0.6360
    ee = 1.0003 + 0.5968 / am
    kk = 1.5277 + 0.6023 * np.log(am)
    r = 1.0 / (cx + cy)
    major = np.cbrt(6.0 * kmaj**2 * ee * r / (np.pi * ep))
    minor = major / kmaj
    kn = np.pi * kmaj * ep * np.sqrt(2.0 * ee * r / 9.0) / kk**1.5
    k = np.where(flip, 1.0 / kmaj, kmaj)
    return PointContactConstants(ellipticity=np.broadcast_to(k, kn.shape),
                                 transverse_per_cbrt_load=np.where(flip, minor, major),
                                 rolling_per_cbrt_load=np.where(flip, major, minor),
                                 load_deflection_constant=kn, model="hamrock-brewe")


def circular_constants(effective_modulus: ArrayLike, curvature_rolling: ArrayLike,
                       curvature_transverse: ArrayLike) -> PointContactConstants:
    """Constants of the paper's circular-formula contact (:class:`PointContactConstants`).

    Parameters
    ----------
    effective_modulus, curvature_rolling, curvature_transverse : array_like
        As for :func:`exact_constants`: E' [Pa], then ``1/R_x`` and ``1/R_y`` [1/m]; each > 0.

    Returns
    -------
    PointContactConstants
        Load-independent, on the broadcast shape of the inputs.

    Notes
    -----
    Semi-axes: the paper's Appendix, Eqs. A3-A4. Each comes from the circular Hertz formula
    with the curvature of its own direction only, ``b = (3 P R_y/(2 E'))^(1/3)``,
    ``a = (3 P R_x/(2 E'))^(1/3)`` (``3/(2E') = (3 pi/2) (1 - nu^2)/(pi E)`` for one steel);
    identical to ``hertz.contact_semi_major_axis`` and ``contact_semi_minor_axis_*``.

    Approach (a choice; the paper gives none): the circular Hertz contact with the equivalent
    radius ``R_e = sqrt(R_x R_y)``, the equivalent radius of Greenwood ("Formulas for
    moderately elliptical Hertzian contacts", J. Tribol. 107 (1985) 501-504) and Johnson
    (*Contact Mechanics*, 1985, Sec. 4.2). Its contact radius is exactly ``sqrt(a b)`` of the
    semi-axes above, so area, p0 and approach stay mutually consistent:
    ``delta = a b / R_e``, ``K_n = (2/3) E' sqrt(R_e)`` (= (4/3) E* sqrt(R_e)), and
    ``dP/d delta = E' sqrt(a b)``. With ``R_x = R_y = R`` it is circular Hertz,
    ``a = (3 P R/(4 E*))^(1/3)``, ``delta = a^2/R``.
    """
    ep = checked("effective_modulus", effective_modulus, "Pa")
    cx = checked("curvature_rolling", curvature_rolling, "1/m")
    cy = checked("curvature_transverse", curvature_transverse, "1/m")
    b_c = np.cbrt(1.5 / (ep * cy))
    a_c = np.cbrt(1.5 / (ep * cx))
    kn = (2.0 / 3.0) * ep * (cx * cy) ** -0.25
    return PointContactConstants(ellipticity=np.broadcast_to(b_c / a_c, kn.shape), transverse_per_cbrt_load=b_c,
                                 rolling_per_cbrt_load=a_c, load_deflection_constant=kn, model="circular")


def contact_constants(effective_modulus: ArrayLike, curvature_rolling: ArrayLike, curvature_transverse: ArrayLike,
                      model: str = "exact", start: ArrayLike | None = None) -> PointContactConstants:
    """Constants of the named contact model: ``"exact"``, ``"hamrock-brewe"`` or ``"circular"`` (see
    :func:`exact_constants` for the references: Johnson 1985; Hamrock & Brewe 1983; the paper's Eqs. A3-A4).

    Parameters
    ----------
    effective_modulus : array_like
        E'  [Pa].
    curvature_rolling, curvature_transverse : array_like
        ``1/R_x``, ``1/R_y``  [1/m].
    model : str
        One of :data:`HERTZ_MODELS`.
    start : array_like, optional
        A nearby ellipticity [-] to start the exact solve from (ignored by the closed forms).

    Returns
    -------
    PointContactConstants
        See :func:`exact_constants`, :func:`hamrock_brewe_constants`, :func:`circular_constants`.
    """
    if model == "exact":
        return exact_constants(effective_modulus, curvature_rolling, curvature_transverse, start)
    if model == "hamrock-brewe":
        return hamrock_brewe_constants(effective_modulus, curvature_rolling, curvature_transverse)
    if model == "circular":
        return circular_constants(effective_modulus, curvature_rolling, curvature_transverse)
    raise ValueError(f"model must be one of {HERTZ_MODELS}, not {model!r}")


def contact_from_constants(ball_load: ArrayLike, constants: PointContactConstants) -> HertzContact:
    """The contact under ``ball_load`` from the load-independent constants  (:class:`HertzContact`).

    Parameters
    ----------
    ball_load : array_like
        Normal load on the contact, P  [N]. Must be >= 0 (zero gives a zero contact).
    constants : PointContactConstants
        From :func:`contact_constants`.

    Returns
    -------
    HertzContact
        On the broadcast shape of load and constants; NaN where an array load is negative or
        not finite (a scalar raises ValueError).

    Notes
    -----
    ``b, a ∝ P^(1/3)``; ``p0 = 3P/(2 pi a b) ∝ P^(1/3)``, mean ``= 2 p0/3``;
    ``delta = (P/K_n)^(2/3)``; ``dP/d delta = 1.5 K_n^(2/3) P^(1/3) = 1.5 P/delta``
    (Hertz 1882; Johnson, *Contact Mechanics*, 1985, Sec. 3.4).
    """
    load = checked("ball_load", ball_load, "N", inclusive=True)
    cube = np.cbrt(load)
    b = constants.transverse_per_cbrt_load * cube
    a = constants.rolling_per_cbrt_load * cube
    kn = constants.load_deflection_constant
    p0 = 3.0 * cube / (2.0 * np.pi * constants.transverse_per_cbrt_load * constants.rolling_per_cbrt_load)
    shape = np.broadcast_shapes(np.shape(b), np.shape(kn))
    return HertzContact(
        semi_axis_transverse_m=np.broadcast_to(b, shape), semi_axis_rolling_m=np.broadcast_to(a, shape),
        ellipticity=np.broadcast_to(constants.ellipticity, shape), peak_pressure_Pa=np.broadcast_to(p0, shape),
        mean_pressure_Pa=np.broadcast_to(p0 * (2.0 / 3.0), shape),
        approach_m=np.broadcast_to((load / kn) ** (2.0 / 3.0), shape),
        stiffness_N_per_m=np.broadcast_to(1.5 * kn ** (2.0 / 3.0) * cube, shape),
        load_deflection_constant=np.broadcast_to(kn, shape), model=constants.model)


def point_contact(ball_load: ArrayLike, effective_modulus: ArrayLike, curvature_rolling: ArrayLike,
                  curvature_transverse: ArrayLike, model: str = "exact") -> HertzContact:
    """Hertz point contact of a ball on a race by the named model  (:class:`HertzContact`).

    Parameters
    ----------
    ball_load : array_like
        Normal load P  [N]. Must be >= 0.
    effective_modulus : array_like
        E' (:func:`effective_modulus`)  [Pa]. Must be > 0.
    curvature_rolling : array_like
        ``1/R_x = 1/r_b +/- 1/R_race``  [1/m]. Must be > 0.
    curvature_transverse : array_like
        ``1/R_y = 1/r_b - 1/r_g``  [1/m]. Must be > 0 (groove larger than the ball).
    model : str
        ``"exact"`` (complete elliptic integrals), ``"hamrock-brewe"`` (their curve fits) or
        ``"circular"`` (the paper's Eqs. A3-A4 with a consistent circular approach).

    Returns
    -------
    HertzContact
        Semi-axes b (across) and a (along rolling), k, p0, mean pressure, approach,
        contact stiffness and K_n. NaN where an array element is out of domain; a
        meaningless scalar raises ValueError naming it.

    Notes
    -----
    The geometry constants are computed on the broadcast shape of modulus and curvatures
    only; see :func:`exact_constants`, :func:`hamrock_brewe_constants`,
    :func:`circular_constants` for the formulas and references.
    """
    return contact_from_constants(ball_load, contact_constants(effective_modulus, curvature_rolling,
                                                               curvature_transverse, model))
