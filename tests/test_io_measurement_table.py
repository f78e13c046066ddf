"""read_measurements on the vectorised reader keeps the first release's refusals, word for word, and reads the
shipped examples exactly (the first release's messages are pinned below; they were captured from it)."""
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.errors import DataError
from bearingtrade.fitting.rig import synthetic_trace
from bearingtrade.io.config import load_joint
from bearingtrade.io.measurements import read_column, read_measurements

ROOT = Path(__file__).resolve().parents[1]
JOINT = load_joint()
BAD = {  # the CSV part of the bad-input corpus (tests/test_bad_inputs.py), plus mixed text columns
    "empty": "", "header-only": "axial_preload_N,torque_Nm\n", "no-measured": "axial_preload_N,speed_deg_s\n50,1\n",
    "disagree": "torque_Nm,torque_ozin\n0.0038,0.5417\n0.0038,0.9\n",
    "non-numeric": "axial_preload_N,torque_Nm\n50,0.0012\n110,abc\n",
    "blank": "axial_preload_N,torque_Nm\n50,\n110,1\n",
    "nan": "axial_preload_N,torque_Nm\nnan,0.0012\n", "duplicate": "torque_Nm,axial_preload_N,torque_Nm\n1,2,3\n",
    "negative-torque": "axial_preload_N,torque_Nm\n50,-0.001\n",
    "negative-preload": "axial_preload_N,torque_Nm\n-50,1\n",
    "breakaway": "breakaway_deg\n54.2\n95\n", "ragged": "axial_preload_N,torque_Nm\n50,0.001,7\n",
    "sigma": "torque_Nm,torque_sigma_Nm\n0.001,-1e-5\n", "override": "contact_angle_deg,torque_Nm\n120,0.001\n",
    "balls": "balls_per_bearing,torque_Nm\n12.5,0.001\n", "groove": "groove_radius_m,torque_Nm\n1e-4,0.001\n",
    "text-torque": "torque_Nm\nabc\nxyz\n", "text-preload": "axial_preload_N,torque_Nm\nhigh,1e-3\nlow,2e-3\n",
}


#: The first release's message for each case ({path} is the file).
LEGACY = {
    "empty": "{path}: the file is empty; expected a header row and data rows",
    "header-only": "{path}: header only, no data rows",
    "no-measured": "{path}: no measured column; give one of torque_Nm, torque_ozin, breakaway_deg (columns are axial_preload_N, speed_deg_s)",
    "disagree": "{path}: line 3: measured columns 'torque_Nm' and 'torque_ozin' disagree (0.0038 vs 0.006355 N*m); keep one of them",
    "non-numeric": "{path}: line 3, column 'torque_Nm': 'abc' is not a number",
    "blank": "{path}: line 2, column 'torque_Nm': blank cell",
    "nan": "{path}: line 2, column 'axial_preload_N': 'nan' is not a finite number",
    "duplicate": "{path}: duplicate column 'torque_Nm' in the header",
    "negative-torque": "{path}: line 2, column 'torque_Nm': a negative torque (-0.001) is not physical",
    "negative-preload": "{path}: line 2, column 'axial_preload_N': axial_preload_N = -50.0: must be > 0 (N)",
    "breakaway": "{path}: line 3, column 'breakaway_deg': 95 deg must lie in (0, 90]",
    "ragged": "{path}: line 2 has 3 cells, the header has 2",
    "sigma": "{path}: line 2, column 'torque_sigma_Nm': uncertainty must be > 0, not -1e-05",
    "override": "{path}: line 2, column 'contact_angle_deg': contact_angle_deg = 120.0: must lie in (0, 90) deg (deg)",
    "balls": "{path}: line 2, column 'balls_per_bearing': balls_per_bearing = 12.5: a count must be a whole number",
    "groove": "{path}: line 2: groove_radius_m must exceed ball_radius_m",
    "text-torque": "{path}: line 2, column 'torque_Nm': 'abc' is not a number",
    "text-preload": "{path}: line 2, column 'axial_preload_N': 'high' is not a number"
}


@pytest.mark.parametrize("name, n, column", [("hinge_synthetic.csv", 36, "torque_Nm"),
                                             ("paper_breakaway.csv", 1, "breakaway_deg")])
def test_shipped_examples_read(name, n, column):
    d = read_measurements(ROOT / "examples" / name, JOINT)
    assert d.n == n and d.measured_column == column and d.notes == []
    if name == "paper_breakaway.csv":
        assert d.torque_Nm[0] == pytest.approx(3.191e-3, rel=1e-3) and d.angle_deg.tolist() == [54.2]
        assert d.lines.tolist() == [4]
    else:
        assert list(d.overrides) == ["axial_preload_N"] and list(d.conditions) == ["temperature_C"]
        assert d.lines.tolist() == list(range(4, 40)) and d.torque_Nm[0] == 0.00085295519


def test_european_file_case_hint_and_overflow(tmp_path):
    # issue 10: a European Excel export reads; 'Torque_Nm' gets a case hint; 1e308 is refused with
    # its range instead of producing inf downstream.
    p = tmp_path / "d.csv"
    p.write_text("axial_preload_N;torque_Nm\n55;0,0013\n110;0,0038\n")
    d = read_measurements(p, JOINT)
    assert d.torque_Nm.tolist() == [0.0013, 0.0038] and d.notes == ["read as semicolon-delimited, decimal comma"]
    p.write_text("axial_preload_N,Torque_Nm\n55,0.0013\n")
    with pytest.raises(DataError, match="'Torque_Nm' differs from 'torque_Nm' only in case"):
        read_measurements(p, JOINT)
    p.write_text("axial_preload_N,torque_Nm\n1e308,0.0013\n")
    with pytest.raises(DataError, match=r"line 2, column 'axial_preload_N': '1e308' is outside .*1e\+100"):
        read_measurements(p, JOINT)


def test_a_trace_file_reads_with_signed_torque_and_trace_conditions(tmp_path):
    # A trace (time_s + angle_deg) is read with its negative torques and the derived conditions;
    # the same negative torque in a table is still refused (checked in test_every_refusal...).
    tr = synthetic_trace(cycles=2, torque_noise_Nm=2e-5)
    p = tmp_path / "t.csv"
    rows = np.column_stack([tr.time_s, tr.angle_deg, tr.torque_Nm, np.full(tr.time_s.size, 110.0)])
    p.write_text("time_s,angle_deg,torque_Nm,axial_preload_N\n" + "\n".join(",".join(f"{v:.10g}" for v in r)
                                                                           for r in rows) + "\n")
    d = read_measurements(p, JOINT)
    assert np.any(d.torque_Nm < 0) and d.n == tr.time_s.size
    assert {"angle_deg", "rotation_deg", "speed_deg_s", "direction"} <= set(d.conditions)
    assert list(d.overrides) == ["axial_preload_N"] and "read as a trace" in d.notes[-1]


READ_COLUMN = {
    "breakaway_deg\n54.2\n95\n": "{path}: line 3, column 'breakaway_deg': 95 deg must lie in (0, 90]",
    "x\n1\n": "{path}: no column 'breakaway_deg'; columns are x",
    "breakaway_deg\nabc\n": "{path}: line 2, column 'breakaway_deg': 'abc' is not a number",
    "breakaway_deg\n54,2\n": "{path}: line 2 has 2 cells, the header has 1"
}


def _refusal_cases():
    for case in sorted(BAD):
        yield pytest.param(BAD[case], LEGACY[case], lambda p: read_measurements(p, JOINT), id=f"table-{case}")
    for text, want in sorted(READ_COLUMN.items()):
        yield pytest.param(text, want, lambda p: read_column(p, "breakaway_deg"), id=f"column-{text.split(chr(10))[0]}")


@pytest.mark.parametrize("text, want, read", list(_refusal_cases()))
def test_every_refusal_keeps_the_first_releases_message(tmp_path, text, want, read):
    # The new reader may only append a hint in parentheses (ragged rows), and says "(0, 90) (deg)" where the
    # first release said "(0, 90) deg (deg)". A failure changes what users and the CLI tests see.
    p = tmp_path / "d.csv"
    p.write_text(text)
    with pytest.raises(DataError) as new:
        read(p)
    want = want.replace("{path}", str(p)).replace(") deg (deg)", ") (deg)")
    assert str(new.value) == want or str(new.value).startswith(want + " ("), (str(new.value), want)


def test_read_column_values():
    assert read_column(ROOT / "examples" / "paper_breakaway.csv", "breakaway_deg").tolist() == [54.2]
