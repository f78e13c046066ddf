"""Residual-structure tests (bearingtrade.fitting.structure) on synthetic residuals with fixed seeds.

Statistical claims run over many seeds; each bound says in its comment what binomial
reasoning sets it and what a failure would mean.
"""
import json
import math

import numpy as np
import pytest

from bearingtrade.fitting.structure import (
    holm_adjust, interaction_test, kruskal_test, periodogram_test, residual_structure, serial_correlation,
    sweep_groups)
from bearingtrade.fitting.structure.kernels import _levels

ALPHA = 0.01


def _layouts(rng):
    """Designs of 30, 180 and 1000 rows: a grid with replicates, uneven angles, one turn, a big mixed design."""
    temps5 = np.tile(np.repeat(np.linspace(-20, 60, 5), 2), 3)
    temps30 = np.tile(np.repeat(np.linspace(-40, 60, 30), 2), 3)
    return {
        "grid30_replicates": {"axial_preload_N": np.repeat([60.0, 110.0, 160.0], 10), "temperature_C": temps5},
        "uneven30": {"rotation_deg": np.sort(rng.uniform(0, 360, 30)), "temperature_C": rng.uniform(0, 40, 30)},
        "turn180": {"rotation_deg": np.arange(0, 360, 2.0), "axial_preload_N": np.full(180, 110.0)},
        "grid180_replicates": {"axial_preload_N": np.repeat([60.0, 110.0, 160.0], 60), "temperature_C": temps30},
        "mixed1000": {"rotation_deg": rng.uniform(0, 720, 1000),
                      "temperature_C": rng.choice(np.linspace(-20, 60, 10), 1000),
                      "axial_preload_N": rng.choice([50.0, 100.0, 150.0, 200.0], 1000),
                      "speed_deg_s": rng.uniform(0.1, 10, 1000)},
    }


def _family_false_alarms(noise, seeds=200):
    hits = {}
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        for name, cols in _layouts(rng).items():
            n = len(next(iter(cols.values())))
            rep = residual_structure(cols, noise(rng, n), family_alpha=ALPHA)
            hits[name] = hits.get(name, 0) + rep.any_significant
    return hits


@pytest.mark.parametrize("noise", [lambda rng, n: rng.standard_normal(n), lambda rng, n: rng.standard_t(5, n)],
                         ids=["gaussian", "student_t5"])
def test_white_noise_family_false_alarm_rate_is_controlled(noise):
    # 5 to 15 tests per data set, each at the Holm-adjusted level. If the family-wise rate were
    # the nominal 0.01, P(>= 7 of 200) = 0.005 per layout and P(> 20 of 1000) = 0.002 pooled, so a
    # failure means the control (Holm, or one test's p-value) is broken. Without control (each of
    # ~10 tests at 0.01) the rate would be ~0.1: 20 of 200.
    hits = _family_false_alarms(noise)
    assert all(h <= 6 for h in hits.values()), hits           # <= 0.03 per layout
    assert sum(hits.values()) <= 20, hits                      # <= 0.02 over all 1000 runs


def _ripple24(seed):
    rng = np.random.default_rng(seed)
    phi = np.arange(0.0, 360.0, 2.0)                           # one turn every 2 deg: 180 rows
    # 8 % torque ripple at 2 % noise: 4 noise sd; the unit is unknown to the tests (scale 0.02)
    return phi, 0.02 * (4.0 * np.sin(np.deg2rad(24 * phi)) + rng.standard_normal(phi.size))


def _get(rep, test, column=None):
    found = [f for f in rep.findings if f["test"] == test and (column is None or column in f["columns"])]
    assert len(found) == 1, (test, column, rep.skipped)
    return found[0]


def test_24_per_turn_ripple_is_found_by_periodogram_and_serial_test():
    # Quantile bins of 36 deg hold 2.4 periods each, so Kruskal-Wallis averages this ripple away;
    # the periodogram and the serial test must not. >= 19/20 seeds; a failure means the grid, the
    # FAP or the serial statistic lost its power (the false "within noise" verdict).
    found = serial = 0
    for seed in range(20):
        phi, r = _ripple24(seed)
        rep = residual_structure({"rotation_deg": phi, "axial_preload_N": np.full(phi.size, 110.0)}, r)
        p = _get(rep, "periodogram")
        if p["significant"] and abs(p["period_deg"] - 15.0) <= 0.3 and round(p["cycles_per_turn"]) == 24:
            found += 1
        assert 3.0 < p["amplitude_noise_sd"] < 5.5                  # planted 4 noise sd
        assert p["amplitude"] == pytest.approx(0.08, rel=0.15)       # in r units (0.02 x 4)
        s = _get(rep, "serial")
        serial += s["significant"]
        # lag-1 of 4 sin(24 phi) + noise: cos(48 deg) x 8/9 = 0.59 (scores: a little lower); noise: +/-0.075
        assert 0.4 < s["lag1"] < 0.75 and abs(s["lag1_null_sd"] - 1 / math.sqrt(180)) < 0.01
    assert found >= 19 and serial >= 19, (found, serial)
    assert "repeats every 15.0 deg of rotation_deg, 24 times per turn" in p["sentence"], p["sentence"]
    assert _get(rep, "kruskal")["p_value"] > 1e-3  # the bins really do hide it (why this module exists)


def test_two_per_turn_ripple_over_36_rows_is_found():
    # The design of tests/test_analysis.py: 36 angles tiled twice, a 4e-4 N*m ripple on 3.8e-3 N*m
    # with 2 % relative noise; the residual is the relative error (unknown scale). >= 19/20.
    rot = np.tile(np.linspace(5, 360, 36), 2)
    hits = 0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        predicted = np.full(rot.size, 3.8e-3)
        measured = (predicted + 4e-4 * np.sin(np.deg2rad(2 * rot))) * (1 + 0.02 * rng.standard_normal(rot.size))
        rep = residual_structure({"rotation_deg": rot, "axial_preload_N": np.full(rot.size, 110.0)},
                                 (measured - predicted) / measured)
        p = _get(rep, "periodogram")
        hits += p["significant"] and round(p["cycles_per_turn"]) == 2 and abs(p["period_deg"] - 180) < 10
    assert hits >= 19, hits


def _interaction_data(seed, c=1.5):
    rng = np.random.default_rng(seed)
    temperature = np.tile(np.repeat(np.linspace(-20, 60, 10), 2), 3)   # 10 temperatures, duplicates
    preload = np.repeat([60.0, 110.0, 160.0], 20)                       # 3 preloads
    # (T - 20)(F - 110): zero mean over T at each F and over F at each T, so no main effect
    r = c * (temperature - 20) / 40 * (preload - 110) / 50 + rng.standard_normal(temperature.size)
    return {"temperature_C": temperature, "axial_preload_N": preload}, r


def test_temperature_by_preload_interaction_found_where_one_column_tests_see_nothing():
    # The mu(T) case leaves a residual like (T - 20)(F - 110). Noncentrality of the product
    # term: 1.5^2 x 16.3 = 37, power ~0.99 at the Holm level, so >= 19/20; Kruskal-Wallis on either
    # column has no main effect to see, so it must stay quiet in most seeds (>= 16/20).
    hits = quiet = 0
    for seed in range(20):
        cols, r = _interaction_data(seed)
        rep = residual_structure(cols, r)
        f = _get(rep, "interaction")
        hits += f["significant"]
        kw = [_get(rep, "kruskal", c)["significant"] for c in cols]
        quiet += not any(kw)
        if f["significant"] and not any(kw):
            assert "jointly" in f["sentence"] and "not on either alone" in f["sentence"], f["sentence"]
        # planted coefficient per sd x sd: 1.5 x sd(u) x sd(v) = 0.78, standard error 1/sqrt(60) = 0.13
        assert f["coefficient"] == pytest.approx(1.5 * np.std((np.linspace(-20, 60, 10) - 20) / 40)
                                                 * np.std(np.array([-1.0, 0.0, 1.0])), abs=0.4)
    assert hits >= 19 and quiet >= 16, (hits, quiet)


def test_interaction_not_faked_by_a_curved_main_effect():
    # A strong quadratic temperature effect on a scattered (non-grid) design: the cubic main-effect
    # basis must absorb it, not the product term. At alpha 0.01, P(>= 5 of 100) = 0.003 if calibrated.
    false = 0
    for seed in range(100):
        rng = np.random.default_rng(seed)
        t = rng.uniform(-1, 1, 80)
        f = t + 0.5 * rng.uniform(-1, 1, 80)                            # correlated with t
        r = 3.0 * t**2 + rng.standard_normal(80)
        got = interaction_test(t, f, r)
        false += got["p_value"] < 0.01
    assert false <= 4, false


def test_two_gross_rows_fake_no_ripple_and_no_serial_correlation():
    # Two adjacent rows at +10 sd (the outliers): normal scores cap their weight, so neither
    # the periodogram nor the serial test may fire. If those tests were calibrated at 0.01 after
    # Holm, P(>= 5 of 200) = 0.05; measured 0. Failure: outliers read as structure.
    fired = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        r = rng.standard_normal(180)
        i = rng.integers(0, 179)
        r[i:i + 2] += 10.0
        rep = residual_structure({"rotation_deg": np.arange(0, 360, 2.0)}, r)
        fired += any(f["test"] in ("serial", "periodogram") for f in rep.significant)
    assert fired <= 4, fired


def test_periodogram_false_alarm_probability_is_calibrated():
    # On white noise, P(FAP < q) should be q. 400 seeds: binomial sd sqrt(q(1-q)/400) = 0.011 at
    # q = 0.05, 0.020 at q = 0.2; the bounds are 3 sd. Too many small FAPs would mean false
    # ripples; far too few, a test that can never fire. Even and uneven sampling, both.
    for make in (lambda rng: np.arange(0, 360, 2.0), lambda rng: rng.uniform(0, 360, 60)):
        faps = []
        for seed in range(400):
            rng = np.random.default_rng(seed)
            phi = make(rng)
            faps.append(periodogram_test(phi, rng.standard_normal(phi.size))["p_value"])
        faps = np.array(faps)
        assert abs(np.mean(faps < 0.05) - 0.05) <= 0.033, np.mean(faps < 0.05)
        assert abs(np.mean(faps < 0.2) - 0.2) <= 0.06, np.mean(faps < 0.2)


def test_serial_null_moments_match_simulation_on_a_grid_with_replicates():
    # Exact Gaussian-null mean and sd of the pooled lag-1 statistic (Durbin & Watson 1950 moments):
    # over 400 seeds the simulated mean must sit within 3 standard errors of the formula and the sd
    # within 10 %; and P(p < 0.05) within 3 binomial sd (0.033) of 0.05. Failure: a wrong trace
    # formula, or replicates/centering biasing the statistic.
    temperature = np.tile(np.repeat(np.linspace(-40, 60, 20), 2), 3)
    preload = np.repeat([60.0, 110.0, 160.0], 40)
    groups, names = sweep_groups(_levels(temperature), [("axial_preload_N", _levels(preload))])
    assert names == ["axial_preload_N"]
    lags, ps = [], []
    for seed in range(400):
        got = serial_correlation(temperature, np.random.default_rng(seed).standard_normal(120), groups)
        lags.append(got["lag1"])
        ps.append(got["p_value"])
    lags = np.array(lags)
    assert got["points"] == 60 and got["sweeps"] == 3 and got["pairs"] == 57
    assert abs(lags.mean() - got["lag1_null_mean"]) < 3 * got["lag1_null_sd"] / math.sqrt(400)
    assert lags.std() == pytest.approx(got["lag1_null_sd"], rel=0.10)
    assert abs(np.mean(np.array(ps) < 0.05) - 0.05) <= 0.033


def test_replicates_neither_fake_nor_hide_serial_correlation():
    # A residual offset per temperature that is white across temperatures (lack of fit with no
    # order), read three times each: rows sorted by temperature have lag-1 ~0.6 (replicates next to
    # each other), but the collapsed statistic sees white noise. P(p < 0.01) <= 0.03 over 200 seeds
    # (binomial: P(>= 7 | 0.01) = 0.005). Failure: ties faking correlation.
    x = np.repeat(np.linspace(0, 100, 40), 3)
    fake, naive = 0, []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        r = np.repeat(rng.standard_normal(40), 3) + 0.3 * rng.standard_normal(120)
        fake += serial_correlation(x, r)["p_value"] < 0.01
        naive.append(np.corrcoef(r[1:], r[:-1])[0, 1])
    assert fake <= 6, fake
    assert np.mean(naive) > 0.5  # the trap the collapse avoids
    # and the row order of replicates changes nothing (it cannot hide anything either)
    rng = np.random.default_rng(7)
    r = 2.0 * np.sin(x / 8) + rng.standard_normal(120)
    perm = rng.permutation(120)
    a, b = serial_correlation(x, r), serial_correlation(x[perm], r[perm])
    assert a["lag1"] == pytest.approx(b["lag1"], abs=1e-12) and a["p_value"] == pytest.approx(b["p_value"], rel=1e-9)
    assert a["p_value"] < 1e-5  # a smooth ripple along x under the replicates is found (z ~ 5)


def test_serial_order_is_within_preload_sweeps():
    # A residual smooth along temperature whose sign flips with preload (zero at the middle one): it
    # cancels in the pooled temperature groups (Kruskal-Wallis quiet in most seeds) but two of the
    # three preload sweeps are strongly serially correlated (pooled z ~ 5). >= 19/20 found, sweeps named.
    temperature = np.tile(np.linspace(-40, 60, 40), 3)
    preload = np.repeat([60.0, 110.0, 160.0], 40)
    found = quiet = 0
    for seed in range(20):
        r = 2.5 * np.sin(2 * np.pi * temperature / 50) * (preload - 110) / 50 \
            + np.random.default_rng(seed).standard_normal(120)
        rep = residual_structure({"temperature_C": temperature, "axial_preload_N": preload}, r)
        s = _get(rep, "serial", "temperature_C")
        assert s["grouped_by"] == ["axial_preload_N"]
        found += s["significant"]
        quiet += not _get(rep, "kruskal", "temperature_C")["significant"]
    assert found >= 19 and quiet >= 16, (found, quiet)
    assert "within groups of axial_preload_N" in s["sentence"]


def test_fft_periodogram_matches_scipy_lombscargle():
    # The FFT evaluation on 4096 angle bins against scipy's direct generalised Lomb-Scargle
    # (floating mean) on the exact angles: the peak power agrees to 0.5 % and the period to 0.5 %.
    # Failure: a wrong sum, sign or normalization in the FFT path.
    from scipy.signal import lombscargle
    import inspect
    if "floating_mean" not in inspect.signature(lombscargle).parameters:  # the reference only, not the library
        pytest.skip("scipy's floating-mean Lomb-Scargle, the reference here, needs scipy >= 1.15")
    rng = np.random.default_rng(3)
    phi = np.sort(rng.uniform(0, 300, 150))
    r = np.sin(2 * np.pi * phi / 23.0) + rng.standard_normal(150)
    got = periodogram_test(phi, r, unit="deg")
    from scipy.special import ndtri
    from scipy.stats import rankdata
    scores = ndtri((rankdata(r) - 0.375) / (150 + 0.25))
    x = (phi - phi[0]) / (phi[-1] - phi[0])  # the quadratic trend in the angle is removed first
    scores = scores - np.polyval(np.polyfit(x, scores, 2), x)
    f = np.linspace(1.8 / (phi[-1] - phi[0]), 1 / got["shortest_period_searched"], 20000)
    ref = lombscargle(phi, scores - scores.mean(), 2 * np.pi * f, floating_mean=True, normalize=True)
    assert got["statistic"] == pytest.approx(ref.max(), rel=5e-3)
    assert got["period"] == pytest.approx(1 / f[np.argmax(ref)], rel=5e-3)
    assert got["period"] == pytest.approx(23.0, rel=0.02)


def test_kruskal_matches_scipy_on_bins_and_levels():
    # Same groups as before (values <= 10, else 10 quantile bins), same H and p as scipy.stats.kruskal.
    # Failure: the Kruskal-Wallis test of the residual changed its grouping or its statistic.
    from scipy import stats
    rng = np.random.default_rng(0)
    x = np.linspace(0, 360, 90)
    r = np.sin(np.deg2rad(x)) + 0.2 * rng.standard_normal(90)
    edges = np.quantile(x, np.linspace(0, 1, 11))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 9)
    ref = stats.kruskal(*[r[idx == g] for g in range(10)])
    new = kruskal_test(x, r)
    assert new["p_value"] == pytest.approx(ref.pvalue, rel=1e-9)
    assert new["spearman_rho"] == pytest.approx(stats.spearmanr(x, r).statistic, abs=1e-12)
    levels = np.repeat([1.0, 2.0, 3.0], 10)
    r2 = np.round(rng.standard_normal(30), 1)                   # ties in r
    ref = stats.kruskal(*[r2[levels == v] for v in (1.0, 2.0, 3.0)])
    got = kruskal_test(levels, r2)
    assert got["statistic"] == pytest.approx(ref.statistic, rel=1e-10)
    assert got["p_value"] == pytest.approx(ref.pvalue, rel=1e-10)


def test_holm_adjustment_values():
    # Holm 1979: sorted p x (m, m-1, ...), made monotone. Hand-computed.
    got = holm_adjust([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(got, [0.03, 0.06, 0.06, 0.02])
    assert holm_adjust([]).size == 0
    np.testing.assert_allclose(holm_adjust([0.5, 0.9]), [1.0, 1.0])


def test_studentized_tests_do_not_depend_on_the_residual_scale():
    # Every p-value is invariant to a common scale (unknown sigma) and to the sign convention of the
    # residual (measured - predicted or predicted - measured); sigma_known changes only the unit of
    # amplitudes. Failure: a test silently assuming unit variance, or a one-sided test.
    phi, r = _ripple24(4)
    cols = {"rotation_deg": phi, "temperature_C": np.tile(np.linspace(0, 40, 6), 30)}
    a = residual_structure(cols, r).findings
    for other in (1e3 * r, -r):
        b = residual_structure(cols, other).findings
        for fa, fb in zip(a, b):
            assert (fa["test"], fa["columns"]) == (fb["test"], fb["columns"])
            assert fa["p_value"] == pytest.approx(fb["p_value"], rel=1e-6, abs=1e-300)
    p_known = _get(residual_structure(cols, r / 0.02, sigma_known=True), "periodogram")
    assert p_known["amplitude_noise_sd"] == p_known["amplitude"]


@pytest.mark.parametrize("n", [0, 1, 2, 5])
def test_tiny_data_run_nothing_meaningless_and_never_raise(n):
    # With 0-5 rows no test can say anything: none is run, each is listed with its reason.
    rng = np.random.default_rng(n)
    cols = {"rotation_deg": np.linspace(0, 350, n), "temperature_C": rng.uniform(0, 40, n)}
    rep = residual_structure(cols, rng.standard_normal(n))
    assert rep.findings == [] and not rep.any_significant
    assert rep.skipped and all(s["reason"] for s in rep.skipped)
    json.dumps(rep.to_dict(), allow_nan=False)


@pytest.mark.parametrize("resid", [np.zeros(40), np.full(40, 2.5), 1.0 + 1e-15 * np.arange(40)],
                         ids=["zeros", "constant", "round-off"])
def test_constant_residual_gives_no_test(resid):
    # A residual with no spread has no structure; ranking round-off would invent some.
    rep = residual_structure({"rotation_deg": np.linspace(0, 350, 40), "temperature_C": np.repeat([0.0, 20.0], 20)},
                             resid)
    assert rep.findings == []
    assert "constant" in rep.skipped[-1]["reason"]
    json.dumps(rep.to_dict(), allow_nan=False)


def test_constant_and_bad_columns_are_skipped_with_reasons():
    rng = np.random.default_rng(2)
    r = rng.standard_normal(40)
    r[3] = np.nan                                               # dropped and counted
    rep = residual_structure({"rotation_deg": np.linspace(0, 350, 40), "axial_preload_N": np.full(40, 110.0),
                              "label": ["a"] * 40, "gap": np.r_[np.inf, np.ones(39)]}, r)
    reasons = {s["columns"][0]: s["reason"] for s in rep.skipped if s["test"] == "all"}
    assert "does not vary" in reasons["axial_preload_N"] and "110" in reasons["axial_preload_N"]
    assert "not numeric" in reasons["label"] and "non-finite" in reasons["gap"]
    assert rep.n_rows == 39 and rep.dropped_rows == 1
    assert {f["test"] for f in rep.findings} == {"kruskal", "serial", "periodogram"}
    with pytest.raises(ValueError, match="temperature_C"):
        residual_structure({"temperature_C": np.ones(3)}, np.ones(4))


def test_uneven_and_repeated_angles_and_exact_structure_give_finite_json():
    # Clustered uneven angles with replicates, and a noise-free interaction (F unbounded):
    # everything finite, JSON-ready, nothing raises.
    rng = np.random.default_rng(5)
    phi = np.r_[rng.uniform(0, 20, 50), rng.uniform(200, 210, 30), np.repeat([90.0, 91.0], 10)]
    rep = residual_structure({"angle_deg": phi}, rng.standard_normal(phi.size))
    per = _get(rep, "periodogram")
    assert per["shortest_period_searched"] > 0 and per["frequencies"] > 0
    t, f = np.meshgrid(np.linspace(-1, 1, 6), np.linspace(-1, 1, 5))
    exact = residual_structure({"temperature_C": t.ravel(), "axial_preload_N": f.ravel()}, (t * f).ravel())
    inter = _get(exact, "interaction")
    assert inter["significant"] and inter["p_value"] == 0.0 and math.isfinite(inter["statistic"])
    for r in (rep, exact):
        text = json.dumps(r.to_dict(), allow_nan=False)
        assert "NaN" not in text and "Infinity" not in text
        # the numbers are numbers (the JSON guard turns a stray NaN into None; none may be needed)
        for f in r.findings:
            assert all(isinstance(f[k], float) and math.isfinite(f[k]) for k in ("statistic", "p_value", "p_adjusted"))


def test_report_shape_and_order():
    cols, r = _interaction_data(1)
    rep = residual_structure(cols, r)
    d = rep.to_dict()
    assert d["family_alpha"] == ALPHA and d["tests_run"] == len(d["findings"]) == 5
    assert "Holm" in d["method"] and "5 tests" in d["method"]
    adj = [f["p_adjusted"] for f in d["findings"]]
    assert adj == sorted(adj)
    keys = {"test", "columns", "statistic", "statistic_name", "p_value", "p_adjusted", "significant", "sentence"}
    assert all(keys <= f.keys() for f in d["findings"])
    assert d["significant"] == [f for f in d["findings"] if f["significant"]]
    assert all(f["p_adjusted"] >= f["p_value"] for f in d["findings"])
