"""Measurement workflows on synthetic data with a planted, hidden effect and seeded noise.

diagnose is never told which effect was planted; it must name it, and fit must recover
its parameter with the truth inside ~2 standard errors.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.io.config import load_joint
from bearingtrade.spec import INPUTS as INPUT_SPEC
from bearingtrade.fitting import compare as compare_mod
from bearingtrade.fitting import diagnose as diagnose_mod
from bearingtrade.fitting.fit import fit
from bearingtrade.fitting.problem import Problem
from bearingtrade.effects import EffectSetting
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.synthetic import planted, simulate

JOINT = load_joint()
F_SWEEP = np.repeat(np.geomspace(20, 400, 20), 2)
CONST_F = np.full(40, 110.0)


def dataset(cols, sigma=None):
    cols = dict(cols)
    y = cols.pop("torque_Nm")
    ov = {k: v for k, v in cols.items() if k in INPUT_SPEC}
    co = {k: v for k, v in cols.items() if k not in INPUT_SPEC}
    return Measurements(Path("synthetic"), y, "torque_Nm", sigma, ov, co, {}, list(range(2, 2 + y.size)))


def problem(design, effects, joint=JOINT, seed=11, noise=0.02, extra=None):
    return Problem(joint, dataset(simulate(joint, design, effects, noise, seed=seed, extra_torque_Nm=extra)))


# (planted effect, its fitted parameter, true value, realistic test design)
PLANTED = [
    ("seal_drag", "torque_Nm", 3e-4, {"axial_preload_N": F_SWEEP}),
    ("load_friction", "f1", 7e-4, {"axial_preload_N": F_SWEEP}),
    ("viscous_drag", "coefficient_Nms_per_rad", 5e-3,
     {"axial_preload_N": CONST_F, "speed_deg_s": np.tile(np.linspace(0.2, 10, 20), 2)}),
    ("thermal_preload", "slope_N_per_K", 0.8,
     {"axial_preload_N": CONST_F, "temperature_C": np.tile(np.linspace(-20, 60, 20), 2)}),
    ("dahl", "rest_slope_Nm_per_rad", 6.5,
     {"axial_preload_N": CONST_F, "rotation_deg": np.tile(np.geomspace(0.002, 0.5, 20), 2)}),
    # a preload error is confounded with mu on a preload sweep (docs/interpretation.md); bearings of several
    # contact angles in the test programme separate them
    ("preload_error", "fraction", -0.12,
     {"axial_preload_N": np.tile(np.geomspace(20, 400, 10), 4),
      "contact_angle_deg": np.repeat([8.0, 15.0, 30.0, 45.0], 10)}),
]


@pytest.mark.parametrize("name, param, truth, design", PLANTED, ids=[p[0] for p in PLANTED])
def test_diagnose_names_planted_effect_and_fit_recovers_it(name, param, truth, design):
    prob = problem(design, [planted(JOINT, name, **{param: truth})])
    report = diagnose_mod.diagnose(prob)
    assert report["verdict"]["effect"] == name, report["verdict"]["message"]
    assert report["verdict"]["confidence"] in ("high", "moderate")
    res = fit(prob, [JOINT.registry[name]])
    value, se = res.values[0], res.stderr[0]
    assert abs(value - truth) < 2.5 * se, (value, se, truth)
    # the error after the fit falls to the noise level (2 % relative): rms relative residual ~ 0.02
    rel = np.sqrt(np.mean(((res.predicted - prob.y) / prob.y) ** 2))
    assert 0.012 < rel < 0.03
    assert res.rmse_Nm < 0.5 * report["baseline_rmse_Nm"]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_missing_effect_gives_no_confident_verdict(seed):
    # heteroscedastic (relative) noise over two decades of torque: no false confident verdict
    prob = problem({"axial_preload_N": F_SWEEP, "temperature_C": np.tile(np.linspace(0, 40, 8), 5),
                    "speed_deg_s": np.tile(np.linspace(0.5, 5, 10), 4)}, [], seed=seed)
    v = diagnose_mod.diagnose(prob)["verdict"]
    assert v["confidence"] in ("none", "low"), v["message"]


def ripple(rot_deg, amplitude=4e-4):
    # zero-mean race-waviness ripple, twice per turn: no library effect depends on angle like this
    return amplitude * np.sin(np.deg2rad(2 * rot_deg))


RIPPLE_DESIGN = {"axial_preload_N": np.full(72, 110.0), "rotation_deg": np.tile(np.linspace(5, 360, 36), 2)}


def test_effect_outside_library_names_the_column_and_a_plugin_fixes_it(tmp_path):
    rot = RIPPLE_DESIGN["rotation_deg"]
    prob = problem(RIPPLE_DESIGN, [], extra=ripple(rot))
    v = diagnose_mod.diagnose(prob)["verdict"]
    assert v["effect"] is None and v["kind"] == "unexplained", v["message"]
    assert v["column"] == "rotation_deg"
    plugin = tmp_path / "waviness.py"
    plugin.write_text(
        "import numpy as np\n"
        "from bearingtrade import effect, Param\n\n"
        "@effect(kind='torque', needs=('rotation_deg',),\n"
        "        physics='Race waviness makes the torque ripple twice per turn.',\n"
        "        formula='T = A sin(2 phi)',\n"
        "        params={'amplitude_Nm': Param(1e-4, 'N*m', (-1, 1), 1e-4)})\n"
        "def race_waviness(ctx, amplitude_Nm):\n"
        "    return amplitude_Nm * np.sin(np.deg2rad(2 * ctx.conditions['rotation_deg']))\n")
    joint = load_joint(None, plugins=[plugin])
    prob2 = Problem(joint, prob.data)
    v2 = diagnose_mod.diagnose(prob2)["verdict"]
    assert v2["effect"] == "race_waviness", v2["message"]
    res = fit(prob2, [joint.registry["race_waviness"]])
    assert abs(res.values[0] - 4e-4) < 2.5 * res.stderr[0]
    rel = np.sqrt(np.mean(((res.predicted - prob2.y) / prob2.y) ** 2))
    assert rel < 0.03  # down to the 2 % noise


def test_two_planted_effects_found_one_after_the_other():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 4),
              "speed_deg_s": np.tile([0.5, 2.0, 5.0, 10.0], 10)}
    truth = [planted(JOINT, "viscous_drag", coefficient_Nms_per_rad=8e-3), planted(JOINT, "seal_drag", torque_Nm=2e-4)]
    prob = problem(design, truth, seed=5)
    first = diagnose_mod.diagnose(prob)["verdict"]["effect"]
    assert first in ("viscous_drag", "seal_drag")
    f1 = fit(prob, [JOINT.registry[first]])
    j1 = dataclasses.replace(JOINT, effects=f1.settings)
    second = diagnose_mod.diagnose(Problem(j1, prob.data))["verdict"]
    assert second["effect"] == ({"viscous_drag", "seal_drag"} - {first}).pop(), second["message"]
    f2 = fit(Problem(j1, prob.data), list(j1.effects) + [JOINT.registry[second["effect"]]])
    j2 = dataclasses.replace(JOINT, effects=f2.settings)
    third = diagnose_mod.diagnose(Problem(j2, prob.data))["verdict"]
    assert third["confidence"] in ("none", "low"), third["message"]
    got = f2.params()
    assert abs(got["seal_drag"]["torque_Nm"] - 2e-4) < 3 * f2.errors()["seal_drag"]["torque_Nm"]


def test_confounded_candidates_reported():
    # a narrow preload sweep cannot separate a preload error from a mu error
    prob = problem({"axial_preload_N": np.repeat(np.linspace(80, 140, 10), 3)},
                   [planted(JOINT, "preload_error", fraction=-0.1)], seed=4)
    v = diagnose_mod.diagnose(prob)["verdict"]
    assert v["kind"] == "confounded", v["message"]
    assert {v["effect"], *v["confounded_with"]} >= {"preload_error", "sliding_mu"}
    assert "cannot be told apart" in v["message"]


def test_paper_case_table1_vs_measured_54_2_deg():
    from bearingtrade.io.measurements import read_measurements
    joint = load_joint(Path(__file__).parents[1] / "configs" / "hinge.toml")
    data = read_measurements(Path(__file__).parents[1] / "examples" / "paper_breakaway.csv", joint)
    prob = Problem(joint, data)
    c = compare_mod.compare(prob)
    assert c["metrics"]["bias_pct"] == pytest.approx(19.86, abs=0.05)  # (3.825 - 3.191)/3.191
    band = c["band_Nm"]
    # +/-10 % preload and mu together cover it; neither alone does (the paper's sensitivity argument)
    assert band["rows_inside_worst_case"] == 1
    assert band["inside_single"] == {"axial_preload_N": False, "sliding_mu": False}
    assert band["parameters"]["axial_preload_N"]["low_ratio"] == pytest.approx(0.847, abs=2e-3)
    d = diagnose_mod.diagnose(prob)
    v = d["verdict"]
    assert v["kind"] == "confounded"
    assert {v["effect"], *v["confounded_with"]} == {"preload_error", "sliding_mu"}
    params = {c["effect"]: c["params"] for c in d["candidates"]}
    assert params["preload_error"]["fraction"] == pytest.approx(-0.109, abs=1e-3)  # 98.0 N
    assert params["sliding_mu"]["sliding_mu"] == pytest.approx(0.250, abs=1e-3)


def test_sigma_error_model_uses_given_uncertainty():
    cols = simulate(JOINT, {"axial_preload_N": F_SWEEP}, [planted(JOINT, "seal_drag", torque_Nm=3e-4)], 0.0, seed=1)
    sigma = 0.02 * cols["torque_Nm"]
    cols["torque_Nm"] = cols["torque_Nm"] + sigma * np.random.default_rng(3).standard_normal(sigma.size)
    prob = Problem(JOINT, dataset(cols, sigma=sigma))
    assert prob.error_model == "sigma" and prob.known_scale
    res = fit(prob, [JOINT.registry["seal_drag"]])
    assert abs(res.values[0] - 3e-4) < 2.5 * res.stderr[0]
    # with known sigma, chi^2 per dof is ~1 after the fit
    assert 0.5 < res.rss / (prob.n - 1) < 1.6


def test_trend_measure_catches_a_ripple_rank_correlation_misses():
    from bearingtrade.fitting.structure import residual_structure
    x = np.linspace(0, 360, 90)
    resid = np.sin(np.deg2rad(x)) + 0.2 * np.random.default_rng(0).standard_normal(x.size)
    kw = [f for f in residual_structure({"rotation_deg": x}, resid).findings if f["test"] == "kruskal"][0]
    assert kw["p_value"] < 1e-6 and kw["significant"]


def test_unidentifiable_parameter_is_named_not_nan():
    # seal drag and a constant-rate viscous drag are the same thing when speed never varies
    prob = problem({"axial_preload_N": F_SWEEP, "speed_deg_s": np.full(F_SWEEP.size, 2.0)},
                   [planted(JOINT, "seal_drag", torque_Nm=3e-4)])
    res = fit(prob, [EffectSetting(JOINT.registry["seal_drag"], {"torque_Nm": 1e-4}),
                              EffectSetting(JOINT.registry["viscous_drag"], {"coefficient_Nms_per_rad": 1e-3})])
    assert res.unidentifiable
    assert all(n.split(".")[0] in ("seal_drag", "viscous_drag") for n in res.unidentifiable)
