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
