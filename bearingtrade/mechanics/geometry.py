"""Ball and race geometry of an angular-contact bearing, and its contact angle under load (rigid rings).

SI units: N, m, Pa, rad. Vectorised over any broadcast of the inputs.

What is here (all from the ball's Hertz contacts of :mod:`.contact`, exact by default):

* the bearing geometry (:class:`BearingGeometry`), the contact curvatures of one ball and the
  distance between the groove centres,
* the ball's two Hertz contacts at an angle and load, and their series load-deflection constant,
* the operating contact angle under an axial load when the given angle is the free
  (unloaded) angle: Harris's rigid-ring equilibrium.

The stiffness of one bearing and of the preloaded pair, the pair's load sharing and gapping, and
the launch case are in :mod:`.stiffness`, built on these.

Two readings of the contact angle (the ``angle`` argument, :data:`ANGLE_READINGS`):

``"nominal"`` (the paper's): the given angle is the operating angle and stays fixed under
load; ball load ``Q = F_a/(Z sin(beta))``.

``"free"``: the given angle is the unloaded angle beta_f. Under load the groove curvature
centres move apart and the angle grows (Harris & Kotzalas, *Rolling Bearing Analysis*, 5th ed.,
2007, vol. 1, ch. 7 "Distribution of internal loading", rigid rings, thrust load):
``delta_n = A (cos(beta_f)/cos(beta) - 1)``, ``Q = K delta_n^1.5``, ``F_a = Z Q sin(beta)``,
axial displacement ``delta_a = A cos(beta_f) (tan(beta) - tan(beta_f))``, with
``A = r_gi + r_go - 2 r_b`` the unloaded distance between the groove centres and ``K`` the
series load-deflection constant of the inner and outer contacts.

Geometry conventions follow the paper and :mod:`bearingtrade.mechanics.hertz`: ``R_i`` (distance of the
inner contact from the bearing axis) stays fixed, ``R_o = R_i + 2 r_b cos(beta)`` (Eq. 8), and
the rolling-direction curvatures are ``1/r_b + 1/R_i`` and ``1/r_b - 1/R_o`` (Eq. A4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from . import contact as contact_mod
from ._checks import checked

#: The two readings of a given contact angle: the operating angle (the paper's) or the free one.
ANGLE_READINGS = ("nominal", "free")


@dataclass(frozen=True)
class BearingGeometry:
    """One angular-contact ball bearing (both of a matched pair are equal). SI units.

    Use :func:`bearing_geometry` to build one from the joint's inputs with checks.
    """

    ball_radius_m: np.ndarray            #: r_b  [m]
    inner_contact_radius_m: np.ndarray   #: R_i, bearing axis to the inner contact  [m]
    inner_groove_radius_m: np.ndarray    #: r_gi  [m]
    outer_groove_radius_m: np.ndarray    #: r_go  [m]
    balls_per_bearing: np.ndarray        #: Z  [-]
    effective_modulus_Pa: np.ndarray     #: E' = 2/((1-nu_a^2)/E_a + (1-nu_b^2)/E_b)  [Pa]


def bearing_geometry(ball_radius: ArrayLike, inner_contact_radius: ArrayLike, balls_per_bearing: ArrayLike,
                     youngs_modulus: ArrayLike, poisson_ratio: ArrayLike, groove_radius: ArrayLike | None = None,
                     inner_groove_radius: ArrayLike | None = None,
                     outer_groove_radius: ArrayLike | None = None) -> BearingGeometry:
    """Checked :class:`BearingGeometry` from the joint's inputs. (Harris & Kotzalas 2007, ch. 2)

    Parameters
    ----------
    ball_radius : array_like
        Ball radius r_b  [m]. Must be > 0.
    inner_contact_radius : array_like
        R_i, from the bearing axis to the inner contact  [m]. Must be > 0.
    balls_per_bearing : array_like
        Z  [-]. Must be >= 3 (the stiffness sums over equally spaced balls assume it).
    youngs_modulus, poisson_ratio : array_like
        E [Pa] and nu [-] of balls and races (one steel).
    groove_radius : array_like, optional
        r_g of both grooves  [m] (``groove_radius_m``); the default for the two below.
    inner_groove_radius, outer_groove_radius : array_like, optional
        r_gi, r_go  [m] where they differ (real bearings: f_i ~ 0.52, f_o ~ 0.53 of the ball
        diameter). Each must exceed the ball radius.

    Returns
    -------
    BearingGeometry

    Raises
    ------
    ValueError
        Naming the parameter, for a meaningless scalar, a missing groove radius, or a scalar
        groove not larger than the ball (total conformity B <= 0). Array elements out of
        domain become NaN.
    """
    rb = checked("ball_radius", ball_radius, "m")
    ri = checked("inner_contact_radius", inner_contact_radius, "m")
    z = checked("balls_per_bearing", balls_per_bearing, "-", minimum=3.0, inclusive=True)
    if inner_groove_radius is None:
        inner_groove_radius = groove_radius
    if outer_groove_radius is None:
        outer_groove_radius = groove_radius
    if inner_groove_radius is None or outer_groove_radius is None:
        raise ValueError("give groove_radius (both grooves) or inner_groove_radius and outer_groove_radius [m]")
    rgi = checked("inner_groove_radius", inner_groove_radius, "m")
    rgo = checked("outer_groove_radius", outer_groove_radius, "m")
    for name, rg in (("inner_groove_radius", rgi), ("outer_groove_radius", rgo)):
        with np.errstate(invalid="ignore"):
            bad = ~(rg > rb)
        if np.ndim(rg) == 0 and np.ndim(rb) == 0 and bad:
            raise ValueError(f"{name} ({float(rg):g} m) must be larger than ball_radius ({float(rb):g} m): "
                             f"a groove that does not conform loosely around the ball has no Hertz contact")
    e_prime = contact_mod.effective_modulus(youngs_modulus, poisson_ratio)
    return BearingGeometry(ball_radius_m=rb, inner_contact_radius_m=ri, inner_groove_radius_m=rgi,
                           outer_groove_radius_m=rgo, balls_per_bearing=z, effective_modulus_Pa=e_prime)


def groove_centre_distance(geometry: BearingGeometry) -> np.ndarray:
    """Unloaded distance between the groove curvature centres ``A = r_gi + r_go - 2 r_b``  [m].

    Parameters
    ----------
    geometry : BearingGeometry

    Returns
    -------
    numpy.ndarray
        A  [m]; NaN where ``A <= 0`` (groove not larger than the ball).

    Notes
    -----
    Harris & Kotzalas, *Rolling Bearing Analysis* (2007), ch. 2: ``A = B D`` with the total
    curvature ``B = f_i + f_o - 1``, ``f = r_g/D``, D the ball diameter.
    """
    a = geometry.inner_groove_radius_m + geometry.outer_groove_radius_m - 2.0 * geometry.ball_radius_m
    return np.where(a > 0, a, np.nan)


def contact_curvatures(geometry: BearingGeometry, contact_angle: ArrayLike
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Curvature sums of the ball's two contacts ``(1/R_xi, 1/R_yi, 1/R_xo, 1/R_yo)``  [1/m].

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        Operating contact angle beta  [rad].

    Returns
    -------
    tuple of numpy.ndarray
        Rolling (x) and transverse (y) curvature sums at the inner and outer contacts. NaN
        where a groove is not larger than the ball or ``R_o <= r_b``.

    Notes
    -----
    ``1/R_xi = 1/r_b + 1/R_i``, ``1/R_xo = 1/r_b - 1/R_o`` with ``R_o = R_i + 2 r_b cos(beta)``
    (paper Eqs. 8, A4), ``1/R_yk = 1/r_b - 1/r_gk``. As in the paper the race's own
    rolling-direction curvature is taken as ``1/R`` (Harris's normal-section curvature would be
    ``cos(beta)/R``: 0.3 % on 1/R_x at Table 1, 15 deg).
    """
    rb = geometry.ball_radius_m
    ri = geometry.inner_contact_radius_m
    ro = ri + 2.0 * rb * np.cos(contact_angle)

    def positive(x):
        return np.where(x > 0, x, np.nan)
    return (positive(1.0 / rb + 1.0 / ri), positive(1.0 / rb - 1.0 / geometry.inner_groove_radius_m),
            positive(1.0 / rb - 1.0 / ro), positive(1.0 / rb - 1.0 / geometry.outer_groove_radius_m))


def ball_contacts(geometry: BearingGeometry, contact_angle: ArrayLike, ball_load: ArrayLike,
                  model: str = "exact") -> tuple[contact_mod.HertzContact, contact_mod.HertzContact]:
    """The inner and outer Hertz contacts of one ball  (:class:`~.contact.HertzContact` each; Harris & Kotzalas 2007).

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        Operating contact angle  [rad].
    ball_load : array_like
        Normal load on the ball, Q  [N]. Must be >= 0.
    model : str
        Contact model (:data:`~.contact.HERTZ_MODELS`), ``"exact"`` by default.

    Returns
    -------
    (HertzContact, HertzContact)
        Inner, outer.
    """
    cxi, cyi, cxo, cyo = contact_curvatures(geometry, contact_angle)
    e = geometry.effective_modulus_Pa
    return (contact_mod.point_contact(ball_load, e, cxi, cyi, model),
            contact_mod.point_contact(ball_load, e, cxo, cyo, model))


def series_constant(constant_inner: ArrayLike, constant_outer: ArrayLike) -> np.ndarray:
    """Load-deflection constant of the two contacts in series  [N/m^1.5].

    Parameters
    ----------
    constant_inner, constant_outer : array_like
        K_i, K_o with ``Q = K_k delta_k^1.5``  [N/m^1.5].

    Returns
    -------
    numpy.ndarray
        ``K = (K_i^(-2/3) + K_o^(-2/3))^(-3/2)``, so that ``Q = K (delta_i + delta_o)^1.5``
        (Harris & Kotzalas, *Rolling Bearing Analysis*, 2007, ch. 6).
    """
    ki = np.asarray(constant_inner, dtype=float)
    ko = np.asarray(constant_outer, dtype=float)
    return (ki ** (-2.0 / 3.0) + ko ** (-2.0 / 3.0)) ** -1.5


def _inner_constant(geometry: BearingGeometry, model: str) -> np.ndarray:
    cxi, cyi, _, _ = contact_curvatures(geometry, 0.0)  # the inner curvatures do not depend on beta
    return contact_mod.contact_constants(geometry.effective_modulus_Pa, cxi, cyi, model).load_deflection_constant


def _outer_constant(geometry: BearingGeometry, contact_angle: np.ndarray, model: str) -> np.ndarray:
    return _outer_constants(geometry, contact_angle, model).load_deflection_constant


def _outer_constants(geometry: BearingGeometry, contact_angle: np.ndarray, model: str, start=None):
    _, _, cxo, cyo = contact_curvatures(geometry, contact_angle)
    return contact_mod.contact_constants(geometry.effective_modulus_Pa, cxo, cyo, model, start)


def ball_load_deflection_constant(geometry: BearingGeometry, contact_angle: ArrayLike,
                                  model: str = "exact") -> np.ndarray:
    """Series constant K of one ball at the operating angle, ``Q = K delta_n^1.5``  [N/m^1.5] (Harris & Kotzalas 2007).

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        Operating contact angle  [rad] (it sets R_o and so the outer contact).
    model : str
        Contact model, ``"exact"`` by default.

    Returns
    -------
    numpy.ndarray
        :func:`series_constant` of the inner and outer contact constants.
    """
    beta = np.asarray(contact_angle, dtype=float)
    return series_constant(_inner_constant(geometry, model), _outer_constant(geometry, beta, model))


def operating_contact_angle(geometry: BearingGeometry, free_contact_angle: ArrayLike, axial_load: ArrayLike,
                            model: str = "exact", tolerance: float = 1e-12, max_iterations: int = 60) -> np.ndarray:
    """Loaded contact angle of a bearing under axial load when the given angle is the free one  [rad].

    Parameters
    ----------
    geometry : BearingGeometry
    free_contact_angle : array_like
        Unloaded (free) contact angle beta_f  [rad]. Must lie in [0, pi/2).
    axial_load : array_like
        Axial load on the bearing, F_a  [N]. Must be >= 0.
    model : str
        Contact model for K, ``"exact"`` by default.
    tolerance : float
        Convergence tolerance on beta  [rad].
    max_iterations : int
        Safeguarded Newton steps at most per update of K (4-6 are used) [-].

    Returns
    -------
    numpy.ndarray
        Operating angle beta >= beta_f  [rad]. NaN where an array element is out of domain,
        where ``A <= 0`` (a groove not larger than the ball) or, never seen, where the solve has
        not converged within ``tolerance``. Meaningless scalars raise ValueError.

    Notes
    -----
    Harris's rigid-ring equilibrium under a thrust load (Harris & Kotzalas, *Rolling Bearing
    Analysis*, 2007, ch. 7): ``F_a = Z K(beta) sin(beta) [A (cos(beta_f)/cos(beta) - 1)]^1.5``,
    solved in the relative stretch ``t = delta_n/A = cos(beta_f)/cos(beta) - 1`` as
    ``G(t) = A t (Z K sin(beta))^(2/3) - F_a^(2/3) = 0``, which is smooth (beta = beta_f at
    F_a = 0) and nearly linear in t. Safeguarded Newton (sign bracket, bisection or doubling
    outside it) from a start right of the root, for ``K`` fixed; ``K(beta)``, the series constant
    of the exact contacts at the current angle (R_i fixed, R_o from Eq. 8), is then updated by
    fixed point: it changes with beta only through R_o (~0.2 % per radian at Table 1; each
    update cuts the error ~1e-4-fold), so 4 updates, i.e. 4 ellipticity solves, reach 1e-12 rad.
    Vectorised.
    """
    bf = checked("free_contact_angle", free_contact_angle, "rad", inclusive=True, maximum=0.5 * np.pi)
    fa = checked("axial_load", axial_load, "N", inclusive=True)
    a = groove_centre_distance(geometry)
    z = geometry.balls_per_bearing
    k_in = _inner_constant(geometry, model)
    shape = np.broadcast_shapes(bf.shape, fa.shape, a.shape, np.shape(z), np.shape(k_in),
                                np.shape(geometry.outer_groove_radius_m), np.shape(geometry.ball_radius_m),
                                np.shape(geometry.inner_contact_radius_m), np.shape(geometry.effective_modulus_Pa))
    bf = np.broadcast_to(bf, shape)
    cf2 = np.cos(bf) ** 2
    sf = np.sin(bf)
    sf2 = sf**2
    # unknown: the relative stretch t = delta_n/A = cos(beta_f)/cos(beta) - 1 >= 0, in which
    # G(t) = A t (Z K sin(beta))^(2/3) - F_a^(2/3) is nearly linear; sin(beta) = sqrt(1 - cf2/(1+t)^2)
    target = np.broadcast_to(np.cbrt(fa) ** 2, shape) / a            # F_a^(2/3)/A
    beta = bf
    previous = np.full(shape, np.inf)
    k_outer = None  # the outer ellipticity of the last update: the next solve starts there
    with np.errstate(divide="ignore", invalid="ignore"):
        for _outer in range(8):  # K(beta) by fixed point; it moves little with beta (R_o only)
            outer = _outer_constants(geometry, beta, model, k_outer)
            k_outer = outer.ellipticity
            c = np.cbrt(z * series_constant(k_in, outer.load_deflection_constant)) ** 2  # (Z K)^(2/3)
            if _outer == 0:
                # start right of the root: linear in t from sin(beta_f), or the beta_f = 0 form
                # (sin(beta) ~ sqrt(2t)); later updates of K start from the last t
                t = np.minimum(target / (c * np.cbrt(sf) ** 2), (target / (c * np.cbrt(2.0))) ** 0.75)
                t = np.where(target == 0, 0.0, t)  # no load: beta = beta_f (also at beta_f = 0)
            lo = np.zeros(shape)
            hi = np.full(shape, np.inf)
            for _ in range(max_iterations):
                u = 1.0 + t
                sb = np.sqrt(sf2 + t * (2.0 + t)) / u  # sqrt(1 - cf2/u^2) without cancellation at beta_f ~ 0
                s23 = np.cbrt(sb) ** 2
                g = c * t * s23 - target
                dg = c * (s23 + t * (2.0 / 3.0) * s23 / sb * cf2 / (sb * u**3))
                lo = np.where(g < 0, t, lo)
                hi = np.where(g > 0, t, hi)
                newton = t - g / dg
                ok = (newton >= lo) & (newton <= hi)
                new = np.where(g == 0, t, np.where(ok, newton, np.where(np.isfinite(hi), 0.5 * (lo + hi), 2.0 * t)))
                step = np.abs(new - t)
                t = new
                if not np.any(step > 1e-14 * t):
                    break
            beta = np.arccos(np.sqrt(cf2) / (1.0 + t))
            change = np.abs(beta - previous)
            previous = beta
            if not np.any(change > tolerance):
                break
    return np.where((change <= tolerance) & np.isfinite(a), beta, np.nan)
