"""A proposed term written as an ordinary plug-in file (``diagnose --write-plugin FILE``).

The file is what an engineer would write by hand (compare ``examples/race_waviness.py``): a module
docstring that says what was found where, ``from bearingtrade import Param, effect``, one function
declared with :func:`bearingtrade.effect` -- kind, the columns it needs, physics, formula, and each
parameter's default (the fitted value), unit, bounds, scale and meaning -- and a ``FOUND_ON``
dictionary recording the data it was found on and the fit it came from. Its function body is the
text that diagnose fitted (:func:`bearingtrade.fitting.grammar.function_source`), so
``fit --plugin FILE --with NAME`` fits the same model and starts at the proposal's values.
An existing file is never replaced unless ``force``.
"""

from __future__ import annotations

import math
import pprint
from pathlib import Path
from typing import Any, Mapping

from ..errors import BearingtradeError
from ..fitting.grammar import function_source
from .outputs import write_text


def _num(v: float) -> str:
    if not math.isfinite(v):
        return "INF" if v > 0 else "-INF"
    return repr(float(v))


def _text(s: str, indent: int = 0) -> str:
    """A string literal; a long one as adjacent literals in parentheses, one line each (at most ~90 characters)."""
    import textwrap
    s = str(s)
    if len(s) <= 70:
        return repr(s)
    parts = textwrap.wrap(s, 80, drop_whitespace=False)
    pad = " " * (indent + 4)
    return "(" + ("\n" + pad).join(repr(part) for part in parts) + ")"


def found_on(proposal: Mapping[str, Any], report: Mapping[str, Any]) -> dict[str, Any]:
    """The record kept in the file: the data, the noise floor, the library answer and this term's fit."""
    import datetime
    return {
        "written_by": "bearingtrade diagnose --write-plugin", "date": datetime.date.today().isoformat(),
        "data": report.get("data"), "rows": report.get("n"), "joint": report.get("config"),
        "error_model": report.get("error_model"), "noise": report.get("noise", {}).get("text"),
        "library_answer": report["proposals"]["library_answer"],
        "verdict": report.get("verdict", {}).get("headline"),
        "rule": proposal["rule"], "fitted": dict(proposal["params"]),
        "stderr": dict(proposal["stderr"]), "refitted_with_it": proposal.get("refitted", {}),
        "rmse_Nm": proposal["rmse_Nm"], "rms_over_noise": proposal["rms_over_noise"],
        "lack_of_fit": proposal["fitness"]["text"],
        "delta_bic_vs_library": proposal["delta_bic_vs_library"],
        "delta_bic_vs_none": proposal["delta_bic_vs_none"],
        "held_out_rmse_Nm": proposal["held_out_rmse_Nm"],
        "library_held_out_rmse_Nm": proposal["library_held_out_rmse_Nm"],
    }


def plugin_source(proposal: Mapping[str, Any], report: Mapping[str, Any], path: str | Path) -> str:
    """The text of the plug-in file for one proposal of a diagnose report."""
    term = proposal["term"]
    name = term["name"]
    rec = found_on(proposal, report)
    fitted = ", ".join(f"{k} = {v:.4g}" + (f" +/- {proposal['stderr'][k]:.2g}"
                                           if proposal["stderr"].get(k) is not None else "")
                       for k, v in proposal["params"].items())
    ratio = proposal["rms_over_noise"]
    head = [
        f'"""A proposed effect: {proposal["title"]}.',
        "",
        f"Written by `bearingtrade diagnose --write-plugin` on {rec['date']} from {rec['data']} ({rec['rows']} rows,",
        f"joint {rec['joint']}), where no library effect reached the noise (best library answer:",
        f"{rec['library_answer']}). Found by the grammar rule {term['rule']!r}, fitted in the model:",
        f"    {fitted}",
        f"    RMSE {proposal['rmse_Nm']:.3g} N*m" + (f", {ratio:.2g} times the noise" if ratio is not None else "")
        + f"; delta BIC {proposal['delta_bic_vs_library']:+.1f} against the library answer;",
        f"    held-out RMSE {proposal['held_out_rmse_Nm']:.3g} N*m"
        + (f" (library answer {proposal['library_held_out_rmse_Nm']:.3g} N*m)"
           if proposal["library_held_out_rmse_Nm"] is not None else "") + ".",
        "",
        "A proposal is a form that fits these data, not a proven cause: check its physics, rename it,",
        "change its bounds, and test it on new data. Fit it with:",
        "",
        f"    bearingtrade fit JOINT.toml DATA.csv --plugin {Path(path).name} --with {name}",
        "",
        "The parameter defaults are the fitted values; FOUND_ON below records the fit in full.",
        '"""',
    ]
    needs = term["needs"]
    decorator = [f"@effect(", f"    kind={_text(term['kind'])},"]
    if needs:
        decorator.append(f"    needs=({', '.join(_text(c) for c in needs)},),")
    if term["changes"]:
        decorator.append(f"    changes=({', '.join(_text(c) for c in term['changes'])},),")
    if term["after_steady"]:
        decorator.append("    after_steady=True,  # reads ctx.steady_torque_Nm, the model's torque before it")
    decorator += [f"    physics={_text(term['physics'], 4)},", f"    formula={_text(term['formula'], 4)},"]
    if term["citation"]:
        decorator.append(f"    citation={_text(term['citation'], 4)},")
    decorator.append("    params={")
    for k, p in term["params"].items():
        lo, hi = p["bounds"]
        args = [_num(p["default"]), _text(p["unit"]), f"({_num(lo)}, {_num(hi)})", f"{p['scale']:.3g}",
                _text(p["doc"])]
        if not p["fit"]:
            args.append("fit=False")
        decorator.append(f"        {_text(k)}: Param({', '.join(args)}),")
    decorator += ["    },", ")"]
    body = function_source(term)
    uses_inf = "INF" in body or any("INF" in line for line in decorator)
    lines = head + ["import numpy as np", "", "from bearingtrade import Param, effect"]
    if uses_inf:
        lines.append("from bearingtrade.effects import INF")
    lines += ["", "#: The data this effect was proposed on and the fit it came from (diagnose --write-plugin).",
              "FOUND_ON = " + pprint.pformat(rec, width=100, sort_dicts=False).replace("\n", "\n" + " " * 11),
              "", ""]
    lines += decorator + body.rstrip("\n").split("\n")
    return "\n".join(lines) + "\n"


def write_plugin(proposal: Mapping[str, Any], report: Mapping[str, Any], path: str | Path,
                 force: bool = False) -> Path:
    """Write the plug-in file; an existing file is refused unless ``force``."""
    p = Path(path)
    check_plugin_path(p, force)
    text = plugin_source(proposal, report, p)
    compile(text, str(p), "exec")  # a file we cannot read back is never written
    return write_text(p, text)


def check_plugin_path(path: str | Path, force: bool = False) -> None:
    """Refuse a plug-in path that exists (without ``force``) or that is not a ``.py`` file."""
    p = Path(path)
    if str(p) == "-":
        raise BearingtradeError("--write-plugin needs a file name ending in .py, not '-'")
    if p.suffix != ".py":
        raise BearingtradeError(f"--write-plugin {p}: a plug-in is a Python file; give a name ending in .py")
    if p.exists() and not force:
        raise BearingtradeError(f"--write-plugin {p}: the file exists; give --force to replace it")
