"""Sobol' indices (Saltelli 2010 design, Jansen total) with percentile-bootstrap intervals; tornado.

References: Ishigami and Homma (1990) test function with its analytic indices (a = 7, b = 0.1:
S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437, e.g. Saltelli et al. 2010 and the scipy
documentation); scipy.stats.sobol_indices as an independent implementation of the same
estimators; a linear model with analytic indices c_i^2 var_i / sum c_j^2 var_j.
"""

import math

import numpy as np
import pytest
from scipy import stats

from bearingtrade.io.config import load_joint
from bearingtrade.errors import ConfigError
from bearingtrade.model import evaluate
from bearingtrade.studies import distributions as D
from bearingtrade.studies import sensitivity as S

A, B = 7.0, 0.1
_V = A * A / 8 + B * math.pi ** 4 / 5 + B * B * math.pi ** 8 / 18 + 0.5
_V1 = 0.5 * (1 + B * math.pi ** 4 / 5) ** 2
_V13 = B * B * math.pi ** 8 * (1 / 18 - 1 / 50)
ISHIGAMI_S1 = np.array([_V1 / _V, A * A / 8 / _V, 0.0])
ISHIGAMI_ST = np.array([(_V1 + _V13) / _V, A * A / 8 / _V, _V13 / _V])
PI_BOX = [D.uniform(f"x{i}", -math.pi, math.pi) for i in (1, 2, 3)]


def ishigami(d):
    return np.sin(d["x1"]) + A * np.sin(d["x2"]) ** 2 + B * d["x3"] ** 4 * np.sin(d["x1"])


def cis(res):
    rows = res["indices"]
    return (np.array([r["first_order"] for r in rows]), np.array([r["first_order_ci"] for r in rows]),
            np.array([r["total"] for r in rows]), np.array([r["total_ci"] for r in rows]))


def test_ishigami_analytic_values():
    # The formulas reproduce the published figures (fails if the reference itself is mistyped).
    np.testing.assert_allclose(ISHIGAMI_S1, [0.3139, 0.4424, 0.0], atol=5e-5)
    np.testing.assert_allclose(ISHIGAMI_ST, [0.5576, 0.4424, 0.2437], atol=5e-5)


def test_ishigami_indices_within_their_intervals():
    # N = 2^13 base points (40 960 runs): every index lies within its 95 % interval and within
    # 0.03 of the truth; the intervals are narrower than 0.08.
    res = S.sobol_indices(ishigami, PI_BOX, 2 ** 13, seed=11)
    s1, c1, st, ct = cis(res)
    assert np.all((c1[:, 0] <= ISHIGAMI_S1) & (ISHIGAMI_S1 <= c1[:, 1])), (s1, c1)
    assert np.all((ct[:, 0] <= ISHIGAMI_ST) & (ISHIGAMI_ST <= ct[:, 1])), (st, ct)
    np.testing.assert_allclose(s1, ISHIGAMI_S1, atol=0.03)
    np.testing.assert_allclose(st, ISHIGAMI_ST, atol=0.03)
    assert np.all(c1[:, 1] - c1[:, 0] < 0.08) and res["evaluations"] == 5 * 2 ** 13
    assert res["sentence"].startswith("x1 dominates the spread")


@pytest.mark.parametrize("method, min_rate", [("random", 0.85), ("sobol", 0.95)])
def test_ishigami_interval_coverage_over_seeds(method, min_rate):
    # Over 20 seeds (N = 2^12, 400 replicates) the 95 % intervals cover the six true indices in
    # most cases. Measured: random 89 % (107/120), near the nominal 95 % for independent rows;
    # Sobol' 100 % (the iid bootstrap is conservative for QMC rows).
    hits = 0
    for seed in range(20):
        _, c1, _, ct = cis(S.sobol_indices(ishigami, PI_BOX, 2 ** 12, method=method, seed=seed, n_boot=400))
        hits += int(np.sum((c1[:, 0] <= ISHIGAMI_S1) & (ISHIGAMI_S1 <= c1[:, 1])))
        hits += int(np.sum((ct[:, 0] <= ISHIGAMI_ST) & (ISHIGAMI_ST <= ct[:, 1])))
    assert hits / 120 >= min_rate, hits


def test_same_runs_give_scipys_estimates_and_comparable_intervals():
    # Feeding our own A, B, AB_i runs to scipy.stats.sobol_indices gives the same first-order
    # and total indices (same estimators, same centring) to 1e-10; scipy's BCa interval and our
    # percentile interval agree in width within a factor 1.5 and overlap.
    if not hasattr(stats, "sobol_indices"):  # the reference only; the library has its own estimator
        pytest.skip("scipy.stats.sobol_indices, the reference here, needs scipy >= 1.11")
    runs = []

    def recording(d):
        y = ishigami(d)
        runs.append(y)
        return y
    n = 2 ** 11
    ours = S.sobol_indices(recording, PI_BOX, n, seed=5, n_boot=1000)
    y = np.concatenate(runs).reshape(5, n)
    res = stats.sobol_indices(func={"f_A": y[0][None], "f_B": y[1][None], "f_AB": y[2:][:, None, :]}, n=n)
    s1, c1, st, ct = cis(ours)
    np.testing.assert_allclose(s1, res.first_order.ravel(), atol=1e-10)
    np.testing.assert_allclose(st, res.total_order.ravel(), atol=1e-10)
    boot = res.bootstrap(confidence_level=0.95, n_resamples=300)
    for mine, ci in ((c1, boot.first_order.confidence_interval), (ct, boot.total_order.confidence_interval)):
        lo, hi = np.ravel(ci.low), np.ravel(ci.high)
        w_mine, w_scipy = mine[:, 1] - mine[:, 0], hi - lo
        assert np.all((w_mine / w_scipy > 1 / 1.5) & (w_mine / w_scipy < 1.5)), (w_mine, w_scipy)
        assert np.all((mine[:, 0] <= hi) & (lo <= mine[:, 1]))


def test_linear_additive_model_has_analytic_indices():
    # y = 2 x1 + x2 - 3 x3 with x1 normal(0, 1), x2 uniform[0, 2] (var 1/3), x3 triangular(0,
    # 0.5, 1) (var 1/24): S_i = ST_i = c_i^2 var_i / sum; no interactions. Within 0.01 and
    # within the intervals. Fails if an inverse CDF or the AB_i column swap is wrong.
    ds = [D.normal("x1", 0.0, 1.0), D.uniform("x2", 0.0, 2.0),
          D.parse_distribution("x3", {"dist": "triangular", "low": 0.0, "mode": 0.5, "high": 1.0}, None)]
    v = np.array([4 * 1.0, 1 / 3, 9 / 24])
    truth = v / v.sum()
    res = S.sobol_indices(lambda d: 2 * d["x1"] + d["x2"] - 3 * d["x3"], ds, 2 ** 12, seed=2)
    s1, c1, st, ct = cis(res)
    np.testing.assert_allclose(s1, truth, atol=0.01)
    np.testing.assert_allclose(st, truth, atol=0.01)
    assert np.all((c1[:, 0] <= truth) & (truth <= c1[:, 1])) and np.all((ct[:, 0] <= truth) & (truth <= ct[:, 1]))
    assert res["variance"] == pytest.approx(v.sum(), rel=0.02)


def test_correlated_set_is_one_group():
    # y = x + y + z, (x, y) correlated (rho = 0.5, unit sds, one fit), z independent N(0, 1):
    # var = 1 + 1 + 2 * 0.5 + 1 = 4; the group (x, y) has S = ST = 3/4 and z 1/4. The members
    # are never given separate indices, and splitting them is refused.
    g = D.parse_fitted({"e.x": 0.0, "e.y": 0.0}, {"e.x": 1.0, "e.y": 1.0}, {"e.x ~ e.y": 0.5}, label="fit of e")
    z = D.normal("z", 0.0, 1.0)
    res = S.sobol_indices(lambda d: d["e.x"] + d["e.y"] + d["z"], [g, z], 2 ** 12, seed=3)
    rows = {r["name"]: r for r in res["indices"]}
    assert set(rows) == {"fit of e", "z"} and rows["fit of e"]["members"] == ["e.x", "e.y"]
    assert rows["fit of e"]["first_order"] == pytest.approx(0.75, abs=0.015)
    assert rows["fit of e"]["total"] == pytest.approx(0.75, abs=0.015)
    assert rows["z"]["total"] == pytest.approx(0.25, abs=0.015)
    assert any("correlated set" in t for t in res["notes"])
    with pytest.raises(ConfigError, match="must stay in one group"):
        S.sobol_indices(lambda d: d["z"], [g, z], 64, seed=0, groups=[["e.x", "z"]])


def test_user_groups_of_independent_inputs():
    # Grouping x1 with x3 of Ishigami: the group's first-order (closed) index is
    # (V1 + V3 + V13)/V = (V1 + V13)/V = 0.5576 (V3 = 0), and x2 keeps ST2 = 0.4424; 4 N runs.
    res = S.sobol_indices(ishigami, PI_BOX, 2 ** 12, seed=4, groups={"x1+x3": ["x1", "x3"]})
    rows = {r["name"]: r for r in res["indices"]}
    assert set(rows) == {"x1+x3", "x2"} and res["evaluations"] == 4 * 2 ** 12
    assert rows["x1+x3"]["first_order"] == pytest.approx(ISHIGAMI_ST[0], abs=0.03)
    assert rows["x2"]["total"] == pytest.approx(ISHIGAMI_ST[1], abs=0.03)


def test_rows_the_model_cannot_evaluate_are_dropped_and_counted():
    # NaN wherever x1 > 3 (about 2.3 % of A or B rows and their AB runs): those rows are dropped,
    # counted, and the indices stay finite.
    def partial(d):
        y = ishigami(d)
        return np.where(d["x1"] > 3.0, np.nan, y)
    res = S.sobol_indices(partial, PI_BOX, 2 ** 11, seed=6, n_boot=100)
    assert 0 < res["n_failed_rows"] < 0.1 * 2 ** 11 and any("dropped" in t for t in res["notes"])
    s1, c1, st, ct = cis(res)
    assert np.all(np.isfinite(np.concatenate([s1, st, c1.ravel(), ct.ravel()])))


def test_dominant_sentence_cases():
    row = lambda name, s, t, lo, hi: {"name": name, "first_order": s, "first_order_ci": None, "total": t,  # noqa
                                      "total_ci": [lo, hi]}
    clear = {"indices": [row("b", 0.1, 0.12, 0.1, 0.14), row("a", 0.8, 0.85, 0.8, 0.9)]}
    assert S.dominant_sentence(clear).startswith("a dominates the spread: alone it explains about 80 %")
    tie = {"indices": [row("a", 0.4, 0.5, 0.4, 0.6), row("b", 0.4, 0.45, 0.35, 0.55)]}
    assert S.dominant_sentence(tie).startswith("a and b share the lead")


# ----------------------------------------------------------------------------- Table 1

JOINT = load_joint()
BASE = dict(JOINT.inputs)


def torque(d):
    return evaluate({**BASE, **d}, **JOINT.model_options).torque_Nm


def dist(key, form):
    return D.parse_distribution(key, form, BASE[key], D.input_range(key))


def test_tornado_on_table1():
    # Each input alone at its P5 and P95 (the others at nominal): the outputs equal direct model
    # runs there and rows are ordered by swing. P5..P95 of a +/-10 % band spans 18 % of nominal,
    # of +/-1 % 1.8 %, so the swings are about elasticity x span: preload 1.58 x 18 %, mu
    # 0.99 x 18 %, groove radius 5.59 x 1.8 % of the 3.825e-3 N*m base (within 5 %).
    ds = [dist("axial_preload_N", "10%"), dist("sliding_mu", "10%"), dist("groove_radius_m", "1%")]
    t = S.tornado(torque, ds)
    assert t["base"] == pytest.approx(3.825e-3, rel=1e-3)
    assert [r["name"] for r in t["rows"]] == ["axial_preload_N", "sliding_mu", "groove_radius_m"]
    for r, e_span in zip(t["rows"], (1.578 * 0.18, 0.988 * 0.18, 5.593 * 0.018)):
        assert r["swing"] / t["base"] == pytest.approx(e_span, rel=0.05)
    for r in t["rows"]:
        lo, hi = dist(r["name"], "10%" if r["name"] != "groove_radius_m" else "1%").interval(0.05, 0.95)
        assert r["low"] == pytest.approx(lo) and r["high"] == pytest.approx(hi)
        assert r["output_low"] == pytest.approx(float(torque({r["name"]: lo})), rel=1e-12)
        assert r["output_high"] == pytest.approx(float(torque({r["name"]: hi})), rel=1e-12)
    swings = [r["swing"] for r in t["rows"]]
    assert swings == sorted(swings, reverse=True)


def test_sobol_on_table1_names_the_dominant_tolerance():
    # +/-10 % preload and mu (sd 5.77 %), 1 % sd on the groove radius: near-linear, so the first-
    # order shares follow from the elasticities (1.58, 0.99, -5.59) times the relative sds:
    # 0.57, 0.22, 0.21, and preload is named as dominant. Fails if the model wiring is wrong.
    ds = [dist("axial_preload_N", "10%"), dist("sliding_mu", "10%"),
          dist("groove_radius_m", {"dist": "normal", "sd": "1%"})]
    res = S.sobol_indices(torque, ds, 2 ** 12, seed=8)
    rows = {r["name"]: r for r in res["indices"]}
    # first-order shares from the elasticities e_i and sds s_i: e_i^2 s_i^2 / sum
    e = np.array([1.578, 0.988, 5.593]) * np.array([0.1 / math.sqrt(3), 0.1 / math.sqrt(3), 0.01])
    share = e ** 2 / np.sum(e ** 2)
    for k, sh in zip(("axial_preload_N", "sliding_mu", "groove_radius_m"), share):
        assert rows[k]["first_order"] == pytest.approx(sh, abs=0.03)
    assert res["sentence"].startswith("axial_preload_N dominates the spread")
