"""End-to-end runs of every command, through CliRunner and through the installed console script."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
SYNTH = str(ROOT / "examples" / "hinge_synthetic.csv")
PAPER = str(ROOT / "examples" / "paper_breakaway.csv")
runner = CliRunner()


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    return r


def run_json(*args):
    r = run(*args, "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_torque_json_reference_values():
    d = run_json("torque", HINGE)
    assert d["torque_Nm"] == pytest.approx(3.825e-3, rel=1e-3)
    assert set(d["components_Nm"]) == {"spin", "conformity", "hysteresis"}
    for key in ("ball_load_N", "epsilon", "delta", "nondimensional_torque"):
        assert key in d
    assert d["defaulted"] == []


def test_torque_without_config_marks_defaults(tmp_path):
    partial = tmp_path / "p.toml"
    partial.write_text("[load]\naxial_preload_N = 220.0\n")
    d = run_json("torque", partial)
    assert d["torque_Nm"] == pytest.approx(1.634 * 7.0615518e-3, rel=1e-3)
    assert "axial_preload_N" not in d["defaulted"] and "sliding_mu" in d["defaulted"]
    r = run("torque", partial)
    assert r.exit_code == 0 and "default (Table 1)" in r.stdout
    assert run_json("torque")["torque_Nm"] == pytest.approx(3.825e-3, rel=1e-3)


def test_literal_kinematics_variant(tmp_path):
    p = tmp_path / "lit.toml"
    p.write_text('[model]\nkinematics = "literal"\n')
    assert run_json("torque", p)["torque_Nm"] == pytest.approx(3.705e-3, rel=1e-3)


def test_sweep_angle_minima_and_outputs(tmp_path):
    png, csv = tmp_path / "a.png", tmp_path / "a.csv"
    d = run_json("sweep-angle", HINGE, "--from", 5, "--to", 45, "--steps", 81, "--preload-scale", "0.5,1,2",
                 "--png", png, "--csv", csv)
    mins = [c["minimum"]["contact_angle_deg"] for c in d["curves"]]
    assert mins == pytest.approx([17.35, 20.75, 24.95], abs=0.25)  # docs/interpretation.md Fig. 10 reading
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("# bearingtrade ") and lines[1].startswith("# joint: ") and len([x for x in lines if not x.startswith("#")]) == 1 + 3 * 81


def test_png_decodes_and_is_deterministic(tmp_path):
    import matplotlib.image as mpimg
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    for p in (a, b):
        assert run("sweep-preload", HINGE, "--png", p).exit_code == 0
    img = mpimg.imread(a)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 600
    assert a.read_bytes() == b.read_bytes()


def test_sweep_preload_json_arrays_monotonic():
    d = run_json("sweep-preload", HINGE, "--values", "55,110,220,440")
    assert d["axial_preload_N"] == [55, 110, 220, 440]
    assert np.array(d["torque_Nm"]) / 7.0615518e-3 == pytest.approx([0.1839, 0.5417, 1.634, 5.014], rel=1e-3)


def test_optimize_beta_and_write(tmp_path):
    out = tmp_path / "opt.toml"
    d = run_json("optimize-beta", HINGE, "--write", out)
    assert d["contact_angle_deg"] == pytest.approx(20.75, abs=0.25)
    assert {"contact_angle_deg", "nondimensional_torque", "torque_Nm", "objective"} <= set(d)
    assert d["optima"][0]["nominal_above_optimum_pct"] == pytest.approx(5.7, abs=0.2)
    again = run_json("torque", out)
    assert again["inputs"][7]["value"] == pytest.approx(d["contact_angle_deg"], abs=1e-3)


def test_breakaway_measured_and_never():
    d = run_json("breakaway", HINGE, "--measured-deg", "54.2")
    assert d["measured_torque_Nm"] == pytest.approx(3.191e-3, rel=1e-3)
    assert d["error_pct"] == pytest.approx(19.86, abs=0.05)
    assert d["predicted_angle_deg"] == pytest.approx(76.45, abs=0.05)
    d2 = run_json("breakaway", HINGE, "--measured", PAPER)
    assert d2["measured_torque_Nm"] == pytest.approx(d["measured_torque_Nm"])


def test_breakaway_heavy_preload_never_breaks_away(tmp_path):
    p = tmp_path / "h.toml"
    p.write_text("[load]\naxial_preload_N = 400.0\n")
    d = run_json("breakaway", p)
    assert d["breaks_away"] is False and d["predicted_angle_deg"] is None
    r = run("breakaway", p)
    assert r.exit_code == 0 and "never breaks away" in r.stdout


def test_map_ridge_and_chunking_identical():
    from bearingtrade.studies import sweeps
    from bearingtrade.io.config import load_joint
    j = load_joint()
    b, f = np.linspace(5, 45, 41), np.linspace(20, 440, 30)
    whole = sweeps.torque_map(j, b, f, chunk=10**9)
    chunked = sweeps.torque_map(j, b, f, chunk=50)
    assert np.array_equal(whole["torque_Nm"], chunked["torque_Nm"])
    d = run_json("map", HINGE, "--beta", "5:45:161", "--preload", "55:220:2")
    assert d["optimum_angle_deg"] == pytest.approx([17.35, 24.95], abs=0.25)  # interpretation: 0.5x and 2x optima


def test_effects_lists_builtins():
    d = run_json("effects")
    names = {e["name"] for e in d["effects"]}
    assert names == {"seal_drag", "viscous_drag", "preload_error", "thermal_preload", "load_friction", "dahl",
                     "rig_offset"}
    assert d["effects"][1]["needs"] == ["speed_deg_s"]


def test_compare_diagnose_fit_loop(tmp_path):
    c = run_json("compare", HINGE, SYNTH, "--png", tmp_path / "c.png")
    assert c["error_model"] == "relative" and c["metrics"]["n"] == 36
    d = run_json("diagnose", HINGE, SYNTH)
    assert d["verdict"]["effect"] == "thermal_preload"
    assert {"baseline_rmse_Nm", "candidates", "verdict"} <= set(d)
    assert {"effect", "params", "stderr", "rmse_Nm", "delta_bic"} <= set(d["candidates"][0])
    s1 = tmp_path / "s1.toml"
    f = run_json("fit", HINGE, SYNTH, "--with", "thermal_preload", "--write", s1, "--png", tmp_path / "f.png")
    assert f["rmse_after_Nm"] < f["rmse_before_Nm"]
    d2 = run_json("diagnose", s1, SYNTH)
    assert d2["verdict"]["effect"] == "seal_drag"
    s2 = tmp_path / "s2.toml"
    f2 = run_json("fit", s1, SYNTH, "--with", "seal_drag", "--write", s2)
    assert f2["params"]["seal_drag"]["torque_Nm"] == pytest.approx(2.5e-4, abs=3 * f2["stderr"]["seal_drag"]["torque_Nm"])
    assert f2["params"]["thermal_preload"]["slope_N_per_K"] == pytest.approx(0.9, abs=0.1)
    c2 = run_json("compare", s2, SYNTH)
    assert c2["metrics"]["rms_pct"] < 0.3 * c["metrics"]["rms_pct"]
    assert run_json("diagnose", s2, SYNTH)["verdict"]["confidence"] in ("none", "low")


def test_fit_free_mu_on_paper_case():
    d = run_json("fit", HINGE, PAPER, "--free", "sliding_mu")
    assert d["params"]["sliding_mu"]["sliding_mu"] == pytest.approx(0.250, abs=1e-3)


SCRIPT = shutil.which("bearingtrade", path=str(Path(sys.executable).parent)) or shutil.which("bearingtrade")


def test_console_script_and_module_entry_points():
    assert SCRIPT, "the bearingtrade console script is not installed next to this Python"
    out = subprocess.run([SCRIPT, "torque", HINGE, "--json"], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["torque_Nm"] == pytest.approx(3.825e-3, rel=1e-3)
    out = subprocess.run([sys.executable, "-m", "bearingtrade", "sweep-preload", "--values", "110", "--json"],
                         capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["torque_Nm"][0] == pytest.approx(3.825e-3, rel=1e-3)
    for args in (["sweep-angle", HINGE, "--steps", "5"], ["sweep-preload", HINGE, "--values", "55,110"],
                 ["optimize-beta", HINGE], ["breakaway", HINGE, "--measured-deg", "54.2"],
                 ["map", HINGE, "--beta", "5:45:5", "--preload", "50:100:3"], ["effects"],
                 ["compare", HINGE, PAPER], ["diagnose", HINGE, PAPER], ["fit", HINGE, PAPER, "--free", "sliding_mu"]):
        done = subprocess.run([SCRIPT, *args, "--json"], capture_output=True, text=True)
        assert done.returncode == 0, (args, done.stderr)
        json.loads(done.stdout)
    bad = subprocess.run([SCRIPT, "torque", "/no/such.toml"], capture_output=True, text=True)
    assert bad.returncode == 2 and "not found" in bad.stderr and "Traceback" not in bad.stderr
    piped = subprocess.run([SCRIPT, "torque", HINGE], capture_output=True, text=True, check=True)
    assert "\x1b[" not in piped.stdout  # no colour on a pipe


def test_heavy_modules_not_imported_by_torque():
    code = ("import sys; from bearingtrade.cli import app; from typer.testing import CliRunner; "
            "CliRunner().invoke(app, ['torque', '--json']); "
            "print(any(m.startswith(('matplotlib', 'scipy')) for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_elliptical_hertz_variant_from_toml(tmp_path):
    p = tmp_path / "ell.toml"
    p.write_text('[model]\nhertz = "elliptical"\n')
    d = run_json("torque", p)
    assert d["hertz"] == "elliptical"
    assert d["torque_Nm"] == pytest.approx(1.727 * 3.825e-3, rel=3e-3)
    assert d["semi_major_axis_m"] == pytest.approx(1.376e-4, rel=1e-3)


def test_no_color_is_honoured_even_when_colour_is_forced():
    import os
    env = dict(os.environ, FORCE_COLOR="1")
    coloured = subprocess.run([SCRIPT, "torque", "/no/such.toml"], capture_output=True, text=True, env=env)
    assert "\x1b[1;31m" in coloured.stderr  # the test can fail: forced colour does colour
    env["NO_COLOR"] = "1"
    plain = subprocess.run([SCRIPT, "torque", "/no/such.toml"], capture_output=True, text=True, env=env)
    assert "\x1b[1;31m" not in plain.stderr and "\x1b[31m" not in plain.stderr


def test_fit_free_input_write_updates_config_value(tmp_path):
    out = tmp_path / "mu.toml"
    d = run_json("fit", HINGE, PAPER, "--free", "sliding_mu", "--write", out)
    assert d["written"] == str(out)
    back = run_json("torque", out)
    assert back["torque_Nm"] == pytest.approx(3.191e-3, rel=1e-3)  # now matches the 54.2 deg measurement
    assert "effects" not in out.read_text()


def test_map_json_is_streamed_but_identical_to_library_values():
    from bearingtrade.studies import sweeps
    from bearingtrade.io.config import load_joint
    d = run_json("map", HINGE, "--beta", "2:88:17", "--preload", "0.01:5000:11")
    m = sweeps.torque_map(load_joint(HINGE), np.linspace(2, 88, 17), np.linspace(0.01, 5000, 11))
    assert np.array(d["torque_Nm"]) == pytest.approx(m["torque_Nm"], rel=1e-15)
    assert np.array(d["nondimensional_torque"]).shape == (11, 17)
