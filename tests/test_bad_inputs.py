"""Table-driven corpus of bad inputs: every one must give a clean message and exit code,
name the offending file/key/row/column, print no traceback, and create or change no output file."""
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
runner = CliRunner()

GOOD_CSV = "axial_preload_N,torque_Nm\n50,0.0012\n110,0.0038\n"


# (id, files {name: text or bytes}, command args using {dir}, exit code, substrings expected in stderr)
TOML_CASES = [
    ("syntax", {"j.toml": "[load\naxial_preload_N = 1\n"}, 2, ["j.toml", "line 1"]),
    ("string-for-number", {"j.toml": '[friction]\nsliding_mu = "high"\n'}, 2, ["sliding_mu", "number"]),
    ("bool-for-number", {"j.toml": "[bearing]\nbearings = true\n"}, 2, ["bearings", "number"]),
    ("unknown-key", {"j.toml": "[friction]\nsliding_muu = 0.3\n"}, 2, ["sliding_muu", "sliding_mu"]),
    ("unknown-section", {"j.toml": "[frictoin]\nsliding_mu = 0.3\n"}, 2, ["frictoin", "friction"]),
    ("key-in-wrong-section", {"j.toml": "[load]\nsliding_mu = 0.3\n"}, 2, ["sliding_mu", "[friction]"]),
    ("groove-le-ball", {"j.toml": "[bearing]\ngroove_radius_m = 7.0e-4\n"}, 2, ["groove_radius_m", "conformity"]),
    ("angle-zero", {"j.toml": "[bearing]\ncontact_angle_deg = 0.0\n"}, 2, ["contact_angle_deg", "(0, 90)"]),
    ("angle-95", {"j.toml": "[bearing]\ncontact_angle_deg = 95.0\n"}, 2, ["contact_angle_deg", "95"]),
    ("negative-radius", {"j.toml": "[bearing]\nball_radius_m = -1e-3\n"}, 2, ["ball_radius_m", "> 0"]),
    ("zero-modulus", {"j.toml": "[material]\nyoungs_modulus_Pa = 0\n"}, 2, ["youngs_modulus_Pa", "> 0"]),
    ("negative-preload", {"j.toml": "[load]\naxial_preload_N = -5.0\n"}, 2, ["axial_preload_N", "> 0"]),
    ("zero-mass", {"j.toml": "[joint]\nmoving_mass_kg = 0.0\n"}, 2, ["moving_mass_kg"]),
    ("zero-count", {"j.toml": "[bearing]\nbearings = 0\n"}, 2, ["bearings"]),
    ("poisson-high", {"j.toml": "[material]\npoisson_ratio = 0.5\n"}, 2, ["poisson_ratio", "(-1, 0.5)"]),
    ("poisson-low", {"j.toml": "[material]\npoisson_ratio = -1.2\n"}, 2, ["poisson_ratio"]),
    ("mu-negative", {"j.toml": "[friction]\nsliding_mu = -0.1\n"}, 2, ["sliding_mu", ">= 0"]),
    ("alpha-negative", {"j.toml": "[material]\nhysteresis_loss_factor = -1e-4\n"}, 2, ["hysteresis_loss_factor"]),
    ("non-integer-balls", {"j.toml": "[bearing]\nballs_per_bearing = 24.5\n"}, 2, ["balls_per_bearing", "whole number"]),
    ("nan", {"j.toml": "[load]\naxial_preload_N = nan\n"}, 2, ["axial_preload_N", "finite"]),
    ("inf", {"j.toml": "[bearing]\ninner_race_radius_m = inf\n"}, 2, ["inner_race_radius_m", "finite"]),
    ("unknown-effect", {"j.toml": "[effects.seel_drag]\ntorque_Nm = 1e-4\n"}, 2, ["seel_drag", "seal_drag"]),
    ("unknown-effect-param", {"j.toml": "[effects.seal_drag]\ntorque = 1e-4\n"}, 2, ["torque", "torque_Nm"]),
    ("effect-param-out-of-bounds", {"j.toml": "[effects.seal_drag]\ntorque_Nm = -1e-4\n"}, 2, ["torque_Nm", "bounds"]),
    ("bad-model-option", {"j.toml": '[model]\nkinematics = "bogus"\n'}, 2, ["kinematics", "cage"]),
    ("bad-uncertainty", {"j.toml": '[uncertainty]\nsliding_mu = "ten%"\n'}, 2, ["sliding_mu", "percentage"]),
    ("not-utf8", {"j.toml": b"\xff\xfe[load]\n"}, 2, ["j.toml", "UTF-8"]),
    ("section-not-table", {"j.toml": "load = 3\n"}, 2, ["[load]", "section"]),
]
TOML_CASES = [(i, f, ["sweep-preload", "{dir}/j.toml", "--values", "110", "--png", "{dir}/out.png",
                      "--csv", "{dir}/out.csv"], c, m) for i, f, c, m in TOML_CASES]
TOML_CASES += [
    ("missing-file", {}, ["sweep-preload", "{dir}/nope.toml", "--png", "{dir}/out.png"], 2, ["nope.toml", "not found"]),
    ("directory", {"sub/x.txt": "x"}, ["sweep-preload", "{dir}/sub", "--png", "{dir}/out.png"], 2, ["sub", "directory"]),
]

CSV_CASES = [
    ("empty", "", ["empty"]),
    ("header-only", "axial_preload_N,torque_Nm\n", ["header only"]),
    ("no-measured-column", "axial_preload_N,speed_deg_s\n50,1\n", ["no measured column", "torque_Nm"]),
    ("measured-disagree", "torque_Nm,torque_ozin\n0.0038,0.5417\n0.0038,0.9\n", ["line 3", "disagree"]),
    ("non-numeric", "axial_preload_N,torque_Nm\n50,0.0012\n110,abc\n", ["line 3", "torque_Nm", "abc"]),
    ("blank-cell", "axial_preload_N,torque_Nm\n50,\n110,0.0038\n", ["line 2", "torque_Nm", "blank"]),
    ("nan-cell", "axial_preload_N,torque_Nm\nnan,0.0012\n", ["line 2", "axial_preload_N", "finite"]),
    ("duplicate-columns", "torque_Nm,axial_preload_N,torque_Nm\n1,2,3\n", ["duplicate", "torque_Nm"]),
    ("negative-torque", "axial_preload_N,torque_Nm\n50,-0.001\n", ["line 2", "torque_Nm", "negative"]),
    ("negative-preload", "axial_preload_N,torque_Nm\n-50,0.001\n", ["line 2", "axial_preload_N", "> 0"]),
    ("breakaway-out-of-range", "breakaway_deg\n54.2\n95\n", ["line 3", "breakaway_deg", "(0, 90]"]),
    ("ragged-row", "axial_preload_N,torque_Nm\n50,0.001,7\n", ["line 2", "3 cells"]),
    ("negative-sigma", "torque_Nm,torque_sigma_Nm\n0.001,-1e-5\n", ["line 2", "torque_sigma_Nm"]),
    ("bad-override", "contact_angle_deg,torque_Nm\n120,0.001\n", ["line 2", "contact_angle_deg"]),
]
CSV_CASES = [(i, {"d.csv": t}, ["compare", HINGE, "{dir}/d.csv", "--png", "{dir}/out.png"], 2, m + ["d.csv"])
             for i, t, m in CSV_CASES]
CSV_CASES += [("missing-csv", {}, ["compare", HINGE, "{dir}/none.csv", "--png", "{dir}/out.png"], 2, ["none.csv"])]


def plug(body, effect_name="p_drag"):
    return {"p.py": "import numpy as np\nfrom bearingtrade import effect, Param\n" + body,
            "j.toml": f'[plugins]\nfiles = ["p.py"]\n[effects.{effect_name}]\n'}


GOOD_DECL = ("@effect(kind='torque', physics='x', formula='T = c', nonnegative=True,\n"
             "        params={{'c_Nm': Param(1e-4, 'N*m', (-1, 1), 1e-4)}})\n"
             "def p_drag(ctx, c_Nm):\n    return {ret}\n")
PLUGIN_CASES = [
    ("plugin-missing", {"j.toml": '[plugins]\nfiles = ["gone.py"]\n'}, ["gone.py", "not found"]),
    ("plugin-syntax", plug("def broken(:\n"), ["p.py", "syntax"]),
    ("plugin-import", plug("import not_a_module_xyz\n"), ["p.py", "not_a_module_xyz"]),
    ("plugin-no-params", plug("@effect(kind='torque', physics='x', formula='x', params={})\n"
                              "def p_drag(ctx):\n    return 0.0\n"), ["p_drag", "no parameters"]),
    ("plugin-bad-kind", plug("@effect(kind='sideways', physics='x', formula='x', params={'a': Param(0, '-')})\n"
                             "def p_drag(ctx, a):\n    return 0.0\n"), ["p_drag", "kind"]),
    ("plugin-param-not-accepted", plug("@effect(kind='torque', physics='x', formula='x', params={'a': Param(0, '-')})\n"
                                       "def p_drag(ctx):\n    return 0.0\n"), ["p_drag", "does not accept"]),
    ("plugin-clash", plug("@effect(kind='torque', physics='x', formula='x', params={'a': Param(0, '-')})\n"
                          "def seal_drag(ctx, a):\n    return 0.0\n", "seal_drag"), ["seal_drag", "clashes"]),
    ("plugin-no-effects", plug("X = 1\n"), ["p.py", "declares no effects"]),
    ("plugin-raises", plug("raise RuntimeError('boom')\n"), ["p.py", "boom"]),
    ("plugin-wrong-shape", plug(GOOD_DECL.format(ret="np.ones(7) * c_Nm")), ["p_drag", "shape"]),
    ("plugin-nan", plug(GOOD_DECL.format(ret="np.nan * c_Nm")), ["p_drag", "NaN"]),
    ("plugin-negative-drag", plug(GOOD_DECL.format(ret="-abs(c_Nm)")), ["p_drag", "negative"]),
    ("plugin-not-numbers", plug(GOOD_DECL.format(ret="'abc'")), ["p_drag", "not numbers"]),
]
PLUGIN_CASES = [(i, f, ["sweep-preload", "{dir}/j.toml", "--values", "50,110", "--png", "{dir}/out.png"], 2, m)
                for i, f, m in PLUGIN_CASES]

OPTION_CASES = [
    ("reversed-range", ["sweep-angle", HINGE, "--from", "40", "--to", "10", "--png", "{dir}/out.png"], ["reversed"]),
    ("empty-range", ["sweep-preload", HINGE, "--from", "50", "--to", "50", "--csv", "{dir}/out.csv"], ["--from"]),
    ("steps-1", ["sweep-angle", HINGE, "--steps", "1", "--png", "{dir}/out.png"], ["--steps", "at least 2"]),
    ("steps-0", ["sweep-preload", HINGE, "--steps", "0", "--png", "{dir}/out.png"], ["--steps"]),
    ("steps-absurd", ["sweep-angle", HINGE, "--steps", "100000000", "--png", "{dir}/out.png"], ["cap"]),
    ("map-bad-range", ["map", HINGE, "--beta", "5-45", "--png", "{dir}/out.png"], ["FROM:TO:N"]),
    ("map-too-big", ["map", HINGE, "--beta", "1:89:90000", "--preload", "1:100:90000", "--png", "{dir}/out.png"],
     ["cap"]),
    ("bad-scale-list", ["sweep-angle", HINGE, "--preload-scale", "a,b", "--png", "{dir}/out.png"], ["--preload-scale"]),
    ("negative-scale", ["optimize-beta", HINGE, "--preload-scale", "-1"], ["--preload-scale"]),
    ("unknown-with", ["fit", HINGE, "{dir}/d.csv", "--with", "seal_dragg", "--png", "{dir}/out.png"], ["seal_drag"]),
    ("unknown-free", ["fit", HINGE, "{dir}/d.csv", "--free", "ball_count", "--png", "{dir}/out.png"], ["ball_count"]),
    ("fit-nothing", ["fit", HINGE, "{dir}/d.csv", "--png", "{dir}/out.png"], ["--with"]),
    ("bad-error-model", ["compare", HINGE, "{dir}/d.csv", "--error-model", "loud", "--png", "{dir}/out.png"],
     ["--error-model"]),
    ("write-onto-input", ["optimize-beta", "{dir}/in.toml", "--write", "{dir}/in.toml"], ["in.toml", "--force"]),
    ("fit-write-onto-input", ["fit", "{dir}/in.toml", "{dir}/d.csv", "--with", "seal_drag", "--write", "{dir}/in.toml"],
     ["--force"]),
    ("output-folder-missing", ["sweep-preload", HINGE, "--png", "{dir}/no/such/out.png"], ["does not exist"]),
    ("measured-deg-bad", ["breakaway", HINGE, "--measured-deg", "95"], ["(0, 90]"]),
    ("unknown-command", ["torqe"], ["torqe"]),
]
OPTION_CASES = [(i, {"d.csv": GOOD_CSV, "in.toml": "[load]\naxial_preload_N = 110.0\n"}, a, 2, m)
                for i, a, m in OPTION_CASES]

# Issue 10: inputs that cannot be right, outputs that would corrupt or mislead, scripts' options.
DEEP = "x = " + "[" * 5000 + "]" * 5000 + "\n"
ISSUE10_CASES = [
    ("modulus-in-gpa", {"j.toml": "[material]\nyoungs_modulus_Pa = 200\n"}, ["torque", "{dir}/j.toml"],
     ["youngs_modulus_Pa", "GPa"]),
    ("modulus-in-mpa-impossible-contact", {"j.toml": "[material]\nyoungs_modulus_Pa = 2e5\n"}, ["torque", "{dir}/j.toml"],
     ["impossible contact", "ball radius", "MPa"]),
    ("preload-1e308", {"j.toml": "[load]\naxial_preload_N = 1e308\n"}, ["torque", "{dir}/j.toml"],
     ["axial_preload_N", "1e+09"]),
    ("modulus-1e-300", {"j.toml": "[material]\nyoungs_modulus_Pa = 1e-300\n"}, ["torque", "{dir}/j.toml"],
     ["youngs_modulus_Pa", "1e+15"]),
    ("values-1e308", {}, ["sweep-preload", HINGE, "--values", "1e308", "--csv", "{dir}/o.csv"], ["--values", "1e+09"]),
    ("preload-scale-1e300", {}, ["sweep-angle", HINGE, "--preload-scale", "1e300", "--csv", "{dir}/o.csv"],
     ["--preload-scale", "1e+06"]),
    ("optimize-write-from-overflow", {"j.toml": "[load]\naxial_preload_N = 1e300\n"},
     ["optimize-beta", "{dir}/j.toml", "--write", "{dir}/out.toml"], ["axial_preload_N"]),
    ("csv-cell-1e308", {"d.csv": "axial_preload_N,torque_Nm\n1e308,0.001\n"}, ["compare", HINGE, "{dir}/d.csv"],
     ["line 2", "axial_preload_N", "1e+100"]),
    ("toml-400-digits", {"j.toml": "[load]\naxial_preload_N = " + "9" * 400 + "\n"}, ["torque", "{dir}/j.toml"],
     ["axial_preload_N"]),
    ("toml-400-digits-condition", {"j.toml": "[conditions]\ntemperature_C = " + "9" * 400 + "\n"},
     ["torque", "{dir}/j.toml"], ["temperature_C", "digits"]),
    ("toml-nested-5000", {"j.toml": DEEP}, ["torque", "{dir}/j.toml"], ["j.toml"]),
    ("csv-two-delimiters", {"d.csv": "axial_preload_N;torque_Nm,x\n1;2,3\n"}, ["compare", HINGE, "{dir}/d.csv"],
     ["--delimiter"]),
    ("csv-case-hint", {"d.csv": "axial_preload_N,Torque_Nm\n55,0.0013\n"}, ["compare", HINGE, "{dir}/d.csv"],
     ["Torque_Nm", "case"]),
    ("swapped-arguments", {"d.csv": GOOD_CSV}, ["compare", "{dir}/d.csv", HINGE], ["swapped"]),
    ("csv-as-joint", {"d.csv": GOOD_CSV}, ["torque", "{dir}/d.csv"], ["d.csv", "CSV"]),
    ("plot-suffix-pdf-ok-dat-refused", {}, ["sweep-preload", HINGE, "--png", "{dir}/out.dat"], [".png", ".svg", ".pdf"]),
    ("same-path-twice", {}, ["sweep-preload", HINGE, "--png", "{dir}/o.png", "--csv", "{dir}/o.png"],
     ["--png", "--csv", "same"]),
    ("plot-to-stdout", {}, ["sweep-preload", HINGE, "--png", "-"], ["-", "stdout"]),
    ("csv-stdout-with-json", {}, ["sweep-preload", HINGE, "--csv", "-", "--json"], ["--csv", "--json"]),
    ("png-onto-plugin", {"p.py": "from bearingtrade import effect, Param\n"
                                 "@effect(kind='torque', physics='x', formula='x', params={'c_Nm': Param(0, 'N*m')})\n"
                                 "def p_drag(ctx, c_Nm):\n    return c_Nm\n"},
     ["sweep-preload", HINGE, "--plugin", "{dir}/p.py", "--png", "{dir}/p.py"], ["p.py"]),
    ("write-onto-plugin-named-by-toml", {"p.py": "from bearingtrade import effect, Param\n"
                                                 "@effect(kind='torque', physics='x', formula='x', "
                                                 "params={'c_Nm': Param(0, 'N*m', (0, 1), 1e-4)})\n"
                                                 "def p_drag(ctx, c_Nm):\n    return c_Nm + 0 * ctx.inputs['axial_preload_N']\n",
                                         "j.toml": '[plugins]\nfiles = ["p.py"]\n', "d.csv": GOOD_CSV},
     ["fit", "{dir}/j.toml", "{dir}/d.csv", "--with", "p_drag", "--write", "{dir}/p.py", "--force"], ["p.py", "never"]),
    ("parent-is-a-file", {"notes.txt": "x"}, ["sweep-preload", HINGE, "--csv", "{dir}/notes.txt/o.csv"],
     ["notes.txt", "file"]),
    ("name-too-long", {}, ["sweep-preload", HINGE, "--csv", "{dir}/" + "n" * 260 + ".csv"], ["255"]),
    ("set-no-equals", {}, ["torque", "--set", "contact_angle_deg"], ["--set", "KEY=VALUE"]),
    ("set-unknown-key", {}, ["torque", "--set", "contact_angel_deg=20"], ["contact_angle_deg"]),
    ("set-out-of-range", {}, ["torque", "--set", "bearing.contact_angle_deg=95"], ["--set", "(0, 90)"]),
    ("set-wrong-section", {}, ["torque", "--set", "load.contact_angle_deg=20"], ["[bearing]"]),
    ("set-bad-effect-param", {}, ["torque", "--set", "effects.seal_drag.torque_Nm=-1"], ["torque_Nm", "bounds"]),
    ("set-bad-model-option", {}, ["torque", "--set", "hertz=squares"], ["hertz", "circular"]),
    ("plugin-raises-in-evaluation",
     plug("@effect(kind='torque', physics='x', formula='x', params={'c_Nm': Param(0, 'N*m', (0, 1), 1e-4)})\n"
          "def p_drag(ctx, c_Nm):\n    raise ZeroDivisionError('no')\n"),
     ["torque", "{dir}/j.toml"], ["p_drag", "p.py", "ZeroDivisionError", "while it was evaluated"]),
    ("plugin-system-exit", plug("import sys\nsys.exit(3)\n"), ["torque", "{dir}/j.toml"], ["p.py", "exit"]),
    ("plugin-named-like-component", plug("@effect(kind='torque', physics='x', formula='x', name='spin', "
                                         "params={'c_Nm': Param(0, 'N*m', (0, 1), 1e-4)})\n"
                                         "def p_drag(ctx, c_Nm):\n    return c_Nm\n", "spin"),
     ["torque", "{dir}/j.toml"], ["spin", "distinct names"]),
    ("plugin-named-like-input", plug("@effect(kind='torque', physics='x', formula='x', name='sliding_mu', "
                                     "params={'c_Nm': Param(0, 'N*m', (0, 1), 1e-4)})\n"
                                     "def p_drag(ctx, c_Nm):\n    return c_Nm\n", "sliding_mu"),
     ["torque", "{dir}/j.toml"], ["sliding_mu", "input"]),
    ("plugin-complex", plug(GOOD_DECL.format(ret="(1 + 1j) * c_Nm")), ["torque", "{dir}/j.toml"], ["p_drag", "complex"]),
    ("plugin-input-effect-negative-preload",
     plug("@effect(kind='input', physics='x', formula='x', changes=('axial_preload_N',),\n"
          "        params={'f': Param(0.0, '-', (-1, 1), 0.1)})\n"
          "def p_drag(ctx, f):\n    return {'axial_preload_N': ctx.inputs['axial_preload_N'] * 0 - 5}\n"),
     ["torque", "{dir}/j.toml"], ["p_drag", "axial_preload_N"]),
    ("plugin-input-effect-angle-120",
     plug("@effect(kind='input', physics='x', formula='x', changes=('contact_angle_deg',),\n"
          "        params={'f': Param(0.0, '-', (-1, 1), 0.1)})\n"
          "def p_drag(ctx, f):\n    return {'contact_angle_deg': ctx.inputs['contact_angle_deg'] * 0 + 120}\n"),
     ["torque", "{dir}/j.toml"], ["p_drag", "contact_angle_deg = 120"]),
]
ISSUE10_CASES = [(i, f, a, 2, m) for i, f, a, m in ISSUE10_CASES]

# Held-out probe of this round (a fault hunt over every command): values no rig or tolerance can have, options
# that another option would have silently overridden, and corrupt [fit] records.
DRIVE = "[drive]\ntravel_deg = [0, 90]\n"
FIT_SEAL = ('[effects.seal_drag]\ntorque_Nm = 1e-4\n[fit]\nparameters = ["seal_drag.torque_Nm"]\nvalues = [1e-4]\n'
            'covariance = [[4e-10]]\n')
TRACE = "time_s,angle_deg,torque_Nm\n0,0,{t}\n0.1,1,{t}\n0.2,0,-{t}\n0.3,1,{t}\n"
HELDOUT_CASES = [
    ("lognormal-sigma-log-800", {"j.toml": '[uncertainty]\nhysteresis_loss_factor = {dist = "lognormal", sigma_log = 800}\n'},
     ["uncertainty", "{dir}/j.toml", "-n", "256", "--csv", "{dir}/o.csv"], ["sigma_log", "widest"]),
    ("lognormal-gsd-1e6", {"j.toml": '[uncertainty]\nsliding_mu = {dist = "lognormal", gsd = 1e6}\n'},
     ["uncertainty", "{dir}/j.toml", "-n", "256"], ["gsd", "widest"]),
    ("declared-sigma-1e300", {"j.toml": "[measurement]\ntorque_sigma_Nm = 1e300\n", "d.csv": GOOD_CSV},
     ["compare", "{dir}/j.toml", "{dir}/d.csv", "--csv", "{dir}/o.csv"], ["torque_sigma_Nm", "1e-12"]),
    ("declared-sigma-zero", {"j.toml": "[measurement]\ntorque_sigma_pct = 0\n", "d.csv": GOOD_CSV},
     ["compare", "{dir}/j.toml", "{dir}/d.csv"], ["torque_sigma_pct", "leave the key out"]),
    ("option-sigma-1e300", {"d.csv": GOOD_CSV}, ["fit", HINGE, "{dir}/d.csv", "--with", "seal_drag", "--sigma", "1e300Nm"],
     ["--sigma", "1e-12"]),
    ("option-sigma-two-relative", {"d.csv": GOOD_CSV}, ["compare", HINGE, "{dir}/d.csv", "--sigma", "3%,2%"],
     ["two relative"]),
    ("seed-negative", {}, ["uncertainty", HINGE, "-n", "256", "--seed", "-1", "--csv", "{dir}/o.csv"], ["--seed"]),
    ("csv-torque-1e-300", {"d.csv": "axial_preload_N,torque_Nm\n50,1e-300\n110,2e-300\n"},
     ["diagnose", HINGE, "{dir}/d.csv", "--png", "{dir}/o.png"], ["line 2", "torque_Nm", "check the unit"]),
    ("csv-sigma-1e-300", {"d.csv": "axial_preload_N,torque_Nm,torque_sigma_Nm\n50,1e-3,1e-300\n110,3e-3,1e-300\n"},
     ["diagnose", HINGE, "{dir}/d.csv"], ["line 2", "torque_sigma_Nm"]),
    ("trace-torque-4e-298", {"t.csv": TRACE.format(t="4e-298")}, ["loop", HINGE, "{dir}/t.csv", "--png", "{dir}/o.png"],
     ["largest torque", "check the unit"]),
    ("trace-time-step-5e-303", {"t.csv": "time_s,angle_deg,torque_Nm\n0,0,1e-3\n5e-303,0.5,1e-3\n1e-302,1,-1e-3\n"},
     ["fit", HINGE, "{dir}/t.csv", "--with", "dahl"], ["time_s advances", "1e-09"]),
    ("margin-available-1e308", {"j.toml": DRIVE + "available = 1e308\n"}, ["margin", "{dir}/j.toml", "--png", "{dir}/o.png"],
     ["j.toml", "available", "1e+06"]),
    ("margin-inertia-1e200", {"j.toml": DRIVE + "available = 0.1\ninertia_kgm2 = 1e200\nangular_acceleration_rad_s2 = 1\n"},
     ["margin", "{dir}/j.toml"], ["j.toml", "inertia_kgm2", "1e+06"]),
    ("margin-factor-1e308", {"j.toml": DRIVE + "available = 0.1\n[drive.factors.analysis]\nvariable = 1e308\n"},
     ["margin", "{dir}/j.toml"], ["j.toml", "[drive.factors.analysis] variable", "100"]),
    ("margin-factor-source-typo", {"j.toml": DRIVE + "available = 0.1\n[drive.factors.analysys]\nvariable = 2\n"},
     ["margin", "{dir}/j.toml"], ["analysys", "analysis"]),
    ("margin-percentile-too-deep", {"j.toml": DRIVE + "available = 0.1\n[uncertainty]\nsliding_mu = \"10%\"\n"},
     ["margin", "{dir}/j.toml", "--percentile", "99.99999"], ["--percentile", "99.999", "--draws"]),
    ("values-with-from", {}, ["sweep-preload", HINGE, "--values", "110", "--from", "10", "--csv", "{dir}/o.csv"],
     ["--values", "--from", "one or the other"]),
    ("values-empty-item", {}, ["sweep-preload", HINGE, "--values", "50,,110"], ["empty item"]),
    ("simulate-angles-with-amplitude", {"a.csv": "time_s,angle_deg\n0,0\n0.1,1\n0.2,0\n0.3,1\n"},
     ["simulate", HINGE, "--angles", "{dir}/a.csv", "--amplitude", "5", "--csv", "{dir}/o.csv"], ["--angles", "--amplitude"]),
    ("simulate-amplitude-1e-300", {}, ["simulate", HINGE, "--amplitude", "1e-300"], ["--amplitude", "1e-07"]),
    ("fit-record-negative-stderr", {"j.toml": FIT_SEAL + "stderr = [-2e-5]\n"}, ["torque", "{dir}/j.toml"],
     ["[fit] stderr", "> 0"]),
    ("fit-record-zero-stderr", {"j.toml": FIT_SEAL + "stderr = [0.0]\n"}, ["torque", "{dir}/j.toml"], ["[fit] stderr"]),
    ("fit-record-negative-rows", {"j.toml": FIT_SEAL + "stderr = [2e-5]\nrows = -3\n"}, ["torque", "{dir}/j.toml"],
     ["[fit] rows"]),
    ("set-effect-param-names-set", {"j.toml": "[effects.seal_drag]\ntorque_Nm = 1e-4\n"},
     ["torque", "{dir}/j.toml", "--set", "effects.seal_drag.torque_Nm=-1"], ["--set [effects.seal_drag] torque_Nm"]),
]
HELDOUT_CASES += [
    ("drive-factors-a-number", {"j.toml": DRIVE + "available = 0.1\nfactors = 2.0\n"}, ["margin", "{dir}/j.toml"],
     ["[drive] factors", "table"]),
    ("drive-torques-a-number", {"j.toml": DRIVE + "available = 0.1\ntorques = 5\n"}, ["margin", "{dir}/j.toml"],
     ["[drive] torques", "list"]),
    ("drive-source-a-number", {"j.toml": DRIVE + "available = 0.1\navailable_source = 5\n"},
     ["margin", "{dir}/j.toml"], ["available_source"]),
    ("set-a-whole-section", {}, ["uncertainty", HINGE, "--set", 'uncertainty="x"'], ["--set uncertainty", "section"]),
    ("set-nested-drive-value-blamed-on-set", {"j.toml": DRIVE + "available = {preload_Nm = 0.1, rate_Nm_per_deg = 1e-4}\n"},
     ["margin", "{dir}/j.toml", "--set", "drive.available.rate_Nm_per_deg=abc"], ["--set [drive] available"]),
]
HELDOUT_CASES = [(i, f, a, 2, m) for i, f, a, m in HELDOUT_CASES]

ALL = TOML_CASES + CSV_CASES + PLUGIN_CASES + OPTION_CASES + ISSUE10_CASES + HELDOUT_CASES


def test_corpus_is_large_enough():
    assert len(ALL) >= 40


def _snapshot(d: Path):
    return {p.relative_to(d): p.read_bytes() for p in d.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


@pytest.mark.parametrize("case_id, files, args, code, expect", ALL, ids=[c[0] for c in ALL])
def test_bad_input(tmp_path, case_id, files, args, code, expect):
    for name, text in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
    before = _snapshot(tmp_path)
    argv = [a.replace("{dir}", str(tmp_path)) for a in args]
    r = runner.invoke(app, argv)
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr, r.exception)
    err = " ".join(r.stderr.split())
    for s in expect:
        assert s in err, f"{s!r} not in stderr: {err}"
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    assert _snapshot(tmp_path) == before, "an output file was created or changed"


def test_json_mode_prints_nothing_on_error(tmp_path):
    (tmp_path / "j.toml").write_text("[load]\naxial_preload_N = -1.0\n")
    r = runner.invoke(app, ["torque", str(tmp_path / "j.toml"), "--json"])
    assert r.exit_code == 2 and r.stdout == ""


def test_bom_and_crlf_csv_simply_work(tmp_path):
    p = tmp_path / "w.csv"
    p.write_bytes(b"\xef\xbb\xbfaxial_preload_N,torque_Nm\r\n55,0.0013\r\n110,0.0038\r\n")
    r = runner.invoke(app, ["compare", HINGE, str(p), "--json"])
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["metrics"]["n"] == 2


def test_internal_error_is_one_line_unless_debug(monkeypatch):
    import bearingtrade.reporting.reports as reports
    monkeypatch.setattr(reports, "torque_report", lambda j: 1 / 0)
    r = runner.invoke(app, ["torque"])
    assert r.exit_code == 1 and "bug" in r.stderr and "Traceback" not in r.stderr
    r = runner.invoke(app, ["--debug", "torque"])
    assert r.exit_code == 1 and "Traceback" in r.stderr


def test_force_allows_write_onto_input(tmp_path):
    p = tmp_path / "in.toml"
    p.write_text("[load]\naxial_preload_N = 110.0\n")
    r = runner.invoke(app, ["optimize-beta", str(p), "--write", str(p), "--force"])
    assert r.exit_code == 0, r.stderr
    assert "contact_angle_deg = 20.7" in p.read_text()


def test_unreadable_file_is_reported(tmp_path, monkeypatch):
    # root ignores file permissions, so simulate the OS refusing the read
    p = tmp_path / "locked.toml"
    p.write_text("[load]\naxial_preload_N = 110.0\n")
    real = Path.read_bytes

    def refuse(self):
        if self.name == "locked.toml":
            raise PermissionError(13, "Permission denied")
        return real(self)
    monkeypatch.setattr(Path, "read_bytes", refuse)
    r = runner.invoke(app, ["torque", str(p)])
    assert r.exit_code == 2 and "locked.toml" in r.stderr and "Permission denied" in r.stderr


def test_unidentifiable_fit_names_parameters_and_writes_nothing(tmp_path):
    rows = "\n".join(f"{f},2.0,{0.0038 * (f / 110) ** 1.55 + 3e-4:.6g}" for f in range(40, 240, 10))
    data = tmp_path / "d.csv"
    data.write_text("axial_preload_N,speed_deg_s,torque_Nm\n" + rows + "\n")
    out = tmp_path / "o.toml"
    r = runner.invoke(app, ["fit", HINGE, str(data), "--with", "seal_drag", "--with", "viscous_drag",
                            "--write", str(out)])
    assert r.exit_code == 2, r.stderr
    assert "cannot determine" in r.stderr and "seal_drag" in r.stderr and "viscous_drag" in r.stderr
    assert "nan" not in r.stdout.lower() and not out.exists()
