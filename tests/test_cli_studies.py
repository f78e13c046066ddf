"""The uncertainty, sensitivity and margin commands from the shell: exit codes, JSON, files, bad input.

Exit codes: 0 success, 2 bad input (a message naming the key, nothing written), 3 margin --require
with TM < 0. The pty cases check that no number is cut at 40 and 80 columns (issue 10's rule).
"""

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.cli.studies import EXIT_MARGIN_FAILED

sys.path.insert(0, str(Path(__file__).parent))
from ptyutil import cut_numbers, run_in_pty  # noqa: E402

runner = CliRunner()
ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
DRIVE = """
[drive]
available = {{preload_Nm = {t0}, rate_Nm_per_deg = 1e-4}}
available_source = "spring torque test"
travel_deg = [0, 120]
torques = [{{name = "harness", torque_Nm = {{angles_deg = [0, 120], torque_Nm = [2e-3, 4e-3]}}, kind = "variable"}}]
"""
UNC = '[uncertainty]\naxial_preload_N = "10%"\nsliding_mu = "10%"\n'


def joint(tmp_path, text, name="j.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def run(*argv):
    return runner.invoke(app, [str(a) for a in argv])


def test_uncertainty_json_and_files(tmp_path):
    # JSON parses strictly (no NaN), the plot and the CSV are written, and the CSV has one row per draw.
    png, csv = tmp_path / "u.png", tmp_path / "u.csv"
    r = run("uncertainty", HINGE, "-n", "2048", "--exceed", "4e-3,5e-3", "--png", png, "--csv", csv, "--json")
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert doc["sample"]["n"] == 2048 and [e["threshold"] for e in doc["torque"]["exceedance"]] == [4e-3, 5e-3]
    assert png.read_bytes()[:4] == b"\x89PNG"
    rows = [line for line in csv.read_text().splitlines() if not line.startswith("#")]
    assert len(rows) == 2049


def test_uncertainty_csv_to_stdout_keeps_tables_off_it(tmp_path):
    r = run("uncertainty", HINGE, "-n", "16", "--csv", "-")
    assert r.exit_code == 0, r.stderr
    lines = [line for line in r.stdout.splitlines() if not line.startswith("#")]
    assert lines[0] == "draw,sliding_mu,axial_preload_N,torque_Nm,breakaway_deg" and len(lines) == 17
    assert "torque uncertainty (Monte Carlo)" in r.stderr and "torque P5 .. P95" in r.stderr  # the headline


def test_sensitivity_text_names_the_dominant_input(tmp_path):
    r = run("sensitivity", HINGE, "-n", "1024", "--bootstrap", "200", "--png", tmp_path / "s.svg")
    assert r.exit_code == 0, r.stderr
    assert "axial_preload_N dominates the spread" in r.stdout
    assert (tmp_path / "s.svg").read_text().startswith("<?xml")


@pytest.mark.parametrize("t0, passed", [(0.05, True), (0.03, False)])
def test_margin_require_exits_3_only_when_the_margin_fails(tmp_path, t0, passed):
    # A 0.05 N*m spring passes (TM +0.09 at 120 deg); a 0.03 N*m one fails. --require turns the
    # failure into exit 3 (the report is still printed); without --require the command succeeds.
    p = joint(tmp_path, UNC + DRIVE.format(t0=t0))
    r = run("margin", p, "--require")
    assert r.exit_code == (0 if passed else EXIT_MARGIN_FAILED) and EXIT_MARGIN_FAILED not in (0, 1, 2)
    assert ("meets TM >= 0" if passed else "FAILS TM >= 0") in r.stdout
    assert run("margin", p).exit_code == 0
    j = run("margin", p, "--require", "--json")
    assert j.exit_code == r.exit_code and json.loads(j.stdout)["passed"] is passed


@pytest.mark.parametrize("command", ["uncertainty", "sensitivity", "margin"])
@pytest.mark.parametrize("line, words", [
    ('sliding_mu = {dist = "gaussian", sd = 0.01}', ["sliding_mu", "unknown distribution", "normal"]),
    ('sliding_mu = {dist = "normal", sd = -0.01}', ["sliding_mu", "sd", "> 0"]),
    ('axial_preload_N = {dist = "uniform", low = 130, high = 90}', ["axial_preload_N", "low = 130 > high = 90"]),
])
def test_bad_distribution_exits_2_naming_the_key(tmp_path, command, line, words):
    p = joint(tmp_path, f"[uncertainty]\n{line}\n" + DRIVE.format(t0=0.05))
    png = tmp_path / "out.png"
    r = run(command, p, "--png", png)
    assert r.exit_code == 2, r.stdout
    for w in words:
        assert w in r.stderr
    assert "Traceback" not in r.stderr and not png.exists()


def test_bad_options_exit_2(tmp_path):
    assert run("uncertainty", HINGE, "--method", "halton").exit_code == 2
    assert run("uncertainty", HINGE, "-n", "1").exit_code == 2
    assert run("uncertainty", HINGE, "--exceed", "-1").exit_code == 2
    r = run("margin", HINGE)
    assert r.exit_code == 2 and "no [drive]" in r.stderr
    r = run("margin", joint(tmp_path, UNC + DRIVE.format(t0=0.05)), "--percentile", "30")
    assert r.exit_code == 2 and "[50, 100)" in r.stderr
    r = run("uncertainty")
    assert r.exit_code == 2 and "nothing is uncertain" in r.stderr


def test_compare_band_with_an_unbounded_end_prints_no_nan(tmp_path):
    # The edge case through compare's text output: the table says 'unbounded', not nan.
    p = joint(tmp_path, "[uncertainty]\ncontact_angle_deg = 15.0\n")
    r = run("compare", p, ROOT / "examples" / "paper_breakaway.csv")
    assert r.exit_code == 0, r.stderr
    assert "unbounded" in r.stdout and "nan" not in r.stdout.lower()


CASES = [["uncertainty", HINGE, "-n", "4096"], ["sensitivity", HINGE, "-n", "512", "--bootstrap", "100"]]


@pytest.mark.parametrize("argv", CASES, ids=["uncertainty", "sensitivity"])
@pytest.mark.parametrize("cols", [40, 80])
def test_no_number_cut_in_a_real_pty(argv, cols):
    r = run_in_pty([sys.executable, "-m", "bearingtrade", *argv], cols=cols)
    assert r.returncode == 0, r.text
    assert cut_numbers(r.text) == [], r.text


@pytest.mark.parametrize("cols", [40, 80])
def test_margin_cuts_no_number_in_a_real_pty(tmp_path, cols):
    p = joint(tmp_path, UNC + DRIVE.format(t0=0.05))
    r = run_in_pty([sys.executable, "-m", "bearingtrade", "margin", p, "-n", "8192"], cols=cols)
    assert r.returncode == 0, r.text
    assert cut_numbers(r.text) == [], r.text
