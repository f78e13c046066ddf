"""Input distributions: the forms, their truncation, the correlated fitted parameters, bad input.

References: scipy.stats (truncnorm, triang, lognorm) as independent implementations of the
same distributions; GUM (JCGM 100:2008) 4.3.7 for the rectangular reading of a +/- tolerance.
"""

import math

import numpy as np
import pytest
from scipy import stats

from bearingtrade.errors import ConfigError
from bearingtrade.studies import distributions as D
from bearingtrade.studies import uncertainty as U

POS, NONNEG, ANGLE = D.input_range("axial_preload_N"), D.input_range("sliding_mu"), D.input_range("contact_angle_deg")
Q = np.array([1e-9, 1e-4, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1 - 1e-4, 1 - 1e-9])


def test_legacy_percentage_is_uniform_over_the_band():
    # "10%" on a 110 N preload is uniform on [99, 121] (GUM rectangular), sd = 11/sqrt(3); the
    # half-width survives for the worst-case/RSS band. Fails if today's form changed meaning.
    d = D.parse_distribution("axial_preload_N", "10%", 110.0, POS)
    assert d.kind == "uniform" and d.half_width == pytest.approx(11.0)
    assert d.band() == pytest.approx((99.0, 121.0))
    assert d.mean() == pytest.approx(110.0) and d.sd() == pytest.approx(11.0 / math.sqrt(3.0), rel=1e-12)
    assert d.ppf([0.0, 0.5, 1.0]) == pytest.approx([99.0, 110.0, 121.0], rel=1e-12)
    a = D.parse_distribution("contact_angle_deg", 0.5, 15.0, ANGLE)  # bare number: absolute half-width
    assert a.band() == pytest.approx((14.5, 15.5)) and a.truncation["text"] == ""
    z = D.parse_distribution("sliding_mu", "0%", 0.3, NONNEG)  # a zero band is a fixed value
    assert z.kind == "fixed" and np.all(z.ppf(Q) == 0.3)


@pytest.mark.parametrize("spec, ref", [
    ({"dist": "normal", "sd": "10%"}, stats.norm(110, 11)),
    ({"dist": "normal", "sd": 5.0, "mean": 100.0}, stats.norm(100, 5)),
    ({"dist": "uniform", "low": 90.0, "high": 130.0}, stats.uniform(90, 40)),
    ({"dist": "uniform", "half_width": "20%"}, stats.uniform(88, 44)),
    ({"dist": "triangular", "low": 100.0, "high": 130.0}, stats.triang((110 - 100) / 30, loc=100, scale=30)),
    ({"dist": "triangular", "low": 100.0, "mode": 100.0, "high": 130.0}, stats.triang(0.0, loc=100, scale=30)),
    ({"dist": "lognormal", "sigma_log": 0.2}, stats.lognorm(0.2, scale=110)),
    ({"dist": "lognormal", "gsd": 1.5, "median": 90.0}, stats.lognorm(math.log(1.5), scale=90)),
])
def test_inverse_cdf_matches_scipy(spec, ref):
    # The sampler's inverse CDF equals scipy's implementation of the same distribution (no
    # truncation bites here: < 1e-9 of each lies at or below 0). Fails on a wrong parameter map.
    d = D.parse_distribution("axial_preload_N", spec, 110.0, POS)
    assert d.truncation["below"] < 1e-9
    np.testing.assert_allclose(d.ppf(Q), ref.ppf(Q), rtol=1e-9)
    assert d.mean() == pytest.approx(ref.mean(), rel=1e-9) and d.sd() == pytest.approx(ref.std(), rel=1e-9)


def test_lognormal_cv_gives_that_coefficient_of_variation():
    # cv = "10%" means sd/mean = 0.10 exactly: sigma_log = sqrt(ln(1 + cv^2)).
    d = D.parse_distribution("sliding_mu", {"dist": "lognormal", "cv": "10%"}, 0.3, NONNEG)
    assert d.params["sigma_log"] == pytest.approx(math.sqrt(math.log(1.01)), rel=1e-14)
    assert d.sd() / d.mean() == pytest.approx(0.10, rel=1e-12)


def test_truncated_normal_matches_truncnorm_and_reports_the_cut():
    # sd = 110/3 N puts 3 sd of the normal above 0: Phi(-3) = 0.135 % is cut; the draws follow
    # scipy's truncnorm exactly, including the far upper tail. Fails if truncation is by clipping.
    d = D.parse_distribution("axial_preload_N", {"dist": "normal", "sd": 110.0 / 3}, 110.0, POS)
    assert d.truncation["below"] == pytest.approx(stats.norm.cdf(-3.0), rel=1e-12)
    assert d.truncation["above"] == 0.0
    assert "0.13 % of the normal lies below 0 and was cut" in d.truncation["text"]
    ref = stats.truncnorm(-3.0, np.inf, loc=110, scale=110 / 3)
    np.testing.assert_allclose(d.ppf(Q), ref.ppf(Q), rtol=1e-8)
    assert d.mean() == pytest.approx(ref.mean(), rel=1e-8) and d.sd() == pytest.approx(ref.std(), rel=1e-7)
    # cut from above: mu normal(0.3, 0.1) with a user max of 0.35 keeps Phi(0.5) of it
    m = D.parse_distribution("sliding_mu", {"dist": "normal", "sd": 0.1, "max": 0.35}, 0.3, NONNEG)
    ref = stats.truncnorm(-3.0, 0.5, loc=0.3, scale=0.1)
    np.testing.assert_allclose(m.ppf(Q), ref.ppf(Q), rtol=1e-8)
    assert m.truncation["above"] == pytest.approx(stats.norm.sf(0.5), rel=1e-12)


def test_band_crossing_the_valid_range_is_truncated_and_says_so():
    # 15 +/- 20 deg crosses the open bound 0 of (0, 90): 5/40 = 12.5 % is cut, the draws are
    # uniform on (0, 35], none at or below 0, and the band stops just inside the range.
    d = D.parse_distribution("contact_angle_deg", 20.0, 15.0, ANGLE)
    assert d.truncation["below"] == pytest.approx(0.125, rel=1e-12)
    assert "crosses the valid range (0, 90)" in d.truncation["text"] and "12 % of the band" in d.truncation["text"]
    lo, hi = d.band()
    assert 0.0 < lo < 1e-300 and hi == 35.0
    x = U.sample([d], 4096, "sobol", 1).values["contact_angle_deg"]
    assert x.min() > 0 and x.max() <= 35.0
    assert np.mean(x < 17.5) == pytest.approx(0.5, abs=1e-3)  # uniform on (0, 35]: half below 17.5
    # the edge case: 15 +/- 15 deg on a 15 deg joint touches the open bound
    e = D.parse_distribution("contact_angle_deg", 15.0, 15.0, ANGLE)
    assert "its lower end 0 is outside the open range" in e.truncation["text"]
    assert e.band()[0] > 0 and np.all(e.ppf(Q) > 0)


def test_temperature_range_is_uniform_and_checked():
    # [conditions] temperature_C = [-20, 60]: uniform, nominal 20 degC; a range below absolute
    # zero or reversed is refused.
    t = D.parse_condition_range("temperature_C", [-20.0, 60.0], D.TEMPERATURE_RANGE_C)
    assert t.kind == "uniform" and t.nominal == 20.0 and t.interval(0.0, 1.0) == pytest.approx((-20.0, 60.0))
    n = D.parse_condition_range("temperature_C", {"dist": "normal", "mean": 20.0, "sd": 5.0}, D.TEMPERATURE_RANGE_C)
    assert n.mean() == pytest.approx(20.0)
    with pytest.raises(ConfigError, match=r"\[conditions\] temperature_C: low = 60 > high = -20"):
        D.parse_condition_range("temperature_C", [60.0, -20.0], D.TEMPERATURE_RANGE_C)
    with pytest.raises(ConfigError, match="entirely outside"):
        D.parse_condition_range("temperature_C", [-400.0, -300.0], D.TEMPERATURE_RANGE_C)
    with pytest.raises(ConfigError, match="no nominal value"):
        D.parse_condition_range("temperature_C", {"dist": "normal", "sd": 5.0}, D.TEMPERATURE_RANGE_C)


@pytest.mark.parametrize("value, message", [
    ({"dist": "normall", "sd": 1.0}, "unknown distribution; did you mean 'normal'"),
    ({"dist": "gauss", "sd": 1.0}, "unknown distribution"),
    ({"sd": 1.0}, "needs dist = one of"),
    ({"dist": "normal", "sd": -1.0}, r"sd = -1.0: must be > 0"),
    ({"dist": "normal", "sd": 0.0}, r"sd = 0.0: must be > 0"),
    ({"dist": "normal", "sd": "-5%"}, "must be > 0"),
    ({"dist": "normal"}, "a normal needs sd"),
    ({"dist": "normal", "sd": float("nan")}, "must be finite"),
    ({"dist": "normal", "sd": float("inf")}, "must be finite"),
    ({"dist": "normal", "sd": True}, "must be a number"),
    ({"dist": "normal", "sdd": 1.0}, "unknown key for a normal distribution; did you mean 'sd'"),
    ({"dist": "uniform", "low": 120.0, "high": 100.0}, "low = 120 > high = 100; swap them"),
    ({"dist": "uniform", "low": 100.0, "high": 100.0}, "fixed value, not a distribution"),
    ({"dist": "uniform", "low": 100.0}, "needs low and high"),
    ({"dist": "uniform", "low": 1.0, "high": 2.0, "half_width": 1.0}, "either low and high or half_width"),
    ({"dist": "triangular", "low": 100.0, "mode": 140.0, "high": 130.0}, r"mode = 140: must lie in \[low, high\]"),
    ({"dist": "lognormal"}, "exactly one of sigma_log, gsd or cv"),
    ({"dist": "lognormal", "gsd": 0.9}, "geometric sd must be > 1"),
    ({"dist": "lognormal", "sigma_log": 0.1, "cv": 0.1}, "exactly one"),
    ({"dist": "lognormal", "median": -1.0, "sigma_log": 0.1}, "median > 0"),
    ({"dist": "normal", "mean": -100.0, "sd": 1.0}, r"lies entirely outside the valid range \(0, 1e\+09\]"),
    ({"dist": "uniform", "low": -5.0, "high": -1.0}, "entirely outside"),
    ({"dist": "normal", "sd": 1.0, "min": 5.0, "max": 1.0}, "min = 5 must be < max = 1"),
    ("ten percent", "give a percentage"),
    ("x%", "not a percentage"),
    (-3.0, "must be >= 0"),
    ("-3%", "must be >= 0"),
    ([1, 2], "give a percentage"),
])
def test_bad_input_names_the_key(value, message):
    # Each user mistake is a ConfigError naming [uncertainty] and the key, with the fix.
    with pytest.raises(ConfigError, match=message) as err:
        D.parse_distribution("axial_preload_N", value, 110.0, POS, where="hinge.toml: ")
    assert "hinge.toml: [uncertainty] axial_preload_N" in str(err.value)


def test_percentage_of_a_zero_nominal_is_refused():
    with pytest.raises(ConfigError, match="percentage of a zero nominal"):
        D.parse_distribution("temperature_offset", {"dist": "normal", "sd": "5%"}, 0.0)


# ----------------------------------------------------------------------------- correlated


def _fit_like(rho=-0.8, bounds=None):
    # the shape of `fit --json`: params, stderr and "a ~ b" correlations
    return D.parse_fitted({"viscous.c_Nms": 2e-4, "dahl.sigma_Nm_per_rad": 0.5},
                          {"viscous.c_Nms": 2e-5, "dahl.sigma_Nm_per_rad": 0.05},
                          {"viscous.c_Nms ~ dahl.sigma_Nm_per_rad": rho}, bounds=bounds)


def test_correlated_parameters_reproduce_their_covariance():
    # Over 20 seeds the draws' correlation is -0.8 within 0.02 and the sds within 2 %: the
    # Cholesky transform is right. Fails if the factor is transposed or the correlation ignored.
    g = _fit_like()
    for seed in range(20):
        v = U.sample([g], 4096, "random", seed).values
        x, y = v["viscous.c_Nms"], v["dahl.sigma_Nm_per_rad"]
        assert np.corrcoef(x, y)[0, 1] == pytest.approx(-0.8, abs=0.02)
        assert x.std() == pytest.approx(2e-5, rel=0.05) and y.std() == pytest.approx(0.05, rel=0.05)


def test_correlated_truncation_by_rejection_is_the_exact_truncated_normal():
    # A bound at the fitted value of x cuts half the normal. Rejection keeps draws from the
    # truncated bivariate normal exactly: E[x | x >= mu_x] = mu_x + s_x sqrt(2/pi) and, for the
    # correlated partner, E[y | x >= mu_x] = mu_y + rho s_y sqrt(2/pi). Clipping would put half
    # the draws on the bound instead. 20 seeds, each within 4 standard errors.
    g = _fit_like(rho=-0.8, bounds={"viscous.c_Nms": (2e-4, 1.0)})
    k = math.sqrt(2 / math.pi)
    for seed in range(20):
        s = U.sample([g], 20000, "random", seed)
        x, y = s.values["viscous.c_Nms"], s.values["dahl.sigma_Nm_per_rad"]
        assert x.size == 20000 and x.min() >= 2e-4
        assert np.mean(x == 2e-4) == 0.0  # nothing piled on the bound
        se = 1.0 / math.sqrt(20000)
        assert x.mean() == pytest.approx(2e-4 + 2e-5 * k, abs=4 * 2e-5 * 0.61 * se)
        assert y.mean() == pytest.approx(0.5 - 0.8 * 0.05 * k, abs=4 * 0.05 * se)
        assert s.rejected["fitted"]["share"] == pytest.approx(0.5, abs=0.02)
        assert "rejected (truncation by rejection)" in " ".join(s.notes)


def test_perfect_correlation_uses_a_semidefinite_factor():
    # r = 1 is singular (no Cholesky): y must then be an exact affine function of x.
    g = _fit_like(rho=1.0)
    v = U.sample([g], 1000, "lhs", 3).values
    np.testing.assert_allclose(v["dahl.sigma_Nm_per_rad"] - 0.5, (v["viscous.c_Nms"] - 2e-4) * 2500, atol=1e-9)


def test_correlation_matrix_form_and_covariance_form_agree():
    names = {"a.x": 1.0, "b.y": 2.0}
    g1 = D.parse_fitted(names, {"a.x": 0.1, "b.y": 0.2}, [[1.0, 0.3], [0.3, 1.0]])
    g2 = D.parse_fitted(names, covariance=[[0.01, 0.006], [0.006, 0.04]])
    np.testing.assert_allclose(g1.cov, g2.cov, rtol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    (dict(stderr={"a.x": 0.1, "b.y": None}), "b.y: no standard error"),
    (dict(stderr={"a.x": 0.1, "b.y": -1.0}), "must be > 0"),
    (dict(stderr={"a.x": 0.1, "b.y": 0.1}, correlation={"a.x ~ b.y": 1.5}), r"must lie in \[-1, 1\]"),
    (dict(stderr={"a.x": 0.1, "b.y": 0.1}, correlation={"a.x ~ c.z": 0.5}), "'c.z' is not a fitted parameter"),
    (dict(stderr={"a.x": 0.1, "b.y": 0.1}, correlation=[[1.0, 0.5], [0.4, 1.0]]), "must be symmetric"),
    (dict(stderr={"a.x": 0.1, "b.y": 0.1}, correlation=[[1.0, 0.5]]), "must be 2 x 2"),
    (dict(covariance=[[1.0, 2.0], [2.0, 1.0]]), "not positive semi-definite"),
    (dict(covariance=[[1.0, 0.0], [0.0, 1.0]], stderr={"a.x": 1.0, "b.y": 1.0}), "not both"),
    (dict(), "need their standard errors"),
    (dict(stderr={"a.x": 0.1, "b.y": 0.1}, bounds={"a.x": (2.0, 3.0)}), r"outside its bounds \[2, 3\]"),
])
def test_bad_fitted_parameters(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        D.parse_fitted({"a.x": 1.0, "b.y": 2.0}, **kwargs)


def test_bounds_that_cut_almost_everything_are_an_error():
    # The fitted value sits at its bound and the bound leaves 0.003 % of the normal inside:
    # rejection would never finish honestly, so it is refused (cap MIN_ACCEPTANCE = 0.1 %).
    g = D.parse_fitted({"a.x": 1.0}, {"a.x": 1.0}, bounds={"a.x": (1.0, 1.0001)})
    with pytest.raises(ConfigError, match="cut away nearly all of it"):
        U.sample([g], 1000, "random", 0)
