"""Monte Carlo sampling, propagation and summary; validated on the Table 1 joint.

References: the first-order (delta-method) propagation of GUM (JCGM 100:2008, Eq. 10);
Gauss-Hermite quadrature as an exact reference for one normal input; Conover (1999) 3.2 for
the order-statistic interval; Clopper and Pearson (1934) via scipy.stats.binomtest.
Paper (Todd and Johnson): Table 1 predicts 3.825e-3 N*m, the test measured 3.191e-3 N*m, and the
11.5 % gap is put down to a 10 % uncertainty in preload and friction coefficient.
"""

import math

import numpy as np
import pytest
from scipy import integrate, stats

from bearingtrade.io.config import load_joint
from bearingtrade.errors import BearingtradeError, ConfigError
from bearingtrade.model import evaluate
from bearingtrade.studies import distributions as D
from bearingtrade.studies import uncertainty as U
from jsoncheck import all_finite  # tests/jsoncheck.py, on the path by conftest.py

JOINT = load_joint()
BASE = dict(JOINT.inputs)
MEASURED_NM = 3.191e-3  # r_cg m g sin(54.2 deg), the paper's breakaway test


def torque(draws):
    return evaluate({**BASE, **draws}, **JOINT.model_options).torque_Nm


def dist(key, form):
    return D.parse_distribution(key, form, BASE[key], D.input_range(key))


# ----------------------------------------------------------------------------- sampling

def test_seed_reproduces_and_methods_differ():
    # Same seed, same draws (a reproducible run); another seed or method gives other draws.
    ds = [dist("axial_preload_N", "10%"), dist("sliding_mu", {"dist": "normal", "sd": "5%"})]
    for m in U.METHODS:
        a, b = U.sample(ds, 1000, m, 7), U.sample(ds, 1000, m, 7)
        assert np.array_equal(a.values["sliding_mu"], b.values["sliding_mu"])
        assert not np.array_equal(a.values["sliding_mu"], U.sample(ds, 1000, m, 8).values["sliding_mu"])


@pytest.mark.parametrize("method", ["sobol", "lhs"])
def test_sobol_and_lhs_stratify_every_input(method):
    # With n = 2^12 a scrambled Sobol' sequence (a (0, m, 1)-net in each coordinate) and a Latin
    # hypercube both put exactly one point in each of the n strata [k/n, (k+1)/n) of every
    # input; plain random does not. Fails if the uniforms are not the qmc engines' own.
    n = 4096
    ds = [D.uniform(f"x{i}", 0.0, 1.0) for i in range(5)]
    for seed in range(3):
        v = U.sample(ds, n, method, seed).values
        for x in v.values():
            assert np.array_equal(np.sort(np.floor(x * n)), np.arange(n))
    r = U.sample(ds, n, "random", 0).values["x0"]
    assert np.unique(np.floor(r * n)).size < n


def test_sobol_with_n_not_a_power_of_two_is_a_prefix_and_noted():
    # n = 1000 uses the first 1000 points of a 1024-point scrambled sequence (one stream), and
    # the report names the powers of 2 around it.
    d = [D.uniform("x", 0.0, 1.0)]
    s = U.sample(d, 1000, "sobol", 5)
    full = U.sample(d, 1024, "sobol", 5)
    assert np.array_equal(s.values["x"], full.values["x"][:1000])
    assert any("n = 1000 is not a power of 2" in t and "512 or 1024" in t for t in s.notes)
    assert not any("power of 2" in t for t in full.notes)


def test_uniform_draws_pass_a_ks_test():
    # Random and LHS draws of a normal pass a Kolmogorov-Smirnov test in at least 18 of 20 seeds
    # at the 5 % level (expected 19): the inverse-CDF transform is right.
    d = D.normal("x", 2.0, 3.0)
    for m in ("random", "lhs"):
        p = [stats.kstest(U.sample([d], 500, m, s).values["x"], stats.norm(2, 3).cdf).pvalue for s in range(20)]
        assert sum(pv > 0.05 for pv in p) >= 18


@pytest.mark.parametrize("kwargs, message", [
    (dict(n=1), "must be a whole number >= 2"),
    (dict(n=10.5), "must be a whole number >= 2"),
    (dict(method="halton"), "choose one of sobol, lhs, random"),
])
def test_bad_sampling_options(kwargs, message):
    args = dict(dists=[D.normal("x", 0, 1)], n=100, method="sobol", seed=0)
    args.update(kwargs)
    with pytest.raises(ConfigError, match=message):
        U.sample(**args)
    with pytest.raises(ConfigError, match="given a distribution twice"):
        U.sample([D.normal("x", 0, 1), D.normal("x", 1, 1)], 10)


def test_propagate_is_independent_of_the_chunk_and_takes_dict_outputs():
    ds = [dist("axial_preload_N", "10%"), dist("sliding_mu", "10%")]
    s = U.sample(ds, 1000, "sobol", 1)
    y1 = U.propagate(torque, s)
    y2 = U.propagate(torque, s, chunk=7)
    np.testing.assert_array_equal(y1, y2)
    y3 = U.propagate(lambda d: {"torque_Nm": torque(d), "double": 2 * torque(d)}, s, chunk=64)
    np.testing.assert_array_equal(y3["torque_Nm"], y1)
    np.testing.assert_array_equal(y3["double"], 2 * y1)


# ----------------------------------------------------------------------------- summary

def test_summary_percentiles_match_numpy_and_cis_bracket_them():
    y = np.random.default_rng(0).lognormal(0.0, 0.5, 20001)
    s = U.summarize(y)
    for row in s["percentiles"]:
        assert row["value"] == pytest.approx(np.percentile(y, row["percent"]), rel=1e-14)
        assert row["ci_low"] <= row["value"] <= row["ci_high"]
        assert row["ci_coverage"] >= 0.95
    assert s["mean"] == pytest.approx(y.mean()) and s["sd"] == pytest.approx(y.std(ddof=1))
    assert s["n_failed"] == 0 and s["failed_note"] is None and all_finite(s)


@pytest.mark.parametrize("n, p", [(10, 0.5), (100, 0.05), (1000, 0.00135), (12345, 0.99865), (7, 0.9)])
def test_order_statistic_interval_has_its_coverage(n, p):
    # The reported coverage is the exact binomial one and is at least the level asked for,
    # unless an end is open (l = 0 or u = n + 1).
    lo, hi, cov = U.percentile_ci(n, p, 0.95)
    b = stats.binom(n, p)
    exact = b.cdf(hi - 1) - (b.cdf(lo - 1) if lo >= 1 else 0.0)
    assert cov == pytest.approx(exact, abs=1e-12)
    if lo >= 1 and hi <= n:
        assert cov >= 0.95


def test_percentile_interval_covers_the_true_quantile():
    # Output = a standard normal input. Over 200 seeds the 95 % interval of P5 and P95 covers
    # the true +/-1.6449 in >= 90 % for independent draws (their theory) and for Sobol' and LHS
    # draws (for which the iid interval is claimed to be conservative). Measured (n = 500):
    # random 95.5 / 97.5 %, lhs 100 / 100 %, sobol 100 / 100 %.
    d = [D.normal("x", 0.0, 1.0)]
    z = stats.norm.ppf(0.95)
    for m in ("random", "lhs", "sobol"):
        hits = np.zeros(2)
        for seed in range(200):
            rows = U.summarize(U.sample(d, 500, m, seed).values["x"], percentiles=(5.0, 95.0))["percentiles"]
            hits += [rows[0]["ci_low"] <= -z <= rows[0]["ci_high"], rows[1]["ci_low"] <= z <= rows[1]["ci_high"]]
        assert np.all(hits / 200 >= 0.90), (m, hits / 200)


def test_tail_percentile_from_too_few_draws_is_flagged():
    # P99.865 needs 10 draws beyond it: n >= 7408. With 5000 it is flagged with that number;
    # with 8000 it is not. With 100 draws the interval of P0.135 has no lower order statistic.
    y = np.random.default_rng(1).standard_normal(8000)
    few = {r["percent"]: r for r in U.summarize(y[:5000])["percentiles"]}
    assert "fewer than 10" in few[99.865]["flag"] and "7408 draws" in few[99.865]["flag"]
    assert few[50.0]["flag"] is None
    assert {r["percent"]: r for r in U.summarize(y)["percentiles"]}[99.865]["flag"] is None
    tiny = U.summarize(y[:100])
    row = tiny["percentiles"][0]
    assert row["ci_low"] is None and "left open" in row["flag"] and all_finite(tiny)


def test_failed_draws_are_counted_and_excluded_never_averaged():
    # The model returns NaN on 10 % of the draws: the summary counts them, and every statistic
    # equals that of the other 90 % exactly; nothing in the report is NaN.
    y = np.random.default_rng(2).standard_normal(10000)
    bad = y.copy()
    bad[::10] = np.nan
    s, ref = U.summarize(bad, exceed=[1.0]), U.summarize(y[np.isfinite(bad)], exceed=[1.0])
    assert s["n_failed"] == 1000 and s["n_evaluated"] == 9000 and "1000 of 10000 draws" in s["failed_note"]
    assert s["mean"] == ref["mean"] and s["sd"] == ref["sd"] and s["percentiles"] == ref["percentiles"]
    assert s["exceedance"] == ref["exceedance"] and all_finite(s)
    with pytest.raises(BearingtradeError, match="only 0 of 5 draws"):
        U.summarize(np.full(5, np.nan))


def test_exceedance_is_clopper_pearson():
    # Compared with scipy's exact binomial interval (binomtest), including k = 0.
    y = np.random.default_rng(3).standard_normal(997)
    for t in (-1.0, 0.5, 2.5, 10.0):
        e = U.exceedance(y, t)
        k = int(np.sum(y > t))
        ci = stats.binomtest(k, 997).proportion_ci(0.95, method="exact")
        assert e["count"] == k and e["share"] == k / 997
        assert e["ci_low"] == pytest.approx(ci.low, abs=1e-12) and e["ci_high"] == pytest.approx(ci.high, abs=1e-12)


def test_monte_carlo_reports_checks_and_notes():
    # A [limits]-style check "torque <= 4.0e-3 N*m" fails on the draws above it; the share and
    # the exceedance of the same value agree. The truncated preload is noted.
    ds = [dist("axial_preload_N", {"dist": "normal", "sd": "40%"}), dist("sliding_mu", "10%")]
    r = U.monte_carlo(lambda d: {"torque_Nm": torque(d)}, ds, 4096, seed=4, exceed={"torque_Nm": [4.0e-3]},
                      checks={"torque <= 4 mN*m": lambda o: o["torque_Nm"] <= 4.0e-3}, units={"torque_Nm": "N*m"})
    e = r["outputs"]["torque_Nm"]["exceedance"][0]
    c = r["checks"]["torque <= 4 mN*m"]
    assert c["count"] == e["count"] and c["share"] == e["share"] and 0.2 < c["share"] < 0.6
    assert any("of the normal lies below 0 and was cut" in t for t in r["sample"]["notes"])
    assert all_finite({k: v for k, v in r.items() if k not in ("draws", "values")})


# ----------------------------------------------------------------------------- validation on Table 1

def _gradient(keys):
    t0 = float(torque({}))
    g = {}
    for k in keys:
        h = 1e-5 * BASE[k]
        g[k] = (float(torque({k: BASE[k] + h})) - float(torque({k: BASE[k] - h}))) / (2 * h)
    return t0, g


def _delta_check(keys, form, n=2 ** 12):
    t0, g = _gradient(keys)
    ds = [dist(k, form) for k in keys]
    sd_delta = math.sqrt(sum((g[d.name] * d.sd()) ** 2 for d in ds))
    errs = []
    for seed in range(20):
        y = U.propagate(torque, U.sample(ds, n, "sobol", seed))
        errs.append((y.mean() / t0 - 1, y.std(ddof=1) / sd_delta - 1))
    return np.array(errs)


def test_monte_carlo_matches_the_delta_method_for_1pct_tolerances():
    # GUM first-order propagation, sd = sqrt(sum (df/dx_i sd_i)^2), against Monte Carlo for
    # 1 % (1 sd) normal tolerances on preload, mu, contact angle, hysteresis factor and inner-race
    # radius: mean and sd within 2 % in each of 20 seeds. Measured: mean +0.025 %, sd +0.02 to
    # +0.16 %. Fails if sampling, the inverse CDF or propagation is wrong.
    e = _delta_check(["axial_preload_N", "sliding_mu", "contact_angle_deg", "hysteresis_loss_factor",
                      "inner_race_radius_m"], {"dist": "normal", "sd": "1%"})
    assert np.all(np.abs(e) < 0.02), e


def test_today_1pct_form_on_every_geometry_input_stays_within_2pct():
    # The same with today's "1%" form (uniform +/-1 %, sd 0.577 %) on preload, mu, groove radius
    # (the conformity), contact angle, ball radius, hysteresis and inner-race radius: within 2 %
    # in each of 20 seeds. Measured: mean +0.31 %, sd +1.53 to +1.58 %: the conformity's curvature
    # shows (with 1 % sd normals on the same seven inputs the sd is 6.3-6.9 % above first order).
    e = _delta_check(["axial_preload_N", "sliding_mu", "groove_radius_m", "contact_angle_deg", "ball_radius_m",
                      "hysteresis_loss_factor", "inner_race_radius_m"], "1%")
    assert np.all(np.abs(e) < 0.02), e


def test_conformity_is_too_curved_for_the_delta_method_at_1pct_sd():
    # With a 1 % sd on the groove radius alone, c - 1 = 0.10 varies by ~11 % and the first-order
    # sd is 3.7 % too small. Monte Carlo agrees with an exact Gauss-Hermite quadrature
    # of the model within 0.5 % in each of 20 seeds (24 nodes: 80 would put a node 13 sd out, where the groove
    # is smaller than the ball and the model refuses it), so the gap is the model's curvature, not the
    # sampler. (This is why the 2 % claim holds only for the near-linear inputs or +/-1 % bands.)
    key = "groove_radius_m"
    t0, g = _gradient([key])
    mu, sd = BASE[key], 0.01 * BASE[key]
    x, w = np.polynomial.hermite.hermgauss(24)  # 24 nodes reach +/-8.5 sd: the groove stays larger than the ball
    vals = torque({key: mu + sd * math.sqrt(2) * x})
    m_exact = float(np.sum(w * vals) / math.sqrt(math.pi))
    s_exact = math.sqrt(float(np.sum(w * (vals - m_exact) ** 2) / math.sqrt(math.pi)))
    assert s_exact / (abs(g[key]) * sd) - 1 == pytest.approx(0.037, abs=0.003)
    d = [dist(key, {"dist": "normal", "sd": "1%"})]
    for seed in range(20):
        y = U.propagate(torque, U.sample(d, 2 ** 13, "sobol", seed))
        assert y.mean() == pytest.approx(m_exact, rel=1e-3) and y.std(ddof=1) == pytest.approx(s_exact, rel=5e-3)


def _share_reference(form):
    # T is linear in mu (spin and conformity torques are proportional to mu, hysteresis is not),
    # so P(T <= Tm) = E_P[F_mu(mu*(P))] with mu*(P) = (Tm - T(P, 0)) / (T(P, 1) - T(P, 0)):
    # a one-dimensional quadrature, independent of the sampler.
    dp, dm = dist("axial_preload_N", form), dist("sliding_mu", form)

    def g(u):
        p = float(dp.ppf(u))
        h = float(torque({"axial_preload_N": p, "sliding_mu": 0.0}))
        a = float(torque({"axial_preload_N": p, "sliding_mu": 1.0})) - h
        return float(dm.cdf((MEASURED_NM - h) / a))
    return integrate.quad(g, 0.0, 1.0, limit=200, epsabs=1e-11)[0], [dp, dm]


@pytest.mark.parametrize("form, expected", [
    ("10%", 0.05394),                                  # the default reading: uniform +/-10 %
    ({"dist": "normal", "sd": f"{10 / 3}%"}, 0.002502),  # 10 % read as 3 sd
])
def test_paper_10pct_preload_and_mu_argument_as_a_distribution(form, expected):
    # The paper explains its 11.5 % over-prediction (3.825e-3 vs 3.191e-3 N*m) by 10 % on preload
    # and mu. As distributions, the share of draws at or below the measurement is 5.39 % for
    # uniform +/-10 % (the tool's reading of "10%") and 0.25 % for a normal with sd = 10 %/3.
    # The Monte Carlo share's 95 % interval covers the quadrature value in >= 18 of 20 seeds
    # (measured: 20 of 20 for both). Even the corner (-10 %, -10 %) gives 2.920e-3 N*m.
    ref, ds = _share_reference(form)
    assert ref == pytest.approx(expected, rel=2e-3)
    hits = 0
    for seed in range(20):
        y = U.propagate(torque, U.sample(ds, 2 ** 14, "sobol", seed))
        s = U.share(y <= MEASURED_NM)
        hits += s["ci_low"] <= ref <= s["ci_high"]
        assert s["share"] == pytest.approx(ref, rel=0.25)
    assert hits >= 18


def test_temperature_range_and_fitted_effect_parameter_through_the_model():
    # The thermal_preload effect, F_a = F + s (T - 20 degC), with [conditions] temperature_C =
    # [-20, 60] and s fitted as 0.5 +/- 0.1 N/K (one fitted parameter, a CorrelatedNormal).
    # (1) With s fixed at 0.5 N/K the effective preload is uniform on [90, 130] N, so the torque
    #     draws equal those of a uniform preload drawn from the same uniforms (to rounding).
    # (2) With s uncertain, E[F] = 110 N and var F = E[s^2] E[(T - 20)^2] = 0.26 * 80^2 / 12, sd
    #     11.776 N; over 20 seeds within 4 standard errors.
    from bearingtrade.effects import BUILTIN_EFFECTS, EffectSetting
    eff = BUILTIN_EFFECTS["thermal_preload"]

    def model(d):
        s = d.get("thermal_preload.slope_N_per_K", 0.5)
        ev = evaluate(BASE, effects=[EffectSetting(eff, {"slope_N_per_K": s, "reference_temperature_C": 20.0})],
                      conditions={"temperature_C": d["temperature_C"]})
        return {"torque_Nm": ev.torque_Nm, "preload_N": ev.inputs["axial_preload_N"]}
    temp = D.parse_condition_range("temperature_C", [-20.0, 60.0], D.TEMPERATURE_RANGE_C)
    y = U.propagate(model, U.sample([temp], 2000, "sobol", 9))
    direct = U.propagate(torque, U.sample([D.uniform("axial_preload_N", 90.0, 130.0, D.input_range("axial_preload_N"))],
                                          2000, "sobol", 9))
    np.testing.assert_allclose(y["torque_Nm"], direct, rtol=1e-12)
    slope = D.parse_fitted({"thermal_preload.slope_N_per_K": 0.5}, {"thermal_preload.slope_N_per_K": 0.1})
    sd = math.sqrt(0.26 * 80 ** 2 / 12)
    for seed in range(20):
        out = U.propagate(model, U.sample([temp, slope], 4096, "random", seed))
        f = out["preload_N"]
        assert f.mean() == pytest.approx(110.0, abs=4 * sd / 64)
        assert f.std() == pytest.approx(sd, rel=4 * 0.02)


# ----------------------------------------------------------------------------- held-out faults

def test_few_draws_give_intervals_that_hold_their_estimate_and_have_width():
    # 2 to 9 draws: every percentile's interval holds the percentile itself, and the sd's interval is never
    # zero-width (two draws used to give [sd, sd], since their fourth moment is exactly s^4)
    rng = np.random.default_rng(3)
    for n in range(2, 10):
        for _ in range(20):
            y = rng.lognormal(0.0, 0.3, n)
            r = U.summarize(y, unit="N*m")
            lo, hi = r["sd_ci"]
            assert hi - lo > 0.2 * r["sd"], (n, r["sd_ci"], r["sd"])
            for p in r["percentiles"]:
                assert p["ci_low"] is None or p["ci_low"] <= p["value"], (n, p)
                assert p["ci_high"] is None or p["value"] <= p["ci_high"], (n, p)


def test_truncation_uses_the_models_computable_range():
    # the hysteresis loss factor computes only up to 1 (a whole cycle's energy): a wide lognormal is cut there
    d = D.parse_distribution("hysteresis_loss_factor", {"dist": "lognormal", "sigma_log": 2.5}, 5e-4,
                             D.input_range("hysteresis_loss_factor"))
    assert D.input_range("hysteresis_loss_factor").high == 1.0
    assert float(d.ppf(np.array([1.0 - 1e-12]))[0]) <= 1.0
    with pytest.raises(ConfigError, match="sigma_log = 3"):
        D.parse_distribution("sliding_mu", {"dist": "lognormal", "cv": 1e4}, 0.3, D.input_range("sliding_mu"))


def test_impossible_bearings_and_lost_preload_are_named_in_the_warnings(tmp_path):
    from bearingtrade.reporting.studies import uncertainty_report
    from bearingtrade.io.config import apply_overrides, joint_from_dict
    # a groove tolerance wider than the groove-ball gap: the dropped draws are named as impossible bearings
    j = joint_from_dict({"uncertainty": {"groove_radius_m": 1e-3}})
    r, _ = uncertainty_report(j, 4096, "sobol", 0)
    w = " ".join(r["warnings"])
    assert "impossible bearing" in w and "groove radius not larger than the ball radius" in w
    share = r["torque"]["n_failed"] / r["torque"]["n_draws"]
    assert 0.3 < share < 0.55 and f"({100 * share:.3g} %)" in w
    # thermal preload that removes the whole preload in the cold half of a temperature range
    doc = {"effects": {"thermal_preload": {"slope_N_per_K": 3.0}}, "conditions": {"temperature_C": [-40.0, 80.0]}}
    r, _ = uncertainty_report(joint_from_dict(doc), 4096, "sobol", 0)
    w = " ".join(r["warnings"])
    assert "lose the whole preload" in w
    # the cold end: 110 N + 3 N/K (T - 20) <= 0 below -16.7 degC, 19.4 % of a uniform range -40..80
    lost = float(w.split(" draws (")[1].split(" %")[0]) if "draws (" in w else None
    assert lost is not None and abs(lost - 19.4) < 1.0, w
    # and a single evaluation flags it per point
    from bearingtrade.model.checks import point_flags
    cold = joint_from_dict(apply_overrides(doc, ["conditions.temperature_C=-40"])[0])
    ev = cold.evaluate()
    assert bool(point_flags(ev, cold.inputs["ball_radius_m"])["preload_lost"])
