"""Issue 23, part 1: the answer first. Every command opens with a headline of the numbers it exists for;
the full tables come with --detail (-v); prose wraps at word boundaries; signs, words and figures agree
between table, plot and verdict; "optimum" is said only of what it optimises; the eps >= 0.5 regime is
in the headline; a flat margin names no angle; the map's preloads centre on the joint's; written joints
keep each input's source."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
DEPLOY = str(ROOT / "configs" / "hinge_deploy.toml")
SYNTH = str(ROOT / "examples" / "hinge_synthetic.csv")
PAPER = str(ROOT / "examples" / "paper_breakaway.csv")
runner = CliRunner()


def run(*args, cols: int = 80):
    r = runner.invoke(app, [str(a) for a in args], env={"COLUMNS": str(cols)})
    assert r.exit_code == 0, r.output
    return r


def run_json(*args):
    return json.loads(run(*args, "--json").stdout)


def _number(text: str) -> float:
    return float(re.search(r"[-+]?\d\.\d+e[-+]\d+", text).group())


# ----------------------------------------------------------------------------- torque: the answer in 6 lines


def test_torque_at_80_columns_fits_30_lines_with_the_total_first():
    # issue 23, "Done when": <= 30 lines at 80 columns, the total (>= 4 significant digits) in the first 6.
    # A real process (the console script's own width logic), COLUMNS=80 as the user would type it.
    env = {**os.environ, "COLUMNS": "80"}
    p = subprocess.run([sys.executable, "-m", "bearingtrade", "torque", HINGE], capture_output=True, text=True,
                       env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    lines = (p.stderr + p.stdout).splitlines()
    assert len(lines) <= 30, p.stdout
    assert max(len(x) for x in lines) <= 80
    first = [x for x in lines[:6] if "total friction torque" in x]
    assert first, lines[:6]
    d = run_json("torque", HINGE)
    shown = _number(first[0])
    assert shown == pytest.approx(d["torque_Nm"], rel=5e-5)          # 3.8250e-03: 5 significant digits
    assert re.search(r"\d\.\d{4}e", first[0]) and "oz-in" in first[0]
    assert f"{d['torque_ozin']:.4g}" in first[0]


def test_torque_headline_has_split_breakaway_stress_stiffness():
    out = run("torque", HINGE).stdout
    d = run_json("torque", HINGE)
    for name, share in d["components_share"].items():
        assert f"{name} " in out and f"({100 * share:.1f} %)" in out
    assert "breakaway angle" in out and "76.45 deg" in out       # Eq. 41 with T = 3.825e-3, r_cg m_j g = 3.934e-3
    assert f"p0 {d['design']['peak_pressure_Pa'] / 1e9:.4g} GPa" in out
    assert "no allowable" in out                                 # no grade given
    assert f"axial {d['design']['stiffness']['pair_axial_N_per_um']:.4g} N/um" in out


def test_torque_headline_stress_against_the_grade_allowable():
    out = run("torque", ROOT / "examples" / "hinge_design.toml").stdout
    d = run_json("torque", ROOT / "examples" / "hinge_design.toml")
    c = next(c for c in d["design"]["checks"] if c["name"] == "contact_stress")
    assert f"allowable {c['limit'] / 1e9:.4g} GPa mean (440C): margin {100 * c['margin']:+.1f} %, pass" in out
    assert "all 5 checks pass" in out


def test_detail_shows_the_full_tables_and_default_does_not():
    default = run("torque", HINGE).stdout
    detail = run("torque", HINGE, "-v").stdout
    assert detail == run("torque", HINGE, "--detail").stdout
    for title in ("Inputs", "Friction torque (Eq. 35", "Contact state (per ball)", "Contacts of the friction model",
                  "Contacts for the design checks", "Design (exact Hertz"):
        assert title in detail and title not in default
    # shown once: the operating angle in the design table only, the semi-axes in the contact tables only
    assert detail.count("operating / free contact angle") == 1 and "operating contact angle beta" not in detail
    assert "semi-major axis b" not in detail and detail.count("semi-axis across the groove b") == 2
    assert "source" in detail and "config" in detail


@pytest.mark.parametrize("argv, titles", [
    (["sweep-preload", HINGE, "--values", "55,110,220"], ["p0 (larger of the two races)"]),
    (["sweep-angle", HINGE, "--steps", "41"], ["minimum of T/(n_b P r_b) over"]),
    (["optimize-beta", HINGE], ["optimum contact angle (nondimensional)"]),
    (["map", HINGE, "--beta", "5:45:21", "--preload", "20:440:11"], ["11 torque map"]),
    (["compare", HINGE, SYNTH], ["Worst rows"]),
    (["diagnose", HINGE, SYNTH], ["cross-validation:", "Residual structure without a new effect"]),
    (["fit", HINGE, SYNTH, "--with", "thermal_preload"], ["Error before and after"]),
    (["uncertainty", HINGE, "-n", "256"], ["uncertain inputs", "Breakaway angle, asin"]),
    (["margin", DEPLOY, "-n", "256"], ["Torques at"]),
])
def test_every_command_keeps_its_tables_for_detail(argv, titles):
    default, detail = run(*argv).stdout, run(*argv, "--detail").stdout
    assert "--detail (-v) adds" in default and "--detail (-v) adds" not in detail
    for t in titles:
        assert t in detail and t not in default


# ----------------------------------------------------------------------------- prose wraps at words


def _tokens(text: str) -> set[str]:
    return set(text.split())


@pytest.mark.parametrize("cols", [60, 80])
@pytest.mark.parametrize("argv, key", [(["diagnose", HINGE, SYNTH], ("verdict", "message")),
                                       (["compare", HINGE, PAPER], ("agreement", "message")),
                                       (["sensitivity", HINGE, "--base", "64"], ("sentence",))])
def test_prose_wraps_at_word_boundaries(argv, key, cols):
    # a failure shows a word cut in two ("l/eads") or a line longer than the terminal
    out = run(*argv, cols=cols).stdout
    assert max(len(x) for x in out.splitlines()) <= cols
    d = run_json(*argv)
    text = d
    for k in key:
        text = text[k]
    shown = _tokens(out)
    words = [w.strip(".;") for w in text.split()]
    missing = [w for w in words if w not in shown and w + ";" not in shown and w + "." not in shown]
    assert missing == [], missing


@pytest.mark.parametrize("cols", [60, 80])
def test_warnings_wrap_at_word_boundaries(cols):
    r = runner.invoke(app, ["sweep-angle", HINGE, "--steps", "41"], env={"COLUMNS": str(cols)})
    assert r.exit_code == 0
    warning = next(x for x in r.output.splitlines() if x.startswith("warning:"))
    assert len(warning) <= cols
    assert "eps" in r.output and "saturated" in _tokens(r.output)


def test_diagnose_verdict_is_bullets_not_one_paragraph():
    out = run("diagnose", HINGE, SYNTH).stdout
    bullets = [x for x in out.splitlines() if x.startswith("  - ")]
    assert len(bullets) >= 2
    lines = out.splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith("the evidence:"))
    # no paragraph runs longer than 4 lines: each bullet starts anew
    run_len = 0
    for x in lines[start + 1:]:
        if not x.startswith("    "):
            run_len = 0
        if x.startswith("  - ") or x.startswith("    "):
            run_len += 1
            assert run_len <= 4
        else:
            break


# ----------------------------------------------------------------------------- one BIC convention


def test_bic_sign_agrees_between_table_verdict_json_and_plot(monkeypatch, tmp_path):
    d = run_json("diagnose", HINGE, SYNTH)
    out = run("diagnose", HINGE, SYNTH).stdout
    best = d["candidates"][0]
    gain = -best["bic_vs_none"]
    assert gain > 0                              # the planted thermal effect improves the BIC
    assert f"BIC improvement {gain:+.1f}" in out  # headline
    row = next(x for x in out.splitlines() if x.startswith(f"│ {best['effect']} "))
    assert f"{gain:+.1f}" in row                 # the table's column "BIC improvement" has the same sign
    assert "BIC vs none" not in out
    v = d["verdict"]
    if v.get("pair"):  # the verdict rests on a pair: its gains, said with the same sign as the tables
        pair = next(p for p in d["pairs"] if p["effects"] == v["pair"])
        assert f"better by {-pair['bic_vs_best_single']:.1f} than with the best single one" in v["message"]
        assert f"by {-pair['bic_vs_none']:.1f} than adding nothing" in v["message"]
        prow = next(x for x in out.splitlines() if x.startswith(f"│ {pair['effects'][0]} +"))
        assert f"{-pair['bic_vs_best_single']:+.1f}" in prow and pair["bic_vs_best_single"] < 0
        assert f"BIC improvement {-pair['bic_vs_best_single']:+.1f} over {best['effect']} alone" in \
            " ".join(out.split())
    else:
        assert f"BIC better by {gain:.1f}" in v["message"]
    # the plot's bars are the same improvements (higher = better)
    import matplotlib.axes
    seen = {}
    original = matplotlib.axes.Axes.barh

    def barh(self, y, width, *a, **k):
        seen.setdefault("first", (list(y), list(width)))
        return original(self, y, width, *a, **k)
    monkeypatch.setattr(matplotlib.axes.Axes, "barh", barh)
    from bearingtrade.reporting import plots
    from bearingtrade.io.measurements import read_measurements  # noqa: F401 - the report is from the JSON
    r = run("diagnose", HINGE, SYNTH, "--png", tmp_path / "d.png")
    assert r.exit_code == 0
    names, widths = seen["first"]
    assert widths[names.index(best["effect"])] == pytest.approx(gain, abs=0.05)
    assert plots is not None


# ----------------------------------------------------------------------------- optimum, in its own words


def test_sweep_angle_names_the_nondimensional_optimum_and_shows_the_dimensional_torque():
    argv = ["sweep-angle", HINGE, "--set", "axial_preload_N=50"]
    out = run(*argv).stdout
    d = run_json(*argv)
    c = d["curves"][0]
    assert "nondimensional optimum" in out
    assert not re.search(r"(?<!nondimensional )optimum beta", out)
    t = np.asarray(c["torque_Nm"], dtype=float)
    assert np.all(np.diff(t) < 0)                      # at fixed preload T falls with beta ...
    assert "falls monotonically with beta" in out      # ... and the headline says so
    # the dimensional torque at the nominal 15 deg and at the nondimensional optimum, side by side
    m = c["minimum"]
    assert f"there T = {m['torque_Nm']:.4e} N*m" in out
    assert "nominal beta 15 deg" in out


def test_map_headline_names_the_nondimensional_optimum():
    out = " ".join(run("map", HINGE, "--beta", "5:45:41").stdout.split())
    assert "nondimensional optimum" in out and "minimises T/(n_b P r_b)" in out
    assert "falls monotonically with beta at every preload" in out


# ----------------------------------------------------------------------------- the eps >= 0.5 regime


def test_saturated_spin_is_in_the_headline():
    d = run_json("torque", "--set", "contact_angle_deg=40")
    assert d["epsilon"] > 0.5 and d["components_Nm"]["conformity"] == 0.0
    lines = run("torque", "--set", "contact_angle_deg=40").stdout.splitlines()
    note = [i for i, x in enumerate(lines) if "spin parameter eps" in x]
    hint = next(i for i, x in enumerate(lines) if x.startswith("--detail"))
    assert note and note[0] < hint
    assert "conformity term is exactly 0" in " ".join(lines)
    # and not where eps < 0.5 (Table 1: eps = 0.162)
    assert "spin parameter eps" not in run("torque", HINGE).stdout


def test_saturated_spin_range_in_the_sweep_headline():
    d = run_json("sweep-angle", HINGE, "--steps", "41")
    betas = np.asarray(d["contact_angle_deg"])
    sat = [b for b, f in zip(betas, d["curves"][0]["flags"]) if "saturated_spin" in f]
    out = " ".join(run("sweep-angle", HINGE, "--steps", "41").stdout.split())
    assert f"at {len(sat)} of {betas.size} points (beta {min(sat):.4g}-{max(sat):.4g} deg)" in out


# ----------------------------------------------------------------------------- margin


FLAT = """[joint]
name = "flat margin"
[drive]
available = {preload_Nm = 0.03, rate_Nm_per_deg = 0.0}
travel_deg = [0, 90]
torques = [{name = "latch detent", torque_Nm = 1.0e-3, kind = "fixed"}]
"""


def test_a_flat_margin_names_no_angle(tmp_path):
    p = tmp_path / "flat.toml"
    p.write_text(FLAT)
    d = run_json("margin", p)
    assert np.ptp(d["margin"]["margin"]) == pytest.approx(0.0, abs=1e-12)
    out = " ".join(run("margin", p, "--detail").stdout.split())
    assert "over the whole travel" in out and "smallest" not in out
    assert "Torques at" not in out and "deg (minimum over the travel)" not in out
    assert "at 0 deg" not in d["verdict"] and "over the whole travel" in d["verdict"]


def test_a_sloped_margin_names_its_smallest_angle():
    out = " ".join(run("margin", DEPLOY, "-n", "256", "--detail").stdout.split())
    assert "at 120 deg (minimum over the travel)" in out and "where the margin is smallest" in out


# ----------------------------------------------------------------------------- map default range


@pytest.mark.parametrize("preload", [50.0, 110.0, 300.0])
def test_map_default_preloads_centre_on_the_joints_own(preload):
    d = run_json("map", HINGE, "--beta", "5:45:5", "--set", f"axial_preload_N={preload:g}")
    f = np.asarray(d["axial_preload_N"], dtype=float)
    assert f[0] == pytest.approx(preload / 4) and f[-1] == pytest.approx(preload * 4)
    assert np.sqrt(f[0] * f[-1]) == pytest.approx(preload)        # geometric centre
    assert np.any(np.isclose(f, preload, rtol=1e-12))              # the joint's own preload is a grid point


# ----------------------------------------------------------------------------- sources after fit --write


def test_fit_write_keeps_the_defaults_defaults(tmp_path):
    j = tmp_path / "j.toml"
    j.write_text("# only the preload is mine\n[joint]\nname = \"mine\"\n[load]\naxial_preload_N = 110.0\n")
    out = tmp_path / "out.toml"
    run("fit", j, SYNTH, "--with", "thermal_preload", "--free", "sliding_mu", "--write", out)
    text = out.read_text()
    assert "youngs_modulus_Pa" not in text and "ball_radius_m" not in text
    d = run_json("torque", out)
    src = {row["key"]: row["source"] for row in d["inputs"]}
    assert src["axial_preload_N"] == "config"
    assert src["sliding_mu"] == "config"                 # fitted: a value of this joint now, written
    assert src["youngs_modulus_Pa"] == "default (Table 1)" and src["contact_angle_deg"] == "default (Table 1)"
    before = run_json("torque", j)
    assert d["inputs"][0]["value"] == before["inputs"][0]["value"]
    assert "default (Table 1): 11" in run("torque", out).stdout


def test_written_joint_reloads_to_the_same_torque(tmp_path):
    from bearingtrade.io.config import load_joint, write_joint
    j = load_joint(None)
    out = write_joint(j, tmp_path / "t1.toml")
    again = load_joint(out)
    assert float(again.evaluate().torque_Nm) == pytest.approx(float(j.evaluate().torque_Nm), rel=1e-15)
    assert again.defaulted >= set(j.defaulted) - {"name"}


# ----------------------------------------------------------------------------- few points draw markers


def test_sweep_preload_with_few_points_draws_markers(monkeypatch, tmp_path):
    import matplotlib.axes
    markers = []
    original = matplotlib.axes.Axes.plot

    def plot(self, *a, **k):
        markers.append(k.get("marker"))
        return original(self, *a, **k)
    monkeypatch.setattr(matplotlib.axes.Axes, "plot", plot)
    run("sweep-preload", HINGE, "--values", "55,110,220,440,800", "--png", tmp_path / "a.png")
    assert markers.count("o") == 2                       # the total and the nondimensional curve
    markers.clear()
    run("sweep-preload", HINGE, "--steps", "40", "--png", tmp_path / "b.png")
    assert "o" not in markers
