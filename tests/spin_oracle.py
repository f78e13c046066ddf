"""Test oracle: the Eq. 5 spin split by plain vectorised bisection (60 steps).

The package solves the same problem by safeguarded Newton (:func:`bearingtrade.mechanics.spin.split_spin`);
this slower, obviously-correct bisection lives here, in the tests, as the reference it is checked against
(one fact in one place: the package keeps one solver).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from bearingtrade.mechanics.strip import slip_bands, spin_coefficient


def split_spin(total_spin: ArrayLike, ball_radius: ArrayLike, semi_major_inner: ArrayLike,
               semi_major_outer: ArrayLike, effective_radius_inner: ArrayLike,
               effective_radius_outer: ArrayLike, iterations: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Spin parameters ``(eps_i, eps_o)`` when the two contacts differ (point 9 generalised; Eqs. 5, 19).

    Parameters
    ----------
    total_spin, ball_radius, semi_major_inner, semi_major_outer, effective_radius_inner, effective_radius_outer
        As for :func:`bearingtrade.mechanics.spin.split_spin` [1/m, m, m, m, m, m].
    iterations : int
        Bisection steps [-].

    Returns
    -------
    tuple of ndarray
        ``(eps_i, eps_o)`` [-].

    Notes
    -----
    Each contact takes a share s_k with ``eps_k = r_b r_ek s_k / b_k`` (Eq. 19) and
    ``s_i + s_o = total_spin``; the share follows from the ball's spin equilibrium, Eq. 5:
    ``C_z(eps_i) b_i = C_z(eps_o) b_o`` (equal P and mu). The left side minus the right rises with
    s_i, so vectorised bisection finds it. With b_i = b_o this is the closed form of
    :func:`bearingtrade.mechanics.strip.spin_parameter` (tested).
    """
    s_tot = np.asarray(total_spin, dtype=float)
    rb = np.asarray(ball_radius, dtype=float)
    bi = np.asarray(semi_major_inner, dtype=float)
    bo = np.asarray(semi_major_outer, dtype=float)
    rei = np.asarray(effective_radius_inner, dtype=float)
    reo = np.asarray(effective_radius_outer, dtype=float)

    def cz(eps):
        e1, e2 = slip_bands(eps)
        return spin_coefficient(e1, e2)

    lo = np.zeros(np.broadcast_shapes(s_tot.shape, bi.shape, bo.shape, rei.shape, reo.shape, rb.shape))
    hi = np.broadcast_to(s_tot, lo.shape).copy()
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        g = cz(rb * rei * mid / bi) * bi - cz(rb * reo * (s_tot - mid) / bo) * bo
        lo = np.where(g < 0, mid, lo)
        hi = np.where(g < 0, hi, mid)
    s_i = 0.5 * (lo + hi)
    return np.abs(rb * rei * s_i / bi), np.abs(rb * reo * (s_tot - s_i) / bo)
