"""The library face of the measurement half: bearingtrade.compare/diagnose/fit and bearingtrade.fitting.Analysis.

The calls must give exactly the CLI's ``--json`` (same functions underneath), accept what ``--sigma``
accepts, refuse wrong arguments by name, print a plain-text report that says what the numbers say,
and keep ``import bearingtrade`` light.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import bearingtrade
from bearingtrade.cli import app
from bearingtrade.errors import ConfigError, FitError, InputError
from bearingtrade.fitting import Analysis, Comparison, Diagnosis, FitReport
from bearingtrade.formats import fmt_p
from bearingtrade.reporting.reports import jsonable

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs/hinge.toml")
SYNTH = str(ROOT / "examples/hinge_synthetic.csv")
PAPER = str(ROOT / "examples/paper_breakaway.csv")


@pytest.fixture(scope="module")
def joint():
    return bearingtrade.load_joint(HINGE)


@pytest.fixture(scope="module")
def data(joint):
    return bearingtrade.read_measurements(SYNTH, joint)


def cli_json(*args):
    res = CliRunner().invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def flat(text):
    # the report is wrapped at 78 columns: compare its words
    return " ".join(text.split())


def as_json(result):
    # the conversion the CLI's --json makes (numpy arrays to lists, NaN to null)
    return json.loads(json.dumps(jsonable(result.as_dict()), allow_nan=False))


def test_the_readme_example_runs_and_reports(joint, data):
    # the front README's lines, verbatim (paths from the repository root)
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        from bearingtrade import compare, diagnose, fit, load_joint, read_measurements  # noqa: F401
        j = load_joint("configs/hinge.toml")
        d = read_measurements("examples/hinge_synthetic.csv", j)
        dg = diagnose(j, d, sigma="2%")
        text = dg.report()
        result = fit(j, d, ["thermal_preload", "seal_drag"], sigma="2%")
        report = result.report()
    finally:
        os.chdir(cwd)
    assert isinstance(dg, Diagnosis) and isinstance(result, FitReport)
    # the planted pair is what the verdict names, and the fit reaches the 2 % noise
    assert dg.best == "thermal_preload" and dg.data["verdict"]["also"] == ["seal_drag"]
    assert dg.verdict in flat(text) and "noise floor: declared 2 % of reading" in text
    p = result.params
    se = result.stderr
    assert f"{p['thermal_preload']['slope_N_per_K']:.5g} +/- {se['thermal_preload']['slope_N_per_K']:.2g} N/K" in report
    assert f"{p['seal_drag']['torque_Nm']:.5g} +/- {se['seal_drag']['torque_Nm']:.2g} N*m" in report
    assert result.rmse_after_Nm < 0.25 * result.rmse_before_Nm
    assert result.data["fitness_after"]["passes"] and "The fit reaches the noise" in report
    for line in text.splitlines() + report.splitlines():
        assert len(line) <= 78, line


def test_results_are_the_cli_json(joint, data):
    # same call path: every key and number of --json, exactly (the date of a fit aside: the same day)
    assert as_json(bearingtrade.compare(joint, data, sigma="2%")) == cli_json("compare", HINGE, SYNTH, "--sigma", "2%")
    assert as_json(bearingtrade.diagnose(joint, data, sigma="2%")) == cli_json("diagnose", HINGE, SYNTH, "--sigma",
                                                                               "2%")
    got = as_json(bearingtrade.fit(joint, data, ["thermal_preload", "seal_drag"], sigma="2%"))
    want = cli_json("fit", HINGE, SYNTH, "--with", "thermal_preload", "--with", "seal_drag", "--sigma", "2%")
    assert got == want
    assert got["params"]["seal_drag"]["torque_Nm"] == pytest.approx(2.525e-4, rel=1e-3)  # the README's value


def test_a_path_a_number_and_the_fitting_class_give_the_same(joint, data):
    # data as a path, sigma as a number in N*m (= --sigma 1.5e-4Nm), and Analysis directly: one answer
    by_path = bearingtrade.compare(joint, SYNTH, sigma=1.5e-4)
    want = cli_json("compare", HINGE, SYNTH, "--sigma", "1.5e-4Nm")
    assert as_json(by_path) == want
    assert isinstance(by_path, Comparison) and by_path.rmse_Nm == want["metrics"]["rmse_Nm"]
    direct = Analysis(joint, data, sigma=1.5e-4).compare()
    assert as_json(direct) == want
    assert direct.noise == want["noise"]["text"] and "0.00015 N*m" in direct.noise


def test_breakaway_data_and_no_sigma(joint):
    # the paper's breakaway angles, no declaration: the angle error model, as the CLI chooses it
    res = bearingtrade.diagnose(joint, PAPER)
    want = cli_json("diagnose", HINGE, PAPER)
    assert as_json(res) == want and res.data["error_model"] == "angle"
    assert res.confidence == want["verdict"]["confidence"] and res.verdict in flat(res.report())


def test_a_fitted_joint_predicts_what_the_fit_says(joint, data):
    # result.joint carries the fitted effects: its own prediction has the RMSE the report gives
    r = bearingtrade.fit(joint, data, "seal_drag", sigma="2%")
    pred = np.asarray(Analysis(r.joint, data, sigma="2%").problem.predict(r.joint.effects).torque_Nm)
    y = np.asarray(data.torque_Nm)
    assert math.sqrt(np.mean((pred - y) ** 2)) == pytest.approx(r.rmse_after_Nm, rel=1e-9)
    assert [s.name for s in r.joint.effects] == ["seal_drag"]


@pytest.mark.parametrize("seed", range(4))
def test_a_planted_effect_is_recovered_and_nothing_is_invented(joint, seed):
    # planted seal drag + 2 % noise: the fit finds it within 4 SE; with nothing planted, diagnose's
    # verdict is not "found" (the library must not invent an effect)
    from bearingtrade.fitting.data import Measurements
    from bearingtrade.fitting.synthetic import planted, simulate
    rng = np.random.default_rng(100 + seed)
    design = {"axial_preload_N": rng.uniform(60, 200, 30), "temperature_C": rng.uniform(-20, 60, 30)}

    def table(effects):
        cols = simulate(joint, design, effects, relative_noise=0.02, seed=seed)
        return Measurements(path=Path(f"seed{seed}.csv"), torque_Nm=cols["torque_Nm"], measured_column="torque_Nm",
                            sigma_Nm=None, overrides={"axial_preload_N": cols["axial_preload_N"]},
                            conditions={"temperature_C": cols["temperature_C"]}, lines=list(range(2, 32)))
    truth = 3e-4
    r = bearingtrade.fit(joint, table([planted(joint, "seal_drag", torque_Nm=truth)]), ["seal_drag"], sigma="2%")
    v, se = r.params["seal_drag"]["torque_Nm"], r.stderr["seal_drag"]["torque_Nm"]
    assert abs(v - truth) < 4 * se and se < 0.2 * truth
    clean = bearingtrade.diagnose(joint, table([]), sigma="2%")
    assert clean.data["verdict"]["kind"] != "found", clean.verdict


def test_wrong_arguments_are_named(joint, data, tmp_path):
    with pytest.raises(ConfigError, match="2 parsecs"):
        bearingtrade.compare(joint, data, sigma="2 parsecs")
    with pytest.raises(InputError, match="sigma = -1"):
        bearingtrade.compare(joint, data, sigma=-1)
    with pytest.raises(InputError, match="sigma = True"):
        bearingtrade.compare(joint, data, sigma=True)
    with pytest.raises(InputError, match="error_model = 'loud'"):
        bearingtrade.compare(joint, data, error_model="loud")
    with pytest.raises(InputError, match="read_measurements"):
        Analysis(joint, SYNTH)  # the fitting layer reads no files: it says where to read one
    with pytest.raises(InputError, match="not a dict"):
        Analysis(joint, {"torque_Nm": [1.0]})
    with pytest.raises(InputError, match="name at least one effect"):
        bearingtrade.fit(joint, data, [])
    with pytest.raises(FitError, match="unknown effect.*seal_drag"):
        bearingtrade.fit(joint, data, ["seal_drga"])
    missing = tmp_path / "none.csv"
    with pytest.raises(bearingtrade.BearingtradeError, match="none.csv"):
        bearingtrade.compare(joint, missing)


def test_import_stays_light():
    # fails if the facade or the fitting face imports scipy, matplotlib, pint or the CLI at import
    code = ("import sys, bearingtrade, bearingtrade.fitting; "
            "print(','.join(m for m in ('scipy', 'matplotlib', 'pint', 'typer', 'rich', 'bearingtrade.io', "
            "'bearingtrade.fitting.diagnose') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == ""
    assert {"compare", "diagnose", "fit", "read_measurements"} <= set(bearingtrade.__all__)


@pytest.mark.parametrize("p, text", [(None, "-"), (0.0, "< 1e-300"), (1e-320, "< 1e-300"), (0.57, "0.57"),
                                     (0.996, "1"), (0.0012, "0.0012"), (0.001, "0.001"), (0.00012, "1.2e-4"),
                                     (2.1e-5, "2.1e-5"), (1e-5, "1e-5"), (4.9e-10, "4.9e-10"), (1.0, "1")])
def test_one_p_value_format(p, text):
    # one convention for tables, sentences and reports: 2 significant digits, unpadded exponent below 1e-3
    from bearingtrade.fitting import noise, residuals  # noqa: F401  (both layers use this one function)
    assert fmt_p(p) == text
    assert noise.fmt_p is fmt_p
