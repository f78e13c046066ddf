"""Golden test: the README's example commands give the same JSON as when the golden files were made.

The golden files in tests/golden/ were written by this module (``BEARINGTRADE_REGEN_GOLDEN=1 pytest
tests/test_golden.py``) before the package was regrouped by layer, so a refactor that changes any
number or key of a documented output fails here. Floats compare at a tolerance that fits what is
compared (TIGHT for closed forms, ITERATIVE for solver results; numbers inside text are parsed and
compared the same way, not as printed digits); paths of temporary files and the date of a fit are
normalised. Regenerate only for an intended change of behaviour, and say so in
the commit.
"""
import gzip
import json
import os
import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app

ROOT = Path(__file__).parents[1]
GOLDEN = Path(__file__).parent / "golden"
HINGE = "configs/hinge.toml"
SYNTH = "examples/hinge_synthetic.csv"
PAPER = "examples/paper_breakaway.csv"

#: Tolerances fit what is compared (see the README's "Tests" section). A number's class is that of the
#: command that printed it: a command whose numbers come from closed-form arithmetic (the paper's equations,
#: Hertz, stiffness, the tests' special functions) keeps them to round-off, TIGHT; a command whose numbers
#: pass through an iterative solver (least squares, an optimiser: fit, diagnose, optimize-beta, and
#: everything computed from a fitted joint) keeps them to the solver's convergence, ITERATIVE, since their
#: last digits follow the BLAS build, its thread count and the scipy version (1.3e-8 relative was seen
#: between two machines of one kind). p-values of an iterative result move by (d ln p / d ln statistic)
#: times the statistic's change, so they get P_ITERATIVE. No golden command samples at random (Monte Carlo
#: and Sobol' outputs are tested at their sampling error in their own tests).
TIGHT = {"rel": 1e-12, "abs": 1e-15}
ITERATIVE = {"rel": 1e-5, "abs": 1e-12}
P_ITERATIVE = {"rel": 1e-3, "abs": 1e-12}
#: p-values and their adjusted forms
P_KEYS = {"p_value", "p_adjusted", "p", "p_raw"}
#: An iterative result that is a small difference of larger numbers (a residual, a bias, a z) moves by
#: the solver's tolerance of the larger ones: an absolute floor in the quantity's own unit (by the key's
#: suffix), 1e-8 of a 10 mN*m torque, 1e-6 of 1 % or of one noise sd.
ABS_BY_SUFFIX = {"_Nm": 1e-10, "_pct": 1e-6}
NOISE_UNIT_KEYS = {"z", "statistic", "coefficient", "coefficient_noise_sd", "noise_scale", "rms_over_noise",
                   "explained_share"}
#: A fitted parameter is converged to a fraction of its own standard error (least squares stops at a
#: relative change of the cost of 1e-8, i.e. about 1e-4 standard errors on these data): 1 % of it.
SE_FRACTION = 0.01
#: commands with an iterative solver inside (the rest are closed-form)
ITERATIVE_COMMANDS = {"optimize_beta", "diagnose_paper", "diagnose_synthetic", "fit1", "diagnose_step1", "fit2",
                      "compare_step2", "diagnose_step2", "diagnose_step2_no_floor"}
#: subtrees of a closed-form command that a search finds (sweep-angle's golden-section minimum, 1e-7 deg)
ITERATIVE_KEYS = {"minimum", "optimum", "optima"}

#: (name, argv). {tmp} is a scratch folder shared by the steps in order (fit writes, the next step reads).
COMMANDS = [
    ("torque", ["torque", HINGE]),
    ("sweep_angle", ["sweep-angle", HINGE, "--preload-scale", "0.5,1,2"]),
    ("sweep_preload", ["sweep-preload", HINGE, "--values", "55,110,220,440"]),
    ("optimize_beta", ["optimize-beta", HINGE, "--preload-scale", "1,0.5,2"]),
    ("breakaway", ["breakaway", HINGE, "--measured-deg", "54.2"]),
    ("map", ["map", HINGE, "--beta", "5:45:161", "--preload", "20:440:85"]),
    ("effects", ["effects"]),
    ("compare_paper", ["compare", HINGE, PAPER]),
    ("diagnose_paper", ["diagnose", HINGE, PAPER]),
    ("compare_synthetic", ["compare", HINGE, SYNTH, "--sigma", "2%"]),
    ("diagnose_synthetic", ["diagnose", HINGE, SYNTH, "--sigma", "2%"]),
    ("fit1", ["fit", HINGE, SYNTH, "--with", "thermal_preload", "--sigma", "2%", "--write", "{tmp}/step1.toml"]),
    ("diagnose_step1", ["diagnose", "{tmp}/step1.toml", SYNTH, "--sigma", "2%"]),
    ("fit2", ["fit", "{tmp}/step1.toml", SYNTH, "--with", "seal_drag", "--sigma", "2%", "--write",
              "{tmp}/step2.toml"]),
    ("compare_step2", ["compare", "{tmp}/step2.toml", SYNTH, "--sigma", "2%"]),
    ("diagnose_step2", ["diagnose", "{tmp}/step2.toml", SYNTH, "--sigma", "2%"]),
    ("diagnose_step2_no_floor", ["diagnose", "{tmp}/step2.toml", SYNTH]),
]


def _normalise(obj, tmp: str):
    # not results: the day a fit ran ([fit] provenance), the version that ran and the joint file's hash
    # (a comment edit in configs/hinge.toml); without this the test would fail tomorrow or on a release
    if isinstance(obj, dict):
        return {k: (f"<{k}>" if k in ("date", "version", "sha256") and isinstance(v, str) else _normalise(v, tmp))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [_normalise(v, tmp) for v in obj]
    if isinstance(obj, str):
        return obj.replace(tmp, "<tmp>")
    return obj


#: a number as printed in text: sign, digits, optional fraction and exponent
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _close(a: float, b: float, tol: dict) -> bool:
    return abs(a - b) <= max(tol["rel"] * max(abs(a), abs(b)), tol["abs"])


def _last_digit(token: str) -> float:
    """One unit in the last printed digit of a number token ('1.234e-05' -> 1e-08, '12.5' -> 0.1)."""
    mant, _, exp = token.lower().lstrip("+-").partition("e")
    frac = mant.partition(".")[2]
    return 10.0 ** (int(exp or 0) - len(frac))


def _same_text(a: str, b: str, tol: dict, where: str) -> None:
    """Text compares word for word; its numbers compare as numbers at ``tol``, within one printed digit.

    A value printed to d digits may round either way when it moves by round-off or a solver's tolerance,
    so a decimal number may differ by one unit in its last printed digit; an integer (a count, a line
    number) must be equal.
    """
    if a == b:
        return
    ta, tb = NUMBER.findall(a), NUMBER.findall(b)
    assert NUMBER.sub("#", a) == NUMBER.sub("#", b) and len(ta) == len(tb), f"{where}: {a!r} != {b!r}"
    for x, y in zip(ta, tb):
        if x == y:
            continue
        integer = not any(c in x + y for c in ".eE")
        ok = (not integer and (_close(float(x), float(y), tol)
                               or abs(float(x) - float(y)) <= 1.0001 * max(_last_digit(x), _last_digit(y))))
        assert ok, f"{where}: {a!r} != {b!r} (at {x} vs {y})"


def _float_tol(tol: dict, key: str) -> dict:
    if tol["rel"] < ITERATIVE["rel"]:
        return tol
    if key in P_KEYS:
        return {**tol, **P_ITERATIVE}
    floor = next((v for suffix, v in ABS_BY_SUFFIX.items() if key.endswith(suffix)),
                 1e-6 if key in NOISE_UNIT_KEYS else 0.0)
    return {**tol, "abs": max(tol["abs"], floor)}


def _same(a, b, where="$", tol=TIGHT, key=""):
    if isinstance(a, dict) and isinstance(b, dict):
        assert set(a) == set(b), f"{where}: keys differ: {sorted(set(a) ^ set(b))}"
        se = b.get("stderr") if isinstance(b.get("stderr"), dict) else {}
        for k in a:
            t = ITERATIVE if k in ITERATIVE_KEYS and tol["rel"] < ITERATIVE["rel"] else tol
            if k == "params" and tol["rel"] >= ITERATIVE["rel"] and isinstance(a[k], dict):
                for p in a[k]:  # a fitted value: to a fraction of its standard error
                    s_p = se.get(p) if isinstance(se.get(p), (int, float)) else 0.0
                    _same(a[k][p], b[k].get(p), f"{where}.{k}.{p}", {**t, "abs": max(t["abs"], SE_FRACTION * s_p)},
                          p)
                assert set(a[k]) == set(b[k]), f"{where}.{k}: keys differ"
                continue
            _same(a[k], b[k], f"{where}.{k}", t, k)
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), f"{where}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]", tol, key)
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, (int, float)) and isinstance(b, (int, float)), f"{where}: {a!r} != {b!r}"
        t = _float_tol(tol, key)
        assert _close(float(a), float(b), t), f"{where}: {a!r} != {b!r} (rel {t['rel']:g}, abs {t['abs']:g})"
    elif isinstance(a, str) and isinstance(b, str):
        _same_text(a, b, tol, where)
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def tolerance(name: str) -> dict:
    """The tolerance class of a golden command's numbers."""
    return ITERATIVE if name in ITERATIVE_COMMANDS else TIGHT


def _run_all(tmp: Path) -> dict[str, object]:
    runner = CliRunner()
    out = {}
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for name, argv in COMMANDS:
            args = [a.replace("{tmp}", str(tmp)) for a in argv] + ["--json"]
            res = runner.invoke(app, args)
            assert res.exit_code == 0, (name, res.stderr)
            out[name] = _normalise(json.loads(res.stdout), str(tmp))
    finally:
        os.chdir(cwd)
    return out


def test_readme_outputs_match_golden(tmp_path):
    got = _run_all(tmp_path)
    if os.environ.get("BEARINGTRADE_REGEN_GOLDEN"):
        shutil.rmtree(GOLDEN, ignore_errors=True)
        GOLDEN.mkdir()
        for name, doc in got.items():
            text = json.dumps(doc, indent=0, sort_keys=True).encode()
            with open(GOLDEN / f"{name}.json.gz", "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as fh:
                fh.write(text)
    for name, _ in COMMANDS:
        with gzip.open(GOLDEN / f"{name}.json.gz", "rt", encoding="utf-8") as fh:
            want = json.load(fh)
        _same(got[name], want, name, tolerance(name))


def test_golden_holds_on_another_day(tmp_path, monkeypatch):
    # fit --write dates its [fit] record: run on another day, the documented outputs must still match
    import bearingtrade.fitting.workflow as workflow
    monkeypatch.setattr(workflow, "_today", lambda: "2031-02-28")
    runner = CliRunner()
    monkeypatch.chdir(ROOT)
    res = runner.invoke(app, ["fit", HINGE, SYNTH, "--with", "thermal_preload", "--sigma", "2%", "--write",
                              str(tmp_path / "step1.toml"), "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["provenance"]["date"] == "2031-02-28"
    with gzip.open(GOLDEN / "fit1.json.gz", "rt", encoding="utf-8") as fh:
        _same(_normalise(json.loads(res.stdout), str(tmp_path)), json.load(fh), "fit1", tolerance("fit1"))


def test_tolerances_fit_what_is_compared():
    # closed forms hold to round-off: a change at 1e-10 relative is a change of arithmetic and fails
    _same({"torque_Nm": 0.01 * (1 + 1e-14)}, {"torque_Nm": 0.01}, "t", TIGHT)
    with pytest.raises(AssertionError):
        _same({"torque_Nm": 0.01 * (1 + 1e-10)}, {"torque_Nm": 0.01}, "t", TIGHT)
    # a solver result holds to its convergence: 1.3e-8 (seen between two machines) passes, 1e-4 fails
    _same({"rmse_Nm": 0.0016906120364353586}, {"rmse_Nm": 0.0016906120591567116}, "d", ITERATIVE)
    with pytest.raises(AssertionError):
        _same({"rmse_Nm": 0.00169 * (1 + 1e-4)}, {"rmse_Nm": 0.00169}, "d", ITERATIVE)
    # a fitted value to 1 % of its standard error, not less
    cand = {"params": {"mu": 0.1003}, "stderr": {"mu": 0.05}}
    _same(cand, {"params": {"mu": 0.1}, "stderr": {"mu": 0.05}}, "c", ITERATIVE)
    with pytest.raises(AssertionError):
        _same({"params": {"mu": 0.11}, "stderr": {"mu": 0.05}}, {"params": {"mu": 0.1}, "stderr": {"mu": 0.05}},
              "c", ITERATIVE)
    # sweep minima are searched, also inside a closed-form command
    _same({"minimum": {"contact_angle_deg": 17.35231235101856}},
          {"minimum": {"contact_angle_deg": 17.352312287576417}}, "s", TIGHT)
    # text: numbers as numbers, within one printed digit; words and integers exactly
    _same_text("chi^2 = 6525 on 35 dof, p = 0.031", "chi^2 = 6525 on 35 dof, p = 0.032", ITERATIVE, "x")
    _same_text("rmse 1.6906e-03 N*m", "rmse 1.6907e-03 N*m", TIGHT, "x")
    for a, b in (("p = 0.031", "p = 0.035"), ("line 12", "line 13"), ("within noise", "outside noise"),
                 ("rmse 1.6906e-03 N*m", "rmse 1.6906e-03 oz-in")):
        with pytest.raises(AssertionError):
            _same_text(a, b, ITERATIVE, "x")
