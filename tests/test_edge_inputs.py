"""Issue 20: the edges that broke. Encodings and extreme fields, traces that are not what they seem,
the zero-friction limit, [drive] available, plug-in returns and names, closed pipes, and messages
that pointed the wrong way. Each class has a corpus of its own (same rule as tests/test_bad_inputs.py:
exit 2, the problem named, no traceback, no file created or changed) and the cases that must now
simply work."""
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.errors import DataError
from bearingtrade.io.table import read_table
from bearingtrade.io.traces import read_trace, unwrap_angle

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
RIG = str(ROOT / "examples" / "rig_trace.csv")
SYN = str(ROOT / "examples" / "hinge_synthetic.csv")
runner = CliRunner()
GOOD = "axial_preload_N,torque_Nm\n50,0.0012\n110,0.0038\n"
COMPARE = ["compare", HINGE, "{dir}/d.csv", "--png", "{dir}/o.png"]


def _snapshot(d: Path):
    return {p.relative_to(d): p.read_bytes() for p in d.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def _run_case(tmp_path, files, args, expect, code=2):
    for name, text in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
    before = _snapshot(tmp_path)
    r = runner.invoke(app, [a.replace("{dir}", str(tmp_path)) for a in args])
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr, r.exception)
    err = " ".join(r.stderr.split())
    for s in expect:
        assert s in err, f"{s!r} not in stderr: {err}"
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout and "internal error" not in err
    assert _snapshot(tmp_path) == before, "an output file was created or changed"
    return r


def _trace(angle, torque, extra=None, t=None):
    t = np.arange(angle.size) * 0.005 if t is None else t
    cols = {"time_s": t, "angle_deg": angle, "torque_Nm": torque, **(extra or {})}
    return ",".join(cols) + "\n" + "".join(",".join(f"{cols[c][i]:.9g}" for c in cols) + "\n" for i in range(t.size))


def _sine(amplitude=170.0, offset=60.0, cycles=1.5, n=1200, seed=0, noise=0.0):
    """A back-and-forth motion (3 reversals for 1.5 cycles) and its signed torque."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.005
    true = amplitude * np.sin(2 * np.pi * cycles * t / t[-1] + 0.1) + offset
    angle = true + noise * rng.standard_normal(n)
    torque = np.where(np.gradient(true) > 0, 1e-3, -1e-3) * (1 + 0.01 * rng.standard_normal(n))
    return t, angle, torque


# ----------------------------------------------------------------------------- 1. encodings and extreme fields

def _wide(text, codec, bom=b""):
    return bom + text.encode(codec)


@pytest.mark.parametrize("codec, bom, name", [
    ("utf-16-le", b"", "UTF-16 LE"), ("utf-16-be", b"", "UTF-16 BE"), ("utf-32-le", b"", "UTF-32 LE"),
    ("utf-32-be", b"", "UTF-32 BE"), ("utf-16-le", b"\xff\xfe", "UTF-16 LE"), ("utf-16-be", b"\xfe\xff", "UTF-16 BE"),
    ("utf-32-le", b"\xff\xfe\x00\x00", "UTF-32 LE"),
])
def test_wide_unicode_csv_is_read_and_named(tmp_path, codec, bom, name):
    # UTF-16/32 is certain from its byte-order mark or its NUL pattern: read it, and say so
    text = "# rig 3, caf\u00e9 \u00b0C\naxial_preload_N;torque_Nm\n50;0,0012\n110;0,0038\n"
    ref = read_table(_write(tmp_path / "u8.csv", text.encode()))
    got = read_table(_write(tmp_path / "w.csv", _wide(text, codec, bom)))
    assert got.header == ref.header and got.lines.tolist() == ref.lines.tolist() == [3, 4]
    for c in ref.numeric:
        np.testing.assert_array_equal(got.numeric[c], ref.numeric[c])
    assert any(name in n for n in got.notes) and "decimal comma" in " ".join(got.notes)
    assert not any("UTF" in n for n in ref.notes)


def test_wide_csv_on_the_cli_gives_the_utf8_answer(tmp_path):
    (tmp_path / "u8.csv").write_text(GOOD)
    (tmp_path / "u16.csv").write_bytes(GOOD.encode("utf-16-le"))
    a = runner.invoke(app, ["compare", HINGE, str(tmp_path / "u8.csv"), "--json"])
    b = runner.invoke(app, ["compare", HINGE, str(tmp_path / "u16.csv"), "--json"])
    assert a.exit_code == b.exit_code == 0, b.stderr
    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    assert ja["metrics"] == jb["metrics"] and "UTF-16 LE" in b.stderr


def _write(p: Path, data: bytes) -> Path:
    p.write_bytes(data)
    return p


LATIN = "axial_preload_N,torque_Nm\n50,0.0012\n110,0.0038\n# Pr\u00fcfstand caf\u00e9\n"
ENCODING_CASES = [
    ("latin1-comment", {"d.csv": LATIN.encode("latin-1")}, COMPARE,
     ["d.csv", "not UTF-8", "0xFC", "Windows-1252", "iconv -f WINDOWS-1252 -t UTF-8"]),
    ("cp1252-euro-header", {"d.csv": "axial_preload_N,torque_Nm \u20ac\n50,0.0012\n".encode("cp1252")}, COMPARE,
     ["d.csv", "0x80", "'\u20ac'", "iconv"]),
    ("latin1-toml", {"j.toml": "[joint]\nname = \"Gel\u00e9nk\"\n".encode("latin-1")}, ["torque", "{dir}/j.toml"],
     ["j.toml", "not UTF-8", "line 2", "Windows-1252"]),
    ("utf16-toml-refused-named", {"j.toml": "\ufeff[load]\naxial_preload_N = 110.0\n".encode("utf-16-le")},
     ["torque", "{dir}/j.toml"], ["j.toml", "UTF-16 LE", "byte-order mark", "iconv -f UTF-16-LE -t UTF-8"]),
    ("utf16-toml-no-bom", {"j.toml": "[load]\naxial_preload_N = 110.0\n".encode("utf-16-be")},
     ["torque", "{dir}/j.toml"], ["j.toml", "UTF-16 BE", "NUL bytes"]),
    ("utf32-plugin", {"p.py": "X = 1\n".encode("utf-32-le"), "j.toml": '[plugins]\nfiles = ["p.py"]\n'},
     ["torque", "{dir}/j.toml"], ["p.py", "UTF-32 LE"]),
    ("broken-bom", {"d.csv": b"\xfe\xff" + b"axial_preload_N,torque_Nm\n50,0.0012\n"}, COMPARE,
     ["d.csv", "UTF-16 BE byte-order mark", "is not UTF-16 BE text"]),
    ("xlsx-given-as-csv", {"d.csv": b"PK\x03\x04\x14\x00\x06\x00\x08\x00\x00\x00!\x00\xb5U0#\xf4"}, COMPARE,
     ["d.csv", "zip", "export the sheet as CSV"]),
    ("header-name-200000", {"d.csv": "axial_preload_N,torque_Nm" + "x" * 200_000 + "\n50,0.0012\n"}, COMPARE,
     ["d.csv", "column 2", "200009 characters", "at most 200"]),
    ("header-name-200000-quoted", {"d.csv": 'axial_preload_N,"torque_Nm' + "y" * 200_000 + '"\n50,0.0012\n'},
     COMPARE, ["d.csv", "column 2", "characters"]),
    ("cell-200000-in-table", {"d.csv": "axial_preload_N,torque_Nm\n50," + "9" * 200_000 + "x\n"}, COMPARE,
     ["d.csv", "line 2", "torque_Nm", "not a number", "(200001 characters)"]),
]


@pytest.mark.parametrize("case_id, files, args, expect", ENCODING_CASES, ids=[c[0] for c in ENCODING_CASES])
def test_encoding_and_field_corpus(tmp_path, case_id, files, args, expect):
    _run_case(tmp_path, files, args, expect)


@pytest.mark.parametrize("pad", [" " * 200_000, "\t" * 150_000])
def test_padded_header_cell_reads_and_the_csv_limit_is_restored(tmp_path, pad):
    # a 200 000-character header cell (padding) is no reason to fail: the name, stripped, is fine
    limit = csv.field_size_limit()
    sep = ";" if pad[0] == "\t" else ","
    p = _write(tmp_path / "d.csv", f"axial_preload_N{sep}torque_Nm{pad}\n50{sep}0.0012\n110{sep}0.0038\n".encode())
    t = read_table(p, delimiter=sep)
    assert t.header == ["axial_preload_N", "torque_Nm"] and t.numeric["torque_Nm"].tolist() == [0.0012, 0.0038]
    assert csv.field_size_limit() == limit
    q = _write(tmp_path / "q.csv", f'axial_preload_N,"torque_Nm{pad}"\n50,0.0012\n'.encode())  # the csv path
    assert read_table(q).header == ["axial_preload_N", "torque_Nm"] and csv.field_size_limit() == limit


def test_utf8_with_bom_and_plain_ascii_have_no_encoding_note(tmp_path):
    a = read_table(_write(tmp_path / "a.csv", b"\xef\xbb\xbf" + GOOD.encode()))
    b = read_table(_write(tmp_path / "b.csv", GOOD.encode()))
    assert a.notes == b.notes == [] and a.numeric["torque_Nm"].tolist() == b.numeric["torque_Nm"].tolist()


def test_nul_bytes_that_are_no_wide_encoding_are_not_guessed(tmp_path):
    # a UTF-8 file with one stray NUL is not UTF-16: no encoding is claimed for it
    from bearingtrade.files import wide_encoding
    assert wide_encoding(b"axial_preload_N,torque_Nm\n50,0.0012\x00\n") is None
    assert wide_encoding("a,b\n1,2\n".encode("utf-16-le"))[0] == "UTF-16 LE"
    assert wide_encoding(b"\xff\xfe" + "a\n".encode("utf-16-le"))[2] == "byte-order mark"


# ----------------------------------------------------------------------------- 2. traces

@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("wrap", ["pm180", "0-360"])
def test_wrapped_angle_is_unwrapped_with_a_note(tmp_path, seed, wrap):
    # 1.5 cycles of +/-170 deg about 60 deg: 3 reversals. Read modulo a turn it crosses the wrap 4 times,
    # which as motion would be 11 reversals; unwrapped it is the same trace as the continuous one
    t, angle, torque = _sine(seed=seed, noise=2e-3)
    wrapped = (angle + 180) % 360 - 180 if wrap == "pm180" else angle % 360
    (tmp_path / "c.csv").write_text(_trace(angle, torque, t=t))
    (tmp_path / "w.csv").write_text(_trace(wrapped, torque, t=t))
    c, w = read_trace(tmp_path / "c.csv"), read_trace(tmp_path / "w.csv")
    assert c.kinematics.reversals.size == 3
    assert w.kinematics.reversals.tolist() == c.kinematics.reversals.tolist()
    np.testing.assert_allclose(w.angle_deg - w.angle_deg[0], c.angle_deg - c.angle_deg[0], atol=1e-6)
    note = next(n for n in w.notes if "wraps" in n)
    assert ("+/-180" if wrap == "pm180" else "0/360") in note and "unwrapped" in note
    assert not any("wraps" in n for n in c.notes)


def test_wrapped_angle_on_the_cli_gives_three_reversals(tmp_path):
    t, angle, torque = _sine()
    (tmp_path / "w.csv").write_text(_trace((angle + 180) % 360 - 180, torque, t=t))
    r = runner.invoke(app, ["loop", HINGE, str(tmp_path / "w.csv"), "--json"])
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["reversals"] == 3 and doc["strokes_n"] == 4
    assert any("wraps at +/-180" in w for w in doc["warnings"])


def test_unwrap_leaves_a_continuous_angle_alone():
    x = np.array([0.0, 90.0, 179.0, 90.0, -89.0])  # large steps, but none above half a turn
    out, note = unwrap_angle(x, np.arange(2, 7))
    assert out is x and note == ""


def _dead(direction_only=False):
    t, angle, torque = _sine()
    if direction_only:
        return _trace(angle, np.where(torque > 0, torque, 0.0), t=t)
    spike = np.zeros_like(torque)
    spike[100] = 1e-3
    return _trace(angle, spike, t=t)


T0, A0, Q0 = _sine(n=400)
TRACE_CASES = [
    ("trace-one-spike", {"t.csv": _dead()}, ["loop", HINGE, "{dir}/t.csv", "--png", "{dir}/o.png"],
     ["t.csv", "exactly zero in every stroke", "1 of 1200 rows", "line 102"]),
    ("trace-one-spike-fit", {"t.csv": _dead()}, ["fit", HINGE, "{dir}/t.csv", "--with", "dahl"],
     ["t.csv", "exactly zero"]),
    ("trace-dead-one-direction", {"t.csv": _dead(True)}, ["loop", HINGE, "{dir}/t.csv"],
     ["t.csv", "every stroke with angle_deg decreasing"]),
    ("trace-sigma-negative", {"t.csv": _trace(A0, Q0, {"torque_sigma_Nm": np.full(400, -1e-5)}, T0)},
     ["loop", HINGE, "{dir}/t.csv"], ["t.csv", "line 2", "torque_sigma_Nm", "must be > 0"]),
    ("trace-sigma-zero-compare", {"t.csv": _trace(A0, Q0, {"torque_sigma_Nm": np.r_[np.full(399, 1e-5), 0.0]}, T0)},
     ["compare", HINGE, "{dir}/t.csv"], ["t.csv", "line 401", "torque_sigma_Nm", "not 0"]),
    ("trace-sigma-ozin-negative", {"t.csv": _trace(A0, Q0, {"torque_sigma_ozin": np.full(400, -0.01)}, T0)},
     ["fit", HINGE, "{dir}/t.csv", "--with", "dahl"], ["t.csv", "torque_sigma_ozin", "> 0"]),
    ("trace-sigma-1e-300", {"t.csv": _trace(A0, Q0, {"torque_sigma_Nm": np.full(400, 1e-300)}, T0)},
     ["loop", HINGE, "{dir}/t.csv"], ["t.csv", "torque_sigma_Nm", "check the unit"]),
    ("trace-two-sigmas", {"t.csv": _trace(A0, Q0, {"torque_sigma_Nm": np.full(400, 1e-5),
                                                   "torque_sigma_ozin": np.full(400, 1e-3)}, T0)},
     ["loop", HINGE, "{dir}/t.csv"], ["t.csv", "one uncertainty column"]),
    ("trace-breakaway-sigma", {"t.csv": _trace(A0, Q0, {"breakaway_sigma_deg": np.full(400, 0.1)}, T0)},
     ["loop", HINGE, "{dir}/t.csv"], ["t.csv", "breakaway_sigma_deg"]),
    ("trace-jump-not-a-wrap", {"t.csv": _trace(np.r_[np.linspace(0, 100, 200), np.linspace(350, 450, 200)],
                                               np.full(400, 1e-3), t=T0)},
     ["loop", HINGE, "{dir}/t.csv"], ["t.csv", "angle_deg jumps by +250", "line 201", "line 202"]),
    ("angle-history-jump", {"a.csv": "time_s,angle_deg\n0,0\n0.1,1\n0.2,300\n0.3,301\n0.4,0\n"},
     ["simulate", HINGE, "--angles", "{dir}/a.csv", "--csv", "{dir}/o.csv"], ["a.csv", "jumps", "line 3", "line 4"]),
]


@pytest.mark.parametrize("case_id, files, args, expect", TRACE_CASES, ids=[c[0] for c in TRACE_CASES])
def test_trace_corpus(tmp_path, case_id, files, args, expect):
    _run_case(tmp_path, files, args, expect)


def test_positive_trace_sigma_is_still_taken(tmp_path):
    (tmp_path / "t.csv").write_text(_trace(A0, Q0, {"torque_sigma_Nm": np.full(400, 2e-5)}, T0))
    r = runner.invoke(app, ["compare", HINGE, str(tmp_path / "t.csv"), "--json"])
    assert r.exit_code == 0, r.stderr
    assert "torque_sigma_Nm" in json.dumps(json.loads(r.stdout)["noise"])


# ----------------------------------------------------------------------------- 3. zero friction

ZERO = "[friction]\nsliding_mu = 0.0\n[material]\nhysteresis_loss_factor = 0.0\n"
ZERO_FULL = ZERO + '[drive]\ntravel_deg = [0, 90]\navailable = 0.1\n[uncertainty]\naxial_preload_N = "10%"\n'
ZERO_COMMANDS = [["torque"], ["sweep-preload"], ["sweep-angle"], ["optimize-beta"], ["map"], ["breakaway"],
                 ["margin"], ["uncertainty", "-n", "256"], ["sensitivity", "-n", "64"], ["simulate"],
                 ["compare", "{dir}/d.csv"], ["loop", RIG], ["fit", SYN, "--with", "seal_drag"], ["diagnose", SYN]]


@pytest.mark.parametrize("json_out", [False, True])
@pytest.mark.parametrize("cmd", ZERO_COMMANDS, ids=[c[0] for c in ZERO_COMMANDS])
def test_zero_friction_is_refused_before_anything_is_printed(tmp_path, cmd, json_out):
    # mu = 0 and alpha = 0: every torque of the paper's model is 0 (a TypeError after half a table and a
    # ZeroDivisionError before): refused at load, naming both keys, with nothing on stdout
    args = [cmd[0], "{dir}/j.toml"] + cmd[1:] + (["--json"] if json_out else [])
    r = _run_case(tmp_path, {"j.toml": ZERO_FULL, "d.csv": GOOD}, args,
                  ["j.toml", "sliding_mu = 0", "hysteresis_loss_factor = 0", "frictionless"])
    assert r.stdout == ""


@pytest.mark.parametrize("sets", [["sliding_mu=0", "hysteresis_loss_factor=0"],
                                  ["friction.sliding_mu=0.0", "material.hysteresis_loss_factor=0"]])
def test_zero_friction_by_set_is_refused(tmp_path, sets):
    args = ["torque"] + [a for s in sets for a in ("--set", s)]
    r = _run_case(tmp_path, {}, args, ["frictionless"])
    assert r.stdout == ""


@pytest.mark.parametrize("toml, command", [("[friction]\nsliding_mu = 0.0\n", "optimize-beta"),
                                           ("[material]\nhysteresis_loss_factor = 0.0\n", "optimize-beta"),
                                           ("[friction]\nsliding_mu = 0.0\n", "torque")])
def test_one_friction_term_at_zero_still_computes(tmp_path, toml, command):
    # the limit is only the frictionless joint: mu = 0 leaves hysteresis, alpha = 0 leaves spin and conformity
    (tmp_path / "j.toml").write_text(toml)
    r = runner.invoke(app, [command, str(tmp_path / "j.toml"), "--json"])
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    t = doc["torque_Nm"]
    assert t > 0 and np.isfinite(t)


# ----------------------------------------------------------------------------- 4. [drive] available

DRIVE = "[drive]\ntravel_deg = [0, 90]\n"
DRIVE_CASES = [
    ("available-negative", DRIVE + "available = -0.04\n", ["[drive] available = -0.04", "> 0 N*m"]),
    ("available-zero", DRIVE + "available = 0\n", ["[drive] available = 0", "> 0"]),
    ("available-minus-zero", DRIVE + "available = -0.0\n", ["[drive] available", "> 0"]),
    ("available-nan", DRIVE + "available = nan\n", ["[drive] available", "finite"]),
    ("available-table-negative", DRIVE + "available = {angles_deg = [0, 90], torque_Nm = [0.1, -0.02]}\n",
     ["[drive] available torque_Nm[1] = -0.02", "> 0"]),
    ("available-table-zero", DRIVE + "available = {angles_deg = [0, 45, 90], torque_Nm = [0, 0.1, 0.1]}\n",
     ["[drive] available torque_Nm[0] = 0"]),
]


@pytest.mark.parametrize("case_id, toml, expect", DRIVE_CASES, ids=[c[0] for c in DRIVE_CASES])
def test_drive_available_corpus(tmp_path, case_id, toml, expect):
    _run_case(tmp_path, {"j.toml": toml}, ["margin", "{dir}/j.toml", "--png", "{dir}/o.png"], ["j.toml"] + expect)
    # refused at load, so every command taking the joint refuses it too
    _run_case(tmp_path, {"j.toml": toml}, ["torque", "{dir}/j.toml"], ["[drive] available"])


def test_positive_available_torque_still_gives_a_margin(tmp_path):
    (tmp_path / "j.toml").write_text(DRIVE + "available = 0.04\n")
    r = runner.invoke(app, ["margin", str(tmp_path / "j.toml"), "--json"])
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)["margin"]
    assert doc["available_Nm"][0] == 0.04 and doc["available"]["torque_Nm"] == 0.04


# ----------------------------------------------------------------------------- 5. plug-ins

def plug(ret, name=None, section="p_drag", param="c_Nm", bounds="(-1, 1)"):
    decl = f", name={name!r}" if name else ""
    return {"p.py": "import numpy as np\nfrom bearingtrade import effect, Param\n"
                    f"@effect(kind='torque', physics='x', formula='T = c'{decl},\n"
                    f"        params={{{param!r}: Param(1e-4, 'N*m', {bounds}, 1e-4)}})\n"
                    f"def p_drag(ctx, **kw):\n    c_Nm = list(kw.values())[0]\n    return {ret}\n",
            "j.toml": f'[plugins]\nfiles = ["p.py"]\n[effects.{section}]\n'}


UNCERTAIN_NEGATIVE = {**plug("c_Nm - 0.01"), "j.toml": plug("c_Nm")["j.toml"] + '[uncertainty]\nsliding_mu = "10%"\n'}
SWEEP = ["sweep-preload", "{dir}/j.toml", "--values", "50,110", "--csv", "{dir}/o.csv"]
PLUGIN_CASES = [
    ("bool-scalar", plug("True"), ["torque", "{dir}/j.toml"], ["p_drag", "booleans"]),
    ("numpy-bool", plug("np.bool_(False)"), ["torque", "{dir}/j.toml"], ["p_drag", "booleans"]),
    ("bool-array", plug("np.ones_like(ctx.inputs['axial_preload_N'], dtype=bool)"), SWEEP, ["p_drag", "booleans"]),
    ("bool-list", plug("[True, False]"), SWEEP, ["p_drag", "booleans"]),
    ("none", plug("None"), ["torque", "{dir}/j.toml"], ["p_drag", "returned None", "return"]),
    ("date", plug("np.datetime64('2020-01-01')"), ["torque", "{dir}/j.toml"], ["p_drag", "dates"]),
    ("text-array", plug("np.array(['1e-4'])"), ["torque", "{dir}/j.toml"], ["p_drag", "text"]),
    ("negative-total-torque", plug("c_Nm - 0.01"), ["torque", "{dir}/j.toml"],
     ["total friction torque is negative", "'p_drag' adds -0.0099 N*m"]),
    ("negative-total-sweep", plug("c_Nm - 0.002"), SWEEP, ["negative at 1 of 2 points", "p_drag"]),
    ("negative-total-map", plug("c_Nm - 0.002"), ["map", "{dir}/j.toml", "--csv", "{dir}/o.csv"],
     ["total friction torque is negative", "p_drag"]),
    ("negative-total-breakaway", plug("c_Nm - 0.01"), ["breakaway", "{dir}/j.toml"], ["negative", "p_drag"]),
    ("negative-total-sensitivity", UNCERTAIN_NEGATIVE,
     ["sensitivity", "{dir}/j.toml", "-n", "64"], ["negative", "p_drag"]),
    ("negative-total-uncertainty", UNCERTAIN_NEGATIVE,
     ["uncertainty", "{dir}/j.toml", "-n", "256"], ["negative", "p_drag"]),
    ("name-with-dot", plug("c_Nm", name="p.drag", section='"p.drag"'), ["torque", "{dir}/j.toml"],
     ["p.py", "'p.drag'", "cannot be used", "'p_drag'"]),
    ("name-with-space", plug("c_Nm", name="p drag", section='"p drag"'), ["torque", "{dir}/j.toml"],
     ["p.py", "'p drag'", "letters, digits and underscores"]),
    ("name-leading-digit", plug("c_Nm", name="2drag", section='"2drag"'), ["torque", "{dir}/j.toml"],
     ["'2drag'", "'_2drag'"]),
    ("name-non-ascii", plug("c_Nm", name="dr\u00e4g", section='"dr\u00e4g"'), ["torque", "{dir}/j.toml"],
     ["ASCII identifier"]),
    ("param-with-dot", plug("c_Nm", param="c.Nm"), ["torque", "{dir}/j.toml"], ["parameter name 'c.Nm'", "'c_Nm'"]),
    ("handmade-effect-bad-name", {
        "p.py": "import dataclasses\nfrom bearingtrade import effect, Param\n"
                "@effect(kind='torque', physics='x', formula='T', params={'c_Nm': Param(0, 'N*m', (0, 1), 1e-4)})\n"
                "def p_drag(ctx, c_Nm):\n    return c_Nm\n"
                "bad = dataclasses.replace(p_drag, name='a.b')\n",
        "j.toml": '[plugins]\nfiles = ["p.py"]\n'}, ["torque", "{dir}/j.toml"], ["p.py", "'a.b'", "letters"]),
]


@pytest.mark.parametrize("case_id, files, args, expect", PLUGIN_CASES, ids=[c[0] for c in PLUGIN_CASES])
def test_plugin_return_and_name_corpus(tmp_path, case_id, files, args, expect):
    _run_case(tmp_path, files, args, expect)


def test_signed_plugin_that_keeps_the_total_positive_is_fine(tmp_path):
    # a ripple (signed) smaller than the friction: the rule is on the total, not on the effect's sign
    files = plug("-c_Nm * np.ones_like(ctx.inputs['axial_preload_N'])")
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    r = runner.invoke(app, ["sweep-preload", str(tmp_path / "j.toml"), "--values", "50,110", "--json"])
    assert r.exit_code == 0, r.stderr
    rows = json.loads(r.stdout)
    text = json.dumps(rows)
    assert "p_drag" in text


def test_valid_names_pass_and_the_rule_is_an_identifier():
    from bearingtrade.effects import valid_name
    assert all(valid_name(n) for n in ("seal_drag", "_x", "ripple2", "Dahl"))
    assert not any(valid_name(n) for n in ("a.b", "a b", "2a", "", "dr\u00e4g", "a-b", None, 3))


# ----------------------------------------------------------------------------- 6. closed pipes

PIPE_COMMANDS = [["torque"], ["sweep-preload"], ["sweep-angle"], ["optimize-beta"], ["map"], ["breakaway"],
                 ["uncertainty", HINGE, "-n", "256"], ["compare", HINGE, SYN], ["loop", HINGE, RIG], ["simulate"],
                 ["effects"]]


def _closed_pipe_run(args, env=None):
    """Run the CLI with stdout a pipe whose reading end is already closed: every write fails with EPIPE."""
    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run([sys.executable, "-m", "bearingtrade", *args], stdout=w, stderr=subprocess.PIPE,
                              timeout=600, env=env)
    finally:
        os.close(w)
    return proc


@pytest.mark.parametrize("json_out", [False, True])
@pytest.mark.parametrize("cmd", PIPE_COMMANDS, ids=[c[0] for c in PIPE_COMMANDS])
def test_closed_pipe_exits_141_quietly_in_table_and_json_mode(cmd, json_out):
    # rich's console ended a closed pipe with status 1, so every table command gave 1 where JSON gave 141
    cmd = cmd + (["--json"] if json_out else [])
    proc = _closed_pipe_run(cmd)
    assert proc.returncode == 141, (proc.returncode, proc.stderr.decode()[-500:])
    assert b"Traceback" not in proc.stderr and b"internal error" not in proc.stderr
    assert b"BrokenPipe" not in proc.stderr and b"Exception ignored" not in proc.stderr


def test_head_dash_1_on_a_table_gives_141():
    # as a user types it: bearingtrade sweep-preload | head -1 (the reader leaves after one line); --detail
    # prints the 4000-row table (~700 kB, far beyond a pipe's buffer), so the writer meets the closed pipe
    proc = subprocess.run(f"{sys.executable} -m bearingtrade sweep-preload --steps 4000 --detail | head -1; "
                          f"echo \"status=${{PIPESTATUS[0]}}\"", shell=True, executable="/bin/bash",
                          capture_output=True, timeout=600)
    assert b"status=141" in proc.stdout, proc.stdout[-300:] + proc.stderr[-300:]


# ----------------------------------------------------------------------------- 7. messages

def test_latin1_file_name_gives_strict_json_as_the_table_shows_it(tmp_path):
    name = os.fsdecode(b"d\xe9.csv")  # a Latin-1 name; under LANG=C Python sees '\udce9'
    target = os.path.join(os.fsencode(str(tmp_path)), b"d\xe9.csv")
    with open(target, "wb") as fh:
        fh.write(GOOD.encode())
    env = dict(os.environ, LANG="C", LC_ALL="C", COLUMNS="200")
    path = os.fsencode(str(tmp_path)) + b"/d\xe9.csv"
    js = subprocess.run([sys.executable, "-m", "bearingtrade", "compare", HINGE, path, "--json"], env=env,
                        capture_output=True, timeout=600)
    assert js.returncode == 0, js.stderr
    text = js.stdout.decode("utf-8")  # strict: a lone surrogate would not even be valid UTF-8
    assert "\\ud" not in text.lower() and "\\udce9" not in text
    doc = json.loads(text)
    json.dumps(doc, ensure_ascii=False).encode("utf-8")  # no lone surrogate anywhere in the parsed strings
    assert doc["data"].endswith("d\\xe9.csv")
    table = subprocess.run([sys.executable, "-m", "bearingtrade", "compare", HINGE, path], env=env,
                           capture_output=True, timeout=600)
    assert table.returncode == 0 and b"d\\xe9.csv" in table.stdout
    assert name not in table.stdout.decode("utf-8", "replace")


def test_json_text_escapes_every_lone_surrogate():
    from bearingtrade.reporting.reports import jsonable
    out = jsonable({"p\udce9": ["x\udce9y", "\ud800", "ok \u00e9"]})
    assert out == {"p\\xe9": ["x\\xe9y", "\\ud800", "ok \u00e9"]}
    json.dumps(out).encode("ascii")


def test_lost_preload_without_effects_blames_the_preload(tmp_path):
    (tmp_path / "j.toml").write_text("[load]\naxial_preload_N = 1e-9\n")
    r = runner.invoke(app, ["torque", str(tmp_path / "j.toml")])
    assert r.exit_code == 0, r.stderr
    err = " ".join(r.stderr.split())
    assert "whole preload" in err and "an input effect (e.g." not in err and "takes it away" not in err
    (tmp_path / "u.toml").write_text("[load]\naxial_preload_N = 1e-9\n[uncertainty]\nsliding_mu = '10%'\n")
    r = runner.invoke(app, ["uncertainty", str(tmp_path / "u.toml"), "-n", "256"])
    err = " ".join(r.stderr.split())
    assert r.exit_code == 0 and "256 of 256 draws" in err and "the preload itself" in err


def test_lost_preload_with_thermal_preload_names_it(tmp_path):
    (tmp_path / "j.toml").write_text("[effects.thermal_preload]\nslope_N_per_K = 20.0\n[conditions]\n"
                                     "temperature_C = -40.0\n[uncertainty]\nsliding_mu = '10%'\n")
    r = runner.invoke(app, ["uncertainty", str(tmp_path / "j.toml"), "-n", "256"])
    err = " ".join(r.stderr.split())
    assert r.exit_code == 0, r.stderr
    assert "input effect 'thermal_preload' takes it away" in err


MESSAGE_CASES = [
    ("plugin-empty-name", {"j.toml": '[plugins]\nfiles = [""]\n'}, ["torque", "{dir}/j.toml"],
     ["[plugins] files", "item 1 of 1", "empty file name"]),
    ("plugin-blank-name", {"j.toml": '[plugins]\nfiles = ["ok.py", "  "]\n', "ok.py": "X = 1\n"},
     ["torque", "{dir}/j.toml"], ["item 2 of 2", "empty file name"]),
    ("map-too-big-beta", {}, ["map", HINGE, "--beta", "1:89:200000", "--png", "{dir}/o.png"],
     ["--beta", "N = 200000", "cap"]),
    ("map-too-big-preload", {}, ["map", HINGE, "--preload", "1:100:100001"], ["--preload", "N = 100001"]),
    ("map-one-point", {}, ["map", HINGE, "--beta", "5:45:1"], ["--beta", "N = 1", "at least 2"]),
    ("map-reversed", {}, ["map", HINGE, "--preload", "440:20:5"], ["--preload", "FROM 440 must be below", "TO 20"]),
]


@pytest.mark.parametrize("case_id, files, args, expect", MESSAGE_CASES, ids=[c[0] for c in MESSAGE_CASES])
def test_message_corpus(tmp_path, case_id, files, args, expect):
    r = _run_case(tmp_path, files, args, expect)
    assert "--steps" not in r.stderr or args[0] != "map"


def test_sweep_steps_message_still_names_steps(tmp_path):
    _run_case(tmp_path, {}, ["sweep-angle", HINGE, "--steps", "200000"], ["--steps", "cap"])
