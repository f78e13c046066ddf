"""Wide files: the residual-structure tests screen many logged channels (fitting/screen.py), and the
[uncertainty] band rebases on many distinct nominals in one step (fitting/compare._affine_band)."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade import load_joint
from bearingtrade.cli import app
from bearingtrade.fitting import compare as C
from bearingtrade.fitting.screen import MAX_OTHER_COLUMNS
from bearingtrade.studies.distributions import input_range, parse_distribution

HINGE = "configs/hinge.toml"


def _wide(path, seed, channels=300, rows=60, planted="ch17", effect=0.25):
    rng = np.random.default_rng(seed)
    p = rng.uniform(40, 300, rows)
    ch = rng.normal(size=(rows, channels))
    t = load_joint(HINGE).evaluate({"axial_preload_N": p}).torque_Nm * (1 + 0.02 * rng.normal(size=rows))
    if planted:
        t = t * (1 + effect * ch[:, int(planted[2:])])
    names = ["axial_preload_N", "torque_Nm"] + [f"ch{i}" for i in range(channels)]
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, np.column_stack([p, t, ch]), fmt="%.8g", delimiter=",")


def _compare(*args):
    res = CliRunner().invoke(app, ["compare", *args, "--json"])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)["structure"]


@pytest.mark.parametrize("seed", range(5))
def test_a_planted_channel_is_screened_in_and_found(tmp_path, seed, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    _wide(tmp_path / "w.csv", seed)
    s = _compare(HINGE, str(tmp_path / "w.csv"), "--sigma", "2%")
    screen = [k for k in s["skipped"] if k["test"] == "screen"]
    assert len(screen) == 1 and len(screen[0]["columns"]) == 300 - MAX_OTHER_COLUMNS
    assert "ch17" not in screen[0]["columns"] and "--max-columns" in screen[0]["reason"]
    assert any(f["significant"] and "ch17" in f["columns"] for f in s["findings"])
    tested = {c for f in s["findings"] for c in f["columns"]}
    assert "axial_preload_N" in tested and len(tested - {"axial_preload_N"}) <= MAX_OTHER_COLUMNS


def test_no_channel_effect_no_finding_and_the_cap_is_an_option(tmp_path, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    _wide(tmp_path / "w.csv", 11, channels=40, planted=None)
    s = _compare(HINGE, str(tmp_path / "w.csv"), "--sigma", "2%")
    assert not any(f["significant"] and any(c.startswith("ch") for c in f["columns"]) for f in s["findings"])
    assert [len(k["columns"]) for k in s["skipped"] if k["test"] == "screen"] == [40 - MAX_OTHER_COLUMNS]
    s = _compare(HINGE, str(tmp_path / "w.csv"), "--sigma", "2%", "--max-columns", "40")
    assert not [k for k in s["skipped"] if k["test"] == "screen"]


def test_a_narrow_file_is_not_screened(monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    s = _compare(HINGE, "examples/hinge_synthetic.csv", "--sigma", "2%")
    assert not [k for k in s["skipped"] if k["test"] == "screen"]


def test_the_screen_note_is_shown_in_the_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    _wide(tmp_path / "w.csv", 2, channels=30)
    res = CliRunner().invoke(app, ["diagnose", HINGE, str(tmp_path / "w.csv"), "--sigma", "2%"],
                             env={"COLUMNS": "80"})
    assert res.exit_code == 0
    assert "10 other column(s) were not tested" in " ".join(res.stdout.split())


@pytest.mark.parametrize("src", ["10%", "35%", 150.0])
def test_affine_band_equals_the_value_by_value_band(src):
    key, valid = "axial_preload_N", input_range("axial_preload_N")
    nominal = np.random.default_rng(0).uniform(20, 400, 500)
    notes = []
    lo, hi = C._affine_band(key, None, src, nominal, valid, parse_distribution, notes)
    for u, a, b in zip(nominal, lo, hi):
        d = parse_distribution(key, src, float(u), valid)
        assert (a, b) == pytest.approx(d.band(), rel=1e-12)
    truncated = src == 150.0  # 150 N off a preload below 150 N crosses the valid range (0, inf)
    assert bool(notes) == truncated and (not truncated or "more nominal values" in notes[-1])


def test_affine_band_declines_few_values_and_non_band_forms():
    key, valid = "axial_preload_N", input_range("axial_preload_N")
    few = np.linspace(50, 200, 5)
    assert C._affine_band(key, None, "10%", few, valid, parse_distribution, []) is None
    many = np.linspace(50, 200, 200)
    assert C._affine_band(key, None, {"dist": "normal", "sd": "5%"}, many, valid, parse_distribution, []) is None


def test_the_band_in_row_blocks_equals_the_band_of_all_rows(tmp_path, monkeypatch):
    """compare's [uncertainty] band on a long table is evaluated in row blocks: the same document."""
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    rng = np.random.default_rng(4)
    n = 700
    cols = {"axial_preload_N": rng.uniform(20, 400, n), "speed_deg_s": rng.uniform(0.1, 10, n),
            "temperature_C": rng.uniform(-10, 50, n), "rotation_deg": rng.uniform(0.001, 5, n)}
    cols["torque_Nm"] = load_joint(HINGE).evaluate({"axial_preload_N": cols["axial_preload_N"]}).torque_Nm \
        * (1 + 0.05 * rng.normal(size=n))
    path = tmp_path / "t.csv"
    with open(path, "w") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, np.column_stack(list(cols.values())), fmt="%.8g", delimiter=",")

    def run():
        res = CliRunner().invoke(app, ["compare", HINGE, str(path), "--json"])
        assert res.exit_code == 0, res.stderr
        return json.loads(res.stdout)

    whole = run()
    assert whole["band_Nm"]["parameters"].keys() == {"axial_preload_N", "sliding_mu"}
    monkeypatch.setattr(C, "BAND_BLOCK_ROWS", 64)  # 11 blocks, the last one short
    blocked = run()
    assert blocked["band_Nm"] == whole["band_Nm"]
    assert blocked == whole


@pytest.mark.parametrize("seed", range(3))
def test_the_proposal_search_takes_the_screened_columns_and_finds_the_planted_channel(tmp_path, seed, monkeypatch):
    """300 channels: the grammar is built on the model's columns + MAX_OTHER_COLUMNS screened ones (not ~1500
    one-column terms and 45 000 products), says which it left out, and still proposes the planted ch17 term."""
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    _wide(tmp_path / "w.csv", seed)
    res = CliRunner().invoke(app, ["diagnose", HINGE, str(tmp_path / "w.csv"), "--sigma", "2%", "--json"])
    assert res.exit_code == 0, res.stderr
    p = json.loads(res.stdout)["proposals"]
    assert p["searched"] and len(p["screened_out"]) == 300 - MAX_OTHER_COLUMNS and "ch17" not in p["screened_out"]
    assert "not searched" in p["note"] and "--max-columns" in p["note"]
    searched = {f"ch{i}" for i in range(300)} - set(p["screened_out"])
    assert all(set(x["columns"]) <= searched | {"axial_preload_N"} for x in p["proposals"])
    # one-column terms on 21 columns plus products of pairs among them: far fewer than the file's 45 000 pairs
    assert p["tried"] <= 6 * (MAX_OTHER_COLUMNS + 1) + (MAX_OTHER_COLUMNS + 1) * MAX_OTHER_COLUMNS // 2
    best = p["proposals"][0]
    assert best["columns"] == ["ch17"] and best["reaches_noise"]


def test_an_effect_is_handed_the_columns_it_declares_not_every_channel(tmp_path, monkeypatch):
    """ctx.conditions: the known conditions and the declared needs; an undeclared read is a clear plug-in error."""
    monkeypatch.chdir(__import__("pathlib").Path(__file__).parents[1])
    from bearingtrade.effects import CONDITIONS
    from bearingtrade.fitting.factory import problem_for
    _wide(tmp_path / "w.csv", 4, channels=50)
    rows = (tmp_path / "w.csv").read_text().splitlines()
    (tmp_path / "t.csv").write_text("\n".join([rows[0] + ",temperature_C"]
                                              + [r + f",{20 + i % 3}" for i, r in enumerate(rows[1:])]) + "\n")
    plug = tmp_path / "p.py"
    plug.write_text(
        "from bearingtrade import Param, effect\n"
        "@effect(kind='torque', needs=('ch3',), physics='a channel', formula='T = c ch3',\n"
        "        params={'c_Nm': Param(0.0, 'N*m', (-1.0, 1.0), 1e-4, 'c')})\n"
        "def uses_ch3(ctx, c_Nm):\n    return c_Nm * ctx.conditions['ch3']\n"
        "@effect(kind='torque', physics='reads a channel it does not declare', formula='T = c ch4',\n"
        "        params={'c_Nm': Param(0.0, 'N*m', (-1.0, 1.0), 1e-4, 'c')})\n"
        "def sneaky(ctx, c_Nm):\n    return c_Nm * ctx.conditions['ch4']\n")
    joint = load_joint(HINGE, plugins=[plug])
    from bearingtrade import read_measurements
    prob = problem_for(joint, read_measurements(tmp_path / "t.csv", joint))
    from bearingtrade.effects import EffectSetting
    s3 = EffectSetting(joint.registry["uses_ch3"], {"c_Nm": 1e-4})
    got = prob.conditions_for([s3])
    assert set(got) == {"ch3"} | (set(CONDITIONS) & set(prob.conditions)) and "temperature_C" in got
    np.testing.assert_allclose(prob.predict([s3]).torque_Nm - prob.predict([]).torque_Nm,
                               1e-4 * prob.conditions["ch3"], rtol=1e-9, atol=1e-16)  # a sum of two torques
    res = CliRunner().invoke(app, ["fit", HINGE, str(tmp_path / "t.csv"), "--plugin", str(plug), "--with", "sneaky",
                                   "--sigma", "2%"])
    assert res.exit_code == 2
    msg = " ".join(res.stderr.split())
    assert "sneaky" in msg and "KeyError 'ch4'" in msg and "needs=('ch4',)" in msg and "Traceback" not in msg
