"""The rules that keep claims within what real data carry (issue 18): a rig's zero offset (rig_offset),
the unit-slip rule, complete ranking with pairs, resolution bounds, periodicity and structure wording.

Each class is tested over several seeds on planted data, with a case where nothing of the kind is there.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_honest_diagnosis import JOINT as TABLE_JOINT, dataset, noisy, true_torque  # noqa: E402
from test_trace_workflows import JOINT, T_RUN, data_of, rig  # noqa: E402

from bearingtrade.effects import BUILTIN_EFFECTS, Param, effect  # noqa: E402
from bearingtrade.errors import PluginError  # noqa: E402
from bearingtrade.fitting import noise as noise_mod  # noqa: E402
from bearingtrade.fitting.diagnose import diagnose  # noqa: E402
from bearingtrade.fitting.noise import DeclaredNoise  # noqa: E402
from bearingtrade.fitting.problem import Problem  # noqa: E402
from bearingtrade.fitting.synthetic import planted  # noqa: E402
from bearingtrade.fitting.workflow import fit_workflow  # noqa: E402
from bearingtrade.units import NM_PER_LBFIN  # noqa: E402


# ----------------------------------------------------------------------------- the rig's zero offset

def test_rig_offset_is_a_fixed_sign_builtin_and_plugins_can_declare_it():
    assert BUILTIN_EFFECTS["rig_offset"].fixed_sign and not BUILTIN_EFFECTS["seal_drag"].fixed_sign
    assert BUILTIN_EFFECTS["rig_offset"].describe()["fixed_sign"] is True

    @effect(kind="torque", fixed_sign=True, physics="gravity unbalance", formula="T = m g e",
            params={"moment_Nm": Param(0.0, "N*m")})
    def unbalance(ctx, moment_Nm):
        return np.full(np.shape(ctx.inputs["axial_preload_N"]), moment_Nm)
    assert unbalance.fixed_sign
    def shifted_preload(ctx, f):
        return {"axial_preload_N": ctx.inputs["axial_preload_N"]}
    with pytest.raises(PluginError, match="torque effects only"):
        effect(kind="input", fixed_sign=True, physics="x", formula="x", changes=("axial_preload_N",),
               params={"f": Param(0.0, "-")})(shifted_preload)


@pytest.mark.parametrize("seed", range(4))
def test_fit_recovers_an_offset_and_the_rest_slope_on_a_trace(seed):
    # planted: offset -0.3 T_run (fixed sign), sigma = 2 N*m/rad, 1 % torque noise, quantised encoder.
    # fit --with rig_offset --with dahl must recover the offset within 10 % and sigma within 10 %;
    # seal_drag (symmetric) cannot, and no unit slip is hinted.
    off = -0.3 * T_RUN
    prob = Problem(JOINT, data_of(rig(offset_Nm=off, seed=seed)))
    p = fit_workflow(prob, with_=["rig_offset", "dahl"]).report
    assert p["params"]["rig_offset"]["offset_Nm"] == pytest.approx(off, rel=0.10)
    assert p["params"]["dahl"]["rest_slope_Nm_per_rad"] == pytest.approx(2.0, rel=0.10)
    assert p["unit_hint"] is None and p["model_mismatch"] is None


def test_an_offset_on_a_joint_far_from_the_model_is_no_unit_alarm():
    # the case: real friction 49 x the model's, and an offset that brings the median ratio of the
    # positive samples near 8.85 (lbf*in per N*m). One factor does not fit every row: no unit hint, and
    # the verdict is given, led by "the model does not describe these data (factor k)".
    for seed in range(3):
        tr = rig(steady_torque_Nm=49 * T_RUN, offset_Nm=-40 * T_RUN, seed=seed, cycles=4)
        prob = Problem(JOINT, data_of(tr))
        pred = np.asarray(prob.predict(JOINT.effects).torque_Nm)
        pos = (prob.y > 0) & (pred > 0)
        assert 6 < np.median(prob.y[pos] / pred[pos]) < 12   # the old ratio rule's trap
        assert prob.unit_hint(pred) is None
        check = prob.scale_check(pred)
        # the Coulomb model (no dahl) misses the pre-rolling, so k is below 49, and far from any unit factor
        assert 20 < check["k"] < 55 and not check["b_consistent_with_zero"]
        assert check["b_Nm"] == pytest.approx(-40 * T_RUN, rel=0.1)
        mismatch = prob.mismatch(pred)
        assert mismatch and f"does not describe these data (factor {check['k']:.3g}" in mismatch["message"]


@pytest.mark.parametrize("factor, hinted", [(1 / NM_PER_LBFIN, True), (1.04 / NM_PER_LBFIN, True),
                                            (0.90 / NM_PER_LBFIN, False), (1.32 / NM_PER_LBFIN, False),
                                            (1.0, False), (30.0, False)])
def test_unit_hint_only_within_5_percent_of_a_factor(factor, hinted):
    design = {"axial_preload_N": np.repeat(np.linspace(40, 200, 9), 2)}
    for seed in range(4):
        y = noisy(true_torque(design), seed) * factor
        prob = Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y}))
        rep = diagnose(prob)
        if hinted:
            assert rep["unit_hint"] and "8.851" in rep["unit_hint"]["message"], (factor, seed)
            assert rep["verdict"]["kind"] == "scale_mismatch"
        else:
            assert rep["unit_hint"] is None, (factor, seed)
            assert rep["verdict"]["kind"] != "scale_mismatch"
            if rep["model_mismatch"]:  # the model the verdict rests on is still far off: said first
                assert rep["verdict"]["message"].startswith("The model does not describe these data")


def test_a_factor_with_an_offset_is_not_a_unit_slip():
    # exactly 8.851 x the model, plus an offset of half the mean reading: not one factor for every row
    x = np.linspace(1e-3, 3e-3, 20)
    y = x / NM_PER_LBFIN + 0.5 * np.mean(x / NM_PER_LBFIN)
    assert noise_mod.unit_factor_hint(y, x) is None
    assert noise_mod.unit_factor_hint(x / NM_PER_LBFIN, x)["unit"] == "lbf*in per N*m"


# ----------------------------------------------------------------------------- ranking with pairs

def palmgren(seed, sigma=None):
    """A catalogue-like table: a constant M0 (3x the model's mean) plus a load term f1 = 4e-3, 3 % noise."""
    design = {"axial_preload_N": np.geomspace(20, 400, 12)}
    base = true_torque(design)
    truth = [planted(TABLE_JOINT, "seal_drag", torque_Nm=3 * base.mean()), planted(TABLE_JOINT, "load_friction", f1=4e-3)]
    y = noisy(true_torque(design, truth), seed, rel=0.03)
    return Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y}), declared=sigma)


def named_pair(v):
    """The constant plus the load term is the named pair, or (a load term the data cannot tell from
    hysteresis or mu over this sweep) one of the pairs the verdict says fit as well."""
    pairs = [set(v.get("pair") or ())] + [set(p) for p in v.get("confounded_pairs", [])]
    return "seal_drag" in pairs[0] and {"seal_drag", "load_friction"} in pairs


def test_the_constant_plus_load_pair_is_found():
    # without sigma: the pair is named as the best ("best", never "found"), by how much, at most moderate,
    # with what would settle it. With a declared sigma: named every time, "found" when its fit reaches the
    # noise (a correct model fails the 1 % lack-of-fit test now and then), and the pair's chi^2 is not
    # divided by the one-effect model's dispersion (the evidence scale is that of the best model, the pair).
    found = 0
    for seed in range(6):
        r = diagnose(palmgren(seed))
        v = r["verdict"]
        assert v["kind"] == "best" and named_pair(v), v["message"]
        assert v["confidence"] in ("low", "moderate") and "replicates" in v["message"]
        assert r["best_pair"]["margin_over_best_single"] >= 6
        r = diagnose(palmgren(seed, DeclaredNoise(relative=0.03)))
        v = r["verdict"]
        assert named_pair(v), v["message"]
        found += v["kind"] == "found"
        pair_fit = r["pairs"][0]  # the best model of all: the one-effect model's dispersion is not used
        assert r["evidence_scale"] == pytest.approx(max(1.0, pair_fit["fitness"]["statistic"] / (12 - 2)), rel=1e-6)
    assert found >= 5, found


def test_no_found_without_a_noise_floor_for_a_single_effect():
    design = {"axial_preload_N": np.geomspace(20, 400, 20)}
    for seed in range(3):
        y = noisy(true_torque(design, [planted(TABLE_JOINT, "seal_drag", torque_Nm=3e-4)]), seed)
        v = diagnose(Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y})))["verdict"]
        assert v["kind"] == "best" and v["effect"] == "seal_drag" and v["confidence"] != "high", v["message"]
        assert "improves the BIC by" in v["message"] and "replicates" in v["message"]


# ----------------------------------------------------------------------------- claims the data can carry

from bearingtrade.fitting import traces as F  # noqa: E402
from bearingtrade.fitting.compare import compare, structure_clause  # noqa: E402
from bearingtrade.fitting.residuals import periodogram_test, residual_structure  # noqa: E402


@pytest.mark.parametrize("seed", range(3))
def test_an_unresolvable_rest_slope_is_a_bound_not_a_value(seed):
    # sigma = 3000 N*m/rad: pre-rolling angle T/sigma = 7e-5 deg, below the angle noise (3e-4 deg) and the
    # dead band; loop's own Dahl fit and fit --with dahl both say "sigma >= ...: not resolved", no +/- SE.
    tr = rig(rest_slope_Nm_per_rad=3000.0, seed=seed, cycles=4)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    f = F.fit_dahl(kin, tr.torque_Nm)
    assert not f.resolution["resolved"] and f.stderr["rest_slope_Nm_per_rad"] is None
    assert "not resolved by these data" in f.resolution["text"]
    bound = f.resolution["lower_bound_Nm_per_rad"]
    assert 0 < bound < 3000.0  # a true lower bound
    rep = fit_workflow(Problem(JOINT, data_of(tr)), with_=["dahl"]).report
    b = rep["resolution_bounds"]["dahl.rest_slope_Nm_per_rad"]
    assert b["lower_bound_Nm_per_rad"] < 3000.0 and rep["stderr"]["dahl"]["rest_slope_Nm_per_rad"] is None
    # a resolved one (sigma = 2: 0.11 deg pre-rolling) keeps its value +/- SE
    tr = rig(seed=seed, cycles=4)
    f = F.fit_dahl(F.kinematics(tr.time_s, tr.angle_deg), tr.torque_Nm)
    assert f.resolution["resolved"] and f.stderr["rest_slope_Nm_per_rad"] > 0


def test_the_weighted_dahl_fit_is_unbiased_on_a_quantised_encoder():
    # a 16-bit encoder (0.0055 deg steps, 1/20 of the pre-rolling angle): the per-sample fit, weighted by the
    # torque error each sample's angle uncertainty causes, gives sigma within 3 standard errors of the truth
    # in every seed, and the standardised errors average near 0 (no systematic excess)
    z = []
    for seed in range(8):
        tr = rig(encoder_step_deg=360 / 2 ** 16, seed=seed, cycles=4)
        f = F.fit_dahl(F.kinematics(tr.time_s, tr.angle_deg), tr.torque_Nm)
        s, se = f.params["rest_slope_Nm_per_rad"], f.stderr["rest_slope_Nm_per_rad"]
        assert "weighted" in f.weighting and se > 0
        z.append((s - 2.0) / se)
    assert max(abs(v) for v in z) < 3.0, z
    assert abs(np.mean(z)) < 1.5, z


def test_a_smooth_residual_over_a_short_travel_claims_no_period():
    # a noise-free parabola and a single bump over 8 deg: no period (fewer than 2 cycles fit in the span
    # once a quadratic trend is removed); a real 1 deg ripple over the same travel is still found
    ang = np.linspace(-4.0, 4.0, 400)
    for resid in (0.01 * ang ** 2, np.exp(-((ang - 1.0) / 1.5) ** 2)):
        got = periodogram_test(ang, resid, unit="deg")
        assert isinstance(got, str) or got["p_value"] > 0.01 or got["cycles_in_span"] >= 1.8
        rep = residual_structure({"angle_deg": ang}, resid)
        per = [f for f in rep.findings if f["test"] == "periodogram"]
        assert not any(f["significant"] for f in per), [f["sentence"] for f in per]
    rng = np.random.default_rng(0)
    ripple = np.sin(2 * np.pi * ang / 1.0) + 0.3 * rng.standard_normal(ang.size)
    got = periodogram_test(ang, ripple, unit="deg")
    assert got["p_value"] < 1e-6 and got["period"] == pytest.approx(1.0, rel=0.02)
    assert got["longest_period_searched"] == pytest.approx(8.0 / 1.8, rel=1e-9)


def test_no_structure_test_is_never_called_no_structure():
    # two rows at one preload: no test can run; the wording says so, and never "agrees within noise"
    design = {"axial_preload_N": np.array([100.0, 100.0, 100.0])}
    y = noisy(true_torque(design), 0)
    prob = Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.02))
    rep = compare(prob)
    assert rep["structure"]["tests_run"] == 0
    assert "no structure test was possible" in rep["agreement"]["message"]
    assert "no residual structure is significant" not in rep["agreement"]["message"]
    assert rep["agreement"]["kind"] != "within_noise"
    v = diagnose(prob)["verdict"]
    assert "no residual structure is significant" not in v["message"] and v["kind"] != "within_noise"


def test_a_speed_column_is_tested_and_the_verdict_names_what_was_tested():
    design = {"axial_preload_N": np.repeat([60.0, 120.0, 180.0], 6), "speed_deg_s": np.tile([1.0, 2, 4, 8, 12, 16], 3)}
    y = noisy(true_torque(design), 1)
    prob = Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y}))
    from bearingtrade.fitting.compare import structure
    st = structure(prob, np.asarray(prob.predict(TABLE_JOINT.effects).torque_Nm))
    tested = {c for f in st.findings for c in f["columns"]}
    assert "speed_deg_s" in tested
    text = structure_clause(st)
    assert "speed_deg_s" in text and "axial_preload_N" in text and f"{len(st.findings)} tests" in text


def test_csv_z_is_error_over_the_sigma_shown():
    design = {"axial_preload_N": np.linspace(40, 200, 12)}
    for declared in (None, DeclaredNoise(relative=0.02)):
        y = noisy(true_torque(design), 2) * 1.05
        rows = compare(Problem(TABLE_JOINT, dataset({**design, "torque_Nm": y}), declared=declared))["rows"]
        np.testing.assert_allclose(rows["z"], rows["error_Nm"] / rows["sigma_Nm"], rtol=1e-12)
