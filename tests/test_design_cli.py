"""Issue 11 through the command line: the design block, [limits], constrained trades, bad input (exit 2,
never NaN), --write of an optimum."""
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.io.config import load_joint
from jsoncheck import strict_json  # tests/jsoncheck.py, on the path by conftest.py

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
runner = CliRunner()

LIMITS = """
[material]
grade = "440C"
[limits]
allowable = "quiet"
min_radial_stiffness_N_per_m = 150e6
launch_axial_load_N = 250.0
"""


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def joint_file(tmp_path, text=LIMITS, name="j.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_torque_json_design_block_at_table1():
    # the design block is exact Hertz whatever hertz the friction uses: p0 2.2011 GPa inner, pair axial
    # stiffness 25.69 N/um at the fixed 15 deg, gapping 2.828 x preload; the friction contacts are the
    # paper's circular ones (p0 1.902 GPa); both angles are given
    r = run("torque", HINGE, "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["contacts"]["model"] == "circular" and d["design"]["contact_model"] == "exact"
    assert d["contacts"]["inner"]["peak_pressure_Pa"] == pytest.approx(1.902e9, rel=1e-3)
    assert d["design"]["inner"]["peak_pressure_Pa"] == pytest.approx(2.2011e9, rel=3e-4)
    assert d["design"]["stiffness"]["pair_axial_N_per_um"] == pytest.approx(25.695, rel=1e-4)
    assert d["design"]["gapping_ratio"] == pytest.approx(2 ** 1.5, rel=1e-9)
    assert d["operating_contact_angle_deg"] == 15.0 and 0 < d["free_contact_angle_deg"] < 15
    assert d["design"]["stiffness"]["pair_moment_Nm_per_mrad"] is None  # no spacing: None and a note, not NaN
    assert any("bearing_spacing_m" in n for n in d["design"]["notes"])


def test_torque_with_free_angle_and_spacing(tmp_path):
    # --set reaches the new keys; free reading: operating 18.435 deg, pair axial 39.72 N/um; a spacing
    # gives the moment stiffness in N*m/mrad
    r = run("torque", HINGE, "--set", "model.contact_angle=free", "--set", "bearing.bearing_spacing_m=0.01",
            "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["operating_contact_angle_deg"] == pytest.approx(18.435, abs=1e-3)
    assert d["free_contact_angle_deg"] == 15.0
    assert d["design"]["stiffness"]["pair_axial_N_per_um"] == pytest.approx(39.725, rel=1e-4)
    assert d["design"]["stiffness"]["pair_moment_Nm_per_mrad"] > 0


def test_limits_checks_and_a_launch_load_that_gaps(tmp_path):
    # a launch load beyond the gapping load (311 N at 110 N preload, fixed angle) is a flagged result, not
    # an error: the gapping check fails with margin 311/400 - 1, a warning says so, the table shows FAIL
    p = joint_file(tmp_path, LIMITS.replace("250.0", "400.0"))
    r = run("torque", p, "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    checks = {c["name"]: c for c in d["design"]["checks"]}
    assert checks["launch_gapping"]["passes"] is False
    assert checks["launch_gapping"]["margin"] == pytest.approx(2 ** 1.5 * 110 / 400 - 1, rel=1e-9)
    assert d["design"]["launch"]["gapped"] is True and d["design"]["launch"]["axial_load_relieved_N"] == 0
    assert any("launch_gapping fails" in w for w in d["warnings"])
    text = run("torque", p)
    assert text.exit_code == 0 and "FAIL" in text.stdout and "launch_gapping" in text.stdout


@pytest.mark.parametrize("args, needle", [
    (["torque", HINGE, "--set", "bearing.groove_radius_outer_m=7.8e-4"], "groove_radius_outer_m"),
    (["torque", HINGE, "--set", "material.grade=440"], "did you mean '440C'"),
    (["torque", HINGE, "--set", "limits.allowable=quiet"], "[material] grade"),
    (["torque", HINGE, "--set", "limits.min_moment_stiffness_Nm_per_rad=500"], "bearing_spacing_m"),
    (["torque", HINGE, "--set", "model.contact_angle=loaded"], "contact_angle"),
    (["optimize-beta", HINGE, "--objective", "least-torque"], "needs a minimum in [limits]"),
    (["optimize-beta", HINGE, "--objective", "torque-at-moment-stiffness"], "bearing_spacing_m"),
    (["optimize-beta", HINGE, "--objective", "fastest"], "--objective"),
    (["optimize-beta", HINGE, "--objective", "least-torque", "--preload-scale", "2"], "--preload-scale"),
    (["optimize-beta", HINGE, "--search", "50:10"], "--search"),
])
def test_bad_design_input_is_exit_2_naming_the_fix(args, needle):
    # a user mistake: exit 2, a message naming the key or option, no traceback
    r = run(*args)
    assert r.exit_code == 2, r.output
    assert needle in r.output and "Traceback" not in r.output


def test_a_nonconverging_angle_solve_is_exit_2(monkeypatch):
    # the free-angle solve returning no answer (NaN) for a scalar joint: InputError -> exit 2, never a NaN torque
    from bearingtrade.mechanics import geometry
    monkeypatch.setattr(geometry, "operating_contact_angle", lambda *a, **k: np.float64(np.nan))
    r = run("torque", HINGE, "--set", "model.contact_angle=free")
    assert r.exit_code == 2 and "did not converge" in r.output


def test_no_free_angle_is_null_with_a_note():
    # a nominal angle that no unloaded angle reaches under the preload (1 deg at 400 N: the preload alone
    # turns the contact further) gives free_contact_angle_deg = null and a note, not NaN
    r = run("torque", HINGE, "--set", "contact_angle_deg=1", "--set", "axial_preload_N=400", "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["free_contact_angle_deg"] is None and any("no unloaded angle" in n for n in d["design"]["notes"])


def test_sweeps_flag_the_rows_that_violate_a_limit(tmp_path):
    # sweep-preload with a stress limit of 2.31 GPa peak: the rows above ~127 N violate it (p0 reaches 2.31 GPa
    # at 127.2 N, issue 11), the CSV has the design columns and a 'violates' column
    p = joint_file(tmp_path, "[limits]\nmax_contact_pressure_Pa = 2.31e9\n")
    out = tmp_path / "s.csv"
    r = run("sweep-preload", p, "--values", "100,120,126,128,140,200", "--csv", out, "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert [bool(v) for v in d["violates"]] == [False, False, False, True, True, True]
    lines = [x for x in out.read_text().splitlines() if not x.startswith("#")]
    header = lines[0].split(",")
    for col in ("operating_contact_angle_deg", "peak_pressure_inner_Pa", "axial_stiffness_N_per_m",
                "margin_contact_stress", "violates"):
        assert col in header
    assert lines[4].split(",")[header.index("violates")] == "contact_stress"


def test_optimize_beta_least_torque_and_write(tmp_path):
    # least torque at the least preload meeting radial >= 150 N/um and no gapping under 250 N: 18.46 deg at
    # 88.39 N = 250 N / 2^1.5 (the gapping requirement sets the preload, the radial one bounds the angle);
    # --write stores both, and the written joint meets every limit with the same torque
    p = joint_file(tmp_path)
    w = tmp_path / "opt.toml"
    r = run("optimize-beta", p, "--objective", "least-torque", "--search", "1:60", "--write", w, "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    o = d["optima"][0]
    assert o["contact_angle_deg"] == pytest.approx(18.46, abs=0.01)
    assert o["axial_preload_N"] == pytest.approx(250 / 2 ** 1.5, rel=1e-6)
    assert set(o["active_constraints"]) == {"radial_stiffness", "launch_gapping"}
    assert "least axial preload" in d["objective"]
    j = load_joint(w)
    assert j.inputs["contact_angle_deg"] == pytest.approx(o["contact_angle_deg"], abs=1e-4)
    t = run("torque", w, "--json")
    dt = strict_json(t.stdout)
    assert dt["torque_Nm"] == pytest.approx(o["torque_Nm"], rel=1e-4)
    assert all(c["passes"] or abs(c["margin"]) < 1e-5 for c in dt["design"]["checks"])


def test_optimize_beta_paper_objective_unchanged_without_limits():
    # no [limits]: the paper's optimum 20.76 deg at 110 N, interior, no active constraint
    d = strict_json(run("optimize-beta", HINGE, "--json").stdout)
    o = d["optima"][0]
    assert o["contact_angle_deg"] == pytest.approx(20.764, abs=1e-3) and o["where"] == "interior"
    assert o["active_constraints"] == [] and d["objective_name"] == "nondimensional"


def test_optimize_beta_with_a_stress_limit_is_on_the_limit(tmp_path):
    # peak p0 <= 2.0 GPa at 150 N: the paper's optimum (22.3 deg) has p0 above it, so the answer moves to the
    # angle where p0 = 2.0 GPa exactly and says contact_stress is active; the unconstrained one is reported too
    p = joint_file(tmp_path, "[load]\naxial_preload_N = 150.0\n[limits]\nmax_contact_pressure_Pa = 2.0e9\n")
    d = strict_json(run("optimize-beta", p, "--json").stdout)
    o = d["optima"][0]
    assert o["where"] == "on a limit" and o["active_constraints"] == ["contact_stress"]
    assert abs(o["margins"]["contact_stress"]) < 1e-6
    assert o["contact_angle_deg"] > o["unconstrained"]["contact_angle_deg"]
    assert max(o["design"]["peak_pressure_inner_Pa"], o["design"]["peak_pressure_outer_Pa"]) == pytest.approx(
        2.0e9, rel=1e-6)


def test_torque_at_moment_stiffness_is_interior(tmp_path):
    # an objective a designer can use as it stands: least torque at the moment stiffness the joint has now
    # (DB pair, 10 mm between the ball planes): interior, near 54 deg, ~9x less torque than the nominal
    p = joint_file(tmp_path, "[bearing]\nbearing_spacing_m = 0.01\n")
    d = strict_json(run("optimize-beta", p, "--objective", "torque-at-moment-stiffness", "--json").stdout)
    o = d["optima"][0]
    assert o["where"] == "interior" and 50 < o["contact_angle_deg"] < 58
    assert o["design"]["pair_moment_stiffness_Nm_per_mrad"] == pytest.approx(o["target"] * 1e-3, rel=1e-6)
    assert o["nominal_above_optimum_pct"] > 500


def test_map_with_limits_shades_and_bounds_the_ridge(tmp_path):
    # stress <= 2.31 GPa peak: the feasible ridge equals the free one where p0 there is below the limit,
    # and elsewhere sits on the stress edge (p0 = 2.31 GPa), bounded by contact_stress; JSON without NaN,
    # feasible 0/1, the plot written
    p = joint_file(tmp_path, "[limits]\nmax_contact_pressure_Pa = 2.31e9\n")
    png = tmp_path / "m.png"
    r = run("map", p, "--beta", "5:45:81", "--preload", "20:440:22", "--png", png, "--json")
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    feas = np.array(d["feasible"])
    assert set(np.unique(feas)) == {0, 1}
    ridge = np.array([np.nan if v is None else v for v in d["constrained_optimum_angle_deg"]])
    free = np.array([np.nan if v is None else v for v in d["optimum_angle_deg"]])
    bounded = [i for i, a in enumerate(d["active_constraint"]) if a]
    assert bounded and all(d["active_constraint"][i] == "contact_stress" for i in bounded)
    assert np.all(ridge[bounded] > free[bounded])
    assert png.stat().st_size > 10_000


def test_optimize_beta_free_reading_varies_and_writes_the_free_angle(tmp_path):
    # contact_angle = "free": the optimum is a FREE angle (18.05 deg) whose loaded angle is the nominal
    # reading's optimum (20.76 deg: the objective depends on the operating angle only); --write stores the
    # free angle, and the written joint loads back to that operating angle
    p = joint_file(tmp_path, '[model]\ncontact_angle = "free"\n')
    w = tmp_path / "free.toml"
    d = strict_json(run("optimize-beta", p, "--write", w, "--json").stdout)
    o = d["optima"][0]
    assert o["contact_angle_deg"] == pytest.approx(18.048, abs=2e-3)
    assert o["design"]["operating_contact_angle_deg"] == pytest.approx(20.764, abs=2e-3)
    assert o["design"]["free_contact_angle_deg"] == pytest.approx(o["contact_angle_deg"], abs=1e-9)
    j = load_joint(w)
    assert j.contact_angle == "free"
    assert j.inputs["contact_angle_deg"] == pytest.approx(o["contact_angle_deg"], abs=1e-4)
    back = strict_json(run("torque", w, "--json").stdout)
    assert back["operating_contact_angle_deg"] == pytest.approx(20.764, abs=2e-3)
