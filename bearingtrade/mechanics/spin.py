"""Eq. 5 spin split between the inner and outer contacts, by safeguarded vectorised Newton.

The same problem and answer as the 60-step bisection kept as the test oracle (``tests/spin_oracle.py``), in 2-5 Newton steps
from the equal split or a saturated-root estimate. Pure numpy; SI units; the spin parameters
are nondimensional.

Problem (paper Eqs. 5, 19 and 26, in the cage-frame reading of ``bearingtrade.strip``): the
spin between the races per unit surface speed, ``S = sin(beta) (1/R_i + 1/R_o)``, is shared as ``s_i + s_o = S``. Each
contact's spin parameter is ``eps_k = r_b r_ek s_k / b_k`` and the ball's spin equilibrium
(Eq. 5, equal P and mu at both contacts) is ``b_i C_z(eps_i) = b_o C_z(eps_o)``, where
``C_z(eps)`` is the strip-theory spin coefficient of free rolling (Eq. 26 with the band
half-width of the force balance F = 0).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Spin parameter at which the outer no-slip band leaves the contact; C_z = 3/8 beyond it (Eq. 30).
EPSILON_SATURATION = 0.5


def _cz_and_slope(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C_z and dC_z/d eps for eps >= 0 (no checks; the hot loop of :func:`split_spin`)."""
    ei = np.minimum(e, EPSILON_SATURATION)  # at eps = 1/2 the formulas give 3/8 and slope 0 exactly
    p = 1.0 - ei * ei
    root_p = np.sqrt(p)
    delta = 2.0 * root_p * np.cos((np.arccos(-0.5 / (p * root_p)) - 2.0 * np.pi) / 3.0)
    q = p - delta * delta
    cz = 3.0 * ei * delta * q
    slope = 3.0 * delta * (q - 4.0 * (ei * delta) ** 2 / q)
    return cz, slope


def spin_coefficient_and_slope(epsilon: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Free-rolling spin coefficient ``C_z(eps)`` and its derivative ``dC_z/d eps``  [-].

    Parameters
    ----------
    epsilon : array_like
        Spin parameter  [-] (C_z is odd in eps; the slope is even).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``C_z`` and ``dC_z/d eps``.

    Notes
    -----
    Paper Eq. 26, ``C_z = 3/4 [h(eta_1) - h(eta_2)]``, ``h(eta) = eta^2 (1 - eta^2/2)``,
    ``eta_1,2 = eps +/- delta``, which simplifies to ``C_z = 3 eps delta q`` with
    ``q = 1 - eps^2 - delta^2``. For ``eps < 1/2`` the band half-width is the free-rolling root
    of ``delta^3 - 3 (1 - eps^2) delta + 1 = 0`` (trigonometric closed form) and, by implicit
    differentiation, ``d delta/d eps = 2 eps delta/q``, so
    ``dC_z/d eps = 3 delta (q - 4 eps^2 delta^2/q)``. Both bands lie inside the contact there.
    For ``eps >= 1/2``, ``C_z = 3/8`` (Eq. 30) and the slope is 0; both formulas reach these
    values at ``eps = 1/2``, so C_z is continuously differentiable. Equal to
    ``strip.spin_coefficient(*strip.slip_bands(eps))`` to round-off.
    """
    eps = np.asarray(epsilon, dtype=float)
    e = np.abs(eps)
    cz, slope = _cz_and_slope(e)
    saturated = e >= EPSILON_SATURATION  # exactly 3/8 and 0 there, not to round-off
    cz = np.where(saturated, 0.375, cz)
    return np.where(eps < 0, -cz, cz), np.where(saturated, 0.0, slope)


#: Cubic fit of the inverse of C_z on [0, 1/2]: eps ~ poly(W), W = sqrt(1 - C_z/(3/8)); max error 1.2e-4.
#: Only the Newton start uses it.
_INVERSE_FIT = (-0.066423, -0.182221, -0.251318, 0.500081)


def split_spin(total_spin: ArrayLike, ball_radius: ArrayLike, semi_major_inner: ArrayLike,
               semi_major_outer: ArrayLike, effective_radius_inner: ArrayLike,
               effective_radius_outer: ArrayLike, max_iterations: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Spin parameters ``(eps_i, eps_o)`` of the two contacts from Eq. 5  [-].

    Parameters
    ----------
    total_spin : array_like
        ``S = sin(beta) (1/R_i + 1/R_o)``, the spin between the races per unit surface speed
        [1/m] (its magnitude is used).
    ball_radius : array_like
        r_b  [m].
    semi_major_inner, semi_major_outer : array_like
        Semi-axes across the groove, b_i and b_o  [m].
    effective_radius_inner, effective_radius_outer : array_like
        Effective radii r_ei, r_eo of Eq. 16 (``strip.effective_radii``)  [m].
    max_iterations : int
        Safeguarded Newton steps at most [-] (2-5 are used; a step that would leave the sign
        bracket is a bisection instead, so the solve always converges).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``|eps_i|``, ``|eps_o|`` on the broadcast shape of the inputs. NaN inputs (and b = 0)
        give NaN in both.

    Notes
    -----
    Eq. 5 with Eqs. 19 and 26 (module docstring): ``b_i C_z(eps_i) = b_o C_z(eps_o)`` with
    ``eps_i/g_i + eps_o/g_o = 1``, ``g_k = r_b r_ek S/b_k`` (the spin parameter contact k would
    have if it took all the spin). Since ``C_z <= 3/8``, the contact with the larger b never
    saturates at the root: ``C_z(eps_big) = (b_small/b_big) C_z(eps_small) < 3/8``. The unknown
    is therefore ``eps_big`` in the bracket ``[0, min(g_big, 1/2)]``, where the residual
    ``b_big C_z(eps_big) - b_small C_z(eps_small)`` rises strictly, with slope
    ``b_big C_z'(eps_big) + b_small C_z'(eps_small) g_small/g_big`` from the closed form of
    :func:`spin_coefficient_and_slope`. The start is the saturated-root estimate
    ``C_z(eps_big) = 3/8 b_small/b_big`` (cubic fit of the inverse of C_z) where the small
    contact saturates there, and otherwise the equal split ``s_i = S r_eo/(r_ei + r_eo)``, the
    exact answer for ``b_i = b_o`` (``strip.spin_parameter``) and for linear C_z.

    Same answer as the bisection oracle (``tests/spin_oracle.py``) wherever the root is unique (measured 7e-14 relative
    over beta 1-89 deg and preloads 1e-3-1e4 N; tested to 1e-9). When
    ``b_i = b_o`` exactly and both contacts saturate, every split is a root; this function
    returns the equal split, the bisection the left end of the set. The torque is the same
    either way (C_z = 3/8 and C_r = 0 at both contacts).
    """
    s_tot = np.abs(np.asarray(total_spin, dtype=float))
    rb = np.asarray(ball_radius, dtype=float)
    bi = np.asarray(semi_major_inner, dtype=float)
    bo = np.asarray(semi_major_outer, dtype=float)
    rei = np.asarray(effective_radius_inner, dtype=float)
    reo = np.asarray(effective_radius_outer, dtype=float)
    shape = np.broadcast_shapes(s_tot.shape, rb.shape, bi.shape, bo.shape, rei.shape, reo.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        gi = np.broadcast_to(rb * rei * s_tot / bi, shape).ravel()
        go = np.broadcast_to(rb * reo * s_tot / bo, shape).ravel()
        inner_big = np.broadcast_to(bi >= bo, shape).ravel()
        g_big, g_small = np.where(inner_big, gi, go), np.where(inner_big, go, gi)
        b_ratio = np.broadcast_to(np.where(bi >= bo, bo / bi, bi / bo), shape).ravel()  # b_small/b_big <= 1
        share_big = np.broadcast_to(np.where(bi >= bo, reo, rei) / (rei + reo), shape).ravel()  # equal split
        ratio = g_small / g_big
        # start: the saturated-root estimate where the small contact saturates there, else the equal split
        y_sat = np.polyval(_INVERSE_FIT, np.sqrt(1.0 - b_ratio))
        saturated = (y_sat < g_big) & (g_small * (1.0 - y_sat / g_big) >= EPSILON_SATURATION) & (b_ratio != 1.0)
        y = np.where(saturated, y_sat, g_big * share_big)
        # b_i = b_o: the equal split is the root (the only one unless both saturate) -- kept as is;
        # no spin (S = 0) gives eps = 0; NaN inputs stay NaN
        no_spin = np.broadcast_to((s_tot == 0) & np.isfinite(rb * bi * bo * rei * reo), shape).ravel()
        y = np.where(no_spin, 0.0, np.where(np.isfinite(g_big) & np.isfinite(g_small), y, np.nan))
        active = np.flatnonzero(np.isfinite(y) & (b_ratio != 1.0) & ~no_spin)
        ya = np.minimum(y[active], EPSILON_SATURATION)
        gb, gs, rt, br = g_big[active], g_small[active], ratio[active], b_ratio[active]
        lo = np.zeros_like(ya)
        hi = np.minimum(gb, EPSILON_SATURATION)
        final = np.zeros(ya.shape, dtype=bool)
        for _ in range(max_iterations):
            if active.size == 0:
                break
            # residual and slope over b_big: C_z(eps_big) - (b_small/b_big) C_z(eps_small)
            cb, db = _cz_and_slope(ya)
            cs, ds = _cz_and_slope(gs - rt * ya)
            phi = cb - br * cs
            slope = db + br * rt * ds
            lo = np.where(phi < 0.0, ya, lo)
            hi = np.where(phi > 0.0, ya, hi)
            newton = ya - phi / slope
            ok = (newton >= lo) & (newton <= hi)  # false for a zero slope (inf/NaN step)
            y_new = np.where(ok, newton, 0.5 * (lo + hi))
            step = np.abs(y_new - ya)
            ya = y_new
            # a point is done at round-off, or one step after a Newton step below 1e-9 (quadratic
            # convergence), or after a bisection of a bracket already at round-off
            done = final | (step <= 1e-15)
            final = (ok & (step <= 1e-9)) | (step <= 1e-13)
            if np.any(done):
                y[active[done]] = ya[done]
                keep = ~done
                active, ya, gb, gs, rt, br = active[keep], ya[keep], gb[keep], gs[keep], rt[keep], br[keep]
                lo, hi, final = lo[keep], hi[keep], final[keep]
        y[active] = ya  # not reached in tests: max_iterations exhausted (the last iterate is kept)
        e_small = g_small - ratio * y
        e_small = np.where(no_spin, 0.0, e_small)
    eps_i = np.where(inner_big, y, e_small).reshape(shape)
    eps_o = np.where(inner_big, e_small, y).reshape(shape)
    return np.abs(eps_i), np.abs(eps_o)
