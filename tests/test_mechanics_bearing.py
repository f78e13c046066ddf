"""Bearing-level mechanics (mechanics.geometry and mechanics.stiffness): loaded angle, stiffness, load sharing, launch contacts."""
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from bearingtrade.mechanics import contact, geometry, stiffness

# Table 1 joint: r_b = 0.78 mm, r_g = 0.86 mm, R_i = 8.9 mm, Z = 24, E = 200 GPa, nu = 0.3
GEOM = geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, groove_radius=0.86e-3)
B15 = np.deg2rad(15.0)


def harris_axial_load(beta, free, geom=GEOM):
    """F_a(beta) of Harris's rigid-ring equilibrium, K(beta) from the exact contacts (scalar)."""
    a = float(geometry.groove_centre_distance(geom))
    k = float(geometry.ball_load_deflection_constant(geom, beta))
    return 24 * k * np.sin(beta) * (a * (np.cos(free) / np.cos(beta) - 1)) ** 1.5


@pytest.mark.parametrize("preload, expected_deg", [(110.0, 18.44), (440.0, 21.90)])
def test_table1_loaded_contact_angle(preload, expected_deg):
    # standards reference (1 %): 15 deg taken as the free angle, rigid rings: 18.44 deg at 110 N,
    # 21.90 deg at 440 N. Measured 18.435 / 21.897 deg.
    beta = geometry.operating_contact_angle(GEOM, B15, preload)
    assert_allclose(np.rad2deg(beta), expected_deg, rtol=1e-2)
    assert_allclose(np.rad2deg(beta), expected_deg, atol=0.01)


@pytest.mark.parametrize("free_deg", [0.0, 1.0, 15.0, 40.0, 80.0])
@pytest.mark.parametrize("load", [1e-3, 1.0, 110.0, 1e4])
def test_loaded_angle_solves_harris_equation_with_k_at_the_loaded_angle(free_deg, load):
    # independent scalar root (brentq) of F_a = Z K(beta) sin(beta) [A (cos bf/cos beta - 1)]^1.5 with
    # K re-evaluated at every beta: the vectorised Newton + fixed point on K must find the same
    free = np.deg2rad(free_deg)
    ref = brentq(lambda b: harris_axial_load(b, free) - load, free + 1e-15, np.pi / 2 - 1e-9, xtol=1e-15)
    assert_allclose(geometry.operating_contact_angle(GEOM, free, load), ref, rtol=1e-11)


def test_loaded_angle_rises_with_preload_from_the_free_angle():
    # invariant: beta = beta_f at zero load and rises monotonically with load; a grid solve equals
    # the point-by-point solve
    free = np.deg2rad(np.array([5.0, 15.0, 30.0]))[:, None]
    loads = np.concatenate([[0.0], np.geomspace(1e-2, 1e4, 60)])[None, :]
    beta = geometry.operating_contact_angle(GEOM, free, loads)
    assert_allclose(beta[:, 0], free[:, 0], rtol=1e-14)
    assert np.all(np.diff(beta, axis=1) > 0)
    assert_allclose(beta[1, 30], geometry.operating_contact_angle(GEOM, float(free[1, 0]), float(loads[0, 30])),
                    rtol=1e-13)


def test_table1_axial_stiffness_free_angle():
    # standards reference (1 %): 19.9 N/um per bearing, 39.7 N/um for the preloaded pair at 110 N,
    # 15 deg free. Measured 19.862 / 39.725 N/um.
    state = stiffness.axial_state(GEOM, B15, 110.0, angle="free")
    assert_allclose(state.axial_stiffness_N_per_m, 19.9e6, rtol=1e-2)
    pair = stiffness.pair_stiffness(GEOM, B15, 110.0, 10e-3, "DB", angle="free")
    assert_allclose(pair.axial_N_per_m, 39.7e6, rtol=1e-2)
    assert_allclose(pair.axial_N_per_m, 2 * state.axial_stiffness_N_per_m, rtol=1e-15)  # opposed: they add


@pytest.mark.parametrize("angle, rtol", [("nominal", 1e-8), ("free", 5e-5)])
def test_axial_stiffness_is_the_derivative_of_the_load_displacement_curve(angle, rtol):
    # dF_a/d delta_a against a central difference of the explicit F_a(delta_a); the free reading
    # neglects dK/d beta in the analytic slope (measured 1.0e-5 at 110 N, 2.1e-5 at 440 N; < 1e-4)
    for load in (20.0, 110.0, 440.0):
        st = stiffness.axial_state(GEOM, B15, load, angle=angle)
        d, h = st.axial_displacement_m, 1e-4 * st.axial_displacement_m
        f_hi, _, _ = stiffness.axial_load_at_displacement(GEOM, B15, d + h, angle)
        f_lo, _, _ = stiffness.axial_load_at_displacement(GEOM, B15, d - h, angle)
        f, b, k = stiffness.axial_load_at_displacement(GEOM, B15, d, angle)
        assert_allclose(f, load, rtol=1e-12)  # the explicit curve inverts the angle solve
        assert_allclose(b, st.contact_angle_rad, rtol=1e-12)
        assert_allclose(st.axial_stiffness_N_per_m, (f_hi - f_lo) / (2 * h), rtol=rtol)
        assert_allclose(k, st.axial_stiffness_N_per_m, rtol=1e-12)


def test_fixed_angle_stiffness_grows_as_cube_root_of_load_and_free_angle_faster():
    # Hertz at a fixed angle: k_a = 1.5 (Z K)^(2/3) sin^(5/3)(beta) F^(1/3), so 1 : 8 : 27 N gives 1 : 2 : 3.
    # With the free angle the angle grows too, and the stiffness grows faster than F^(1/3).
    loads = np.array([10.0, 80.0, 270.0])
    nominal = stiffness.axial_state(GEOM, B15, loads, "nominal").axial_stiffness_N_per_m
    assert_allclose(nominal / nominal[0], [1.0, 2.0, 3.0], rtol=1e-12)
    free = stiffness.axial_state(GEOM, B15, loads, "free").axial_stiffness_N_per_m
    assert free[1] / free[0] > 2.05 and free[2] / free[0] > 3.1


def test_fixed_angle_pair_gaps_at_two_to_the_three_halves_of_the_preload():
    # rigid pair at a fixed angle: F_a ~ delta_a^1.5, bearing 2 unloads at x = delta_p, so the
    # gapping load is F_a(2 delta_p) = 2^(3/2) F_p = 2.828 F_p, whatever the preload and angle
    for beta_deg in (5.0, 15.0, 40.0):
        p = stiffness.pair_under_axial_load(GEOM, np.deg2rad(beta_deg), np.array([1.0, 110.0, 1000.0]), 0.0)
        assert_allclose(p.gapping_load_N / p.preload_N, 2**1.5, rtol=1e-12)


def test_free_angle_pair_gaps_later():
    # standards reference: with 15 deg free, the Table 1 pair gaps at about 3.8 F_p (measured 3.806);
    # the growing angle stiffens the loaded bearing, so it gaps later than 2.83 F_p
    p = stiffness.pair_under_axial_load(GEOM, B15, 110.0, 0.0, angle="free")
    assert_allclose(p.gapping_load_N / 110.0, 3.8, rtol=1e-2)
    assert p.gapping_load_N > 2**1.5 * 110.0


@pytest.mark.parametrize("angle", geometry.ANGLE_READINGS)
def test_load_sharing_under_an_external_axial_load(angle):
    # equilibrium F_1 - F_2 = F_ext while both carry load; F_2 = 0 and F_1 = F_ext once gapped;
    # at F_ext = 0 both carry the preload; the shared loads are continuous through the gap load
    gap = float(stiffness.pair_under_axial_load(GEOM, B15, 110.0, 0.0, angle).gapping_load_N)
    f_ext = np.array([0.0, 50.0, 200.0, gap * 0.999, gap * 1.001, 2000.0])
    p = stiffness.pair_under_axial_load(GEOM, B15, 110.0, f_ext, angle)
    shared = ~p.gapped
    assert list(p.gapped) == [False, False, False, False, True, True]
    assert_allclose(p.axial_load_1_N[shared] - p.axial_load_2_N[shared], f_ext[shared], rtol=1e-10, atol=1e-9)
    assert_allclose(p.axial_load_1_N[0], 110.0, rtol=1e-12)
    assert_allclose(p.axial_load_2_N[0], 110.0, rtol=1e-12)
    assert np.all(p.axial_load_2_N[p.gapped] == 0)
    assert_allclose(p.axial_load_1_N[p.gapped], f_ext[p.gapped], rtol=1e-12)
    assert p.axial_load_2_N[3] < 1e-3 * 110.0  # just below the gap load bearing 2 is almost free
    assert np.all(np.diff(p.axial_load_1_N) > 0) and np.all(np.diff(p.axial_load_2_N) <= 0)
    # the ball loads follow from each bearing's own angle
    assert_allclose(p.ball_load_1_N, p.axial_load_1_N / (24 * np.sin(p.contact_angle_1_rad)), rtol=1e-14)


def test_fixed_angle_load_sharing_follows_the_universal_curve():
    # at a fixed angle F_ext/F_p = (1 + t)^1.5 - (1 - t)^1.5 with t = x/delta_p (hand derivation from
    # F ~ delta^1.5), independent of the bearing
    t = np.linspace(0.0, 0.99, 12)
    ratio = (1 + t) ** 1.5 - (1 - t) ** 1.5
    p = stiffness.pair_under_axial_load(GEOM, B15, 110.0, 110.0 * ratio)
    dp = stiffness.axial_state(GEOM, B15, 110.0).axial_displacement_m
    assert_allclose(p.displacement_m / dp, t, atol=1e-10)
    assert_allclose(p.axial_load_1_N, 110.0 * (1 + t) ** 1.5, rtol=1e-10)
    assert_allclose(p.axial_load_2_N, 110.0 * (1 - t) ** 1.5, rtol=1e-8, atol=1e-9)


def ball_spring_model(angle, arrangement, spacing, preload=110.0, free=B15):
    """Independent 3D rigid-ring model: every ball of both bearings as a spring; stiffness by differences.

    Each ball joins its outer groove centre (fixed in the housing) to its inner groove centre
    (a point of the shaft), along the load line; the shaft is displaced by u_z, u_x or tilted by
    theta_y about the pair centre, and the total force and moment on it are differenced.
    Returns (K_axial, K_radial, K_moment) of the pair.
    """
    st = stiffness.axial_state(GEOM, free, preload, angle)
    beta, q = float(st.contact_angle_rad), float(st.ball_load_N)
    k = float(geometry.ball_load_deflection_constant(GEOM, beta))
    a = float(geometry.groove_centre_distance(GEOM))
    a_loaded = float(st.groove_centre_distance_m)
    rho = 8.9e-3 + 0.78e-3 * np.cos(beta)
    offset = 0.86e-3 - 0.78e-3  # ball centre to inner groove centre, along the load line
    z = 24
    psi = 2 * np.pi * np.arange(z) / z
    e_r = np.stack([np.cos(psi), np.sin(psi), np.zeros(z)], axis=1)
    e_z = np.array([0.0, 0.0, 1.0])
    ns, ps = [], []
    sigma1 = -1.0 if arrangement == "DB" else 1.0  # bearing 1 at +s/2; bearing 2 mirrored
    for zb, sigma in ((spacing / 2, sigma1), (-spacing / 2, -sigma1)):
        n = np.cos(beta) * e_r + sigma * np.sin(beta) * e_z
        ns.append(n)
        ps.append(rho * e_r + zb * e_z + offset * n)
    n, p = np.concatenate(ns), np.concatenate(ps)
    dn0 = (q / k) ** (2 / 3)

    def wrench(u, theta):
        disp = u[None, :] + np.cross(theta[None, :], p)
        if angle == "nominal":  # fixed load lines: approach = preload approach + n.disp
            force = -k * (dn0 + np.sum(n * disp, axis=1))[:, None] ** 1.5 * n
        else:  # a spring between the groove centres that stretches and turns
            d = a_loaded * n + disp
            length = np.linalg.norm(d, axis=1)
            force = -(k * (length - a) ** 1.5 / length)[:, None] * d
        return force.sum(axis=0), np.cross(p + disp, force).sum(axis=0)

    h, ht = 1e-9, 1e-7
    ex, ey, ez, zero = np.eye(3)[0], np.eye(3)[1], np.eye(3)[2], np.zeros(3)
    k_ax = -(wrench(h * ez, zero)[0][2] - wrench(-h * ez, zero)[0][2]) / (2 * h)
    k_rad = -(wrench(h * ex, zero)[0][0] - wrench(-h * ex, zero)[0][0]) / (2 * h)
    k_mom = -(wrench(zero, ht * ey)[1][1] - wrench(zero, -ht * ey)[1][1]) / (2 * ht)
    coupling = -(wrench(h * ex, zero)[1][1] - wrench(-h * ex, zero)[1][1]) / (2 * h)
    return k_ax, k_rad, k_mom, coupling


@pytest.mark.parametrize("angle", geometry.ANGLE_READINGS)
@pytest.mark.parametrize("arrangement", stiffness.ARRANGEMENTS)
@pytest.mark.parametrize("spacing", [0.0, 4e-3, 20e-3])
def test_pair_stiffness_against_an_explicit_ball_spring_model(angle, arrangement, spacing):
    # the closed forms (sums over the balls done by hand) against the explicit 48-ball rigid-ring
    # model with numerical differentiation: agreement to the differencing error; a failure means
    # a wrong lever arm, sign or missing term. The radial/tilt coupling must vanish.
    k_ax, k_rad, k_mom, coupling = ball_spring_model(angle, arrangement, spacing)
    s = stiffness.pair_stiffness(GEOM, B15, 110.0, spacing, arrangement, angle)
    assert_allclose(s.axial_N_per_m, k_ax, rtol=1e-5)
    assert_allclose(s.radial_N_per_m, k_rad, rtol=1e-5)
    assert_allclose(s.moment_Nm_per_rad, k_mom, rtol=1e-5)
    assert abs(coupling) < 1e-6 * np.sqrt(k_rad * abs(k_mom))


def test_moment_stiffness_db_df_and_spacing():
    # DB (load lines diverge) is stiffer in tilt than DF at the same spacing s > 0 (at s = 0 they
    # coincide); at a fixed angle the moment stiffness is Z k_n cos^2(beta) (s/2 + rho tan beta)^2
    # (DB) plus the preload-moment term -Q Z (rho_i cos beta - s sin beta + 2 e sin^2 beta), a
    # parabola in s; a DF pair whose load lines meet on the axis keeps only that small negative term
    s = np.linspace(1e-3, 30e-3, 7)
    db = stiffness.pair_stiffness(GEOM, B15, 110.0, s, "DB")
    df = stiffness.pair_stiffness(GEOM, B15, 110.0, s, "DF")
    assert np.all(db.moment_Nm_per_rad > df.moment_Nm_per_rad)
    st = stiffness.axial_state(GEOM, B15, 110.0)
    kn, q = st.ball_normal_stiffness_N_per_m, st.ball_load_N
    c, t = np.cos(B15), np.sin(B15)
    rho, e = 8.9e-3 + 0.78e-3 * c, 0.08e-3
    expected = 24 * kn * c**2 * (s / 2 + rho * np.tan(B15)) ** 2 - q * 24 * ((rho + e * c) * c - s * t + 2 * e * t**2)
    assert_allclose(db.moment_Nm_per_rad, expected, rtol=1e-12)
    assert_allclose(np.polyfit(s, db.moment_Nm_per_rad, 2)[0], 24 * kn * c**2 / 4, rtol=1e-9)
    crossing = stiffness.pair_stiffness(GEOM, B15, 110.0, 2 * rho * np.tan(B15), "DF")
    s_x = 2 * rho * np.tan(B15)
    assert_allclose(crossing.moment_Nm_per_rad, -q * 24 * ((rho + e * c) * c + s_x * t + 2 * e * t**2), rtol=1e-9)
    assert abs(crossing.moment_Nm_per_rad) < 5e-3 * db.moment_Nm_per_rad[0]
    # free reading: DB still stiffer, and a larger spacing still stiffer
    dbf = stiffness.pair_stiffness(GEOM, B15, 110.0, s, "DB", "free").moment_Nm_per_rad
    dff = stiffness.pair_stiffness(GEOM, B15, 110.0, s, "DF", "free").moment_Nm_per_rad
    assert np.all(dbf > dff) and np.all(np.diff(dbf) > 0)


def test_radial_stiffness_hand_limits():
    # fixed angle, all balls loaded: K_r = Z k_n cos^2(beta) for the pair (Z/2 k_n cos^2 beta per bearing),
    # K_a = 2 Z k_n sin^2(beta), so K_r/K_a = cot^2(beta)/2; independent of arrangement and spacing
    st = stiffness.axial_state(GEOM, B15, 110.0)
    a = stiffness.pair_stiffness(GEOM, B15, 110.0, 0.0, "DB")
    b = stiffness.pair_stiffness(GEOM, B15, 110.0, 25e-3, "DF")
    assert_allclose(a.radial_N_per_m, 24 * st.ball_normal_stiffness_N_per_m * np.cos(B15) ** 2, rtol=1e-14)
    assert_allclose(a.radial_N_per_m / a.axial_N_per_m, 0.5 / np.tan(B15) ** 2, rtol=1e-13)
    assert_allclose(b.radial_N_per_m, a.radial_N_per_m, rtol=1e-15)


def test_launch_contacts():
    # the launch case: preload plus an external axial load; the more loaded bearing's contacts.
    # No launch load: the preload contact itself (2.20 GPa inner at 15 deg nominal, as
    # test_mechanics_contact); the peak grows with the launch load; beyond 2.83 F_p the pair gaps
    # and bearing 1 carries the launch load alone
    launch = stiffness.launch_contacts(GEOM, B15, 110.0, np.array([0.0, 150.0, 300.0, 400.0]))
    assert_allclose(launch.inner.peak_pressure_Pa[0], 2.20e9, rtol=1e-2)
    assert np.all(np.diff(launch.peak_pressure_Pa) > 0)
    assert list(launch.gapped) == [False, False, False, True]
    alone = geometry.ball_contacts(GEOM, B15, 400.0 / (24 * np.sin(B15)))
    assert_allclose(launch.inner.peak_pressure_Pa[3], alone[0].peak_pressure_Pa, rtol=1e-12)
    assert_allclose(launch.peak_pressure_Pa, np.maximum(launch.inner.peak_pressure_Pa, launch.outer.peak_pressure_Pa))
    free = stiffness.launch_contacts(GEOM, B15, 110.0, 0.0, angle="free")
    assert free.inner.peak_pressure_Pa < launch.inner.peak_pressure_Pa[0]  # larger angle, smaller ball load


def test_separate_groove_radii():
    # real bearings differ (f_i ~ 0.52, f_o ~ 0.53 of the ball diameter): A = (f_i + f_o - 1) D, and
    # the conformity of each groove sets its own contact; groove_radius alone means both
    d = 1.56e-3
    g2 = geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, inner_groove_radius=0.52 * d,
                                  outer_groove_radius=0.53 * d)
    assert_allclose(geometry.groove_centre_distance(g2), 0.05 * d, rtol=1e-12)
    same = geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, groove_radius=0.86e-3,
                                    inner_groove_radius=0.86e-3)
    assert_allclose(geometry.groove_centre_distance(same), geometry.groove_centre_distance(GEOM), rtol=1e-15)
    inner, outer = geometry.ball_contacts(g2, B15, 17.7)
    cxi, cyi, cxo, cyo = geometry.contact_curvatures(g2, B15)
    assert_allclose(cyi, 1 / 0.78e-3 - 1 / (0.52 * d), rtol=1e-14)
    assert_allclose(cyo, 1 / 0.78e-3 - 1 / (0.53 * d), rtol=1e-14)
    ref = contact.point_contact(17.7, contact.effective_modulus(200e9, 0.3), cxo, cyo, "exact")
    assert_allclose(outer.peak_pressure_Pa, ref.peak_pressure_Pa, rtol=1e-15)
    # a tighter inner groove (0.52 < 0.551) gives a longer, lower-pressure inner contact than Table 1's
    assert inner.peak_pressure_Pa < geometry.ball_contacts(GEOM, B15, 17.7)[0].peak_pressure_Pa


def test_bad_geometry_and_options():
    # groove not larger than the ball (total conformity B <= 0): a clear error naming the groove;
    # inside arrays, NaN for that element only; unknown readings or arrangements name the choices
    with pytest.raises(ValueError, match="inner_groove_radius"):
        geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, inner_groove_radius=0.78e-3,
                                 outer_groove_radius=0.86e-3)
    with pytest.raises(ValueError, match="groove_radius"):
        geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3)
    with pytest.raises(ValueError, match="balls_per_bearing"):
        geometry.bearing_geometry(0.78e-3, 8.9e-3, 2, 200e9, 0.3, groove_radius=0.86e-3)
    arr = geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, groove_radius=np.array([0.86e-3, 0.70e-3]))
    beta = geometry.operating_contact_angle(arr, B15, 110.0)
    assert np.isfinite(beta[0]) and np.isnan(beta[1])
    with pytest.raises(ValueError, match="angle"):
        stiffness.axial_state(GEOM, B15, 110.0, angle="loaded")
    with pytest.raises(ValueError, match="arrangement"):
        stiffness.pair_stiffness(GEOM, B15, 110.0, 0.01, "tandem")
    with pytest.raises(ValueError, match="preload"):
        stiffness.pair_under_axial_load(GEOM, B15, -5.0, 10.0)
    with pytest.raises(ValueError, match="contact_angle"):
        stiffness.axial_state(GEOM, np.pi / 2, 110.0)


def test_zero_load_and_zero_free_angle():
    # no load: the angle stays at the free angle (also 0, a deep-groove bearing with no clearance),
    # the ball load and the stiffness are 0 (Hertz: k ~ F^(1/3)); a zero free angle under load
    # still gives a finite angle (t ~ beta^2/2)
    s = stiffness.axial_state(GEOM, np.array([0.0, 0.0, 0.2]), np.array([0.0, 10.0, 0.0]), "free")
    assert_allclose(s.contact_angle_rad[[0, 2]], [0.0, 0.2], atol=1e-15)
    assert list(s.ball_load_N[[0, 2]]) == [0.0, 0.0] and list(s.axial_stiffness_N_per_m[[0, 2]]) == [0.0, 0.0]
    assert 0.05 < s.contact_angle_rad[1] < 0.2 and np.isfinite(s.axial_stiffness_N_per_m[1])
