"""From "no library effect explains it" to the missing term: diagnose proposes a form from its grammar, fitted
in the model; --write-plugin writes it as an ordinary plug-in file; fit with it and the error falls.

Three classes outside the library, planted over seeds and two designs each: a power law in speed (grease
churning, c w^(2/3)), a scale by a text label (one lot 12 % high), and mu linear in temperature. Data with
nothing missing must give no proposal (at least 19 of 20 seeds).
"""
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.effects.plugins import build_registry
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.grammar import terms_for
from bearingtrade.fitting.noise import DeclaredNoise
from bearingtrade.fitting.problem import Problem
from bearingtrade.fitting.structure import residual_structure
from bearingtrade.fitting.workflow import fit_workflow
from bearingtrade.io.plugin_file import plugin_source

from test_honest_diagnosis import JOINT, dataset, noisy, true_torque

SIGMA = DeclaredNoise(relative=0.02)
ROOT = Path(__file__).parents[1]
HINGE = ROOT / "configs" / "hinge.toml"


# Two readings at every setting: a fit that is right leaves chi^2/dof above 1.25^2 in under 1 % of data sets
# on ~45 dof (on ~20 dof, one in 15 would, and "reaches <= 1.25 x the noise" would be a coin toss of the noise).

def grease_design(design):
    speeds = {"a": [0.25, 0.5, 1, 2, 4, 8, 16, 32], "b": [0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 13.0, 20.0]}[design]
    f, w = np.meshgrid([60.0, 110.0, 160.0], speeds, indexing="ij")
    return {"axial_preload_N": np.repeat(f.ravel(), 2), "speed_deg_s": np.repeat(w.ravel(), 2)}


def grease_problem(seed, design="a", c=1e-3, p=2 / 3, planted=True):
    d = grease_design(design)
    extra = c * (d["speed_deg_s"] / 4.0) ** p if planted else 0.0
    return Problem(JOINT, dataset({**d, "torque_Nm": noisy(true_torque(d) + extra, seed)}), declared=SIGMA)


def lot_problem(seed, design="a", high=1.12, planted=True):
    if design == "a":  # 8 preloads x 3 lots x 2 readings
        f, lots = np.repeat(np.linspace(40, 200, 8), 6), np.tile(["A", "A", "B", "B", "C", "C"], 8)
    else:  # 12 preloads x 2 lots x 2 readings, named lots
        f, lots = np.repeat(np.linspace(50, 250, 12), 4), np.tile(["L-0917", "L-0917", "L-1022", "L-1022"], 12)
    d = {"axial_preload_N": f}
    scale = np.where(lots == ("B" if design == "a" else "L-1022"), high, 1.0) if planted else 1.0
    m = dataset({**d, "torque_Nm": noisy(true_torque(d) * scale, seed)})
    m.labels = {"lot": list(lots)}
    return Problem(JOINT, m, declared=SIGMA)


def mu_t_problem(seed, design="a", k=0.004, planted=True):
    temps = {"a": [-40.0, -20.0, 0.0, 20.0, 40.0, 60.0], "b": [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0]}[design]
    f, t = np.meshgrid([60.0, 110.0, 160.0], temps, indexing="ij")
    d = {"axial_preload_N": np.repeat(f.ravel(), 2), "temperature_C": np.repeat(t.ravel(), 2)}
    mu = 0.3 * (1 + (k if planted else 0.0) * (d["temperature_C"] - 20))
    return Problem(JOINT, dataset({**d, "torque_Nm": noisy(true_torque(d, inputs_override={"sliding_mu": mu}),
                                                              seed)}), declared=SIGMA)


def write_and_fit(prob, rep, tmp_path, number=0):
    """Write proposal ``number`` as a plug-in file, load it as a user would, and fit it in the joint."""
    import dataclasses
    p = rep["proposals"]["proposals"][number]
    path = tmp_path / f"{p['effect']}.py"
    path.write_text(plugin_source(p, rep, path))
    registry = build_registry([path])
    joint = dataclasses.replace(prob.joint, registry=registry)
    out = fit_workflow(Problem(joint, prob.data, declared=prob.declared), with_=[p["effect"]])
    return p, out.report


SEEDS = range(3)


@pytest.mark.parametrize("design", ["a", "b"])
def test_a_power_law_in_speed_is_proposed_as_grease_churning_and_its_fit_reaches_the_noise(design, tmp_path):
    for seed in SEEDS:
        prob = grease_problem(100 + seed, design)
        rep = diagnose(prob)
        v = rep["verdict"]
        assert v["confidence"] in ("none", "low"), (seed, v["message"])  # no library effect reaches the noise
        top = rep["proposals"]["proposals"][0]
        assert top["effect"] == "grease_churning" and top["columns"] == ["speed_deg_s"], (seed, top["title"])
        assert top["delta_bic_vs_library"] <= -6 and top["held_out_rmse_Nm"] < rep["proposals"][
            "library_held_out_rmse_Nm"]
        assert "grease churning" in v["message"]
        p, fitted = write_and_fit(prob, rep, tmp_path)
        assert fitted["fitness_after"]["rms_over_noise"] <= 1.25, (seed, fitted["fitness_after"])
        exponent = fitted["params"]["grease_churning"]["exponent"]
        assert abs(exponent - 2 / 3) <= 0.12, (seed, exponent)
        assert fitted["rmse_after_Nm"] < 0.5 * fitted["rmse_before_Nm"]


@pytest.mark.parametrize("design", ["a", "b"])
def test_a_lot_running_high_is_proposed_as_a_scale_by_the_label_column(design, tmp_path):
    for seed in SEEDS:
        prob = lot_problem(200 + seed, design)
        rep = diagnose(prob)
        # the label column now takes part in the structure tests
        assert any(f["columns"] == ["lot"] and f["significant"] for f in rep["structure"]["findings"]), seed
        top = rep["proposals"]["proposals"][0]
        assert top["columns"] == ["lot"] and top["rule"] == "label_scale", (seed, top["title"])
        p, fitted = write_and_fit(prob, rep, tmp_path)
        assert fitted["fitness_after"]["rms_over_noise"] <= 1.25, (seed, fitted["fitness_after"])
        high = "scale_B" if design == "a" else "scale_L_1022"
        assert fitted["params"]["lot_scale"][high] == pytest.approx(0.12, abs=0.03)


@pytest.mark.parametrize("design", ["a", "b"])
def test_mu_linear_in_temperature_is_proposed_with_temperature(design, tmp_path):
    for seed in SEEDS:
        prob = mu_t_problem(300 + seed, design)
        rep = diagnose(prob)
        assert rep["verdict"]["confidence"] != "high"
        top = rep["proposals"]["proposals"][0]
        assert top["columns"] == ["temperature_C"] and top["rule"] in ("linear_mu", "exp_mu"), (seed, top["title"])
        p, fitted = write_and_fit(prob, rep, tmp_path)
        assert fitted["fitness_after"]["rms_over_noise"] <= 1.25, (seed, fitted["fitness_after"])
        if top["rule"] == "linear_mu":
            assert fitted["params"][p["effect"]]["slope_per_C"] == pytest.approx(0.004, abs=0.001)


@pytest.mark.parametrize("make", [grease_problem, lot_problem])
def test_nothing_is_proposed_on_data_with_nothing_missing(make):
    proposed = 0
    for seed in range(20):
        rep = diagnose(make(400 + seed, planted=False))
        proposed += bool(rep["proposals"]["proposals"])
        assert rep["verdict"]["confidence"] in ("none", "low"), (seed, rep["verdict"]["message"])
    assert proposed <= 1, proposed


def test_a_library_effect_leaving_an_interaction_is_never_high_confidence():
    # a torque from preload x temperature jointly (outside the library): the best library effect, thermal_preload,
    # leaves about 2 times the noise; it may be named, but only as explaining part, never with high confidence
    temps = [0.0, 20.0, 40.0, 60.0]
    f, t = np.meshgrid([60.0, 110.0, 160.0, 210.0], temps, indexing="ij")
    d = {"axial_preload_N": np.repeat(f.ravel(), 2), "temperature_C": np.repeat(t.ravel(), 2)}
    named = 0
    for seed in range(6):
        extra = 1e-7 * (d["axial_preload_N"] - 110) * (d["temperature_C"] - 30)
        prob = Problem(JOINT, dataset({**d, "torque_Nm": noisy(true_torque(d) + extra, 500 + seed)}), declared=SIGMA)
        rep = diagnose(prob)
        v = rep["verdict"]
        assert v["confidence"] in ("none", "low"), (seed, v["message"])
        if v["effect"] is not None:
            c = next(c for c in rep["candidates"] if c["effect"] == v["effect"])
            named += c["fitness"]["rms_over_noise"] > 1.5
            assert v["kind"] in ("explains_part", "confounded"), (seed, v["kind"])
    assert named >= 3, named  # the case of the issue: a library effect whose fit leaves > 1.5 x the noise


def test_label_columns_enter_the_holm_family_of_structure_tests():
    rng = np.random.default_rng(7)
    x = np.repeat(np.arange(8.0), 3)
    lots = np.tile(["A", "B", "C"], 8)
    r = rng.standard_normal(x.size) + np.where(lots == "B", 3.0, 0.0)
    plain = residual_structure({"x": x}, r, sigma_known=True)
    both = residual_structure({"x": x}, r, sigma_known=True, labels={"lot": lots})
    assert both.to_dict()["tests_run"] == plain.to_dict()["tests_run"] + 2  # kruskal by lot, lot x x
    hit = next(f for f in both.findings if f["columns"] == ["lot"])
    assert hit["significant"] and "over 3 labels" in hit["sentence"]
    # a slope along x that differs between the lots: the label x column test sees it
    r2 = rng.standard_normal(x.size) + np.where(lots == "C", 1.0, 0.0) * (x - 3.5)
    inter = next(f for f in residual_structure({"x": x}, r2, sigma_known=True, labels={"lot": lots}).findings
                 if f["columns"] == ["lot", "x"])
    assert inter["significant"] and inter["dof_num"] == 2
    # one label per row is an identifier, not a group: skipped with the reason
    ids = residual_structure({"x": x}, r, labels={"serial": [f"S{i}" for i in range(x.size)]})
    assert any(s["columns"] == ["serial"] and "identifier" in s["reason"] for s in ids.skipped)


def test_label_kruskal_is_scipys_kruskal_wallis():
    from scipy import stats
    from bearingtrade.fitting.structure.labels import label_kruskal
    rng = np.random.default_rng(3)
    r = np.round(rng.standard_normal(31), 1)  # ties
    codes = np.arange(31) % 4
    got = label_kruskal(codes, r)
    want = stats.kruskal(*[r[codes == g] for g in range(4)])
    assert got["statistic"] == pytest.approx(want.statistic, rel=1e-12)
    assert got["p_value"] == pytest.approx(want.pvalue, rel=1e-9)


# ----------------------------------------------------------------------------- the CLI loop, end to end

def cli(*args):
    from typer.testing import CliRunner
    from bearingtrade.cli import app
    res = CliRunner().invoke(app, [str(a) for a in args])
    return res, (json.loads(res.stdout) if "--json" in args and res.exit_code == 0 else None)


def write_csv(prob, path):
    d = prob.data
    cols = {**d.overrides, **d.conditions}
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*cols, *d.labels, "torque_Nm"])
        for i in range(d.n):
            w.writerow([f"{cols[c][i]:.8g}" for c in cols] + [d.labels[k][i] for k in d.labels]
                       + [f"{d.torque_Nm[i]:.8e}"])
    return path


def test_cli_write_plugin_then_fit_with_it(tmp_path):
    data = write_csv(lot_problem(7, "b"), tmp_path / "lots.csv")
    plug = tmp_path / "lot_effect.py"
    res, doc = cli("diagnose", HINGE, data, "--sigma", "2%", "--write-plugin", plug, "--json")
    assert res.exit_code == 0, res.output
    assert doc["plugin_written"] == {"path": str(plug), "effect": "lot_scale", "proposal": 1}
    text = plug.read_text()
    assert "from bearingtrade import Param, effect" in text and "@effect(" in text and "FOUND_ON = " in text
    assert "needs=('lot=L-1022',)" in text and str(data) in text
    # never overwritten without --force; nothing changes
    res, _ = cli("diagnose", HINGE, data, "--sigma", "2%", "--write-plugin", plug)
    assert res.exit_code == 2 and "--force" in res.output and plug.read_text() == text
    res, _ = cli("diagnose", HINGE, data, "--sigma", "2%", "--write-plugin", plug, "--proposal", "9", "--force")
    assert res.exit_code == 2 and "only" in res.output
    res, fitted = cli("fit", HINGE, data, "--sigma", "2%", "--plugin", plug, "--with", "lot_scale", "--json")
    assert res.exit_code == 0, res.output
    assert fitted["rmse_after_Nm"] < 0.5 * fitted["rmse_before_Nm"]
    assert fitted["fitness_after"]["rms_over_noise"] <= 1.25
    # the table output names the proposal
    res, _ = cli("diagnose", HINGE, data, "--sigma", "2%")
    assert res.exit_code == 0 and "Proposals outside the library" in res.output and "scale by lot" in res.output


def test_cli_write_plugin_with_nothing_proposed_writes_nothing(tmp_path):
    data = write_csv(grease_problem(401, planted=False), tmp_path / "clean.csv")
    plug = tmp_path / "none.py"
    res, _ = cli("diagnose", HINGE, data, "--sigma", "2%", "--write-plugin", plug)
    assert res.exit_code == 2 and "nothing to write" in res.output and not plug.exists()
    res, _ = cli("diagnose", HINGE, data, "--sigma", "2%", "--write-plugin", tmp_path / "x.txt")
    assert res.exit_code == 2 and ".py" in res.output


def test_a_harmonic_is_proposed_only_where_the_span_resolves_it():
    from test_honest_diagnosis import ripple_problem
    for seed in range(2):
        # 24 ripples per turn of 3e-4 N*m over one turn: the order, amplitude and noise are recovered
        rep = diagnose(ripple_problem(seed, column="angle_deg", declared=SIGMA))
        top = rep["proposals"]["proposals"][0]
        assert top["effect"] == "ripple_24_per_turn" and top["columns"] == ["angle_deg"]
        assert abs(top["params"]["amplitude_Nm"]) == pytest.approx(3e-4, rel=0.1) and top["rms_over_noise"] < 1.25
        # the same ripple over 20 deg holds 1.3 cycles: the grammar has no harmonic for it
        prob = ripple_problem(seed, column="angle_deg", angles=np.arange(0, 20.0, 0.5), declared=SIGMA)
        assert not any(t["rule"] == "harmonic" for t in terms_for(prob, prob.y - prob.y.mean()))
