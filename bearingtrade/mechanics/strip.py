"""Todd/Johnson strip theory of the slip bands in one contact (paper Eqs. 11-30).

Nondimensional throughout: eta = y/b across the contact, epsilon the spin
parameter, delta the half-separation of the two no-slip bands eta_1,2 = eps +/- delta.
All functions are pure numpy and broadcast.

Interpretation (``docs/interpretation.md``, points 6, 8, 9):

* Eq. 16 as printed uses the spin rate omega_zb in 1/r_ei; it must be the roll
  rate omega_rb, giving ``1/r_ei = 1/r_b + cos(beta)/(c R_i)`` and
  ``1/r_eo = 1/r_b - cos(beta)/(c R_o)`` (point 6). Read literally every contact
  spins fully and the torque falls to 0.36 oz-in.
* epsilon is written in the cage (ball-centre) frame, where both races move at
  the same surface speed relative to the ball; Eq. 5 (M_zi = M_zo) with equal b
  and P at both contacts then splits the total spin equally, so
  ``eps = (r_b sin(beta)/b) (1/R_i + 1/R_o) / (1/r_ei + 1/r_eo)`` (point 9).
  The "literal" variant writes eps with the absolute inner-race speed and an
  equal split, which halves it.
* delta is not given by the paper. It follows from the tangential-force balance
  of the contact in free rolling, F/(mu P) = 1 - 1.5 [G(eta_1) - G(eta_2)] = 0
  with G(eta) = eta - eta^3/3 (point 8). While both bands lie inside the contact
  (eps < 1/2) this is the cubic ``delta^3 - 3 (1 - eps^2) delta + 1 = 0``,
  solved here in closed form (trigonometric root), so no point needs a root
  finder. For eps >= 1/2 the outer band leaves the contact and delta = eps.
  Using Eq. 9's small non-zero F instead changes the Table 1 torque by 0.06 %.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Spin parameter beyond which the outer no-slip band has left the contact (interpretation point 8).
EPSILON_SATURATION = 0.5

KINEMATICS = ("cage", "literal")


def effective_radii(ball_radius: ArrayLike, conformity: ArrayLike, contact_angle: ArrayLike,
                    inner_contact_radius: ArrayLike, outer_contact_radius: ArrayLike
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Effective radii ``(r_ei, r_eo)`` of the inner and outer contacts [m] (Eq. 16).

    Parameters
    ----------
    ball_radius : array_like
        r_b [m].
    conformity : array_like
        c = r_g/r_b [-].
    contact_angle : array_like
        beta [rad].
    inner_contact_radius : array_like
        R_i [m].
    outer_contact_radius : array_like
        R_o [m].

    Returns
    -------
    tuple of ndarray
        ``(r_ei, r_eo)`` [m].

    Notes
    -----
    Corrected Eq. 16 (interpretation point 6), with omega_rb r_b ~ omega_i R_i:
    ``1/r_ei = 1/r_b + cos(beta)/(c R_i)``, ``1/r_eo = 1/r_b - cos(beta)/(c R_o)``.
    """
    rb = np.asarray(ball_radius, dtype=float)
    cos_b = np.cos(contact_angle)
    inv_i = 1.0 / rb + cos_b / (conformity * np.asarray(inner_contact_radius, dtype=float))
    inv_o = 1.0 / rb - cos_b / (conformity * np.asarray(outer_contact_radius, dtype=float))
    return 1.0 / inv_i, 1.0 / inv_o


def spin_parameter(ball_radius: ArrayLike, semi_major_axis: ArrayLike, conformity: ArrayLike,
                   contact_angle: ArrayLike, inner_contact_radius: ArrayLike,
                   outer_contact_radius: ArrayLike, kinematics: str = "cage") -> np.ndarray:
    """Roll/spin parameter ``epsilon`` [-] (Eqs. 14-19, read as in interpretation point 9).

    Parameters
    ----------
    ball_radius : array_like
        r_b [m].
    semi_major_axis : array_like
        b [m].
    conformity : array_like
        c = r_g/r_b [-].
    contact_angle : array_like
        beta [rad].
    inner_contact_radius, outer_contact_radius : array_like
        R_i, R_o [m].
    kinematics : str
        ``"cage"`` (default, point 9) or ``"literal"`` (half as large) [-].

    Returns
    -------
    ndarray
        epsilon as a magnitude (>= 0) [-]; C_z is taken as a magnitude too (Eq. 7).
    """
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics must be one of {KINEMATICS}, not {kinematics!r}")
    rb = np.asarray(ball_radius, dtype=float)
    ri = np.asarray(inner_contact_radius, dtype=float)
    ro = np.asarray(outer_contact_radius, dtype=float)
    r_ei, r_eo = effective_radii(rb, conformity, contact_angle, ri, ro)
    eps = (rb * np.sin(contact_angle) / semi_major_axis) * (1.0 / ri + 1.0 / ro) / (1.0 / r_ei + 1.0 / r_eo)
    if kinematics == "literal":
        eps = 0.5 * eps
    return np.abs(eps)


def band_half_width(epsilon: ArrayLike) -> np.ndarray:
    """Half-separation ``delta`` of the no-slip bands in free rolling [-] (interpretation point 8).

    Parameters
    ----------
    epsilon : array_like
        Spin parameter [-].

    Returns
    -------
    ndarray
        delta [-].

    Notes
    -----
    Closed form of the force balance F = 0 (Eqs. 20-24). For |eps| < 1/2 the root in (0, 1] of
    ``delta^3 - 3 p delta + 1 = 0`` with ``p = 1 - eps^2`` is
    ``delta = 2 sqrt(p) cos((arccos(-1 / (2 p^1.5)) - 2 pi) / 3)``; for |eps| >= 1/2, delta = |eps|.
    Limits: delta(0) = 2 cos 80 deg = 0.3473, delta(1/2) = 1/2 (continuous).
    """
    eps = np.abs(np.asarray(epsilon, dtype=float))
    inside = eps < EPSILON_SATURATION
    p = 1.0 - np.where(inside, eps, 0.0) ** 2
    sp = np.sqrt(p)
    root = 2.0 * sp * np.cos((np.arccos(-0.5 / (p * sp)) - 2.0 * np.pi) / 3.0)
    return np.where(inside, root, eps)


def slip_bands(epsilon: ArrayLike, delta: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """No-slip band positions ``eta_1, eta_2 = clip(eps +/- delta, -1, 1)`` [-] (Eq. 20, point 8).

    Parameters
    ----------
    epsilon : array_like
        Spin parameter [-].
    delta : array_like, optional
        Band half-separation [-]; default the free-rolling :func:`band_half_width`.

    Returns
    -------
    tuple of ndarray
        ``(eta_1, eta_2)`` [-].
    """
    eps = np.asarray(epsilon, dtype=float)
    if delta is None:
        delta = band_half_width(eps)
    return np.clip(eps + delta, -1.0, 1.0), np.clip(eps - delta, -1.0, 1.0)


def tangential_force_ratio(eta_1: ArrayLike, eta_2: ArrayLike) -> np.ndarray:
    """Net tangential force of a contact, ``F / (mu P) = 1 - 1.5 [G(eta_1) - G(eta_2)]`` [-].

    Parameters
    ----------
    eta_1, eta_2 : array_like
        Upper and lower no-slip band [-]; the strip traction changes sign at each.

    Returns
    -------
    ndarray
        F/(mu P) [-]; zero in free rolling.

    Notes
    -----
    G(eta) = eta - eta^3/3, the integral of the strip force (Eq. 24) with traction -sgn(xi) mu p and
    xi > 0 between the bands (interpretation point 8).
    """
    def g(eta):
        return eta - eta**3 / 3.0
    return 1.0 - 1.5 * (g(np.asarray(eta_1, dtype=float)) - g(np.asarray(eta_2, dtype=float)))


def spin_coefficient(eta_1: ArrayLike, eta_2: ArrayLike) -> np.ndarray:
    """Spin moment coefficient ``C_z = M_z/(mu P b)`` [-] (Eq. 26).

    Parameters
    ----------
    eta_1, eta_2 : array_like
        No-slip bands from :func:`slip_bands` [-]; C_z grows as the spin moves them off centre.

    Returns
    -------
    ndarray
        ``C_z = 3/4 {eta_1^2 (1 - eta_1^2/2) - eta_2^2 (1 - eta_2^2/2)}`` [-]. Limits: 0 at eps = 0;
        0.375 for eps >= 1/2 (Eq. 30, Johnson's Eq. 1).
    """
    e1 = np.asarray(eta_1, dtype=float)
    e2 = np.asarray(eta_2, dtype=float)
    return 0.75 * (e1**2 * (1.0 - 0.5 * e1**2) - e2**2 * (1.0 - 0.5 * e2**2))


def conformity_coefficient(eta_1: ArrayLike, eta_2: ArrayLike) -> np.ndarray:
    """Conformity (Heathcote) moment coefficient ``C_r = M_r r_b/(mu P b^2)`` [-] (Eqs. 28, 34).

    Parameters
    ----------
    eta_1, eta_2 : array_like
        No-slip bands [-]; with both clipped to the edges (full slip) C_r vanishes.

    Returns
    -------
    ndarray
        ``C_r = 1/4 [2/5 + eta_2^3 (1 - 3 eta_2^2/5) - eta_1^3 (1 - 3 eta_1^2/5)]`` [-].

    Notes
    -----
    Eq. 34 prints eta_1i in C_ro; it is eta_1o (interpretation point 10). Limits: 0.08057 at
    eps = 0 (Eq. 29, printed 0.08); 0 for eps >= 1/2.
    """
    e1 = np.asarray(eta_1, dtype=float)
    e2 = np.asarray(eta_2, dtype=float)
    s1, s2 = e1 * e1, e2 * e2  # products, not **3: numpy's pow is ~20x slower and this is the hot path
    return 0.25 * (0.4 + s2 * e2 * (1.0 - 0.6 * s2) - s1 * e1 * (1.0 - 0.6 * s1))
