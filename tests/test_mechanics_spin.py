"""Eq. 5 spin split by safeguarded Newton (mechanics.spin) against the bisection oracle in tests/spin_oracle.py."""
import numpy as np
import pytest
from numpy.testing import assert_allclose

from bearingtrade.mechanics import strip
from bearingtrade.mechanics import contact, spin
import spin_oracle  # tests/spin_oracle.py, on the path by conftest.py

RB, RI, Z = 0.78e-3, 8.9e-3, 24
E_PRIME = contact.effective_modulus(200e9, 0.3)


def spin_inputs(beta_deg, preload, groove=0.86e-3, inner=RI, model="exact"):
    """Inputs of the split for the Table 1 bearing (other grooves/races optional), as model.contact_state."""
    beta = np.deg2rad(beta_deg)
    load = preload / (Z * np.sin(beta))
    ro = inner + 2 * RB * np.cos(beta)
    cy = 1 / RB - 1 / groove
    b_i = contact.point_contact(load, E_PRIME, 1 / RB + 1 / inner, cy, model).semi_axis_transverse_m
    b_o = contact.point_contact(load, E_PRIME, 1 / RB - 1 / ro, cy, model).semi_axis_transverse_m
    r_ei, r_eo = strip.effective_radii(RB, groove / RB, beta, inner, ro)
    total = np.sin(beta) * (1 / inner + 1 / ro)
    return total, RB, b_i, b_o, r_ei, r_eo


def test_spin_coefficient_and_slope_match_strip_and_a_difference_quotient():
    # C_z must be strip's Eq. 26 exactly, and its closed-form slope the derivative (fails if the
    # implicit derivative of the band half-width is wrong); slope is 0 in saturation (Eq. 30)
    eps = np.array([0.0, 0.01, 0.1, 0.2, 0.3, 0.45, 0.49, 0.499, 0.5, 0.7, 3.0])
    cz, slope = spin.spin_coefficient_and_slope(eps)
    assert_allclose(cz, strip.spin_coefficient(*strip.slip_bands(eps)), rtol=1e-14, atol=1e-16)
    h = 1e-6
    inside = eps < 0.5 - h
    numeric = (spin.spin_coefficient_and_slope(eps + h)[0] - spin.spin_coefficient_and_slope(eps - h)[0]) / (2 * h)
    assert_allclose(slope[inside], numeric[inside], rtol=1e-7)
    assert np.all(slope[eps >= 0.5] == 0) and slope[7] < 0.02  # continuous: -> 0 at saturation
    cz_neg, _ = spin.spin_coefficient_and_slope(-eps)
    assert_allclose(cz_neg, -cz, rtol=1e-15)  # C_z is odd in eps


@pytest.mark.parametrize("groove, inner", [(0.86e-3, 8.9e-3), (0.80e-3, 8.9e-3), (1.2e-3, 2.0e-3), (0.79e-3, 3.0e-3)])
@pytest.mark.parametrize("model", ["exact", "hamrock-brewe"])
def test_newton_split_equals_the_bisection_over_a_wide_grid(groove, inner, model):
    # beta 1-89 deg x preload 1e-3-1e4 N, exact or Hamrock-Brewe semi-axes; spin parameters
    # 7e-4 to ~75, with 54-92 % of the outer contacts saturated (eps >= 1/2). Measured agreement
    # 7e-14 relative; a failure means the Newton solve stops early or finds another root.
    beta = np.linspace(1.0, 89.0, 89)[:, None]
    preload = np.geomspace(1e-3, 1e4, 71)[None, :]
    args = spin_inputs(beta, preload, groove, inner, model)
    ref_i, ref_o = spin_oracle.split_spin(*args)
    new_i, new_o = spin.split_spin(*args)
    assert np.mean(ref_o >= 0.5) > 0.3 and ref_o.max() > 10  # the grid does reach saturation
    assert_allclose(new_i, ref_i, rtol=1e-9)
    assert_allclose(new_o, ref_o, rtol=1e-9)


def test_equal_contacts_give_the_closed_form_even_in_saturation():
    # b_i = b_o: Eq. 5 splits the spin equally, eps = (r_b S/b)/(1/r_ei + 1/r_eo)
    # (strip.spin_parameter's closed form), also where both saturate (the bisection then returns
    # the left end of the flat set of roots; the torque is the same)
    beta = np.deg2rad(np.linspace(1, 89, 45))
    total, rb, b_i, _, r_ei, r_eo = spin_inputs(np.rad2deg(beta), 1e-2)
    b = np.geomspace(1e-7, 3e-3, 45)
    eps_i, eps_o = spin.split_spin(total, rb, b, b, r_ei, r_eo)
    closed = (rb * total / b) / (1 / r_ei + 1 / r_eo)
    assert_allclose(eps_i, closed, rtol=1e-13)
    assert_allclose(eps_o, closed, rtol=1e-13)
    assert np.any(closed > 0.5) and np.any(closed < 0.5)


def test_the_split_satisfies_eq5_and_shares_the_total_spin():
    # invariants of the answer: b_i C_z(eps_i) = b_o C_z(eps_o) (Eq. 5) and the shares add up,
    # eps_i b_i/(r_b r_ei) + eps_o b_o/(r_b r_eo) = S
    args = spin_inputs(np.linspace(5, 45, 9)[:, None], np.array([[20.0, 110.0, 440.0]]))
    total, rb, b_i, b_o, r_ei, r_eo = args
    eps_i, eps_o = spin.split_spin(*args)
    cz_i, _ = spin.spin_coefficient_and_slope(eps_i)
    cz_o, _ = spin.spin_coefficient_and_slope(eps_o)
    assert_allclose(b_i * cz_i, b_o * cz_o, rtol=1e-12)
    assert_allclose(eps_i * b_i / (rb * r_ei) + eps_o * b_o / (rb * r_eo), np.broadcast_to(total, eps_i.shape),
                    rtol=1e-12)


def test_table1_exact_split():
    # Table 1 at 110 N, 15 deg with exact semi-axes: the inner contact (larger b, 138.1 um)
    # takes a bit less spin parameter than the outer (136.0 um); both well below saturation
    eps_i, eps_o = spin.split_spin(*spin_inputs(15.0, 110.0))
    ref_i, ref_o = spin_oracle.split_spin(*spin_inputs(15.0, 110.0))
    assert_allclose([eps_i, eps_o], [ref_i, ref_o], rtol=1e-12)
    assert 0.05 < eps_i < eps_o < 0.5


def test_zero_spin_and_nan_inputs():
    # beta = 0 (no spin between the races): both eps are 0; NaN semi-axes give NaN in both outputs
    eps_i, eps_o = spin.split_spin(np.array([0.0, 120.0]), RB, np.array([1e-4, np.nan]), 1e-4, 7e-4, 8e-4)
    assert eps_i[0] == 0 and eps_o[0] == 0
    assert np.isnan(eps_i[1]) and np.isnan(eps_o[1])


# The Table 1 torque with exact semi-axes (6.649e-3 N m) is pinned through the model itself, with
# [model] hertz = "exact": tests/test_design.py::test_table1_torque_with_exact_hertz_through_the_model.
