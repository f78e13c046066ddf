"""The lazy command registry, shell completion, and the fast output paths (issue 19; #23's CLI points).

No timing here (speed targets live in ``make bench``): these pin what makes the command line fast
(only the running command's module is imported; ``--version`` needs no numpy) and that the fast
writers give the same documents and files as the slow ones did.
"""
import importlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.cli.registry import COMMANDS

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
SYNTH = str(ROOT / "examples" / "hinge_synthetic.csv")


def _py(code: str, *args: str) -> str:
    env = dict(os.environ, COLUMNS="80")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True,
                          env=env, cwd=ROOT).stdout


def test_registry_names_every_command_and_its_module():
    for module in sorted(set(COMMANDS.values())):
        importlib.import_module(f"bearingtrade.cli.{module}")
    from typer.main import get_command_name
    registered = {}
    for info in app.registered_commands:
        registered[info.name or get_command_name(info.callback.__name__)] = info.callback.__module__.rsplit(".", 1)[1]
    assert registered == COMMANDS


def test_help_lists_commands_in_the_order_of_use():
    res = CliRunner().invoke(app, ["--help"], env={"COLUMNS": "100"})
    assert res.exit_code == 0
    rows = [line.split()[1] for line in res.stdout.splitlines()
            if line.startswith("│ ") and len(line.split()) > 1 and line.split()[1] in COMMANDS]
    assert rows == list(COMMANDS)
    assert rows[0] == "torque" and rows[-1] == "effects"
    assert rows.index("map") < rows.index("compare") < rows.index("loop") < rows.index("uncertainty")


def test_a_command_imports_only_its_own_module():
    code = ("import sys; sys.argv = ['bearingtrade', 'torque', sys.argv[1], '--json']\n"
            "from bearingtrade.cli import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.startswith('bearingtrade.cli.')), file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", code, HINGE], capture_output=True, text=True, cwd=ROOT)
    assert json.loads(proc.stdout)["torque_Nm"] == pytest.approx(3.825e-3, rel=1e-3)
    loaded = set(eval(proc.stderr.strip().splitlines()[-1]))
    assert "bearingtrade.cli.trade" in loaded
    assert not loaded & {"bearingtrade.cli.measure", "bearingtrade.cli.traces", "bearingtrade.cli.studies"}


def test_version_needs_no_numpy():
    out = _py("import sys; sys.argv = ['bearingtrade', '--version']\nfrom bearingtrade.cli import main\n"
              "try:\n    main()\nexcept SystemExit:\n    pass\nprint('numpy' in sys.modules)")
    version, numpy_loaded = out.split()[-2:]
    from bearingtrade import __version__
    assert version == __version__ and numpy_loaded == "False"


def test_package_facade_still_gives_its_names():
    import bearingtrade
    assert bearingtrade.load_joint().evaluate().torque_Nm == pytest.approx(3.825e-3, rel=1e-3)
    assert bearingtrade.Joint is importlib.import_module("bearingtrade.model").Joint
    assert set(bearingtrade.__all__) <= set(dir(bearingtrade))
    with pytest.raises(AttributeError):
        bearingtrade.no_such_name  # noqa: B018


def test_show_completion_prints_a_script_and_completion_answers():
    exe = str(Path(sys.executable).with_name("bearingtrade"))
    got = subprocess.run([exe, "--show-completion", "bash"], capture_output=True, text=True, cwd=ROOT)
    assert got.returncode == 0 and "_BEARINGTRADE_COMPLETE" in got.stdout and "complete " in got.stdout
    env = dict(os.environ, _BEARINGTRADE_COMPLETE="complete_bash", COMP_WORDS="bearingtrade sw", COMP_CWORD="1")
    got = subprocess.run([exe], capture_output=True, text=True, env=env, cwd=ROOT)
    assert got.stdout.split() == ["sweep-angle", "sweep-preload"]
    env.update(COMP_WORDS="bearingtrade compare --max", COMP_CWORD="2")
    assert subprocess.run([exe], capture_output=True, text=True, env=env, cwd=ROOT).stdout.split() == ["--max-columns"]


def test_install_completion_writes_the_shell_script(tmp_path):
    exe = str(Path(sys.executable).with_name("bearingtrade"))
    env = dict(os.environ, HOME=str(tmp_path), SHELL="/bin/bash")
    got = subprocess.run([exe, "--install-completion", "bash"], capture_output=True, text=True, env=env, cwd=ROOT)
    assert got.returncode == 0, got.stderr
    script = tmp_path / ".bash_completions" / "bearingtrade.sh"
    assert "_BEARINGTRADE_COMPLETE" in script.read_text()
    assert str(script) in (tmp_path / ".bashrc").read_text()


# ----------------------------------------------------------------------------- the JSON writer

def _stdlib(obj):
    """The document as the stdlib path wrote it before (reports.jsonable + json.dumps)."""
    from bearingtrade.reporting.reports import jsonable
    return json.loads(json.dumps(jsonable(obj), allow_nan=False))


def test_json_writer_matches_the_stdlib_document_and_is_strict():
    import io
    from bearingtrade.io.json_out import LARGE, write_json
    rng = np.random.default_rng(4)
    big = rng.normal(size=3 * LARGE)
    big[[0, 7, -1]] = [np.nan, np.inf, -np.inf]
    doc = {"n": np.int64(3), "x": np.float64("nan"), "ok": np.bool_(True), "t": (1, 2.5), "s": "a\u00b5\"b",
           1: "int key", "rows": {"line": np.arange(2, 2 + big.size), "z": big, "flag": big > 0,
                                  "sigma": np.broadcast_to(2e-5, big.shape), "f32": big.astype(np.float32)[:5]},
           "grid": rng.normal(size=(LARGE // 8, 16)), "curves": [{"y": big[:LARGE + 1]}, {"y": [1.0, None]}],
           "small": np.array([[1.0, np.nan], [3.0, 4.0]])}
    buf = io.BytesIO()
    write_json(doc, buf)
    text = buf.getvalue().decode()
    got = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    want = _stdlib({k: v for k, v in doc.items() if k != "rows"} | {"rows": {k: v for k, v in doc["rows"].items()
                                                                            if k != "f32"}})
    f32 = got["rows"].pop("f32")
    assert f32[0] is None and f32[1:] == pytest.approx(big[1:5], rel=1e-6)  # float32: its own shortest digits
    assert got == want
    assert got["rows"]["z"][0] is None and got["rows"]["z"][7] is None and got["rows"]["flag"][1] in (True, False)
    # large arrays on one line each (a 2-D one a line per row), never a line per number
    assert doc["grid"].shape[0] < text.count("\n") < doc["grid"].shape[0] + 60


def test_compare_json_rows_are_columns(tmp_path):
    res = CliRunner().invoke(app, ["compare", HINGE, SYNTH, "--sigma", "2%", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    rows = doc["rows"]
    assert list(rows)[:8] == ["line", "measured_Nm", "predicted_Nm", "error_Nm", "error_pct", "sigma_Nm", "z",
                              "outlier"]
    assert all(len(v) == doc["n"] for v in rows.values())
    assert all(math.isclose(p - m, e, rel_tol=1e-9, abs_tol=1e-18)
               for p, m, e in zip(rows["predicted_Nm"], rows["measured_Nm"], rows["error_Nm"]))


# ----------------------------------------------------------------------------- the CSV writer

def test_column_csv_is_byte_identical_to_the_row_writer(tmp_path):
    from bearingtrade.io.outputs import CSV_BLOCK_ROWS, write_csv, write_csv_columns
    from bearingtrade.reporting.reports import rows_csv
    n = CSV_BLOCK_ROWS + 37  # two blocks
    rng = np.random.default_rng(5)
    cols = {"line": np.arange(2, 2 + n), "x": rng.normal(size=n) * 1e-3, "flag": rng.uniform(size=n) > 0.5,
            "sigma": np.broadcast_to(1.5e-5, (n,)), "big": rng.normal(size=n) * 1e12}
    cols["x"][[0, 5, n - 1]] = [np.nan, np.inf, -np.inf]
    cols["big"][3] = np.nan
    write_csv_columns(tmp_path / "a.csv", cols, ["joint: x"])
    write_csv(tmp_path / "b.csv", *rows_csv(cols), comments=["joint: x"])
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert ",," in (tmp_path / "a.csv").read_text() and "nan" not in (tmp_path / "a.csv").read_text()


def test_compare_csv_has_one_row_per_data_row(tmp_path):
    out = tmp_path / "rows.csv"
    res = CliRunner().invoke(app, ["compare", HINGE, SYNTH, "--sigma", "2%", "--csv", str(out)])
    assert res.exit_code == 0, res.stderr
    lines = [line for line in out.read_text().splitlines() if not line.startswith("#")]
    assert lines[0].startswith("line,measured_Nm,predicted_Nm,error_Nm")
    assert len(lines) == 1 + 36
