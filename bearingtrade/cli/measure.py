"""The measurement commands: effects, compare, diagnose, fit.

Each parses its options, builds the problem (joint + data + noise floor), makes one library call
(:mod:`bearingtrade.fitting`) and renders the result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (DecimalOpt, DelimiterOpt, JsonOpt, PluginOpt, PngOpt, SetOpt, app, check, console, deliver,
                     guarded, load, said_written, say, sci, show, sig, warn)
from .render import Column

ErrorModelOpt = Annotated[str, typer.Option("--error-model", help="auto (sigma if the data or a declaration give "
                                            "it; else angle for breakaway data, relative for torques, stroke for "
                                            "a rig trace), sigma, relative (noise proportional to torque), angle, "
                                            "absolute or stroke (a trace: each stroke's measured torque noise).")]
SigmaOpt = Annotated[Optional[str], typer.Option("--sigma", help="Declared measurement uncertainty (1 sd): "
                                                 "2% (of reading), 1e-5Nm or 0.01ozin (absolute), 0.5deg (breakaway "
                                                 "angle), or a comma-separated mix of these, e.g. 2%,1e-5Nm (absolute "
                                                 "and relative add in quadrature). Overrides the TOML's "
                                                 "[measurement].",
                                                 show_default=False)]
RobustOpt = Annotated[bool, typer.Option("--robust", help="Find outlier rows with a robust fit first, then rank "
                                         "and test on the inliers.")]
DataArg = Annotated[Path, typer.Argument(help="Measurement CSV (torque_Nm, torque_ozin or breakaway_deg, plus "
                                         "input and condition columns; a header may carry its unit instead, e.g. "
                                         "'torque [mN*m]', preload_lbf: see docs/measurement-files.md).",
                                         show_default=False)]
ConfigReq = Annotated[Path, typer.Argument(help="Joint TOML file.", show_default=False)]
RowsCsvOpt = Annotated[Optional[Path], typer.Option("--csv", help="Write the per-row predictions and residuals "
                                                    "(error = predicted - measured) as CSV to this file ('-' for "
                                                    "stdout).", show_default=False)]


def _swapped_hint(config: Path, data: Path) -> None:
    """A CONFIG that looks like a CSV and a DATA that looks like a TOML: say so before anything else fails."""
    from ..errors import BearingtradeError
    if str(config).lower().endswith(".csv") and str(data).lower().endswith(".toml"):
        raise BearingtradeError(f"the arguments look swapped: {config} is a CSV and {data} a TOML; give the joint "
                                f"TOML first, then the data CSV")


def _problem(config, data, plugin, error_model, sigma=None, sets=None, delimiter=None, decimal=None):
    from ..fitting.noise import declared_from_text
    from ..fitting.problem import ERROR_MODELS, Problem
    from ..io.measurements import read_measurements
    if error_model not in ERROR_MODELS:
        raise typer.BadParameter(f"{error_model!r}: choose one of {', '.join(ERROR_MODELS)}", param_hint="--error-model")
    _swapped_hint(config, data)
    declared = declared_from_text(sigma) if sigma is not None else None
    joint = load(config, plugin, sets)
    d = read_measurements(data, joint, delimiter=delimiter, decimal=decimal)
    for n in d.notes:
        warn(f"{data}: {n}")
    prob = Problem(joint, d, error_model, declared)
    for n in prob.notes:
        warn(f"{data}: {n}")
    return prob


def _write_rows(path, rows: dict, report: dict) -> None:
    from ..io.outputs import write_csv
    from ..reporting.reports import csv_identity, rows_csv
    write_csv(path, *rows_csv(rows), comments=csv_identity(report))


def _print_preamble(con, r) -> None:
    say(con, f"{r['joint']} vs {r['data']}: n = {r['n']}" + (f" (of {r['rows_in_file']} rows)"
                                                             if r["rows_in_file"] != r["n"] else "")
        + f", error model {r['error_model']}; error = predicted - measured", "bold")
    say(con, f"noise floor: {r['noise']['text']}")
    for f in r["noise"]["findings"]:
        say(con, f"noise floor: {f}", "yellow")
    if r.get("fitted_note"):
        say(con, f"degrees of freedom: {r['fitted_note']}")
    if r.get("trace"):
        say(con, f"trace: {r['trace']['reduction']}; the model: {r['trace']['model_form']}")
    if r.get("unit_hint"):
        say(con, f"units? {r['unit_hint']['message']}.", "bold red")


def _print_structure(con, struct, title="Residual structure") -> None:
    if not struct or not struct["findings"]:
        return
    from ..fitting.noise import fmt_p
    rows = [[f["test"], " x ".join(f["columns"]), f"{f.get('statistic_name', '')} = {sig(f['statistic'], 3)}",
             fmt_p(f["p_value"]), fmt_p(f["p_adjusted"]), "yes" if f["significant"] else "no"]
            for f in struct["findings"]]
    show(con, f"{title} ({struct.get('method', '')}; family-wise alpha {struct['family_alpha']:g})",
         [Column("test", numeric=False, key=True), Column("columns", numeric=False), Column("statistic", numeric=False),
          Column("p"), Column("p (adjusted)"), Column("significant", numeric=False)], rows,
         styles=["bold red" if f["significant"] else None for f in struct["findings"]])
    for f in struct["findings"]:
        if f["significant"]:
            say(con, f"structure: {f['sentence']}", "bold red")


def _print_outliers(con, outliers) -> None:
    if not outliers or not outliers["rows"]:
        return
    rows = [[str(row["line"]), f"{row['z']:+.1f}", sci(row["measured_Nm"]), sci(row["predicted_Nm"])]
            for row in outliers["rows"][:20]]
    show(con, f"Outlier rows ({outliers['rule']}; basis: {outliers['basis']})",
         [Column("line", key=True), Column("z"), Column("measured", "N*m"), Column("predicted", "N*m")], rows)


@app.command()
@guarded
def effects(plugin: PluginOpt = None, json_out: JsonOpt = False,
            config: Annotated[Optional[Path], typer.Option("--config", help="Also list the plug-ins this joint "
                                                           "TOML names.")] = None) -> None:
    """List every effect (built-in and plug-in): physics, formula, parameters with units, needed conditions."""
    from ..effects import CONDITIONS
    from ..effects.plugins import build_registry
    registry = load(config, plugin).registry if config else build_registry(list(plugin or []))
    docs = [e.describe() for e in registry.values()]
    if deliver({"effects": docs, "conditions": {k: {"unit": c.unit, "doc": c.doc, "neutral": c.neutral}
                                                for k, c in CONDITIONS.items()}}, json_out):
        return
    con = console()
    rows = []
    for d in docs:
        params = "\n".join(f"{k} [{p['unit']}] default {p['default']:g}, bounds [{p['bounds'][0]:g}, {p['bounds'][1]:g}]"
                           + ("" if p["fitted"] else " (setting)") for k, p in d["params"].items())
        rows.append([f"{d['name']}\n({d['source']})", d["kind"], d["formula"], params, ", ".join(d["needs"]) or "-"])
    show(con, "Effects (switch on with [effects.NAME] in the joint TOML; fit with `fit --with NAME`)",
         [Column("effect", numeric=False, key=True), Column("kind", numeric=False), Column("formula", numeric=False),
          Column("parameters", numeric=False), Column("needs", numeric=False)], rows)
    for d in docs:
        say(con, f"{d['name']}: {d['physics']}" + (f" ({d['citation']})" if d["citation"] else ""))


@app.command()
@guarded
def compare(config: ConfigReq, data: DataArg, json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None,
            plugin: PluginOpt = None, error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None,
            set_: SetOpt = None, delimiter: DelimiterOpt = None, decimal: DecimalOpt = None) -> None:
    """Compare the model with measurements: errors, noise floor, lack of fit, residual structure, outliers."""
    from ..fitting.compare import compare as run_compare
    from ..reporting import plots
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal)
    outs = check({"--png": png, "--csv": csv}, [config, data], prob.joint, plots=["--png"], json_out=json_out)
    r = run_compare(prob)
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, r["rows"], r),
               png=outs["--png"], plot=plots.plot_compare):
        return
    con = console()
    _print_preamble(con, r)
    m = r["metrics"]
    rows = [["rows n", str(m["n"])],
            ["RMSE", f"{sig(m['rmse_Nm'])} N*m" + (f"  ({m['rms_pct']:.2f} % rms)" if m["rms_pct"] is not None else "")],
            ["MAE", f"{sig(m['mae_Nm'])} N*m"],
            ["bias", f"{m['bias_Nm']:+.4g} N*m" + (f"  ({m['bias_pct']:+.2f} %)" if m["bias_pct"] is not None else "")]]
    if m["mape_pct"] is not None:
        rows.append(["MAPE", f"{m['mape_pct']:.2f} %"])
    rows.append(["goodness of fit", r["fitness"]["text"]])
    if r["effects"]:
        rows.append(["effects in the model", ", ".join(r["effects"])])
    show(con, "Model vs measurements", [Column("metric", numeric=False, key=True), Column("value", numeric=False)], rows)
    show(con, "Worst rows", [Column("line", key=True), Column("measured", "N*m"), Column("predicted", "N*m"),
                             Column("error", "N*m"), Column("error", "%")],
         [[str(w["line"]), sci(w["measured_Nm"]), sci(w["predicted_Nm"]), f"{w['error_Nm']:+.3e}",
           f"{w['error_pct']:+.2f}" if w["error_pct"] is not None else "-"] for w in r["worst_rows"]])
    _print_outliers(con, r["outliers"])
    if r["band_Nm"]:
        b = r["band_Nm"]

        def end(v, top=False):  # an unbounded top is said, an end without a value is '-' (never nan)
            return f"{v:.3f}" if v is not None else ("unbounded" if top and b["unbounded_above"] else "-")
        rows = [[k, v["uncertainty"], end(v["low_ratio"]), end(v["high_ratio"], True)]
                for k, v in b["parameters"].items()]
        rows += [["all, worst case", "", end(b["low_ratio"]), end(b["high_ratio"], True)],
                 ["all, root-sum-square", "", end(b["rss_low_ratio"]), end(b["rss_high_ratio"], True)]]
        show(con, "Torque band from [uncertainty] (ratio to the nominal prediction)",
             [Column("parameter", numeric=False, key=True), Column("uncertainty"), Column("low"), Column("high")], rows)
        for note in b["notes"]:
            say(con, f"note: {note}", "dim")
        say(con, r["uncertainty_verdict"])
    else:
        say(con, "no [uncertainty] section in the config: no parameter-uncertainty band", "dim")
    _print_structure(con, r["structure"])
    a = r["agreement"]
    color = {"within_noise": "green", "disagrees": "red", "scale_mismatch": "red"}.get(a["kind"], "cyan")
    say(con, f"agreement: {a['message']}", f"bold {color}")
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


def _param_text(values: dict, errors: dict, at_bound=()) -> str:
    parts = []
    for k, v in values.items():
        se = errors.get(k)
        txt = f"{k} = {v:.4g} +/- {se:.2g}" if se is not None else f"{k} = {v:.4g} (+/- undetermined)"
        parts.append(txt + (" (at bound)" if k in at_bound else ""))
    return "; ".join(parts)


@app.command()
@guarded
def diagnose(config: ConfigReq, data: DataArg, json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None,
             plugin: PluginOpt = None, error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None,
             robust: RobustOpt = False, set_: SetOpt = None, delimiter: DelimiterOpt = None,
             decimal: DecimalOpt = None,
             write_plugin: Annotated[Optional[Path], typer.Option(
                 "--write-plugin", help="Write a proposed term (when no library effect reaches the noise) as a "
                 "plug-in effect file (.py) to fit with `fit --plugin FILE --with NAME`.", show_default=False)] = None,
             proposal: Annotated[int, typer.Option("--proposal", min=1, help="Which proposal --write-plugin "
                                                   "writes (1 = the best).")] = 1,
             force: Annotated[bool, typer.Option("--force", help="Let --write-plugin replace an existing "
                                                 "file.")] = False) -> None:
    """Fit every candidate effect the data can test, rank them by BIC, test what remains, and give a verdict."""
    from ..fitting.diagnose import diagnose as run_diagnose
    from ..fitting.noise import fmt_p
    from ..reporting import plots
    if write_plugin is not None:
        from ..io.plugin_file import check_plugin_path
        check_plugin_path(write_plugin, force)
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal)
    outs = check({"--png": png, "--csv": csv, "--write-plugin": write_plugin}, [config, data], prob.joint,
                 plots=["--png"], json_out=json_out)
    r = run_diagnose(prob, robust=robust)
    if write_plugin is not None:
        _write_proposal(r, write_plugin, proposal, force)
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, r["rows"], r),
               png=outs["--png"], plot=plots.plot_diagnose):
        return
    con = console()
    _print_preamble(con, r)
    say(con, f"without a new effect: RMSE {sig(r['baseline_rmse_Nm'])} N*m, {r['baseline_fitness']['text']}"
        + (f"; already in the model: {', '.join(r['existing_effects'])} (refitted with each candidate)"
           if r["existing_effects"] else ""))
    rows = [[c["effect"], _param_text(c["params"], c["stderr"], [n.split(".", 1)[1] for n in c["at_bound"]]),
             sig(c["rmse_Nm"]), f"{max(0.0, 100 * c['explained_share']):.0f} %", f"{c['delta_bic']:.1f}",
             f"{c['bic_vs_none']:+.1f}", fmt_p(c["fitness"]["p_value"]), sig(c["cv_rmse_Nm"])]
            for c in r["candidates"]]
    show(con, "Candidates, best first (evidence: BIC)",
         [Column("effect", numeric=False, key=True), Column("fitted parameters +/- standard error", numeric=False),
          Column("RMSE", "N*m"), Column("explained"), Column("delta BIC"), Column("BIC vs none"),
          Column("lack of fit p"), Column("CV RMSE", "N*m")], rows)
    say(con, f"cross-validation: {r['cross_validation']['method']} over {r['cross_validation']['groups']}", "dim")
    for s in r["skipped"]:
        say(con, f"not a candidate: {s['effect']} ({s['reason']})", "dim")
    for c in r["candidates"]:
        for note in c.get("plausibility", []):
            say(con, f"plausibility ({c['effect']}): {note['message']}", "yellow")
    _print_structure(con, r["structure"], "Residual structure without a new effect")
    _print_outliers(con, r["outliers"])
    _print_proposals(con, r["proposals"])
    v = r["verdict"]
    color = {"high": "green", "moderate": "yellow", "low": "yellow"}.get(v["confidence"], "cyan")
    label = "verdict" if v["confidence"] == "none" else f"verdict ({v['confidence']} confidence)"
    say(con, f"{label}: {v['message']}", f"bold {color}")
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])
    if r.get("plugin_written"):
        w = r["plugin_written"]
        say(con, f"wrote plug-in {w['path']} (effect {w['effect']}); fit it with: bearingtrade fit {config} {data} "
            f"--plugin {w['path']} --with {w['effect']}")


def _write_proposal(r: dict, path: Path, number: int, force: bool) -> None:
    """Write proposal ``number`` (1-based) of a diagnose report as a plug-in file, and record it in the report."""
    from ..errors import BearingtradeError
    from ..io.plugin_file import write_plugin
    props = r["proposals"]["proposals"]
    if not props:
        why = r["proposals"].get("reason") or "no term of the grammar beats the library answer with held-out rows"
        raise BearingtradeError(f"--write-plugin {path}: nothing to write, no term is proposed for these data "
                                f"({why}; verdict: {r['verdict']['headline']}); no file written")
    if number > len(props):
        raise BearingtradeError(f"--proposal {number}: there are only {len(props)} proposal(s)")
    p = props[number - 1]
    write_plugin(p, r, path, force)
    r["plugin_written"] = {"path": str(path), "effect": p["effect"], "proposal": number}


def _print_proposals(con, result: dict) -> None:
    """The proposal table of diagnose (terms outside the library, fitted in the model)."""
    if not result.get("searched"):
        return
    props = result["proposals"]
    if not props:
        say(con, f"proposals: none of the {result['tried']} grammar terms tried beats {result['library_answer']} "
            f"({result['rule']})", "dim")
        return
    lib_cv = result.get("library_held_out_rmse_Nm")
    rows = [[str(i), p["title"], p["formula"], _param_text(p["params"], p["stderr"]),
             sig(p["rms_over_noise"]) if p["rms_over_noise"] is not None else "-",
             f"{p['delta_bic_vs_library']:+.1f}", sig(p["held_out_rmse_Nm"]), "yes" if p["reaches_noise"] else "no"]
            for i, p in enumerate(props, 1)]
    show(con, f"Proposals outside the library, best first (against {result['library_answer']})",
         [Column("#", key=True), Column("term", numeric=False), Column("formula", numeric=False),
          Column("fitted +/- standard error", numeric=False), Column("RMSE/noise"), Column("delta BIC"),
          Column("held-out RMSE", "N*m"), Column("reaches noise", numeric=False)], rows)
    say(con, f"held-out RMSE of {result['library_answer']}: " + (sig(lib_cv) + " N*m" if lib_cv is not None else "-")
        + f"; {result['rule']}", "dim")


@app.command()
@guarded
def fit(config: ConfigReq, data: DataArg,
        with_: Annotated[Optional[list[str]], typer.Option("--with", help="Effect to fit (repeatable); "
                                                           "`bearingtrade effects` lists them.")] = None,
        free: Annotated[Optional[list[str]], typer.Option("--free", help="Config input to fit, e.g. sliding_mu "
                                                          "(repeatable).")] = None,
        write: Annotated[Optional[Path], typer.Option("--write", help="Write the joint with the fitted effects to "
                                                      "this TOML (with a [fit] record of where they came from).")] = None,
        force: Annotated[bool, typer.Option("--force", help="Allow --write onto the input file.")] = False,
        hold_existing: Annotated[bool, typer.Option("--hold-existing", help="Keep the effects already in the "
                                                    "TOML at their values (default: refit them too).")] = False,
        json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None, plugin: PluginOpt = None,
        error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None, robust: RobustOpt = False,
        set_: SetOpt = None, delimiter: DelimiterOpt = None, decimal: DecimalOpt = None) -> None:
    """Fit effects and/or config inputs to measurements (bounded least squares) and show the error fall.

    Effects already in the TOML are refitted together with the new ones (as diagnose does),
    unless --hold-existing.
    """
    from ..fitting.noise import fmt_p
    from ..fitting.workflow import fit_workflow, summary_line
    from ..reporting import plots
    if not with_ and not free:
        raise typer.BadParameter("name at least one --with EFFECT or --free INPUT", param_hint="--with/--free")
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal)
    outs = check({"--write": write, "--png": png, "--csv": csv}, [config, data], prob.joint,
                 force=["--write"] if force else [], plots=["--png"], json_out=json_out)
    write = outs["--write"]
    outcome = fit_workflow(prob, with_ or [], free or [], hold_existing, robust)
    out = outcome.report
    if write:
        from ..io.config import write_joint
        write_joint(outcome.joint, write, source=config, provenance=out["provenance"])
        out["written"] = str(write)
    if deliver(out, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, out["rows"], out),
               png=outs["--png"], plot=plots.plot_fit):
        return
    con = console()
    _print_preamble(con, out)
    if out["robust"]:
        rb = out["robust"]
        say(con, f"robust: {len(rb['lines'])} outlier row(s) left out"
            + (f" (lines {', '.join(map(str, rb['lines'][:10]))})" if rb["lines"] else "")
            + "; the figures below are ordinary least squares on the inliers")
    rows = []
    for e, vals in out["params"].items():
        for p, v in vals.items():
            se = out["stderr"][e][p]
            rows.append([f"{e}.{p}" if e != p else p, f"{v:.5g}" + (" (at bound)" if f"{e}.{p}" in out["at_bound"] else ""),
                         f"{se:.3g}" if se is not None else "undetermined", out["units"][f"{e}.{p}"]])
    show(con, f"Fit of {', '.join(out['with'])} (error model {out['error_model']})",
         [Column("parameter", numeric=False, key=True), Column("value"), Column("+/- standard error"),
          Column("unit", numeric=False)], rows)
    if out["stderr_note"]:
        say(con, f"note: {out['stderr_note']}", "yellow")
    for note in out["plausibility"]:
        say(con, f"plausibility: {note['message']}", "yellow")
    if out["correlations"]:
        show(con, "Parameter correlations", [Column("parameters", numeric=False, key=True), Column("correlation")],
             [[k, f"{v:+.3f}"] for k, v in out["correlations"].items()])
    mb, ma = out["metrics_before"], out["metrics_after"]
    rows = [["RMSE [N*m]", sig(mb["rmse_Nm"]), sig(ma["rmse_Nm"])]]
    if mb["bias_pct"] is not None:
        rows += [["bias [%]", f"{mb['bias_pct']:+.2f}", f"{ma['bias_pct']:+.2f}"],
                 ["MAPE [%]", f"{mb['mape_pct']:.2f}", f"{ma['mape_pct']:.2f}"]]
    rows += [["BIC", f"{out['bic_before']:.1f}", f"{out['bic_after']:.1f}"],
             ["lack of fit p", fmt_p(out["fitness_before"]["p_value"]), fmt_p(out["fitness_after"]["p_value"])]]
    show(con, "Error before and after", [Column("metric", numeric=False, key=True), Column("before"),
                                         Column("after")], rows)
    _print_structure(con, out["structure_after"], "Residual structure after the fit")
    _print_outliers(con, out["outliers"])
    say(con, summary_line(out))
    said_written(con, joint=write, plot=outs["--png"], CSV=outs["--csv"])
