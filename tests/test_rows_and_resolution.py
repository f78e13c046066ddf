"""Every row counts, and a gauge's reading step is part of the noise (docs/rows-and-resolution.md).

Classes tested: a quantised gauge (resolutions 1e-5 .. 1e-3 N*m, 3-10 replicates, several seeds) with
nothing missing (no effect named with confidence) and with a planted effect (still found); a real
copy-paste block; a 10^6-row file with chance repeats; excluded lines with their reasons; a trial-number
column with replicates; a condition logged with more digits than it varies.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.fitting import rows as N
from bearingtrade.fitting.compare import compare
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.fit import fit
from bearingtrade.fitting.problem import Problem
from bearingtrade.fitting.synthetic import planted, simulate
from bearingtrade.io.config import load_joint
from bearingtrade.io.measurements import read_measurements

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
JOINT = load_joint()
PRELOADS = np.linspace(40, 240, 6)


def gauge_rows(step, reps, seed, noise_Nm=1e-5, effects=(), trial=False):
    """6 preloads x reps replicates, Gaussian noise, read by a gauge that rounds to ``step`` N*m."""
    pre = np.repeat(PRELOADS, reps)
    cols = simulate(JOINT, {"axial_preload_N": pre}, list(effects), relative_noise=0.0, absolute_noise_Nm=noise_Nm,
                    seed=seed)
    y = np.round(cols["torque_Nm"] / step) * step
    out = {"axial_preload_N": pre, "torque_Nm": y}
    if trial:
        out = {"trial": np.arange(1, pre.size + 1, dtype=float), **out}
    return out


def write_csv(path: Path, cols: dict, fmt="{:.10g}") -> Path:
    names = list(cols)
    lines = [",".join(names)] + [",".join(fmt.format(float(cols[c][i])) for c in names)
                                 for i in range(len(cols[names[0]]))]
    path.write_text("\n".join(lines) + "\n")
    return path


def problem_of(cols, **choices) -> Problem:
    cols = dict(cols)
    y = cols.pop("torque_Nm")
    ov = {k: v for k, v in cols.items() if k in JOINT.inputs}
    co = {k: v for k, v in cols.items() if k not in ov}
    data = Measurements(Path("gauge"), np.asarray(y, dtype=float), "torque_Nm", None, ov, co, {},
                        list(range(2, 2 + len(y))))
    for k, v in choices.items():
        setattr(data, k, v)
    return Problem(JOINT, data)


def run(*args):
    res = CliRunner().invoke(app, [str(a) for a in args])
    return res


# ----------------------------------------------------------------------------- the reading step

@pytest.mark.parametrize("step", [1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 1e-3])
def test_reading_step_is_found_within_float_error(step):
    rng = np.random.default_rng(3)
    y = np.round(rng.uniform(2e-3, 9e-3, 50) / step) * step
    # as a CSV gives them back: printed, then parsed
    y = np.array([float(f"{v:.10g}") for v in y])
    assert N.reading_step(y) == pytest.approx(step, rel=1e-12)


def test_print_precision_is_not_a_gauge_step():
    rng = np.random.default_rng(4)
    y = np.array([float(f"{v:.8g}") for v in rng.uniform(2e-3, 9e-3, 50)])
    assert N.reading_step(y) is None
    assert N.reading_step(np.full(10, 4.2e-3)) is None  # equal readings cannot show a step


def test_six_by_six_gauge_keeps_36_rows_and_agrees():
    # the case: 6 preloads x 6 replicates, a 1e-4 N*m gauge, nothing missing from the model
    for seed in range(1, 6):
        p = problem_of(gauge_rows(1e-4, 6, seed))
        assert p.n == 36 and p.excluded == [] and p.repeated_blocks == []
        assert p.resolution["step_Nm"] == pytest.approx(1e-4) and p.resolution["source"].startswith("detected")
        assert p.floor.source == "replicates" and p.floor.pure.dof == 30 and p.floor.pure.ss > 0
        assert "gauge resolution 0.0001 N*m" in p.floor.text and "+/- 2.9e-05 N*m" in p.floor.text
        r = compare(p)
        assert r["n"] == 36 and r["agreement"]["kind"] == "within_noise", (seed, r["agreement"]["message"])


def test_all_equal_replicates_do_not_look_like_perfect_precision():
    # every replicate group reads one value: the pure error is the rounding's, never zero
    p = problem_of(gauge_rows(1e-3, 6, 1, noise_Nm=1e-7))
    groups_equal = all(np.ptp(p.y[p.groups == g]) == 0 for g in range(int(p.groups.max()) + 1))
    assert groups_equal and p.floor.pure.ss > 0
    assert p.floor.pure.variance > 0 and p.floor.level["resolution_sigma_Nm"] == pytest.approx(1e-3 / 12 ** 0.5)
    assert p.fitness(p.rss(np.asarray(p.predict([]).torque_Nm)), 0).passes


@pytest.mark.parametrize("step", [1e-5, 1e-4, 1e-3])
@pytest.mark.parametrize("reps", [3, 10])
def test_gauge_data_use_every_row_and_name_no_effect(step, reps):
    for seed in (1, 2, 3):
        cols = gauge_rows(step, reps, seed)
        p = problem_of(cols)
        assert p.n == cols["torque_Nm"].size
        d = diagnose(p)
        assert d["n"] == p.n
        v = d["verdict"]
        assert not (v.get("effect") and v.get("confidence") in ("moderate", "high")), (step, reps, seed, v)
        assert fit(p, [JOINT.registry["seal_drag"]]).predicted.size == p.n


@pytest.mark.parametrize("step", [1e-5, 1e-4])
def test_a_planted_effect_is_still_found_on_gauge_data(step):
    for seed in (1, 2, 3):
        p = problem_of(gauge_rows(step, 6, seed, effects=[planted(JOINT, "seal_drag", torque_Nm=4e-4)]))
        v = diagnose(p)["verdict"]
        assert p.n == 36 and v["kind"] == "found" and v["effect"] == "seal_drag", (step, seed, v["message"])


def test_declared_and_option_resolution(tmp_path):
    cols = gauge_rows(1e-4, 6, 1)
    csv = write_csv(tmp_path / "g.csv", cols)
    joint = tmp_path / "j.toml"
    joint.write_text(Path(HINGE).read_text() + "\n[measurement]\nresolution_Nm = 2e-4\n")
    d = json.loads(run("compare", joint, csv, "--json").stdout)
    assert "gauge resolution 0.0002 N*m (declared in [measurement])" in d["noise"]["text"]
    res = run("compare", HINGE, csv, "--resolution", "1e-4")
    assert res.exit_code == 0 and "gauge resolution 0.0001 N*m (--resolution): +/- 2.9e-05 N*m" in \
        " ".join(res.stdout.split())
    bad = run("compare", HINGE, csv, "--resolution", "-1")
    assert bad.exit_code == 2 and "reading step" in bad.stderr


# ----------------------------------------------------------------------------- rows counted, lines excluded

def test_a_copy_paste_block_is_named_and_kept_unless_asked(tmp_path):
    rng = np.random.default_rng(5)
    pre = np.repeat(PRELOADS, 3)
    cols = simulate(JOINT, {"axial_preload_N": pre}, [], relative_noise=0.02, seed=5)
    n0 = pre.size
    pick = np.r_[np.arange(n0), np.arange(4, 9)]  # rows 5-9 (lines 6-10) pasted again at the end
    cols = {k: np.asarray(v)[pick] for k, v in cols.items()}
    csv = write_csv(tmp_path / "c.csv", cols)
    res = run("compare", HINGE, csv)
    said = " ".join(res.stderr.split())
    assert res.exit_code == 0 and f"lines {n0 + 2}-{n0 + 6} repeat lines 6-10 exactly" in said and "kept" in said
    d = json.loads(run("compare", HINGE, csv, "--json").stdout)
    assert d["n"] == n0 + 5 and d["repeated_blocks"] == [{"first_line": n0 + 2, "last_line": n0 + 6,
                                                            "repeats_from_line": 6, "rows": 5}]
    d = json.loads(run("compare", HINGE, csv, "--json", "--drop-repeated-blocks").stdout)
    assert d["n"] == n0 and [e["line"] for e in d["excluded"]] == list(range(n0 + 2, n0 + 7))
    assert all("repeats lines 6-10" in e["reason"] for e in d["excluded"])
    del rng


def test_replicates_read_one_after_another_are_not_a_block():
    p = problem_of(gauge_rows(1e-3, 10, 1, noise_Nm=1e-7))  # ten equal readings in a row per setting
    assert p.repeated_blocks == [] and not any("copy-paste" in n for n in p.notes)


def test_excluded_lines_are_listed_with_their_reasons(tmp_path):
    cols = gauge_rows(1e-4, 6, 2)
    csv = write_csv(tmp_path / "e.csv", cols)
    res = run("compare", HINGE, csv, "--exclude", "3", "--exclude", "10-11:gauge bumped", "--json")
    d = json.loads(res.stdout)
    assert d["rows_in_file"] == 36 and d["n"] == 33
    assert d["excluded"] == [{"line": 3, "reason": "--exclude"}, {"line": 10, "reason": "gauge bumped"},
                             {"line": 11, "reason": "gauge bumped"}]
    text = run("compare", HINGE, csv, "--exclude", "10-11:gauge bumped")
    flat = " ".join(text.stdout.split())
    assert "36 in the file, 2 left out (line 10: gauge bumped; line 11: gauge bumped), n = 34" in flat
    for bad in ("99", "x", "5-2"):
        r = run("compare", HINGE, csv, "--exclude", bad)
        assert r.exit_code == 2 and "--exclude" in r.stderr and "Traceback" not in r.stderr


def test_a_million_rows_with_chance_repeats_are_all_counted(tmp_path):
    rng = np.random.default_rng(11)
    n = 10 ** 6
    pre = rng.choice(PRELOADS, n)
    base = np.interp(pre, PRELOADS, np.linspace(1e-3, 8e-3, PRELOADS.size))
    y = np.round((base * (1 + 0.02 * rng.standard_normal(n))) / 1e-6) * 1e-6  # a 1e-6 N*m gauge: many ties
    csv = tmp_path / "big.csv"
    with open(csv, "w") as fh:
        fh.write("axial_preload_N,torque_Nm\n")
        np.savetxt(fh, np.column_stack([pre, y]), fmt=["%g", "%.6f"], delimiter=",")
    data = read_measurements(csv, JOINT)
    key = np.round(y * 1e6).astype(np.int64) * 10 + np.searchsorted(PRELOADS, pre)
    assert n - np.unique(key).size > 10 ** 5  # many rows equal an earlier row by chance
    p = Problem(JOINT, data)
    assert p.n == n and p.excluded == [] and p.repeated_blocks == []
    assert p.summary()["n"] == n and p.floor.pure.dof == n - PRELOADS.size


# ----------------------------------------------------------------------------- what makes rows replicates

def test_a_trial_number_column_neither_splits_replicates_nor_reads_as_structure(tmp_path):
    for seed in (1, 2, 3):
        pre = np.repeat(PRELOADS, 6)
        cols = simulate(JOINT, {"axial_preload_N": pre}, [], relative_noise=0.02, seed=seed)
        cols = {"trial": np.arange(1, pre.size + 1, dtype=float), **cols}
        p = problem_of(cols)
        assert p.index_columns == ["trial"] and p.floor.source == "replicates" and p.floor.pure.dof == 30
        r = compare(p)
        tests = {(f["test"], tuple(f["columns"])) for f in r["structure"]["findings"]}
        assert ("drift", ("trial",)) in tests and ("kruskal", ("trial",)) not in tests
        assert not r["structure"]["any_significant"] and r["agreement"]["kind"] == "within_noise", seed
        v = diagnose(p)["verdict"]
        assert not (v.get("effect") and v.get("confidence") in ("moderate", "high")), (seed, v)


def test_a_drift_over_trials_is_found():
    pre = np.tile(PRELOADS, 6)
    drift = np.linspace(0, 6e-4, pre.size)
    cols = simulate(JOINT, {"axial_preload_N": pre}, [], relative_noise=0.01, seed=4, extra_torque_Nm=drift)
    p = problem_of({"run_no": np.arange(1, pre.size + 1, dtype=float), **cols})
    found = [f for f in compare(p)["structure"]["findings"] if f["test"] == "drift"]
    assert found and found[0]["significant"] and "drifts with run_no" in found[0]["sentence"]


def test_a_condition_logged_finely_is_named_and_grouped_only_on_request(tmp_path):
    rng = np.random.default_rng(6)
    pre = np.repeat(PRELOADS, 4)
    temp = np.round(22.0 + rng.uniform(-0.15, 0.15, pre.size), 1)
    cols = simulate(JOINT, {"axial_preload_N": pre, "temperature_C": temp}, [], relative_noise=0.02, seed=6)
    p = problem_of(cols)
    if p.floor.source == "none":
        assert "'temperature_C' differs between otherwise identical rows" in p.floor.text
    csv = write_csv(tmp_path / "t.csv", cols)
    d = json.loads(run("compare", HINGE, csv, "--json").stdout)
    assert d["noise"]["replicate_dof"] < 18
    d = json.loads(run("compare", HINGE, csv, "--json", "--replicate-tol", "temperature_C=0.5").stdout)
    assert d["noise"]["source"] == "replicates" and d["noise"]["replicate_dof"] == 18
    assert run("compare", HINGE, csv, "--replicate-tol", "speed=1").exit_code == 2


def test_no_repeat_names_the_column_that_keeps_rows_apart():
    pre = np.repeat(PRELOADS, 3)
    temp = 20.0 + 0.1 * np.arange(pre.size)
    cols = simulate(JOINT, {"axial_preload_N": pre, "temperature_C": temp}, [], relative_noise=0.02, seed=2)
    p = problem_of(cols)
    assert p.floor.source == "none"
    assert "no setting is repeated: 'temperature_C' differs between otherwise identical rows" in p.floor.text
