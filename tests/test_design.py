"""Issue 11 through the model: exact Hertz in the friction model, the free contact angle, separate
groove radii, the design checks (exact contact whatever the friction uses) and the [limits] margins.

Reference figures: an independent exact Hertz solver for the Table 1 joint (E = 200 GPa, nu = 0.3,
rigid rings) as gathered for the issue; the invariants of Harris's rigid-ring model.
"""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from bearingtrade.errors import ConfigError, InputError
from bearingtrade.io.config import joint_from_dict, joint_to_toml
from bearingtrade.mechanics import hertz, spin, strip
import spin_oracle  # tests/spin_oracle.py, on the path by conftest.py
from bearingtrade.model import design, evaluate, model_warnings, contact_state
from bearingtrade.spec import TABLE1

T1 = dict(TABLE1)
RB = T1["ball_radius_m"]


# ----------------------------------------------------------------------------- exact Hertz in the friction model

def test_table1_torque_with_exact_hertz_through_the_model():
    # the otherwise unchanged Eq. 35 with exact Hertz semi-axes and the Eq. 5 split gives 6.649e-3 N m
    # at Table 1 (issue 11; measured 6.6493e-3), against 3.825e-3 for the paper's circular formulas. A
    # failure means the exact contact or the split is not what the model uses for hertz = "exact".
    t_exact = float(evaluate(T1, hertz="exact").torque_Nm)
    assert_allclose(t_exact, 6.649e-3, rtol=2e-4)
    assert_allclose(float(evaluate(T1).torque_Nm), 3.825e-3, rtol=2e-4)  # the default is the paper's
    # the elliptical (Hamrock-Brewe) variant is within 0.7 % of it
    assert_allclose(float(evaluate(T1, hertz="elliptical").torque_Nm), t_exact, rtol=7e-3)


@pytest.mark.parametrize("hertz_model", ["elliptical", "exact"])
def test_the_models_split_is_the_bisection_split_and_satisfies_eq5(hertz_model):
    # over a (beta x preload) grid the model's Newton split equals the bisection oracle (tests/spin_oracle.py) of the
    # same semi-axes (fails if the model uses another split, or another b at one contact) and meets
    # Eq. 5, b_i C_z(eps_i) = b_o C_z(eps_o)
    beta = np.linspace(3, 60, 20)[:, None]
    load = np.geomspace(1, 2000, 15)[None, :]
    s = contact_state(dict(T1, contact_angle_deg=beta, axial_preload_N=load), hertz=hertz_model)
    b_rad = np.deg2rad(beta)
    r_ei, r_eo = strip.effective_radii(RB, T1["groove_radius_m"] / RB, b_rad, T1["inner_race_radius_m"],
                                       s.outer_contact_radius_m)
    total = np.sin(b_rad) * (1 / T1["inner_race_radius_m"] + 1 / s.outer_contact_radius_m)
    ref_i, ref_o = spin_oracle.split_spin(total, RB, s.semi_major_axis_m, s.semi_major_axis_outer_m, r_ei, r_eo)
    assert_allclose(s.epsilon, ref_i, rtol=1e-9)
    assert_allclose(s.epsilon_outer, ref_o, rtol=1e-9)
    cz_i, _ = spin.spin_coefficient_and_slope(s.epsilon)
    cz_o, _ = spin.spin_coefficient_and_slope(s.epsilon_outer)
    assert_allclose(s.semi_major_axis_m * cz_i, s.semi_major_axis_outer_m * cz_o, rtol=1e-10)


def test_exact_semi_axes_in_the_model_are_the_exact_contacts():
    # hertz = "exact": b and a at each race are mechanics.contact's exact solution (138.09 / 27.817 um at
    # the inner race, Table 1); fails if the model's curvatures differ from the contact module's
    s = contact_state(T1, hertz="exact")
    assert_allclose(s.semi_major_axis_m, 138.09e-6, rtol=1e-4)
    assert_allclose(s.semi_minor_axis_inner_m, 27.817e-6, rtol=1e-4)
    inner, outer = design.contacts(s)
    assert_allclose(inner.semi_axis_transverse_m, s.semi_major_axis_m, rtol=1e-13)
    assert_allclose(outer.semi_axis_rolling_m, s.semi_minor_axis_outer_m, rtol=1e-13)


# ----------------------------------------------------------------------------- contact outputs of each model

def test_contact_outputs_of_every_model_at_table1():
    # p0 = 3P/(2 pi a b), mean = 2 p0/3, dP/d delta = 1.5 P/delta for each model and contact. Exact p0:
    # 2.2011 / 2.0510 GPa (inner/outer, issue 11: 2.20 / 2.05); circular 1.902 GPa (-14 %); Hamrock-Brewe
    # within its 0.7 %-on-the-semi-axes accuracy. A failure is a wrong formula or a model mix-up.
    expected = {"exact": (2.2011e9, 2.0510e9, 3e-4), "elliptical": (2.2011e9, 2.0510e9, 2e-2),
                "circular": (1.902e9, None, 1e-3)}
    for name, (pi, po, tol) in expected.items():
        s = contact_state(T1, hertz=name)
        inner, outer = design.contacts(s)
        assert_allclose(inner.peak_pressure_Pa, pi, rtol=tol)
        if po is not None:
            assert_allclose(outer.peak_pressure_Pa, po, rtol=tol)
        for c in (inner, outer):
            p = s.ball_load_N
            area = math.pi * c.semi_axis_rolling_m * c.semi_axis_transverse_m
            assert_allclose(c.peak_pressure_Pa, 3 * p / (2 * area), rtol=1e-12)
            assert_allclose(c.mean_pressure_Pa, 2 * c.peak_pressure_Pa / 3, rtol=1e-13)
            assert_allclose(c.stiffness_N_per_m, 1.5 * p / c.approach_m, rtol=1e-12)


def test_circular_models_approach_is_the_circular_hertz_formula():
    # the circular model's delta is circular Hertz with the equivalent radius R_e = sqrt(R_x R_y) and
    # contact radius sqrt(a b): delta = a b / R_e (Johnson 1985, Eq. 4.23 with a^2 = a b); fails if the
    # approach is not consistent with the model's own semi-axes
    s = contact_state(dict(T1, axial_preload_N=np.array([20.0, 110.0, 440.0])))
    inner, outer = design.contacts(s)
    cx_i, cy_i, cx_o, cy_o = s.curvatures_m
    for c, cx, cy in ((inner, cx_i, cy_i), (outer, cx_o, cy_o)):
        r_e = 1 / np.sqrt(cx * cy)
        assert_allclose(c.approach_m, c.semi_axis_rolling_m * c.semi_axis_transverse_m / r_e, rtol=1e-12)
    assert_allclose(inner.semi_axis_transverse_m, s.semi_major_axis_m, rtol=1e-13)  # the paper's b (Eq. A3)


# ----------------------------------------------------------------------------- the design checks

def test_table1_design_state_nominal_angle():
    # exact Hertz, 15 deg fixed: p0 2.2011 / 2.0510 GPa; a fixed-angle pair gaps at 2^1.5 F_p exactly
    # (Harris: F_a ~ delta_a^1.5); axial stiffness of the pair twice one bearing's
    d = design.design_state(T1)
    assert d.contact_model == "exact"
    assert_allclose([d.inner.peak_pressure_Pa, d.outer.peak_pressure_Pa], [2.2011e9, 2.0510e9], rtol=3e-4)
    assert_allclose(d.peak_pressure_Pa, 2.2011e9, rtol=3e-4)
    assert_allclose(d.gapping_ratio, 2**1.5, rtol=1e-9)
    assert_allclose(d.axial_stiffness_N_per_m, 2 * d.bearing_axial_stiffness_N_per_m, rtol=1e-14)
    assert_allclose(d.operating_contact_angle_deg, 15.0, rtol=1e-14)
    # the free angle this operating angle implies is below it and loads back to 15 deg
    assert 0 < d.free_contact_angle_deg < 15.0
    back = design.design_state(dict(T1, contact_angle_deg=float(d.free_contact_angle_deg)), "free")
    assert_allclose(back.operating_contact_angle_deg, 15.0, rtol=1e-9)
    assert d.moment_stiffness_Nm_per_rad is None and "bearing_spacing_m" in d.notes[0]


def test_table1_design_state_free_angle():
    # 15 deg taken as the free angle: 18.435 / 21.897 deg at 110 / 440 N, axial stiffness 19.862 N/um one
    # bearing and 39.725 N/um the pair, gapping at 3.806 F_p (issue 11: 18.44 / 21.90 deg, 19.9 / 39.7
    # N/um, ~3.8 F_p). A failure means the model does not use Harris's rigid-ring equilibrium.
    d = design.design_state(dict(T1, axial_preload_N=np.array([110.0, 440.0])), "free")
    assert_allclose(d.operating_contact_angle_deg, [18.435, 21.897], atol=1e-3)
    assert_allclose(d.bearing_axial_stiffness_N_per_m[0], 19.862e6, rtol=1e-4)
    assert_allclose(d.axial_stiffness_N_per_m[0], 39.725e6, rtol=1e-4)
    assert_allclose(d.gapping_ratio[0], 3.806, rtol=1e-3)
    assert_allclose(d.free_contact_angle_deg, 15.0)


def test_design_checks_use_exact_hertz_whatever_the_friction_model():
    # the friction model's hertz does not enter design_state: same numbers for every [model] hertz (the
    # design block of the reports is exact); and design_state(model="circular") gives the paper's p0
    d = design.design_state(T1)
    assert_allclose(design.design_state(T1, model="circular").peak_pressure_Pa, 1.902e9, rtol=1e-3)
    assert d.peak_pressure_Pa > 1.15 * 1.902e9


def test_stiffness_of_the_pair_with_spacing_and_arrangement():
    # with a spacing the moment stiffness exists; DB is stiffer in tilt than DF at the same spacing, the
    # radial stiffness does not depend on the arrangement (Harris; de Mul et al. 1989)
    db = design.design_state(dict(T1, bearing_spacing_m=0.01), arrangement="DB")
    df = design.design_state(dict(T1, bearing_spacing_m=0.01), arrangement="DF")
    assert db.moment_stiffness_Nm_per_rad > df.moment_stiffness_Nm_per_rad > 0
    assert_allclose(db.radial_stiffness_N_per_m, df.radial_stiffness_N_per_m, rtol=1e-14)


def test_validity_warning_uses_the_exact_contact():
    # exact b/r_b reaches 0.3 at 536 N of preload (15 deg), the paper's circular b only at 1391 N: the
    # warning must fire between 530 and 540 N whatever [model] hertz is
    for h in ("circular", "exact"):
        quiet = model_warnings(evaluate(dict(T1, axial_preload_N=530.0), hertz=h), RB)
        loud = model_warnings(evaluate(dict(T1, axial_preload_N=540.0), hertz=h), RB)
        assert not any("b/r_b" in w for w in quiet), h
        assert any("b/r_b" in w and "exact" in w for w in loud), h
    k = hertz.hertz_elastic_constant(200e9, 0.3)
    q = 1391.0 / (24 * math.sin(math.radians(15)))
    assert_allclose(hertz.contact_semi_major_axis(q, k, RB, T1["groove_radius_m"]) / RB, 0.3, rtol=1e-3)


# ----------------------------------------------------------------------------- the free contact angle

def test_free_angle_in_the_friction_model():
    # [model] contact_angle = "free": the friction uses the loaded angle 18.435 deg at 110 N, and the
    # torque falls by 22.0 % (issue 11: -22 %); the contact state records both angles
    nominal = evaluate(T1)
    free = evaluate(T1, contact_angle="free")
    assert_allclose(np.rad2deg(free.contact.contact_angle_rad), 18.435, atol=1e-3)
    assert_allclose(np.rad2deg(free.contact.free_contact_angle_rad), 15.0)
    assert_allclose(float(free.torque_Nm / nominal.torque_Nm) - 1, -0.2196, atol=5e-4)
    # and equals the nominal model evaluated at the loaded angle
    at = evaluate(dict(T1, contact_angle_deg=float(np.rad2deg(free.contact.contact_angle_rad))))
    assert_allclose(free.torque_Nm, at.torque_Nm, rtol=1e-13)


def test_loaded_angle_rises_with_preload_in_the_model():
    # invariant: the operating angle rises monotonically with the preload, from the free angle
    f = np.geomspace(0.1, 2000, 40)
    e = evaluate(dict(T1, axial_preload_N=f), contact_angle="free")
    beta = np.rad2deg(e.contact.contact_angle_rad)
    assert np.all(np.diff(beta) > 0) and beta[0] > 15.0 and beta[0] < 15.2


def test_invalid_array_points_in_the_free_reading_are_marked_not_nan_elsewhere():
    # a negative preload in an array marks that point invalid; the others are finite
    e = evaluate(dict(T1, axial_preload_N=np.array([110.0, -1.0, 440.0])), contact_angle="free")
    assert e.invalid is not None and list(e.invalid) == [False, True, False]
    assert np.all(np.isfinite(e.torque_Nm[[0, 2]]))


# ----------------------------------------------------------------------------- separate groove radii

def test_equal_separate_grooves_change_nothing():
    # groove_radius_inner_m = groove_radius_outer_m = groove_radius_m is the paper's one-groove model, to
    # the last bit, for every Hertz model
    same = dict(T1, groove_radius_inner_m=T1["groove_radius_m"], groove_radius_outer_m=T1["groove_radius_m"])
    for h in ("circular", "elliptical", "exact"):
        assert float(evaluate(same, hertz=h).torque_Nm) == float(evaluate(T1, hertz=h).torque_Nm)


@pytest.mark.parametrize("hertz_model", ["circular", "exact"])
def test_separate_grooves_give_each_contact_its_own_b(hertz_model):
    # f_i = 0.52, f_o = 0.53: b_i from the inner groove, b_o from the outer (circular: Eq. A3 with each
    # groove), spin split by Eq. 5; the paper's Eq. 37 coefficients no longer apply
    rgi, rgo = 0.52 * 2 * RB, 0.53 * 2 * RB
    s = contact_state(dict(T1, groove_radius_inner_m=rgi, groove_radius_outer_m=rgo), hertz=hertz_model)
    assert s.separate_grooves
    if hertz_model == "circular":
        k = hertz.hertz_elastic_constant(200e9, 0.3)
        assert_allclose(s.semi_major_axis_m, hertz.contact_semi_major_axis(s.ball_load_N, k, RB, rgi), rtol=1e-14)
        assert_allclose(s.semi_major_axis_outer_m, hertz.contact_semi_major_axis(s.ball_load_N, k, RB, rgo),
                        rtol=1e-14)
    assert s.semi_major_axis_m > s.semi_major_axis_outer_m  # the tighter inner groove
    cz_i, _ = spin.spin_coefficient_and_slope(s.epsilon)
    cz_o, _ = spin.spin_coefficient_and_slope(s.epsilon_outer)
    assert_allclose(s.semi_major_axis_m * cz_i, s.semi_major_axis_outer_m * cz_o, rtol=1e-10)
    from bearingtrade.model import eq37_coefficients
    assert eq37_coefficients(T1, s) is None


def test_a_groove_not_larger_than_the_ball_is_refused_naming_it():
    # total conformity B <= 0 (here the outer groove equals the ball): InputError naming the key
    with pytest.raises(InputError, match="groove_radius_outer_m"):
        evaluate(dict(T1, groove_radius_outer_m=RB))
    with pytest.raises(ConfigError, match="groove_radius_inner_m"):
        joint_from_dict({"bearing": {"groove_radius_inner_m": 0.7e-3}})


# ----------------------------------------------------------------------------- limits

def limits_joint(**limits):
    return joint_from_dict({"material": {"grade": "440C"}, "limits": limits})


def test_stress_margin_compares_like_with_like():
    # 440C quiet running 2310 MPa is a MEAN Hertz stress: margin = 2310/(2/3 * 2201.1) - 1 = 0.574; an
    # explicit 2.31 GPa peak limit compares with p0: 2.31/2.2011 - 1 = 0.0495 (issue 11's "95 %")
    d = design.design_state(T1)
    j = limits_joint(allowable="quiet")
    (c,) = design.limit_checks(d, j.limits, j.grade)
    assert c.name == "contact_stress" and c.sense == "max" and "mean" in c.basis
    assert_allclose(c.margin, 2310e6 / (2 / 3 * 2.2011e9) - 1, rtol=5e-4)
    j = joint_from_dict({"limits": {"max_contact_pressure_Pa": 2.31e9}})
    (c,) = design.limit_checks(d, j.limits, j.grade)
    assert_allclose(c.margin, 2.31 / 2.2011 - 1, rtol=5e-3) and "peak" in c.basis
    assert bool(c.passes)


def test_stiffness_margin_is_actual_over_required():
    # a minimum: actual/required - 1; 25.69 N/um of the fixed-angle pair against 30 N/um fails by -14 %
    d = design.design_state(T1)
    j = joint_from_dict({"limits": {"min_axial_stiffness_N_per_m": 30e6}})
    (c,) = design.limit_checks(d, j.limits, j.grade)
    assert_allclose(c.margin, float(d.axial_stiffness_N_per_m) / 30e6 - 1, rtol=1e-14)
    assert c.margin < 0 and not bool(c.passes)


def test_launch_load_ball_loads_stress_and_gapping():
    # launch 200 N on the fixed-angle pair preloaded to 110 N: shared (gapping at 311.1 N), the loaded
    # bearing carries more than the preload; 400 N gaps it: one bearing carries all 400 N, margin < 0
    for launch, gapped in ((200.0, False), (400.0, True)):
        lc = design.launch_check(T1, launch)
        assert bool(lc.gapped) is gapped
        assert_allclose(lc.gapping_load_N, 2**1.5 * 110.0, rtol=1e-9)
        assert_allclose(lc.axial_load_1_N - lc.axial_load_2_N, launch, rtol=1e-9)
        j = limits_joint(allowable="quiet", launch_axial_load_N=launch)
        checks = {c.name: c for c in design.limit_checks(design.design_state(T1), j.limits, j.grade, lc)}
        assert set(checks) == {"contact_stress", "launch_contact_stress", "launch_gapping"}
        assert_allclose(checks["launch_gapping"].margin, 2**1.5 * 110.0 / launch - 1, rtol=1e-9)
        assert bool(checks["launch_gapping"].passes) is not gapped
    assert float(lc.axial_load_2_N) == 0 and float(lc.axial_load_1_N) == pytest.approx(400.0)
    assert_allclose(lc.ball_load_1_N, 400.0 / (24 * math.sin(math.radians(15))), rtol=1e-12)


def test_limits_config_errors_name_the_key_and_fix():
    with pytest.raises(ConfigError, match="did you mean '440C'"):
        joint_from_dict({"material": {"grade": "440"}})
    with pytest.raises(ConfigError, match="set \\[material\\] grade"):
        joint_from_dict({"limits": {"allowable": "quiet"}})
    with pytest.raises(ConfigError, match="not both"):
        joint_from_dict({"material": {"grade": "M50"},
                         "limits": {"allowable": "quiet", "max_contact_pressure_Pa": 3e9}})
    with pytest.raises(ConfigError, match="min_axial_stiffness_N_per_m"):
        joint_from_dict({"limits": {"min_axial_stifness_N_per_m": 3e7}})
    with pytest.raises(ConfigError, match="DB"):
        joint_from_dict({"bearing": {"arrangement": "XX"}})
    with pytest.raises(ConfigError, match="contact_angle"):
        joint_from_dict({"model": {"contact_angle": "loaded"}})


def test_design_keys_round_trip_through_toml():
    # every new key is written back and read to the same joint
    raw = {"bearing": {"arrangement": "DF", "bearing_spacing_m": 0.012, "groove_radius_inner_m": 0.81e-3,
                       "groove_radius_outer_m": 0.83e-3},
           "material": {"grade": "52100"}, "model": {"hertz": "exact", "contact_angle": "free"},
           "limits": {"allowable": "non-quiet", "min_axial_stiffness_N_per_m": 2e7, "launch_axial_load_N": 250.0}}
    j = joint_from_dict(raw)
    back = joint_from_dict(joint_to_toml(j))
    for field in ("arrangement", "grade", "limits", "hertz", "contact_angle"):
        assert getattr(back, field) == getattr(j, field), field
    assert dict(back.inputs) == dict(j.inputs)
    assert "groove_radius_inner_m" not in joint_from_dict({}).inputs  # optional: absent unless given
