"""Output that people and scripts can trust (issue 10): what works, and works the same from a script.

The refusals (exit 2, the culprit named, no file touched) are in tests/test_bad_inputs.py; the
uncut tables in a real pty in tests/test_cli_render.py; safe writing in tests/test_io_outputs.py.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from jsoncheck import strict_json  # tests/jsoncheck.py, on the path by conftest.py

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
SYNTH = str(ROOT / "examples" / "hinge_synthetic.csv")
runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_set_overrides_a_value_and_the_source_column_says_so():
    r = run("torque", HINGE, "--set", "contact_angle_deg=20", "--set", "effects.seal_drag.torque_Nm=2e-4", "--json")
    assert r.exit_code == 0, r.stderr
    doc = strict_json(r.stdout)
    row = next(i for i in doc["inputs"] if i["key"] == "contact_angle_deg")
    assert row["value"] == 20.0 and row["source"] == "--set"
    assert doc["components_Nm"]["seal_drag"] == pytest.approx(2e-4)
    # the same value in the TOML gives the same torque: --set is validated and applied exactly like the file
    toml = run("torque", HINGE, "--set", "bearing.contact_angle_deg=20", "--json")
    assert strict_json(toml.stdout)["components_Nm"]["spin"] == pytest.approx(doc["components_Nm"]["spin"])
    model = strict_json(run("torque", "--set", "hertz=elliptical", "--json").stdout)
    assert model["hertz"] == "elliptical" and model["torque_Nm"] == pytest.approx(6.605e-3, rel=2e-3)


def test_set_takes_a_quoted_key_part_that_holds_a_dot():
    # [uncertainty] keys of effect parameters hold a dot ("seal_drag.torque_Nm"): a TOML path quotes it,
    # and --set must read it the same way the file would (else the key cannot be set from a script)
    args = ["uncertainty", HINGE, "-n", "256", "--json", "--set", "effects.seal_drag.torque_Nm=2e-4",
            "--set", 'uncertainty."seal_drag.torque_Nm"={dist = "normal", sd = "50%"}']
    r = run(*args)
    assert r.exit_code == 0, r.stderr
    keys = [i["name"] for i in strict_json(r.stdout)["inputs"]]
    assert "seal_drag.torque_Nm" in keys
    bad = run("torque", HINGE, "--set", 'uncertainty."seal_drag=1')
    assert bad.exit_code == 2 and "Traceback" not in bad.output


def test_batch_sweep_over_set_values_needs_no_sed(tmp_path):
    # a shell loop over preloads, as scripts do it
    got = [strict_json(run("torque", HINGE, "--set", f"axial_preload_N={f}", "--json").stdout)["torque_Nm"]
           for f in (55, 110, 220)]
    sweep = strict_json(run("sweep-preload", HINGE, "--values", "55,110,220", "--json").stdout)["torque_Nm"]
    assert got == pytest.approx(sweep, rel=1e-12)


def test_version_works_on_its_own():
    r = run("--version")
    assert r.exit_code == 0 and r.stdout.startswith("bearingtrade 0.")


def test_sweep_warnings_and_flags_are_in_json_and_csv(tmp_path):
    out = tmp_path / "s.csv"
    r = run("sweep-preload", HINGE, "--values", "110,3000", "--set", "contact_angle_deg=70", "--json", "--csv", out)
    assert r.exit_code == 0, r.stderr
    doc = strict_json(r.stdout)
    assert doc["warnings"] and doc["flags"][0] != [] or doc["flags"][1] != []
    flagged = [i for i, f in enumerate(doc["flags"]) if f]
    lines = [x for x in out.read_text().splitlines() if not x.startswith("#")]
    header = lines[0].split(",")
    assert header[-1] == "flags"
    for i in flagged:
        assert lines[1 + i].split(",")[-1] == ";".join(doc["flags"][i])


def test_map_checks_every_point_of_the_grid():
    # today: a 60 x 60 subgrid reported "387 of 3600 points" for a 161 x 85 grid
    r = run("map", HINGE, "--beta", "5:45:161", "--preload", "20:440:85", "--json")
    doc = strict_json(r.stdout)
    assert len(doc["flags"]) == 85 and len(doc["flags"][0]) == 161
    assert any(f"of {161 * 85} points" in w for w in doc["warnings"])
    # one warning per raised flag, counting the points with that flag's bit (issue 11: the exact-Hertz
    # contact size now flags points too, beside the saturated spin)
    for code, bit in doc["flag_bits"].items():
        n_flagged = sum(1 for row in doc["flags"] for v in row if v & bit)
        if n_flagged:
            assert any(f"at {n_flagged} of" in w for w in doc["warnings"]), code


def test_csv_to_stdout_and_tables_to_stderr():
    r = subprocess.run([sys.executable, "-m", "bearingtrade", "sweep-preload", HINGE, "--values", "55,110", "--csv", "-"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0
    rows = [x for x in r.stdout.splitlines() if not x.startswith("#")]
    assert rows[0].startswith("axial_preload_N,torque_Nm") and len(rows) == 3
    assert "torque vs axial preload" in r.stderr  # the table went to stderr, the CSV alone to stdout
    assert r.stdout.split("\n", 1)[1].startswith("# joint: Precision revolute hinge (Table 1)\n# file: ")


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF"),
                                           (".PNG", b"\x89PNG")])
def test_plot_format_follows_the_suffix(tmp_path, suffix, magic):
    out = tmp_path / f"p{suffix}"
    r = run("sweep-preload", HINGE, "--values", "55,110,220", "--png", out)
    assert r.exit_code == 0, r.stderr
    assert out.read_bytes().startswith(magic)


def test_a_closed_pipe_ends_quietly():
    r = subprocess.run(f"{sys.executable} -m bearingtrade map {HINGE} --json | head -c 100 > /dev/null; "
                       f"exit ${{PIPESTATUS[0]}}", shell=True, executable="/bin/bash", capture_output=True, text=True)
    assert "Traceback" not in r.stderr and "rror" not in r.stderr and "Broken pipe" not in r.stderr
    assert r.returncode in (0, 141)


def test_special_outputs_are_written_through(tmp_path):
    r = subprocess.run([sys.executable, "-m", "bearingtrade", "sweep-preload", HINGE, "--values", "55", "--csv",
                        "/dev/stdout", "--json"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "same" in r.stderr  # /dev/stdout is stdout: it cannot carry both
    r = run("sweep-preload", HINGE, "--values", "55", "--csv", "/dev/null", "--png", "/dev/null")
    assert r.exit_code == 0 and os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


def test_control_characters_in_user_text_are_escaped(tmp_path):
    j = tmp_path / "j.toml"
    j.write_text('[joint]\nname = "evil\\u001b[2J\\u001b[Hname"\n')
    r = run("torque", j)
    assert r.exit_code == 0
    assert "\x1b" not in r.stdout and "\\x1b[2J" in r.stdout


def test_process_substitution_still_works():
    r = subprocess.run(f"{sys.executable} -m bearingtrade compare <(cat {HINGE}) <(cat {SYNTH}) --json",
                       shell=True, executable="/bin/bash", capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert strict_json(r.stdout)["n"] == 36


def test_fit_write_keeps_comments_writes_round_numbers_and_records_provenance(tmp_path):
    out = tmp_path / "step1.toml"
    r = run("fit", HINGE, SYNTH, "--with", "thermal_preload", "--sigma", "2%", "--write", out, "--json")
    assert r.exit_code == 0, r.stderr
    text = out.read_text()
    assert "# moving joint half, m_j" in text  # the user's comments survive
    assert "youngs_modulus_Pa = 200e9" in text  # round numbers stay readable
    assert "[fit]" in text and 'parameters = ["thermal_preload.slope_N_per_K"]' in text
    from bearingtrade.io.config import load_joint
    j = load_joint(out)
    rec = j.fit_record
    assert rec["data"].endswith("hinge_synthetic.csv") and rec["error_model"] == "sigma"
    assert rec["values"][0] == pytest.approx(strict_json(r.stdout)["params"]["thermal_preload"]["slope_N_per_K"])
    assert rec["stderr"][0] > 0 and len(rec["covariance"]) == 1
    # it round-trips: written again, it reloads to the same joint
    from bearingtrade.io.config import write_joint
    again = tmp_path / "again.toml"
    write_joint(j, again, source=out)
    k = load_joint(again)
    assert dict(k.inputs) == dict(j.inputs) and k.fit_record == j.fit_record
    assert [(s.name, s.params) for s in k.effects] == [(s.name, s.params) for s in j.effects]


@pytest.mark.parametrize("argv", [["torque"], ["sweep-angle", "--preload-scale", "0.5,1,2"],
                                  ["sweep-preload", "--values", "20,110,3000"], ["optimize-beta"],
                                  ["breakaway", "--measured-deg", "54.2"], ["map", "--beta", "1:89:30", "--preload",
                                                                            "1:5000:30"],
                                  ["compare", HINGE, SYNTH], ["diagnose", HINGE, SYNTH]])
def test_no_nan_or_inf_in_any_json(argv):
    r = run(*argv, "--json")
    assert r.exit_code == 0, r.stderr
    strict_json(r.stdout)


def test_compare_counts_the_parameters_fitted_to_the_same_data(tmp_path, monkeypatch):
    # fit --write then compare on the same file: the fit spent 2 degrees of freedom, and compare must
    # say the same chi^2 on the same dof as the fit did (else the two reports disagree about p)
    out = tmp_path / "fitted.toml"
    fit = run("fit", HINGE, SYNTH, "--with", "thermal_preload", "--with", "seal_drag", "--sigma", "2%",
              "--write", out, "--json")
    assert fit.exit_code == 0, fit.stderr
    after = strict_json(fit.stdout)["fitness_after"]
    monkeypatch.chdir(tmp_path)  # another working directory: the record's path is relative to the TOML
    cmp = strict_json(run("compare", out, SYNTH, "--sigma", "2%", "--json").stdout)
    assert cmp["fitted_parameters"] == 2 and cmp["fitness"]["dof"] == after["dof"]
    assert cmp["fitness"]["p_value"] == pytest.approx(after["p_value"], rel=1e-9)
    # a value changed after the fit was not fitted to these data: all rows count again
    edited = strict_json(run("compare", out, SYNTH, "--sigma", "2%", "--json",
                             "--set", "effects.seal_drag.torque_Nm=3e-4").stdout)
    assert edited["fitted_parameters"] == 0 and edited["fitness"]["dof"][0] == 36
    # other data (a subset of the rows) do not count the fit either
    sub = tmp_path / "half.csv"
    sub.write_text("".join(Path(SYNTH).read_text().splitlines(True)[:20]))
    other = strict_json(run("compare", out, sub, "--sigma", "2%", "--json").stdout)
    assert other["fitted_parameters"] == 0


# ----------------------------------------------------------------------------- held-out walk-through of the README

def test_every_joint_report_carries_its_identity():
    for args in (["torque"], ["optimize-beta"], ["breakaway", "--measured-deg", "54.2"], ["sweep-angle"]):
        r = run(*args, HINGE, "--json", "--set", "contact_angle_deg=16") if args[0] != "breakaway" else \
            run(args[0], HINGE, *args[1:], "--json", "--set", "contact_angle_deg=16")
        assert r.exit_code == 0, (args, r.stderr)
        ident = strict_json(r.stdout)["identity"]
        assert ident["file"].endswith("hinge.toml") and len(ident["sha256"]) == 64, args
        assert ident["overrides"] == ["contact_angle_deg=16"], args


def test_positional_arguments_are_explained_in_help():
    # click >= 8.3 resets an Argument's help that typer 0.19 set; the CLI sets it again
    r = run("compare", "--help")
    text = " ".join(r.stdout.split())
    assert "Joint TOML file" in text and "Measurement CSV" in text
    assert "omit it for the paper's Table 1" in " ".join(run("torque", "--help").stdout.split())


def test_an_optional_input_can_be_uncertain_around_its_fallback():
    # groove_radius_inner_m is absent from the Table 1 joint: its tolerance is taken about groove_radius_m
    r = run("uncertainty", HINGE, "-n", "1024", "--json", "--set", 'uncertainty.groove_radius_inner_m="1%"')
    assert r.exit_code == 0, r.stderr
    item = next(i for i in strict_json(r.stdout)["inputs"] if i["name"] == "groove_radius_inner_m")
    assert abs(item["mean"] - 0.86e-3) < 1e-9
    r = run("torque", HINGE, "--set", 'uncertainty.bearing_spacing_m="1%"')
    assert r.exit_code == 2 and "optional input" in r.stderr and "Traceback" not in r.stderr


def test_library_input_errors_show_plain_numbers():
    import numpy as np
    from bearingtrade.errors import InputError
    from bearingtrade.io.config import load_joint
    from bearingtrade.model import evaluate
    with pytest.raises(InputError) as e:
        evaluate(dict(load_joint().inputs, axial_preload_N=np.array(-1.0)))
    assert "array(" not in str(e.value) and "axial_preload_N = -1" in str(e.value)


def test_tables_piped_to_a_script_are_not_wrapped_to_80_columns():
    from bearingtrade.cli import common
    assert common._terminal_width() is None  # under pytest neither stderr nor stdin is a terminal


def test_design_figures_say_what_they_assume():
    # one bearing: the pair figures do not apply; a thermal preload change: the checks use the configured preload
    r = run("torque", HINGE, "--json", "--set", "bearings=1")
    notes = " ".join(strict_json(r.stdout)["design"]["notes"])
    assert "this joint has 1 bearing(s)" in notes
    r = run("torque", HINGE, "--json", "--set", "effects.thermal_preload.slope_N_per_K=10",
            "--set", "conditions.temperature_C=40")
    notes = " ".join(strict_json(r.stdout)["design"]["notes"])
    assert "110 -> 310 N" in notes and "configured 110 N" in notes


def test_a_lost_preload_is_warned_by_simulate_and_optimize_beta():
    lost = ["--set", "effects.thermal_preload.slope_N_per_K=-10", "--set", "conditions.temperature_C=40"]
    for args in (["optimize-beta", HINGE], ["simulate", HINGE]):
        r = run(*args, *lost, "--json")
        assert r.exit_code == 0, (args, r.stderr)
        assert any("whole preload" in w for w in strict_json(r.stdout)["warnings"]), args


def test_compare_csv_cells_are_the_json_numbers_bit_for_bit(tmp_path):
    """--csv and --json of the same compare: every per-row number is the same float (both shortest round-trip)."""
    import json as _json

    from typer.testing import CliRunner

    from bearingtrade.cli import app
    root = __import__("pathlib").Path(__file__).parents[1]
    args = ["compare", str(root / "configs/hinge.toml"), str(root / "examples/hinge_synthetic.csv")]
    res = CliRunner().invoke(app, args + ["--json"])
    rows = _json.loads(res.stdout)["rows"]
    res = CliRunner().invoke(app, args + ["--csv", str(tmp_path / "r.csv")])
    assert res.exit_code == 0, res.stderr
    lines = [ln for ln in (tmp_path / "r.csv").read_text().splitlines() if not ln.startswith("#")]
    header, body = lines[0].split(","), [ln.split(",") for ln in lines[1:]]
    assert header == list(rows) and len(body) == len(rows["line"]) > 10
    for j, key in enumerate(header):
        for i, cells in enumerate(body):
            cell, want = cells[j], rows[key][i]
            got = None if cell == "" else float(cell)
            assert (got is None and want is None) or got == float(want), (key, i, cell, want)
