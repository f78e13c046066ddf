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
    with pytest.raises(PluginError, match="torque effects only"):
        effect(kind="input", fixed_sign=True, physics="x", formula="x", changes=("axial_preload_N",),
               params={"f": Param(0.0, "-")})(lambda ctx, f: {"axial_preload_N": ctx.inputs["axial_preload_N"]})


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
