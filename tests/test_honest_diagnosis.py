"""Honest diagnosis: each failure class of the measurement loop, built as a synthetic design and run
over 20 seeds. The tool must never reassure falsely: no "within noise" unless a noise floor exists and
the model passes lack of fit with no residual structure; no high-confidence library verdict whose fit
leaves more than 1.5x the noise that was drawn. Planted library effects are still found, and data with
nothing missing give no moderate or high verdict.
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.io.config import load_joint
from bearingtrade.spec import INPUTS as INPUT_SPEC
from bearingtrade.fitting.compare import compare
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.fit import fit
from bearingtrade.fitting.noise import DeclaredNoise, declared_from_text
from bearingtrade.fitting.problem import Problem
from bearingtrade.units import NM_PER_OZIN
from bearingtrade.fitting.data import Measurements
from bearingtrade.model import evaluate
from bearingtrade.spec import INPUT_KEYS
from bearingtrade.fitting.synthetic import planted

JOINT = load_joint()
SEEDS = range(20)


def dataset(cols, sigma=None, angle=None, capacity=None):
    cols = dict(cols)
    y = np.asarray(cols.pop("torque_Nm"), dtype=float)
    ov = {k: np.asarray(v, dtype=float) for k, v in cols.items() if k in INPUT_SPEC}
    co = {k: np.asarray(v, dtype=float) for k, v in cols.items() if k not in INPUT_SPEC}
    return Measurements(Path("synthetic"), y, "breakaway_deg" if angle is not None else "torque_Nm", sigma, ov, co,
                        {}, list(range(2, 2 + y.size)), angle_deg=angle, gravity_capacity_Nm=capacity,
                        sigma_column=None if sigma is None else "torque_sigma_Nm")


def true_torque(design, effects=(), inputs_override=None):
    n = len(next(iter(design.values())))
    inputs = {k: np.broadcast_to(np.asarray(design.get(k, JOINT.inputs[k]), dtype=float), (n,)) for k in INPUT_KEYS}
    inputs.update(inputs_override or {})
    conds = {k: np.asarray(v, dtype=float) for k, v in design.items() if k not in INPUT_KEYS}
    return np.asarray(evaluate(inputs, effects=list(effects), conditions=conds).torque_Nm, dtype=float)


def noisy(true, seed, rel=0.02):
    return true * (1 + rel * np.random.default_rng(seed).standard_normal(true.size))


def reassures(verdict) -> bool:
    """Any wording of "agrees within noise"."""
    return verdict["kind"] == "within_noise" or "within their noise" in verdict["message"]


# ----------------------------------------------------------------------------- a short ripple

ONE_TURN = np.arange(0.0, 360.0, 2.0)  # one turn every 2 deg: 180 rows


def ripple_problem(seed, periods=24, amplitude=3e-4, angles=ONE_TURN, column="rotation_deg", declared=None,
                   replicate=False):
    ang = np.tile(angles, 2) if replicate else angles
    design = {"axial_preload_N": np.full(ang.size, 110.0), column: ang}
    y = noisy(true_torque(design), seed) + amplitude * np.sin(np.deg2rad(periods * ang) + 0.7)
    return Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=declared)


@pytest.mark.parametrize("floor", ["none", "declared", "replicates"])
def test_short_ripple_is_never_called_noise_and_its_period_is_named(floor):
    # 24 periods per turn (3e-4 N*m, ~8 % of the torque), one turn every 2 deg, 2 % noise: 36-deg quantile
    # bins hold 2.4 periods each, so a binned test sees nothing. Fails if the serial/periodogram tests miss it.
    named = 0
    for seed in SEEDS:
        prob = ripple_problem(seed, declared=declarative(floor), replicate=floor == "replicates")
        v = diagnose(prob)["verdict"]
        assert not reassures(v), (seed, v["message"])
        assert v["confidence"] in ("none", "low"), (seed, v["message"])
        named += v["kind"] == "unexplained" and "rotation_deg" in v.get("columns", [])
    assert named >= 19, named


def declarative(floor):
    return DeclaredNoise(relative=0.02, origin="test") if floor == "declared" else None


def test_short_ripple_period_is_reported():
    found = 0
    for seed in SEEDS:
        rep = diagnose(ripple_problem(seed))
        per = [f for f in rep["structure"]["findings"] if f["test"] == "periodogram" and f["significant"]]
        found += bool(per) and abs(per[0]["period_deg"] - 15.0) < 0.3
    assert found >= 19, found


def test_two_per_turn_ripple_over_36_rows_is_found():
    # the 36-row case gave Kruskal-Wallis p = 0.064 and a false "within noise"
    angles = np.linspace(5, 360, 36)
    named = 0
    for seed in SEEDS:
        v = diagnose(ripple_problem(seed, periods=2, amplitude=3e-4, angles=angles))["verdict"]
        assert not reassures(v), (seed, v["message"])
        named += v["kind"] == "unexplained"
    assert named >= 19, named


# ----------------------------------------------------------------------------- a unit mistake

def test_oz_in_values_in_a_newton_metre_column_are_called_a_unit_slip():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 200, 9), 4)}
    for seed in SEEDS:
        y = noisy(true_torque(design), seed) / NM_PER_OZIN  # oz-in numbers under torque_Nm
        rep = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y})))
        v = rep["verdict"]
        assert v["kind"] == "scale_mismatch" and not reassures(v), v["message"]
        assert "141.6" in v["message"] and "oz-in" in v["message"]
        c = compare(Problem(JOINT, dataset({**design, "torque_Nm": y})))
        assert c["agreement"]["kind"] == "scale_mismatch"


def test_a_parameter_pinned_at_its_bound_is_flagged_with_no_standard_error():
    # 141.6x too large: a preload error runs to its upper bound (+500 %) and the fit must say so
    design = {"axial_preload_N": np.repeat(np.linspace(40, 200, 9), 4)}
    y = noisy(true_torque(design), 1) / NM_PER_OZIN
    prob = Problem(JOINT, dataset({**design, "torque_Nm": y}))
    r = fit(prob, [JOINT.registry["preload_error"]])
    assert r.at_bound == ["preload_error.fraction"] and r.values[0] == 5.0
    assert r.errors()["preload_error"]["fraction"] is None
    cand = {c["effect"]: c for c in diagnose(prob)["candidates"]}
    assert cand["preload_error"]["at_bound"] == ["preload_error.fraction"]


def test_unit_hint_names_lbf_in_and_the_inverse_direction():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 200, 9), 2)}
    y = noisy(true_torque(design), 3)
    lbf = compare(Problem(JOINT, dataset({**design, "torque_Nm": y / 0.1129848290276167})))
    assert "8.851" in lbf["agreement"]["message"]
    ozin_as_nm = compare(Problem(JOINT, dataset({**design, "torque_Nm": y * NM_PER_OZIN})))
    assert "1/141.6" in ozin_as_nm["agreement"]["message"]
    fine = compare(Problem(JOINT, dataset({**design, "torque_Nm": y * 1.3})))
    assert fine["unit_hint"] is None  # a 30 % model error is not a unit slip


# ----------------------------------------------------------------------------- an effect outside the library

def mu_temperature_problem(seed):
    """mu = mu0 (1 - 0.004 (T - 20)), -40..60 degC at 60/110/160 N, two readings at every point."""
    temps = np.array([-40.0, -20.0, 0.0, 20.0, 40.0, 60.0])
    f, t = np.meshgrid([60.0, 110.0, 160.0], temps, indexing="ij")
    design = {"axial_preload_N": np.repeat(f.ravel(), 2), "temperature_C": np.repeat(t.ravel(), 2)}
    mu = 0.3 * (1 - 0.004 * (design["temperature_C"] - 20))
    y = noisy(true_torque(design, inputs_override={"sliding_mu": mu}), seed)
    return Problem(JOINT, dataset({**design, "torque_Nm": y}))


def test_effect_outside_the_library_gets_no_confident_name_and_no_reassurance():
    for seed in SEEDS:
        prob = mu_temperature_problem(seed)
        assert prob.floor.source == "replicates" and prob.floor.pure.dof == 18
        rep = diagnose(prob)
        v = rep["verdict"]
        assert not reassures(v), (seed, v["message"])
        assert v["confidence"] != "high", (seed, v["message"])
        if v["effect"] is not None:
            # whatever it names, it must say the fit does not reach the noise
            assert v["kind"] in ("explains_part", "confounded"), (seed, v["message"])
        # and after fitting the leading candidate, the next diagnose still does not say "within noise"
        if v["effect"] in JOINT.registry:
            r = fit(prob, [JOINT.registry[v["effect"]]])
            nxt = diagnose(Problem(dataclasses.replace(JOINT, effects=r.settings), prob.data))["verdict"]
            assert not reassures(nxt), (seed, nxt["message"])


# ----------------------------------------------------------------------------- honest parameter uncertainty

def test_ten_identical_rows_give_undetermined_not_false_precision():
    cols = {"axial_preload_N": np.full(10, 110.0), "torque_Nm": np.full(10, 4.2e-3)}
    prob = Problem(JOINT, dataset(cols))
    # every row counts; ten equal readings at one setting look like a coarse gauge, not a copied block
    assert prob.n == 10 and prob.excluded == [] and prob.repeated_blocks == []
    res = fit(prob, [JOINT.registry["seal_drag"]])
    assert res.errors()["seal_drag"]["torque_Nm"] is None
    assert res.values[0] == pytest.approx(4.2e-3 - 3.825e-3, rel=1e-3)


def test_exact_fit_gives_undetermined_errors():
    design = {"axial_preload_N": np.linspace(40, 200, 12)}
    y = true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=2e-4)])  # no noise at all
    res = fit(Problem(JOINT, dataset({**design, "torque_Nm": y})), [JOINT.registry["seal_drag"]])
    assert res.values[0] == pytest.approx(2e-4, rel=1e-6)
    assert res.errors()["seal_drag"]["torque_Nm"] is None and "exact" in res.stderr_note


def breakaway_z_scores(error_model, seeds=300):
    """z = (fitted - true)/SE of a seal drag fitted to breakaway angles with 0.8 deg angle scatter."""
    design = {"axial_preload_N": np.linspace(58, 100, 40)}
    truth = 2e-4
    t_true = true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=truth)])
    cap = np.full(40, JOINT.inputs["cg_radius_m"] * JOINT.inputs["moving_mass_kg"] * 9.80665)
    theta = np.rad2deg(np.arcsin(t_true / cap))
    assert theta.min() < 25 and theta.max() > 60  # the relative scatter cot(theta) sigma varies ~4.5x
    z = []
    for seed in range(seeds):
        ang = theta + 0.8 * np.random.default_rng(seed).standard_normal(theta.size)
        prob = Problem(JOINT, dataset({**design, "torque_Nm": cap * np.sin(np.deg2rad(ang))}, angle=ang,
                                      capacity=cap), error_model=error_model)
        r = fit(prob, [JOINT.registry["seal_drag"]])
        z.append((r.values[0] - truth) / r.stderr[0])
    return np.asarray(z)


def test_breakaway_angles_use_the_angle_error_model_and_calibrated_errors():
    # sigma_T = r_cg m_j g cos(theta) sigma_theta, so relative weights misstate the standard error. Over 300
    # simulated data sets the angle model's z-scores have sd ~ 1 (t on 39 dof: 1.03) and almost none lie
    # beyond 3 SE; the relative model's sd is ~1.19 (standard errors ~20 % too small), proving the test can fail.
    assert Problem(JOINT, dataset({"axial_preload_N": [60.0, 80.0], "torque_Nm": [1e-3, 2e-3]},
                                  angle=np.array([15.0, 30.0]), capacity=np.full(2, 4e-3))).error_model == "angle"
    z = breakaway_z_scores("angle")
    assert 0.9 < z.std() < 1.1, z.std()
    assert np.mean(np.abs(z) > 3) <= 0.015
    assert breakaway_z_scores("relative").std() > 1.12


def test_declared_angle_uncertainty_is_propagated_through_eq41():
    from bearingtrade.mechanics.friction import breakaway_torque_sigma as angle_sigma_to_torque
    cap = np.array([3.9344e-3])
    s = angle_sigma_to_torque(cap, np.array([54.2]), np.array([1.0]))
    assert s[0] == pytest.approx(3.9344e-3 * np.cos(np.deg2rad(54.2)) * np.pi / 180, rel=1e-12)


# ----------------------------------------------------------------------------- outliers and --robust

def outlier_problem(seed, effect=None):
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 15), 2)}
    eff = [planted(JOINT, "seal_drag", torque_Nm=3e-4)] if effect else []
    y = noisy(true_torque(design, eff), seed)
    rows = np.random.default_rng(100 + seed).choice(y.size, 2, replace=False)
    y[rows] *= 1 + 10 * 0.02  # two rows at +10 sigma
    return Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.02)), rows


def test_two_gross_rows_are_flagged_and_robust_ranking_ignores_them():
    # the two rows are flagged exactly in 20/20; on the inliers the planted seal drag is named in >= 19/20
    # (the structure tests run at a family-wise 1 %, so one seed in a hundred may see chance structure)
    named = 0
    for seed in SEEDS:
        prob, rows = outlier_problem(seed, effect=True)
        lines = sorted(prob.lines[i] for i in rows)
        plain = diagnose(prob)
        assert not reassures(plain["verdict"])
        assert sorted(r["line"] for r in plain["outliers"]["rows"]) == lines, seed
        robust = diagnose(prob, robust=True)
        assert sorted(robust["robust"]["lines"]) == lines, seed
        v = robust["verdict"]
        named += v["effect"] == "seal_drag" and v["confidence"] in ("high", "moderate")
        assert "inliers" in v["message"] and not reassures(v)
    assert named >= 19, named


def test_robust_on_clean_nothing_missing_data_gives_no_confident_verdict():
    for seed in SEEDS:
        design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 15), 2)}
        prob = Problem(JOINT, dataset({**design, "torque_Nm": noisy(true_torque(design), seed)}))
        v = diagnose(prob, robust=True)["verdict"]
        assert v["confidence"] in ("none", "low"), (seed, v["message"])


# ----------------------------------------------------------------------------- testable candidates only

def test_an_effect_whose_condition_is_constant_is_not_a_candidate():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 3), "speed_deg_s": np.full(30, 2.0)}
    y = noisy(true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=3e-4)]), 1)
    rep = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y})))
    skipped = {s["effect"]: s["reason"] for s in rep["skipped"]}
    assert "not testable" in skipped["viscous_drag"] and "speed_deg_s is constant" in skipped["viscous_drag"]
    assert rep["verdict"]["effect"] == "seal_drag"


def test_fits_start_inside_the_bounds():
    from bearingtrade.fitting.fit import _start
    assert _start(0.0, 0.0, np.inf, 1e-4) == pytest.approx(1e-4)
    assert _start(5.0, -0.95, 5.0, 0.1) == pytest.approx(4.9)
    assert 0 < _start(0.0, 0.0, 1e-5, 1e-4) < 1e-5


# ----------------------------------------------------------------------------- the noise floor and lack of fit

def test_noise_floor_sources():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 200, 6), 3)}
    y = noisy(true_torque(design), 2)
    none = Problem(JOINT, dataset({"axial_preload_N": np.linspace(40, 200, 18), "torque_Nm": y}))
    assert none.floor.source == "none" and not none.floor.exists
    rep = Problem(JOINT, dataset({**design, "torque_Nm": y}))
    assert rep.floor.source == "replicates" and rep.floor.pure.dof == 12
    # the pure error of 2 % relative noise, from 12 dof: within a factor 1.6 either way
    assert 1.2 < rep.floor.level["pct"] < 3.2
    dec = Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=declared_from_text("2%"))
    assert dec.floor.source == "declared" and dec.known_scale
    col = Problem(JOINT, dataset({**design, "torque_Nm": y}, sigma=0.02 * y))
    assert col.floor.source == "sigma_column"
    for p in (none, rep, dec, col):
        d = p.floor.to_dict()
        assert set(d) >= {"source", "level", "dof", "text"}


def test_nothing_missing_with_replicates_is_within_noise_and_never_confident():
    # a correct model on 20 data sets: lack of fit at alpha = 0.01 rarely fails; no moderate/high verdict.
    # 12 settings x 3 readings: the F test on (12, 24) dof catches a model leaving 1.44x the noise 4 times
    # in 5, strong enough to say "within noise" (10 settings x 3 gives 1.50x: just too weak).
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 12), 3),
              "temperature_C": np.repeat(np.tile([0.0, 16.0, 32.0, 48.0, 64.0, 80.0], 2), 3)}
    within = 0
    for seed in SEEDS:
        y = noisy(true_torque(design), seed)
        v = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y})))["verdict"]
        assert v["confidence"] in ("none", "low"), (seed, v["message"])
        within += v["kind"] == "within_noise"
    assert within >= 17, within


# ----------------------------------------------------------------------------- a weak test

def detects(test_dof, n):
    from bearingtrade.fitting.noise import detectable_ratio
    return detectable_ratio(test_dof, n)


def test_detectable_misfit_matches_a_simulated_power():
    # the stated figure: a model leaving R x the noise is rejected 80 % of the time. Simulate the F test on
    # (4, 4) dof (4 settings x 2 readings) and the chi-square on 36 rows at that misfit.
    from scipy import stats
    rng = np.random.default_rng(1)
    for dof, n in (((4, 4), 8), ((9, 9), 18), ((36,), 36)):
        r = detects(dof, n)
        lam = n * (r * r - 1)
        if len(dof) == 1:
            x = stats.ncx2.rvs(dof[0], lam, size=40_000, random_state=rng)
            power = np.mean(x > stats.chi2.isf(0.01, dof[0]))
        else:
            x = stats.ncf.rvs(dof[0], dof[1], lam, size=40_000, random_state=rng)
            power = np.mean(x > stats.f.isf(0.01, *dof))
        assert abs(power - 0.8) < 0.01, (dof, power)
    assert detects((4, 4), 8) == pytest.approx(3.598, rel=1e-3)
    assert detects((36,), 36) == pytest.approx(1.405, rel=1e-3)
    assert detects((10 ** 6,), 10 ** 6) < 1.01  # large data sets: a strong test
    # more rows or more replicate dof: a stronger test
    assert detects((20,), 20) > detects((40,), 40) > detects((80,), 80)
    assert detects((9, 9), 18) > detects((9, 27), 36)


STEP_DESIGNS = {  # few settings, two readings each: the only floor is a weak pure-error estimate
    "4x2": np.repeat([60.0, 100.0, 140.0, 180.0], 2),
    "9x2": np.repeat(np.linspace(40.0, 300.0, 9), 2),
    "5x2": np.repeat(np.linspace(50.0, 250.0, 5), 2),
}


@pytest.mark.parametrize("design_name", sorted(STEP_DESIGNS))
@pytest.mark.parametrize("step", [0.06, 0.12])
def test_a_weak_replicate_floor_never_says_within_noise(design_name, step):
    # a torque step above mid-range (outside the library), 2 % noise, replicates the only floor: the F test
    # often passes on so few dof, but a pass from a test that weak must not read "within noise"
    preload = STEP_DESIGNS[design_name]
    design = {"axial_preload_N": preload}
    cut = float(np.median(np.unique(preload)))
    for seed in SEEDS:
        y = noisy(true_torque(design), seed) * np.where(preload > cut, 1 + step, 1.0)
        p = Problem(JOINT, dataset({**design, "torque_Nm": y}))
        assert p.floor.source == "replicates"
        v = diagnose(p)["verdict"]
        assert not reassures(v), (seed, v["kind"], v["message"])
        assert v["confidence"] != "high", (seed, v["message"])
        a = compare(p)["agreement"]
        assert a["kind"] != "within_noise" and "agrees with these data" not in a["message"], (seed, a)


def test_a_weak_pass_on_clean_data_says_how_weak():
    # nothing missing, 5 settings x 2: the test passes but could miss a model leaving 2.4x the noise
    design = {"axial_preload_N": STEP_DESIGNS["5x2"]}
    kinds = []
    for seed in SEEDS:
        p = Problem(JOINT, dataset({**design, "torque_Nm": noisy(true_torque(design), seed)}))
        r = diagnose(p)
        v = r["verdict"]
        kinds.append(v["kind"])
        assert not reassures(v) and v["confidence"] in ("none", "low")
        fit_doc = r["baseline_fitness"]
        assert fit_doc["weak"] is True and fit_doc["detects_rms_over_noise"] > 1.5
        if v["kind"] == "not_detected":
            assert "weak" in v["headline"] and f"{fit_doc['detects_rms_over_noise']:.2g} times the noise" in v["message"]
    assert kinds.count("not_detected") >= 17, kinds


def test_a_found_effect_on_a_weak_test_is_not_high_confidence():
    # seal drag planted on 6 rows with a declared 2 %: named, but chi-square on 5 dof is a weak test
    design = {"axial_preload_N": np.linspace(40.0, 300.0, 6)}
    for seed in range(10):
        y = noisy(true_torque(design), seed) + 1.2e-3
        v = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=declared_from_text("2%")))["verdict"]
        assert v["confidence"] != "high", v["message"]


def test_stated_sigma_too_small_is_itself_a_finding():
    # chi^2 ~ 270 on 30 rows with nothing missing: the stated 1 % is too small for 3 % noise
    design = {"axial_preload_N": np.linspace(40, 300, 30)}
    y = noisy(true_torque(design), 4, rel=0.03)
    v = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.01)))["verdict"]
    assert not reassures(v)
    assert "cannot tell which" in v["message"] and "too small" in v["message"]
    # with replicates the tool can tell: the replicates scatter 3x the stated uncertainty
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 3)}
    y = noisy(true_torque(design), 4, rel=0.03)
    prob = Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.01))
    assert prob.floor.findings and "too small" in prob.floor.findings[0]
    v = diagnose(prob)["verdict"]
    assert not reassures(v) and "The replicates say why" in v["message"]


def test_planted_library_effects_are_found_over_20_seeds():
    from test_analysis import PLANTED
    for name, param, truth, design in PLANTED:
        hits = 0
        for seed in SEEDS:
            y = noisy(true_torque(design, [planted(JOINT, name, **{param: truth})]), 1000 + seed)
            prob = Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.02))
            v = diagnose(prob)["verdict"]
            hits += v["effect"] == name and v["confidence"] in ("high", "moderate")
            if v["confidence"] == "high":
                r = [c for c in diagnose(prob)["candidates"] if c["effect"] == v["effect"]][0]
                assert r["fitness"]["rms_over_noise"] < 1.5, (name, seed)
        assert hits >= 19, (name, hits)


def test_two_missing_library_effects_are_named_together_with_a_floor():
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 4),
              "speed_deg_s": np.tile([0.5, 2.0, 5.0, 10.0], 10)}
    truth = [planted(JOINT, "viscous_drag", coefficient_Nms_per_rad=8e-3), planted(JOINT, "seal_drag", torque_Nm=2e-4)]
    ok = 0
    for seed in SEEDS:
        y = noisy(true_torque(design, truth), seed)
        v = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y}), declared=DeclaredNoise(relative=0.02)))[
            "verdict"]
        assert v["confidence"] != "high" or v["kind"] == "found"
        ok += {v["effect"], *v.get("also", [])} == {"viscous_drag", "seal_drag"}
    assert ok >= 18, ok


# ----------------------------------------------------------------------------- one sign, pictures agree with words

def test_one_residual_sign_everywhere():
    from bearingtrade.reporting.plots import _residuals
    design = {"axial_preload_N": np.linspace(40, 200, 8)}
    y = 1.2 * true_torque(design)  # the model under-predicts by 1/1.2
    rep = compare(Problem(JOINT, dataset({**design, "torque_Nm": y})))
    assert rep["residual_sign"] == "error = predicted - measured"
    assert np.all(rep["rows"]["error_Nm"] < 0) and rep["metrics"]["bias_pct"] < 0
    assert all(w["error_Nm"] < 0 for w in rep["worst_rows"])
    r, label = _residuals("relative", rep["rows"]["measured_Nm"], rep["rows"]["predicted_Nm"])
    assert np.all(r < 0) and label.startswith("(predicted - measured)")


@pytest.mark.parametrize("kind", ["found", "confounded", "unexplained", "noise_unknown"])
def test_diagnose_picture_title_carries_the_verdict(kind, monkeypatch, tmp_path):
    from bearingtrade.reporting import plots
    seen = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: seen.setdefault("title", fig._suptitle.get_text()))
    if kind == "found":
        design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 3)}
        y = noisy(true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=3e-4)]), 2)
    elif kind == "confounded":
        design = {"axial_preload_N": np.repeat(np.linspace(80, 140, 10), 3)}
        y = noisy(true_torque(design, [planted(JOINT, "preload_error", fraction=-0.1)]), 4)
    elif kind == "unexplained":
        design = {"axial_preload_N": np.full(180, 110.0), "rotation_deg": ONE_TURN}
        y = noisy(true_torque(design), 5) + 3e-4 * np.sin(np.deg2rad(24 * ONE_TURN))
    else:
        design = {"axial_preload_N": np.linspace(40, 300, 20)}
        y = noisy(true_torque(design), 6)
    rep = diagnose(Problem(JOINT, dataset({**design, "torque_Nm": y})))
    assert rep["verdict"]["kind"] == kind, rep["verdict"]["message"]
    plots.plot_diagnose(rep, tmp_path / "d.png")
    assert rep["verdict"]["headline"] in " ".join(seen["title"].split())  # the title wraps
    if kind == "confounded":
        assert "cannot be told apart" in seen["title"]
    if kind == "noise_unknown":
        assert "noise unknown" in seen["title"]


# ----------------------------------------------------------------------------- through the CLI, same answers

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
SYNTH = str(ROOT / "examples" / "hinge_synthetic.csv")


def cli(*args):
    import json
    from typer.testing import CliRunner
    from bearingtrade.cli import app
    res = CliRunner().invoke(app, [str(a) for a in args])
    return res, (json.loads(res.stdout) if "--json" in args and res.exit_code == 0 else None)


def test_cli_noise_floor_options_and_json():
    res, doc = cli("diagnose", HINGE, SYNTH, "--sigma", "2%", "--json")
    assert res.exit_code == 0
    assert doc["noise"]["source"] == "declared" and doc["noise"]["level"]["rms_pct"] == pytest.approx(2.0)
    assert doc["verdict"]["kind"] == "found" and set([doc["verdict"]["effect"], *doc["verdict"]["also"]]) == \
        {"thermal_preload", "seal_drag"}
    res, doc = cli("compare", HINGE, SYNTH, "--json")
    assert doc["noise"]["source"] == "none" and doc["agreement"]["kind"] == "noise_unknown"
    assert "within their noise" not in doc["agreement"]["message"]


@pytest.mark.parametrize("args, needle", [
    (["--sigma", "two percent"], "--sigma"), (["--sigma", "-2%"], "--sigma"), (["--sigma", "150%"], "100 %"),
    (["--sigma", "0.5deg"], "breakaway"), (["--error-model", "angle"], "breakaway_deg"),
])
def test_cli_bad_noise_options(args, needle):
    res, _ = cli("diagnose", HINGE, SYNTH, *args)
    assert res.exit_code == 2 and needle in res.stderr and "Traceback" not in res.stderr


def test_measurement_table_in_toml(tmp_path):
    good = tmp_path / "j.toml"
    good.write_text("[measurement]\ntorque_sigma_pct = 2.0\ntorque_sigma_Nm = 1e-6\n")
    res, doc = cli("compare", good, SYNTH, "--json")
    assert doc["noise"]["source"] == "declared" and "2 % of reading" in doc["noise"]["text"]
    bad = tmp_path / "b.toml"
    bad.write_text("[measurement]\ntorque_sigma_pc = 2.0\n")
    res, _ = cli("compare", bad, SYNTH)
    assert res.exit_code == 2 and "torque_sigma_pct" in res.stderr
    neg = tmp_path / "n.toml"
    neg.write_text("[measurement]\nbreakaway_sigma_deg = -1\n")
    res, _ = cli("compare", neg, SYNTH)
    assert res.exit_code == 2 and "must be > 0" in res.stderr
    # zero declares nothing (not silently "undeclared"), and a torque no rig measures is a unit slip
    for text, needle in (("torque_sigma_pct = 0", "leave the key out"), ("torque_sigma_Nm = 1e300", "1e-12 to 1e+06"),
                         ("torque_sigma_Nm = 1e-300", "check the unit"), ("breakaway_sigma_deg = 1000", "below 90")):
        neg.write_text(f"[measurement]\n{text}\n")
        res, _ = cli("compare", neg, SYNTH)
        assert res.exit_code == 2 and needle in res.stderr and "Traceback" not in res.stderr, (text, res.stderr)
    for sigma, needle in (("1e300Nm", "outside the torques"), ("3%,2%", "two relative"), ("2%,,1e-5", "empty part")):
        res, _ = cli("compare", HINGE, SYNTH, "--sigma", sigma)
        assert res.exit_code == 2 and needle in res.stderr, (sigma, res.stderr)


def test_cli_rows_csv_has_one_sign(tmp_path):
    import csv
    out = tmp_path / "rows.csv"
    res, _ = cli("compare", HINGE, SYNTH, "--csv", out)
    assert res.exit_code == 0
    rows = list(csv.DictReader(line for line in out.open() if not line.startswith("#")))
    head = out.read_text().splitlines()[:4]  # who it belongs to: version, joint, its file and hash, the data
    assert head[0].startswith("# bearingtrade ") and head[1] == "# joint: Precision revolute hinge (Table 1)"
    assert head[2].startswith(f"# file: {HINGE} (sha256 ") and head[3] == f"# data: {SYNTH}"
    assert len(rows) == 36 and {"line", "measured_Nm", "predicted_Nm", "error_Nm", "sigma_Nm", "z", "outlier"} <= set(rows[0])
    for r in rows:
        assert float(r["error_Nm"]) == pytest.approx(float(r["predicted_Nm"]) - float(r["measured_Nm"]), abs=1e-12)


def test_fit_cli_and_library_give_the_same_answer():
    from bearingtrade.fitting.workflow import fit_workflow
    from bearingtrade.io.measurements import read_measurements
    joint = load_joint(HINGE)
    lib = fit_workflow(Problem(joint, read_measurements(SYNTH, joint)), ["thermal_preload", "seal_drag"]).report
    res, doc = cli("fit", HINGE, SYNTH, "--with", "thermal_preload", "--with", "seal_drag", "--json")
    assert res.exit_code == 0
    for e, vals in lib["params"].items():
        for k, v in vals.items():
            assert doc["params"][e][k] == pytest.approx(v, rel=1e-9)
            assert doc["stderr"][e][k] == pytest.approx(lib["stderr"][e][k], rel=1e-9)
    assert doc["bic_after"] == pytest.approx(lib["bic_after"])
    # recovered planted values (0.9 N/K, 2.5e-4 N*m) within 3 standard errors
    assert abs(doc["params"]["thermal_preload"]["slope_N_per_K"] - 0.9) < 3 * doc["stderr"]["thermal_preload"]["slope_N_per_K"]
    assert abs(doc["params"]["seal_drag"]["torque_Nm"] - 2.5e-4) < 3 * doc["stderr"]["seal_drag"]["torque_Nm"]


def test_bic_after_one_fit_equals_bic_before_the_next(tmp_path):
    step1 = tmp_path / "step1.toml"
    _, one = cli("fit", HINGE, SYNTH, "--with", "thermal_preload", "--write", step1, "--json")
    _, two = cli("fit", step1, SYNTH, "--with", "seal_drag", "--json")
    assert two["bic_before"] == pytest.approx(one["bic_after"], abs=1e-6)


def test_a_fit_on_a_weak_test_does_not_claim_to_reach_the_noise():
    # seal drag fitted to 5 settings x 2 readings: the F test on (4, 5) dof passes, but it would pass a fit
    # leaving ~2.5x the noise one time in five, so the summary says so instead of "reaches the noise"
    from bearingtrade.fitting.workflow import fit_workflow, summary_line
    design = {"axial_preload_N": STEP_DESIGNS["5x2"]}
    y = noisy(true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=3e-4)]), 1)
    out = fit_workflow(Problem(JOINT, dataset({**design, "torque_Nm": y})), ["seal_drag"])
    fa = out.report["fitness_after"]
    assert fa["passes"] and fa["weak"] and fa["detects_rms_over_noise"] > 1.5
    line = summary_line(out.report)
    assert "weak" in line and "reaches the noise (" not in line


def test_an_existing_effect_with_a_wrong_value_is_never_within_noise():
    # The joint has seal_drag = 1e-4 N*m; the data were made with 4e-4 (2 % declared, 10 settings x 3).
    # diagnose refits the joint's own effects with every candidate, so its baseline reaches the noise; it
    # must say the configured value is off (kind refit_existing, with the value), never "within noise".
    # With the right configured value the verdict stays within noise.
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 10), 3)}
    wrong = JOINT.replace(effects=[planted(JOINT, "seal_drag", torque_Nm=1e-4)])
    right = JOINT.replace(effects=[planted(JOINT, "seal_drag", torque_Nm=4e-4)])
    kinds = {"wrong": [], "right": []}
    for seed in SEEDS:
        y = noisy(true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=4e-4)]), seed)
        for label, joint in (("wrong", wrong), ("right", right)):
            r = diagnose(Problem(joint, dataset({**design, "torque_Nm": y}), declared=declared_from_text("2%")))
            v = r["verdict"]
            kinds[label].append(v["kind"])
            if label == "wrong":
                assert not reassures(v), (seed, v["message"])
                assert r["existing_refit"]["significant"] and "configured 0.0001" in v["message"]
    assert kinds["wrong"].count("refit_existing") >= 19, kinds["wrong"]
    assert kinds["right"].count("refit_existing") <= 1 and kinds["right"].count("within_noise") >= 17, kinds["right"]


def test_robust_with_only_replicates_as_the_floor_still_finds_gross_rows():
    # 15 settings x 2, 2 % noise, seal drag planted, 3 rows moved by 10-15 sd, nothing declared: the floor is
    # the replicates' pure error, which the gross rows inflate ~10x. --robust must scale from a robust
    # within-group spread instead, or it flags nothing (it did, in 20/20 seeds).
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 15), 2)}
    exact = named = 0
    for seed in SEEDS:
        rng = np.random.default_rng(100 + seed)
        true = true_torque(design, [planted(JOINT, "seal_drag", torque_Nm=3e-4)])
        y = noisy(true, seed)
        rows = rng.choice(y.size, 3, replace=False)
        y[rows] += rng.choice([-1, 1], 3) * rng.uniform(10, 15, 3) * 0.02 * true[rows]
        prob = Problem(JOINT, dataset({**design, "torque_Nm": y}))
        assert prob.floor.source == "replicates"
        r = diagnose(prob, robust=True)
        exact += sorted(r["robust"]["lines"]) == sorted(prob.lines[i] for i in rows)
        named += r["verdict"]["effect"] == "seal_drag" and r["verdict"]["confidence"] in ("high", "moderate")
        assert not reassures(r["verdict"])
    assert exact >= 17 and named >= 17, (exact, named)


def test_a_wrong_existing_value_is_stated_as_the_named_model_refits_it():
    # joint: preload_error = +0.10; truth: -0.05 and load_friction f1 = 2e-3 (12 settings x 3, replicates).
    # The verdict names load_friction; the value it states for preload_error must be the one refitted
    # together with load_friction (near -0.05), not the +0.21 that "add nothing" wants.
    import re
    design = {"axial_preload_N": np.repeat(np.linspace(40, 300, 12), 3)}
    joint = JOINT.replace(effects=[planted(JOINT, "preload_error", fraction=0.10)])
    truth = [planted(JOINT, "preload_error", fraction=-0.05), planted(JOINT, "load_friction", f1=2e-3)]
    named = 0
    for seed in range(10):
        y = noisy(true_torque(design, truth), seed)
        r = diagnose(Problem(joint, dataset({**design, "torque_Nm": y})))
        v = r["verdict"]
        assert not reassures(v)
        if v["kind"] != "found":
            continue  # e.g. confounded with hysteresis_loss_factor on some seeds: no value is claimed for it
        named += v["effect"] == "load_friction"
        stated = float(re.search(r"preload_error\.fraction = (-?[0-9.e+-]+)", v["message"]).group(1))
        assert abs(stated + 0.05) < 0.03, (seed, stated)
        assert r["existing_refit"]["values"][0].startswith(f"preload_error.fraction = {stated:.4g}")
    assert named >= 8, named
