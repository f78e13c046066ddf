"""Plausibility of fitted values (issue #18 item 5): a note names the value and the range, with a source;
the fitted value is never refused or changed. Measured on data with a planted value plus noise, over seeds."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.fitting.synthetic import planted, simulate
from bearingtrade.io.config import load_joint
from bearingtrade.model.plausible import RANGES, plausibility_notes

SEEDS = range(4)


def _data(tmp_path, joint, seed, effects=()):
    rng = np.random.default_rng(seed)
    design = {"axial_preload_N": rng.uniform(40, 400, 16)}
    cols = simulate(joint, design, effects, relative_noise=0.01, seed=seed)
    p = tmp_path / f"d{seed}.csv"
    p.write_text("axial_preload_N,torque_Nm\n" + "\n".join(f"{a:.10g},{t:.10g}" for a, t in
                                                           zip(cols["axial_preload_N"], cols["torque_Nm"])) + "\n")
    return p


def _joint(tmp_path, lubrication=None, mu=None):
    toml = tmp_path / f"j_{lubrication}_{mu}.toml"
    text = "[friction]\n" + (f'lubrication = "{lubrication}"\n' if lubrication else "") + \
        (f"sliding_mu = {mu}\n" if mu is not None else "")
    toml.write_text(text)
    return toml


def _fit(args):
    res = CliRunner().invoke(app, ["fit", *args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_high_mu_on_an_oil_lubricated_joint_gets_a_note_and_is_kept(tmp_path, seed):
    truth = _joint(tmp_path, mu=0.63)
    data = _data(tmp_path, load_joint(truth), seed)
    doc = _fit([str(_joint(tmp_path, "oil")), str(data), "--free", "sliding_mu"])
    mu = doc["params"]["sliding_mu"]["sliding_mu"]
    assert mu == pytest.approx(0.63, rel=0.05)  # fitted as the data say: never clipped to the range
    notes = doc["plausibility"]
    assert len(notes) == 1 and notes[0]["parameter"] == "sliding_mu" and notes[0]["range"] == "0.005 to 0.2"
    assert f"sliding_mu = {mu:.4g}" in notes[0]["message"] and "lubrication: oil" in notes[0]["message"]
    assert "Bhushan" in notes[0]["source"]


@pytest.mark.parametrize("seed", SEEDS)
def test_a_plausible_mu_gets_no_note(tmp_path, seed):
    truth = _joint(tmp_path, mu=0.08)
    data = _data(tmp_path, load_joint(truth), seed)
    for lub in ("oil", "grease", "solid", None):  # 0.08 is plausible in every regime
        doc = _fit([str(_joint(tmp_path, lub)), str(data), "--free", "sliding_mu"])
        assert doc["plausibility"] == []
    doc = _fit([str(_joint(tmp_path, "dry")), str(data), "--free", "sliding_mu", "--free", "hysteresis_loss_factor"])
    assert doc["plausibility"] == []


def test_without_a_declared_regime_the_note_says_which_regime_it_fits(tmp_path):
    data = _data(tmp_path, load_joint(_joint(tmp_path, mu=0.63)), 0)
    res = CliRunner().invoke(app, ["fit", str(_joint(tmp_path)), str(data), "--free", "sliding_mu"])
    msg = " ".join(res.output.split())
    assert res.exit_code == 0
    assert "inside 0.05 to 1 for dry or solid-lubricated contacts: implausible if the joint is oil- or " \
           "grease-lubricated" in msg


@pytest.mark.parametrize("seed", SEEDS)
def test_a_preload_error_beyond_half_gets_a_note_in_fit_and_diagnose(tmp_path, seed):
    joint = load_joint()
    data = _data(tmp_path, joint, seed, [planted(joint, "preload_error", fraction=0.9)])
    doc = _fit([str(_joint(tmp_path)), str(data), "--with", "preload_error"])
    assert doc["params"]["preload_error"]["fraction"] == pytest.approx(0.9, rel=0.1)
    assert [n["parameter"] for n in doc["plausibility"]] == ["preload_error.fraction"]
    assert "-0.5 to 0.5" in doc["plausibility"][0]["message"]
    res = CliRunner().invoke(app, ["diagnose", str(_joint(tmp_path)), str(data), "--json"])
    cands = {c["effect"]: c for c in json.loads(res.stdout)["candidates"]}
    assert [n["parameter"] for n in cands["preload_error"]["plausibility"]] == ["preload_error.fraction"]
    assert cands["seal_drag"]["plausibility"] == []


def test_ranges_table_and_closed_cases():
    # every range has a source and a short citation; the relative preload range is judged against the config
    assert all(r.source and r.cite and r.low < r.high for r in RANGES)
    assert plausibility_notes({"youngs_modulus_Pa": {"youngs_modulus_Pa": 200e9}}) == []
    [n] = plausibility_notes({"youngs_modulus_Pa": {"youngs_modulus_Pa": 2e9}})
    assert "youngs_modulus_Pa = 2e+09 Pa lies outside 5e+10 to 6.5e+11 Pa" in n["message"]
    [n] = plausibility_notes({"hysteresis_loss_factor": {"hysteresis_loss_factor": 0.05}})
    assert n["range"] == "1e-05 to 0.02"
    assert plausibility_notes({"axial_preload_N": {"axial_preload_N": 160.0}}, {"axial_preload_N": 110.0}) == []
    [n] = plausibility_notes({"axial_preload_N": {"axial_preload_N": 200.0}}, {"axial_preload_N": 110.0})
    assert "+82% of the configured 110 N" in n["message"]
    # a regime narrows mu to its own range: 0.63 is plausible dry, not with oil
    assert plausibility_notes({"sliding_mu": {"sliding_mu": 0.63}}, lubrication="dry") == []
    assert len(plausibility_notes({"sliding_mu": {"sliding_mu": 0.63}}, lubrication="grease")) == 1


def test_lubrication_key_is_validated_and_written_back(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[friction]\nlubrication = "water"\n')
    res = CliRunner().invoke(app, ["torque", str(bad)])
    assert res.exit_code == 2 and "'dry', 'solid', 'oil', 'grease'" in res.output
    from bearingtrade.io.config import joint_to_toml
    assert joint_to_toml(load_joint(_joint(tmp_path, "Grease")))["friction"]["lubrication"] == "grease"
