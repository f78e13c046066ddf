"""The whole model against the Table 1 reference values of docs/interpretation.md and the paper's relations."""
import numpy as np
import pytest
from numpy.testing import assert_allclose

from bearingtrade import model
from bearingtrade.mechanics import friction
from bearingtrade.units import NM_PER_OZIN

REL = 1e-3  # the reference values are quoted to 4 significant figures: 0.1 %


def test_table1_total_and_components(table1):
    e = model.evaluate(table1)
    # fails if any reading of interpretation points 1-10 changes
    assert_allclose(e.torque_Nm, 3.825e-3, rtol=REL)
    assert_allclose(e.torque_Nm / NM_PER_OZIN, 0.5417, rtol=REL)
    assert_allclose(e.components_Nm["spin"], 9.783e-4, rtol=REL)
    assert_allclose(e.components_Nm["conformity"], 2.802e-3, rtol=REL)
    assert_allclose(e.components_Nm["hysteresis"], 4.476e-5, rtol=REL)
    assert_allclose(sum(e.components_Nm.values()), e.torque_Nm, rtol=1e-14)


def test_table1_contact_state(table1):
    c = model.evaluate(table1).contact
    assert_allclose(c.ball_load_N, 17.71, rtol=REL)
    assert_allclose(c.compression_parameter, 1.455e-4, rtol=REL)
    assert_allclose(c.semi_major_axis_m, 1.004e-4, rtol=REL)
    assert_allclose(c.semi_minor_axis_inner_m, 4.426e-5, rtol=REL)
    assert_allclose(c.semi_minor_axis_outer_m, 4.671e-5, rtol=REL)
    assert_allclose(c.epsilon, 0.1625, rtol=REL)
    assert_allclose(c.delta, 0.3581, rtol=REL)
    assert_allclose(c.spin_coefficient, 0.1476, rtol=REL)
    assert_allclose(c.conformity_coefficient, 0.06864, rtol=REL)


def test_nondimensional_eq36_equals_dimensional_eq35(table1):
    e = model.evaluate(table1)
    assert_allclose(e.nondimensional_torque, 5.769e-3, rtol=REL)
    via_eq35 = e.torque_Nm / (e.n_balls * e.contact.ball_load_N * table1["ball_radius_m"])
    assert_allclose(e.nondimensional_torque, via_eq35, rtol=1e-12)
    # and over a grid of angles and preloads
    grid = dict(table1, contact_angle_deg=np.linspace(2, 80, 40)[:, None],
                axial_preload_N=np.geomspace(1, 2000, 30)[None, :])
    g = model.evaluate(grid)
    assert_allclose(g.nondimensional_torque, g.torque_Nm / (g.n_balls * g.contact.ball_load_N * 7.8e-4), rtol=1e-11)


def test_eq37_constants_follow_from_hertz_constant():
    assert_allclose(friction.A1_CONSTANT, 1.1447, atol=5e-5)
    assert_allclose(friction.A2_CONSTANT, 0.655, atol=5e-4)
    assert_allclose(friction.A3_CONSTANT, 0.108, atol=1e-3)  # printed 0.108 (rounded up), exact 0.10732
    assert_allclose(friction.A3_CONSTANT, 0.10732, atol=5e-6)


def test_nondimensional_invariance_under_scaling(table1):
    # Eq. 40: T/(n_b P r_b) depends only on the eight groups. Scale all lengths by s and the
    # load by s^2 (K fixed): the nondimensional torque must not change; T scales as s^3.
    e0 = model.evaluate(table1)
    s = 3.7
    scaled = dict(table1, ball_radius_m=table1["ball_radius_m"] * s, groove_radius_m=table1["groove_radius_m"] * s,
                  inner_race_radius_m=table1["inner_race_radius_m"] * s, axial_preload_N=table1["axial_preload_N"] * s**2)
    e1 = model.evaluate(scaled)
    assert_allclose(e1.nondimensional_torque, e0.nondimensional_torque, rtol=1e-12)
    assert_allclose(e1.torque_Nm, e0.torque_Nm * s**3, rtol=1e-12)


def test_literal_and_pure_rolling_variants(table1):
    assert_allclose(model.evaluate(table1, kinematics="literal").torque_Nm, 3.705e-3, rtol=REL)
    # pure rolling: eps = 0. Force it through a zero contact-angle spin by patching eps.
    c = model.contact_state(table1)
    from dataclasses import replace
    from bearingtrade.mechanics import strip
    e1, e2 = strip.slip_bands(0.0)
    cr = strip.conformity_coefficient(e1, e2)
    rolled = replace(c, epsilon=0.0, epsilon_outer=0.0, spin_coefficient=strip.spin_coefficient(e1, e2),
                     conformity_coefficient=cr, conformity_coefficient_outer=cr)
    assert_allclose(sum(model.paper_components(table1, rolled).values()), 3.334e-3, rtol=REL)


def test_measured_breakaway_torque():
    t = friction.breakaway_torque(np.deg2rad(54.2), 0.0118, 0.034)
    assert_allclose(t, 3.191e-3, rtol=REL)
    assert_allclose(t / NM_PER_OZIN, 0.4519, rtol=REL)
    assert_allclose(np.rad2deg(friction.breakaway_angle(t, 0.0118, 0.034)), 54.2, rtol=1e-12)
    assert np.isnan(friction.breakaway_angle(1.0, 0.0118, 0.034))


@pytest.mark.parametrize("fa, ozin", [(55, 0.1839), (110, 0.5417), (220, 1.634), (440, 5.014)])
def test_fig11_values(table1, fa, ozin):
    assert_allclose(model.torque(dict(table1, axial_preload_N=fa)) / NM_PER_OZIN, ozin, rtol=REL)


def test_fig11_monotonic_convex_log_slope(table1):
    fa = np.geomspace(20, 2000, 200)
    t = model.torque(dict(table1, axial_preload_N=fa))
    assert np.all(np.diff(t) > 0)
    lin = np.linspace(20, 2000, 200)
    t_lin = model.torque(dict(table1, axial_preload_N=lin))
    assert np.all(np.diff(t_lin, 2) > 0)  # convex
    slope = np.gradient(np.log(t), np.log(fa))
    # docs/interpretation.md: the log-slope rises from 1.45 (about 20 N) to 1.64 (about 900 N), tending to 5/3
    s20, s900 = np.interp(np.log([20, 900]), np.log(fa), slope)
    assert_allclose([s20, s900], [1.45, 1.64], atol=0.01)
    assert np.all(np.diff(slope) > 0) and np.all(slope < 5 / 3)
    assert np.all(slope < 5 / 3 + 1e-6)


def test_sensitivity_matches_notes(table1):
    t0 = model.torque(table1)
    lo = model.torque(dict(table1, axial_preload_N=99.0)) / t0 - 1
    hi = model.torque(dict(table1, axial_preload_N=121.0)) / t0 - 1
    assert_allclose([lo, hi], [-0.153, 0.163], atol=1.5e-3)
    mu = model.torque(dict(table1, sliding_mu=0.33)) / t0 - 1
    assert_allclose(mu, 0.099, atol=1.5e-3)
    alpha = model.torque(dict(table1, hysteresis_loss_factor=1e-3)) / t0 - 1
    assert_allclose(alpha, 0.012, atol=1e-3)


def test_vectorised_equals_scalar_loop(table1):
    rng = np.random.default_rng(1)
    beta = rng.uniform(3, 60, 300)
    fa = rng.uniform(5, 800, 300)
    vec = model.torque(dict(table1, contact_angle_deg=beta, axial_preload_N=fa))
    scalar = np.array([float(model.torque(dict(table1, contact_angle_deg=float(b), axial_preload_N=float(f))))
                       for b, f in zip(beta, fa)])
    assert_allclose(vec, scalar, rtol=1e-12)


def test_eq37_coefficients_rebuild_eq36(table1):
    from bearingtrade.reporting.reports import torque_report
    from bearingtrade.io.config import load_joint
    r = torque_report(load_joint())
    k, c, nu = r["compression_parameter"], r["conformity_ratio"], 0.3
    x = (k * c / (c - 1) * (1 - nu**2)) ** (1 / 3)
    y = (k * (1 - nu**2)) ** (1 / 3)
    assert_allclose(r["A1"] * x + r["A2"] * x**2 + r["A3"] * y, r["nondimensional_torque"], rtol=1e-12)
    # each term is its dimensional component over n_b P r_b
    scale = 48 * r["ball_load_N"] * 7.8e-4
    assert_allclose(r["A1"] * x, r["components_Nm"]["spin"] / scale, rtol=1e-12)
    assert_allclose(r["A3"] * y, r["components_Nm"]["hysteresis"] / scale, rtol=1e-12)


# ---------------------------------------------------------------- elliptical Hertz variant (beyond the paper)

def test_split_spin_reduces_to_closed_form_for_equal_contacts(table1):
    import spin_oracle
    from bearingtrade.mechanics import strip
    c = model.contact_state(table1)
    beta = np.deg2rad(15.0)
    r_ei, r_eo = strip.effective_radii(7.8e-4, c.conformity_ratio, beta, 8.9e-3, c.outer_contact_radius_m)
    total = np.sin(beta) * (1 / 8.9e-3 + 1 / c.outer_contact_radius_m)
    eps_i, eps_o = spin_oracle.split_spin(total, 7.8e-4, c.semi_major_axis_m, c.semi_major_axis_m, r_ei, r_eo)
    assert_allclose([eps_i, eps_o], [c.epsilon, c.epsilon], rtol=1e-12)


def test_hamrock_brewe_close_to_circular_hertz_for_a_sphere():
    from bearingtrade.mechanics import hertz
    b, a = hertz.elliptical_contact(10.0, 200e9, 0.3, 0.01, 0.01)
    # circular Hertz, sphere of radius r on a flat: a = (3 W r / (4 E*))^(1/3), E* = E / (2 (1 - nu^2))
    exact = np.cbrt(1.5 * 10.0 * 0.01 * (1 - 0.3**2) / 200e9)
    assert_allclose([a, b], exact, rtol=0.03)  # the approximation's stated accuracy


def test_elliptical_variant_table1(table1):
    c = model.evaluate(table1)
    e = model.evaluate(table1, hertz="elliptical")
    # the estimate of b about 37 % larger than the paper's circular formula: confirmed
    assert_allclose(e.contact.semi_major_axis_m / c.contact.semi_major_axis_m, 1.37, atol=0.01)
    # the guess was "about twice the torque"; the Hamrock-Brewe contact gives 1.73x
    assert_allclose(e.torque_Nm / c.torque_Nm, 1.727, atol=0.005)
    # spin equilibrium Eq. 5 holds at the solution: C_z(eps_i) b_i = C_z(eps_o) b_o
    from bearingtrade.mechanics import strip
    s = e.contact
    cz_o = strip.spin_coefficient(*strip.slip_bands(s.epsilon_outer))
    assert_allclose(s.spin_coefficient * s.semi_major_axis_m, cz_o * s.semi_major_axis_outer_m, rtol=1e-9)
    assert_allclose(e.nondimensional_torque, e.torque_Nm / (48 * s.ball_load_N * 7.8e-4), rtol=1e-12)


def test_elliptical_variant_vectorises(table1):
    grid = dict(table1, contact_angle_deg=np.linspace(3, 60, 12)[:, None], axial_preload_N=np.geomspace(5, 800, 9))
    vec = model.torque(grid, hertz="elliptical")
    one = model.torque(dict(table1, contact_angle_deg=grid["contact_angle_deg"][4, 0],
                            axial_preload_N=grid["axial_preload_N"][6]), hertz="elliptical")
    assert vec.shape == (12, 9) and np.all(np.isfinite(vec)) and np.all(vec > 0)
    assert_allclose(vec[4, 6], one, rtol=1e-12)


def test_contact_cache_keeps_the_contact_while_a_friction_input_changes(monkeypatch):
    # a fit of sliding_mu evaluates one contact with a new core each time: the contact is the most recently
    # used entry and must not be the one evicted (it was, every other call: a contact solve each time)
    import importlib
    from bearingtrade.spec import TABLE1
    ev_mod = importlib.import_module("bearingtrade.model.evaluate")
    calls = []
    real = ev_mod.contact_state
    monkeypatch.setattr(ev_mod, "contact_state", lambda *a, **k: calls.append(1) or real(*a, **k))
    cache: dict = {}
    inputs = dict(TABLE1, axial_preload_N=np.array([50.0, 110.0, 220.0]))
    for mu in (0.30, 0.25, 0.20, 0.35, 0.30):
        got = ev_mod.evaluate(dict(inputs, sliding_mu=mu), contact_cache=cache)
        ref = ev_mod.evaluate(dict(inputs, sliding_mu=mu))
        assert np.array_equal(got.torque_Nm, ref.torque_Nm)
    assert len(calls) == 1 + 5  # one solve kept for the five cached calls, plus one per uncached reference
    assert len([k for k in cache if k != "validated"]) == 2


def test_contact_cache_remembers_the_input_check_only_for_the_same_inputs():
    # a fit evaluates one data column many times: its check is remembered, but another column (other
    # values, invalid points elsewhere) must be checked afresh, whatever was remembered before
    from bearingtrade.model import evaluate
    from bearingtrade.spec import TABLE1
    cache: dict = {}
    good = np.array([50.0, 110.0, 220.0])
    bad = np.array([50.0, -1.0, 220.0])  # a negative preload: invalid, NaN there
    a = evaluate(dict(TABLE1, axial_preload_N=good), contact_cache=cache)
    b = evaluate(dict(TABLE1, axial_preload_N=bad), contact_cache=cache)
    c = evaluate(dict(TABLE1, axial_preload_N=good), contact_cache=cache)
    assert a.invalid is None or not a.invalid.any()
    assert b.invalid is not None and b.invalid.tolist() == [False, True, False] and np.isnan(b.torque_Nm[1])
    assert np.all(np.isfinite(c.torque_Nm)) and np.allclose(c.torque_Nm, a.torque_Nm, rtol=0, atol=0)
    fresh = evaluate(dict(TABLE1, axial_preload_N=bad))
    assert np.array_equal(np.isnan(fresh.torque_Nm), np.isnan(b.torque_Nm))
