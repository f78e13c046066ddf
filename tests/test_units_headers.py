"""Units where data enter (issue #18 item 1, issue #20 classes 2 and 4): headers that carry their unit,
trace shapes, linear drives, label columns in the per-row CSVs, and geometry that cannot be built.

Every reading with a unit is checked against the same data written in the model's own units (the
conversion factors are exact definitions: 1 lbf = 4.4482216152605 N, 1 gf = 9.80665e-3 N, 1 in = 25.4 mm,
T_F = 1.8 T_C + 32), over several seeds.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.errors import ConfigError, DataError
from bearingtrade.fitting.synthetic import simulate
from bearingtrade.fitting.traces import synthetic_trace
from bearingtrade.io.columns import read_headers
from bearingtrade.io.config import load_joint
from bearingtrade.io.measurements import read_measurements
from bearingtrade.io.traces import read_angle_history, read_trace
from bearingtrade.spec import TABLE1, max_balls

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
JOINT = load_joint(HINGE)
LBF_N = 4.4482216152605          # exact: 0.45359237 kg * 9.80665 m/s^2
GFCM_NM = 9.80665e-3 * 1e-2      # exact
OZIN_NM = 0.45359237 / 16 * 9.80665 * 0.0254  # exact avoirdupois ounce-force inch
SEEDS = range(5)


def _write(path: Path, header: list[str], columns: list[np.ndarray], labels: dict[str, list[str]] | None = None):
    labels = labels or {}
    head = ",".join(header + list(labels))
    lines = [",".join([f"{c[i]:.15g}" for c in columns] + [v[i] for v in labels.values()])
             for i in range(len(columns[0]))]
    path.write_text(head + "\n" + "\n".join(lines) + "\n")
    return path


def _table(seed: int, n: int = 12) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    design = {"axial_preload_N": rng.uniform(30, 300, n), "temperature_C": rng.uniform(-20, 60, n),
              "speed_deg_s": rng.uniform(0.1, 5, n), "contact_angle_deg": rng.uniform(10, 30, n)}
    return simulate(JOINT, design, seed=seed)


#: (header as written, SI model column, value in the written unit from the SI value)
FORMS = [
    ("torque [mN*m]", "torque_Nm", lambda v: v * 1e3),
    ("torque_mNm", "torque_Nm", lambda v: v * 1e3),
    ("torque [gf*cm]", "torque_Nm", lambda v: v / GFCM_NM),
    ("torque_gfcm", "torque_Nm", lambda v: v / GFCM_NM),
    ("Torque (g*cm)", "torque_Nm", lambda v: v / GFCM_NM),   # a catalogue's g*cm means gf*cm
    ("torque [oz-in]", "torque_Nm", lambda v: v / OZIN_NM),
    ("torque [N*m]", "torque_Nm", lambda v: v),
    ("torque_lbfin", "torque_Nm", lambda v: v / (LBF_N * 0.0254)),   # not lb * femto-inch
    ("torque [kgf*cm]", "torque_Nm", lambda v: v / (9.80665 * 0.01)),
    ("Torque (uN·m)", "torque_Nm", lambda v: v * 1e6),
    ("preload [lbf]", "axial_preload_N", lambda v: v / LBF_N),
    ("preload_lbf", "axial_preload_N", lambda v: v / LBF_N),
    ("axial preload (kN)", "axial_preload_N", lambda v: v / 1e3),
    ("temperature_degF", "temperature_C", lambda v: v * 1.8 + 32),
    ("temperature [K]", "temperature_C", lambda v: v + 273.15),
    ("temperature [degC]", "temperature_C", lambda v: v),
    ("speed_rad_s", "speed_deg_s", lambda v: np.deg2rad(v)),
    ("speed [rpm]", "speed_deg_s", lambda v: v / 6.0),
    ("contact angle [rad]", "contact_angle_deg", lambda v: np.deg2rad(v)),
    ("contact_angle_rad", "contact_angle_deg", lambda v: np.deg2rad(v)),
]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("header,column,to_unit", FORMS, ids=[f[0] for f in FORMS])
def test_every_header_form_reads_as_the_same_data_in_si(tmp_path, seed, header, column, to_unit):
    cols = _table(seed)
    si = _write(tmp_path / "si.csv", list(cols), [cols[k] for k in cols])
    names = [header if k == column else k for k in cols]
    written = _write(tmp_path / "u.csv", names, [to_unit(cols[k]) if k == column else cols[k] for k in cols])
    a, b = read_measurements(si, JOINT), read_measurements(written, JOINT)
    np.testing.assert_allclose(b.torque_Nm, a.torque_Nm, rtol=1e-12)
    for k in a.overrides:
        np.testing.assert_allclose(b.overrides[k], a.overrides[k], rtol=1e-12)
    for k in a.conditions:
        np.testing.assert_allclose(b.conditions[k], a.conditions[k], rtol=1e-12, atol=1e-12)
    read = [r for r in b.columns_read if r["header"] == header]
    assert read and read[0]["column"] == column
    assert any(header in n and column in n for n in b.notes)  # the output says what was read as what


def test_short_names_map_to_model_inputs_and_the_note_names_each():
    r = read_headers(["preload [N]", "torque [N*m]", "angle [deg]", "time [s]", "temperature [degC]", "mu"])
    assert r.names == {"preload [N]": "axial_preload_N", "torque [N*m]": "torque_Nm", "angle [deg]": "angle_deg",
                       "time [s]": "time_s", "temperature [degC]": "temperature_C", "mu": "sliding_mu"}
    assert not any(x.converted for x in r.readings)  # model units: read, nothing converted
    note = r.note()
    for h, c in r.names.items():
        assert f"{h!r} as {c}" in note


def test_canonical_headers_do_not_import_pint(tmp_path):
    # start-up: pint is imported only when a header needs it
    p = _write(tmp_path / "d.csv", ["axial_preload_N", "torque_Nm"], [np.array([50.0, 110.0]), np.array([1e-3, 2e-3])],
               {"lot": ["A", "B"]})
    code = ("import sys; from bearingtrade.io.config import load_joint; from bearingtrade.io.measurements import "
            f"read_measurements; read_measurements({str(p)!r}, load_joint()); print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False"
    q = _write(tmp_path / "q.csv", ["preload [lbf]", "torque_Nm"], [np.array([10.0, 20.0]), np.array([1e-3, 2e-3])])
    code2 = code.replace(str(p), str(q))
    assert subprocess.run([sys.executable, "-c", code2], capture_output=True, text=True,
                          check=True).stdout.strip() == "True"


@pytest.mark.parametrize("seed", SEEDS)
def test_a_trace_with_unit_headers_equals_the_same_trace_in_si(tmp_path, seed):
    tr = synthetic_trace(cycles=2, torque_noise_Nm=2e-5, angle_noise_deg=1e-3, offset_Nm=1e-4, seed=seed)
    si = _write(tmp_path / "si.csv", ["time_s", "angle_deg", "torque_Nm"], [tr.time_s, tr.angle_deg, tr.torque_Nm])
    u = _write(tmp_path / "u.csv", ["time [s]", "angle [rad]", "torque [mN*m]"],
               [tr.time_s, np.deg2rad(tr.angle_deg), tr.torque_Nm * 1e3])
    ms = _write(tmp_path / "ms.csv", ["time_ms", "angle_rad", "torque_mNm"],
                [tr.time_s * 1e3, np.deg2rad(tr.angle_deg), tr.torque_Nm * 1e3])
    a = read_trace(si)
    for p in (u, ms):
        b = read_trace(p)
        np.testing.assert_allclose(b.torque_Nm, a.torque_Nm, rtol=1e-12)
        np.testing.assert_allclose(b.time_s, a.time_s, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(b.angle_deg, a.angle_deg, rtol=1e-12, atol=1e-12)
        assert b.kinematics.reversals.tolist() == a.kinematics.reversals.tolist()
        d = read_measurements(p, JOINT)
        assert d.trace is not None and {r["column"] for r in d.columns_read} == {"time_s", "angle_deg", "torque_Nm"}
    h = read_angle_history(ms)  # simulate's angle history reads the same headers
    np.testing.assert_allclose(h.angle_deg, a.angle_deg, rtol=1e-12, atol=1e-12)


def test_cli_fit_on_a_trace_with_unit_headers(tmp_path):
    tr = synthetic_trace(cycles=3, torque_noise_Nm=2e-5, seed=3)
    p = _write(tmp_path / "u.csv", ["time [s]", "angle [rad]", "torque [mN*m]"],
               [tr.time_s, np.deg2rad(tr.angle_deg), tr.torque_Nm * 1e3])
    res = CliRunner().invoke(app, ["fit", HINGE, str(p), "--with", "dahl", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert [r["header"] for r in doc["columns_read"]] == ["time [s]", "angle [rad]", "torque [mN*m]"]
    assert doc["columns_read"][2]["factor"] == pytest.approx(1e-3, rel=1e-15)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_table_in_lbf_and_gf_cm_compares_like_its_si_twin(tmp_path, seed):
    cols = _table(seed)
    si = _write(tmp_path / "si.csv", ["axial_preload_N", "torque_Nm"], [cols["axial_preload_N"], cols["torque_Nm"]])
    u = _write(tmp_path / "u.csv", ["preload [lbf]", "torque [gf*cm]"],
               [cols["axial_preload_N"] / LBF_N, cols["torque_Nm"] / GFCM_NM])
    runner = CliRunner()
    a = json.loads(runner.invoke(app, ["compare", HINGE, str(si), "--json"]).stdout)
    res = runner.invoke(app, ["compare", HINGE, str(u), "--json"])
    assert res.exit_code == 0, res.output
    b = json.loads(res.stdout)
    assert b["metrics"]["rmse_Nm"] == pytest.approx(a["metrics"]["rmse_Nm"], rel=1e-9)
    assert {r["header"]: r["column"] for r in b["columns_read"]} == {"preload [lbf]": "axial_preload_N",
                                                                    "torque [gf*cm]": "torque_Nm"}
    text = runner.invoke(app, ["compare", HINGE, str(u)])
    assert "'preload [lbf]' as axial_preload_N, converted lbf -> N" in text.output.replace("\n", " ")


REFUSED = [
    ("torque [foo]", "column 'torque [foo]': 'foo' is not a unit pint knows; torque accepts a torque"),
    ("torque [kg]", None),  # a mass in a torque is a weight at g: kgf, not a torque -> refused as a force
    ("time [deg]", "column 'time [deg]': 'deg' is a unit of angle (degree), not a time"),
    ("preload [N*m]", "column 'preload [N*m]': 'N*m' is a unit of torque"),
    ("temperature_F", "F is the farad; for Fahrenheit write degF"),
    ("angle [m]", "not an angle"),
    ("angle [%]", "not an angle"),
    ("speed [Hz]", "not an angular speed"),
    ("torque", "column 'torque' has no unit"),
]


@pytest.mark.parametrize("header,words", REFUSED, ids=[r[0] for r in REFUSED])
def test_unknown_and_wrong_units_are_refused_naming_the_column(tmp_path, header, words):
    other = "axial_preload_N" if not header.startswith(("preload", "torque")) else "speed_deg_s"
    measured = [] if header.startswith("torque") else ["torque_Nm"]
    p = _write(tmp_path / "d.csv", [header, other] + measured, [np.array([1.0, 2.0])] * (2 + len(measured)))
    res = CliRunner().invoke(app, ["compare", HINGE, str(p)])
    assert res.exit_code == 2
    msg = " ".join(res.output.split())
    assert "Traceback" not in res.output and repr(header) in msg and "accepts" in msg
    if words:
        assert words in msg


def test_two_headers_read_as_one_column_are_refused(tmp_path):
    p = _write(tmp_path / "d.csv", ["torque [mN*m]", "torque_Nm"], [np.array([1.0, 2.0]), np.array([1e-3, 2e-3])])
    with pytest.raises(DataError, match=r"'torque \[mN\*m\]' and 'torque_Nm' are both read as torque_Nm"):
        read_measurements(p, JOINT)


@pytest.mark.parametrize("angle", ["position_deg", "theta_cmd", "encoder_counts"])
def test_a_trace_without_an_angle_is_named_not_read_as_a_table(tmp_path, angle):
    tr = synthetic_trace(cycles=1, seed=0)
    p = _write(tmp_path / "t.csv", ["time_s", angle, "torque_Nm"], [tr.time_s, tr.angle_deg, tr.torque_Nm])
    for cmd in (["compare", HINGE], ["loop", HINGE]):
        res = CliRunner().invoke(app, cmd + [str(p)])
        msg = " ".join(res.output.split())
        assert res.exit_code == 2 and "negative torque" not in msg
        assert "this looks like a trace" in msg and "but it has no angle column; accepted: angle_deg" in msg
        assert repr(angle) in msg


def test_a_table_with_a_time_column_and_unsigned_torques_stays_a_table(tmp_path):
    # a drift table (time of each independent reading) is no trace: read as a table, and said
    p = _write(tmp_path / "d.csv", ["time [min]", "axial_preload_N", "torque_Nm"],
               [np.array([0.0, 10, 20]), np.array([50.0, 110, 200]), np.array([1e-3, 2e-3, 3e-3])])
    d = read_measurements(p, JOINT)
    assert d.trace is None and d.conditions["time_s"].tolist() == [0.0, 600.0, 1200.0]
    assert any("read as a table of independent rows" in n for n in d.notes)
    with pytest.raises(DataError, match="this looks like a trace .* no angle column"):
        read_trace(p)  # loop and simulate need the angle


@pytest.mark.parametrize("header", [["time_s", "position_mm", "force_N"], ["position [mm]", "force [N]"],
                                    ["displacement_m", "friction_force_N", "time_s"]])
def test_a_linear_drive_is_refused_with_the_lead_screw_conversion(tmp_path, header):
    p = _write(tmp_path / "lin.csv", header, [np.array([0.0, 1.0, 2.0])] * len(header))
    res = CliRunner().invoke(app, ["compare", HINGE, str(p)])
    msg = " ".join(res.output.split())
    assert res.exit_code == 2
    assert "revolute joints" in msg and "torque = F*L/(2*pi*eta)" in msg and "angle = 360 deg * x/L" in msg


def _csv_rows(path: Path) -> list[list[str]]:
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    return [ln.split(",") for ln in lines]


@pytest.mark.parametrize("seed", range(3))
def test_label_columns_are_kept_in_every_per_row_csv(tmp_path, seed):
    cols = _table(seed, n=10)
    sizes = ["608ZZ" if i % 2 else "7000C" for i in range(10)]
    lots = [f"lot-{seed}{i // 5}" for i in range(10)]
    p = _write(tmp_path / "d.csv", ["preload [lbf]", "torque [mN*m]", "temperature_C"],
               [cols["axial_preload_N"] / LBF_N, cols["torque_Nm"] * 1e3, cols["temperature_C"]],
               {"size": sizes, "lot": lots})
    runner = CliRunner()
    for cmd in (["compare"], ["diagnose"], ["fit", "--with", "seal_drag"]):
        out = tmp_path / f"{cmd[0]}.csv"
        res = runner.invoke(app, [cmd[0], HINGE, str(p), *cmd[1:], "--csv", str(out)])
        assert res.exit_code == 0, res.output
        rows = _csv_rows(out)
        head = rows[0]
        assert head[:3] == ["line", "size", "lot"]
        line = [int(r[0]) for r in rows[1:]]
        assert [r[1] for r in rows[1:]] == [sizes[i - 2] for i in line]
        assert [r[2] for r in rows[1:]] == [lots[i - 2] for i in line]


def test_label_columns_are_kept_in_the_trace_csvs(tmp_path):
    tr = synthetic_trace(cycles=2, torque_noise_Nm=2e-5, seed=1)
    n = tr.time_s.size
    run = ["run-A" if i < n // 2 else "run-B" for i in range(n)]
    p = _write(tmp_path / "t.csv", ["time [s]", "angle_deg", "torque_Nm"], [tr.time_s, tr.angle_deg, tr.torque_Nm],
               {"run": run})
    runner = CliRunner()
    out = tmp_path / "loop.csv"
    assert runner.invoke(app, ["loop", HINGE, str(p), "--csv", str(out)]).exit_code == 0
    rows = _csv_rows(out)
    assert rows[0][:2] == ["stroke", "run"]
    assert {r[1] for r in rows[1:]} <= {"run-A", "run-B", "run-A|run-B"} and rows[1][1] == "run-A"
    assert rows[-1][1] == "run-B"
    out = tmp_path / "fit.csv"
    res = runner.invoke(app, ["fit", HINGE, str(p), "--with", "dahl", "--csv", str(out)])
    assert res.exit_code == 0, res.output
    rows = _csv_rows(out)
    assert rows[0][:2] == ["line", "run"] and rows[1][1] == "run-A" and rows[-1][1] == "run-B"


# ----------------------------------------------------------------------------- geometry that cannot be built

def test_max_balls_closed_forms():
    # six balls of radius r on a pitch circle of radius 2r touch exactly: asin(1/2) = pi/6 (hexagonal ring)
    six = {"ball_radius_m": 1e-3, "inner_race_radius_m": 2e-3 - 1e-3 * math.cos(math.radians(15)),
           "contact_angle_deg": 15.0}
    assert float(max_balls(six)) == 6
    assert float(max_balls(TABLE1)) == math.floor(math.pi / math.asin(7.8e-4 / (8.9e-3 + 7.8e-4 *
                                                                                    math.cos(math.radians(15)))))
    assert float(max_balls(TABLE1)) == 38


def test_forty_balls_of_4_76_mm_on_a_52_mm_pitch_circle_are_refused(tmp_path):
    # issue #18: 4.76 mm balls (r_b = 2.38 mm) on a pitch circle of about 52 mm diameter: at most 34 fit
    rb, rp = 2.38e-3, 26e-3
    ri = rp - rb * math.cos(math.radians(15))
    geometry = [f"bearing.ball_radius_m={rb}", f"bearing.groove_radius_m={rb * 1.04}",
                f"bearing.inner_race_radius_m={ri}"]
    zmax = math.floor(math.pi / math.asin(rb / rp))
    assert zmax == 34
    load_joint(HINGE, overrides=geometry + [f"bearing.balls_per_bearing={zmax}"])
    for z in (zmax + 1, 40, 10 * zmax):
        with pytest.raises(ConfigError, match=rf"balls_per_bearing = {z} balls .* at most {zmax} fit"):
            load_joint(HINGE, overrides=geometry + [f"bearing.balls_per_bearing={z}"])
    res = CliRunner().invoke(app, ["torque", HINGE, "--set", "bearing.balls_per_bearing=40"] +
                             sum((["--set", g] for g in geometry), []))
    assert res.exit_code == 2 and "do not fit around the pitch circle" in res.output


def test_ten_times_the_balls_in_a_toml_is_refused(tmp_path):
    toml = tmp_path / "j.toml"
    toml.write_text("[bearing]\nballs_per_bearing = 380\n")
    res = CliRunner().invoke(app, ["torque", str(toml)])
    assert res.exit_code == 2 and "at most 38 fit" in " ".join(res.output.split())


@pytest.mark.parametrize("where", ["--set", "toml"])
@pytest.mark.parametrize("extra", [[], ["bearing.balls_per_bearing=24"], ["bearing.groove_radius_m=2.5e-3"]])
def test_millimetres_given_as_metres_get_check_the_unit_first(tmp_path, where, extra):
    # ball_radius_m = 2.38 (mm as m): "check the unit" comes before the groove (or ball-count) error it causes
    sets = ["bearing.ball_radius_m=2.38"] + extra
    if where == "--set":
        args = ["torque", HINGE] + sum((["--set", s] for s in sets), [])
    else:
        toml = tmp_path / "j.toml"
        toml.write_text("[bearing]\n" + "\n".join(s.split(".", 1)[1].replace("=", " = ") for s in sets) + "\n")
        args = ["torque", str(toml)]
    res = CliRunner().invoke(app, args)
    msg = " ".join(res.output.split())
    assert res.exit_code == 2
    assert "ball_radius_m = 2.38 m" in msg and "check the unit" in msg
    assert msg.index("check the unit") < msg.index("as given")


@pytest.mark.parametrize("key,value", [("groove_radius_m", 0.86), ("inner_race_radius_m", 8.9)])
def test_a_large_length_that_breaks_no_rule_is_a_warning(key, value):
    # buildable as given (a groove far larger than the ball, a huge race): a warning, not a refusal
    res = CliRunner().invoke(app, ["torque", HINGE, "--set", f"bearing.{key}={value}"])
    assert res.exit_code == 0
    assert "check its value and unit" in " ".join(res.output.split())


def test_a_measurement_row_with_too_many_balls_is_refused(tmp_path):
    p = _write(tmp_path / "d.csv", ["balls_per_bearing", "torque_Nm"], [np.array([24.0, 60.0]), np.array([1e-3, 2e-3])])
    with pytest.raises(DataError, match="line 3: balls_per_bearing = 60 balls .* at most 38 fit"):
        read_measurements(p, JOINT)


def test_the_shipped_catalogue_example_reads_with_its_units_and_labels(tmp_path):
    # examples/catalogue_units.csv (made by examples/make_catalogue_units.py): lbf, degF, gf*cm, two labels
    p = ROOT / "examples" / "catalogue_units.csv"
    d = read_measurements(p, JOINT)
    assert {r["header"]: r["column"] for r in d.columns_read} == {
        "preload [lbf]": "axial_preload_N", "temperature [degF]": "temperature_C", "torque [gf*cm]": "torque_Nm"}
    assert d.overrides["axial_preload_N"][0] == pytest.approx(10 * LBF_N, rel=1e-12)
    assert d.conditions["temperature_C"][0] == pytest.approx((69 - 32) / 1.8, rel=1e-12)
    assert d.torque_Nm[0] == pytest.approx(12.4 * GFCM_NM, rel=1e-12)
    assert set(d.labels) == {"size", "lot"}
    out = tmp_path / "c.csv"
    assert CliRunner().invoke(app, ["compare", HINGE, str(p), "--csv", str(out)]).exit_code == 0
    assert _csv_rows(out)[0][:3] == ["line", "size", "lot"]
