"""NASA-STD-5017B torque margin, Eq. 4-1: TM = T_avail / (sum FS_f T_f + sum FS_v T_v + sum FS_a T_a) - 1.

The factor table (Table 1 of the standard, by source of the torque data) is pinned here so a
change to it is deliberate. The arithmetic is pinned by a hand-worked example.
"""

import json
from pathlib import Path
import numpy as np
import pytest

from bearingtrade.errors import ConfigError
from bearingtrade.studies import margin as M

# The hand-worked example: a deployment spring over 0..90 deg and the Table 1 bearing.
#   available: spring, 0.100 N*m at 0 deg, losing 0.0005 N*m/deg -> 0.100 at 0, 0.055 at 90 deg
#   bearing friction 3.825e-3 N*m, variable, analysis:  FS_v 3.00 -> 0.011475 N*m
#   harness 2e-3 N*m at 0 deg rising linearly to 4e-3 at 90 deg, variable, analysis:
#            FS_v 3.00 -> 0.006 N*m at 0 deg, 0.012 N*m at 90 deg
#   latch 5e-3 N*m, fixed, analysis: FS_f 1.50 -> 0.0075 N*m
#   inertia J = 2e-4 kg*m^2, alpha = 10 rad/s^2: T_a = 2e-3 N*m, FS_a 1.25 -> 0.0025 N*m
#   sum at 90 deg = 0.011475 + 0.012 + 0.0075 + 0.0025 = 0.033475 N*m
#   TM(90)  = 0.055 / 0.033475 - 1 = 0.643017...
#   sum at 0 deg  = 0.011475 + 0.006 + 0.0075 + 0.0025 = 0.027475 N*m
#   TM(0)   = 0.100 / 0.027475 - 1 = 2.639672...
#   TM falls monotonically (avail falls, harness rises): the minimum is at 90 deg.
HAND = {
    "available": {"preload_Nm": 0.100, "rate_Nm_per_deg": 0.0005},
    "available_source": "spring torque test at 20 degC",
    "travel_deg": [0.0, 90.0],
    "points": 7,
    "torques": [
        {"name": "harness", "torque_Nm": {"angles_deg": [0.0, 90.0], "torque_Nm": [2e-3, 4e-3]},
         "kind": "variable"},
        {"name": "latch", "torque_Nm": 5e-3, "kind": "fixed", "source": "analysis"},
    ],
    "inertia_kgm2": 2e-4, "angular_acceleration_rad_s2": 10.0,
}
BEARING_NM = 3.825e-3


def test_factor_table_is_the_standard():
    # NASA-STD-5017B Table 1 (FS_v, FS_f, FS_a). A failure means the table was edited.
    t = {k: (r.variable, r.fixed, r.acceleration) for k, r in M.FACTORS.items()}
    assert t["analysis"] == (3.00, 1.50, 1.25)
    for k in ("development_test", "qualification_test", "lot_acceptance_test", "acceptance_test_ambient"):
        assert t[k] == (2.50, 1.35, 1.15)
    assert t["acceptance_test_extremes"] == (2.00, 1.25, 1.10)
    assert t["one_spring_out"] == (1.00, 1.00, 1.00)


def test_hand_worked_margin():
    r = M.torque_margin(M.parse_drive(HAND, BEARING_NM))
    assert r["min_margin"] == pytest.approx(0.055 / 0.033475 - 1, rel=1e-12)   # 0.643017
    assert r["angle_at_min_deg"] == 90.0 and r["passed"]
    assert r["margin"][0] == pytest.approx(0.100 / 0.027475 - 1, rel=1e-12)    # 2.639672
    assert r["factored_total_Nm"] == pytest.approx(0.033475, rel=1e-12)
    rows = {row["name"]: row for row in r["rows"]}
    assert [row["name"] for row in r["rows"]] == ["bearing friction", "harness", "latch", "inertia (J alpha)"]
    assert (rows["bearing friction"]["factor_symbol"], rows["bearing friction"]["factor"]) == ("FS_v", 3.0)
    assert rows["bearing friction"]["factored_Nm"] == pytest.approx(0.011475, rel=1e-12)
    assert rows["harness"]["torque_Nm"] == pytest.approx(4e-3)
    assert rows["harness"]["factored_Nm"] == pytest.approx(0.012)
    assert (rows["latch"]["factor_symbol"], rows["latch"]["factored_Nm"]) == ("FS_f", pytest.approx(0.0075))
    assert (rows["inertia (J alpha)"]["factor_symbol"], rows["inertia (J alpha)"]["factored_Nm"]) == \
        ("FS_a", pytest.approx(0.0025))
    assert r["available"]["torque_Nm"] == pytest.approx(0.055) and "meets TM >= 0" in r["verdict"]
    assert "source: analysis" in " ".join(rows["bearing friction"]["notes"])


def test_declared_test_source_earns_its_factor_and_is_shown():
    # The user declares the friction was measured in a qualification test: FS_v 2.50,
    #   0.003825 * 2.5 = 0.0095625; sum(90) = 0.0095625 + 0.012 + 0.0075 + 0.0025 = 0.0315625
    #   TM = 0.055 / 0.0315625 - 1 = 0.742574
    raw = dict(HAND, bearing={"source": "qualification_test"})
    r = M.torque_margin(M.parse_drive(raw, BEARING_NM))
    assert r["min_margin"] == pytest.approx(0.055 / 0.0315625 - 1, rel=1e-12)
    row = r["rows"][0]
    assert row["source"] == "qualification_test" and row["factor"] == 2.5
    assert any("USER DECLARATION: measured in a qualification test of this hardware, earning FS_v = 2.50" in n
               for n in row["notes"])


def test_fixed_override_is_explicit_and_shown():
    # Friction treated as fixed by the user's override: FS_f 1.50,
    #   0.003825 * 1.5 = 0.0057375; sum(90) = 0.0057375 + 0.012 + 0.0075 + 0.0025 = 0.0277375
    #   TM = 0.055 / 0.0277375 - 1 = 0.982875
    r = M.torque_margin(M.parse_drive(dict(HAND, bearing={"kind": "fixed"}), BEARING_NM))
    assert r["min_margin"] == pytest.approx(0.055 / 0.0277375 - 1, rel=1e-12)
    assert r["rows"][0]["kind"] == "fixed" and any("USER OVERRIDE" in n for n in r["rows"][0]["notes"])


@pytest.mark.parametrize("bearing, message", [
    ({"source": "fit"}, "a fit to measurements does not change the factor"),
    ({"source": "measured"}, "a fit to measurements does not change the factor"),
    ({"source": "qualifcation_test"}, "did you mean 'qualification_test'"),
    ({"source": "one_spring_out"}, "not a source of one torque's data"),
    ({"kind": "acceleration"}, "the bearing friction is 'variable'"),
    ({"kind": "fixed", "factor": 1.0}, "only kind"),
])
def test_bearing_declarations_that_are_refused(bearing, message):
    # A fit never upgrades the factor by itself; only a named test of this hardware does.
    with pytest.raises(ConfigError, match=message):
        M.parse_drive(dict(HAND, bearing=bearing), BEARING_NM)


def test_factor_override_is_data_and_flagged_below_the_standard():
    # Overriding the analysis FS_v to 2.0 changes the arithmetic and is flagged as below 3.00:
    #   bearing 0.00765 + harness 0.008 + latch 0.0075 + inertia 0.0025 = 0.02565 at 90 deg
    raw = dict(HAND, factors={"analysis": {"variable": 2.0}})
    r = M.torque_margin(M.parse_drive(raw, BEARING_NM))
    assert r["min_margin"] == pytest.approx(0.055 / 0.02565 - 1, rel=1e-12)
    assert any("analysis FS_v = 2.00 (BELOW the standard's 3.00)" in n for n in r["notes"])
    assert r["factors"]["analysis"]["variable"] == 2.0 and M.FACTORS["analysis"].variable == 3.0
    with pytest.raises(ConfigError, match="a new source needs all of"):
        M.parse_drive(dict(HAND, factors={"thermal_vac_test": {"variable": 2.2}}), BEARING_NM)


def test_minimum_inside_the_travel_is_exact():
    # A harness peaking at 47.3 deg (a table breakpoint) with a flat 0.06 N*m spring: the minimum is
    # at the breakpoint, found with only 2 grid points:
    #   sum(47.3) = 3 * 0.003825 + 3 * 0.006 + 1.25 * 0.002 = 0.031975 N*m, TM = 0.06 / 0.031975 - 1
    # A brute-force 200 001-point search (which misses 47.3 by a hair) comes no lower and within 1e-5.
    raw = dict(HAND, points=2, available=0.06,
               torques=[{"name": "harness", "kind": "variable",
                         "torque_Nm": {"angles_deg": [0.0, 47.3, 90.0], "torque_Nm": [1e-3, 6e-3, 2e-3]}}])
    drive = M.parse_drive(raw, BEARING_NM)
    r = M.torque_margin(drive)
    th = np.linspace(0.0, 90.0, 200001)
    total = 3 * BEARING_NM + 3 * np.interp(th, [0.0, 47.3, 90.0], [1e-3, 6e-3, 2e-3]) + 1.25 * 2e-3
    assert r["angle_at_min_deg"] == 47.3
    assert r["min_margin"] == pytest.approx(0.06 / 0.031975 - 1, rel=1e-12)
    brute = np.min(0.06 / total - 1)
    assert r["min_margin"] <= brute and brute == pytest.approx(r["min_margin"], rel=1e-5)


def test_failing_margin_and_a_spring_that_runs_out():
    # A weak spring: 0.03 N*m at 0 deg losing 0.0004 N*m/deg is -0.006 N*m at 90 deg; TM < -1
    # there and the verdict says it fails.
    raw = dict(HAND, available={"preload_Nm": 0.03, "rate_Nm_per_deg": 0.0004})
    r = M.torque_margin(M.parse_drive(raw, BEARING_NM))
    assert not r["passed"] and r["min_margin"] < -1 and "FAILS TM >= 0" in r["verdict"]
    assert r["min_margin"] == pytest.approx(-0.006 / 0.033475 - 1, rel=1e-12)


@pytest.mark.parametrize("change, message", [
    (dict(travel_deg=[0.0, 120.0]), r"covers 0..90 deg, not the whole travel 0..120 deg"),
    (dict(travel_deg=[10.0, 5.0]), "end must exceed start"),
    (dict(travel_deg=90.0), r"give the travel as \[start, end\]"),
    (dict(torques=[{"name": "damper", "torque_Nm": -1e-3, "kind": "variable"}]), "must be >= 0"),
    (dict(torques=[{"name": "damper", "torque_Nm": 1e-3, "kind": "viscous"}]), "choose one of fixed, variable"),
    (dict(torques=[{"name": "damper", "torque_Nm": 1e-3}]), "needs kind"),
    (dict(torques=[{"name": "h", "kind": "fixed", "torque_Nm": {"angles_deg": [0, 0], "torque_Nm": [1, 2]}}]),
     "strictly increasing"),
    (dict(available={"preload_Nm": 0.1}), "needs preload_Nm .* and rate_Nm_per_deg"),
    (dict(available={"preload_Nm": -0.1, "rate_Nm_per_deg": 0.0}), "must be > 0"),
    (dict(inertia_kgm2=1e-3, angular_acceleration_rad_s2=float("nan")), "must be finite"),
    (dict(spring=1.0), "unknown key"),
])
def test_bad_drive_input(change, message):
    with pytest.raises(ConfigError, match=message):
        M.torque_margin(M.parse_drive(dict(HAND, **change), BEARING_NM))
    with pytest.raises(ConfigError, match="margin is unbounded"):
        M.torque_margin(M.parse_drive({"available": 0.1, "travel_deg": [0, 10]}, 0.0))


def test_a_margin_the_draws_cannot_show_to_pass_is_not_a_pass(tmp_path):
    # P99.99 from 100 draws is the sample maximum: its interval is open at the top, so a positive TM at that
    # estimate is "cannot be shown to meet", and --require fails (exit 3) as it does on enough draws
    from typer.testing import CliRunner
    from bearingtrade.cli import app
    deploy = Path(__file__).parents[1] / "configs" / "hinge_deploy.toml"
    r = CliRunner().invoke(app, ["margin", str(deploy), "--set", "drive.available.preload_Nm=0.0439",
                                 "--percentile", "99.99", "-n", "100", "--require", "--json"])
    assert r.exit_code == 3, r.stderr
    doc = json.loads(r.stdout)
    assert doc["passed"] is None and "cannot be shown to meet" in doc["verdict"]
